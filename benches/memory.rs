//! Memory, measured with a counting allocator ([`hofcr::heap::CountingAllocator`]) against
//! the formulas of `docs/MATH.md` "Memory" / report §4 ([`hofcr::basis::memory`]).
//!
//! * Per triangle, on `builtin:sculpture` at 10K and 100K triangles (and 1M with
//!   `HOFCR_BENCH_1M=1`): the peak heap above the start and the retained heap (live after
//!   minus live before, the result still held) of loading the scene, of building its cluster
//!   hierarchies (`cluster::build_scene`) and of preparing it for a solve
//!   (`PreparedScene::new`: hierarchies plus the exact BVH), in bytes per triangle, beside
//!   the model formula 110 B per cluster + 12 per triangle + 12 per vertex
//!   (`model_bytes`, ≈ 238 N; target ≤ 238 N, aim 120 N) and the code's own
//!   accounting (`ClusterStats::model_bytes`, plus `visibility_bytes` for the prepare row).
//!   Loading is compared with its part of the formula only (12 per triangle + 12 per vertex).
//! * Per element, on the same scenes, for constant/constant, constant/linear,
//!   linear/quadratic and cubic/cubic at the default options: a shooting solve's peak and
//!   retained heap (above the prepared scene) per element and per leaf, beside the formula
//!   (`stats.formula_bytes`, `element_bytes_internal`, `element_bytes_leaf`) and the solve's
//!   own `stats.solution_bytes`. The retained heap is what the result keeps (the leaf table
//!   and the statistics), not the element tree, which the solve drops; the leaf table holds
//!   a per-face table (4 B per placed triangle) that grows with the scene, not the elements,
//!   so a column gives the retained heap without it (measured as an empty leaf table's
//!   heap).
//!
//! Everything runs on a one-thread rayon pool, so the counts are the same from run to run.
//! It prints markdown tables and writes the same rows to `target/memory-bench.csv`.
//!
//! `cargo bench --bench memory` (`HOFCR_BENCH_1M=1 cargo bench --bench memory` adds 1M;
//! `cargo bench --bench memory -- 10000` runs the sizes given as arguments only).

mod common;

use hofcr::basis::BasisPair;
use hofcr::basis::memory::{
    TRIANGLE_BYTES, VERTEX_BYTES, element_bytes_internal, element_bytes_leaf, model_bytes,
};
use hofcr::cluster::{ClusterWeights, build_scene};
use hofcr::heap::{CountingAllocator, live_heap_bytes, peak_heap_bytes, start_peak};
use hofcr::mesh::{Scene, load_scene};
use hofcr::solver::{LeafTable, SolveOptions};
use std::fmt::Write as _;

#[global_allocator]
static A: CountingAllocator = CountingAllocator;

/// The basis pairs of the per-element table.
const PAIRS: [BasisPair; 4] = [
    BasisPair::ConstantConstant,
    BasisPair::ConstantLinear,
    BasisPair::LinearQuadratic,
    BasisPair::CubicCubic,
];

/// Runs `f` and returns its value, its peak heap above the start and its retained heap
/// (live after, with the value still held, minus live before).
fn measure<T>(f: impl FnOnce() -> T) -> (T, u64, i64) {
    let before = start_peak();
    let value = f();
    let peak = peak_heap_bytes() - before;
    let retained = live_heap_bytes() as i64 - before as i64;
    (value, peak, retained)
}

/// Model triangles, vertices (each model once, as the hierarchies hold them).
fn model_counts(scene: &Scene) -> (u64, u64) {
    scene.models.iter().fold((0, 0), |(t, v), m| {
        (
            t + m.mesh.triangle_count() as u64,
            v + m.mesh.vertex_count() as u64,
        )
    })
}

/// A row of a table: markdown cells and CSV fields are the same strings.
struct Table {
    header: Vec<&'static str>,
    rows: Vec<Vec<String>>,
}

