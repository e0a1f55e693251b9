//! A binned surface-area-heuristic BVH over primitive bounding boxes: flat depth-first node
//! array (left child right after its parent), at most [`MAX_LEAF`] primitives per leaf.
//!
//! Construction: at each node the primitives' centroids are binned into [`BINS`] slots along
//! each axis and the split minimising the SAH cost
//! C = N_L A_L + N_R A_R (relative to the parent) is taken; a node becomes a leaf when no
//! split beats N · A_parent or it holds at most [`MAX_LEAF`] primitives. Large nodes build
//! their two subtrees with `rayon::join`; each subtree fills its own node array and the two
//! are concatenated in a fixed order, so the tree is the same for any thread count.

use glam::{Vec3, Vec3A};

/// Centroid bins per split.
const BINS: usize = 16;
/// Most primitives in a leaf.
pub(crate) const MAX_LEAF: usize = 4;
/// Nodes with more primitives than this build their children in parallel.
const PARALLEL_THRESHOLD: usize = 16 * 1024;

/// A BVH node: a box and either two children (`count == 0`: left = this + 1, right =
/// `index`) or a leaf of `count` primitives starting at `index` in the reordered order.
#[derive(Clone, Copy, Debug)]
#[repr(C)]
pub(crate) struct Node {
    pub min: [f32; 3],
    pub index: u32,
    pub max: [f32; 3],
    pub count: u32,
}

impl Node {
    #[inline]
    pub fn min(&self) -> Vec3 {
        Vec3::from(self.min)
    }
    #[inline]
    pub fn max(&self) -> Vec3 {
        Vec3::from(self.max)
    }
}

/// A primitive reference during construction.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PrimRef {
    pub min: Vec3,
    pub max: Vec3,
    pub centroid: Vec3,
    /// The primitive's index in the input.
    pub id: u32,
}

impl PrimRef {
    /// A reference for a primitive with the given box.
    pub fn new(id: u32, min: Vec3, max: Vec3) -> PrimRef {
        PrimRef {
            min,
            max,
            centroid: 0.5 * (min + max),
            id,
        }
    }
}

#[derive(Clone, Copy)]
struct Bounds {
    min: Vec3,
    max: Vec3,
}

impl Bounds {
    const EMPTY: Bounds = Bounds {
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
    };
    fn grow_box(&mut self, min: Vec3, max: Vec3) {
        self.min = self.min.min(min);
        self.max = self.max.max(max);
    }
    fn grow_point(&mut self, p: Vec3) {
        self.grow_box(p, p);
    }
    /// Half the surface area (the SAH only compares ratios); 0 for an empty box.
    fn half_area(&self) -> f32 {
        let d = self.max - self.min;
        if d.x < 0.0 {
            0.0
        } else {
            d.x * d.y + d.y * d.z + d.z * d.x
        }
    }
}

/// Builds the BVH: returns the nodes (root first) and the primitive ids in leaf order.
/// `prims` must be non-empty.
pub(crate) fn build(mut prims: Vec<PrimRef>) -> (Vec<Node>, Vec<u32>) {
    let nodes = build_range(&mut prims, 0);
    let order = prims.iter().map(|p| p.id).collect();
    (nodes, order)
}

fn leaf(bounds: &Bounds, offset: usize, count: usize) -> Node {
    Node {
        min: bounds.min.to_array(),
        index: offset as u32,
        max: bounds.max.to_array(),
        count: count as u32,
    }
}

