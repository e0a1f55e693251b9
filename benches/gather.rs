//! The Jacobi gathering solver over stored links against the linkless shooting solver
//! (issue 10): a whole solve after the cluster hierarchies and the visibility structure are
//! built, on 1 and 2 threads, constant/linear (10 samples each):
//!
//! * `builtin:cornell` and the Venus room (`scenes/venus-room.toml`, skipped with a message
//!   when `../shared/data/venus.ply` is absent) at link errors 1e-3 (the default) and 1e-4;
//! * `builtin:sculpture` at 10K and 100K triangles (and 1M with `HOFCR_BENCH_1M=1`: its
//!   preparation alone takes tens of seconds) at the default link error 1e-3.
//!
//! Before each case it prints the leaves, the links evaluated and stored, and the bytes of
//! the stored links of one solve.
//!
//! `cargo bench --bench gather -- --warm-up-time 1 --measurement-time 5` (one scene:
//! `cargo bench --bench gather -- cornell`, `cargo bench --bench gather -- sculpture_10k`).

mod common;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use hofcr::basis::BasisPair;
use hofcr::mesh::load_scene;
use hofcr::solver::{SolveOptions, SolverKind};
use std::hint::black_box;
use std::time::Duration;

const THREADS: [usize; 2] = [1, 2];

fn bench_scene(c: &mut Criterion, name: &str, spec: &str, link_errors: &[f64]) {
    let scene = load_scene(spec).unwrap();
    let prepared = common::prepare(&scene);
    let mut g = c.benchmark_group("gather");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(5));
    for &link_error in link_errors {
        for solver in [SolverKind::Gather, SolverKind::Shoot] {
            let options = SolveOptions {
                solver,
                link_error,
                ..SolveOptions::default()
            };
            for threads in THREADS {
                let pool = common::pool(threads);
                let solve = || {
                    pool.install(|| {
                        let pair = BasisPair::ConstantLinear;
                        prepared.run(pair, &options, None, &mut |_| {}).unwrap()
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
    bench_scene(c, "cornell", "builtin:cornell", &[1e-3, 1e-4]);
    if let Some(spec) = common::venus_room("gather/venus") {
        bench_scene(c, "venus", &spec, &[1e-3, 1e-4]);
    }
    for n in common::gated_sizes("gather") {
        let name = format!("sculpture_{}", common::label(n));
        bench_scene(c, &name, &common::sculpture(n), &[1e-3]);
    }
}

criterion_group!(benches, gather);
criterion_main!(benches);