impl Table {
    fn new(header: &[&'static str]) -> Table {
        Table {
            header: header.to_vec(),
            rows: Vec::new(),
        }
    }

    fn markdown(&self) -> String {
        let mut s = format!("| {} |\n", self.header.join(" | "));
        let _ = writeln!(s, "|{}", "---|".repeat(self.header.len()));
        for r in &self.rows {
            let _ = writeln!(s, "| {} |", r.join(" | "));
        }
        s
    }

    fn csv(&self, table: &str, out: &mut String) {
        let _ = writeln!(out, "table,{}", self.header.join(","));
        for r in &self.rows {
            let _ = writeln!(out, "{table},{}", r.join(","));
        }
    }
}

fn f1(x: f64) -> String {
    format!("{x:.1}")
}

fn f2(x: f64) -> String {
    format!("{x:.2}")
}

/// The per-triangle rows of one scene.
fn per_triangle(n: usize, t: &mut Table) {
    let spec = common::sculpture(n);
    let (scene, load_peak, load_kept) = measure(|| load_scene(&spec).expect("built-in scene"));
    let (tris, verts) = model_counts(&scene);
    let w = ClusterWeights::default();
    let ((hierarchies, stats), build_peak, build_kept) =
        measure(|| build_scene(&scene, &[], &w, &mut |_, _| {}).expect("builds"));
    let clusters = stats.clusters as u64;
    drop(hierarchies);
    let (prepared, prep_peak, prep_kept) = measure(|| common::prepare(&scene));
    let vis_bytes = prepared.visibility_bytes() as u64;
    drop(prepared);

    let per = |b: f64| b / tris as f64;
    let mesh_formula = TRIANGLE_BYTES * tris + VERTEX_BYTES * verts;
    let formula = model_bytes(clusters, tris, verts);
    let code = stats.model_bytes as u64;
    let rows: [(&str, u64, i64, u64, u64); 3] = [
        ("load", load_peak, load_kept, mesh_formula, 0),
        ("build_scene", build_peak, build_kept, formula, code),
        ("prepare", prep_peak, prep_kept, formula, code + vis_bytes),
    ];
    for (phase, peak, kept, formula, code) in rows {
        t.rows.push(vec![
            n.to_string(),
            phase.to_string(),
            tris.to_string(),
            verts.to_string(),
            clusters.to_string(),
            f1(per(peak as f64)),
            f1(per(kept as f64)),
            f1(per(formula as f64)),
            if code == 0 {
                "-".to_string()
            } else {
                f1(per(code as f64))
            },
            f2(peak as f64 / formula as f64),
            f2(kept as f64 / formula as f64),
        ]);
    }
}

/// The per-element rows of one scene.
fn per_element(n: usize, t: &mut Table) {
    let scene = load_scene(&common::sculpture(n)).expect("built-in scene");
    let options = SolveOptions::default();
    let prepared = common::prepare_with(&scene, &options);
    for pair in PAIRS {
        let (r, peak, kept) = measure(|| {
            prepared
                .run(pair, &options, None, &mut |_| {})
                .expect("solves")
        });
        let (_, _, face_table) = measure(|| LeafTable::new(pair, &scene));
        let elements = r.stats.elements as f64;
        let leaves = r.stats.leaf_elements as f64;
        let formula = r.stats.formula_bytes as f64;
        t.rows.push(vec![
            n.to_string(),
            pair.to_string(),
            r.stats.elements.to_string(),
            r.stats.leaf_elements.to_string(),
            f1(peak as f64 / elements),
            f1(kept as f64 / elements),
            f1((kept - face_table) as f64 / elements),
            f1(formula / elements),
            f1(r.stats.solution_bytes as f64 / elements),
            f2(peak as f64 / formula),
            f1(peak as f64 / leaves),
            f1(kept as f64 / leaves),
            element_bytes_internal(pair).to_string(),
            element_bytes_leaf(pair).to_string(),
        ]);
    }
}

fn main() {
    // `cargo bench` passes `--bench`; other arguments are sizes.
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let sizes = if args.is_empty() {
        common::gated_sizes("memory")
    } else {
        args
    };
    let pool = common::pool(1);
    let mut tri = Table::new(&[
        "triangles (spec)",
        "phase",
        "model triangles",
        "vertices",
        "clusters",
        "peak B/tri",
        "retained B/tri",
        "formula B/tri",
        "code's model_bytes B/tri",
        "peak/formula",
        "retained/formula",
    ]);
    let mut elt = Table::new(&[
        "triangles (spec)",
        "pair",
        "elements",
        "leaves",
        "peak B/elt",
        "retained B/elt",
        "retained − face table B/elt",
        "formula B/elt",
        "solution_bytes B/elt",
        "peak/formula",
        "peak B/leaf",
        "retained B/leaf",
        "formula internal B",
        "formula leaf B",
    ]);
    pool.install(|| {
        for &n in &sizes {
            per_triangle(n, &mut tri);
            per_element(n, &mut elt);
        }
    });
    println!("## Per triangle (builtin:sculpture, 1 thread)\n");
    println!("{}", tri.markdown());
    println!("## Per element (shooting solve, default options, 1 thread)\n");
    println!("{}", elt.markdown());
    let mut csv = String::new();
    tri.csv("per_triangle", &mut csv);
    elt.csv("per_element", &mut csv);
    let dir = common::root().join("target");
    let path = dir.join("memory-bench.csv");
    match std::fs::create_dir_all(&dir).and_then(|()| std::fs::write(&path, csv)) {
        Ok(()) => println!("wrote {}", path.display()),
        Err(e) => eprintln!("could not write {}: {e}", path.display()),
    }
}
