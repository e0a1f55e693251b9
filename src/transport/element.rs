//! Element shapes in world space: the rectangle frame of a cluster element and the triangle
//! of a sub-face element (`docs/MATH.md` "Element frames"), with the maps between their basis
//! domains and world points.

use crate::basis::{Domain, RectFrame, TriangleChild};
use glam::DVec3;

/// How much larger than its surface a domain may be and still count as filled
/// ([`ElementShape::fills`]).
pub const FILL_TOLERANCE: f64 = 1.01;

/// The domain of an element in world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ElementShape {
    /// A cluster element's rectangle (s, t) ∈ [−1, 1]², points mapped by projection.
    Rectangle(RectFrame),
    /// A sub-face element: corners p0, p1, p2 and the affine map
    /// (u, v) ↦ p0 + u (p1 − p0) + v (p2 − p0).
    Triangle([DVec3; 3]),
}

impl ElementShape {
    /// The basis domain.
    pub fn domain(&self) -> Domain {
        match self {
            ElementShape::Rectangle(_) => Domain::Rectangle,
            ElementShape::Triangle(_) => Domain::Triangle,
        }
    }

    /// Domain coordinates of `x` (by projection onto the element's plane).
    pub fn local(&self, x: DVec3) -> [f64; 2] {
        match self {
            ElementShape::Rectangle(f) => f.to_local(x),
            ElementShape::Triangle(c) => barycentric(c, x),
        }
    }

    /// The corners of the domain in world space (a triangle's first corner repeated as the
    /// fourth).
    pub fn corners(&self) -> [DVec3; 4] {
        match self {
            ElementShape::Rectangle(f) => {
                [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]].map(|p| f.to_world(p))
            }
            ElementShape::Triangle([a, b, c]) => [*a, *b, *c, *a],
        }
    }

    /// The point of the domain closest to `x` (a rectangle's by clamping the projection
    /// of x to [−1, 1]², a triangle's exactly).
    pub fn closest_point(&self, x: DVec3) -> DVec3 {
        match self {
            ElementShape::Rectangle(f) => {
                let [s, t] = f.to_local(x);
                f.to_world([s.clamp(-1.0, 1.0), t.clamp(-1.0, 1.0)])
            }
            ElementShape::Triangle([a, b, c]) => {
                crate::visibility::closest_point_on_triangle(x, *a, *b, *c).0
            }
        }
    }

    /// True when a surface of `area` inside the domain covers it to within 1%: always for a
    /// triangle; for a rectangle when its area is at most 1.01 × `area` (a planar cluster
    /// whose outline is its rectangle, so that its cubature nodes lie on its faces and
    /// Lambert's polygon formula integrates it).
    pub fn fills(&self, area: f64) -> bool {
        match self {
            ElementShape::Rectangle(f) => f.area() <= FILL_TOLERANCE * area,
            ElementShape::Triangle(_) => true,
        }
    }

    /// The ball about the mean of the domain's corners that holds the domain: its centre and
    /// radius.
    pub fn ball(&self) -> (DVec3, f64) {
        let corners: &[[f64; 2]] = match self.domain() {
            Domain::Rectangle => &[[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]],
            Domain::Triangle => &[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
        };
        let pts = corners.iter().map(|&p| self.world(p));
        let c = pts.clone().fold(DVec3::ZERO, |a, p| a + p) / corners.len() as f64;
        let r = pts.map(|p| (p - c).length()).fold(0.0, f64::max);
        (c, r)
    }

    /// The unit normal: a rectangle's x × y, a triangle's (p1 − p0) × (p2 − p0) normalised
    /// (zero for a degenerate triangle); an element's `frame_normal`.
    pub fn normal(&self) -> DVec3 {
        match self {
            ElementShape::Rectangle(f) => f.normal(),
            ElementShape::Triangle([a, b, c]) => (*b - *a).cross(*c - *a).normalize_or_zero(),
        }
    }

    /// The world point at domain coordinates `p`.
    pub fn world(&self, p: [f64; 2]) -> DVec3 {
        match self {
            ElementShape::Rectangle(f) => f.to_world(p),
            ElementShape::Triangle([p0, p1, p2]) => *p0 + (*p1 - *p0) * p[0] + (*p2 - *p0) * p[1],
        }
    }
}

/// (u, v) of the projection of `x` onto the triangle's plane, in the affine map
/// p0 + u (p1 − p0) + v (p2 − p0) (least squares: exact for points in the plane).
pub fn barycentric(c: &[DVec3; 3], x: DVec3) -> [f64; 2] {
    let e1 = c[1] - c[0];
    let e2 = c[2] - c[0];
    let d = x - c[0];
    let (a, b, cc) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
    let det = a * cc - b * b;
    if det.abs() <= f64::MIN_POSITIVE {
        return [0.0, 0.0];
    }
    let (r1, r2) = (d.dot(e1), d.dot(e2));
    [(cc * r1 - b * r2) / det, (a * r2 - b * r1) / det]
}

/// The four children of 4-way midpoint subdivision in the corner order of `docs/MATH.md`
/// "Element frames" ([`TriangleChild::ALL`]): each child's affine map has a diagonal linear
/// part in the parent's (u, v).
pub fn triangle_children(c: &[DVec3; 3]) -> [[DVec3; 3]; 4] {
    let at = |[u, v]: [f64; 2]| c[0] + (c[1] - c[0]) * u + (c[2] - c[0]) * v;
    TriangleChild::ALL.map(|child| child.corners().map(at))
}
