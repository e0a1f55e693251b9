//! [`ElementData`], what an element is (fixed at creation, shared), and the
//! [`TreeContext`] that makes it: domains, emittance coefficients, push matrices, children.

use super::geometry::ElementGeometry;
use crate::basis::harmonics::{SH_COUNT, moments};
use crate::basis::{Basis, ChildMap, HalfSpaceRule, PushPull, RectFrame, SubBasis};
use crate::cluster::{ClusterHierarchy, ClusterId, MaterialBounds, Outline};
use crate::mesh::{Instance, Scene};
use crate::rgb::Rgb;
use crate::solver::received::{PushTarget, Received, keeps_harmonics};
use crate::solver::{Directional, HarmonicPush};
use crate::transport::{ElementShape, TriangleRule, triangle_children};
use glam::DVec3;
use std::sync::{Arc, OnceLock};

/// What an element's domain is.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Domain {
    /// A cluster of two or more faces.
    Cluster(ClusterId),
    /// A triangle: a one-face cluster (level 0) or a piece of one.
    SubFace(SubFace),
}

/// A sub-face element's triangle.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SubFace {
    /// The face position in the hierarchy's depth-first order (the visibility key).
    pub(crate) position: u32,
    /// The mesh face index.
    pub(crate) face: u32,
    /// World-space corners, counter-clockwise around the front.
    pub(crate) corners: [DVec3; 3],
    /// Sub-face level, 0 for the element of a one-triangle cluster.
    pub(crate) depth: u8,
    /// The [`TriangleChild`] index of a sub-face child of a sub-face element.
    pub(crate) child: u8,
}

/// What the element hierarchy refers to: the scene, the cluster hierarchies, the fixed
/// sub-face push matrices and the push rule.
pub struct TreeContext<'s, E: Basis> {
    pub(crate) scene: &'s Scene,
    pub(crate) hierarchies: &'s [&'s ClusterHierarchy],
    /// The four fixed sub-face child matrices, in [`TriangleChild::ALL`] order.
    pub(crate) triangle_push: [PushPull<E>; 4],
    pub(crate) half_space: HalfSpaceRule,
    /// How curved elements keep the direction of their light.
    pub(crate) directional: Directional,
    /// How a curved parent's harmonics reach its children.
    pub(crate) harmonic_push: HarmonicPush,
    /// Per model, F_CC per cluster id estimated by rays (empty where not estimated).
    pub(crate) self_transfer: &'s [Vec<f32>],
}

/// What an element is, fixed at creation (see the module docs).
pub struct ElementData<R: SubBasis<E>, E: Basis> {
    pub(crate) instance: u32,
    pub(crate) domain: Domain,
    /// Surface area A (m²), for pulls, power sums and the area floor.
    pub(crate) area: f64,
    /// The push-pull matrix from the parent; None for a top-level element and for a
    /// sub-face child of a sub-face element (one of the fixed matrices).
    pub(crate) push: Option<PushPull<E>>,
    /// The emittance coefficients e_iα, None when the element emits nothing.
    pub(crate) emission: Option<R::Array<Rgb>>,
    /// The harmonic moments M_lm = Σ_f A_f Y_lm(n_f) / A of a curved cluster element that
    /// keeps harmonics (`docs/MATH.md` "Directional irradiance"); None otherwise.
    pub(crate) moments: Option<Box<[f32; SH_COUNT]>>,
    /// How far along its frame normal a concave cluster's nodes lie from its mid-rectangle
    /// with `--node-plane outline`: on the plane of its outline, within its box
    /// (`docs/MATH.md` "A curved emitter's nodes"; 0 for convex and planar elements).
    pub(crate) node_shift: f32,
    pub(crate) children: OnceLock<DataChildren<R, E>>,
}

/// The children's data of an element, shared.
pub(crate) type DataChildren<R, E> = Box<[Arc<ElementData<R, E>>]>;

impl<R: SubBasis<E>, E: Basis> ElementData<R, E> {
    /// The element's geometry and materials in world space (computed on each call: it
    /// costs far less than a link, and keeping it would multiply the solution's bytes).
    pub fn geometry(&self, ctx: &TreeContext<'_, E>) -> ElementGeometry {
        let mut g = ctx.geometry(self.instance, &self.domain);
        g.node_shift = f64::from(self.node_shift);
        g
    }

