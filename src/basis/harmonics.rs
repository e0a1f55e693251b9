//! Order-2 real spherical harmonics of incident radiance: the directional irradiance of the
//! elements whose faces are not coplanar (`docs/MATH.md` "Directional irradiance").
//!
//! A radiance distribution L(ω) is kept as L_lm = ∫ L(ω) Y_lm(ω) dω for l ≤ 2 ([`sh9`]
//! gives the nine Y_lm), and the irradiance about a normal n is the clamped-cosine
//! convolution E(n) = Σ_lm Â_l L_lm Y_lm(n) (Ramamoorthi & Hanrahan 2001, "An Efficient
//! Representation for Irradiance Environment Maps"), with Â = π, 2π/3, π/4 ([`COSINE_LOBE`]).
//! [`RgbSh`] holds one such set per RGB channel; push and pull combine it linearly like any
//! other coefficient.

use super::push_pull::{Coefficient, RgbVector};
use glam::{DVec3, Vec3};
use std::f64::consts::PI;

/// Coefficients of the order-2 harmonics: l = 0, 1, 2.
pub const SH_COUNT: usize = 9;

/// Â_l of each coefficient, in [`sh9`]'s order: π for l = 0, 2π/3 for l = 1, π/4 for l = 2.
pub const COSINE_LOBE: [f64; SH_COUNT] = [
    PI,
    2.0 * PI / 3.0,
    2.0 * PI / 3.0,
    2.0 * PI / 3.0,
    PI / 4.0,
    PI / 4.0,
    PI / 4.0,
    PI / 4.0,
    PI / 4.0,
];

/// Y_00 = 1 / (2√π).
pub const Y00: f64 = 0.282_094_791_773_878_1;

/// c₁ = √(3/4π): Y_1m(ω) = c₁ ω_m.
pub const C1: f64 = 0.488_602_511_902_919_9;

/// c₂ = √(15/4π): Y_2,−2 = c₂ xy, Y_2,−1 = c₂ yz, Y_21 = c₂ xz, Y_22 = (c₂/2)(x² − y²).
pub const C2: f64 = 1.092_548_430_592_079_2;

/// c₀ = √(5/16π): Y_20 = c₀ (3z² − 1).
pub const C20: f64 = 0.315_391_565_252_520_05;

/// The real spherical harmonics Y_lm(ω) of the unit direction ω for l ≤ 2, in the order
/// (0,0), (1,−1), (1,0), (1,1), (2,−2), (2,−1), (2,0), (2,1), (2,2): Y_1,−1 = c₁ y,
/// Y_10 = c₁ z, Y_11 = c₁ x (c₁ = √(3/4π)), Y_2,−2 = c₂ xy, Y_2,−1 = c₂ yz,
/// Y_20 = c₀ (3z² − 1), Y_21 = c₂ xz, Y_22 = (c₂/2)(x² − y²).
pub fn sh9(w: DVec3) -> [f64; SH_COUNT] {
    let (x, y, z) = (w.x, w.y, w.z);
    [
        Y00,
        C1 * y,
        C1 * z,
        C1 * x,
        C2 * x * y,
        C2 * y * z,
        C20 * (3.0 * z * z - 1.0),
        C2 * x * z,
        0.5 * C2 * (x * x - y * y),
    ]
}

/// Σ_lm Â_l Y_lm(n) · c_lm for the coefficients `c` of one channel.
fn convolve(c: &[f32; SH_COUNT], n: DVec3) -> f64 {
    sh9(n)
        .iter()
        .zip(COSINE_LOBE)
        .zip(c)
        .map(|((y, a), c)| y * a * f64::from(*c))
        .sum()
}

/// One directional irradiance coefficient: the nine L_lm per RGB channel (W/m² sr⁻¹ per
/// unit of the spatial basis function); 108 bytes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RgbSh(pub [[f32; SH_COUNT]; 3]);

impl Coefficient for RgbSh {
    #[inline]
    fn add_scaled(&mut self, w: f32, x: &Self) {
        for (s, x) in self.0.iter_mut().zip(&x.0) {
            for (s, x) in s.iter_mut().zip(x) {
                *s += w * *x;
            }
        }
    }
}

impl RgbSh {
    /// The irradiance E(n) = Σ_lm Â_l L_lm Y_lm(n) per channel about the unit normal `n`,
    /// unclamped (W/m²).
    pub fn irradiance(&self, n: Vec3) -> [f32; 3] {
        let n = n.as_dvec3();
        self.0.map(|c| convolve(&c, n) as f32)
    }

