//! The cubature nodes of the part of a receiver cell in front of a planar emitter's plane
//! (`docs/MATH.md` "Receivers cut by the emitter's plane"): behind the plane the coupling's
//! integrand vanishes (the emitter's cosine), so a rule over the whole cell spends nodes on
//! nothing and integrates a kink; the front part is cut into quadrilaterals, which take the
//! rectangle rule through their bilinear map, and at most one triangle.

use super::cubature::{MAX_ORDER, Node, RectangleRule, TriangleRule};
use super::element::ElementShape;
use crate::basis::{Affine2, Domain};
use glam::DVec3;
use std::sync::OnceLock;

/// A point of an element's domain and its share of the element's area.
pub(crate) type DomainNode = ([f64; 2], f64);

/// The rules of one order for a cell and for the pieces of a cut cell.
pub(crate) struct CellRules {
    /// The element domain's own rule.
    base: Vec<Node>,
    /// The rectangle rule, for quadrilateral pieces.
    square: Vec<Node>,
    /// The triangle rule of matching degree, for a triangular piece.
    triangle: Vec<Node>,
    domain: Domain,
}

impl CellRules {
    /// The rules of `order` points per axis (clamped to 1..=[`MAX_ORDER`]) for elements on
    /// `domain`, made once per process: every coupling asks for them.
    pub(crate) fn of(domain: Domain, order: usize) -> &'static CellRules {
        static RULES: OnceLock<Vec<CellRules>> = OnceLock::new();
        let all = RULES.get_or_init(|| {
            (1..=MAX_ORDER)
                .flat_map(|o| [Domain::Rectangle, Domain::Triangle].map(|d| CellRules::new(d, o)))
                .collect()
        });
        let order = order.clamp(1, MAX_ORDER);
        &all[2 * (order - 1) + usize::from(domain == Domain::Triangle)]
    }

    fn new(domain: Domain, order: usize) -> CellRules {
        let square = RectangleRule::new(order).nodes().to_vec();
        let triangle = TriangleRule::matching_order(order).nodes().to_vec();
        let base = match domain {
            Domain::Rectangle => square.clone(),
            Domain::Triangle => triangle.clone(),
        };
        CellRules {
            base,
            square,
            triangle,
            domain,
        }
    }

    /// Appends to `out` the nodes of one cell of `shape`'s domain (the affine image `cell`
    /// of the whole domain): those of the part in front of `plane` (a point and a normal)
    /// when the plane cuts the cell by more than `tolerance`, else the domain rule mapped
    /// onto the cell.
    pub(crate) fn cell_nodes(
        &self,
        shape: &ElementShape,
        cell: &Affine2,
        plane: Option<(DVec3, DVec3)>,
        tolerance: f64,
        out: &mut Vec<DomainNode>,
    ) {
        let (corners, domain_area): (&[[f64; 2]], f64) = match self.domain {
            Domain::Rectangle => (&[[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]], 4.0),
            Domain::Triangle => (&[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], 0.5),
        };
        let cut = plane.is_some_and(|(o, n)| {
            let corners: Vec<[f64; 2]> = corners.iter().map(|&p| cell.apply(p)).collect();
            front_nodes(
                &corners,
                |p| (shape.world(p) - o).dot(n),
                tolerance,
                domain_area,
                (&self.square, &self.triangle),
                out,
            )
        });
        if !cut {
            let ratio = cell.area_ratio();
            out.extend(
                self.base
                    .iter()
                    .map(|n| (cell.apply([n.a, n.b]), n.w * ratio)),
            );
        }
    }
}

/// Appends to `out` the nodes of the part of a convex cell (its corners in the receiver's
/// domain coordinates, in order around it) where the affine `height` is positive, and
/// returns true; returns false, appending nothing, unless the corners lie on both sides of
/// the plane by more than `tolerance`. `domain_area` is the area of the whole domain in its
/// own coordinates; `square` and `triangle` are rules on [−1, 1]² and the unit triangle
/// whose weights sum to 1.
fn front_nodes(
    corners: &[[f64; 2]],
    height: impl Fn([f64; 2]) -> f64,
    tolerance: f64,
    domain_area: f64,
    (square, triangle): (&[Node], &[Node]),
    out: &mut Vec<DomainNode>,
) -> bool {
    let heights: Vec<f64> = corners.iter().map(|&p| height(p)).collect();
    if !crosses(&heights, tolerance) {
        return false;
    }
    // Sutherland–Hodgman against h > 0: h is affine, so the cut is a line of the domain.
    let k = corners.len();
    let mut front = Vec::with_capacity(k + 1);
    for i in 0..k {
        let (a, b) = (corners[i], corners[(i + 1) % k]);
        let (ha, hb) = (heights[i], heights[(i + 1) % k]);
        if ha > 0.0 {
            front.push(a);
        }
        if (ha > 0.0) != (hb > 0.0) {
            let t = ha / (ha - hb);
            front.push([a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t]);
        }
    }
    // A fan of quadrilaterals from the first corner (each convex, as the polygon is), then
    // a triangle when a corner is left over.
    let mut i = 1;
    while i + 2 < front.len() {
        quadrilateral(
            [front[0], front[i], front[i + 1], front[i + 2]],
            square,
            domain_area,
            out,
        );
        i += 2;
    }
    if i + 1 < front.len() {
        let (a, b, c) = (front[0], front[i], front[i + 1]);
        let (u, v) = ([b[0] - a[0], b[1] - a[1]], [c[0] - a[0], c[1] - a[1]]);
        // The unit triangle's area is 1/2.
        let share = 0.5 * cross(u, v).abs() / domain_area;
        out.extend(triangle.iter().map(|n| {
            (
                [
                    a[0] + u[0] * n.a + v[0] * n.b,
                    a[1] + u[1] * n.a + v[1] * n.b,
                ],
                n.w * share,
            )
        }));
    }
    true
}

