//! `hofcr demo`: the main job (`docs/VALIDATION.md` "Scenes") — bake `builtin:sculpture` (100 940 triangles) with
//! the shooting solver for constant/linear and linear/quadratic, write an image of each, a
//! `.ply` and a `.glb` of the first, and print what it cost.

use crate::bake_cmd::{Renderer, Shading, camera_for, write_outputs};
use crate::progress::{peak_heap_bytes, progress};
use crate::{Outcome, load_scene_reporting};
use hofcr::bake::VertexValues;
use hofcr::basis::BasisPair;
use hofcr::cluster::ClusterWeights;
use hofcr::solution::{IrradianceMap, VertexTable};
use hofcr::solver::{PreparedScene, SolveOptions};
use std::path::Path;
use std::time::Instant;

/// The demo scene.
const SCENE: &str = "builtin:sculpture";

/// Runs `hofcr demo --out DIR`.
pub fn run(out: &Path) -> hofcr::Result<Outcome> {
    let start = Instant::now();
    std::fs::create_dir_all(out).map_err(|e| hofcr::Error::write(out, e))?;
    let scene = load_scene_reporting(SCENE)?.scene;
    let load = start.elapsed().as_secs_f64();
    let options = SolveOptions::default();
    let bar = progress(scene.triangle_count() as u64, "clusters");
    let prepared =
        PreparedScene::new(&scene, &options, &ClusterWeights::default(), &mut |d, _| {
            bar.set_position(d as u64)
        })?;
    bar.finish_and_clear();
    let cluster_stats = prepared.cluster_stats();
    println!(
        "demo: {SCENE}, {} triangles: load {load:.3} s, cluster hierarchy {:.3} s ({} clusters, \
         {:.1} MB), {} visibility {:.3} s",
        scene.triangle_count(),
        cluster_stats.seconds,
        cluster_stats.clusters,
        cluster_stats.model_bytes as f64 / 1e6,
        options.visibility,
        prepared.seconds() - cluster_stats.seconds
    );
    let camera = camera_for(&scene, None);
    for (k, pair) in [BasisPair::ConstantLinear, BasisPair::LinearQuadratic]
        .into_iter()
        .enumerate()
    {
        let name = format!("demo-{}-{}", pair.radiosity(), pair.irradiance());
        let r = prepared.run(pair, &options, None, &mut |_| {})?;
        let map = IrradianceMap::from(r.leaves);
        let mut outs = vec![out.join(format!("{name}.png"))];
        if k == 0 {
            outs.push(out.join(format!("{name}.ply")));
            outs.push(out.join(format!("{name}.glb")));
        }
        let t = Instant::now();
        let table = VertexTable::new(&scene);
        write_outputs(
            &scene,
            SCENE,
            &map,
            &table,
            &VertexValues::from_map(&map, &table),
            &outs,
            &camera,
            [1280, 720],
            &Shading::Map(Renderer::Software),
        )?;
        let s = &r.stats;
        println!(
            "{pair}: solve {:.3} s ({} iterations, {}), {} elements, {} leaves, {} links, \
             {} rays, solution {:.2} MB (formula {:.2} MB); outputs {:.3} s -> {}",
            s.solve_seconds,
            s.iterations,
            if s.converged {
                "converged"
            } else {
                "NOT converged"
            },
            s.elements,
            s.leaf_elements,
            s.links,
            s.rays,
            s.solution_bytes as f64 / 1e6,
            s.formula_bytes as f64 / 1e6,
            t.elapsed().as_secs_f64(),
            outs.iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    println!(
        "total {:.3} s, peak heap {:.1} MB",
        start.elapsed().as_secs_f64(),
        peak_heap_bytes() as f64 / 1e6
    );
    Ok(Outcome::Done)
}
