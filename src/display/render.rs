//! The software renderer: a z-buffer rasteriser (near-plane clipping, perspective-correct
//! interpolation, parallel over horizontal bands) that evaluates b = e + ρ max(0, n·E(x))
//! **per pixel** from the vector irradiance map (report §3.5 does this with textures), with
//! the interpolated vertex normal split at creases, so a wall of two triangles still shows its
//! sub-face shadows. Exposure and sRGB tone mapping; PNG, OpenEXR and Radiance HDR output.

use super::export::exposure_for;
use crate::error::{Error, Result};
use crate::mesh::{Camera, Rgb, Scene, linear_to_srgb8};
use crate::output::write_atomic;
use crate::solution::IrradianceMap;
use glam::{DVec3, Vec3};
use rayon::prelude::*;
use std::path::Path;

/// Vertex normals further than this from the face normal are not interpolated across the
/// face (a crease: a box edge keeps its flat faces).
pub const CREASE_COS: f32 = 0.766; // cos 40°

/// Background radiosity of pixels that see nothing.
pub(super) const BACKGROUND: f32 = 0.0;

/// A rendered image: linear radiosity b (W/m²) per pixel, row-major from the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// b per pixel (radiance is b/π).
    pub pixels: Vec<Rgb>,
    /// Which pixels see a surface.
    pub covered: Vec<bool>,
}

/// A camera framing the whole scene from the +x, +y, +z octant when it has none of its own.
pub fn automatic_camera(scene: &Scene) -> Camera {
    let b = scene.bounds();
    let c = b.center();
    let d = b.diagonal().max(1e-6);
    let dir = Vec3::new(1.0, 0.55, 0.45).normalize();
    Camera {
        eye: c + dir * (1.6 * d),
        at: c,
        up: Vec3::Z,
        fov_deg: 40.0,
    }
}

/// The per-instance, per-face-corner shading normals: at each corner, the area-weighted
/// normal of the faces around that vertex whose normals are within [`CREASE_COS`] of this
/// face's (so smooth scans shade smoothly and a box edge keeps its flat faces).
pub(crate) fn corner_normals(scene: &Scene) -> Vec<Vec<[Vec3; 3]>> {
    scene
        .instances
        .iter()
        .map(|inst| {
            let mesh = &scene.model_of(inst).mesh;
            // Vertex → adjacent faces, compressed rows.
            let mut start = vec![0u32; mesh.vertex_count() + 1];
            for &v in mesh.triangles().iter().flatten() {
                start[v as usize + 1] += 1;
            }
            for i in 0..mesh.vertex_count() {
                start[i + 1] += start[i];
            }
            let mut fill = start.clone();
            let mut faces = vec![0u32; start[mesh.vertex_count()] as usize];
            for (t, tri) in mesh.triangles().iter().enumerate() {
                for &v in tri {
                    faces[fill[v as usize] as usize] = t as u32;
                    fill[v as usize] += 1;
                }
            }
            let area: Vec<DVec3> = (0..mesh.triangle_count())
                .map(|t| mesh.area_vector(t))
                .collect();
            mesh.triangles()
                .iter()
                .enumerate()
                .map(|(t, tri)| {
                    let nt = area[t].normalize_or_zero();
                    tri.map(|v| {
                        let around =
                            &faces[start[v as usize] as usize..start[v as usize + 1] as usize];
                        let sum = around
                            .iter()
                            .map(|&f| area[f as usize])
                            .filter(|a| a.normalize_or_zero().dot(nt) >= f64::from(CREASE_COS))
                            .fold(DVec3::ZERO, |s, a| s + a);
                        inst.transform.direction(sum.normalize_or_zero().as_vec3())
                    })
                })
                .collect()
        })
        .collect()
}

/// What the z-buffer keeps per pixel.
#[derive(Clone, Copy)]
pub(super) struct Fragment {
    depth: f64,
    pub(super) instance: u32,
    pub(super) face: u32,
    /// Barycentric weights of the pixel's point on the (unclipped) triangle.
    pub(super) bary: [f64; 3],
    /// The projected area, in pixels, of the triangle (piece) drawn there.
    pub(super) pixels: f32,
}

