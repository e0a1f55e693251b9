//! The direct irradiance at a point from every emitting triangle, exact but for visibility:
//! Lambert's formula over the triangle clipped to the receiver's half-spaces gives the
//! unoccluded part, and stratified shadow rays spread over the emitting triangles by their
//! unoccluded shares the visible fraction, weighted by the point kernel (a ratio estimator:
//! exact where the emitters are wholly visible or wholly hidden), with more rays only in
//! penumbrae (`docs/MATH.md` "Final gather").

use super::options::{SHADOW_ROUNDS, SHADOW_STRATUM_FACTOR};
use super::start::{Start, pick};
use crate::sampling::{SplitMix64, on_triangle_at, stratum};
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
    /// True when the point ran its last round of [`SHADOW_ROUNDS`] and stayed above the
    /// target.
    pub(crate) at_cap: bool,
}

/// The shadow samples of a point, round by round: per sample its weight w (the kernel
/// over the kernel's mean on its triangle), its emitter's colour c (emittance over its
/// channel mean) and its visibility v; the ratio estimator R_c = Σ w c_c v / Σ w c_c of the
/// visible fraction per channel.
#[derive(Default)]
struct Ratio {
    /// Per round, its samples in stratum order.
    rounds: Vec<Vec<(f64, [f64; 3], bool)>>,
    wc: [f64; 3],
    wcv: [f64; 3],
}

impl Ratio {
    fn begin_round(&mut self, n: u64) {
        self.rounds.push(Vec::with_capacity(n as usize));
    }

    fn add(&mut self, w: f64, colour: [f64; 3], visible: bool) {
        for ((wc, wcv), c) in self.wc.iter_mut().zip(&mut self.wcv).zip(colour) {
            *wc += w * c;
            if visible {
                *wcv += w * c;
            }
        }
        if let Some(r) = self.rounds.last_mut() {
            r.push((w, colour, visible));
        }
    }

    /// R_c and its variance per channel by the delta method with collapsed strata:
    /// z = w c (v − R) per sample, var(R) ≈ Σ_pairs (z_a − z_b)² / (Σ w c)² over
    /// neighbouring strata pairs of each round (each round is a stratified sample, so the
    /// i.i.d. formula would overstate it), but never below [`shadow_edge`]'s bound: a
    /// shadow's edge that runs between the pairs leaves every pair agreeing.
    fn visible(&self) -> ([f64; 3], [f64; 3]) {
        let mut r = [0.0; 3];
        let mut var = [0.0; 3];
        for c in 0..3 {
            if self.wc[c] <= 0.0 {
                continue;
            }
            r[c] = self.wcv[c] / self.wc[c];
            let z = |(w, col, vis): (f64, [f64; 3], bool)| {
                w * col[c] * (f64::from(u8::from(vis)) - r[c])
            };
            let mut s = 0.0;
            let mut edge = 0.0;
            for round in &self.rounds {
                for pair in round.chunks_exact(2) {
                    let d = z(pair[0]) - z(pair[1]);
                    s += d * d;
                }
                edge += shadow_edge(round, c);
            }
            var[c] = s.max(edge) / (self.wc[c] * self.wc[c]);
        }
        (r, var)
    }
}

/// The variance a shadow's edge leaves in one round (in units of (w c)², channel `c`):
/// where a stratum's visibility differs from its neighbour's in u or in v (the round's
/// square grid, sample k at (k mod side, k / side)), the edge runs through one of the two,
/// at a place that is as likely anywhere in it, so that stratum's v is a Bernoulli draw
/// with p uniform: E[p (1 − p)] = 1/6, for the mean (w c)² of the two. Samples of no weight
/// (below a horizon the unoccluded factor already clips) are left out.
fn shadow_edge(round: &[(f64, [f64; 3], bool)], c: usize) -> f64 {
    let n = round.len();
    let side = (n as f64).sqrt().round() as usize;
    if side * side != n || side < 2 {
        return 0.0;
    }
    let wc = |k: usize| (round[k].0 * round[k].1[c]).powi(2);
    let mut edge = 0.0;
    for k in 0..n {
        let (i, j) = (k % side, k / side);
        let right = (i + 1 < side).then_some(k + 1);
        let up = (j + 1 < side).then_some(k + side);
        for m in [right, up].into_iter().flatten() {
            let (a, b) = (round[k], round[m]);
            if a.0 > 0.0 && b.0 > 0.0 && a.2 != b.2 {
                edge += (wc(k) + wc(m)) / 2.0 / 6.0;
            }
        }
    }
    edge
}

/// An emitting triangle that reaches a point.
struct Lit {
    /// Its index in the emitters.
    emitter: usize,
    /// Its unoccluded factor f (weighted over the point's starts).
    factor: f64,
    /// f ē, its share of the unoccluded total.
    share: f64,
    /// The shares up to and with it.
    upto: f64,
    /// Its emittance over its channel mean.
    colour: [f64; 3],
}

