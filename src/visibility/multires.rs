//! Multiresolution visibility through the face cluster hierarchy (report §3.3.1):
//! [`MultiresVisibility`] descends each crossed instance's cluster tree until a cluster's
//! shadow on the receiver is small (diam(box) · |x − y| / |c − y| < κ h, h the spacing of the
//! receiver's cubature nodes, [`NodeSpacing`]), takes there the cluster's two-sided opacity
//! clamp(max(Â(r̂), Â(−r̂)) / A_box(r̂), 0, 1) and multiplies the transmittances; one-triangle
//! leaves are tested exactly. Boxes near either end of the segment and the ancestors of the
//! excluded clusters are always descended, so surfaces do not shade themselves by their
//! neighbours' boxes and a statue still shadows itself. The rules and their measurements are
//! in `docs/MATH.md` "Visibility"; κ → 0 tends to exact visibility.

use super::exact::{Stack, check_face_keys, intersect, open_segment, scene_guard};
use super::{Exclusion, RayCounters, Visibility};
use crate::cluster::{ClusterHierarchy, ClusterId, Obb};
use crate::error::{Error, Result};
use crate::mesh::Scene;
use crate::prefetch::prefetch;
use glam::{Quat, Vec3, Vec3A, Vec4};

/// Boxes are grown by a few ulps of their size, 2 ε_f32 (‖c‖_∞ + diam), plus the
/// scene guard, so that the f32 rounding of a box fitted in f64 never lets a ray slip past
/// a triangle it holds. The growth must stay below the segment's own opening
/// ([`super::SEGMENT_EPSILON`] of its length): a larger one puts the start of every ray
/// that leaves a flat surface inside the flat boxes around its start, and the descent
/// then visits them all (measured: 26 box tests for one ray of `builtin:plates` with a slack of 10⁻⁵ of the
/// diagonal, 10 with this one).
#[inline]
fn box_slack(b: &Box3, diam: f32, guard: f32) -> f32 {
    2.0 * f32::EPSILON * (b.centre.abs().max_element() + diam) + guard
}

/// The default receiver node spacing h = [`DEFAULT_RELATIVE_SPACING`] · |x − y|.
pub const DEFAULT_RELATIVE_SPACING: f32 = 0.05;

/// The spacing h of the receiver's cubature nodes in the shadow-size rule
/// diam(box) · |x − y| / |c − y| < κ · h.
///
/// [`Visibility::transmittance`] knows nothing of the receiver, so the multiresolution
/// visibility holds one spacing rule for all its queries; a caller that knows its nodes
/// passes h to [`MultiresVisibility::transmittance_with_spacing`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NodeSpacing {
    /// h = σ · |x − y|: the rule becomes diam(box) / |c − y| < κ σ, a bound on the angle
    /// the cluster subtends seen from the emitter end (scale-invariant).
    Relative(f32),
    /// A fixed h in world units.
    Absolute(f32),
}

impl Default for NodeSpacing {
    /// [`NodeSpacing::Relative`]`(`[`DEFAULT_RELATIVE_SPACING`]`)`.
    fn default() -> Self {
        NodeSpacing::Relative(DEFAULT_RELATIVE_SPACING)
    }
}

/// One model's tree with its key table.
#[derive(Clone, Debug)]
struct ModelTree {
    hierarchy: ClusterHierarchy,
    /// The key of the face at each depth-first position.
    key_of_pos: Vec<u32>,
    /// What a query reads of each internal cluster, in one record (one or two cache lines
    /// per node visited instead of a miss in each of the hierarchy's tables).
    nodes: Vec<PackedNode>,
    /// The projected-area summary of each internal cluster, read only at a stop.
    stops: Vec<StopData>,
}

/// What a stop needs beyond the box (f32): Σ A_k n_k, D^±_j along the box axes, the blend c
/// of Â and the box's face areas (4 h_{j+1} h_{j+2}).
#[derive(Clone, Copy, Debug)]
struct StopData {
    area_normal: Vec3,
    d_plus: Vec3,
    d_minus: Vec3,
    blend: f32,
    faces: Vec3,
}

