//! The `.irrmap` file: a vector irradiance map ([`IrradianceMap`]) on disk with the identity
//! of the scene it was baked from, so that `hofcr render` can re-render it later and refuse
//! a scene whose geometry differs ([`IrrmapFile::check_scene`]). [`write_irrmap`] writes one
//! (atomically), [`read_irrmap`] reads one back and [`parse_irrmap`] decodes the bytes of
//! one, checking the container ([`crate::container`]), the counts, every record and every
//! index; any failure is an [`Error::Invalid`] naming the file. The layout is in
//! `docs/FORMATS.md` ".irrmap vector irradiance map" (version 4: with the harmonics of curved
//! leaves and, when the solve recorded it, the direct part).

use super::IrradianceMap;
use super::geometry_hash::scene_geometry_hash;
use crate::basis::harmonics::SH_COUNT;
use crate::basis::{BasisKind, BasisPair, RectFrame, RgbSh, RgbVector};
use crate::container::{CHECKSUM_BYTES, Decoder, Encoder, Format};
use crate::error::{Error, Result, Source};
use crate::mesh::Scene;
use crate::output::{io_err, write_atomic};
use crate::rgb::Rgb;
use crate::solver::{DirectPart, LeafData, LeafTable, MapElement};
use crate::transport::ElementShape;
use glam::{DVec3, Vec3};
use std::path::{Path, PathBuf};

/// The first eight bytes of every `.irrmap` file.
pub const IRRMAP_MAGIC: [u8; 8] = *b"HOFCRIRR";

/// The format version this build writes and reads.
pub const IRRMAP_VERSION: u32 = 4;

/// Header flag: the file holds the direct part (`docs/FORMATS.md`).
const FLAG_DIRECT: u16 = 1;

/// The container of the format.
const IRRMAP: Format = Format {
    magic: IRRMAP_MAGIC,
    version: IRRMAP_VERSION,
    noun: ".irrmap file",
    extension: ".irrmap",
    older: "it was written by an older hofcr; bake the scene again to write this version",
};

/// Bytes of the fixed part of the header (before the scene path).
const HEADER_BYTES: usize = 48;
/// Bytes of one element record.
const ELEMENT_BYTES: usize = 152;
/// Bytes of one coefficient vector (9 f32).
const COEFF_BYTES: usize = 36;
/// Bytes of one harmonic coefficient (27 f32).
const SH_BYTES: usize = 108;
/// Bytes of one leaf's harmonic moments (9 f32).
const MOMENT_BYTES: usize = 36;

/// A `.irrmap` file read back: the map and the identity of the scene it was baked from.
#[derive(Clone, Debug, PartialEq)]
pub struct IrrmapFile {
    /// The file it was read from.
    pub path: PathBuf,
    /// The format version of the file.
    pub version: u32,
    /// The vector irradiance map.
    pub map: IrradianceMap,
    /// The scene as it was named to `bake` (a path or `builtin:NAME[:TRIANGLES]`).
    pub scene_spec: String,
    /// [`scene_geometry_hash`] of the scene it was baked from.
    pub geometry_hash: u64,
    /// The file's size in bytes.
    pub bytes: u64,
}

impl IrrmapFile {
    /// Fails, naming the map file, unless `scene` has the geometry the map was baked from
    /// (same [`scene_geometry_hash`], and the same instances and face counts).
    pub fn check_scene(&self, scene: &Scene) -> Result<()> {
        let source = Source::path(&self.path);
        let hash = scene_geometry_hash(scene);
        if hash != self.geometry_hash {
            return Err(Error::invalid(
                &source,
                format!(
                    "baked from {} (geometry hash {:016x}), but the scene {} has geometry hash {hash:016x}: its geometry differs",
                    self.scene_spec, self.geometry_hash, scene.name
                ),
            ));
        }
        if !self.map.fits(scene) {
            return Err(Error::invalid(
                &source,
                format!(
                    "the map's instances and face counts do not match the scene {}",
                    scene.name
                ),
            ));
        }
        Ok(())
    }
}

