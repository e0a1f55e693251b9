//! [`BfaOracle`], the report's refinement rule (§3.3.2–§3.3.3) with the corrections derived
//! in `docs/MATH.md` "Oracle" and "Self-transfer bounds".
//!
//! **Link error.** The control points are the receiver's cubature nodes x_p and the emitter
//! points y_q the coupling's own nodes ([`LinkSamples`]); per control point
//!
//! ⌈FA(x)⌉ = max_y τ(x, y) ⌈A_i(r̂)⌉ ⌈A_j(−r̂)⌉ / (π |r|²),
//! ⌊FA(x)⌋ = min_y τ(x, y) ⌊A_i(r̂)⌋ ⌊A_j(−r̂)⌋ / (π |r|²),   r = y − x,
//!
//! with the raw bounds (3.2)/(3.3) of both elements. The upper bound also takes the
//! emitter's point closest to x and its corners, unoccluded up to the largest visibility a
//! traced pair of x saw (the nodes alone miss the 1/r² peak at a contact edge). The value
//! the element basis represents is FA′(x) = (A_i n_i) · Σ_α K_{iα;j0} Φ_α(x); the gap
//! ΔFA = max_p max(|FA′ − ⌈FA⌉|, |FA′ − ⌊FA⌋|) is turned into watts by
//! δ_ij = max_c B_j0,c ⌈ρ_i,c⌉ ΔFA. With [`BfaOracle::emitter_variation`] the error adds
//! δ_var = max_c S_j,c ⌈ρ_i,c⌉ max_p ⌈FA(x_p)⌉, S_j half the range of B_0 over the emitter's
//! leaves ([`Link::emitter_radiosity_spread`]), and an emitter larger than its receiver is
//! refined when δ_var alone passes the threshold.
//!
//! **Unfilled near emitters.** A planar cluster emitter whose rectangle is larger than its
//! surface ([`ElementShape::fills`] false) has cubature nodes off its faces and no polygon
//! formula, so near a receiver node ([`is_near`] its domain's ball) its coupling is biased, with one sign on every such link (measured: a closed box of one
//! mesh creates light), which no threshold on each link bounds: with
//! [`BfaOracle::refine_unfilled_near`] a link the rule above would accept is refined on the
//! emitter side instead, while the emitter can be refined and sends light.
//!
//! **Self-transfer.** ⌈F_ii⌉ = 1 − A_n/A and ⌊F_ii⌋ = max(0, 1 − S_box/A);
//! δ_ii = B_i0 ⌈ρ_i⌉ (⌈F_ii⌉ − ⌊F_ii⌋) A for a leaf, and the whole δ_ii = B_i0 ⌈ρ_i⌉ ⌈F_ii⌉ A
//! for an element with children, which never accepts its self-link while its F_ii estimate
//! ([`SelfLink::self_transfer`]) passes 10⁻⁶
//! (accepting would drop their exchange; the report's rule, [`BfaOracle::report_self_bound`],
//! accepts below the threshold).
//!
//! **Decision.** Above the threshold, refine the side whose relative projected-area spread
//! (⌈A⌉ − ⌊A⌋)/Â in the transfer direction is larger (the larger element on a tie); a side
//! at a floor is not refined and the other is tried; when neither can be, accept and count.

use super::AreaBounds;
#[cfg(doc)]
use super::LinkSamples;
use super::samples::EmitterSample;
use super::{Decision, Link, Oracle, Recheck, SelfLink, Verdict};
use crate::rgb::Rgb;
use crate::transport::{ElementShape, is_near};
use glam::DVec3;
use std::f64::consts::PI;

/// The F_ii estimate below which an element with children sees nothing of itself (the
/// planar-cluster test's tolerance, `docs/MATH.md` "Clusters as emitters and receivers").
const INTERNAL_SELF_MIN: f64 = 1e-6;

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
/// box surface area S_box: (max(0, 1 − S_box/A), 1 − A_n/A).
pub fn self_transfer_bounds(area: f64, normal_area: f64, box_surface_area: f64) -> (f64, f64) {
    if area.is_nan() || area <= 0.0 {
        return (0.0, 0.0);
    }
    let upper = (1.0 - normal_area / area).clamp(0.0, 1.0);
    let lower = (1.0 - box_surface_area / area).clamp(0.0, upper);
    (lower, upper)
}

