//! The Monte Carlo yardstick: irradiance at vertices and probe points of any scene by path
//! tracing with exact visibility ([`ExactVisibility`]), light and cosine sampling combined by
//! multiple importance sampling, one seed per point (the same result for any thread count)
//! and a standard error per point and channel. Build a [`MonteCarlo`] for a scene, then ask
//! for [`MonteCarlo::vertices`] or [`MonteCarlo::probes`] with [`McOptions`]. The estimator
//! is described in `docs/VALIDATION.md` "The Monte Carlo yardstick".

use crate::error::{Error, Result};
use crate::mesh::Scene;
use crate::sampling::{
    Accumulator, PointEstimate, SplitMix64, cosine_direction, uniform_on_triangle,
};
use crate::solution::{FaceRef, Probe, VertexTable};
use crate::visibility::{ExactVisibility, Exclusion, ExclusionItem, RayCounters};
use glam::Vec3;
use rayon::prelude::*;
use std::f64::consts::PI;

/// Options of the Monte Carlo estimator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct McOptions {
    /// Samples (paths) per point, ≥ 1.
    pub samples: u64,
    /// The run seed; each point derives its own from it.
    pub seed: u64,
    /// A hard cap on path length (vertices after the first), far beyond where Russian
    /// roulette stops paths; only reached for reflectances very close to 1.
    pub max_bounces: u32,
}

impl Default for McOptions {
    fn default() -> Self {
        McOptions {
            samples: 256,
            seed: 0x0005_EED0_F4EF,
            max_bounces: 256,
        }
    }
}

/// A surface point from which a sample starts.
#[derive(Clone, Copy, Debug)]
struct Start {
    x: Vec3,
    face_normal: Vec3,
    receiver_normal: Vec3,
    instance: u32,
    face: u32,
}

/// The estimator: exact visibility over the scene plus the emitter table.
pub struct MonteCarlo<'a> {
    scene: &'a Scene,
    vis: ExactVisibility,
    /// Unit world normal per global triangle.
    normals: Vec<Vec3>,
    /// World area per global triangle.
    areas: Vec<f64>,
    /// Global indices of the emitting triangles, and the cumulative power fractions.
    lights: Vec<u32>,
    light_cdf: Vec<f64>,
    /// Selection probability per global triangle (0 for non-emitters).
    light_prob: Vec<f64>,
}

