//! The emitter's radiosity where a link samples it (`--link-radiosity leaves`; the why and
//! the measurements in `docs/MATH.md` "The emitter's radiosity at the nodes"). After a
//! link's coupling, [`node_radiosity_ratio`] reads the snapshot's finest ΔB under each of
//! the coupling's emitter nodes and gives the factor, per channel, by which the shooting
//! sweep scales the ΔB of an emitter that has children on that link; gathering keeps a
//! link's nodes ([`link_nodes`]) and takes [`ratio`] from its arena every sweep. A curved
//! emitter's factor weighs its [`cut`] by projected area towards the receiver instead
//! ([`directional_ratio`]), in both solvers.

use super::element::{Snapshot, TreeContext};
use crate::basis::{Basis, SubBasis};
use crate::oracle::LinkSamples;
use crate::rgb::Rgb;
use crate::transport::ElementShape;
use glam::DVec3;

/// Σ_β ΔB_β Φ_β(y) at world point `y` of the ΔB `unshot` on `shape`, per channel.
pub(crate) fn radiosity_at<R: Basis>(
    unshot: &R::Array<Rgb>,
    shape: &ElementShape,
    y: DVec3,
) -> [f64; 3] {
    let phi = R::eval(shape.domain(), shape.local(y));
    let mut b = [0.0; 3];
    for (c, f) in unshot.as_ref().iter().zip(phi.as_ref()) {
        for (b, c) in b.iter_mut().zip(c.0) {
            *b += f64::from(c) * f;
        }
    }
    b
}

/// How far inside `shape` the projection of `y` onto its plane lies, without units: 1 at a
/// rectangle's centre or 3 × the least barycentric coordinate of a triangle's, 0 on the
/// outline, negative outside.
fn margin(shape: &ElementShape, y: DVec3) -> f64 {
    let [a, b] = shape.local(y);
    match shape {
        ElementShape::Rectangle(_) => 1.0 - a.abs().max(b.abs()),
        ElementShape::Triangle(_) => 3.0 * a.min(b).min(1.0 - a - b),
    }
}

/// The leaf under `id` that holds `y`, in a tree given by `children` and each element's
/// domain `shape`: at each level the child over whose domain y lies furthest inside
/// ([`margin`]; a cluster's node lies on its box's mid-rectangle, not on its faces).
/// Scale-free, so a scaled scene takes the same leaves.
pub(crate) fn finest<S: std::ops::Deref<Target = ElementShape>>(
    mut id: u32,
    y: DVec3,
    children: impl Fn(u32) -> std::ops::Range<u32>,
    shape: impl Fn(u32) -> S,
) -> u32 {
    loop {
        let mut best: Option<(f64, u32)> = None;
        for c in children(id) {
            let m = margin(&shape(c), y);
            if best.is_none_or(|(b, _)| m > b) {
                best = Some((m, c));
            }
        }
        match best {
            Some((_, c)) => id = c,
            None => return id,
        }
    }
}

/// An emitter node of a link as the ratio needs it: the point, its cubature weight w_q and
/// the weight W_q = Σ_p w_p Ω_pq max(0, n·ω_pq) the link's receiver nodes gave it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct LinkNode {
    /// The node y_q (world).
    pub(crate) y: glam::Vec3,
    /// Its cubature weight on the emitter.
    pub(crate) w: f32,
    /// What the link's receiver nodes gave it.
    pub(crate) weight: f32,
}

/// The distinct emitter nodes of the link whose node pairs `samples` holds, with their
/// weights ([`LinkNode`]; `receiver_normal` n, or no cosine).
pub(crate) fn link_nodes(samples: &LinkSamples, receiver_normal: Option<DVec3>) -> Vec<LinkNode> {
    let mut nodes: Vec<(DVec3, f64, f64)> = Vec::new();
    for (x, pairs) in samples.receivers() {
        for s in pairs {
            let at = match nodes.iter().position(|(y, ..)| *y == s.y) {
                Some(at) => at,
                None => {
                    nodes.push((s.y, s.w, 0.0));
                    nodes.len() - 1
                }
            };
            let cos =
                receiver_normal.map_or(1.0, |n| n.dot((s.y - x.x).normalize_or_zero()).max(0.0));
            if s.traced {
                nodes[at].2 += x.w * s.solid_angle * cos;
            }
        }
    }
    nodes
        .into_iter()
        .map(|(y, w, weight)| LinkNode {
            y: y.as_vec3(),
            w: w as f32,
            weight: weight as f32,
        })
        .collect()
}

/// The factor, per channel, on an emitter's ΔB over a link whose emitter nodes are
/// `nodes`, with `own(y)` the emitter's ΔB and `leaf(q, y)` its finest element's at node q, y:
/// r = [Σ_q W_q b_f(y_q) / Σ_q W_q b_j(y_q)] · [Σ_q w_q b_j(y_q) / Σ_q w_q b_f(y_q)].
/// The second factor makes the leaves' node quadrature the emitter's own, so r measures how
/// the link weighs the bright and dark parts, not how well a few nodes sample the mean. 1
/// where a denominator is not positive or the leaves' weighed sum is negative.
pub(crate) fn ratio(
    nodes: &[LinkNode],
    own: impl Fn(DVec3) -> [f64; 3],
    leaf: impl Fn(usize, DVec3) -> [f64; 3],
) -> [f64; 3] {
    let (mut num, mut den) = ([0.0f64; 3], [0.0f64; 3]);
    let (mut quad_own, mut quad_leaf) = ([0.0f64; 3], [0.0f64; 3]);
    for (q, n) in nodes.iter().enumerate() {
        let y = n.y.as_dvec3();
        let (o, f) = (own(y), leaf(q, y));
        let (w, weight) = (f64::from(n.w), f64::from(n.weight));
        for c in 0..3 {
            num[c] += weight * f[c];
            den[c] += weight * o[c];
            quad_own[c] += w * o[c];
            quad_leaf[c] += w * f[c];
        }
    }
    [0, 1, 2].map(|c| {
        if den[c] > 0.0 && num[c] >= 0.0 && quad_leaf[c] > 0.0 && quad_own[c] > 0.0 {
            num[c] / den[c] * quad_own[c] / quad_leaf[c]
        } else {
            1.0
        }
    })
}

