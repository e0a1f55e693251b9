//! The references against each other: closed forms against Lambert's formula and
//! integration; the Monte Carlo estimator against the analytic cases (plates) and the
//! furnace by χ² over all points; its error falls as 1/√N; its output does not depend on the
//! thread count; the `hofcr reference` command.

use crate::common;

use glam::{DVec3, Vec3};
use hofcr::mesh::load_scene;
use hofcr::reference::{
    McOptions, MonteCarlo, PointEstimate, cached_vertex_reference, lambert_polygon,
    parallel_rectangles, perpendicular_rectangles, point_to_parallel_rectangle,
    relative_surface_error, sampled_rows, surface_probes,
};
use hofcr::solution::{Probe, VertexTable};

fn no_progress(_: u64) {}

/// Σ ((x − μ)/σ)² over all points (red channel: the scenes tested are grey, so the three
/// channels are the same numbers and would not be independent terms), and the number of
/// terms. Points with σ = 0 must match exactly.
fn chi2(est: &[PointEstimate], expect: &[[f64; 3]]) -> (f64, usize) {
    let mut s = 0.0;
    let mut k = 0;
    for (e, x) in est.iter().zip(expect) {
        assert!(e.irradiance[0] == e.irradiance[1] && e.irradiance[1] == e.irradiance[2]);
        let se = e.std_error[0];
        if se > 0.0 {
            s += ((e.irradiance[0] - x[0]) / se).powi(2);
            k += 1;
        } else {
            assert!((e.irradiance[0] - x[0]).abs() < 1e-9, "{e:?} vs {x:?}");
        }
    }
    (s, k)
}

/// The χ² bound: k ± 5 √(2k) (5σ of a χ²_k).
fn assert_chi2(what: &str, (s, k): (f64, usize)) {
    let bound = k as f64 + 5.0 * (2.0 * k as f64).sqrt();
    assert!(
        k > 0 && s < bound,
        "{what}: χ² = {s:.1} for {k} terms (bound {bound:.1})"
    );
    // And not implausibly small (a broken σ that is far too large).
    assert!(
        s > k as f64 - 5.0 * (2.0 * k as f64).sqrt(),
        "{what}: χ² = {s:.1} for {k} terms: σ too large?"
    );
}

/// The emitter square of builtin:plates: z = 1, [0, 1]².
fn emitter() -> Vec<DVec3> {
    vec![
        DVec3::new(0.0, 0.0, 1.0),
        DVec3::new(1.0, 0.0, 1.0),
        DVec3::new(1.0, 1.0, 1.0),
        DVec3::new(0.0, 1.0, 1.0),
    ]
}

/// Expected irradiance at each vertex row of plates: Lambert's formula on the receiver
/// (z = 0, facing up, e = 1), zero on the emitter (nothing lights it).
fn plates_expected(table: &VertexTable) -> Vec<[f64; 3]> {
    table
        .rows()
        .iter()
        .map(|r| {
            if r.position.z < 0.5 {
                [lambert_polygon(r.position.as_dvec3(), DVec3::Z, &emitter()); 3]
            } else {
                [0.0; 3]
            }
        })
        .collect()
}

