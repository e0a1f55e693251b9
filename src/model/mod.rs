//! Model files and the scene loader that reads them: the `.hfc` model file (a mesh with its
//! face cluster hierarchy, memory-mapped) and [`load_scene`], which reads every SCENE of the
//! command-line contract — built-ins, `.obj`, `.ply`, `.toml` and `.hfc` — and keeps the
//! hierarchies that came with `.hfc` models so that they are not built again.
//!
//! This module sits above [`crate::mesh`] (scenes, mesh formats) and [`crate::cluster`]
//! (hierarchies): a `.hfc` file holds both.
//!
//! ```no_run
//! # fn main() -> hofcr::Result<()> {
//! use hofcr::cluster::ClusterWeights;
//! use hofcr::solver::{PreparedScene, SolveOptions};
//! let loaded = hofcr::model::load_scene("statue-room.toml")?;
//! let options = SolveOptions::default();
//! let prepared = PreparedScene::with_prebuilt(
//!     &loaded.scene,
//!     &loaded.prebuilt,
//!     &options,
//!     &ClusterWeights::default(),
//!     &mut |_, _| {},
//! )?;
//! # let _ = prepared; Ok(()) }
//! ```

mod hfc;

pub use hfc::{
    HFC_MAGIC, HFC_VERSION, HfcFile, HfcSection, hfc_model, parse_hfc, read_hfc, write_hfc,
};

use crate::cluster::PrebuiltHierarchy;
use crate::error::{Result, Source};
use crate::mesh::{ForeignModel, Scene};
use std::path::Path;

/// A scene as loaded, with the cluster hierarchies its `.hfc` models brought.
#[derive(Clone, Debug)]
pub struct LoadedScene {
    /// The scene.
    pub scene: Scene,
    /// Per model of `scene`, its hierarchy when a `.hfc` file brought one (pass it to
    /// [`crate::cluster::build_scene`] or [`crate::solver::PreparedScene::with_prebuilt`]).
    pub prebuilt: Vec<Option<PrebuiltHierarchy>>,
}

/// Loads a SCENE: `builtin:NAME[:TRIANGLES]`, or a path to an `.obj` (with its `.mtl`),
/// `.ply`, `.toml` scene file or `.hfc` model file (memory-mapped, its cluster hierarchy
/// kept in [`LoadedScene::prebuilt`]). Warnings are collected in the scene's `warnings`.
pub fn load_scene(spec: &str) -> Result<LoadedScene> {
    let mut found: Vec<(Source, PrebuiltHierarchy)> = Vec::new();
    let scene = crate::mesh::load_scene_with(spec, &mut |path: &Path| {
        let is_hfc = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("hfc"));
        is_hfc.then(|| {
            let file = read_hfc(path)?;
            found.push((file.model.source.clone(), file.prebuilt()));
            Ok(ForeignModel {
                model: file.model,
                vertex_count: file.source_vertex_count,
                unused: file.unused,
            })
        })
    })?;
    // Each .hfc file adds exactly one model, whose source is the file.
    let prebuilt = scene
        .models
        .iter()
        .map(|m| {
            found
                .iter()
                .find(|(source, _)| *source == m.source)
                .map(|(_, p)| p.clone())
        })
        .collect();
    Ok(LoadedScene { scene, prebuilt })
}
