//! Greedy dual-edge contraction (Garland, Willmott and Heckbert, I3D 2001; `docs/MATH.md`
//! "Cluster construction"): the dual graph of the mesh's faces, every dual edge keyed on the
//! cost of merging its two clusters, the cheapest merged first, the merged cluster's edges
//! re-keyed, and finally a proximity phase that joins disconnected pieces under one root.
//!
//! Two economies keep it O(N log N) and fast, without changing which merge is cheapest:
//! the heap holds one entry per cluster (its cheapest edge), not one per edge; and an edge
//! is keyed on a cheap lower bound of its cost (shape and balance terms, no eigen-solve)
//! until it reaches the top of the heap, where the exact cost replaces it. Every merge
//! re-keys the merged cluster's edges (its degree stays small on surfaces) and pushes O(1)
//! entries amortised.

use super::ClusterWeights;
use super::quadric::{ClusterQuadric, CostTerms};
use crate::mesh::Mesh;
use crate::prefetch::prefetch;
use glam::{DVec3, Vec3};
use rayon::prelude::*;
use std::cmp::Ordering;

/// A binary merge tree: leaves 0..n are the mesh's triangles (by index), internal node
/// n + i is `merges[i]`; the root is the last node.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MergeTree {
    /// Number of leaves (triangles).
    pub leaves: usize,
    /// The two children of each internal node, in merge order.
    pub merges: Vec<[u32; 2]>,
}

impl MergeTree {
    /// The root node's id.
    pub fn root(&self) -> u32 {
        (self.leaves + self.merges.len() - 1) as u32
    }
}

/// A heap entry: the cheapest dual edge (a, b) of cluster `a` when it was pushed at `time`.
/// There is one live entry per cluster (the latest); ordered so that [`MinHeap`] pops the
/// cheapest first, ties by the edge's (min, max) slots: a fixed order, so the result never
/// depends on the heap's internals. Keys are f32 (rounding is monotone, so a lower bound
/// stays one) to make an entry 16 bytes: four siblings fill one cache line.
#[derive(Clone, Copy, Debug, Default)]
struct Entry {
    cost: f32,
    a: u32,
    b: u32,
    time: u32,
}

impl Entry {
    fn key(&self) -> (u32, u32, u32) {
        (self.a.min(self.b), self.a.max(self.b), self.a)
    }

    fn less(&self, o: &Entry) -> bool {
        match self.cost.total_cmp(&o.cost) {
            Ordering::Less => true,
            Ordering::Greater => false,
            Ordering::Equal => self.key() < o.key(),
        }
    }
}

/// Four entries on one cache line.
#[derive(Clone, Copy, Default)]
#[repr(C, align(64))]
struct Line([Entry; 4]);

/// A 4-ary min-heap laid out so that the four children of a node share one cache line
/// (element j lives at position j + 3, so children 4i+1..4i+4 sit at 4(i+1)..4(i+1)+3):
/// the heap is far larger than the caches, and a sift then costs one miss per level.
struct MinHeap {
    lines: Vec<Line>,
    len: usize,
}

impl MinHeap {
    fn at(&self, j: usize) -> Entry {
        let k = j + 3;
        self.lines[k >> 2].0[k & 3]
    }

    fn set(&mut self, j: usize, e: Entry) {
        let k = j + 3;
        self.lines[k >> 2].0[k & 3] = e;
    }

    fn from(v: Vec<Entry>) -> MinHeap {
        let mut h = MinHeap {
            lines: vec![Line::default(); v.len().div_ceil(4) + 1],
            len: v.len(),
        };
        for (j, e) in v.into_iter().enumerate() {
            h.set(j, e);
        }
        for i in (0..h.len / 4 + 1).rev() {
            h.down(i);
        }
        h
    }

    fn push(&mut self, e: Entry) {
        if (self.len + 3) >> 2 >= self.lines.len() {
            self.lines.push(Line::default());
        }
        let mut i = self.len;
        self.len += 1;
        while i > 0 {
            let p = (i - 1) / 4;
            let pe = self.at(p);
            if e.less(&pe) {
                self.set(i, pe);
                i = p;
            } else {
                break;
            }
        }
        self.set(i, e);
    }

