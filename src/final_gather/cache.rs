//! An irradiance cache for the indirect part (after Ward, Rubinstein & Clear 1988, with
//! Ward & Heckbert's 1992 gradients): records computed at some output points, the rest
//! interpolated as Σ w_i (E_i + (n − n_i)·g_rot,i + (x − x_i)·g_trans,i) / Σ w_i over the
//! records whose weight w_i(x) = 1 / (‖x − x_i‖ / R_i + √(1 − n·n_i)) passes 1/a, where
//! those weights sum to at least [`CACHE_OVERLAP`] / a, R_i the
//! harmonic mean distance of the record's rays (its surroundings' scale: small near
//! contacts and corners, where the indirect light varies), at most E_i / |g_trans,i|.
//! Deterministic and parallel: each point's own first rays bound the reach of the records
//! near it (see [`CachePoint`]); records are made in waves, each wave's candidates the
//! lowest-numbered uncovered point of every cell of a grid that halves each wave, computed
//! in parallel, so every choice depends only on earlier waves; the last wave computes
//! every point still uncovered (`docs/MATH.md` "Final gather").

use crate::sampling::PointEstimate;
use glam::{DVec3, Vec3};
use rayon::prelude::*;
use std::collections::HashMap;

/// A point is covered when its records' weights sum to at least this over a: two records
/// at the edge of their reach, or one well inside it. With 1 (Ward's rule) a point near a
/// lone record's edge takes that record's value alone, and each record's noise shows as a
/// disc in a gathered image.
pub const CACHE_OVERLAP: f64 = 2.0;

/// Waves before the last (each halves the cell, from a scene diagonal / 8).
pub const CACHE_WAVES: u32 = 10;

/// Where an output point is, which way it faces, and the harmonic mean distance of its own
/// first round of rays: a record reaches it only within a · min(R_i, R_x), so a point in a
/// crevice next to an open record (under a lamp's housing, at a contact) is not given the
/// open record's light.
#[derive(Clone, Copy, Debug)]
pub(crate) struct CachePoint {
    pub(crate) x: Vec3,
    pub(crate) n: Vec3,
    pub(crate) radius: f64,
}

/// A computed indirect estimate and the harmonic mean distance of its rays (infinite when
/// none hit).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Computed<T> {
    pub(crate) estimate: PointEstimate,
    pub(crate) harmonic_distance: f64,
    /// The estimate's rotation gradient per channel (∂E/∂n, tangent to the point's normal).
    pub(crate) rotation: [DVec3; 3],
    /// Its translation gradient per channel (∇_t E, in the point's tangent plane).
    pub(crate) translation: [DVec3; 3],
    /// Whatever else the computation reports (ray counts).
    pub(crate) extra: T,
}

/// One wave's grid: its cell size and, per cell, the records made in it.
type Grid = (f64, HashMap<[i64; 3], Vec<u32>>);

struct Record {
    x: DVec3,
    n: DVec3,
    /// R_i clamped to its wave's cell / a, so that a record reaches at most one cell.
    radius: f64,
    estimate: PointEstimate,
    rotation: [DVec3; 3],
    translation: [DVec3; 3],
}

/// What the cache did.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct CacheCounts {
    pub(crate) records: u64,
    pub(crate) waves: u32,
}

