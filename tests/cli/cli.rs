//! The command line from outside: exit statuses, one-line errors, every option of `docs/CLI.md`
//! parsing.

use crate::common;

use common::{hofcr, stderr};

#[test]
fn info_describes_a_builtin_scene() {
    let _heap = super::examples::heap_shared();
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
    let _heap = super::examples::heap_shared();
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
    let _heap = super::examples::heap_shared();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("i.png");
    let o = hofcr(&[
        "render",
        "m.irrmap",
        "--scene",
        "builtin:plates",
        "--out",
        out.to_str().unwrap(),
        "--renderer",
        "gpu",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("not implemented yet: "),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists(), "no output written");
}

#[test]
fn every_bake_option_parses() {
    let _heap = super::examples::heap_shared();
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
        "--directional",
        "fluence",
        "--emitter-variation",
        "off",
        "--unfilled-near",
        "accept",
        "--node-plane",
        "emitter",
        "--harmonic-push",
        "basis",
        "--link-radiosity",
        "element",
        "--link-cubature",
        "receiver",
        "--final-gather",
        "full",
        "--gather-error",
        "0.05",
        "--gather-bounces",
        "2",
        "--gather-cache",
        "0.3",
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
    // Parsing succeeded: the run got as far as reading the (absent) probe file.
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("p.csv"), "{e}");
}

