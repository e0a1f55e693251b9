//! The CSV files of DESIGN §4 for the reference: the per-vertex table with standard errors,
//! the probe list it reads and the probe results it writes.

use super::monte_carlo::{PointEstimate, Probe, vertex_radiosity};
use super::vertices::VertexTable;
use crate::error::{Error, Result, Source};
use crate::output::{io_err, write_atomic};
use glam::Vec3;
use std::path::Path;

/// The header of the per-vertex reference CSV: DESIGN §4's columns plus the standard errors.
pub const VERTEX_HEADER: &str =
    "vertex,x,y,z,nx,ny,nz,irr_r,irr_g,irr_b,rad_r,rad_g,rad_b,irr_se_r,irr_se_g,irr_se_b";

/// The header of the probe results written by `reference`.
pub const PROBE_OUT_HEADER: &str =
    "probe,x,y,z,nx,ny,nz,irr_r,irr_g,irr_b,irr_se_r,irr_se_g,irr_se_b";

/// The columns a probe file must start with.
pub const PROBE_IN_HEADER: [&str; 6] = ["x", "y", "z", "nx", "ny", "nz"];

fn f(v: f64) -> f32 {
    v as f32
}

/// Writes the per-vertex CSV (one row per table row, in order; rows without faces get their
/// position and zeros) atomically to `path`.
pub fn write_vertex_csv(path: &Path, table: &VertexTable, est: &[PointEstimate]) -> Result<()> {
    if est.len() != table.rows.len() {
        return Err(Error::Option(format!(
            "{} estimates for {} vertex rows",
            est.len(),
            table.rows.len()
        )));
    }
    write_atomic(path, |w| {
        let e = io_err(path);
        writeln!(w, "{VERTEX_HEADER}").map_err(&e)?;
        for (i, (row, est)) in table.rows.iter().zip(est).enumerate() {
            let p = row.position;
            let n = row.normal;
            let (irr, se, rad) = if row.faces.is_empty() {
                ([0.0; 3], [0.0; 3], [0.0; 3])
            } else {
                (
                    est.irradiance,
                    est.std_error,
                    vertex_radiosity(row, &est.irradiance),
                )
            };
            writeln!(
                w,
                "{i},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                p.x,
                p.y,
                p.z,
                n.x,
                n.y,
                n.z,
                f(irr[0]),
                f(irr[1]),
                f(irr[2]),
                f(rad[0]),
                f(rad[1]),
                f(rad[2]),
                f(se[0]),
                f(se[1]),
                f(se[2])
            )
            .map_err(&e)?;
        }
        Ok(())
    })
}

/// Writes the probe results atomically to `path`: the probe's own position and normal as
/// given, its irradiance and standard errors.
pub fn write_probe_csv(path: &Path, probes: &[Probe], est: &[PointEstimate]) -> Result<()> {
    if est.len() != probes.len() {
        return Err(Error::Option(format!(
            "{} estimates for {} probes",
            est.len(),
            probes.len()
        )));
    }
    write_atomic(path, |w| {
        let e = io_err(path);
        writeln!(w, "{PROBE_OUT_HEADER}").map_err(&e)?;
        for (i, (p, est)) in probes.iter().zip(est).enumerate() {
            let (x, n) = (p.position, p.normal);
            let (r, s) = (est.irradiance, est.std_error);
            writeln!(
                w,
                "{i},{},{},{},{},{},{},{},{},{},{},{},{}",
                x.x,
                x.y,
                x.z,
                n.x,
                n.y,
                n.z,
                f(r[0]),
                f(r[1]),
                f(r[2]),
                f(s[0]),
                f(s[1]),
                f(s[2])
            )
            .map_err(&e)?;
        }
        Ok(())
    })
}

