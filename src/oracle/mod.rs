//! Refinement oracles (report §3.3.2–§3.3.3): an [`Oracle`] decides, for a link or an
//! element's self-link, whether to accept it, refine the receiver or refine the emitter.
//!
//! Every hierarchical solver asks through the trait, so any rule can be swapped in: give
//! one to [`crate::solver::PreparedScene::run`]. A rule sees the two sides' geometry and
//! projected-area bounds ([`AreaBounds`]), the coupling K the link would use, the node pairs
//! the coupling visited ([`LinkSamples`]) and the emitter's radiosity. [`BfaOracle`] is the
//! report's rule (its math: `docs/MATH.md` "Oracle").
//!
//! ```
//! use hofcr::oracle::{Decision, Link, Oracle, SelfLink, Verdict};
//! /// Accepts every link at the top level: the coarsest solution.
//! struct AcceptAll;
//! impl Oracle for AcceptAll {
//!     fn link(&self, _: &Link<'_>) -> Verdict {
//!         Verdict { decision: Decision::Accept, error: 0.0, at_floor: false, gap: 0.0, reach: 0.0 }
//!     }
//!     fn self_link(&self, _: &SelfLink) -> Verdict {
//!         Verdict { decision: Decision::Accept, error: 0.0, at_floor: false, gap: 0.0, reach: 0.0 }
//!     }
//! }
//! ```

mod area_bounds;
mod bfa;
mod samples;

pub use area_bounds::AreaBounds;
pub use bfa::{BfaOracle, link_error, report_self_transfer_lower, self_transfer_bounds};
pub use samples::{EmitterSample, LinkSamples, ReceiverNode};

use crate::rgb::Rgb;
use crate::transport::ElementShape;
use glam::DVec3;

/// What the oracle decided for a link or a self-link.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Decision {
    /// The transfer is accurate enough at this level.
    Accept,
    /// Subdivide the receiver and hand the emitter to its children.
    RefineReceiver,
    /// Subdivide the emitter and hand its children to the receiver.
    RefineEmitter,
}

/// A decision and what it rests on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Verdict {
    /// The decision.
    pub decision: Decision,
    /// The estimated error (watts).
    pub error: f64,
    /// True when the error was above the threshold but no side could be refined: the link
    /// was accepted at a floor.
    pub at_floor: bool,
    /// The link's error per unit of emitter radiosity and receiver reflectance (m²): the
    /// error is max_c B_j0,c ⌈ρ_i,c⌉ × this. The gathering solver keeps it with an
    /// accepted link and asks [`Oracle::recheck`] with it when B changes; 0 never rechecks.
    pub gap: f64,
    /// The link's largest ⌈FA⌉ (m²), by which the spread of the emitter's radiosity turns
    /// into an error; kept and re-checked like `gap` (0: the rule does not use it).
    pub reach: f64,
}

/// What a re-check of a stored link reads ([`Oracle::recheck`]): the emitter's radiosity
/// now and what the verdict that accepted the link returned.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Recheck {
    /// B_j0 now.
    pub emitter_radiosity: Rgb,
    /// Half the range of B_j0 over the emitter's leaves now.
    pub emitter_radiosity_spread: Rgb,
    /// ⌈ρ_i⌉ per channel.
    pub receiver_reflectance_max: Rgb,
    /// [`Verdict::gap`].
    pub gap: f64,
    /// [`Verdict::reach`].
    pub reach: f64,
}

/// One side of a link as the decision sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkSide {
    /// Its projected-area bounds (world space).
    pub bounds: AreaBounds,
    /// Its surface area (m²).
    pub area: f64,
    /// False at a floor (minimum area, maximum sub-face depth, element budget).
    pub refinable: bool,
}

/// A link between an emitter and a receiver, with everything the oracle may look at.
pub struct Link<'a> {
    /// The receiver i.
    pub receiver: LinkSide,
    /// The emitter j.
    pub emitter: LinkSide,
    /// The unit direction from the receiver's centre to the emitter's.
    pub direction: DVec3,
    /// The coupling's node pairs, as it visited them.
    pub samples: &'a LinkSamples,
    /// The emitter's domain (world space).
    pub emitter_shape: ElementShape,
    /// The coupling K (row-major α·N_b + β).
    pub coupling: &'a [DVec3],
    /// N_b.
    pub radiosity_count: usize,
    /// A_i n_i, the receiver's area times its cluster normal.
    pub receiver_area_normal: DVec3,
    /// B_j0, the emitter's (unshot) constant radiosity coefficient.
    pub emitter_radiosity: Rgb,
    /// Half the range of B_j0 over the emitter's leaves.
    pub emitter_radiosity_spread: Rgb,
    /// ⌈ρ_i⌉ per channel.
    pub receiver_reflectance_max: Rgb,
}

/// An element's interaction with itself.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SelfLink {
    /// A_i.
    pub area: f64,
    /// A_n = |Σ A_k n_k|.
    pub normal_area: f64,
    /// The box's surface area S_box.
    pub box_surface_area: f64,
    /// Σ_k (D⁺_k + D⁻_k), for the report's lower bound.
    pub sample_sum: f64,
    /// B_i0, its (unshot) constant radiosity coefficient.
    pub radiosity: Rgb,
    /// ⌈ρ_i⌉ per channel.
    pub reflectance_max: Rgb,
    /// False at a floor.
    pub refinable: bool,
    /// True when the element has children already.
    pub internal: bool,
    /// The solve's F_ii estimate (the leaf update's; by rays 0 for a convex cluster), the
    /// share of its light an element with children would drop by accepting.
    pub self_transfer: f64,
}

/// A refinement rule.
pub trait Oracle: Sync {
    /// Decides a link.
    fn link(&self, link: &Link<'_>) -> Verdict;
    /// Decides whether an element's self-transfer needs its children's links
    /// ([`Decision::RefineReceiver`]) or is accepted.
    fn self_link(&self, element: &SelfLink) -> Verdict;
    /// Whether an accepted link must be decided again now that its emitter's radiosity has
    /// changed (the gathering solver's sweeps). The default never asks again.
    fn recheck(&self, link: &Recheck) -> bool {
        let _ = link;
        false
    }
}