/// A camera-space vertex with its barycentric weights on the original triangle.
#[derive(Clone, Copy)]
struct ClipVertex {
    c: DVec3,
    w: [f64; 3],
}

/// The visible surface of every pixel of an image, row-major from the top.
pub(super) struct Raster {
    pub(super) width: u32,
    pub(super) height: u32,
    pub(super) eye: DVec3,
    pub(super) fragments: Vec<Option<Fragment>>,
}

/// A pixel's surface point: where it is, the shading normal, and whether the camera sees
/// the back of a one-sided face there (nothing was computed for it).
pub(super) struct PixelSurface {
    pub(super) x: DVec3,
    pub(super) normal: Vec3,
    pub(super) back: bool,
}

impl Raster {
    /// The surface point of fragment `fr` with the shading normals `normals`
    /// ([`corner_normals`]).
    pub(super) fn surface(
        &self,
        scene: &Scene,
        normals: &[Vec<[Vec3; 3]>],
        fr: &Fragment,
    ) -> PixelSurface {
        let inst = &scene.instances[fr.instance as usize];
        let mesh = &scene.model_of(inst).mesh;
        let c = mesh
            .corners(fr.face as usize)
            .map(|p| inst.transform.point(p).as_dvec3());
        let x = c[0] * fr.bary[0] + c[1] * fr.bary[1] + c[2] * fr.bary[2];
        let face_n = inst
            .transform
            .direction(mesh.normal(fr.face as usize))
            .as_dvec3();
        let cn = normals[fr.instance as usize][fr.face as usize];
        let normal =
            (cn[0] * fr.bary[0] as f32 + cn[1] * fr.bary[1] as f32 + cn[2] * fr.bary[2] as f32)
                .normalize_or_zero();
        PixelSurface {
            x,
            normal,
            back: (x - self.eye).dot(face_n) >= 0.0,
        }
    }
}

/// Renders `map` on `scene` through `camera` at `width` × `height`.
pub fn render(
    scene: &Scene,
    map: &IrradianceMap,
    camera: &Camera,
    width: u32,
    height: u32,
) -> Result<Image> {
    let raster = rasterise(scene, camera, width, height)?;
    let normals = corner_normals(scene);
    let shaded: Vec<(Rgb, bool)> = raster
        .fragments
        .par_iter()
        .map(|frag| match frag {
            None => (Rgb::splat(BACKGROUND), false),
            Some(fr) => {
                let p = raster.surface(scene, &normals, fr);
                if p.back {
                    return (Rgb::ZERO, true);
                }
                (
                    map.radiosity(scene, fr.instance, fr.face, p.x, p.normal),
                    true,
                )
            }
        })
        .collect();
    let (pixels, covered) = shaded.into_iter().unzip();
    Ok(Image {
        width,
        height,
        pixels,
        covered,
    })
}

