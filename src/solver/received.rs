//! [`Received`]: the irradiance an element receives in one solve step — the report's vector
//! per coefficient and, on a curved element, the harmonics of the incident radiance
//! (`docs/MATH.md` "Directional irradiance") — with its push to a child.

use super::options::Directional;
use crate::basis::{Basis, HalfSpaceRule, PushPull, RgbSh, RgbVector};
use glam::Vec3;

/// What an element receives (or has received): the vector coefficients, and the harmonic
/// ones when the element is curved and the solve keeps directions.
pub(crate) struct Received<E: Basis> {
    pub(crate) vector: E::Array<RgbVector>,
    pub(crate) sh: Option<E::Array<RgbSh>>,
}

impl<E: Basis> Clone for Received<E> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<E: Basis> Copy for Received<E> {}

/// Whether an element keeps harmonics: curved, in a mode other than the vector.
pub(crate) fn keeps_harmonics(directional: Directional, planar: bool) -> bool {
    directional != Directional::Vector && !planar
}

impl<E: Basis> Received<E> {
    /// Nothing yet, with room for harmonics when `harmonics`.
    pub(crate) fn zero(harmonics: bool) -> Self {
        Received {
            vector: E::Array::<RgbVector>::default(),
            sh: harmonics.then(E::Array::<RgbSh>::default),
        }
    }

    /// The push to a child with push matrix `p` and unit normal `child_normal`: the vector
    /// with the half-space rule; the harmonics as they are to a child that keeps them,
    /// turned into the vector at its normal (exact there) for one that does not.
    pub(crate) fn push(
        &self,
        p: &PushPull<E>,
        child_normal: Vec3,
        rule: HalfSpaceRule,
        child_harmonics: bool,
    ) -> Self {
        let mut vector = p.push_irradiance(&self.vector, child_normal, rule).coeffs;
        let sh = match (&self.sh, child_harmonics) {
            (Some(sh), true) => Some(p.push(sh)),
            (Some(sh), false) => {
                let pushed = p.push(sh);
                for (v, s) in vector.as_mut().iter_mut().zip(pushed.as_ref()) {
                    let add = s.to_vector(child_normal);
                    for (v, a) in v.0.iter_mut().zip(add.0) {
                        *v += a;
                    }
                }
                None
            }
            (None, true) => Some(E::Array::<RgbSh>::default()),
            (None, false) => None,
        };
        Received { vector, sh }
    }

    /// self += other (harmonics only where both keep them).
    pub(crate) fn add(&mut self, other: &Self) {
        for (e, d) in self.vector.as_mut().iter_mut().zip(other.vector.as_ref()) {
            for (ec, dc) in e.0.iter_mut().zip(&d.0) {
                *ec += *dc;
            }
        }
        if let (Some(s), Some(o)) = (&mut self.sh, &other.sh) {
            for (s, o) in s.as_mut().iter_mut().zip(o.as_ref()) {
                for (sc, oc) in s.0.iter_mut().zip(&o.0) {
                    for (a, b) in sc.iter_mut().zip(oc) {
                        *a += *b;
                    }
                }
            }
        }
    }
}
