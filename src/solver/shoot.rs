//! The linkless hierarchical shooting solver (report §3.4.1, Algorithm 1) with the
//! corrections of DESIGN §3:
//!
//! * ASSIGN-SHOOTER(i, j) tests the **shooter** j (ΔB_j ≠ 0, j faces i, and i faces j): the
//!   printed algorithm tests ΔB_i, a typo the prose of §3.4.1 contradicts;
//! * the cluster normal of (3.11) and ΔB′ is Σ A_k n_k / A ([`ClusterNormal::Sum`]);
//! * the emitter's projected area is the energy-preserving estimate
//!   ([`EmitterEstimate::Energy`]);
//! * ΔB′ = (1 − F_ii) ρ n·ΔE at leaves with F_ii the midpoint of the corrected bounds
//!   ([`SelfTransfer::Midpoint`]); self-link refinement keeps their spread below the
//!   threshold where it matters;
//! * b_0 < 0 is clamped to 0 (and the higher coefficients of that channel zeroed), counted.
//!
//! Each iteration every top-level element gets the other top-level elements that can shoot
//! to it, then its hierarchy is traversed top-down: the unshot irradiance ΔE of an element is
//! the push of its parent's plus what its own shooter list brings; a shooter list is
//! consumed link by link, the oracle deciding to accept (ΔE += K ΔB_j), to hand j to the
//! receiver's children, or to put j's children into the list. At a leaf E += ΔE and
//! ΔB′ = (1 − F_ii) ρ n·ΔE; an internal element pulls ΔB′ from its children. The iteration
//! ends with ΔB ← ΔB′, and the solve when ‖ΔB‖∞ < tolerance × the largest emittance or at
//! the iteration cap.
//!
//! Parallel and deterministic (DESIGN §3): every shooter is read from a [`Snapshot`] of the
//! tree taken when the iteration began; each top-level element's subtree, and below it each
//! child's, is solved by its own task (rayon), writing only what it owns; every
//! floating-point sum runs in a fixed order, so the result is bit-identical for any thread
//! count. With `--max-elements` the traversal runs in sequence so that the budget is spent
//! in one fixed order.

use super::elements::{
    ElementData, ElementGeometry, ElementMemory, ElementNode, ElementTree, NONE, Snapshot,
    TreeContext,
};
use super::link::{
    DEFAULT_MAX_ITERATIONS, Linker, MIN_LINK_ORDER, SHOOTING_NEAR_FIELD, Scratch, SolveEnd, Tally,
    finish_solve, mutually_facing,
};
use super::options::{SelfTransfer, SolveOptions};
use super::stats::SolveStats;
use crate::basis::{Basis, BasisPair, PairVisitor, RgbVector, SubBasis};
use crate::cluster::ClusterHierarchy;
use crate::display::IrradianceMap;
use crate::error::Result;
use crate::mesh::{Rgb, Scene};
use crate::oracle::{BfaOracle, Decision, Oracle, SelfLink};
use crate::visibility::Visibility;
use rayon::prelude::*;
use std::time::Instant;

/// What one iteration did (the log line of `hofcr bake`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IterationReport {
    /// The iteration, from 1.
    pub iteration: u32,
    /// Σ_leaves A ΔB_0 after the iteration (W), the largest channel.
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

/// What a shooting solve returns besides the map: the statistics and the element memory.
#[derive(Clone, Debug, PartialEq)]
pub struct ShootingResult {
    /// The vector irradiance map.
    pub map: IrradianceMap,
    /// The statistics (DESIGN §4 keys).
    pub stats: SolveStats,
    /// The element hierarchy's bytes, formula and rest.
    pub memory: ElementMemory,
    /// The reports of every iteration.
    pub iterations: Vec<IterationReport>,
}

