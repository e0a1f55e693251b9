//! What a GPU renderer needs from a vector irradiance map (report §3.5), in flat arrays that
//! upload as they are: one vertex triple per **piece** — a face covered by one leaf element,
//! or the part of a face one sub-face leaf covers — carrying the leaf's domain coordinates
//! at its corners (the domain maps are affine, so they interpolate exactly), and per leaf
//! its E(p) as **monomials**: E(p) = Σ_k c_k s^a t^b over the ten exponents of
//! [`MONOMIAL_EXPONENTS`], so a shader evaluates any of the five irradiance bases with one
//! bivariate cubic instead of five orthonormal families on two domains.
//!
//! The report used three 2×2 textures per leaf and register combiners; the piece list plus
//! a storage buffer of coefficients is the same idea for a programmable pipeline. This
//! module is independent of any graphics API (tested on the CPU against
//! [`IrradianceMap::irradiance_vector`]); `display::gpu` (feature `gpu`) uploads it.

use super::render::corner_normals;
use crate::basis::{Basis, Cubic, Domain, MONOMIAL_EXPONENTS, RgbSh};
use crate::error::{Error, Result};
use crate::mesh::Scene;
use crate::solution::IrradianceMap;
use crate::transport::{ElementShape, barycentric};
use glam::{DVec3, Vec3};

/// Monomials per leaf (s^a t^b, a + b ≤ 3).
pub const MONOMIALS: usize = 10;

/// `[f32; 4]` slots per leaf: ten monomials × three channels, each an xyz vector (w unused,
/// for the 16-byte stride of a WGSL `array<vec4<f32>>`).
pub const LEAF_SLOTS: usize = 3 * MONOMIALS;

/// A piece's leaf when no leaf covers the face (E = 0 there); also a piece's harmonics when
/// its leaf keeps none.
pub const NO_LEAF: u32 = u32::MAX;

/// `[f32; 4]` slots per leaf that keeps harmonics: three channels × ten monomials × the nine
/// L_lm in three vec4 (the last three lanes unused): slot `(c * MONOMIALS + k) * 3 + j / 4`,
/// lane `j % 4`, holds channel c's L_j coefficient of monomial k.
pub const HARMONIC_SLOTS: usize = 3 * MONOMIALS * 3;

/// One corner of a piece, as the vertex shader reads it (64 bytes, no padding).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuVertex {
    /// World position.
    pub position: [f32; 3],
    /// The leaf covering the piece ([`NO_LEAF`] for none).
    pub leaf: u32,
    /// The leaf's harmonics block in [`GpuScene::leaf_harmonics`] ([`NO_LEAF`] for none).
    pub harmonics: u32,
    /// Shading normal: the face's crease-split vertex normals interpolated at this corner
    /// (unnormalised; normalised per fragment).
    pub normal: [f32; 3],
    /// The leaf's domain coordinates (s, t) ∈ [−1, 1]² or (u, v) of its triangle, here.
    pub local: [f32; 2],
    /// Reflectance here (vertex colours interpolated, else the face's material).
    pub reflectance: [f32; 3],
    /// The face's emittance (W/m²).
    pub emittance: [f32; 3],
}

/// The upload of a map against its scene.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GpuScene {
    /// Three per piece, counter-clockwise seen from the face's front.
    pub vertices: Vec<GpuVertex>,
    /// [`LEAF_SLOTS`] per leaf, in the order of the pieces' `leaf` indices: slot
    /// `c * MONOMIALS + k` holds channel c's vector coefficient of monomial k.
    pub leaf_polynomials: Vec<[f32; 4]>,
    /// [`HARMONIC_SLOTS`] per leaf that keeps harmonics, in the order of the pieces'
    /// `harmonics` indices: the harmonics' L_lm(p) as monomials, like the vector's.
    pub leaf_harmonics: Vec<[f32; 4]>,
}

