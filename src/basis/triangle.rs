//! The triangle domain: the monomials orthonormalised over the reference triangle, and the
//! four children of 4-way midpoint subdivision.

use super::Affine2;
use super::rect::EXPONENTS;

/// k! as f64, in a const context.
const fn factorial(k: u32) -> f64 {
    let mut f = 1.0;
    let mut i = 2;
    while i <= k {
        f *= i as f64;
        i += 1;
    }
    f
}

/// √x by Newton's iteration from above (f64::sqrt is not const); converges to within an
/// ulp for the Gram matrix's values, which lie in (1e-5, 1].
const fn const_sqrt(x: f64) -> f64 {
    let mut r = if x > 1.0 { x } else { 1.0 };
    let mut i = 0;
    while i < 200 {
        r = 0.5 * (r + x / r);
        i += 1;
    }
    r
}

/// Σ_{k < n} a_k b_k, in a const context.
const fn partial_dot(a: &[f64; 10], b: &[f64; 10], n: usize) -> f64 {
    let mut s = 0.0;
    let mut k = 0;
    while k < n {
        s += a[k] * b[k];
        k += 1;
    }
    s
}

/// The rows of L⁻¹ where G = L Lᵀ is the Cholesky factor of the monomials' Gram matrix
/// G_ij = ⟨m_i, m_j⟩ = 2 (a_i+a_j)! (b_i+b_j)! / (a_i+a_j+b_i+b_j+2)! (the exact moments of
/// the reference triangle, area-normalised). Φ = L⁻¹ m is Gram–Schmidt in basis order:
/// L⁻¹ is lower triangular, so Φ_k uses only m_0..m_k and each family is a prefix of the
/// next; ⟨Φ, Φᵀ⟩ = L⁻¹ G L⁻ᵀ = I.
const fn gram_schmidt_coefficients() -> [[f64; 10]; 10] {
    let mut g = [[0.0; 10]; 10];
    let mut i = 0;
    while i < 10 {
        let mut j = 0;
        while j < 10 {
            let a = EXPONENTS[i].0 + EXPONENTS[j].0;
            let b = EXPONENTS[i].1 + EXPONENTS[j].1;
            g[i][j] = 2.0 * factorial(a) * factorial(b) / factorial(a + b + 2);
            j += 1;
        }
        i += 1;
    }
    // Cholesky: G = L Lᵀ.
    let mut l = [[0.0; 10]; 10];
    let mut j = 0;
    while j < 10 {
        l[j][j] = const_sqrt(g[j][j] - partial_dot(&l[j], &l[j], j));
        let mut i = j + 1;
        while i < 10 {
            l[i][j] = (g[i][j] - partial_dot(&l[i], &l[j], j)) / l[j][j];
            i += 1;
        }
        j += 1;
    }
    // C = L⁻¹ by forward substitution, column by column.
    let mut c = [[0.0; 10]; 10];
    let mut col = 0;
    while col < 10 {
        let mut i = col;
        while i < 10 {
            let mut s = if i == col { 1.0 } else { 0.0 };
            let mut k = col;
            while k < i {
                s -= l[i][k] * c[k][col];
                k += 1;
            }
            c[i][col] = s / l[i][i];
            i += 1;
        }
        col += 1;
    }
    c
}

/// Evaluated at compile time: no start-up cost and no lock on the evaluation path.
const COEFFICIENTS: [[f64; 10]; 10] = gram_schmidt_coefficients();

/// The first N triangle basis functions at (u, v).
#[inline]
pub(crate) fn orthonormal_prefix<const N: usize>(u: f64, v: f64) -> [f64; N] {
    const { assert!(N <= 10) };
    let (u2, v2) = (u * u, v * v);
    let m = [1.0, u, v, u * v, u2, v2, u2 * v, u * v2, u2 * u, v2 * v];
    std::array::from_fn(|k| {
        COEFFICIENTS[k][..=k]
            .iter()
            .zip(&m)
            .map(|(c, m)| c * m)
            .sum()
    })
}

/// The four children of 4-way midpoint subdivision of a sub-face element (`docs/MATH.md`
/// "Element frames"). With p0, p1, p2 the parent's corners and m01, m12, m20 the edge
/// midpoints, the children's corners are (p0, m01, m20), (m01, p1, m12), (m20, m12, p2) and
/// for the centre (m12, m20, m01), a point reflection. Every child map then has a diagonal
/// linear part, so the bilinear term uv stays in the span (the cyclic order
/// (m01, m12, m20) would not keep it).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TriangleChild {
    /// (p0, m01, m20).
    Corner0,
    /// (m01, p1, m12).
    Corner1,
    /// (m20, m12, p2).
    Corner2,
    /// (m12, m20, m01).
    Centre,
}

impl TriangleChild {
    /// The four children in storage order.
    pub const ALL: [TriangleChild; 4] = [
        TriangleChild::Corner0,
        TriangleChild::Corner1,
        TriangleChild::Corner2,
        TriangleChild::Centre,
    ];

    /// The child's position in [`TriangleChild::ALL`].
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The child's corners in the parent's (u, v) coordinates, in the child's own corner
    /// order (its (0,0), (1,0), (0,1)).
    pub const fn corners(self) -> [[f64; 2]; 3] {
        const P0: [f64; 2] = [0.0, 0.0];
        const P1: [f64; 2] = [1.0, 0.0];
        const P2: [f64; 2] = [0.0, 1.0];
        const M01: [f64; 2] = [0.5, 0.0];
        const M12: [f64; 2] = [0.5, 0.5];
        const M20: [f64; 2] = [0.0, 0.5];
        match self {
            TriangleChild::Corner0 => [P0, M01, M20],
            TriangleChild::Corner1 => [M01, P1, M12],
            TriangleChild::Corner2 => [M20, M12, P2],
            TriangleChild::Centre => [M12, M20, M01],
        }
    }

    /// The affine map from the child's reference triangle to the parent's:
    /// (u', v') ↦ c0 + u' (c1 − c0) + v' (c2 − c0).
    pub const fn map(self) -> Affine2 {
        let [c0, c1, c2] = self.corners();
        Affine2 {
            linear: [
                [c1[0] - c0[0], c2[0] - c0[0]],
                [c1[1] - c0[1], c2[1] - c0[1]],
            ],
            offset: c0,
        }
    }
}
