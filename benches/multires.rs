//! Multiresolution against exact visibility: rays per second (transmittance of 20 000
//! random segments between surface points, fixed seed, one thread; exact and multires at
//! node spacings 0.05 and 0.2 |x − y|) on `builtin:sculpture` at 10K, 100K and 1M triangles
//! (groups `sculpture_10k`, `sculpture_100k`, `sculpture_1000k`) and on
//! `scenes/venus-room.toml` when `../shared/data/venus.ply` exists (skipped with a message
//! otherwise). Before each group it prints the work per ray (node and triangle tests) and
//! the mean |τ_multires − τ_exact| over the segments.
//!
//! `cargo bench --bench multires -- --warm-up-time 1 --measurement-time 3` (one size:
//! `cargo bench --bench multires -- sculpture_100k`).

mod common;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use glam::Vec3;
use hofcr::cluster::{ClusterWeights, build_scene};
use hofcr::mesh::{Scene, load_scene};
use hofcr::reference::surface_segments;
use hofcr::visibility::{
    ExactVisibility, Exclusion, MultiresVisibility, NodeSpacing, RayCounters, Visibility,
};
use std::hint::black_box;
use std::time::Duration;

/// Segments per iteration.
const RAYS: usize = 20_000;

/// The relative node spacings measured: the default and a coarser one.
const SPACINGS: [f32; 2] = [0.05, 0.2];

/// Σ τ over the pairs (the benchmarked loop).
fn total(vis: &dyn Visibility, pairs: &[[Vec3; 2]], rc: &mut RayCounters) -> f32 {
    pairs
        .iter()
        .map(|[x, y]| vis.transmittance(*x, *y, &Exclusion::NONE, rc))
        .sum()
}

fn bench_scene(c: &mut Criterion, label: &str, scene: &Scene) {
    let exact = ExactVisibility::build(scene, None).unwrap();
    let (h, _) = build_scene(scene, &[], &ClusterWeights::default(), &mut |_, _| {}).unwrap();
    // Random surface-point pairs (uniform by area, seed 42), ends moved off their surfaces.
    let pairs = surface_segments(scene, &exact, RAYS, 42);
    let mut rc = RayCounters::default();
    let reference: Vec<f32> = pairs
        .iter()
        .map(|[x, y]| exact.transmittance(*x, *y, &Exclusion::NONE, &mut rc))
        .collect();
    eprintln!(
        "{label}: {} triangles; exact: {:.1} node tests, {:.1} triangle tests per ray",
        scene.triangle_count(),
        rc.node_tests as f64 / RAYS as f64,
        rc.triangle_tests as f64 / RAYS as f64
    );
    let multires: Vec<MultiresVisibility> = SPACINGS
        .iter()
        .map(|&s| {
            MultiresVisibility::new(scene, h.clone(), None, 1.0)
                .unwrap()
                .with_spacing(NodeSpacing::Relative(s))
        })
        .collect();
    for (mv, s) in multires.iter().zip(SPACINGS) {
        let mut rc = RayCounters::default();
        let err: f64 = pairs
            .iter()
            .zip(&reference)
            .map(|([x, y], r)| {
                f64::from((mv.transmittance(*x, *y, &Exclusion::NONE, &mut rc) - r).abs())
            })
            .sum::<f64>()
            / RAYS as f64;
        eprintln!(
            "{label}: multires κ = 1, h = {s} |x − y|: {:.1} node tests, {:.1} triangle tests \
             per ray, mean |τ − τ_exact| = {err:.4}",
            rc.node_tests as f64 / RAYS as f64,
            rc.triangle_tests as f64 / RAYS as f64
        );
    }
    let mut g = c.benchmark_group(label);
    g.sample_size(10).measurement_time(Duration::from_secs(3));
    g.throughput(Throughput::Elements(RAYS as u64));
    g.bench_with_input(BenchmarkId::new("exact", RAYS), &pairs, |b, p| {
        b.iter(|| total(black_box(&exact), p, &mut RayCounters::default()))
    });
    for (mv, s) in multires.iter().zip(SPACINGS) {
        g.bench_with_input(
            BenchmarkId::new(format!("multires_h{s}"), RAYS),
            &pairs,
            |b, p| b.iter(|| total(black_box(mv), p, &mut RayCounters::default())),
        );
    }
    g.finish();
}

fn rays(c: &mut Criterion) {
    for n in common::ALL_SIZES {
        let scene = load_scene(&common::sculpture(n)).unwrap();
        bench_scene(c, &format!("sculpture_{}", common::label(n)), &scene);
    }
    if let Some(spec) = common::venus_room("venus_room") {
        let scene = load_scene(&spec).unwrap();
        bench_scene(c, "venus_room", &scene);
    }
}

criterion_group!(benches, rays);
criterion_main!(benches);
