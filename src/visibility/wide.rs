//! A 4-wide BVH collapsed from the binary one: each node holds up to four child boxes in
//! structure-of-arrays form, so one ray tests four boxes at once (the loops below
//! vectorise), and the tree is half as deep.
//!
//! Collapse: starting from a binary node's two children, the child with the largest surface
//! area that is not a leaf is replaced by its two children until there are four (or only
//! leaves); ties go to the lower index, so the result is deterministic.

use super::bvh::Node;

/// Marks an unused lane.
pub(crate) const EMPTY: u32 = u32::MAX;

/// A 4-wide node: per lane a box and either a child node (`count == 0`), a leaf of `count`
/// primitives starting at `child`, or nothing (`child == EMPTY`).
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub(crate) struct Node4 {
    pub min: [[f32; 4]; 3],
    pub max: [[f32; 4]; 3],
    pub child: [u32; 4],
    pub count: [u32; 4],
}

impl Node4 {
    const BLANK: Node4 = Node4 {
        min: [[f32::INFINITY; 4]; 3],
        max: [[f32::NEG_INFINITY; 4]; 3],
        child: [EMPTY; 4],
        count: [0; 4],
    };
}

fn half_area(n: &Node) -> f32 {
    let d = [0, 1, 2].map(|a| (n.max[a] - n.min[a]).max(0.0));
    d[0] * d[1] + d[1] * d[2] + d[2] * d[0]
}

/// The 4-wide tree of a binary tree (root first); empty for an empty tree.
pub(crate) fn collapse(nodes: &[Node]) -> Vec<Node4> {
    let mut out = Vec::with_capacity(nodes.len() / 2 + 1);
    if !nodes.is_empty() {
        collapse_into(nodes, 0, &mut out);
    }
    out
}

fn collapse_into(nodes: &[Node], root: usize, out: &mut Vec<Node4>) -> u32 {
    let mut kids = [0usize; 4];
    let mut k = if nodes[root].count > 0 {
        kids[0] = root;
        1
    } else {
        kids[0] = root + 1;
        kids[1] = nodes[root].index as usize;
        2
    };
    while k < 4 {
        let mut pick: Option<(usize, f32)> = None;
        for (i, &c) in kids[..k].iter().enumerate() {
            if nodes[c].count == 0 {
                let a = half_area(&nodes[c]);
                if pick.is_none_or(|(_, b)| a > b) {
                    pick = Some((i, a));
                }
            }
        }
        let Some((i, _)) = pick else { break };
        let c = kids[i];
        kids[i] = c + 1;
        kids[k] = nodes[c].index as usize;
        k += 1;
    }
    let me = out.len();
    out.push(Node4::BLANK);
    let mut n4 = Node4::BLANK;
    for (lane, &c) in kids[..k].iter().enumerate() {
        let n = &nodes[c];
        for a in 0..3 {
            n4.min[a][lane] = n.min[a];
            n4.max[a][lane] = n.max[a];
        }
        if n.count > 0 {
            n4.child[lane] = n.index;
            n4.count[lane] = n.count;
        } else {
            n4.child[lane] = collapse_into(nodes, c, out);
        }
    }
    out[me] = n4;
    me as u32
}

/// The entry distances of a ray (origin `o`, inverse direction `inv`) into the four boxes
/// within [t_min, t_max]; +∞ for a miss or an empty lane. NaN-safe as the binary test:
/// `f32::min`/`max` drop the NaN of 0 · ∞.
#[inline]
pub(crate) fn ray_box4(n: &Node4, o: [f32; 3], inv: [f32; 3], t_min: f32, t_max: f32) -> [f32; 4] {
    let mut enter = [t_min; 4];
    let mut exit = [t_max; 4];
    for a in 0..3 {
        for k in 0..4 {
            let t0 = (n.min[a][k] - o[a]) * inv[a];
            let t1 = (n.max[a][k] - o[a]) * inv[a];
            enter[k] = enter[k].max(t0.min(t1));
            exit[k] = exit[k].min(t0.max(t1));
        }
    }
    let mut out = [f32::INFINITY; 4];
    for k in 0..4 {
        if enter[k] <= exit[k] && n.child[k] != EMPTY {
            out[k] = enter[k];
        }
    }
    out
}

/// The lanes hit (entry < ∞), sorted by entry distance (ties by lane): (lane, entry).
#[inline]
pub(crate) fn hit_lanes(enter: &[f32; 4]) -> ([(usize, f32); 4], usize) {
    let mut lanes = [(0usize, 0.0f32); 4];
    let mut k = 0;
    for (lane, &t) in enter.iter().enumerate() {
        if t < f32::INFINITY {
            let mut j = k;
            while j > 0 && lanes[j - 1].1 > t {
                lanes[j] = lanes[j - 1];
                j -= 1;
            }
            lanes[j] = (lane, t);
            k += 1;
        }
    }
    (lanes, k)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::visibility::bvh::{PrimRef, build};
    use glam::Vec3;

    #[test]
    fn collapse_keeps_every_leaf_once() {
        let prims: Vec<PrimRef> = (0..777u32)
            .map(|i| {
                let f = i as f32;
                let c = Vec3::new((f * 0.3).sin(), (f * 0.7).cos(), f * 0.01);
                PrimRef::new(i, c - 0.02, c + 0.02)
            })
            .collect();
        let (nodes, order) = build(prims);
        let wide = collapse(&nodes);
        let mut seen = vec![0; order.len()];
        let mut stack = vec![0u32];
        while let Some(i) = stack.pop() {
            let n = &wide[i as usize];
            for k in 0..4 {
                if n.child[k] == EMPTY {
                    continue;
                }
                if n.count[k] > 0 {
                    for s in n.child[k]..n.child[k] + n.count[k] {
                        seen[s as usize] += 1;
                    }
                } else {
                    stack.push(n.child[k]);
                }
            }
        }
        assert!(seen.iter().all(|&s| s == 1));
        assert!(wide.len() < nodes.len() / 2);
        assert_eq!(
            hit_lanes(&[3.0, f32::INFINITY, 1.0, 1.0]).0[..3],
            [(2, 1.0), (3, 1.0), (0, 3.0)]
        );
    }
}
