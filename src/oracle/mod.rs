//! Refinement oracle (report §3.3.2–§3.3.3; DESIGN §3 "Oracle", "Self-transfer bounds"):
//! the link error from projected-area bounds at control points, the self-transfer error,
//! and the decision to subdivide the receiver, subdivide the emitter or accept.
//!
//! **Link error** (§3.3.2). The control points are the receiver's cubature nodes x_p, and
//! the emitter points y_q are the coupling's own nodes: [`ControlPoints`] watches the
//! coupling ([`PairObserver`]) and keeps, per control point,
//!
//! ⌈FA(x)⌉ = max_y τ(x, y) ⌈A_i(r̂)⌉ ⌈A_j(−r̂)⌉ / (π |r|²),
//! ⌊FA(x)⌋ = min_y τ(x, y) ⌊A_i(r̂)⌋ ⌊A_j(−r̂)⌋ / (π |r|²),   r = y − x,
//!
//! with the raw bounds (3.2)/(3.3) of both elements ([`AreaBounds`]). The value the element
//! basis represents is FA′(x) = (A_i n_i) · Σ_α K_{iα;j0} Φ_α(x), with A_i n_i = Σ_k A_k n_k
//! (DESIGN §3 "The cluster normal"). The gap ΔFA = max_p max(|FA′ − ⌈FA⌉|, |FA′ − ⌊FA⌋|) is
//! turned into watts by δ_ij = max_c B_j0,c ⌈ρ_i,c⌉ ΔFA (the maximum RGB channel; B_j0 the
//! emitter's unshot constant coefficient while shooting).
//!
//! **Self-transfer** (§3.3.3): ⌈F_ii⌉ = 1 − A_n/A and, correcting the report's lower bound
//! (which is always ≤ 0), ⌊F_ii⌋ = max(0, 1 − S_box/A); δ_ii = B_i0 ⌈ρ_i⌉ (⌈F_ii⌉ − ⌊F_ii⌋) A
//! for a leaf, whose ΔB′ carries the factor (1 − F_ii) at the midpoint of the bounds. For an
//! element that already has children the report is silent, and the spread is the wrong
//! measure: accepting its self-link drops the light its children exchange altogether (its
//! leaves account only for their own self-transfer), so there the error is the whole
//! δ_ii = B_i0 ⌈ρ_i⌉ ⌈F_ii⌉ A. (Measured on `builtin:furnace` at link error 0.1: with the
//! spread everywhere, the half-box clusters' exchange was dropped and b fell from 2 to 1.5.)
//!
//! **Decision.** With δ above the threshold (`link_error` × the largest power an object
//! emits), refine the side whose relative projected-area spread (⌈A⌉ − ⌊A⌋)/Â in the
//! transfer direction is larger; when the spreads are equal (two planar elements: both 0)
//! refine the larger element, as classical hierarchical radiosity does (the report leaves
//! the tie open). A side at a floor (minimum area, sub-face depth, element budget) is not
//! refined and the other is tried; when neither can be, the link is accepted and counted.
//!
//! The rule sits behind the [`Oracle`] trait, so that another one can be swapped in;
//! [`BfaOracle`] is the report's.

use crate::cluster::ProjectedArea;
use crate::mesh::Rgb;
use crate::transport::{ElementShape, PairObserver};
use glam::DVec3;
use std::f64::consts::PI;

/// The projected-area bounds of an element: ⌊A(ω)⌋ ≤ A(ω) ≤ ⌈A(ω)⌉ for unit ω.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AreaBounds {
    /// A planar element: both bounds are A max(0, n·ω).
    Planar {
        /// Its area A.
        area: f64,
        /// Its unit front normal n.
        normal: DVec3,
    },
    /// A face cluster: (3.2) and (3.3) from its summary (world space).
    Cluster(ProjectedArea),
}

