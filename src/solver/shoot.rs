//! The linkless hierarchical shooting sweep (report §3.4.1, Algorithm 1) with the
//! corrections of `docs/MATH.md` "Shooting": ASSIGN-SHOOTER tests the **shooter** j
//! (ΔB_j ≠ 0 and the two face each other; the printed algorithm tests ΔB_i, a typo its
//! prose contradicts); b_0 < 0 is clamped to 0 and counted.
//!
//! Each iteration every top-level element gets the other top-level elements that can shoot
//! to it, then its hierarchy is traversed top-down: the unshot irradiance ΔE of an element is
//! the push of its parent's plus what its own shooter list brings; a shooter list is
//! consumed link by link, the oracle deciding to accept (ΔE += K ΔB_j), to hand j to the
//! receiver's children, or to put j's children into the list. At a leaf E += ΔE and
//! ΔB′ = (1 − F_ii) ρ n·ΔE; an internal element pulls ΔB′ from its children; the iteration
//! ends with ΔB ← ΔB′.
//!
//! Parallel and deterministic: every shooter is read from a [`Snapshot`] of the tree taken
//! when the iteration began; each top-level element's subtree, and below it each child's, is
//! solved by its own task (rayon), writing only what it owns; every floating-point sum runs
//! in a fixed order, so the result is bit-identical for any thread count. With
//! `max_elements` the traversal runs in sequence so that the budget is spent in one fixed
//! order.

use super::driver::{Held, Sweep, SweepEnd};
use super::element::{
    ElementData, ElementGeometry, ElementNode, NONE, Snapshot, TreeContext, census, swap_unshot,
};
use super::linker::{Linker, Scratch, mutually_facing};
use super::node_radiosity::{cut, directional_ratio, node_radiosity_ratio};
use super::options::{Directional, LinkRadiosity, SolveOptions};
use super::received::Received;
use super::tally::Tally;
use crate::basis::{Basis, SubBasis};
use crate::error::Result;
use crate::oracle::Decision;
use crate::rgb::Rgb;
use rayon::prelude::*;

/// The shooting solver's sweep.
pub(crate) struct Shooting<'l, 'a, 's, E: Basis> {
    linker: &'l Linker<'a, 's, E>,
    /// Elements when the iteration begins (the budget's start).
    elements: usize,
}

impl<'l, 'a, 's, E: Basis> Shooting<'l, 'a, 's, E> {
    /// The sweep over the trees of `top`.
    pub(crate) fn new<R: SubBasis<E>>(
        linker: &'l Linker<'a, 's, E>,
        top: &[ElementNode<R, E>],
    ) -> Self {
        Shooting {
            linker,
            elements: census(top).0,
        }
    }
}

impl<R: SubBasis<E>, E: Basis> Sweep<R, E> for Shooting<'_, '_, '_, E> {
    const SOLVER: &'static str = "shoot";

    fn sweep(&mut self, top: &mut [ElementNode<R, E>], iteration: u32) -> Result<SweepEnd> {
        let options = self.linker.options;
        let max_elements = options
            .max_elements
            .map_or(u64::MAX, |m| m.min(u64::MAX - 1));
        let snapshot = Snapshot::take(top)?;
        let mut budget = max_elements.saturating_sub(self.elements as u64);
        let shooter = Shooter {
            ctx: self.linker.ctx,
            snapshot: &snapshot,
            options,
            linker: self.linker,
            bounded: options.max_elements.is_some(),
            first: iteration == 1,
        };
        let tally = shooter.iterate(top, &mut budget);
        drop(snapshot);
        let (change, power) = swap_unshot(top);
        let (elements, leaves) = census(top);
        self.elements = elements;
        Ok(SweepEnd {
            tally,
            change,
            power: power.into_iter().fold(0.0, f64::max),
            elements,
            leaves,
            settled: true,
        })
    }

    fn finish(self, _top: &mut Vec<ElementNode<R, E>>) -> Held {
        Held::default()
    }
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
    /// Half the range of its leaves' ΔB_0 (0 below the snapshot's leaves).
    spread: Rgb,
}

