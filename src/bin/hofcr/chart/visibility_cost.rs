//! The visibility half of chart (b): exact rays against the multiresolution visibility at each
//! sculpture size (issue 22 item 4), the measurement behind `--visibility`'s default. Per
//! size: the cost of one ray through each structure (one thread, random surface-point pairs
//! as in `benches/multires.rs`), its preprocessing, its model bytes, and the solve time and
//! rays of each pair at the defaults otherwise.

use hofcr::basis::BasisPair;
use hofcr::cluster::ClusterWeights;
use hofcr::mesh::Scene;
use hofcr::reference::surface_segments;
use hofcr::solver::{PreparedScene, SolveOptions, VisibilityKind};
use hofcr::visibility::{ExactVisibility, Exclusion, RayCounters, Visibility};
use std::time::Instant;

/// Segments timed per structure.
const RAYS: usize = 100_000;

/// Timed passes over the segments; the median is kept.
const PASSES: usize = 3;

/// One visibility kind's figures at one size.
pub struct KindCost {
    /// Seconds per ray, one thread (median of [`PASSES`]).
    pub ray_seconds: f64,
    /// The structure's preprocessing (hierarchies and visibility), seconds.
    pub preprocess_seconds: f64,
    /// Model bytes (hierarchies and visibility, as `--stats` counts them).
    pub model_bytes: u64,
    /// Per pair: solve seconds and rays.
    pub solves: Vec<(f64, u64)>,
}

/// Random surface-point pairs (uniform by area, seed 42), ends moved off their surfaces (by
/// an exact structure built for it and dropped).
pub fn segments(scene: &Scene) -> hofcr::Result<Vec<[glam::Vec3; 2]>> {
    let exact = ExactVisibility::build(scene, None)?;
    Ok(surface_segments(scene, &exact, RAYS, 42))
}

/// Median seconds per ray of `vis` over `pairs`, one thread.
pub fn ray_seconds(vis: &dyn Visibility, pairs: &[[glam::Vec3; 2]]) -> f64 {
    let mut passes: Vec<f64> = (0..PASSES)
        .map(|_| {
            let mut rc = RayCounters::default();
            let t = Instant::now();
            let sum: f32 = pairs
                .iter()
                .map(|[x, y]| vis.transmittance(*x, *y, &Exclusion::NONE, &mut rc))
                .sum();
            std::hint::black_box(sum);
            t.elapsed().as_secs_f64() / pairs.len() as f64
        })
        .collect();
    passes.sort_by(f64::total_cmp);
    passes[PASSES / 2]
}

/// The figures of `scene` prepared afresh with `kind` (the other options `options`): its ray
/// cost over `segments`, its preprocessing and model bytes, and a solve of each of `pairs`.
pub fn prepared_cost(
    scene: &Scene,
    kind: VisibilityKind,
    options: &SolveOptions,
    pairs: &[BasisPair],
    segments: &[[glam::Vec3; 2]],
) -> hofcr::Result<KindCost> {
    let o = SolveOptions {
        visibility: kind,
        ..*options
    };
    let prepared = PreparedScene::new(scene, &o, &ClusterWeights::default(), &mut |_, _| {})?;
    let mut solves = Vec::new();
    let mut model_bytes = 0;
    for &pair in pairs {
        let r = prepared.run(pair, &o, None, &mut |_| {})?;
        model_bytes = r.stats.model_bytes;
        solves.push((r.stats.solve_seconds, r.stats.rays));
    }
    Ok(KindCost {
        ray_seconds: ray_seconds(prepared.visibility(), segments),
        preprocess_seconds: prepared.seconds(),
        model_bytes,
        solves,
    })
}
