//! Exact visibility: ray–triangle tests over a binned-SAH BVH of every placed triangle of a
//! scene (instances applied), plus closest-hit ray queries and nearest-surface-point queries.

use super::bvh::{self, Node, PrimRef, point_box_distance2};
use super::wide::{self, Node4, hit_lanes, ray_box4};
use super::{Exclusion, RayCounters, Visibility};
use crate::error::{Error, Result};
use crate::mesh::Scene;
use glam::{DVec3, Vec3};
use std::cell::Cell;

/// A segment x → y is open by this fraction of its length at both ends, on top of the
/// floating-point guard of its end points (see [`ExactVisibility::origin_guard`]).
pub const SEGMENT_EPSILON: f32 = 1e-6;

/// Barycentric slack of the ray–triangle test: triangles are grown by this fraction of their
/// size so that a ray through a shared edge hits one of the two triangles (no leaks).
const BARY_SLACK: f32 = 1e-6;

/// Relative size of the absolute guard: 1e-7 of the scene's bounding-box diagonal.
const SCENE_GUARD: f32 = 1e-7;

/// A placed triangle in world space with its identity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorldTriangle {
    /// The instance index.
    pub instance: u32,
    /// The triangle's index in its model's mesh.
    pub face: u32,
    /// The caller's key (see [`ExactVisibility::build`]).
    pub key: u32,
    /// The corners, counter-clockwise seen from the front.
    pub corners: [Vec3; 3],
}

/// The first triangle a ray meets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// The instance index.
    pub instance: u32,
    /// The triangle's index in its model's mesh.
    pub face: u32,
    /// The ray parameter: the hit point is origin + t · direction.
    pub t: f32,
    /// Barycentric coordinates (w0, w1, w2) of the hit point on the triangle's corners,
    /// clamped to [0, 1] and summing to 1.
    pub barycentrics: [f32; 3],
    /// True when the ray arrives at the front face (direction · front normal < 0).
    pub front: bool,
}

/// The nearest surface point of a query point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NearestPoint {
    /// The instance index.
    pub instance: u32,
    /// The triangle's index in its model's mesh.
    pub face: u32,
    /// The nearest point.
    pub point: Vec3,
    /// Its barycentric coordinates on the triangle's corners.
    pub barycentrics: [f32; 3],
    /// Its distance from the query point.
    pub distance: f64,
}

/// Exact visibility over a BVH of all placed triangles (`docs/MATH.md` "Visibility": the
/// reference mode). Triangles are stored in world space (f32: corner v0 and edges
/// e1 = v1 − v0, e2 = v2 − v0) in BVH leaf order.
#[derive(Clone, Debug)]
pub struct ExactVisibility {
    /// The binary tree (nearest-point queries).
    nodes: Vec<Node>,
    /// The same tree collapsed 4-wide (ray queries).
    wide: Vec<Node4>,
    /// [v0, e1, e2] per triangle in leaf order.
    tris: Vec<[Vec3; 3]>,
    /// (instance, face, key) per triangle in leaf order.
    meta: Vec<[u32; 3]>,
    /// First global index of each instance's triangles (instances in scene order).
    instance_base: Vec<u32>,
    /// Leaf-order slot of each global triangle index.
    slot_of: Vec<u32>,
    /// Absolute guard length: [`SCENE_GUARD`] × the scene's diagonal.
    guard: f32,
    /// The maximum node depth (for statistics).
    depth: usize,
}

/// A LIFO stack of (node index, entry distance) held inline, spilling to the heap only for deep trees.
pub(super) struct Stack {
    inline: [(u32, f32); 64],
    len: usize,
    spill: Vec<(u32, f32)>,
}

impl Stack {
    pub(super) fn new() -> Stack {
        Stack {
            inline: [(0, 0.0); 64],
            len: 0,
            spill: Vec::new(),
        }
    }
    #[inline]
    pub(super) fn push(&mut self, node: u32, t: f32) {
        let x = (node, t);
        if self.len < self.inline.len() {
            self.inline[self.len] = x;
            self.len += 1;
        } else {
            self.spill.push(x);
        }
    }
    #[inline]
    pub(super) fn pop(&mut self) -> Option<(u32, f32)> {
        if let Some(x) = self.spill.pop() {
            Some(x)
        } else if self.len > 0 {
            self.len -= 1;
            Some(self.inline[self.len])
        } else {
            None
        }
    }
}

