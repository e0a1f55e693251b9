//! The `.hfc` model file: one model — its mesh, materials, per-vertex reflectance, the map
//! back to its source's vertex list, and its face cluster hierarchy — written by
//! [`write_hfc`] (`hofcr cluster MESH --out MODEL.hfc`) and opened by [`read_hfc`], which
//! memory-maps it and uses its tables in place ([`crate::storage::Table`]), after checking
//! the container ([`crate::container`]), every section and every index, so that nothing can
//! panic later. [`hfc_model`] says whether a scene is one model a file can hold. The layout
//! and the checks are in `docs/FORMATS.md` ".hfc model file"; any failure is an
//! [`Error::Invalid`] naming the file and the problem.

use crate::cluster::tables::{NONE, Node};
use crate::cluster::{
    ClusterHierarchy, ClusterWeights, MAX_TRIANGLES, MaterialBounds, PrebuiltHierarchy,
};
use crate::container::{ChecksumWriter, Decoder, Format};
use crate::error::{Error, Result, Source};
use crate::mesh::{Material, Mesh, Model, Scene, StoredMesh, VertexBlock};
use crate::output::{io_err, write_atomic};
use crate::rgb::Rgb;
use crate::storage::Table;
use bytemuck::Pod;
use glam::Vec3;
use memmap2::Mmap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The first eight bytes of every `.hfc` file.
pub const HFC_MAGIC: [u8; 8] = *b"HOFCRHFC";

/// The format version this build writes and reads.
pub const HFC_VERSION: u32 = 1;

/// The container of the format.
const HFC: Format = Format {
    magic: HFC_MAGIC,
    version: HFC_VERSION,
    noun: ".hfc model file",
    extension: ".hfc",
    older: "cluster the mesh again with this hofcr (hofcr cluster MESH --out MODEL.hfc)",
};

/// Bytes of the fixed header, before the section table.
const HEADER_BYTES: usize = 96;
/// Bytes of one section-table entry.
const ENTRY_BYTES: usize = 24;
/// Every section starts at a multiple of this (≥ the alignment of every record type; the
/// mapping itself is page-aligned).
const SECTION_ALIGN: usize = 64;
/// Bytes of the trailing CRC.
const CRC_BYTES: usize = 4;
/// Flag: the file has per-vertex reflectance.
const FLAG_VERTEX_REFLECTANCE: u32 = 1;
/// Flag: the file has a source vertex map.
const FLAG_SOURCE_VERTICES: u32 = 2;

/// The sections of version 1, in file order: name and bytes per record.
const SECTIONS: [(&str, usize); 14] = [
    ("positions", 12),
    ("mesh_triangles", 12),
    ("mesh_face_materials", 4),
    ("vertex_reflectance", 12),
    ("materials", 24),
    ("names", 1),
    ("source_vertices", 4),
    ("unused_vertices", 16),
    ("nodes", std::mem::size_of::<Node>()),
    ("faces", 4),
    ("leaf_parent", 4),
    ("triangles", 12),
    ("face_material", 4),
    ("summaries", std::mem::size_of::<MaterialBounds>()),
];
const SECTION_COUNT: usize = SECTIONS.len();
/// Header and section table.
const TABLE_END: usize = HEADER_BYTES + ENTRY_BYTES * SECTION_COUNT;

/// One section of a `.hfc` file, as `hofcr info` lists them.
#[derive(Clone, Debug, PartialEq)]
pub struct HfcSection {
    /// The section's name (see the layout in the module documentation).
    pub name: &'static str,
    /// Byte offset in the file.
    pub offset: u64,
    /// Length in bytes.
    pub bytes: u64,
}

/// A `.hfc` model file opened (mapped and checked).
#[derive(Clone, Debug)]
pub struct HfcFile {
    /// The file.
    pub path: PathBuf,
    /// Its format version.
    pub version: u32,
    /// Its length in bytes.
    pub bytes: u64,
    /// The mesh file (or SCENE) it was made from, as given to `hofcr cluster`.
    pub source: String,
    /// The model; its tables borrow from the mapping.
    pub model: Model,
    /// Its cluster hierarchy, whose tables borrow from the mapping too.
    pub hierarchy: Arc<ClusterHierarchy>,
    /// The cluster weights the hierarchy was built with.
    pub weights: ClusterWeights,
    /// The vertex count of the source's vertex list (the CSV block of `docs/CLI.md`).
    pub source_vertex_count: u32,
    /// The source vertices no face uses: index and position.
    pub unused: Vec<(u32, Vec3)>,
    /// The sections in file order.
    pub sections: Vec<HfcSection>,
}