/// True when the corner `heights` above a plane lie on both sides of it by more than
/// `tolerance`: the plane cuts the polygon.
pub(crate) fn crosses(heights: &[f64], tolerance: f64) -> bool {
    let (lo, hi) = heights
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &h| {
            (a.min(h), b.max(h))
        });
    lo < -tolerance && hi > tolerance
}

fn cross(u: [f64; 2], v: [f64; 2]) -> f64 {
    u[0] * v[1] - u[1] * v[0]
}

/// The rectangle rule through the bilinear map of [−1, 1]² onto the quadrilateral
/// q0 q1 q2 q3 (corners (−1, −1), (1, −1), (1, 1), (−1, 1)), weighted by its Jacobian.
fn quadrilateral(q: [[f64; 2]; 4], square: &[Node], domain_area: f64, out: &mut Vec<DomainNode>) {
    let d = |a: [f64; 2], b: [f64; 2]| [b[0] - a[0], b[1] - a[1]];
    let (e01, e32, e03, e12) = (d(q[0], q[1]), d(q[3], q[2]), d(q[0], q[3]), d(q[1], q[2]));
    out.extend(square.iter().map(|n| {
        let (s, t) = (n.a, n.b);
        let c = [
            (1.0 - s) * (1.0 - t),
            (1.0 + s) * (1.0 - t),
            (1.0 + s) * (1.0 + t),
            (1.0 - s) * (1.0 + t),
        ];
        let p = [0, 1].map(|k| 0.25 * (0..4).map(|m| c[m] * q[m][k]).sum::<f64>());
        let ds = [0, 1].map(|k| 0.25 * ((1.0 - t) * e01[k] + (1.0 + t) * e32[k]));
        let dt = [0, 1].map(|k| 0.25 * ((1.0 - s) * e03[k] + (1.0 + s) * e12[k]));
        // [−1, 1]² has area 4 and the rule's weights sum to 1.
        (p, n.w * 4.0 * cross(ds, dt).abs() / domain_area)
    }));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::transport::{RectangleRule, TriangleRule};

    /// The nodes' shares sum to the front part's share of the domain, and integrate a
    /// quadratic over it exactly, for cuts leaving a triangle, a quadrilateral and a pentagon
    /// of [−1, 1]²; a cell the plane does not cross gets no nodes.
    #[test]
    fn the_front_nodes_integrate_the_front_part() {
        let square = RectangleRule::new(3);
        let triangle = TriangleRule::matching_order(3);
        let rules = (square.nodes(), triangle.nodes());
        let corners = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];
        // h = a s + b t + c; the front part's area and ∫ s² over it by a fine grid.
        for (a, b, c) in [
            (1.0, 1.0, 1.5),
            (0.0, 1.0, 0.3),
            (1.0, 1.0, -0.5),
            (1.0, 0.3, 0.2),
        ] {
            let mut out = Vec::new();
            let h = |p: [f64; 2]| a * p[0] + b * p[1] + c;
            assert!(front_nodes(&corners, h, 1e-12, 4.0, rules, &mut out));
            let m = 2000;
            let (mut area, mut moment) = (0.0, 0.0);
            for j in 0..m {
                for i in 0..m {
                    let p = [
                        -1.0 + (2 * i + 1) as f64 / m as f64,
                        -1.0 + (2 * j + 1) as f64 / m as f64,
                    ];
                    if h(p) > 0.0 {
                        area += 1.0;
                        moment += p[0] * p[0] + p[0] * p[1];
                    }
                }
            }
            let (area, moment) = (area / (m * m) as f64, moment / (m * m) as f64);
            let share: f64 = out.iter().map(|n| n.1).sum();
            let q: f64 = out
                .iter()
                .map(|(p, w)| w * (p[0] * p[0] + p[0] * p[1]))
                .sum();
            assert!(
                (share - area).abs() < 2e-3,
                "{a} {b} {c}: {share} vs {area}"
            );
            assert!((q - moment).abs() < 2e-3, "{a} {b} {c}: {q} vs {moment}");
            assert!(out.iter().all(|(p, _)| h(*p) > 0.0));
        }
        let mut out = Vec::new();
        assert!(!front_nodes(
            &corners,
            |p| p[0] + 1.0,
            1e-9,
            4.0,
            rules,
            &mut out
        ));
        assert!(!front_nodes(
            &corners,
            |p| p[0] - 1.0,
            1e-9,
            4.0,
            rules,
            &mut out
        ));
        assert!(out.is_empty());
    }
}
