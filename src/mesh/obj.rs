//! Wavefront OBJ (with MTL materials) reading and writing.
//!
//! We read `v`/`f`/`o`/`g`/`usemtl`/`mtllib` ourselves, so that every vertex keeps its file
//! index (tobj re-indexes each object's positions in first-use order, which would break the
//! CSV contract of `docs/CLI.md`), and let `tobj` parse the MTL files. Each `o` or `g` object is
//! one model. Polygons are fan-triangulated.

use super::material::{MAX_VERTEX_REFLECTANCE, Material, OVERRIDABLE, Rgb, srgb_to_linear};
use super::trimesh::{Mesh, MeshParts};
use crate::error::{Error, Result, Source};
use crate::output::{io_err, write_atomic};
use glam::Vec3;
use std::io::{BufRead, BufReader};
use std::path::Path;

/// An OBJ file as loaded: one mesh per object, each with the map from its vertices to the
/// file's `v` lines.
#[derive(Debug)]
pub struct ObjFile {
    /// The objects in file order: the mesh and, for each of its vertices, the 0-based index
    /// of its `v` line.
    pub objects: Vec<(Mesh, Vec<u32>)>,
    /// Number of `v` lines.
    pub vertex_count: u32,
    /// The vertices no face uses: index and position.
    pub unused: Vec<(u32, Vec3)>,
    /// Warnings (no MTL, clamped vertex colours, ...).
    pub warnings: Vec<String>,
}

struct ObjectInProgress {
    name: String,
    faces: Vec<[u32; 3]>,
    face_materials: Vec<u32>,
}

impl ObjectInProgress {
    fn new(name: String) -> Self {
        ObjectInProgress {
            name,
            faces: Vec::new(),
            face_materials: Vec::new(),
        }
    }
}

/// Reads an OBJ file and the MTL files it names (relative to the OBJ's folder).
pub fn read_obj(path: &Path) -> Result<ObjFile> {
    let bytes = std::fs::read(path).map_err(|e| Error::read(path, e))?;
    let text = String::from_utf8_lossy(&bytes);
    let dir = path.parent().unwrap_or(Path::new("."));
    parse_obj(&Source::path(path), &text, |name| read_mtl(&dir.join(name)))
}

/// Reads one MTL file with `tobj` and validates its materials: Kd is the reflectance
/// (refused outside [0, 1)), Ke the emittance in W/m² (refused when negative).
pub fn read_mtl(path: &Path) -> Result<Vec<Material>> {
    let file = std::fs::File::open(path).map_err(|e| Error::read(path, e))?;
    parse_mtl(&Source::path(path), BufReader::new(file))
}

/// Parses MTL data with `tobj` and validates its materials as [`read_mtl`] does; `source`
/// names it in errors.
pub fn parse_mtl(source: &Source, mut reader: impl BufRead) -> Result<Vec<Material>> {
    let mut bytes = Vec::new();
    reader
        .read_to_end(&mut bytes)
        .map_err(|e| Error::invalid(source, format!("cannot read the material file: {e}")))?;
    check_mtl_colours(source, &String::from_utf8_lossy(&bytes))?;
    let (mats, _) = tobj::load_mtl_buf(&mut bytes.as_slice())
        .map_err(|e| Error::invalid(source, format!("cannot parse the material file: {e:?}")))?;
    mats.into_iter()
        .map(|m| {
            let mat = Material {
                name: m.name,
                reflectance: Rgb(m.diffuse.unwrap_or([super::DEFAULT_REFLECTANCE; 3])),
                emittance: Rgb(m.emissive.unwrap_or([0.0; 3])),
            };
            mat.validate(source)?;
            Ok(mat)
        })
        .collect()
}

/// Refuses a colour statement (`Ka`, `Kd`, `Ks`, `Ke`) with fewer than three values, naming
/// the line: `tobj` 4.0 panics on those (its `parse_float3` unwraps a short list). Lines are
/// split and the keyword found as `tobj` does.
fn check_mtl_colours(source: &Source, text: &str) -> Result<()> {
    for (lineno, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        if let Some(k @ ("Ka" | "Kd" | "Ks" | "Ke")) = words.next() {
            let n = words.take(3).count();
            if n < 3 {
                return Err(Error::syntax(
                    source,
                    lineno + 1,
                    format!("{k} needs 3 values (r g b), got {n}"),
                ));
            }
        }
    }
    Ok(())
}

