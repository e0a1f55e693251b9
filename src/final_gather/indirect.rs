//! The indirect light gathered from the map: a cosine-distributed ray about the receiver
//! normal reads the reflected radiosity ρ(y) max(0, n_y·E(y)) the irradiance map holds
//! where it lands (emitted light is the direct part's), so one sample of the indirect
//! irradiance is π L = that radiosity. The path continues instead — ρ(y) times one
//! light-sampled direct estimate and one more bounce at y — for the first
//! `GatherOptions::bounces` − 1 bounces, and for a ray shorter than the map's leaf at y
//! (contacts, corners: where a leaf averages light the point does not see), up to
//! [`MAX_SHORT_BOUNCES`] more (`docs/MATH.md` "Final gather").

use super::direct::EmitterTriangle;
use super::start::Start;
use crate::mesh::Scene;
use crate::sampling::{
    SplitMix64, cosine_direction, stratified_cosine_direction, uniform_on_triangle,
};
use crate::solution::IrradianceMap;
use crate::visibility::{ExactVisibility, RayCounters};
use glam::Vec3;
use std::f64::consts::PI;

/// Most bounces continued past the map for short rays.
pub const MAX_SHORT_BOUNCES: u32 = 3;

/// What one indirect sample reads.
pub(crate) struct Bounce<'a> {
    pub(crate) scene: &'a Scene,
    pub(crate) map: &'a IrradianceMap,
    pub(crate) vis: &'a ExactVisibility,
    /// Unit world normal per global triangle.
    pub(crate) normals: &'a [Vec3],
    pub(crate) emitters: &'a [EmitterTriangle],
    /// Cumulative emitted power fractions of `emitters`.
    pub(crate) emitter_cdf: &'a [f64],
    /// Bounces traced before the map is read (`GatherOptions::bounces`).
    pub(crate) bounces: u32,
}

