//! Exact visibility and the Monte Carlo reference: BVH build time, rays per second (any-hit
//! segments and closest-hit rays, 20 000 between random surface points, one thread) on
//! `builtin:sculpture` at 10K, 100K and 1M triangles (groups `exact_11k`, `exact_100k`,
//! `exact_1003k`: thousands of the whole room's triangles; 10 samples each), and Monte
//! Carlo samples per second on `builtin:cornell` and the 100K sculpture. Multiresolution
//! visibility is `benches/multires.rs`.
//!
//! `cargo bench --bench visibility -- --warm-up-time 1 --measurement-time 3` (one size:
//! `cargo bench --bench visibility -- exact_100k`).

mod common;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use glam::Vec3;
use hofcr::mesh::{Scene, load_scene};
use hofcr::reference::{McOptions, MonteCarlo, surface_probes};
use hofcr::solution::VertexTable;
use hofcr::visibility::{ExactVisibility, Exclusion, RayCounters};
use std::hint::black_box;
use std::time::Duration;

/// Segment count per iteration of the ray benches.
const SEGMENTS: usize = 20_000;

/// Pairs of random surface points (uniform by area, fixed seed), each end moved off its
/// surface along the normal so the segment's own end triangles do not count.
fn segments(scene: &Scene, vis: &ExactVisibility) -> Vec<(Vec3, Vec3)> {
    let p = surface_probes(scene, 2 * SEGMENTS, 42);
    p.chunks(2)
        .map(|c| {
            (
                vis.offset_origin(c[0].position, c[0].normal),
                vis.offset_origin(c[1].position, c[1].normal),
            )
        })
        .collect()
}

fn rays(c: &mut Criterion) {
    for n in common::ALL_SIZES {
        let scene = load_scene(&common::sculpture(n)).unwrap();
        let tris = scene.triangle_count();
        let mut g = c.benchmark_group(format!("exact_{}k", tris / 1000));
        g.sample_size(10).measurement_time(Duration::from_secs(3));
        g.bench_function("bvh_build", |b| {
            b.iter(|| ExactVisibility::build(black_box(&scene), None).unwrap())
        });
        let vis = ExactVisibility::build(&scene, None).unwrap();
        let segs = segments(&scene, &vis);
        g.throughput(Throughput::Elements(SEGMENTS as u64));
        g.bench_with_input(BenchmarkId::new("occluded", SEGMENTS), &segs, |b, segs| {
            b.iter(|| {
                let mut rc = RayCounters::default();
                segs.iter()
                    .filter(|(x, y)| vis.occluded(*x, *y, &Exclusion::NONE, &mut rc))
                    .count()
            })
        });
        g.bench_with_input(
            BenchmarkId::new("closest_hit", SEGMENTS),
            &segs,
            |b, segs| {
                b.iter(|| {
                    let mut rc = RayCounters::default();
                    segs.iter()
                        .filter_map(|(x, y)| {
                            vis.closest_hit(*x, *y - *x, f32::INFINITY, &Exclusion::NONE, &mut rc)
                        })
                        .count()
                })
            },
        );
        g.finish();
    }
}

fn monte_carlo(c: &mut Criterion) {
    let mut g = c.benchmark_group("monte_carlo");
    g.sample_size(10).measurement_time(Duration::from_secs(3));
    for spec in ["builtin:cornell", "builtin:sculpture:100000"] {
        let scene = load_scene(spec).unwrap();
        let mc = MonteCarlo::new(&scene).unwrap();
        let table = VertexTable::new(&scene);
        // A fixed subset of rows: every k-th, about 2 000.
        let opts = McOptions {
            samples: 16,
            ..McOptions::default()
        };
        let rows: Vec<_> = table
            .rows()
            .iter()
            .step_by((table.len() / 2000).max(1))
            .collect();
        g.throughput(Throughput::Elements(rows.len() as u64 * opts.samples));
        g.bench_function(format!("vertex_samples/{spec}"), |b| {
            b.iter(|| {
                let mut rc = RayCounters::default();
                rows.iter()
                    .enumerate()
                    .map(|(i, r)| {
                        mc.vertex_estimate(r.position, table.faces_of(r), i as u64, &opts, &mut rc)
                            .irradiance[0]
                    })
                    .sum::<f64>()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, rays, monte_carlo);
criterion_main!(benches);
