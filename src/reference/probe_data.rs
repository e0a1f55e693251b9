//! Cached Monte Carlo reference irradiance at surface probes (the test data of
//! `tests/data/`, written by `examples/reference_probes.rs`): the probe CSV of `docs/CLI.md`
//! with the standard-error columns, `probe,x,y,z,nx,ny,nz,irr_r,irr_g,irr_b,irr_se_r,
//! irr_se_g,irr_se_b`, read back with full f32 positions and normals.

use super::surface_error::luminance;
use crate::error::{Error, Result, Source};
use crate::solution::{PROBE_CSV_HEADER, Probe, STANDARD_ERROR_COLUMNS};
use glam::Vec3;
use std::path::Path;

/// One cached reference point: the probe and the Monte Carlo irradiance about its normal,
/// with the standard error of the mean, per RGB channel (W/m²).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceProbe {
    /// The probe's position and normal, exactly as written (no renormalisation).
    pub probe: Probe,
    /// Mean irradiance per channel.
    pub irradiance: [f64; 3],
    /// Standard error of the mean per channel.
    pub std_error: [f64; 3],
}

impl ReferenceProbe {
    /// The Rec. 709 luminance of the irradiance ([`luminance`]).
    pub fn luminance(&self) -> f64 {
        luminance(&self.irradiance)
    }

    /// An upper bound on the standard error of the luminance: Σ_c w_c se_c, exact when the
    /// channels are fully correlated (they share every path, so they nearly are), and never
    /// below the uncorrelated √(Σ_c w_c² se_c²).
    pub fn luminance_std_error(&self) -> f64 {
        luminance(&self.std_error)
    }
}

/// The summary of a reference file's precision.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StdErrorSummary {
    /// The mean luminance over the probes (their area-weighted mean, the probes being
    /// uniform by area): the denominator of the surface error of `docs/VALIDATION.md`.
    pub mean_luminance: f64,
    /// The RMS over probes of the luminance standard error, relative to `mean_luminance`.
    pub rms_relative: f64,
    /// The largest luminance standard error, relative to `mean_luminance`.
    pub max_relative: f64,
}

/// The mean luminance and the RMS and maximum relative luminance standard error
/// ([`ReferenceProbe::luminance_std_error`]) of `probes`. Errors when the list is empty or
/// the mean luminance is not positive.
pub fn std_error_summary(probes: &[ReferenceProbe]) -> Result<StdErrorSummary> {
    if probes.is_empty() {
        return Err(Error::Option("reference probes: the list is empty".into()));
    }
    let n = probes.len() as f64;
    let mean = probes.iter().map(ReferenceProbe::luminance).sum::<f64>() / n;
    if !(mean > 0.0 && mean.is_finite()) {
        return Err(Error::Option(format!(
            "reference probes: the mean luminance is {mean}, not positive"
        )));
    }
    let se = probes.iter().map(ReferenceProbe::luminance_std_error);
    let ms = se.clone().map(|s| s * s).sum::<f64>() / n;
    let max = se.fold(0.0f64, f64::max);
    Ok(StdErrorSummary {
        mean_luminance: mean,
        rms_relative: ms.sqrt() / mean,
        max_relative: max / mean,
    })
}

/// Reads a reference probe file (see the module documentation). The columns are found by
/// name (in any order, extra columns ignored); the `probe` column must count 0, 1, 2, … .
/// Errors name the file and the 1-based line: a missing column, a row with the wrong number
/// of fields, a value that is not a number, a non-finite value or a negative standard
/// error.
pub fn read_reference_probes(path: &Path) -> Result<Vec<ReferenceProbe>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::read(path, e))?;
    parse_reference_probes(&Source::path(path), &text)
}

/// The columns a reference probe file must have, in the order they are written.
fn required_columns() -> Vec<&'static str> {
    PROBE_CSV_HEADER
        .split(',')
        .chain(STANDARD_ERROR_COLUMNS)
        .collect()
}

