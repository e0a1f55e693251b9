//! The TOML scene file of `docs/CLI.md`: `[[object]]` entries (a mesh path relative to the file,
//! or a `rectangle`), `[[light]]` emissive rectangles and an optional `[camera]`.
//!
//! ```toml
//! [[object]]
//! mesh = "../../shared/data/venus.ply"   # relative to this file
//! translate = [0.0, 0.0, 0.0]
//! rotate = [0.0, 0.0, 90.0]              # degrees, applied X then Y then Z
//! scale = 1.0                            # uniform only
//! material = { reflectance = [0.8, 0.78, 0.74] }   # optional override
//!
//! [[object]]                             # a flat wall: front faces edge_u × edge_v
//! name = "floor"
//! rectangle = { corner = [-1, -1, 0], edge_u = [2, 0, 0], edge_v = [0, 2, 0], subdivisions = 16 }
//! material = { reflectance = [0.7, 0.7, 0.7] }
//!
//! [[light]]                              # emits towards edge_u × edge_v
//! corner = [0.2, -0.3, 1.4]
//! edge_u = [0.0, 0.6, 0.0]
//! edge_v = [0.6, 0.0, 0.0]
//! emittance = [40.0, 40.0, 40.0]
//!
//! [camera]
//! eye = [3.0, 0.0, 0.6]
//! at = [0.0, 0.0, 0.0]
//! fov = 40.0                             # vertical, degrees; `up` defaults to +z
//! ```
//!
//! A material override gives `reflectance` and/or `emittance`; an absent one takes the
//! default grey's value (ρ = 0.5, e = 0). A mesh file that several objects use is loaded once.
//! Objects and lights form the output blocks in file order.

