//! `hofcr reference`: the Monte Carlo yardstick (docs/CLI.md, docs/VALIDATION.md).

use crate::progress::progress;
use crate::{Outcome, ReferenceArgs, load_scene_reporting};
use hofcr::mesh::Rgb;
use hofcr::reference::{McOptions, MonteCarlo, PointEstimate, write_reference_probes};
use hofcr::solution::{
    ExtraColumns, STANDARD_ERROR_COLUMNS, VertexTable, default_probes_out, read_probes,
    write_vertex_csv,
};
use std::time::Instant;

/// The irradiance and standard-error columns of a list of estimates.
fn split(est: &[PointEstimate]) -> (Vec<Rgb>, Vec<Rgb>) {
    est.iter()
        .map(|e| (e.irradiance_rgb(), e.std_error_rgb()))
        .unzip()
}

/// Runs `hofcr reference` (the scene is loaded and the thread pool set by the caller's
/// checks; `--out` is known to be a .csv).
pub fn run(args: &ReferenceArgs) -> hofcr::Result<Outcome> {
    let start = Instant::now();
    // Read the probes first, so a bad probe file fails before the long run.
    let probes = match &args.probes {
        Some(p) => Some(read_probes(p)?),
        None => None,
    };
    let scene = load_scene_reporting(&args.scene)?.scene;
    let opts = McOptions {
        samples: args.samples,
        seed: args.seed.unwrap_or(McOptions::default().seed),
        ..McOptions::default()
    };
    let mc = MonteCarlo::new(&scene)?;
    let table = VertexTable::new(&scene);
    let prep = start.elapsed().as_secs_f64();
    eprintln!(
        "reference: {} triangles, {} vertex rows, BVH {} nodes, prepared in {prep:.3} s",
        scene.triangle_count(),
        table.len(),
        mc.visibility().node_count()
    );

    let t = Instant::now();
    let bar = progress(table.len() as u64, "vertices");
    let (est, mut rays) = mc.vertices(&table, &opts, &|k| bar.inc(k))?;
    bar.finish_and_clear();
    let vertex_seconds = t.elapsed().as_secs_f64();
    let vertex_samples =
        table.rows().iter().filter(|r| !r.is_unused()).count() as u64 * opts.samples;
    let (irr, se) = split(&est);
    write_vertex_csv(
        &args.out,
        &table,
        &irr,
        Some(ExtraColumns {
            names: STANDARD_ERROR_COLUMNS,
            values: &se,
        }),
    )?;
    println!(
        "vertices: {} rows x {} samples in {vertex_seconds:.3} s ({:.0} samples/s)",
        table.len(),
        opts.samples,
        vertex_samples as f64 / vertex_seconds.max(1e-9)
    );

    if let (Some(probes), Some(path)) = (probes, &args.probes) {
        let out = args
            .probes_out
            .clone()
            .unwrap_or_else(|| default_probes_out(path));
        let t = Instant::now();
        let bar = progress(probes.len() as u64, "probes");
        let (pest, prays) = mc.probes(&probes, &opts, &|k| bar.inc(k))?;
        bar.finish_and_clear();
        let s = t.elapsed().as_secs_f64();
        write_reference_probes(&out, &probes, &pest)?;
        rays.merge(&prays);
        println!(
            "probes: {} x {} samples in {s:.3} s ({:.0} samples/s) -> {}",
            probes.len(),
            opts.samples,
            (probes.len() as u64 * opts.samples) as f64 / s.max(1e-9),
            out.display()
        );
    }
    let total = start.elapsed().as_secs_f64();
    println!(
        "rays: {} ({:.0} rays/s), node tests {}, triangle tests {}; total {total:.3} s -> {}",
        rays.rays,
        rays.rays as f64 / (total - prep).max(1e-9),
        rays.node_tests,
        rays.triangle_tests,
        args.out.display()
    );
    Ok(Outcome::Done)
}