impl HfcFile {
    /// The hierarchy with the weights it was built with, for
    /// [`crate::cluster::build_scene`] to reuse.
    pub fn prebuilt(&self) -> PrebuiltHierarchy {
        PrebuiltHierarchy {
            weights: self.weights,
            hierarchy: Arc::clone(&self.hierarchy),
        }
    }
}

/// The one model of `scene` that a `.hfc` file can hold, with its output block, or an error
/// saying why the scene is not one: a `.hfc` holds exactly one model placed once, untransformed
/// and with its own materials (a single mesh file: `.ply`, an `.obj` with one object, a
/// `.hfc`). Scenes of several models (built-in scenes, TOML scenes, OBJ files with several
/// objects) are refused rather than cut down to one of their models.
pub fn hfc_model(scene: &Scene) -> Result<(&Model, &VertexBlock)> {
    let refuse = |why: String| {
        Err(Error::invalid(
            &Source(scene.name.clone()),
            format!(
                "{why}; a .hfc file holds one model: cluster a single mesh file (.ply, .obj \
                 with one object) and place it in a TOML scene with mesh = \"MODEL.hfc\""
            ),
        ))
    };
    if scene.models.len() != 1 || scene.instances.len() != 1 || scene.blocks.len() != 1 {
        return refuse(format!(
            "the scene has {} models, {} instances and {} objects",
            scene.models.len(),
            scene.instances.len(),
            scene.blocks.len()
        ));
    }
    let inst = &scene.instances[0];
    if inst.transform != crate::mesh::Similarity::IDENTITY || inst.material_override.is_some() {
        return refuse("its model is placed with a transform or a material override".into());
    }
    Ok((&scene.models[0], &scene.blocks[0]))
}

/// A count as the file's `u32`.
fn count(path: &Path, what: &str, n: usize) -> Result<u32> {
    u32::try_from(n).map_err(|_| {
        Error::Option(format!(
            "{}: {n} {what} do not fit the .hfc format",
            path.display()
        ))
    })
}

fn round_up(x: usize, a: usize) -> usize {
    x.div_ceil(a) * a
}

fn little_endian_only(path: &Path) -> Result<()> {
    if cfg!(target_endian = "little") {
        Ok(())
    } else {
        Err(Error::Option(format!(
            "{}: .hfc files are mapped as they lie (little-endian); this machine is big-endian",
            path.display()
        )))
    }
}

fn name_bytes(out: &mut Vec<u8>, s: &str) {
    out.extend_from_slice(&(s.len() as u32).to_le_bytes());
    out.extend_from_slice(s.as_bytes());
}

