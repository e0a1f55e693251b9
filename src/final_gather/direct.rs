//! The direct irradiance at a point from every emitting triangle, exact but for visibility:
//! Lambert's formula over the triangle clipped to the receiver's half-spaces gives the
//! unoccluded part, and stratified shadow rays the visible fraction, weighted by the point
//! kernel (a ratio estimator: exact where the emitter is wholly visible or wholly hidden),
//! with more rays only in penumbrae (`docs/MATH.md` "Final gather").

use super::options::{SHADOW_ROUNDS, SHADOW_STRATUM_FACTOR};
use super::start::{Start, pick};
use crate::sampling::{SplitMix64, stratified_on_triangle};
use crate::transport::polygon_irradiance_vector;
use crate::visibility::{ExactVisibility, RayCounters};
use glam::{DVec3, Vec3};

/// An emitting triangle.
#[derive(Clone, Copy, Debug)]
pub(crate) struct EmitterTriangle {
    pub(crate) instance: u32,
    pub(crate) face: u32,
    pub(crate) corners: [Vec3; 3],
    pub(crate) normal: Vec3,
    pub(crate) area: f64,
    pub(crate) emittance: [f64; 3],
}

/// The part of polygon `p` where (y − x)·n ≥ 0 (Sutherland–Hodgman against one plane).
fn clip(p: &[DVec3], x: DVec3, n: DVec3) -> Vec<DVec3> {
    let mut out = Vec::with_capacity(p.len() + 1);
    for i in 0..p.len() {
        let (a, b) = (p[i], p[(i + 1) % p.len()]);
        let (da, db) = ((a - x).dot(n), (b - x).dot(n));
        if da >= 0.0 {
            out.push(a);
        }
        if (da >= 0.0) != (db >= 0.0) {
            out.push(a + (b - a) * (da / (da - db)));
        }
    }
    out
}

/// The unoccluded irradiance factor of triangle `t` of unit radiosity at start `s`: the
/// triangle clipped to the half-spaces of the receiver normal and the face normal, then
/// n_r · Lambert's vector (`transport::polygon_irradiance_vector`).
fn unoccluded(s: &Start, t: &EmitterTriangle) -> f64 {
    let x = s.x.as_dvec3();
    let mut poly: Vec<DVec3> = t.corners.iter().map(|c| c.as_dvec3()).collect();
    poly = clip(&poly, x, s.receiver_normal.as_dvec3());
    if s.face_normal != s.receiver_normal {
        poly = clip(&poly, x, s.face_normal.as_dvec3());
    }
    if poly.len() < 3 {
        return 0.0;
    }
    s.receiver_normal
        .as_dvec3()
        .dot(polygon_irradiance_vector(x, &poly))
        .max(0.0)
}

/// The direct irradiance at a point and its stated error.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Direct {
    /// Irradiance per channel (W/m²).
    pub(crate) irradiance: [f64; 3],
    /// Its variance per channel (W²/m⁴).
    pub(crate) variance: [f64; 3],
    /// True when some triangle ran its last round of [`SHADOW_ROUNDS`] and stayed above its
    /// share of the target.
    pub(crate) at_cap: bool,
}

/// The shadow samples of one emitter triangle, round by round (kernel k, visibility v), and
/// the ratio estimator V = Σ k v / Σ k of the visible fraction.
#[derive(Default)]
struct Ratio {
    /// Per round, its samples in stratum order.
    rounds: Vec<Vec<(f64, bool)>>,
    k: f64,
    kv: f64,
}

impl Ratio {
    fn begin_round(&mut self, n: u64) {
        self.rounds.push(Vec::with_capacity(n as usize));
    }

    fn add(&mut self, k: f64, visible: bool) {
        self.k += k;
        if visible {
            self.kv += k;
        }
        if let Some(r) = self.rounds.last_mut() {
            r.push((k, visible));
        }
    }

    /// V and its variance by the delta method with collapsed strata: z = k (v − V) per
    /// sample, var(V) ≈ Σ_pairs (z_a − z_b)² / (Σ k)² over neighbouring strata pairs of each
    /// round (each round is a stratified sample, so the i.i.d. formula would overstate it).
    fn visible(&self) -> (f64, f64) {
        if self.k <= 0.0 {
            return (0.0, 0.0);
        }
        let v = self.kv / self.k;
        let z = |(k, vis): (f64, bool)| k * (f64::from(u8::from(vis)) - v);
        let mut s = 0.0;
        for r in &self.rounds {
            for pair in r.chunks_exact(2) {
                let d = z(pair[0]) - z(pair[1]);
                s += d * d;
            }
        }
        (v, s / (self.k * self.k))
    }
}

