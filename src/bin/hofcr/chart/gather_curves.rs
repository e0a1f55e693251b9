//! The final gather on the error-time chart (issue 21): per vertex, at every
//! `CACHE_VERTEX_STRIDE`-th vertex against the cached per-vertex reference, and by surface
//! at the probes; the plain map, `--final-gather direct` and `full` after shooting at the
//! gather pairs and the sweep's link errors down to 1e-4, and the Monte Carlo estimator at
//! the same vertices. Times are for all vertices: solve plus the gather at the sampled
//! vertices times the stride (an extrapolation, drawn as such).

use super::ChartArgs;
use super::measure::{Bench, Run, measure};
use hofcr::basis::BasisPair;
use hofcr::display::chart::{Axis, Chart, MONTE_CARLO, Series, Stroke, pair_color};
use hofcr::display::table::Table;
use hofcr::final_gather::{FinalGather, FinalGatherMode, GatherOptions};
use hofcr::reference::{McOptions, MonteCarlo};
use hofcr::solution::VertexTable;
use hofcr::solver::{PreparedScene, SolveOptions, SolverKind};
use std::time::Instant;

/// A seed unlike the reference's.
const MC_VERTEX_SEED: u64 = 0x00BE_EF00;

/// The finest link error the gather curves run.
const FINEST: f64 = 1e-4;

/// One point of a curve: per-vertex and surface error, seconds for all vertices.
struct Point {
    curve: String,
    pair: Option<BasisPair>,
    link_error: Option<f64>,
    vertex_error: f64,
    surface_error: Option<f64>,
    seconds: f64,
    gather_seconds: f64,
    stroke: Stroke,
}

/// Measures the curves of `bench` and writes `error-time-vertices-SCENE`.
pub fn gather_curves(
    args: &ChartArgs,
    bench: &Bench,
    prepared: &PreparedScene,
    log: &dyn Fn(String),
) -> hofcr::Result<()> {
    let table = VertexTable::new(&bench.scene);
    let rows = bench.vertices.rows();
    let scale = table.len() as f64 / rows.len() as f64;
    let link_errors: Vec<f64> = args
        .link_error_list()?
        .into_iter()
        .filter(|&l| l >= FINEST)
        .collect();
    let mut points = Vec::new();
    for pair in args.gather_pairs()? {
        for &link_error in &link_errors {
            let options = SolveOptions {
                solver: SolverKind::Shoot,
                link_error,
                direct_part: true,
                ..SolveOptions::default()
            };
            let (run, map): (Run, _) = measure(prepared, &bench.yardstick, pair, &options)?;
            let map_vertex = bench.vertices.error(&map)?.relative;
            points.push(Point {
                curve: "map".into(),
                pair: Some(pair),
                link_error: Some(link_error),
                vertex_error: map_vertex,
                surface_error: Some(run.error),
                seconds: run.solve_seconds,
                gather_seconds: 0.0,
                stroke: Stroke::Solid,
            });
            let fg = FinalGather::new(&bench.scene, &map)?;
            for (mode, stroke) in [
                (FinalGatherMode::Direct, Stroke::Dashed),
                (FinalGatherMode::Full, Stroke::Dotted),
            ] {
                let opts = GatherOptions {
                    mode,
                    cache: 0.0,
                    ..GatherOptions::DEFAULT
                };
                let t = Instant::now();
                let (est, _) = fg.vertex_rows(&table, rows, &opts, &|_| {})?;
                let gather_seconds = t.elapsed().as_secs_f64() * scale;
                let v: Vec<[f64; 3]> = est.iter().map(|e| e.irradiance).collect();
                let vertex_error = bench.vertices.error_of(&v)?.relative;
                let (pe, _) = fg.probes(bench.yardstick.probes(), &opts, &|_| {})?;
                let p: Vec<[f64; 3]> = pe.iter().map(|e| e.irradiance).collect();
                let surface_error = bench.yardstick.error_of(&p)?.relative;
                log(format!(
                    "{}: shoot {pair} {link_error:e} + final gather {mode}: per vertex {:.2}% (map {:.2}%), surface {:.2}% (map {:.2}%), {:.2} s + {:.2} s for all vertices",
                    bench.name,
                    100.0 * vertex_error,
                    100.0 * map_vertex,
                    100.0 * surface_error,
                    100.0 * run.error,
                    run.solve_seconds,
                    gather_seconds
                ));
                points.push(Point {
                    curve: format!("final gather {mode}"),
                    pair: Some(pair),
                    link_error: Some(link_error),
                    vertex_error,
                    surface_error: Some(surface_error),
                    seconds: run.solve_seconds + gather_seconds,
                    gather_seconds,
                    stroke,
                });
            }
        }
    }
    // The Monte Carlo estimator at the same vertices, an independent seed.
    let mc = MonteCarlo::new(&bench.scene)?;
    for samples in args.mc_sample_list()?.into_iter().filter(|&s| s <= 256) {
        let opts = McOptions {
            samples,
            seed: MC_VERTEX_SEED,
            ..McOptions::default()
        };
        let t = Instant::now();
        let (est, _) = mc.vertex_rows(&table, rows, &opts, &|_| {})?;
        let seconds = t.elapsed().as_secs_f64() * scale;
        let v: Vec<[f64; 3]> = est.iter().map(|e| e.irradiance).collect();
        let vertex_error = bench.vertices.error_of(&v)?.relative;
        log(format!(
            "{}: Monte Carlo {samples} samples per vertex: per vertex {:.2}% in {seconds:.2} s for all vertices",
            bench.name,
            100.0 * vertex_error
        ));
        points.push(Point {
            curve: format!("monte-carlo {samples}"),
            pair: None,
            link_error: None,
            vertex_error,
            surface_error: None,
            seconds,
            gather_seconds: 0.0,
            stroke: Stroke::Dashed,
        });
    }
    write(args, bench, &points, table.len())
}