/// The indirect estimate at every point: records by `compute(i)` at some, the rest
/// interpolated, with accuracy `a` over a scene of diagonal `diagonal`. Returns the
/// estimates, the extras of every computed point (in point order) and the counts.
pub(crate) fn cached<T: Send + Copy + Default>(
    points: &[CachePoint],
    a: f64,
    diagonal: f64,
    compute: impl Fn(usize) -> Computed<T> + Sync,
) -> (Vec<PointEstimate>, Vec<T>, CacheCounts) {
    let mut out = vec![None::<PointEstimate>; points.len()];
    let mut extras = vec![T::default(); points.len()];
    let mut records: Vec<Record> = Vec::new();
    // Per wave its cell size and grid (cell → record ids).
    let mut grids: Vec<Grid> = Vec::new();
    let mut counts = CacheCounts::default();
    let cell_of = |x: Vec3, h: f64| cell(x.as_dvec3(), h);
    for wave in 0..=CACHE_WAVES {
        let last = wave == CACHE_WAVES;
        let h = diagonal / 8.0 / f64::from(1u32 << wave);
        // The uncovered points: interpolate the rest from the records so far.
        let pending: Vec<usize> = (0..points.len()).filter(|&i| out[i].is_none()).collect();
        if pending.is_empty() {
            break;
        }
        counts.waves = wave + 1;
        let looked: Vec<Option<PointEstimate>> = pending
            .par_iter()
            .map(|&i| interpolate(&points[i], a, &records, &grids))
            .collect();
        let mut uncovered = Vec::new();
        for (&i, e) in pending.iter().zip(looked) {
            match e {
                Some(e) => out[i] = Some(e),
                None => uncovered.push(i),
            }
        }
        // This wave's candidates: the lowest-numbered uncovered point of each cell.
        let candidates: Vec<usize> = if last {
            uncovered
        } else {
            let mut first: HashMap<[i64; 3], usize> = HashMap::new();
            for &i in &uncovered {
                first.entry(cell_of(points[i].x, h)).or_insert(i);
            }
            let mut c: Vec<usize> = first.into_values().collect();
            c.sort_unstable();
            c
        };
        let computed: Vec<Computed<T>> = candidates.par_iter().map(|&i| compute(i)).collect();
        let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
        for (&i, c) in candidates.iter().zip(computed) {
            out[i] = Some(c.estimate);
            extras[i] = c.extra;
            counts.records += 1;
            if last {
                continue;
            }
            let p = points[i];
            grid.entry(cell_of(p.x, h))
                .or_default()
                .push(records.len() as u32);
            records.push(Record {
                x: p.x.as_dvec3(),
                n: p.n.as_dvec3(),
                radius: c.harmonic_distance.min(h / a).min(gradient_scale(&c)),
                estimate: c.estimate,
                rotation: c.rotation,
                translation: c.translation,
            });
        }
        grids.push((h, grid));
    }
    let estimates = out.into_iter().map(Option::unwrap_or_default).collect();
    (estimates, extras, counts)
}

/// The distance over which a record's translation gradient changes its estimate by all
/// of it, E / |∇_t E| (channel means; infinite without a gradient): its reach is at most
/// a times that, so no record is extrapolated by more than a of its value (Tabellion &
/// Lamorlette 2004).
fn gradient_scale<T>(c: &Computed<T>) -> f64 {
    let e = c.estimate.irradiance.iter().sum::<f64>();
    let g = c.translation.iter().map(|g| g.length()).sum::<f64>();
    if g > 0.0 { e / g } else { f64::INFINITY }
}

/// The grid cell of cell size `h` holding `x`.
fn cell(x: DVec3, h: f64) -> [i64; 3] {
    (x / h).floor().to_array().map(|v| v as i64)
}

/// Σ w_i (E_i + (n − n_i)·g_rot,i + (x − x_i)·g_trans,i) / Σ w_i over the records with
/// w_i > 1/a (clamped at 0), the standard error combined with the same weights; None when
/// the weights sum to less than [`CACHE_OVERLAP`] / a.
fn interpolate(
    p: &CachePoint,
    a: f64,
    records: &[Record],
    grids: &[Grid],
) -> Option<PointEstimate> {
    let (x, n) = (p.x.as_dvec3(), p.n.as_dvec3());
    let mut ids: Vec<u32> = Vec::new();
    for (h, grid) in grids {
        let c = cell(x, *h);
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let k = [c[0] + dx, c[1] + dy, c[2] + dz];
                    if let Some(v) = grid.get(&k) {
                        ids.extend_from_slice(v);
                    }
                }
            }
        }
    }
    // A fixed order of summation whatever the grids' iteration order.
    ids.sort_unstable();
    let mut wsum = 0.0;
    let mut e = [0.0f64; 3];
    let mut var = [0.0f64; 3];
    let mut weights = Vec::new();
    for &id in &ids {
        let r = &records[id as usize];
        let radius = r.radius.min(p.radius).max(1e-300);
        let d = (x - r.x).length() / radius + (1.0 - n.dot(r.n)).max(0.0).sqrt();
        if d < a {
            let w = 1.0 / d.max(1e-9);
            weights.push((w, id));
            wsum += w;
        }
    }
    if weights.is_empty() || wsum < CACHE_OVERLAP / a {
        return None;
    }
    for (w, id) in weights {
        let rec = &records[id as usize];
        let r = &rec.estimate;
        let f = w / wsum;
        let (turn, shift) = (n - rec.n, x - rec.x);
        for c in 0..3 {
            let g = turn.dot(rec.rotation[c]) + shift.dot(rec.translation[c]);
            e[c] += f * (r.irradiance[c] + g);
            var[c] += f * f * r.std_error[c] * r.std_error[c];
        }
    }
    Some(PointEstimate {
        irradiance: e.map(|v| v.max(0.0)),
        std_error: var.map(f64::sqrt),
    })
}
