//! [`LeafTable`]: what a solve produces — its leaf elements, each a rectangle frame (cluster
//! elements) or a triangle (sub-face elements) with its irradiance coefficients E_α (an RGB
//! triple of 3D vectors per basis function), the internal sub-face elements above them, and
//! for every face of every instance the element that covers it.
//!
//! Build one with [`LeafTable::new`], then [`LeafTable::add_leaf`],
//! [`LeafTable::add_split`] and [`LeafTable::set_face_element`]; [`LeafTable::check_complete`]
//! says whether every face is covered. The queries (E at a point, vertex irradiance, absorbed
//! power) are [`crate::solution::IrradianceMap`]'s.

use crate::basis::harmonics::SH_COUNT;
use crate::basis::{BasisPair, RgbSh, RgbVector};
use crate::error::{Error, Result};
use crate::mesh::Scene;
use crate::rgb::Rgb;
use crate::transport::ElementShape;
use glam::DVec3;

/// Marks "no children" and "no coefficients".
pub(crate) const NONE: u32 = u32::MAX;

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
    pub(crate) children: u32,
    /// First of the leaf's coefficients, or none for an internal element.
    pub(crate) coeffs: u32,
    /// The index of the leaf's harmonics (a curved leaf that keeps them), or none.
    pub(crate) sh: u32,
}

impl MapElement {
    /// True for a leaf (an element that holds coefficients).
    pub fn is_leaf(&self) -> bool {
        self.children == NONE
    }

    /// The index of the first of an internal element's four consecutive children (in
    /// [`TriangleChild::ALL`](crate::basis::TriangleChild::ALL) order), or `None` for a leaf.
    pub fn first_child(&self) -> Option<u32> {
        (self.children != NONE).then_some(self.children)
    }

    /// An element with its raw child and coefficient indices (`u32::MAX` for none), for
    /// the `.irrmap` reader; [`LeafTable::from_parts`] checks them.
    pub(crate) fn from_raw(data: LeafData, children: u32, coeffs: u32, sh: u32) -> MapElement {
        MapElement {
            sh,
            ..data.into_element(children, coeffs)
        }
    }

    /// The raw child, coefficient and harmonics indices (`u32::MAX` for none), for the
    /// `.irrmap` writer.
    pub(crate) fn raw_links(&self) -> (u32, u32, u32) {
        (self.children, self.coeffs, self.sh)
    }

    /// True for a leaf that keeps harmonics.
    pub fn has_harmonics(&self) -> bool {
        self.sh != NONE
    }
}

/// The solved leaves: leaf elements with E coefficients in the irradiance basis of `pair`,
/// internal sub-face elements to find leaves below a face, and per instance and face the
/// element covering it. What every solver fills; [`crate::solution::IrradianceMap`] adds
/// the queries.
#[derive(Clone, Debug, PartialEq)]
pub struct LeafTable {
    pair: BasisPair,
    n_e: usize,
    elements: Vec<MapElement>,
    coefficients: Vec<RgbVector>,
    face_elements: Vec<Vec<u32>>,
    /// N_e harmonic coefficients per leaf that keeps harmonics, in their order.
    sh_coefficients: Vec<RgbSh>,
    /// The harmonic moments of each such leaf.
    sh_moments: Vec<[f32; SH_COUNT]>,
    /// The direct part (what came straight from the emitters), when the solve recorded it.
    direct: Option<DirectPart>,
}

/// What of each leaf's irradiance came straight from the emitters: coefficients laid out
/// as the totals' (`coefficients` beside [`LeafTable`]'s, `sh` beside its harmonics).
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct DirectPart {
    pub(crate) coefficients: Vec<RgbVector>,
    pub(crate) sh: Vec<RgbSh>,
}

impl LeafTable {
    /// An empty table for `pair`, with room for the faces of every instance of `scene`.
    pub fn new(pair: BasisPair, scene: &Scene) -> LeafTable {
        LeafTable {
            pair,
            n_e: pair.irradiance().coefficient_count(),
            elements: Vec::new(),
            coefficients: Vec::new(),
            face_elements: scene
                .instances
                .iter()
                .map(|i| vec![NONE; scene.model_of(i).mesh.triangle_count()])
                .collect(),
            sh_coefficients: Vec::new(),
            sh_moments: Vec::new(),
            direct: None,
        }
    }

