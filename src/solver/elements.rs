//! The solution element hierarchy (report §3.4.1, Fig. 3.3; DESIGN §3 "Element frames",
//! "Below the leaves", "Push/pull"), separate from the face cluster hierarchy it refers to.
//!
//! A top-level element per instance references its model's root cluster (instances share
//! their model's clusters). Children are created lazily, only where the oracle asks: a
//! cluster element's two children are its cluster's children; an element whose cluster is
//! one triangle is a **sub-face element** (its domain is the triangle itself, cubature on the
//! triangle, never on its bounding rectangle), and below it 4-way midpoint subdivision
//! creates sub-face children up to `--max-depth` levels.
//!
//! Storage is flat, indexed by `u32`: one [`Element`] record of references, the unshot
//! radiosities ΔB and ΔB′ (R coefficients × RGB, f32), a push-pull matrix per cluster child
//! (4 N_e² bytes; sub-face children below a sub-face use the four fixed matrices), the vector
//! irradiance E (E coefficients × RGB × 3D, f32) only at leaves (slots are recycled when a
//! leaf becomes internal), emittance coefficients only for elements that emit, and the
//! corners of sub-face elements. [`ElementTree::memory`] reports the bytes of the report's
//! formula (§4: 12 + 24 N_b + 4 N_e² per element, + 36 N_e per leaf) and the rest.

use super::options::ClusterNormal;
use crate::basis::{
    Basis, ChildMap, HalfSpaceRule, PushPull, RectFrame, RgbVector, SubBasis, TriangleChild,
};
use crate::cluster::{ClusterHierarchy, ClusterId, MaterialBounds, ProjectedArea};
use crate::display::{IrradianceMap, LeafData};
use crate::error::{Error, Result};
use crate::mesh::{Instance, Rgb, Scene};
use crate::oracle::AreaBounds;
use crate::transport::triangle_children;
use crate::transport::{ElementShape, Patch, Projection, TriangleRule, barycentric};
use crate::visibility::ExclusionItem;
use glam::{DVec3, Vec3};
use serde::Serialize;

/// Marks "none" in the u32 references.
pub(crate) const NONE: u32 = u32::MAX;

/// `Element::depth` of a cluster element (sub-face elements hold their sub-face level).
const CLUSTER: u8 = u8::MAX;

/// A cluster is treated as planar (for the facing test) when A − A_n ≤ this × A.
const PLANAR_TOLERANCE: f64 = 1e-6;

/// One solution element: references only.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Element {
    /// The instance.
    instance: u32,
    /// The cluster id (cluster elements) or the index into the sub-face records.
    node: u32,
    /// The first of the consecutive children (two for a cluster, four for a sub-face), or
    /// NONE for a leaf.
    first_child: u32,
    /// The slot of the push-pull matrix from the parent, or NONE (top level, or a fixed
    /// sub-face child matrix).
    push: u32,
    /// The slot of the leaf's irradiance, NONE for an internal element.
    irradiance: u32,
    /// The slot of the emittance coefficients, NONE when the element emits nothing.
    emission: u32,
    /// Sub-face level (0 for the element of a one-triangle cluster), or CLUSTER.
    depth: u8,
    /// The [`TriangleChild`] index of a sub-face child of a sub-face element.
    child: u8,
    /// 0 for a leaf, else 2 or 4.
    children: u8,
}

/// A sub-face element's triangle.
#[derive(Clone, Copy, Debug)]
struct SubFace {
    /// The face position in the hierarchy's depth-first order (the visibility key).
    position: u32,
    /// The mesh face index.
    face: u32,
    /// World-space corners, counter-clockwise around the front.
    corners: [DVec3; 3],
}

/// Everything the solver asks of an element's geometry and materials, in world space.
#[derive(Clone, Debug)]
pub struct ElementGeometry {
    /// The basis domain.
    pub shape: ElementShape,
    /// Surface area A (m²).
    pub area: f64,
    /// Σ_k A_k n_k (m²); for a sub-face element A n.
    pub area_normal: DVec3,
    /// The raw projected-area bounds, for the oracle.
    pub bounds: AreaBounds,
    /// The unit normal of the push rule's half-space (the frame's normal).
    pub frame_normal: DVec3,
    /// The centre of the domain.
    pub centre: DVec3,
    /// The box corners (cluster) or the triangle's corners repeated (sub-face).
    pub corners: [DVec3; 8],
    /// True for a sub-face element or a (numerically) planar cluster.
    pub planar: bool,
    /// Mean reflectance ρ_i (area-weighted).
    pub reflectance: Rgb,
    /// ⌈ρ_i⌉ per channel.
    pub reflectance_max: Rgb,
    /// The box's surface area (0 for a sub-face element).
    pub box_surface_area: f64,
    /// Σ_k (D⁺_k + D⁻_k) (A for a sub-face element).
    pub sample_sum: f64,
    /// The faces the visibility queries ignore for this element (its own).
    pub exclusion: ExclusionItem,
}

