//! `hofcr cluster`: builds the face cluster hierarchy of every model and reports it; with
//! `--out MODEL.hfc`, writes the one model of a single-mesh source with its hierarchy.

use crate::progress::progress;
use crate::{ClusterArgs, Outcome, load_scene_reporting};
use hofcr::cluster::{ClusterWeights, build_scene, check_clustering_memory};
use hofcr::model::{hfc_model, write_hfc};
use hofcr::output::write_json;

/// Runs `hofcr cluster`.
pub fn run(args: &ClusterArgs) -> hofcr::Result<Outcome> {
    let weights = match &args.cluster_weights {
        Some(w) => w.parse::<ClusterWeights>()?,
        None => ClusterWeights::default(),
    };
    let loaded = load_scene_reporting(&args.mesh)?;
    let scene = &loaded.scene;
    if args.out.is_some() {
        // Refused before the build: a .hfc file holds one model.
        hfc_model(scene)?;
    }
    let total = scene
        .models
        .iter()
        .map(|m| m.mesh.triangle_count())
        .sum::<usize>() as u64;
    check_clustering_memory(scene, &loaded.prebuilt)?;
    let bar = progress(total, "clustering");
    let (hierarchies, stats) = build_scene(scene, &loaded.prebuilt, &weights, &mut |done, _| {
        bar.set_position(done as u64)
    })?;
    bar.finish_and_clear();
    println!("triangles: {}", stats.triangles);
    println!("clusters: {}", stats.clusters);
    println!("depth: {}", stats.depth);
    println!("seconds: {:.3}", stats.seconds);
    println!("model_bytes: {}", stats.model_bytes);
    println!("bytes_per_triangle: {:.1}", stats.bytes_per_triangle);
    if let (Some(out), Some(h)) = (&args.out, hierarchies.first()) {
        let bytes = write_hfc(out, scene, h, &weights)?;
        println!("wrote: {} ({bytes} bytes)", out.display());
    }
    if let Some(path) = &args.stats {
        write_json(path, &stats)?;
    }
    Ok(Outcome::Done)
}
