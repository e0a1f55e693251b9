//! Push-pull matrices between an element and its children (report §3.3.4; `docs/MATH.md`
//! "Push/pull"): P_{α'α} = ∫_child Φ_child,α' Φ_parent,α / ∫_child Φ_child,α'², with the child's
//! domain mapped into the parent's.

use std::sync::OnceLock;

use glam::{DVec3, Vec3};

use super::cubature::for_each_node;
use super::{ArrayItem, Basis, Cubic, Domain, RectFrame, SubBasis, TriangleChild};
use crate::rgb::Rgb;

/// An affine map p ↦ linear · p + offset of the plane, from a child's domain coordinates to
/// its parent's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Affine2 {
    /// The linear part, row-major: `linear[i][j]` is ∂(parent coordinate i)/∂(child j).
    pub linear: [[f64; 2]; 2],
    /// The image of the child's origin.
    pub offset: [f64; 2],
}

impl Affine2 {
    /// The identity map.
    pub const IDENTITY: Affine2 = Affine2 {
        linear: [[1.0, 0.0], [0.0, 1.0]],
        offset: [0.0, 0.0],
    };

    /// The image of `p`.
    #[inline]
    pub fn apply(&self, [x, y]: [f64; 2]) -> [f64; 2] {
        let [[a, b], [c, d]] = self.linear;
        [
            a * x + b * y + self.offset[0],
            c * x + d * y + self.offset[1],
        ]
    }

    /// |det linear|: the area of the child's image in the parent's coordinates over the
    /// area of the child's own domain; for a coplanar child on the same kind of domain this
    /// is A_child / A_parent, the pull weight.
    pub fn area_ratio(&self) -> f64 {
        let [[a, b], [c, d]] = self.linear;
        (a * d - b * c).abs()
    }
}

/// Where a child element lies in its parent: the two domains and the affine map from the
/// child's domain coordinates to the parent's. The parent's basis composed with the map
/// is a polynomial of the same total degree on the child's domain, so one cubature rule of
/// order `E::CUBATURE_ORDER` on the child integrates every P entry exactly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChildMap {
    /// The child's domain (where the cubature runs).
    pub child: Domain,
    /// The parent's domain.
    pub parent: Domain,
    /// Child coordinates to parent coordinates.
    pub map: Affine2,
}

impl ChildMap {
    /// A cluster child's rectangle in its parent's, by projection ([`RectFrame::map_from`]);
    /// the child may be tilted and rotated against the parent.
    pub fn rect(parent: &RectFrame, child: &RectFrame) -> ChildMap {
        ChildMap {
            child: Domain::Rectangle,
            parent: Domain::Rectangle,
            map: parent.map_from(child),
        }
    }

    /// A triangle (corners p0, p1, p2 in 3D, its reference-triangle map
    /// (u, v) ↦ p0 + u (p1 − p0) + v (p2 − p0)) below a cluster rectangle, by projection: the
    /// step from a one-triangle cluster element to its sub-face elements.
    pub fn triangle_in_rect(parent: &RectFrame, corners: [DVec3; 3]) -> ChildMap {
        let [p0, p1, p2] = corners.map(|p| parent.to_local(p));
        ChildMap {
            child: Domain::Triangle,
            parent: Domain::Rectangle,
            map: Affine2 {
                linear: [
                    [p1[0] - p0[0], p2[0] - p0[0]],
                    [p1[1] - p0[1], p2[1] - p0[1]],
                ],
                offset: p0,
            },
        }
    }

    /// One of the four children of 4-way midpoint subdivision of a sub-face element.
    pub fn triangle_child(child: TriangleChild) -> ChildMap {
        ChildMap {
            child: Domain::Triangle,
            parent: Domain::Triangle,
            map: child.map(),
        }
    }
}

/// Something push and pull can combine linearly: a scalar, an RGB triple, a vector or an
/// RGB vector.
pub trait Coefficient: ArrayItem {
    /// self += w · x.
    fn add_scaled(&mut self, w: f32, x: &Self);
}

