//! The vector irradiance map (report §3.5): the leaf elements of a solution, each a
//! rectangle frame (cluster elements) or a triangle (sub-face elements) with its irradiance
//! coefficients E_α (an RGB triple of 3D vectors per basis function), and for every face of
//! every instance the element that covers it. It is the common output every solver fills and
//! every display path reads: E(x), b(x) and vertex radiosity at any surface point.

use super::vertex_table::VertexTable;
use crate::basis::{Basis, BasisPair, Cubic, RgbVector, TriangleChild};
use crate::error::{Error, Result};
use crate::mesh::{Rgb, Scene};
use crate::transport::{ElementShape, RectangleRule, TriangleRule, barycentric};
use glam::{DVec3, Vec3};

/// Marks "no children" and "no coefficients".
const NONE: u32 = u32::MAX;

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

/// One element of the map.
#[derive(Clone, Debug, PartialEq)]
pub struct MapElement {
    /// Its domain in world space.
    pub shape: ElementShape,
    /// Its surface area (m²): the faces it covers, not its rectangle's area.
    pub area: f64,
    /// Σ A_k n_k over the surface it covers (world space): length A_n ≤ area.
    pub area_normal: DVec3,
    /// Area-averaged reflectance of the surface it covers.
    pub reflectance: Rgb,
    /// Depth in the solution hierarchy (0 = top level).
    pub depth: u32,
    /// First of four consecutive children (sub-face subdivision), or none for a leaf.
    children: u32,
    /// First of the leaf's coefficients, or none for an internal element.
    coeffs: u32,
}

impl MapElement {
    /// True for a leaf (an element that holds coefficients).
    pub fn is_leaf(&self) -> bool {
        self.children == NONE
    }

    /// The index of the first of an internal element's four consecutive children (in
    /// [`TriangleChild::ALL`] order), or `None` for a leaf.
    pub fn first_child(&self) -> Option<u32> {
        (self.children != NONE).then_some(self.children)
    }

    /// An element with its raw child and coefficient indices (`u32::MAX` for none), for
    /// the `.irrmap` reader; [`IrradianceMap::from_parts`] checks them.
    pub(crate) fn from_raw(data: LeafData, children: u32, coeffs: u32) -> MapElement {
        data.into_element(children, coeffs)
    }

    /// The raw child and coefficient indices (`u32::MAX` for none), for the `.irrmap`
    /// writer.
    pub(crate) fn raw_links(&self) -> (u32, u32) {
        (self.children, self.coeffs)
    }
}

/// The vector irradiance map: leaf elements with E coefficients in the irradiance basis of
/// `pair`, internal sub-face elements to find leaves below a face, and per instance and face
/// the element covering it.
#[derive(Clone, Debug, PartialEq)]
pub struct IrradianceMap {
    pair: BasisPair,
    n_e: usize,
    elements: Vec<MapElement>,
    coefficients: Vec<RgbVector>,
    face_elements: Vec<Vec<u32>>,
}

impl IrradianceMap {
    /// An empty map for `pair`, with room for the faces of every instance of `scene`.
    pub fn new(pair: BasisPair, scene: &Scene) -> IrradianceMap {
        IrradianceMap {
            pair,
            n_e: pair.irradiance().coefficient_count(),
            elements: Vec::new(),
            coefficients: Vec::new(),
            face_elements: scene
                .instances
                .iter()
                .map(|i| vec![NONE; scene.model_of(i).mesh.triangle_count()])
                .collect(),
        }
    }

    /// The basis pair of the solution.
    pub fn pair(&self) -> BasisPair {
        self.pair
    }

