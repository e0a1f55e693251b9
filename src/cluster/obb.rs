//! Oriented boxes of face clusters (report §3.1, Fig. 3.1; `docs/MATH.md` "Element frames"): z
//! along Σ A_k n_k (or the smallest-variance PCA axis), x and y from rotating calipers on
//! the convex hull of the points projected onto the plane ⊥ z, which gives the
//! minimum-area enclosing rectangle (and so, z being fixed, the minimum-volume box).

use glam::{DMat3, DQuat, DVec3, Quat, Vec3};

/// An oriented box: `centre + Σ_k s_k half[k] axes[k]`, s_k ∈ [−1, 1].
///
/// `axes` is right-handed (u0 × u1 = u2), u2 the cluster's z (its average normal). The
/// cluster's *mid-rectangle* frame (the element frame of `docs/MATH.md`) is the rectangle
/// spanned by u0, u1 with half-extents `half[0]`, `half[1]`, centred at
/// [`Obb::frame_origin`]: the box's centre moved along u2 to the height of the cluster's
/// area-weighted centroid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Obb {
    /// The box centre (model space).
    pub centre: Vec3,
    /// The unit axes u0, u1, u2 (u2 = z).
    pub axes: [Vec3; 3],
    /// Half-extents along the axes (≥ 0).
    pub half: Vec3,
    /// Height of the area-weighted centroid above the centre along u2.
    pub mid_offset: f32,
}

impl Obb {
    /// The origin of the mid-rectangle frame: `centre + mid_offset · u2`.
    pub fn frame_origin(&self) -> Vec3 {
        self.centre + self.mid_offset * self.axes[2]
    }

    /// The box's surface area S = 2(ab + bc + ca) with a, b, c its full extents (`docs/MATH.md`
    /// "Self-transfer bounds": ⌊F_ii⌋ = max(0, 1 − S/A)).
    pub fn surface_area(&self) -> f64 {
        let [a, b, c] = (2.0 * self.half.as_dvec3()).to_array();
        2.0 * (a * b + b * c + c * a)
    }

    /// The area of the box's silhouette seen from direction `w` (unit):
    /// Σ_k |u_k·w| · (area of the face ⊥ u_k), the A_box(r̂) of `docs/MATH.md` "Visibility".
    pub fn projected_area(&self, w: DVec3) -> f64 {
        let h = (2.0 * self.half.as_dvec3()).to_array();
        (0..3)
            .map(|k| self.axes[k].as_dvec3().dot(w).abs() * h[(k + 1) % 3] * h[(k + 2) % 3])
            .sum()
    }

    /// The box coordinates (p − centre)·u_k of a point.
    pub fn local(&self, p: Vec3) -> DVec3 {
        let d = p.as_dvec3() - self.centre.as_dvec3();
        DVec3::new(
            d.dot(self.axes[0].as_dvec3()),
            d.dot(self.axes[1].as_dvec3()),
            d.dot(self.axes[2].as_dvec3()),
        )
    }

    /// True when `p` lies in the box grown by `tol` along every axis.
    pub fn contains(&self, p: Vec3, tol: f64) -> bool {
        let l = self.local(p);
        let h = self.half.as_dvec3();
        l.x.abs() <= h.x + tol && l.y.abs() <= h.y + tol && l.z.abs() <= h.z + tol
    }

    /// The length of the box's diagonal.
    pub fn diagonal(&self) -> f64 {
        2.0 * self.half.as_dvec3().length()
    }

    /// The box placed by an instance's similarity x ↦ sRx + t: centre mapped, axes rotated,
    /// extents scaled by s.
    pub fn transformed(&self, sim: &crate::mesh::Similarity) -> Obb {
        let s = sim.scale();
        Obb {
            centre: sim.point(self.centre),
            axes: self.axes.map(|a| sim.direction(a)),
            half: self.half * s,
            mid_offset: self.mid_offset * s,
        }
    }

    /// The eight corners.
    pub fn corners(&self) -> [Vec3; 8] {
        std::array::from_fn(|i| {
            let s = |b: usize| if i >> b & 1 == 1 { 1.0 } else { -1.0 };
            self.centre
                + s(0) * self.half.x * self.axes[0]
                + s(1) * self.half.y * self.axes[1]
                + s(2) * self.half.z * self.axes[2]
        })
    }
}

