//! The final gather (`--final-gather`): the irradiance at the output points recomputed from
//! the scene and the solved map — the light straight from the emitters exactly (Lambert's
//! formula and shadow rays, `direct`), and one bounce gathered from the map's radiosity
//! (`indirect`) — with a standard error per point. Build a [`FinalGather`] for a scene and
//! its map, then ask for [`FinalGather::vertices`], [`FinalGather::probes`] or
//! [`FinalGather::surface_points`] (an image's pixels) with [`GatherOptions`]. The method
//! and its error bar are in `docs/MATH.md` "Final gather".

mod cache;
mod direct;
mod gradient;
mod indirect;
mod options;
mod start;

pub use cache::CACHE_WAVES;
pub use indirect::MAX_SHORT_BOUNCES;
pub use options::{
    FinalGatherMode, GATHER_ROUND, GATHER_ROUNDS, GatherOptions, GatherStats, SHADOW_ROUNDS,
    SHADOW_STRATUM_FACTOR, next_gather_round,
};
pub use start::SurfacePoint;

use crate::error::{Error, Result};
use crate::mesh::Scene;
use crate::rgb::Rgb;
use crate::sampling::tangent_frame;
use crate::sampling::{PointEstimate, SplitMix64, StratifiedMean};
use crate::solution::{IrradianceMap, Probe, VertexTable};
use crate::visibility::{ExactVisibility, RayCounters};
use cache::{CachePoint, Computed, cached};
use direct::{Direct, EmitterTriangle, direct};
use glam::Vec3;
use gradient::{GradientMean, rotation_share, translation};
use indirect::Bounce;
use rayon::prelude::*;
use start::{Start, pick, probe_starts, surface_starts, vertex_starts};
use std::time::Instant;

/// The final gather of one scene and its solved map: the exact visibility of every triangle
/// and the table of emitting triangles.
pub struct FinalGather<'a> {
    scene: &'a Scene,
    map: &'a IrradianceMap,
    vis: ExactVisibility,
    /// Unit world normal per global triangle.
    normals: Vec<Vec3>,
    emitters: Vec<EmitterTriangle>,
    /// Cumulative emitted power (area × mean emittance) of `emitters`.
    emitter_cdf: Vec<f64>,
}

/// One point's gathered irradiance, and what it cost.
struct Gathered {
    estimate: PointEstimate,
    shadow_rays: u64,
    gather_rays: u64,
    at_cap: bool,
}