/// The direct irradiance at the starts `starts` (weights summing to 1: a vertex's faces by
/// area, or one start) from `emitters`, its variance below (`target` × the unoccluded
/// total)² where the caps allow. One ratio estimator covers every emitting triangle: a
/// stratified round of shadow rays is spread over the triangles by their unoccluded share
/// (a stratum's v walks the shares' cumulative sum, then the triangle; u is the warp's
/// radius on it), so a light of many triangles costs what one triangle does.
pub(crate) fn direct(
    vis: &ExactVisibility,
    emitters: &[EmitterTriangle],
    starts: &[(Start, f64)],
    target: f64,
    rng: &mut SplitMix64,
    rc: &mut RayCounters,
) -> Direct {
    let mut out = Direct::default();
    let mean = |e: &[f64; 3]| (e[0] + e[1] + e[2]) / 3.0;
    let mut lit: Vec<Lit> = Vec::new();
    let mut total = 0.0;
    let mut unoccluded_rgb = [0.0; 3];
    let mut form_factor = 0.0;
    for (k, t) in emitters.iter().enumerate() {
        let f: f64 = starts.iter().map(|(s, w)| w * unoccluded(s, t)).sum();
        let share = f * mean(&t.emittance);
        if share > 0.0 {
            total += share;
            form_factor += f;
            for (u, e) in unoccluded_rgb.iter_mut().zip(t.emittance) {
                *u += f * e;
            }
            lit.push(Lit {
                emitter: k,
                factor: f,
                share,
                upto: total,
                colour: t.emittance.map(|e| e / mean(&t.emittance)),
            });
        }
    }
    if total <= 0.0 {
        return out;
    }
    let allowed = (target * total).powi(2);
    let mut ratio = Ratio::default();
    // The first round whose strata cover at most SHADOW_STRATUM_FACTOR of form factor.
    let mut r = SHADOW_ROUNDS
        .iter()
        .position(|&n| form_factor <= n as f64 * SHADOW_STRATUM_FACTOR)
        .unwrap_or(SHADOW_ROUNDS.len() - 1)
        .min(2);
    let (v, var) = loop {
        let round = SHADOW_ROUNDS[r];
        ratio.begin_round(round);
        for j in 0..round {
            let (u, v) = stratum(j, round, rng);
            // The triangle whose share holds v, and v's place within it (neighbouring strata,
            // the pairs of the error estimate, differ in u, the warp's radius).
            let at = v * total;
            let l = &lit[lit.partition_point(|l| l.upto <= at).min(lit.len() - 1)];
            let t = &emitters[l.emitter];
            let within = ((at - (l.upto - l.share)) / l.share).clamp(0.0, 1.0);
            let y = on_triangle_at(&t.corners, u, within);
            let colour = l.colour;
            let s = pick(starts, rng);
            let d = y - s.x;
            let r2 = f64::from(d.length_squared());
            let dir = d.normalize_or_zero();
            let cos_r = f64::from(s.receiver_normal.dot(dir));
            let cos_f = f64::from(s.face_normal.dot(dir));
            let cos_y = -f64::from(t.normal.dot(dir));
            if !(cos_r > 0.0 && cos_f > 0.0 && cos_y > 0.0 && r2 > 0.0) {
                ratio.add(0.0, colour, false);
                continue;
            }
            let excl = s.towards(t.instance, t.face);
            let visible = !vis.occluded(s.x, y, &excl, rc);
            // The kernel over its mean on the triangle, (1/π) ∫ k dA / A = f / A.
            let w = cos_r * cos_y / r2 / std::f64::consts::PI * t.area / l.factor;
            ratio.add(w, colour, visible);
        }
        let (v, var) = ratio.visible();
        let var_e: f64 = (0..3)
            .map(|c| unoccluded_rgb[c] * unoccluded_rgb[c] * var[c])
            .sum::<f64>()
            / 3.0;
        let vm = mean(&v);
        if var_e <= allowed || vm <= 0.0 || vm >= 1.0 {
            break (v, var);
        }
        if r + 1 == SHADOW_ROUNDS.len() {
            out.at_cap = true;
            break (v, var);
        }
        r += 1;
    };
    for c in 0..3 {
        out.irradiance[c] = unoccluded_rgb[c] * v[c];
        out.variance[c] = unoccluded_rgb[c] * unoccluded_rgb[c] * var[c];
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
                r.add(k, [0.5, 1.0, 1.5], vis);
            }
            assert_eq!(r.visible(), ([if vis { 1.0 } else { 0.0 }; 3], [0.0; 3]));
        }
    }

    #[test]
    fn a_shadow_edge_between_the_pairs_still_states_an_error() {
        // A 4 × 4 round, the strata of u < ½ hidden: every collapsed pair (k, k + 1) agrees,
        // so the pairs alone would state no error for a half-hidden light.
        let mut r = Ratio::default();
        r.begin_round(16);
        for k in 0..16 {
            r.add(1.0, [1.0; 3], k % 4 >= 2);
        }
        let (v, var) = r.visible();
        assert_eq!(v, [0.5; 3]);
        // The edge between two columns: 4 neighbours differ, 1/6 each, over (Σ w c)² = 256.
        for var in var {
            assert!((var - 4.0 / 6.0 / 256.0).abs() < 1e-12, "{var}");
        }
        // No edge, no error: a round that agrees everywhere but for weight.
        let mut r = Ratio::default();
        r.begin_round(16);
        for k in 0..16 {
            r.add(1.0 + f64::from(k), [1.0; 3], true);
        }
        assert_eq!(r.visible().1, [0.0; 3]);
    }
}