impl StopData {
    fn new(h: &ClusterHierarchy, id: ClusterId) -> StopData {
        let p = h.projected(id);
        let half = h.obb(id).half;
        StopData {
            area_normal: p.area_normal.as_vec3(),
            d_plus: Vec3::from_array(p.d_plus.map(|d| d as f32)),
            d_minus: Vec3::from_array(p.d_minus.map(|d| d as f32)),
            blend: p.blend() as f32,
            faces: 4.0 * Vec3::new(half.y * half.z, half.z * half.x, half.x * half.y),
        }
    }

    /// clamp(max(Â(w), Â(−w)) / A_box(w), 0, 1) in f32 with s_j = u_j·w computed once:
    /// ⌈A⌉(±w) = Σ_j (±s_j)⁺ D⁺_j + (∓s_j)⁺ D⁻_j, ⌊A⌋(±w) = max(0, ±(Σ A_k n_k)·w), each
    /// upper bound at least its lower bound, A_box = Σ_j |s_j| · face_j.
    #[inline]
    fn opacity(&self, axes: &[Vec3; 3], w: Vec3) -> f32 {
        let s = Vec3::new(axes[0].dot(w), axes[1].dot(w), axes[2].dot(w));
        let pos = s.max(Vec3::ZERO);
        let neg = (-s).max(Vec3::ZERO);
        let up_fwd = pos.dot(self.d_plus) + neg.dot(self.d_minus);
        let up_back = neg.dot(self.d_plus) + pos.dot(self.d_minus);
        let an = self.area_normal.dot(w);
        let (lo_fwd, lo_back) = (an.max(0.0), (-an).max(0.0));
        let est = |lo: f32, up: f32| lo + self.blend * (up.max(lo) - lo);
        let a = est(lo_fwd, up_fwd).max(est(lo_back, up_back));
        let alpha = a / s.abs().dot(self.faces);
        if alpha.is_finite() {
            alpha.clamp(0.0, 1.0)
        } else {
            0.0
        }
    }
}

/// An internal cluster as a query reads it, in six 16-byte rows (96 bytes, aligned): the
/// centre with the diagonal, the box axes transposed (row j holds the j-th coordinate of the
/// three axes, so one SIMD row operation takes the three dot products of a vector with the
/// axes, each summed in the order of [`Vec3::dot`]), the half-extents with the slack, and
/// the children with [k_min, k_max] of the face keys. Every lane that takes part in
/// arithmetic holds an ordinary float (integers stored as float bits would be subnormal
/// and slow every operation on them).
#[derive(Clone, Copy, Debug)]
#[repr(C, align(16))]
struct PackedNode {
    /// (centre, diagonal).
    centre_diam: Vec4,
    /// (a₀.x, a₁.x, a₂.x, 0).
    ax: Vec4,
    /// (a₀.y, a₁.y, a₂.y, 0).
    ay: Vec4,
    /// (a₀.z, a₁.z, a₂.z, 0).
    az: Vec4,
    /// (half-extents, 2 ε_f32 (‖c‖_∞ + diam)): the box slack without the guard.
    half_slack: Vec4,
    /// (children[0], children[1], k_min, k_max).
    links: [u32; 4],
}

