//! The solution element hierarchy (report §3.4.1, Fig. 3.3; DESIGN §3 "Element frames",
//! "Below the leaves", "Push/pull", "Parallel and deterministic"), separate from the face
//! cluster hierarchy it refers to.
//!
//! A top-level element per instance references its model's root cluster (instances share
//! their model's clusters). Children are created lazily, only where the oracle asks: a
//! cluster element's two children are its cluster's children; an element whose cluster is
//! one triangle is a **sub-face element** (its domain is the triangle itself, cubature on the
//! triangle, never on its bounding rectangle), and below it 4-way midpoint subdivision
//! creates sub-face children up to `--max-depth` levels.
//!
//! An element has two parts:
//!
//! * [`ElementData`], what it *is*, fixed at creation and shared (`Arc`): its domain, its
//!   world-space geometry, the push-pull matrix from its parent (4 N_e² bytes; sub-face
//!   children below a sub-face use the four fixed matrices), its emittance coefficients.
//!   Its children's data are made once, on first need, whether a receiver splits it or a
//!   shooter refines it as an emitter; an emitter's refinement below a leaf keeps only that
//!   geometry, never solution state (DESIGN §3: transient children).
//! * [`ElementNode`], its solution state, owned by its parent node (each top-level element
//!   owns its subtree, so subtrees are written by one task each): ΔB, ΔB′, the vector
//!   irradiance E (leaves only) and the child nodes.
//!
//! During an iteration every shooter is read from a [`Snapshot`] taken when the iteration
//! began: ΔB and the tree's shape as they stood, with deterministic ids (top-level elements
//! first, then every element's children consecutively, breadth first).
//! [`ElementTree::memory`] reports the bytes of the report's formula (§4: 12 + 24 N_b + 4 N_e²
//! per element, + 36 N_e per leaf) and the rest.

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
use std::sync::{Arc, OnceLock};

/// Marks "none" in the u32 snapshot references.
pub(crate) const NONE: u32 = u32::MAX;

/// A cluster is treated as planar (for the facing test) when A − A_n ≤ this × A.
const PLANAR_TOLERANCE: f64 = 1e-6;

/// What an element's domain is.
#[derive(Clone, Copy, Debug)]
enum Domain {
    /// A cluster of two or more faces.
    Cluster(ClusterId),
    /// A triangle: a one-face cluster (level 0) or a piece of one.
    SubFace(SubFace),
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
    /// Sub-face level, 0 for the element of a one-triangle cluster.
    depth: u8,
    /// The [`TriangleChild`] index of a sub-face child of a sub-face element.
    child: u8,
}

/// What the element hierarchy refers to: the scene, the cluster hierarchies, the fixed
/// sub-face push matrices and the push rule.
pub struct TreeContext<'s, E: Basis> {
    scene: &'s Scene,
    hierarchies: &'s [&'s ClusterHierarchy],
    /// The four fixed sub-face child matrices, in [`TriangleChild::ALL`] order.
    triangle_push: [PushPull<E>; 4],
    half_space: HalfSpaceRule,
}

/// What an element is, fixed at creation (see the module docs).
pub struct ElementData<R: SubBasis<E>, E: Basis> {
    instance: u32,
    domain: Domain,
    /// Surface area A (m²), for pulls, power sums and the area floor.
    area: f64,
    /// The push-pull matrix from the parent; None for a top-level element and for a
    /// sub-face child of a sub-face element (one of the fixed matrices).
    push: Option<PushPull<E>>,
    /// The emittance coefficients e_iα, None when the element emits nothing.
    emission: Option<R::Array<Rgb>>,
    children: OnceLock<DataChildren<R, E>>,
}

/// The children's data of an element, shared.
type DataChildren<R, E> = Box<[Arc<ElementData<R, E>>]>;

impl<R: SubBasis<E>, E: Basis> ElementData<R, E> {
    /// The element's geometry and materials in world space (computed on each call: it
    /// costs far less than a link, and keeping it would multiply the solution's bytes).
    pub fn geometry(&self, ctx: &TreeContext<'_, E>) -> ElementGeometry {
        ctx.geometry(self.instance, &self.domain)
    }

