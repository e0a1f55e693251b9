//! [`IrradianceMap`]: the solved [`LeafTable`] with its queries — the vector irradiance E(x)
//! at any surface point, radiosity, the per-vertex irradiance of the CSV, probes and the
//! absorbed power (report §3.5).
//!
//! Make one from a solve's leaves (`IrradianceMap::from(solved.leaves)`) or read one from a
//! `.irrmap` file ([`crate::solution::read_irrmap`]); it dereferences to its [`LeafTable`].

use super::vertex_table::VertexTable;
use crate::basis::{Basis, Coefficient, Cubic, RgbSh, RgbVector, TriangleChild};
use crate::mesh::Scene;
use crate::rgb::Rgb;
use crate::solver::LeafTable;
use crate::transport::{ElementShape, RectangleRule, TriangleRule, barycentric};
use glam::{DVec3, Vec3};

/// Σ_α v_α Φ_α: vector coefficients at basis values `phi`.
fn sum_vectors(coeffs: &[RgbVector], phi: &<Cubic as Basis>::Array<f64>) -> RgbVector {
    let mut e = [Vec3::ZERO; 3];
    for (c, phi) in coeffs.iter().zip(phi.as_ref()) {
        for (ec, cc) in e.iter_mut().zip(&c.0) {
            *ec += *cc * (*phi as f32);
        }
    }
    RgbVector(e)
}

/// Σ_α L_α Φ_α: harmonic coefficients at basis values `phi`.
fn sum_harmonics(coeffs: &[RgbSh], phi: &<Cubic as Basis>::Array<f64>) -> RgbSh {
    let mut out = RgbSh::default();
    for (c, phi) in coeffs.iter().zip(phi.as_ref()) {
        out.add_scaled(*phi as f32, c);
    }
    out
}

/// Σ_f A_f value(f, v) / Σ_f A_f over each row's adjacent faces f (zero for unused
/// vertices), `value(instance, face, x, n_f)`.
fn vertex_mean(table: &VertexTable, value: impl Fn(u32, u32, DVec3, Vec3) -> Rgb) -> Vec<Rgb> {
    table
        .rows()
        .iter()
        .map(|row| {
            let faces = table.faces_of(row);
            let mut sum = [0.0f64; 3];
            let mut w = 0.0f64;
            for f in faces {
                let irr = value(f.instance, f.face, row.position.as_dvec3(), f.normal);
                for (s, c) in sum.iter_mut().zip(irr.0) {
                    *s += f64::from(f.area) * f64::from(c);
                }
                w += f64::from(f.area);
            }
            if w > 0.0 {
                Rgb(sum.map(|s| (s / w) as f32))
            } else {
                Rgb::ZERO
            }
        })
        .collect()
}

/// Which child of the midpoint subdivision contains parent coordinates (u, v), and the
/// coordinates in that child.
fn child_containing([u, v]: [f64; 2]) -> (usize, [f64; 2]) {
    if u >= 0.5 {
        (TriangleChild::Corner1.index(), [2.0 * u - 1.0, 2.0 * v])
    } else if v >= 0.5 {
        (TriangleChild::Corner2.index(), [2.0 * u, 2.0 * v - 1.0])
    } else if u + v < 0.5 {
        (TriangleChild::Corner0.index(), [2.0 * u, 2.0 * v])
    } else {
        (
            TriangleChild::Centre.index(),
            [1.0 - 2.0 * u, 1.0 - 2.0 * v],
        )
    }
}

/// The vector irradiance map: a solve's [`LeafTable`] and the queries on it.
#[derive(Clone, Debug, PartialEq)]
pub struct IrradianceMap {
    leaves: LeafTable,
}

impl From<LeafTable> for IrradianceMap {
    fn from(leaves: LeafTable) -> IrradianceMap {
        IrradianceMap { leaves }
    }
}

impl std::ops::Deref for IrradianceMap {
    type Target = LeafTable;
    fn deref(&self) -> &LeafTable {
        &self.leaves
    }
}

impl IrradianceMap {
    /// The leaves the map evaluates.
    pub fn leaves(&self) -> &LeafTable {
        &self.leaves
    }

