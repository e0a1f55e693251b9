//! The hierarchical shooting solver, single-threaded (issue on hierarchical vector
//! radiosity): a whole solve — element tree, oracle, iterations, irradiance map — after the
//! cluster hierarchies and the visibility structure are built, on `builtin:cornell` and
//! `builtin:sculpture` (100K triangles) at the default settings, for constant/linear and
//! linear/quadratic. Before each case it prints the leaves and links of one solve.
//!
//! `cargo bench --bench shoot -- --warm-up-time 1 --measurement-time 5`

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use hofcr::basis::BasisPair;
use hofcr::cluster::ClusterWeights;
use hofcr::mesh::load_scene;
use hofcr::solver::{PreparedScene, SolveOptions};
use std::hint::black_box;
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("shoot");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(5));
    for name in ["builtin:cornell", "builtin:sculpture"] {
        let scene = load_scene(name).unwrap();
        let options = SolveOptions::default();
        let prepared =
            PreparedScene::new(&scene, &options, &ClusterWeights::default(), &mut |_, _| {})
                .unwrap();
        for pair in [BasisPair::ConstantLinear, BasisPair::LinearQuadratic] {
            let r = prepared.solve(pair, &options, &mut |_| {}).unwrap();
            println!(
                "{name} {pair}: {} leaves, {} elements, {} links, {} rays, {} iterations",
                r.stats.leaf_elements,
                r.stats.elements,
                r.stats.links,
                r.stats.rays,
                r.stats.iterations
            );
            group.bench_with_input(BenchmarkId::new(name, pair), &pair, |b, &pair| {
                b.iter(|| {
                    black_box(
                        prepared
                            .solve(pair, &options, &mut |_| {})
                            .unwrap()
                            .stats
                            .leaf_elements,
                    )
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