#[test]
fn closed_forms_agree_with_integrated_lambert() {
    // F(A1 → A2) = (1/A1) ∫ F(dA → A2) dA by the midpoint rule on 160 × 160 cells.
    let n = 160;
    let h = 1.0 / n as f64;
    let mut par = 0.0;
    let mut perp = 0.0;
    // Perpendicular: A2 in the plane x = 0 (z ∈ [0, 2] tall, y ∈ [0, 1]); A1 on z = 0,
    // x ∈ [0, 1], facing up.
    let wall = [
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(0.0, 1.0, 0.0),
        DVec3::new(0.0, 1.0, 2.0),
        DVec3::new(0.0, 0.0, 2.0),
    ];
    for i in 0..n {
        for j in 0..n {
            let (x, y) = ((i as f64 + 0.5) * h, (j as f64 + 0.5) * h);
            par += point_to_parallel_rectangle(x, y, [0.0, 1.0], [0.0, 1.0], 1.0) * h * h;
            perp += lambert_polygon(DVec3::new(x, y, 0.0), DVec3::Z, &wall) * h * h;
        }
    }
    assert!(
        (par - parallel_rectangles(1.0, 1.0, 1.0)).abs() < 2e-5,
        "{par}"
    );
    assert!(
        (perp - perpendicular_rectangles(1.0, 2.0, 1.0)).abs() < 1e-3,
        "{perp}"
    );
    // Lambert at the corner formula's own points.
    for (px, py) in [(0.5, 0.5), (0.0, 0.0), (1.0, 0.25)] {
        let l = lambert_polygon(DVec3::new(px, py, 0.0), DVec3::Z, &emitter());
        let c = point_to_parallel_rectangle(px, py, [0.0, 1.0], [0.0, 1.0], 1.0);
        assert!((l - c).abs() < 1e-12);
    }
}

/// The vertex table of a scene and the estimates at its rows with `samples` samples each.
fn vertex_run(spec: &str, samples: u64) -> (VertexTable, Vec<PointEstimate>, u64) {
    let scene = load_scene(spec).unwrap();
    let mc = MonteCarlo::new(&scene).unwrap();
    let table = VertexTable::new(&scene);
    let opts = McOptions {
        samples,
        ..McOptions::default()
    };
    let (est, rays) = mc.vertices(&table, &opts, &no_progress).unwrap();
    (table, est, rays.rays)
}

/// The estimator at the plates' vertices against Lambert's formula; every 7th row alone
/// gives those rows' values bit for bit (each row keeps its seed), and the cached per-vertex
/// yardstick reads them back and measures them as exact.
#[test]
fn plates_vertices_match_lambert_by_chi2() {
    let (table, est, rays) = vertex_run("builtin:plates", 512);
    assert_eq!(est.len(), 17 * 17 + 5 * 5);
    assert!(rays > 0);
    assert_chi2("plates vertices", chi2(&est, &plates_expected(&table)));
    let scene = load_scene("builtin:plates").unwrap();
    let rows = sampled_rows(&table, 7);
    let opts = McOptions {
        samples: 512,
        ..McOptions::default()
    };
    let mc = MonteCarlo::new(&scene).unwrap();
    let (some, _) = mc.vertex_rows(&table, &rows, &opts, &no_progress).unwrap();
    for (k, &r) in rows.iter().enumerate() {
        assert_eq!(some[k], est[r as usize], "row {r}");
    }
    let dir = tempfile::tempdir().unwrap();
    let cached =
        cached_vertex_reference(&scene, "plates", 512, 7, dir.path(), &no_progress).unwrap();
    assert!(cached.computed_seconds.is_some());
    let again =
        cached_vertex_reference(&scene, "plates", 512, 7, dir.path(), &no_progress).unwrap();
    assert!(again.computed_seconds.is_none());
    let y = again.yardstick;
    assert_eq!(y.rows(), rows.as_slice());
    let exact: Vec<[f64; 3]> = rows.iter().map(|&r| est[r as usize].irradiance).collect();
    let e = y.error_of(&exact).unwrap();
    assert!(
        e.relative < 1e-6 && (e.mean_ratio - 1.0).abs() < 1e-6,
        "{e:?}"
    );
    assert!(y.reference_std_error() > 0.0);
}

