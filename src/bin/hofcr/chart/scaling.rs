//! Chart (b): what the input size costs. `builtin:sculpture:N` samples one fixed surface at
//! N triangles (`docs/VALIDATION.md` "Scenes"), so the same illumination is solved at every size: preprocessing
//! should follow N, the solve and its memory should not (report §4, `BENCHMARKS.md` "ratio ≤ 1.5").

use super::ChartArgs;
use crate::progress::{progress, say};
use hofcr::basis::BasisPair;
use hofcr::cluster::ClusterWeights;
use hofcr::display::chart::{Axis, Chart, MONTE_CARLO, Series, Stroke, pair_color};
use hofcr::display::table::Table;
use hofcr::solver::{PreparedScene, SolveOptions};
use std::time::Instant;

/// The pairs solved at every size.
const PAIRS: [BasisPair; 2] = [BasisPair::ConstantLinear, BasisPair::LinearQuadratic];

/// One size's measurements.
struct Point {
    triangles: usize,
    load_seconds: f64,
    preprocess_seconds: f64,
    preprocess_peak: u64,
    model_bytes: u64,
    /// Per pair: solve seconds, leaves, solution bytes, the solve's peak heap.
    solves: Vec<(f64, usize, u64, u64)>,
}

/// Writes `scaling-time` and `scaling-memory`.
pub fn scaling(args: &ChartArgs) -> hofcr::Result<()> {
    let sizes = args.size_list()?;
    let bar = progress(sizes.len() as u64, "scaling");
    let options = SolveOptions::default();
    let mut points = Vec::new();
    for &n in &sizes {
        let t = Instant::now();
        let scene = hofcr::mesh::load_scene(&format!("builtin:sculpture:{n}"))?;
        let load_seconds = t.elapsed().as_secs_f64();
        let before = hofcr::heap::start_peak();
        let prepared =
            PreparedScene::new(&scene, &options, &ClusterWeights::default(), &mut |_, _| {})?;
        let preprocess_peak = hofcr::heap::peak_heap_bytes().saturating_sub(before);
        let mut solves = Vec::new();
        let mut model_bytes = 0;
        for pair in PAIRS {
            let before = hofcr::heap::start_peak();
            let r = prepared.run(pair, &options, None, &mut |_| {})?;
            let peak = hofcr::heap::peak_heap_bytes().saturating_sub(before);
            let s = &r.stats;
            model_bytes = s.model_bytes;
            say(
                &bar,
                format!(
                    "sculpture {} triangles: {pair} solve {:.3} s, {} leaves, preprocess {:.2} s",
                    scene.triangle_count(),
                    s.solve_seconds,
                    s.leaf_elements,
                    prepared.seconds()
                ),
            );
            solves.push((s.solve_seconds, s.leaf_elements, s.solution_bytes, peak));
        }
        points.push(Point {
            triangles: scene.triangle_count(),
            load_seconds,
            preprocess_seconds: prepared.seconds(),
            preprocess_peak,
            model_bytes,
            solves,
        });
        bar.inc(1);
    }
    bar.finish_and_clear();

    let mut header = vec![
        "triangles".to_string(),
        "load_seconds".into(),
        "preprocess_seconds".into(),
        "preprocess_peak_heap_bytes".into(),
        "model_bytes".into(),
    ];
    for pair in PAIRS {
        let p = pair.to_string().replace('/', "_");
        for k in [
            "solve_seconds",
            "leaves",
            "solution_bytes",
            "solve_peak_heap_bytes",
        ] {
            header.push(format!("{p}_{k}"));
        }
    }
    let mut table = Table {
        header,
        rows: Vec::new(),
    };
    for p in &points {
        let mut row = vec![
            p.triangles.to_string(),
            format!("{:.4}", p.load_seconds),
            format!("{:.4}", p.preprocess_seconds),
            p.preprocess_peak.to_string(),
            p.model_bytes.to_string(),
        ];
        for &(s, l, b, h) in &p.solves {
            row.extend([
                format!("{s:.4}"),
                l.to_string(),
                b.to_string(),
                h.to_string(),
            ]);
        }
        table.push(row);
    }
    let stem = args.out.join("scaling");
    table.write_csv(&stem)?;

    let along = |f: &dyn Fn(&Point) -> f64| -> Vec<(f64, f64)> {
        points.iter().map(|p| (p.triangles as f64, f(p))).collect()
    };
    let mut time = vec![
        Series {
            name: "scene generation".into(),
            points: along(&|p| p.load_seconds),
            color: MONTE_CARLO,
            stroke: Stroke::Dashed,
        },
        Series {
            name: "preprocess (hierarchy, visibility)".into(),
            points: along(&|p| p.preprocess_seconds),
            color: 3,
            stroke: Stroke::Solid,
        },
    ];
    let mut memory = vec![
        Series {
            name: "model bytes (accounted)".into(),
            points: along(&|p| p.model_bytes as f64),
            color: 3,
            stroke: Stroke::Solid,
        },
        Series {
            name: "preprocess peak heap".into(),
            points: along(&|p| p.preprocess_peak as f64),
            color: 3,
            stroke: Stroke::Dashed,
        },
        Series {
            name: "238 B × triangles (report's model size)".into(),
            points: along(&|p| 238.0 * p.triangles as f64),
            color: MONTE_CARLO,
            stroke: Stroke::Dashed,
        },
    ];
    for (k, pair) in PAIRS.iter().enumerate() {
        let color = pair_color(*pair);
        time.push(Series {
            name: format!("solve {pair}"),
            points: along(&|p| p.solves[k].0),
            color,
            stroke: Stroke::Solid,
        });
        memory.push(Series {
            name: format!("solution bytes {pair}"),
            points: along(&|p| p.solves[k].2 as f64),
            color,
            stroke: Stroke::Solid,
        });
        memory.push(Series {
            name: format!("solve peak heap {pair}"),
            points: along(&|p| p.solves[k].3 as f64),
            color,
            stroke: Stroke::Dashed,
        });
    }
    Chart {
        title: "builtin:sculpture: time against triangle count (default settings)".into(),
        x: Axis::log("triangles"),
        y: Axis::log("seconds, 2 cores"),
        series: time,
    }
    .write(&args.out.join("scaling-time"))?;
    Chart {
        title: "builtin:sculpture: memory against triangle count".into(),
        x: Axis::log("triangles"),
        y: Axis::log("bytes"),
        series: memory,
    }
    .write(&args.out.join("scaling-memory"))?;
    Ok(())
}
