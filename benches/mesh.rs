//! Scene input: generating the sculpture surface at 10K, 100K and 1M triangles, loading
//! `builtin:sculpture:1000000`, reading the PLY scans (bunny, Venus, dragon) and a 100K
//! OBJ (10 samples each).
//!
//! `cargo bench --bench mesh` (scans under `../shared/data` are skipped when absent).

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use hofcr::error::Source;
use hofcr::mesh::{Mesh, load_scene, read_obj, read_ply, sculpture_surface, write_obj};
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

fn sculpture(c: &mut Criterion) {
    let mut g = c.benchmark_group("sculpture_generate");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    for n in [10_000usize, 100_000, 1_000_000] {
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, &n| {
            b.iter(|| Mesh::new(&Source("bench".into()), sculpture_surface(black_box(n))).unwrap())
        });
    }
    g.finish();
    let mut g = c.benchmark_group("scene_load");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    g.bench_function("builtin:sculpture:1000000", |b| {
        b.iter(|| load_scene(black_box("builtin:sculpture:1000000")).unwrap())
    });
    g.finish();
}

fn scans(c: &mut Criterion) {
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data");
    let mut g = c.benchmark_group("ply_read");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    for name in ["bunny.ply", "venus.ply", "dragon.ply"] {
        let p = data.join(name);
        if !p.exists() {
            eprintln!("skipped: {} is absent", p.display());
            continue;
        }
        g.bench_function(name, |b| b.iter(|| read_ply(black_box(&p)).unwrap()));
    }
    g.finish();

    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("sculpture.obj");
    let mesh = Mesh::new(&Source("bench".into()), sculpture_surface(100_000)).unwrap();
    write_obj(&obj, &mesh).unwrap();
    let mut g = c.benchmark_group("obj_read");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    g.bench_function("sculpture_100k", |b| {
        b.iter(|| read_obj(black_box(&obj)).unwrap())
    });
    g.finish();
}

criterion_group!(benches, sculpture, scans);
criterion_main!(benches);
