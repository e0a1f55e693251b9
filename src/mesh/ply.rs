//! PLY reading (ASCII and binary little/big endian, with `serde-ply`, measured fastest here:
//! `docs/ARCHITECTURE.md` "Dependencies") and writing.
//!
//! The vertex element gives x, y, z and optionally red/green/blue (sRGB bytes or floats in
//! [0, 1], turned into linear reflectance clamped to 0.95, `docs/CLI.md`); the face element's list
//! is `vertex_indices` or `vertex_index`. Polygons are fan-triangulated; other elements are
//! skipped.

use super::material::{Material, OVERRIDABLE, Rgb, linear_to_srgb8};
use super::obj::{clamp_warning, colours_to_reflectance};
use super::trimesh::{Mesh, MeshParts};
use crate::error::{Error, Result, Source};
use crate::output::{io_err, write_atomic};
use glam::Vec3;
use serde::Deserialize;
use serde::de::{Deserializer, Visitor};
use std::io::{BufRead, BufReader};
use std::path::Path;

/// One colour component: an 8-bit value (÷255) or a float in [0, 1].
#[derive(Clone, Copy, Debug)]
struct Component(f32);

impl<'de> Deserialize<'de> for Component {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Component;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a colour component")
            }
            fn visit_u64<E>(self, v: u64) -> std::result::Result<Component, E> {
                Ok(Component(v as f32 / 255.0))
            }
            fn visit_i64<E>(self, v: i64) -> std::result::Result<Component, E> {
                Ok(Component(v as f32 / 255.0))
            }
            fn visit_f64<E>(self, v: f64) -> std::result::Result<Component, E> {
                Ok(Component(v as f32))
            }
        }
        d.deserialize_any(V)
    }
}

#[derive(Deserialize)]
struct PlyVertex {
    x: f32,
    y: f32,
    z: f32,
    #[serde(default, alias = "diffuse_red", alias = "r")]
    red: Option<Component>,
    #[serde(default, alias = "diffuse_green", alias = "g")]
    green: Option<Component>,
    #[serde(default, alias = "diffuse_blue", alias = "b")]
    blue: Option<Component>,
}

#[derive(Deserialize)]
struct PlyFace {
    #[serde(alias = "vertex_index")]
    vertex_indices: Vec<i64>,
}

/// A row of an element we do not use, its properties read and dropped.
#[derive(Deserialize)]
struct SkippedRow {}

/// Reads a PLY mesh; returns the mesh and the warnings raised (no material, clamped
/// colours). The mesh keeps every vertex in file order, used or not.
pub fn read_ply(path: &Path) -> Result<(Mesh, Vec<String>)> {
    let file = std::fs::File::open(path).map_err(|e| Error::read(path, e))?;
    parse_ply(&Source::path(path), BufReader::with_capacity(1 << 20, file))
}

