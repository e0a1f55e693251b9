//! [`Outline::of`]: where the light of a curved face cluster appears to leave from, the plane
//! of its outline (`docs/MATH.md` "A curved emitter's nodes").
//!
//! ```
//! # use hofcr::cluster::Outline;
//! # use glam::DVec3;
//! // A flat square: its outline is in its plane, through its centroid.
//! let (a, b, c, d) = (DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y);
//! // Two faces of area 1/2: `of` finds an outline.
//! let o = Outline::of([[a, b, c], [a, c, d]]).unwrap();
//! assert!((o.point() - DVec3::new(0.5, 0.5, 0.0)).length() < 1e-12);
//! assert!(!o.is_concave());
//! ```

use glam::DVec3;

/// Where the outline of a set of faces lies, as a spherical cap of their curvature and spread
/// would have it (`docs/MATH.md` "A curved emitter's nodes").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outline {
    /// c̄ = Σ A_f c_f / A, the faces' area centroid (c_f a face's centroid).
    pub centroid: DVec3,
    /// n̂, the direction of Σ A_f n_f (zero where it vanishes).
    pub normal: DVec3,
    /// h = M κ / (1 + √(max(0, 1 − M κ²))): how far in front of c̄ along n̂ the outline's
    /// plane lies; negative (behind) for convex faces.
    pub height: f64,
}

impl Outline {
    /// The outline of the faces with corners `faces`: with M = Σ A_f |c_f − c̄|² / A their
    /// spread and κ = −(Σ A_f c_f·n_f / A − c̄·n̄) / M, n̄ = Σ A_f n_f / A, their curvature
    /// (1/R for a concave spherical cap of radius R, normals converging in front; −1/R for a
    /// convex one; 0 for a plane), h is exactly how far in front of its area centroid a
    /// spherical cap of that curvature and spread has its rim, R (1 − cos α) / 2 for
    /// half-angle α (behind it when convex). None for faces of no area.
    pub fn of(faces: impl IntoIterator<Item = [DVec3; 3]>) -> Option<Outline> {
        let (mut area, mut sum_c, mut sum_n) = (0.0f64, DVec3::ZERO, DVec3::ZERO);
        let (mut sum_cn, mut sum_cc) = (0.0f64, 0.0f64);
        // Sums about the first corner, so that the spread does not cancel against a far
        // origin.
        let mut origin = None;
        for [p, q, r] in faces {
            let an = 0.5 * (q - p).cross(r - p);
            let a = an.length();
            // Zero-area (and non-finite) faces count for nothing.
            if a.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                continue;
            }
            let o = *origin.get_or_insert(p);
            let c = (p + q + r) / 3.0 - o;
            area += a;
            sum_c += a * c;
            sum_n += an;
            sum_cn += c.dot(an);
            sum_cc += a * c.length_squared();
        }
        if area.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return None;
        }
        let centroid = sum_c / area;
        let mean_normal = sum_n / area;
        let spread = (sum_cc / area - centroid.length_squared()).max(0.0);
        let covariance = sum_cn / area - centroid.dot(mean_normal);
        let kappa = if spread > 0.0 {
            -covariance / spread
        } else {
            0.0
        };
        Some(Outline {
            centroid: centroid + origin.unwrap_or(DVec3::ZERO),
            normal: mean_normal.normalize_or_zero(),
            height: spread * kappa / (1.0 + (1.0 - spread * kappa * kappa).max(0.0).sqrt()),
        })
    }

    /// c̄ + h n̂, a point of the outline's plane.
    pub fn point(&self) -> DVec3 {
        self.centroid + self.height * self.normal
    }

    /// True when the outline lies in front of the centroid (h > 0): the faces' normals
    /// converge, and every ray that leaves them in front crosses the outline's plane.
    pub fn is_concave(&self) -> bool {
        self.height > 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The faces of a spherical cap of radius 1 about −z from the centre (concave: normals
    /// towards the centre, +z) or about +z (convex: normals outwards, +z), of half-angle α,
    /// in `rings` × `sectors` quads.
    fn cap(alpha: f64, concave: bool, rings: usize, sectors: usize) -> Vec<[DVec3; 3]> {
        let point = |i: usize, j: usize| {
            let t = alpha * i as f64 / rings as f64;
            let phi = std::f64::consts::TAU * j as f64 / sectors as f64;
            let z = if concave { -t.cos() } else { t.cos() };
            DVec3::new(t.sin() * phi.cos(), t.sin() * phi.sin(), z)
        };
        let mut faces = Vec::new();
        for i in 0..rings {
            for j in 0..sectors {
                let (a, b, c, d) = (
                    point(i, j),
                    point(i + 1, j),
                    point(i + 1, j + 1),
                    point(i, j + 1),
                );
                for t in [[a, b, c], [a, c, d]] {
                    // Wind so that the normal points along +z.
                    let n = (t[1] - t[0]).cross(t[2] - t[0]);
                    faces.push(if n.z >= 0.0 { t } else { [t[0], t[2], t[1]] });
                }
            }
        }
        faces
    }

    #[test]
    fn a_concave_cap_has_its_outline_at_its_rim() {
        for alpha in [0.3f64, 0.7, 1.2] {
            let o = Outline::of(cap(alpha, true, 24, 64)).unwrap();
            assert!(o.is_concave());
            let p = o.point();
            // The rim's plane z = −cos α.
            let rim = -alpha.cos();
            assert!(
                (p.z - rim).abs() < 0.01 * (1.0 - alpha.cos()),
                "α {alpha}: {} against {rim}",
                p.z
            );
            assert!(p.x.abs() < 1e-9 && p.y.abs() < 1e-9);
        }
    }

    #[test]
    fn a_convex_cap_has_its_outline_behind_its_centroid() {
        for alpha in [0.3f64, 0.7, 1.2] {
            let o = Outline::of(cap(alpha, false, 24, 64)).unwrap();
            assert!(!o.is_concave());
            let p = o.point();
            let rim = alpha.cos();
            assert!(
                (p.z - rim).abs() < 0.01 * (1.0 - alpha.cos()),
                "α {alpha}: {} against {rim}",
                p.z
            );
        }
    }

    #[test]
    fn the_point_follows_a_similarity() {
        let faces = cap(0.7, true, 12, 32);
        let p = Outline::of(faces.clone()).unwrap().point();
        let (s, t) = (1000.0, DVec3::new(3.0, -2.0, 7.0));
        let moved = faces.iter().map(|f| f.map(|v| s * v + t));
        let q = Outline::of(moved).unwrap().point();
        assert!((q - (s * p + t)).length() < 1e-9 * s);
    }

    #[test]
    fn faces_of_no_area_have_no_outline() {
        assert_eq!(Outline::of([[DVec3::ZERO; 3]]), None);
        assert_eq!(Outline::of(std::iter::empty()), None);
    }
}