use super::builtin::rectangle_grid;
use super::material::{Material, OVERRIDABLE, Rgb};
use super::scene::{Camera, Model, Scene, Similarity};
use super::trimesh::Mesh;
use super::{
    ForeignReader, LoadedFile, ModelFile, add_file_models, extension, place_file, read_obj,
    read_ply,
};
use crate::error::{Error, Result, Source};
use glam::Vec3;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    #[serde(default)]
    object: Vec<ObjectEntry>,
    #[serde(default)]
    light: Vec<LightEntry>,
    camera: Option<CameraEntry>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectEntry {
    name: Option<String>,
    mesh: Option<String>,
    rectangle: Option<RectangleEntry>,
    #[serde(default)]
    translate: [f32; 3],
    #[serde(default)]
    rotate: [f32; 3],
    scale: Option<ScaleEntry>,
    material: Option<MaterialEntry>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum ScaleEntry {
    Uniform(f32),
    PerAxis([f32; 3]),
}

#[derive(Deserialize)]
#[serde(untagged)]
enum Subdivisions {
    Same(u32),
    PerEdge([u32; 2]),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RectangleEntry {
    corner: [f32; 3],
    edge_u: [f32; 3],
    edge_v: [f32; 3],
    subdivisions: Option<Subdivisions>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LightEntry {
    name: Option<String>,
    corner: [f32; 3],
    edge_u: [f32; 3],
    edge_v: [f32; 3],
    emittance: [f32; 3],
    #[serde(default)]
    reflectance: [f32; 3],
    subdivisions: Option<Subdivisions>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MaterialEntry {
    reflectance: Option<[f32; 3]>,
    emittance: Option<[f32; 3]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraEntry {
    eye: [f32; 3],
    at: [f32; 3],
    up: Option<[f32; 3]>,
    #[serde(default = "default_fov")]
    fov: f32,
}

fn default_fov() -> f32 {
    40.0
}

/// The most cells a rectangle may be divided into along one edge.
const MAX_SUBDIVISIONS: u32 = 4096;

/// Reads a TOML scene file; mesh paths are relative to its folder.
pub fn read_toml_scene(path: &Path) -> Result<Scene> {
    read_toml_scene_with(path, &mut |_| None)
}

/// [`read_toml_scene`] with `foreign` reading the mesh files of other formats.
pub(crate) fn read_toml_scene_with(path: &Path, foreign: &mut ForeignReader<'_>) -> Result<Scene> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::read(path, e))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    parse_toml(&Source::path(path), &text, dir, foreign)
}

/// Parses the text of a TOML scene; `source` names it in errors, and the objects' mesh
/// paths are relative to `dir` (the folder of the file, for [`read_toml_scene`]).
pub fn parse_toml_scene(source: &Source, text: &str, dir: &Path) -> Result<Scene> {
    parse_toml(source, text, dir, &mut |_| None)
}

fn parse_toml(
    source: &Source,
    text: &str,
    dir: &Path,
    foreign: &mut ForeignReader<'_>,
) -> Result<Scene> {
    let source = source.clone();
    let file: SceneFile = toml::from_str(text).map_err(|e| {
        let line = e
            .span()
            .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1)
            .unwrap_or(1);
        Error::syntax(&source, line, e.message().replace('\n', " "))
    })?;
    let order = table_order(text);
    let mut scene = Scene::default();
    let mut cache: BTreeMap<PathBuf, LoadedFile> = BTreeMap::new();
    let (mut objects, mut lights) = (file.object.iter(), file.light.iter());
    let (mut n_obj, mut n_light) = (0usize, 0usize);
    // Headers give the interleaving; entries written as inline arrays have no header line
    // and follow in array order, objects first.
    let rest = std::iter::repeat_n(TableKind::Object, file.object.len())
        .chain(std::iter::repeat_n(TableKind::Light, file.light.len()));
    for kind in order.into_iter().chain(rest) {
        match kind {
            TableKind::Object => {
                let Some(obj) = objects.next() else { continue };
                n_obj += 1;
                add_object(&mut scene, &source, dir, n_obj, obj, &mut cache, foreign)?;
            }
            TableKind::Light => {
                let Some(light) = lights.next() else { continue };
                n_light += 1;
                add_light(&mut scene, &source, n_light, light)?;
            }
        }
    }
    if let Some(c) = file.camera {
        let cam = Camera {
            eye: Vec3::from(c.eye),
            at: Vec3::from(c.at),
            up: c.up.map(Vec3::from).unwrap_or(Vec3::Z),
            fov_deg: c.fov,
        };
        let dir = cam.at - cam.eye;
        if !(cam.eye.is_finite() && cam.at.is_finite() && cam.up.is_finite())
            || dir.length_squared() == 0.0
            || dir.cross(cam.up).length_squared() == 0.0
            || !(c.fov > 0.0 && c.fov < 180.0)
        {
            return Err(Error::invalid(
                &source,
                "camera: eye and at must differ, up must not be parallel to the view, \
                 fov must be in (0, 180) degrees",
            ));
        }
        scene.camera = Some(cam);
    }
    if scene.instances.is_empty() {
        return Err(Error::invalid(
            &source,
            "the scene has no objects and no lights",
        ));
    }
    Ok(scene)
}

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum TableKind {
    Object,
    Light,
}

/// The order of `[[object]]` and `[[light]]` headers in the file: TOML keeps each array's
/// order but not how two arrays interleave, and the output blocks follow the file (`docs/CLI.md`).
fn table_order(text: &str) -> Vec<TableKind> {
    text.lines()
        .filter_map(|l| {
            let l = l.split('#').next().unwrap_or("");
            let compact: String = l.chars().filter(|c| !c.is_whitespace()).collect();
            match compact.as_str() {
                "[[object]]" => Some(TableKind::Object),
                "[[light]]" => Some(TableKind::Light),
                _ => None,
            }
        })
        .collect()
}

fn material_override(m: &MaterialEntry) -> Material {
    let d = Material::default_grey();
    Material {
        name: "override".to_string(),
        reflectance: m.reflectance.map(Rgb).unwrap_or(d.reflectance),
        emittance: m.emittance.map(Rgb).unwrap_or(d.emittance),
    }
}

fn subdivisions(s: &Option<Subdivisions>, default: u32) -> [u32; 2] {
    match s {
        None => [default; 2],
        Some(Subdivisions::Same(n)) => [*n; 2],
        Some(Subdivisions::PerEdge(p)) => *p,
    }
}

fn check_subdivisions(source: &Source, what: &str, s: [u32; 2]) -> Result<()> {
    if s.iter().any(|&n| n == 0 || n > MAX_SUBDIVISIONS) {
        return Err(Error::invalid(
            source,
            format!("{what}: subdivisions must be between 1 and {MAX_SUBDIVISIONS}"),
        ));
    }
    Ok(())
}

fn add_object(
    scene: &mut Scene,
    source: &Source,
    dir: &Path,
    k: usize,
    obj: &ObjectEntry,
    cache: &mut BTreeMap<PathBuf, LoadedFile>,
    foreign: &mut ForeignReader<'_>,
) -> Result<()> {
    let what = format!("object {k}");
    let scale = match &obj.scale {
        None => 1.0,
        Some(ScaleEntry::Uniform(s)) => Scene::uniform_scale(source, &what, [*s; 3])?,
        Some(ScaleEntry::PerAxis(s)) => Scene::uniform_scale(source, &what, *s)?,
    };
    let transform = Similarity::new(
        Similarity::rotation_xyz_degrees(obj.rotate),
        scale,
        Vec3::from(obj.translate),
    )
    .map_err(|m| Error::invalid(source, format!("{what}: {m}")))?;
    let over = obj.material.as_ref().map(material_override);
    if let Some(m) = &over {
        m.validate(source)
            .map_err(|e| Error::invalid(source, format!("{what}: {}", strip_source(&e, source))))?;
    }
    match (&obj.mesh, &obj.rectangle) {
        (Some(mesh), None) => {
            let path = dir.join(mesh);
            let key = std::fs::canonicalize(&path).unwrap_or_else(|_| path.clone());
            if !cache.contains_key(&key) {
                let wrap = |e: Error| Error::invalid(source, format!("{what}: {e}"));
                let file = match extension(&path).as_deref() {
                    Some("obj") => ModelFile::Obj(read_obj(&path).map_err(wrap)?),
                    Some("ply") => ModelFile::Ply(read_ply(&path).map_err(wrap)?),
                    _ => match foreign(&path) {
                        Some(model) => ModelFile::Foreign(model.map_err(wrap)?),
                        None => {
                            return Err(Error::invalid(
                                source,
                                format!("{what}: mesh '{mesh}' is not an .obj, .ply or .hfc file"),
                            ));
                        }
                    },
                };
                let before = scene.warnings.len();
                let loaded = add_file_models(scene, &path, file);
                if over.is_some() {
                    let added = scene.warnings.split_off(before);
                    scene
                        .warnings
                        .extend(added.into_iter().filter(|w| !w.ends_with(OVERRIDABLE)));
                }
                cache.insert(key.clone(), loaded);
            }
            let name = obj.name.clone().unwrap_or_else(|| {
                path.file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default()
            });
            // Inserted just above when absent.
            if let Some(loaded) = cache.get(&key) {
                place_file(scene, loaded, transform, over, &name);
            }
            Ok(())
        }
        (None, Some(r)) => {
            let s = subdivisions(&r.subdivisions, 16);
            check_subdivisions(source, &what, s)?;
            let name = obj.name.clone().unwrap_or_else(|| format!("rectangle{k}"));
            let mat = over.clone().unwrap_or_else(Material::default_grey);
            let parts = rectangle_grid(
                &name,
                Vec3::from(r.corner),
                Vec3::from(r.edge_u),
                Vec3::from(r.edge_v),
                s[0],
                s[1],
                mat,
            );
            add_rectangle(scene, source, &what, &name, parts, transform)
        }
        _ => Err(Error::invalid(
            source,
            format!("{what}: give exactly one of 'mesh' and 'rectangle'"),
        )),
    }
}

fn add_light(scene: &mut Scene, source: &Source, k: usize, l: &LightEntry) -> Result<()> {
    let what = format!("light {k}");
    let mat = Material {
        name: format!("light{k}"),
        reflectance: Rgb(l.reflectance),
        emittance: Rgb(l.emittance),
    };
    mat.validate(source)
        .map_err(|e| Error::invalid(source, format!("{what}: {}", strip_source(&e, source))))?;
    let s = subdivisions(&l.subdivisions, 1);
    check_subdivisions(source, &what, s)?;
    let name = l.name.clone().unwrap_or_else(|| format!("light{k}"));
    let parts = rectangle_grid(
        &name,
        Vec3::from(l.corner),
        Vec3::from(l.edge_u),
        Vec3::from(l.edge_v),
        s[0],
        s[1],
        mat,
    );
    add_rectangle(scene, source, &what, &name, parts, Similarity::IDENTITY)
}

fn add_rectangle(
    scene: &mut Scene,
    source: &Source,
    what: &str,
    name: &str,
    parts: super::trimesh::MeshParts,
    transform: Similarity,
) -> Result<()> {
    let part_source = Source(format!("{source} [{what}]"));
    if !parts.positions.iter().all(|p| p.is_finite()) {
        return Err(Error::invalid(
            source,
            format!("{what}: corner and edges must be finite numbers"),
        ));
    }
    let mesh = Mesh::new(&part_source, parts).map_err(|_| {
        Error::invalid(
            source,
            format!("{what}: the rectangle is degenerate (edge_u and edge_v must be non-zero and not parallel)"),
        )
    })?;
    let loaded = LoadedFile {
        models: Vec::new(),
        vertex_count: mesh.vertex_count() as u32,
        unused: Vec::new(),
        source: part_source.clone(),
    };
    let m = scene.add_model(Model {
        mesh: Arc::new(mesh),
        source: part_source,
        source_vertices: None,
    });
    let loaded = LoadedFile {
        models: vec![m],
        ..loaded
    };
    place_file(scene, &loaded, transform, None, name);
    Ok(())
}

/// The message of `e` without its leading "SOURCE: ", to re-prefix it with more context.
fn strip_source(e: &Error, source: &Source) -> String {
    let s = e.to_string();
    s.strip_prefix(&format!("{source}: "))
        .map(str::to_string)
        .unwrap_or(s)
}
