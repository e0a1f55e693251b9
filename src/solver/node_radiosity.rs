//! The emitter's radiosity where a link samples it (`docs/MATH.md` "The emitter's radiosity
//! at the nodes"). An element with children shoots the mean of its leaves; where the
//! receivers it keeps see its bright part more or less than its dark part, that mean moves
//! light, always the same way in a lit room (receivers beside an emitter's dim edges take
//! its children, the rest its mean), and the sum loses energy. [`node_radiosity_ratio`]
//! weighs the snapshot's finest ΔB under each emitter node by what the coupling gave that
//! node pair (solid angle × the receiver's cosine × its cubature weight), against the
//! element's own ΔB there; the link's transfer is scaled by that ratio, per channel.

use super::element::{Snapshot, TreeContext};
use crate::basis::{Basis, SubBasis};
use crate::oracle::LinkSamples;
use crate::rgb::Rgb;
use crate::transport::ElementShape;
use glam::DVec3;

/// Σ_β ΔB_β Φ_β(y) at world point `y` of the ΔB `unshot` on `shape`, per channel.
fn radiosity_at<R: Basis>(unshot: &R::Array<Rgb>, shape: &ElementShape, y: DVec3) -> [f64; 3] {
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

/// The snapshot leaf under `id` that holds `y`: at each level the child over whose domain
/// y lies furthest inside ([`margin`]; a cluster's node lies on its box's mid-rectangle,
/// not on its faces). Scale-free, so a scaled scene takes the same leaves.
fn finest<R: SubBasis<E>, E: Basis>(
    snapshot: &Snapshot<R, E>,
    ctx: &TreeContext<'_, E>,
    mut id: u32,
    y: DVec3,
) -> u32 {
    loop {
        let mut best: Option<(f64, u32)> = None;
        for c in snapshot.children(id) {
            let m = margin(snapshot.shape(c, ctx), y);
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

/// The ratio, per channel, of the finest ΔB the link's node pairs saw to the emitter's own
/// ΔB there: Σ_pq s_pq b_leaf(y_q) / Σ_pq s_pq b_j(y_q) with s_pq = w_p Ω_pq max(0, n·ω)
/// (`receiver_normal` n, or no cosine), over the pairs `samples` holds for emitter `id`
/// (a snapshot element with children) whose ΔB on `shape` is `unshot`. 1 where the
/// emitter's own ΔB weighs nothing there or the finest is negative.
pub(crate) fn node_radiosity_ratio<R: SubBasis<E>, E: Basis>(
    snapshot: &Snapshot<R, E>,
    ctx: &TreeContext<'_, E>,
    id: u32,
    shape: &ElementShape,
    unshot: &R::Array<Rgb>,
    receiver_normal: Option<DVec3>,
    samples: &LinkSamples,
) -> [f64; 3] {
    // The emitter's nodes repeat for every receiver node: each is located once, and the
    // first receiver node's list has them all (with their weights).
    let mut seen: Vec<(DVec3, [f64; 3], [f64; 3])> = Vec::new();
    let (mut num, mut den) = ([0.0f64; 3], [0.0f64; 3]);
    let (mut quad_own, mut quad_leaf) = ([0.0f64; 3], [0.0f64; 3]);
    for (x, pairs) in samples.receivers() {
        for s in pairs {
            let (own, leaf) = match seen.iter().find(|(y, ..)| *y == s.y) {
                Some(&(_, own, leaf)) => (own, leaf),
                None => {
                    let f = finest(snapshot, ctx, id, s.y);
                    let own = radiosity_at::<R>(unshot, shape, s.y);
                    let leaf =
                        radiosity_at::<R>(&snapshot.entry(f).unshot, snapshot.shape(f, ctx), s.y);
                    seen.push((s.y, own, leaf));
                    for c in 0..3 {
                        quad_own[c] += s.w * own[c];
                        quad_leaf[c] += s.w * leaf[c];
                    }
                    (own, leaf)
                }
            };
            let cos =
                receiver_normal.map_or(1.0, |n| n.dot((s.y - x.x).normalize_or_zero()).max(0.0));
            let weight = x.w * s.solid_angle * cos;
            if !(s.traced && weight > 0.0) {
                continue;
            }
            for c in 0..3 {
                num[c] += weight * leaf[c];
                den[c] += weight * own[c];
            }
        }
    }
    // The leaves' values at the nodes, scaled so that their node quadrature is the
    // emitter's own: the ratio then measures how the pairs weigh the bright and dark
    // parts, not how well a few nodes sample the mean.
    [0, 1, 2].map(|c| {
        if den[c] > 0.0 && num[c] >= 0.0 && quad_leaf[c] > 0.0 && quad_own[c] > 0.0 {
            num[c] / den[c] * quad_own[c] / quad_leaf[c]
        } else {
            1.0
        }
    })
}
