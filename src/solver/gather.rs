//! The hierarchical Jacobi gathering sweep over stored links (the report's §4 "gathering
//! solver based on the Jacobi iteration"): classic hierarchical radiosity (Hanrahan,
//! Salzman and Aupperle) with the report's vector irradiance, higher-order bases and face
//! clusters.
//!
//! Each sweep (1) refines: the first sweep links every mutually facing pair of top-level
//! elements, later sweeps re-check each stored link with the last sweep's B
//! ([`crate::oracle::Oracle::recheck`]) and refine the self-links; (2) gathers
//! E_iα = Σ_links Σ_β K_{iα;jβ} B_jβ per element; (3) pushes E down and pulls B′ up. Links
//! live at their receiver in flat arrays ([`stored_link_bytes`] a link); emitters are named by
//! stable ids of one growing arena, so refining an emitter splits it in its own tree.
//! Refinement runs as rayon tasks whose results are applied in one fixed order, so the
//! result is the same for any thread count. The derivation and the storage layout are in
//! `docs/MATH.md` "Gathering".

use super::driver::{Held, Sweep, SweepEnd};
use super::element::{ElementData, ElementGeometry, ElementNode, NONE, leaf_spreads};
use super::linker::{Linker, MIN_LINK_ORDER, Scratch, mutually_facing};
use super::node_radiosity::{
    LinkNode, cut, directional_ratio, finest, link_nodes, radiosity_at, ratio,
};
use super::options::{Directional, LinkRadiosity};
use super::received::Received;
use super::reflector::Reflector;
use super::tally::Tally;
use crate::basis::harmonics::SH_COUNT;
use crate::basis::{Basis, RgbSh, RgbVector, SubBasis, pull};
use crate::error::Result;
use crate::oracle::{AreaBounds, Decision, Recheck};
use crate::rgb::Rgb;
use crate::transport::ElementShape;
use glam::{DVec3, Vec3};
use rayon::prelude::*;
use std::sync::Arc;

/// Bytes one stored link takes for N_b radiosity and N_e irradiance coefficients:
/// 4 (emitter id) + 4 (ΔFA) + 4 (the reach max ⌈FA⌉) + 12 N_e N_b (the coupling's f32
/// 3-vectors) + 4 (its first emitter node) + 20 q² (the emitter's q × q cubature nodes with
/// their weights, `--link-radiosity leaves`; q = max(E's degree + 1, [`MIN_LINK_ORDER`]); a
/// triangle's rule or a near receiver's nodes differ in number).
pub fn stored_link_bytes(radiosity_count: usize, irradiance_count: usize) -> usize {
    let degree = match irradiance_count {
        0 | 1 => 0,
        2 | 3 => 1,
        4..=6 => 2,
        _ => 3,
    };
    let q = (degree + 1).max(MIN_LINK_ORDER);
    12 + 12 * radiosity_count * irradiance_count + 4 + 20 * q * q
}

/// Recursion levels of one refinement that still split their children into tasks.
const PARALLEL_REFINE_DEPTH: u32 = 6;

/// The stored links of all elements, grouped by receiver (compressed rows: the links of
/// element i are `start[i]..start[i + 1]`, in the order they were made; see the module
/// docs).
#[derive(Default)]
struct Links {
    /// Per element, the index of its first link; one more entry at the end.
    start: Vec<u32>,
    /// The emitter's element id, per link.
    emitters: Vec<u32>,
    /// ΔFA per link (0 for a link accepted at a floor: never re-checked).
    gaps: Vec<f32>,
    /// The verdict's reach (max ⌈FA⌉) per link, for the emitter-variation re-check.
    reaches: Vec<f32>,
    /// K_{iα;jβ}, N_e N_b vectors per link (row-major α·N_b + β).
    k: Vec<Vec3>,
    /// Per element, the index of its first harmonic block (a receiver that keeps harmonics
    /// stores N_e N_b of them per link, in link order); one more entry at the end.
    sh_start: Vec<u32>,
    /// The harmonic coupling K^sh_{iα;jβ,lm} of those links.
    k_sh: Vec<[f32; SH_COUNT]>,
    /// Per link, the index of its first emitter node in `nodes`; one more entry at the end.
    node_start: Vec<u32>,
    /// The links' emitter nodes with their weights (`--link-radiosity leaves`).
    nodes: Vec<LinkNode>,
    /// Per link, the unit direction from a curved emitter's centre to the receiver's (zero
    /// for a planar emitter; `--link-radiosity leaves`, else empty).
    directions: Vec<Vec3>,
}

impl Links {
    fn len(&self) -> usize {
        self.emitters.len()
    }

    /// The links of element `id` (none for an element made after the last rebuild).
    fn of(&self, id: usize) -> std::ops::Range<usize> {
        match (self.start.get(id), self.start.get(id + 1)) {
            (Some(&a), Some(&b)) => a as usize..b as usize,
            _ => 0..0,
        }
    }