#[test]
fn probes_under_the_emitter_match_the_corner_formula() {
    let scene = load_scene("builtin:plates").unwrap();
    let mc = MonteCarlo::new(&scene).unwrap();
    let spots: [(f64, f64); 6] = [
        (0.5, 0.5),
        (0.0, 0.0),
        (0.25, 0.75),
        (1.0, 0.5),
        (0.9, 0.1),
        (0.5, 0.02),
    ];
    // Probes a little off the surface: they are moved to the nearest surface point.
    let probes: Vec<Probe> = spots
        .iter()
        .map(|&(x, y)| Probe {
            position: Vec3::new(x as f32, y as f32, -0.01),
            normal: Vec3::Z,
        })
        .collect();
    let opts = McOptions {
        samples: 8192,
        ..McOptions::default()
    };
    let (est, _) = mc.probes(&probes, &opts, &no_progress).unwrap();
    let expect: Vec<[f64; 3]> = spots
        .iter()
        .map(|&(x, y)| [point_to_parallel_rectangle(x, y, [0.0, 1.0], [0.0, 1.0], 1.0); 3])
        .collect();
    // Centre 0.239456, corner 0.138532 (`docs/VALIDATION.md`).
    assert!((expect[0][0] - 0.239456).abs() < 1e-6 && (expect[1][0] - 0.138532).abs() < 1e-6);
    for (e, x) in est.iter().zip(&expect) {
        let z = (e.irradiance[0] - x[0]) / e.std_error[0];
        assert!(z.abs() < 5.0, "{e:?} vs {x:?}: {z:.1} σ");
        // The standard error is a few tenths of a percent at 8192 samples.
        assert!(e.std_error[0] < 0.01 * x[0], "{e:?}");
    }
    assert_chi2("plates probes", chi2(&est, &expect));
}

#[test]
fn furnace_irradiance_is_two_everywhere() {
    let (table, est, _) = vertex_run("builtin:furnace", 1024);
    assert_chi2("furnace", chi2(&est, &vec![[2.0; 3]; est.len()]));
    for (row, e) in table.rows().iter().zip(&est) {
        // b = e + ρ E = 1 + 0.5 · 2 = 2 within 5σ (σ of b = ρ σ_E).
        let b = row.radiosity(e.irradiance_rgb()).0[0];
        assert!(
            (f64::from(b) - 2.0).abs() < 5.0 * 0.5 * e.std_error[0] + 1e-5,
            "{b}"
        );
    }
}

#[test]
fn error_falls_as_one_over_root_n() {
    let scene = load_scene("builtin:plates").unwrap();
    let mc = MonteCarlo::new(&scene).unwrap();
    let table = VertexTable::new(&scene);
    let expect = plates_expected(&table);
    let rms = |samples: u64| {
        let opts = McOptions {
            samples,
            ..McOptions::default()
        };
        let (est, _) = mc.vertices(&table, &opts, &no_progress).unwrap();
        let (mut s, mut k, mut se) = (0.0, 0usize, 0.0);
        for (e, x) in est.iter().zip(&expect) {
            if x[0] > 0.0 {
                s += (e.irradiance[0] - x[0]).powi(2);
                se += e.std_error[0];
                k += 1;
            }
        }
        ((s / k as f64).sqrt(), se / k as f64)
    };
    let (e64, s64) = rms(64);
    let (e1024, s1024) = rms(1024);
    // 16× the samples: 4× less error (the RMS over 289 points is itself ±~8%).
    let ratio = e64 / e1024;
    assert!(
        (3.0..5.3).contains(&ratio),
        "error ratio {ratio} ({e64} vs {e1024})"
    );
    let se_ratio = s64 / s1024;
    assert!(
        (3.5..4.5).contains(&se_ratio),
        "standard error ratio {se_ratio}"
    );
    // The standard error predicts the actual error.
    assert!((e1024 / s1024 - 1.0).abs() < 0.3, "{e1024} vs σ {s1024}");
}

#[test]
fn same_output_for_one_and_two_threads() {
    let scene = load_scene("builtin:cornell").unwrap();
    let mc = MonteCarlo::new(&scene).unwrap();
    let table = VertexTable::new(&scene);
    let probes = surface_probes(&scene, 50, 3);
    let opts = McOptions {
        samples: 8,
        ..McOptions::default()
    };
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let v = mc.vertices(&table, &opts, &no_progress).unwrap();
                let p = mc.probes(&probes, &opts, &no_progress).unwrap();
                (v, p)
            })
    };
    let (a, b) = (run(1), run(2));
    assert!(a == b, "results differ between 1 and 2 threads");
    // A different seed gives different numbers (the seed is used).
    let other = McOptions { seed: 99, ..opts };
    assert_ne!(mc.vertices(&table, &other, &no_progress).unwrap().0, a.0.0);
}