/// The nearest surface of every pixel through `camera` at `width` × `height`: triangles
/// clipped to the near plane, rasterised in parallel bands of rows (the same result for any
/// thread count).
pub(super) fn rasterise(scene: &Scene, camera: &Camera, width: u32, height: u32) -> Result<Raster> {
    if width == 0 || height == 0 {
        return Err(Error::Option("image size must be at least 1 × 1".into()));
    }
    let eye = camera.eye.as_dvec3();
    let f = (camera.at - camera.eye).as_dvec3().normalize_or_zero();
    let r = f.cross(camera.up.as_dvec3()).normalize_or_zero();
    if f == DVec3::ZERO || r == DVec3::ZERO || !(camera.fov_deg > 0.0 && camera.fov_deg < 180.0) {
        return Err(Error::Option(
            "camera: eye and target must differ, up must not be parallel to the view, fov in (0, 180)".into(),
        ));
    }
    let u = r.cross(f);
    let tan = (f64::from(camera.fov_deg).to_radians() / 2.0).tan();
    let aspect = f64::from(width) / f64::from(height);
    let near = 1e-5 * f64::from(scene.bounds().diagonal()).max(1e-9);
    let (w, h) = (f64::from(width), f64::from(height));
    let to_screen = |c: DVec3| {
        [
            (c.x / (c.z * tan * aspect) + 1.0) * 0.5 * w,
            (1.0 - c.y / (c.z * tan)) * 0.5 * h,
        ]
    };

    // Every triangle in camera space, clipped to z > near and fanned.
    let mut tris: Vec<(u32, u32, [ClipVertex; 3])> = Vec::new();
    for (ii, inst) in scene.instances.iter().enumerate() {
        let mesh = &scene.model_of(inst).mesh;
        for t in 0..mesh.triangle_count() {
            let poly: Vec<ClipVertex> = mesh
                .corners(t)
                .iter()
                .enumerate()
                .map(|(k, p)| {
                    let d = inst.transform.point(*p).as_dvec3() - eye;
                    let mut wk = [0.0; 3];
                    wk[k] = 1.0;
                    ClipVertex {
                        c: DVec3::new(d.dot(r), d.dot(u), d.dot(f)),
                        w: wk,
                    }
                })
                .collect();
            let clipped = clip_near(&poly, near);
            for k in 1..clipped.len().saturating_sub(1) {
                tris.push((
                    ii as u32,
                    t as u32,
                    [clipped[0], clipped[k], clipped[k + 1]],
                ));
            }
        }
    }

    // Bands of rows rasterise independently: the result does not depend on the thread count.
    const BAND: u32 = 16;
    let bands: Vec<Vec<Option<Fragment>>> = (0..height.div_ceil(BAND))
        .into_par_iter()
        .map(|band| {
            let y0 = band * BAND;
            let y1 = (y0 + BAND).min(height);
            let mut buf: Vec<Option<Fragment>> = vec![None; ((y1 - y0) * width) as usize];
            for (inst, face, v) in &tris {
                let s = v.map(|v| to_screen(v.c));
                let ymin = s.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min);
                let ymax = s.iter().map(|p| p[1]).fold(f64::NEG_INFINITY, f64::max);
                if ymax < f64::from(y0) || ymin > f64::from(y1) {
                    continue;
                }
                let area = edge(s[0], s[1], s[2]);
                if area == 0.0 || !area.is_finite() {
                    continue;
                }
                let xmin = s
                    .iter()
                    .map(|p| p[0])
                    .fold(f64::INFINITY, f64::min)
                    .max(0.0)
                    .floor() as u32;
                let xmax = (s
                    .iter()
                    .map(|p| p[0])
                    .fold(f64::NEG_INFINITY, f64::max)
                    .ceil()
                    .max(0.0) as u32)
                    .min(width);
                let py0 = (ymin.max(f64::from(y0)).floor() as u32).max(y0);
                let py1 = (ymax.ceil().max(0.0) as u32).min(y1);
                for py in py0..py1 {
                    for px in xmin..xmax {
                        let p = [f64::from(px) + 0.5, f64::from(py) + 0.5];
                        let l = [
                            edge(s[1], s[2], p) / area,
                            edge(s[2], s[0], p) / area,
                            edge(s[0], s[1], p) / area,
                        ];
                        if l.iter().any(|&x| x < 0.0) {
                            continue;
                        }
                        // Perspective-correct: interpolate λ/z, then normalise.
                        let iz: f64 = (0..3).map(|k| l[k] / v[k].c.z).sum();
                        let depth = 1.0 / iz;
                        let slot = &mut buf[((py - y0) * width + px) as usize];
                        if slot.is_some_and(|f| f.depth <= depth) {
                            continue;
                        }
                        let mut bary = [0.0; 3];
                        for k in 0..3 {
                            let lk = l[k] / v[k].c.z * depth;
                            for (b, wk) in bary.iter_mut().zip(v[k].w) {
                                *b += lk * wk;
                            }
                        }
                        *slot = Some(Fragment {
                            depth,
                            instance: *inst,
                            face: *face,
                            bary,
                            pixels: (0.5 * area.abs()) as f32,
                        });
                    }
                }
            }
            buf
        })
        .collect();

    Ok(Raster {
        width,
        height,
        eye,
        fragments: bands.into_iter().flatten().collect(),
    })
}

