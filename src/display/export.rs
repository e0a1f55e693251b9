//! Mesh exports of a solution: PLY with float radiosity and 8-bit sRGB vertex colours (opens
//! in MeshLab). Every instance is written in world space, one vertex per model vertex per
//! instance, its values taken from the per-vertex table (DESIGN §3 "Vertex radiosity").

use super::vertex_table::VertexTable;
use crate::error::{Error, Result};
use crate::mesh::{Rgb, Scene};
use crate::output::{io_err, write_atomic};
use std::path::Path;

/// The row of `table` holding each instance's vertices: row = block start + source index.
fn block_starts(scene: &Scene) -> Vec<usize> {
    let mut starts = Vec::with_capacity(scene.blocks.len());
    let mut acc = 0usize;
    for b in &scene.blocks {
        starts.push(acc);
        acc += b.vertex_count as usize;
    }
    starts
}

/// Linear [0, 1] to an 8-bit sRGB value.
pub(crate) fn srgb8(v: f32) -> u8 {
    let v = if v.is_finite() {
        v.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0).round() as u8
}

/// The exposure mapping the 99th percentile of vertex radiosity luminance to 0.9.
pub fn vertex_exposure(radiosity: &[Rgb]) -> f32 {
    let mut l: Vec<f32> = radiosity
        .iter()
        .map(|r| r.luminance())
        .filter(|v| v.is_finite() && *v > 0.0)
        .collect();
    if l.is_empty() {
        return 1.0;
    }
    l.sort_by(f32::total_cmp);
    0.9 / l[((l.len() - 1) as f64 * 0.99) as usize]
}

/// Writes a binary little-endian PLY of the whole placed scene: `x y z` (float), `rad_r
/// rad_g rad_b` (float radiosity b, W/m²) and `red green blue` (uchar, sRGB of exposure × b),
/// one face list of uint. `irradiance` holds one value per row of `table`. Atomic.
pub fn write_radiosity_ply(
    path: &Path,
    scene: &Scene,
    table: &VertexTable,
    irradiance: &[Rgb],
    exposure: f32,
) -> Result<()> {
    if irradiance.len() != table.len() {
        return Err(Error::Option(format!(
            "ply export: {} values for {} vertex rows",
            irradiance.len(),
            table.len()
        )));
    }
    let starts = block_starts(scene);
    let vertices: usize = scene
        .instances
        .iter()
        .map(|i| scene.model_of(i).mesh.vertex_count())
        .sum();
    write_atomic(path, |w| {
        let err = io_err(path);
        write!(
            w,
            "ply\nformat binary_little_endian 1.0\ncomment hofcr radiosity (rad_* in W/m2; colours: sRGB of {exposure} x rad)\n\
             element vertex {vertices}\nproperty float x\nproperty float y\nproperty float z\n\
             property float rad_r\nproperty float rad_g\nproperty float rad_b\n\
             property uchar red\nproperty uchar green\nproperty uchar blue\n\
             element face {}\nproperty list uchar uint vertex_indices\nend_header\n",
            scene.triangle_count()
        )
        .map_err(&err)?;
        for inst in &scene.instances {
            let model = scene.model_of(inst);
            let start = starts[inst.block as usize];
            for (v, p) in model.mesh.positions().iter().enumerate() {
                let q = inst.transform.point(*p);
                let i = start + model.source_vertex(v) as usize;
                let rad = match table.rows().get(i) {
                    Some(row) if !row.is_unused() => row.radiosity(irradiance[i]),
                    _ => Rgb::ZERO,
                };
                for c in [q.x, q.y, q.z].into_iter().chain(rad.0) {
                    w.write_all(&c.to_le_bytes()).map_err(&err)?;
                }
                w.write_all(&rad.0.map(|c| srgb8(c * exposure)))
                    .map_err(&err)?;
            }
        }
        let mut offset = 0u32;
        for inst in &scene.instances {
            let mesh = &scene.model_of(inst).mesh;
            for t in mesh.triangles() {
                w.write_all(&[3u8]).map_err(&err)?;
                for &v in t {
                    w.write_all(&(v + offset).to_le_bytes()).map_err(&err)?;
                }
            }
            offset += mesh.vertex_count() as u32;
        }
        Ok(())
    })
}