    /// The element's basis domain in world space (what [`ElementData::geometry`] gives as
    /// `shape`, for less).
    pub fn shape(&self, ctx: &TreeContext<'_, E>) -> ElementShape {
        ctx.shape(self.instance, &self.domain)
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

    /// The harmonic moments of a curved element that keeps harmonics.
    pub fn moments(&self) -> Option<[f32; SH_COUNT]> {
        self.moments.as_deref().copied()
    }

    /// What this element pushes to its children of the light `e` it received: with
    /// [`HarmonicPush::Power`] on a curved element, its harmonics with the uniform
    /// irradiance that keeps its faces' power ([`Received::keeping_power`]); `e` otherwise.
    pub(crate) fn to_push(&self, ctx: &TreeContext<'_, E>, e: &Received<E>) -> Received<E> {
        match (&self.moments, ctx.harmonic_push) {
            (Some(m), HarmonicPush::Power) if e.sh.is_some() => e.keeping_power(
                self.area,
                m,
                self.children(ctx).iter().map(|c| PushTarget {
                    push: c.push_matrix(ctx),
                    area: c.area,
                    faces: c.moments().ok_or_else(|| c.shape(ctx).normal().as_vec3()),
                }),
            ),
            _ => *e,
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
    pub(crate) fn made_children(&self) -> &[Arc<ElementData<R, E>>] {
        self.children.get().map_or(&[], |c| c)
    }

    /// The children's unshot radiosity from this element's ΔB = `unshot`: the push of its
    /// reflected part, plus (in the first iteration, `emission_unshot`, when ΔB still holds
    /// the emittance) each child's own emittance (`docs/MATH.md` "Push/pull").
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
    pub(crate) fn bytes_below(&self) -> usize {
        std::mem::size_of::<Self>()
            + 2 * std::mem::size_of::<usize>()
            + self
                .moments
                .as_ref()
                .map_or(0, |_| std::mem::size_of::<[f32; SH_COUNT]>())
            + self
                .made_children()
                .iter()
                .map(|c| std::mem::size_of::<Arc<Self>>() + c.bytes_below())
                .sum::<usize>()
    }
}

impl<'s, E: Basis> TreeContext<'s, E> {
    /// The world-space corners of the triangle at face position `pos` of an instance.
    pub(crate) fn face_corners(&self, instance: u32, pos: usize) -> [DVec3; 3] {
        let inst = &self.scene.instances[instance as usize];
        let h = self.hierarchies[inst.model as usize];
        h.triangles()[pos].map(|v| inst.transform.point(h.vertices()[v as usize]).as_dvec3())
    }

    pub(crate) fn instance(&self, instance: u32) -> &'s Instance {
        &self.scene.instances[instance as usize]
    }

    pub(crate) fn hierarchy(&self, instance: u32) -> &'s ClusterHierarchy {
        self.hierarchies[self.instance(instance).model as usize]
    }

    /// F_CC of a cluster element estimated by rays, where the solve estimated it.
    pub(crate) fn self_transfer_estimate(&self, instance: u32, domain: &Domain) -> Option<f64> {
        let Domain::Cluster(id) = domain else {
            return None;
        };
        let table = self
            .self_transfer
            .get(self.instance(instance).model as usize)?;
        table.get(id.0 as usize).map(|&f| f64::from(f))
    }

    /// The data of cluster `id` of `instance` (a sub-face element when the cluster is one
    /// triangle), with the push matrix from `parent` when given.
    pub(crate) fn cluster_data<R: SubBasis<E>>(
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
        let moments = match domain {
            Domain::Cluster(cid) if keeps_harmonics(self.directional, geometry.planar) => {
                let h = self.hierarchy(instance);
                Some(Box::new(moments(h.face_range(cid).map(|pos| {
                    let c = self.face_corners(instance, pos);
                    0.5 * (c[1] - c[0]).cross(c[2] - c[0])
                }))))
            }
            _ => None,
        };
        let node_shift = match domain {
            Domain::Cluster(cid) if !geometry.planar => {
                let h = self.hierarchy(instance);
                // A convex cluster's silhouette moves with the viewer (towards its apex for
                // a near one): it keeps the plane through its centroid.
                Outline::of(
                    h.face_range(cid)
                        .map(|pos| self.face_corners(instance, pos)),
                )
                .filter(Outline::is_concave)
                .map_or(0.0, |o| geometry.shift_to(o.point()) as f32)
            }
            _ => 0.0,
        };
        ElementData {
            instance,
            domain,
            area: geometry.area,
            push,
            emission,
            moments,
            node_shift,
            children: OnceLock::new(),
        }
    }

    /// The children's data of `parent` (two cluster children, or four sub-faces).
    pub(crate) fn make_children<R: SubBasis<E>>(
        &self,
        parent: &ElementData<R, E>,
    ) -> DataChildren<R, E> {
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
                        moments: None,
                        node_shift: 0.0,
                        children: OnceLock::new(),
                    })
                })
                .collect(),
        }
    }

    /// The material bounds of a cluster (the instance's override if any).
    pub(crate) fn cluster_materials(&self, instance: u32, id: ClusterId) -> MaterialBounds {
        match &self.instance(instance).material_override {
            Some(m) => MaterialBounds::uniform(m.reflectance, m.emittance),
            None => self.hierarchy(instance).materials(id),
        }
    }

    /// The emittance coefficients e_iα = (1/A) Σ_k ∫_{face k} e_k Φ_α dA of an element from
    /// its own faces (never pushed from a parent, `docs/MATH.md` "Push/pull"); None when it
    /// emits nothing.
    pub(crate) fn emission<R: SubBasis<E>>(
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
}
