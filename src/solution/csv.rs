//! The CSV files of `docs/CLI.md`: per-vertex values, and probes in and out.

use super::vertex_table::VertexTable;
use crate::error::{Error, Result, Source};
use crate::mesh::Rgb;
use crate::output::{io_err, write_atomic};
use glam::Vec3;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The header of the per-vertex CSV (`docs/CLI.md`).
pub const VERTEX_CSV_HEADER: &str = "vertex,x,y,z,nx,ny,nz,irr_r,irr_g,irr_b,rad_r,rad_g,rad_b";

/// The last column of the per-vertex CSV, after [`VERTEX_CSV_HEADER`] and any extra
/// columns: the object the row's vertex belongs to ([`VertexTable::object_of`]), so that
/// (`object`, `vertex`) names one vertex of the input (`docs/CLI.md`).
pub const OBJECT_COLUMN: &str = "object";

/// The header of the probe output CSV (`docs/CLI.md`).
pub const PROBE_CSV_HEADER: &str = "probe,x,y,z,nx,ny,nz,irr_r,irr_g,irr_b";

/// The names of the standard-error columns the Monte Carlo reference appends.
pub const STANDARD_ERROR_COLUMNS: [&str; 3] = ["irr_se_r", "irr_se_g", "irr_se_b"];

/// Extra RGB columns appended to each row (e.g. the reference's standard errors).
pub struct ExtraColumns<'a> {
    /// Three column names.
    pub names: [&'a str; 3],
    /// One value per row.
    pub values: &'a [Rgb],
}

fn rgb(w: &mut dyn Write, c: Rgb) -> std::io::Result<()> {
    write!(w, ",{},{},{}", c.0[0], c.0[1], c.0[2])
}

/// A text field as CSV writes it (RFC 4180): as it is, or in double quotes, with every quote
/// doubled, when it holds a comma, a quote or a line break.
pub fn csv_field(text: &str) -> std::borrow::Cow<'_, str> {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\"")).into()
    } else {
        text.into()
    }
}

/// Fails unless there is one irradiance (and one extra value) per row.
fn check_lengths(
    what: &str,
    rows: usize,
    irradiance: &[Rgb],
    extra: Option<&ExtraColumns<'_>>,
) -> Result<()> {
    for (name, got) in [
        (what, irradiance.len()),
        ("extra columns", extra.map_or(rows, |x| x.values.len())),
    ] {
        if got != rows {
            return Err(Error::Option(format!(
                "{name}: {got} values for {rows} rows"
            )));
        }
    }
    Ok(())
}

/// The header line: the fixed columns, the extra ones, then `last` when given.
fn header(
    w: &mut dyn Write,
    fixed: &str,
    extra: Option<&ExtraColumns<'_>>,
    last: Option<&str>,
) -> std::io::Result<()> {
    write!(w, "{fixed}")?;
    if let Some(x) = extra {
        write!(w, ",{}", x.names.join(","))?;
    }
    if let Some(l) = last {
        write!(w, ",{l}")?;
    }
    writeln!(w)
}

/// Writes the per-vertex CSV: one row per row of `table`, with the vertex irradiance
/// `irradiance[i]` (W/m²) and the radiosity rad = e_v + ρ_v·irr; unused vertices get their
/// position and zeros. The extra columns follow, and last the row's [`OBJECT_COLUMN`]
/// (quoted by [`csv_field`] where it must be). Written atomically.
pub fn write_vertex_csv(
    path: &Path,
    table: &VertexTable,
    irradiance: &[Rgb],
    extra: Option<ExtraColumns<'_>>,
) -> Result<()> {
    check_lengths("vertex irradiance", table.len(), irradiance, extra.as_ref())?;
    write_atomic(path, |w| {
        let err = io_err(path);
        header(w, VERTEX_CSV_HEADER, extra.as_ref(), Some(OBJECT_COLUMN)).map_err(&err)?;
        for (i, row) in table.rows().iter().enumerate() {
            let p = row.position;
            write!(w, "{},{},{},{}", row.index, p.x, p.y, p.z).map_err(&err)?;
            let n = row.normal;
            write!(w, ",{},{},{}", n.x, n.y, n.z).map_err(&err)?;
            let (irr, rad) = if row.is_unused() {
                (Rgb::ZERO, Rgb::ZERO)
            } else {
                (irradiance[i], row.radiosity(irradiance[i]))
            };
            rgb(w, irr).map_err(&err)?;
            rgb(w, rad).map_err(&err)?;
            if let Some(x) = &extra {
                let v = if row.is_unused() {
                    Rgb::ZERO
                } else {
                    x.values[i]
                };
                rgb(w, v).map_err(&err)?;
            }
            writeln!(w, ",{}", csv_field(table.object_of(row))).map_err(&err)?;
        }
        Ok(())
    })
}