impl<'a> MonteCarlo<'a> {
    /// Prepares the estimator: the BVH of all triangles (default keys: the mesh triangle
    /// index) and the emitter table.
    pub fn new(scene: &'a Scene) -> Result<MonteCarlo<'a>> {
        let vis = ExactVisibility::build(scene, None)?;
        let n = vis.triangle_count();
        let mut normals = Vec::with_capacity(n);
        let mut areas = Vec::with_capacity(n);
        let mut lights = Vec::new();
        let mut powers = Vec::new();
        let mut light_prob = vec![0.0; n];
        for inst in &scene.instances {
            let mesh = &scene.model_of(inst).mesh;
            for f in 0..mesh.triangle_count() {
                let av = scene.world_area_vector(inst, f);
                let area = av.length();
                normals.push(av.normalize_or_zero().as_vec3());
                let e = scene.material(inst, f).emittance.0;
                let power = area * e.iter().map(|&c| f64::from(c)).sum::<f64>();
                if power > 0.0 {
                    lights.push((areas.len()) as u32);
                    powers.push(power);
                }
                areas.push(area);
            }
        }
        let total: f64 = powers.iter().sum();
        let mut light_cdf = Vec::with_capacity(powers.len());
        let mut acc = 0.0;
        for (&g, &p) in lights.iter().zip(&powers) {
            acc += p;
            light_cdf.push(acc / total);
            light_prob[g as usize] = p / total;
        }
        if !total.is_finite() {
            return Err(Error::Option(format!(
                "{}: the total emitted power is not finite",
                scene.name
            )));
        }
        Ok(MonteCarlo {
            scene,
            vis,
            normals,
            areas,
            lights,
            light_cdf,
            light_prob,
        })
    }

    /// The exact visibility structure it traces against.
    pub fn visibility(&self) -> &ExactVisibility {
        &self.vis
    }

    fn global(&self, instance: u32, face: u32) -> Option<usize> {
        self.vis.global_index(instance, face)
    }

    /// The reflectance at barycentrics `w` of a triangle: the override's or the material's,
    /// or the per-vertex reflectance interpolated.
    fn reflectance(&self, instance: u32, face: u32, w: [f32; 3]) -> [f64; 3] {
        let inst = &self.scene.instances[instance as usize];
        let f = face as usize;
        let mesh = &self.scene.model_of(inst).mesh;
        if inst.material_override.is_none()
            && let Some(vr) = mesh.vertex_reflectance()
        {
            let tri = mesh.triangles()[f];
            let mut r = [0.0; 3];
            for (k, &v) in tri.iter().enumerate() {
                for (c, rc) in r.iter_mut().enumerate() {
                    *rc += f64::from(w[k]) * f64::from(vr[v as usize].0[c]);
                }
            }
            return r;
        }
        self.scene.material(inst, f).reflectance.0.map(f64::from)
    }

    fn emittance(&self, instance: u32, face: u32) -> [f64; 3] {
        let inst = &self.scene.instances[instance as usize];
        self.scene
            .material(inst, face as usize)
            .emittance
            .0
            .map(f64::from)
    }

    /// A start point at `p` on triangle (instance, face), moved into it
    /// ([`ExactVisibility::into_face`]).
    fn start_on_face(&self, p: Vec3, instance: u32, face: u32, receiver: Vec3) -> Option<Start> {
        let g = self.global(instance, face)?;
        let x = self.vis.into_face(p, g)?;
        let n = self.normals[g];
        Some(Start {
            x,
            face_normal: n,
            receiver_normal: receiver.normalize_or(n),
            instance,
            face,
        })
    }

    /// One sample of the irradiance at `s` (RGB): the light-sampled and cosine-sampled
    /// contributions of the first vertex, then the diffuse path.
    fn sample(
        &self,
        s: &Start,
        opts: &McOptions,
        rng: &mut SplitMix64,
        rc: &mut RayCounters,
    ) -> [f64; 3] {
        let mut total = [0.0f64; 3];
        let mut throughput = [1.0f64; 3];
        let mut at = *s;
        let mut bounce = 0u32;
        loop {
            let own = ExclusionItem {
                instance: at.instance,
                keys: at.face..at.face.saturating_add(1),
            };
            let nr = at.receiver_normal;
            let nf = at.face_normal;
            // Light sampling.
            if let Some((g, y)) = self.sample_light(rng) {
                let w = y - at.x;
                let d2 = f64::from(w.length_squared());
                let dir = w.normalize_or_zero();
                let cos_r = f64::from(nr.dot(dir));
                let cos_f = f64::from(nf.dot(dir));
                let cos_y = -f64::from(self.normals[g].dot(dir));
                if cos_r > 0.0 && cos_f > 0.0 && cos_y > 0.0 && d2 > 0.0 {
                    let t = self.vis.triangle(g);
                    if let Some(t) = t {
                        let excl = Exclusion::NONE.with(own.clone()).with(ExclusionItem {
                            instance: t.instance,
                            keys: t.face..t.face.saturating_add(1),
                        });
                        if !self.vis.occluded(at.x, y, &excl, rc) {
                            let pdf_l = self.light_prob[g] * d2 / (self.areas[g] * cos_y);
                            let pdf_c = cos_r / PI;
                            let wgt = pdf_l * pdf_l / (pdf_l * pdf_l + pdf_c * pdf_c);
                            let e = self.emittance(t.instance, t.face);
                            let k = wgt * cos_r / (PI * pdf_l);
                            for c in 0..3 {
                                total[c] += throughput[c] * k * e[c];
                            }
                        }
                    }
                }
            }
            // Cosine sampling about the receiver normal.
            let dir = cosine_direction(nr, rng);
            let cos_r = f64::from(nr.dot(dir));
            if !(nf.dot(dir) > 0.0 && cos_r > 0.0) {
                break;
            }
            let excl = Exclusion::NONE.with(own);
            let Some(hit) = self.vis.closest_hit(at.x, dir, f32::INFINITY, &excl, rc) else {
                break;
            };
            if !hit.front {
                break;
            }
            let Some(g) = self.global(hit.instance, hit.face) else {
                break;
            };
            let e = self.emittance(hit.instance, hit.face);
            if e.iter().any(|&c| c > 0.0) {
                let cos_y = -f64::from(self.normals[g].dot(dir));
                let d2 = f64::from(hit.t) * f64::from(hit.t);
                let pdf_c = cos_r / PI;
                let wgt = if cos_y > 0.0 {
                    let pdf_l = self.light_prob[g] * d2 / (self.areas[g] * cos_y);
                    pdf_c * pdf_c / (pdf_c * pdf_c + pdf_l * pdf_l)
                } else {
                    1.0
                };
                for c in 0..3 {
                    total[c] += throughput[c] * wgt * e[c];
                }
            }
            let rho = self.reflectance(hit.instance, hit.face, hit.barycentrics);
            for c in 0..3 {
                throughput[c] *= rho[c];
            }
            bounce += 1;
            let max_rho = rho[0].max(rho[1]).max(rho[2]);
            if max_rho <= 0.0 || bounce > opts.max_bounces {
                break;
            }
            if bounce >= 2 {
                let q = max_rho.min(0.95);
                if rng.next_f64() >= q {
                    break;
                }
                for t in &mut throughput {
                    *t /= q;
                }
            }
            let corners = match self.vis.triangle(g) {
                Some(t) => t.corners,
                None => break,
            };
            let [w0, w1, w2] = hit.barycentrics;
            let p = w0 * corners[0] + w1 * corners[1] + w2 * corners[2];
            let n = self.normals[g];
            at = Start {
                x: p,
                face_normal: n,
                receiver_normal: n,
                instance: hit.instance,
                face: hit.face,
            };
        }
        total
    }

    /// An emitter triangle (global index) by power and a uniform point on it.
    fn sample_light(&self, rng: &mut SplitMix64) -> Option<(usize, Vec3)> {
        if self.lights.is_empty() {
            return None;
        }
        let u = rng.next_f64();
        let i = self
            .light_cdf
            .partition_point(|&c| c <= u)
            .min(self.lights.len() - 1);
        let g = self.lights[i] as usize;
        let t = self.vis.triangle(g)?;
        Some((g, uniform_on_triangle(&t.corners, rng)))
    }

    /// The estimate over `opts.samples` samples, each from a start chosen by `pick`.
    fn estimate(
        &self,
        opts: &McOptions,
        mut rng: SplitMix64,
        rc: &mut RayCounters,
        mut pick: impl FnMut(&mut SplitMix64) -> Option<Start>,
    ) -> PointEstimate {
        let mut acc = Accumulator::default();
        for _ in 0..opts.samples.max(1) {
            acc.add(match pick(&mut rng) {
                Some(s) => self.sample(&s, opts, &mut rng, rc),
                None => [0.0; 3],
            });
        }
        acc.estimate()
    }

    /// The vertex irradiance irr(v) (`docs/MATH.md` "Vertex radiosity") at `position` with the
    /// adjacent `faces` (a [`VertexTable`] row's), `index` selecting its seed: each sample
    /// picks a face with probability A_f / Σ A_f. No faces give zeros.
    pub fn vertex_estimate(
        &self,
        position: Vec3,
        faces: &[FaceRef],
        index: u64,
        opts: &McOptions,
        rc: &mut RayCounters,
    ) -> PointEstimate {
        let total_area: f64 = faces.iter().map(|f| f64::from(f.area)).sum();
        let Some(&last) = faces.last() else {
            return PointEstimate::default();
        };
        if !(total_area > 0.0 && total_area.is_finite()) {
            return PointEstimate::default();
        }
        let rng = SplitMix64::for_point(opts.seed, 0, index);
        self.estimate(opts, rng, rc, |rng| {
            let u = rng.next_f64() * total_area;
            let mut acc = 0.0;
            let mut pick = last;
            for f in faces {
                acc += f64::from(f.area);
                if u < acc {
                    pick = *f;
                    break;
                }
            }
            self.start_on_face(position, pick.instance, pick.face, pick.normal)
        })
    }

    /// The irradiance about the probe's normal at the surface point nearest to it (ties: the
    /// lowest (instance, triangle)); `index` selects its seed. Directions behind the surface
    /// count as dark, so for a probe normal other than the surface's this is the
    /// irradiance of a small sensor lying on the surface. Zeros for an empty scene.
    pub fn probe_estimate(
        &self,
        probe: &Probe,
        index: u64,
        opts: &McOptions,
        rc: &mut RayCounters,
    ) -> PointEstimate {
        let Some(np) = self.vis.nearest_point(probe.position, rc) else {
            return PointEstimate::default();
        };
        let Some(start) = self.start_on_face(np.point, np.instance, np.face, probe.normal) else {
            return PointEstimate::default();
        };
        let rng = SplitMix64::for_point(opts.seed, 1, index);
        self.estimate(opts, rng, rc, |_| Some(start))
    }

    /// Every row of `table`, in parallel (deterministic for any thread count); `progress` is
    /// called with 1 after each row. Returns the estimates in row order and the ray counts.
    pub fn vertices(
        &self,
        table: &VertexTable,
        opts: &McOptions,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<(Vec<PointEstimate>, RayCounters)> {
        let rows = table.rows();
        par_points(opts, rows.len(), progress, |i, rc| {
            let row = &rows[i];
            let faces = table.faces_of(row);
            self.vertex_estimate(row.position, faces, i as u64, opts, rc)
        })
    }

    /// The rows `rows` of `table`, in parallel (deterministic); each row keeps the seed it has
    /// in [`MonteCarlo::vertices`], so a subset gives the same values as the full run.
    pub fn vertex_rows(
        &self,
        table: &VertexTable,
        rows: &[u32],
        opts: &McOptions,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<(Vec<PointEstimate>, RayCounters)> {
        let all = table.rows();
        par_points(opts, rows.len(), progress, |k, rc| {
            let i = rows[k] as usize;
            let row = &all[i];
            self.vertex_estimate(row.position, table.faces_of(row), i as u64, opts, rc)
        })
    }

    /// Every probe, in parallel (deterministic); as [`MonteCarlo::vertices`].
    pub fn probes(
        &self,
        probes: &[Probe],
        opts: &McOptions,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<(Vec<PointEstimate>, RayCounters)> {
        par_points(opts, probes.len(), progress, |i, rc| {
            self.probe_estimate(&probes[i], i as u64, opts, rc)
        })
    }
}

/// Estimates points 0..n in parallel, in order; each point has its own counters (integer
/// sums: the totals do not depend on the thread count).
fn par_points(
    opts: &McOptions,
    n: usize,
    progress: &(dyn Fn(u64) + Sync),
    point: impl Fn(usize, &mut RayCounters) -> PointEstimate + Sync,
) -> Result<(Vec<PointEstimate>, RayCounters)> {
    check(opts)?;
    let out: Vec<(PointEstimate, RayCounters)> = (0..n)
        .into_par_iter()
        .map(|i| {
            let mut rc = RayCounters::default();
            let e = point(i, &mut rc);
            progress(1);
            (e, rc)
        })
        .collect();
    let rays = out.iter().map(|(_, r)| *r).sum();
    Ok((out.into_iter().map(|(e, _)| e).collect(), rays))
}

fn check(opts: &McOptions) -> Result<()> {
    if opts.samples == 0 {
        return Err(Error::setting("samples", "must be at least 1"));
    }
    Ok(())
}