    /// Surface area A (m²).
    pub fn area(&self) -> f64 {
        self.area
    }

    /// The instance the element belongs to.
    pub fn instance(&self) -> u32 {
        self.instance
    }

    /// True for a sub-face element.
    pub fn is_subface(&self) -> bool {
        matches!(self.domain, Domain::SubFace(_))
    }

    /// The sub-face level of a sub-face element (None for a cluster element).
    pub fn subface_depth(&self) -> Option<u32> {
        match self.domain {
            Domain::SubFace(sf) => Some(u32::from(sf.depth)),
            Domain::Cluster(_) => None,
        }
    }

    /// The emittance coefficients (zero when the element emits nothing).
    pub fn emission(&self) -> R::Array<Rgb> {
        self.emission.unwrap_or_default()
    }

    /// The push-pull matrix from the element's parent (a top-level element has none; it
    /// gets a fixed matrix nothing uses).
    pub fn push_matrix<'a>(&'a self, ctx: &'a TreeContext<'_, E>) -> &'a PushPull<E> {
        match (&self.push, self.domain) {
            (Some(p), _) => p,
            (None, Domain::SubFace(sf)) => &ctx.triangle_push[usize::from(sf.child) % 4],
            (None, Domain::Cluster(_)) => &ctx.triangle_push[0],
        }
    }

    /// True when the element can have children: a cluster element always, a sub-face
    /// element above `max_depth`.
    pub fn can_split(&self, max_depth: u32) -> bool {
        match self.domain {
            Domain::Cluster(_) => true,
            Domain::SubFace(sf) => u32::from(sf.depth) < max_depth,
        }
    }

    /// How many children splitting the element creates (2 for a cluster, 4 for a
    /// sub-face).
    pub fn split_size(&self) -> usize {
        match self.domain {
            Domain::Cluster(_) => 2,
            Domain::SubFace(_) => 4,
        }
    }

    /// The children's data, made on first call (the caller checked
    /// [`ElementData::can_split`]); the same `Arc`s for every caller, so a receiver's split
    /// and a shooter's refinement share them.
    pub fn children(&self, ctx: &TreeContext<'_, E>) -> &[Arc<ElementData<R, E>>] {
        self.children.get_or_init(|| ctx.make_children(self))
    }

    /// The children's data if they were made.
    fn made_children(&self) -> &[Arc<ElementData<R, E>>] {
        self.children.get().map_or(&[], |c| c)
    }

    /// The children's unshot radiosity from this element's ΔB = `unshot`: the push of its
    /// reflected part, plus (in the first iteration, `emission_unshot`, when ΔB still holds
    /// the emittance) each child's own emittance (DESIGN §3 "Push/pull").
    pub fn push_unshot(
        &self,
        ctx: &TreeContext<'_, E>,
        unshot: &R::Array<Rgb>,
        emission_unshot: bool,
        child: &ElementData<R, E>,
    ) -> R::Array<Rgb> {
        let mut reflected = *unshot;
        if emission_unshot && let Some(own) = &self.emission {
            for (r, o) in reflected.as_mut().iter_mut().zip(own.as_ref()) {
                for ch in 0..3 {
                    r.0[ch] -= o.0[ch];
                }
            }
        }
        let mut du = child.push_matrix(ctx).push_radiosity::<R, Rgb>(&reflected);
        if emission_unshot && let Some(own) = &child.emission {
            for (d, o) in du.as_mut().iter_mut().zip(own.as_ref()) {
                for ch in 0..3 {
                    d.0[ch] += o.0[ch];
                }
            }
        }
        du
    }

    /// Bytes held by this data and every child data made below it.
    fn bytes_below(&self) -> usize {
        std::mem::size_of::<Self>()
            + 2 * std::mem::size_of::<usize>()
            + self
                .made_children()
                .iter()
                .map(|c| std::mem::size_of::<Arc<Self>>() + c.bytes_below())
                .sum::<usize>()
    }
}

