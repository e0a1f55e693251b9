//! [`SolveOptions`]: the solve options of the command-line contract with their defaults
//! (the command-line tool takes its defaults from [`SolveOptions::default`]), including the
//! switches of the error decomposition that select the report's literal choices.

use super::linker::MIN_LINK_ORDER;
use crate::basis::HalfSpaceRule;
use crate::error::Error;
use std::fmt;
use std::str::FromStr;

macro_rules! switch_enum {
    ($(#[$doc:meta])* $name:ident { $($(#[$vdoc:meta])* $variant:ident = $text:literal),+ $(,)? }) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum $name {
            $($(#[$vdoc])* $variant),+
        }

        impl $name {
            /// Every value, in declaration order.
            pub const ALL: &'static [$name] = &[$($name::$variant),+];

            /// The command-line spelling.
            pub fn as_str(self) -> &'static str {
                match self {
                    $($name::$variant => $text),+
                }
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.as_str())
            }
        }

        impl FromStr for $name {
            type Err = String;
            fn from_str(s: &str) -> Result<Self, String> {
                $name::ALL
                    .iter()
                    .copied()
                    .find(|v| v.as_str() == s)
                    .ok_or_else(|| {
                        let all: Vec<&str> = $name::ALL.iter().map(|v| v.as_str()).collect();
                        format!("'{s}' is not one of {}", all.join(", "))
                    })
            }
        }
    };
}

switch_enum! {
    /// Which iteration solves the system.
    SolverKind {
        /// Linkless hierarchical shooting (report Algorithm 1), the default.
        Shoot = "shoot",
        /// Jacobi gathering over stored links.
        Gather = "gather",
        /// Dense Galerkin ground truth on the leaf elements (small scenes only).
        Dense = "dense",
    }
}

switch_enum! {
    /// How visibility between two points is answered.
    VisibilityKind {
        /// Through the face cluster hierarchy (report §3.3.1), the report's choice
        /// (`--paper-literal`).
        Multires = "multires",
        /// Exact ray–triangle tests over a BVH, the default: cheaper a ray than the
        /// hierarchy's at every size measured (4K to 10M triangles), smaller, with exact shadows
        /// (`BENCHMARKS.md` "Visibility by measurement").
        Exact = "exact",
    }
}

switch_enum! {
    /// The projected-area estimate of a cluster emitter (`docs/MATH.md`).
    EmitterEstimate {
        /// Â = ⌊A⌋ + c (⌈A⌉ − ⌊A⌋), integrating to πA: a cluster of radiosity b emits bA.
        Energy = "energy",
        /// The mean of the bounds (3.2)/(3.3), the report's choice (loses 25% of a sphere's power).
        Mean = "mean",
    }
}

switch_enum! {
    /// The cluster normal in (3.11) and ΔB′ (`docs/MATH.md` "The cluster normal").
    ClusterNormal {
        /// Unnormalised Σ A_k n_k / A_i: never creates energy.
        Sum = "sum",
        /// The unit average normal, the report's wording (creates energy by A/A_n).
        Unit = "unit",
    }
}

switch_enum! {
    /// How a curved element (one whose faces are not coplanar) keeps the direction of the
    /// light it receives (`docs/MATH.md` "Directional irradiance"). Planar elements keep the
    /// report's vector, which is exact for them, in every mode.
    Directional {
        /// The report's one irradiance vector per coefficient: light from several directions
        /// cancels in max(0, n·ΣE).
        Vector = "vector",
        /// Harmonics of the incident radiance up to l = 1: the vector and the fluence.
        Fluence = "fluence",
        /// Harmonics up to l = 2 for all the light.
        Harmonics = "harmonics",
        /// The vector for the light straight from the emitters (exact for one source),
        /// harmonics up to l = 2 for the rest.
        Hybrid = "hybrid",
    }
}

switch_enum! {
    /// The self-transfer factor F_ii used in ΔB′ = (1 − F_ii) ρ n·ΔE (`docs/MATH.md`).
    SelfTransfer {
        /// The midpoint of the corrected bounds.
        Midpoint = "midpoint",
        /// The upper bound ⌈F_ii⌉ = 1 − A_n/A_i, the report's only usable bound.
        Upper = "upper",
        /// Estimated by rays between the cluster's own faces, once per model
        /// ([`crate::visibility::cluster_self_transfer`]), within the corrected bounds: 0
        /// for a convex cluster.
        Rays = "rays",
    }
}

