//! The emitter's radiosity where a link samples it (`--link-radiosity leaves`; the why and
//! the measurements in `docs/MATH.md` "The emitter's radiosity at the nodes"). After a
//! link's coupling, [`node_radiosity_ratio`] reads the snapshot's finest ΔB under each of
//! the coupling's emitter nodes and gives the factor, per channel, by which the shooting
//! sweep scales the ΔB of an emitter that has children on that link.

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

/// The factor, per channel, on the ΔB `unshot` of emitter `id` (a snapshot element with
/// children, domain `shape`) for the link whose node pairs `samples` holds:
/// r = [Σ_pq s_pq b_f(y_q) / Σ_pq s_pq b_j(y_q)] · [Σ_q w_q b_j(y_q) / Σ_q w_q b_f(y_q)],
/// s_pq = w_p Ω_pq max(0, n·ω_pq) (`receiver_normal` n, or no cosine), b_j the emitter's ΔB
/// at node y_q, b_f that of the snapshot leaf under it ([`finest`]). The second factor makes
/// the leaves' node quadrature the emitter's own, so r measures how the pairs weigh the bright
/// and dark parts, not how well a few nodes sample the mean. 1 where a denominator is not
/// positive or the leaves' weighed sum is negative.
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
    [0, 1, 2].map(|c| {
        if den[c] > 0.0 && num[c] >= 0.0 && quad_leaf[c] > 0.0 && quad_own[c] > 0.0 {
            num[c] / den[c] * quad_own[c] / quad_leaf[c]
        } else {
            1.0
        }
    })
}