impl AreaBounds {
    /// The lower bound ⌊A(ω)⌋ (3.2).
    pub fn lower(&self, w: DVec3) -> f64 {
        match self {
            AreaBounds::Planar { area, normal } => area * normal.dot(w).max(0.0),
            AreaBounds::Cluster(p) => p.lower(w),
        }
    }

    /// The upper bound ⌈A(ω)⌉ (3.3).
    pub fn upper(&self, w: DVec3) -> f64 {
        match self {
            AreaBounds::Planar { area, normal } => area * normal.dot(w).max(0.0),
            AreaBounds::Cluster(p) => p.upper(w),
        }
    }

    /// The energy-preserving estimate Â(ω) of DESIGN §3 (exact for planar elements).
    pub fn estimate(&self, w: DVec3) -> f64 {
        match self {
            AreaBounds::Planar { area, normal } => area * normal.dot(w).max(0.0),
            AreaBounds::Cluster(p) => p.estimate(w),
        }
    }

    /// The relative spread (⌈A(ω)⌉ − ⌊A(ω)⌋) / Â(ω): 0 for planar elements; when Â
    /// vanishes (grazing) the spread is measured against 10⁻⁹ of the upper bound, so an
    /// element seen edge-on but with faces towards ω counts as very uncertain.
    pub fn relative_spread(&self, w: DVec3) -> f64 {
        let (lo, hi) = (self.lower(w), self.upper(w));
        if hi <= lo {
            return 0.0;
        }
        (hi - lo) / self.estimate(w).max(1e-9 * hi)
    }
}

/// The bounds of the transfer at one control point, and the basis values there.
///
/// Besides the coupling's node pairs, the upper bound also takes the emitter's point
/// closest to x and the corners of its domain, unoccluded up to the largest visibility any
/// traced node pair of x saw (or 1 when every node lay behind the receiver): the nodes alone
/// miss the 1/r² peak of a receiver point beside its emitter (a contact edge), and they miss
/// an emitter whose nodes all lie behind the receiver's plane while part of it is in front
/// (measured on `builtin:cornell`: the green wall's front third never reached the short
/// box's front face, which got a third of its irradiance).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlPoint {
    /// The point x (world).
    pub x: DVec3,
    /// Φ_α(x) for the first [`ControlPoint::count`] irradiance basis functions.
    pub phi: [f64; 10],
    /// How many of `phi` are set (N_e).
    pub count: usize,
    /// ⌈FA(x)⌉ (m²).
    pub upper: f64,
    /// ⌊FA(x)⌋ (m²).
    pub lower: f64,
    /// The unoccluded bound at the emitter's closest point and corners (m²).
    pub closest: f64,
    /// The largest visibility of a traced node pair of this point.
    pub visibility_max: f64,
    /// True once a node pair of this point was traced.
    pub traced: bool,
}

impl ControlPoint {
    /// ⌈FA(x)⌉ with the closest-point term.
    pub fn upper_bound(&self) -> f64 {
        let v = if self.traced {
            self.visibility_max
        } else {
            1.0
        };
        self.upper.max(self.closest * v)
    }

    /// ⌊FA(x)⌋ (0 when no emitter node was seen).
    pub fn lower_bound(&self) -> f64 {
        if self.lower.is_finite() {
            self.lower
        } else {
            0.0
        }
    }
}

/// The control points of one link, filled while the coupling is computed
/// ([`crate::transport::coupling_observed`]).
#[derive(Clone, Debug)]
pub struct ControlPoints {
    receiver: AreaBounds,
    emitter: AreaBounds,
    emitter_shape: Option<ElementShape>,
    points: Vec<ControlPoint>,
}

impl ControlPoints {
    /// Empty control points for a link from an emitter to a receiver with these bounds.
    pub fn new(receiver: AreaBounds, emitter: AreaBounds) -> ControlPoints {
        ControlPoints {
            receiver,
            emitter,
            emitter_shape: None,
            points: Vec::new(),
        }
    }