/// Solves `scene` by hierarchical shooting for `pair`, with one cluster hierarchy per model
/// (`hierarchies[m]` for `scene.models[m]`) and a visibility oracle whose keys are the
/// hierarchies' depth-first face positions (see [`face_keys`]). `on_iteration` is called
/// after every iteration.
pub fn solve_shooting(
    scene: &Scene,
    hierarchies: &[&ClusterHierarchy],
    pair: BasisPair,
    options: &SolveOptions,
    visibility: &dyn Visibility,
    on_iteration: &mut dyn FnMut(&IterationReport),
) -> Result<ShootingResult> {
    SolveArgs::unprepared(scene, hierarchies, pair, options, visibility, |args| {
        shoot_with(args, None, on_iteration)
    })
}

/// [`solve_shooting`] with another refinement rule in place of the report's
/// ([`BfaOracle`] with threshold `link_error` × [`largest_object_power`]).
pub fn solve_shooting_with_oracle(
    scene: &Scene,
    hierarchies: &[&ClusterHierarchy],
    pair: BasisPair,
    options: &SolveOptions,
    visibility: &dyn Visibility,
    oracle: &dyn Oracle,
    on_iteration: &mut dyn FnMut(&IterationReport),
) -> Result<ShootingResult> {
    SolveArgs::unprepared(scene, hierarchies, pair, options, visibility, |args| {
        shoot_with(args, Some(oracle), on_iteration)
    })
}

/// The sums over every placed triangle a solve needs: each is a pass over the triangles
/// (30 ms for the largest object power at 1M triangles), so a [`PreparedScene`] makes them
/// once and its solves do not follow the input size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SceneTotals {
    /// [`largest_object_power`] (W).
    pub largest_object_power: f64,
    /// [`largest_emittance`] (W/m²).
    pub largest_emittance: f64,
    /// The emitted power, the largest channel (W).
    pub emitted_power: f64,
    /// The placed triangles' area (m²).
    pub total_area: f64,
}

impl SceneTotals {
    /// The totals of `scene`.
    pub fn of(scene: &Scene) -> SceneTotals {
        SceneTotals {
            largest_object_power: largest_object_power(scene),
            largest_emittance: largest_emittance(scene),
            emitted_power: scene.emitted_power().into_iter().fold(0.0, f64::max),
            total_area: scene.total_area(),
        }
    }
}

/// What a hierarchical solve (shooting or gathering) is given.
#[derive(Clone, Copy)]
pub(crate) struct SolveArgs<'a> {
    pub(crate) scene: &'a Scene,
    pub(crate) hierarchies: &'a [&'a ClusterHierarchy],
    pub(crate) pair: BasisPair,
    pub(crate) options: &'a SolveOptions,
    pub(crate) visibility: &'a dyn Visibility,
    pub(crate) totals: &'a SceneTotals,
}

impl<'a> SolveArgs<'a> {
    /// Runs `solve` on the arguments of a scene that was not prepared: its
    /// [`SceneTotals`] are made here, for this one solve (a [`PreparedScene`] makes them
    /// once for all its solves).
    pub(crate) fn unprepared<T>(
        scene: &'a Scene,
        hierarchies: &'a [&'a ClusterHierarchy],
        pair: BasisPair,
        options: &'a SolveOptions,
        visibility: &'a dyn Visibility,
        solve: impl FnOnce(SolveArgs<'_>) -> T,
    ) -> T {
        let totals = SceneTotals::of(scene);
        solve(SolveArgs {
            scene,
            hierarchies,
            pair,
            options,
            visibility,
            totals: &totals,
        })
    }
}

