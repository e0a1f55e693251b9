//! The cached Monte Carlo reference probes of tests/data/ (see tests/data/README.md): each
//! file must still match its scene (the probes are `surface_probes(scene, N, SEED)` of the
//! current scene definition, bit for bit, less those `uncovered_probes` drops) and meet the precision the accuracy tests rely
//! on (RMS luminance standard error ≤ 0.5% of the mean luminance).

use hofcr::mesh::{Scene, load_scene};
use hofcr::reference::{
    ReferenceProbe, read_reference_probes, std_error_summary, surface_probes, uncovered_probes,
};
use hofcr::visibility::ExactVisibility;
use std::path::{Path, PathBuf};

/// The probe count and seed every file of tests/data/ was generated with.
const PROBES: usize = 2000;
const SEED: u64 = 1;
/// The bound on the RMS over probes of the luminance standard error / mean luminance.
const MAX_RMS_RELATIVE_SE: f64 = 0.005;

fn manifest() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Reads `file` and checks it against `scene`: the probes, finite non-negative values, the
/// standard-error criterion. Returns the probes read.
fn check(scene_spec: &str, file: &Path) -> Vec<ReferenceProbe> {
    let scene = load_scene(scene_spec).unwrap();
    let data = read_reference_probes(file).unwrap();
    check_probes(&scene, &file.display().to_string(), &data);
    data
}

/// The checks of [`check`] on probes `data` of `scene` (named `what` in messages).
fn check_probes(scene: &Scene, what: &str, data: &[ReferenceProbe]) {
    let vis = ExactVisibility::build(scene, None).unwrap();
    let (expected, dropped) = uncovered_probes(
        surface_probes(scene, PROBES, SEED),
        &vis,
        f64::from(scene.bounds().diagonal()),
    );
    println!("{what}: {dropped} of {PROBES} probes under another surface");
    assert_eq!(data.len(), expected.len(), "{what}");
    for (i, (d, p)) in data.iter().zip(&expected).enumerate() {
        assert_eq!(
            d.probe, *p,
            "{what}: probe {i} differs from surface_probes({}, {PROBES}, {SEED}) less those \
             under another surface: the scene changed, regenerate the file (tests/data/README.md)",
            scene.name
        );
        assert!(
            d.irradiance.iter().chain(&d.std_error).all(|&v| v >= 0.0),
            "{what}: probe {i}: negative irradiance or standard error"
        );
    }
    let s = std_error_summary(data).unwrap();
    println!(
        "{what}: {} probes, mean luminance {:.6}, luminance SE / mean: RMS {:.4}%, max {:.4}%",
        data.len(),
        s.mean_luminance,
        100.0 * s.rms_relative,
        100.0 * s.max_relative
    );
    assert!(
        s.rms_relative <= MAX_RMS_RELATIVE_SE,
        "{what}: RMS relative standard error {} > {MAX_RMS_RELATIVE_SE}",
        s.rms_relative
    );
}

#[test]
fn cornell_reference_probes_match_the_scene() {
    check(
        "builtin:cornell",
        &manifest().join("tests/data/cornell-probes.csv"),
    );
}

#[test]
fn venus_room_reference_probes_match_the_scene() {
    // Not committed: built from ../shared and cached under target/ (tests/data/README.md).
    let Some((scene, reference)) = crate::common::venus_room() else {
        return;
    };
    check_probes(&scene, "the Venus room's cached reference", &reference);
}

#[test]
fn sculpture_reference_probes_match_the_scene() {
    check(
        "builtin:sculpture",
        &manifest().join("tests/data/sculpture-probes.csv"),
    );
}