/// The matrix M of a domain with Φ_α(p) = Σ_k M[α][k] m_k(p) for the ten cubic basis
/// functions (every family is a prefix of them), found by a least-squares fit at points of
/// the domain: exact, since each Φ_α is a polynomial in those monomials.
fn monomial_matrix(domain: Domain) -> Result<nalgebra::SMatrix<f64, 10, 10>> {
    let points: Vec<[f64; 2]> = match domain {
        Domain::Rectangle => {
            let g = [-0.9, -0.45, 0.0, 0.45, 0.9];
            g.iter()
                .flat_map(|&s| g.iter().map(move |&t| [s, t]))
                .collect()
        }
        Domain::Triangle => (0..6)
            .flat_map(|i| (0..6 - i).map(move |j| [(i as f64 + 0.3) / 6.5, (j as f64 + 0.3) / 6.5]))
            .collect(),
    };
    let n = points.len();
    let mut v = nalgebra::DMatrix::<f64>::zeros(n, MONOMIALS);
    let mut phi = nalgebra::DMatrix::<f64>::zeros(n, MONOMIALS);
    for (r, p) in points.iter().enumerate() {
        for (k, &(a, b)) in MONOMIAL_EXPONENTS.iter().enumerate() {
            v[(r, k)] = p[0].powi(a as i32) * p[1].powi(b as i32);
        }
        for (k, f) in Cubic::eval(domain, *p).iter().enumerate() {
            phi[(r, k)] = *f;
        }
    }
    // V Mᵀ = Φ, over-determined and of full column rank (25 or 21 distinct points).
    let mt = v
        .svd(true, true)
        .solve(&phi, 1e-14)
        .map_err(|e| Error::Option(format!("monomial fit of the {domain:?} basis: {e}")))?;
    Ok(nalgebra::SMatrix::<f64, 10, 10>::from_fn(|a, k| mt[(k, a)]))
}

/// Builds the upload of `map` for `scene` (the scene it was solved on: refused when the
/// instance or face counts differ).
pub fn gpu_scene(scene: &Scene, map: &IrradianceMap) -> Result<GpuScene> {
    if !map.fits(scene) {
        return Err(Error::Option(format!(
            "{}: the irradiance map was not computed for this scene (instances or faces differ)",
            scene.name
        )));
    }
    let matrices = [
        monomial_matrix(Domain::Rectangle)?,
        monomial_matrix(Domain::Triangle)?,
    ];
    let normals = corner_normals(scene);
    let mut out = GpuScene::default();
    let mut leaf_index = std::collections::HashMap::<u32, (u32, u32)>::new();
    for (ii, inst) in scene.instances.iter().enumerate() {
        let mesh = &scene.model_of(inst).mesh;
        for (t, &cn) in normals[ii].iter().enumerate() {
            let face = mesh.corners(t).map(|p| inst.transform.point(p).as_dvec3());
            let emittance = scene.material(inst, t).emittance.0;
            let corner = |x: DVec3, (leaf, harmonics): (u32, u32), local: [f64; 2]| {
                let [u, v] = barycentric(&face, x);
                let w = [1.0 - u - v, u, v];
                // Not normalised: the shader normalises the interpolated normal, so a
                // piece's normal is the face's interpolation exactly (as the software renderer).
                let n = cn[0] * w[0] as f32 + cn[1] * w[1] as f32 + cn[2] * w[2] as f32;
                GpuVertex {
                    position: x.as_vec3().to_array(),
                    leaf,
                    harmonics,
                    normal: n.to_array(),
                    local: local.map(|c| c as f32),
                    reflectance: scene.reflectance_at(inst, t, [u, v]).0,
                    emittance,
                }
            };
            let Some(top) = map.face_element(ii as u32, t as u32) else {
                out.vertices
                    .extend(face.map(|x| corner(x, (NO_LEAF, NO_LEAF), [0.0, 0.0])));
                continue;
            };
            let mut stack = vec![top];
            while let Some(e) = stack.pop() {
                let el = &map.elements()[e as usize];
                if let Some(first) = el.first_child() {
                    stack.extend((first..first + 4).rev());
                    continue;
                }
                let next = leaf_index.len() as u32;
                let gpu_leaf = *leaf_index.entry(e).or_insert_with(|| {
                    let m = &matrices[usize::from(el.shape.domain() == Domain::Triangle)];
                    let coeffs = map.coefficients(e);
                    for c in 0..3 {
                        for k in 0..MONOMIALS {
                            let mut sum = Vec3::ZERO;
                            for (a, coeff) in coeffs.iter().enumerate() {
                                sum += coeff.0[c] * m[(a, k)] as f32;
                            }
                            out.leaf_polynomials.push([sum.x, sum.y, sum.z, 0.0]);
                        }
                    }
                    let harmonics = match map.harmonics(e) {
                        Some((sh, _)) => {
                            let block = (out.leaf_harmonics.len() / HARMONIC_SLOTS) as u32;
                            push_harmonics(&mut out.leaf_harmonics, sh, m);
                            block
                        }
                        None => NO_LEAF,
                    };
                    (next, harmonics)
                });
                match &el.shape {
                    // A sub-face leaf: its own triangle, domain corners (0,0), (1,0), (0,1).
                    ElementShape::Triangle(c) => {
                        let locals = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
                        for (x, local) in c.iter().zip(locals) {
                            out.vertices.push(corner(*x, gpu_leaf, local));
                        }
                    }
                    // A cluster leaf covering the whole face: the face, its corners projected.
                    ElementShape::Rectangle(_) => {
                        for x in face {
                            out.vertices.push(corner(x, gpu_leaf, el.shape.local(x)));
                        }
                    }
                }
            }
        }
    }
    Ok(out)
}