/// Writes the one model of `scene` ([`hfc_model`]) with its `hierarchy`, built with
/// `weights`, as a `.hfc` file (layout in the module documentation); returns the file's
/// length. Atomic: written under a temporary name in the same folder and renamed when
/// complete, so no partial file is left behind and a mapping of the old file stays valid.
pub fn write_hfc(
    path: &Path,
    scene: &Scene,
    hierarchy: &ClusterHierarchy,
    weights: &ClusterWeights,
) -> Result<u64> {
    little_endian_only(path)?;
    let (model, block) = hfc_model(scene)?;
    let mesh = &model.mesh;
    let h = hierarchy;
    if h.triangle_count() != mesh.triangle_count() || h.vertices.len() != mesh.vertex_count() {
        return Err(Error::Option(format!(
            "{}: the hierarchy ({} triangles) is not the model's ({} triangles)",
            path.display(),
            h.triangle_count(),
            mesh.triangle_count()
        )));
    }
    let materials: Vec<[f32; 6]> = mesh
        .materials()
        .iter()
        .map(|m| {
            let (r, e) = (m.reflectance.0, m.emittance.0);
            [r[0], r[1], r[2], e[0], e[1], e[2]]
        })
        .collect();
    let mut names = Vec::new();
    name_bytes(&mut names, &scene.name);
    name_bytes(&mut names, mesh.name());
    for m in mesh.materials() {
        name_bytes(&mut names, &m.name);
    }
    let unused: Vec<[u32; 4]> = block
        .unused
        .iter()
        .map(|&(i, p)| [i, p.x.to_bits(), p.y.to_bits(), p.z.to_bits()])
        .collect();
    let empty_rgb: &[Rgb] = &[];
    let vr = mesh.vertex_reflectance();
    let sv = model.source_vertices.as_deref();
    let sections: [&[u8]; SECTION_COUNT] = [
        bytemuck::cast_slice(mesh.positions()),
        bytemuck::cast_slice(mesh.triangles()),
        bytemuck::cast_slice(mesh.triangle_materials()),
        bytemuck::cast_slice(vr.unwrap_or(empty_rgb)),
        bytemuck::cast_slice(&materials),
        &names,
        bytemuck::cast_slice(sv.unwrap_or(&[])),
        bytemuck::cast_slice(&unused),
        bytemuck::cast_slice(&h.nodes),
        bytemuck::cast_slice(&h.faces),
        bytemuck::cast_slice(&h.leaf_parent),
        bytemuck::cast_slice(&h.triangles),
        bytemuck::cast_slice(&h.face_material),
        bytemuck::cast_slice(&h.summaries),
    ];
    let mut offsets = [0usize; SECTION_COUNT];
    let mut at = TABLE_END;
    for (k, s) in sections.iter().enumerate() {
        at = round_up(at, SECTION_ALIGN);
        offsets[k] = at;
        at += s.len();
    }
    let crc_at = round_up(at, CRC_BYTES);
    let total = crc_at + CRC_BYTES;
    let flags = if vr.is_some() {
        FLAG_VERTEX_REFLECTANCE
    } else {
        0
    } | if sv.is_some() {
        FLAG_SOURCE_VERTICES
    } else {
        0
    };

    let mut head = Vec::with_capacity(TABLE_END);
    head.extend_from_slice(&HFC_MAGIC);
    head.extend_from_slice(&HFC_VERSION.to_le_bytes());
    head.extend_from_slice(&(SECTION_COUNT as u32).to_le_bytes());
    head.extend_from_slice(&(total as u64).to_le_bytes());
    for v in [
        count(path, "triangles", mesh.triangle_count())?,
        count(path, "vertices", mesh.vertex_count())?,
        count(path, "clusters", h.nodes.len())?,
        count(path, "materials", materials.len())?,
        count(path, "material bounds", h.summaries.len())?,
        h.depth,
        block.vertex_count,
        count(path, "unused vertices", unused.len())?,
        count(path, "dropped triangles", mesh.degenerate_dropped())?,
        flags,
    ] {
        head.extend_from_slice(&v.to_le_bytes());
    }
    for w in [weights.planarity, weights.orientation, weights.shape] {
        head.extend_from_slice(&w.to_le_bytes());
    }
    head.extend_from_slice(&0u64.to_le_bytes());
    for (k, s) in sections.iter().enumerate() {
        head.extend_from_slice(&(k as u32).to_le_bytes());
        head.extend_from_slice(&(SECTIONS[k].1 as u32).to_le_bytes());
        head.extend_from_slice(&(offsets[k] as u64).to_le_bytes());
        head.extend_from_slice(&(s.len() as u64).to_le_bytes());
    }
    debug_assert_eq!(head.len(), TABLE_END);

    write_atomic(path, |out| {
        let fill = |out: &mut dyn Write| -> std::io::Result<()> {
            let mut w = ChecksumWriter::new(out);
            w.put(&head)?;
            for (k, s) in sections.iter().enumerate() {
                w.pad_to(offsets[k])?;
                w.put(s)?;
            }
            w.pad_to(crc_at)?;
            w.finish()
        };
        fill(out).map_err(io_err(path))
    })?;
    Ok(total as u64)
}