    /// A map from its stored parts (the `.irrmap` reader), with every structural invariant
    /// that [`IrradianceMap::add_leaf`], [`IrradianceMap::add_split`] and
    /// [`IrradianceMap::set_face_element`] maintain checked: a leaf has no children and
    /// N_e coefficients inside `coefficients`; an internal element is a triangle with no
    /// coefficients whose four consecutive children come before it (so the tree has no
    /// cycles); face entries name an element or none (`u32::MAX`); every number is finite,
    /// areas are ≥ 0 and reflectances in [0, 1]. The error says what is wrong, naming the
    /// element or face; the caller adds the file.
    pub(crate) fn from_parts(
        pair: BasisPair,
        elements: Vec<MapElement>,
        coefficients: Vec<RgbVector>,
        face_elements: Vec<Vec<u32>>,
    ) -> std::result::Result<IrradianceMap, String> {
        let n_e = pair.irradiance().coefficient_count();
        let n_el = elements.len();
        for (i, el) in elements.iter().enumerate() {
            if !(el.area.is_finite() && el.area >= 0.0) {
                return Err(format!(
                    "element {i}: area {} is not finite and >= 0",
                    el.area
                ));
            }
            if !el.area_normal.is_finite() {
                return Err(format!("element {i}: non-finite area normal"));
            }
            if !el.reflectance.0.iter().all(|r| (0.0..=1.0).contains(r)) {
                return Err(format!(
                    "element {i}: reflectance {:?} outside [0, 1]",
                    el.reflectance.0
                ));
            }
            if el.children == NONE {
                if el.coeffs == NONE || el.coeffs as usize + n_e > coefficients.len() {
                    return Err(format!(
                        "element {i}: leaf coefficients at {} out of range ({} coefficient vectors, {n_e} per leaf)",
                        el.coeffs as i64,
                        coefficients.len()
                    ));
                }
            } else {
                if el.coeffs != NONE {
                    return Err(format!(
                        "element {i}: an internal element holds coefficients"
                    ));
                }
                if !matches!(el.shape, ElementShape::Triangle(_)) {
                    return Err(format!(
                        "element {i}: an internal element must be a triangle"
                    ));
                }
                if el.children as usize + 4 > i {
                    return Err(format!(
                        "element {i}: children {}..{} must be four existing elements before it",
                        el.children,
                        el.children as u64 + 4
                    ));
                }
            }
        }
        if let Some(k) = coefficients
            .iter()
            .position(|c| !c.0.iter().all(|v| v.is_finite()))
        {
            return Err(format!("coefficient vector {k} is not finite"));
        }
        for (inst, faces) in face_elements.iter().enumerate() {
            if let Some(f) = faces.iter().position(|&e| e != NONE && e as usize >= n_el) {
                return Err(format!(
                    "face {f} of instance {inst}: element {} out of range ({n_el} elements)",
                    faces[f]
                ));
            }
        }
        Ok(IrradianceMap {
            pair,
            n_e,
            elements,
            coefficients,
            face_elements,
        })
    }

    /// The stored coefficient vectors of all leaves (the `.irrmap` writer).
    pub(crate) fn raw_coefficients(&self) -> &[RgbVector] {
        &self.coefficients
    }

    /// The per-instance face → element tables, `u32::MAX` where a face has none (the
    /// `.irrmap` writer).
    pub(crate) fn raw_face_elements(&self) -> &[Vec<u32>] {
        &self.face_elements
    }

    /// N_e, the number of E coefficients per leaf.
    pub fn irradiance_count(&self) -> usize {
        self.n_e
    }

    /// One element (leaf or internal), by index.
    pub fn element(&self, element: u32) -> Option<&MapElement> {
        self.elements.get(element as usize)
    }

    /// Number of instances the map covers (those of the scene it was built for).
    pub fn instance_count(&self) -> usize {
        self.face_elements.len()
    }

    /// Number of faces of `instance` the map has entries for (0 for no such instance).
    pub fn face_count(&self, instance: u32) -> usize {
        self.face_elements
            .get(instance as usize)
            .map_or(0, Vec::len)
    }