    /// The leaves, given back.
    pub fn into_leaves(self) -> LeafTable {
        self.leaves
    }

    /// The leaf covering the point `x` of face `face` of `instance`, and the point's domain
    /// coordinates in it.
    pub fn leaf_at(&self, instance: u32, face: u32, x: DVec3) -> Option<(u32, [f64; 2])> {
        let mut e = self.face_element(instance, face)?;
        let mut p = self.elements()[e as usize].shape.local(x);
        // Each level halves the triangle: 64 levels are beyond any f64 resolution.
        for _ in 0..64 {
            let el = &self.elements()[e as usize];
            if el.is_leaf() {
                return Some((e, p));
            }
            let (k, q) = child_containing(p);
            e = el.children + k as u32;
            p = q;
        }
        Some((e, p))
    }

    /// The vector irradiance E(x) at the point `x` of face `face` of `instance` (per
    /// channel a 3D vector, W/m²): Σ_α E_α Φ_α(p) in the leaf covering x.
    pub fn irradiance_vector(&self, instance: u32, face: u32, x: DVec3) -> RgbVector {
        match self.leaf_at(instance, face, x) {
            Some((leaf, p)) => self.evaluate(leaf, p),
            None => RgbVector::default(),
        }
    }

    /// E at domain coordinates `p` of a leaf. The families are prefixes of the cubic one
    /// (`docs/MATH.md` "Bases"), so the first N_e cubic functions are the irradiance basis.
    pub fn evaluate(&self, leaf: u32, p: [f64; 2]) -> RgbVector {
        sum_vectors(self.coefficients(leaf), &self.basis_at(leaf, p))
    }

    /// The irradiance basis functions (the first N_e cubic ones) at domain coordinates `p`
    /// of a leaf.
    fn basis_at(&self, leaf: u32, p: [f64; 2]) -> <Cubic as Basis>::Array<f64> {
        Cubic::eval(self.elements()[leaf as usize].shape.domain(), p)
    }

    /// The harmonics of the incident radiance at domain coordinates `p` of a leaf that
    /// keeps them: Σ_α L_α,lm Φ_α(p) (None for a leaf with the vector only).
    pub fn evaluate_harmonics(&self, leaf: u32, p: [f64; 2]) -> Option<RgbSh> {
        let (sh, _) = self.harmonics(leaf)?;
        Some(sum_harmonics(sh, &self.basis_at(leaf, p)))
    }

    /// Irradiance per channel about the unit normal `n` at the point `x` of face `face` of
    /// `instance` (W/m²): max(0, n·E(x)) of the vector, plus max(0, Σ_lm Â_l L_lm(x)
    /// Y_lm(n)) of the harmonics where the leaf keeps them (`docs/MATH.md` "Directional
    /// irradiance").
    pub fn irradiance(&self, instance: u32, face: u32, x: DVec3, n: Vec3) -> Rgb {
        match self.leaf_at(instance, face, x) {
            Some((leaf, p)) => self.irradiance_in_leaf(leaf, p, n),
            None => Rgb::ZERO,
        }
    }

    /// [`IrradianceMap::irradiance`] at domain coordinates `p` of a leaf (from
    /// [`IrradianceMap::leaf_at`]).
    pub fn irradiance_in_leaf(&self, leaf: u32, p: [f64; 2], n: Vec3) -> Rgb {
        let sh = self.harmonics(leaf).map(|(sh, _)| sh);
        self.evaluate_parts(leaf, p, n, self.coefficients(leaf), sh)
    }

    /// Radiosity b(x) = e + ρ max(0, n·E(x)) per channel at the point `x` of face `face` of
    /// `instance` (report (3.6)), with the unit normal `n` (the face's, or an interpolated
    /// vertex normal), the face's emittance and its reflectance at x (vertex colours
    /// interpolated where the mesh has them).
    pub fn radiosity(&self, scene: &Scene, instance: u32, face: u32, x: DVec3, n: Vec3) -> Rgb {
        let Some(inst) = scene.instances.get(instance as usize) else {
            return Rgb::ZERO;
        };
        let mesh = &scene.model_of(inst).mesh;
        if face as usize >= mesh.triangle_count() {
            return Rgb::ZERO;
        }
        let corners = mesh
            .corners(face as usize)
            .map(|p| inst.transform.point(p).as_dvec3());
        let rho = scene.reflectance_at(inst, face as usize, barycentric(&corners, x));
        let e = scene.material(inst, face as usize).emittance;
        let irr = self.irradiance(instance, face, x, n);
        Rgb([0, 1, 2].map(|c| e.0[c] + rho.0[c] * irr.0[c]))
    }