/// `--solver gather` bakes, and its stats hold the stored links and their bytes.
#[test]
fn bake_with_the_gathering_solver() {
    let _heap = super::examples::heap_shared();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o.csv");
    let stats = dir.path().join("s.json");
    let o = hofcr(&[
        "bake",
        "builtin:cornell",
        "--solver",
        "gather",
        "--out",
        out.to_str().unwrap(),
        "--stats",
        stats.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(json["solver"], "gather");
    assert_eq!(json["converged"], true);
    let stored = json["links_stored"].as_u64().unwrap();
    let bytes = json["link_bytes"].as_u64().unwrap();
    // constant/linear: 8 + 12 · 3 · 1 bytes a link at least.
    assert!(
        stored > 0 && bytes >= 44 * stored,
        "{stored} links, {bytes} bytes"
    );
    assert!(std::fs::read_to_string(&out).unwrap().lines().count() > 1);
}

/// `--final-gather direct` and `full` write the standard-error columns after the contract's,
/// the gathered irradiance in the `irr_*` columns, and a `final_gather` object in the stats.
#[test]
fn bake_with_a_final_gather() {
    let _heap = super::examples::heap_shared();
    let dir = tempfile::tempdir().unwrap();
    for mode in ["direct", "full"] {
        let out = dir.path().join(format!("{mode}.csv"));
        let png = dir.path().join(format!("{mode}.png"));
        let map = dir.path().join(format!("{mode}.irrmap"));
        let stats = dir.path().join(format!("{mode}.json"));
        let o = hofcr(&[
            "bake",
            "builtin:plates",
            "--final-gather",
            mode,
            "--out",
            out.to_str().unwrap(),
            "--out",
            png.to_str().unwrap(),
            "--out",
            map.to_str().unwrap(),
            "--width",
            "48",
            "--height",
            "32",
            "--stats",
            stats.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let csv = std::fs::read_to_string(&out).unwrap();
        let header = csv.lines().next().unwrap();
        assert_eq!(
            header,
            format!(
                "{},irr_se_r,irr_se_g,irr_se_b,object",
                hofcr::solution::VERTEX_CSV_HEADER
            )
        );
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
        assert_eq!(json["final_gather"]["mode"], mode);
        assert!(json["final_gather"]["shadow_rays"].as_u64().unwrap() > 0);
        // The image was gathered too, reading the CSV's vertex gather where it needed
        // vertices.
        let image = &json["final_gather"]["image"];
        let pixels = image["pixels"].as_u64().unwrap();
        assert!(pixels > 0, "{image}");
        assert_eq!(
            image["pixels_gathered"].as_u64().unwrap()
                + image["pixels_from_vertices"].as_u64().unwrap(),
            pixels
        );
        assert_eq!(image["vertices_gathered"], 0);
        assert_eq!(image::open(&png).unwrap().to_rgb8().dimensions(), (48, 32));
        // The solve's keys are still there, at the top level.
        assert_eq!(json["solver"], "shoot");
        // `render` gathers from the saved map (which kept its direct part).
        let again = dir.path().join(format!("{mode}-render.png"));
        let o = hofcr(&[
            "render",
            map.to_str().unwrap(),
            "--scene",
            "builtin:plates",
            "--final-gather",
            mode,
            "--out",
            again.to_str().unwrap(),
            "--width",
            "40",
            "--height",
            "30",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let said = String::from_utf8_lossy(&o.stdout);
        assert!(said.contains(&format!("final gather {mode}")), "{said}");
        assert_eq!(
            image::open(&again).unwrap().to_rgb8().dimensions(),
            (40, 30)
        );
    }
}

#[test]
fn bad_options_are_refused() {
    let _heap = super::examples::heap_shared();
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
        (
            vec![
                "bake",
                "builtin:furnace",
                "--out",
                "x.csv",
                "--final-gather",
                "all",
            ],
            "unknown final gather",
        ),
        (
            vec![
                "bake",
                "builtin:furnace",
                "--out",
                "x.csv",
                "--gather-error",
                "0",
            ],
            "gather-error",
        ),
    ] {
        let o = hofcr(&args);
        assert_ne!(o.status.code(), Some(0), "{args:?}");
        assert!(stderr(&o).contains(needle), "{args:?}: {}", stderr(&o));
    }
}

#[test]
fn dense_bake_writes_csv_probes_and_stats() {
    let _heap = super::examples::heap_shared();
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("plates.csv");
    let stats = dir.path().join("stats.json");
    let probes = common::write(dir.path(), "p.csv", "x,y,z,nx,ny,nz\n0.5,0.5,0.1,0,0,1\n");
    let o = hofcr(&[
        "bake",
        "builtin:plates",
        "--solver",
        "dense",
        "--visibility",
        "exact",
        "--out",
        csv.to_str().unwrap(),
        "--stats",
        stats.to_str().unwrap(),
        "--probes",
        probes.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[0],
        format!("{},object", hofcr::solution::VERTEX_CSV_HEADER)
    );
    assert_eq!(lines.len(), 1 + 17 * 17 + 5 * 5);
    assert!(lines[1].ends_with(",receiver") && lines[1 + 17 * 17].ends_with(",emitter"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    for key in [
        "triangles",
        "clusters",
        "vertices",
        "preprocess_seconds",
        "solve_seconds",
        "iterations",
        "converged",
        "residual",
        "elements",
        "leaf_elements",
        "links",
        "rays",
        "clamps",
        "model_bytes",
        "solution_bytes",
        "peak_heap_bytes",
    ] {
        assert!(json.get(key).is_some(), "stats lack {key}: {json}");
    }
    assert_eq!(json["converged"], true);
    assert!(json["peak_heap_bytes"].as_u64().unwrap() > 0);
    // The probe at the centre of the receiver, 0.1 above it: its nearest surface point is the
    // receiver's centre, whose irradiance is 0.239456 (`docs/VALIDATION.md`).
    let out = std::fs::read_to_string(dir.path().join("p.out.csv")).unwrap();
    let row: Vec<f64> = out
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert!((row[7] - 0.239_456).abs() < 2e-3, "{out}");
}

#[test]
fn cluster_reports_its_statistics() {
    let _heap = super::examples::heap_shared();
    let dir = tempfile::tempdir().unwrap();
    let stats = dir.path().join("c.json");
    let o = hofcr(&[
        "cluster",
        "builtin:furnace",
        "--stats",
        stats.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("triangles: 192") && out.contains("clusters: 383"),
        "{out}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    for key in [
        "triangles",
        "clusters",
        "depth",
        "seconds",
        "model_bytes",
        "bytes_per_triangle",
    ] {
        assert!(json.get(key).is_some(), "{key}: {json}");
    }
    let o = hofcr(&["cluster", "builtin:furnace", "--cluster-weights", "1,x,1"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("--cluster-weights"), "{}", stderr(&o));
}

#[test]
fn dense_bake_with_multires_visibility_matches_exact_on_the_plates() {
    let _heap = super::examples::heap_shared();
    // Nothing but the two plates: every ray is open under either mode, so the CSVs agree
    // byte for byte, and multires no longer warns that it is not built.
    let dir = tempfile::tempdir().unwrap();
    let mut texts = Vec::new();
    for vis in ["multires", "exact"] {
        let csv = dir.path().join(format!("{vis}.csv"));
        let base = [
            "bake",
            "builtin:plates",
            "--solver",
            "dense",
            "--kappa",
            "0.5",
        ];
        let rest = ["--visibility", vis, "--out", csv.to_str().unwrap()];
        let o = hofcr(&[&base[..], &rest[..]].concat());
        assert!(o.status.success(), "{vis}: {}", stderr(&o));
        assert!(!stderr(&o).contains("not built yet"), "{}", stderr(&o));
        texts.push(std::fs::read_to_string(&csv).unwrap());
    }
    assert_eq!(texts[0], texts[1]);
}

/// `builtin:plates` solved by the dense solver and written as a `.irrmap` by the library.
fn plates_map(dir: &std::path::Path) -> std::path::PathBuf {
    use hofcr::basis::BasisPair;
    use hofcr::solver::SolveOptions;
    let scene = hofcr::mesh::load_scene("builtin:plates").unwrap();
    let vis = hofcr::visibility::ExactVisibility::build(&scene, None).unwrap();
    let (map, _) = common::dense(&scene, BasisPair::default(), &SolveOptions::default(), &vis);
    let p = dir.join("plates.irrmap");
    hofcr::solution::write_irrmap(&p, &map, &scene, "builtin:plates").unwrap();
    p
}

#[test]
fn render_rerenders_a_map_against_its_scene() {
    let _heap = super::examples::heap_shared();
    let dir = tempfile::tempdir().unwrap();
    let map = plates_map(dir.path());
    for name in ["plates.png", "plates.exr", "plates.hdr"] {
        let img = dir.path().join(name);
        let o = hofcr(&[
            "render",
            map.to_str().unwrap(),
            "--scene",
            "builtin:plates",
            "--out",
            img.to_str().unwrap(),
            "--width",
            "64",
            "--height",
            "48",
        ]);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let back = image::open(&img).unwrap();
        assert_eq!((back.width(), back.height()), (64, 48), "{name}");
    }
    // An explicit camera.
    let img = dir.path().join("cam.png");
    let o = hofcr(&[
        "render",
        map.to_str().unwrap(),
        "--scene",
        "builtin:plates",
        "--out",
        img.to_str().unwrap(),
        "--camera",
        "0.5,-2,0.5,0.5,0.5,0.3,40",
        "--width",
        "32",
        "--height",
        "24",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(img.exists());
}

#[test]
fn render_refuses_a_scene_with_other_geometry_and_writes_nothing() {
    let _heap = super::examples::heap_shared();
    let dir = tempfile::tempdir().unwrap();
    let map = plates_map(dir.path());
    let img = dir.path().join("wrong.png");
    let o = hofcr(&[
        "render",
        map.to_str().unwrap(),
        "--scene",
        "builtin:furnace",
        "--out",
        img.to_str().unwrap(),
        "--width",
        "32",
        "--height",
        "24",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(
        e.starts_with("error: ") && e.contains("plates.irrmap") && e.contains("geometry"),
        "{e}"
    );
    assert!(!img.exists(), "no image written");
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        1,
        "only the map"
    );

    // A corrupt or missing map: one line naming it, status 1.
    let bad = dir.path().join("bad.irrmap");
    std::fs::write(&bad, b"HOFCRIRR\x01\0\0\0").unwrap();
    for m in [bad.clone(), dir.path().join("absent.irrmap")] {
        let o = hofcr(&[
            "render",
            m.to_str().unwrap(),
            "--scene",
            "builtin:plates",
            "--out",
            img.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(1));
        let e = stderr(&o);
        assert!(
            e.lines().count() == 1 && e.contains(m.to_str().unwrap()),
            "{e}"
        );
        assert!(!img.exists());
    }
}

#[test]
fn info_describes_an_irrmap() {
    let _heap = super::examples::heap_shared();
    let dir = tempfile::tempdir().unwrap();
    let map = plates_map(dir.path());
    let o = hofcr(&["info", map.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    let hash =
        hofcr::solution::scene_geometry_hash(&hofcr::mesh::load_scene("builtin:plates").unwrap());
    for key in [
        "format version: 4".to_string(),
        // The dense solver records no direct part.
        "direct part: none".to_string(),
        "basis pair: constant/linear".to_string(),
        "scene: builtin:plates".to_string(),
        format!("geometry hash: {hash:016x}"),
        "instances: 2".to_string(),
        "faces per instance: 512, 32".to_string(),
        "leaf elements:".to_string(),
        "absorbed power:".to_string(),
        format!("bytes: {}", std::fs::metadata(&map).unwrap().len()),
    ] {
        assert!(out.contains(&key), "missing '{key}' in:\n{out}");
    }
}

/// `hofcr demo --out DIR` bakes the sculpture with two basis pairs and writes two images, a
/// PLY and a glTF, printing the timings.
#[test]
fn demo_writes_images_and_meshes() {
    let _heap = super::examples::heap_shared();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = hofcr(&["demo", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(text.contains("constant/linear: solve") && text.contains("linear/quadratic: solve"));
    for name in [
        "demo-constant-linear.png",
        "demo-linear-quadratic.png",
        "demo-constant-linear.ply",
        "demo-constant-linear.glb",
    ] {
        let p = out.join(name);
        assert!(
            p.metadata().map(|m| m.len() > 1000).unwrap_or(false),
            "{name}"
        );
    }
    let img = image::open(out.join("demo-linear-quadratic.png")).unwrap();
    assert_eq!((img.width(), img.height()), (1280, 720));
}

/// `--threads 1` and `--threads 2` write the same bytes, and so does a second run.
#[test]
fn bake_output_does_not_depend_on_the_thread_count() {
    let _heap = super::examples::heap_shared();
    let dir = tempfile::tempdir().unwrap();
    let mut outputs = Vec::new();
    for (run, threads) in ["1", "2", "2"].iter().enumerate() {
        let csv = dir.path().join(format!("b{run}.csv"));
        let map = dir.path().join(format!("b{run}.irrmap"));
        let o = hofcr(&[
            "bake",
            "builtin:sculpture:2000",
            "--threads",
            threads,
            "--out",
            csv.to_str().unwrap(),
            "--out",
            map.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        outputs.push((std::fs::read(&csv).unwrap(), std::fs::read(&map).unwrap()));
    }
    assert!(outputs[0] == outputs[1], "--threads 1 and 2 differ");
    assert!(outputs[1] == outputs[2], "two runs differ");
}