/// The report's lower bound ⌊F_ii⌋ = 1 − Σ_k (D⁺_k + D⁻_k)/A (§3.3.3), always ≤ 0; kept for
/// the report's choices (`self_transfer = upper`) so its cost can be measured.
pub fn report_self_transfer_lower(area: f64, sample_sum: f64) -> f64 {
    if area > 0.0 {
        1.0 - sample_sum / area
    } else {
        0.0
    }
}

/// ⌈FA(x)⌉ and ⌊FA(x)⌋ at one control point x (the receiver node) from the emitter samples
/// seen from it, with the bounds of both sides; the upper bound also takes the emitter's
/// closest point and corners (see the module documentation).
fn control_bounds(link: &Link<'_>, x: DVec3, samples: &[EmitterSample]) -> (f64, f64) {
    let (ri, ej) = (&link.receiver.bounds, &link.emitter.bounds);
    let pair_upper = |y: DVec3| {
        let r = y - x;
        let d2 = r.length_squared();
        if d2 <= 0.0 {
            return 0.0;
        }
        let w = r / d2.sqrt();
        ri.upper(w) * ej.upper(-w) / (PI * d2)
    };
    let shape = link.emitter_shape;
    let closest = shape
        .corners()
        .into_iter()
        .chain([shape.closest_point(x)])
        .map(pair_upper)
        .fold(0.0, f64::max);
    let (mut upper, mut lower) = (0.0f64, f64::INFINITY);
    let (mut visibility_max, mut traced) = (0.0f64, false);
    for s in samples {
        let r = s.y - x;
        let d2 = r.length_squared();
        if d2 <= 0.0 {
            continue;
        }
        let w = r / d2.sqrt();
        let scale = s.visibility / (PI * d2);
        upper = upper.max(scale * ri.upper(w) * ej.upper(-w));
        lower = lower.min(scale * ri.lower(w) * ej.lower(-w));
        if s.traced {
            visibility_max = visibility_max.max(s.visibility);
            traced = true;
        }
    }
    let v = if traced { visibility_max } else { 1.0 };
    let upper = upper.max(closest * v);
    let lower = if lower.is_finite() { lower } else { 0.0 };
    (upper, lower)
}

/// ΔFA = max_p max(|FA′(x_p) − ⌈FA(x_p)⌉|, |FA′(x_p) − ⌊FA(x_p)⌋|) over the link's
/// control points, FA′(x) = (A_i n_i) · Σ_α K_{iα;j0} Φ_α(x).
fn transfer_gap(link: &Link<'_>) -> (f64, f64) {
    let mut gap = 0.0f64;
    let mut fa_max = 0.0f64;
    for (node, samples) in link.samples.receivers() {
        let (upper, lower) = control_bounds(link, node.x, samples);
        fa_max = fa_max.max(upper);
        let mut e = DVec3::ZERO;
        for (alpha, phi) in node.phi[..node.count].iter().enumerate() {
            if let Some(v) = link.coupling.get(alpha * link.radiosity_count) {
                e += *v * *phi;
            }
        }
        let fa = link.receiver_area_normal.dot(e);
        gap = gap.max((fa - upper).abs()).max((fa - lower).abs());
    }
    (gap, fa_max)
}

/// True when the link's emitter is a planar cluster that does not fill its rectangle and a
/// receiver node is near its domain's ball ([`is_near`]): its coupling's nodes lie off its
/// faces where the kernel varies most (see the module documentation).
fn unfilled_near(link: &Link<'_>) -> bool {
    let planar_cluster = matches!(link.emitter.bounds, AreaBounds::Planar { .. })
        && matches!(link.emitter_shape, ElementShape::Rectangle(_));
    if !planar_cluster || link.emitter_shape.fills(link.emitter.area) {
        return false;
    }
    let ball = link.emitter_shape.ball();
    link.samples
        .receivers()
        .any(|(node, _)| is_near(ball, node.x))
}