/// The direct irradiance at the starts `starts` (weights summing to 1: a vertex's faces by
/// area, or one start) from `emitters`, its variance below (`target` × the unoccluded total)²
/// where the caps allow: each triangle's share of the target is its share of the unoccluded
/// total.
pub(crate) fn direct(
    vis: &ExactVisibility,
    emitters: &[EmitterTriangle],
    starts: &[(Start, f64)],
    target: f64,
    rng: &mut SplitMix64,
    rc: &mut RayCounters,
) -> Direct {
    let mut out = Direct::default();
    // The unoccluded factor per emitter (weighted over the starts) and the total.
    let factors: Vec<f64> = emitters
        .iter()
        .map(|t| starts.iter().map(|(s, w)| w * unoccluded(s, t)).sum())
        .collect();
    let mean = |e: &[f64; 3]| (e[0] + e[1] + e[2]) / 3.0;
    let total: f64 = emitters
        .iter()
        .zip(&factors)
        .map(|(t, f)| f * mean(&t.emittance))
        .sum();
    if total <= 0.0 {
        return out;
    }
    for (t, &f) in emitters.iter().zip(&factors) {
        let share = f * mean(&t.emittance);
        if share <= 0.0 {
            continue;
        }
        // Its variance may be (target · total)² · share / total.
        let allowed = target * target * total * share;
        let mut ratio = Ratio::default();
        // The first round whose strata cover at most SHADOW_STRATUM_FACTOR of form factor.
        let mut r = SHADOW_ROUNDS
            .iter()
            .position(|&n| f <= n as f64 * SHADOW_STRATUM_FACTOR)
            .unwrap_or(SHADOW_ROUNDS.len() - 1)
            .min(2);
        loop {
            let round = SHADOW_ROUNDS[r];
            ratio.begin_round(round);
            for k in 0..round {
                let s = pick(starts, rng);
                let y = stratified_on_triangle(&t.corners, k, round, rng);
                let d = y - s.x;
                let r2 = f64::from(d.length_squared());
                let dir = d.normalize_or_zero();
                let cos_r = f64::from(s.receiver_normal.dot(dir));
                let cos_f = f64::from(s.face_normal.dot(dir));
                let cos_y = -f64::from(t.normal.dot(dir));
                if !(cos_r > 0.0 && cos_f > 0.0 && cos_y > 0.0 && r2 > 0.0) {
                    ratio.add(0.0, false);
                    continue;
                }
                let excl = s.towards(t.instance, t.face);
                let visible = !vis.occluded(s.x, y, &excl, rc);
                ratio.add(cos_r * cos_y / r2, visible);
            }
            let (v, var) = ratio.visible();
            let var_e = share * share * var;
            if var_e <= allowed || v <= 0.0 || v >= 1.0 {
                break;
            }
            if r + 1 == SHADOW_ROUNDS.len() {
                out.at_cap = true;
                break;
            }
            r += 1;
        }
        let (v, var) = ratio.visible();
        for c in 0..3 {
            let e = t.emittance[c] * f;
            out.irradiance[c] += e * v;
            out.variance[c] += e * e * var;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clip_keeps_the_front_part() {
        let p = [
            DVec3::new(-1.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
        ];
        let q = clip(&p, DVec3::ZERO, DVec3::X);
        // The part with x ≥ 0: (0, 0) (1, 0) (1, 1) (0, 0.5), of area 3/4.
        let area: f64 = 0.5
            * (0..q.len())
                .map(|i| q[i].cross(q[(i + 1) % q.len()]).z)
                .sum::<f64>();
        assert!(q.len() == 4 && (area - 0.75).abs() < 1e-12, "{area} {q:?}");
    }

    #[test]
    fn ratio_estimator_is_exact_when_all_visible_or_hidden() {
        for vis in [true, false] {
            let mut r = Ratio::default();
            r.begin_round(4);
            for k in [0.5, 1.0, 2.0, 1.5] {
                r.add(k, vis);
            }
            assert_eq!(r.visible(), (if vis { 1.0 } else { 0.0 }, 0.0));
        }
    }
}
