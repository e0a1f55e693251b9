//! Charts (a) and (d): surface error against solve time and against leaf elements, one curve
//! per basis pair and solver, sweeping the link error; beside them the Monte Carlo
//! estimator's own error against its time, at the probes and extrapolated to every vertex.

use super::measure::{Run, measure};
use super::{Bench, ChartArgs};
use crate::progress::{progress, say};
use hofcr::basis::BasisPair;
use hofcr::display::chart::{Axis, Chart, MONTE_CARLO, Series, Stroke, pair_color};
use hofcr::display::table::Table;
use hofcr::reference::{McOptions, MonteCarlo};
use hofcr::solution::VertexTable;
use hofcr::solver::{LinkCubature, SolveOptions, SolverKind};
use std::time::Instant;

/// A seed unlike the reference's, so the curve measures an independent run.
const MC_CURVE_SEED: u64 = 0x00C0_FFEE;

/// One Monte Carlo point of the curve.
struct McPoint {
    samples: u64,
    seconds: f64,
    error: f64,
}

/// Runs the sweeps of every scene and writes `error-time-SCENE` and `leaves-error-SCENE`.
pub fn error_time(args: &ChartArgs, benches: &[Bench]) -> hofcr::Result<()> {
    use LinkCubature::{Equal, Receiver};
    let curves: Vec<(SolverKind, BasisPair, LinkCubature)> = args
        .shoot_pairs()?
        .into_iter()
        .map(|p| (SolverKind::Shoot, p, Equal))
        .chain(
            args.gather_pairs()?
                .into_iter()
                .map(|p| (SolverKind::Gather, p, Equal)),
        )
        .chain(
            args.receiver_pairs()?
                .into_iter()
                .map(|p| (SolverKind::Shoot, p, Receiver)),
        )
        .collect();
    let link_errors = args.link_error_list()?;
    let mc_samples = args.mc_sample_list()?;
    for bench in benches {
        let prepared = bench.prepare(&SolveOptions::default())?;
        let bar = progress(
            (curves.len() * link_errors.len() + mc_samples.len()) as u64,
            &format!("error-time {}", bench.name),
        );
        let mut runs: Vec<Vec<Run>> = Vec::new();
        for &(solver, pair, link_cubature) in &curves {
            let mut curve = Vec::new();
            for (i, &link_error) in link_errors.iter().enumerate() {
                let options = SolveOptions {
                    solver,
                    link_error,
                    link_cubature,
                    ..SolveOptions::default()
                };
                let (run, _) = measure(&prepared, &bench.yardstick, pair, &options)?;
                say(&bar, run.line(&bench.name));
                bar.inc(1);
                let slow = run.solve_seconds > args.max_seconds;
                curve.push(run);
                if slow {
                    say(
                        &bar,
                        format!(
                            "{}: {solver} {pair}: stopping the sweep (over --max-seconds {})",
                            bench.name, args.max_seconds
                        ),
                    );
                    bar.inc((link_errors.len() - i - 1) as u64);
                    break;
                }
            }
            runs.push(curve);
        }
        super::gather_curves::gather_curves(args, bench, &prepared, &|line| say(&bar, line))?;
        drop(prepared);
        let mc = monte_carlo_curve(bench, &mc_samples, &|line| say(&bar, line), &|| bar.inc(1))?;
        bar.finish_and_clear();
        write_sweep(args, bench, &runs, &mc)?;
    }
    Ok(())
}

/// The Monte Carlo estimator at the probes for increasing sample counts.
fn monte_carlo_curve(
    bench: &Bench,
    sample_counts: &[u64],
    log: &dyn Fn(String),
    step: &dyn Fn(),
) -> hofcr::Result<Vec<McPoint>> {
    let mc = MonteCarlo::new(&bench.scene)?;
    let mut points = Vec::new();
    for &samples in sample_counts {
        let opts = McOptions {
            samples,
            seed: MC_CURVE_SEED,
            ..McOptions::default()
        };
        let t = Instant::now();
        let (est, _) = mc.probes(bench.yardstick.probes(), &opts, &|_| {})?;
        let seconds = t.elapsed().as_secs_f64();
        let estimate: Vec<[f64; 3]> = est
            .iter()
            .map(|e| e.irradiance_rgb().0.map(f64::from))
            .collect();
        let error = bench.yardstick.error_of(&estimate)?.relative;
        log(format!(
            "{}: Monte Carlo {samples} samples per probe: error {:.2}% in {seconds:.3} s",
            bench.name,
            100.0 * error
        ));
        step();
        points.push(McPoint {
            samples,
            seconds,
            error,
        });
    }
    Ok(points)
}

