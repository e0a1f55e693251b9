//! The error quadrics of greedy face clustering (Garland, Willmott and Heckbert, I3D 2001;
//! `docs/MATH.md` "Cluster construction") and the 3×3 symmetric eigen-solve they need.
//!
//! Every cost here is dimensionless, so a mesh scaled by a power of two produces bitwise the
//! same costs (`docs/MATH.md` "Cluster cost scale"): each quantity is a product or sum of
//! coordinates, exact under power-of-two scaling, and every cost is a ratio of quantities of
//! the same length dimension.

use glam::DVec3;

/// Symmetric 3×3 matrix stored as `[xx, xy, xz, yy, yz, zz]`.
pub type Sym3 = [f64; 6];

/// Adds two symmetric matrices.
fn add_sym(a: &Sym3, b: &Sym3) -> Sym3 {
    std::array::from_fn(|i| a[i] + b[i])
}

/// vᵀ M v.
pub fn quadratic_form(m: &Sym3, v: DVec3) -> f64 {
    m[0] * v.x * v.x
        + m[3] * v.y * v.y
        + m[5] * v.z * v.z
        + 2.0 * (m[1] * v.x * v.y + m[2] * v.x * v.z + m[4] * v.y * v.z)
}

/// The outer product w · p pᵀ.
pub fn outer(p: DVec3, w: f64) -> Sym3 {
    [
        w * p.x * p.x,
        w * p.x * p.y,
        w * p.x * p.z,
        w * p.y * p.y,
        w * p.y * p.z,
        w * p.z * p.z,
    ]
}

/// The smallest eigenvalue of a symmetric 3×3 matrix and, when it is simple, its unit
/// eigenvector (closed form of Smith, CACM 1961: the eigenvalues are q + 2p cos(φ + 2πk/3)).
///
/// The eigenvector comes from the largest cross product of two rows of M − λI; `None`
/// when λ is (numerically) a repeated eigenvalue and the direction is undetermined. The
/// returned value is the Rayleigh quotient vᵀMv of that vector (quadratically more accurate
/// than the closed form, and exactly 0 for exactly planar point sets); without a vector, the
/// closed form's value, accurate to about √ε · ‖M‖.
pub fn smallest_eigen(m: &Sym3) -> (f64, Option<DVec3>) {
    let [xx, xy, xz, yy, yz, zz] = *m;
    let q = (xx + yy + zz) / 3.0;
    let p1 = xy * xy + xz * xz + yz * yz;
    let (a, b, c) = (xx - q, yy - q, zz - q);
    let p2 = a * a + b * b + c * c + 2.0 * p1;
    if p2.is_nan() || p2 <= 0.0 || !p2.is_finite() {
        return (q, None);
    }
    let p = (p2 / 6.0).sqrt();
    // det((M − qI)/p) / 2, the cosine of 3φ.
    let (ba, bb, bc, bxy, bxz, byz) = (a / p, b / p, c / p, xy / p, xz / p, yz / p);
    let det =
        ba * (bb * bc - byz * byz) - bxy * (bxy * bc - byz * bxz) + bxz * (bxy * byz - bb * bxz);
    let r = (0.5 * det).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    let lambda = q + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos();
    let r0 = DVec3::new(xx - lambda, xy, xz);
    let r1 = DVec3::new(xy, yy - lambda, yz);
    let r2 = DVec3::new(xz, yz, zz - lambda);
    let c01 = r0.cross(r1);
    let c02 = r0.cross(r2);
    let c12 = r1.cross(r2);
    let (l01, l02, l12) = (
        c01.length_squared(),
        c02.length_squared(),
        c12.length_squared(),
    );
    let (best, len2) = if l01 >= l02 && l01 >= l12 {
        (c01, l01)
    } else if l02 >= l12 {
        (c02, l02)
    } else {
        (c12, l12)
    };
    // A cross product of two rows is ~p² in size when λ is simple; far below it, the two
    // smallest eigenvalues coincide and the eigenvector is not defined. (The closed form
    // loses √ε of precision near a repeated root, acos being steep at ±1: hence 1e-10.)
    if len2.is_nan() || len2 <= 1e-10 * p2 * p2 {
        return (lambda.max(0.0), None);
    }
    let v = best / len2.sqrt();
    (quadratic_form(m, v).max(0.0), Some(v))
}

/// The moments of one cluster that the contraction costs need: the planarity quadric (the
/// face corners' Σppᵀ, Σp, count), the orientation quadric (Σ A_f n_f n_fᵀ, Σ A_f n_f, Σ A_f)
/// and the perimeter.
#[derive(Clone, Copy, Debug, Default)]
pub struct ClusterQuadric {
    /// Σ p pᵀ over face corners.
    pub ppt: Sym3,
    /// Σ p over face corners.
    pub p: DVec3,
    /// Number of face corners (3 per face).
    pub count: f64,
    /// Σ A_f n_f n_fᵀ.
    pub nnt: Sym3,
    /// Σ A_f n_f (the area vector sum).
    pub an: DVec3,
    /// Σ A_f.
    pub area: f64,
    /// Boundary length.
    pub perimeter: f64,
}

/// The three terms of a merge's cost, before weighting.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CostTerms {
    /// Mean squared distance of the face corners to the best-fit plane, divided by the
    /// area.
    pub planarity: f64,
    /// Area-weighted mean of (1 − n·n_f)² with n the best-fit normal.
    pub orientation: f64,
    /// (γ − max(γ₁, γ₂)) / γ with γ = P²/(4πA): the loss of compactness.
    pub shape: f64,
}