#[test]
fn surface_error_of_the_estimator_on_plates() {
    let scene = load_scene("builtin:plates").unwrap();
    let mc = MonteCarlo::new(&scene).unwrap();
    // Probes on the receiver only (the emitter receives nothing, so its luminance is 0).
    let probes: Vec<Probe> = surface_probes(&scene, 400, 11)
        .into_iter()
        .filter(|p| p.position.z < 0.5)
        .collect();
    let analytic: Vec<[f64; 3]> = probes
        .iter()
        .map(|p| [lambert_polygon(p.position.as_dvec3(), DVec3::Z, &emitter()); 3])
        .collect();
    let at = |samples| {
        let opts = McOptions {
            samples,
            ..McOptions::default()
        };
        let (est, _) = mc.probes(&probes, &opts, &no_progress).unwrap();
        let v: Vec<[f64; 3]> = est.iter().map(|e| e.irradiance).collect();
        relative_surface_error(&analytic, &v).unwrap()
    };
    let (coarse, fine) = (at(16), at(256));
    assert!(fine < 0.02 && coarse > 2.0 * fine, "{coarse} {fine}");
}

#[test]
fn hofcr_reference_writes_vertices_and_probes() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ref.csv");
    let probes = common::write(
        dir.path(),
        "p.csv",
        "x,y,z,nx,ny,nz\n0.5,0.5,0,0,0,1\n0.2,0.3,0.001,0,0,1\n",
    );
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_hofcr"))
        .args([
            "reference",
            "builtin:plates",
            "--samples",
            "64",
            "--threads",
            "2",
        ])
        .arg("--out")
        .arg(&out)
        .arg("--probes")
        .arg(&probes)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("samples/s"), "{stdout}");
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "vertex,x,y,z,nx,ny,nz,irr_r,irr_g,irr_b,rad_r,rad_g,rad_b,irr_se_r,irr_se_g,irr_se_b,object"
    );
    let (rows, objects): (Vec<Vec<f64>>, Vec<Option<String>>) =
        common::vertex_csv_rows(&text).into_iter().unzip();
    assert_eq!(rows.len(), 314);
    // The vertex column counts each block's (source file's) vertices: receiver 0..289,
    // then emitter 0..25.
    for (i, r) in rows.iter().enumerate() {
        let expect = if i < 289 { i } else { i - 289 };
        assert!(r.len() == 16 && r[0] == expect as f64, "row {i}: {r:?}");
        let object = if i < 289 { "receiver" } else { "emitter" };
        assert_eq!(objects[i].as_deref(), Some(object), "row {i}");
    }
    // Row 0 is the receiver's corner (0, 0, 0), normal +z, irradiance ≈ 0.1385.
    assert_eq!(&rows[0][1..7], &[0.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
    assert!((rows[0][7] - 0.138532).abs() < 5.0 * rows[0][13]);
    // Emitter rows: rad = e = 1, irr = 0.
    assert!(
        rows[289..]
            .iter()
            .all(|r| r[10] == 1.0 && r[7] == 0.0 && r[6] == -1.0)
    );
    let pout = std::fs::read_to_string(dir.path().join("p.out.csv")).unwrap();
    let plines: Vec<&str> = pout.lines().collect();
    assert_eq!(
        plines[0],
        "probe,x,y,z,nx,ny,nz,irr_r,irr_g,irr_b,irr_se_r,irr_se_g,irr_se_b"
    );
    assert_eq!(plines.len(), 3);
    let p0: Vec<f64> = plines[1].split(',').map(|v| v.parse().unwrap()).collect();
    assert!((p0[7] - 0.239456).abs() < 5.0 * p0[10], "{p0:?}");
    // `--seed`: another seed is another (independent) run; the default seed's
    // (0x5EED0F4EF) run is the one above.
    for (seed, same) in [("7", false), ("25481508079", true)] {
        let again = dir.path().join(format!("seed-{seed}.csv"));
        let args = [
            "reference",
            "builtin:plates",
            "--samples",
            "64",
            "--seed",
            seed,
        ];
        let o = common::hofcr(&[&args[..], &["--out", again.to_str().unwrap()]].concat());
        assert!(o.status.success(), "{}", common::stderr(&o));
        assert_eq!(
            std::fs::read_to_string(&again).unwrap() == text,
            same,
            "seed {seed}"
        );
    }
}

#[test]
fn hofcr_reference_bad_probes_fail_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ref.csv");
    let probes = common::write(
        dir.path(),
        "p.csv",
        "x,y,z,nx,ny,nz\n0,0,0,0,0,1\n1,2,x,0,0,1\n",
    );
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_hofcr"))
        .args(["reference", "builtin:plates", "--samples", "4"])
        .arg("--out")
        .arg(&out)
        .arg("--probes")
        .arg(&probes)
        .arg("--probes-out")
        .arg(dir.path().join("q.csv"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("p.csv:3:") && e.contains("'x' is not a number"),
        "{e}"
    );
    assert_eq!(e.trim().lines().count(), 1, "{e}");
    assert!(!out.exists() && !dir.path().join("q.csv").exists());
}

/// Irradiance from a Lambertian emitter depends only on solid angles: the plates scaled to
/// 1 mm and to 10 km give the same vertex irradiance (χ² against Lambert at each scale).
#[test]
fn plates_at_1mm_and_10km() {
    for scale in [1e-3f32, 1e4] {
        let mut scene = load_scene("builtin:plates").unwrap();
        let t = hofcr::mesh::Similarity::new(
            glam::Quat::from_rotation_x(0.3),
            scale,
            Vec3::splat(0.7 * scale),
        )
        .unwrap();
        for inst in &mut scene.instances {
            inst.transform = t;
        }
        let mc = MonteCarlo::new(&scene).unwrap();
        let table = VertexTable::new(&scene);
        let opts = McOptions {
            samples: 256,
            ..McOptions::default()
        };
        let (est, _) = mc.vertices(&table, &opts, &no_progress).unwrap();
        // Lambert in the unscaled frame: undo the similarity on the row positions.
        let inv = |p: Vec3| t.rotation().inverse() * ((p - t.translation()) / scale);
        let expect: Vec<[f64; 3]> = table
            .rows()
            .iter()
            .map(|r| {
                let p = inv(r.position);
                if p.z < 0.5 {
                    [lambert_polygon(p.as_dvec3(), DVec3::Z, &emitter()); 3]
                } else {
                    [0.0; 3]
                }
            })
            .collect();
        assert!(est.iter().all(|e| e.irradiance[0].is_finite()));
        assert_chi2(&format!("plates at scale {scale}"), chi2(&est, &expect));
    }
}

/// A tighter χ² on the plates (16 384 samples per vertex, ~3 s in release).
/// `cargo test --release --test output reference:: -- --ignored`
#[test]
#[ignore]
fn plates_vertices_tight() {
    let (table, est, _) = vertex_run("builtin:plates", 16_384);
    assert_chi2(
        "plates vertices, 16384 samples",
        chi2(&est, &plates_expected(&table)),
    );
}

/// Path continuation uses per-vertex reflectance where the mesh has it: the furnace with its
/// material's ρ set to 0 but vertex colours ρ = 0.5 still gives E = 2 (with ρ = 0 it would
/// be 1); a material override wins over vertex colours (ρ = 0 → E = 1).
#[test]
fn vertex_reflectance_is_used_and_overrides_win() {
    use hofcr::error::Source;
    use hofcr::mesh::{Material, Mesh, MeshParts, Rgb};
    let mut scene = load_scene("builtin:furnace").unwrap();
    let mesh = scene.models[0].mesh.clone();
    let mut material = mesh.materials()[0].clone();
    material.reflectance = Rgb::ZERO;
    let parts = MeshParts {
        name: "box".into(),
        positions: mesh.positions().to_vec(),
        triangles: mesh.triangles().to_vec(),
        triangle_materials: mesh.triangle_materials().to_vec(),
        materials: vec![material.clone()],
        vertex_reflectance: Some(vec![Rgb::splat(0.5); mesh.vertex_count()]),
    };
    scene.models[0].mesh = std::sync::Arc::new(Mesh::new(&Source("t".into()), parts).unwrap());
    let run = |scene: &hofcr::mesh::Scene| {
        let mc = MonteCarlo::new(scene).unwrap();
        let table = VertexTable::new(scene);
        let opts = McOptions {
            samples: 256,
            ..McOptions::default()
        };
        mc.vertices(&table, &opts, &no_progress).unwrap().0
    };
    let est = run(&scene);
    assert_chi2("vertex colours", chi2(&est, &vec![[2.0; 3]; est.len()]));
    scene.instances[0].material_override = Some(Material {
        name: "black glow".into(),
        reflectance: Rgb::ZERO,
        emittance: Rgb::splat(1.0),
    });
    let est = run(&scene);
    // ρ = 0 everywhere: E = e = 1 (no interreflection).
    assert_chi2("override", chi2(&est, &vec![[1.0; 3]; est.len()]));
}

/// A probe whose normal is tilted (or flipped) against the surface measures the irradiance
/// of a small sensor lying on the surface with that normal: Lambert's formula with the
/// probe's normal, the emitter clipped to its half-space; flipped, nothing.
#[test]
fn tilted_and_flipped_probe_normals() {
    let scene = load_scene("builtin:plates").unwrap();
    let mc = MonteCarlo::new(&scene).unwrap();
    let x = Vec3::new(0.3, 0.6, 0.0);
    let normals = [
        Vec3::new(0.5, 0.0, 0.866_025_4),
        Vec3::new(-0.3, 0.7, 0.2).normalize(),
        Vec3::new(0.0, 0.0, -1.0),
    ];
    let probes: Vec<Probe> = normals
        .iter()
        .map(|&n| Probe {
            position: x,
            normal: n,
        })
        .collect();
    let opts = McOptions {
        samples: 4096,
        ..McOptions::default()
    };
    let (est, _) = mc.probes(&probes, &opts, &no_progress).unwrap();
    for (e, n) in est.iter().zip(&normals) {
        let expect = lambert_polygon(x.as_dvec3(), n.as_dvec3(), &emitter());
        let tol = 5.0 * e.std_error[0] + 1e-12;
        assert!(
            (e.irradiance[0] - expect).abs() <= tol,
            "{n}: {e:?} vs {expect}"
        );
    }
    assert_eq!(est[2].irradiance, [0.0; 3]);
    assert!(est[1].irradiance[0] > 0.0);
}

/// A scene without an emitter gives zeros (no NaN, no panic); an empty probe list is fine.
#[test]
fn no_emitter_gives_zeros() {
    let mut scene = load_scene("builtin:furnace").unwrap();
    scene.instances[0].material_override = Some(hofcr::mesh::Material::default_grey());
    let mc = MonteCarlo::new(&scene).unwrap();
    let table = VertexTable::new(&scene);
    let opts = McOptions {
        samples: 16,
        ..McOptions::default()
    };
    let (est, _) = mc.vertices(&table, &opts, &no_progress).unwrap();
    assert!(
        est.iter()
            .all(|e| e.irradiance == [0.0; 3] && e.std_error == [0.0; 3])
    );
    assert!(mc.probes(&[], &opts, &no_progress).unwrap().0.is_empty());
    let zero = McOptions { samples: 0, ..opts };
    assert!(mc.vertices(&table, &zero, &no_progress).is_err());
}