/// Appends one leaf's harmonic coefficients (`sh`, one per irradiance basis function) as
/// monomials through the basis-to-monomial matrix `m`, in [`HARMONIC_SLOTS`] layout.
fn push_harmonics(out: &mut Vec<[f32; 4]>, sh: &[RgbSh], m: &nalgebra::SMatrix<f64, 10, 10>) {
    for c in 0..3 {
        for k in 0..MONOMIALS {
            let mut sum = [0.0f32; 12];
            for (a, coeff) in sh.iter().enumerate() {
                for (s, x) in sum.iter_mut().zip(&coeff.0[c]) {
                    *s += x * m[(a, k)] as f32;
                }
            }
            for q in 0..3 {
                out.push([sum[4 * q], sum[4 * q + 1], sum[4 * q + 2], sum[4 * q + 3]]);
            }
        }
    }
}

/// The harmonics' L_lm at a piece's interpolated domain coordinates, as the shader computes
/// them (f32) from one leaf's [`HARMONIC_SLOTS`]: the CPU mirror of the shader.
pub fn evaluate_harmonics_polynomial(slots: &[[f32; 4]], local: [f32; 2]) -> RgbSh {
    let mut out = RgbSh::default();
    for (c, ch) in out.0.iter_mut().enumerate() {
        for (k, &(a, b)) in MONOMIAL_EXPONENTS.iter().enumerate() {
            let m = local[0].powi(a as i32) * local[1].powi(b as i32);
            for (j, x) in ch.iter_mut().enumerate() {
                *x += slots[(c * MONOMIALS + k) * 3 + j / 4][j % 4] * m;
            }
        }
    }
    out
}

