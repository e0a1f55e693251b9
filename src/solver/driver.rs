//! The one loop every hierarchical solve runs (as pbrt-v4's integrator owns its loop and
//! each integrator supplies a kernel): validation → element tree → iterations (budget, a
//! report per iteration, one convergence test) → leaves and statistics. Shooting and
//! gathering each supply one [`Sweep`].

use super::element::{ElementNode, ElementTree};
use super::gather::Gathering;
use super::leaf_table::LeafTable;
use super::linker::{Linker, SHOOTING_NEAR_FIELD};
use super::options::{SolveOptions, SolverKind};
use super::prepared::Solved;
use super::shoot::Shooting;
use super::stats::SolveStats;
use super::tally::Tally;
use super::totals::SceneTotals;
use crate::basis::{Basis, BasisPair, SubBasis};
use crate::cluster::ClusterHierarchy;
use crate::error::{Error, Result};
use crate::mesh::Scene;
use crate::oracle::Oracle;
use crate::visibility::Visibility;
use std::time::Instant;

/// The iteration cap when `max_iterations` is not given (shooting iterations and gathering
/// sweeps alike).
pub const DEFAULT_MAX_ITERATIONS: u32 = 100;

/// What one iteration did (the log line of `hofcr bake`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IterationReport {
    /// The iteration, from 1.
    pub iteration: u32,
    /// The power still to move after the iteration (W, the largest channel): shooting's
    /// Σ_leaves A ΔB_0, gathering's change Σ_leaves A |B′_0 − B_0|.
    pub unshot_power: f64,
    /// ‖ΔB‖∞ / max emittance after the iteration.
    pub residual: f64,
    /// Elements after the iteration.
    pub elements: usize,
    /// Leaves after the iteration.
    pub leaves: usize,
    /// Links evaluated in this iteration.
    pub links: u64,
    /// Rays traced in this iteration.
    pub rays: u64,
    /// Seconds this iteration took.
    pub seconds: f64,
}

/// What a hierarchical solve is given.
#[derive(Clone, Copy)]
pub(crate) struct SolveArgs<'a> {
    pub(crate) scene: &'a Scene,
    pub(crate) hierarchies: &'a [&'a ClusterHierarchy],
    pub(crate) pair: BasisPair,
    pub(crate) options: &'a SolveOptions,
    pub(crate) visibility: &'a dyn Visibility,
    pub(crate) totals: &'a SceneTotals,
    /// Per model, F_CC per cluster id by rays (empty where not estimated).
    pub(crate) self_transfer: &'a [Vec<f32>],
}

/// What one sweep did, for the driver's report and convergence test.
pub(crate) struct SweepEnd {
    /// The work counted.
    pub(crate) tally: Tally,
    /// The largest change a radiosity coefficient of a leaf will still make (W/m²):
    /// shooting's ‖ΔB‖∞, gathering's ‖B′ − B‖∞.
    pub(crate) change: f64,
    /// The power that change carries (W, the largest channel).
    pub(crate) power: f64,
    /// Elements and leaves after the sweep.
    pub(crate) elements: usize,
    pub(crate) leaves: usize,
    /// False when the sweep changed the hierarchy in a way its `change` does not measure
    /// (gathering's new links: the next sweep's B differs by their correction); shooting's
    /// ΔB accounts for everything, so its sweeps are always settled.
    pub(crate) settled: bool,
}

/// What a solver holds beyond the element tree at the end.
#[derive(Default)]
pub(crate) struct Held {
    pub(crate) links_stored: u64,
    pub(crate) link_bytes: u64,
    /// Solution bytes beyond the element tree's (a gathering solver's arena and links).
    pub(crate) extra_bytes: u64,
}

/// One iteration of a hierarchical solver: the kernel the driver runs.
pub(crate) trait Sweep<R: SubBasis<E>, E: Basis> {
    /// The solver's name in the statistics.
    const SOLVER: &'static str;
    /// Runs iteration `iteration` (from 1) over the top-level elements `top`.
    fn sweep(&mut self, top: &mut [ElementNode<R, E>], iteration: u32) -> Result<SweepEnd>;
    /// Ends the solve, leaving the solution in `top`.
    fn finish(self, top: &mut Vec<ElementNode<R, E>>) -> Held;
}

/// How the iterations ended.
struct Run {
    preprocess_seconds: f64,
    solve_seconds: f64,
    iterations: u32,
    converged: bool,
    residual: f64,
    /// The tallies of every iteration, summed.
    total: Tally,
    held: Held,
    reports: Vec<IterationReport>,
    solver: &'static str,
}

