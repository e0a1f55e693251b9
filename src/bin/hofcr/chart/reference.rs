//! The scenes the charts measure and their Monte Carlo yardsticks: the committed probes of
//! `tests/data/` for the standard scenes made of our own geometry, else a reference computed
//! once and cached (the Venus room's too: data derived from `venus.ply`, whose licence is
//! unstated, is not committed).

use super::{Bench, ChartArgs};
use crate::load_scene_reporting;
use crate::progress::progress;
use hofcr::mesh::Scene;
use hofcr::reference::{
    CACHE_PROBES, CACHE_VERTEX_SAMPLES, CACHE_VERTEX_STRIDE, COVERED_FRACTION, ReferenceProbe,
    VertexYardstick, Yardstick, cached_reference, cached_vertex_reference, read_reference_probes,
    sampled_rows, short_name,
};
use hofcr::solution::VertexTable;
use std::path::{Path, PathBuf};

/// A standard scene of the charts (tests/data/README.md says how their probes were made).
pub struct Standard {
    /// The SCENE spec.
    pub spec: &'static str,
    /// The committed probes, relative to the repository root; None for a scene whose
    /// reference is computed and cached (`--cache`).
    pub probes: Option<&'static str>,
}

/// `builtin:cornell`.
pub const CORNELL: Standard = Standard {
    spec: "builtin:cornell",
    probes: Some("tests/data/cornell-probes.csv"),
};

/// The report's experiment: the Venus head in a room.
pub const VENUS_ROOM: Standard = Standard {
    spec: "scenes/venus-room.toml",
    probes: None,
};

/// `builtin:sculpture` at its default size.
pub const SCULPTURE: Standard = Standard {
    spec: "builtin:sculpture",
    probes: Some("tests/data/sculpture-probes.csv"),
};

const STANDARDS: [&Standard; 3] = [&CORNELL, &VENUS_ROOM, &SCULPTURE];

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
        let vertices = vertex_reference_for(args, &spec, &loaded.scene)?;
        benches.push(Bench {
            name: short_name(&spec),
            spec,
            scene: loaded.scene,
            prebuilt: loaded.prebuilt,
            yardstick,
            vertices,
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
    if let Some(probes) = STANDARDS
        .iter()
        .find(|s| s.spec == spec)
        .and_then(|s| s.probes)
    {
        let path = repository_path(probes);
        if path.exists() {
            return read_reference_probes(&path);
        }
    }
    let bar = progress(CACHE_PROBES as u64, "reference probes");
    let cached = cached_reference(
        scene,
        &short_name(spec),
        args.reference_samples,
        &args.cache,
        &|k| bar.inc(k),
    )?;
    bar.finish_and_clear();
    let what = format!(
        "Monte Carlo reference ({} probes × {} samples{})",
        cached.probes.len(),
        args.reference_samples,
        match cached.dropped() {
            0 => String::new(),
            n => format!(
                "; {n} of {CACHE_PROBES} dropped, under another surface within \
                 {COVERED_FRACTION:e} of the scene's diagonal"
            ),
        }
    );
    say_cached(spec, &what, cached.computed_seconds, &cached.path);
    Ok(cached.probes)
}

/// The per-vertex reference of `spec` (every [`CACHE_VERTEX_STRIDE`]-th vertex, at most
/// [`CACHE_VERTEX_SAMPLES`] paths each, `--reference-samples` if fewer): cached, else
/// computed and cached under `--cache`.
fn vertex_reference_for(
    args: &ChartArgs,
    spec: &str,
    scene: &Scene,
) -> hofcr::Result<VertexYardstick> {
    let samples = args.reference_samples.min(CACHE_VERTEX_SAMPLES);
    let rows = sampled_rows(&VertexTable::new(scene), CACHE_VERTEX_STRIDE).len();
    let bar = progress(rows as u64, "reference vertices");
    let cached = cached_vertex_reference(
        scene,
        &short_name(spec),
        samples,
        CACHE_VERTEX_STRIDE,
        &args.cache,
        &|k| bar.inc(k),
    )?;
    bar.finish_and_clear();
    let what = format!("per-vertex Monte Carlo reference ({rows} vertices × {samples} samples)");
    say_cached(spec, &what, cached.computed_seconds, &cached.path);
    Ok(cached.yardstick)
}

/// Says where a reference came from: computed now (with its seconds) or read from the cache.
fn say_cached(spec: &str, what: &str, computed_seconds: Option<f64>, path: &Path) {
    match computed_seconds {
        Some(s) => eprintln!(
            "chart: {spec}: {what} in {s:.1} s, cached as {}",
            path.display()
        ),
        None => eprintln!(
            "chart: {spec}: {what} from the cached reference {}",
            path.display()
        ),
    }
}