/// Builds the subtree over `prims`, which sit at `offset` in the final order. Node indices
/// in the result are local (root = 0).
fn build_range(prims: &mut [PrimRef], offset: usize) -> Vec<Node> {
    let mut bounds = Bounds::EMPTY;
    let mut cbounds = Bounds::EMPTY;
    for p in prims.iter() {
        bounds.grow_box(p.min, p.max);
        cbounds.grow_point(p.centroid);
    }
    let n = prims.len();
    if n <= MAX_LEAF {
        return vec![leaf(&bounds, offset, n)];
    }
    let mid = match find_split(prims, &bounds, &cbounds) {
        Some((axis, pos)) => partition(prims, |p| p.centroid[axis] < pos),
        // The SAH prefers a leaf.
        None if n <= 2 * MAX_LEAF => return vec![leaf(&bounds, offset, n)],
        // All centroids equal: split in halves below.
        None => 0,
    };
    let mid = if mid == 0 || mid == n {
        // No useful split: split the centroid order (ties by id) in halves, so the depth
        // stays logarithmic even for many coincident primitives.
        let axis = longest_axis(&cbounds);
        prims.sort_unstable_by(|a, b| {
            a.centroid[axis]
                .total_cmp(&b.centroid[axis])
                .then(a.id.cmp(&b.id))
        });
        n / 2
    } else {
        mid
    };
    let (lp, rp) = prims.split_at_mut(mid);
    let (left, right) = if n > PARALLEL_THRESHOLD {
        rayon::join(|| build_range(lp, offset), || build_range(rp, offset + mid))
    } else {
        (build_range(lp, offset), build_range(rp, offset + mid))
    };
    let mut nodes = Vec::with_capacity(1 + left.len() + right.len());
    let right_base = 1 + left.len();
    nodes.push(Node {
        min: bounds.min.to_array(),
        index: right_base as u32,
        max: bounds.max.to_array(),
        count: 0,
    });
    append_shifted(&mut nodes, &left, 1);
    append_shifted(&mut nodes, &right, right_base);
    nodes
}

fn append_shifted(nodes: &mut Vec<Node>, sub: &[Node], base: usize) {
    nodes.extend(sub.iter().map(|&nd| {
        let mut nd = nd;
        if nd.count == 0 {
            nd.index += base as u32;
        }
        nd
    }));
}

fn longest_axis(b: &Bounds) -> usize {
    let d = b.max - b.min;
    if d.x >= d.y && d.x >= d.z {
        0
    } else if d.y >= d.z {
        1
    } else {
        2
    }
}

/// The best binned SAH split (axis, position) over the three axes, or `None` when a leaf
/// is cheaper or the centroids do not spread.
fn find_split(prims: &[PrimRef], bounds: &Bounds, cbounds: &Bounds) -> Option<(usize, f32)> {
    let mut best: Option<(f32, usize, f32)> = None;
    for axis in 0..3 {
        if let Some((cost, pos)) = best_split_on_axis(prims, cbounds, axis)
            && best.is_none_or(|(c, ..)| cost < c)
        {
            best = Some((cost, axis, pos));
        }
    }
    let (cost, axis, pos) = best?;
    // Leaf cost N · A (intersection and traversal costs 1, relative to the parent area).
    let leaf_cost = prims.len() as f32 * bounds.half_area();
    if prims.len() <= 2 * MAX_LEAF && cost + bounds.half_area() >= leaf_cost {
        return None;
    }
    Some((axis, pos))
}

/// The cheapest of the [`BINS`] − 1 bin boundaries on one axis: (SAH cost, position).
fn best_split_on_axis(prims: &[PrimRef], cbounds: &Bounds, axis: usize) -> Option<(f32, f32)> {
    let lo = cbounds.min[axis];
    let extent = cbounds.max[axis] - lo;
    if extent.is_nan() || extent <= 0.0 {
        return None;
    }
    let scale = BINS as f32 / extent;
    let mut counts = [0usize; BINS];
    let mut boxes = [Bounds::EMPTY; BINS];
    for p in prims {
        let b = (((p.centroid[axis] - lo) * scale) as usize).min(BINS - 1);
        counts[b] += 1;
        boxes[b].grow_box(p.min, p.max);
    }
    // Sweep from the right for suffix areas and counts.
    let mut right_area = [0.0f32; BINS];
    let mut right_count = [0usize; BINS];
    let mut acc = Bounds::EMPTY;
    let mut cnt = 0;
    for i in (1..BINS).rev() {
        acc.grow_box(boxes[i].min, boxes[i].max);
        cnt += counts[i];
        right_area[i] = acc.half_area();
        right_count[i] = cnt;
    }
    let mut best = (f32::INFINITY, 0usize);
    let mut acc = Bounds::EMPTY;
    let mut cnt = 0;
    for i in 0..BINS - 1 {
        acc.grow_box(boxes[i].min, boxes[i].max);
        cnt += counts[i];
        if cnt == 0 || right_count[i + 1] == 0 {
            continue;
        }
        let cost = cnt as f32 * acc.half_area() + right_count[i + 1] as f32 * right_area[i + 1];
        if cost < best.0 {
            best = (cost, i + 1);
        }
    }
    best.0
        .is_finite()
        .then(|| (best.0, lo + best.1 as f32 / scale))
}