/// A 2-D point.
pub type P2 = [f64; 2];

fn cross(o: P2, a: P2, b: P2) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

/// The convex hull of `pts` counter-clockwise without collinear points (Andrew's monotone
/// chain, O(n log n)); sorts `pts` in place. One or two points when all coincide or are
/// collinear.
pub fn convex_hull(pts: &mut [P2]) -> Vec<P2> {
    pts.sort_unstable_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let mut h: Vec<P2> = Vec::with_capacity(pts.len().min(64) + 2);
    for &p in pts.iter() {
        while h.len() >= 2 && cross(h[h.len() - 2], h[h.len() - 1], p) <= 0.0 {
            h.pop();
        }
        if h.last() != Some(&p) {
            h.push(p);
        }
    }
    let lower = h.len() + 1;
    for &p in pts.iter().rev().skip(1) {
        while h.len() >= lower && cross(h[h.len() - 2], h[h.len() - 1], p) <= 0.0 {
            h.pop();
        }
        h.push(p);
    }
    if h.len() > 1 {
        h.pop();
    }
    if h.len() == 2 && h[0] == h[1] {
        h.pop();
    }
    h
}

/// The minimum-area enclosing rectangle of a convex polygon (counter-clockwise, as
/// [`convex_hull`] returns): one side lies along a hull edge, so rotating calipers visit
/// every edge once with three monotone pointers, O(h).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect2 {
    /// Unit direction of the rectangle's first side.
    pub u: P2,
    /// Range of the points along `u`.
    pub u_range: [f64; 2],
    /// Range along the perpendicular (−u.y, u.x).
    pub v_range: [f64; 2],
}

impl Rect2 {
    /// Width × height.
    pub fn area(&self) -> f64 {
        (self.u_range[1] - self.u_range[0]) * (self.v_range[1] - self.v_range[0])
    }
}

fn dot(a: P2, b: P2) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// The bounding rectangle of `hull` with first side along the unit direction `u`.
pub fn rect_along(hull: &[P2], u: P2) -> Rect2 {
    let v = [-u[1], u[0]];
    let mut ur = [f64::INFINITY, f64::NEG_INFINITY];
    let mut vr = ur;
    for &p in hull {
        let (a, b) = (dot(p, u), dot(p, v));
        ur = [ur[0].min(a), ur[1].max(a)];
        vr = [vr[0].min(b), vr[1].max(b)];
    }
    Rect2 {
        u,
        u_range: ur,
        v_range: vr,
    }
}

/// Rotating calipers: the minimum-area rectangle enclosing the convex polygon `hull`.
pub fn min_area_rect(hull: &[P2]) -> Rect2 {
    let m = hull.len();
    if m == 0 {
        return Rect2 {
            u: [1.0, 0.0],
            u_range: [0.0; 2],
            v_range: [0.0; 2],
        };
    }
    if m <= 2 {
        let d = if m == 2 {
            [hull[1][0] - hull[0][0], hull[1][1] - hull[0][1]]
        } else {
            [1.0, 0.0]
        };
        let l = dot(d, d).sqrt();
        let u = if l > 0.0 {
            [d[0] / l, d[1] / l]
        } else {
            [1.0, 0.0]
        };
        return rect_along(hull, u);
    }
    let edge = |i: usize| {
        let (a, b) = (hull[i], hull[(i + 1) % m]);
        let d = [b[0] - a[0], b[1] - a[1]];
        let l = dot(d, d).sqrt();
        [d[0] / l, d[1] / l]
    };
    // Pointers to the extreme vertices along u (right), along the inward normal v (far)
    // and along −u (left) for the current edge; each only moves forward.
    let u0 = edge(0);
    let v0 = [-u0[1], u0[0]];
    let arg = |f: &dyn Fn(P2) -> f64, better: fn(f64, f64) -> bool| {
        let mut best = 0;
        for i in 1..m {
            if better(f(hull[i]), f(hull[best])) {
                best = i;
            }
        }
        best
    };
    let mut right = arg(&|p| dot(p, u0), |a, b| a > b);
    let mut far = arg(&|p| dot(p, v0), |a, b| a > b);
    let mut left = arg(&|p| dot(p, u0), |a, b| a < b);
    let mut best: Option<Rect2> = None;
    for i in 0..m {
        let u = edge(i);
        let v = [-u[1], u[0]];
        for _ in 0..m {
            if dot(hull[(right + 1) % m], u) > dot(hull[right], u) {
                right = (right + 1) % m;
            } else {
                break;
            }
        }
        for _ in 0..m {
            if dot(hull[(far + 1) % m], v) > dot(hull[far], v) {
                far = (far + 1) % m;
            } else {
                break;
            }
        }
        for _ in 0..m {
            if dot(hull[(left + 1) % m], u) < dot(hull[left], u) {
                left = (left + 1) % m;
            } else {
                break;
            }
        }
        let base = dot(hull[i], v);
        let r = Rect2 {
            u,
            u_range: [dot(hull[left], u), dot(hull[right], u)],
            v_range: [base, dot(hull[far], v)],
        };
        if best.is_none_or(|b| r.area() < b.area()) {
            best = Some(r);
        }
    }
    // m ≥ 3 so the loop ran at least once.
    best.unwrap_or_else(|| rect_along(hull, u0))
}