    /// The harmonic blocks of link `l` of element `id`, if it keeps harmonics.
    fn sh_of(&self, id: usize, l: usize, block: usize) -> Option<&[[f32; SH_COUNT]]> {
        let (first, end) = (*self.sh_start.get(id)?, *self.sh_start.get(id + 1)?);
        if first == end {
            return None;
        }
        let at = first as usize + (l - self.start[id] as usize) * block;
        self.k_sh.get(at..at + block)
    }

    /// The emitter nodes of link `l`.
    fn nodes_of(&self, l: usize) -> &[LinkNode] {
        match (self.node_start.get(l), self.node_start.get(l + 1)) {
            (Some(&a), Some(&b)) => &self.nodes[a as usize..b as usize],
            _ => &[],
        }
    }

    /// The direction link `l` weighs its curved emitter's parts towards, if any.
    fn direction_of(&self, l: usize) -> Option<DVec3> {
        self.directions
            .get(l)
            .filter(|d| **d != Vec3::ZERO)
            .map(|d| d.as_dvec3())
    }

    /// The bytes held, headers and capacities included.
    fn bytes(&self) -> usize {
        use std::mem::size_of;
        size_of::<Self>()
            + self.start.capacity() * size_of::<u32>()
            + self.emitters.capacity() * size_of::<u32>()
            + self.gaps.capacity() * size_of::<f32>()
            + self.reaches.capacity() * size_of::<f32>()
            + self.k.capacity() * size_of::<Vec3>()
            + self.sh_start.capacity() * size_of::<u32>()
            + self.k_sh.capacity() * size_of::<[f32; SH_COUNT]>()
            + self.node_start.capacity() * size_of::<u32>()
            + self.nodes.capacity() * size_of::<LinkNode>()
            + self.directions.capacity() * size_of::<Vec3>()
    }
}

/// One element of the arena.
struct Node<R: SubBasis<E>, E: Basis> {
    data: Arc<ElementData<R, E>>,
    /// The id of its first child (NONE for a leaf); children are consecutive.
    first_child: u32,
    children: u8,
    /// True once its self-link was refined (its children link to each other).
    self_refined: bool,
    /// Its leaf update b = (1 − F_ii) ρ n·E.
    reflector: Reflector,
    /// True when it keeps harmonics (curved, in a directional mode).
    harmonics: bool,
    /// The unit normal of its push half-space.
    frame_normal: Vec3,
    /// ⌈ρ⌉, for the link re-checks.
    reflectance_max: Rgb,
    /// Its basis domain in world space, for finding the leaf under a link's emitter node.
    shape: ElementShape,
    /// Whether its faces are coplanar.
    planar: bool,
    /// Its projected-area bounds, for weighing a curved emitter's parts.
    bounds: AreaBounds,
}

impl<R: SubBasis<E>, E: Basis> Node<R, E> {
    fn child_ids(&self) -> std::ops::Range<u32> {
        if self.children == 0 {
            0..0
        } else {
            self.first_child..self.first_child + u32::from(self.children)
        }
    }
}

/// One side of a link being refined: an element of the arena, or element data below one
/// (`base` and the child indices `path` from it), with its geometry and its B.
struct Side<'a, R: SubBasis<E>, E: Basis> {
    /// The arena id, NONE when the element is not in the arena yet.
    node: u32,
    base: u32,
    path: Vec<u8>,
    data: &'a Arc<ElementData<R, E>>,
    geo: ElementGeometry,
    b: R::Array<Rgb>,
    /// Half the range of B_0 over its leaves (0 off the arena).
    spread: Rgb,
}

/// A link the refinement accepted, to be stored.
struct NewLink {
    receiver: (u32, Vec<u8>),
    emitter: (u32, Vec<u8>),
    gap: f32,
    reach: f32,
    k: Vec<Vec3>,
    /// The harmonic coupling, for a receiver that keeps harmonics.
    k_sh: Option<Vec<[f32; SH_COUNT]>>,
    /// The emitter's nodes with their weights.
    nodes: Vec<LinkNode>,
    /// The direction a curved emitter's parts are weighed towards (zero otherwise).
    direction: Vec3,
}

/// What a stored link reads below its emitter ([`Gathering::reading`]).
enum Reading {
    /// The emitter's own B (a leaf, or `--link-radiosity element`).
    Own,
    /// The arena leaves under the link's emitter nodes, in node order (a planar emitter).
    Nodes(Vec<u32>),
    /// A curved emitter's cut, each part with its projected area towards the receiver.
    Parts(Vec<(u32, f64)>),
}

/// A new link between arena elements, ready to store.
struct Resolved {
    receiver: u32,
    emitter: u32,
    gap: f32,
    reach: f32,
    k: Vec<Vec3>,
    k_sh: Option<Vec<[f32; SH_COUNT]>>,
    nodes: Vec<LinkNode>,
    direction: Vec3,
}

/// What one refinement work item produced.
#[derive(Default)]
struct Refined {
    links: Vec<NewLink>,
    /// Elements (base, path) whose self-link was refined: split them and mark them.
    self_refined: Vec<(u32, Vec<u8>)>,
    tally: Tally,
}

