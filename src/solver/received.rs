//! [`Received`]: the irradiance an element receives in one solve step — the report's vector
//! per coefficient and, on a curved element, the harmonics of the incident radiance
//! (`docs/MATH.md` "Directional irradiance") — with its push to a child, and the push that
//! keeps a curved parent's power (`docs/MATH.md` "A power-keeping push").

use super::options::Directional;
use crate::basis::harmonics::SH_COUNT;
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

/// A child as the power-keeping push sees it ([`Received::keeping_power`]).
pub(crate) struct PushTarget<'a, E: Basis> {
    /// Its push matrix from the parent.
    pub(crate) push: &'a PushPull<E>,
    /// Its area A_c (m²).
    pub(crate) area: f64,
    /// Its harmonic moments when it keeps harmonics; otherwise its unit normal, at which the
    /// pushed harmonics become its vector.
    pub(crate) faces: Result<[f32; SH_COUNT], Vec3>,
}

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

    /// What a curved parent of area A_p and harmonic moments `moments` pushes so that its
    /// children's faces take the power its own faces would (`docs/MATH.md` "A power-keeping
    /// push"): its harmonics plus one uniform irradiance δ per channel,
    /// δ = (A_p Ē_p − Σ_c A_c Ē_c) / Σ_c A_c, where Ē is the mean over an element's faces of
    /// the l ≤ 2 irradiance of its first coefficient (Σ_lm Â_l L_lm M_lm; at its normal for a
    /// child that does not keep harmonics) and the children's Ē are of the plain push.
    /// The push matrix carries a uniform irradiance to every child unchanged, so δ reaches
    /// each child as it is. Unchanged without harmonics.
    pub(crate) fn keeping_power<'a>(
        &self,
        area: f64,
        moments: &[f32; SH_COUNT],
        children: impl IntoIterator<Item = PushTarget<'a, E>>,
    ) -> Self
    where
        E: 'a,
    {
        let mut out = *self;
        let Some(sh) = &mut out.sh else {
            return out;
        };
        let own = sh.as_ref()[0].mean_irradiance(moments);
        let mut want = own.map(|e| area * f64::from(e));
        let mut child_area = 0.0;
        for c in children {
            let first = c.push.push_first(&*sh);
            let e = match &c.faces {
                Ok(m) => first.mean_irradiance(m),
                Err(n) => first.irradiance(*n),
            };
            for (w, e) in want.iter_mut().zip(e) {
                *w -= c.area * f64::from(e);
            }
            child_area += c.area;
        }
        if child_area > 0.0 {
            sh.as_mut()[0].add_uniform(want.map(|w| (w / child_area) as f32));
        }
        out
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::basis::harmonics::moments;
    use crate::basis::{Quadratic, RectFrame};
    use glam::DVec3;

    /// Faces' area vectors along a curved strip: the normals turn with x.
    fn strip(x0: f64, x1: f64) -> Vec<DVec3> {
        (0..8)
            .map(|k| {
                let x = x0 + (x1 - x0) * (k as f64 + 0.5) / 8.0;
                DVec3::new(0.6 * x, 0.1, 1.0).normalize() * 0.25
            })
            .collect()
    }

    #[test]
    fn the_power_keeping_push_gives_the_children_the_parents_power() {
        let frame = |c: f64, h: f64| {
            RectFrame::new(DVec3::new(c, 0.0, 0.0), DVec3::X, DVec3::Y, [h, 1.0]).unwrap()
        };
        let parent = frame(0.0, 1.0);
        let mut e = Received::<Quadratic>::zero(true);
        for (a, s) in e.sh.as_mut().unwrap().as_mut().iter_mut().enumerate() {
            for (ch, c) in s.0.iter_mut().enumerate() {
                for (l, x) in c.iter_mut().enumerate() {
                    *x = 1.0 / (1.0 + (a + l + ch) as f32) - 0.05 * l as f32;
                }
            }
        }
        let pushes = [
            PushPull::<Quadratic>::rect(&parent, &frame(-0.5, 0.5)),
            PushPull::<Quadratic>::rect(&parent, &frame(0.5, 0.5)),
        ];
        let faces = [strip(-1.0, 0.0), strip(0.0, 1.0)];
        let child_moments = faces.clone().map(moments);
        let parent_moments = moments(faces.concat());
        let child_area = faces[0].iter().map(|a| a.length()).sum::<f64>();
        let power = |sh: &RgbSh, m: &[f32; SH_COUNT], area: f64| {
            sh.mean_irradiance(m).map(|e| area * f64::from(e))
        };
        let want = power(
            &e.sh.unwrap().as_ref()[0],
            &parent_moments,
            2.0 * child_area,
        );
        let children_power = |up: &Received<Quadratic>| {
            let mut p = [0.0f64; 3];
            for (push, m) in pushes.iter().zip(&child_moments) {
                let sh = push.push(up.sh.as_ref().unwrap());
                for (p, x) in p.iter_mut().zip(power(&sh.as_ref()[0], m, child_area)) {
                    *p += x;
                }
            }
            p
        };
        let plain = children_power(&e);
        let kept = children_power(
            &e.keeping_power(
                2.0 * child_area,
                &parent_moments,
                pushes
                    .iter()
                    .zip(&child_moments)
                    .map(|(push, m)| PushTarget {
                        push,
                        area: child_area,
                        faces: Ok(*m),
                    }),
            ),
        );
        for ch in 0..3 {
            // The plain push gives the children another power than the parent's faces take.
            assert!(
                (plain[ch] - want[ch]).abs() > 1e-3 * want[ch].abs(),
                "{plain:?} {want:?}"
            );
            assert!(
                (kept[ch] - want[ch]).abs() <= 1e-5 * want[ch].abs(),
                "{kept:?} {want:?}"
            );
        }
    }
}