/// Parses PLY data from a reader; `source` names it in errors.
pub fn parse_ply(source: &Source, reader: impl BufRead) -> Result<(Mesh, Vec<String>)> {
    let bad = |e: serde_ply::DeserializeError| {
        let msg = e.0.to_string();
        let msg = if e.0.kind() == std::io::ErrorKind::UnexpectedEof {
            "the file ends before all elements were read (truncated?)".to_string()
        } else {
            msg
        };
        Error::invalid(source, format!("bad PLY data: {msg}"))
    };
    let mut reader = serde_ply::PlyReader::from_reader(reader).map_err(bad)?;
    let mut vertices: Option<Vec<PlyVertex>> = None;
    let mut faces: Option<Vec<PlyFace>> = None;
    while let Some(el) = reader.current_element() {
        // A row of no properties takes no bytes, so nothing would bound a loop over the
        // header's row count.
        if el.properties.is_empty() && el.count > 0 {
            return Err(Error::invalid(
                source,
                format!(
                    "the {} element has {} rows but no properties",
                    el.name, el.count
                ),
            ));
        }
        match el.name.as_str() {
            "vertex" => {
                for p in ["x", "y", "z"] {
                    if !el.has_property(p) {
                        return Err(Error::invalid(
                            source,
                            format!("the vertex element has no '{p}' property"),
                        ));
                    }
                }
                vertices = Some(reader.next_element().map_err(bad)?);
            }
            "face" => {
                if !el.has_property("vertex_indices") && !el.has_property("vertex_index") {
                    return Err(Error::invalid(
                        source,
                        "the face element has neither 'vertex_indices' nor 'vertex_index'",
                    ));
                }
                faces = Some(reader.next_element().map_err(bad)?);
            }
            _ => {
                // Each row as a map of ignored values (a row is a map, not a single value).
                let _: Vec<SkippedRow> = reader.next_element().map_err(bad)?;
            }
        }
    }
    let vertices =
        vertices.ok_or_else(|| Error::invalid(source, "the file has no vertex element"))?;
    let faces = faces.ok_or_else(|| Error::invalid(source, "the file has no face element"))?;

    let mut positions = Vec::with_capacity(vertices.len());
    for (i, v) in vertices.iter().enumerate() {
        let p = Vec3::new(v.x, v.y, v.z);
        if !p.is_finite() {
            return Err(Error::invalid(
                source,
                format!("vertex {i} has a non-finite coordinate ({p})"),
            ));
        }
        positions.push(p);
    }
    let mut triangles = Vec::with_capacity(faces.len());
    let n = positions.len() as i64;
    for (f, face) in faces.iter().enumerate() {
        let idx = &face.vertex_indices;
        if idx.len() < 3 {
            return Err(Error::invalid(
                source,
                format!("face {f} has {} vertices (at least 3 needed)", idx.len()),
            ));
        }
        if let Some(&bad) = idx.iter().find(|&&i| i < 0 || i >= n) {
            return Err(Error::invalid(
                source,
                format!("face {f} uses vertex {bad}, but there are only {n} vertices"),
            ));
        }
        for k in 1..idx.len() - 1 {
            triangles.push([idx[0] as u32, idx[k] as u32, idx[k + 1] as u32]);
        }
    }

    let mut warnings = vec![format!(
        "{source}: PLY carries no material: reflectance {}{OVERRIDABLE}",
        if vertices.first().is_some_and(|v| v.red.is_some()) {
            "from the vertex colours".to_string()
        } else {
            format!("grey {}", super::DEFAULT_REFLECTANCE)
        }
    )];
    let has_colour = |v: &PlyVertex| v.red.is_some() && v.green.is_some() && v.blue.is_some();
    let vertex_reflectance = if !vertices.is_empty() && vertices.iter().all(has_colour) {
        let comps = vertices
            .iter()
            .map(|v| [v.red, v.green, v.blue].map(|c| c.map(|c| c.0).unwrap_or(0.0)));
        let (refl, clamped) = colours_to_reflectance(source, comps)?;
        if clamped > 0 {
            warnings.push(clamp_warning(source, clamped));
        }
        Some(refl)
    } else {
        None
    };
    let parts = MeshParts {
        name: String::new(),
        positions,
        triangle_materials: vec![0; triangles.len()],
        triangles,
        materials: vec![Material::default_grey()],
        vertex_reflectance,
    };
    Ok((Mesh::new(source, parts)?, warnings))
}

/// The encodings [`write_ply`] can produce.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlyEncoding {
    /// `format ascii 1.0`, shortest round-trip decimal floats.
    Ascii,
    /// `format binary_little_endian 1.0`.
    BinaryLittleEndian,
    /// `format binary_big_endian 1.0`.
    BinaryBigEndian,
}