/// A refinement work item.
enum Work {
    /// Link (receiver, emitter), both arena ids.
    Link(u32, u32),
    /// The self-link of an element.
    SelfLink(u32),
}

/// The gathering solver's sweep and state.
pub(crate) struct Gathering<'l, 'a, 's, R: SubBasis<E>, E: Basis> {
    linker: &'l Linker<'a, 's, E>,
    nodes: Vec<Node<R, E>>,
    /// B per element.
    b: Vec<R::Array<Rgb>>,
    links: Links,
    /// Per element, half the range of B_0 over its leaves, as the sweep's refinement began.
    spread: Vec<Rgb>,
    /// E per element after the last sweep's gather and push.
    irradiance: Vec<Received<E>>,
    /// Its direct part, when recorded (`SolveOptions::direct_part`).
    direct: Option<Vec<Received<E>>>,
    /// The number of top-level elements (arena ids 0..top).
    top: usize,
}

impl<'l, 'a, 's, R: SubBasis<E>, E: Basis> Gathering<'l, 'a, 's, R, E> {
    /// The solver over the top-level elements `top`, each with B = its emittance.
    pub(crate) fn new(linker: &'l Linker<'a, 's, E>, top: &[ElementNode<R, E>]) -> Self {
        let mut g = Gathering {
            linker,
            nodes: Vec::new(),
            b: Vec::new(),
            links: Links::default(),
            spread: Vec::new(),
            irradiance: Vec::new(),
            direct: None,
            top: top.len(),
        };
        for t in top {
            let b = t.data().emission();
            g.push_node(Arc::clone(t.data()), b);
        }
        g
    }
}

impl<R: SubBasis<E>, E: Basis> Sweep<R, E> for Gathering<'_, '_, '_, R, E> {
    const SOLVER: &'static str = "gather";

    fn sweep(&mut self, _top: &mut [ElementNode<R, E>], iteration: u32) -> Result<SweepEnd> {
        let max_elements = self.linker.options.max_elements.unwrap_or(u64::MAX);
        let mut tally = Tally::default();
        let refinable = (self.nodes.len() as u64) < max_elements;
        if !refinable {
            tally.budget_reached = true;
        }
        // The leaves as the sweep began: the change compares B′ and B on them (a leaf
        // split in this sweep by its pulled B′), not on the elements the sweep created.
        let leaves: Vec<u32> = (0..self.nodes.len() as u32)
            .filter(|&id| self.nodes[id as usize].children == 0)
            .collect();
        let changed = self.refine(iteration == 1, refinable, &mut tally);
        let (mut irradiance, mut direct) = self.gather();
        let next = self.push_pull(&mut irradiance, &mut tally);
        if let Some(d) = &mut direct {
            self.push(d);
        }
        let (change, power) = self.change(&next, &leaves);
        self.b = next;
        self.irradiance = irradiance;
        self.direct = direct;
        Ok(SweepEnd {
            tally,
            change,
            power,
            elements: self.nodes.len(),
            leaves: self.nodes.iter().filter(|n| n.children == 0).count(),
            settled: !changed,
        })
    }

    fn finish(self, top: &mut Vec<ElementNode<R, E>>) -> Held {
        let links_stored = self.links.len() as u64;
        // The link arrays, and the rest of the arena: ids, cached leaf updates and B.
        let link_bytes = self.links.bytes() as u64;
        let arena_rest = (self.nodes.capacity() * std::mem::size_of::<Node<R, E>>()
            + self.b.capacity() * std::mem::size_of::<R::Array<Rgb>>())
            as u64;
        *top = (0..self.top as u32).map(|id| self.assemble(id)).collect();
        Held {
            links_stored,
            link_bytes,
            // The elements as the shooting solver would hold them, the solver's own arena
            // beyond that (ids, cached leaf updates, B), and the links.
            extra_bytes: arena_rest + link_bytes,
        }
    }
}