/// Partitions in place (stable enough for determinism: the result depends only on the
/// input order) and returns the number of elements satisfying `pred`.
fn partition(prims: &mut [PrimRef], pred: impl Fn(&PrimRef) -> bool) -> usize {
    let mut i = 0;
    for j in 0..prims.len() {
        if pred(&prims[j]) {
            prims.swap(i, j);
            i += 1;
        }
    }
    i
}

/// The entry distance of a ray (origin `o`, inverse direction `inv`) into a node's box
/// within [t_min, t_max], or `None` when it misses. SIMD (`Vec3A`) slabs; NaN-safe: the
/// min/max reductions drop the NaN that 0 · ∞ gives for a ray in a slab's plane.
#[inline]
pub(crate) fn ray_box(node: &Node, o: Vec3A, inv: Vec3A, t_min: f32, t_max: f32) -> Option<f32> {
    let t0 = (Vec3A::from_array(node.min) - o) * inv;
    let t1 = (Vec3A::from_array(node.max) - o) * inv;
    let lo = t0.min(t1);
    let hi = t0.max(t1);
    let enter = t_min.max(lo.x).max(lo.y).max(lo.z);
    let exit = t_max.min(hi.x).min(hi.y).min(hi.z);
    if enter <= exit { Some(enter) } else { None }
}

/// The squared distance from `p` to a node's box (0 inside).
#[inline]
pub(crate) fn point_box_distance2(node: &Node, p: Vec3) -> f32 {
    let d = (node.min() - p).max(p - node.max()).max(Vec3::ZERO);
    d.length_squared()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_primitive_is_in_exactly_one_leaf_and_boxes_nest() {
        let mut prims = Vec::new();
        for i in 0..1000u32 {
            let f = i as f32;
            let c = Vec3::new((f * 0.37).sin(), (f * 0.11).cos(), (f * 0.07).sin() * 3.0);
            prims.push(PrimRef::new(i, c - 0.01, c + 0.01));
        }
        // Many identical boxes too.
        for i in 1000..1100u32 {
            prims.push(PrimRef::new(i, Vec3::ZERO, Vec3::ONE));
        }
        let (nodes, order) = build(prims.clone());
        let mut seen = vec![0; prims.len()];
        for &id in &order {
            seen[id as usize] += 1;
        }
        assert!(seen.iter().all(|&s| s == 1));
        let mut leaf_total = 0;
        for (i, n) in nodes.iter().enumerate() {
            if n.count > 0 {
                leaf_total += n.count as usize;
                assert!(n.count as usize <= 2 * MAX_LEAF);
                for k in n.index..n.index + n.count {
                    let p = &prims[order[k as usize] as usize];
                    assert!(p.min.cmpge(n.min()).all() && p.max.cmple(n.max()).all());
                }
            } else {
                for c in [i + 1, n.index as usize] {
                    assert!(nodes[c].min().cmpge(n.min()).all());
                    assert!(nodes[c].max().cmple(n.max()).all());
                }
            }
        }
        assert_eq!(leaf_total, prims.len());
    }
}
