//! Triangle meshes, materials and scenes; loading and validating OBJ/MTL, PLY, TOML and
//! glTF scene files; the built-in scenes of `docs/VALIDATION.md` "Scenes".
//!
//! Data flows one way out of this module: later stages read a [`Scene`] and never change
//! it.

mod builtin;
mod gltf_scene;
mod material;
mod obj;
mod ply;
mod scene;
mod toml_scene;
mod trimesh;

pub use builtin::{BUILTIN_NAMES, builtin_scene, sculpture_surface};
pub use gltf_scene::{parse_gltf_scene, read_gltf_scene};
pub use material::{
    DEFAULT_REFLECTANCE, MAX_VERTEX_REFLECTANCE, Material, Rgb, linear_to_srgb8, srgb_to_linear,
};
pub use obj::{ObjFile, parse_mtl, parse_obj, read_mtl, read_obj, write_obj};
pub use ply::{PlyEncoding, parse_ply, read_ply, write_ply};
pub use scene::{Camera, Instance, Model, Scene, Similarity, VertexBlock};
pub use toml_scene::{parse_toml_scene, read_toml_scene};
pub(crate) use trimesh::StoredMesh;
pub use trimesh::{Aabb, DEGENERATE_RELATIVE_AREA, Mesh, MeshParts};

use crate::error::{Error, Result, Source};
use std::path::Path;
use std::sync::Arc;

/// Loads a SCENE argument of the command-line contract: `builtin:NAME[:TRIANGLES]`, or a
/// path to an `.obj` (with its `.mtl`), `.ply`, `.toml`, `.gltf` or `.glb` scene file.
/// Warnings (missing MTL, clamped colours, dropped degenerate triangles, no emitter, glTF
/// features ignored) are collected in
/// [`Scene::warnings`]. `.hfc` model files (and TOML scenes that place them) are read by
/// [`crate::model::load_scene`], which also keeps their cluster hierarchies.
pub fn load_scene(spec: &str) -> Result<Scene> {
    load_scene_with(spec, &mut |_| None)
}

/// A model file of a format this module does not read (a `.hfc` model file), read by the
/// caller's [`ForeignReader`]: the model and what its output block needs.
pub struct ForeignModel {
    /// The model.
    pub model: Model,
    /// The vertex count of the source's vertex list (the file's CSV block).
    pub vertex_count: u32,
    /// The source vertices no face uses: index and position.
    pub unused: Vec<(u32, glam::Vec3)>,
}

/// Reads the model files whose extension this module does not know: `Some` when it reads
/// `path`, `None` when it does not.
pub type ForeignReader<'a> = dyn FnMut(&Path) -> Option<Result<ForeignModel>> + 'a;

/// [`load_scene`], with `foreign` reading the model files of other formats (as a scene of
/// their own, or placed by a TOML scene).
pub fn load_scene_with(spec: &str, foreign: &mut ForeignReader<'_>) -> Result<Scene> {
    let mut scene = if let Some(rest) = spec.strip_prefix("builtin:") {
        builtin_scene(rest)?
    } else {
        let path = Path::new(spec);
        match extension(path).as_deref() {
            Some("obj") => single_file_scene(path, ModelFile::Obj(read_obj(path)?)),
            Some("ply") => single_file_scene(path, ModelFile::Ply(read_ply(path)?)),
            Some("toml") => toml_scene::read_toml_scene_with(path, foreign)?,
            Some("gltf" | "glb") => read_gltf_scene(path)?,
            _ => match foreign(path) {
                Some(model) => single_file_scene(path, ModelFile::Foreign(model?)),
                None => {
                    return Err(Error::Option(format!(
                        "{spec}: unknown scene type (expected .obj, .ply, .toml, .gltf, .glb, .hfc or builtin:NAME)"
                    )));
                }
            },
        }
    };
    scene.name = spec.to_string();
    scene.name_objects();
    scene.warn_degenerate();
    scene.check_emitters();
    Ok(scene)
}

