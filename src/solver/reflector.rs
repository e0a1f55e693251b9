//! [`Reflector`]: the leaf update b = (1 − F_ii) ρ n·E of (3.11), with its clamp at b_0 ≥ 0
//! (`docs/MATH.md` "No negative radiosity", "Self-transfer bounds"), and on a curved leaf
//! that keeps harmonics the update that keeps the light the leaf sends back onto itself
//! (`docs/MATH.md` "Directional irradiance").

use super::element::ElementGeometry;
use super::options::SolveOptions;
use super::received::Received;
use super::tally::Tally;
use crate::basis::harmonics::SH_COUNT;
use crate::basis::{Basis, SubBasis};
use crate::rgb::Rgb;
use glam::Vec3;

/// The leaf update of (3.11) with the self-transfer factor F_ii (the midpoint of the
/// corrected bounds, or the upper bound with `self_transfer = upper`; 0 on sub-face
/// elements) and the cluster normal n_i of `cluster_normal`; b_0 < 0 is clamped to 0 with
/// the channel's higher coefficients.
///
/// With harmonics (a curved leaf, `moments` set): the faces' mean irradiance from outside is
/// E_ext = n_i·E_vec + Σ_lm Â_l L_lm M_lm, their radiosity B_f = ρ E_ext / (1 − ρ F_ii) (the
/// light they send each other reflected again), the leaf's radiosity seen from outside
/// (1 − F_ii) B_f, and the light it sends back onto itself, F_ii B_f, is received: it joins
/// the harmonics as irradiance from every direction. Without (the report's vector):
/// b = (1 − F_ii) ρ n_i·E, the self-transfer dropped.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Reflector {
    normal: Vec3,
    reflectance: Rgb,
    /// F_ii.
    self_transfer: f32,
    /// 1 − F_ii (rounded once, from the f64 F_ii).
    keep: f32,
    /// The leaf's harmonic moments, when it keeps harmonics.
    moments: Option<[f32; SH_COUNT]>,
}

impl Reflector {
    /// The update of element `gi` under `options` (`moments` for a curved leaf that keeps
    /// harmonics).
    pub(crate) fn new(
        gi: &ElementGeometry,
        options: &SolveOptions,
        moments: Option<[f32; SH_COUNT]>,
    ) -> Self {
        let n = gi.cluster_normal(options.cluster_normal).as_vec3();
        let f = gi.self_transfer(options.self_transfer);
        Reflector {
            normal: n,
            reflectance: gi.reflectance,
            self_transfer: f as f32,
            keep: (1.0 - f) as f32,
            moments,
        }
    }

    /// The radiosity the leaf sends out for the irradiance `e` on the radiosity block,
    /// b_0 ≥ 0 (clamps counted in `tally`); on a leaf with harmonics the light it sends back
    /// onto itself is added to `e`'s harmonics.
    pub(crate) fn reflect<R: SubBasis<E>, E: Basis>(
        &self,
        e: &mut Received<E>,
        tally: &mut Tally,
    ) -> R::Array<Rgb> {
        let f = self.self_transfer;
        let keeps = self.moments.is_some() && e.sh.is_some();
        // The faces' radiosity B_f per coefficient (with harmonics), or b itself (without).
        let mut faces = R::Array::<Rgb>::default();
        for (alpha, out) in faces.as_mut().iter_mut().enumerate() {
            let v = &e.vector.as_ref()[alpha];
            let mut ext = [0.0f32; 3];
            for (ch, x) in ext.iter_mut().enumerate() {
                *x = self.normal.dot(v.0[ch]);
            }
            if let (Some(m), Some(sh)) = (&self.moments, &e.sh) {
                for (x, s) in ext.iter_mut().zip(sh.as_ref()[alpha].mean_irradiance(m)) {
                    *x += s;
                }
            }
            for ((o, &rho), &x) in out.0.iter_mut().zip(&self.reflectance.0).zip(&ext) {
                *o = if keeps {
                    rho * x / (1.0 - rho * f)
                } else {
                    self.keep * rho * x
                };
            }
        }
        for ch in 0..3 {
            if faces.as_ref()[0].0[ch] < 0.0 {
                for x in faces.as_mut() {
                    x.0[ch] = 0.0;
                }
                tally.clamps += 1;
            }
        }
        if !keeps {
            return faces;
        }
        let mut b = faces;
        for x in b.as_mut() {
            *x = *x * self.keep;
        }
        if f > 0.0
            && let Some(sh) = &mut e.sh
        {
            for (s, bf) in sh.as_mut().iter_mut().zip(faces.as_ref()) {
                s.add_uniform(bf.0.map(|v| f * v));
            }
        }
        b
    }
}
