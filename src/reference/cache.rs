//! A cache of Monte Carlo reference probes keyed by what they depend on: the geometry,
//! every triangle's material and vertex colours, the sample count and the seeds. Compute a
//! scene's reference once with [`cached_reference`]; later calls read the file back.

use super::monte_carlo::{McOptions, MonteCarlo};
use super::probe_data::{ReferenceProbe, read_reference_probes, write_reference_probes};
use super::surface_error::{COVERED_FRACTION, surface_probes, uncovered_probes};
use super::vertex_yardstick::{VertexYardstick, sampled_rows};
use crate::error::{Error, Result};
use crate::mesh::Scene;
use crate::solution::{Probe, VertexTable, scene_geometry_hash};
use std::hash::{Hash, Hasher};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Probes of a cached reference, spread over the surface by area (those under another
/// surface then dropped: [`uncovered_probes`]).
pub const CACHE_PROBES: usize = 2000;

/// The seed that places them ([`surface_probes`]).
pub const CACHE_PROBE_SEED: u64 = 1;

/// Samples per probe of a cached reference: `hofcr chart`'s default, and what the tests use
/// for the scenes whose reference is not committed (a scan without a stated licence, whose
/// derived data stays out of the repository). The RMS standard error is about 0.3% of the
/// mean luminance on the Venus room.
pub const CACHE_SAMPLES: u64 = 32_768;

/// The cache folder of `hofcr chart` and the tests, relative to the crate's root.
pub const CACHE_DIR: &str = "target/hofcr-cache";

/// A reference read from the cache, or computed and written there.
#[derive(Clone, Debug)]
pub struct CachedReference {
    /// The probes with their estimates.
    pub probes: Vec<ReferenceProbe>,
    /// The cache file.
    pub path: PathBuf,
    /// Seconds the Monte Carlo run took when it was computed now; None when read back.
    pub computed_seconds: Option<f64>,
}

impl CachedReference {
    /// How many of the [`CACHE_PROBES`] were dropped as under another surface
    /// ([`uncovered_probes`]).
    pub fn dropped(&self) -> usize {
        CACHE_PROBES.saturating_sub(self.probes.len())
    }
}

/// A short, file-safe name for a SCENE spec: the builtin name or the file stem, every
/// character other than an ASCII letter or digit replaced by `-` (`builtin:sculpture:10000`
/// → `sculpture-10000`, `scenes/venus-room.toml` → `venus-room`).
pub fn short_name(spec: &str) -> String {
    let base = spec.strip_prefix("builtin:").unwrap_or_else(|| {
        Path::new(spec)
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or(spec)
    });
    base.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
        .collect()
}

/// What a cached reference depends on: the geometry, every triangle's material and vertex
/// colours, the sample count and the seeds. (`DefaultHasher` may change between Rust
/// releases; a changed key only means computing the reference again.)
pub fn reference_key(scene: &Scene, samples: u64) -> u64 {
    let mut h = std::hash::DefaultHasher::new();
    scene_geometry_hash(scene).hash(&mut h);
    samples.hash(&mut h);
    (CACHE_PROBES, CACHE_PROBE_SEED, McOptions::default().seed).hash(&mut h);
    COVERED_FRACTION.to_bits().hash(&mut h);
    for inst in &scene.instances {
        let mesh = &scene.model_of(inst).mesh;
        for t in 0..mesh.triangles().len() {
            let m = scene.material(inst, t);
            for c in m.reflectance.0.iter().chain(&m.emittance.0) {
                c.to_bits().hash(&mut h);
            }
        }
        if let Some(vr) = mesh.vertex_reflectance() {
            for c in vr.iter().flat_map(|c| c.0) {
                c.to_bits().hash(&mut h);
            }
        }
    }
    h.finish()
}

/// The reference probes of `scene` at `samples` paths per probe: read from
/// `dir/NAME-KEY-probes.csv` when that file exists, else computed ([`CACHE_PROBES`] probes,
/// reporting `progress(k)` as k more are done), written there and read back.
pub fn cached_reference(
    scene: &Scene,
    name: &str,
    samples: u64,
    dir: &Path,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<CachedReference> {
    let key = reference_key(scene, samples);
    let path = dir.join(format!("{name}-{key:016x}-probes.csv"));
    if path.exists() {
        return Ok(CachedReference {
            probes: read_reference_probes(&path)?,
            path,
            computed_seconds: None,
        });
    }
    let opts = McOptions {
        samples,
        ..McOptions::default()
    };
    let start = Instant::now();
    let mc = MonteCarlo::new(scene)?;
    let (probes, _) = uncovered_probes(
        surface_probes(scene, CACHE_PROBES, CACHE_PROBE_SEED),
        mc.visibility(),
        f64::from(scene.bounds().diagonal()),
    );
    let (estimates, _) = mc.probes(&probes, &opts, progress)?;
    std::fs::create_dir_all(dir).map_err(|e| Error::write(dir, e))?;
    write_reference_probes(&path, &probes, &estimates)?;
    Ok(CachedReference {
        probes: read_reference_probes(&path)?,
        path,
        computed_seconds: Some(start.elapsed().as_secs_f64()),
    })
}

/// Vertex rows of a cached per-vertex reference: every this-th used row.
pub const CACHE_VERTEX_STRIDE: usize = 10;

/// Paths per vertex of a cached per-vertex reference (at most; `hofcr chart` takes the smaller
/// of this and its `--reference-samples`).
pub const CACHE_VERTEX_SAMPLES: u64 = 1024;

/// A per-vertex reference read from the cache, or computed and written there.
pub struct CachedVertexReference {
    /// The yardstick at the sampled rows.
    pub yardstick: VertexYardstick,
    /// The cache file.
    pub path: PathBuf,
    /// Seconds the Monte Carlo run took when it was computed now; None when read back.
    pub computed_seconds: Option<f64>,
}

/// The per-vertex reference of `scene` at every `stride`-th used vertex row, `samples` paths
/// per vertex: read from `dir/NAME-KEY-vertices.csv` when it exists, else computed
/// ([`MonteCarlo::vertex_rows`]), written there (the probe CSV, the vertex normal as the
/// probe's) and read back. A file whose rows do not match the scene's is an error naming it.
pub fn cached_vertex_reference(
    scene: &Scene,
    name: &str,
    samples: u64,
    stride: usize,
    dir: &Path,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<CachedVertexReference> {
    let mut h = std::hash::DefaultHasher::new();
    (reference_key(scene, samples), stride).hash(&mut h);
    let path = dir.join(format!("{name}-{:016x}-vertices.csv", h.finish()));
    let table = VertexTable::new(scene);
    let rows = sampled_rows(&table, stride);
    let probes: Vec<Probe> = rows
        .iter()
        .map(|&r| {
            let row = &table.rows()[r as usize];
            Probe {
                position: row.position,
                normal: row.normal,
            }
        })
        .collect();
    let start = Instant::now();
    let computed = if path.exists() {
        None
    } else {
        let opts = McOptions {
            samples,
            ..McOptions::default()
        };
        let mc = MonteCarlo::new(scene)?;
        let (estimates, _) = mc.vertex_rows(&table, &rows, &opts, progress)?;
        std::fs::create_dir_all(dir).map_err(|e| Error::write(dir, e))?;
        write_reference_probes(&path, &probes, &estimates)?;
        Some(start.elapsed().as_secs_f64())
    };
    let read = read_reference_probes(&path)?;
    let matches = read.len() == probes.len()
        && read
            .iter()
            .zip(&probes)
            .all(|(r, p)| r.probe.position == p.position);
    if !matches {
        return Err(Error::Option(format!(
            "{}: {} rows that are not this scene's {} sampled vertices",
            path.display(),
            read.len(),
            probes.len()
        )));
    }
    let truth = read.iter().map(|r| r.irradiance).collect();
    let std_error = read
        .iter()
        .map(ReferenceProbe::luminance_std_error)
        .collect();
    Ok(CachedVertexReference {
        yardstick: VertexYardstick::new(scene, rows, truth, std_error)?,
        path,
        computed_seconds: computed,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_names_are_file_safe() {
        assert_eq!(short_name("builtin:cornell"), "cornell");
        assert_eq!(short_name("scenes/venus-room.toml"), "venus-room");
        assert_eq!(short_name("builtin:sculpture:10000"), "sculpture-10000");
        assert_eq!(short_name("a b/c d.obj"), "c-d");
    }

    #[test]
    fn the_reference_key_follows_materials_and_samples() {
        let a = crate::mesh::load_scene("builtin:cornell").unwrap();
        let mut b = crate::mesh::load_scene("builtin:cornell").unwrap();
        assert_eq!(reference_key(&a, 64), reference_key(&b, 64));
        assert_ne!(reference_key(&a, 64), reference_key(&a, 128));
        b.instances[0].material_override = Some(crate::mesh::Material {
            name: "grey".into(),
            reflectance: crate::rgb::Rgb([0.3; 3]),
            emittance: crate::rgb::Rgb([0.0; 3]),
        });
        assert_ne!(reference_key(&a, 64), reference_key(&b, 64));
    }
}