/// One element's solution state (see the module docs).
pub struct ElementNode<R: SubBasis<E>, E: Basis> {
    data: Arc<ElementData<R, E>>,
    /// ΔB.
    unshot: R::Array<Rgb>,
    /// ΔB′.
    next_unshot: R::Array<Rgb>,
    /// E, at leaves only.
    irradiance: Option<Box<E::Array<RgbVector>>>,
    children: Box<[ElementNode<R, E>]>,
}

impl<R: SubBasis<E>, E: Basis> ElementNode<R, E> {
    fn new(data: Arc<ElementData<R, E>>, unshot: R::Array<Rgb>) -> Self {
        ElementNode {
            data,
            unshot,
            next_unshot: R::Array::<Rgb>::default(),
            irradiance: Some(Box::default()),
            children: Box::new([]),
        }
    }

    /// An element assembled by a solver that keeps its own state (Jacobi gathering): its
    /// radiosity B in the first radiosity slot (for gathering the two slots are B and B′;
    /// B′ is left zero), E at a leaf, and its children in order.
    pub(crate) fn assembled(
        data: Arc<ElementData<R, E>>,
        radiosity: R::Array<Rgb>,
        irradiance: Option<E::Array<RgbVector>>,
        children: Vec<ElementNode<R, E>>,
    ) -> Self {
        ElementNode {
            data,
            unshot: radiosity,
            next_unshot: R::Array::<Rgb>::default(),
            irradiance: if children.is_empty() {
                Some(Box::new(irradiance.unwrap_or_default()))
            } else {
                None
            },
            children: children.into_boxed_slice(),
        }
    }

    /// What the element is.
    pub fn data(&self) -> &Arc<ElementData<R, E>> {
        &self.data
    }

    /// ΔB.
    pub fn unshot_radiosity(&self) -> &R::Array<Rgb> {
        &self.unshot
    }

    /// ΔB′.
    pub fn next_unshot_radiosity(&self) -> &R::Array<Rgb> {
        &self.next_unshot
    }

    /// Sets ΔB′.
    pub fn set_next_unshot(&mut self, b: R::Array<Rgb>) {
        self.next_unshot = b;
    }

    /// The vector irradiance E of a leaf (None for an internal element).
    pub fn irradiance(&self) -> Option<&E::Array<RgbVector>> {
        self.irradiance.as_deref()
    }

    /// Adds ΔE to a leaf's E.
    pub fn add_irradiance(&mut self, de: &E::Array<RgbVector>) {
        let Some(e) = self.irradiance.as_deref_mut() else {
            return;
        };
        for (e, d) in e.as_mut().iter_mut().zip(de.as_ref()) {
            for (ec, dc) in e.0.iter_mut().zip(&d.0) {
                *ec += *dc;
            }
        }
    }

    /// True for a leaf.
    pub fn is_leaf(&self) -> bool {
        self.children.is_empty()
    }

    /// The child nodes (empty for a leaf).
    pub fn children(&self) -> &[ElementNode<R, E>] {
        &self.children
    }

    /// The child nodes, to be solved (each by its own task).
    pub fn children_mut(&mut self) -> &mut [ElementNode<R, E>] {
        &mut self.children
    }

    /// Creates the children if there are none (the caller checked
    /// [`ElementData::can_split`]) and returns how many it created. A leaf that becomes
    /// internal hands its E (half-space rule) and its ΔB′ to the children; their ΔB is
    /// [`ElementData::push_unshot`] of its ΔB.
    pub fn split(&mut self, ctx: &TreeContext<'_, E>, emission_unshot: bool) -> usize {
        if !self.children.is_empty() || self.data.children(ctx).is_empty() {
            return 0;
        }
        let parent_e = self.irradiance.take();
        let kids: Vec<ElementNode<R, E>> = self
            .data
            .children(ctx)
            .iter()
            .map(|child| {
                let p = child.push_matrix(ctx);
                let normal = child.geometry(ctx).frame_normal.as_vec3();
                let unshot = self
                    .data
                    .push_unshot(ctx, &self.unshot, emission_unshot, child);
                let mut node = ElementNode::new(Arc::clone(child), unshot);
                if let Some(pe) = parent_e.as_deref() {
                    node.irradiance = Some(Box::new(
                        p.push_irradiance(pe, normal, ctx.half_space).coeffs,
                    ));
                }
                node.next_unshot = p.push_radiosity::<R, Rgb>(&self.next_unshot);
                node
            })
            .collect();
        self.children = kids.into_boxed_slice();
        self.children.len()
    }

