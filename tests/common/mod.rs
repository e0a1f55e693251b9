//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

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