    /// Pops the smallest of the heap and `e` in one sift (a push followed by a pop).
    fn push_pop(&mut self, e: Entry) -> Entry {
        if self.len > 0 && self.at(0).less(&e) {
            let top = self.at(0);
            self.set(0, e);
            self.down(0);
            top
        } else {
            e
        }
    }

    fn pop(&mut self) -> Option<Entry> {
        if self.len == 0 {
            return None;
        }
        self.len -= 1;
        let last = self.at(self.len);
        if self.len == 0 {
            return Some(last);
        }
        let top = self.at(0);
        self.set(0, last);
        self.down(0);
        Some(top)
    }

    fn down(&mut self, mut i: usize) {
        let n = self.len;
        let e = self.at(i);
        loop {
            let c = 4 * i + 1;
            if c >= n {
                break;
            }
            // The grandchildren of this level sit on the four lines after the children's
            // (element 4j + 1 + k lives on line j + 1): start those misses before comparing.
            let line = (c + 3) >> 2;
            for l in line + 1..(line + 5).min(self.lines.len()) {
                prefetch(&self.lines[l]);
            }
            let mut m = c;
            let mut me = self.at(c);
            for k in c + 1..(c + 4).min(n) {
                let ke = self.at(k);
                if ke.less(&me) {
                    m = k;
                    me = ke;
                }
            }
            if me.less(&e) {
                self.set(i, me);
                i = m;
            } else {
                break;
            }
        }
        self.set(i, e);
    }
}

/// One neighbour in a cluster's adjacency list: its slot, the shared border length and the
/// key of merging with it: the exact cost, or (`exact` false) a lower bound of it.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Adj {
    n: u32,
    exact: bool,
    cost: f32,
    shared: f64,
}

/// The resolution of the merge keys: costs are rounded down to a multiple of 2⁻¹⁰ (the
/// level spacing is ln 2 ≈ 0.69). Costs equal in exact arithmetic (the merges of a regular
/// grid) differ in their last bits by the rounding of the input positions, and a mesh scaled
/// by 1 000 is rounded differently: unrounded, that noise chose among equal merges, and the
/// Cornell box scaled by 1 000 got another hierarchy and a radiosity 15% away. Rounded, they
/// tie and are taken in slot order.
const COST_QUANTUM: f64 = 1.0 / 1024.0;

/// A merge cost as a heap key: rounded down to [`COST_QUANTUM`] (monotone, so a lower bound
/// of the cost stays a lower bound of its key).
fn cost_key(cost: f64) -> f32 {
    ((cost / COST_QUANTUM).floor() * COST_QUANTUM) as f32
}

/// A proximity cost (dimensionless, ≥ 0) as a heap key: its f32 mantissa truncated to 10
/// bits, for the reason of [`COST_QUANTUM`] (relative, as these costs span many decades).
fn proximity_key(cost: f64) -> f32 {
    f32::from_bits((cost as f32).to_bits() & !((1u32 << 13) - 1))
}

/// What a merge pays per level its tree would grow beyond [`DEPTH_SLACK`] log₂ n: as much
/// as doubling its area (the balance term's level spacing).
const DEPTH_WEIGHT: f64 = std::f64::consts::LN_2;

/// The depth a cluster of n faces may reach free, in units of log₂ n (a balanced tree's).
const DEPTH_SLACK: f64 = 2.0;

/// How many neighbours in Morton order each disconnected piece is linked to for the
/// proximity phase (the graph is connected already with 1; more gives better choices).
const PROXIMITY_WINDOW: usize = 3;