    /// The total surface area of the leaves (m²): the scene's area for a complete map.
    pub fn leaf_area(&self) -> f64 {
        self.elements
            .iter()
            .filter(|e| e.is_leaf())
            .map(|e| e.area)
            .sum()
    }

    /// Adds a leaf with its E coefficients (exactly N_e of them); returns its index.
    pub fn add_leaf(&mut self, element: LeafData, coeffs: &[RgbVector]) -> Result<u32> {
        if coeffs.len() != self.n_e {
            return Err(Error::Option(format!(
                "irradiance map: {} coefficients for a {} element",
                coeffs.len(),
                self.pair.irradiance()
            )));
        }
        let idx = self.elements.len() as u32;
        let first = self.coefficients.len() as u32;
        self.coefficients.extend_from_slice(coeffs);
        self.elements.push(element.into_element(NONE, first));
        Ok(idx)
    }

    /// Adds an internal triangle element whose four children (in [`TriangleChild::ALL`]
    /// order) are the consecutive elements from `first_child`; returns its index.
    pub fn add_split(&mut self, element: LeafData, first_child: u32) -> Result<u32> {
        let ok = matches!(element.shape, ElementShape::Triangle(_))
            && (first_child as usize) + 4 <= self.elements.len();
        if !ok {
            return Err(Error::Option(
                "irradiance map: a split element must be a triangle with four existing children"
                    .into(),
            ));
        }
        let idx = self.elements.len() as u32;
        self.elements.push(element.into_element(first_child, NONE));
        Ok(idx)
    }

    /// Records that `element` covers face `face` of instance `instance`.
    pub fn set_face_element(&mut self, instance: u32, face: u32, element: u32) -> Result<()> {
        let slot = self
            .face_elements
            .get_mut(instance as usize)
            .and_then(|f| f.get_mut(face as usize))
            .ok_or_else(|| {
                Error::Option(format!(
                    "irradiance map: no face {face} of instance {instance}"
                ))
            })?;
        if element as usize >= self.elements.len() {
            return Err(Error::Option(format!(
                "irradiance map: no element {element}"
            )));
        }
        *slot = element;
        Ok(())
    }

    /// Fails unless every face has an element.
    pub fn check_complete(&self) -> Result<()> {
        for (i, faces) in self.face_elements.iter().enumerate() {
            if let Some(f) = faces.iter().position(|&e| e == NONE) {
                return Err(Error::Option(format!(
                    "irradiance map: face {f} of instance {i} has no element"
                )));
            }
        }
        Ok(())
    }

    /// All elements, leaves and internal sub-face elements.
    pub fn elements(&self) -> &[MapElement] {
        &self.elements
    }

    /// Number of leaf elements.
    pub fn leaf_count(&self) -> usize {
        self.elements.iter().filter(|e| e.is_leaf()).count()
    }

    /// The E coefficients of a leaf (empty for an internal element).
    pub fn coefficients(&self, element: u32) -> &[RgbVector] {
        match self.elements.get(element as usize) {
            Some(e) if e.is_leaf() => {
                let s = e.coeffs as usize;
                &self.coefficients[s..s + self.n_e]
            }
            _ => &[],
        }
    }

    /// The element covering a face (its top: a cluster leaf, or the root of the face's
    /// sub-face tree).
    pub fn face_element(&self, instance: u32, face: u32) -> Option<u32> {
        let e = *self
            .face_elements
            .get(instance as usize)?
            .get(face as usize)?;
        (e != NONE).then_some(e)
    }