/// Little-endian fields of a byte slice whose length the caller checked.
fn u32_at(d: &[u8], at: usize) -> u32 {
    Decoder::at(d, at).u32()
}

fn u64_at(d: &[u8], at: usize) -> u64 {
    Decoder::at(d, at).u64()
}

/// The header's counts.
struct Counts {
    triangles: usize,
    vertices: usize,
    internal: usize,
    materials: usize,
    summaries: usize,
    depth: u32,
    source_vertices: u32,
    unused: usize,
    dropped: usize,
    flags: u32,
    weights: ClusterWeights,
}

/// Checks the magic, the version, the lengths and the CRC of `data` (the whole file).
fn check_header(data: &[u8]) -> std::result::Result<(u32, Counts), String> {
    let len = data.len();
    HFC.check_opening(data, TABLE_END)?;
    let version = HFC_VERSION;
    if len < TABLE_END + CRC_BYTES {
        return Err(format!(
            "truncated: {len} bytes, the header and section table need {}",
            TABLE_END + CRC_BYTES
        ));
    }
    let sections = u32_at(data, 12);
    if sections as usize != SECTION_COUNT {
        return Err(format!(
            "{sections} sections in the header (version {HFC_VERSION} has {SECTION_COUNT})"
        ));
    }
    let stated = u64_at(data, 16);
    if (len as u64) < stated {
        return Err(format!("truncated: {len} bytes, the header says {stated}"));
    }
    if len as u64 > stated {
        return Err(format!(
            "{} unexpected bytes after the end ({stated} bytes expected)",
            len as u64 - stated
        ));
    }
    HFC.check_checksum(data)?;
    let c = |k: usize| u32_at(data, 24 + 4 * k);
    let f = |k: usize| f64::from_bits(u64_at(data, 64 + 8 * k));
    let counts = Counts {
        triangles: c(0) as usize,
        vertices: c(1) as usize,
        internal: c(2) as usize,
        materials: c(3) as usize,
        summaries: c(4) as usize,
        depth: c(5),
        source_vertices: c(6),
        unused: c(7) as usize,
        dropped: c(8) as usize,
        flags: c(9),
        weights: ClusterWeights {
            planarity: f(0),
            orientation: f(1),
            shape: f(2),
        },
    };
    if u64_at(data, 88) != 0
        || counts.flags & !(FLAG_VERTEX_REFLECTANCE | FLAG_SOURCE_VERTICES) != 0
    {
        return Err("reserved header bits are not zero".into());
    }
    Ok((version, counts))
}

/// The section table, checked against the file's length and the counts.
fn check_sections(data: &[u8], n: &Counts) -> std::result::Result<Vec<HfcSection>, String> {
    let expected_records = [
        Some(n.vertices),
        Some(n.triangles),
        Some(n.triangles),
        Some(if n.flags & FLAG_VERTEX_REFLECTANCE != 0 {
            n.vertices
        } else {
            0
        }),
        Some(n.materials),
        None,
        Some(if n.flags & FLAG_SOURCE_VERTICES != 0 {
            n.vertices
        } else {
            0
        }),
        Some(n.unused),
        Some(n.internal),
        Some(n.triangles),
        Some(n.triangles),
        Some(n.triangles),
        Some(n.triangles),
        Some(n.summaries),
    ];
    let body_end = (data.len() - CRC_BYTES) as u64;
    let mut prev_end = TABLE_END as u64;
    let mut out = Vec::with_capacity(SECTION_COUNT);
    for (k, &(name, record)) in SECTIONS.iter().enumerate() {
        let e = HEADER_BYTES + ENTRY_BYTES * k;
        let (id, rec, offset, bytes) = (
            u32_at(data, e),
            u32_at(data, e + 4),
            u64_at(data, e + 8),
            u64_at(data, e + 16),
        );
        let bad = |why: String| Err(format!("section {k} ({name}): {why}"));
        if id as usize != k || rec as usize != record {
            return bad(format!(
                "the table says section {id} with {rec}-byte records, expected section {k} \
                 with {record}-byte records"
            ));
        }
        if offset % SECTION_ALIGN as u64 != 0 {
            return bad(format!(
                "offset {offset} is not a multiple of {SECTION_ALIGN}"
            ));
        }
        let end = offset.checked_add(bytes);
        if offset < prev_end || end.is_none_or(|e| e > body_end) {
            return bad(format!(
                "{bytes} bytes at offset {offset} overlap the header or another section, or \
                 run past the end of the {body_end} data bytes"
            ));
        }
        if let Some(records) = expected_records[k]
            && bytes != (records as u64) * record as u64
        {
            return bad(format!(
                "{bytes} bytes, but the header's counts need {records} records of {record} \
                 bytes"
            ));
        }
        prev_end = offset + bytes;
        out.push(HfcSection {
            name,
            offset,
            bytes,
        });
    }
    Ok(out)
}