/// The Möller–Trumbore ray–triangle test: (t, w1, w2) when the ray o + t d meets the
/// triangle [v0, e1, e2] with t in (t_min, t_max), barycentrics grown by [`BARY_SLACK`].
#[inline]
pub(super) fn intersect(
    tri: &[Vec3; 3],
    o: Vec3,
    d: Vec3,
    t_min: f32,
    t_max: f32,
) -> Option<(f32, f32, f32)> {
    let [v0, e1, e2] = *tri;
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - v0;
    let u = s.dot(p) * inv;
    if !(-BARY_SLACK..=1.0 + BARY_SLACK).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    if !(v >= -BARY_SLACK && u + v <= 1.0 + BARY_SLACK) {
        return None;
    }
    let t = e2.dot(q) * inv;
    if t > t_min && t < t_max {
        Some((t, u, v))
    } else {
        None
    }
}

/// The closest point of triangle (a, b, c) to p, with its barycentrics (Ericson, "Real-Time
/// Collision Detection" §5.1.5), in f64.
pub(crate) fn closest_point_on_triangle(
    p: DVec3,
    a: DVec3,
    b: DVec3,
    c: DVec3,
) -> (DVec3, [f64; 3]) {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, [1.0, 0.0, 0.0]);
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (b, [0.0, 1.0, 0.0]);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (a + v * ab, [1.0 - v, v, 0.0]);
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (c, [0.0, 0.0, 1.0]);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (a + w * ac, [1.0 - w, 0.0, w]);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + w * (c - b), [0.0, 1.0 - w, w]);
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    (a + ab * v + ac * w, [1.0 - v - w, v, w])
}

/// Relative push of a start point from a vertex (or a probe's surface point) towards the
/// face's centroid ([`ExactVisibility::into_face`]).
pub const INTO_FACE: f32 = 1e-3;

/// Two distances count as a tie for [`ExactVisibility::nearest_point`] when the larger is
/// within this slack of the smaller: d ≤ d_min (1 + 1e-6) + 1e-7 · scene diagonal.
pub fn nearest_tie_slack(d_min: f64, guard: f64) -> f64 {
    d_min * (1.0 + 1e-6) + guard
}

impl ExactVisibility {
    /// Builds the BVH over every placed triangle of `scene` (each instance's transform
    /// applied). Triangle f of an instance of model m gets the key `face_keys[m][f]` (the
    /// solver passes the face cluster tables' depth-first face order, so that a cluster's
    /// faces are one key range of an [`Exclusion`]); without `face_keys` the key is f.
    ///
    /// Errors: `face_keys` with the wrong number of models or of faces; more than 2³² − 1
    /// triangles. An empty scene gives a structure that blocks nothing.
    pub fn build(scene: &Scene, face_keys: Option<&[Vec<u32>]>) -> Result<ExactVisibility> {
        check_face_keys(scene, face_keys)?;
        let total = scene.triangle_count();
        if total >= u32::MAX as usize {
            return Err(Error::Option(format!(
                "{total} triangles: exact visibility holds at most 2^32 - 2"
            )));
        }
        let mut corners = Vec::with_capacity(total);
        let mut meta = Vec::with_capacity(total);
        let mut instance_base = Vec::with_capacity(scene.instances.len());
        for (i, inst) in scene.instances.iter().enumerate() {
            instance_base.push(corners.len() as u32);
            let mesh = &scene.model_of(inst).mesh;
            let keys = face_keys.map(|k| &k[inst.model as usize]);
            for f in 0..mesh.triangle_count() {
                let c = mesh.corners(f).map(|p| inst.transform.point(p));
                corners.push(c);
                let key = keys.map_or(f as u32, |k| k[f]);
                meta.push([i as u32, f as u32, key]);
            }
        }
        Ok(Self::assemble(
            corners,
            meta,
            instance_base,
            scene_guard(scene),
        ))
    }