/// The index of a basis in the file's numbering ([`BasisKind::ALL`] order).
fn basis_index(kind: BasisKind) -> u8 {
    // BasisKind::ALL lists every variant, so the search always succeeds; 0 is unreachable.
    BasisKind::ALL.iter().position(|k| *k == kind).unwrap_or(0) as u8
}

/// A count as the file's `u32`, or an error naming what is too large.
fn count_u32(path: &Path, what: &str, n: usize) -> Result<u32> {
    u32::try_from(n).map_err(|_| {
        Error::Option(format!(
            "{}: {n} {what} do not fit the .irrmap format (at most {})",
            path.display(),
            u32::MAX - 1
        ))
    })
}

/// The file's bytes for `map` of the scene `scene` named `scene_spec`.
fn encode(path: &Path, map: &IrradianceMap, scene: &Scene, scene_spec: &str) -> Result<Vec<u8>> {
    let elements = map.elements();
    let coeffs = map.raw_coefficients();
    let faces = map.raw_face_elements();
    let n_el = count_u32(path, "elements", elements.len())?;
    let n_c = count_u32(path, "coefficient vectors", coeffs.len())?;
    let n_i = count_u32(path, "instances", faces.len())?;
    let n_s = count_u32(path, "bytes of scene path", scene_spec.len())?;
    let (sh, moments) = map.raw_harmonics();
    let n_h = count_u32(path, "harmonic leaves", moments.len())?;
    let total_faces: usize = faces.iter().map(Vec::len).sum();
    let direct = map.raw_direct();
    let direct_bytes = direct.map_or(0, |_| COEFF_BYTES * coeffs.len() + SH_BYTES * sh.len());
    let size = direct_bytes
        + HEADER_BYTES
        + scene_spec.len()
        + 4 * faces.len()
        + ELEMENT_BYTES * elements.len()
        + COEFF_BYTES * coeffs.len()
        + SH_BYTES * sh.len()
        + MOMENT_BYTES * moments.len()
        + 4 * total_faces
        + CHECKSUM_BYTES;
    let mut w = IRRMAP.encoder(size);
    let pair = map.pair();
    w.u8(basis_index(pair.radiosity()));
    w.u8(basis_index(pair.irradiance()));
    w.u16(if direct.is_some() { FLAG_DIRECT } else { 0 });
    w.u64(scene_geometry_hash(scene));
    w.u32(map.irradiance_count() as u32);
    w.u32(n_el);
    w.u32(n_c);
    w.u32(n_i);
    w.u32(n_s);
    w.u32(n_h);
    w.bytes(scene_spec.as_bytes());
    for f in faces {
        w.u32(count_u32(path, "faces", f.len())?);
    }
    for el in elements {
        let (children, first, harmonics) = el.raw_links();
        w.u8(match el.shape {
            ElementShape::Rectangle(_) => 0,
            ElementShape::Triangle(_) => 1,
        });
        w.bytes(&[0; 3]);
        w.u32(el.depth);
        w.u32(children);
        w.u32(first);
        w.u32(harmonics);
        match &el.shape {
            ElementShape::Rectangle(f) => {
                w.dvec3(f.center());
                for a in f.axes() {
                    w.dvec3(a);
                }
                for h in f.half_extents() {
                    w.f64(h);
                }
            }
            ElementShape::Triangle(c) => {
                for p in c {
                    w.dvec3(*p);
                }
                w.f64(0.0);
                w.f64(0.0);
            }
        }
        w.f64(el.area);
        w.dvec3(el.area_normal);
        for c in el.reflectance.0 {
            w.f32(c);
        }
    }
    write_vectors(&mut w, coeffs);
    write_harmonics(&mut w, sh);
    for m in moments {
        for x in m {
            w.f32(*x);
        }
    }
    if let Some(d) = direct {
        write_vectors(&mut w, &d.coefficients);
        write_harmonics(&mut w, &d.sh);
    }
    for f in faces {
        for &e in f {
            w.u32(e);
        }
    }
    let file = w.finish();
    debug_assert_eq!(file.len(), size);
    Ok(file)
}

/// Writes coefficient vectors: per vector, per channel, x y z (f32).
fn write_vectors(w: &mut Encoder, v: &[RgbVector]) {
    for c in v {
        for v in c.0 {
            for x in v.to_array() {
                w.f32(x);
            }
        }
    }
}