/// Opens a `.hfc` model file: maps it, checks it (module documentation) and returns its
/// model and its hierarchy. Every error names `path`.
pub fn read_hfc(path: &Path) -> Result<HfcFile> {
    little_endian_only(path)?;
    let source = Source::path(path);
    let bad = |m: String| Error::invalid(&source, m);
    let file = std::fs::File::open(path).map_err(|e| Error::read(path, e))?;
    let len = file.metadata().map_err(|e| Error::read(path, e))?.len();
    if len == 0 {
        return Err(bad(format!(
            "truncated: 0 bytes, the header needs {TABLE_END}"
        )));
    }
    // SAFETY: the mapping is read-only and its contents are checked before use; the file
    // must not be modified or truncated while it is mapped (the contract of every memory
    // map: `hofcr` itself only ever replaces a model file by renaming a new one over it,
    // which leaves this mapping's file intact). See `crate::storage`.
    let map = Arc::new(unsafe { Mmap::map(&file) }.map_err(|e| Error::read(path, e))?);
    open_mapped(path, map)
}

/// Checks the bytes of a whole `.hfc` file (CRC included) as [`read_hfc`] does and returns
/// its model; `path` names it in errors and in [`HfcFile::path`]. The bytes are copied into
/// an anonymous read-only mapping, so the tables are formed exactly as from a file: this is
/// the same code as [`read_hfc`] after the file is mapped, for the fuzz target and for
/// files held in memory.
pub fn parse_hfc(path: &Path, bytes: &[u8]) -> Result<HfcFile> {
    little_endian_only(path)?;
    if bytes.is_empty() {
        return Err(Error::invalid(
            &Source::path(path),
            format!("truncated: 0 bytes, the header needs {TABLE_END}"),
        ));
    }
    let mut anon = memmap2::MmapOptions::new()
        .len(bytes.len())
        .map_anon()
        .map_err(|e| Error::read(path, e))?;
    anon.copy_from_slice(bytes);
    let map = Arc::new(anon.make_read_only().map_err(|e| Error::read(path, e))?);
    open_mapped(path, map)
}