/// A probe point: a position and the normal its irradiance is measured with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Probe {
    /// Position (world).
    pub position: Vec3,
    /// Unit normal.
    pub normal: Vec3,
}

/// Reads a probe CSV with the header `x,y,z,nx,ny,nz` (`docs/CLI.md`). Normals are normalised;
/// a zero or non-finite normal or coordinate is an error naming the line.
pub fn read_probes(path: &Path) -> Result<Vec<Probe>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::read(path, e))?;
    parse_probes(&Source::path(path), &text)
}

/// Parses probe CSV text; see [`read_probes`].
pub fn parse_probes(source: &Source, text: &str) -> Result<Vec<Probe>> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((_, header)) = lines.next() else {
        return Err(Error::invalid(
            source,
            "the probe file is empty (expected the header x,y,z,nx,ny,nz)",
        ));
    };
    let cols: Vec<&str> = header.split(',').map(str::trim).collect();
    if cols != ["x", "y", "z", "nx", "ny", "nz"] {
        return Err(Error::syntax(
            source,
            1,
            format!(
                "expected the header x,y,z,nx,ny,nz, got '{}'",
                header.trim()
            ),
        ));
    }
    let mut probes = Vec::new();
    for (i, line) in lines {
        let vals: Vec<f32> = line
            .split(',')
            .map(|t| {
                t.trim().parse::<f32>().map_err(|_| {
                    Error::syntax(source, i + 1, format!("'{}' is not a number", t.trim()))
                })
            })
            .collect::<Result<_>>()?;
        if vals.len() != 6 {
            return Err(Error::syntax(
                source,
                i + 1,
                format!("expected 6 values, got {}", vals.len()),
            ));
        }
        let position = Vec3::new(vals[0], vals[1], vals[2]);
        let normal = Vec3::new(vals[3], vals[4], vals[5]);
        if !position.is_finite() || !normal.is_finite() || normal.length_squared() == 0.0 {
            return Err(Error::syntax(
                source,
                i + 1,
                "coordinates must be finite and the normal non-zero",
            ));
        }
        probes.push(Probe {
            position,
            normal: normal.normalize(),
        });
    }
    Ok(probes)
}

/// The default `--probes-out` for a probe file: `P.csv` → `P.out.csv`.
pub fn default_probes_out(probes: &Path) -> PathBuf {
    let stem = probes
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "probes".into());
    probes.with_file_name(format!("{stem}.out.csv"))
}

/// Writes the probe results: `probe,x,y,z,nx,ny,nz,irr_r,irr_g,irr_b` (plus extra columns),
/// with the probes' own positions and normals. Written atomically.
pub fn write_probe_csv(
    path: &Path,
    probes: &[Probe],
    irradiance: &[Rgb],
    extra: Option<ExtraColumns<'_>>,
) -> Result<()> {
    check_lengths("probe irradiance", probes.len(), irradiance, extra.as_ref())?;
    write_atomic(path, |w| {
        let err = io_err(path);
        header(w, PROBE_CSV_HEADER, extra.as_ref(), None).map_err(&err)?;
        for (i, p) in probes.iter().enumerate() {
            let (q, n) = (p.position, p.normal);
            write!(w, "{i},{},{},{},{},{},{}", q.x, q.y, q.z, n.x, n.y, n.z).map_err(&err)?;
            rgb(w, irradiance[i]).map_err(&err)?;
            if let Some(x) = &extra {
                rgb(w, x.values[i]).map_err(&err)?;
            }
            writeln!(w).map_err(&err)?;
        }
        Ok(())
    })
}