/// Writes harmonic coefficients: per coefficient, per channel, the nine f32.
fn write_harmonics(w: &mut Encoder, sh: &[RgbSh]) {
    for c in sh {
        for x in c.0.iter().flatten() {
            w.f32(*x);
        }
    }
}

/// Reads `n` coefficient vectors ([`write_vectors`]).
fn read_vectors(r: &mut Decoder<'_>, n: u64) -> Vec<RgbVector> {
    (0..n)
        .map(|_| {
            RgbVector(std::array::from_fn(|_| {
                Vec3::new(r.f32(), r.f32(), r.f32())
            }))
        })
        .collect()
}

/// Reads `n` harmonic coefficients ([`write_harmonics`]).
fn read_harmonics(r: &mut Decoder<'_>, n: u64) -> Vec<RgbSh> {
    (0..n)
        .map(|_| RgbSh(std::array::from_fn(|_| std::array::from_fn(|_| r.f32()))))
        .collect()
}

/// Writes `map`, baked from `scene` (named `scene_spec` on the command line), as a `.irrmap`
/// file (layout in the module documentation). Atomic: on failure no file is left behind.
pub fn write_irrmap(
    path: &Path,
    map: &IrradianceMap,
    scene: &Scene,
    scene_spec: &str,
) -> Result<()> {
    let bytes = encode(path, map, scene, scene_spec)?;
    write_atomic(path, |out| out.write_all(&bytes).map_err(io_err(path)))
}

/// Reads a `.irrmap` file, checking everything listed in the module documentation. Every
/// error names `path`.
pub fn read_irrmap(path: &Path) -> Result<IrrmapFile> {
    let data = std::fs::read(path).map_err(|e| Error::read(path, e))?;
    parse_irrmap(path, &data)
}