/// The checks and tables of [`read_hfc`] on the mapping of the whole file.
fn open_mapped(path: &Path, map: Arc<Mmap>) -> Result<HfcFile> {
    let source = Source::path(path);
    let bad = |m: String| Error::invalid(&source, m);
    let len = map.len() as u64;
    let data: &[u8] = &map;
    let (version, n) = check_header(data).map_err(bad)?;
    let sections = check_sections(data, &n).map_err(bad)?;
    let sec = |k: usize| (sections[k].offset as usize, sections[k].bytes as usize);
    let table = |k: usize| -> (usize, usize) {
        let (o, b) = sec(k);
        (o, b / SECTIONS[k].1)
    };
    fn map_table<T: Pod>(
        map: &Arc<Mmap>,
        (offset, len): (usize, usize),
    ) -> std::result::Result<Table<T>, String> {
        Table::mapped(map, offset, len)
    }

    let positions: Table<Vec3> = map_table(&map, table(0)).map_err(bad)?;
    let mesh_triangles: Table<[u32; 3]> = map_table(&map, table(1)).map_err(bad)?;
    let mesh_materials: Table<u32> = map_table(&map, table(2)).map_err(bad)?;
    let vertex_reflectance: Option<Table<Rgb>> = if n.flags & FLAG_VERTEX_REFLECTANCE != 0 {
        Some(map_table(&map, table(3)).map_err(bad)?)
    } else {
        None
    };
    let material_records: Table<[f32; 6]> = map_table(&map, table(4)).map_err(bad)?;
    let (no, nb) = sec(5);
    let mut names = Names(&data[no..no + nb]);
    let source_name = names.next().map_err(bad)?;
    let mesh_name = names.next().map_err(bad)?;
    let mut materials = Vec::with_capacity(n.materials);
    for r in material_records.iter() {
        materials.push(Material {
            name: names.next().map_err(bad)?,
            reflectance: Rgb([r[0], r[1], r[2]]),
            emittance: Rgb([r[3], r[4], r[5]]),
        });
    }
    if !names.0.is_empty() {
        return Err(bad(format!(
            "{} bytes left over after the names",
            names.0.len()
        )));
    }
    let source_vertices: Option<Vec<u32>> = if n.flags & FLAG_SOURCE_VERTICES != 0 {
        Some(map_table::<u32>(&map, table(6)).map_err(bad)?.to_vec())
    } else {
        None
    };
    let unused: Vec<(u32, Vec3)> = map_table::<[u32; 4]>(&map, table(7))
        .map_err(bad)?
        .iter()
        .map(|u| {
            (
                u[0],
                Vec3::new(
                    f32::from_bits(u[1]),
                    f32::from_bits(u[2]),
                    f32::from_bits(u[3]),
                ),
            )
        })
        .collect();
    let h = ClusterHierarchy {
        nodes: map_table(&map, table(8)).map_err(bad)?,
        faces: map_table(&map, table(9)).map_err(bad)?,
        leaf_parent: map_table(&map, table(10)).map_err(bad)?,
        triangles: map_table(&map, table(11)).map_err(bad)?,
        vertices: positions.clone(),
        face_material: map_table(&map, table(12)).map_err(bad)?,
        materials: materials
            .iter()
            .map(|m| (m.reflectance, m.emittance))
            .collect(),
        vertex_reflectance: vertex_reflectance.clone(),
        summaries: map_table(&map, table(13)).map_err(bad)?,
        depth: n.depth,
    };
    check_content(
        &n,
        &materials,
        &mesh_triangles,
        &mesh_materials,
        &h,
        &source,
    )?;
    check_vertices(
        &n,
        &positions,
        vertex_reflectance.as_deref(),
        &source_vertices,
        &unused,
    )
    .map_err(bad)?;

    let mesh = Mesh::from_stored(StoredMesh {
        name: mesh_name,
        positions,
        triangles: mesh_triangles,
        triangle_materials: mesh_materials,
        materials,
        vertex_reflectance,
        degenerate_dropped: n.dropped,
    });
    let model = Model {
        mesh: Arc::new(mesh),
        source: source.clone(),
        source_vertices,
    };
    Ok(HfcFile {
        path: path.to_path_buf(),
        version,
        bytes: len,
        source: source_name,
        model,
        hierarchy: Arc::new(h),
        weights: n.weights,
        source_vertex_count: n.source_vertices,
        unused,
        sections,
    })
}

/// Reads the `u32`-length-prefixed strings of the names section.
struct Names<'a>(&'a [u8]);

impl Names<'_> {
    fn next(&mut self) -> std::result::Result<String, String> {
        let short = || "the names section is cut short".to_string();
        let head = self.0.get(..4).ok_or_else(short)?;
        let n = u32_at(head, 0) as usize;
        let s = self.0.get(4..4 + n).ok_or_else(short)?;
        let s = std::str::from_utf8(s)
            .map_err(|_| "a name is not UTF-8".to_string())?
            .to_string();
        self.0 = &self.0[4 + n..];
        Ok(s)
    }
}