/// The tangent axes (t1, t2) of the element frames (`docs/MATH.md` "Element frames") for a unit z: a fixed,
/// deterministic completion to a right-handed basis (t1 × t2 = z).
pub fn tangent_pair(z: DVec3) -> (DVec3, DVec3) {
    let (a, b) = z.any_orthonormal_pair();
    (a, b)
}

/// Fits a box with unit z axis `z` to the points `pts`, measured relative to `origin` (the
/// cluster's area-weighted centroid, which fixes the mid-rectangle's height). `hull_pts`
/// is scratch space, reused between calls. Returns the box and its frame as the quaternion
/// that is stored.
///
/// Two streaming passes over the points and no per-point buffer: the passes are
/// memory-bound, and a buffer the size of the root cluster would cost more in page faults
/// than recomputing the projections.
pub fn fit_box(pts: &[Vec3], z: DVec3, origin: DVec3, hull_pts: &mut Vec<P2>) -> (Obb, Quat) {
    let (t1, t2) = tangent_pair(z);
    let project = |p: Vec3| {
        let d = p.as_dvec3() - origin;
        [d.dot(t1), d.dot(t2)]
    };
    let mut radius2 = 0.0f64;
    let mut zr = [f64::INFINITY, f64::NEG_INFINITY];
    // Akl–Toussaint: the extreme points in the directions +x, +(x+y), +y, (y−x), −x,
    // −(x+y), −y, (x−y) (counter-clockwise) bound an octagon inside the hull; points
    // strictly inside it cannot be hull vertices.
    let mut ext = [f64::NEG_INFINITY; 8];
    let mut oct = [[0.0f64; 2]; 8];
    for &p in pts {
        let d = p.as_dvec3() - origin;
        radius2 = radius2.max(d.length_squared());
        let h = d.dot(z);
        zr = [zr[0].min(h), zr[1].max(h)];
        let q = [d.dot(t1), d.dot(t2)];
        let keys = [
            q[0],
            q[0] + q[1],
            q[1],
            q[1] - q[0],
            -q[0],
            -q[0] - q[1],
            -q[1],
            q[0] - q[1],
        ];
        for k in 0..8 {
            if keys[k] > ext[k] {
                ext[k] = keys[k];
                oct[k] = q;
            }
        }
    }
    let mut poly = oct.to_vec();
    poly.dedup();
    while poly.len() > 1 && poly.first() == poly.last() {
        poly.pop();
    }
    let m = poly.len();
    let inside = |q: P2| m >= 3 && (0..m).all(|i| cross(poly[i], poly[(i + 1) % m], q) > 0.0);
    // Most points fall in an axis-aligned rectangle inside the octagon, which takes four
    // comparisons to test instead of eight cross products. The candidate (between the
    // octagon's side vertices, shrunk by 2%) is used only when its corners are inside the
    // octagon, which by convexity puts all of it inside.
    let (x0, x1) = (
        oct[3][0].max(oct[4][0]).max(oct[5][0]),
        oct[7][0].min(oct[0][0]).min(oct[1][0]),
    );
    let (y0, y1) = (
        oct[5][1].max(oct[6][1]).max(oct[7][1]),
        oct[1][1].min(oct[2][1]).min(oct[3][1]),
    );
    let (cx, cy, hx, hy) = (
        0.5 * (x0 + x1),
        0.5 * (y0 + y1),
        0.49 * (x1 - x0),
        0.49 * (y1 - y0),
    );
    let inner = [cx - hx, cx + hx, cy - hy, cy + hy];
    let use_inner = hx > 0.0
        && hy > 0.0
        && [
            [inner[0], inner[2]],
            [inner[1], inner[2]],
            [inner[1], inner[3]],
            [inner[0], inner[3]],
        ]
        .iter()
        .all(|&c| inside(c));
    let discard = |q: P2| {
        (use_inner && q[0] > inner[0] && q[0] < inner[1] && q[1] > inner[2] && q[1] < inner[3])
            || inside(q)
    };
    hull_pts.clear();
    hull_pts.extend(pts.iter().map(|&p| project(p)).filter(|&q| !discard(q)));
    let hull = convex_hull(hull_pts);
    let rect = min_area_rect(&hull);
    let u0 = (rect.u[0] * t1 + rect.u[1] * t2).normalize();
    let u1 = z.cross(u0);
    // The frame is stored as an f32 quaternion; its axes differ from (u0, u1, z) by ~1e-7
    // rad, which moves a point's coordinates by at most ~1e-7 of the radius: the slack
    // below covers it, so the extents come from the hull and the z range already known,
    // with no third pass over the points.
    let q = DQuat::from_mat3(&DMat3::from_cols(u0, u1, z))
        .as_quat()
        .normalize();
    let axes = frame_axes(q);
    let lo = [rect.u_range[0], rect.v_range[0], zr[0]];
    let hi = [rect.u_range[1], rect.v_range[1], zr[1]];
    let exact = [u0, u1, z];
    let centre64 = origin
        + (0..3)
            .map(|k| 0.5 * (lo[k] + hi[k]) * exact[k])
            .sum::<DVec3>();
    let centre = centre64.as_vec3();
    let shift = centre64 - centre.as_dvec3();
    let slack = 1e-6 * radius2.sqrt();
    let half = Vec3::from_array(std::array::from_fn(|k| {
        round_up(0.5 * (hi[k] - lo[k]) + shift.length() + slack)
    }));
    let mid_offset = (origin - centre.as_dvec3()).dot(axes[2].as_dvec3()) as f32;
    (
        Obb {
            centre,
            axes,
            half,
            mid_offset,
        },
        q,
    )
}

