//! Surface error of a hierarchical solver (shooting or gathering) against cached Monte Carlo
//! probes (`docs/VALIDATION.md`), with its time, its peak heap and its stored links:
//!
//! ```text
//! cargo run --release --example shoot_accuracy -- SCENE PROBES.csv PAIR LINK_ERROR [exact|multires] [shoot|gather]
//! cargo run --release --example shoot_accuracy -- builtin:cornell tests/data/cornell-probes.csv linear/quadratic 1e-4 exact
//! cargo run --release --example shoot_accuracy -- scenes/venus-room.toml target/hofcr-cache/venus-room-*-probes.csv constant/linear 1e-3 multires gather
//! ```
//!
//! prints the relative surface error of the irradiance luminance at the probes, the leaves,
//! elements, links evaluated and stored, the bytes of the stored links, rays, iterations,
//! the preparation's and the solve's seconds, and the peak heap of the solve above the heap
//! held before it (a counting allocator; the hierarchies and the visibility structure are
//! built before and not counted).

use hofcr::basis::BasisPair;
use hofcr::cluster::ClusterWeights;
use hofcr::reference::{Yardstick, read_reference_probes};
use hofcr::solution::IrradianceMap;
use hofcr::solver::{PreparedScene, SolveOptions, SolverKind, VisibilityKind};
use std::path::Path;

#[global_allocator]
static ALLOCATOR: hofcr::heap::CountingAllocator = hofcr::heap::CountingAllocator;

fn main() -> hofcr::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 5 {
        eprintln!(
            "usage: shoot_accuracy SCENE PROBES.csv PAIR LINK_ERROR [exact|multires] [shoot|gather]"
        );
        std::process::exit(2);
    }
    let loaded = hofcr::model::load_scene(&args[1])?;
    let scene = loaded.scene;
    let reference = read_reference_probes(Path::new(&args[2]))?;
    let pair: BasisPair = args[3]
        .parse()
        .map_err(|e| hofcr::Error::Option(format!("{e}")))?;
    let link_error: f64 = args[4]
        .parse()
        .map_err(|_| hofcr::Error::Option(format!("bad link error '{}'", args[4])))?;
    let visibility = match args.get(5).map(String::as_str) {
        Some("exact") => VisibilityKind::Exact,
        _ => VisibilityKind::Multires,
    };
    let solver = match args.get(6).map(String::as_str) {
        Some("gather") => SolverKind::Gather,
        _ => SolverKind::Shoot,
    };
    let options = SolveOptions {
        solver,
        link_error,
        visibility,
        ..SolveOptions::default()
    };
    let prepared = PreparedScene::with_prebuilt(
        &scene,
        &loaded.prebuilt,
        &options,
        &ClusterWeights::default(),
        &mut |_, _| {},
    )?;
    let before = hofcr::heap::start_peak();
    let r = prepared.run(pair, &options, None, &mut |_| {})?;
    let peak = hofcr::heap::peak_heap_bytes().saturating_sub(before);
    let map = IrradianceMap::from(r.leaves);
    let measured = Yardstick::new(&scene, &reference)?.error(&map)?;
    let (err, ratio) = (measured.relative, measured.mean_ratio);
    let s = &r.stats;
    println!(
        "{} {} {pair} link error {link_error:e} {visibility}: error {:.2}% (mean ratio {ratio:.3}), \
         {} leaves, {} elements, {} links evaluated, {} stored ({} link bytes, {:.0} B/link), \
         {} rays, {} iterations, preprocess {:.2} s, solve {:.2} s, solution {} B, \
         peak heap of the solve {} B",
        args[1],
        s.solver,
        100.0 * err,
        s.leaf_elements,
        s.elements,
        s.links,
        s.links_stored,
        s.link_bytes,
        s.link_bytes as f64 / s.links_stored.max(1) as f64,
        s.rays,
        s.iterations,
        s.preprocess_seconds,
        s.solve_seconds,
        s.solution_bytes,
        peak
    );
    Ok(())
}