/// The checks of the mesh's and the hierarchy's indices and values (module documentation).
fn check_content(
    n: &Counts,
    materials: &[Material],
    mesh_triangles: &[[u32; 3]],
    mesh_materials: &[u32],
    h: &ClusterHierarchy,
    source: &Source,
) -> Result<()> {
    let bad = |m: String| Err(Error::invalid(source, m));
    if n.triangles == 0 || n.triangles > MAX_TRIANGLES {
        return bad(format!(
            "{} triangles (a model has 1 to {MAX_TRIANGLES})",
            n.triangles
        ));
    }
    if n.internal != n.triangles - 1 {
        return bad(format!(
            "{} internal clusters for {} triangles (expected N − 1)",
            n.internal, n.triangles
        ));
    }
    for m in materials {
        m.validate(source)?;
    }
    let (nv, nt, ni, nm) = (
        n.vertices as u64,
        n.triangles as u64,
        n.internal as u64,
        n.materials as u64,
    );
    let tri_ok = |t: &[u32; 3]| t.iter().all(|&v| u64::from(v) < nv);
    if let Some(t) = mesh_triangles.iter().position(|t| !tri_ok(t)) {
        return bad(format!("mesh triangle {t} uses a vertex out of range"));
    }
    if let Some(p) = h.triangles.iter().position(|t| !tri_ok(t)) {
        return bad(format!("face position {p}: a vertex out of range"));
    }
    let mat_ok = |&m: &u32| u64::from(m) < nm;
    if let Some(t) = mesh_materials.iter().position(|m| !mat_ok(m)) {
        return bad(format!("mesh triangle {t}: material index out of range"));
    }
    if let Some(p) = h.face_material.iter().position(|m| !mat_ok(m)) {
        return bad(format!("face position {p}: material index out of range"));
    }
    if let Some(p) = h.faces.iter().position(|&f| u64::from(f) >= nt) {
        return bad(format!("face position {p}: triangle index out of range"));
    }
    if let Some(p) = h
        .leaf_parent
        .iter()
        .position(|&q| !(u64::from(q) < ni || (q == NONE && ni == 0)))
    {
        return bad(format!("leaf {p}: parent out of range"));
    }
    for (i, nd) in h.nodes.iter().enumerate() {
        let i64_ = i as u64;
        let child_ok = |c: u32| {
            let c = u64::from(c);
            (c > i64_ && c < ni) || (c >= ni && c < ni + nt)
        };
        let parent_ok = if i == 0 {
            nd.parent == NONE
        } else {
            u64::from(nd.parent) < i64_
        };
        let range_ok =
            nd.face_count >= 1 && u64::from(nd.first_face) + u64::from(nd.face_count) <= nt;
        if !(nd.children.iter().all(|&c| child_ok(c))
            && parent_ok
            && range_ok
            && (nd.material as usize) < n.summaries)
        {
            return bad(format!(
                "cluster {i}: a child, parent, face range or material-bound index out of \
                 range (the tree must be in depth-first preorder)"
            ));
        }
    }
    Ok(())
}

/// The checks of the vertex tables (module documentation).
fn check_vertices(
    n: &Counts,
    positions: &[Vec3],
    vertex_reflectance: Option<&[Rgb]>,
    source_vertices: &Option<Vec<u32>>,
    unused: &[(u32, Vec3)],
) -> std::result::Result<(), String> {
    if let Some(v) = positions.iter().position(|p| !p.is_finite()) {
        return Err(format!("vertex {v} has a non-finite coordinate"));
    }
    if let Some(v) = vertex_reflectance.and_then(|vr| {
        vr.iter()
            .position(|c| !c.0.iter().all(|x| (0.0..1.0).contains(x)))
    }) {
        return Err(format!("vertex {v} reflectance is outside [0, 1)"));
    }
    let sn = n.source_vertices;
    if source_vertices.is_none() && positions.len() as u64 > u64::from(sn) {
        return Err(format!(
            "{} vertices, more than the source's {sn}",
            positions.len()
        ));
    }
    if let Some(v) = source_vertices
        .as_deref()
        .and_then(|m| m.iter().position(|&s| s >= sn))
    {
        return Err(format!("vertex {v}: source vertex index out of range"));
    }
    if let Some(u) = unused.iter().position(|&(s, p)| s >= sn || !p.is_finite()) {
        return Err(format!(
            "unused vertex {u}: index out of range or not finite"
        ));
    }
    Ok(())
}
