//! The solved answer and its files: the vector [`IrradianceMap`] (a solve's leaves with the
//! queries E(x), b(x) and the vertex irradiance), the `.irrmap` file, the per-vertex
//! [`VertexTable`] and the CSV files of the command-line contract (per-vertex values,
//! probes in and out).
//!
//! ```no_run
//! # fn main() -> hofcr::Result<()> {
//! use hofcr::solution::{IrradianceMap, VertexTable, read_irrmap, write_vertex_csv};
//! let scene = hofcr::mesh::load_scene("builtin:cornell")?;
//! let file = read_irrmap("cornell.irrmap".as_ref())?;
//! file.check_scene(&scene)?;
//! let map: &IrradianceMap = &file.map;
//! let table = VertexTable::new(&scene);
//! write_vertex_csv("out.csv".as_ref(), &table, &map.vertex_irradiance(&table), None)?;
//! # Ok(()) }
//! ```

mod csv;
mod geometry_hash;
mod irradiance_map;
mod irrmap;
mod vertex_table;

pub use csv::{
    ExtraColumns, OBJECT_COLUMN, PROBE_CSV_HEADER, Probe, STANDARD_ERROR_COLUMNS,
    VERTEX_CSV_HEADER, csv_field, default_probes_out, parse_probes, read_probes, write_probe_csv,
    write_vertex_csv,
};
pub use geometry_hash::scene_geometry_hash;
pub use irradiance_map::{IrradianceMap, probe_irradiance};
pub use irrmap::{
    IRRMAP_MAGIC, IRRMAP_VERSION, IrrmapFile, parse_irrmap, read_irrmap, write_irrmap,
};
pub use vertex_table::{FaceRef, VertexRow, VertexTable};