impl<R: SubBasis<E>, E: Basis> Clone for Emitter<'_, R, E> {
    fn clone(&self) -> Self {
        Emitter {
            data: self.data,
            unshot: self.unshot,
            snap: self.snap,
            geo: self.geo.clone(),
            spread: self.spread,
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
            spread: e.spread,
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
    linker: &'a Linker<'a, 's, E>,
    /// True when `--max-elements` is given: the traversal then runs in sequence so the
    /// budget is spent in one fixed order.
    bounded: bool,
    /// True in the first iteration, while ΔB still holds the emittance.
    first: bool,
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
        parent_de: Option<&Received<E>>,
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
    /// carrying the push of its ΔB (`docs/MATH.md` "Parallel and deterministic").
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
                spread: Rgb([0.0; 3]),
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
        parent_de: Option<&Received<E>>,
        mut queue: Vec<Emitter<'a, R, E>>,
        budget: &mut u64,
        depth: u32,
    ) -> Tally {
        let mut tally = Tally::default();
        let gi = &view.geo;
        let harmonics = self.linker.keeps_harmonics(gi);
        let mut de = match parent_de {
            Some(up) => up.push(
                view.data.push_matrix(self.ctx),
                gi.frame_normal.as_vec3(),
                self.options.half_space_push,
                harmonics,
            ),
            None => Received::zero(harmonics),
        };
        // In the hybrid mode the light straight from the emitters (the first iteration's
        // ΔB is their emittance) stays in the vector, exact for one source.
        let direct_to_vector = self.options.directional == Directional::Hybrid && self.first;
        let mut scratch = Scratch::new::<R, E>();
        let mut child_lists: Vec<Vec<Emitter<'a, R, E>>> = Vec::new();
        while let Some(j) = queue.pop() {
            match self.link(node, gi, &j, &mut scratch, *budget, &mut tally) {
                Decision::Accept => {
                    let shot = self.link_radiosity(gi, &j, &scratch);
                    match &mut de.sh {
                        Some(sh) if !direct_to_vector => {
                            for (alpha, d) in sh.as_mut().iter_mut().enumerate() {
                                for (beta, bj) in shot.as_ref().iter().enumerate() {
                                    let k = &scratch.k_sh[alpha * R::N + beta];
                                    for ch in 0..3 {
                                        let b = f64::from(bj.0[ch]);
                                        for (d, k) in d.0[ch].iter_mut().zip(k) {
                                            *d += (k * b) as f32;
                                        }
                                    }
                                }
                            }
                        }
                        _ => {
                            for (alpha, d) in de.vector.as_mut().iter_mut().enumerate() {
                                for (beta, bj) in shot.as_ref().iter().enumerate() {
                                    let k = scratch.k[alpha * R::N + beta];
                                    for ch in 0..3 {
                                        d.0[ch] += (k * f64::from(bj.0[ch])).as_vec3();
                                    }
                                }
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
            let verdict = self.linker.decide_self(
                gi,
                view.unshot.as_ref()[0],
                refinable,
                !node.is_leaf(),
                &mut tally,
            );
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
            self.update_leaf(node, gi, de, &mut tally);
            return tally;
        }
        let views = self.child_views(node, &view);
        child_lists.resize(views.len(), Vec::new());
        let de = view.data.to_push(self.ctx, &de);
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
            .map(|(k, (data, child))| {
                let snap = view.child_snap(self.snapshot, k);
                Emitter {
                    data,
                    unshot: *child.unshot_radiosity(),
                    snap,
                    geo: data.geometry(self.ctx),
                    spread: if snap == NONE {
                        Rgb([0.0; 3])
                    } else {
                        self.snapshot.entry(snap).spread
                    },
                }
            })
            .collect()
    }

    /// At a leaf: E += ΔE and ΔB′ = (1 − F_ii) ρ n·ΔE on the radiosity block, b_0 ≥ 0
    /// (with harmonics, the update of [`Reflector`](super::reflector::Reflector)).
    fn update_leaf(
        &self,
        node: &mut ElementNode<R, E>,
        gi: &ElementGeometry,
        mut de: Received<E>,
        tally: &mut Tally,
    ) {
        // The first iteration shoots the emittance only: what arrives is direct.
        if self.first && self.options.direct_part {
            node.add_direct(&de);
        }
        let b = self
            .linker
            .reflector(gi, node.data())
            .reflect::<R, E>(&mut de, tally);
        node.set_next_unshot(b);
        node.add_irradiance(&de);
    }

    /// The ΔB an accepted link from shooter j sends: j's own, scaled per channel by the
    /// finest ΔB the link's node pairs saw over j's own there ([`node_radiosity_ratio`],
    /// `--link-radiosity leaves`) for a snapshot element with children, or for a curved one
    /// by its cut's ΔB weighed by projected area towards the receiver ([`directional_ratio`]).
    fn link_radiosity(
        &self,
        gi: &ElementGeometry,
        j: &Emitter<'a, R, E>,
        scratch: &Scratch,
    ) -> R::Array<Rgb> {
        let internal = j.snap != NONE && self.snapshot.entry(j.snap).children > 0;
        if !internal || self.options.link_radiosity == LinkRadiosity::Element {
            return j.unshot;
        }
        let ratio = if !j.geo.planar {
            let w = (gi.centre - j.geo.centre).normalize_or_zero();
            let parts = cut(j.snap, |c| self.snapshot.children(c));
            directional_ratio(
                j.unshot.as_ref()[0],
                parts.iter().map(|&c| {
                    (
                        self.snapshot.entry(c).unshot.as_ref()[0],
                        self.snapshot.bounds(c, self.ctx).estimate(w),
                    )
                }),
            )
        } else {
            node_radiosity_ratio(
                self.snapshot,
                self.ctx,
                j.snap,
                &j.geo.shape,
                &j.unshot,
                gi.link_normal(),
                &scratch.samples,
            )
        };
        let mut shot = j.unshot;
        for b in shot.as_mut() {
            for (v, r) in b.0.iter_mut().zip(ratio) {
                *v = (f64::from(*v) * r) as f32;
            }
        }
        shot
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
        let internal = j.snap != NONE && self.snapshot.entry(j.snap).children > 0;
        self.linker
            .couple::<R>(gi, &j.geo, internal, scratch, tally);
        let receiver_refinable = self.receiver_refinable(node, budget, tally);
        let emitter_refinable = self.linker.floors_allow(j.data);
        // While ΔB still holds the emittance, the snapshot's leaves are the top-level
        // elements (their spread 0): a cluster's mean then hides a light among its faces.
        let spread = if self.first {
            Rgb([0, 1, 2].map(|c| j.spread.0[c].max(j.geo.emittance_spread.0[c])))
        } else {
            j.spread
        };
        self.linker
            .decide::<R>(
                gi,
                &j.geo,
                j.unshot.as_ref()[0],
                spread,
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
