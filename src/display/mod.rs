//! Display (report §3.5; DESIGN §3 "Vertex radiosity"): the vector irradiance map and its
//! `.irrmap` file, the per-vertex output table, the CSV files of DESIGN §4, the software
//! renderer with its images (PNG, OpenEXR, Radiance HDR) and the PLY/glTF mesh exports.

mod csv;
mod export;
#[cfg(feature = "gpu")]
pub mod gpu;
mod gpu_scene;
mod irradiance_map;
mod irrmap;
mod render;
mod vertex_table;

pub use csv::{
    ExtraColumns, PROBE_CSV_HEADER, Probe, STANDARD_ERROR_COLUMNS, VERTEX_CSV_HEADER,
    default_probes_out, parse_probes, read_probes, write_probe_csv, write_vertex_csv,
};
pub use export::{vertex_exposure, write_glb, write_radiosity_ply};
pub use gpu_scene::{
    GpuScene, GpuVertex, LEAF_SLOTS, MONOMIALS, NO_LEAF, evaluate_polynomial, gpu_scene,
};
pub use irradiance_map::{IrradianceMap, LeafData, MapElement, probe_irradiance};
pub use irrmap::{
    IRRMAP_MAGIC, IRRMAP_VERSION, IrrmapFile, parse_irrmap, read_irrmap, scene_geometry_hash,
    write_irrmap,
};
pub use render::{CREASE_COS, Image, automatic_camera, automatic_exposure, render, write_image};
pub use vertex_table::{FaceRef, VertexRow, VertexTable};