    /// ΔB′ of an internal element from its children's: Σ_k (A_k / A) P_kᵀ ΔB′_k on the
    /// radiosity block (report §3.4.1, "pullcoefficients").
    pub fn pull_next_unshot(&mut self, ctx: &TreeContext<'_, E>) {
        let area = self.data.area;
        let mut acc = R::Array::<Rgb>::default();
        for child in self.children.iter() {
            let w = if area > 0.0 {
                (child.data.area / area) as f32
            } else {
                0.0
            };
            child
                .data
                .push_matrix(ctx)
                .pull_add::<R, Rgb>(w, &child.next_unshot, &mut acc);
        }
        self.next_unshot = acc;
    }

    /// ΔB ← ΔB′ and ΔB′ ← 0 in this subtree, depth first; folds the largest |ΔB|
    /// coefficient over the leaves into `residual` and adds Σ_leaves A ΔB_0 into `power`
    /// in that fixed order.
    fn swap_unshot(&mut self, residual: &mut f64, power: &mut [f64; 3]) {
        self.unshot = std::mem::take(&mut self.next_unshot);
        if self.children.is_empty() {
            for c in self.unshot.as_ref() {
                for v in c.0 {
                    *residual = residual.max(f64::from(v.abs()));
                }
            }
            let a = self.data.area;
            for (p, v) in power.iter_mut().zip(self.unshot.as_ref()[0].0) {
                *p += a * f64::from(v);
            }
        }
        for c in self.children.iter_mut() {
            c.swap_unshot(residual, power);
        }
    }

    /// (elements, leaves, cluster-child matrices, bytes held by the nodes) in this subtree.
    fn census(&self) -> (usize, usize, usize, usize) {
        let mut out = (
            1,
            usize::from(self.children.is_empty()),
            usize::from(self.data.push.is_some()),
            std::mem::size_of::<Self>()
                + self
                    .irradiance
                    .as_ref()
                    .map_or(0, |_| std::mem::size_of::<E::Array<RgbVector>>()),
        );
        for c in self.children.iter() {
            let (n, l, p, b) = c.census();
            out = (out.0 + n, out.1 + l, out.2 + p, out.3 + b);
        }
        out
    }
}

/// One element of a [`Snapshot`].
pub struct SnapshotEntry<R: SubBasis<E>, E: Basis> {
    /// What the element is.
    pub data: Arc<ElementData<R, E>>,
    /// Its ΔB when the iteration began.
    pub unshot: R::Array<Rgb>,
    /// The id of its first child, NONE for a leaf.
    pub first_child: u32,
    /// Its number of children (0 for a leaf).
    pub children: u8,
}

/// The tree as it stood when an iteration began: what every shooter reads (DESIGN §3
/// "Parallel and deterministic"). Ids: the top-level elements 0 … T−1, then every
/// element's children consecutively, breadth first.
pub struct Snapshot<R: SubBasis<E>, E: Basis> {
    entries: Vec<SnapshotEntry<R, E>>,
    top: usize,
}

impl<R: SubBasis<E>, E: Basis> Snapshot<R, E> {
    /// The entry of `id`.
    pub fn entry(&self, id: u32) -> &SnapshotEntry<R, E> {
        &self.entries[id as usize]
    }

    /// The ids of the top-level elements.
    pub fn top_level(&self) -> std::ops::Range<u32> {
        0..self.top as u32
    }

    /// Elements in the snapshot.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True when the snapshot holds no element.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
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

/// The element hierarchy of a solve, generic over the basis pair: one [`ElementNode`]
/// tree per instance.
pub struct ElementTree<'s, R: SubBasis<E>, E: Basis> {
    ctx: TreeContext<'s, E>,
    top: Vec<ElementNode<R, E>>,
}

impl<'s, E: Basis> TreeContext<'s, E> {
    /// The world-space corners of the triangle at face position `pos` of an instance.
    fn face_corners(&self, instance: u32, pos: usize) -> [DVec3; 3] {
        let inst = &self.scene.instances[instance as usize];
        let h = self.hierarchies[inst.model as usize];
        h.triangles()[pos].map(|v| inst.transform.point(h.vertices()[v as usize]).as_dvec3())
    }