/// E at a piece's interpolated domain coordinates, as the shader computes it (f32): the CPU
/// mirror that the tests hold against [`IrradianceMap::irradiance_vector`].
pub fn evaluate_polynomial(slots: &[[f32; 4]], local: [f32; 2]) -> [Vec3; 3] {
    let mut e = [Vec3::ZERO; 3];
    for (c, ec) in e.iter_mut().enumerate() {
        for (k, &(a, b)) in MONOMIAL_EXPONENTS.iter().enumerate() {
            let m = local[0].powi(a as i32) * local[1].powi(b as i32);
            let s = slots[c * MONOMIALS + k];
            *ec += Vec3::new(s[0], s[1], s[2]) * m;
        }
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::basis::BasisPair;
    use crate::solver::{PreparedScene, SolveOptions};

    /// Every piece's polynomial, evaluated at points inside it, gives the map's E there, and
    /// its harmonics' polynomial the map's harmonics. Returns the points checked, the pieces
    /// smaller than their face (sub-face leaves) and the points checked with harmonics.
    fn check_pieces(scene: &Scene, map: &IrradianceMap) -> (usize, usize, usize) {
        let g = gpu_scene(scene, map).unwrap();
        assert_eq!(g.vertices.len() % 3, 0);
        assert_eq!(g.leaf_harmonics.len() % HARMONIC_SLOTS, 0);
        let (mut checked, mut with_harmonics) = (0, 0);
        let mut scale = 0.0f32;
        for v in g.leaf_polynomials.iter() {
            scale = scale.max(v[0].abs().max(v[1].abs()).max(v[2].abs()));
        }
        let sh_scale = g
            .leaf_harmonics
            .iter()
            .flatten()
            .fold(0.0f32, |m, x| m.max(x.abs()));
        let sub_face = g.vertices.len() / 3 - scene.triangle_count();
        // Every third piece: the brute-force nearest face below is quadratic.
        for piece in g.vertices.chunks(3).step_by(3) {
            let leaf = piece[0].leaf;
            if leaf == NO_LEAF {
                continue;
            }
            let slots = &g.leaf_polynomials[leaf as usize * LEAF_SLOTS..][..LEAF_SLOTS];
            for w in [[1.0 / 3.0, 1.0 / 3.0], [0.7, 0.2], [0.1, 0.15]] {
                let b = [1.0 - w[0] - w[1], w[0], w[1]];
                let pos = (0..3).fold(Vec3::ZERO, |s, k| s + Vec3::from(piece[k].position) * b[k]);
                let local = [0, 1].map(|c| (0..3).map(|k| piece[k].local[c] * b[k]).sum::<f32>());
                let gpu = evaluate_polynomial(slots, local);
                // The same point through the map: find its face by the piece's instance and
                // face, i.e. the nearest face — here by brute force over the scene.
                let (instance, face) = nearest_face(scene, pos.as_dvec3());
                let cpu = map.irradiance_vector(instance, face, pos.as_dvec3()).0;
                if piece[0].harmonics != NO_LEAF {
                    let block = piece[0].harmonics as usize * HARMONIC_SLOTS;
                    let gpu = evaluate_harmonics_polynomial(
                        &g.leaf_harmonics[block..block + HARMONIC_SLOTS],
                        local,
                    );
                    let (leaf, p) = map.leaf_at(instance, face, pos.as_dvec3()).unwrap();
                    let cpu = map.evaluate_harmonics(leaf, p).unwrap();
                    for (a, b) in gpu.0.iter().flatten().zip(cpu.0.iter().flatten()) {
                        assert!((a - b).abs() <= 1e-3 * sh_scale, "leaf {leaf}: {a} vs {b}");
                    }
                    with_harmonics += 1;
                }
                for c in 0..3 {
                    let d = (gpu[c] - cpu[c]).length();
                    assert!(
                        d <= 1e-3 * scale.max(1e-6),
                        "leaf {leaf}: {:?} vs {:?}",
                        gpu[c],
                        cpu[c]
                    );
                }
                checked += 1;
            }
        }
        (checked, sub_face, with_harmonics)
    }

    /// The (instance, face) whose plane is nearest `x` among the faces holding it.
    fn nearest_face(scene: &Scene, x: DVec3) -> (u32, u32) {
        let mut best = (f64::INFINITY, 0u32, 0u32);
        for (ii, inst) in scene.instances.iter().enumerate() {
            let mesh = &scene.model_of(inst).mesh;
            for t in 0..mesh.triangle_count() {
                let c = mesh.corners(t).map(|p| inst.transform.point(p).as_dvec3());
                let [u, v] = barycentric(&c, x);
                let inside = u >= -1e-6 && v >= -1e-6 && u + v <= 1.0 + 1e-6;
                let n = (c[1] - c[0]).cross(c[2] - c[0]).normalize_or_zero();
                let d = (x - c[0]).dot(n).abs();
                if inside && d < best.0 {
                    best = (d, ii as u32, t as u32);
                }
            }
        }
        (best.1, best.2)
    }

    /// `scene` solved by shooting at the defaults (link error 1e-3).
    fn solve(scene: &Scene, pair: BasisPair) -> IrradianceMap {
        let options = SolveOptions::default();
        let weights = crate::cluster::ClusterWeights::default();
        let prepared = PreparedScene::new(scene, &options, &weights, &mut |_, _| {}).unwrap();
        let r = prepared.run(pair, &options, None, &mut |_| {}).unwrap();
        IrradianceMap::from(r.leaves)
    }

    #[test]
    fn pieces_reproduce_the_map_for_every_irradiance_basis() {
        let scene = crate::mesh::load_scene("builtin:cornell").unwrap();
        let mut sub_faces = 0;
        for pair in [
            BasisPair::ConstantConstant,
            BasisPair::ConstantLinear,
            BasisPair::LinearBilinear,
            BasisPair::LinearQuadratic,
            BasisPair::CubicCubic,
        ] {
            let (checked, sub_face, _) = check_pieces(&scene, &solve(&scene, pair));
            assert!(checked > 1000, "{pair}: {checked} points");
            sub_faces += sub_face;
        }
        // Both kinds of leaf were exercised: cluster leaves and sub-face pieces.
        assert!(sub_faces > 100, "{sub_faces} sub-face pieces");
    }

    /// The curved leaves of a small bumpy sphere keep harmonics (the default `hybrid`), and
    /// their pieces carry them.
    #[test]
    fn pieces_carry_the_harmonics_of_curved_leaves() {
        let scene = crate::mesh::load_scene("builtin:bumpy-sphere:2000").unwrap();
        for pair in [BasisPair::ConstantLinear, BasisPair::LinearQuadratic] {
            let (_, _, with_harmonics) = check_pieces(&scene, &solve(&scene, pair));
            assert!(
                with_harmonics > 20,
                "{pair}: {with_harmonics} points with harmonics"
            );
        }
    }

    #[test]
    fn a_map_of_another_scene_is_refused() {
        let cornell = crate::mesh::load_scene("builtin:cornell").unwrap();
        let plates = crate::mesh::load_scene("builtin:plates").unwrap();
        let map = IrradianceMap::from(crate::solver::LeafTable::new(
            BasisPair::ConstantLinear,
            &plates,
        ));
        let e = gpu_scene(&cornell, &map).unwrap_err().to_string();
        assert!(e.contains("not computed for this scene"), "{e}");
    }

    #[test]
    fn the_monomial_form_is_the_basis() {
        for domain in [Domain::Rectangle, Domain::Triangle] {
            let m = monomial_matrix(domain).unwrap();
            for p in [[0.1, 0.2], [0.6, 0.3], [0.05, 0.9]] {
                let phi = Cubic::eval(domain, p);
                for (a, f) in phi.iter().enumerate() {
                    let g: f64 = (0..MONOMIALS)
                        .map(|k| {
                            let (x, y) = MONOMIAL_EXPONENTS[k];
                            m[(a, k)] * p[0].powi(x as i32) * p[1].powi(y as i32)
                        })
                        .sum();
                    assert!(
                        (f - g).abs() < 1e-10,
                        "{domain:?} Φ_{a} at {p:?}: {f} vs {g}"
                    );
                }
            }
        }
    }
}
