//! `hofcr chart` from outside: every chart writes its PNG, SVG and CSV, tables their
//! Markdown, a reference computed for a scene without one is cached and reused, and bad
//! options are refused before any work.

use crate::common;

use common::hofcr;
use std::path::Path;
use std::process::Output;

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// A PNG of the chart size with something drawn on it, and an SVG that names `legend`.
fn assert_chart(stem: &Path, legend: &str) {
    let img = image::open(stem.with_extension("png"))
        .unwrap_or_else(|e| panic!("{}: {e}", stem.display()))
        .to_rgb8();
    assert_eq!(img.dimensions(), (1200, 640));
    let ink = img.pixels().filter(|p| p.0 != [255, 255, 255]).count();
    assert!(
        ink > 5_000,
        "{}: only {ink} non-white pixels",
        stem.display()
    );
    let svg = std::fs::read_to_string(stem.with_extension("svg")).unwrap();
    assert!(svg.contains(legend), "{}: no '{legend}'", stem.display());
}

fn csv_rows(path: &Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

#[test]
fn error_time_charts_a_sweep_and_caches_its_reference() {
    let _heap = super::examples::heap_shared();
    let dir = tempfile::tempdir().unwrap();
    let (out, cache) = (dir.path().join("charts"), dir.path().join("cache"));
    let args = [
        "chart",
        "error-time",
        "--scene",
        "builtin:plates",
        "--pairs",
        "constant/linear,linear/quadratic",
        "--gather-pairs",
        "constant/linear",
        "--receiver-pairs",
        "constant/linear",
        "--link-errors",
        "1e-2,1e-3",
        "--mc-samples",
        "4,16",
        "--reference-samples",
        "256",
        "--out",
        out.to_str().unwrap(),
        "--cache",
        cache.to_str().unwrap(),
    ];
    let o = hofcr(&args);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("Monte Carlo reference"), "{}", text(&o));
    assert_chart(&out.join("error-time-plates"), "shoot linear/quadratic");
    assert_chart(&out.join("leaves-error-plates"), "gather constant/linear");
    let rows = csv_rows(&out.join("error-time-plates.csv"));
    assert_eq!(
        rows[0][..6],
        [
            "scene",
            "solver",
            "pair",
            "link_cubature",
            "link_error",
            "error"
        ]
    );
    // Four curves of two link errors (the last with one more receiver node), and two Monte
    // Carlo points.
    assert_eq!(rows.len(), 1 + 4 * 2 + 2);
    assert_eq!(rows.iter().filter(|r| r[3] == "receiver").count(), 2);
    for r in &rows[1..9] {
        let e: f64 = r[5].parse().unwrap();
        // The plates are analytic and simple: every solve is within 20% of Monte Carlo.
        assert!(e.is_finite() && e < 0.2, "{r:?}");
    }
    // A finer link error gives a smaller error on the plates (a single direct transfer).
    let err = |pair: &str, le: &str| -> f64 {
        rows.iter()
            .find(|r| r[1] == "shoot" && r[2] == pair && r[3] == "equal" && r[4] == le)
            .map(|r| r[5].parse().unwrap())
            .unwrap()
    };
    assert!(err("constant/linear", "1e-3") <= err("constant/linear", "1e-2"));
    // Per vertex: the map, `direct` and `full` after shooting each gather pair at each link
    // error, and the Monte Carlo points; the gathers are no worse than their map here (one
    // direct transfer, which they compute exactly).
    assert_chart(&out.join("error-time-vertices-plates"), "final gather full");
    // The same curves by surface at the probes.
    assert_chart(
        &out.join("error-time-gather-surface-plates"),
        "final gather direct",
    );
    let rows = csv_rows(&out.join("error-time-vertices-plates.csv"));
    assert_eq!(rows.len(), 1 + 2 * 3 + 2);
    for k in [1, 4] {
        let map: f64 = rows[k][4].parse().unwrap();
        for r in &rows[k + 1..k + 3] {
            let e: f64 = r[4].parse().unwrap();
            assert!(e <= map + 0.01, "{r:?} against the map's {map}");
        }
    }
    // The second run finds the reference in the cache.
    let again = hofcr(&args);
    assert!(again.status.success(), "{}", text(&again));
    assert!(
        text(&again).contains("cached reference"),
        "{}",
        text(&again)
    );
}

#[test]
fn convergence_scaling_and_decomposition_write_their_files() {
    let _heap = super::examples::heap_shared();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("charts");
    let o = dir.path().to_str().unwrap();
    let common = [
        "--scene",
        "builtin:plates",
        "--reference-samples",
        "64",
        "--cache",
        o,
        "--out",
        out.to_str().unwrap(),
    ];
    for which in ["convergence", "decomposition"] {
        let mut args = vec!["chart", which];
        args.extend(common);
        let r = hofcr(&args);
        assert!(r.status.success(), "{which}: {}", text(&r));
    }
    assert_chart(&out.join("convergence-plates"), "shoot constant/linear");
    assert_chart(&out.join("residual-plates"), "gather linear/quadratic");
    let md = std::fs::read_to_string(out.join("decomposition.md")).unwrap();
    // Eighteen configurations for each of two pairs, then the error by object: both plates
    // (the probes are uniform by area, so both hold some) for each pair; then by tilt: the
    // plates face up and down, for three configurations and two pairs; then the vertex error
    // by object: the built-in is one block, for two configurations and two pairs.
    let rows: Vec<&str> = md.lines().filter(|l| l.starts_with("| plates")).collect();
    assert_eq!(rows.iter().filter(|l| l.contains(" pp |")).count(), 36);
    assert_eq!(
        rows.iter().filter(|l| !l.contains(" pp |")).count(),
        4 + 12 + 4,
        "{md}"
    );
    assert!(md.contains("## Per vertex, by object"), "{md}");
    assert_eq!(
        rows.iter().filter(|l| l.contains("| up |")).count(),
        6,
        "{md}"
    );
    assert!(md.contains("`--paper-literal`"));
    let r = hofcr(&[
        "chart",
        "scaling",
        "--sizes",
        "2000,4000",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", text(&r));
    assert_chart(&out.join("scaling-time"), "solve constant/linear");
    assert_chart(&out.join("scaling-memory"), "model bytes");
    assert_eq!(csv_rows(&out.join("scaling.csv")).len(), 3);
}

#[test]
fn bad_chart_options_are_refused_before_any_work() {
    let _heap = super::examples::heap_shared();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("charts");
    for (args, says) in [
        (vec!["--pairs", "linear/constant"], "--pairs"),
        (vec!["--link-errors", "1e-3,abc"], "--link-errors"),
        (vec!["--link-errors", "-1"], "--link-errors"),
        (vec!["--mc-samples", "0"], "--mc-samples"),
        (vec!["--sizes", "1.5"], "--sizes"),
        (
            vec!["--probes", "p.csv"],
            "--probes needs exactly one --scene",
        ),
    ] {
        let mut a = vec!["chart", "error-time", "--out", out.to_str().unwrap()];
        a.extend(&args);
        let o = hofcr(&a);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", text(&o));
        assert!(text(&o).contains(says), "{args:?}: {}", text(&o));
        assert!(!out.exists(), "{args:?}: nothing written");
    }
}
