//! # hofcr — hierarchical higher-order face cluster radiosity
//!
//! Diffuse global illumination for scenes holding highly tessellated objects, after
//! Borgo, Cignoni and Gobbetti's technical report on hierarchical higher-order face cluster
//! radiosity (`shared/paper/hhfcr-report.txt`), with the corrections of `shared/DESIGN.md`.
//!
//! The pipeline flows one way through the modules: [`mesh`] (scenes and files) →
//! [`cluster`] (face cluster hierarchy) → [`basis`], [`transport`], [`visibility`],
//! [`oracle`] → [`solver`] → [`display`]; [`reference`] holds the independent checks.
#![warn(missing_docs)]

pub mod basis;
pub mod cluster;
pub mod container;
pub mod display;
pub mod error;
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
pub mod solution;
pub mod solver;
pub mod storage;
pub mod transport;
pub mod visibility;

pub use error::{Error, Result};
pub use rgb::Rgb;