    /// Σ_lm Â_l L_lm M_lm per channel: the area-weighted mean irradiance over faces whose
    /// normals have the harmonic moments `moments` (M_lm = Σ_f A_f Y_lm(n_f) / A).
    pub fn mean_irradiance(&self, moments: &[f32; SH_COUNT]) -> [f32; 3] {
        self.0.map(|c| {
            c.iter()
                .zip(moments)
                .zip(COSINE_LOBE)
                .map(|((c, m), a)| a * f64::from(*c) * f64::from(*m))
                .sum::<f64>() as f32
        })
    }

    /// The vector V with n·V = E(n) per channel: the same irradiance for a planar element of
    /// unit normal `n` (exact there; what a planar child of a curved element receives).
    pub fn to_vector(&self, n: Vec3) -> RgbVector {
        RgbVector(self.irradiance(n).map(|e| n * e))
    }

    /// Adds `e` (W/m², per channel) to the irradiance about every normal: the l = 0 term
    /// grows by e / (Â_0 Y_00).
    pub fn add_uniform(&mut self, e: [f32; 3]) {
        for (c, e) in self.0.iter_mut().zip(e) {
            c[0] += (f64::from(e) / (PI * Y00)) as f32;
        }
    }

    /// Keeps only the bands l ≤ `max_band` (1: the fluence and the vector; 2: all).
    pub fn truncate(&mut self, max_band: u32) {
        if max_band < 2 {
            for c in self.0.iter_mut() {
                c[4..].fill(0.0);
            }
        }
    }
}

/// The harmonic moments M_lm = Σ_f A_f Y_lm(n_f) / Σ_f A_f of faces given by their area
/// vectors A_f n_f (the faces of zero area count for nothing).
pub fn moments(area_vectors: impl IntoIterator<Item = DVec3>) -> [f32; SH_COUNT] {
    let mut sum = [0.0f64; SH_COUNT];
    let mut area = 0.0f64;
    for an in area_vectors {
        let a = an.length();
        // Zero-area (and non-finite) faces count for nothing.
        if a.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            continue;
        }
        for (s, y) in sum.iter_mut().zip(sh9(an / a)) {
            *s += a * y;
        }
        area += a;
    }
    if area > 0.0 {
        sum.map(|s| (s / area) as f32)
    } else {
        [0.0; SH_COUNT]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A point light of unit irradiance from direction d: L_lm = Y_lm(d).
    fn point(d: DVec3) -> RgbSh {
        let y = sh9(d.normalize());
        RgbSh([y.map(|v| v as f32); 3])
    }

    #[test]
    fn harmonics_are_orthonormal_on_the_sphere() {
        // A Fibonacci sphere: ∫ Y_i Y_j dω ≈ δ_ij.
        let n = 20_000;
        let mut g = [[0.0f64; 9]; 9];
        for k in 0..n {
            let z = 1.0 - (2.0 * k as f64 + 1.0) / n as f64;
            let r = (1.0 - z * z).sqrt();
            let phi = k as f64 * PI * (3.0 - 5f64.sqrt());
            let y = sh9(DVec3::new(r * phi.cos(), r * phi.sin(), z));
            for i in 0..9 {
                for j in 0..9 {
                    g[i][j] += y[i] * y[j] * 4.0 * PI / n as f64;
                }
            }
        }
        for (i, row) in g.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((v - want).abs() < 1e-3, "({i}, {j}): {v}");
            }
        }
    }

    #[test]
    fn a_point_light_gives_the_known_lobe() {
        // Order 2 for one direction: 1.0625 facing it (π/4 Σ … = 17/16), 0.0625 facing away.
        let s = point(DVec3::Z);
        let e = |n: Vec3| s.irradiance(n)[0];
        assert!((e(Vec3::Z) - 1.0625).abs() < 1e-5, "{}", e(Vec3::Z));
        assert!((e(-Vec3::Z) - 0.0625).abs() < 1e-5, "{}", e(-Vec3::Z));
        // Uniform radiance L = 1 gives E = π for every normal.
        let mut u = RgbSh::default();
        u.add_uniform([std::f32::consts::PI; 3]);
        assert!((u.irradiance(Vec3::X)[1] - std::f32::consts::PI).abs() < 1e-5);
        // The vector form is exact at its own normal.
        let v = s.to_vector(Vec3::Z);
        assert!((v.0[0].dot(Vec3::Z) - e(Vec3::Z)).abs() < 1e-6);
    }

    #[test]
    fn moments_give_the_mean_over_the_faces() {
        // Two faces, up and sideways, equal areas: the mean of E over them.
        let m = moments([DVec3::Z, DVec3::X]);
        let s = point(DVec3::new(1.0, 0.0, 1.0));
        let mean = 0.5 * (s.irradiance(Vec3::Z)[0] + s.irradiance(Vec3::X)[0]);
        assert!((s.mean_irradiance(&m)[0] - mean).abs() < 1e-5);
    }
}