/// Parses OBJ text. `load_mtl` reads a named MTL library.
pub fn parse_obj(
    source: &Source,
    text: &str,
    mut load_mtl: impl FnMut(&str) -> Result<Vec<Material>>,
) -> Result<ObjFile> {
    let mut positions: Vec<Vec3> = Vec::new();
    let mut colours: Vec<Rgb> = Vec::new();
    let mut materials: Vec<Material> = Vec::new();
    let mut current_material: Option<u32> = None;
    let mut saw_mtllib = false;
    let mut objects: Vec<ObjectInProgress> = Vec::new();
    let mut current = ObjectInProgress::new(String::new());
    let mut polygon: Vec<u32> = Vec::new();
    let mut default_material_used = false;

    for (lineno, raw) in text.lines().enumerate() {
        let line_no = lineno + 1;
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let mut tokens = line.split_ascii_whitespace();
        // `line` is non-empty after trimming, so there is a first token.
        let keyword = tokens.next().unwrap_or("");
        match keyword {
            "v" => {
                let vals: Vec<&str> = tokens.collect();
                if !(3..=7).contains(&vals.len()) || vals.len() == 5 {
                    return Err(Error::syntax(
                        source,
                        line_no,
                        format!(
                            "a vertex needs 3 coordinates (optionally a weight or r g b), got {}",
                            vals.len()
                        ),
                    ));
                }
                let mut f = [0.0f32; 6];
                for (i, v) in vals.iter().enumerate().take(6) {
                    f[i] = v.parse::<f32>().map_err(|_| {
                        Error::syntax(source, line_no, format!("'{v}' is not a number"))
                    })?;
                }
                let p = Vec3::new(f[0], f[1], f[2]);
                if !p.is_finite() {
                    return Err(Error::syntax(
                        source,
                        line_no,
                        format!("vertex {} has a non-finite coordinate", positions.len() + 1),
                    ));
                }
                positions.push(p);
                if vals.len() >= 6 {
                    colours.push(Rgb([f[3], f[4], f[5]]));
                }
            }
            "f" => {
                polygon.clear();
                let n = positions.len() as i64;
                for tok in tokens {
                    let idx_str = tok.split('/').next().unwrap_or("");
                    let idx: i64 = idx_str.parse().map_err(|_| {
                        Error::syntax(source, line_no, format!("'{tok}' is not a vertex index"))
                    })?;
                    let resolved = if idx > 0 { idx - 1 } else { n + idx };
                    if idx == 0 || resolved < 0 || resolved >= n {
                        return Err(Error::syntax(
                            source,
                            line_no,
                            format!(
                                "face index {idx} is out of range ({n} vertices defined before this line)"
                            ),
                        ));
                    }
                    polygon.push(resolved as u32);
                }
                if polygon.len() < 3 {
                    return Err(Error::syntax(
                        source,
                        line_no,
                        format!("a face needs at least 3 vertices, got {}", polygon.len()),
                    ));
                }
                let mat = match current_material {
                    Some(m) => m,
                    None => {
                        default_material_used = true;
                        u32::MAX
                    }
                };
                for k in 1..polygon.len() - 1 {
                    current.faces.push([polygon[0], polygon[k], polygon[k + 1]]);
                    current.face_materials.push(mat);
                }
            }
            "o" | "g" => {
                let name = tokens.collect::<Vec<_>>().join(" ");
                if current.faces.is_empty() {
                    current.name = name;
                } else {
                    objects.push(std::mem::replace(&mut current, ObjectInProgress::new(name)));
                }
            }
            "usemtl" => {
                let name = tokens.collect::<Vec<_>>().join(" ");
                let idx = materials
                    .iter()
                    .position(|m| m.name == name)
                    .ok_or_else(|| {
                        Error::syntax(
                            source,
                            line_no,
                            if saw_mtllib {
                                format!(
                                    "material '{name}' is not defined in the material libraries"
                                )
                            } else {
                                format!("material '{name}' used but no mtllib line precedes it")
                            },
                        )
                    })?;
                current_material = Some(idx as u32);
            }
            "mtllib" => {
                saw_mtllib = true;
                let names: Vec<&str> = tokens.collect();
                if names.is_empty() {
                    return Err(Error::syntax(source, line_no, "mtllib names no file"));
                }
                for name in names {
                    materials.extend(load_mtl(name)?);
                }
            }
            "vt" | "vn" | "vp" | "s" | "l" | "p" | "mg" | "cstype" | "deg" | "bmat" | "step"
            | "curv" | "curv2" | "surf" | "parm" | "trim" | "hole" | "scrv" | "sp" | "end"
            | "con" | "lod" | "usemap" | "maplib" | "shadow_obj" | "trace_obj" | "ctech"
            | "stech" | "bevel" | "c_interp" | "d_interp" => {}
            other => {
                return Err(Error::syntax(
                    source,
                    line_no,
                    format!("unknown OBJ statement '{other}'"),
                ));
            }
        }
    }
    if !current.faces.is_empty() || objects.is_empty() {
        objects.push(current);
    }

    let mut warnings = Vec::new();
    if !saw_mtllib {
        warnings.push(format!(
            "{source}: no material library: using grey reflectance {}{OVERRIDABLE}",
            super::DEFAULT_REFLECTANCE
        ));
    } else if default_material_used {
        warnings.push(format!(
            "{source}: faces before the first usemtl get grey reflectance {}{OVERRIDABLE}",
            super::DEFAULT_REFLECTANCE
        ));
    }

    let vertex_reflectance = if colours.is_empty() {
        None
    } else if colours.len() != positions.len() {
        warnings.push(format!(
            "{source}: only {} of {} vertices have colours: vertex colours ignored",
            colours.len(),
            positions.len()
        ));
        None
    } else {
        let (refl, clamped) = colours_to_reflectance(source, colours.iter().map(|c| c.0))?;
        if clamped > 0 {
            warnings.push(clamp_warning(source, clamped));
        }
        Some(refl)
    };

    let vertex_count = positions.len() as u32;
    let mut used = vec![false; positions.len()];
    let mut meshes = Vec::with_capacity(objects.len());
    for obj in objects {
        let (mesh, map) = object_mesh(
            source,
            obj,
            &positions,
            vertex_reflectance.as_deref(),
            &materials,
        )?;
        for &v in &map {
            used[v as usize] = true;
        }
        meshes.push((mesh, map));
    }
    let unused = used
        .iter()
        .enumerate()
        .filter(|(_, u)| !**u)
        .map(|(i, _)| (i as u32, positions[i]))
        .collect();
    Ok(ObjFile {
        objects: meshes,
        vertex_count,
        unused,
        warnings,
    })
}