    /// Exact visibility over loose triangles (model space, say): triangle i is face i of
    /// instance 0 with key i, the guard 10⁻⁷ of their bounding box's diagonal.
    ///
    /// Errors: more than 2³² − 2 triangles.
    pub fn from_triangles(triangles: &[[Vec3; 3]]) -> Result<ExactVisibility> {
        if triangles.len() >= u32::MAX as usize {
            return Err(Error::Option(format!(
                "{} triangles: exact visibility holds at most 2^32 - 2",
                triangles.len()
            )));
        }
        let (lo, hi) = triangles.iter().flatten().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), p| (lo.min(*p), hi.max(*p)),
        );
        let diag = (hi - lo).length();
        let guard = if diag.is_finite() {
            SCENE_GUARD * diag
        } else {
            0.0
        };
        let meta = (0..triangles.len() as u32).map(|i| [0, i, i]).collect();
        Ok(Self::assemble(triangles.to_vec(), meta, vec![0], guard))
    }

    /// The structure over placed `corners` with their (instance, face, key) `meta`.
    fn assemble(
        corners: Vec<[Vec3; 3]>,
        meta: Vec<[u32; 3]>,
        instance_base: Vec<u32>,
        guard: f32,
    ) -> ExactVisibility {
        if corners.is_empty() {
            return ExactVisibility {
                nodes: Vec::new(),
                wide: Vec::new(),
                tris: Vec::new(),
                meta: Vec::new(),
                instance_base,
                slot_of: Vec::new(),
                guard,
                depth: 0,
            };
        }
        let prims: Vec<PrimRef> = corners
            .iter()
            .enumerate()
            .map(|(i, c)| {
                PrimRef::new(i as u32, c[0].min(c[1]).min(c[2]), c[0].max(c[1]).max(c[2]))
            })
            .collect();
        let (nodes, order) = bvh::build(prims);
        let mut slot_of = vec![0u32; order.len()];
        for (slot, &g) in order.iter().enumerate() {
            slot_of[g as usize] = slot as u32;
        }
        let tris = order
            .iter()
            .map(|&g| {
                let [a, b, c] = corners[g as usize];
                [a, b - a, c - a]
            })
            .collect();
        let meta = order.iter().map(|&g| meta[g as usize]).collect();
        let depth = tree_depth(&nodes);
        let wide = wide::collapse(&nodes);
        ExactVisibility {
            nodes,
            wide,
            tris,
            meta,
            instance_base,
            slot_of,
            guard,
            depth,
        }
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.tris.len()
    }

    /// Number of BVH nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// The deepest leaf's depth (root = 0).
    pub fn depth(&self) -> usize {
        self.depth
    }

    /// Memory held by the structure, in bytes.
    pub fn bytes(&self) -> usize {
        self.nodes.len() * std::mem::size_of::<Node>()
            + self.wide.len() * std::mem::size_of::<Node4>()
            + self.tris.len() * (std::mem::size_of::<[Vec3; 3]>() + 12 + 4)
    }

    /// The global index (instances in scene order, then faces) of a triangle, or `None` when
    /// out of range.
    pub fn global_index(&self, instance: u32, face: u32) -> Option<usize> {
        let base = *self.instance_base.get(instance as usize)? as usize;
        let end = self
            .instance_base
            .get(instance as usize + 1)
            .map_or(self.tris.len(), |&e| e as usize);
        let g = base + face as usize;
        (g < end).then_some(g)
    }

    /// The placed triangle with the given global index (see [`ExactVisibility::global_index`]).
    pub fn triangle(&self, global: usize) -> Option<WorldTriangle> {
        let slot = *self.slot_of.get(global)? as usize;
        Some(self.slot_triangle(slot))
    }

    fn slot_triangle(&self, slot: usize) -> WorldTriangle {
        let [v0, e1, e2] = self.tris[slot];
        let [instance, face, key] = self.meta[slot];
        WorldTriangle {
            instance,
            face,
            key,
            corners: [v0, v0 + e1, v0 + e2],
        }
    }

    /// The absolute floating-point guard for rays leaving `origin`: hits closer than
    /// 4 ε_f32 ‖origin‖_∞ + 1e-7 × the scene diagonal are rounding noise and ignored.
    pub fn origin_guard(&self, origin: Vec3) -> f32 {
        origin_guard(origin, self.guard)
    }

    /// The point `p` of triangle `global` moved a relative [`INTO_FACE`] towards the
    /// triangle's centroid (at least 10 floating-point guards, at most half-way): where a
    /// sample at a vertex starts, so that it belongs to one face. None for an unknown index.
    pub fn into_face(&self, p: Vec3, global: usize) -> Option<Vec3> {
        let t = self.triangle(global)?;
        let c = (t.corners[0] + t.corners[1] + t.corners[2]) / 3.0;
        let d = c - p;
        let len = d.length();
        let guard = self.origin_guard(p);
        let k = if len > 0.0 {
            INTO_FACE.max(10.0 * guard / len).min(0.5)
        } else {
            0.0
        };
        Some(p + k * d)
    }

    /// A ray origin for leaving a surface point `p` with unit front normal `n`: p moved along
    /// ±n (the side `n` points to) by 8 ε_f32 ‖p‖_∞ plus the scene guard, beyond the
    /// rounding of p, so that rays from it into the front hemisphere never meet p's own
    /// triangle however grazing (relative: the same at 1 mm and 10 km).
    pub fn offset_origin(&self, p: Vec3, n: Vec3) -> Vec3 {
        p + n * (8.0 * f32::EPSILON * p.abs().max_element() + self.guard)
    }

    /// The first triangle met by the ray origin + t · `dir`, t in (t_min, t_max), where
    /// t_min = [`ExactVisibility::origin_guard`] / ‖dir‖; triangles named by `exclude` are
    /// skipped. `dir` need not be unit; a zero or non-finite ray hits nothing.
    pub fn closest_hit(
        &self,
        origin: Vec3,
        dir: Vec3,
        t_max: f32,
        exclude: &Exclusion,
        counters: &mut RayCounters,
    ) -> Option<Hit> {
        counters.rays += 1;
        let len = dir.length();
        if self.nodes.is_empty() || !(len > 0.0 && len.is_finite()) || !origin.is_finite() {
            return None;
        }
        let t_min = self.origin_guard(origin) / len;
        let inv = dir.recip().to_array();
        let o = origin.to_array();
        let mut best: Option<(f32, usize, f32, f32)> = None;
        let mut t_far = t_max;
        let mut stack = Stack::new();
        stack.push(0, t_min);
        while let Some((ni, t_enter)) = stack.pop() {
            // A box entered beyond the closest hit so far cannot hold a closer one.
            if t_enter > t_far {
                continue;
            }
            let node = &self.wide[ni as usize];
            counters.node_tests += 4;
            let (lanes, k) = hit_lanes(&ray_box4(node, o, inv, t_min, t_far));
            // Leaves first, nearest first (they shorten t_far); then the inner children,
            // pushed farthest first so the nearest is visited next.
            for &(lane, t) in &lanes[..k] {
                if node.count[lane] == 0 || t > t_far {
                    continue;
                }
                let start = node.child[lane] as usize;
                for slot in start..start + node.count[lane] as usize {
                    let [inst, _, key] = self.meta[slot];
                    if exclude.excludes(inst, key) {
                        continue;
                    }
                    counters.triangle_tests += 1;
                    if let Some((t, u, v)) = intersect(&self.tris[slot], origin, dir, t_min, t_far)
                    {
                        t_far = t;
                        best = Some((t, slot, u, v));
                    }
                }
            }
            for &(lane, t) in lanes[..k].iter().rev() {
                if node.count[lane] == 0 && t <= t_far {
                    stack.push(node.child[lane], t);
                }
            }
        }
        best.map(|(t, slot, u, v)| {
            let [inst, face, _] = self.meta[slot];
            let (u, v) = (u.clamp(0.0, 1.0), v.clamp(0.0, 1.0));
            let s = u + v;
            let (u, v) = if s > 1.0 { (u / s, v / s) } else { (u, v) };
            let [_, e1, e2] = self.tris[slot];
            Hit {
                instance: inst,
                face,
                t,
                barycentrics: [1.0 - u - v, u, v],
                front: dir.dot(e1.cross(e2)) < 0.0,
            }
        })
    }

    /// True when some triangle not named by `exclude` crosses the open segment x → y
    /// (any-hit: stops at the first). The segment is shortened at both ends by
    /// [`SEGMENT_EPSILON`] of its length and by the floating-point guards of its ends.
    pub fn occluded(
        &self,
        x: Vec3,
        y: Vec3,
        exclude: &Exclusion,
        counters: &mut RayCounters,
    ) -> bool {
        counters.rays += 1;
        if self.nodes.is_empty() {
            return false;
        }
        let Some((d, t_min, t_max)) = open_segment(x, y, self.guard) else {
            return false;
        };
        let inv = d.recip().to_array();
        let xo = x.to_array();
        let mut stack = Stack::new();
        stack.push(0, 0.0);
        while let Some((ni, _)) = stack.pop() {
            let node = &self.wide[ni as usize];
            counters.node_tests += 4;
            let enter = ray_box4(node, xo, inv, t_min, t_max);
            for (lane, &t) in enter.iter().enumerate() {
                if t == f32::INFINITY {
                    continue;
                }
                if node.count[lane] == 0 {
                    stack.push(node.child[lane], 0.0);
                    continue;
                }
                let start = node.child[lane] as usize;
                for slot in start..start + node.count[lane] as usize {
                    let [inst, _, key] = self.meta[slot];
                    if exclude.excludes(inst, key) {
                        continue;
                    }
                    counters.triangle_tests += 1;
                    if intersect(&self.tris[slot], x, d, t_min, t_max).is_some() {
                        return true;
                    }
                }
            }
        }
        false
    }

    /// The nearest surface point of `p`: the closest point over all triangles; among
    /// triangles within [`nearest_tie_slack`] of the smallest distance, the lowest
    /// (instance, triangle) index wins (`docs/CLI.md` `--probes`). `None` for an empty scene or
    /// a non-finite `p`.
    pub fn nearest_point(&self, p: Vec3, counters: &mut RayCounters) -> Option<NearestPoint> {
        if self.nodes.is_empty() || !p.is_finite() {
            return None;
        }
        let pd = p.as_dvec3();
        // Pass 1: the smallest distance.
        let best = Cell::new(f64::INFINITY);
        self.visit_near(p, &best, counters, &mut |slot| {
            let c = self.slot_triangle(slot).corners.map(Vec3::as_dvec3);
            let d = (closest_point_on_triangle(pd, c[0], c[1], c[2]).0 - pd).length();
            if d < best.get() {
                best.set(d);
            }
        });
        // Pass 2: the lowest (instance, face) within the tie slack.
        let limit = nearest_tie_slack(best.get(), f64::from(self.guard));
        let mut pick: Option<(u32, u32, DVec3, [f64; 3], f64)> = None;
        self.visit_near(p, &Cell::new(limit), counters, &mut |slot| {
            let t = self.slot_triangle(slot);
            let c = t.corners.map(Vec3::as_dvec3);
            let (q, bary) = closest_point_on_triangle(pd, c[0], c[1], c[2]);
            let d = (q - pd).length();
            if d <= limit && pick.is_none_or(|(i, f, ..)| (t.instance, t.face) < (i, f)) {
                pick = Some((t.instance, t.face, q, bary, d));
            }
        });
        pick.map(|(instance, face, q, bary, distance)| NearestPoint {
            instance,
            face,
            point: q.as_vec3(),
            barycentrics: bary.map(|b| b as f32),
            distance,
        })
    }

    /// Visits every leaf triangle whose box lies within `radius` of p (boxes pruned with a
    /// small relative slack so that rounding never prunes the answer).
    fn visit_near(
        &self,
        p: Vec3,
        radius: &Cell<f64>,
        counters: &mut RayCounters,
        visit: &mut dyn FnMut(usize),
    ) {
        counters.rays += 1;
        let mut stack = Stack::new();
        stack.push(0, 0.0);
        while let Some((ni, _)) = stack.pop() {
            let node = &self.nodes[ni as usize];
            counters.node_tests += 1;
            let r = radius.get();
            let d2 = f64::from(point_box_distance2(node, p));
            if d2 > r * r * (1.0 + 1e-5) + f64::from(self.guard).powi(2) {
                continue;
            }
            if node.count > 0 {
                let start = node.index as usize;
                for slot in start..start + node.count as usize {
                    counters.triangle_tests += 1;
                    visit(slot);
                }
            } else {
                // Nearer child last, so it is visited first.
                let (l, r) = (ni + 1, node.index);
                let dl = point_box_distance2(&self.nodes[l as usize], p);
                let dr = point_box_distance2(&self.nodes[r as usize], p);
                if dl <= dr {
                    stack.push(r, dr);
                    stack.push(l, dl);
                } else {
                    stack.push(l, dl);
                    stack.push(r, dr);
                }
            }
        }
    }
}