/// Coefficients with `+=` and a product by their own scalar type: `as_weight` turns the
/// f32 matrix entry into that scalar.
macro_rules! coefficient_by_ops {
    ($($t:ty => $as_weight:expr),* $(,)?) => {
        $(impl Coefficient for $t {
            #[inline]
            fn add_scaled(&mut self, w: f32, x: &Self) {
                *self += $as_weight(w) * *x;
            }
        })*
    };
}

coefficient_by_ops!(f32 => |w| w, f64 => f64::from, Vec3 => |w| w, DVec3 => f64::from);

impl Coefficient for Rgb {
    #[inline]
    fn add_scaled(&mut self, w: f32, x: &Self) {
        for (s, x) in self.0.iter_mut().zip(x.0) {
            *s += w * x;
        }
    }
}

/// One vector irradiance coefficient: a 3D vector per RGB channel (W/m²); 36 bytes, the
/// 36 N_e of a leaf in report §4.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RgbVector(pub [Vec3; 3]);

impl Coefficient for RgbVector {
    #[inline]
    fn add_scaled(&mut self, w: f32, x: &Self) {
        for (s, x) in self.0.iter_mut().zip(&x.0) {
            s.add_scaled(w, x);
        }
    }
}

/// Whether vector irradiance is pushed only into children that face it (report §3.3.4):
/// vector irradiance is valid only in one half-space.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum HalfSpaceRule {
    /// Push a channel only when n_child · E_0 > 0 for the parent's constant coefficient E_0
    /// (the report's rule, the default).
    #[default]
    On,
    /// Push every channel (`--half-space-push off`, for the error decomposition of `docs/VALIDATION.md`).
    Off,
}

/// A `--half-space-push` value that is neither `on` nor `off`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown half-space push rule `{0}`: expected on or off")]
pub struct UnknownHalfSpaceRule(pub String);

impl std::str::FromStr for HalfSpaceRule {
    type Err = UnknownHalfSpaceRule;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "on" => Ok(HalfSpaceRule::On),
            "off" => Ok(HalfSpaceRule::Off),
            _ => Err(UnknownHalfSpaceRule(s.to_string())),
        }
    }
}

impl HalfSpaceRule {
    /// The command-line name: `on` or `off`.
    pub fn as_str(self) -> &'static str {
        match self {
            HalfSpaceRule::On => "on",
            HalfSpaceRule::Off => "off",
        }
    }
}

impl std::fmt::Display for HalfSpaceRule {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The result of pushing vector irradiance: the child's coefficients and which channels
/// passed the half-space rule (a refused channel's coefficients are zero).
#[derive(Clone, Copy, Debug)]
pub struct PushedIrradiance<E: Basis> {
    /// The child's coefficients.
    pub coeffs: E::Array<RgbVector>,
    /// Per RGB channel, whether it was pushed.
    pub pushed: [bool; 3],
}

/// The N_e × N_e push-pull matrix of a child for the irradiance basis E, stored in f32
/// (the report's 4 N_e² bytes). Row α' is the child's function, column α the parent's.
///
/// Because the families are prefixes of one sequence, the matrix of a radiosity basis
/// R ⊆ E is the leading N_b × N_b block of this one; [`PushPull::pull_add`] uses it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PushPull<E: Basis> {
    rows: E::Array<E::Array<f32>>,
}

/// The push-pull matrix in f64 for a child placed by `at`, by the child domain's cubature
/// of order `E::CUBATURE_ORDER` per direction: exact, because a basis function composed
/// with an affine map keeps its total degree. Both domains' functions are orthonormal in
/// the area-normalised measure, so the denominator ∫_child Φ'² / A_child is 1.
pub fn push_matrix_f64<E: Basis>(at: &ChildMap) -> E::Array<E::Array<f64>> {
    let mut rows = E::Array::<E::Array<f64>>::default();
    for_each_node(at.child, E::CUBATURE_ORDER, |p, w| {
        let child = E::eval(at.child, p);
        let parent = E::eval(at.parent, at.map.apply(p));
        for (row, c) in rows.as_mut().iter_mut().zip(child.as_ref()) {
            let wc = w * c;
            for (m, p) in row.as_mut().iter_mut().zip(parent.as_ref()) {
                *m += wc * p;
            }
        }
    });
    rows
}

