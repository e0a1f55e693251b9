//! Face cluster hierarchy build times (issue 3): `cluster::build_scene` on
//! `builtin:sculpture` at 10K, 100K and 1M triangles (every model of the scene; 10 samples,
//! the 1M case ≈ 10 s a sample) and `ClusterHierarchy::build` on the shared Venus and bunny
//! scans (`../shared/data`, each skipped with a message when absent); prints the clusters,
//! depth and bytes per triangle of each. Memory per triangle is `benches/memory.rs`.
//!
//! `cargo bench --bench cluster -- --warm-up-time 1 --measurement-time 5` (one size:
//! `cargo bench --bench cluster -- 'sculpture/100000$'`).

mod common;

use criterion::{Criterion, criterion_group, criterion_main};
use hofcr::cluster::{ClusterHierarchy, ClusterWeights, build_scene};
use hofcr::mesh::{load_scene, read_ply};
use std::hint::black_box;

fn sculpture(c: &mut Criterion) {
    let mut g = c.benchmark_group("cluster/sculpture");
    g.sample_size(10);
    for n in common::ALL_SIZES {
        let scene = load_scene(&common::sculpture(n)).expect("built-in scene");
        let w = ClusterWeights::default();
        let (_, stats) = build_scene(&scene, &[], &w, &mut |_, _| {}).expect("builds");
        eprintln!(
            "sculpture:{n}: {} triangles, {} clusters, depth {}, {:.1} bytes/triangle",
            stats.triangles, stats.clusters, stats.depth, stats.bytes_per_triangle
        );
        g.bench_function(format!("{n}"), |b| {
            b.iter(|| black_box(build_scene(&scene, &[], &w, &mut |_, _| {}).expect("builds")))
        });
    }
    g.finish();
}

fn scans(c: &mut Criterion) {
    let mut g = c.benchmark_group("cluster/scan");
    g.sample_size(10);
    for file in ["venus.ply", "bunny.ply"] {
        let Some(path) = common::shared_data(file, &format!("cluster/scan/{file}")) else {
            continue;
        };
        let mesh = read_ply(&path).expect("readable scan").0;
        let w = ClusterWeights::default();
        let h = ClusterHierarchy::build(&mesh, &w).expect("builds");
        eprintln!(
            "{file}: {} triangles, depth {}, {:.1} bytes/triangle",
            mesh.triangle_count(),
            h.depth(),
            h.model_bytes() as f64 / mesh.triangle_count() as f64
        );
        g.bench_function(file, |b| {
            b.iter(|| black_box(ClusterHierarchy::build(&mesh, &w).expect("builds")))
        });
    }
    g.finish();
}

criterion_group!(benches, sculpture, scans);
criterion_main!(benches);