    /// Clears the points and sets new bounds and the emitter's domain, whose closest point
    /// to each control point enters the upper bound (reuses the allocation).
    pub fn reset(&mut self, receiver: AreaBounds, emitter: AreaBounds, shape: ElementShape) {
        self.receiver = receiver;
        self.emitter = emitter;
        self.emitter_shape = Some(shape);
        self.points.clear();
    }

    /// vis-free τ⌈A_i(r̂)⌉⌈A_j(−r̂)⌉/(π r²) for the pair (x, y).
    fn pair_upper(&self, x: DVec3, y: DVec3) -> f64 {
        let r = y - x;
        let d2 = r.length_squared();
        if d2 <= 0.0 {
            return 0.0;
        }
        let w = r / d2.sqrt();
        self.receiver.upper(w) * self.emitter.upper(-w) / (PI * d2)
    }

    /// The points seen so far. A point that saw no emitter node has both bounds 0.
    pub fn points(&self) -> &[ControlPoint] {
        &self.points
    }

    /// ΔFA = max_p max(|FA′(x_p) − ⌈FA(x_p)⌉|, |FA′(x_p) − ⌊FA(x_p)⌋|) for the coupling
    /// `k` (row-major α·N_b + β, N_b = `radiosity_count`) and the receiver's A_i n_i.
    pub fn transfer_gap(&self, k: &[DVec3], radiosity_count: usize, area_normal: DVec3) -> f64 {
        let mut gap = 0.0f64;
        for p in &self.points {
            let mut e = DVec3::ZERO;
            for (alpha, phi) in p.phi[..p.count].iter().enumerate() {
                if let Some(v) = k.get(alpha * radiosity_count) {
                    e += *v * *phi;
                }
            }
            let fa = area_normal.dot(e);
            gap = gap
                .max((fa - p.upper_bound()).abs())
                .max((fa - p.lower_bound()).abs());
        }
        gap
    }
}

impl PairObserver for ControlPoints {
    fn receiver_node(&mut self, x: DVec3, phi: &[f64]) {
        let mut values = [0.0; 10];
        let count = phi.len().min(10);
        values[..count].copy_from_slice(&phi[..count]);
        let closest = match self.emitter_shape {
            Some(shape) => shape
                .corners()
                .into_iter()
                .chain([shape.closest_point(x)])
                .map(|y| self.pair_upper(x, y))
                .fold(0.0, f64::max),
            None => 0.0,
        };
        self.points.push(ControlPoint {
            x,
            phi: values,
            count,
            upper: 0.0,
            lower: f64::INFINITY,
            closest,
            visibility_max: 0.0,
            traced: false,
        });
    }

    fn emitter_node(&mut self, y: DVec3, visibility: f64, traced: bool) {
        let Some(p) = self.points.last_mut() else {
            return;
        };
        let r = y - p.x;
        let d2 = r.length_squared();
        if d2 <= 0.0 {
            return;
        }
        let w = r / d2.sqrt();
        let scale = visibility / (PI * d2);
        let upper = scale * self.receiver.upper(w) * self.emitter.upper(-w);
        let lower = scale * self.receiver.lower(w) * self.emitter.lower(-w);
        p.upper = p.upper.max(upper);
        p.lower = p.lower.min(lower);
        if traced {
            p.visibility_max = p.visibility_max.max(visibility);
            p.traced = true;
        }
    }
}

/// δ_ij = max_c B_j0,c ⌈ρ_i,c⌉ ΔFA (watts).
pub fn link_error(emitter_radiosity: Rgb, receiver_reflectance_max: Rgb, gap: f64) -> f64 {
    (0..3)
        .map(|c| {
            f64::from(emitter_radiosity.0[c].max(0.0))
                * f64::from(receiver_reflectance_max.0[c])
                * gap
        })
        .fold(0.0, f64::max)
}