/// The contraction state. Slot `s` holds the live cluster whose representative is `s`
/// (a merged cluster takes its first part's slot), `node[s]` its id in the merge tree.
struct Contraction<'w> {
    weights: &'w ClusterWeights,
    quadric: Vec<ClusterQuadric>,
    /// (area, perimeter) of each slot, a copy of the quadric's, for the lower-bound keys.
    shape: Vec<[f64; 2]>,
    bounds: Vec<[Vec3; 2]>,
    /// (depth of its merge tree, faces) of each slot, for the depth term.
    tree: Vec<[u32; 2]>,
    adj: Vec<Vec<Adj>>,
    /// An empty list whose allocation the next merged adjacency list takes (the merged-away
    /// first list's, recycled): one allocation fewer per merge.
    spare: Vec<Adj>,
    /// The time of each cluster's live heap entry (0: none; a merged-away slot is reset
    /// to 0).
    best_time: Vec<u32>,
    time: u32,
    alive: Vec<bool>,
    node: Vec<u32>,
    merges: Vec<[u32; 2]>,
    proximity: bool,
    diag2: f64,
    total_area: f64,
    terms: Option<Vec<CostTerms>>,
}

impl Contraction<'_> {
    /// The cost of merging slots `a` and `b`: the weighted terms plus ln(A / A_model), the
    /// balance term, and the depth term (see [`ClusterWeights`]).
    fn cost(&self, a: u32, b: u32, shared: f64) -> f32 {
        if self.proximity {
            return self.proximity_cost(a, b);
        }
        let (qa, qb) = (&self.quadric[a as usize], &self.quadric[b as usize]);
        let m = qa.merge(qb, shared);
        let t = m.terms(qa.compactness(), qb.compactness());
        cost_key(self.weights.combine(&t) + (m.area / self.total_area).ln() + self.depth_term(a, b))
    }

    /// The depth term (see [`ClusterWeights`]): ln 2 · max(0, d − 2 log₂ n) for the merged
    /// cluster's tree depth d and faces n.
    fn depth_term(&self, a: u32, b: u32) -> f64 {
        DEPTH_WEIGHT * self.excess_depth(a, b)
    }

    /// max(0, d − 2 log₂ n): the levels by which merging slots `a` and `b` would make a tree
    /// deeper than [`DEPTH_SLACK`] balanced ones.
    fn excess_depth(&self, a: u32, b: u32) -> f64 {
        let ([da, na], [db, nb]) = (self.tree[a as usize], self.tree[b as usize]);
        let depth = f64::from(1 + da.max(db));
        let faces = f64::from(na + nb);
        (depth - DEPTH_SLACK * faces.log2()).max(0.0)
    }

    /// A lower bound of [`Contraction::cost`] without the eigen-solve: the shape, balance
    /// and depth terms alone (planarity and orientation are ≥ 0, and floating-point addition of
    /// non-negative terms is monotone, so the bound holds bitwise). Edges are keyed on it
    /// until they reach the top of the heap, so most edges of a merged cluster, superseded
    /// before they are popped, never pay for the exact cost.
    fn lower_cost(&self, a: u32, b: u32, shared: f64) -> f32 {
        if self.proximity {
            return self.proximity_cost(a, b);
        }
        // From the compact (area, perimeter) table: the full quadrics are 168 bytes each and
        // this runs for every edge of every merged cluster.
        let ([aa, pa], [ab, pb]) = (self.shape[a as usize], self.shape[b as usize]);
        let area = aa + ab;
        let perimeter = (pa + pb - 2.0 * shared).max(0.0);
        let g = ClusterQuadric::compactness_of(perimeter, area);
        let g1 = ClusterQuadric::compactness_of(pa, aa);
        let g2 = ClusterQuadric::compactness_of(pb, ab);
        let shape = ClusterQuadric::shape_term(g, g1, g2);
        cost_key(self.weights.shape * shape + (area / self.total_area).ln() + self.depth_term(a, b))
    }

    /// Replaces the lower bound of edge (a, b) by its exact cost, in both lists.
    fn make_exact(&mut self, a: u32, b: u32) {
        let Ok(i) = self.adj[a as usize].binary_search_by_key(&b, |x| x.n) else {
            return;
        };
        let shared = self.adj[a as usize][i].shared;
        let cost = self.cost(a.min(b), a.max(b), shared);
        self.adj[a as usize][i].cost = cost;
        self.adj[a as usize][i].exact = true;
        if let Ok(j) = self.adj[b as usize].binary_search_by_key(&a, |x| x.n) {
            self.adj[b as usize][j].cost = cost;
            self.adj[b as usize][j].exact = true;
        }
    }

    /// The stored key of edge (a, b) and whether it is exact.
    fn key(&self, a: u32, b: u32) -> Option<(f32, bool)> {
        let l = &self.adj[a as usize];
        l.binary_search_by_key(&b, |x| x.n)
            .ok()
            .map(|i| (l[i].cost, l[i].exact))
    }

    /// Squared gap between the two bounding boxes, plus a hundredth of the squared centre
    /// distance to order overlapping pieces, over the model's squared diagonal
    /// (dimensionless), doubled per level of [`Contraction::excess_depth`] (the depth term
    /// on this cost's multiplicative scale: the main piece of a scan would otherwise take its
    /// small loose pieces one by one, a level each).
    fn proximity_cost(&self, a: u32, b: u32) -> f32 {
        let [la, ha] = self.bounds[a as usize];
        let [lb, hb] = self.bounds[b as usize];
        let gap = (la - hb).max(lb - ha).max(Vec3::ZERO).as_dvec3();
        let dc = ((la + ha) - (lb + hb)).as_dvec3() * 0.5;
        let cost = (gap.length_squared() + 0.01 * dc.length_squared()) / self.diag2;
        proximity_key(cost * self.excess_depth(a, b).exp2())
    }

    /// The cheapest edge of slot `a`, ties by neighbour slot.
    fn best(&self, a: u32) -> Option<Adj> {
        let mut best: Option<Adj> = None;
        for &x in &self.adj[a as usize] {
            if best.is_none_or(|b| x.cost < b.cost || (x.cost == b.cost && x.n < b.n)) {
                best = Some(x);
            }
        }
        best
    }

    /// A new entry for slot `a`'s cheapest edge, superseding its previous entry.
    fn new_entry(&mut self, a: u32) -> Option<Entry> {
        let x = self.best(a)?;
        self.time += 1;
        self.best_time[a as usize] = self.time;
        Some(Entry {
            cost: x.cost,
            a,
            b: x.n,
            time: self.time,
        })
    }

    /// Pushes slot `a`'s cheapest edge, superseding its previous entry.
    fn push_best(&mut self, a: u32, heap: &mut MinHeap) {
        if let Some(e) = self.new_entry(a) {
            heap.push(e);
        }
    }

    /// Starts the cache misses that processing entry `e` will take (its ends' liveness,
    /// entry times and adjacency lists), to overlap them with the current step's work: the
    /// contraction is bound by memory latency on large meshes. Reads only the list headers.
    #[inline]
    fn prefetch_entry(&self, e: &Entry) {
        let (a, b) = (e.a as usize, e.b as usize);
        if a < self.alive.len() && b < self.alive.len() {
            prefetch(&self.best_time[a]);
            prefetch(&self.alive[b]);
            prefetch(self.adj[a].as_ptr());
            prefetch(&self.adj[b]);
        }
    }

    /// True when `e` is slot `a`'s latest entry (its other end may have changed since). A
    /// slot merged away has time 0, which no entry has (times start at 1), so one load
    /// decides: the same answer as `alive[a] && best_time[a] == e.time`.
    fn is_current(&self, e: &Entry) -> bool {
        self.best_time[e.a as usize] == e.time
    }

    /// Merges slot `b` into slot `a` (a < b), re-keys the merged cluster's edges and returns
    /// the entry of its cheapest. Neighbours push nothing: every edge whose key changed is an edge of the
    /// merged cluster, covered by its entry, and a neighbour's entry that pointed at `a` or
    /// `b` is re-pushed when it is popped (see [`contract`]).
    fn merge(&mut self, a: u32, b: u32) -> Option<Entry> {
        let (ai, bi) = (a as usize, b as usize);
        let adj_a = std::mem::take(&mut self.adj[ai]);
        let adj_b = std::mem::take(&mut self.adj[bi]);
        let shared: f64 = adj_a.iter().filter(|x| x.n == b).map(|x| x.shared).sum();
        if let Some(terms) = &mut self.terms {
            let (qa, qb) = (&self.quadric[ai], &self.quadric[bi]);
            terms.push(
                qa.merge(qb, shared)
                    .terms(qa.compactness(), qb.compactness()),
            );
        }
        self.quadric[ai] = self.quadric[ai].merge(&self.quadric[bi], shared);
        self.shape[ai] = [self.quadric[ai].area, self.quadric[ai].perimeter];
        let [la, ha] = self.bounds[ai];
        let [lb, hb] = self.bounds[bi];
        self.bounds[ai] = [la.min(lb), ha.max(hb)];
        let ([da, na], [db, nb]) = (self.tree[ai], self.tree[bi]);
        self.tree[ai] = [1 + da.max(db), na + nb];
        self.alive[bi] = false;
        self.best_time[bi] = 0;
        self.merges.push([self.node[ai], self.node[bi]]);
        self.node[ai] = (self.quadric.len() + self.merges.len() - 1) as u32;
        let mut merged = std::mem::take(&mut self.spare);
        merge_adjacency_into(&adj_a, &adj_b, a, b, &mut merged);
        // Touch every neighbour's quadric and adjacency list first: independent loads that
        // the processor overlaps, where the costing loop below would wait for each miss in
        // turn (the contraction is bound by memory latency on large meshes).
        let mut touch = 0.0f64;
        for x in &merged {
            let l = &self.adj[x.n as usize];
            touch += self.shape[x.n as usize][0] + l.first().map_or(0.0, |y| y.shared);
        }
        std::hint::black_box(touch);
        for x in merged.iter_mut() {
            x.cost = self.lower_cost(a, x.n, x.shared);
            x.exact = self.proximity;
        }
        for &x in &merged {
            let list = &mut self.adj[x.n as usize];
            list.retain(|y| y.n != a && y.n != b);
            let at = list.partition_point(|y| y.n < a);
            list.insert(
                at,
                Adj {
                    n: a,
                    exact: x.exact,
                    shared: x.shared,
                    cost: x.cost,
                },
            );
        }
        self.adj[ai] = merged;
        self.spare = adj_a;
        self.spare.clear();
        self.new_entry(a)
    }

    /// Links the remaining pieces to their neighbours in Morton order of their box centres
    /// and switches to proximity costs.
    fn start_proximity(&mut self, heap: &mut MinHeap, lo: Vec3, hi: Vec3) {
        self.proximity = true;
        let ext = (hi - lo).max(Vec3::splat(f32::MIN_POSITIVE)).as_dvec3();
        let mut roots: Vec<(u64, u32)> = (0..self.alive.len() as u32)
            .filter(|&s| self.alive[s as usize])
            .map(|s| {
                let [l, h] = self.bounds[s as usize];
                let c = ((l + h).as_dvec3() * 0.5 - lo.as_dvec3()) / ext;
                (morton(c), s)
            })
            .collect();
        roots.sort_unstable();
        for i in 0..roots.len() {
            for j in i + 1..(i + 1 + PROXIMITY_WINDOW).min(roots.len()) {
                let (a, b) = (roots[i].1, roots[j].1);
                let cost = self.proximity_cost(a, b);
                let edge = |n| Adj {
                    n,
                    exact: true,
                    shared: 0.0,
                    cost,
                };
                self.adj[a as usize].push(edge(b));
                self.adj[b as usize].push(edge(a));
            }
        }
        for &(_, s) in &roots {
            let l = &mut self.adj[s as usize];
            l.sort_unstable_by_key(|x| x.n);
            l.dedup_by_key(|x| x.n);
        }
        for &(_, s) in &roots {
            self.push_best(s, heap);
        }
    }
}