    /// The vertex irradiance of `docs/MATH.md` "Vertex radiosity" for every row of `table`:
    /// irr(v) = Σ_f A_f max(0, n_f·E_f(v)) / Σ_f A_f over the adjacent faces, each E_f
    /// evaluated at v from f's own leaf, so creases keep their per-face normals. Zero for
    /// unused vertices.
    pub fn vertex_irradiance(&self, table: &VertexTable) -> Vec<Rgb> {
        vertex_mean(table, |i, f, x, n| self.irradiance(i, f, x, n))
    }

    /// The part of the irradiance about `n` at the point `x` of face `face` of `instance`
    /// that came straight from the emitters, as [`IrradianceMap::irradiance`] evaluates the
    /// total (None for a map without a direct part).
    pub fn direct_irradiance(&self, instance: u32, face: u32, x: DVec3, n: Vec3) -> Option<Rgb> {
        let (leaf, p) = self.leaf_at(instance, face, x)?;
        let (vector, sh) = self.direct(leaf)?;
        Some(self.evaluate_parts(leaf, p, n, vector, sh))
    }

    /// The rest, what the light reached x by way of other surfaces: the total's coefficients
    /// less the direct part's, evaluated as [`IrradianceMap::irradiance`] does (None for a
    /// map without a direct part).
    pub fn indirect_irradiance(&self, instance: u32, face: u32, x: DVec3, n: Vec3) -> Option<Rgb> {
        if !self.has_direct_part() {
            return None;
        }
        let Some((leaf, p)) = self.leaf_at(instance, face, x) else {
            return Some(Rgb::ZERO);
        };
        let (dv, dsh) = self.direct(leaf)?;
        let vector: Vec<RgbVector> = self
            .coefficients(leaf)
            .iter()
            .zip(dv)
            .map(|(t, d)| RgbVector([0, 1, 2].map(|c| t.0[c] - d.0[c])))
            .collect();
        let sh: Option<Vec<RgbSh>> = self.harmonics(leaf).map(|(t, _)| {
            t.iter()
                .enumerate()
                .map(|(k, t)| {
                    let mut out = *t;
                    if let Some(d) = dsh {
                        out.add_scaled(-1.0, &d[k]);
                    }
                    out
                })
                .collect()
        });
        Some(self.evaluate_parts(leaf, p, n, &vector, sh.as_deref()))
    }

    /// The vertex irradiance (as [`IrradianceMap::vertex_irradiance`]) of the indirect part
    /// (None for a map without a direct part).
    pub fn vertex_indirect(&self, table: &VertexTable) -> Option<Vec<Rgb>> {
        self.has_direct_part().then(|| {
            vertex_mean(table, |i, f, x, n| {
                self.indirect_irradiance(i, f, x, n).unwrap_or(Rgb::ZERO)
            })
        })
    }

    /// max(0, n·Σ_α v_α Φ_α(p)) plus, with harmonics, max(0, Σ_lm Â_l (Σ_α s_α Φ_α(p))_lm
    /// Y_lm(n)) at domain coordinates `p` of a leaf.
    fn evaluate_parts(
        &self,
        leaf: u32,
        p: [f64; 2],
        n: Vec3,
        vector: &[RgbVector],
        sh: Option<&[RgbSh]>,
    ) -> Rgb {
        let phi = self.basis_at(leaf, p);
        let mut out = sum_vectors(vector, &phi).0.map(|v| n.dot(v).max(0.0));
        if let Some(sh) = sh {
            for (o, s) in out.iter_mut().zip(sum_harmonics(sh, &phi).irradiance(n)) {
                *o += s.max(0.0);
            }
        }
        Rgb(out)
    }