/// [`ratio`] for shooter `id`, a snapshot element with children whose ΔB on `shape` is
/// `unshot`, over the link whose node pairs `samples` holds: the leaves are the snapshot's.
pub(crate) fn node_radiosity_ratio<R: SubBasis<E>, E: Basis>(
    snapshot: &Snapshot<R, E>,
    ctx: &TreeContext<'_, E>,
    id: u32,
    shape: &ElementShape,
    unshot: &R::Array<Rgb>,
    receiver_normal: Option<DVec3>,
    samples: &LinkSamples,
) -> [f64; 3] {
    let nodes = link_nodes(samples, receiver_normal);
    ratio(
        &nodes,
        |y| radiosity_at::<R>(unshot, shape, y),
        |_, y| {
            let f = finest(id, y, |c| snapshot.children(c), |c| snapshot.shape(c, ctx));
            radiosity_at::<R>(&snapshot.entry(f).unshot, snapshot.shape(f, ctx), y)
        },
    )
}

/// Most elements of a curved emitter's cut ([`cut`]).
pub(crate) const CUT_SIZE: usize = 16;

/// The descendants of `id` a curved emitter's link weighs ([`directional_ratio`]): whole
/// levels of its tree, each element replaced by its children, while the next level holds
/// at most [`CUT_SIZE`] (its leaves, for an emitter of few faces).
pub(crate) fn cut(id: u32, children: impl Fn(u32) -> std::ops::Range<u32>) -> Vec<u32> {
    let mut frontier = vec![id];
    loop {
        let mut next = Vec::with_capacity(2 * frontier.len());
        for &e in &frontier {
            let kids = children(e);
            if kids.is_empty() {
                next.push(e);
            } else {
                next.extend(kids);
            }
        }
        if next.len() > CUT_SIZE || next.len() == frontier.len() {
            return frontier;
        }
        frontier = next;
    }
}

/// The factor, per channel, on the B_0 (or ΔB_0) `own` of a curved emitter with children
/// (its faces not coplanar) over a link towards the unit direction ω, from the elements
/// `parts` of its [`cut`] with their B_0 and projected-area estimates Â(ω):
/// r = Σ_c B_c,0 Â_c(ω) / (B_j,0 Σ_c Â_c(ω)). A folded cluster then sends each way the
/// radiosity of the faces that look that way; its coupling's nodes lie on its box's
/// mid-rectangle, not on its faces, so [`ratio`] cannot tell them apart. 1 where a
/// denominator is not positive.
pub(crate) fn directional_ratio(own: Rgb, parts: impl Iterator<Item = (Rgb, f64)>) -> [f64; 3] {
    let (mut num, mut den) = ([0.0f64; 3], 0.0f64);
    for (b, a) in parts {
        for (n, b) in num.iter_mut().zip(b.0) {
            *n += a * f64::from(b);
        }
        den += a;
    }
    [0, 1, 2].map(|c| {
        let d = den * f64::from(own.0[c]);
        if d > 0.0 && num[c] >= 0.0 {
            num[c] / d
        } else {
            1.0
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A complete binary tree of `depth` levels below element 0, ids breadth first.
    fn binary(depth: u32) -> impl Fn(u32) -> std::ops::Range<u32> {
        let inner = (1u32 << depth) - 1;
        move |id| {
            if id < inner {
                2 * id + 1..2 * id + 3
            } else {
                0..0
            }
        }
    }

    #[test]
    fn a_cut_takes_whole_levels_up_to_its_size() {
        // 32 leaves: the level of 16.
        assert_eq!(cut(0, binary(5)), (15..31).collect::<Vec<u32>>());
        // 4 leaves: all of them.
        assert_eq!(cut(0, binary(2)), vec![3, 4, 5, 6]);
        // A leaf is its own cut.
        assert_eq!(cut(0, binary(0)), vec![0]);
    }

    #[test]
    fn a_folded_emitter_sends_each_way_its_faces_radiosity() {
        // Two faces of 1 m², one facing +z with B = 3, one facing −z with B = 1: the mean
        // is 2, the light sent up is the first's, down the second's, sideways their mean.
        let up = (Rgb([3.0; 3]), 1.0);
        let down = (Rgb([1.0; 3]), 0.0);
        let mean = Rgb([2.0; 3]);
        assert_eq!(directional_ratio(mean, [up, down].into_iter()), [1.5; 3]);
        let (up, down) = ((up.0, 0.0), (down.0, 1.0));
        assert_eq!(directional_ratio(mean, [up, down].into_iter()), [0.5; 3]);
        let (up, down) = ((up.0, 0.5), (down.0, 0.5));
        assert_eq!(directional_ratio(mean, [up, down].into_iter()), [1.0; 3]);
        // Nothing towards ω, or no radiosity: the emitter's own.
        let none = [(Rgb([3.0; 3]), 0.0)];
        assert_eq!(directional_ratio(mean, none.into_iter()), [1.0; 3]);
        assert_eq!(directional_ratio(Rgb([0.0; 3]), [up].into_iter()), [1.0; 3]);
    }
}
