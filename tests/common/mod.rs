//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

/// Runs the `hofcr` binary with `args`.
pub fn hofcr(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hofcr"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// A run's standard error, as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The path of a scan in `../shared/data`, or `None` (with a printed reason) when absent.
pub fn shared_mesh(name: &str) -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data")
        .join(name);
    if p.exists() {
        Some(p)
    } else {
        println!(
            "skipped: {} is absent (the shared scans are not here)",
            p.display()
        );
        None
    }
}

/// Writes `text` to `name` inside `dir` and returns the path.
pub fn write(dir: &std::path::Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// A shooting solve with the default cluster weights and no progress reporting.
pub fn shoot(
    scene: &hofcr::mesh::Scene,
    pair: hofcr::basis::BasisPair,
    options: &hofcr::solver::SolveOptions,
) -> hofcr::solver::ShootingResult {
    hofcr::solver::shoot_scene(
        scene,
        pair,
        options,
        &hofcr::cluster::ClusterWeights::default(),
        &mut |_, _| {},
        &mut |_| {},
    )
    .unwrap()
}

/// A gathering solve with the default cluster weights and no progress reporting.
pub fn gather(
    scene: &hofcr::mesh::Scene,
    pair: hofcr::basis::BasisPair,
    options: &hofcr::solver::SolveOptions,
) -> hofcr::solver::GatheringResult {
    hofcr::solver::gather_scene(
        scene,
        pair,
        options,
        &hofcr::cluster::ClusterWeights::default(),
        &mut |_, _| {},
        &mut |_| {},
    )
    .unwrap()
}

/// A small corner for the dense comparisons: a 1 m floor and wall (4×4 grids of triangle
/// pairs, ρ = 0.6) under a 0.3 m square light of 10 W/m².
pub fn corner_scene() -> hofcr::mesh::Scene {
    let dir = tempfile::tempdir().unwrap();
    let toml = write(
        dir.path(),
        "corner.toml",
        "[[object]]\nname = \"floor\"\nrectangle = { corner = [0, 0, 0], edge_u = [1, 0, 0], edge_v = [0, 1, 0], subdivisions = 4 }\n\
         material = { reflectance = [0.6, 0.6, 0.6] }\n\
         [[object]]\nname = \"wall\"\nrectangle = { corner = [0, 0, 0], edge_u = [0, 1, 0], edge_v = [0, 0, 1], subdivisions = 4 }\n\
         material = { reflectance = [0.6, 0.6, 0.6] }\n\
         [[light]]\ncorner = [0.3, 0.3, 0.9]\nedge_u = [0.0, 0.3, 0.0]\nedge_v = [0.3, 0.0, 0.0]\nemittance = [10.0, 10.0, 10.0]\n",
    );
    hofcr::mesh::load_scene(toml.to_str().unwrap()).unwrap()
}

/// The dense solver's map of `scene` (at most 4 096 elements, exact visibility `vis`).
pub fn dense_map(
    scene: &hofcr::mesh::Scene,
    pair: hofcr::basis::BasisPair,
    vis: &hofcr::visibility::ExactVisibility,
) -> hofcr::display::IrradianceMap {
    let options = hofcr::solver::SolveOptions {
        max_elements: Some(4096),
        visibility: hofcr::solver::VisibilityKind::Exact,
        ..hofcr::solver::SolveOptions::default()
    };
    hofcr::solver::solve_dense(scene, pair, &options, vis)
        .unwrap()
        .0
}

/// Runs `f` on a rayon pool of `threads` threads (the determinism tests).
pub fn on_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}
