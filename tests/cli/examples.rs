//! The 15 per-pair examples (`examples/<radiosity>_<irradiance>.rs`, issue 11): their shared
//! body `examples/pair/mod.rs` bakes `builtin:cornell` at the examples' defaults for every
//! valid pair, and each report must be sane: an image written, the error finite and within
//! its measured bound, the memory figures consistent with each other.

// `run` reads the process's arguments: it is the examples' entry point, not the test's.
#[allow(dead_code)]
#[path = "../../examples/pair/mod.rs"]
mod pair;

use hofcr::basis::{Basis, BasisPair, Bilinear, Constant, Cubic, Linear, Quadratic, SubBasis};
use pair::{Args, Report};
use std::path::{Path, PathBuf};
use std::sync::{RwLock, RwLockReadGuard};
use std::time::Instant;

/// The bakes measure a solve's peak heap with the counting allocator of
/// `examples/pair/mod.rs`, which is the allocator of this whole test binary: another test
/// freeing a large buffer (a decoded image) during a bake would lower the measured peak. The
/// bakes hold this lock exclusively, every other test of the binary holds it shared.
static HEAP: RwLock<()> = RwLock::new(());

/// The shared hold on [`HEAP`] of a test that does not measure the heap.
pub(super) fn heap_shared() -> RwLockReadGuard<'static, ()> {
    HEAP.read().unwrap_or_else(|e| e.into_inner())
}

/// The surface error (%) each pair gave on `builtin:cornell` at link error 1e-3 (the
/// examples' defaults), measured in release and in the test profile (the same figures to
/// the 0.01% shown): the bound is 1.3 × this, so a pair that loses 30% of its accuracy
/// fails. The error falls with the irradiance basis's order (constant 31%, linear 25%,
/// bilinear ~20%, quadratic ~18%, cubic ~14-16%); the mean ratio stays 0.90-0.94 (light
/// is lost, never gained).
const MEASURED_ERROR_PERCENT: [(BasisPair, f64); 15] = [
    (BasisPair::ConstantConstant, 30.94),
    (BasisPair::ConstantLinear, 25.03),
    (BasisPair::ConstantBilinear, 20.55),
    (BasisPair::ConstantQuadratic, 18.72),
    (BasisPair::ConstantCubic, 16.31),
    (BasisPair::LinearLinear, 24.25),
    (BasisPair::LinearBilinear, 19.76),
    (BasisPair::LinearQuadratic, 17.84),
    (BasisPair::LinearCubic, 15.40),
    (BasisPair::BilinearBilinear, 19.36),
    (BasisPair::BilinearQuadratic, 17.38),
    (BasisPair::BilinearCubic, 14.52),
    (BasisPair::QuadraticQuadratic, 16.80),
    (BasisPair::QuadraticCubic, 13.61),
    (BasisPair::CubicCubic, 13.51),
];

/// Bakes the default scene with `R`/`E`, the image going into `dir`.
fn bake<R: SubBasis<E>, E: Basis>(dir: &Path) -> Report {
    let mut args = Args::defaults::<R, E>();
    args.out = dir.join(format!("{}-{}.png", R::KIND, E::KIND));
    let report =
        pair::bake::<R, E>(&args).unwrap_or_else(|e| panic!("{}/{}: {e}", R::KIND, E::KIND));
    println!("{report}\n");
    report
}

fn check(report: &Report) {
    let pair = report.pair;
    let image = &report.image;
    let bytes = std::fs::read(image).unwrap_or_else(|e| panic!("{}: {e}", image.display()));
    assert!(
        bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
        "{pair}: {} is not a PNG",
        image.display()
    );
    let decoded = image::load_from_memory(&bytes)
        .unwrap_or_else(|e| panic!("{pair}: {}: {e}", image.display()))
        .to_rgb8();
    assert_eq!(
        decoded.dimensions(),
        (480, 480),
        "{pair}: the Cornell box is square"
    );
    let pixels = decoded.pixels().len();
    let lit = decoded
        .pixels()
        .filter(|p| p.0.iter().any(|&c| c > 16))
        .count();
    assert!(
        lit > pixels / 4,
        "{pair}: only {lit} of {pixels} pixels are lit, yet the box fills the view"
    );

    assert!(
        report.leaves > 0 && report.leaves < report.elements,
        "{pair}: {report:?}"
    );
    assert!(
        report.iterations > 0 && report.converged,
        "{pair}: {report:?}"
    );
    // The formula counts a subset of what the solution holds; the solution is allocated
    // during the solve, so the solve's peak heap (counting allocator) is at least it.
    assert!(
        report.formula_bytes > 0 && report.formula_bytes <= report.solution_bytes,
        "{pair}: formula {} B > solution {} B",
        report.formula_bytes,
        report.solution_bytes
    );
    assert!(
        report.solution_bytes <= report.peak_heap_bytes,
        "{pair}: solution {} B > peak heap of the solve {} B",
        report.solution_bytes,
        report.peak_heap_bytes
    );

    let error = report
        .error
        .unwrap_or_else(|| panic!("{pair}: no error measured"));
    let measured = MEASURED_ERROR_PERCENT
        .iter()
        .find(|(p, _)| *p == pair)
        .map(|(_, e)| *e)
        .unwrap_or_else(|| panic!("{pair}: no measured error"));
    let percent = 100.0 * error.relative;
    assert!(
        percent.is_finite() && percent > 0.0 && percent <= 1.3 * measured,
        "{pair}: surface error {percent:.2}% above 1.3 × the measured {measured}%"
    );
    assert!(
        (0.85..=1.0).contains(&error.mean_ratio),
        "{pair}: mean ratio {:.3} outside [0.85, 1]",
        error.mean_ratio
    );
}

