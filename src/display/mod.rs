//! Display (report §3.5): the software renderer with its images (PNG, OpenEXR, Radiance
//! HDR), the GPU renderer's scene (and, with the `gpu` feature, the renderer itself) and
//! the PLY/glTF mesh exports with vertex colours, all drawn from a
//! [`crate::solution::IrradianceMap`] (or, for images, from the final gather:
//! [`GatherImage`]); and the presentation of measurements, line charts
//! ([`chart`], PNG and SVG) and tables ([`table`], CSV and Markdown).

pub mod chart;
mod export;
#[cfg(feature = "gpu")]
pub mod gpu;
mod gpu_scene;
mod render;
mod render_gathered;
pub mod table;

pub use export::{vertex_exposure, write_glb, write_radiosity_ply};
pub use gpu_scene::{
    GpuScene, GpuVertex, HARMONIC_SLOTS, LEAF_SLOTS, MONOMIALS, NO_LEAF,
    evaluate_harmonics_polynomial, evaluate_polynomial, gpu_scene,
};
pub use render::{CREASE_COS, Image, automatic_camera, automatic_exposure, render, write_image};
pub use render_gathered::{GatherImage, ImageGatherStats, VERTEX_SHADED_PIXELS};