impl PackedNode {
    fn new(obb: &Obb, children: [u32; 2], span: [u32; 2]) -> PackedNode {
        let diam = 2.0 * obb.half.length();
        let slack = box_slack(&Box3::from(*obb), diam, 0.0);
        let a = obb.axes;
        PackedNode {
            centre_diam: obb.centre.extend(diam),
            ax: Vec4::new(a[0].x, a[1].x, a[2].x, 0.0),
            ay: Vec4::new(a[0].y, a[1].y, a[2].y, 0.0),
            az: Vec4::new(a[0].z, a[1].z, a[2].z, 0.0),
            half_slack: obb.half.extend(slack),
            links: [children[0], children[1], span[0], span[1]],
        }
    }
    #[inline(always)]
    fn centre(&self) -> Vec3A {
        Vec3A::from_vec4(self.centre_diam)
    }
    #[inline(always)]
    fn diam(&self) -> f32 {
        self.centre_diam.w
    }
    #[inline(always)]
    fn slack(&self) -> f32 {
        self.half_slack.w
    }
    #[inline(always)]
    fn half(&self) -> Vec3A {
        Vec3A::from_vec4(self.half_slack)
    }
    #[inline(always)]
    fn children(&self) -> [u32; 2] {
        [self.links[0], self.links[1]]
    }
    #[inline(always)]
    fn span(&self) -> [u32; 2] {
        [self.links[2], self.links[3]]
    }
    /// (u₀·v, u₁·v, u₂·v) for the box axes u_j, each summed as [`Vec3::dot`] sums.
    #[inline(always)]
    fn project(&self, v: Vec3A) -> Vec3A {
        Vec3A::from_vec4(self.ax) * v.x
            + Vec3A::from_vec4(self.ay) * v.y
            + Vec3A::from_vec4(self.az) * v.z
    }
    /// The box axes as three vectors (for the stops).
    #[inline]
    fn axes(&self) -> [Vec3; 3] {
        let (x, y, z) = (self.ax, self.ay, self.az);
        [
            Vec3::new(x.x, y.x, z.x),
            Vec3::new(x.y, y.y, z.y),
            Vec3::new(x.z, y.z, z.z),
        ]
    }
    /// The box as [`ray_obb`] reads it (the scalar fallback).
    #[inline]
    fn box3(&self) -> Box3 {
        Box3 {
            centre: self.centre().into(),
            axes: self.axes(),
            half: self.half().into(),
        }
    }
}

/// [`ray_obb`] for a packed node, the three slabs at once, bitwise the same answer: the
/// same IEEE operations per axis; a slab parallel to the ray (d·u = 0) gives ±∞ bounds
/// that keep or reject the interval as the scalar test's branch does, and the one case
/// where they would be NaN (0 · ∞) falls back to the scalar test.
#[inline(always)]
fn ray_node(n: &PackedNode, o: Vec3A, d: Vec3A, t0: f32, t1: f32, grow: f32) -> bool {
    let ok = n.project(o - n.centre());
    let dk = n.project(d);
    let h = n.half() + Vec3A::splat(grow);
    let inv = Vec3A::ONE / dk;
    let ta = (-h - ok) * inv;
    let tb = (h - ok) * inv;
    if (ta.is_nan_mask() | tb.is_nan_mask()).any() {
        return ray_obb(&n.box3(), o.into(), d.into(), t0, t1, grow);
    }
    let lo = t0.max(ta.min(tb).max_element());
    let hi = t1.min(ta.max(tb).min_element());
    lo <= hi
}

/// A hint to bring `node`'s two cache lines into the cache.
#[inline(always)]
fn prefetch_node(node: &PackedNode) {
    let p: *const u8 = (node as *const PackedNode).cast();
    prefetch(p);
    prefetch(p.wrapping_add(64));
}

/// True when `p` lies within distance `r` of the node's box: Σ_j ((|u_j·q| − h_j)⁺)² ≤ r²,
/// q = p − c, the three axes at once.
#[inline(always)]
fn near_node(n: &PackedNode, p: Vec3A, r: f32) -> bool {
    let s = n.project(p - n.centre());
    let e = (s.abs() - n.half()).max(Vec3A::ZERO);
    let e2 = e * e;
    e2.x + e2.y + e2.z <= r * r
}

/// An oriented box as the ray tests read it: centre, unit axes, half-extents.
#[derive(Clone, Copy, Debug)]
struct Box3 {
    centre: Vec3,
    axes: [Vec3; 3],
    half: Vec3,
}

impl From<Obb> for Box3 {
    fn from(b: Obb) -> Box3 {
        Box3 {
            centre: b.centre,
            axes: b.axes,
            half: b.half,
        }
    }
}