    /// Makes the table keep each leaf's direct part beside its total (before any leaf is
    /// added; zeros until [`LeafTable::set_direct`]).
    pub fn keep_direct_part(&mut self) -> Result<()> {
        if !self.elements.is_empty() {
            return Err(Error::Option(
                "irradiance map: the direct part must be kept from the first leaf".into(),
            ));
        }
        self.direct = Some(DirectPart::default());
        Ok(())
    }

    /// True when the table keeps the direct part.
    pub fn has_direct_part(&self) -> bool {
        self.direct.is_some()
    }

    /// Sets the direct part of leaf `element`: N_e vector coefficients, and N_e harmonic
    /// ones for a leaf that keeps harmonics (where its direct light is not in the vector).
    pub fn set_direct(
        &mut self,
        element: u32,
        vector: &[RgbVector],
        sh: Option<&[RgbSh]>,
    ) -> Result<()> {
        let n_e = self.n_e;
        let el = self.elements.get(element as usize).cloned();
        let (Some(el), Some(d)) = (el, self.direct.as_mut()) else {
            return Err(Error::Option(format!(
                "irradiance map: no leaf {element} with a direct part"
            )));
        };
        if !el.is_leaf() || vector.len() != n_e || sh.is_some_and(|s| s.len() != n_e) {
            return Err(Error::Option(format!(
                "irradiance map: a direct part of leaf {element} needs {n_e} coefficients"
            )));
        }
        let c = el.coeffs as usize;
        d.coefficients[c..c + n_e].copy_from_slice(vector);
        if let (Some(sh), true) = (sh, el.sh != NONE) {
            let k = el.sh as usize * n_e;
            d.sh[k..k + n_e].copy_from_slice(sh);
        }
        Ok(())
    }

    /// The direct part of a leaf: its vector coefficients and, on a leaf that keeps
    /// harmonics, its harmonic ones (None without a direct part or for an internal
    /// element).
    pub fn direct(&self, element: u32) -> Option<(&[RgbVector], Option<&[RgbSh]>)> {
        let d = self.direct.as_ref()?;
        let el = self.elements.get(element as usize)?;
        if !el.is_leaf() {
            return None;
        }
        let c = el.coeffs as usize;
        let sh = (el.sh != NONE).then(|| {
            let k = el.sh as usize * self.n_e;
            &d.sh[k..k + self.n_e]
        });
        Some((&d.coefficients[c..c + self.n_e], sh))
    }

    /// The stored direct part (the `.irrmap` writer).
    pub(crate) fn raw_direct(&self) -> Option<&DirectPart> {
        self.direct.as_ref()
    }

    /// The basis pair of the solution.
    pub fn pair(&self) -> BasisPair {
        self.pair
    }

