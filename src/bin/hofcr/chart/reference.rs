//! The scenes the charts measure and their Monte Carlo yardsticks: the committed probes of
//! `tests/data/` for the standard scenes, else a reference computed once and cached.

use super::{Bench, ChartArgs};
use crate::load_scene_reporting;
use crate::progress::progress;
use hofcr::mesh::Scene;
use hofcr::reference::{
    McOptions, MonteCarlo, ReferenceProbe, Yardstick, read_reference_probes, surface_probes,
    write_reference_probes,
};
use hofcr::solution::scene_geometry_hash;
use std::hash::{Hash, Hasher};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A scene with committed reference probes (tests/data/README.md says how they were made).
pub struct Standard {
    /// Short name, used in file names and legends.
    pub name: &'static str,
    /// The SCENE spec.
    pub spec: &'static str,
    /// The committed probes, relative to the repository root.
    pub probes: &'static str,
}

/// `builtin:cornell`.
pub const CORNELL: Standard = Standard {
    name: "cornell",
    spec: "builtin:cornell",
    probes: "tests/data/cornell-probes.csv",
};

/// The report's experiment: the Venus head in a room.
pub const VENUS_ROOM: Standard = Standard {
    name: "venus-room",
    spec: "scenes/venus-room.toml",
    probes: "tests/data/venus-room-probes.csv",
};

/// `builtin:sculpture` at its default size.
pub const SCULPTURE: Standard = Standard {
    name: "sculpture",
    spec: "builtin:sculpture",
    probes: "tests/data/sculpture-probes.csv",
};

const STANDARDS: [&Standard; 3] = [&CORNELL, &VENUS_ROOM, &SCULPTURE];

/// Probes of a computed reference (as the committed ones: `surface_probes(scene, 2000, 1)`).
const PROBES: usize = 2000;
const PROBE_SEED: u64 = 1;

/// A path of the repository: as given when it exists from here, else under the crate's
/// source folder (so `hofcr chart` also runs from elsewhere in a checkout).
pub fn repository_path(relative: &str) -> PathBuf {
    let here = PathBuf::from(relative);
    if here.exists() {
        return here;
    }
    let there = Path::new(env!("CARGO_MANIFEST_DIR")).join(relative);
    if there.exists() { there } else { here }
}

/// A short name for a scene spec: the standard's, else the file stem or builtin name.
pub fn short_name(spec: &str) -> String {
    if let Some(s) = STANDARDS.iter().find(|s| s.spec == spec) {
        return s.name.to_string();
    }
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

/// Loads every scene of `--scene` (default: Cornell and the Venus room) with its yardstick.
/// The default Venus room is skipped, with a message, where its mesh is absent.
pub fn load_benches(args: &ChartArgs) -> hofcr::Result<Vec<Bench>> {
    let mut benches = Vec::new();
    for spec in args.scene_specs() {
        let defaulted = args.scene.is_empty();
        let path_spec = if spec.starts_with("builtin:") {
            spec.clone()
        } else {
            repository_path(&spec).to_string_lossy().into_owned()
        };
        let loaded = match load_scene_reporting(&path_spec) {
            Ok(s) => s,
            Err(e) if defaulted && spec == VENUS_ROOM.spec => {
                eprintln!("chart: skipping the Venus room: {e}");
                continue;
            }
            Err(e) => return Err(e),
        };
        let reference = reference_for(args, &spec, &loaded.scene)?;
        let yardstick = Yardstick::new(&loaded.scene, &reference)?;
        benches.push(Bench {
            name: short_name(&spec),
            spec,
            scene: loaded.scene,
            prebuilt: loaded.prebuilt,
            yardstick,
        });
    }
    if benches.is_empty() {
        return Err(hofcr::Error::Option("chart: no scene to measure".into()));
    }
    Ok(benches)
}

/// The reference probes of `spec`: `--probes`, the committed file, or the cached (else
/// computed, then cached) Monte Carlo run.
fn reference_for(
    args: &ChartArgs,
    spec: &str,
    scene: &Scene,
) -> hofcr::Result<Vec<ReferenceProbe>> {
    if let Some(p) = &args.probes {
        return read_reference_probes(p);
    }
    if let Some(s) = STANDARDS.iter().find(|s| s.spec == spec) {
        let path = repository_path(s.probes);
        if path.exists() {
            return read_reference_probes(&path);
        }
    }
    let key = reference_key(scene, args.reference_samples);
    let path = args
        .cache
        .join(format!("{}-{key:016x}-probes.csv", short_name(spec)));
    if path.exists() {
        eprintln!("chart: {spec}: cached reference {}", path.display());
        return read_reference_probes(&path);
    }
    let probes = surface_probes(scene, PROBES, PROBE_SEED);
    let opts = McOptions {
        samples: args.reference_samples,
        ..McOptions::default()
    };
    let start = Instant::now();
    let mc = MonteCarlo::new(scene)?;
    let bar = progress(probes.len() as u64, "reference probes");
    let (estimates, _) = mc.probes(&probes, &opts, &|k| bar.inc(k))?;
    bar.finish_and_clear();
    std::fs::create_dir_all(&args.cache).map_err(|e| hofcr::Error::write(&args.cache, e))?;
    write_reference_probes(&path, &probes, &estimates)?;
    eprintln!(
        "chart: {spec}: Monte Carlo reference ({} probes × {} samples) in {:.1} s, cached as {}",
        probes.len(),
        opts.samples,
        start.elapsed().as_secs_f64(),
        path.display()
    );
    read_reference_probes(&path)
}

/// What a cached reference depends on: the geometry, every triangle's material and vertex
/// colours, and the sample count. (`DefaultHasher` may change between Rust releases; a
/// changed key only means computing the reference again.)
fn reference_key(scene: &Scene, samples: u64) -> u64 {
    let mut h = std::hash::DefaultHasher::new();
    scene_geometry_hash(scene).hash(&mut h);
    samples.hash(&mut h);
    (PROBES, PROBE_SEED, McOptions::default().seed).hash(&mut h);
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
        let a = hofcr::mesh::load_scene("builtin:cornell").unwrap();
        let mut b = hofcr::mesh::load_scene("builtin:cornell").unwrap();
        assert_eq!(reference_key(&a, 64), reference_key(&b, 64));
        assert_ne!(reference_key(&a, 64), reference_key(&a, 128));
        b.instances[0].material_override = Some(hofcr::mesh::Material {
            name: "grey".into(),
            reflectance: hofcr::mesh::Rgb([0.3; 3]),
            emittance: hofcr::mesh::Rgb([0.0; 3]),
        });
        assert_ne!(reference_key(&a, 64), reference_key(&b, 64));
    }
}
