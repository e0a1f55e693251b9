//! The hierarchical shooting solver, single-threaded (issue on hierarchical vector
//! radiosity): a whole solve — element tree, oracle, iterations, irradiance map — after the
//! cluster hierarchies and the visibility structure are built, on `builtin:cornell` and
//! `builtin:sculpture` (100K triangles) at the default settings, for constant/linear and
//! linear/quadratic. Before each case it prints the leaves and links of one solve.
//!
//! `cargo bench --bench shoot -- --warm-up-time 1 --measurement-time 5`

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use hofcr::basis::BasisPair;
use hofcr::cluster::{ClusterHierarchy, ClusterWeights, build_scene};
use hofcr::mesh::load_scene;
use hofcr::solver::{SolveOptions, face_keys, solve_shooting};
use hofcr::visibility::MultiresVisibility;
use std::hint::black_box;
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("shoot");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(5));
    for name in ["builtin:cornell", "builtin:sculpture"] {
        let scene = load_scene(name).unwrap();
        let (h, _) = build_scene(&scene, &ClusterWeights::default(), &mut |_, _| {}).unwrap();
        let refs: Vec<&ClusterHierarchy> = h.iter().collect();
        let keys = face_keys(&refs);
        let vis = MultiresVisibility::new(&scene, h.clone(), Some(&keys), 1.0).unwrap();
        let options = SolveOptions::default();
        for pair in [BasisPair::ConstantLinear, BasisPair::LinearQuadratic] {
            let r = solve_shooting(&scene, &refs, pair, &options, &vis, &mut |_| {}).unwrap();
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
                        solve_shooting(&scene, &refs, pair, &options, &vis, &mut |_| {})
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