switch_enum! {
    /// Whether the oracle bounds what an emitter's mean radiosity hides (`docs/MATH.md`
    /// "Oracle"): the spread of B_j0 over the emitter's leaves times the link's largest
    /// ⌈FA⌉.
    EmitterVariation {
        /// Bounded: the error of a link adds S_j ⌈ρ_i⌉ max ⌈FA⌉, and the emitter is refined
        /// when that term alone passes the threshold.
        On = "on",
        /// The report's rule: only the form-factor gap (B_j0 ⌈ρ_i⌉ ΔFA).
        Off = "off",
    }
}

switch_enum! {
    /// Which radiosity an accepted link reads from an emitter that has children
    /// (`docs/MATH.md` "The emitter's radiosity at the nodes"; both hierarchical solvers).
    LinkRadiosity {
        /// The finest elements' radiosity under the coupling's emitter nodes (shooting's
        /// snapshot, gathering's arena), weighed as the node pairs weigh them: the link's
        /// transfer scaled by that over the element's own; from a curved emitter, its parts'
        /// radiosity weighed by their projected areas towards the receiver.
        Leaves = "leaves",
        /// The report's: the element's own ΔB (its leaves' mean).
        Element = "element",
    }
}

switch_enum! {
    /// What the oracle makes of a near link from a planar cluster that does not fill its
    /// rectangle (`docs/MATH.md` "Oracle"): its cubature nodes lie off its faces and it has
    /// no polygon formula, so where the kernel varies most its couplings err, all one way.
    UnfilledNear {
        /// Refined on the emitter's side where the error rule would accept it, while the
        /// emitter can be refined and sends light.
        Refine = "refine",
        /// The report's: judged by its node bounds like any link.
        Accept = "accept",
    }
}

switch_enum! {
    /// Where a curved cluster's cubature nodes lie (`docs/MATH.md` "A curved emitter's
    /// nodes"): seen from outside, a surface of uniform radiosity sends what a surface over
    /// its outline would (and takes what it would take), so the 1/r² of its nodes is
    /// measured from its outline.
    NodePlane {
        /// A concave cluster's on the plane of its outline, estimated from its faces'
        /// curvature ([`Outline`](crate::cluster::Outline)), within its box, when it emits
        /// and when it receives; the nodes beyond the rectangle's inscribed ellipse bent onto
        /// the cap's continuation ([`Patch::rim_bend`](crate::transport::Patch::rim_bend)).
        Outline = "outline",
        /// On the outline's plane when it emits, on its box's mid-rectangle when it receives.
        Emitter = "emitter",
        /// The report's: its box's mid-rectangle.
        Box = "box",
    }
}

switch_enum! {
    /// How a curved parent's harmonics reach its children (`docs/MATH.md` "A power-keeping
    /// push"): the push matrix spreads the parent's irradiance over its rectangle, while the
    /// power its faces take depends on where their normals lie on it.
    HarmonicPush {
        /// The push matrix, then one uniform irradiance added to every child so that the
        /// children's faces take what the parent's would: Σ_c A_c Ē_c = A_p Ē_p.
        Power = "power",
        /// The push matrix alone, as the radiosity is pushed.
        Basis = "basis",
    }
}

switch_enum! {
    /// How many cubature points per axis a link's coupling puts on each side
    /// (`docs/MATH.md` "Galerkin coupling"). The receiver's nodes are the oracle's control
    /// points and sample the visibility across the receiver; the emitter's integrate its
    /// radiosity functions.
    LinkCubature {
        /// max(E's order, 2) per axis on both sides, one rule for both as in the report (the
        /// default).
        Equal = "equal",
        /// One point more per axis on a planar receiver than on the emitter: the receiver's
        /// shadows and kernel resolved a node finer (a better error for the time on
        /// `builtin:cornell` and the Venus room, not the default yet: `BENCHMARKS.md` "One
        /// more node on the receiver").
        Receiver = "receiver",
    }
}