/// A shooting solve with `oracle`, or the report's ([`BfaOracle`], threshold `link_error` ×
/// the largest object power) when None.
fn shoot_with(
    args: SolveArgs<'_>,
    oracle: Option<&dyn Oracle>,
    on_iteration: &mut dyn FnMut(&IterationReport),
) -> Result<ShootingResult> {
    struct Visit<'a, 'b> {
        args: SolveArgs<'a>,
        oracle: &'a dyn Oracle,
        on_iteration: &'b mut dyn FnMut(&IterationReport),
    }
    impl PairVisitor for Visit<'_, '_> {
        type Output = Result<ShootingResult>;
        fn visit<R: SubBasis<E>, E: Basis>(self) -> Self::Output {
            solve_typed::<R, E>(self.args, self.oracle, self.on_iteration)
        }
    }
    let report = BfaOracle {
        threshold: args.options.link_error * args.totals.largest_object_power,
        report_self_bound: args.options.self_transfer == SelfTransfer::Upper,
    };
    args.pair.dispatch(Visit {
        args,
        oracle: oracle.unwrap_or(&report),
        on_iteration,
    })
}

/// The visibility keys the shooting solver needs: for each model, mesh face → its position
/// in the hierarchy's depth-first face order, so that a cluster's faces are one key range
/// (pass to [`crate::visibility::ExactVisibility::build`] or
/// [`crate::visibility::MultiresVisibility::new`]).
pub fn face_keys(hierarchies: &[&ClusterHierarchy]) -> Vec<Vec<u32>> {
    hierarchies
        .iter()
        .map(|h| {
            let mut keys = vec![0u32; h.triangle_count()];
            for (pos, &f) in h.faces().iter().enumerate() {
                keys[f as usize] = pos as u32;
            }
            keys
        })
        .collect()
}