fn write(args: &ChartArgs, bench: &Bench, points: &[Point], vertices: usize) -> hofcr::Result<()> {
    let mut t = Table::new(&[
        "scene",
        "curve",
        "pair",
        "link_error",
        "vertex_error",
        "surface_error",
        "seconds",
        "gather_seconds",
    ]);
    for p in points {
        t.push(vec![
            bench.name.clone(),
            p.curve.clone(),
            p.pair.map(|q| q.to_string()).unwrap_or_default(),
            p.link_error.map(|l| format!("{l:e}")).unwrap_or_default(),
            format!("{:.6}", p.vertex_error),
            p.surface_error
                .map(|e| format!("{e:.6}"))
                .unwrap_or_default(),
            format!("{:.4}", p.seconds),
            format!("{:.4}", p.gather_seconds),
        ]);
    }
    let stem = args.out.join(format!("error-time-vertices-{}", bench.name));
    t.write_csv(&stem)?;
    Chart {
        title: format!(
            "{}: per-vertex error against solve + gather time",
            bench.spec
        ),
        x: Axis::log("seconds for all vertices, 2 cores"),
        y: Axis::log("per-vertex error against Monte Carlo (%)"),
        series: curves(points, vertices, |p| Some(p.vertex_error)),
    }
    .write(&stem)?;
    // By surface at the probes (the Monte Carlo estimator's surface curve is on
    // `error-time-SCENE`).
    Chart {
        title: format!("{}: surface error against solve + gather time", bench.spec),
        x: Axis::log("seconds for all vertices, 2 cores"),
        y: Axis::log("surface error at the probes (%)"),
        series: curves(points, vertices, |p| p.surface_error),
    }
    .write(
        &args
            .out
            .join(format!("error-time-gather-surface-{}", bench.name)),
    )?;
    Ok(())
}

/// One series per curve and pair (and the Monte Carlo estimator's), of the points' seconds
/// against `error` in percent where it is measured.
fn curves(points: &[Point], vertices: usize, error: impl Fn(&Point) -> Option<f64>) -> Vec<Series> {
    let mut series: Vec<Series> = Vec::new();
    let mut names: Vec<(String, Option<BasisPair>, Stroke)> = Vec::new();
    for p in points.iter().filter(|p| error(p).is_some()) {
        let key = if p.pair.is_none() {
            "monte-carlo".to_string()
        } else {
            p.curve.clone()
        };
        if !names.iter().any(|(n, q, _)| *n == key && *q == p.pair) {
            names.push((key, p.pair, p.stroke));
        }
    }
    for (name, pair, stroke) in names {
        let pts: Vec<(f64, f64)> = points
            .iter()
            .filter(|p| {
                p.pair == pair && (p.curve == name || (pair.is_none() && name == "monte-carlo"))
            })
            .filter_map(|p| error(p).map(|e| (p.seconds, 100.0 * e)))
            .collect();
        series.push(Series {
            name: match pair {
                Some(q) => format!("shoot {q}, {name}"),
                None => format!("Monte Carlo, all {vertices} vertices"),
            },
            points: pts,
            color: pair.map_or(MONTE_CARLO, pair_color),
            stroke,
        });
    }
    series
}
