//! Triangle meshes, materials and scenes; loading and validating OBJ/MTL, PLY and TOML
//! scene files; the built-in scenes of DESIGN §5.
//!
//! Data flows one way out of this module: later stages read a [`Scene`] and never change
//! it.

mod material;
mod scene;
mod trimesh;

pub use material::{srgb_to_linear, Material, Rgb, DEFAULT_REFLECTANCE, MAX_VERTEX_REFLECTANCE};
pub use scene::{Camera, Instance, Model, Scene, Similarity, VertexBlock};
pub use trimesh::{Aabb, Mesh, MeshParts, DEGENERATE_RELATIVE_AREA};