/// The absolute guard of a scene: [`SCENE_GUARD`] × its bounding-box diagonal (0 when the
/// diagonal is not finite, as for an empty scene).
pub(super) fn scene_guard(scene: &Scene) -> f32 {
    let diag = scene.bounds().diagonal();
    if diag.is_finite() {
        SCENE_GUARD * diag
    } else {
        0.0
    }
}

/// 4 ε_f32 ‖origin‖_∞ + `guard`: hits closer than this to `origin` are rounding noise.
#[inline]
pub(super) fn origin_guard(origin: Vec3, guard: f32) -> f32 {
    4.0 * f32::EPSILON * origin.abs().max_element() + guard
}

/// The segment x + t d, d = y − x, that a query tests, as (d, t_min, t_max): the open range
/// shortened at both ends by [`SEGMENT_EPSILON`] and by the guards of the end points;
/// `None` for a zero or non-finite segment or when nothing is left.
#[inline]
pub(super) fn open_segment(x: Vec3, y: Vec3, guard: f32) -> Option<(Vec3, f32, f32)> {
    let d = y - x;
    let len = d.length();
    if !(len > 0.0 && len.is_finite()) {
        return None;
    }
    let t_min = SEGMENT_EPSILON.max(origin_guard(x, guard) / len);
    let t_max = 1.0 - SEGMENT_EPSILON.max(origin_guard(y, guard) / len);
    (t_min < t_max).then_some((d, t_min, t_max))
}