/// The lower-cased extension of a path.
pub(crate) fn extension(path: &Path) -> Option<String> {
    path.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
}

/// A mesh file as loaded, before it is placed in a scene.
pub(crate) enum ModelFile {
    Obj(ObjFile),
    Ply((Mesh, Vec<String>)),
    Foreign(ForeignModel),
}

/// The models a mesh file added to a scene, with what its output block needs.
pub(crate) struct LoadedFile {
    /// Indices of the file's models in [`Scene::models`].
    pub models: Vec<u32>,
    /// The file's vertex count.
    pub vertex_count: u32,
    /// The vertices no face uses: file index and model-space position.
    pub unused: Vec<(u32, glam::Vec3)>,
    /// The file.
    pub source: Source,
}

/// Places every model of a loaded file in `scene` with one transform and an optional
/// material override, as one output block.
pub(crate) fn place_file(
    scene: &mut Scene,
    file: &LoadedFile,
    transform: Similarity,
    material_override: Option<Material>,
    name: &str,
) {
    let block = scene.blocks.len() as u32;
    scene.blocks.push(VertexBlock {
        name: name.to_string(),
        source: file.source.clone(),
        vertex_count: file.vertex_count,
        unused: file
            .unused
            .iter()
            .map(|&(i, p)| (i, transform.point(p)))
            .collect(),
    });
    for &m in &file.models {
        let mesh_name = scene.models[m as usize].mesh.name().to_string();
        let inst_name = if file.models.len() == 1 || mesh_name.is_empty() {
            name.to_string()
        } else {
            format!("{name}/{mesh_name}")
        };
        scene.instances.push(Instance {
            name: inst_name,
            model: m,
            transform,
            material_override: material_override.clone(),
            block,
        });
    }
}

fn single_file_scene(path: &Path, file: ModelFile) -> Scene {
    let mut scene = Scene::default();
    let loaded = add_file_models(&mut scene, path, file);
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    place_file(&mut scene, &loaded, Similarity::IDENTITY, None, &name);
    scene
}

/// Adds the models of a loaded file to `scene`.
pub(crate) fn add_file_models(scene: &mut Scene, path: &Path, file: ModelFile) -> LoadedFile {
    let source = Source::path(path);
    match file {
        ModelFile::Obj(obj) => {
            scene.warnings.extend(obj.warnings);
            let models = obj
                .objects
                .into_iter()
                .map(|(mesh, map)| {
                    scene.add_model(Model {
                        mesh: Arc::new(mesh),
                        source: source.clone(),
                        source_vertices: Some(map),
                    })
                })
                .collect();
            LoadedFile {
                models,
                vertex_count: obj.vertex_count,
                unused: obj.unused,
                source,
            }
        }
        ModelFile::Ply((mesh, warnings)) => {
            scene.warnings.extend(warnings);
            let vertex_count = mesh.vertex_count() as u32;
            let unused = unused_vertices(&mesh);
            let m = scene.add_model(Model {
                mesh: Arc::new(mesh),
                source: source.clone(),
                source_vertices: None,
            });
            LoadedFile {
                models: vec![m],
                vertex_count,
                unused,
                source,
            }
        }
        ModelFile::Foreign(file) => {
            let m = scene.add_model(file.model);
            LoadedFile {
                models: vec![m],
                vertex_count: file.vertex_count,
                unused: file.unused,
                source,
            }
        }
    }
}

/// The vertices of `mesh` that no triangle uses, with their positions.
pub(crate) fn unused_vertices(mesh: &Mesh) -> Vec<(u32, glam::Vec3)> {
    let mut used = vec![false; mesh.vertex_count()];
    for &v in mesh.triangles().iter().flatten() {
        used[v as usize] = true;
    }
    used.iter()
        .enumerate()
        .filter(|(_, u)| !**u)
        .map(|(i, _)| (i as u32, mesh.positions()[i]))
        .collect()
}