    fn instance(&self, instance: u32) -> &'s Instance {
        &self.scene.instances[instance as usize]
    }

    fn hierarchy(&self, instance: u32) -> &'s ClusterHierarchy {
        self.hierarchies[self.instance(instance).model as usize]
    }

    /// The data of cluster `id` of `instance` (a sub-face element when the cluster is one
    /// triangle), with the push matrix from `parent` when given.
    fn cluster_data<R: SubBasis<E>>(
        &self,
        instance: u32,
        id: ClusterId,
        parent: Option<&RectFrame>,
    ) -> ElementData<R, E> {
        let h = self.hierarchy(instance);
        let domain = if h.is_leaf(id) {
            let position = h.face_range(id).start;
            Domain::SubFace(SubFace {
                position: position as u32,
                face: h.faces()[position],
                corners: self.face_corners(instance, position),
                depth: 0,
                child: 0,
            })
        } else {
            Domain::Cluster(id)
        };
        let geometry = self.geometry(instance, &domain);
        let push = parent.map(|pf| {
            let map = match geometry.shape {
                ElementShape::Rectangle(f) => ChildMap::rect(pf, &f),
                ElementShape::Triangle(c) => ChildMap::triangle_in_rect(pf, c),
            };
            PushPull::compute(&map)
        });
        let emission = self.emission::<R>(instance, &domain, &geometry);
        ElementData {
            instance,
            domain,
            area: geometry.area,
            push,
            emission,
            children: OnceLock::new(),
        }
    }

    /// The children's data of `parent` (two cluster children, or four sub-faces).
    fn make_children<R: SubBasis<E>>(&self, parent: &ElementData<R, E>) -> DataChildren<R, E> {
        match parent.domain {
            Domain::Cluster(cid) => {
                let h = self.hierarchy(parent.instance);
                let ElementShape::Rectangle(frame) = parent.geometry(self).shape else {
                    return Box::new([]);
                };
                h.children(cid)
                    .into_iter()
                    .flatten()
                    .map(|kid| Arc::new(self.cluster_data(parent.instance, kid, Some(&frame))))
                    .collect()
            }
            Domain::SubFace(sf) => triangle_children(&sf.corners)
                .into_iter()
                .enumerate()
                .map(|(k, corners)| {
                    let domain = Domain::SubFace(SubFace {
                        corners,
                        depth: sf.depth + 1,
                        child: k as u8,
                        ..sf
                    });
                    let geometry = self.geometry(parent.instance, &domain);
                    let emission = self.emission::<R>(parent.instance, &domain, &geometry);
                    Arc::new(ElementData {
                        instance: parent.instance,
                        domain,
                        area: geometry.area,
                        push: None,
                        emission,
                        children: OnceLock::new(),
                    })
                })
                .collect(),
        }
    }

    /// The material bounds of a cluster (the instance's override if any).
    fn cluster_materials(&self, instance: u32, id: ClusterId) -> MaterialBounds {
        match &self.instance(instance).material_override {
            Some(m) => MaterialBounds::uniform(m.reflectance, m.emittance),
            None => self.hierarchy(instance).materials(id),
        }
    }

    /// The emittance coefficients e_iα = (1/A) Σ_k ∫_{face k} e_k Φ_α dA of an element from
    /// its own faces (never pushed from a parent, DESIGN §3 "Push/pull"); None when it
    /// emits nothing.
    fn emission<R: SubBasis<E>>(
        &self,
        instance: u32,
        domain: &Domain,
        geo: &ElementGeometry,
    ) -> Option<R::Array<Rgb>> {
        let inst = self.instance(instance);
        let cid = match *domain {
            Domain::SubFace(sf) => {
                let em = self.scene.material(inst, sf.face as usize).emittance;
                if !em.is_nonzero() {
                    return None;
                }
                // Φ_0 = 1 and the other functions are orthogonal to it on the triangle.
                let mut c = R::Array::<Rgb>::default();
                c.as_mut()[0] = em;
                return Some(c);
            }
            Domain::Cluster(cid) => cid,
        };
        if !self
            .cluster_materials(instance, cid)
            .emittance_max
            .is_nonzero()
        {
            return None;
        }
        let h = self.hierarchy(instance);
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
            let c = self.face_corners(instance, pos);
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

    /// An element's geometry and materials in world space.
    fn geometry(&self, instance: u32, domain: &Domain) -> ElementGeometry {
        let inst = self.instance(instance);
        let cid = match *domain {
            Domain::SubFace(sf) => {
                let c = sf.corners;
                let an = 0.5 * (c[1] - c[0]).cross(c[2] - c[0]);
                let area = an.length();
                let normal = an.normalize_or_zero();
                let face_corners = self.face_corners(instance, sf.position as usize);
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
                        instance,
                        keys: sf.position..sf.position + 1,
                    },
                };
            }
            Domain::Cluster(cid) => cid,
        };
        let h = self.hierarchy(instance);
        let sim = inst.transform;
        let obb = h.obb(cid).transformed(&sim);
        let projected: ProjectedArea = h.projected(cid).transformed(&sim);
        let area = projected.area;
        let frame = cluster_frame(&obb);
        let mats = self.cluster_materials(instance, cid);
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
                instance,
                keys: range.start as u32..range.end as u32,
            },
        }
    }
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
        let ctx = TreeContext {
            scene,
            hierarchies,
            triangle_push: TriangleChild::ALL.map(PushPull::triangle_child),
            half_space,
        };
        let top = scene
            .instances
            .iter()
            .enumerate()
            .map(|(i, inst)| {
                let root = hierarchies[inst.model as usize].root();
                let data = ctx.cluster_data::<R>(i as u32, root, None);
                let e = data.emission();
                ElementNode::new(Arc::new(data), e)
            })
            .collect();
        Ok(ElementTree { ctx, top })
    }

    /// What the elements refer to.
    pub fn context(&self) -> &TreeContext<'s, E> {
        &self.ctx
    }

    /// The top-level elements, one per instance.
    pub fn top_level(&self) -> &[ElementNode<R, E>] {
        &self.top
    }

    /// The context and the top-level elements, to be solved (each by its own task).
    pub fn parts_mut(&mut self) -> (&TreeContext<'s, E>, &mut [ElementNode<R, E>]) {
        (&self.ctx, &mut self.top)
    }

    /// Replaces the top-level elements by `top` (one per instance, made from the tree's
    /// own top-level data), as another solver assembled them.
    pub(crate) fn replace_top(&mut self, top: Vec<ElementNode<R, E>>) {
        self.top = top;
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        self.top.iter().map(|t| t.census().0).sum()
    }

    /// True only for a scene without instances (each instance has a top-level element).
    pub fn is_empty(&self) -> bool {
        self.top.is_empty()
    }

    /// Number of leaves.
    pub fn leaf_count(&self) -> usize {
        self.top.iter().map(|t| t.census().1).sum()
    }

    /// The tree as it stands, for the next iteration's shooters. Errors past 2³² − 1
    /// elements.
    pub fn snapshot(&self) -> Result<Snapshot<R, E>> {
        let mut nodes: Vec<&ElementNode<R, E>> = self.top.iter().collect();
        let mut entries = Vec::with_capacity(nodes.len());
        let mut next = 0;
        while next < nodes.len() {
            let node = nodes[next];
            let first = nodes.len();
            nodes.extend(node.children.iter());
            if nodes.len() >= NONE as usize {
                return Err(Error::Option("more than 2^32 - 2 solution elements".into()));
            }
            entries.push(SnapshotEntry {
                data: Arc::clone(&node.data),
                unshot: node.unshot,
                first_child: if node.children.is_empty() {
                    NONE
                } else {
                    first as u32
                },
                children: node.children.len() as u8,
            });
            next += 1;
        }
        Ok(Snapshot {
            entries,
            top: self.top.len(),
        })
    }

    /// Ends an iteration: ΔB ← ΔB′ and ΔB′ ← 0 everywhere (internal ΔB′ already pulled).
    /// Returns (the largest |ΔB| coefficient over the leaves, the unshot power
    /// Σ_leaves A ΔB_0 per channel, summed depth first).
    pub fn swap_unshot(&mut self) -> (f64, [f64; 3]) {
        let mut residual = 0.0f64;
        let mut power = [0.0f64; 3];
        for t in &mut self.top {
            t.swap_unshot(&mut residual, &mut power);
        }
        (residual, power)
    }

    /// The bytes held, split as the report's formula counts them and the rest.
    pub fn memory(&self) -> ElementMemory {
        use std::mem::size_of;
        let (mut n, mut leaves, mut matrices, mut node_bytes) = (0, 0, 0, 0);
        for t in &self.top {
            let (a, b, c, d) = t.census();
            n += a;
            leaves += b;
            matrices += c;
            node_bytes += d;
        }
        let internal = n - leaves;
        let formula = n * (12 + 24 * R::N + 4 * E::N * E::N) + leaves * 36 * E::N;
        // What the formula counts, as stored: 12 bytes of references per element, ΔB and
        // ΔB′, one matrix per cluster child, and the irradiance of every leaf.
        let counted = n * (12 + 2 * size_of::<R::Array<Rgb>>())
            + matrices * size_of::<PushPull<E>>()
            + leaves * size_of::<E::Array<RgbVector>>();
        // Everything: the nodes, their leaf irradiance, and every element's data (made by
        // receivers or by shooters' refinements), with its geometry.
        let held = node_bytes
            + self.top.capacity() * size_of::<ElementNode<R, E>>()
            + self.top.iter().map(|t| t.data.bytes_below()).sum::<usize>();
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
        for top in &self.top {
            self.add_to_map(map, top, 0)?;
        }
        map.check_complete()
    }

    fn leaf_data(&self, node: &ElementNode<R, E>, depth: u32) -> LeafData {
        let g = node.data.geometry(&self.ctx);
        LeafData {
            shape: g.shape,
            area: g.area,
            area_normal: g.area_normal,
            reflectance: g.reflectance,
            depth,
        }
    }

    fn add_leaf(
        &self,
        map: &mut IrradianceMap,
        node: &ElementNode<R, E>,
        depth: u32,
    ) -> Result<u32> {
        let coeffs = node.irradiance().copied().unwrap_or_default();
        map.add_leaf(self.leaf_data(node, depth), coeffs.as_ref())
    }

    /// Adds the four children of internal sub-face `node` (and their subtrees) as one
    /// group; returns the index of the first child.
    fn add_group(
        &self,
        map: &mut IrradianceMap,
        node: &ElementNode<R, E>,
        depth: u32,
    ) -> Result<u32> {
        let mut below = Vec::with_capacity(4);
        for k in node.children.iter() {
            below.push(if k.is_leaf() {
                None
            } else {
                Some(self.add_group(map, k, depth + 1)?)
            });
        }
        let mut first = None;
        for (k, b) in node.children.iter().zip(below) {
            let idx = match b {
                None => self.add_leaf(map, k, depth + 1)?,
                Some(fc) => map.add_split(self.leaf_data(k, depth + 1), fc)?,
            };
            first.get_or_insert(idx);
        }
        Ok(first.unwrap_or(0))
    }

    fn add_to_map(
        &self,
        map: &mut IrradianceMap,
        node: &ElementNode<R, E>,
        depth: u32,
    ) -> Result<()> {
        let instance = node.data.instance;
        let cid = match node.data.domain {
            Domain::SubFace(sf) => {
                let idx = if node.is_leaf() {
                    self.add_leaf(map, node, depth)?
                } else {
                    let first = self.add_group(map, node, depth)?;
                    map.add_split(self.leaf_data(node, depth), first)?
                };
                return map.set_face_element(instance, sf.face, idx);
            }
            Domain::Cluster(cid) => cid,
        };
        if node.is_leaf() {
            let idx = self.add_leaf(map, node, depth)?;
            let h = self.ctx.hierarchy(instance);
            for pos in h.face_range(cid) {
                map.set_face_element(instance, h.faces()[pos], idx)?;
            }
            return Ok(());
        }
        for k in node.children.iter() {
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