/// Everything a solve takes besides the scene and the basis pair (`docs/CLI.md` defaults).
#[derive(Clone, Debug, PartialEq)]
pub struct SolveOptions {
    /// Which solver.
    pub solver: SolverKind,
    /// Link error threshold, relative to the largest emitted power of an object.
    pub link_error: f64,
    /// Convergence: stop when ‖ΔB‖∞ < tolerance × max emittance.
    pub tolerance: f64,
    /// Iteration cap.
    pub max_iterations: Option<u32>,
    /// Visibility mode.
    pub visibility: VisibilityKind,
    /// Worker threads (None: all cores).
    pub threads: Option<usize>,
    /// Minimum element area relative to the scene's total area.
    pub min_area: f64,
    /// Maximum sub-face subdivision depth below a leaf triangle.
    pub max_depth: u32,
    /// Element budget.
    pub max_elements: Option<u64>,
    /// Visibility stop rule factor κ.
    pub kappa: f64,
    /// Emitter projected-area estimate.
    pub emitter_estimate: EmitterEstimate,
    /// Cluster normal convention.
    pub cluster_normal: ClusterNormal,
    /// Self-transfer factor convention.
    pub self_transfer: SelfTransfer,
    /// Half-space push rule (`docs/MATH.md` "Push/pull").
    pub half_space_push: HalfSpaceRule,
    /// The directional irradiance of curved elements.
    pub directional: Directional,
    /// Whether the oracle bounds the emitter's radiosity variation.
    pub emitter_variation: EmitterVariation,
    /// What the oracle makes of a near link from a planar cluster that does not fill its
    /// rectangle.
    pub unfilled_near: UnfilledNear,
    /// Where a curved cluster's cubature nodes lie when it emits and receives.
    pub node_plane: NodePlane,
    /// How a curved parent's harmonics are pushed to its children.
    pub harmonic_push: HarmonicPush,
    /// Which radiosity an accepted link reads from an emitter with children.
    pub link_radiosity: LinkRadiosity,
    /// The cubature points per axis of a link's coupling on each side.
    pub link_cubature: LinkCubature,
    /// Whether the solution records, per leaf, the irradiance that came straight from the
    /// emitters beside the total (`docs/MATH.md` "Final gather"): shooting's first
    /// iteration, gathering's links applied to the emitters' emittance. It doubles the
    /// leaves' irradiance storage; the final gather's `direct` mode reads it.
    pub direct_part: bool,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions::DEFAULT
    }
}

impl SolveOptions {
    /// The defaults of the command-line contract ([`SolveOptions::default`]).
    pub const DEFAULT: SolveOptions = SolveOptions {
        solver: SolverKind::Shoot,
        link_error: 1e-3,
        tolerance: 1e-3,
        max_iterations: None,
        visibility: VisibilityKind::Exact,
        threads: None,
        min_area: 1e-6,
        max_depth: 8,
        max_elements: None,
        kappa: 1.0,
        emitter_estimate: EmitterEstimate::Energy,
        cluster_normal: ClusterNormal::Sum,
        self_transfer: SelfTransfer::Rays,
        half_space_push: HalfSpaceRule::On,
        directional: Directional::Hybrid,
        emitter_variation: EmitterVariation::On,
        unfilled_near: UnfilledNear::Refine,
        node_plane: NodePlane::Outline,
        harmonic_push: HarmonicPush::Power,
        link_radiosity: LinkRadiosity::Leaves,
        link_cubature: LinkCubature::Equal,
        direct_part: false,
    };

    /// Sets the error-decomposition switches to the report's literal choices
    /// (`--paper-literal`): the mean emitter estimate, the unit cluster normal, the upper
    /// self-transfer bound, the half-space push, the vector irradiance, the oracle
    /// without the emitter's radiosity variation and judging unfilled near emitters by
    /// their node bounds, curved clusters' nodes on their boxes' mid-rectangles, the push
    /// matrix alone (the report has no harmonics to push), links
    /// that read the emitter's own radiosity, one cubature rule for both sides of a link,
    /// and the multiresolution visibility.
    pub fn paper_literal(mut self) -> Self {
        self.emitter_estimate = EmitterEstimate::Mean;
        self.cluster_normal = ClusterNormal::Unit;
        self.self_transfer = SelfTransfer::Upper;
        self.half_space_push = HalfSpaceRule::On;
        self.directional = Directional::Vector;
        self.emitter_variation = EmitterVariation::Off;
        self.unfilled_near = UnfilledNear::Accept;
        self.node_plane = NodePlane::Box;
        self.harmonic_push = HarmonicPush::Basis;
        self.link_radiosity = LinkRadiosity::Element;
        self.link_cubature = LinkCubature::Equal;
        self.visibility = VisibilityKind::Multires;
        self
    }