/// Solves `args` by `args.options.solver` (shooting or gathering) with `oracle`.
pub(crate) fn solve<R: SubBasis<E>, E: Basis>(
    args: SolveArgs<'_>,
    oracle: &dyn Oracle,
    on_iteration: &mut dyn FnMut(&IterationReport),
) -> Result<Solved> {
    let SolveArgs {
        scene,
        hierarchies,
        pair,
        options,
        visibility,
        totals,
        self_transfer,
    } = args;
    options.validate()?;
    let start = Instant::now();
    let mut tree = ElementTree::<R, E>::new(
        scene,
        hierarchies,
        options.half_space_push,
        options.directional,
        options.harmonic_push,
        self_transfer,
    )?;
    let run = {
        let (ctx, top) = tree.parts_mut();
        let orders = [true, false].map(|planar| options.link_orders(E::CUBATURE_ORDER, planar));
        let linker = Linker {
            ctx,
            oracle,
            visibility,
            options,
            orders,
            near_field: SHOOTING_NEAR_FIELD,
            min_area: options.min_area * totals.total_area,
        };
        match options.solver {
            SolverKind::Shoot => {
                let sweep = Shooting::new(&linker, top);
                iterate(sweep, top, options, totals, start, on_iteration)?
            }
            SolverKind::Gather => {
                let sweep = Gathering::new(&linker, top);
                iterate(sweep, top, options, totals, start, on_iteration)?
            }
            SolverKind::Dense => {
                return Err(Error::Option(
                    "the dense solver is not hierarchical: it has no sweep".into(),
                ));
            }
        }
    };
    finish(scene, hierarchies, pair, &tree, run, options.direct_part)
}

/// The iterations: until the convergence test holds or `max_iterations`.
fn iterate<R: SubBasis<E>, E: Basis, S: Sweep<R, E>>(
    mut sweep: S,
    top: &mut Vec<ElementNode<R, E>>,
    options: &SolveOptions,
    totals: &SceneTotals,
    start: Instant,
    on_iteration: &mut dyn FnMut(&IterationReport),
) -> Result<Run> {
    let e_max = totals.largest_emittance;
    let emitted = totals.emitted_power;
    let preprocess_seconds = start.elapsed().as_secs_f64();
    let solve_start = Instant::now();
    let max_iterations = options.max_iterations.unwrap_or(DEFAULT_MAX_ITERATIONS);
    let mut reports = Vec::new();
    let mut total = Tally::default();
    let (mut iterations, mut residual) = (0u32, 0.0f64);
    // Nothing emits: the answer is zero everywhere, with nothing to iterate.
    let mut converged = e_max <= 0.0;
    while !converged && iterations < max_iterations {
        iterations += 1;
        let t = Instant::now();
        let end = sweep.sweep(top, iterations)?;
        total.add(&end.tally);
        residual = end.change / e_max;
        let report = IterationReport {
            iteration: iterations,
            unshot_power: end.power,
            residual,
            elements: end.elements,
            leaves: end.leaves,
            links: end.tally.links,
            rays: end.tally.counters.rays,
            seconds: t.elapsed().as_secs_f64(),
        };
        on_iteration(&report);
        reports.push(report);
        // The contract's ‖ΔB‖∞ test alone stops early when a small bright light dominates
        // the largest emittance (measured on builtin:cornell: 5 iterations, 1.4 points of
        // surface error left unshot), so the power still to move must also have fallen
        // below the same fraction of the emitted power: a stricter test, never a looser.
        converged =
            end.settled && residual < options.tolerance && end.power <= options.tolerance * emitted;
    }
    let solve_seconds = solve_start.elapsed().as_secs_f64();
    let held = sweep.finish(top);
    Ok(Run {
        preprocess_seconds,
        solve_seconds,
        iterations,
        converged,
        residual,
        total,
        held,
        reports,
        solver: S::SOLVER,
    })
}

/// The leaves of `tree` and the statistics of the solve.
fn finish<R: SubBasis<E>, E: Basis>(
    scene: &Scene,
    hierarchies: &[&ClusterHierarchy],
    pair: BasisPair,
    tree: &ElementTree<'_, R, E>,
    run: Run,
    direct_part: bool,
) -> Result<Solved> {
    let mut leaves = LeafTable::new(pair, scene);
    if direct_part {
        leaves.keep_direct_part()?;
    }
    tree.fill_leaves(&mut leaves)?;
    let memory = tree.memory();
    let stats = SolveStats {
        solver: run.solver.into(),
        basis: pair.to_string(),
        triangles: scene.triangle_count(),
        clusters: hierarchies.iter().map(|h| h.len()).sum(),
        vertices: scene.vertex_count(),
        preprocess_seconds: run.preprocess_seconds,
        solve_seconds: run.solve_seconds,
        iterations: run.iterations,
        converged: run.converged,
        residual: run.residual,
        elements: memory.internal + memory.leaves,
        leaf_elements: memory.leaves,
        links: run.total.links,
        links_stored: run.held.links_stored,
        link_bytes: run.held.link_bytes,
        rays: run.total.counters.rays,
        clamps: run.total.clamps,
        model_bytes: hierarchies.iter().map(|h| h.model_bytes() as u64).sum(),
        solution_bytes: memory.total() as u64 + run.held.extra_bytes,
        peak_heap_bytes: 0,
        accepted_at_floor: run.total.floor_accepts,
        element_budget_reached: run.total.budget_reached,
        formula_bytes: memory.formula_bytes as u64,
    };
    Ok(Solved {
        leaves,
        stats,
        memory,
        iterations: run.reports,
    })
}