impl ElementGeometry {
    /// A_n = |Σ A_k n_k|.
    pub fn normal_area(&self) -> f64 {
        self.area_normal.length()
    }

    /// The cluster normal n_i of (3.11) under `convention`: Σ A_k n_k / A (length ≤ 1) or
    /// the unit average normal (the frame normal where Σ A_k n_k vanishes).
    pub fn cluster_normal(&self, convention: ClusterNormal) -> DVec3 {
        match convention {
            ClusterNormal::Sum => self.area_normal / self.area.max(f64::MIN_POSITIVE),
            ClusterNormal::Unit => self
                .area_normal
                .try_normalize()
                .unwrap_or(self.frame_normal),
        }
    }

    /// True when the element's surface covers its domain to within 1% of its area (always
    /// for a triangle; for a cluster, when its rectangle's area is at most 1.01 A).
    pub fn fills_rectangle(&self) -> bool {
        match self.shape {
            ElementShape::Rectangle(f) => f.area() <= 1.01 * self.area,
            ElementShape::Triangle(_) => true,
        }
    }

    /// The signed distance of `p` from the element's plane along its normal (planar
    /// elements).
    fn height(&self, p: DVec3) -> f64 {
        (p - self.centre).dot(self.frame_normal)
    }

    /// True when light leaving this element's front can reach some point of `other`:
    /// conservative (DESIGN §3 "Facing test"), exact only for a planar element, for which
    /// some corner of `other` must lie strictly in front of its plane.
    pub fn faces(&self, other: &ElementGeometry) -> bool {
        if !self.planar {
            return true;
        }
        let tol = 1e-7 * self.area.sqrt();
        other.corners.iter().any(|&c| self.height(c) > tol)
    }

    /// The coupling's view of the element: its domain and its projected area, the
    /// energy-preserving estimate for clusters (or the report's mean of the bounds).
    pub fn patch<'a>(&self, estimate: &'a (dyn Fn(DVec3) -> f64 + Sync)) -> Patch<'a> {
        match self.bounds {
            AreaBounds::Planar { normal, .. } => Patch {
                shape: self.shape,
                area: self.area,
                projection: Projection::Planar { normal },
                front: Some(normal),
            },
            // A planar cluster's rectangle need not match its outline, so it keeps the
            // cluster projection (no polygon formula), but as a receiver it takes light
            // only from its front: without that, emitter nodes behind its plane subtract
            // (measured on builtin:cornell: the short box's front face at a third of its
            // irradiance).
            // A planar cluster that fills its rectangle is a planar patch: the near field
            // then gets Lambert's exact polygon integral (the rectangle is its outline).
            AreaBounds::Cluster(_) if self.planar && self.fills_rectangle() => Patch {
                shape: self.shape,
                area: self.area,
                projection: Projection::Planar {
                    normal: self.frame_normal,
                },
                front: Some(self.frame_normal),
            },
            AreaBounds::Cluster(_) => Patch {
                shape: self.shape,
                area: self.area,
                projection: Projection::Cluster(estimate),
                front: self
                    .planar
                    .then(|| self.area_normal.try_normalize())
                    .flatten(),
            },
        }
    }
}

/// The bytes of an element hierarchy: the part the report's formula counts and the rest.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct ElementMemory {
    /// Internal elements.
    pub internal: usize,
    /// Leaf elements.
    pub leaves: usize,
    /// The formula of report §4 (DESIGN §3 "Memory"): (12 + 24 N_b + 4 N_e²) per element
    /// plus 36 N_e per leaf.
    pub formula_bytes: usize,
    /// The bytes held for what the formula counts (records' references, ΔB and ΔB′,
    /// matrices, leaf irradiance), at their actual sizes and capacities.
    pub counted_bytes: usize,
    /// Everything else: sub-face corners, emittance slots, free irradiance slots and the
    /// fields the formula leaves out.
    pub rest_bytes: usize,
}