/// The four triangle children's matrices for the largest family, computed on first use;
/// every smaller family's matrix is its leading block (prefix property), so one table
/// serves all.
fn triangle_table() -> &'static [[[f64; 10]; 10]; 4] {
    static TABLE: OnceLock<[[[f64; 10]; 10]; 4]> = OnceLock::new();
    TABLE.get_or_init(|| {
        TriangleChild::ALL.map(|child| push_matrix_f64::<Cubic>(&ChildMap::triangle_child(child)))
    })
}

impl<E: Basis> PushPull<E> {
    /// The matrix for a child placed by `at`, by cubature ([`push_matrix_f64`], rounded to
    /// f32).
    pub fn compute(at: &ChildMap) -> PushPull<E> {
        PushPull::rounded(push_matrix_f64::<E>(at).as_ref())
    }

    /// The matrix between a cluster element's rectangle and a child's, which may be tilted
    /// and rotated against it: the child's domain is mapped into the parent's by projection
    /// ([`RectFrame::map_from`]). Computed by cubature at child creation (report §3.3.4).
    pub fn rect(parent: &RectFrame, child: &RectFrame) -> PushPull<E> {
        PushPull::compute(&ChildMap::rect(parent, child))
    }

    /// One of the four fixed matrices of 4-way midpoint subdivision of a sub-face element
    /// (`docs/MATH.md` "Element frames"): computed once per process, then copied (≤ 400 bytes),
    /// so a sub-face element need not store it.
    pub fn triangle_child(child: TriangleChild) -> PushPull<E> {
        // The leading N_e × N_e block of the cubic table (prefix property).
        PushPull::rounded(&triangle_table()[child.index()])
    }

    /// The f32 matrix from the leading N × N block of f64 rows.
    fn rounded<R: AsRef<[f64]>>(exact: &[R]) -> PushPull<E> {
        let mut rows = E::Array::<E::Array<f32>>::default();
        for (row, exact) in rows.as_mut().iter_mut().zip(exact) {
            for (m, x) in row.as_mut().iter_mut().zip(exact.as_ref()) {
                *m = *x as f32;
            }
        }
        PushPull { rows }
    }

    /// A matrix from stored entries (row α' child, column α parent).
    pub fn from_rows(rows: E::Array<E::Array<f32>>) -> PushPull<E> {
        PushPull { rows }
    }

    /// The entries, row α' (child) by column α (parent): what an element stores.
    pub fn rows(&self) -> &E::Array<E::Array<f32>> {
        &self.rows
    }

    /// Push (report §3.3.4): child_α' = Σ_α P_α'α parent_α, for scalar or RGB coefficients.
    pub fn push<T: Coefficient>(&self, parent: &E::Array<T>) -> E::Array<T> {
        let mut child = E::Array::<T>::default();
        self.apply(parent.as_ref(), child.as_mut());
        child
    }

    /// The child's first coefficient of the push, Σ_α P_0α parent_α (its mean over the child).
    pub fn push_first<T: Coefficient>(&self, parent: &E::Array<T>) -> T {
        let mut first = [T::default()];
        self.apply(parent.as_ref(), &mut first);
        first[0]
    }

    /// child_α′ = Σ_α P_α′α parent_α over the leading block the two slices span.
    fn apply<T: Coefficient>(&self, parent: &[T], child: &mut [T]) {
        for (out, row) in child.iter_mut().zip(self.rows.as_ref()) {
            for (p, x) in row.as_ref().iter().zip(parent) {
                out.add_scaled(*p, x);
            }
        }
    }

