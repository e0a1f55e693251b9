//! Chart (b): what the input size costs. `builtin:sculpture:N` samples one fixed surface at
//! N triangles (`docs/VALIDATION.md` "Scenes"), so the same illumination is solved at every size: preprocessing
//! should follow N, the solve and its memory should not (report §4, `BENCHMARKS.md` "ratio ≤ 1.5").

use super::ChartArgs;
use super::visibility_cost::{KindCost, prepared_cost, ray_seconds, segments};
use crate::progress::{progress, say};
use hofcr::basis::BasisPair;
use hofcr::cluster::ClusterWeights;
use hofcr::display::chart::{Axis, Chart, MONTE_CARLO, Series, Stroke, pair_color};
use hofcr::display::table::Table;
use hofcr::solver::{PreparedScene, SolveOptions, VisibilityKind};
use std::time::Instant;

/// The pairs solved at every size.
const PAIRS: [BasisPair; 2] = [BasisPair::ConstantLinear, BasisPair::LinearQuadratic];

/// The report's Venus (§4): its triangles and preprocessing seconds (a Pentium III).
const REPORT_TRIANGLES: f64 = 100_000.0;
/// See [`REPORT_TRIANGLES`].
const REPORT_PREPROCESS_SECONDS: f64 = 23.0;

/// One size's measurements.
struct Point {
    triangles: usize,
    load_seconds: f64,
    preprocess_seconds: f64,
    preprocess_peak: u64,
    model_bytes: u64,
    /// Per pair: solve seconds, leaves, solution bytes, the solve's peak heap.
    solves: Vec<(f64, usize, u64, u64)>,
    /// Exact visibility's figures, then the multiresolution visibility's.
    visibility: [KindCost; 2],
}

/// Writes `scaling-time`, `scaling-memory` and `scaling-visibility`.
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
        let mut rays = Vec::new();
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
            rays.push((s.solve_seconds, s.rays));
        }
        // The same solves with the other visibility structure, and both structures' rays.
        let segs = segments(&scene)?;
        let preprocess_seconds = prepared.seconds();
        let default_cost = KindCost {
            ray_seconds: ray_seconds(prepared.visibility(), &segs),
            preprocess_seconds,
            model_bytes,
            solves: rays,
        };
        drop(prepared);
        let other = match options.visibility {
            VisibilityKind::Exact => VisibilityKind::Multires,
            VisibilityKind::Multires => VisibilityKind::Exact,
        };
        let other_cost = prepared_cost(&scene, other, &options, &PAIRS, &segs)?;
        let visibility = match options.visibility {
            VisibilityKind::Exact => [default_cost, other_cost],
            VisibilityKind::Multires => [other_cost, default_cost],
        };
        say(
            &bar,
            format!(
                "sculpture {} triangles: a ray {:.3} µs exact, {:.3} µs multires (one thread)",
                scene.triangle_count(),
                1e6 * visibility[0].ray_seconds,
                1e6 * visibility[1].ray_seconds,
            ),
        );
        points.push(Point {
            triangles: scene.triangle_count(),
            load_seconds,
            preprocess_seconds,
            preprocess_peak,
            model_bytes,
            solves,
            visibility,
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
    visibility_chart(args, &points)?;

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
        Series {
            name: "target: 10⁶ triangles/s".into(),
            points: along(&|p| p.triangles as f64 / 1e6),
            color: 3,
            stroke: Stroke::Dotted,
        },
        Series {
            name: "the report: 23 s at 100K".into(),
            points: vec![(REPORT_TRIANGLES, REPORT_PREPROCESS_SECONDS)],
            color: MONTE_CARLO,
            stroke: Stroke::Dotted,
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

/// The names of the two kinds, in [`Point::visibility`]'s order.
const KINDS: [&str; 2] = ["exact", "multires"];

/// Writes `scaling-visibility` (CSV, PNG, SVG): seconds per million rays through each
/// structure (one thread) and each pair's solve time with it, against triangles.
fn visibility_chart(args: &ChartArgs, points: &[Point]) -> hofcr::Result<()> {
    let mut header = vec!["triangles".to_string()];
    for kind in KINDS {
        for k in ["ray_seconds", "preprocess_seconds", "model_bytes"] {
            header.push(format!("{kind}_{k}"));
        }
        for pair in PAIRS {
            let p = pair.to_string().replace('/', "_");
            header.push(format!("{kind}_{p}_solve_seconds"));
            header.push(format!("{kind}_{p}_rays"));
        }
    }
    let mut table = Table {
        header,
        rows: Vec::new(),
    };
    for p in points {
        let mut row = vec![p.triangles.to_string()];
        for c in &p.visibility {
            row.extend([
                format!("{:.4e}", c.ray_seconds),
                format!("{:.4}", c.preprocess_seconds),
                c.model_bytes.to_string(),
            ]);
            for &(s, r) in &c.solves {
                row.extend([format!("{s:.4}"), r.to_string()]);
            }
        }
        table.push(row);
    }
    table.write_csv(&args.out.join("scaling-visibility"))?;
    let mut series = Vec::new();
    for (k, kind) in KINDS.iter().enumerate() {
        let stroke = if k == 0 {
            Stroke::Solid
        } else {
            Stroke::Dashed
        };
        series.push(Series {
            name: format!("10⁶ rays, {kind}"),
            points: points
                .iter()
                .map(|p| (p.triangles as f64, 1e6 * p.visibility[k].ray_seconds))
                .collect(),
            color: MONTE_CARLO,
            stroke,
        });
        for (j, pair) in PAIRS.iter().enumerate() {
            series.push(Series {
                name: format!("solve {pair}, {kind}"),
                points: points
                    .iter()
                    .map(|p| (p.triangles as f64, p.visibility[k].solves[j].0))
                    .collect(),
                color: pair_color(*pair),
                stroke,
            });
        }
    }
    Chart {
        title: "builtin:sculpture: exact rays (solid) against multiresolution visibility (dashed)"
            .into(),
        x: Axis::log("triangles"),
        y: Axis::log("seconds, 2 cores (rays: one thread)"),
        series,
    }
    .write(&args.out.join("scaling-visibility"))?;
    Ok(())
}