fn write_sweep(
    args: &ChartArgs,
    bench: &Bench,
    runs: &[Vec<Run>],
    mc: &[McPoint],
) -> hofcr::Result<()> {
    let mut table = Table::new(&[
        "scene",
        "solver",
        "pair",
        "link_cubature",
        "link_error",
        "error",
        "mean_ratio",
        "solve_seconds",
        "preprocess_seconds",
        "iterations",
        "converged",
        "leaves",
        "elements",
        "solution_bytes",
        "formula_bytes",
        "peak_heap_bytes",
    ]);
    for r in runs.iter().flatten() {
        table.push(vec![
            bench.name.clone(),
            r.solver.to_string(),
            r.pair.to_string(),
            r.link_cubature.to_string(),
            format!("{:e}", r.link_error),
            format!("{:.6}", r.error),
            format!("{:.4}", r.mean_ratio),
            format!("{:.4}", r.solve_seconds),
            format!("{:.4}", r.preprocess_seconds),
            r.iterations.to_string(),
            r.converged.to_string(),
            r.leaves.to_string(),
            r.elements.to_string(),
            r.solution_bytes.to_string(),
            r.formula_bytes.to_string(),
            r.peak_heap_bytes.to_string(),
        ]);
    }
    let vertices = VertexTable::new(&bench.scene).len();
    let probes = bench.yardstick.probes().len();
    let scale = vertices as f64 / probes as f64;
    for p in mc {
        let mut row = vec![
            bench.name.clone(),
            "monte-carlo".into(),
            format!("{} samples", p.samples),
            String::new(),
            String::new(),
            format!("{:.6}", p.error),
            String::new(),
            format!("{:.4}", p.seconds),
        ];
        row.resize(table.header.len(), String::new());
        table.push(row);
    }
    let stem = args.out.join(format!("error-time-{}", bench.name));
    table.write_csv(&stem)?;

    let curve = |r: &[Run], f: &dyn Fn(&Run) -> (f64, f64)| -> Series {
        let first = &r[0];
        let receiver = first.link_cubature == LinkCubature::Receiver;
        Series {
            name: if receiver {
                format!("{} {}, receiver nodes", first.solver, first.pair)
            } else {
                format!("{} {}", first.solver, first.pair)
            },
            points: r.iter().map(f).collect(),
            color: pair_color(first.pair),
            stroke: if first.solver == SolverKind::Gather {
                Stroke::Dashed
            } else if receiver {
                Stroke::Dotted
            } else {
                Stroke::Solid
            },
        }
    };
    let mut series: Vec<Series> = runs
        .iter()
        .filter(|r| !r.is_empty())
        .map(|r| curve(r, &|r| (r.solve_seconds, 100.0 * r.error)))
        .collect();
    series.push(Series {
        name: format!("Monte Carlo, {probes} probes"),
        points: mc.iter().map(|p| (p.seconds, 100.0 * p.error)).collect(),
        color: MONTE_CARLO,
        stroke: Stroke::Solid,
    });
    series.push(Series {
        name: format!("Monte Carlo, all {vertices} vertices (time × {scale:.1})"),
        points: mc
            .iter()
            .map(|p| (p.seconds * scale, 100.0 * p.error))
            .collect(),
        color: MONTE_CARLO,
        stroke: Stroke::Dashed,
    });
    Chart {
        title: format!(
            "{}: surface error against solve time (link error {} → {})",
            bench.spec,
            args.link_errors.split(',').next().unwrap_or(""),
            args.link_errors.split(',').next_back().unwrap_or("")
        ),
        x: Axis::log("solve time (s), 2 cores"),
        y: Axis::log("surface error against Monte Carlo (%)"),
        series,
    }
    .write(&stem)?;

    let series: Vec<Series> = runs
        .iter()
        .filter(|r| !r.is_empty())
        .map(|r| curve(r, &|r| (r.leaves as f64, 100.0 * r.error)))
        .collect();
    Chart {
        title: format!("{}: surface error against leaf elements", bench.spec),
        x: Axis::log("leaf elements"),
        y: Axis::log("surface error against Monte Carlo (%)"),
        series,
    }
    .write(&args.out.join(format!("leaves-error-{}", bench.name)))?;
    Ok(())
}