/// Checks per-model face keys (see [`ExactVisibility::build`]): one table per model, one
/// key per triangle.
pub(super) fn check_face_keys(scene: &Scene, face_keys: Option<&[Vec<u32>]>) -> Result<()> {
    if let Some(keys) = face_keys {
        if keys.len() != scene.models.len() {
            return Err(Error::Option(format!(
                "face keys for {} models, but the scene has {}",
                keys.len(),
                scene.models.len()
            )));
        }
        for (m, (k, model)) in keys.iter().zip(&scene.models).enumerate() {
            if k.len() != model.mesh.triangle_count() {
                return Err(Error::Option(format!(
                    "face keys of model {m}: {} keys for {} triangles",
                    k.len(),
                    model.mesh.triangle_count()
                )));
            }
        }
    }
    Ok(())
}

fn tree_depth(nodes: &[Node]) -> usize {
    let mut max = 0;
    let mut stack = vec![(0usize, 0usize)];
    while let Some((i, d)) = stack.pop() {
        max = max.max(d);
        if nodes[i].count == 0 {
            stack.push((i + 1, d + 1));
            stack.push((nodes[i].index as usize, d + 1));
        }
    }
    max
}

impl Visibility for ExactVisibility {
    /// 0 when a triangle not in `exclude` crosses the open segment, else 1.
    fn transmittance(
        &self,
        x: Vec3,
        y: Vec3,
        exclude: &Exclusion,
        counters: &mut RayCounters,
    ) -> f32 {
        if self.occluded(x, y, exclude, counters) {
            0.0
        } else {
            1.0
        }
    }
}