    /// A map from its stored parts (the `.irrmap` reader), with every structural invariant
    /// that [`LeafTable::add_leaf`], [`LeafTable::add_split`] and
    /// [`LeafTable::set_face_element`] maintain checked: a leaf has no children and
    /// N_e coefficients inside `coefficients`; an internal element is a triangle with no
    /// coefficients whose four consecutive children come before it (so the tree has no
    /// cycles); face entries name an element or none (`u32::MAX`); harmonics only on leaves,
    /// inside `sh_moments` (and N_e per leaf inside `sh_coefficients`); every number is
    /// finite, areas are ≥ 0 and reflectances in [0, 1]. The error says what is wrong,
    /// naming the element or face; the caller adds the file.
    pub(crate) fn from_parts(
        pair: BasisPair,
        elements: Vec<MapElement>,
        coefficients: Vec<RgbVector>,
        face_elements: Vec<Vec<u32>>,
        sh_coefficients: Vec<RgbSh>,
        sh_moments: Vec<[f32; SH_COUNT]>,
        direct: Option<DirectPart>,
    ) -> std::result::Result<LeafTable, String> {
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
                if el.sh != NONE
                    && (el.sh as usize >= sh_moments.len()
                        || (el.sh as usize + 1) * n_e > sh_coefficients.len())
                {
                    return Err(format!(
                        "element {i}: harmonics {} out of range ({} harmonic leaves)",
                        el.sh,
                        sh_moments.len()
                    ));
                }
            } else {
                if el.coeffs != NONE || el.sh != NONE {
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
        let finite = |c: &[f32]| c.iter().all(|v| v.is_finite());
        if let Some(k) = sh_coefficients
            .iter()
            .position(|c| !c.0.iter().all(|ch| finite(ch)))
        {
            return Err(format!("harmonic coefficient {k} is not finite"));
        }
        if let Some(k) = sh_moments.iter().position(|m| !finite(m)) {
            return Err(format!("harmonic moments {k} are not finite"));
        }
        if let Some(d) = &direct {
            if d.coefficients.len() != coefficients.len() || d.sh.len() != sh_coefficients.len() {
                return Err("the direct part's sizes differ from the totals'".into());
            }
            if d.coefficients
                .iter()
                .any(|c| !c.0.iter().all(|v| v.is_finite()))
                || d.sh.iter().any(|c| !c.0.iter().all(|ch| finite(ch)))
            {
                return Err("a direct coefficient is not finite".into());
            }
        }
        for (inst, faces) in face_elements.iter().enumerate() {
            if let Some(f) = faces.iter().position(|&e| e != NONE && e as usize >= n_el) {
                return Err(format!(
                    "face {f} of instance {inst}: element {} out of range ({n_el} elements)",
                    faces[f]
                ));
            }
        }
        Ok(LeafTable {
            pair,
            n_e,
            elements,
            coefficients,
            face_elements,
            sh_coefficients,
            sh_moments,
            direct,
        })
    }

    /// The stored harmonic coefficients and moments (the `.irrmap` writer).
    pub(crate) fn raw_harmonics(&self) -> (&[RgbSh], &[[f32; SH_COUNT]]) {
        (&self.sh_coefficients, &self.sh_moments)
    }

    /// The harmonic coefficients (N_e of them) and moments of a leaf that keeps harmonics.
    pub fn harmonics(&self, element: u32) -> Option<(&[RgbSh], &[f32; SH_COUNT])> {
        let el = self.elements.get(element as usize)?;
        if el.sh == NONE {
            return None;
        }
        let k = el.sh as usize;
        Some((
            &self.sh_coefficients[k * self.n_e..(k + 1) * self.n_e],
            &self.sh_moments[k],
        ))
    }

    /// [`LeafTable::add_leaf`] for a curved leaf that keeps harmonics: its N_e harmonic
    /// coefficients and its moments M_lm = Σ_f A_f Y_lm(n_f) / A.
    pub fn add_leaf_with_harmonics(
        &mut self,
        element: LeafData,
        coeffs: &[RgbVector],
        sh: &[RgbSh],
        moments: [f32; SH_COUNT],
    ) -> Result<u32> {
        if sh.len() != self.n_e {
            return Err(Error::Option(format!(
                "irradiance map: {} harmonic coefficients for a {} element",
                sh.len(),
                self.pair.irradiance()
            )));
        }
        let idx = self.add_leaf(element, coeffs)?;
        self.elements[idx as usize].sh = self.sh_moments.len() as u32;
        self.sh_coefficients.extend_from_slice(sh);
        self.sh_moments.push(moments);
        if let Some(d) = &mut self.direct {
            d.sh.resize(self.sh_coefficients.len(), RgbSh::default());
        }
        Ok(idx)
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

    /// True when the table's instances and their face counts are those of `scene` (the
    /// scene it can be evaluated on).
    pub fn fits(&self, scene: &Scene) -> bool {
        self.instance_count() == scene.instances.len()
            && scene.instances.iter().enumerate().all(|(i, inst)| {
                self.face_count(i as u32) == scene.model_of(inst).mesh.triangle_count()
            })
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
        if let Some(d) = &mut self.direct {
            d.coefficients
                .resize(self.coefficients.len(), RgbVector::default());
        }
        self.elements.push(element.into_element(NONE, first));
        Ok(idx)
    }

    /// Adds an internal triangle element whose four children (in
    /// [`TriangleChild::ALL`](crate::basis::TriangleChild::ALL) order) are the consecutive
    /// elements from `first_child`; returns its index.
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
}

/// What a solver knows of an element when it adds it to the table.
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
            sh: NONE,
        }
    }
}