/// Twice the signed area of (a, b, c) in screen space.
fn edge(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// Clips a camera-space polygon to z > near (Sutherland–Hodgman), carrying the barycentric
/// weights.
fn clip_near(poly: &[ClipVertex], near: f64) -> Vec<ClipVertex> {
    let mut out = Vec::with_capacity(poly.len() + 1);
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        let (ina, inb) = (a.c.z > near, b.c.z > near);
        if ina {
            out.push(a);
        }
        if ina != inb {
            let t = (near - a.c.z) / (b.c.z - a.c.z);
            let w = [0, 1, 2].map(|k| a.w[k] + (b.w[k] - a.w[k]) * t);
            out.push(ClipVertex {
                c: a.c + (b.c - a.c) * t,
                w,
            });
        }
    }
    out
}

/// The exposure that maps the 99th percentile of covered pixels' luminance to 0.9.
pub fn automatic_exposure(image: &Image) -> f32 {
    exposure_for(
        image
            .pixels
            .iter()
            .zip(&image.covered)
            .filter(|(_, c)| **c)
            .map(|(p, _)| p),
    )
}

/// Writes an image by extension: `.png` (exposure × b, sRGB, 8 bit), `.exr` (OpenEXR, linear
/// 32-bit float RGB of the radiance b/π, no exposure) or `.hdr` (Radiance RGBE of the
/// radiance b/π, no exposure). Atomic.
pub fn write_image(path: &Path, image: &Image, exposure: f32) -> Result<()> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let (w, h) = (image.width, image.height);
    let encode_err = |e: image::ImageError| {
        Error::Option(format!("{}: cannot encode the image: {e}", path.display()))
    };
    match ext.as_str() {
        "png" => {
            let bytes: Vec<u8> = image
                .pixels
                .iter()
                .flat_map(|p| p.0.map(|c| linear_to_srgb8(c * exposure)))
                .collect();
            let buf = image::RgbImage::from_raw(w, h, bytes)
                .ok_or_else(|| Error::Option("image buffer size mismatch".into()))?;
            write_atomic(path, |out| {
                let mut cursor = std::io::Cursor::new(Vec::new());
                buf.write_to(&mut cursor, image::ImageFormat::Png)
                    .map_err(encode_err)?;
                out.write_all(cursor.get_ref())
                    .map_err(crate::output::io_err(path))
            })
        }
        "hdr" => {
            let pixels: Vec<image::Rgb<f32>> = image
                .pixels
                .iter()
                .map(|p| image::Rgb(p.0.map(|c| c / std::f32::consts::PI)))
                .collect();
            write_atomic(path, |out| {
                image::codecs::hdr::HdrEncoder::new(out)
                    .encode(&pixels, w as usize, h as usize)
                    .map_err(encode_err)
            })
        }
        "exr" => {
            let floats: Vec<f32> = image
                .pixels
                .iter()
                .flat_map(|p| p.0.map(|c| c / std::f32::consts::PI))
                .collect();
            let buf = image::Rgb32FImage::from_raw(w, h, floats)
                .ok_or_else(|| Error::Option("image buffer size mismatch".into()))?;
            // The EXR encoder seeks: encode in memory, then write the bytes atomically.
            let mut cursor = std::io::Cursor::new(Vec::new());
            buf.write_to(&mut cursor, image::ImageFormat::OpenExr)
                .map_err(encode_err)?;
            write_atomic(path, |out| {
                out.write_all(cursor.get_ref())
                    .map_err(crate::output::io_err(path))
            })
        }
        other => Err(Error::Option(format!(
            "{}: unknown image type .{other} (expected .png, .exr or .hdr)",
            path.display()
        ))),
    }
}