/// The largest power ∫ e dA an instance emits (W, the largest channel).
pub fn largest_object_power(scene: &Scene) -> f64 {
    scene
        .instances
        .iter()
        .map(|inst| {
            let mesh = &scene.model_of(inst).mesh;
            let mut p = [0.0f64; 3];
            for t in 0..mesh.triangle_count() {
                let e = scene.material(inst, t).emittance;
                let a = scene.world_area_vector(inst, t).length();
                for (pc, ec) in p.iter_mut().zip(e.0) {
                    *pc += a * f64::from(ec);
                }
            }
            p.into_iter().fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

/// The largest emittance of any placed triangle (W/m², the largest channel).
pub fn largest_emittance(scene: &Scene) -> f64 {
    scene
        .instances
        .iter()
        .map(|inst| {
            let mesh = &scene.model_of(inst).mesh;
            (0..mesh.triangle_count())
                .map(|t| f64::from(scene.material(inst, t).emittance.max_channel()))
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

/// Nodes this deep or deeper solve their children in sequence: below it a subtree is too
/// small to repay a task (any depth gives the same result; only the speed changes).
const PARALLEL_DEPTH: u32 = 20;

/// A shooter in a list, as the snapshot has it: its data, its ΔB (the snapshot's, or the
/// push of its parent's below the snapshot's leaves) and its snapshot id (NONE below the
/// snapshot's leaves).
struct Emitter<'a, R: SubBasis<E>, E: Basis> {
    data: &'a ElementData<R, E>,
    unshot: R::Array<Rgb>,
    snap: u32,
    /// Its geometry, computed once per list entry.
    geo: ElementGeometry,
}

impl<R: SubBasis<E>, E: Basis> Clone for Emitter<'_, R, E> {
    fn clone(&self) -> Self {
        Emitter {
            data: self.data,
            unshot: self.unshot,
            snap: self.snap,
            geo: self.geo.clone(),
        }
    }
}

impl<'a, R: SubBasis<E>, E: Basis> Emitter<'a, R, E> {
    fn of_snapshot(snapshot: &'a Snapshot<R, E>, ctx: &TreeContext<'_, E>, id: u32) -> Self {
        let e = snapshot.entry(id);
        Emitter {
            data: &e.data,
            unshot: e.unshot,
            snap: id,
            geo: e.data.geometry(ctx),
        }
    }

    /// True when ΔB ≠ 0.
    fn has_unshot(&self) -> bool {
        self.unshot
            .as_ref()
            .iter()
            .any(|c| c.0.iter().any(|&v| v != 0.0))
    }

    /// The snapshot id of child `k`, NONE when the snapshot has the element as a leaf.
    fn child_snap(&self, snapshot: &Snapshot<R, E>, k: usize) -> u32 {
        if self.snap == NONE {
            return NONE;
        }
        let e = snapshot.entry(self.snap);
        if e.children == 0 {
            NONE
        } else {
            e.first_child + k as u32
        }
    }
}

/// Everything the tasks of one iteration share, read-only.
struct Shooter<'a, 's, R: SubBasis<E>, E: Basis> {
    ctx: &'a TreeContext<'s, E>,
    snapshot: &'a Snapshot<R, E>,
    options: &'a SolveOptions,
    /// The coupling, the oracle and the floors.
    linker: Linker<'a, 's, E>,
    /// True when `--max-elements` is given: the traversal then runs in sequence so the
    /// budget is spent in one fixed order.
    bounded: bool,
    /// True in the first iteration, while ΔB still holds the emittance.
    first: bool,
}

fn solve_typed<R: SubBasis<E>, E: Basis>(
    args: SolveArgs<'_>,
    oracle: &dyn Oracle,
    on_iteration: &mut dyn FnMut(&IterationReport),
) -> Result<ShootingResult> {
    let SolveArgs {
        scene,
        hierarchies,
        pair,
        options,
        visibility,
        totals,
    } = args;
    options.validate()?;
    let start = Instant::now();
    let mut tree = ElementTree::<R, E>::new(scene, hierarchies, options.half_space_push)?;
    let e_max = totals.largest_emittance;
    let emitted = totals.emitted_power;
    let max_elements = options
        .max_elements
        .map_or(u64::MAX, |m| m.min(u64::MAX - 1));
    let min_area = options.min_area * totals.total_area;
    let preprocess_seconds = start.elapsed().as_secs_f64();
    let solve_start = Instant::now();
    let max_iterations = options.max_iterations.unwrap_or(DEFAULT_MAX_ITERATIONS);
    let mut reports = Vec::new();
    let mut total = Tally::default();
    let (mut iterations, mut residual, mut converged) = (0u32, 0.0f64, false);
    if e_max <= 0.0 {
        // Nothing emits: the answer is zero everywhere, with nothing to iterate.
        converged = true;
    }
    let mut elements = tree.len();
    while !converged && iterations < max_iterations {
        iterations += 1;
        let t = Instant::now();
        let snapshot = tree.snapshot()?;
        let mut budget = max_elements.saturating_sub(elements as u64);
        let (ctx, top) = tree.parts_mut();
        let shooter = Shooter {
            ctx,
            snapshot: &snapshot,
            options,
            linker: Linker {
                ctx,
                oracle,
                visibility,
                options,
                order: E::CUBATURE_ORDER.max(MIN_LINK_ORDER),
                near_field: SHOOTING_NEAR_FIELD,
                min_area,
            },
            bounded: options.max_elements.is_some(),
            first: iterations == 1,
        };
        let tally = shooter.iterate(top, &mut budget);
        drop(snapshot);
        total.add(&tally);
        let (max_unshot, power) = tree.swap_unshot();
        residual = max_unshot / e_max;
        elements = tree.len();
        let report = IterationReport {
            iteration: iterations,
            unshot_power: power.into_iter().fold(0.0, f64::max),
            residual,
            elements,
            leaves: tree.leaf_count(),
            links: tally.links,
            rays: tally.counters.rays,
            seconds: t.elapsed().as_secs_f64(),
        };
        on_iteration(&report);
        reports.push(report);
        // The contract's ‖ΔB‖∞ test alone stops early when a small bright light dominates
        // the largest emittance (measured on builtin:cornell: 5 iterations, 1.4 points of
        // surface error left unshot), so the unshot power must also have fallen below the
        // same fraction of the emitted power: a stricter test, never a looser one.
        converged =
            residual < options.tolerance && report.unshot_power <= options.tolerance * emitted;
    }
    let solve_seconds = solve_start.elapsed().as_secs_f64();
    finish_solve(
        scene,
        hierarchies,
        pair,
        &tree,
        SolveEnd {
            solver: "shoot",
            preprocess_seconds,
            solve_seconds,
            iterations,
            converged,
            residual,
            total,
            links_stored: 0,
            link_bytes: 0,
            extra_bytes: 0,
            reports,
        },
    )
}

impl<'a, R: SubBasis<E>, E: Basis> Shooter<'a, '_, R, E> {
    /// One iteration of Algorithm 1: every top-level element gets the other top-level
    /// elements that can shoot to it, then each hierarchy is traversed by its own task.
    fn iterate(&self, top: &mut [ElementNode<R, E>], budget: &mut u64) -> Tally {
        let views: Vec<Emitter<'a, R, E>> = self
            .snapshot
            .top_level()
            .map(|t| Emitter::of_snapshot(self.snapshot, self.ctx, t))
            .collect();
        let lists: Vec<Vec<Emitter<'a, R, E>>> = (0..views.len())
            .map(|a| {
                (0..views.len())
                    .filter(|&b| a != b && can_shoot(&views[b], &views[a].geo))
                    .map(|b| views[b].clone())
                    .collect()
            })
            .collect();
        self.run_all(top, views, lists, None, budget, 0)
    }

    /// Solves `nodes` with their views and shooter lists: in parallel (each subtree owned by
    /// one task, the tallies summed in order) unless the budget binds or they are deep.
    fn run_all(
        &self,
        nodes: &mut [ElementNode<R, E>],
        views: Vec<Emitter<'a, R, E>>,
        lists: Vec<Vec<Emitter<'a, R, E>>>,
        parent_de: Option<&E::Array<RgbVector>>,
        budget: &mut u64,
        depth: u32,
    ) -> Tally {
        let mut tally = Tally::default();
        if self.bounded || depth >= PARALLEL_DEPTH || nodes.len() < 2 {
            for ((node, view), list) in nodes.iter_mut().zip(views).zip(lists) {
                tally.add(&self.transport(node, view, parent_de, list, budget, depth));
            }
            return tally;
        }
        let tallies: Vec<Tally> = nodes
            .par_iter_mut()
            .zip(views)
            .zip(lists)
            .map(|((node, view), list)| {
                // Unbounded: every task has the whole (infinite) budget.
                let mut unbounded = u64::MAX;
                self.transport(node, view, parent_de, list, &mut unbounded, depth)
            })
            .collect();
        for t in &tallies {
            tally.add(t);
        }
        tally
    }

    /// Whether receiver `node` may be refined: it has children already, or its floors and
    /// the element budget allow it.
    fn receiver_refinable(&self, node: &ElementNode<R, E>, budget: u64, tally: &mut Tally) -> bool {
        if !node.is_leaf() {
            return true;
        }
        if !self.linker.floors_allow(node.data()) {
            return false;
        }
        if (node.data().split_size() as u64) > budget {
            tally.budget_reached = true;
            return false;
        }
        true
    }

    /// Splits receiver `node` (when a leaf) and charges the budget.
    fn split(&self, node: &mut ElementNode<R, E>, budget: &mut u64) {
        let made = node.split(self.ctx, self.first) as u64;
        *budget = budget.saturating_sub(made);
    }

    /// The children of shooter `j`: the snapshot's, or below a snapshot leaf transient ones
    /// carrying the push of its ΔB (DESIGN §3 "Parallel and deterministic").
    fn emitter_children(&self, j: &Emitter<'a, R, E>) -> Vec<Emitter<'a, R, E>> {
        if j.snap != NONE {
            let e = self.snapshot.entry(j.snap);
            if e.children > 0 {
                return (0..u32::from(e.children))
                    .map(|k| Emitter::of_snapshot(self.snapshot, self.ctx, e.first_child + k))
                    .collect();
            }
        }
        j.data
            .children(self.ctx)
            .iter()
            .map(|c| Emitter {
                data: c,
                unshot: j.data.push_unshot(self.ctx, &j.unshot, self.first, c),
                snap: NONE,
                geo: c.geometry(self.ctx),
            })
            .collect()
    }

    /// TRANSPORT-LIGHT(i, ΔE_up): pushes the parent's unshot irradiance into `node` (none at
    /// the top level), consumes its shooter list, then updates the leaf or recurses.
    /// `view` is the node as the snapshot sees it.
    fn transport(
        &self,
        node: &mut ElementNode<R, E>,
        view: Emitter<'a, R, E>,
        parent_de: Option<&E::Array<RgbVector>>,
        mut queue: Vec<Emitter<'a, R, E>>,
        budget: &mut u64,
        depth: u32,
    ) -> Tally {
        let mut tally = Tally::default();
        let gi = &view.geo;
        let mut de = match parent_de {
            Some(up) => {
                view.data
                    .push_matrix(self.ctx)
                    .push_irradiance(up, gi.frame_normal.as_vec3(), self.options.half_space_push)
                    .coeffs
            }
            None => E::Array::<RgbVector>::default(),
        };
        let mut scratch = Scratch::new::<R, E>();
        let mut child_lists: Vec<Vec<Emitter<'a, R, E>>> = Vec::new();
        while let Some(j) = queue.pop() {
            match self.link(node, gi, &j, &mut scratch, *budget, &mut tally) {
                Decision::Accept => {
                    for (alpha, d) in de.as_mut().iter_mut().enumerate() {
                        for (beta, bj) in j.unshot.as_ref().iter().enumerate() {
                            let k = scratch.k[alpha * R::N + beta];
                            for ch in 0..3 {
                                d.0[ch] += (k * f64::from(bj.0[ch])).as_vec3();
                            }
                        }
                    }
                }
                Decision::RefineReceiver => {
                    self.split(node, budget);
                    let kids = view.data.children(self.ctx);
                    child_lists.resize(kids.len(), Vec::new());
                    for (list, c) in child_lists.iter_mut().zip(kids) {
                        if can_shoot(&j, &c.geometry(self.ctx)) {
                            list.push(j.clone());
                        }
                    }
                }
                Decision::RefineEmitter => {
                    for c in self.emitter_children(&j) {
                        if can_shoot(&c, gi) {
                            queue.push(c);
                        }
                    }
                }
            }
        }
        // SELF-ORACLE(i): sub-face elements are planar and never see themselves.
        if !view.data.is_subface() {
            let refinable = self.receiver_refinable(node, *budget, &mut tally);
            let verdict = self.linker.oracle.self_link(&SelfLink {
                area: gi.area,
                normal_area: gi.normal_area(),
                box_surface_area: gi.box_surface_area,
                sample_sum: gi.sample_sum,
                radiosity: view.unshot.as_ref()[0],
                reflectance_max: gi.reflectance_max,
                refinable,
                internal: !node.is_leaf(),
            });
            if verdict.at_floor {
                tally.floor_accepts += 1;
            }
            if verdict.decision == Decision::RefineReceiver {
                self.split(node, budget);
                let kids = self.child_views(node, &view);
                child_lists.resize(kids.len(), Vec::new());
                for (a, list) in child_lists.iter_mut().enumerate() {
                    for (b, kb) in kids.iter().enumerate() {
                        if a != b && can_shoot(kb, &kids[a].geo) {
                            list.push(kb.clone());
                        }
                    }
                }
            }
        }
        if node.is_leaf() {
            self.update_leaf(node, gi, &de, &mut tally);
            return tally;
        }
        let views = self.child_views(node, &view);
        child_lists.resize(views.len(), Vec::new());
        tally.add(&self.run_all(
            node.children_mut(),
            views,
            child_lists,
            Some(&de),
            budget,
            depth + 1,
        ));
        node.pull_next_unshot(self.ctx);
        tally
    }

    /// The children of `node` as the snapshot sees them (ΔB of a child made in this
    /// iteration is the push of its parent's, which is what a transient child carries).
    fn child_views(
        &self,
        node: &ElementNode<R, E>,
        view: &Emitter<'a, R, E>,
    ) -> Vec<Emitter<'a, R, E>> {
        view.data
            .children(self.ctx)
            .iter()
            .zip(node.children())
            .enumerate()
            .map(|(k, (data, child))| Emitter {
                data,
                unshot: *child.unshot_radiosity(),
                snap: view.child_snap(self.snapshot, k),
                geo: data.geometry(self.ctx),
            })
            .collect()
    }

    /// At a leaf: E += ΔE and ΔB′ = (1 − F_ii) ρ n·ΔE on the radiosity block, b_0 ≥ 0.
    fn update_leaf(
        &self,
        node: &mut ElementNode<R, E>,
        gi: &ElementGeometry,
        de: &E::Array<RgbVector>,
        tally: &mut Tally,
    ) {
        let b = self
            .linker
            .reflector(gi, node.data().is_subface())
            .reflect::<R, E>(de, tally);
        node.set_next_unshot(b);
        node.add_irradiance(de);
    }

    /// Computes the coupling of receiver `node` and shooter j into `scratch.k` and asks the
    /// oracle.
    fn link(
        &self,
        node: &ElementNode<R, E>,
        gi: &ElementGeometry,
        j: &Emitter<'a, R, E>,
        scratch: &mut Scratch,
        budget: u64,
        tally: &mut Tally,
    ) -> Decision {
        self.linker.couple::<R>(gi, &j.geo, scratch, tally);
        let receiver_refinable = self.receiver_refinable(node, budget, tally);
        let emitter_refinable = self.linker.floors_allow(j.data);
        self.linker
            .decide::<R>(
                gi,
                &j.geo,
                j.unshot.as_ref()[0],
                receiver_refinable,
                emitter_refinable,
                scratch,
                tally,
            )
            .decision
    }
}

/// ASSIGN-SHOOTER with the shooter tested: j has unshot radiosity and the two face each
/// other.
fn can_shoot<R: SubBasis<E>, E: Basis>(j: &Emitter<'_, R, E>, gi: &ElementGeometry) -> bool {
    j.has_unshot() && mutually_facing(&j.geo, gi)
}

/// A scene made ready for shooting solves: the cluster hierarchy of every model and the
/// visibility structure of `options.visibility`, keyed by [`face_keys`]. Build it once and
/// solve it for several basis pairs or options ([`PreparedScene::solve`]).
pub struct PreparedScene<'s> {
    scene: &'s Scene,
    hierarchies: Vec<ClusterHierarchy>,
    visibility: Box<dyn Visibility>,
    /// Bytes of the visibility structure beyond the hierarchies.
    visibility_bytes: usize,
    cluster_stats: crate::cluster::ClusterStats,
    totals: SceneTotals,
    seconds: f64,
}

impl<'s> PreparedScene<'s> {
    /// Builds the hierarchies (reporting `cluster_progress(done, total)` in triangles) and
    /// the visibility structure (`options.visibility`, `options.kappa`).
    pub fn new(
        scene: &'s Scene,
        options: &SolveOptions,
        weights: &crate::cluster::ClusterWeights,
        cluster_progress: &mut dyn FnMut(usize, usize),
    ) -> Result<Self> {
        use crate::visibility::{ExactVisibility, MultiresVisibility};
        let start = Instant::now();
        scene.check_clustering_memory()?;
        let (hierarchies, cluster_stats) =
            crate::cluster::build_scene(scene, weights, cluster_progress)?;
        let keys = face_keys(&hierarchies.iter().collect::<Vec<_>>());
        let (visibility, visibility_bytes): (Box<dyn Visibility>, usize) = match options.visibility
        {
            super::VisibilityKind::Exact => {
                let v = ExactVisibility::build(scene, Some(&keys))?;
                let bytes = v.bytes();
                (Box::new(v), bytes)
            }
            super::VisibilityKind::Multires => {
                let v = MultiresVisibility::new(
                    scene,
                    hierarchies.clone(),
                    Some(&keys),
                    options.kappa as f32,
                )?;
                // It holds its own copy of the hierarchies, counted once in model_bytes.
                let bytes = v.bytes().saturating_sub(cluster_stats.model_bytes);
                (Box::new(v), bytes)
            }
        };
        Ok(PreparedScene {
            scene,
            hierarchies,
            visibility,
            visibility_bytes,
            cluster_stats,
            totals: SceneTotals::of(scene),
            seconds: start.elapsed().as_secs_f64(),
        })
    }

    /// The scene's sums its solves use (made once, here).
    pub fn totals(&self) -> &SceneTotals {
        &self.totals
    }

    /// The statistics of the cluster build.
    pub fn cluster_stats(&self) -> &crate::cluster::ClusterStats {
        &self.cluster_stats
    }

    /// Seconds spent preparing (hierarchies and visibility).
    pub fn seconds(&self) -> f64 {
        self.seconds
    }

    /// One hierarchy per model.
    pub fn hierarchies(&self) -> Vec<&ClusterHierarchy> {
        self.hierarchies.iter().collect()
    }

    /// The visibility structure the solves use.
    pub fn visibility(&self) -> &dyn Visibility {
        self.visibility.as_ref()
    }

    /// Bytes of the visibility structure beyond the hierarchies (added to `model_bytes`).
    pub fn visibility_bytes(&self) -> usize {
        self.visibility_bytes
    }

    /// The scene prepared.
    pub fn scene(&self) -> &'s Scene {
        self.scene
    }

    /// [`solve_shooting`] on the prepared scene; the statistics include the preparation's
    /// seconds and the visibility structure's bytes in `model_bytes`. (`options.visibility`
    /// and `options.kappa` were fixed at preparation.)
    pub fn solve(
        &self,
        pair: BasisPair,
        options: &SolveOptions,
        on_iteration: &mut dyn FnMut(&IterationReport),
    ) -> Result<ShootingResult> {
        let hierarchies = self.hierarchies();
        let result = shoot_with(self.args(&hierarchies, pair, options), None, on_iteration)?;
        Ok(self.account(result))
    }

    /// The arguments of a solve on the prepared scene (its totals made once, in
    /// [`PreparedScene::new`]).
    pub(crate) fn args<'a>(
        &'a self,
        hierarchies: &'a [&'a ClusterHierarchy],
        pair: BasisPair,
        options: &'a SolveOptions,
    ) -> SolveArgs<'a> {
        SolveArgs {
            scene: self.scene,
            hierarchies,
            pair,
            options,
            visibility: self.visibility(),
            totals: &self.totals,
        }
    }

    /// Adds the preparation's seconds and the visibility structure's bytes to a solve's
    /// statistics.
    pub(crate) fn account(&self, mut result: ShootingResult) -> ShootingResult {
        result.stats.preprocess_seconds += self.seconds;
        result.stats.model_bytes += self.visibility_bytes as u64;
        result
    }
}

/// Everything `hofcr bake --solver shoot` does: [`PreparedScene::new`], then one solve.
pub fn shoot_scene(
    scene: &Scene,
    pair: BasisPair,
    options: &SolveOptions,
    weights: &crate::cluster::ClusterWeights,
    cluster_progress: &mut dyn FnMut(usize, usize),
    on_iteration: &mut dyn FnMut(&IterationReport),
) -> Result<ShootingResult> {
    PreparedScene::new(scene, options, weights, cluster_progress)?.solve(
        pair,
        options,
        on_iteration,
    )
}
