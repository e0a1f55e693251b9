//! Images of the final gather: the rasteriser's visible surface shaded with gathered
//! irradiance instead of the map's. A triangle drawn at [`VERTEX_SHADED_PIXELS`] pixels or
//! more is gathered **per pixel** (at the pixel's surface point, about its shading normal);
//! a smaller one — a scan finer than the image — interpolates its three **vertices'**
//! gathered values, the CSV's, so a dense mesh costs its visible vertices, not its pixels.
//! Plan with [`GatherImage::new`] (which says how many points it will gather), then
//! [`GatherImage::shade`].

use super::render::{BACKGROUND, Image, Raster, corner_normals, rasterise};
use crate::error::{Error, Result};
use crate::final_gather::{FinalGather, GatherOptions, SurfacePoint};
use crate::mesh::{Camera, Rgb, Scene};
use crate::sampling::PointEstimate;
use crate::solution::VertexTable;
use rayon::prelude::*;
use serde::Serialize;
use std::time::Instant;

/// Triangles drawn over fewer pixels than this take their irradiance from their vertices.
pub const VERTEX_SHADED_PIXELS: f32 = 4.0;

/// A pixel shaded from its triangle's vertices (or uncovered).
const FROM_VERTICES: u32 = u32::MAX;
/// A pixel that sees the back of a one-sided face: black, nothing was computed for it.
const BACK: u32 = u32::MAX - 1;

/// An image's plan for the final gather: the visible surface of every pixel and the points
/// to gather there.
pub struct GatherImage<'s> {
    scene: &'s Scene,
    raster: Raster,
    /// Pixels gathered at their own surface point, and their pixel indices (the seeds).
    points: Vec<SurfacePoint>,
    pixel_of_point: Vec<u64>,
    /// Per pixel, its index in `points`, or [`FROM_VERTICES`] (also for uncovered
    /// pixels) or [`BACK`].
    point_of_pixel: Vec<u32>,
    /// The vertex-table rows the vertex-shaded pixels read, ascending.
    rows: Vec<u32>,
    /// Covered pixels that see the back of a one-sided face.
    backs: u64,
}

/// What the image's gather did (the `final_gather.image` object of the stats,
/// `docs/CLI.md`).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ImageGatherStats {
    /// Pixels that see the front of a surface.
    pub pixels: u64,
    /// Of them, those gathered at their own surface point.
    pub pixels_gathered: u64,
    /// Of them, those interpolated from their triangle's gathered vertices.
    pub pixels_from_vertices: u64,
    /// Vertices gathered for the image (0 when the bake's vertex gather was reused).
    pub vertices_gathered: u64,
    /// Pixel points whose indirect part was computed (the irradiance cache's records).
    pub records: u64,
    /// Seconds the image's gather took (rasterising and shading included).
    pub seconds: f64,
    /// Shadow rays towards the emitters.
    pub shadow_rays: u64,
    /// Indirect rays.
    pub gather_rays: u64,
    /// The mean stated relative standard error of the pixels gathered at their point.
    pub mean_relative_std_error: f64,
    /// Points that reached a ray cap before their target error.
    pub points_at_cap: u64,
}