/// The self-transfer bounds (⌊F_ii⌋, ⌈F_ii⌉) of a cluster of area A, normal area A_n and
/// box surface area S_box (DESIGN §3): (max(0, 1 − S_box/A), 1 − A_n/A).
pub fn self_transfer_bounds(area: f64, normal_area: f64, box_surface_area: f64) -> (f64, f64) {
    if area.is_nan() || area <= 0.0 {
        return (0.0, 0.0);
    }
    let upper = (1.0 - normal_area / area).clamp(0.0, 1.0);
    let lower = (1.0 - box_surface_area / area).clamp(0.0, upper);
    (lower, upper)
}

/// The report's lower bound ⌊F_ii⌋ = 1 − Σ_k (D⁺_k + D⁻_k)/A (§3.3.3), always ≤ 0; kept for
/// `--self-transfer upper` (the report's choices) so its cost can be measured.
pub fn report_self_transfer_lower(area: f64, sample_sum: f64) -> f64 {
    if area > 0.0 {
        1.0 - sample_sum / area
    } else {
        0.0
    }
}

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
    /// The control points, filled during the coupling.
    pub points: &'a ControlPoints,
    /// The coupling K (row-major α·N_b + β).
    pub coupling: &'a [DVec3],
    /// N_b.
    pub radiosity_count: usize,
    /// A_i n_i, the receiver's area times its cluster normal.
    pub receiver_area_normal: DVec3,
    /// B_j0, the emitter's (unshot) constant radiosity coefficient.
    pub emitter_radiosity: Rgb,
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
    /// True when the element has children already (see the module documentation).
    pub internal: bool,
}

/// A refinement rule.
pub trait Oracle: Sync {
    /// Decides a link.
    fn link(&self, link: &Link<'_>) -> Verdict;
    /// Decides whether an element's self-transfer needs its children's links
    /// ([`Decision::RefineReceiver`]) or is accepted.
    fn self_link(&self, element: &SelfLink) -> Verdict;
}

/// The report's rule with DESIGN §3's corrections (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BfaOracle {
    /// The error threshold in watts: `link_error` × the largest power an object emits.
    pub threshold: f64,
    /// Use the report's lower self-transfer bound 1 − ΣD/A instead of max(0, 1 − S_box/A).
    pub report_self_bound: bool,
}

impl BfaOracle {
    /// Picks the side to refine for an error above the threshold.
    fn choose(&self, link: &Link<'_>) -> (Decision, bool) {
        let w = link.direction;
        let spread_i = link.receiver.bounds.relative_spread(w);
        let spread_j = link.emitter.bounds.relative_spread(-w);
        let prefer_emitter = if (spread_j - spread_i).abs() <= 1e-9 * spread_i.max(spread_j) {
            link.emitter.area > link.receiver.area
        } else {
            spread_j > spread_i
        };
        let (first, second) = if prefer_emitter {
            (
                (Decision::RefineEmitter, link.emitter.refinable),
                (Decision::RefineReceiver, link.receiver.refinable),
            )
        } else {
            (
                (Decision::RefineReceiver, link.receiver.refinable),
                (Decision::RefineEmitter, link.emitter.refinable),
            )
        };
        if first.1 {
            (first.0, false)
        } else if second.1 {
            (second.0, false)
        } else {
            (Decision::Accept, true)
        }
    }
}

impl Oracle for BfaOracle {
    fn link(&self, link: &Link<'_>) -> Verdict {
        let gap = link.points.transfer_gap(
            link.coupling,
            link.radiosity_count,
            link.receiver_area_normal,
        );
        let error = link_error(link.emitter_radiosity, link.receiver_reflectance_max, gap);
        // A NaN error (it cannot arise from finite input) is accepted, never refined forever.
        if error.is_nan() || error <= self.threshold {
            return Verdict {
                decision: Decision::Accept,
                error,
                at_floor: false,
            };
        }
        let (decision, at_floor) = self.choose(link);
        Verdict {
            decision,
            error,
            at_floor,
        }
    }