    /// Absorbed power Σ over leaves of ∫ (1 − ρ) max(0, n·E) dA per channel (W), by the
    /// leaf's cubature with the unnormalised cluster normal Σ A n / A (`docs/VALIDATION.md` energy
    /// balance).
    pub fn absorbed_power(&self) -> [f64; 3] {
        let mut p = [0.0f64; 3];
        let rect = RectangleRule::new(Cubic::CUBATURE_ORDER);
        let tri = TriangleRule::for_degree(2 * Cubic::DEGREE as usize);
        for (i, el) in self.elements().iter().enumerate() {
            if !el.is_leaf() {
                continue;
            }
            let nodes = match el.shape {
                ElementShape::Rectangle(_) => rect.nodes(),
                ElementShape::Triangle(_) => tri.nodes(),
            };
            let moments = self.harmonics(i as u32).map(|(_, m)| *m);
            for n in nodes {
                let e = self.evaluate(i as u32, [n.a, n.b]);
                let sh = moments.and_then(|m| {
                    self.evaluate_harmonics(i as u32, [n.a, n.b])
                        .map(|s| s.mean_irradiance(&m))
                });
                for (c, pc) in p.iter_mut().enumerate() {
                    let mut irr = el.area_normal.dot(e.0[c].as_dvec3());
                    if let Some(sh) = sh {
                        irr += el.area * f64::from(sh[c]);
                    }
                    *pc += n.w * (1.0 - f64::from(el.reflectance.0[c])) * irr.max(0.0);
                }
            }
        }
        p
    }
}

/// The irradiance at each probe (`docs/CLI.md` `--probes`): [`IrradianceMap::irradiance`] at
/// the nearest surface point (ties: the lowest instance and triangle) about the probe's own
/// normal.
/// `nearest` is any exact visibility structure of the map's scene.
pub fn probe_irradiance(
    map: &IrradianceMap,
    nearest: &crate::visibility::ExactVisibility,
    probes: &[super::Probe],
) -> Vec<Rgb> {
    let mut counters = crate::visibility::RayCounters::default();
    probes
        .iter()
        .map(|p| match nearest.nearest_point(p.position, &mut counters) {
            Some(n) => map.irradiance(n.instance, n.face, n.point.as_dvec3(), p.normal),
            None => Rgb::ZERO,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::basis::{Bilinear, Domain, Linear, Quadratic};
    use crate::transport::triangle_children;

    #[test]
    fn every_family_is_the_prefix_of_the_cubic_one() {
        for p in [[0.3, -0.7], [0.9, 0.05], [0.1, 0.2]] {
            for d in [Domain::Rectangle, Domain::Triangle] {
                let c = Cubic::eval(d, p);
                let c = c.as_ref();
                assert_eq!(Linear::eval(d, p).as_ref(), &c[..3]);
                assert_eq!(Bilinear::eval(d, p).as_ref(), &c[..4]);
                assert_eq!(Quadratic::eval(d, p).as_ref(), &c[..6]);
            }
        }
    }

    #[test]
    fn child_lookup_inverts_the_child_maps() {
        let parent = [
            DVec3::ZERO,
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(0.5, 1.5, 0.0),
        ];
        let children = triangle_children(&parent);
        for (u, v) in [(0.1, 0.1), (0.7, 0.1), (0.1, 0.8), (0.3, 0.3), (0.45, 0.45)] {
            let x = parent[0] + (parent[1] - parent[0]) * u + (parent[2] - parent[0]) * v;
            let (k, q) = child_containing([u, v]);
            let c = &children[k];
            let y = c[0] + (c[1] - c[0]) * q[0] + (c[2] - c[0]) * q[1];
            assert!((x - y).length() < 1e-12, "({u}, {v}) child {k}");
            assert!(q[0] >= -1e-12 && q[1] >= -1e-12 && q[0] + q[1] <= 1.0 + 1e-12);
            let b = barycentric(c, x);
            assert!((b[0] - q[0]).abs() < 1e-12 && (b[1] - q[1]).abs() < 1e-12);
        }
    }
}
