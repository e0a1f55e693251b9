//! Chart (c): how the iterations converge. Shooting: the unshot power Σ A ΔB after each
//! iteration, relative to the emitted power; gathering: the sweep's change Σ A |B′ − B| on
//! the same scale; both: the residual ‖ΔB‖∞ / max emittance the stopping rule uses.

use super::measure::{Run, measure};
use super::{Bench, ChartArgs};
use crate::progress::{progress, say};
use hofcr::basis::BasisPair;
use hofcr::display::chart::{Axis, Chart, Series, Stroke, pair_color};
use hofcr::display::table::Table;
use hofcr::solver::{SolveOptions, SolverKind};

/// The solves charted: the default pair and a higher-order one, by both solvers.
const CURVES: [(SolverKind, BasisPair); 4] = [
    (SolverKind::Shoot, BasisPair::ConstantLinear),
    (SolverKind::Shoot, BasisPair::LinearQuadratic),
    (SolverKind::Gather, BasisPair::ConstantLinear),
    (SolverKind::Gather, BasisPair::LinearQuadratic),
];

/// Far below the default 1e-3, so the curves show the tail the default stops in.
const TOLERANCE: f64 = 1e-6;
const MAX_ITERATIONS: u32 = 30;

/// Writes `convergence-SCENE` (unshot power) and `residual-SCENE` for every scene.
pub fn convergence(args: &ChartArgs, benches: &[Bench]) -> hofcr::Result<()> {
    for bench in benches {
        let prepared = bench.prepare(&SolveOptions::default())?;
        let emitted = prepared.totals().emitted_power.max(f64::MIN_POSITIVE);
        let bar = progress(CURVES.len() as u64, &format!("convergence {}", bench.name));
        let mut runs: Vec<Run> = Vec::new();
        for (solver, pair) in CURVES {
            let options = SolveOptions {
                solver,
                tolerance: TOLERANCE,
                max_iterations: Some(MAX_ITERATIONS),
                ..SolveOptions::default()
            };
            let (run, _) = measure(&prepared, &bench.yardstick, pair, &options)?;
            say(&bar, run.line(&bench.name));
            bar.inc(1);
            runs.push(run);
        }
        bar.finish_and_clear();

        let mut table = Table::new(&[
            "scene",
            "solver",
            "pair",
            "iteration",
            "unshot_power_relative",
            "residual",
            "leaves",
            "seconds",
        ]);
        for r in &runs {
            for it in &r.reports {
                table.push(vec![
                    bench.name.clone(),
                    r.solver.to_string(),
                    r.pair.to_string(),
                    it.iteration.to_string(),
                    format!("{:.6e}", it.unshot_power / emitted),
                    format!("{:.6e}", it.residual),
                    it.leaves.to_string(),
                    format!("{:.4}", it.seconds),
                ]);
            }
        }
        let stem = args.out.join(format!("convergence-{}", bench.name));
        table.write_csv(&stem)?;
        let series = |value: &dyn Fn(&hofcr::solver::IterationReport) -> f64,
                      gather_note: &str|
         -> Vec<Series> {
            runs.iter()
                .map(|r| Series {
                    name: format!(
                        "{} {}{}",
                        r.solver,
                        r.pair,
                        if r.solver == SolverKind::Gather {
                            gather_note
                        } else {
                            ""
                        }
                    ),
                    points: r
                        .reports
                        .iter()
                        .map(|it| (f64::from(it.iteration), value(it)))
                        .collect(),
                    color: pair_color(r.pair),
                    stroke: if r.solver == SolverKind::Gather {
                        Stroke::Dashed
                    } else {
                        Stroke::Solid
                    },
                })
                .collect()
        };
        Chart {
            title: format!(
                "{}: unshot power per iteration (tolerance {TOLERANCE:e})",
                bench.spec
            ),
            x: Axis::linear("iteration (shooting) or sweep (gathering)"),
            y: Axis::log("unshot power / emitted power"),
            series: series(&|it| it.unshot_power / emitted, " (sweep change)"),
        }
        .write(&stem)?;
        Chart {
            title: format!("{}: residual ‖ΔB‖∞ / max emittance", bench.spec),
            x: Axis::linear("iteration (shooting) or sweep (gathering)"),
            y: Axis::log("residual"),
            series: series(&|it| it.residual, ""),
        }
        .write(&args.out.join(format!("residual-{}", bench.name)))?;
    }
    Ok(())
}
