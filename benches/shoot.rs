//! The hierarchical shooting solver: a whole solve — element tree, oracle, iterations,
//! irradiance map — after the cluster hierarchies and the visibility structure are built,
//! on 1 and 2 threads (the result is the same bit for bit; only the time changes).
//!
//! * `shoot`: `builtin:cornell` and `builtin:sculpture` (100K triangles) at the default
//!   settings, constant/linear and linear/quadratic;
//! * `scale`: `builtin:sculpture` at 10K and 1M triangles, constant/linear, default settings
//!   (the report's claim that the solve's cost does not follow the input size; the 100K case
//!   is the `shoot` group's `builtin:sculpture`). The 1M preparation (hierarchies and BVH)
//!   takes tens of seconds before its samples;
//! * `venus`: the Venus room (`scenes/venus-room.toml`, skipped with a message when
//!   `../shared/data/venus.ply` is absent): constant/linear at the defaults, and the report's
//!   Fig. 4.2 runs (constant/constant, four iterations, link error 1e-3 and 1e-4; 1e-4 gives
//!   ≈ 16 200 leaves like the report's 16 676, and 5e-3 ≈ 2 400 like its 2 403).
//!
//! Before each case it prints the leaves, links and rays of one solve.
//!
//! Every case takes 10 samples. Memory per element is `benches/memory.rs`.
//!
//! `cargo bench --bench shoot -- --warm-up-time 1 --measurement-time 5` (a group alone:
//! `cargo bench --bench shoot -- venus`).

mod common;

use common::prepare;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use hofcr::basis::BasisPair;
use hofcr::mesh::load_scene;
use hofcr::solver::{PreparedScene, SolveOptions};
use std::hint::black_box;
use std::time::Duration;

const THREADS: [usize; 2] = [1, 2];

/// Benchmarks `prepared` for each case and thread count under `group`.
fn cases(
    c: &mut Criterion,
    group: &str,
    name: &str,
    prepared: &PreparedScene<'_>,
    runs: &[(&str, BasisPair, SolveOptions)],
) {
    let mut g = c.benchmark_group(group);
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(5));
    for (label, pair, options) in runs {
        for threads in THREADS {
            let pool = common::pool(threads);
            let solve =
                || pool.install(|| prepared.run(*pair, options, None, &mut |_| {}).unwrap());
            if threads == 1 {
                let r = solve();
                println!(
                    "{name} {label}: {} leaves, {} elements, {} links, {} rays, {} iterations",
                    r.stats.leaf_elements,
                    r.stats.elements,
                    r.stats.links,
                    r.stats.rays,
                    r.stats.iterations
                );
            }
            let id = BenchmarkId::new(format!("{name}/{label}"), format!("{threads}t"));
            g.bench_function(id, |b| b.iter(|| black_box(solve().stats.leaf_elements)));
        }
    }
    g.finish();
}

fn defaults(pair: BasisPair) -> (&'static str, BasisPair, SolveOptions) {
    let label = match pair {
        BasisPair::ConstantLinear => "constant-linear",
        _ => "linear-quadratic",
    };
    (label, pair, SolveOptions::default())
}

fn shoot(c: &mut Criterion) {
    for name in ["builtin:cornell", "builtin:sculpture"] {
        let scene = load_scene(name).unwrap();
        let prepared = prepare(&scene);
        let runs = [
            defaults(BasisPair::ConstantLinear),
            defaults(BasisPair::LinearQuadratic),
        ];
        cases(c, "shoot", name, &prepared, &runs);
    }
}

fn scale(c: &mut Criterion) {
    for n in [10_000, 1_000_000] {
        let name = common::sculpture(n);
        let scene = load_scene(&name).unwrap();
        let prepared = prepare(&scene);
        cases(
            c,
            "scale",
            &name,
            &prepared,
            &[defaults(BasisPair::ConstantLinear)],
        );
    }
}

fn venus(c: &mut Criterion) {
    let Some(spec) = common::venus_room("venus") else {
        return;
    };
    let scene = load_scene(&spec).unwrap();
    let prepared = prepare(&scene);
    let fig = |link_error: f64| SolveOptions {
        link_error,
        max_iterations: Some(4),
        ..SolveOptions::default()
    };
    let runs = [
        defaults(BasisPair::ConstantLinear),
        // ≈ 2 400 leaves, the report's smaller run (its 1e-3 makes 2 403 leaves, ours 5 600).
        (
            "constant-constant-5e-3-4it",
            BasisPair::ConstantConstant,
            fig(5e-3),
        ),
        (
            "constant-constant-1e-3-4it",
            BasisPair::ConstantConstant,
            fig(1e-3),
        ),
        (
            "constant-constant-1e-4-4it",
            BasisPair::ConstantConstant,
            fig(1e-4),
        ),
    ];
    cases(c, "venus", "venus-room", &prepared, &runs);
}

criterion_group!(benches, shoot, scale, venus);
criterion_main!(benches);