impl<'s> GatherImage<'s> {
    /// Rasterises `scene` through `camera` at `width` × `height` and picks, per pixel,
    /// where its irradiance will be gathered; `table` is the scene's vertex table.
    pub fn new(
        scene: &'s Scene,
        table: &VertexTable,
        camera: &Camera,
        width: u32,
        height: u32,
    ) -> Result<GatherImage<'s>> {
        let raster = rasterise(scene, camera, width, height)?;
        let normals = corner_normals(scene);
        let mut points = Vec::new();
        let mut pixel_of_point = Vec::new();
        let mut point_of_pixel = vec![FROM_VERTICES; raster.fragments.len()];
        let mut wanted = vec![false; table.len()];
        let mut backs = 0;
        for (px, frag) in raster.fragments.iter().enumerate() {
            let Some(fr) = frag else { continue };
            let p = raster.surface(scene, &normals, fr);
            if p.back {
                point_of_pixel[px] = BACK;
                backs += 1;
                continue;
            }
            if fr.pixels >= VERTEX_SHADED_PIXELS {
                point_of_pixel[px] = points.len() as u32;
                points.push(SurfacePoint {
                    instance: fr.instance,
                    face: fr.face,
                    x: p.x.as_vec3(),
                    normal: p.normal,
                });
                pixel_of_point.push(px as u64);
            } else {
                for row in corner_rows(scene, table, fr.instance, fr.face)? {
                    wanted[row] = true;
                }
            }
        }
        let rows = (0..table.len() as u32)
            .filter(|&r| wanted[r as usize])
            .collect();
        Ok(GatherImage {
            scene,
            raster,
            points,
            pixel_of_point,
            point_of_pixel,
            rows,
            backs,
        })
    }

    /// Points the shading gathers: pixels at their own point, and the vertices of the
    /// vertex-shaded triangles unless `vertices_given`.
    pub fn points_to_gather(&self, vertices_given: bool) -> u64 {
        let v = if vertices_given { 0 } else { self.rows.len() };
        (self.points.len() + v) as u64
    }

    /// Shades the image from `gather` with `opts`. `vertices`, when given, are the
    /// gathered irradiance of every row of `table` ([`FinalGather::vertices`]); otherwise
    /// the rows the image needs are gathered here ([`FinalGather::vertex_rows`]: the same
    /// values but where the irradiance cache interpolates). `progress` is called with 1 per
    /// gathered point.
    pub fn shade(
        &self,
        gather: &FinalGather,
        table: &VertexTable,
        vertices: Option<&[PointEstimate]>,
        opts: &GatherOptions,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<(Image, ImageGatherStats)> {
        let clock = Instant::now();
        let mut stats = ImageGatherStats::default();
        let vertex_irradiance: Vec<[f64; 3]> = match vertices {
            Some(v) => {
                if v.len() != table.len() {
                    return Err(Error::Option(format!(
                        "gathered image: {} vertex values for {} vertex rows",
                        v.len(),
                        table.len()
                    )));
                }
                v.iter().map(|e| e.irradiance).collect()
            }
            None => {
                let mut all = vec![[0.0; 3]; table.len()];
                if !self.rows.is_empty() {
                    let (est, s) = gather.vertex_rows(table, &self.rows, opts, progress)?;
                    for (&r, e) in self.rows.iter().zip(&est) {
                        all[r as usize] = e.irradiance;
                    }
                    stats.vertices_gathered = s.points;
                    stats.shadow_rays += s.shadow_rays;
                    stats.gather_rays += s.gather_rays;
                    stats.points_at_cap += s.points_at_cap;
                }
                all
            }
        };
        let (at_points, s) = if self.points.is_empty() {
            (Vec::new(), Default::default())
        } else {
            gather.surface_points(&self.points, &self.pixel_of_point, opts, progress)?
        };
        stats.records = s.records;
        stats.shadow_rays += s.shadow_rays;
        stats.gather_rays += s.gather_rays;
        stats.points_at_cap += s.points_at_cap;
        stats.mean_relative_std_error = s.mean_relative_std_error;

        let scene = self.scene;
        let shaded: Vec<(Rgb, bool)> = self
            .raster
            .fragments
            .par_iter()
            .zip(&self.point_of_pixel)
            .map(|(frag, &point)| {
                let Some(fr) = frag else {
                    return (Rgb::splat(BACKGROUND), false);
                };
                if point == BACK {
                    return (Rgb::ZERO, true);
                }
                let irradiance = if point != FROM_VERTICES {
                    at_points[point as usize].irradiance
                } else {
                    // The pixel lies on a triangle finer than the image: its vertices'.
                    let rows = corner_rows(scene, table, fr.instance, fr.face).unwrap_or_default();
                    let mut e = [0.0; 3];
                    for (row, w) in rows.iter().zip(fr.bary) {
                        for (ec, vc) in e.iter_mut().zip(vertex_irradiance[*row]) {
                            *ec += w * vc;
                        }
                    }
                    e
                };
                let inst = &scene.instances[fr.instance as usize];
                let rho = scene.reflectance_at(inst, fr.face as usize, [fr.bary[1], fr.bary[2]]);
                let em = scene.material(inst, fr.face as usize).emittance;
                let b = Rgb([0, 1, 2].map(|c| em.0[c] + rho.0[c] * irradiance[c] as f32));
                (b, true)
            })
            .collect();
        let (pixels, covered): (Vec<Rgb>, Vec<bool>) = shaded.into_iter().unzip();
        let front = covered.iter().filter(|c| **c).count() as u64 - self.backs;
        stats.pixels = front;
        stats.pixels_gathered = self.points.len() as u64;
        stats.pixels_from_vertices = front - stats.pixels_gathered;
        stats.seconds = clock.elapsed().as_secs_f64();
        Ok((
            Image {
                width: self.raster.width,
                height: self.raster.height,
                pixels,
                covered,
            },
            stats,
        ))
    }
}

/// The vertex-table rows of the three corners of face `face` of instance `instance`.
fn corner_rows(scene: &Scene, table: &VertexTable, instance: u32, face: u32) -> Result<[usize; 3]> {
    let inst = &scene.instances[instance as usize];
    let tri = scene.model_of(inst).mesh.triangles()[face as usize];
    let mut rows = [0; 3];
    for (r, v) in rows.iter_mut().zip(tri) {
        *r = table.row_of(scene, instance, v).ok_or_else(|| {
            Error::Option(format!(
                "gathered image: vertex {v} of instance {instance} has no row in the vertex \
                 table (a table of another scene?)"
            ))
        })?;
    }
    Ok(rows)
}