/// One instance: its model, the world → model map and its root box in world space.
#[derive(Clone, Debug)]
struct Placed {
    model: u32,
    /// R⁻¹.
    inverse_rotation: Quat,
    /// 1 / s.
    inverse_scale: f32,
    /// t.
    translation: Vec3,
    /// The root's box in world space.
    root_box: Box3,
    /// Its diagonal.
    root_diam: f32,
}

impl Placed {
    #[inline]
    fn to_model(&self, p: Vec3) -> Vec3 {
        self.inverse_rotation * (p - self.translation) * self.inverse_scale
    }
}

/// Multiresolution visibility over the face cluster hierarchies of a scene (module
/// documentation above). Deterministic and `Sync`; a query allocates nothing unless a
/// cluster tree is deeper than 64 levels.
#[derive(Clone, Debug)]
pub struct MultiresVisibility {
    models: Vec<ModelTree>,
    instances: Vec<Placed>,
    kappa: f32,
    spacing: NodeSpacing,
    /// The scene's absolute guard (see [`super::ExactVisibility::origin_guard`]).
    guard: f32,
}

/// The excluded key ranges of one instance, at most two.
#[derive(Clone, Copy)]
struct Ranges {
    items: [(u32, u32); 2],
    len: usize,
}

impl Ranges {
    fn of(exclude: &Exclusion, instance: u32) -> Ranges {
        let mut r = Ranges {
            items: [(0, 0); 2],
            len: 0,
        };
        for item in exclude.items() {
            if item.instance == instance && item.keys.start < item.keys.end && r.len < 2 {
                r.items[r.len] = (item.keys.start, item.keys.end);
                r.len += 1;
            }
        }
        r
    }
    #[inline]
    fn contains_key(&self, k: u32) -> bool {
        self.items[..self.len].iter().any(|&(s, e)| k >= s && k < e)
    }
    /// Every key of [lo, hi] lies in one range.
    #[inline]
    fn covers(&self, [lo, hi]: [u32; 2]) -> bool {
        self.items[..self.len]
            .iter()
            .any(|&(s, e)| lo >= s && hi < e)
    }
    /// Some key of [lo, hi] may lie in a range.
    #[inline]
    fn meets(&self, [lo, hi]: [u32; 2]) -> bool {
        self.items[..self.len]
            .iter()
            .any(|&(s, e)| lo < e && hi >= s)
    }
}

/// True when the ray o + t d, t in [t0, t1], meets the box grown by `grow` (slabs along the
/// box axes; a ray parallel to a slab is inside it or misses).
#[inline]
fn ray_obb(b: &Box3, o: Vec3, d: Vec3, t0: f32, t1: f32, grow: f32) -> bool {
    let p = o - b.centre;
    let (mut lo, mut hi) = (t0, t1);
    for k in 0..3 {
        let a = b.axes[k];
        let (ok, dk, h) = (p.dot(a), d.dot(a), b.half[k] + grow);
        if dk == 0.0 {
            if ok.abs() > h {
                return false;
            }
            continue;
        }
        let inv = 1.0 / dk;
        let (ta, tb) = ((-h - ok) * inv, (h - ok) * inv);
        lo = lo.max(ta.min(tb));
        hi = hi.min(ta.max(tb));
        // f32::max and min drop a NaN operand, so lo and hi stay numbers.
        if lo > hi {
            return false;
        }
    }
    true
}

