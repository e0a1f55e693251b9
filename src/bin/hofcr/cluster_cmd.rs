//! `hofcr cluster`: builds the face cluster hierarchy of every model and reports it.

use crate::progress::progress;
use crate::{ClusterArgs, Outcome, load_scene_reporting};
use hofcr::cluster::{ClusterWeights, build_scene};
use hofcr::output::write_json;

/// Runs `hofcr cluster`.
pub fn run(args: &ClusterArgs) -> hofcr::Result<Outcome> {
    let weights = match &args.cluster_weights {
        Some(w) => w.parse::<ClusterWeights>()?,
        None => ClusterWeights::default(),
    };
    if args.out.is_some() {
        return Ok(Outcome::NotImplemented(
            "writing .hfc model files (issue on performance and scale); --stats works".into(),
        ));
    }
    let scene = load_scene_reporting(&args.mesh)?;
    let total = scene
        .models
        .iter()
        .map(|m| m.mesh.triangle_count())
        .sum::<usize>() as u64;
    let bar = progress(total, "clustering");
    let (_, stats) = build_scene(&scene, &weights, &mut |done, _| {
        bar.set_position(done as u64)
    })?;
    bar.finish_and_clear();
    println!("triangles: {}", stats.triangles);
    println!("clusters: {}", stats.clusters);
    println!("depth: {}", stats.depth);
    println!("seconds: {:.3}", stats.seconds);
    println!("model_bytes: {}", stats.model_bytes);
    println!("bytes_per_triangle: {:.1}", stats.bytes_per_triangle);
    if let Some(path) = &args.stats {
        write_json(path, &stats)?;
    }
    Ok(Outcome::Done)
}