#[test]
fn every_pair_bakes_the_cornell_box() {
    let _heap = HEAP.write().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().expect("a temporary directory");
    let start = Instant::now();
    let reports = [
        bake::<Constant, Constant>(dir.path()),
        bake::<Constant, Linear>(dir.path()),
        bake::<Constant, Bilinear>(dir.path()),
        bake::<Constant, Quadratic>(dir.path()),
        bake::<Constant, Cubic>(dir.path()),
        bake::<Linear, Linear>(dir.path()),
        bake::<Linear, Bilinear>(dir.path()),
        bake::<Linear, Quadratic>(dir.path()),
        bake::<Linear, Cubic>(dir.path()),
        bake::<Bilinear, Bilinear>(dir.path()),
        bake::<Bilinear, Quadratic>(dir.path()),
        bake::<Bilinear, Cubic>(dir.path()),
        bake::<Quadratic, Quadratic>(dir.path()),
        bake::<Quadratic, Cubic>(dir.path()),
        bake::<Cubic, Cubic>(dir.path()),
    ];
    println!("15 bakes in {:.1} s", start.elapsed().as_secs_f64());
    let pairs: Vec<BasisPair> = reports.iter().map(|r| r.pair).collect();
    assert_eq!(pairs, BasisPair::ALL, "one report per valid pair, in order");
    println!("pair | solve s | leaves | elements | solution B | peak heap B | error %");
    for r in &reports {
        println!(
            "{} | {:.3} | {} | {} | {} | {} | {:.2}",
            r.pair,
            r.solve_seconds,
            r.leaves,
            r.elements,
            r.solution_bytes,
            r.peak_heap_bytes,
            r.error.map_or(f64::NAN, |e| 100.0 * e.relative)
        );
    }
    for r in &reports {
        check(r);
    }
}

#[test]
fn arguments_parse_as_documented() {
    let _heap = heap_shared();
    let parse = |a: &[&str]| Args::parse::<Constant, Linear>(a.iter().map(|s| s.to_string()));
    let defaults = parse(&[]).expect("no arguments");
    assert_eq!(defaults.scene, "builtin:cornell");
    assert!(
        defaults
            .probes
            .as_deref()
            .is_some_and(|p| p.ends_with("tests/data/cornell-probes.csv") && p.is_file())
    );
    assert_eq!(defaults.link_error, 1e-3);
    assert_eq!(defaults.out, Path::new("out/examples/constant-linear.png"));
    assert_eq!(defaults.size, [480, 480]);

    // Another scene without probes: no error measured rather than the Cornell box's probes.
    let other = parse(&["scenes/cube.obj", "--link-error", "3e-3"]).expect("scene only");
    assert_eq!(other.scene, "scenes/cube.obj");
    assert_eq!(other.probes, None);
    assert_eq!(other.link_error, 3e-3);
    assert_eq!(other.size, [640, 360]);

    let all = parse(&[
        "--out",
        "a/b.png",
        "builtin:sculpture",
        "p.csv",
        "--size",
        "320x200",
    ])
    .expect("everything");
    assert_eq!(all.probes, Some(PathBuf::from("p.csv")));
    assert_eq!(all.out, Path::new("a/b.png"));
    assert_eq!(all.size, [320, 200]);

    for bad in [
        &["--link-error", "x"][..],
        &["--link-error", "-1"],
        &["--link-error"],
        &["--size", "640"],
        &["--frobnicate"],
        &["a", "b", "c"],
    ] {
        assert!(parse(bad).is_err(), "{bad:?} should not parse");
    }
}
