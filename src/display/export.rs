//! Mesh exports of a solution: PLY with float radiosity and 8-bit sRGB vertex colours (opens
//! in MeshLab), and binary glTF 2.0 (`.glb`) with linear COLOR_0. Every instance is written in world space, one vertex per model vertex per
//! instance, its values taken from the per-vertex table (`docs/MATH.md` "Vertex radiosity").

use crate::error::{Error, Result};
use crate::mesh::{Rgb, Scene, linear_to_srgb8};
use crate::output::{io_err, write_atomic};
use crate::solution::VertexTable;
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

/// The exposure mapping the 99th percentile of vertex radiosity luminance to 0.9.
pub fn vertex_exposure(radiosity: &[Rgb]) -> f32 {
    exposure_for(radiosity.iter())
}

/// The exposure that maps the 99th percentile of the positive finite luminances of `values`
/// to 0.9 (1 when there are none): the automatic exposure of images and vertex colours.
pub(crate) fn exposure_for<'a>(values: impl Iterator<Item = &'a Rgb>) -> f32 {
    let mut l: Vec<f32> = values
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
    let (pos, rad, idx) = placed(scene, table, irradiance)?;
    write_atomic(path, |w| {
        let err = io_err(path);
        write!(
            w,
            "ply\nformat binary_little_endian 1.0\ncomment hofcr radiosity (rad_* in W/m2; colours: sRGB of {exposure} x rad)\n\
             element vertex {}\nproperty float x\nproperty float y\nproperty float z\n\
             property float rad_r\nproperty float rad_g\nproperty float rad_b\n\
             property uchar red\nproperty uchar green\nproperty uchar blue\n\
             element face {}\nproperty list uchar uint vertex_indices\nend_header\n",
            pos.len(),
            idx.len() / 3
        )
        .map_err(&err)?;
        for (p, r) in pos.iter().zip(&rad) {
            for c in p.iter().chain(&r.0) {
                w.write_all(&c.to_le_bytes()).map_err(&err)?;
            }
            w.write_all(&r.0.map(|c| linear_to_srgb8(c * exposure)))
                .map_err(&err)?;
        }
        for t in idx.chunks_exact(3) {
            w.write_all(&[3u8]).map_err(&err)?;
            for &v in t {
                w.write_all(&v.to_le_bytes()).map_err(&err)?;
            }
        }
        Ok(())
    })
}

/// World positions, vertex radiosity and triangle indices of every placed instance.
type Placed = (Vec<[f32; 3]>, Vec<Rgb>, Vec<u32>);

/// The placed scene as flat arrays; `irradiance` holds one value per row of `table`.
fn placed(scene: &Scene, table: &VertexTable, irradiance: &[Rgb]) -> Result<Placed> {
    if irradiance.len() != table.len() {
        return Err(Error::Option(format!(
            "export: {} values for {} vertex rows",
            irradiance.len(),
            table.len()
        )));
    }
    let starts = block_starts(scene);
    let (mut pos, mut rad, mut idx) = (Vec::new(), Vec::new(), Vec::new());
    for inst in &scene.instances {
        let model = scene.model_of(inst);
        let offset = pos.len() as u32;
        let start = starts[inst.block as usize];
        for (v, p) in model.mesh.positions().iter().enumerate() {
            pos.push(inst.transform.point(*p).to_array());
            let i = start + model.source_vertex(v) as usize;
            rad.push(match table.rows().get(i) {
                Some(row) if !row.is_unused() => row.radiosity(irradiance[i]),
                _ => Rgb::ZERO,
            });
        }
        idx.extend(model.mesh.triangles().iter().flatten().map(|&v| v + offset));
    }
    Ok((pos, rad, idx))
}

/// Writes the placed scene as binary glTF 2.0: one mesh primitive with POSITION, COLOR_0
/// (linear RGB = exposure × b, clamped to [0, 1]) and uint indices. Atomic.
pub fn write_glb(
    path: &Path,
    scene: &Scene,
    table: &VertexTable,
    irradiance: &[Rgb],
    exposure: f32,
) -> Result<()> {
    let (pos, rad, idx) = placed(scene, table, irradiance)?;
    let mut bin: Vec<u8> = Vec::with_capacity(pos.len() * 24 + idx.len() * 4);
    let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for p in &pos {
        for c in 0..3 {
            lo[c] = lo[c].min(p[c]);
            hi[c] = hi[c].max(p[c]);
            bin.extend(p[c].to_le_bytes());
        }
    }
    let colour_offset = bin.len();
    for r in &rad {
        for c in r.0 {
            let v = c * exposure;
            bin.extend(
                (if v.is_finite() {
                    v.clamp(0.0, 1.0)
                } else {
                    0.0
                })
                .to_le_bytes(),
            );
        }
    }
    let index_offset = bin.len();
    for i in &idx {
        bin.extend(i.to_le_bytes());
    }
    let json = serde_json::json!({
        "asset": { "version": "2.0", "generator": "hofcr" },
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "mesh": 0 }],
        "meshes": [{ "primitives": [{ "attributes": { "POSITION": 0, "COLOR_0": 1 }, "indices": 2, "mode": 4 }] }],
        "buffers": [{ "byteLength": bin.len() }],
        "bufferViews": [
            { "buffer": 0, "byteOffset": 0, "byteLength": colour_offset, "target": 34962 },
            { "buffer": 0, "byteOffset": colour_offset, "byteLength": index_offset - colour_offset, "target": 34962 },
            { "buffer": 0, "byteOffset": index_offset, "byteLength": bin.len() - index_offset, "target": 34963 }
        ],
        "accessors": [
            { "bufferView": 0, "componentType": 5126, "count": pos.len(), "type": "VEC3", "min": lo, "max": hi },
            { "bufferView": 1, "componentType": 5126, "count": rad.len(), "type": "VEC3" },
            { "bufferView": 2, "componentType": 5125, "count": idx.len(), "type": "SCALAR" }
        ]
    });
    let mut json =
        serde_json::to_vec(&json).map_err(|e| Error::Option(format!("glb export: {e}")))?;
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let total = u32::try_from(total).map_err(|_| Error::Option("glb export: over 4 GiB".into()))?;
    write_atomic(path, |w| {
        let err = io_err(path);
        w.write_all(b"glTF").map_err(&err)?;
        for v in [2u32, total, json.len() as u32, 0x4E4F_534A] {
            w.write_all(&v.to_le_bytes()).map_err(&err)?;
        }
        w.write_all(&json).map_err(&err)?;
        for v in [bin.len() as u32, 0x004E_4942] {
            w.write_all(&v.to_le_bytes()).map_err(&err)?;
        }
        w.write_all(&bin).map_err(&err)
    })
}