impl MultiresVisibility {
    /// Builds the structure from the scene and one hierarchy per model
    /// ([`crate::cluster::build_scene`]), with shadow-size factor `kappa` (κ ≥ 0; `docs/MATH.md`
    /// default 1) and the default [`NodeSpacing`]. `face_keys` as in
    /// [`ExactVisibility::build`](super::ExactVisibility::build) (`None`: key = mesh face
    /// index).
    ///
    /// Errors: a hierarchy count or triangle count that does not match the scene's models;
    /// face keys of the wrong shape; κ negative or not finite.
    pub fn new(
        scene: &Scene,
        hierarchies: Vec<ClusterHierarchy>,
        face_keys: Option<&[Vec<u32>]>,
        kappa: f32,
    ) -> Result<MultiresVisibility> {
        if !(kappa.is_finite() && kappa >= 0.0) {
            return Err(Error::Option(format!(
                "kappa = {kappa} must be finite and ≥ 0"
            )));
        }
        check_face_keys(scene, face_keys)?;
        if hierarchies.len() != scene.models.len() {
            return Err(Error::Option(format!(
                "{} cluster hierarchies for {} models",
                hierarchies.len(),
                scene.models.len()
            )));
        }
        let mut models = Vec::with_capacity(hierarchies.len());
        for (m, hierarchy) in hierarchies.into_iter().enumerate() {
            let tris = scene.models[m].mesh.triangle_count();
            if hierarchy.triangle_count() != tris {
                return Err(Error::Option(format!(
                    "the hierarchy of model {m} has {} triangles, the mesh {tris}",
                    hierarchy.triangle_count()
                )));
            }
            let key_of_pos: Vec<u32> = match face_keys {
                Some(k) => hierarchy
                    .faces()
                    .iter()
                    .map(|&f| k[m][f as usize])
                    .collect(),
                None => hierarchy.faces().to_vec(),
            };
            let nodes = key_spans(&hierarchy, &key_of_pos)
                .into_iter()
                .enumerate()
                .map(|(id, span)| {
                    let id = ClusterId(id as u32);
                    // Internal clusters have two children.
                    let children = hierarchy.children(id).map_or([0, 0], |c| c.map(|c| c.0));
                    PackedNode::new(&hierarchy.obb(id), children, span)
                })
                .collect();
            let stops = (0..hierarchy.internal_count() as u32)
                .map(|id| StopData::new(&hierarchy, ClusterId(id)))
                .collect();
            models.push(ModelTree {
                hierarchy,
                key_of_pos,
                nodes,
                stops,
            });
        }
        let instances = scene
            .instances
            .iter()
            .map(|inst| {
                let h = &models[inst.model as usize].hierarchy;
                let t = inst.transform;
                let root_box = h.obb(h.root()).transformed(&t);
                Placed {
                    model: inst.model,
                    inverse_rotation: t.rotation().inverse(),
                    inverse_scale: 1.0 / t.scale(),
                    translation: t.translation(),
                    root_box: root_box.into(),
                    root_diam: 2.0 * root_box.half.length(),
                }
            })
            .collect();
        Ok(MultiresVisibility {
            models,
            instances,
            kappa,
            spacing: NodeSpacing::default(),
            guard: scene_guard(scene),
        })
    }

    /// The same structure with another receiver node spacing rule.
    pub fn with_spacing(mut self, spacing: NodeSpacing) -> MultiresVisibility {
        self.spacing = spacing;
        self
    }

    /// κ of the shadow-size rule.
    pub fn kappa(&self) -> f32 {
        self.kappa
    }

    /// The node spacing rule of [`Visibility::transmittance`].
    pub fn spacing(&self) -> NodeSpacing {
        self.spacing
    }

    /// The hierarchy of model `m`.
    pub fn hierarchy(&self, m: usize) -> Option<&ClusterHierarchy> {
        self.models.get(m).map(|t| &t.hierarchy)
    }

    /// Memory held, in bytes: the hierarchies' tables plus the key table, one packed record
    /// (box, diagonal, slack, children, key span: 96 bytes) and one stop record
    /// (projected-area summary, 52 bytes) per internal cluster.
    pub fn bytes(&self) -> usize {
        self.models
            .iter()
            .map(|t| {
                t.hierarchy.model_bytes()
                    + t.key_of_pos.len() * 4
                    + t.nodes.len() * std::mem::size_of::<PackedNode>()
                    + t.stops.len() * std::mem::size_of::<StopData>()
            })
            .sum::<usize>()
            + self.instances.len() * std::mem::size_of::<Placed>()
    }