impl ClusterQuadric {
    /// The quadric of one triangle with corners `c` (relative to a fixed model origin) and
    /// area vector `a`.
    pub fn triangle(c: [DVec3; 3], a: DVec3) -> ClusterQuadric {
        let area = a.length();
        let mut ppt = outer(c[0], 1.0);
        ppt = add_sym(&ppt, &outer(c[1], 1.0));
        ppt = add_sym(&ppt, &outer(c[2], 1.0));
        let perimeter = (c[1] - c[0]).length() + (c[2] - c[1]).length() + (c[0] - c[2]).length();
        ClusterQuadric {
            ppt,
            p: c[0] + c[1] + c[2],
            count: 3.0,
            // A n nᵀ = a aᵀ / |a|.
            nnt: outer(a, 1.0 / area),
            an: a,
            area,
            perimeter,
        }
    }

    /// The quadric of the union of two clusters sharing a border of length `shared`.
    pub fn merge(&self, o: &ClusterQuadric, shared: f64) -> ClusterQuadric {
        ClusterQuadric {
            ppt: add_sym(&self.ppt, &o.ppt),
            p: self.p + o.p,
            count: self.count + o.count,
            nnt: add_sym(&self.nnt, &o.nnt),
            an: self.an + o.an,
            area: self.area + o.area,
            perimeter: (self.perimeter + o.perimeter - 2.0 * shared).max(0.0),
        }
    }

    /// The covariance Σppᵀ − (Σp)(Σp)ᵀ/n of the face corners.
    pub fn covariance(&self) -> Sym3 {
        let m = outer(self.p, 1.0 / self.count);
        std::array::from_fn(|i| self.ppt[i] - m[i])
    }

    /// The best-fit plane's unit normal (PCA, flipped to agree with Σ A_f n_f) and the
    /// planarity term (`docs/MATH.md`): mean squared corner-to-plane distance / area. A failed
    /// eigen-solve falls back to the area-weighted normal (any axis if that is zero too).
    pub fn fit_plane(&self) -> (DVec3, f64) {
        let cov = self.covariance();
        let (_, v) = smallest_eigen(&cov);
        let n = match v {
            Some(v) => {
                if v.dot(self.an) < 0.0 {
                    -v
                } else {
                    v
                }
            }
            None => {
                let l = self.an.length();
                if l > 0.0 { self.an / l } else { DVec3::Z }
            }
        };
        let err = quadratic_form(&cov, n).max(0.0);
        (n, err / self.count / self.area)
    }

    /// γ = P² / (4π A): 1 for a disc, larger for less compact shapes.
    pub fn compactness(&self) -> f64 {
        Self::compactness_of(self.perimeter, self.area)
    }

    /// γ = P² / (4π A) of a perimeter and an area.
    pub fn compactness_of(perimeter: f64, area: f64) -> f64 {
        perimeter * perimeter / (4.0 * std::f64::consts::PI * area)
    }

    /// The shape term (γ − max(γ₁, γ₂)) / γ of a merge; 0 for a closed result (γ = 0).
    pub fn shape_term(g: f64, g1: f64, g2: f64) -> f64 {
        if g > 0.0 { (g - g1.max(g2)) / g } else { 0.0 }
    }

    /// The cost terms of this merged cluster, made from parts with compactness `g1`, `g2`.
    pub fn terms(&self, g1: f64, g2: f64) -> CostTerms {
        let (n, planarity) = self.fit_plane();
        let orientation = ((self.area - 2.0 * n.dot(self.an) + quadratic_form(&self.nnt, n))
            / self.area)
            .max(0.0);
        let shape = Self::shape_term(self.compactness(), g1, g2);
        CostTerms {
            planarity,
            orientation,
            shape,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smallest_eigenvalue_of_a_diagonal_matrix() {
        let (l, v) = smallest_eigen(&[3.0, 0.0, 0.0, 1.0, 0.0, 2.0]);
        assert!((l - 1.0).abs() < 1e-12, "{l}");
        let v = v.unwrap();
        assert!((v.y.abs() - 1.0).abs() < 1e-12, "{v}");
    }

    #[test]
    fn repeated_smallest_eigenvalue_has_no_direction() {
        // At a repeated root the closed form is only √ε accurate (see smallest_eigen).
        let (l, v) = smallest_eigen(&[1.0, 0.0, 0.0, 1.0, 0.0, 5.0]);
        assert!((l - 1.0).abs() < 1e-6);
        assert!(v.is_none());
    }

    #[test]
    fn rotated_matrix_eigenpair() {
        // M = R diag(5, 2, 0.5) Rᵀ for a rotation R about (1, 1, 1).
        let r = glam::DMat3::from_axis_angle(DVec3::ONE.normalize(), 0.7);
        let d = glam::DMat3::from_diagonal(DVec3::new(5.0, 2.0, 0.5));
        let m = r * d * r.transpose();
        let s = [
            m.x_axis.x, m.y_axis.x, m.z_axis.x, m.y_axis.y, m.z_axis.y, m.z_axis.z,
        ];
        let (l, v) = smallest_eigen(&s);
        assert!((l - 0.5).abs() < 1e-12);
        let expect = r * DVec3::Z;
        assert!((v.unwrap().dot(expect).abs() - 1.0).abs() < 1e-12);
    }
}