/// Builds one object's mesh: its used vertices in file order, its materials compacted.
fn object_mesh(
    source: &Source,
    obj: ObjectInProgress,
    positions: &[Vec3],
    vertex_reflectance: Option<&[Rgb]>,
    materials: &[Material],
) -> Result<(Mesh, Vec<u32>)> {
    let mut local = vec![u32::MAX; positions.len()];
    let mut map: Vec<u32> = obj.faces.iter().flatten().copied().collect();
    map.sort_unstable();
    map.dedup();
    for (l, &g) in map.iter().enumerate() {
        local[g as usize] = l as u32;
    }
    let triangles = obj
        .faces
        .iter()
        .map(|f| f.map(|g| local[g as usize]))
        .collect();
    let mut mat_map: Vec<u32> = obj.face_materials.clone();
    mat_map.sort_unstable();
    mat_map.dedup();
    let mesh_materials = mat_map
        .iter()
        .map(|&m| {
            if m == u32::MAX {
                Material::default_grey()
            } else {
                materials[m as usize].clone()
            }
        })
        .collect();
    let triangle_materials = obj
        .face_materials
        .iter()
        .map(|m| mat_map.binary_search(m).map(|i| i as u32).unwrap_or(0))
        .collect();
    let parts = MeshParts {
        name: obj.name,
        positions: map.iter().map(|&g| positions[g as usize]).collect(),
        triangles,
        triangle_materials,
        materials: mesh_materials,
        vertex_reflectance: vertex_reflectance
            .map(|vr| map.iter().map(|&g| vr[g as usize]).collect()),
    };
    Ok((Mesh::new(source, parts)?, map))
}

/// Converts sRGB colours (components in [0, 1]) to linear reflectance clamped to
/// [`MAX_VERTEX_REFLECTANCE`]; returns the reflectances and how many vertices were clamped.
pub(crate) fn colours_to_reflectance(
    source: &Source,
    colours: impl Iterator<Item = [f32; 3]>,
) -> Result<(Vec<Rgb>, usize)> {
    let mut clamped = 0;
    let mut out = Vec::new();
    for (i, c) in colours.enumerate() {
        if c.iter().any(|v| !v.is_finite() || *v < 0.0 || *v > 1.0) {
            return Err(Error::invalid(
                source,
                format!("vertex {i} colour {c:?} is outside [0, 1]"),
            ));
        }
        let lin = c.map(srgb_to_linear);
        if lin.iter().any(|&v| v > MAX_VERTEX_REFLECTANCE) {
            clamped += 1;
        }
        out.push(Rgb(lin.map(|v| v.min(MAX_VERTEX_REFLECTANCE))));
    }
    Ok((out, clamped))
}

/// The warning for clamped vertex colours.
pub(crate) fn clamp_warning(source: &Source, clamped: usize) -> String {
    format!(
        "{source}: {clamped} vertex colour{} brighter than reflectance {MAX_VERTEX_REFLECTANCE} \
         clamped (a reflectance near 1 makes the solution diverge)",
        if clamped == 1 { "" } else { "s" }
    )
}

