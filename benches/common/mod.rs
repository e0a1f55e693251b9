//! Setup shared by several benches (`mod common;` in each): the sculpture sizes, the shared
//! scans under `../shared/data` (skipped with a printed reason when absent), and a prepared
//! scene at the default options.
//!
//! Not every bench uses every item.
#![allow(dead_code)]

use hofcr::cluster::ClusterWeights;
use hofcr::mesh::Scene;
use hofcr::solver::{PreparedScene, SolveOptions};
use std::path::{Path, PathBuf};

/// The environment variable that adds the 1M-triangle sculpture where a bench gates it
/// (its setup takes minutes on a small machine): `HOFCR_BENCH_1M=1`.
pub const BIG_VAR: &str = "HOFCR_BENCH_1M";

/// True when [`BIG_VAR`] is set to something other than `0` or empty.
pub fn big_enabled() -> bool {
    std::env::var(BIG_VAR).is_ok_and(|v| !v.is_empty() && v != "0")
}

/// `builtin:sculpture` sizes: 10K and 100K triangles, and 1M when [`BIG_VAR`] is set
/// (printing once that it is left out otherwise).
pub fn gated_sizes(bench: &str) -> Vec<usize> {
    let mut sizes = vec![10_000, 100_000];
    if big_enabled() {
        sizes.push(1_000_000);
    } else {
        eprintln!("{bench}: sculpture:1000000 skipped (set {BIG_VAR}=1 to include it)");
    }
    sizes
}

/// `builtin:sculpture` sizes always run: 10K, 100K and 1M triangles.
pub const ALL_SIZES: [usize; 3] = [10_000, 100_000, 1_000_000];

/// The scene spec of the sculpture room at `n` triangles.
pub fn sculpture(n: usize) -> String {
    format!("builtin:sculpture:{n}")
}

/// A short label for a triangle count: `10k`, `100k`, `1000k`.
pub fn label(n: usize) -> String {
    format!("{}k", n / 1000)
}

/// The crate's root folder.
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// `../shared/data/<file>` when it exists; otherwise prints why `what` is skipped and
/// returns `None`.
pub fn shared_data(file: &str, what: &str) -> Option<PathBuf> {
    let path = root().join("../shared/data").join(file);
    if path.exists() {
        Some(path)
    } else {
        eprintln!("{what}: skipped, {} is absent", path.display());
        None
    }
}

/// The Venus room (`scenes/venus-room.toml`) spec when its scan exists (printing the reason
/// otherwise).
pub fn venus_room(what: &str) -> Option<String> {
    shared_data("venus.ply", what)?;
    Some(
        root()
            .join("scenes/venus-room.toml")
            .to_string_lossy()
            .into_owned(),
    )
}

/// The cluster hierarchies and visibility structure of `options` for `scene`.
pub fn prepare_with<'s>(scene: &'s Scene, options: &SolveOptions) -> PreparedScene<'s> {
    PreparedScene::new(scene, options, &ClusterWeights::default(), &mut |_, _| {})
        .expect("the scene prepares")
}

/// [`prepare_with`] at the default options (exact visibility).
pub fn prepare(scene: &Scene) -> PreparedScene<'_> {
    prepare_with(scene, &SolveOptions::default())
}

/// A rayon pool of `threads` threads.
pub fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a thread pool")
}