/// The report's rule with the corrections of `docs/MATH.md` "Oracle" (see the module
/// documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BfaOracle {
    /// The error threshold in watts: `link_error` × the largest power an object emits.
    pub threshold: f64,
    /// The report's self-transfer rule: its lower bound 1 − ΣD/A instead of
    /// max(0, 1 − S_box/A), and an element with children accepting its self-link below the
    /// threshold.
    pub report_self_bound: bool,
    /// Add the emitter's radiosity variation to the error (see the module documentation).
    pub emitter_variation: bool,
    /// Take a near link from a planar cluster that does not fill its rectangle as unbounded
    /// and refine its emitter (see the module documentation; the report accepts it by its
    /// node bounds).
    pub refine_unfilled_near: bool,
}

impl BfaOracle {
    /// Picks the side to refine for an error above the threshold.
    fn choose(&self, link: &Link<'_>) -> (Decision, bool) {
        let w = link.direction;
        let spread_i = link.receiver.bounds.relative_spread(w);
        let spread_j = link.emitter.bounds.relative_spread(-w);
        // Equal spreads (two planar elements) refine the larger element; areas equal to
        // rounding (a regular grid) refine the receiver, whatever the rounding says.
        let prefer_emitter = if (spread_j - spread_i).abs() <= 1e-9 * spread_i.max(spread_j) {
            link.emitter.area > link.receiver.area * (1.0 + 1e-6)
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
        let (gap, fa_max) = transfer_gap(link);
        let reach = if self.emitter_variation { fa_max } else { 0.0 };
        let variation = link_error(
            link.emitter_radiosity_spread,
            link.receiver_reflectance_max,
            reach,
        );
        let error =
            link_error(link.emitter_radiosity, link.receiver_reflectance_max, gap) + variation;
        // A NaN error (it cannot arise from finite input) is accepted, never refined forever.
        if error.is_nan() || error <= self.threshold {
            // An unfilled near emitter's couplings share one sign of error, which no threshold
            // on each bounds: it is refined while it can be and sends light.
            let unbounded = self.refine_unfilled_near
                && link.emitter.refinable
                && link.emitter_radiosity.0.iter().any(|b| *b > 0.0)
                && unfilled_near(link);
            return Verdict {
                decision: if unbounded {
                    Decision::RefineEmitter
                } else {
                    Decision::Accept
                },
                error,
                at_floor: false,
                gap,
                reach,
            };
        }
        // An emitter larger than its receiver whose mean alone is too wrong is refined; a
        // smaller one is not (a large receiver then under-resolves the small emitter's near
        // field: measured, the furnace lost 2.3% of its energy).
        let (decision, at_floor) = if variation > self.threshold
            && link.emitter.refinable
            && link.emitter.area > link.receiver.area
        {
            (Decision::RefineEmitter, false)
        } else {
            self.choose(link)
        };
        Verdict {
            decision,
            error,
            at_floor,
            gap,
            reach,
        }
    }

    fn recheck(&self, r: &Recheck) -> bool {
        link_error(r.emitter_radiosity, r.receiver_reflectance_max, r.gap)
            + link_error(
                r.emitter_radiosity_spread,
                r.receiver_reflectance_max,
                r.reach,
            )
            > self.threshold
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
        // An element with children that may see itself carries its exchange through their
        // links: accepting would drop it, whatever δ_ii says (the report's rule accepts).
        let carries = s.internal && !self.report_self_bound && s.self_transfer > INTERNAL_SELF_MIN;
        let refine = carries || error > self.threshold;
        Verdict {
            decision: if refine && s.refinable {
                Decision::RefineReceiver
            } else {
                Decision::Accept
            },
            error,
            at_floor: refine && !s.refinable,
            gap: 0.0,
            reach: 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::basis::RectFrame;
    use crate::oracle::{AreaBounds, LinkSamples, LinkSide};
    use crate::transport::{ElementShape, PairObserver};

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

    /// An element with children that sees itself (its F_ii estimate) never accepts its
    /// self-link (their exchange would be dropped), however small δ_ii; the report's rule and
    /// a leaf accept it.
    #[test]
    fn internal_self_link_is_carried_by_the_children() {
        let oracle = |report| BfaOracle {
            refine_unfilled_near: true,
            threshold: 1.0,
            report_self_bound: report,
            emitter_variation: true,
        };
        // A shallow cap: F = ⌈F⌉ = 10⁻³, δ_ii = 10⁻³ W, far under the threshold.
        let cap = |internal, normal_area: f64| SelfLink {
            area: 1.0,
            normal_area,
            box_surface_area: 2.1,
            sample_sum: 1.1,
            radiosity: Rgb([1.0; 3]),
            reflectance_max: Rgb([1.0; 3]),
            refinable: true,
            internal,
            self_transfer: 1.0 - normal_area,
        };
        let decide = |o: &BfaOracle, s| o.self_link(&s).decision;
        assert_eq!(
            decide(&oracle(false), cap(true, 0.999)),
            Decision::RefineReceiver
        );
        assert_eq!(decide(&oracle(false), cap(false, 0.999)), Decision::Accept);
        assert_eq!(decide(&oracle(true), cap(true, 0.999)), Decision::Accept);
        // A planar element with children sees nothing of itself, nor a convex one.
        assert_eq!(decide(&oracle(false), cap(true, 1.0)), Decision::Accept);
        let convex = SelfLink {
            self_transfer: 0.0,
            ..cap(true, 0.999)
        };
        assert_eq!(decide(&oracle(false), convex), Decision::Accept);
    }

    /// A square emitter of side `side` centred at (0, 0, 1), facing down.
    fn square(side: f64) -> ElementShape {
        let h = 0.5 * side;
        ElementShape::Rectangle(
            RectFrame::new(DVec3::new(-h, -h, 1.0), DVec3::X, DVec3::Y, [h, h]).unwrap(),
        )
    }

    fn link<'a>(samples: &'a LinkSamples, coupling: &'a [DVec3], emitter_area: f64) -> Link<'a> {
        let side = |area: f64, n| LinkSide {
            bounds: planar(area, n),
            area,
            refinable: true,
        };
        Link {
            receiver: side(1.0, DVec3::Z),
            emitter: side(emitter_area, -DVec3::Z),
            direction: DVec3::Z,
            samples,
            emitter_shape: square(emitter_area.sqrt()),
            coupling,
            radiosity_count: 1,
            receiver_area_normal: DVec3::Z,
            emitter_radiosity: Rgb([1.0; 3]),
            emitter_radiosity_spread: Rgb([0.0; 3]),
            receiver_reflectance_max: Rgb([0.5; 3]),
        }
    }

    #[test]
    fn control_points_bracket_the_point_kernel() {
        // Two parallel unit squares 1 apart; one control point under the emitter's centre.
        let mut samples = LinkSamples::default();
        samples.receiver_node(DVec3::ZERO, 1.0, &[1.0]);
        samples.emitter_node(DVec3::new(0.0, 0.0, 1.0), 1.0, 1.0, 1.0, true);
        samples.emitter_node(DVec3::new(0.5, 0.5, 1.0), 1.0, 1.0, 1.0, true);
        let k = [DVec3::new(0.0, 0.0, 0.2)];
        let l = link(&samples, &k, 1.0);
        let (node, s) = samples.receivers().next().unwrap();
        let (upper, lower) = control_bounds(&l, node.x, s);
        assert!((upper - 1.0 / PI).abs() < 1e-12);
        // At the corner: cos³/π · ... = (1/1.5)² / (π 1.5).
        let corner = (1.0 / 1.5f64.sqrt()).powi(2) / (PI * 1.5);
        assert!((lower - corner).abs() < 1e-12, "{lower}");
        // FA' between the bounds gives a gap below the spread.
        let (gap, reach) = transfer_gap(&l);
        assert!((gap - (0.2 - corner).max(1.0 / PI - 0.2)).abs() < 1e-12);
        // The reach is the largest upper bound over the control points.
        assert!((reach - upper).abs() < 1e-12);
    }

    /// A link whose coupling matches its bounds (gap 0) is accepted by the report's rule; an
    /// emitter (four times the receiver's area) whose leaves spread by ±1 W/m² refines the
    /// emitter instead (the receiver when the emitter is at a floor or no larger than it).
    #[test]
    fn the_emitter_variation_refines_the_emitter() {
        let mut samples = LinkSamples::default();
        samples.receiver_node(DVec3::ZERO, 1.0, &[1.0]);
        samples.emitter_node(DVec3::new(0.0, 0.0, 1.0), 1.0, 1.0, 1.0, true);
        let k = [DVec3::new(0.0, 0.0, 4.0 / PI)];
        let mut l = link(&samples, &k, 4.0);
        l.emitter_radiosity_spread = Rgb([1.0; 3]);
        let (report, bounded) = [false, true]
            .map(|emitter_variation| BfaOracle {
                threshold: 1e-3,
                report_self_bound: false,
                emitter_variation,
                refine_unfilled_near: true,
            })
            .into();
        let v = report.link(&l);
        assert_eq!((v.decision, v.reach), (Decision::Accept, 0.0));
        let v = bounded.link(&l);
        assert_eq!(v.decision, Decision::RefineEmitter);
        assert!((v.error - 2.0 / PI).abs() < 1e-9, "{}", v.error);
        l.emitter.refinable = false;
        assert_eq!(bounded.link(&l).decision, Decision::RefineReceiver);
        l.emitter.refinable = true;
        l.emitter.area = l.receiver.area;
        assert_eq!(bounded.link(&l).decision, Decision::RefineReceiver);
    }

    /// A link the error rule accepts (the threshold above any error) from a planar cluster
    /// whose 4 m² rectangle holds 1 m² of faces, a receiver node 1 m from it, is refined on
    /// the emitter side; the same link from a cluster that fills its rectangle, from a far
    /// one, at the emitter's floor, without light, and under the report's rule is accepted.
    #[test]
    fn an_unfilled_near_emitter_is_refined() {
        let oracle = |refine_unfilled_near| BfaOracle {
            threshold: 1e9,
            report_self_bound: false,
            emitter_variation: true,
            refine_unfilled_near,
        };
        let decide = |o: &BfaOracle, l: &Link<'_>| o.link(l).decision;
        let at = |z: f64| {
            let mut samples = LinkSamples::default();
            samples.receiver_node(DVec3::new(0.0, 0.0, z), 1.0, &[1.0]);
            samples.emitter_node(DVec3::new(0.0, 0.0, 1.0), 1.0, 1.0, 1.0, true);
            samples
        };
        let (near, far) = (at(0.0), at(-20.0));
        let k = [DVec3::new(0.0, 0.0, 4.0 / PI)];
        let mut l = link(&near, &k, 4.0);
        assert_eq!(decide(&oracle(true), &l), Decision::Accept);
        l.emitter.area = 1.0;
        assert_eq!(decide(&oracle(true), &l), Decision::RefineEmitter);
        assert_eq!(decide(&oracle(false), &l), Decision::Accept);
        l.emitter.refinable = false;
        assert_eq!(decide(&oracle(true), &l), Decision::Accept);
        l.emitter.refinable = true;
        l.emitter_radiosity = Rgb::ZERO;
        assert_eq!(decide(&oracle(true), &l), Decision::Accept);
        let mut l = link(&far, &k, 4.0);
        l.emitter.area = 1.0;
        assert_eq!(decide(&oracle(true), &l), Decision::Accept);
    }

    #[test]
    fn decision_prefers_the_larger_planar_element_and_respects_floors() {
        let o = BfaOracle {
            threshold: 1e-3,
            report_self_bound: false,
            emitter_variation: true,
            refine_unfilled_near: true,
        };
        let mut samples = LinkSamples::default();
        samples.receiver_node(DVec3::ZERO, 1.0, &[1.0]);
        samples.emitter_node(DVec3::new(0.0, 0.0, 1.0), 1.0, 1.0, 1.0, true);
        let k = [DVec3::ZERO];
        let mut link = link(&samples, &k, 4.0);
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
