//! The vector irradiance map as the display reads it (issue on the irradiance map): the CSV's
//! vertex irradiance is the map's E at the vertex, a constant-basis planar element renders
//! flat under a fixed normal and a linear one varies linearly along the element, and a map
//! baked by the command line, written and read back renders the same image.

use crate::common;

use glam::{DVec3, Vec3};
use hofcr::basis::{BasisPair, RectFrame, RgbVector};
use hofcr::mesh::{Rgb, load_scene};
use hofcr::solution::{IrradianceMap, VertexTable};
use hofcr::solver::SolveOptions;
use hofcr::solver::{LeafData, LeafTable};
use hofcr::transport::ElementShape;

/// The CSV's irradiance column at every used vertex equals the area-weighted mean over its
/// faces of max(0, n_f · E_f(v)), E_f queried from the map at the vertex.
#[test]
fn csv_vertex_irradiance_is_the_maps_e_at_the_vertex() {
    let scene = load_scene("builtin:cornell").unwrap();
    let r = common::shoot(&scene, BasisPair::ConstantLinear, &SolveOptions::default());
    let table = VertexTable::new(&scene);
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("v.csv");
    let irr = r.map.vertex_irradiance(&table);
    hofcr::solution::write_vertex_csv(&csv, &table, &irr, None).unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut checked = 0;
    for (row, (cols, _)) in table.rows().iter().zip(common::vertex_csv_rows(&text)) {
        if row.is_unused() {
            continue;
        }
        let (mut sum, mut area) = ([0.0f64; 3], 0.0f64);
        for f in table.faces_of(row) {
            let e = r
                .map
                .irradiance(f.instance, f.face, row.position.as_dvec3(), f.normal);
            for (s, v) in sum.iter_mut().zip(e.0) {
                *s += f64::from(f.area) * f64::from(v);
            }
            area += f64::from(f.area);
        }
        for c in 0..3 {
            let expected = sum[c] / area;
            let got = cols[7 + c];
            assert!(
                (got - expected).abs() <= 1e-5 * expected.abs().max(1e-3),
                "vertex {}: csv {got}, map {expected}",
                row.index
            );
        }
        checked += 1;
    }
    assert!(checked > 1000, "{checked}");
}

/// A map of `builtin:plates` whose lower plate (instance 0, the unit square at z = 0 facing
/// +z) is one rectangle leaf with the given coefficients.
fn square_map(coeffs: &[RgbVector], pair: BasisPair) -> (hofcr::mesh::Scene, IrradianceMap) {
    let scene = load_scene("builtin:plates").unwrap();
    let mut map = LeafTable::new(pair, &scene);
    let frame = RectFrame::new(DVec3::new(0.5, 0.5, 0.0), DVec3::X, DVec3::Y, [0.5, 0.5]).unwrap();
    let leaf = map
        .add_leaf(
            LeafData {
                shape: ElementShape::Rectangle(frame),
                area: 1.0,
                area_normal: DVec3::Z,
                reflectance: Rgb([0.5; 3]),
                depth: 0,
            },
            coeffs,
        )
        .unwrap();
    for f in 0..scene.model_of(&scene.instances[0]).mesh.triangle_count() {
        map.set_face_element(0, f as u32, leaf).unwrap();
    }
    (scene, IrradianceMap::from(map))
}

/// A constant-basis planar element under a fixed normal is flat; a linear one varies
/// linearly along the element (the values at evenly spaced points have constant steps).
#[test]
fn constant_is_flat_and_linear_varies_linearly() {
    let up = RgbVector([Vec3::Z; 3]);
    let (_, flat) = square_map(&[up], BasisPair::ConstantConstant);
    // Linear basis: Φ_0 = 1, Φ_1 ∝ s; a coefficient on Φ_1 tilts E along x.
    let tilt = RgbVector([Vec3::Z * 0.2; 3]);
    let (_, slope) = square_map(&[up, tilt, RgbVector::default()], BasisPair::ConstantLinear);
    let at = |map: &IrradianceMap, x: f64| {
        map.irradiance(0, 0, DVec3::new(x, 0.3, 0.0), Vec3::Z).0[1] as f64
    };
    let xs: Vec<f64> = (0..9).map(|k| 0.1 + 0.1 * k as f64).collect();
    let flat_v: Vec<f64> = xs.iter().map(|&x| at(&flat, x)).collect();
    assert!(
        flat_v.iter().all(|v| (v - flat_v[0]).abs() < 1e-6),
        "{flat_v:?}"
    );
    let lin: Vec<f64> = xs.iter().map(|&x| at(&slope, x)).collect();
    let steps: Vec<f64> = lin.windows(2).map(|w| w[1] - w[0]).collect();
    assert!(steps[0] > 1e-3, "{lin:?}");
    assert!(
        steps.iter().all(|d| (d - steps[0]).abs() < 1e-5),
        "{steps:?}"
    );
}

/// `hofcr bake … --out m.irrmap --out a.png`, then `hofcr render m.irrmap`: the same image.
#[test]
fn bake_write_read_render_gives_the_same_image() {
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("m.irrmap");
    let a = dir.path().join("a.png");
    let b = dir.path().join("b.png");
    let run = |args: &[&str]| {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_hofcr"))
            .args(args)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    };
    let (m, a_s, b_s) = (
        map.to_str().unwrap(),
        a.to_str().unwrap(),
        b.to_str().unwrap(),
    );
    run(&[
        "bake",
        "builtin:cornell",
        "--out",
        m,
        "--out",
        a_s,
        "--width",
        "96",
        "--height",
        "96",
    ]);
    run(&[
        "render",
        m,
        "--scene",
        "builtin:cornell",
        "--out",
        b_s,
        "--width",
        "96",
        "--height",
        "96",
    ]);
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
}