    /// The cubature points per axis of a link's coupling, (receiver, emitter), for the
    /// irradiance basis's order (degree + 1) and a planar or curved receiver
    /// ([`LinkCubature`]; a curved receiver keeps one rule for both).
    pub fn link_orders(&self, irradiance_order: usize, planar_receiver: bool) -> (usize, usize) {
        let equal = irradiance_order.max(MIN_LINK_ORDER);
        match self.link_cubature {
            LinkCubature::Receiver if planar_receiver => (equal + 1, equal),
            _ => (equal, equal),
        }
    }

    /// Checks the numeric ranges; the error ([`Error::Setting`]) names the field.
    pub fn validate(&self) -> crate::Result<()> {
        let positive = |name: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Error::setting(
                    name,
                    format!("must be a finite number > 0, got {v}"),
                ))
            }
        };
        positive("link_error", self.link_error)?;
        positive("tolerance", self.tolerance)?;
        positive("kappa", self.kappa)?;
        if !(self.min_area.is_finite() && (0.0..1.0).contains(&self.min_area)) {
            return Err(Error::setting(
                "min_area",
                format!(
                    "must be in [0, 1) (a fraction of the scene's area), got {}",
                    self.min_area
                ),
            ));
        }
        if self.threads == Some(0) {
            return Err(Error::setting("threads", "must be at least 1"));
        }
        if self.max_elements == Some(0) {
            return Err(Error::setting("max_elements", "must be at least 1"));
        }
        if self.max_depth > 24 {
            return Err(Error::setting(
                "max_depth",
                format!(
                    "{} is too deep (at most 24 sub-face levels)",
                    self.max_depth
                ),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn switches_round_trip_and_reject_unknown() {
        for v in EmitterEstimate::ALL {
            assert_eq!(v.as_str().parse::<EmitterEstimate>().unwrap(), *v);
        }
        let e = "bogus".parse::<SolverKind>().unwrap_err();
        assert!(e.contains("shoot, gather, dense"), "{e}");
    }

    #[test]
    fn paper_literal_sets_the_reports_choices() {
        let o = SolveOptions::default().paper_literal();
        assert_eq!(o.emitter_estimate, EmitterEstimate::Mean);
        assert_eq!(o.cluster_normal, ClusterNormal::Unit);
        assert_eq!(o.self_transfer, SelfTransfer::Upper);
        assert_eq!(o.visibility, VisibilityKind::Multires);
        assert_eq!(o.link_cubature, LinkCubature::Equal);
        assert_eq!(o.unfilled_near, UnfilledNear::Accept);
        assert_eq!(SolveOptions::DEFAULT.unfilled_near, UnfilledNear::Refine);
        assert_eq!(o.node_plane, NodePlane::Box);
        assert_eq!(SolveOptions::DEFAULT.node_plane, NodePlane::Outline);
        assert_eq!(o.harmonic_push, HarmonicPush::Basis);
        assert_eq!(SolveOptions::DEFAULT.harmonic_push, HarmonicPush::Power);
        assert_eq!(o.link_orders(2, true), (2, 2));
        let receiver = SolveOptions {
            link_cubature: LinkCubature::Receiver,
            ..o
        };
        assert_eq!(receiver.link_orders(2, true), (3, 2));
        assert_eq!(receiver.link_orders(3, false), (3, 3));
        assert_eq!(receiver.link_orders(1, true), (3, 2));
        assert_eq!(SolveOptions::default().visibility, VisibilityKind::Exact);
        assert!(o.validate().is_ok());
        let bad = SolveOptions {
            link_error: -1.0,
            ..SolveOptions::default()
        };
        assert!(
            bad.validate()
                .unwrap_err()
                .to_string()
                .contains("link_error must be")
        );
    }
}
