//! Face cluster hierarchy build times (issue 3): `builtin:sculpture` at 10K, 100K and 1M
//! triangles (every model of the scene) and the shared Venus and bunny scans; prints the
//! bytes per triangle of each. Run with
//! `cargo bench --bench cluster -- --warm-up-time 1 --measurement-time 5`.

use criterion::{Criterion, criterion_group, criterion_main};
use hofcr::cluster::{ClusterHierarchy, ClusterWeights, build_scene};
use hofcr::mesh::{load_scene, read_ply};
use std::hint::black_box;
use std::path::Path;

fn sculpture(c: &mut Criterion) {
    let mut g = c.benchmark_group("cluster/sculpture");
    g.sample_size(10);
    for n in [10_000usize, 100_000, 1_000_000] {
        let scene = load_scene(&format!("builtin:sculpture:{n}")).expect("built-in scene");
        let w = ClusterWeights::default();
        let (_, stats) = build_scene(&scene, &w, &mut |_, _| {}).expect("builds");
        eprintln!(
            "sculpture:{n}: {} triangles, {} clusters, depth {}, {:.1} bytes/triangle",
            stats.triangles, stats.clusters, stats.depth, stats.bytes_per_triangle
        );
        g.bench_function(format!("{n}"), |b| {
            b.iter(|| black_box(build_scene(&scene, &w, &mut |_, _| {}).expect("builds")))
        });
    }
    g.finish();
}

fn scans(c: &mut Criterion) {
    let mut g = c.benchmark_group("cluster/scan");
    g.sample_size(10);
    for file in ["venus.ply", "bunny.ply"] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../shared/data")
            .join(file);
        if !path.exists() {
            eprintln!("skipped: {} is absent", path.display());
            continue;
        }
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
