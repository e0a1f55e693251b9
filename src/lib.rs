//! # hofcr — hierarchical higher-order face cluster radiosity
//!
//! Diffuse global illumination for scenes holding highly tessellated objects, after
//! Borgo, Cignoni and Gobbetti's technical report on hierarchical higher-order face cluster
//! radiosity (`../shared/paper/hhfcr-report.txt`), with the corrections derived in
//! `docs/MATH.md`.
//!
//! The pipeline flows one way through the modules (`docs/ARCHITECTURE.md`): [`mesh`] (scenes
//! and mesh files) → [`cluster`] (face cluster hierarchies) → [`model`] (`.hfc` model files
//! and the scene loader) → [`basis`], [`visibility`], [`transport`], [`oracle`] → [`solver`]
//! (one front door, [`solver::PreparedScene::run`]) → [`solution`] (the irradiance map and
//! its files) → [`display`] (images, exports) and [`reference`](mod@reference) (the independent checks).
//!
//! ```no_run
//! # fn main() -> hofcr::Result<()> {
//! use hofcr::basis::BasisPair;
//! use hofcr::cluster::ClusterWeights;
//! use hofcr::solution::{IrradianceMap, VertexTable, write_vertex_csv};
//! use hofcr::solver::{PreparedScene, SolveOptions};
//! let loaded = hofcr::model::load_scene("builtin:cornell")?;
//! let options = SolveOptions::default();
//! let prepared = PreparedScene::with_prebuilt(
//!     &loaded.scene,
//!     &loaded.prebuilt,
//!     &options,
//!     &ClusterWeights::default(),
//!     &mut |_, _| {},
//! )?;
//! let solved = prepared.run(BasisPair::ConstantLinear, &options, None, &mut |_| {})?;
//! let map = IrradianceMap::from(solved.leaves);
//! let table = VertexTable::new(&loaded.scene);
//! write_vertex_csv("cornell.csv".as_ref(), &table, &map.vertex_irradiance(&table), None)?;
//! # Ok(()) }
//! ```
#![warn(missing_docs)]

pub mod bake;
pub mod basis;
pub mod cluster;
pub mod container;
pub mod display;
pub mod error;
pub mod final_gather;
pub mod heap;
#[cfg(test)]
mod layering;
pub mod mesh;
pub mod model;
pub mod oracle;
pub mod output;
mod prefetch;
pub mod reference;
pub mod rgb;
pub mod sampling;
pub mod solution;
pub mod solver;
pub mod storage;
pub mod transport;
pub mod visibility;

pub use error::{Error, Result};
pub use rgb::Rgb;
