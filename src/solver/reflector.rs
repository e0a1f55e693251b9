//! [`Reflector`]: the leaf update b = (1 − F_ii) ρ n·E of (3.11), with its clamp at b_0 ≥ 0
//! (`docs/MATH.md` "No negative radiosity", "Self-transfer bounds").

use super::element::ElementGeometry;
use super::options::{SelfTransfer, SolveOptions};
use super::tally::Tally;
use crate::basis::{Basis, RgbVector, SubBasis};
use crate::oracle::self_transfer_bounds;
use crate::rgb::Rgb;
use glam::Vec3;

/// The leaf update of (3.11) with the self-transfer factor: b_α = (1 − F_ii) ρ_i n_i · E_α
/// on the radiosity block, F_ii the midpoint of the corrected bounds (or the upper bound,
/// `self_transfer = upper`; 0 on sub-face elements), n_i the cluster normal of
/// `cluster_normal`; b_0 < 0 is clamped to 0 with the channel's higher coefficients.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Reflector {
    normal: Vec3,
    reflectance: Rgb,
    /// 1 − F_ii.
    keep: f32,
}

impl Reflector {
    /// The update of element `gi` under `options`.
    pub(crate) fn new(gi: &ElementGeometry, subface: bool, options: &SolveOptions) -> Self {
        let n = gi.cluster_normal(options.cluster_normal).as_vec3();
        let (lo, hi) = if subface {
            (0.0, 0.0)
        } else {
            self_transfer_bounds(gi.area, gi.normal_area(), gi.box_surface_area)
        };
        let f = match options.self_transfer {
            SelfTransfer::Midpoint => 0.5 * (lo + hi),
            SelfTransfer::Upper => hi,
        };
        Reflector {
            normal: n,
            reflectance: gi.reflectance,
            keep: (1.0 - f) as f32,
        }
    }

    /// (1 − F_ii) ρ n·E on the radiosity block, b_0 ≥ 0 (clamps counted in `tally`).
    pub(crate) fn reflect<R: SubBasis<E>, E: Basis>(
        &self,
        e: &E::Array<RgbVector>,
        tally: &mut Tally,
    ) -> R::Array<Rgb> {
        let mut b = R::Array::<Rgb>::default();
        for (out, e) in b.as_mut().iter_mut().zip(e.as_ref()) {
            for ch in 0..3 {
                out.0[ch] = self.keep * self.reflectance.0[ch] * self.normal.dot(e.0[ch]);
            }
        }
        for ch in 0..3 {
            if b.as_ref()[0].0[ch] < 0.0 {
                for c in b.as_mut() {
                    c.0[ch] = 0.0;
                }
                tally.clamps += 1;
            }
        }
        b
    }
}
