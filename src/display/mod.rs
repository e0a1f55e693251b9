//! Display (report §3.5; DESIGN §3 "Vertex radiosity"): the vector irradiance map, the
//! per-vertex output table and the CSV files of DESIGN §4. Software rendering and the other
//! exports (PNG/EXR/HDR images, PLY/glTF meshes) come with the irradiance-map issue.

mod csv;
mod export;
mod irradiance_map;
mod render;
mod vertex_table;

pub use csv::{
    ExtraColumns, PROBE_CSV_HEADER, Probe, STANDARD_ERROR_COLUMNS, VERTEX_CSV_HEADER,
    default_probes_out, parse_probes, read_probes, write_probe_csv, write_vertex_csv,
};
pub use export::{vertex_exposure, write_glb, write_radiosity_ply};
pub use irradiance_map::{IrradianceMap, LeafData, MapElement};
pub use render::{CREASE_COS, Image, automatic_camera, automatic_exposure, render, write_image};
pub use vertex_table::{FaceRef, VertexRow, VertexTable};