/// Writes `mesh` as an OBJ at `path` (one object, named after the mesh) and its materials as
/// a sibling `.mtl`, both atomically. Coordinates are written with Rust's shortest
/// round-trip formatting, so reading the file back gives the same f32 values.
pub fn write_obj(path: &Path, mesh: &Mesh) -> Result<()> {
    let mtl_path = path.with_extension("mtl");
    let mtl_name = mtl_path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    write_atomic(&mtl_path, |w| {
        let err = io_err(&mtl_path);
        for m in mesh.materials() {
            let [r, g, b] = m.reflectance.0;
            let [er, eg, eb] = m.emittance.0;
            writeln!(w, "newmtl {}\nKd {r} {g} {b}\nKe {er} {eg} {eb}\n", m.name).map_err(&err)?;
        }
        Ok(())
    })?;
    write_atomic(path, |w| {
        let err = io_err(path);
        writeln!(w, "# written by hofcr\nmtllib {mtl_name}").map_err(&err)?;
        if !mesh.name().is_empty() {
            writeln!(w, "o {}", mesh.name()).map_err(&err)?;
        }
        for p in mesh.positions() {
            writeln!(w, "v {} {} {}", p.x, p.y, p.z).map_err(&err)?;
        }
        let mut last = u32::MAX;
        for (tri, &m) in mesh.triangles().iter().zip(mesh.triangle_materials()) {
            if m != last {
                writeln!(w, "usemtl {}", mesh.materials()[m as usize].name).map_err(&err)?;
                last = m;
            }
            writeln!(w, "f {} {} {}", tri[0] + 1, tri[1] + 1, tri[2] + 1).map_err(&err)?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<ObjFile> {
        parse_obj(&Source("t.obj".into()), text, |_| {
            Ok(vec![Material {
                name: "lamp".into(),
                reflectance: Rgb::splat(0.2),
                emittance: Rgb::splat(5.0),
            }])
        })
    }

    #[test]
    fn keeps_file_vertex_order_across_objects() {
        let text =
            "v 9 9 9\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 5 5\nv 1 1 0\no a\nf 3 2 4\no b\nf 3 6 4\n";
        let obj = parse(text).unwrap();
        assert_eq!(obj.objects.len(), 2);
        assert_eq!(obj.vertex_count, 6);
        assert_eq!(obj.objects[0].1, vec![1, 2, 3]);
        assert_eq!(obj.objects[1].1, vec![2, 3, 5]);
        let unused: Vec<u32> = obj.unused.iter().map(|u| u.0).collect();
        assert_eq!(unused, vec![0, 4]);
        // The local triangle keeps its winding through the remap.
        let (m, map) = &obj.objects[0];
        let t = m.triangles()[0].map(|l| map[l as usize]);
        assert_eq!(t, [2, 1, 3]);
    }

    #[test]
    fn fan_triangulates_and_resolves_negative_indices() {
        let obj = parse("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf -4/1/1 -3//2 -2 -1\n").unwrap();
        assert_eq!(obj.objects[0].0.triangles(), &[[0, 1, 2], [0, 2, 3]]);
        assert!(obj.warnings.iter().any(|w| w.contains("no material")));
    }

    #[test]
    fn syntax_errors_name_the_line() {
        let e = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("t.obj:4:") && e.contains("out of range"),
            "{e}"
        );
        let e = parse("v 0 0 zero\n").unwrap_err().to_string();
        assert!(
            e.starts_with("t.obj:1:") && e.contains("not a number"),
            "{e}"
        );
        let e = parse("v 0 0 0\nf 1 1\n").unwrap_err().to_string();
        assert!(e.contains("at least 3"), "{e}");
        let e = parse("v 0 0 nan\n").unwrap_err().to_string();
        assert!(e.contains("non-finite"), "{e}");
        let e = parse("v 0 0 0\nusemtl x\n").unwrap_err().to_string();
        assert!(e.starts_with("t.obj:2:") && e.contains("no mtllib"), "{e}");
        let e = parse("bogus 1 2\n").unwrap_err().to_string();
        assert!(e.contains("unknown OBJ statement"), "{e}");
        let e = parse("v 0 0 0\n").unwrap_err().to_string();
        assert!(e.contains("no faces"), "{e}");
    }

    #[test]
    fn materials_are_compacted_per_object() {
        let obj = parse("mtllib a.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl lamp\nf 1 2 3\n").unwrap();
        let m = &obj.objects[0].0;
        assert_eq!(m.materials().len(), 1);
        assert!(m.material_of(0).is_emitter());
        assert!(obj.warnings.is_empty());
    }
}