impl<'a> FinalGather<'a> {
    /// Prepares the gather: the BVH of all triangles and the emitter table. Fails when the
    /// map's instances and faces are not the scene's.
    pub fn new(scene: &'a Scene, map: &'a IrradianceMap) -> Result<FinalGather<'a>> {
        if !map.fits(scene) {
            return Err(Error::Option(format!(
                "final gather: the map's instances and faces are not those of the scene {}",
                scene.name
            )));
        }
        let vis = ExactVisibility::build(scene, None)?;
        let mut normals = Vec::with_capacity(vis.triangle_count());
        let mut emitters = Vec::new();
        for (i, inst) in scene.instances.iter().enumerate() {
            let mesh = &scene.model_of(inst).mesh;
            for f in 0..mesh.triangle_count() {
                let av = scene.world_area_vector(inst, f);
                let n = av.normalize_or_zero().as_vec3();
                normals.push(n);
                let e = scene.material(inst, f).emittance.0.map(f64::from);
                if e.iter().all(|c| c.is_finite()) && e.iter().any(|&c| c > 0.0) {
                    let g = vis.global_index(i as u32, f as u32);
                    if let Some(t) = g.and_then(|g| vis.triangle(g)) {
                        emitters.push(EmitterTriangle {
                            instance: i as u32,
                            face: f as u32,
                            corners: t.corners,
                            normal: n,
                            area: av.length(),
                            emittance: e,
                        });
                    }
                }
            }
        }
        let emitter_cdf = emitters
            .iter()
            .scan(0.0, |a, t| {
                *a += t.area * mean(&t.emittance);
                Some(*a)
            })
            .collect();
        Ok(FinalGather {
            scene,
            map,
            vis,
            normals,
            emitters,
            emitter_cdf,
        })
    }

    /// Emitting triangles the direct part integrates over.
    pub fn emitter_triangles(&self) -> usize {
        self.emitters.len()
    }

    /// The gathered irradiance (and its standard error) of every row of `table`, in
    /// parallel and deterministic for any thread count; `progress` is called with 1 after
    /// each row. Unused vertices get zeros.
    pub fn vertices(
        &self,
        table: &VertexTable,
        opts: &GatherOptions,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<(Vec<PointEstimate>, GatherStats)> {
        let rows = table.rows();
        let seeds: Vec<u64> = (0..rows.len() as u64).collect();
        self.points(opts, VERTEX_STREAM, &seeds, progress, |i, _| {
            let row = &rows[i];
            vertex_starts(&self.vis, row.position, table.faces_of(row))
        })
    }

    /// The rows `rows` of `table`, as [`FinalGather::vertices`] gathers them (each with the
    /// seed it has there, so a subset gives the same values as the full run where each
    /// point's value is its own: `direct`, or `full` without the cache; with the cache a
    /// point may be interpolated from other records).
    pub fn vertex_rows(
        &self,
        table: &VertexTable,
        rows: &[u32],
        opts: &GatherOptions,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<(Vec<PointEstimate>, GatherStats)> {
        let all = table.rows();
        let seeds: Vec<u64> = rows.iter().map(|&r| u64::from(r)).collect();
        self.points(opts, VERTEX_STREAM, &seeds, progress, |k, _| {
            let row = &all[rows[k] as usize];
            vertex_starts(&self.vis, row.position, table.faces_of(row))
        })
    }

    /// The gathered irradiance about each probe's normal at its nearest surface point (as
    /// `reference::MonteCarlo::probes` measures it).
    pub fn probes(
        &self,
        probes: &[Probe],
        opts: &GatherOptions,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<(Vec<PointEstimate>, GatherStats)> {
        let seeds: Vec<u64> = (0..probes.len() as u64).collect();
        self.points(opts, VERTEX_STREAM, &seeds, progress, |i, rc| {
            probe_starts(&self.vis, &self.normals, &probes[i], rc)
        })
    }

    /// The gathered irradiance at each surface point about its normal; point i is seeded
    /// by `seeds[i]` (an image passes its pixel indices) on a stream of its own, apart
    /// from the vertices'.
    pub fn surface_points(
        &self,
        points: &[SurfacePoint],
        seeds: &[u64],
        opts: &GatherOptions,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<(Vec<PointEstimate>, GatherStats)> {
        if seeds.len() != points.len() {
            return Err(Error::Option(format!(
                "final gather: {} surface points but {} seeds",
                points.len(),
                seeds.len()
            )));
        }
        self.points(opts, SURFACE_STREAM, seeds, progress, |i, _| {
            surface_starts(&self.vis, &self.normals, &points[i])
        })
    }

    /// Gathers `seeds.len()` points, point i from `starts(i)` with seed `seeds[i]` on the
    /// streams `stream` (direct) and `stream + 1` (indirect).
    fn points(
        &self,
        opts: &GatherOptions,
        stream: u64,
        seeds: &[u64],
        progress: &(dyn Fn(u64) + Sync),
        starts: impl Fn(usize, &mut RayCounters) -> Vec<(Start, f64)> + Sync,
    ) -> Result<(Vec<PointEstimate>, GatherStats)> {
        opts.check()?;
        let n = seeds.len();
        match opts.mode {
            FinalGatherMode::Off => {
                return Err(Error::setting(
                    "final-gather",
                    "off: there is nothing to gather",
                ));
            }
            FinalGatherMode::Direct if !self.map.has_direct_part() => {
                return Err(Error::setting(
                    "final-gather",
                    "direct reads the map's direct part, and this map has none (solve with \
                     SolveOptions::direct_part, as bake --final-gather direct does)",
                ));
            }
            _ => {}
        }
        let clock = Instant::now();
        // The direct part of every point, to half the target variance.
        let half = opts.target_error * std::f64::consts::FRAC_1_SQRT_2;
        let firsts: Vec<First> = (0..n)
            .into_par_iter()
            .map(|i| {
                let mut rc = RayCounters::default();
                let s = starts(i, &mut rc);
                let mut rng = SplitMix64::for_point(opts.seed, stream, seeds[i]);
                let mut shadow = RayCounters::default();
                let d = direct(&self.vis, &self.emitters, &s, half, &mut rng, &mut shadow);
                if opts.mode == FinalGatherMode::Direct {
                    progress(1);
                }
                (s, d, shadow.rays)
            })
            .collect();
        let mut out: Vec<Gathered> = firsts
            .iter()
            .map(|(_, d, rays)| Gathered {
                estimate: PointEstimate {
                    irradiance: d.irradiance,
                    std_error: d.variance.map(f64::sqrt),
                },
                shadow_rays: *rays,
                gather_rays: 0,
                at_cap: d.at_cap,
            })
            .collect();
        let mut records = n as u64;
        if opts.mode == FinalGatherMode::Direct {
            for ((s, _, _), g) in firsts.iter().zip(&mut out) {
                let ind = self.map_indirect(s);
                for (e, i) in g.estimate.irradiance.iter_mut().zip(ind) {
                    *e += i;
                }
            }
        } else {
            // Every point's first round: its own rays' scale for the cache, and the start
            // of its estimate where it is computed.
            let begun: Vec<Indirect> = (0..n)
                .into_par_iter()
                .map(|i| self.begin_indirect(&firsts[i].0, stream + 1, seeds[i], opts))
                .collect();
            let indirect = |i: usize| {
                let c = self.finish_indirect(&firsts[i].0, &firsts[i].1, begun[i].clone(), opts);
                progress(1);
                c
            };
            let computed: Vec<(PointEstimate, Extra)> = if opts.cache > 0.0 {
                let points: Vec<CachePoint> = firsts
                    .iter()
                    .zip(&begun)
                    .map(|((s, _, _), b)| place(s, b.harmonic_distance()))
                    .collect();
                let diagonal = f64::from(self.scene.bounds().diagonal());
                let (est, mut extras, counts) = cached(&points, opts.cache, diagonal, indirect);
                records = counts.records;
                // The interpolated points' first rounds count too.
                for (e, b) in extras.iter_mut().zip(&begun) {
                    if e.rays == 0 {
                        e.rays = b.rc.rays;
                    }
                }
                est.into_iter().zip(extras).collect()
            } else {
                (0..n)
                    .into_par_iter()
                    .map(|i| {
                        let c = indirect(i);
                        (c.estimate, c.extra)
                    })
                    .collect()
            };
            for (g, (ind, extra)) in out.iter_mut().zip(computed) {
                g.gather_rays = extra.rays;
                g.at_cap |= extra.at_cap;
                for c in 0..3 {
                    g.estimate.irradiance[c] += ind.irradiance[c];
                    g.estimate.std_error[c] =
                        (g.estimate.std_error[c].powi(2) + ind.std_error[c].powi(2)).sqrt();
                }
            }
        }
        let mut stats = GatherStats {
            mode: opts.mode.to_string(),
            points: n as u64,
            records,
            ..GatherStats::default()
        };
        let mut rel_sum = 0.0;
        let mut lit = 0u64;
        for g in &out {
            stats.shadow_rays += g.shadow_rays;
            stats.gather_rays += g.gather_rays;
            stats.points_at_cap += u64::from(g.at_cap);
            let m = mean(&g.estimate.irradiance);
            if m > 0.0 {
                let r = mean(&g.estimate.std_error) / m;
                rel_sum += r;
                lit += 1;
                stats.max_relative_std_error = stats.max_relative_std_error.max(r);
            }
        }
        stats.mean_relative_std_error = if lit > 0 { rel_sum / lit as f64 } else { 0.0 };
        stats.seconds = clock.elapsed().as_secs_f64();
        Ok((out.into_iter().map(|g| g.estimate).collect(), stats))
    }

    /// The map's indirect part at the starts, as the vertex irradiance averages it.
    fn map_indirect(&self, starts: &[(Start, f64)]) -> [f64; 3] {
        let mut out = [0.0; 3];
        for (s, w) in starts {
            let ind = self
                .map
                .indirect_irradiance(s.instance, s.face, s.x.as_dvec3(), s.receiver_normal)
                .unwrap_or(Rgb::ZERO);
            for (o, i) in out.iter_mut().zip(ind.0) {
                *o += w * f64::from(i);
            }
        }
        out
    }

    /// The first round of the indirect part at one point (two stratified rounds of
    /// [`GATHER_ROUND`] rays).
    fn begin_indirect(
        &self,
        starts: &[(Start, f64)],
        stream: u64,
        index: u64,
        opts: &GatherOptions,
    ) -> Indirect {
        let mut state = Indirect {
            rng: SplitMix64::for_point(opts.seed, stream, index),
            acc: StratifiedMean::default(),
            rc: RayCounters::default(),
            inverse_distance: 0.0,
            rotation: GradientMean::default(),
            translation: GradientMean::default(),
        };
        self.indirect_rounds(starts, &mut state, 2, GATHER_ROUND, opts);
        state
    }

    /// `rounds` more stratified rounds of indirect rays at a point.
    fn indirect_rounds(
        &self,
        starts: &[(Start, f64)],
        state: &mut Indirect,
        rounds: u32,
        size: u64,
        opts: &GatherOptions,
    ) {
        if starts.is_empty() {
            return;
        }
        let bounce = Bounce {
            scene: self.scene,
            map: self.map,
            vis: &self.vis,
            normals: &self.normals,
            emitters: &self.emitters,
            emitter_cdf: &self.emitter_cdf,
            bounces: opts.bounces,
        };
        let side = (size as f64).sqrt() as usize;
        let mut round = Vec::with_capacity(size as usize);
        // A round's cells are one hemisphere's when its samples' starts share a frame (a
        // vertex's faces about one normal); the translation gradient compares them. Where
        // every start shares the first's frame, every round does.
        let n = starts[0].0.receiver_normal;
        let frame = tangent_frame(n);
        let shares_frame = |s: &Start| same_frame(frame, tangent_frame(s.receiver_normal));
        let all_share = starts.iter().all(|(s, _)| shares_frame(s));
        for _ in 0..rounds {
            round.clear();
            let mut rotation = [glam::DVec3::ZERO; 3];
            let mut one_frame = true;
            for k in 0..size {
                let s = pick(starts, &mut state.rng);
                one_frame &= all_share || shares_frame(s);
                let (x, t, dir) = bounce.sample(s, (k, size), &mut state.rng, &mut state.rc);
                state.acc.add(x);
                state.inverse_distance += 1.0 / t;
                for (g, r) in rotation
                    .iter_mut()
                    .zip(rotation_share(s.receiver_normal, dir, x))
                {
                    *g += r / size as f64;
                }
                round.push((x, t));
            }
            state.rotation.add(rotation, size as f64);
            if one_frame {
                state
                    .translation
                    .add(translation(n, side, &round), size as f64);
            }
        }
    }

    /// The indirect part at one point from its first round: more rounds until the point's
    /// stated error (with its direct part `d`) is below the target or the cap is reached.
    fn finish_indirect(
        &self,
        starts: &[(Start, f64)],
        d: &Direct,
        mut state: Indirect,
        opts: &GatherOptions,
    ) -> Computed<Extra> {
        let mut at_cap = false;
        if !starts.is_empty() {
            loop {
                let ind = state.acc.estimate();
                let total = mean(&d.irradiance) + mean(&ind.irradiance);
                let var = mean(&d.variance) + mean(&ind.std_error.map(|s| s * s));
                if var <= (opts.target_error * total).powi(2) {
                    break;
                }
                let Some(size) = next_gather_round(state.acc.count, opts.max_gather_rays) else {
                    at_cap = true;
                    break;
                };
                self.indirect_rounds(starts, &mut state, 1, size, opts);
            }
        }
        Computed {
            estimate: state.acc.estimate(),
            harmonic_distance: state.harmonic_distance(),
            rotation: state.rotation.shrunk(),
            translation: state.translation.shrunk(),
            extra: Extra {
                rays: state.rc.rays,
                at_cap,
            },
        }
    }
}

/// An indirect estimate under way at one point.
#[derive(Clone)]
struct Indirect {
    rng: SplitMix64,
    acc: StratifiedMean,
    rc: RayCounters,
    inverse_distance: f64,
    /// Its rounds' rotation gradients ∂E/∂n (`gradient::rotation_share`).
    rotation: GradientMean,
    /// Its rounds' translation gradients ∇_t E (`gradient::translation`).
    translation: GradientMean,
}

impl Indirect {
    /// The harmonic mean distance of its rays so far (infinite when none hit).
    fn harmonic_distance(&self) -> f64 {
        self.acc.count as f64 / self.inverse_distance
    }
}

/// Two tangent frames within about 2.5° of each other, axis by axis.
fn same_frame(a: (Vec3, Vec3), b: (Vec3, Vec3)) -> bool {
    a.0.dot(b.0) > 0.999 && a.1.dot(b.1) > 0.999
}

/// The random streams of vertices and probes (direct; indirect is the next).
const VERTEX_STREAM: u64 = 3;
/// The random streams of surface points (direct; indirect is the next).
const SURFACE_STREAM: u64 = 5;

/// A point's starts (with their weights), its direct part and the shadow rays it took.
type First = (Vec<(Start, f64)>, Direct, u64);

/// What an indirect computation reports besides its estimate.
#[derive(Clone, Copy, Debug, Default)]
struct Extra {
    rays: u64,
    at_cap: bool,
}

/// A point's place for the cache: the weighted mean of its starts and of their normals,
/// and its rays' harmonic mean distance `radius`.
fn place(starts: &[(Start, f64)], radius: f64) -> CachePoint {
    let mut x = glam::DVec3::ZERO;
    let mut n = Vec3::ZERO;
    for (s, w) in starts {
        x += s.x.as_dvec3() * *w;
        n += s.receiver_normal * *w as f32;
    }
    CachePoint {
        x: x.as_vec3(),
        n: n.normalize_or_zero(),
        radius,
    }
}

/// The mean of three channels.
fn mean(x: &[f64; 3]) -> f64 {
    (x[0] + x[1] + x[2]) / 3.0
}