impl ElementMemory {
    /// counted + rest.
    pub fn total(&self) -> usize {
        self.counted_bytes + self.rest_bytes
    }
}

/// The element hierarchy of a solve, generic over the basis pair.
pub struct ElementTree<'s, R: SubBasis<E>, E: Basis> {
    scene: &'s Scene,
    hierarchies: &'s [&'s ClusterHierarchy],
    elements: Vec<Element>,
    /// ΔB per element.
    unshot: Vec<R::Array<Rgb>>,
    /// ΔB′ per element.
    next_unshot: Vec<R::Array<Rgb>>,
    push: Vec<PushPull<E>>,
    irradiance: Vec<E::Array<RgbVector>>,
    free_irradiance: Vec<u32>,
    emission: Vec<R::Array<Rgb>>,
    subfaces: Vec<SubFace>,
    /// Surface area per element (m²), cached for pulls and power sums.
    areas: Vec<f64>,
    /// The four fixed sub-face child matrices, in [`TriangleChild::ALL`] order.
    triangle_push: [PushPull<E>; 4],
    top: Vec<u32>,
    half_space: HalfSpaceRule,
}

impl<'s, R: SubBasis<E>, E: Basis> ElementTree<'s, R, E> {
    /// A top-level element per instance, its unshot radiosity set to its emittance.
    ///
    /// Errors when the hierarchies do not match the scene's models.
    pub fn new(
        scene: &'s Scene,
        hierarchies: &'s [&'s ClusterHierarchy],
        half_space: HalfSpaceRule,
    ) -> Result<Self> {
        if hierarchies.len() != scene.models.len() {
            return Err(Error::Option(format!(
                "{} cluster hierarchies for {} models",
                hierarchies.len(),
                scene.models.len()
            )));
        }
        for (m, h) in hierarchies.iter().enumerate() {
            if h.triangle_count() != scene.models[m].mesh.triangle_count() {
                return Err(Error::Option(format!(
                    "the hierarchy of model {m} has {} triangles, the mesh {}",
                    h.triangle_count(),
                    scene.models[m].mesh.triangle_count()
                )));
            }
        }
        let mut tree = ElementTree {
            scene,
            hierarchies,
            elements: Vec::new(),
            unshot: Vec::new(),
            next_unshot: Vec::new(),
            push: Vec::new(),
            irradiance: Vec::new(),
            free_irradiance: Vec::new(),
            emission: Vec::new(),
            subfaces: Vec::new(),
            areas: Vec::new(),
            triangle_push: TriangleChild::ALL.map(PushPull::triangle_child),
            top: Vec::new(),
            half_space,
        };
        for (i, inst) in scene.instances.iter().enumerate() {
            let h = hierarchies[inst.model as usize];
            let id = tree.cluster_element(i as u32, h.root())?;
            let e = tree.emission(id);
            tree.unshot[id as usize] = e;
            tree.top.push(id);
        }
        Ok(tree)
    }

    /// The top-level elements, one per instance.
    pub fn top_level(&self) -> &[u32] {
        &self.top
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        self.elements.len()
    }

    /// True only for a scene without instances (each instance has a top-level element).
    pub fn is_empty(&self) -> bool {
        self.elements.is_empty()
    }

    /// Number of leaves.
    pub fn leaf_count(&self) -> usize {
        self.elements.iter().filter(|e| e.children == 0).count()
    }

    /// The children of `id` (empty for a leaf).
    pub fn children(&self, id: u32) -> std::ops::Range<u32> {
        let e = &self.elements[id as usize];
        if e.children == 0 {
            0..0
        } else {
            e.first_child..e.first_child + u32::from(e.children)
        }
    }

    /// The surface area of an element (m²).
    pub fn area(&self, id: u32) -> f64 {
        self.areas[id as usize]
    }

    /// True for a leaf.
    pub fn is_leaf(&self, id: u32) -> bool {
        self.elements[id as usize].children == 0
    }

    /// True when `id` is a sub-face element.
    pub fn is_subface(&self, id: u32) -> bool {
        self.elements[id as usize].depth != CLUSTER
    }

    /// The sub-face level of a sub-face element (None for a cluster element).
    pub fn subface_depth(&self, id: u32) -> Option<u32> {
        let d = self.elements[id as usize].depth;
        (d != CLUSTER).then_some(u32::from(d))
    }

    /// ΔB.
    pub fn unshot_radiosity(&self, id: u32) -> &R::Array<Rgb> {
        &self.unshot[id as usize]
    }

    /// ΔB′.
    pub fn next_unshot_radiosity(&self, id: u32) -> &R::Array<Rgb> {
        &self.next_unshot[id as usize]
    }

    /// Sets ΔB′.
    pub fn set_next_unshot(&mut self, id: u32, b: R::Array<Rgb>) {
        self.next_unshot[id as usize] = b;
    }

    /// The emittance coefficients of an element (zero when it emits nothing).
    pub fn emission(&self, id: u32) -> R::Array<Rgb> {
        match self.elements[id as usize].emission {
            NONE => R::Array::<Rgb>::default(),
            s => self.emission[s as usize],
        }
    }

    /// The vector irradiance E of a leaf (None for an internal element).
    pub fn irradiance(&self, id: u32) -> Option<&E::Array<RgbVector>> {
        match self.elements[id as usize].irradiance {
            NONE => None,
            s => Some(&self.irradiance[s as usize]),
        }
    }

    /// Adds ΔE to a leaf's E.
    pub fn add_irradiance(&mut self, id: u32, de: &E::Array<RgbVector>) {
        let s = self.elements[id as usize].irradiance;
        if s == NONE {
            return;
        }
        for (e, d) in self.irradiance[s as usize]
            .as_mut()
            .iter_mut()
            .zip(de.as_ref())
        {
            for (ec, dc) in e.0.iter_mut().zip(&d.0) {
                *ec += *dc;
            }
        }
    }

    /// The push-pull matrix from `id`'s parent to `id`: stored for the children of cluster
    /// elements, one of the four fixed matrices below a sub-face element. (A top-level
    /// element has no parent; it gets a fixed matrix that nothing uses.)
    pub fn push_matrix(&self, id: u32) -> &PushPull<E> {
        let e = &self.elements[id as usize];
        match e.push {
            NONE => &self.triangle_push[usize::from(e.child) % 4],
            s => &self.push[s as usize],
        }
    }

    /// The hierarchy and cluster of a cluster element.
    fn cluster_of(&self, e: &Element) -> (&'s ClusterHierarchy, ClusterId) {
        let inst = &self.scene.instances[e.instance as usize];
        (self.hierarchies[inst.model as usize], ClusterId(e.node))
    }

    fn instance(&self, e: &Element) -> &'s Instance {
        &self.scene.instances[e.instance as usize]
    }

    /// The world-space corners of the triangle at face position `pos` of an instance.
    fn face_corners(&self, instance: u32, pos: usize) -> [DVec3; 3] {
        let inst = &self.scene.instances[instance as usize];
        let h = self.hierarchies[inst.model as usize];
        h.triangles()[pos].map(|v| inst.transform.point(h.vertices()[v as usize]).as_dvec3())
    }

    /// Adds the element for cluster `id` of `instance` (a sub-face element when the
    /// cluster is one triangle).
    fn cluster_element(&mut self, instance: u32, id: ClusterId) -> Result<u32> {
        let inst = &self.scene.instances[instance as usize];
        let h = self.hierarchies[inst.model as usize];
        let record = if h.is_leaf(id) {
            let position = h.face_range(id).start;
            let corners = self.face_corners(instance, position);
            self.subfaces.push(SubFace {
                position: position as u32,
                face: h.faces()[position],
                corners,
            });
            Element {
                instance,
                node: (self.subfaces.len() - 1) as u32,
                first_child: NONE,
                push: NONE,
                irradiance: NONE,
                emission: NONE,
                depth: 0,
                child: 0,
                children: 0,
            }
        } else {
            Element {
                instance,
                node: id.0,
                first_child: NONE,
                push: NONE,
                irradiance: NONE,
                emission: NONE,
                depth: CLUSTER,
                child: 0,
                children: 0,
            }
        };
        self.push_element(record)
    }

    fn push_element(&mut self, mut record: Element) -> Result<u32> {
        if self.elements.len() >= NONE as usize - 1 {
            return Err(Error::Option("more than 2^32 - 2 solution elements".into()));
        }
        let id = self.elements.len() as u32;
        record.irradiance = self.alloc_irradiance();
        self.elements.push(record);
        self.unshot.push(R::Array::<Rgb>::default());
        self.next_unshot.push(R::Array::<Rgb>::default());
        self.areas.push(0.0);
        self.areas[id as usize] = self.geometry(id).area;
        let e = self.compute_emission(id);
        if let Some(e) = e {
            self.emission.push(e);
            self.elements[id as usize].emission = (self.emission.len() - 1) as u32;
        }
        Ok(id)
    }

    fn alloc_irradiance(&mut self) -> u32 {
        match self.free_irradiance.pop() {
            Some(s) => {
                self.irradiance[s as usize] = E::Array::<RgbVector>::default();
                s
            }
            None => {
                self.irradiance.push(E::Array::<RgbVector>::default());
                (self.irradiance.len() - 1) as u32
            }
        }
    }

    /// The material bounds of a cluster element (the instance's override if any).
    fn cluster_materials(&self, e: &Element) -> MaterialBounds {
        let inst = self.instance(e);
        match &inst.material_override {
            Some(m) => MaterialBounds::uniform(m.reflectance, m.emittance),
            None => {
                let (h, id) = self.cluster_of(e);
                h.materials(id)
            }
        }
    }

    /// The emittance coefficients e_iα = (1/A) Σ_k ∫_{face k} e_k Φ_α dA of an element from
    /// its own faces (never pushed from a parent, DESIGN §3 "Push/pull"); None when it
    /// emits nothing.
    fn compute_emission(&self, id: u32) -> Option<R::Array<Rgb>> {
        let e = self.elements[id as usize];
        let inst = self.instance(&e);
        if e.depth != CLUSTER {
            let sf = self.subfaces[e.node as usize];
            let em = self.scene.material(inst, sf.face as usize).emittance;
            if !em.is_nonzero() {
                return None;
            }
            // Φ_0 = 1 and the other functions are orthogonal to it on the triangle.
            let mut c = R::Array::<Rgb>::default();
            c.as_mut()[0] = em;
            return Some(c);
        }
        if !self.cluster_materials(&e).emittance_max.is_nonzero() {
            return None;
        }
        let (h, cid) = self.cluster_of(&e);
        let geo = self.geometry(id);
        let ElementShape::Rectangle(frame) = geo.shape else {
            return None;
        };
        let rule = TriangleRule::for_degree(R::DEGREE as usize);
        let mut acc = [[0.0f64; 3]; 10];
        for pos in h.face_range(cid) {
            let face = h.faces()[pos] as usize;
            let em = self.scene.material(inst, face).emittance;
            if !em.is_nonzero() {
                continue;
            }
            let c = self.face_corners(e.instance, pos);
            let area = 0.5 * (c[1] - c[0]).cross(c[2] - c[0]).length();
            for n in rule.nodes() {
                let x = c[0] + (c[1] - c[0]) * n.a + (c[2] - c[0]) * n.b;
                let [s, t] = frame.to_local(x);
                for (acc, f) in acc.iter_mut().zip(R::rect(s, t).as_ref()) {
                    for (a, e) in acc.iter_mut().zip(em.0) {
                        *a += area * n.w * f * f64::from(e);
                    }
                }
            }
        }
        let mut out = R::Array::<Rgb>::default();
        for (o, a) in out.as_mut().iter_mut().zip(&acc) {
            *o = Rgb(a.map(|v| (v / geo.area) as f32));
        }
        Some(out)
    }

    /// The element's geometry and materials in world space.
    pub fn geometry(&self, id: u32) -> ElementGeometry {
        let e = self.elements[id as usize];
        let inst = self.instance(&e);
        if e.depth != CLUSTER {
            let sf = self.subfaces[e.node as usize];
            let c = sf.corners;
            let an = 0.5 * (c[1] - c[0]).cross(c[2] - c[0]);
            let area = an.length();
            let normal = an.normalize_or_zero();
            let face_corners = self.face_corners(e.instance, sf.position as usize);
            let rho_at = |p: DVec3| {
                self.scene
                    .reflectance_at(inst, sf.face as usize, barycentric(&face_corners, p))
            };
            let centre = (c[0] + c[1] + c[2]) / 3.0;
            let mut rho_max = rho_at(c[0]);
            for p in &c[1..] {
                let r = rho_at(*p);
                for ch in 0..3 {
                    rho_max.0[ch] = rho_max.0[ch].max(r.0[ch]);
                }
            }
            return ElementGeometry {
                shape: ElementShape::Triangle(c),
                area,
                area_normal: an,
                bounds: AreaBounds::Planar { area, normal },
                frame_normal: normal,
                centre,
                corners: [c[0], c[1], c[2], c[0], c[1], c[2], c[0], c[1]],
                planar: true,
                reflectance: rho_at(centre),
                reflectance_max: rho_max,
                box_surface_area: 0.0,
                sample_sum: area,
                exclusion: ExclusionItem {
                    instance: e.instance,
                    keys: sf.position..sf.position + 1,
                },
            };
        }
        let (h, cid) = self.cluster_of(&e);
        let sim = inst.transform;
        let obb = h.obb(cid).transformed(&sim);
        let projected: ProjectedArea = h.projected(cid).transformed(&sim);
        let area = projected.area;
        let frame = cluster_frame(&obb);
        let mats = self.cluster_materials(&e);
        let range = h.face_range(cid);
        let planar = area - projected.normal_area() <= PLANAR_TOLERANCE * area;
        ElementGeometry {
            shape: ElementShape::Rectangle(frame),
            area,
            area_normal: projected.area_normal,
            bounds: AreaBounds::Cluster(projected),
            frame_normal: frame.normal(),
            centre: frame.center(),
            corners: obb.corners().map(Vec3::as_dvec3),
            planar,
            reflectance: mats.reflectance_mean,
            reflectance_max: mats.reflectance_max,
            box_surface_area: obb.surface_area(),
            sample_sum: projected.sample_sum(),
            exclusion: ExclusionItem {
                instance: e.instance,
                keys: range.start as u32..range.end as u32,
            },
        }
    }

    /// True when `id` can have children: a cluster element always, a sub-face element
    /// above `max_depth`.
    pub fn can_split(&self, id: u32, max_depth: u32) -> bool {
        let e = &self.elements[id as usize];
        e.children > 0 || e.depth == CLUSTER || u32::from(e.depth) < max_depth
    }

    /// How many children splitting `id` would create (0 when it has them already).
    pub fn split_size(&self, id: u32) -> usize {
        let e = &self.elements[id as usize];
        if e.children > 0 {
            0
        } else if e.depth == CLUSTER {
            2
        } else {
            4
        }
    }

    /// Creates the children of `id` if it has none (the caller checked
    /// [`ElementTree::can_split`]). A leaf that becomes internal hands its E (half-space
    /// rule) and its ΔB′ to the children; their ΔB is their own emittance when
    /// `emission_unshot` (the first iteration) plus the push of the parent's reflected part
    /// ΔB − e (DESIGN §3 "Push/pull").
    pub fn split(&mut self, id: u32, emission_unshot: bool) -> Result<()> {
        let e = self.elements[id as usize];
        if e.children > 0 {
            return Ok(());
        }
        let first = self.elements.len() as u32;
        let parent_geo = self.geometry(id);
        if e.depth == CLUSTER {
            let (h, cid) = self.cluster_of(&e);
            // An internal cluster has two children.
            let Some(kids) = h.children(cid) else {
                return Ok(());
            };
            let ElementShape::Rectangle(parent_frame) = parent_geo.shape else {
                return Ok(());
            };
            for kid in kids {
                let child = self.cluster_element(e.instance, kid)?;
                let map = match self.geometry(child).shape {
                    ElementShape::Rectangle(f) => ChildMap::rect(&parent_frame, &f),
                    ElementShape::Triangle(c) => ChildMap::triangle_in_rect(&parent_frame, c),
                };
                self.push.push(PushPull::compute(&map));
                self.elements[child as usize].push = (self.push.len() - 1) as u32;
            }
        } else {
            let sf = self.subfaces[e.node as usize];
            for (k, c) in triangle_children(&sf.corners).into_iter().enumerate() {
                self.subfaces.push(SubFace {
                    position: sf.position,
                    face: sf.face,
                    corners: c,
                });
                self.push_element(Element {
                    instance: e.instance,
                    node: (self.subfaces.len() - 1) as u32,
                    first_child: NONE,
                    push: NONE,
                    irradiance: NONE,
                    emission: NONE,
                    depth: e.depth + 1,
                    child: k as u8,
                    children: 0,
                })?;
            }
        }
        let count = self.elements.len() as u32 - first;
        {
            let parent = &mut self.elements[id as usize];
            parent.first_child = first;
            parent.children = count as u8;
        }
        // Hand down E, ΔB′ and the reflected part of ΔB.
        let parent_e = self.irradiance(id).copied();
        let mut reflected = self.unshot[id as usize];
        if emission_unshot {
            let own = self.emission(id);
            for (r, o) in reflected.as_mut().iter_mut().zip(own.as_ref()) {
                for ch in 0..3 {
                    r.0[ch] -= o.0[ch];
                }
            }
        }
        let next = self.next_unshot[id as usize];
        for child in first..first + count {
            let p = *self.push_matrix(child);
            let normal = self.geometry(child).frame_normal.as_vec3();
            let slot = self.elements[child as usize].irradiance;
            if let Some(pe) = parent_e.as_ref() {
                self.irradiance[slot as usize] =
                    p.push_irradiance(pe, normal, self.half_space).coeffs;
            }
            let mut du = p.push_radiosity::<R, Rgb>(&reflected);
            if emission_unshot {
                let own = self.emission(child);
                for (d, o) in du.as_mut().iter_mut().zip(own.as_ref()) {
                    for ch in 0..3 {
                        d.0[ch] += o.0[ch];
                    }
                }
            }
            self.unshot[child as usize] = du;
            self.next_unshot[child as usize] = p.push_radiosity::<R, Rgb>(&next);
        }
        // Irradiance vectors only at leaves.
        let slot = self.elements[id as usize].irradiance;
        if slot != NONE {
            self.free_irradiance.push(slot);
            self.elements[id as usize].irradiance = NONE;
        }
        Ok(())
    }

    /// ΔB′ of an internal element from its children's: Σ_k (A_k / A) P_kᵀ ΔB′_k on the
    /// radiosity block (report §3.4.1, "pullcoefficients").
    pub fn pull_next_unshot(&mut self, id: u32) {
        let area = self.areas[id as usize];
        let mut acc = R::Array::<Rgb>::default();
        for child in self.children(id) {
            let w = if area > 0.0 {
                (self.areas[child as usize] / area) as f32
            } else {
                0.0
            };
            let p = *self.push_matrix(child);
            p.pull_add::<R, Rgb>(w, &self.next_unshot[child as usize], &mut acc);
        }
        self.next_unshot[id as usize] = acc;
    }

    /// Ends an iteration below `id`: ΔB ← ΔB′ and ΔB′ ← 0 everywhere (internal ΔB′ already
    /// pulled). Returns (the largest |ΔB| coefficient over the leaves, the unshot power
    /// Σ_leaves A ΔB_0 per channel).
    pub fn swap_unshot(&mut self) -> (f64, [f64; 3]) {
        let mut residual = 0.0f64;
        let mut power = [0.0f64; 3];
        for id in 0..self.elements.len() {
            let next = std::mem::take(&mut self.next_unshot[id]);
            self.unshot[id] = next;
            if self.elements[id].children == 0 {
                for c in next.as_ref() {
                    for v in c.0 {
                        residual = residual.max(f64::from(v.abs()));
                    }
                }
                let a = self.areas[id];
                for (p, v) in power.iter_mut().zip(next.as_ref()[0].0) {
                    *p += a * f64::from(v);
                }
            }
        }
        (residual, power)
    }

    /// The bytes held, split as the report's formula counts them and the rest.
    pub fn memory(&self) -> ElementMemory {
        use std::mem::size_of;
        let leaves = self.leaf_count();
        let internal = self.elements.len() - leaves;
        let n = self.elements.len();
        let formula = n * (12 + 24 * R::N + 4 * E::N * E::N) + leaves * 36 * E::N;
        // What the formula counts, as stored: 12 bytes of references per record, ΔB and
        // ΔB′, one matrix per cluster child, and the irradiance of every leaf.
        let counted = n * (12 + 2 * size_of::<R::Array<Rgb>>())
            + self.push.len() * size_of::<PushPull<E>>()
            + leaves * size_of::<E::Array<RgbVector>>();
        let held = self.elements.capacity() * size_of::<Element>()
            + (self.unshot.capacity() + self.next_unshot.capacity()) * size_of::<R::Array<Rgb>>()
            + self.push.capacity() * size_of::<PushPull<E>>()
            + self.irradiance.capacity() * size_of::<E::Array<RgbVector>>()
            + self.free_irradiance.capacity() * 4
            + self.emission.capacity() * size_of::<R::Array<Rgb>>()
            + self.subfaces.capacity() * size_of::<SubFace>()
            + self.areas.capacity() * 8
            + self.top.capacity() * 4;
        ElementMemory {
            internal,
            leaves,
            formula_bytes: formula,
            counted_bytes: counted,
            rest_bytes: held.saturating_sub(counted),
        }
    }

    /// Writes the leaves into an irradiance map: a cluster leaf covers its faces; a
    /// sub-face tree is added children first, each four siblings consecutive.
    pub fn fill_map(&self, map: &mut IrradianceMap) -> Result<()> {
        for &top in &self.top {
            self.add_to_map(map, top, 0)?;
        }
        map.check_complete()
    }

    fn leaf_data(&self, id: u32, depth: u32) -> LeafData {
        let g = self.geometry(id);
        LeafData {
            shape: g.shape,
            area: g.area,
            area_normal: g.area_normal,
            reflectance: g.reflectance,
            depth,
        }
    }

    fn add_leaf(&self, map: &mut IrradianceMap, id: u32, depth: u32) -> Result<u32> {
        let coeffs = self.irradiance(id).copied().unwrap_or_default();
        map.add_leaf(self.leaf_data(id, depth), coeffs.as_ref())
    }

    /// Adds the four children of internal sub-face `id` (and their subtrees) as one group;
    /// returns the index of the first child.
    fn add_group(&self, map: &mut IrradianceMap, id: u32, depth: u32) -> Result<u32> {
        let kids: Vec<u32> = self.children(id).collect();
        let mut below = Vec::with_capacity(4);
        for &k in &kids {
            below.push(if self.is_leaf(k) {
                None
            } else {
                Some(self.add_group(map, k, depth + 1)?)
            });
        }
        let mut first = None;
        for (k, b) in kids.iter().zip(below) {
            let idx = match b {
                None => self.add_leaf(map, *k, depth + 1)?,
                Some(fc) => map.add_split(self.leaf_data(*k, depth + 1), fc)?,
            };
            first.get_or_insert(idx);
        }
        Ok(first.unwrap_or(0))
    }

    fn add_to_map(&self, map: &mut IrradianceMap, id: u32, depth: u32) -> Result<()> {
        let e = self.elements[id as usize];
        if e.depth != CLUSTER {
            let idx = if self.is_leaf(id) {
                self.add_leaf(map, id, depth)?
            } else {
                let first = self.add_group(map, id, depth)?;
                map.add_split(self.leaf_data(id, depth), first)?
            };
            let face = self.subfaces[e.node as usize].face;
            return map.set_face_element(e.instance, face, idx);
        }
        if self.is_leaf(id) {
            let idx = self.add_leaf(map, id, depth)?;
            let (h, cid) = self.cluster_of(&e);
            for pos in h.face_range(cid) {
                map.set_face_element(e.instance, h.faces()[pos], idx)?;
            }
            return Ok(());
        }
        for k in self.children(id) {
            self.add_to_map(map, k, depth + 1)?;
        }
        Ok(())
    }
}

/// The element frame of a cluster: the box's mid-rectangle (DESIGN §3 "Element frames").
/// A box flat along an in-plane axis (a one-row cluster) gets a tiny extent there, so the
/// frame stays valid.
fn cluster_frame(obb: &crate::cluster::Obb) -> RectFrame {
    let h = obb.half.as_dvec3();
    let floor = 1e-9 * h.length().max(f64::MIN_POSITIVE);
    let origin = obb.frame_origin().as_dvec3();
    let (x, y) = (obb.axes[0].as_dvec3(), obb.axes[1].as_dvec3());
    RectFrame::new(origin, x, y, [h.x.max(floor), h.y.max(floor)])
        .or_else(|_| {
            let (a, b) = obb.axes[2].as_dvec3().any_orthonormal_pair();
            RectFrame::new(origin, a, b, [h.x.max(floor), h.y.max(floor)])
        })
        .unwrap_or_else(|_| {
            // Only a non-finite box gets here; a unit frame at the origin keeps the solve
            // running (its element then receives and emits nothing measurable).
            RectFrame::new(DVec3::ZERO, DVec3::X, DVec3::Y, [1.0, 1.0])
                .unwrap_or_else(|_| unreachable!("the unit frame is valid"))
        })
}