    fn self_link(&self, s: &SelfLink) -> Verdict {
        let (lower, upper) = self_transfer_bounds(s.area, s.normal_area, s.box_surface_area);
        let lower = if self.report_self_bound {
            report_self_transfer_lower(s.area, s.sample_sum)
        } else {
            lower
        };
        let spread = if s.internal {
            upper
        } else {
            (upper - lower).max(0.0)
        };
        let error = link_error(s.radiosity, s.reflectance_max, spread * s.area);
        let refine = error > self.threshold;
        Verdict {
            decision: if refine && s.refinable {
                Decision::RefineReceiver
            } else {
                Decision::Accept
            },
            error,
            at_floor: refine && !s.refinable,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn planar(area: f64, normal: DVec3) -> AreaBounds {
        AreaBounds::Planar { area, normal }
    }

    #[test]
    fn self_bounds_follow_design() {
        // A planar cluster: no self-transfer.
        assert_eq!(self_transfer_bounds(1.0, 1.0, 2.0), (0.0, 0.0));
        // A closed cube (inward): A_n = 0, S_box = A → ⌈F⌉ = 1, ⌊F⌋ = 0.
        assert_eq!(self_transfer_bounds(6.0, 0.0, 6.0), (0.0, 1.0));
        // The report's lower bound is ≤ 0 for a planar square along its box axes.
        assert!(report_self_transfer_lower(1.0, 1.0) <= 0.0);
    }

    #[test]
    fn control_points_bracket_the_point_kernel() {
        // Two parallel unit squares 1 apart; one control point under the emitter's centre.
        let up = DVec3::Z;
        let mut cp = ControlPoints::new(planar(1.0, up), planar(1.0, -up));
        cp.receiver_node(DVec3::ZERO, &[1.0]);
        cp.emitter_node(DVec3::new(0.0, 0.0, 1.0), 1.0, true);
        cp.emitter_node(DVec3::new(0.5, 0.5, 1.0), 1.0, true);
        let p = cp.points()[0];
        assert!((p.upper_bound() - 1.0 / PI).abs() < 1e-12);
        // At the corner: cos³/π · ... = (1/1.5)² / (π 1.5).
        let corner = (1.0 / 1.5f64.sqrt()).powi(2) / (PI * 1.5);
        assert!((p.lower_bound() - corner).abs() < 1e-12, "{}", p.lower);
        // FA' between the bounds gives a gap below the spread.
        let k = [DVec3::new(0.0, 0.0, 0.2)];
        let gap = cp.transfer_gap(&k, 1, DVec3::Z);
        assert!((gap - (0.2 - corner).max(1.0 / PI - 0.2)).abs() < 1e-12);
    }

    #[test]
    fn decision_prefers_the_larger_planar_element_and_respects_floors() {
        let o = BfaOracle {
            threshold: 1e-3,
            report_self_bound: false,
        };
        let mut cp = ControlPoints::new(planar(1.0, DVec3::Z), planar(4.0, -DVec3::Z));
        cp.receiver_node(DVec3::ZERO, &[1.0]);
        cp.emitter_node(DVec3::new(0.0, 0.0, 1.0), 1.0, true);
        let k = [DVec3::ZERO];
        let side = |area, refinable, n| LinkSide {
            bounds: planar(area, n),
            area,
            refinable,
        };
        let mut link = Link {
            receiver: side(1.0, true, DVec3::Z),
            emitter: side(4.0, true, -DVec3::Z),
            direction: DVec3::Z,
            points: &cp,
            coupling: &k,
            radiosity_count: 1,
            receiver_area_normal: DVec3::Z,
            emitter_radiosity: Rgb([1.0; 3]),
            receiver_reflectance_max: Rgb([0.5; 3]),
        };
        assert_eq!(o.link(&link).decision, Decision::RefineEmitter);
        link.emitter.refinable = false;
        assert_eq!(o.link(&link).decision, Decision::RefineReceiver);
        link.receiver.refinable = false;
        let v = o.link(&link);
        assert_eq!(v.decision, Decision::Accept);
        assert!(v.at_floor);
        // No unshot radiosity: no error.
        link.emitter_radiosity = Rgb::ZERO;
        assert_eq!(o.link(&link).error, 0.0);
    }
}