    /// The leaf covering the point `x` of face `face` of `instance`, and the point's domain
    /// coordinates in it.
    pub fn leaf_at(&self, instance: u32, face: u32, x: DVec3) -> Option<(u32, [f64; 2])> {
        let mut e = self.face_element(instance, face)?;
        let mut p = self.elements[e as usize].shape.local(x);
        // Each level halves the triangle: 64 levels are beyond any f64 resolution.
        for _ in 0..64 {
            let el = &self.elements[e as usize];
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
    /// (DESIGN §3 "Bases"), so the first N_e cubic functions are the irradiance basis.
    pub fn evaluate(&self, leaf: u32, p: [f64; 2]) -> RgbVector {
        let el = &self.elements[leaf as usize];
        let phi = Cubic::eval(el.shape.domain(), p);
        let mut e = [Vec3::ZERO; 3];
        for (c, phi) in self.coefficients(leaf).iter().zip(phi.as_ref()) {
            for (ec, cc) in e.iter_mut().zip(&c.0) {
                *ec += *cc * (*phi as f32);
            }
        }
        RgbVector(e)
    }

    /// Irradiance max(0, n·E(x)) per channel for a unit normal `n` (W/m²).
    pub fn irradiance(&self, instance: u32, face: u32, x: DVec3, n: Vec3) -> Rgb {
        let e = self.irradiance_vector(instance, face, x);
        Rgb(e.0.map(|v| n.dot(v).max(0.0)))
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

    /// The vertex irradiance of DESIGN §3 "Vertex radiosity" for every row of `table`:
    /// irr(v) = Σ_f A_f max(0, n_f·E_f(v)) / Σ_f A_f over the adjacent faces, each E_f
    /// evaluated at v from f's own leaf, so creases keep their per-face normals. Zero for
    /// unused vertices.
    pub fn vertex_irradiance(&self, table: &VertexTable) -> Vec<Rgb> {
        table
            .rows()
            .iter()
            .map(|row| {
                let faces = table.faces_of(row);
                let mut sum = [0.0f64; 3];
                let mut w = 0.0f64;
                for f in faces {
                    let irr =
                        self.irradiance(f.instance, f.face, row.position.as_dvec3(), f.normal);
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

    /// Absorbed power Σ over leaves of ∫ (1 − ρ) max(0, n·E) dA per channel (W), by the
    /// leaf's cubature with the unnormalised cluster normal Σ A n / A (DESIGN §6 energy
    /// balance).
    pub fn absorbed_power(&self) -> [f64; 3] {
        let mut p = [0.0f64; 3];
        let rect = RectangleRule::new(Cubic::CUBATURE_ORDER);
        let tri = TriangleRule::for_degree(2 * Cubic::DEGREE as usize);
        for (i, el) in self.elements.iter().enumerate() {
            if !el.is_leaf() {
                continue;
            }
            let nodes = match el.shape {
                ElementShape::Rectangle(_) => rect.nodes(),
                ElementShape::Triangle(_) => tri.nodes(),
            };
            for n in nodes {
                let e = self.evaluate(i as u32, [n.a, n.b]);
                for (c, pc) in p.iter_mut().enumerate() {
                    let irr = el.area_normal.dot(e.0[c].as_dvec3()).max(0.0);
                    *pc += n.w * (1.0 - f64::from(el.reflectance.0[c])) * irr;
                }
            }
        }
        p
    }
}

/// What a solver knows of an element when it adds it to the map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LeafData {
    /// Its domain in world space.
    pub shape: ElementShape,
    /// Surface area covered (m²).
    pub area: f64,
    /// Σ A_k n_k (world).
    pub area_normal: DVec3,
    /// Area-averaged reflectance.
    pub reflectance: Rgb,
    /// Depth in the solution hierarchy.
    pub depth: u32,
}

impl LeafData {
    fn into_element(self, children: u32, coeffs: u32) -> MapElement {
        MapElement {
            shape: self.shape,
            area: self.area,
            area_normal: self.area_normal,
            reflectance: self.reflectance,
            depth: self.depth,
            children,
            coeffs,
        }
    }
}

/// The irradiance max(0, n_probe · E) at each probe (DESIGN §4 `--probes`): E at the nearest
/// surface point (ties: the lowest instance and triangle), with the probe's own normal.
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