impl Bounce<'_> {
    /// Sample `k` of a round of `count` stratified samples of the indirect irradiance at
    /// `s` (W/m² per channel), the distance its ray went (infinite for a miss) and its
    /// direction.
    pub(crate) fn sample(
        &self,
        s: &Start,
        (k, count): (u64, u64),
        rng: &mut SplitMix64,
        rc: &mut RayCounters,
    ) -> ([f64; 3], f64, Vec3) {
        let dir = stratified_cosine_direction(s.receiver_normal, k, count, rng);
        let (x, t) = self.along(s, dir, 0, rng, rc);
        (x, t, dir)
    }

    /// The radiosity seen along one cosine-distributed ray from `s`: at depth 0 the
    /// reflected part only (the emitted part is the direct part's); deeper, the emitted
    /// part too, weighted against the light sample taken at `s` (multiple importance
    /// sampling, the power heuristic: near an emitter's edge a light sample alone would
    /// hardly ever find the strong light close by).
    fn bounce(
        &self,
        s: &Start,
        depth: u32,
        rng: &mut SplitMix64,
        rc: &mut RayCounters,
    ) -> [f64; 3] {
        let dir = cosine_direction(s.receiver_normal, rng);
        self.along(s, dir, depth, rng, rc).0
    }

    /// [`Bounce::bounce`] along the cosine-distributed direction `dir`, and the distance to
    /// what the ray met (infinite for a miss).
    fn along(
        &self,
        s: &Start,
        dir: Vec3,
        depth: u32,
        rng: &mut SplitMix64,
        rc: &mut RayCounters,
    ) -> ([f64; 3], f64) {
        let miss = ([0.0; 3], f64::INFINITY);
        let cos_r = f64::from(s.receiver_normal.dot(dir));
        if !(s.face_normal.dot(dir) > 0.0 && cos_r > 0.0) {
            return miss;
        }
        let excl = s.own();
        let Some(hit) = self.vis.closest_hit(s.x, dir, f32::INFINITY, &excl, rc) else {
            return miss;
        };
        let dist = f64::from(hit.t);
        if !hit.front {
            return ([0.0; 3], dist);
        }
        let Some(g) = self.vis.global_index(hit.instance, hit.face) else {
            return ([0.0; 3], dist);
        };
        let Some(t) = self.vis.triangle(g) else {
            return ([0.0; 3], dist);
        };
        let n = self.normals[g];
        let mut out = [0.0; 3];
        if depth > 0
            && let Some(i) = self.emitter_index(hit.instance, hit.face)
        {
            let e = &self.emitters[i];
            let cos_y = -f64::from(n.dot(dir));
            let r2 = f64::from(hit.t) * f64::from(hit.t);
            let pdf_c = cos_r / PI;
            let w = if cos_y > 0.0 {
                let pdf_l = self.pick_probability(i) * r2 / (e.area * cos_y);
                pdf_c * pdf_c / (pdf_c * pdf_c + pdf_l * pdf_l)
            } else {
                1.0
            };
            out = e.emittance.map(|v| w * v);
        }
        let [w0, w1, w2] = hit.barycentrics;
        let y = w0 * t.corners[0] + w1 * t.corners[1] + w2 * t.corners[2];
        let inst = &self.scene.instances[hit.instance as usize];
        let rho =
            self.scene
                .reflectance_at(inst, hit.face as usize, [f64::from(w1), f64::from(w2)]);
        if rho.0.iter().all(|&r| r <= 0.0) {
            return (out, dist);
        }
        let leaf = self.map.leaf_at(hit.instance, hit.face, y.as_dvec3());
        let short = depth + 1 < self.bounces
            || depth < MAX_SHORT_BOUNCES
                && leaf.is_some_and(|(leaf, _)| {
                    f64::from(hit.t) < self.map.elements()[leaf as usize].area.sqrt()
                });
        let irr = if short {
            // Off the surface, beyond the rounding of y.
            let at = Start {
                x: self.vis.offset_origin(y, n),
                face_normal: n,
                receiver_normal: n,
                instance: hit.instance,
                face: hit.face,
            };
            let d = self.light_sample(&at, rng, rc);
            let b = self.bounce(&at, depth + 1, rng, rc);
            [0, 1, 2].map(|c| d[c] + b[c])
        } else {
            leaf.map_or([0.0; 3], |(leaf, p)| {
                self.map.irradiance_in_leaf(leaf, p, n).0.map(f64::from)
            })
        };
        for c in 0..3 {
            out[c] += f64::from(rho.0[c]) * irr[c];
        }
        (out, dist)
    }

    /// The index in `emitters` of triangle (instance, face), if it emits.
    fn emitter_index(&self, instance: u32, face: u32) -> Option<usize> {
        self.emitters
            .binary_search_by(|e| (e.instance, e.face).cmp(&(instance, face)))
            .ok()
    }

    /// The probability that [`Bounce::light_sample`] picks emitter `i`.
    fn pick_probability(&self, i: usize) -> f64 {
        let last = self.emitter_cdf.last().copied().unwrap_or(0.0);
        let before = if i > 0 { self.emitter_cdf[i - 1] } else { 0.0 };
        if last > 0.0 {
            (self.emitter_cdf[i] - before) / last
        } else {
            0.0
        }
    }

    /// One light-sampled estimate of the direct irradiance at `s`, weighted against the
    /// cosine sample of [`Bounce::bounce`] (the power heuristic): an emitting triangle by
    /// power, a uniform point on it, one shadow ray.
    fn light_sample(&self, s: &Start, rng: &mut SplitMix64, rc: &mut RayCounters) -> [f64; 3] {
        let Some(&last) = self.emitter_cdf.last() else {
            return [0.0; 3];
        };
        let u = rng.next_f64() * last;
        let i = self
            .emitter_cdf
            .partition_point(|&c| c <= u)
            .min(self.emitters.len() - 1);
        let t = &self.emitters[i];
        let p = self.pick_probability(i);
        let y = uniform_on_triangle(&t.corners, rng);
        let d = y - s.x;
        let r2 = f64::from(d.length_squared());
        let dir = d.normalize_or_zero();
        let cos_r = f64::from(s.receiver_normal.dot(dir));
        let cos_y = -f64::from(t.normal.dot(dir));
        if !(cos_r > 0.0 && cos_y > 0.0 && r2 > 0.0 && p > 0.0) {
            return [0.0; 3];
        }
        let excl = s.towards(t.instance, t.face);
        if self.vis.occluded(s.x, y, &excl, rc) {
            return [0.0; 3];
        }
        let pdf_l = p * r2 / (t.area * cos_y);
        let pdf_c = cos_r / PI;
        let w = pdf_l * pdf_l / (pdf_l * pdf_l + pdf_c * pdf_c);
        let k = w * cos_r / (PI * pdf_l);
        t.emittance.map(|e| e * k)
    }
}