/// [`merge_adjacency_into`] into a new list (for the tests).
#[cfg(test)]
fn merge_adjacency(x: &[Adj], y: &[Adj], a: u32, b: u32) -> Vec<Adj> {
    let mut out = Vec::new();
    merge_adjacency_into(x, y, a, b, &mut out);
    out
}

/// The adjacency of the union of `a` and `b`, sorted by neighbour, with the border
/// lengths of a neighbour of both added (costs left to the caller), into `out`
/// (cleared first, its allocation reused).
fn merge_adjacency_into(x: &[Adj], y: &[Adj], a: u32, b: u32, out: &mut Vec<Adj>) {
    out.clear();
    out.reserve(x.len() + y.len());
    let (mut i, mut j) = (0, 0);
    while i < x.len() || j < y.len() {
        let next = if j == y.len() || (i < x.len() && x[i].n <= y[j].n) {
            i += 1;
            x[i - 1]
        } else {
            j += 1;
            y[j - 1]
        };
        if next.n == a || next.n == b {
            continue;
        }
        match out.last_mut() {
            Some(last) if last.n == next.n => last.shared += next.shared,
            _ => out.push(next),
        }
    }
}

/// Interleaves 21 bits of each coordinate in [0, 1] into a Morton code.
fn morton(c: DVec3) -> u64 {
    let q = |v: f64| -> u64 {
        let x = (v.clamp(0.0, 1.0) * ((1u64 << 21) - 1) as f64) as u64;
        let mut x = x & 0x1f_ffff;
        x = (x | x << 32) & 0x001f_0000_0000_ffff;
        x = (x | x << 16) & 0x001f_0000_ff00_00ff;
        x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
        x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
        (x | x << 2) & 0x1249_2492_4924_9249
    };
    q(c.x) | q(c.y) << 1 | q(c.z) << 2
}

