//! Surface error of the shooting solver against cached Monte Carlo probes (DESIGN §6):
//!
//! ```text
//! cargo run --release --example shoot_accuracy -- SCENE PROBES.csv PAIR LINK_ERROR [exact|multires]
//! cargo run --release --example shoot_accuracy -- builtin:cornell tests/data/cornell-probes.csv linear/quadratic 1e-4 exact
//! ```
//!
//! prints the relative surface error of the irradiance luminance at the probes, the leaves,
//! elements, links, rays, iterations and the solve's seconds (single thread).

use hofcr::basis::BasisPair;
use hofcr::cluster::ClusterWeights;
use hofcr::display::probe_irradiance;
use hofcr::reference::{read_reference_probes, relative_surface_error};
use hofcr::solver::{SolveOptions, VisibilityKind, shoot_scene};
use hofcr::visibility::ExactVisibility;
use std::path::Path;

fn main() -> hofcr::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 5 {
        eprintln!("usage: shoot_accuracy SCENE PROBES.csv PAIR LINK_ERROR [exact|multires]");
        std::process::exit(2);
    }
    let scene = hofcr::mesh::load_scene(&args[1])?;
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
    let options = SolveOptions {
        link_error,
        visibility,
        ..SolveOptions::default()
    };
    let r = shoot_scene(
        &scene,
        pair,
        &options,
        &ClusterWeights::default(),
        &mut |_, _| {},
        &mut |_| {},
    )?;
    let probes: Vec<_> = reference.iter().map(|p| p.probe).collect();
    let nearest = ExactVisibility::build(&scene, None)?;
    let estimate: Vec<[f64; 3]> = probe_irradiance(&r.map, &nearest, &probes)
        .into_iter()
        .map(|c| c.0.map(f64::from))
        .collect();
    let truth: Vec<[f64; 3]> = reference.iter().map(|p| p.irradiance).collect();
    let err = relative_surface_error(&truth, &estimate)?;
    let mean = |v: &[[f64; 3]]| v.iter().map(hofcr::reference::luminance).sum::<f64>();
    let ratio = mean(&estimate) / mean(&truth);
    println!(
        "{} {pair} link error {link_error:e} {visibility}: error {:.2}% (mean ratio {ratio:.3}), {} leaves, {} elements, \
         {} links, {} rays, {} iterations, preprocess {:.2} s, solve {:.2} s",
        args[1],
        100.0 * err,
        r.stats.leaf_elements,
        r.stats.elements,
        r.stats.links,
        r.stats.rays,
        r.stats.iterations,
        r.stats.preprocess_seconds,
        r.stats.solve_seconds
    );
    Ok(())
}