    /// The two-sided opacity of a stop: clamp(max(Â(r̂), Â(−r̂)) / A_box(r̂), 0, 1) for the
    /// unit direction `dir` in model space (0 for a box seen exactly edge-on), in f64 from
    /// the hierarchy. Queries use the same formula in f32 from a packed copy of the
    /// summary; the two agree to f32 rounding (tested).
    pub fn opacity(hierarchy: &ClusterHierarchy, id: ClusterId, dir: Vec3) -> f32 {
        let w = dir.as_dvec3();
        let pa = hierarchy.projected(id);
        let a = pa.estimate(w).max(pa.estimate(-w));
        let b = hierarchy.obb(id).projected_area(w);
        let alpha = a / b;
        if alpha.is_finite() {
            alpha.clamp(0.0, 1.0) as f32
        } else {
            0.0
        }
    }

    /// τ(x, y) with an explicit receiver node spacing `spacing` (world units) in the
    /// shadow-size rule; x is the receiver end, y the emitter end.
    pub fn transmittance_with_spacing(
        &self,
        x: Vec3,
        y: Vec3,
        spacing: f32,
        exclude: &Exclusion,
        counters: &mut RayCounters,
    ) -> f32 {
        counters.rays += 1;
        let Some((d, t_min, t_max)) = open_segment(x, y, self.guard) else {
            return 1.0;
        };
        // The shadow-size rule as (diam · |x − y|)² < (κ h)² |c − y|² (no division, no root).
        let kh = self.kappa * spacing;
        let mut tau = 1.0f32;
        // One stack for all instances: a trace leaves it empty unless it returns τ = 0,
        // which ends the query.
        let mut stack = Stack::new();
        for (i, placed) in self.instances.iter().enumerate() {
            counters.node_tests += 1;
            let grow = box_slack(&placed.root_box, placed.root_diam, self.guard);
            if !ray_obb(&placed.root_box, x, d, t_min, t_max, grow) {
                continue;
            }
            let ranges = Ranges::of(exclude, i as u32);
            tau *= self.trace_instance(
                placed,
                x,
                y,
                (t_min, t_max),
                kh,
                ranges,
                &mut stack,
                counters,
            );
            if tau <= 0.0 {
                return 0.0;
            }
        }
        tau
    }

    /// The transmittance through one instance whose root box the segment crosses.
    #[allow(clippy::too_many_arguments)]
    fn trace_instance(
        &self,
        placed: &Placed,
        xw: Vec3,
        yw: Vec3,
        (t_min, t_max): (f32, f32),
        kh_world: f32,
        ranges: Ranges,
        stack: &mut Stack,
        counters: &mut RayCounters,
    ) -> f32 {
        let tree = &self.models[placed.model as usize];
        let h = &tree.hierarchy;
        let x = placed.to_model(xw);
        let y = placed.to_model(yw);
        let d = y - x;
        let len = d.length();
        if !(len > 0.0 && len.is_finite()) {
            return 1.0;
        }
        let dir = d / len;
        let kh = kh_world * placed.inverse_scale;
        let guard = self.guard * placed.inverse_scale;
        let verts = h.vertices();
        let mut tau = 1.0f32;
        let root = h.root();
        let internal = tree.nodes.len() as u32;
        let excludes = ranges.len > 0;
        let (xa, ya, da) = (Vec3A::from(x), Vec3A::from(y), Vec3A::from(d));
        let kh2 = kh * kh;
        stack.push(root.0, 0.0);
        while let Some((raw, _)) = stack.pop() {
            if raw >= internal {
                // A leaf: ids after the internal clusters, in face-position order.
                let pos = (raw - internal) as usize;
                if excludes && ranges.contains_key(tree.key_of_pos[pos]) {
                    continue;
                }
                counters.triangle_tests += 1;
                let [a, b, c] = h.triangles()[pos].map(|v| verts[v as usize]);
                if intersect(&[a, b - a, c - a], x, d, t_min, t_max).is_some() {
                    return 0.0;
                }
                continue;
            }
            let node = &tree.nodes[raw as usize];
            let meets = excludes && {
                let span = node.span();
                if ranges.covers(span) {
                    continue;
                }
                ranges.meets(span)
            };
            let diam = node.diam();
            let grow = node.slack() + guard;
            // The root box was tested in world space.
            if raw != root.0 {
                counters.node_tests += 1;
                if !ray_node(node, xa, da, t_min, t_max, grow) {
                    continue;
                }
            }
            if !meets
                && (diam * len).powi(2) < kh2 * (node.centre() - ya).length_squared()
                && !near_node(node, xa, diam + grow)
                && !near_node(node, ya, diam + grow)
            {
                tau *= 1.0 - tree.stops[raw as usize].opacity(&node.axes(), dir);
                if tau <= 0.0 {
                    return 0.0;
                }
                continue;
            }
            let [c0, c1] = node.children();
            // Start the children's cache misses now (both lines of each record): the
            // second child is popped after the first one's subtree, far from here in the
            // preorder table, and the first is the next record but not always in the cache.
            for c in [c0, c1] {
                if c < internal {
                    prefetch_node(&tree.nodes[c as usize]);
                }
            }
            stack.push(c1, 0.0);
            stack.push(c0, 0.0);
        }
        tau
    }
}