/// Builds the merge tree of `mesh`. `progress(done, total)` is called now and then with
/// the number of merges done. With `record`, the accepted merges' cost terms are returned
/// in merge order (for calibrating the weights).
pub fn contract(
    mesh: &Mesh,
    weights: &ClusterWeights,
    progress: &mut dyn FnMut(usize, usize),
    record: bool,
) -> (MergeTree, Option<Vec<CostTerms>>) {
    let n = mesh.triangle_count();
    let tris = mesh.triangles();
    let pos = mesh.positions();
    let bounds = mesh.bounds();
    // Coordinates relative to the box centre keep Σppᵀ − ΣpΣpᵀ/n accurate far from the
    // origin; the centre scales exactly with the mesh, so costs stay scale-free.
    let origin = bounds.center().as_dvec3();
    let diag2 = f64::from(bounds.diagonal()).powi(2).max(f64::MIN_POSITIVE);
    // Slots in Morton order of the face centroids: a cluster's neighbours then sit near
    // it in memory, and the contraction, bound by the latency of reading neighbours'
    // quadrics and adjacency lists, runs several times faster on large meshes. Slots break
    // ties between equal keys, so the centroids are measured in a cube of the largest
    // extent: per-axis extents put the rounding noise of a nearly flat wall's thickness
    // into the code, and a scaled copy of the wall got another slot order.
    let ext =
        DVec3::splat(f64::from(bounds.extent().max_element()).max(f64::from(f32::MIN_POSITIVE)));
    let lo = bounds.min.as_dvec3();
    let mut order: Vec<(u64, u32)> = (0..n)
        .into_par_iter()
        .map(|t| {
            let c = mesh.corners(t).map(Vec3::as_dvec3);
            (morton(((c[0] + c[1] + c[2]) / 3.0 - lo) / ext), t as u32)
        })
        .collect();
    order.par_sort_unstable();
    let face_of: Vec<u32> = order.into_iter().map(|(_, t)| t).collect();
    let mut slot_of = vec![0u32; n];
    for (s, &t) in face_of.iter().enumerate() {
        slot_of[t as usize] = s as u32;
    }
    let (quadric, fbounds): (Vec<ClusterQuadric>, Vec<[Vec3; 2]>) = face_of
        .par_iter()
        .map(|&t| {
            let t = t as usize;
            let c = mesh.corners(t);
            let rel = c.map(|p| p.as_dvec3() - origin);
            let q = ClusterQuadric::triangle(rel, mesh.area_vector(t));
            (q, [c[0].min(c[1]).min(c[2]), c[0].max(c[1]).max(c[2])])
        })
        .unzip();

    // Dual edges: faces sorted by the (undirected) edges they hold; k faces on one edge
    // are chained (k − 1 dual edges), which caps the O(k²) of non-manifold fans.
    let mut half: Vec<(u64, u32)> = (0..n)
        .into_par_iter()
        .flat_map_iter(|t| {
            let [a, b, c] = tris[t];
            let slot = slot_of[t];
            [(a, b), (b, c), (c, a)].map(move |(u, v)| {
                let (u, v) = (u.min(v), u.max(v));
                ((u64::from(u) << 32) | u64::from(v), slot)
            })
        })
        .collect();
    half.par_sort_unstable();
    let mut adj: Vec<Vec<Adj>> = vec![Vec::new(); n];
    let edge = |n: u32, shared: f64| Adj {
        n,
        exact: false,
        shared,
        cost: 0.0,
    };
    let mut i = 0;
    while i < half.len() {
        let mut j = i + 1;
        while j < half.len() && half[j].0 == half[i].0 {
            j += 1;
        }
        if j - i >= 2 {
            let key = half[i].0;
            let (u, v) = ((key >> 32) as usize, (key & 0xffff_ffff) as usize);
            let len = (pos[u].as_dvec3() - pos[v].as_dvec3()).length();
            for k in i..j - 1 {
                let (f, g) = (half[k].1, half[k + 1].1);
                adj[f as usize].push(edge(g, len));
                adj[g as usize].push(edge(f, len));
            }
        }
        i = j;
    }
    drop(half);
    adj.par_iter_mut().for_each(|l| {
        l.sort_unstable_by_key(|x| x.n);
        // Two faces sharing several edges (a folded pair, a duplicated face) are one dual
        // edge whose border is the sum.
        let mut out: Vec<Adj> = Vec::with_capacity(l.len());
        for &x in l.iter() {
            match out.last_mut() {
                Some(last) if last.n == x.n => last.shared += x.shared,
                _ => out.push(x),
            }
        }
        *l = out;
    });

    let mut st = Contraction {
        weights,
        shape: quadric.iter().map(|q| [q.area, q.perimeter]).collect(),
        quadric,
        bounds: fbounds,
        tree: vec![[0, 1]; n],
        adj: Vec::new(),
        spare: Vec::new(),
        best_time: vec![0; n],
        time: 0,
        alive: vec![true; n],
        node: face_of,
        merges: Vec::with_capacity(n.saturating_sub(1)),
        proximity: false,
        diag2,
        total_area: mesh.total_area(),
        terms: record.then(Vec::new),
    };
    adj.par_iter_mut().enumerate().for_each(|(a, l)| {
        for x in l.iter_mut() {
            x.cost = st.lower_cost(a as u32, x.n, x.shared);
        }
    });
    st.adj = adj;
    let initial: Vec<Entry> = (0..n as u32).filter_map(|a| st.new_entry(a)).collect();
    let mut heap = MinHeap::from(initial);
    let total = n - 1;
    let step = (total / 256).max(1);
    progress(0, total);
    // The one entry made by the last step, not yet in the heap: when it is the cheapest, it
    // is taken at once, which saves a push and a pop per step most of the time.
    let mut pending: Option<Entry> = None;
    while st.merges.len() < total {
        let next = match pending.take() {
            Some(p) => Some(heap.push_pop(p)),
            None => heap.pop(),
        };
        let Some(e) = next else {
            // The dual graph is exhausted with pieces left: join them by proximity. The
            // proximity graph is connected, so this happens at most once.
            if st.proximity {
                break;
            }
            st.start_proximity(&mut heap, bounds.min, bounds.max);
            continue;
        };
        // The heap's new top is most often the next entry processed.
        if heap.len > 0 {
            st.prefetch_entry(&heap.at(0));
        }
        if !st.is_current(&e) {
            continue;
        }
        // Invariant: every edge's key is ≥ the key of some live entry of one of its ends,
        // so the first current entry whose key is still the edge's is the cheapest edge.
        pending = match st.key(e.a, e.b).filter(|_| st.alive[e.b as usize]) {
            Some((k, true)) if k == e.cost => {
                let next = st.merge(e.a.min(e.b), e.a.max(e.b));
                if st.merges.len().is_multiple_of(step) {
                    progress(st.merges.len(), total);
                }
                next
            }
            Some((k, false)) if k == e.cost => {
                st.make_exact(e.a, e.b);
                st.new_entry(e.a)
            }
            // The other end was merged away or the key changed since the push: the entry
            // still bounds `a`'s other edges from below, so push `a`'s cheapest anew.
            _ => st.new_entry(e.a),
        };
    }
    // The proximity graph is connected, so nothing should be left; should a piece be left
    // all the same (a NaN cost, say), join the rest in slot order rather than return a
    // forest.
    let left: Vec<u32> = (0..n as u32).filter(|&s| st.alive[s as usize]).collect();
    for &b in left.iter().skip(1) {
        st.merge(left[0], b);
    }
    progress(st.merges.len(), total);
    let tree = MergeTree {
        leaves: n,
        merges: st.merges,
    };
    (tree, st.terms)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn adjacency_merge() {
        let e = |n: u32, shared: f64| Adj {
            n,
            exact: false,
            shared,
            cost: 0.0,
        };
        let x = [e(1, 1.0), e(3, 2.0), e(5, 1.0)];
        let y = [e(0, 1.0), e(3, 0.5), e(6, 1.0)];
        assert_eq!(
            merge_adjacency(&x, &y, 0, 1),
            vec![e(3, 2.5), e(5, 1.0), e(6, 1.0)]
        );
    }

    #[test]
    fn heap_pops_in_order() {
        let mut r = 12345u64;
        let mut entries = Vec::new();
        let mut h = MinHeap::from(Vec::new());
        for i in 0..1000 {
            r = r
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let e = Entry {
                cost: (r >> 54) as f32,
                a: i,
                b: i + 1,
                time: 0,
            };
            h.push(e);
            entries.push(e);
        }
        let mut h2 = MinHeap::from(entries);
        let mut last = f32::NEG_INFINITY;
        while let Some(e) = h.pop() {
            assert!(e.cost >= last);
            last = e.cost;
            assert_eq!(h2.pop().map(|x| x.a), Some(e.a));
        }
        assert!(h2.pop().is_none());
        // push_pop returns the smaller of the new entry and the top.
        let mk = |c: f32, a: u32| Entry {
            cost: c,
            a,
            b: a + 1,
            time: 0,
        };
        let mut h = MinHeap::from(vec![mk(3.0, 0), mk(1.0, 1), mk(2.0, 2)]);
        assert_eq!(h.push_pop(mk(0.5, 3)).a, 3);
        assert_eq!(h.push_pop(mk(5.0, 4)).a, 1);
        let order: Vec<u32> = std::iter::from_fn(|| h.pop()).map(|e| e.a).collect();
        assert_eq!(order, vec![2, 0, 4]);
    }

    #[test]
    fn morton_orders_by_octant() {
        assert!(morton(DVec3::ZERO) < morton(DVec3::new(1.0, 0.0, 0.0)));
        assert!(morton(DVec3::new(1.0, 0.0, 0.0)) < morton(DVec3::new(0.0, 1.0, 0.0)));
        assert_eq!(morton(DVec3::ONE), (1u64 << 63) - 1);
    }
}