    /// Push of vector irradiance with the half-space rule: channel c is pushed only when
    /// `child_normal` · E_0,c > 0, E_0,c being channel c of the parent's constant
    /// coefficient (or always, with [`HalfSpaceRule::Off`]); a refused channel is zero in
    /// the child.
    pub fn push_irradiance(
        &self,
        parent: &E::Array<RgbVector>,
        child_normal: Vec3,
        rule: HalfSpaceRule,
    ) -> PushedIrradiance<E> {
        let e0 = parent.as_ref().first().copied().unwrap_or_default();
        let pushed =
            e0.0.map(|e| rule == HalfSpaceRule::Off || child_normal.dot(e) > 0.0);
        let mut coeffs = self.push(parent);
        for c in coeffs.as_mut() {
            for (v, keep) in c.0.iter_mut().zip(pushed) {
                if !keep {
                    *v = Vec3::ZERO;
                }
            }
        }
        PushedIrradiance { coeffs, pushed }
    }

    /// Push of radiosity coefficients on the radiosity sub-block (R ⊆ E, prefix property):
    /// child_α′ = Σ_{α<N_b} P_α′α parent_α for α′ < N_b — the L² projection of the parent's
    /// R-function onto the child's R basis (a leaf's ΔB handed to new children).
    pub fn push_radiosity<R: SubBasis<E>, T: Coefficient>(
        &self,
        parent: &R::Array<T>,
    ) -> R::Array<T> {
        let mut child = R::Array::<T>::default();
        self.apply(parent.as_ref(), child.as_mut());
        child
    }

    /// Pull of one child's radiosity into its parent's accumulator on the radiosity
    /// sub-block (report §3.4.1, `docs/MATH.md` "Push/pull"):
    /// parent_α += (A_child / A_parent) Σ_α' P_α'α child_α' over α, α' < N_b: the
    /// area-weighted L² projection of the children's pieces onto the parent's basis.
    pub fn pull_add<R: SubBasis<E>, T: Coefficient>(
        &self,
        area_ratio: f32,
        child: &R::Array<T>,
        parent: &mut R::Array<T>,
    ) {
        for (row, c) in self.rows.as_ref().iter().zip(child.as_ref()) {
            for (p, out) in row.as_ref().iter().zip(parent.as_mut().iter_mut()) {
                out.add_scaled(area_ratio * p, c);
            }
        }
    }
}

/// Pull over all children: b_parent = Σ_children (A_child / A_parent) Pᵀ b_child on the
/// radiosity sub-block, each child given as (area ratio, matrix, coefficients).
pub fn pull<'a, R, E, T>(
    children: impl IntoIterator<Item = (f32, &'a PushPull<E>, &'a R::Array<T>)>,
) -> R::Array<T>
where
    R: SubBasis<E>,
    E: Basis,
    T: Coefficient,
{
    let mut parent = R::Array::<T>::default();
    for (w, p, child) in children {
        p.pull_add::<R, T>(w, child, &mut parent);
    }
    parent
}

/// Push without a matrix: the child's coefficients as the L² projection of the parent's
/// function, evaluated at the child's cubature nodes. Costs N evaluations of each basis
/// and 2N coefficient updates per node instead of N² matrix entries: the alternative to
/// storing P measured in `benches/basis.rs`.
pub fn push_direct<E: Basis, T: Coefficient>(at: &ChildMap, parent: &E::Array<T>) -> E::Array<T> {
    let mut child = E::Array::<T>::default();
    for_each_node(at.child, E::CUBATURE_ORDER, |p, w| {
        let phi_parent = E::eval(at.parent, at.map.apply(p));
        let mut value = T::default();
        for (phi, c) in phi_parent.as_ref().iter().zip(parent.as_ref()) {
            value.add_scaled(*phi as f32, c);
        }
        let phi_child = E::eval(at.child, p);
        for (out, phi) in child.as_mut().iter_mut().zip(phi_child.as_ref()) {
            out.add_scaled((w * phi) as f32, &value);
        }
    });
    child
}