/// Parses reference probe CSV text; see [`read_reference_probes`].
pub fn parse_reference_probes(source: &Source, text: &str) -> Result<Vec<ReferenceProbe>> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let required = required_columns();
    let Some((h, header)) = lines.next() else {
        return Err(Error::invalid(
            source,
            format!(
                "the reference probe file is empty (expected the header {})",
                required.join(",")
            ),
        ));
    };
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let mut at = Vec::with_capacity(required.len());
    for name in &required {
        match names.iter().position(|n| n == name) {
            Some(i) => at.push(i),
            None => {
                return Err(Error::syntax(
                    source,
                    h + 1,
                    format!("missing column '{name}' (expected {})", required.join(",")),
                ));
            }
        }
    }
    let mut out = Vec::new();
    for (i, line) in lines {
        let line_no = i + 1;
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != names.len() {
            return Err(Error::syntax(
                source,
                line_no,
                format!(
                    "expected {} fields (as the header), got {}",
                    names.len(),
                    fields.len()
                ),
            ));
        }
        let field = |k: usize| (required[k], fields[at[k]]);
        let (name, text) = field(0);
        let index: usize = text.parse().map_err(|_| {
            Error::syntax(
                source,
                line_no,
                format!("column '{name}': '{text}' is not a probe index"),
            )
        })?;
        if index != out.len() {
            return Err(Error::syntax(
                source,
                line_no,
                format!(
                    "column '{name}': probe {index} where {} was expected",
                    out.len()
                ),
            ));
        }
        let mut v32 = [0.0f32; 6];
        for (k, v) in v32.iter_mut().enumerate() {
            let (name, text) = field(1 + k);
            *v = number(source, line_no, name, text)?;
        }
        let mut v64 = [0.0f64; 6];
        for (k, v) in v64.iter_mut().enumerate() {
            let (name, text) = field(7 + k);
            *v = number(source, line_no, name, text)?;
            if k >= 3 && *v < 0.0 {
                return Err(Error::syntax(
                    source,
                    line_no,
                    format!("column '{name}': a standard error cannot be negative ({text})"),
                ));
            }
        }
        out.push(ReferenceProbe {
            probe: Probe {
                position: Vec3::new(v32[0], v32[1], v32[2]),
                normal: Vec3::new(v32[3], v32[4], v32[5]),
            },
            irradiance: [v64[0], v64[1], v64[2]],
            std_error: [v64[3], v64[4], v64[5]],
        });
    }
    Ok(out)
}

/// A finite number in column `name`, or an error naming the line and column.
fn number<T>(source: &Source, line: usize, name: &str, text: &str) -> Result<T>
where
    T: std::str::FromStr + num_traits::Float,
{
    match text.parse::<T>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(Error::syntax(
            source,
            line,
            format!("column '{name}': '{text}' is not finite"),
        )),
        Err(_) => Err(Error::syntax(
            source,
            line,
            format!("column '{name}': '{text}' is not a number"),
        )),
    }
}

