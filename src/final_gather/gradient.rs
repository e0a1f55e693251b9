//! Irradiance gradients of a gathered estimate (Ward & Heckbert 1992), for the cache to
//! interpolate with: E(x, n) ≈ E_i + (n − n_i)·g_rot + (x − x_i)·g_trans. Both come from the
//! rays the estimate took, at no extra ray (`docs/MATH.md` "Final gather").

use crate::sampling::tangent_frame;
use glam::{DVec3, Vec3};
use std::f64::consts::PI;

/// The smallest cos θ of a gather ray in the rotation gradient: tan θ has no finite
/// variance under cosine sampling. The floor touches 0.04% of the rays, but grazing light
/// is what a tilted normal gains: it costs a radiance field linear in ω about 2% of its
/// gradient (0.1 cost 6%).
const ROTATION_COS_FLOOR: f64 = 0.02;

/// The shortest ray length the translation gradient divides by (m): a ray that starts on
/// a touching surface would make it infinite.
const MIN_DISTANCE: f64 = 1e-6;

/// A gradient's estimates round by round, per channel, each weighed by its round's rays
/// w_r: their mean ḡ = Σ w_r g_r / W, shrunk towards zero by its own noise,
/// ḡ |ḡ|² / (|ḡ|² + var ḡ) with var ḡ = Σ w_r |g_r − ḡ|² / ((R − 1) W) over R rounds (a
/// round's variance taken as inversely proportional to its rays), so a record does not
/// extrapolate a gradient its rays cannot tell from zero.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct GradientMean {
    sum: [DVec3; 3],
    sum_sq: [f64; 3],
    weight: f64,
    rounds: u64,
}

impl GradientMean {
    /// One round's estimate, of `weight` rays.
    pub(crate) fn add(&mut self, g: [DVec3; 3], weight: f64) {
        for ((sum, sum_sq), g) in self.sum.iter_mut().zip(&mut self.sum_sq).zip(g) {
            *sum += weight * g;
            *sum_sq += weight * g.length_squared();
        }
        self.weight += weight;
        self.rounds += 1;
    }

    /// The shrunk mean (zero before two rounds).
    pub(crate) fn shrunk(&self) -> [DVec3; 3] {
        if self.rounds < 2 || self.weight <= 0.0 {
            return [DVec3::ZERO; 3];
        }
        let (r, w) = (self.rounds as f64, self.weight);
        [0, 1, 2].map(|c| {
            let mean = self.sum[c] / w;
            let m2 = mean.length_squared();
            let var = ((self.sum_sq[c] - w * m2) / ((r - 1.0) * w)).max(0.0);
            if m2 + var > 0.0 {
                mean * (m2 / (m2 + var))
            } else {
                DVec3::ZERO
            }
        })
    }
}

/// One sample's share of Σ x tan θ t̂ (t̂ its azimuth in the tangent plane of the unit
/// normal `n`, `dir` its direction, `x` its value per channel); over N samples,
/// ∂E/∂n ≈ (1/N) Σ x tan θ t̂.
pub(crate) fn rotation_share(n: Vec3, dir: Vec3, x: [f64; 3]) -> [DVec3; 3] {
    let cos = f64::from(n.dot(dir)).max(ROTATION_COS_FLOOR);
    let tangent = (dir - n * n.dot(dir)).as_dvec3() / cos;
    x.map(|v| tangent * v)
}