/// The axes of the frame stored as the quaternion `q`.
pub fn frame_axes(q: Quat) -> [Vec3; 3] {
    [q * Vec3::X, q * Vec3::Y, q * Vec3::Z]
}

/// The smallest f32 ≥ `x` (x ≥ 0).
pub fn round_up(x: f64) -> f32 {
    let f = x as f32;
    if f64::from(f) < x { f.next_up() } else { f }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_of_a_square_with_interior_points() {
        let mut p = vec![
            [0.0, 0.0],
            [1.0, 0.0],
            [1.0, 1.0],
            [0.0, 1.0],
            [0.5, 0.5],
            [0.5, 0.0],
        ];
        let h = convex_hull(&mut p);
        assert_eq!(h.len(), 4);
        let r = min_area_rect(&h);
        assert!((r.area() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn rotated_rectangle_is_found() {
        let a = 0.3f64;
        let (c, s) = (a.cos(), a.sin());
        let mut p: Vec<P2> = [[0.0, 0.0], [3.0, 0.0], [3.0, 1.0], [0.0, 1.0], [1.0, 0.5]]
            .iter()
            .map(|q| [c * q[0] - s * q[1], s * q[0] + c * q[1]])
            .collect();
        let h = convex_hull(&mut p);
        let r = min_area_rect(&h);
        assert!((r.area() - 3.0).abs() < 1e-12, "{}", r.area());
    }
}