/// Writes Monte Carlo estimates at `probes` as the probe CSV with the standard-error
/// columns (the format [`read_reference_probes`] reads), through the atomic writer; returns
/// the irradiance and standard-error values as written (f32).
pub fn write_reference_probes(
    path: &Path,
    probes: &[Probe],
    estimates: &[crate::reference::PointEstimate],
) -> Result<(Vec<crate::mesh::Rgb>, Vec<crate::mesh::Rgb>)> {
    let (irr, se): (Vec<_>, Vec<_>) = estimates
        .iter()
        .map(|e| (e.irradiance_rgb(), e.std_error_rgb()))
        .unzip();
    crate::solution::write_probe_csv(
        path,
        probes,
        &irr,
        Some(crate::solution::ExtraColumns {
            names: STANDARD_ERROR_COLUMNS,
            values: &se,
        }),
    )?;
    Ok((irr, se))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Rgb;
    use crate::solution::{ExtraColumns, write_probe_csv};

    const HEADER: &str = "probe,x,y,z,nx,ny,nz,irr_r,irr_g,irr_b,irr_se_r,irr_se_g,irr_se_b";

    fn write(dir: &tempfile::TempDir, name: &str, text: &str) -> std::path::PathBuf {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    fn message(r: Result<Vec<ReferenceProbe>>) -> String {
        r.unwrap_err().to_string()
    }

    #[test]
    fn reads_a_small_file_and_reports_bad_lines() {
        let dir = tempfile::tempdir().unwrap();
        let good = format!(
            "{HEADER}\n0,1,2,3,0,0,1,4,5,6,0.1,0.2,0.3\n\n1,-1.5,0,0.25,1,0,0,0,0,0,0,0,0\n"
        );
        let p = write(&dir, "good.csv", &good);
        let got = read_reference_probes(&p).unwrap();
        assert_eq!(got.len(), 2);
        assert_eq!(got[0].probe.position, Vec3::new(1.0, 2.0, 3.0));
        assert_eq!(got[0].probe.normal, Vec3::Z);
        assert_eq!(got[0].irradiance, [4.0, 5.0, 6.0]);
        assert_eq!(got[0].std_error, [0.1, 0.2, 0.3]);
        assert_eq!(got[1].probe.position, Vec3::new(-1.5, 0.0, 0.25));
        let y = 0.2126 * 4.0 + 0.7152 * 5.0 + 0.0722 * 6.0;
        assert!((got[0].luminance() - y).abs() < 1e-12);
        let s = std_error_summary(&got).unwrap();
        assert!((s.mean_luminance - y / 2.0).abs() < 1e-12);
        let se = 0.2126 * 0.1 + 0.7152 * 0.2 + 0.0722 * 0.3;
        assert!((s.max_relative - se / (y / 2.0)).abs() < 1e-12);
        assert!((s.rms_relative - se / 2f64.sqrt() / (y / 2.0)).abs() < 1e-12);

        // Columns by name: another order and an extra column read the same.
        let shuffled = "irr_se_b,irr_se_g,irr_se_r,irr_b,irr_g,irr_r,nz,ny,nx,z,y,x,probe,note\n\
                        0.3,0.2,0.1,6,5,4,1,0,0,3,2,1,0,a\n";
        let p2 = write(&dir, "shuffled.csv", shuffled);
        assert_eq!(read_reference_probes(&p2).unwrap()[0], got[0]);

        let missing = "probe,x,y,z,nx,ny,nz,irr_r,irr_g,irr_b,irr_se_r,irr_se_g\n";
        let p3 = write(&dir, "missing.csv", missing);
        let m = message(read_reference_probes(&p3));
        assert!(m.contains("missing.csv") && m.contains("irr_se_b"), "{m}");
        assert!(m.contains("missing.csv:1:"), "{m}");

        let bad = format!(
            "{HEADER}\n0,1,2,3,0,0,1,4,5,6,0.1,0.2,0.3\n1,1,2,x3,0,0,1,4,5,6,0.1,0.2,0.3\n"
        );
        let p4 = write(&dir, "bad.csv", &bad);
        let m = message(read_reference_probes(&p4));
        assert!(m.contains("bad.csv:3:"), "{m}");
        assert!(m.contains("'z'") && m.contains("x3"), "{m}");

        let short = format!("{HEADER}\n0,1,2,3,0,0,1,4,5,6,0.1,0.2\n");
        let m = message(read_reference_probes(&write(&dir, "short.csv", &short)));
        assert!(m.contains(".csv:2:") && m.contains("13 fields"), "{m}");

        let negative = format!("{HEADER}\n0,1,2,3,0,0,1,4,5,6,0.1,-0.2,0.3\n");
        let m = message(read_reference_probes(&write(&dir, "neg.csv", &negative)));
        assert!(m.contains(".csv:2:") && m.contains("negative"), "{m}");

        let order = format!("{HEADER}\n1,1,2,3,0,0,1,4,5,6,0.1,0.2,0.3\n");
        let m = message(read_reference_probes(&write(&dir, "order.csv", &order)));
        assert!(m.contains(".csv:2:") && m.contains("probe 1"), "{m}");

        let inf = format!("{HEADER}\n0,1,2,inf,0,0,1,4,5,6,0.1,0.2,0.3\n");
        let m = message(read_reference_probes(&write(&dir, "inf.csv", &inf)));
        assert!(m.contains("not finite"), "{m}");

        let m = message(read_reference_probes(&write(&dir, "empty.csv", "")));
        assert!(m.contains("empty"), "{m}");
        assert!(read_reference_probes(&dir.path().join("absent.csv")).is_err());
        assert!(std_error_summary(&[]).is_err());
    }

    #[test]
    fn positions_round_trip_exactly_through_write_probe_csv() {
        let dir = tempfile::tempdir().unwrap();
        let scene = crate::mesh::load_scene("builtin:cornell").unwrap();
        let probes = crate::reference::surface_probes(&scene, 200, 11);
        let irr: Vec<Rgb> = (0..probes.len())
            .map(|i| Rgb([0.1 + i as f32 / 7.0, 1.0 / 3.0, 2.0]))
            .collect();
        let se = vec![Rgb([1e-3, 2e-3, 3e-3]); probes.len()];
        let p = dir.path().join("rt.csv");
        write_probe_csv(
            &p,
            &probes,
            &irr,
            Some(ExtraColumns {
                names: STANDARD_ERROR_COLUMNS,
                values: &se,
            }),
        )
        .unwrap();
        let back = read_reference_probes(&p).unwrap();
        assert_eq!(back.len(), probes.len());
        for ((b, p), c) in back.iter().zip(&probes).zip(&irr) {
            assert_eq!(b.probe, *p);
            assert_eq!(b.irradiance.map(|v| v as f32), c.0);
        }
    }
}