impl<R: SubBasis<E>, E: Basis> Gathering<'_, '_, '_, R, E> {
    /// Appends an element with radiosity `b` and returns its id.
    fn push_node(&mut self, data: Arc<ElementData<R, E>>, b: R::Array<Rgb>) -> u32 {
        let geo = data.geometry(self.linker.ctx);
        let reflector = self.linker.reflector(&geo, &data);
        self.nodes.push(Node {
            harmonics: self.linker.keeps_harmonics(&geo),
            data,
            first_child: NONE,
            children: 0,
            self_refined: false,
            reflector,
            frame_normal: geo.frame_normal.as_vec3(),
            reflectance_max: geo.reflectance_max,
            shape: geo.shape,
            planar: geo.planar,
            bounds: geo.bounds,
        });
        self.b.push(b);
        (self.nodes.len() - 1) as u32
    }

    /// Splits element `id` if it is a leaf; its children's B is the push of its B (the
    /// reflected part) plus their own emittance. Records `id` in `split` when it splits.
    fn split(&mut self, id: u32, split: &mut Vec<u32>) {
        let ctx = self.linker.ctx;
        let node = &self.nodes[id as usize];
        if node.children > 0 {
            return;
        }
        let data = Arc::clone(&node.data);
        let kids = data.children(ctx);
        if kids.is_empty() {
            return;
        }
        split.push(id);
        let parent_b = self.b[id as usize];
        let first = self.nodes.len() as u32;
        for c in kids {
            let b = data.push_unshot(ctx, &parent_b, true, c);
            self.push_node(Arc::clone(c), b);
        }
        let node = &mut self.nodes[id as usize];
        node.first_child = first;
        node.children = kids.len() as u8;
    }

    /// The arena id of the element `path` below `base`, splitting on the way (the elements
    /// split are recorded in `split`).
    fn resolve(&mut self, base: u32, path: &[u8], split: &mut Vec<u32>) -> u32 {
        let mut id = base;
        for &k in path {
            self.split(id, split);
            let node = &self.nodes[id as usize];
            if u32::from(k) >= u32::from(node.children) {
                // Only element data that can split is ever refined; stop at the element
                // rather than index past its children.
                break;
            }
            id = node.first_child + u32::from(k);
        }
        id
    }

    /// The arena element `id` as a side of a link.
    fn side(&self, id: u32) -> Side<'_, R, E> {
        let data = &self.nodes[id as usize].data;
        Side {
            node: id,
            base: id,
            path: Vec::new(),
            data,
            geo: data.geometry(self.linker.ctx),
            b: self.b[id as usize],
            spread: self.spread[id as usize],
        }
    }

    /// The children of a side: arena elements where they exist, else their data with B
    /// pushed from the side's.
    fn children<'b>(&'b self, side: &Side<'b, R, E>) -> Vec<Side<'b, R, E>> {
        let ctx = self.linker.ctx;
        let existing = (side.node != NONE && self.nodes[side.node as usize].children > 0)
            .then(|| self.nodes[side.node as usize].first_child);
        side.data
            .children(ctx)
            .iter()
            .enumerate()
            .map(|(k, c)| match existing {
                Some(first) => {
                    let id = first + k as u32;
                    Side {
                        node: id,
                        base: id,
                        path: Vec::new(),
                        data: c,
                        geo: c.geometry(ctx),
                        b: self.b[id as usize],
                        spread: self.spread[id as usize],
                    }
                }
                None => {
                    let mut path = side.path.clone();
                    path.push(k as u8);
                    Side {
                        node: NONE,
                        base: side.base,
                        path,
                        data: c,
                        geo: c.geometry(ctx),
                        b: side.data.push_unshot(ctx, &side.b, true, c),
                        spread: Rgb([0.0; 3]),
                    }
                }
            })
            .collect()
    }

    /// One sweep's refinement (see the module docs); true when a link or element changed.
    fn refine(&mut self, first: bool, refinable: bool, tally: &mut Tally) -> bool {
        self.spread = self.arena_spreads();
        let mut work = Vec::new();
        // Per work item, the stored link it re-checks (its refinement replaces it).
        let mut replaces: Vec<Option<(u32, u32)>> = Vec::new();
        if first {
            let top = self.nodes.len() as u32;
            let geos: Vec<ElementGeometry> = (0..top).map(|i| self.side(i).geo).collect();
            for a in 0..top {
                for b in 0..top {
                    if a != b && mutually_facing(&geos[b as usize], &geos[a as usize]) {
                        work.push(Work::Link(a, b));
                        replaces.push(None);
                    }
                }
            }
        }
        for id in 0..self.nodes.len() as u32 {
            let node = &self.nodes[id as usize];
            if refinable && !node.self_refined && !node.data.is_subface() {
                work.push(Work::SelfLink(id));
                replaces.push(None);
            }
            if !refinable {
                continue;
            }
            for l in self.links.of(id as usize) {
                let j = self.links.emitters[l];
                if self.linker.oracle.recheck(&Recheck {
                    emitter_radiosity: self.b[j as usize].as_ref()[0],
                    emitter_radiosity_spread: self.spread[j as usize],
                    receiver_reflectance_max: node.reflectance_max,
                    gap: f64::from(self.links.gaps[l]),
                    reach: f64::from(self.links.reaches[l]),
                }) {
                    work.push(Work::Link(id, j));
                    replaces.push(Some((id, j)));
                }
            }
        }
        let results: Vec<Refined> = work.par_iter().map(|w| self.run(w, refinable)).collect();
        // Applied in work order; an item whose new elements would pass `--max-elements` is
        // undone (the link it re-checked stays as it was), so the budget holds exactly.
        let max_elements = self.linker.options.max_elements.unwrap_or(u64::MAX);
        let mut changed = false;
        let mut rechecked = Vec::new();
        let mut added = Vec::new();
        for (r, replaced) in results.into_iter().zip(replaces) {
            tally.add(&r.tally);
            let (len, mut split, mut marked) = (self.nodes.len(), Vec::new(), Vec::new());
            let mut links = Vec::with_capacity(r.links.len());
            let self_refined = !r.self_refined.is_empty();
            for (base, path) in r.self_refined {
                let id = self.resolve(base, &path, &mut split);
                self.split(id, &mut split);
                if !self.nodes[id as usize].self_refined {
                    self.nodes[id as usize].self_refined = true;
                    marked.push(id);
                }
            }
            for l in r.links {
                let i = self.resolve(l.receiver.0, &l.receiver.1, &mut split);
                let j = self.resolve(l.emitter.0, &l.emitter.1, &mut split);
                links.push(Resolved {
                    receiver: i,
                    emitter: j,
                    gap: l.gap,
                    reach: l.reach,
                    k: l.k,
                    k_sh: l.k_sh,
                    nodes: l.nodes,
                    direction: l.direction,
                });
            }
            if self.nodes.len() as u64 > max_elements {
                for id in split {
                    let node = &mut self.nodes[id as usize];
                    node.children = 0;
                    node.first_child = NONE;
                }
                for id in marked {
                    if (id as usize) < len {
                        self.nodes[id as usize].self_refined = false;
                    }
                }
                self.nodes.truncate(len);
                self.b.truncate(len);
                tally.budget_reached = true;
                continue;
            }
            changed |= replaced.is_some() || self_refined || !links.is_empty();
            rechecked.extend(replaced);
            added.extend(links);
        }
        if changed {
            self.rebuild_links(rechecked, added);
        }
        changed
    }

    /// The stored links less the re-checked ones (`removed`, pairs (receiver, emitter):
    /// their refinement replaces them), plus `added`: per element its old links in order,
    /// then its new ones in the order made.
    fn rebuild_links(&mut self, mut removed: Vec<(u32, u32)>, mut added: Vec<Resolved>) {
        let block = E::N * R::N;
        removed.sort_unstable();
        added.sort_by_key(|a| a.receiver);
        let total = self.links.len().saturating_sub(removed.len()) + added.len();
        let old = std::mem::take(&mut self.links);
        let mut new = Links {
            start: Vec::with_capacity(self.nodes.len() + 1),
            emitters: Vec::with_capacity(total),
            gaps: Vec::with_capacity(total),
            reaches: Vec::with_capacity(total),
            k: Vec::with_capacity(total * block),
            sh_start: Vec::with_capacity(self.nodes.len() + 1),
            k_sh: Vec::new(),
            node_start: Vec::with_capacity(total + 1),
            nodes: Vec::new(),
            directions: Vec::new(),
        };
        let leaves = self.linker.options.link_radiosity == LinkRadiosity::Leaves;
        let mut next_added = added.into_iter().peekable();
        for id in 0..self.nodes.len() as u32 {
            new.start.push(new.emitters.len() as u32);
            new.sh_start.push(new.k_sh.len() as u32);
            let harmonics = self.nodes[id as usize].harmonics;
            for l in old.of(id as usize) {
                let j = old.emitters[l];
                if removed.binary_search(&(id, j)).is_err() {
                    new.emitters.push(j);
                    new.gaps.push(old.gaps[l]);
                    new.reaches.push(old.reaches[l]);
                    new.k.extend_from_slice(&old.k[l * block..(l + 1) * block]);
                    if harmonics && let Some(sh) = old.sh_of(id as usize, l, block) {
                        new.k_sh.extend_from_slice(sh);
                    }
                    new.node_start.push(new.nodes.len() as u32);
                    new.nodes.extend_from_slice(old.nodes_of(l));
                    if leaves {
                        new.directions
                            .push(old.directions.get(l).copied().unwrap_or(Vec3::ZERO));
                    }
                }
            }
            while let Some(a) = next_added.next_if(|a| a.receiver == id) {
                new.emitters.push(a.emitter);
                new.gaps.push(a.gap);
                new.reaches.push(a.reach);
                new.k.extend_from_slice(&a.k);
                new.node_start.push(new.nodes.len() as u32);
                new.nodes.extend_from_slice(&a.nodes);
                if leaves {
                    new.directions.push(a.direction);
                }
                if harmonics {
                    new.k_sh
                        .extend_from_slice(&a.k_sh.unwrap_or_else(|| vec![[0.0; SH_COUNT]; block]));
                }
            }
        }
        new.start.push(new.emitters.len() as u32);
        new.sh_start.push(new.k_sh.len() as u32);
        new.node_start.push(new.nodes.len() as u32);
        self.links = new;
    }

    /// Per arena element, half the range of B_0 over its leaves (children follow their
    /// parents in the arena).
    fn arena_spreads(&self) -> Vec<Rgb> {
        leaf_spreads(
            self.nodes.len(),
            |id| {
                let ids = self.nodes[id].child_ids();
                ids.start as usize..ids.end as usize
            },
            |id| self.b[id].as_ref()[0],
        )
    }

    /// Runs one work item.
    fn run(&self, work: &Work, refinable: bool) -> Refined {
        let mut out = Refined::default();
        let mut scratch = Scratch::new::<R, E>();
        match *work {
            Work::Link(i, j) => {
                let (ri, sj) = (self.side(i), self.side(j));
                self.refine_link(&ri, &sj, refinable, &mut scratch, &mut out, 0);
            }
            Work::SelfLink(i) => {
                let side = self.side(i);
                self.refine_self(&side, refinable, &mut scratch, &mut out);
            }
        }
        out
    }

    /// True when `side` is an arena element with children.
    fn has_children(&self, side: &Side<'_, R, E>) -> bool {
        side.node != NONE && self.nodes[side.node as usize].children > 0
    }

    /// SELF-ORACLE: asks the oracle about the self-transfer of `side` (δ_ii with B_i0); when
    /// it refines, splits the element, links its children to each other and recurses into
    /// the children that are not elements yet (those that are have their own work item).
    fn refine_self(
        &self,
        side: &Side<'_, R, E>,
        refinable: bool,
        scratch: &mut Scratch,
        out: &mut Refined,
    ) {
        if side.data.is_subface() {
            return;
        }
        let gi = &side.geo;
        let internal = self.has_children(side);
        let verdict = self.linker.decide_self(
            gi,
            side.b.as_ref()[0],
            refinable && self.linker.floors_allow(side.data),
            internal,
            &mut out.tally,
        );
        if verdict.decision != Decision::RefineReceiver {
            return;
        }
        out.self_refined.push((side.base, side.path.clone()));
        let kids = self.children(side);
        for (a, ka) in kids.iter().enumerate() {
            for (b, kb) in kids.iter().enumerate() {
                if a != b && mutually_facing(&kb.geo, &ka.geo) {
                    self.refine_link(ka, kb, refinable, scratch, out, 0);
                }
            }
        }
        for k in kids.iter().filter(|k| k.node == NONE) {
            self.refine_self(k, refinable, scratch, out);
        }
    }

    /// Couples receiver `r` and emitter `s`, asks the oracle with B_s0, and stores the link
    /// or refines one side (recursively, in tasks near the top).
    fn refine_link(
        &self,
        r: &Side<'_, R, E>,
        s: &Side<'_, R, E>,
        refinable: bool,
        scratch: &mut Scratch,
        out: &mut Refined,
        depth: u32,
    ) {
        self.linker.couple::<R>(
            &r.geo,
            &s.geo,
            self.has_children(s),
            scratch,
            &mut out.tally,
        );
        let rr = refinable && self.linker.floors_allow(r.data);
        let er = refinable && self.linker.floors_allow(s.data);
        // B holds the emittance every sweep: a cluster's mean hides a light among its faces.
        let spread = Rgb([0, 1, 2].map(|c| s.spread.0[c].max(s.geo.emittance_spread.0[c])));
        let verdict = self.linker.decide::<R>(
            &r.geo,
            &s.geo,
            s.b.as_ref()[0],
            spread,
            rr,
            er,
            scratch,
            &mut out.tally,
        );
        let pairs: Vec<(Side<'_, R, E>, bool)> = match verdict.decision {
            Decision::Accept => {
                // Rounded down, so that a re-check with the same B never exceeds the
                // oracle's own δ (a link accepted at a floor is never re-checked).
                let round_down = |exact: f64| {
                    let g = exact as f32;
                    if f64::from(g) > exact {
                        g.next_down()
                    } else {
                        g
                    }
                };
                let (gap, reach) = if verdict.at_floor {
                    (0.0, 0.0)
                } else {
                    (round_down(verdict.gap), round_down(verdict.reach))
                };
                let leaves = self.linker.options.link_radiosity == LinkRadiosity::Leaves;
                out.links.push(NewLink {
                    receiver: (r.base, r.path.clone()),
                    emitter: (s.base, s.path.clone()),
                    gap,
                    reach,
                    k: scratch.k.iter().map(|v| v.as_vec3()).collect(),
                    k_sh: self
                        .linker
                        .keeps_harmonics(&r.geo)
                        .then(|| scratch.k_sh.iter().map(|k| k.map(|v| v as f32)).collect()),
                    nodes: if leaves && s.geo.planar {
                        link_nodes(&scratch.samples, r.geo.link_normal())
                    } else {
                        Vec::new()
                    },
                    direction: if leaves && !s.geo.planar {
                        (r.geo.centre - s.geo.centre).normalize_or_zero().as_vec3()
                    } else {
                        Vec3::ZERO
                    },
                });
                return;
            }
            Decision::RefineReceiver => self
                .children(r)
                .into_iter()
                .filter(|c| mutually_facing(&s.geo, &c.geo))
                .map(|c| (c, true))
                .collect(),
            Decision::RefineEmitter => self
                .children(s)
                .into_iter()
                .filter(|c| mutually_facing(&c.geo, &r.geo))
                .map(|c| (c, false))
                .collect(),
        };
        let one =
            |(c, receiver): &(Side<'_, R, E>, bool), scratch: &mut Scratch, out: &mut Refined| {
                if *receiver {
                    self.refine_link(c, s, refinable, scratch, out, depth + 1);
                } else {
                    self.refine_link(r, c, refinable, scratch, out, depth + 1);
                }
            };
        if depth < PARALLEL_REFINE_DEPTH && pairs.len() > 1 {
            let parts: Vec<Refined> = pairs
                .par_iter()
                .map(|p| {
                    let mut o = Refined::default();
                    let mut sc = Scratch::new::<R, E>();
                    one(p, &mut sc, &mut o);
                    o
                })
                .collect();
            for p in parts {
                out.tally.add(&p.tally);
                out.links.extend(p.links);
            }
        } else {
            for p in &pairs {
                one(p, scratch, out);
            }
        }
    }

    /// E_iα = Σ_links Σ_β K_{iα;jβ} B_jβ at every element, from its own links (f64 sums in
    /// link order; one task per element); with `SolveOptions::direct_part` also the direct
    /// part, the same sums over the emitters' emittance e_jβ.
    fn gather(&self) -> (Vec<Received<E>>, Option<Vec<Received<E>>>) {
        let direct = self.linker.options.direct_part;
        let both: Vec<(Received<E>, Option<Received<E>>)> = self
            .nodes
            .par_iter()
            .enumerate()
            .map(|(id, node)| {
                let total = self.gather_one(id, node.harmonics, false);
                (
                    total,
                    direct.then(|| self.gather_one(id, node.harmonics, true)),
                )
            })
            .collect();
        let mut totals = Vec::with_capacity(both.len());
        let mut directs = direct.then(|| Vec::with_capacity(both.len()));
        for (t, d) in both {
            totals.push(t);
            if let (Some(ds), Some(d)) = (&mut directs, d) {
                ds.push(d);
            }
        }
        (totals, directs)
    }

    /// The gather of element `id` (see [`Gathering::gather`]): from the emitters' B, or
    /// their emittance only (`emitted`).
    fn gather_one(&self, id: usize, harmonics: bool, emitted: bool) -> Received<E> {
        let block = E::N * R::N;
        let hybrid = self.linker.options.directional == Directional::Hybrid;
        let mut acc = [[DVec3::ZERO; 3]; 10];
        let mut acc_sh = [[[0.0f64; SH_COUNT]; 3]; 10];
        for l in self.links.of(id) {
            let j = self.links.emitters[l] as usize;
            let k = &self.links.k[l * block..(l + 1) * block];
            let k_sh = self.links.sh_of(id, l, block);
            // The hybrid mode keeps the light straight from the emitters (their emittance)
            // in the vector, the rest in the harmonics.
            let emission = self.nodes[j].data.emission();
            let bj = if emitted { &emission } else { &self.b[j] };
            // What the link reads below its emitter, found once for both fields.
            let reading = self.reading(l, j);
            let ratio_of = |b: &dyn Fn(u32) -> R::Array<Rgb>| match &reading {
                Reading::Own => [1.0; 3],
                Reading::Nodes(leaves) => self.field_ratio(l, j, leaves, b),
                Reading::Parts(parts) => directional_ratio(
                    b(j as u32).as_ref()[0],
                    parts.iter().map(|&(c, a)| (b(c).as_ref()[0], a)),
                ),
            };
            let scale_e = if emitted || hybrid && k_sh.is_some() {
                ratio_of(&|id: u32| self.nodes[id as usize].data.emission())
            } else {
                [1.0; 3]
            };
            let scale_b = if emitted {
                scale_e
            } else {
                ratio_of(&|id: u32| self.b[id as usize])
            };
            for beta in 0..R::N {
                let b = [0, 1, 2].map(|c| (f64::from(bj.as_ref()[beta].0[c]) * scale_b[c]) as f32);
                let (to_vector, to_sh) = match k_sh {
                    None => (b, [0.0; 3]),
                    Some(_) if hybrid => {
                        let e = [0, 1, 2]
                            .map(|c| (f64::from(emission.as_ref()[beta].0[c]) * scale_e[c]) as f32);
                        (e, [0, 1, 2].map(|c| b[c] - e[c]))
                    }
                    Some(_) => ([0.0; 3], b),
                };
                for alpha in 0..E::N {
                    let kv = k[alpha * R::N + beta].as_dvec3();
                    for (ac, bc) in acc[alpha].iter_mut().zip(to_vector) {
                        *ac += kv * f64::from(bc);
                    }
                    if let Some(k_sh) = k_sh {
                        let ks = &k_sh[alpha * R::N + beta];
                        for (ac, bc) in acc_sh[alpha].iter_mut().zip(to_sh) {
                            for (a, k) in ac.iter_mut().zip(ks) {
                                *a += f64::from(*k) * f64::from(bc);
                            }
                        }
                    }
                }
            }
        }
        let mut e = Received::<E>::zero(harmonics);
        for (out, a) in e.vector.as_mut().iter_mut().zip(&acc) {
            *out = RgbVector(a.map(|v| v.as_vec3()));
        }
        if let Some(sh) = &mut e.sh {
            for (out, a) in sh.as_mut().iter_mut().zip(&acc_sh) {
                *out = RgbSh(a.map(|c| c.map(|v| v as f32)));
            }
        }
        e
    }

    /// What link `l` reads below its emitter `j` (`--link-radiosity leaves`, j with
    /// children): the arena leaves under its emitter nodes for a planar j, the parts of a
    /// curved j's [`cut`] with their projected areas towards the receiver.
    fn reading(&self, l: usize, j: usize) -> Reading {
        let node = &self.nodes[j];
        if node.children == 0 || self.linker.options.link_radiosity == LinkRadiosity::Element {
            return Reading::Own;
        }
        if !node.planar {
            return match self.links.direction_of(l) {
                Some(w) => Reading::Parts(
                    cut(j as u32, |c| self.nodes[c as usize].child_ids())
                        .into_iter()
                        .map(|c| (c, self.nodes[c as usize].bounds.estimate(w)))
                        .collect(),
                ),
                None => Reading::Own,
            };
        }
        Reading::Nodes(
            self.links
                .nodes_of(l)
                .iter()
                .map(|n| {
                    finest(
                        j as u32,
                        n.y.as_dvec3(),
                        |c| self.nodes[c as usize].child_ids(),
                        |c| &self.nodes[c as usize].shape,
                    )
                })
                .collect(),
        )
    }

    /// The factor per channel on the field `b` (B or the emittance, per element) that link
    /// `l` reads from emitter `j`, with `leaves` its nodes' ([`Gathering::reading`]):
    /// [`ratio`].
    fn field_ratio(
        &self,
        l: usize,
        j: usize,
        leaves: &[u32],
        b: &dyn Fn(u32) -> R::Array<Rgb>,
    ) -> [f64; 3] {
        let own = b(j as u32);
        ratio(
            self.links.nodes_of(l),
            |y| radiosity_at::<R>(&own, &self.nodes[j].shape, y),
            |q, y| {
                let f = leaves[q];
                radiosity_at::<R>(&b(f), &self.nodes[f as usize].shape, y)
            },
        )
    }

    /// (max |B′ − B| over the coefficients of `leaves`, Σ_leaves A |B′_0 − B_0| of the
    /// largest channel).
    fn change(&self, next: &[R::Array<Rgb>], leaves: &[u32]) -> (f64, f64) {
        let (mut change, mut power) = (0.0f64, [0.0f64; 3]);
        for &id in leaves {
            let (new, old) = (&next[id as usize], &self.b[id as usize]);
            for (n, o) in new.as_ref().iter().zip(old.as_ref()) {
                for ch in 0..3 {
                    change = change.max(f64::from((n.0[ch] - o.0[ch]).abs()));
                }
            }
            let a = self.nodes[id as usize].data.area();
            for (ch, p) in power.iter_mut().enumerate() {
                *p += a * f64::from((new.as_ref()[0].0[ch] - old.as_ref()[0].0[ch]).abs());
            }
        }
        (change, power.into_iter().fold(0.0, f64::max))
    }

    /// E pushed down the tree (half-space rule) onto `e`.
    fn push(&self, e: &mut [Received<E>]) {
        let ctx = self.linker.ctx;
        let half = self.linker.options.half_space_push;
        for id in 0..self.nodes.len() {
            let node = &self.nodes[id];
            if node.children == 0 {
                continue;
            }
            let up = node.data.to_push(ctx, &e[id]);
            for c in node.child_ids() {
                let child = &self.nodes[c as usize];
                let pushed = up.push(
                    child.data.push_matrix(ctx),
                    child.frame_normal,
                    half,
                    child.harmonics,
                );
                e[c as usize].add(&pushed);
            }
        }
    }

    /// Push-pull: E pushed down the tree ([`Gathering::push`]); B′ = e + (1 − F_ii) ρ n·E
    /// at the leaves, pulled up to the internal elements.
    fn push_pull(&self, e: &mut [Received<E>], tally: &mut Tally) -> Vec<R::Array<Rgb>> {
        let ctx = self.linker.ctx;
        self.push(e);
        let mut next = vec![R::Array::<Rgb>::default(); self.nodes.len()];
        for id in (0..self.nodes.len()).rev() {
            let node = &self.nodes[id];
            if node.children == 0 {
                let mut b = node.reflector.reflect::<R, E>(&mut e[id], tally);
                for (o, em) in b.as_mut().iter_mut().zip(node.data.emission().as_ref()) {
                    for ch in 0..3 {
                        o.0[ch] += em.0[ch];
                    }
                }
                next[id] = b;
            } else {
                let area = node.data.area();
                let pulled = pull::<R, E, Rgb>(node.child_ids().map(|c| {
                    let child = &self.nodes[c as usize];
                    let w = if area > 0.0 {
                        (child.data.area() / area) as f32
                    } else {
                        0.0
                    };
                    (w, child.data.push_matrix(ctx), &next[c as usize])
                }));
                next[id] = pulled;
            }
        }
        next
    }

    /// The element tree of arena element `id`, for the map and the memory accounting.
    fn assemble(&self, id: u32) -> ElementNode<R, E> {
        let node = &self.nodes[id as usize];
        let children: Vec<ElementNode<R, E>> = node.child_ids().map(|c| self.assemble(c)).collect();
        ElementNode::assembled(
            Arc::clone(&node.data),
            self.b[id as usize],
            self.irradiance.get(id as usize).copied(),
            self.direct
                .as_ref()
                .and_then(|d| d.get(id as usize).copied()),
            children,
        )
    }
}