/// The translation gradient ∇_t E of one stratified round of `side`² cosine samples about
/// the unit normal `n` (sample k in cell θ-index k mod side, φ-index k / side, as
/// `sampling::stratum` lays them out; each its value x = π L per channel and its ray's
/// length r, infinite for a miss), by Ward & Heckbert's formula for a stratified hemisphere
/// of M = N = side cells:
///
/// ∇_t E = Σ_k [ û_k (2π/N) Σ_{j≥1} sin θ_j− cos² θ_j− (L_jk − L_j−1,k) / min(r_jk, r_j−1,k)
///          + v̂_k− Σ_j (sin θ_j+ − sin θ_j−) (L_jk − L_j,k−1) / min(r_jk, r_j,k−1) ],
///
/// sin² θ_j− = j/M, û_k at φ = 2π(k + ½)/N, v̂_k− at φ = 2πk/N + π/2.
pub(crate) fn translation(n: Vec3, side: usize, round: &[([f64; 3], f64)]) -> [DVec3; 3] {
    let (t, b) = tangent_frame(n);
    let (t, b) = (t.as_dvec3(), b.as_dvec3());
    let at = |phi: f64| t * phi.cos() + b * phi.sin();
    let cell = |j: usize, k: usize| round[(k % side) * side + j];
    let m = side as f64;
    let sin_lo = |j: usize| (j as f64 / m).sqrt();
    let mut g = [DVec3::ZERO; 3];
    for k in 0..side {
        let u = at(2.0 * PI * (k as f64 + 0.5) / m);
        let v = at(2.0 * PI * k as f64 / m + PI / 2.0);
        for j in 0..side {
            let (x, r) = cell(j, k);
            if j >= 1 {
                let (x0, r0) = cell(j - 1, k);
                let s = sin_lo(j);
                let w = 2.0 * PI / m * s * (1.0 - s * s) / r.min(r0).max(MIN_DISTANCE);
                for c in 0..3 {
                    g[c] += u * (w * (x[c] - x0[c]) / PI);
                }
            }
            let (x1, r1) = cell(j, k + side - 1);
            let w = (sin_lo(j + 1) - sin_lo(j)) / r.min(r1).max(MIN_DISTANCE);
            for c in 0..3 {
                g[c] += v * (w * (x[c] - x1[c]) / PI);
            }
        }
    }
    g
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::{SplitMix64, cosine_direction, stratified_cosine_direction};

    #[test]
    fn rotation_gradient_of_a_linear_radiance_field() {
        // L(ω) = 1 + ½ ω·t about n = z: ∂E/∂n along t is ∫ L ω_t dω = ½ · 2π/3 = π/3,
        // and 0 along b (the floor on cos θ costs about 2% of it).
        let n = Vec3::Z;
        let (t, b) = tangent_frame(n);
        let mut rng = SplitMix64::for_point(1, 2, 3);
        let count = 400_000;
        let mut g = DVec3::ZERO;
        for _ in 0..count {
            let dir = cosine_direction(n, &mut rng);
            let x = PI * (1.0 + 0.5 * f64::from(dir.dot(t)));
            g += rotation_share(n, dir, [x; 3])[0];
        }
        g /= f64::from(count);
        let want = PI / 3.0;
        assert!(
            (g.dot(t.as_dvec3()) - want).abs() < 0.03 * want,
            "{g} against {want}"
        );
        assert!(g.dot(b.as_dvec3()).abs() < 0.03 * want, "{g}");
    }

    #[test]
    fn translation_gradient_points_towards_the_light_and_vanishes_when_uniform() {
        let n = Vec3::Z;
        let (t, _) = tangent_frame(n);
        let side = 4;
        let mut rng = SplitMix64::for_point(4, 5, 6);
        let dirs: Vec<Vec3> = (0..16)
            .map(|k| stratified_cosine_direction(n, k, 16, &mut rng))
            .collect();
        // Uniform radiance at any distances: no gradient.
        let uniform: Vec<([f64; 3], f64)> = dirs
            .iter()
            .enumerate()
            .map(|(k, _)| ([2.0; 3], 0.5 + k as f64 * 0.1))
            .collect();
        for g in translation(n, side, &uniform) {
            assert!(g.length() < 1e-12, "{g}");
        }
        // Surfaces at 1 m on the +t side, bright; nothing on the −t side: moving along +t
        // brings the bright half nearer, so E grows along t.
        let half: Vec<([f64; 3], f64)> = dirs
            .iter()
            .map(|d| {
                if d.dot(t) > 0.0 {
                    ([PI; 3], 1.0)
                } else {
                    ([0.0; 3], f64::INFINITY)
                }
            })
            .collect();
        let g = translation(n, side, &half)[0];
        assert!(
            g.dot(t.as_dvec3()) > 0.5 * g.length() && g.length() > 0.1,
            "{g}"
        );
    }

    #[test]
    fn a_gradient_the_rounds_agree_on_is_kept_and_one_they_do_not_is_shrunk() {
        let g = DVec3::new(1.0, -2.0, 0.5);
        let mut steady = GradientMean::default();
        let mut noisy = GradientMean::default();
        for r in 0..8 {
            steady.add([g * (1.0 + 0.01 * f64::from(r % 2)); 3], 16.0);
            // The same mean, but rounds that swing by ten times it.
            let swing = if r % 2 == 0 { 10.0 } else { -10.0 };
            noisy.add([g * (1.0 + swing); 3], 16.0);
        }
        let kept = steady.shrunk()[0];
        assert!((kept - g * 1.005).length() < 0.01 * g.length(), "{kept}");
        let shrunk = noisy.shrunk()[0];
        assert!(shrunk.length() < 0.2 * g.length(), "{shrunk}");
        // One round says nothing of its own noise.
        let mut one = GradientMean::default();
        one.add([g; 3], 16.0);
        assert_eq!(one.shrunk()[0], DVec3::ZERO);
    }

    #[test]
    fn a_round_of_more_rays_weighs_more() {
        let g = DVec3::new(1.0, 0.0, 0.0);
        let mut m = GradientMean::default();
        m.add([g; 3], 16.0);
        m.add([g * 3.0; 3], 256.0);
        // (16 · 1 + 256 · 3) / 272 before shrinking; the two rounds disagree a little.
        let mean = (16.0 + 256.0 * 3.0) / 272.0;
        let kept = m.shrunk()[0];
        assert!(kept.x < mean && kept.x > 0.9 * mean, "{kept}");
    }
}