/// Parses a probe file: a header line whose first six columns are `x,y,z,nx,ny,nz`, then
/// one probe per line (extra columns ignored, blank lines skipped). Errors name the file and
/// the 1-based line: a missing or wrong header, too few columns, a non-number, a non-finite
/// value, a zero normal.
pub fn parse_probes(source: &Source, text: &str) -> Result<Vec<Probe>> {
    let mut lines = text.lines().enumerate();
    let header = loop {
        match lines.next() {
            Some((_, l)) if l.trim().is_empty() => continue,
            Some((i, l)) => break (i + 1, l),
            None => {
                return Err(Error::invalid(
                    source,
                    "empty probe file (expected a header x,y,z,nx,ny,nz)",
                ));
            }
        }
    };
    let cols: Vec<String> = header
        .1
        .trim_start_matches('\u{feff}')
        .split(',')
        .map(|c| c.trim().to_ascii_lowercase())
        .collect();
    if cols.len() < 6 || cols[..6].iter().zip(PROBE_IN_HEADER).any(|(a, b)| a != b) {
        return Err(Error::syntax(
            source,
            header.0,
            format!(
                "expected the header x,y,z,nx,ny,nz, found '{}'",
                header.1.trim()
            ),
        ));
    }
    let mut probes = Vec::new();
    for (i, line) in lines {
        let line_no = i + 1;
        if line.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() < 6 {
            return Err(Error::syntax(
                source,
                line_no,
                format!(
                    "expected 6 numbers x,y,z,nx,ny,nz, found {} fields",
                    fields.len()
                ),
            ));
        }
        let mut v = [0.0f32; 6];
        for (k, (slot, text)) in v.iter_mut().zip(&fields).enumerate() {
            *slot = text.parse::<f32>().map_err(|_| {
                Error::syntax(
                    source,
                    line_no,
                    format!("column {}: '{text}' is not a number", PROBE_IN_HEADER[k]),
                )
            })?;
            if !slot.is_finite() {
                return Err(Error::syntax(
                    source,
                    line_no,
                    format!("column {}: {text} is not finite", PROBE_IN_HEADER[k]),
                ));
            }
        }
        let normal = Vec3::new(v[3], v[4], v[5]);
        let l2 = normal.length_squared();
        if !(l2 > 0.0 && l2.is_finite()) {
            return Err(Error::syntax(
                source,
                line_no,
                "the normal nx,ny,nz is zero",
            ));
        }
        probes.push(Probe {
            position: Vec3::new(v[0], v[1], v[2]),
            normal: normal.normalize(),
        });
    }
    Ok(probes)
}

/// Reads a probe file (see [`parse_probes`]).
pub fn read_probes(path: &Path) -> Result<Vec<Probe>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::read(path, e))?;
    parse_probes(&Source::path(path), &text)
}

/// The default probe output path: P with `.out.csv` in place of its extension
/// (`p.csv` → `p.out.csv`).
pub fn default_probes_out(probes: &Path) -> std::path::PathBuf {
    probes.with_extension("out.csv")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn probe_parsing_names_lines() {
        let s = Source("p.csv".into());
        let ok = parse_probes(&s, "x,y,z,nx,ny,nz\n0,0,0,0,0,2\n\n1,2,3,1,0,0,extra\n").unwrap();
        assert_eq!(ok.len(), 2);
        assert_eq!(ok[0].normal, Vec3::Z);
        for (text, needle) in [
            ("", "empty"),
            ("a,b,c\n", "p.csv:1:"),
            ("x,y,z,nx,ny,nz\n0,0,0,0,0\n", "p.csv:2:"),
            (
                "x,y,z,nx,ny,nz\n0,0,0,0,0,1\n0,zz,0,0,0,1\n",
                "p.csv:3: column y",
            ),
            ("x,y,z,nx,ny,nz\n0,0,0,0,0,0\n", "zero"),
            ("x,y,z,nx,ny,nz\nnan,0,0,0,0,1\n", "not finite"),
        ] {
            let e = parse_probes(&s, text).unwrap_err().to_string();
            assert!(e.contains(needle), "{text:?}: {e}");
        }
        assert_eq!(
            default_probes_out(Path::new("d/p.csv")),
            Path::new("d/p.out.csv")
        );
    }
}