/// Writes `mesh` as a PLY file at `path` (atomically): float x, y, z, and uchar red, green,
/// blue when the mesh has vertex reflectance (linear → sRGB bytes, lossy), and a
/// `vertex_indices` list of uint per triangle. Reading it back gives the same positions and
/// triangles.
pub fn write_ply(path: &Path, mesh: &Mesh, encoding: PlyEncoding) -> Result<()> {
    write_atomic(path, |w| {
        let err = io_err(path);
        let format = match encoding {
            PlyEncoding::Ascii => "ascii",
            PlyEncoding::BinaryLittleEndian => "binary_little_endian",
            PlyEncoding::BinaryBigEndian => "binary_big_endian",
        };
        let colours = mesh.vertex_reflectance();
        write!(
            w,
            "ply\nformat {format} 1.0\ncomment written by hofcr\nelement vertex {}\n\
             property float x\nproperty float y\nproperty float z\n",
            mesh.vertex_count()
        )
        .map_err(&err)?;
        if colours.is_some() {
            write!(
                w,
                "property uchar red\nproperty uchar green\nproperty uchar blue\n"
            )
            .map_err(&err)?;
        }
        write!(
            w,
            "element face {}\nproperty list uchar uint vertex_indices\nend_header\n",
            mesh.triangle_count()
        )
        .map_err(&err)?;
        let bytes = |c: &Rgb| c.0.map(linear_to_srgb8);
        for (i, p) in mesh.positions().iter().enumerate() {
            let col = colours.map(|c| bytes(&c[i]));
            match encoding {
                PlyEncoding::Ascii => {
                    write!(w, "{} {} {}", p.x, p.y, p.z).map_err(&err)?;
                    if let Some([r, g, b]) = col {
                        write!(w, " {r} {g} {b}").map_err(&err)?;
                    }
                    writeln!(w).map_err(&err)?;
                }
                PlyEncoding::BinaryLittleEndian | PlyEncoding::BinaryBigEndian => {
                    for c in [p.x, p.y, p.z] {
                        let b = if encoding == PlyEncoding::BinaryLittleEndian {
                            c.to_le_bytes()
                        } else {
                            c.to_be_bytes()
                        };
                        w.write_all(&b).map_err(&err)?;
                    }
                    if let Some(rgb) = col {
                        w.write_all(&rgb).map_err(&err)?;
                    }
                }
            }
        }
        for t in mesh.triangles() {
            match encoding {
                PlyEncoding::Ascii => writeln!(w, "3 {} {} {}", t[0], t[1], t[2]).map_err(&err)?,
                PlyEncoding::BinaryLittleEndian | PlyEncoding::BinaryBigEndian => {
                    w.write_all(&[3u8]).map_err(&err)?;
                    for &v in t {
                        let b = if encoding == PlyEncoding::BinaryLittleEndian {
                            v.to_le_bytes()
                        } else {
                            v.to_be_bytes()
                        };
                        w.write_all(&b).map_err(&err)?;
                    }
                }
            }
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &[u8]) -> Result<(Mesh, Vec<String>)> {
        parse_ply(&Source("t.ply".into()), std::io::Cursor::new(text.to_vec()))
    }

    const HEADER: &str = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n";

    #[test]
    fn ascii_with_quads_and_vertex_index() {
        let text = format!(
            "{HEADER}element face 1\nproperty list uchar int vertex_index\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n"
        );
        let (m, _) = parse(text.as_bytes()).unwrap();
        assert_eq!(m.triangles(), &[[0, 1, 2], [0, 2, 3]]);
        assert!((m.total_area() - 1.0).abs() < 1e-9);
    }

    #[test]
    fn colours_become_linear_reflectance_clamped() {
        let text = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0 255 255 255\n1 0 0 128 0 0\n0 1 0 0 0 0\n3 0 1 2\n";
        let (m, warnings) = parse(text.as_bytes()).unwrap();
        let vr = m.vertex_reflectance().unwrap();
        assert_eq!(vr[0].0, [0.95; 3]);
        assert!((vr[1].0[0] - crate::mesh::srgb_to_linear(128.0 / 255.0)).abs() < 1e-6);
        assert!(
            warnings.iter().any(|w| w.contains("clamped")),
            "{warnings:?}"
        );
    }

    #[test]
    fn bad_files_are_refused_clearly() {
        let trunc = format!(
            "{HEADER}element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n"
        );
        let e = parse(trunc.as_bytes()).unwrap_err().to_string();
        assert!(e.starts_with("t.ply:"), "{e}");
        let out = format!(
            "{HEADER}element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 9\n"
        );
        let e = parse(out.as_bytes()).unwrap_err().to_string();
        assert!(e.contains("face 0 uses vertex 9"), "{e}");
        let e = parse(b"plx\nnonsense\n").unwrap_err().to_string();
        assert!(e.starts_with("t.ply: bad PLY data"), "{e}");
        let noface = format!("{HEADER}end_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n");
        let e = parse(noface.as_bytes()).unwrap_err().to_string();
        assert!(e.contains("no face element"), "{e}");
        let nan = format!(
            "{HEADER}element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 nan 0\n1 1 0\n0 1 0\n3 0 1 2\n"
        );
        let e = parse(nan.as_bytes()).unwrap_err().to_string();
        assert!(e.contains("non-finite") || e.contains("bad PLY"), "{e}");
    }
}
