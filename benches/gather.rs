//! The Jacobi gathering solver over stored links against the linkless shooting solver
//! (issue 10): a whole solve after the cluster hierarchies and the visibility structure are
//! built, on 1 and 2 threads, for `builtin:cornell` and the Venus room
//! (`scenes/venus-room.toml`, skipped with a message when `../shared/data/venus.ply` is
//! absent), constant/linear at link errors 1e-3 (the default) and 1e-4.
//!
//! Before each case it prints the leaves, the links evaluated and stored, and the bytes of
//! the stored links of one solve.
//!
//! `cargo bench --bench gather -- --warm-up-time 1 --measurement-time 5` (one scene:
//! `cargo bench --bench gather -- cornell`).

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use hofcr::basis::BasisPair;
use hofcr::cluster::ClusterWeights;
use hofcr::mesh::load_scene;
use hofcr::solver::{PreparedScene, SolveOptions};
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

const THREADS: [usize; 2] = [1, 2];

fn bench_scene(c: &mut Criterion, name: &str, spec: &str) {
    let scene = load_scene(spec).unwrap();
    let prepared = PreparedScene::new(
        &scene,
        &SolveOptions::default(),
        &ClusterWeights::default(),
        &mut |_, _| {},
    )
    .unwrap();
    let mut g = c.benchmark_group("gather");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(5));
    for link_error in [1e-3, 1e-4] {
        let options = SolveOptions {
            link_error,
            ..SolveOptions::default()
        };
        for solver in ["gather", "shoot"] {
            for threads in THREADS {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let solve = || {
                    pool.install(|| {
                        let pair = BasisPair::ConstantLinear;
                        if solver == "gather" {
                            prepared.gather(pair, &options, &mut |_| {}).unwrap()
                        } else {
                            prepared.solve(pair, &options, &mut |_| {}).unwrap()
                        }
                    })
                };
                if threads == 1 {
                    let r = solve();
                    println!(
                        "{name} {solver} {link_error:e}: {} leaves, {} links evaluated, {} stored \
                         ({} B), {} iterations",
                        r.stats.leaf_elements,
                        r.stats.links,
                        r.stats.links_stored,
                        r.stats.link_bytes,
                        r.stats.iterations
                    );
                }
                let id = BenchmarkId::new(
                    format!("{name}/{solver}/{link_error:e}"),
                    format!("{threads}t"),
                );
                g.bench_function(id, |b| b.iter(|| black_box(solve().stats.leaf_elements)));
            }
        }
    }
    g.finish();
}

fn gather(c: &mut Criterion) {
    bench_scene(c, "cornell", "builtin:cornell");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    if !root.join("../shared/data/venus.ply").exists() {
        println!("venus: skipped, ../shared/data/venus.ply is absent");
        return;
    }
    let spec = root.join("scenes/venus-room.toml");
    bench_scene(c, "venus", spec.to_str().unwrap());
}

criterion_group!(benches, gather);
criterion_main!(benches);
