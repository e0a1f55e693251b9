//! Sampling shared by the Monte Carlo estimators (`reference::MonteCarlo` and the final
//! gather): a seeded generator per point ([`SplitMix64`]), cosine-distributed directions,
//! uniform and stratified points on triangles, and a point's mean with its standard error
//! ([`PointEstimate`], [`Accumulator`]).

use crate::rgb::Rgb;
use glam::Vec3;
use std::f64::consts::PI;

/// The estimate at one point: mean irradiance and its standard error per channel (W/m²).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PointEstimate {
    /// Mean irradiance per RGB channel.
    pub irradiance: [f64; 3],
    /// Standard error of the mean per channel, √(s²/N).
    pub std_error: [f64; 3],
}

impl PointEstimate {
    /// The mean irradiance as stored output (f32).
    pub fn irradiance_rgb(&self) -> Rgb {
        Rgb(self.irradiance.map(|v| v as f32))
    }

    /// The standard error as stored output (f32).
    pub fn std_error_rgb(&self) -> Rgb {
        Rgb(self.std_error.map(|v| v as f32))
    }
}

/// A SplitMix64 generator (Steele, Lea, Flood 2014): 64-bit state, passes BigCrush; small
/// and fast enough for one stream per point.
#[derive(Clone, Debug)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator for point `index` of stream `stream` under `seed`.
    pub fn for_point(seed: u64, stream: u64, index: u64) -> SplitMix64 {
        let mut s = SplitMix64(seed ^ stream.wrapping_mul(0xD1B5_4A32_D192_ED03));
        let a = s.next_u64();
        SplitMix64(a ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15))
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1) with 53 bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// An orthonormal basis (t, b) with t × b = n for a unit n (Duff et al. 2017, branchless).
pub fn tangent_frame(n: Vec3) -> (Vec3, Vec3) {
    let sign = 1.0f32.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (
        Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        Vec3::new(b, sign + n.y * n.y * a, -n.y),
    )
}

/// A cosine-distributed direction about unit n (Malley's method).
pub fn cosine_direction(n: Vec3, rng: &mut SplitMix64) -> Vec3 {
    let u1 = rng.next_f64();
    let u2 = rng.next_f64();
    cosine_direction_at(n, u1, u2)
}

/// The `k`-th of `n` stratified cosine-distributed directions about unit n (0 ≤ k < n, n a
/// square): the unit square of Malley's method cut into √n × √n cells, cell `k` jittered.
pub fn stratified_cosine_direction(n: Vec3, k: u64, count: u64, rng: &mut SplitMix64) -> Vec3 {
    let (u1, u2) = stratum(k, count, rng);
    cosine_direction_at(n, u1, u2)
}

/// Malley's method at (u1, u2) ∈ [0, 1)²: the disc point (√u1, 2π u2) lifted onto the
/// hemisphere about n.
fn cosine_direction_at(n: Vec3, u1: f64, u2: f64) -> Vec3 {
    let r = u1.sqrt();
    let phi = 2.0 * PI * u2;
    let (x, y) = (r * phi.cos(), r * phi.sin());
    let z = (1.0 - u1).max(0.0).sqrt();
    let (t, b) = tangent_frame(n);
    (t * x as f32 + b * y as f32 + n * z as f32).normalize_or(n)
}

/// A uniform point on a triangle's corners: barycentrics (1 − √u, v√u, (1 − v)√u).
pub fn uniform_on_triangle(c: &[Vec3; 3], rng: &mut SplitMix64) -> Vec3 {
    let u = rng.next_f64();
    let v = rng.next_f64();
    on_triangle_at(c, u, v)
}

/// The square-root warp of (u, v) ∈ [0, 1)² onto a triangle's corners: barycentrics
/// (1 − √u, v√u, (1 − v)√u), area-preserving.
pub(crate) fn on_triangle_at(c: &[Vec3; 3], u: f64, v: f64) -> Vec3 {
    let su = u.sqrt();
    let w1 = (v * su) as f32;
    let w2 = ((1.0 - v) * su) as f32;
    c[0] + w1 * (c[1] - c[0]) + w2 * (c[2] - c[0])
}

/// Cell `k` of the unit square cut into ⌈√count⌉² cells, jittered by `rng` (consecutive
/// cells differ in u).
pub(crate) fn stratum(k: u64, count: u64, rng: &mut SplitMix64) -> (f64, f64) {
    let side = (count as f64).sqrt().ceil().max(1.0) as u64;
    let (i, j) = (k % side, (k / side) % side);
    let u = (i as f64 + rng.next_f64()) / side as f64;
    let v = (j as f64 + rng.next_f64()) / side as f64;
    (u, v)
}

/// RGB samples taken in stratified rounds (each a square number of strata, in stratum
/// order): the mean, and its standard error by collapsed strata — neighbouring strata
/// (k, k + 1) of a round paired, var ≈ Σ_pairs (x_a − x_b)² / N², which an i.i.d. formula
/// would overstate for a smooth integrand.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StratifiedMean {
    /// Samples taken.
    pub count: u64,
    sum: [f64; 3],
    pairs: [f64; 3],
    /// The first of an unpaired pair.
    open: Option<[f64; 3]>,
}

impl StratifiedMean {
    /// Adds the next sample (rounds of an even size, so that pairs never straddle two).
    pub fn add(&mut self, x: [f64; 3]) {
        self.count += 1;
        for (s, v) in self.sum.iter_mut().zip(x) {
            *s += v;
        }
        match self.open.take() {
            None => self.open = Some(x),
            Some(a) => {
                for c in 0..3 {
                    self.pairs[c] += (a[c] - x[c]) * (a[c] - x[c]);
                }
            }
        }
    }

    /// The mean and its standard error.
    pub fn estimate(&self) -> PointEstimate {
        let mut est = PointEstimate::default();
        if self.count == 0 {
            return est;
        }
        let n = self.count as f64;
        for c in 0..3 {
            est.irradiance[c] = self.sum[c] / n;
            est.std_error[c] = self.pairs[c].sqrt() / n;
        }
        est
    }
}

/// Running sums of RGB samples: the mean and the standard error of the mean √(s²/N).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Accumulator {
    /// Samples taken.
    pub count: u64,
    sum: [f64; 3],
    sum2: [f64; 3],
}

impl Accumulator {
    /// Adds one sample.
    pub fn add(&mut self, x: [f64; 3]) {
        self.count += 1;
        for ((s, s2), v) in self.sum.iter_mut().zip(&mut self.sum2).zip(x) {
            *s += v;
            *s2 += v * v;
        }
    }

    /// The mean and its standard error (zero error for fewer than two samples; zeros for
    /// none).
    pub fn estimate(&self) -> PointEstimate {
        let mut est = PointEstimate::default();
        if self.count == 0 {
            return est;
        }
        let nf = self.count as f64;
        for c in 0..3 {
            let mean = self.sum[c] / nf;
            est.irradiance[c] = mean;
            est.std_error[c] = if self.count > 1 {
                ((self.sum2[c] - nf * mean * mean).max(0.0) / (nf - 1.0) / nf).sqrt()
            } else {
                0.0
            };
        }
        est
    }
}