/// [k_min, k_max] of every internal cluster, by a post-order walk.
fn key_spans(h: &ClusterHierarchy, key_of_pos: &[u32]) -> Vec<[u32; 2]> {
    let mut span = vec![[u32::MAX, 0u32]; h.internal_count()];
    let of = |span: &[[u32; 2]], c: ClusterId| -> [u32; 2] {
        if h.is_leaf(c) {
            let k = key_of_pos[h.face_range(c).start];
            [k, k]
        } else {
            span[c.0 as usize]
        }
    };
    let mut stack = vec![(h.root(), false)];
    while let Some((id, done)) = stack.pop() {
        let Some([a, b]) = h.children(id) else {
            continue;
        };
        if done {
            let (sa, sb) = (of(&span, a), of(&span, b));
            span[id.0 as usize] = [sa[0].min(sb[0]), sa[1].max(sb[1])];
        } else {
            stack.push((id, true));
            stack.push((a, false));
            stack.push((b, false));
        }
    }
    span
}

impl Visibility for MultiresVisibility {
    /// τ = Π (1 − α) over the stops of the descent (module documentation), with the
    /// receiver node spacing of [`MultiresVisibility::spacing`]; x is the receiver end.
    fn transmittance(
        &self,
        x: Vec3,
        y: Vec3,
        exclude: &Exclusion,
        counters: &mut RayCounters,
    ) -> f32 {
        let spacing = match self.spacing {
            NodeSpacing::Relative(s) => s * (y - x).length(),
            NodeSpacing::Absolute(h) => h,
        };
        self.transmittance_with_spacing(x, y, spacing, exclude, counters)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cluster::ClusterWeights;
    use crate::error::Source;
    use crate::mesh::{Material, Mesh, MeshParts};
    use crate::reference::SplitMix64;

    /// The scalar near-box test the packed one replaced.
    fn near_box_scalar(b: &Box3, p: Vec3, r: f32) -> bool {
        let q = p - b.centre;
        let d2: f32 = (0..3)
            .map(|k| (q.dot(b.axes[k]).abs() - b.half[k]).max(0.0).powi(2))
            .sum();
        d2 <= r * r
    }

    #[test]
    fn packed_box_tests_match_the_scalar_ones_bitwise() {
        let mut r = SplitMix64::for_point(9, 1, 2);
        let mut f = || r.next_f64() as f32 - 0.5;
        let (mut cases, mut fallbacks) = (0, 0);
        for i in 0..4000 {
            // Rotated boxes, and axis-aligned ones with rays parallel to a slab (d·u = 0),
            // from a slab's face (the 0 · ∞ case of the packed test) and with subnormal d·u.
            let aligned = i % 2 == 1;
            let q = Quat::from_xyzw(f(), f(), f(), f()).normalize();
            let axes = if aligned {
                [Vec3::X, Vec3::Y, Vec3::Z]
            } else {
                [q * Vec3::X, q * Vec3::Y, q * Vec3::Z]
            };
            let obb = Obb {
                centre: Vec3::new(f(), f(), f()),
                axes,
                half: Vec3::new(f() + 0.5, f() + 0.5, f() + 0.5),
                mid_offset: 0.0,
            };
            let node = PackedNode::new(&obb, [1, 2], [3, 4]);
            let b = Box3::from(obb);
            let mut o = Vec3::new(2.0 * f(), 2.0 * f(), 2.0 * f());
            let mut d = Vec3::new(f(), f(), f());
            if aligned {
                let k = i % 3;
                d[k] = [0.0, -0.0, 1e-40][(i / 2) % 3];
                if i % 4 == 1 {
                    o[k] = obb.centre[k] - obb.half[k];
                }
            }
            let grow = if i % 8 < 4 { 0.0 } else { 1e-3 * f().abs() };
            for (t0, t1) in [(0.0, 1.0), (1e-6, 1.0 - 1e-6), (-1.0, 3.0)] {
                let (a, s) = (
                    ray_node(&node, o.into(), d.into(), t0, t1, grow),
                    ray_obb(&b, o, d, t0, t1, grow),
                );
                assert_eq!(a, s, "box {obb:?} o {o} d {d} t {t0}..{t1} grow {grow}");
                cases += usize::from(a);
            }
            let (oa, da) = (Vec3A::from(o), Vec3A::from(d));
            let ok = node.project(oa - node.centre());
            let h = node.half() + Vec3A::splat(grow);
            let inv = Vec3A::ONE / node.project(da);
            let nan = ((-h - ok) * inv).is_nan_mask() | ((h - ok) * inv).is_nan_mask();
            fallbacks += usize::from(nan.any());
            for rr in [0.0, 0.1, 0.5, 1.0] {
                assert_eq!(near_node(&node, o.into(), rr), near_box_scalar(&b, o, rr));
            }
            assert_eq!(node.children(), [1, 2]);
            assert_eq!(node.span(), [3, 4]);
            assert_eq!(node.slack(), box_slack(&b, 2.0 * obb.half.length(), 0.0));
        }
        assert!(cases > 1000 && cases < 11000, "{cases} hits");
        // The scalar fallback (a 0 · ∞ bound) was taken.
        assert!(fallbacks > 10, "{fallbacks} fallbacks");
    }

    #[test]
    fn packed_opacity_matches_the_hierarchys() {
        let mut r = SplitMix64::for_point(3, 0, 0);
        let mut f = || r.next_f64() as f32;
        let positions: Vec<Vec3> = (0..300).map(|_| Vec3::new(f(), f(), f())).collect();
        let triangles: Vec<[u32; 3]> = (0..100u32).map(|i| [3 * i, 3 * i + 1, 3 * i + 2]).collect();
        let parts = MeshParts {
            name: "soup".into(),
            triangle_materials: vec![0; triangles.len()],
            positions,
            triangles,
            materials: vec![Material::default_grey()],
            vertex_reflectance: None,
        };
        let mesh = Mesh::new(&Source("soup".into()), parts).unwrap();
        let h = ClusterHierarchy::build(&mesh, &ClusterWeights::default()).unwrap();
        let mut worst = 0.0f32;
        for id in 0..h.internal_count() as u32 {
            let id = ClusterId(id);
            let stop = StopData::new(&h, id);
            let axes = h.obb(id).axes;
            for _ in 0..20 {
                let w = Vec3::new(f() - 0.5, f() - 0.5, f() - 0.5).normalize();
                let d = (stop.opacity(&axes, w) - MultiresVisibility::opacity(&h, id, w)).abs();
                worst = worst.max(d);
            }
        }
        assert!(worst < 1e-5, "worst difference {worst}");
    }
}