/// Decodes the bytes of a `.irrmap` file (the whole file, checksum included) with the
/// checks of [`read_irrmap`]; `path` names it in errors and in [`IrrmapFile::path`]. This is
/// what [`read_irrmap`] runs once the file is read, and what the fuzz target feeds.
pub fn parse_irrmap(path: &Path, data: &[u8]) -> Result<IrrmapFile> {
    let source = Source::path(path);
    let bad = |m: String| Error::invalid(&source, m);
    IRRMAP.check_opening(data, HEADER_BYTES).map_err(bad)?;
    let version = IRRMAP_VERSION;
    let mut r = Decoder::at(data, 12);
    let (rb, eb) = (r.u8(), r.u8());
    let flags = r.u16();
    let geometry_hash = r.u64();
    let n_e = r.u32();
    let n_el = r.u32();
    let n_c = r.u32();
    let n_i = r.u32();
    let n_s = r.u32();
    let n_h = r.u32();
    let kind = |b: u8| {
        BasisKind::ALL
            .get(b as usize)
            .copied()
            .ok_or_else(|| bad(format!("unknown basis number {b} (0..=4 are defined)")))
    };
    let (rk, ek) = (kind(rb)?, kind(eb)?);
    let pair = BasisPair::new(rk, ek).map_err(|e| bad(e.to_string()))?;
    if flags & !FLAG_DIRECT != 0 {
        return Err(bad(format!(
            "unknown header flags {flags:#06x} (only {FLAG_DIRECT:#06x}, the direct part, is defined)"
        )));
    }
    let has_direct = flags & FLAG_DIRECT != 0;
    if n_e as usize != pair.irradiance_count() {
        return Err(bad(format!(
            "N_e = {n_e} does not match the basis pair {pair} (N_e = {})",
            pair.irradiance_count()
        )));
    }
    // Every size in u64: the counts are u32, so nothing below can overflow.
    let prefix = HEADER_BYTES as u64 + u64::from(n_s) + 4 * u64::from(n_i);
    let len = data.len() as u64;
    if len < prefix {
        return Err(bad(format!(
            "truncated: {len} bytes, the header with its scene path and face counts needs {prefix}"
        )));
    }
    let path_bytes = &data[HEADER_BYTES..HEADER_BYTES + n_s as usize];
    let scene_spec = std::str::from_utf8(path_bytes)
        .map_err(|_| bad("the scene path is not UTF-8".to_string()))?
        .to_string();
    r.pos = HEADER_BYTES + n_s as usize;
    let face_counts: Vec<u32> = (0..n_i).map(|_| r.u32()).collect();
    let total_faces: u64 = face_counts.iter().map(|&f| u64::from(f)).sum();
    let n_sh = u64::from(n_h) * u64::from(n_e);
    let direct_bytes = if has_direct {
        COEFF_BYTES as u64 * u64::from(n_c) + SH_BYTES as u64 * n_sh
    } else {
        0
    };
    let expected = prefix
        + direct_bytes
        + ELEMENT_BYTES as u64 * u64::from(n_el)
        + COEFF_BYTES as u64 * u64::from(n_c)
        + SH_BYTES as u64 * n_sh
        + MOMENT_BYTES as u64 * u64::from(n_h)
        + 4 * total_faces
        + CHECKSUM_BYTES as u64;
    if len < expected {
        return Err(bad(format!(
            "truncated: {len} bytes, its counts ({n_el} elements, {n_c} coefficient vectors, {n_h} harmonic leaves, {total_faces} faces) need {expected}"
        )));
    }
    if len > expected {
        return Err(bad(format!(
            "{} unexpected bytes after the end ({expected} bytes expected)",
            len - expected
        )));
    }
    IRRMAP.check_checksum(data).map_err(bad)?;
    let body_len = data.len() - CHECKSUM_BYTES;

    let mut elements = Vec::with_capacity(n_el as usize);
    for i in 0..n_el {
        let tag = r.u8();
        let pad = r.take::<3>();
        let depth = r.u32();
        let children = r.u32();
        let first = r.u32();
        let harmonics = r.u32();
        let v: [f64; 11] = std::array::from_fn(|_| r.f64());
        let area = r.f64();
        let area_normal = r.dvec3();
        let reflectance = Rgb([r.f32(), r.f32(), r.f32()]);
        if pad != [0; 3] {
            return Err(bad(format!("element {i}: reserved bytes are not zero")));
        }
        let p = |k: usize| DVec3::new(v[k], v[k + 1], v[k + 2]);
        let shape = match tag {
            0 => ElementShape::Rectangle(
                RectFrame::from_stored(p(0), [p(3), p(6)], [v[9], v[10]])
                    .map_err(|e| bad(format!("element {i}: {e}")))?,
            ),
            1 => {
                if !v.iter().all(|x| x.is_finite()) || v[9] != 0.0 || v[10] != 0.0 {
                    return Err(bad(format!(
                        "element {i}: triangle corners are not finite (or padding is not zero)"
                    )));
                }
                ElementShape::Triangle([p(0), p(3), p(6)])
            }
            t => return Err(bad(format!("element {i}: unknown shape tag {t}"))),
        };
        let data = LeafData {
            shape,
            area,
            area_normal,
            reflectance,
            depth,
        };
        elements.push(MapElement::from_raw(data, children, first, harmonics));
    }
    let coefficients = read_vectors(&mut r, u64::from(n_c));
    let sh_coefficients = read_harmonics(&mut r, n_sh);
    let sh_moments: Vec<[f32; SH_COUNT]> =
        (0..n_h).map(|_| std::array::from_fn(|_| r.f32())).collect();
    let direct = has_direct.then(|| DirectPart {
        coefficients: read_vectors(&mut r, u64::from(n_c)),
        sh: read_harmonics(&mut r, n_sh),
    });
    let face_elements: Vec<Vec<u32>> = face_counts
        .iter()
        .map(|&n| (0..n).map(|_| r.u32()).collect())
        .collect();
    debug_assert_eq!(r.pos, body_len);
    let map = IrradianceMap::from(
        LeafTable::from_parts(
            pair,
            elements,
            coefficients,
            face_elements,
            sh_coefficients,
            sh_moments,
            direct,
        )
        .map_err(bad)?,
    );
    Ok(IrrmapFile {
        path: path.to_path_buf(),
        version,
        map,
        scene_spec,
        geometry_hash,
        bytes: len,
    })
}
