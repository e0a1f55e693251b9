//! The command line from outside: exit statuses, one-line errors, every option of DESIGN §4
//! parsing.

mod common;

use std::process::{Command, Output};

fn hofcr(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hofcr"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn info_describes_a_builtin_scene() {
    let o = hofcr(&["info", "builtin:furnace"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    for key in [
        "triangles: 192",
        "vertices: 98",
        "objects: 1",
        "instances: 1",
        "materials: 1",
        "emitters: 1 objects, 192 triangles",
        "emitted power: 6.000000 W",
        "bounding box: min (0.000000, 0.000000, 0.000000) max (1.000000, 1.000000, 1.000000)",
        "degenerate triangles dropped: 0",
        "load time:",
    ] {
        assert!(out.contains(key), "missing '{key}' in:\n{out}");
    }
}

#[test]
fn bad_input_is_one_line_naming_the_file_with_status_1() {
    let dir = tempfile::tempdir().unwrap();
    let p = common::write(
        dir.path(),
        "bad.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n",
    );
    let o = hofcr(&["info", p.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(e.starts_with("error: ") && e.contains("bad.obj:4:"), "{e}");
}

#[test]
fn unbuilt_machinery_exits_2_with_not_implemented() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o.csv");
    let stats = dir.path().join("s.json");
    for args in [
        vec!["demo"],
        vec![
            "bake",
            "builtin:plates",
            "--out",
            out.to_str().unwrap(),
            "--stats",
            stats.to_str().unwrap(),
        ],
        vec![
            "render",
            "m.irrmap",
            "--scene",
            "builtin:plates",
            "--out",
            "i.png",
        ],
        vec!["chart", "--anything"],
        vec!["info", "map.irrmap"],
    ] {
        let o = hofcr(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("not implemented yet: "),
            "{args:?}: {}",
            stderr(&o)
        );
    }
    assert!(!out.exists() && !stats.exists(), "no output written");
}

#[test]
fn every_bake_option_parses() {
    let o = hofcr(&[
        "bake",
        "builtin:furnace",
        "--radiosity-basis",
        "linear",
        "--irradiance-basis",
        "quadratic",
        "--solver",
        "gather",
        "--link-error",
        "1e-4",
        "--tolerance",
        "1e-4",
        "--max-iterations",
        "10",
        "--visibility",
        "exact",
        "--threads",
        "2",
        "--min-area",
        "1e-7",
        "--max-depth",
        "6",
        "--max-elements",
        "100000",
        "--kappa",
        "0.5",
        "--cluster-weights",
        "1,1,1",
        "--renderer",
        "software",
        "--camera",
        "0.5,-2,0.5,0.5,0.5,0.5,40",
        "--width",
        "64",
        "--height",
        "48",
        "--emitter-estimate",
        "mean",
        "--cluster-normal",
        "unit",
        "--self-transfer",
        "upper",
        "--half-space-push",
        "off",
        "--paper-literal",
        "--out",
        "a.csv",
        "--out",
        "b.png",
        "--out",
        "c.irrmap",
        "--stats",
        "s.json",
        "--probes",
        "p.csv",
        "--probes-out",
        "q.csv",
    ]);
    // Parsing succeeded: the run reached the solver, which is not built yet.
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn bad_options_are_refused() {
    for (args, needle) in [
        (
            vec![
                "bake",
                "builtin:furnace",
                "--out",
                "x.csv",
                "--link-error",
                "-1",
            ],
            "--link-error",
        ),
        (
            vec!["bake", "builtin:furnace", "--out", "x.stl"],
            "unknown output type",
        ),
        (
            vec![
                "bake",
                "builtin:furnace",
                "--out",
                "x.csv",
                "--solver",
                "magic",
            ],
            "magic",
        ),
        (
            vec![
                "bake",
                "builtin:furnace",
                "--out",
                "x.csv",
                "--camera",
                "1,2,3",
            ],
            "7 numbers",
        ),
        (vec!["bake", "builtin:furnace"], "--out"),
    ] {
        let o = hofcr(&args);
        assert_ne!(o.status.code(), Some(0), "{args:?}");
        assert!(stderr(&o).contains(needle), "{args:?}: {}", stderr(&o));
    }
}
