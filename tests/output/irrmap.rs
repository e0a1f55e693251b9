//! The `.irrmap` file: round trips (identical map, identical rendered image) and every
//! corrupt-file case refused with an error naming the file.

use crate::common;
use glam::{DVec3, Vec3};
use hofcr::basis::{BasisPair, RectFrame, RgbSh, RgbVector, SH_COUNT, harmonics};
use hofcr::display::{render, write_image};
use hofcr::mesh::{Rgb, Scene, load_scene};
use hofcr::solution::{
    IRRMAP_MAGIC, IrradianceMap, read_irrmap, scene_geometry_hash, write_irrmap,
};
use hofcr::solver::SolveOptions;
use hofcr::solver::{LeafData, LeafTable};
use hofcr::transport::{ElementShape, triangle_children};
use hofcr::visibility::ExactVisibility;
use std::path::{Path, PathBuf};

/// Deterministic pseudo-random numbers in [0, 1).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((self.0 >> 40) as f32) / (1u64 << 24) as f32
    }

    /// Coefficients whose z components are positive (light arriving at the receiver).
    fn coeffs(&mut self, n: usize) -> Vec<RgbVector> {
        (0..n)
            .map(|_| {
                RgbVector(std::array::from_fn(|_| {
                    Vec3::new(self.next() - 0.5, self.next() - 0.5, 0.2 + self.next())
                }))
            })
            .collect()
    }
}

/// A map of `builtin:plates` built by hand, with both element shapes and a sub-face split:
/// face 0 of the receiver is split into four leaves, the rest of the receiver and the
/// emitter are one rectangle leaf each; the receiver's rectangle keeps harmonics too (as a
/// curved leaf would). Pair linear/quadratic (N_e = 6).
fn hand_map(scene: &Scene) -> IrradianceMap {
    let pair = BasisPair::LinearQuadratic;
    let n_e = pair.irradiance_count();
    let mut map = LeafTable::new(pair, scene);
    let mut rng = Lcg(7);
    let leaf = |shape, area, n: DVec3, depth| LeafData {
        shape,
        area,
        area_normal: n * area,
        reflectance: Rgb([0.5, 0.4, 0.3]),
        depth,
    };
    let inst0 = &scene.instances[0];
    let mesh0 = &scene.model_of(inst0).mesh;
    let corners = mesh0
        .corners(0)
        .map(|p| inst0.transform.point(p).as_dvec3());
    let face_area = mesh0.area(0);
    let children = triangle_children(&corners);
    let mut first = None;
    for c in children {
        let i = map
            .add_leaf(
                leaf(ElementShape::Triangle(c), face_area / 4.0, DVec3::Z, 2),
                &rng.coeffs(n_e),
            )
            .unwrap();
        first.get_or_insert(i);
    }
    let split = map
        .add_split(
            leaf(ElementShape::Triangle(corners), face_area, DVec3::Z, 1),
            first.unwrap(),
        )
        .unwrap();
    let frame = RectFrame::new(
        DVec3::new(0.5, 0.5, 0.0),
        DVec3::new(1.0, 0.1, 0.0),
        DVec3::Y,
        [0.55, 0.52],
    )
    .unwrap();
    let sh: Vec<RgbSh> = (0..n_e)
        .map(|_| RgbSh(std::array::from_fn(|_| std::array::from_fn(|_| rng.next()))))
        .collect();
    let moments = harmonics::moments([DVec3::Z * 0.6, DVec3::new(0.6, 0.0, 0.8) * 0.4]);
    let receiver = map
        .add_leaf_with_harmonics(
            leaf(ElementShape::Rectangle(frame), 1.0, DVec3::Z, 0),
            &rng.coeffs(n_e),
            &sh,
            moments,
        )
        .unwrap();
    let frame = RectFrame::new(DVec3::new(0.5, 0.5, 1.0), DVec3::Y, DVec3::X, [0.5, 0.5]).unwrap();
    let emitter = map
        .add_leaf(
            leaf(ElementShape::Rectangle(frame), 1.0, -DVec3::Z, 0),
            &rng.coeffs(n_e),
        )
        .unwrap();
    map.set_face_element(0, 0, split).unwrap();
    for f in 1..mesh0.triangle_count() as u32 {
        map.set_face_element(0, f, receiver).unwrap();
    }
    for f in 0..scene.model_of(&scene.instances[1]).mesh.triangle_count() as u32 {
        map.set_face_element(1, f, emitter).unwrap();
    }
    map.check_complete().unwrap();
    IrradianceMap::from(map)
}

/// `builtin:plates` solved by the dense solver.
fn dense_plates(scene: &Scene) -> IrradianceMap {
    let vis = ExactVisibility::build(scene, None).unwrap();
    common::dense(scene, BasisPair::default(), &SolveOptions::default(), &vis).0
}

fn assert_round_trip(scene: &Scene, map: &IrradianceMap, path: &Path) {
    write_irrmap(path, map, scene, "builtin:plates").unwrap();
    let file = read_irrmap(path).unwrap();
    assert_eq!(&file.map, map, "the map read back differs");
    assert_eq!(file.scene_spec, "builtin:plates");
    assert_eq!(file.geometry_hash, scene_geometry_hash(scene));
    assert_eq!(file.version, 4);
    assert_eq!(file.bytes, std::fs::metadata(path).unwrap().len());
    file.check_scene(scene).unwrap();
    let cam = scene.camera.unwrap();
    let a = render(scene, map, &cam, 80, 60).unwrap();
    let b = render(scene, &file.map, &cam, 80, 60).unwrap();
    assert!(a.covered.iter().any(|&c| c));
    assert_eq!(a, b, "the images differ");
    // Writing the map read back gives the same bytes.
    let again = path.with_extension("again.irrmap");
    write_irrmap(&again, &file.map, scene, "builtin:plates").unwrap();
    assert_eq!(std::fs::read(path).unwrap(), std::fs::read(&again).unwrap());
}

#[test]
fn a_hand_built_map_round_trips() {
    let scene = load_scene("builtin:plates").unwrap();
    let map = hand_map(&scene);
    let dir = tempfile::tempdir().unwrap();
    assert_round_trip(&scene, &map, &dir.path().join("hand.irrmap"));
    // Per-element access on the map read back.
    let file = read_irrmap(&dir.path().join("hand.irrmap")).unwrap();
    let m = &file.map;
    assert_eq!(m.elements().len(), 7);
    assert_eq!(m.leaf_count(), 6);
    let split = m.face_element(0, 0).unwrap();
    let el = m.element(split).unwrap();
    assert!(!el.is_leaf() && el.depth == 1);
    assert_eq!(el.first_child(), Some(0));
    assert!(m.coefficients(split).is_empty());
    assert_eq!(m.coefficients(0).len(), 6);
    assert!(matches!(
        m.element(m.face_element(0, 5).unwrap()).unwrap().shape,
        ElementShape::Rectangle(_)
    ));
    assert!((m.leaf_area() - 2.0 - m.element(split).unwrap().area).abs() < 1e-12);
    // The receiver keeps its harmonics, the others have none.
    let receiver = m.face_element(0, 5).unwrap();
    let (sh, moments) = m.harmonics(receiver).unwrap();
    assert_eq!((sh.len(), moments.len()), (6, SH_COUNT));
    assert!(m.element(receiver).unwrap().has_harmonics());
    assert!(m.harmonics(0).is_none() && m.harmonics(split).is_none());
    assert_eq!(m.elements().iter().filter(|e| e.has_harmonics()).count(), 1);
}

#[test]
fn a_solved_map_round_trips_with_identical_queries() {
    let scene = load_scene("builtin:plates").unwrap();
    let map = dense_plates(&scene);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("plates.irrmap");
    assert_round_trip(&scene, &map, &path);
    let back = read_irrmap(&path).unwrap().map;
    let table = hofcr::solution::VertexTable::new(&scene);
    assert_eq!(
        map.vertex_irradiance(&table),
        back.vertex_irradiance(&table)
    );
    let x = DVec3::new(0.3, 0.6, 0.0);
    for f in [0u32, 100, 311] {
        assert_eq!(
            map.irradiance_vector(0, f, x),
            back.irradiance_vector(0, f, x)
        );
        assert_eq!(
            map.radiosity(&scene, 0, f, x, Vec3::Z),
            back.radiosity(&scene, 0, f, x, Vec3::Z)
        );
    }
    assert_eq!(map.absorbed_power(), back.absorbed_power());
}

/// A shooting solve that records the direct part (`SolveOptions::direct_part`) round-trips
/// with it: the direct and indirect queries of the map read back are the same, and the
/// file is larger by exactly the direct coefficients.
#[test]
fn a_map_with_its_direct_part_round_trips() {
    let scene = load_scene("builtin:plates").unwrap();
    let options = SolveOptions {
        direct_part: true,
        ..SolveOptions::default()
    };
    let map = common::solve(&scene, BasisPair::default(), &options).map;
    assert!(map.has_direct_part());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("direct.irrmap");
    assert_round_trip(&scene, &map, &path);
    let back = read_irrmap(&path).unwrap().map;
    assert!(back.has_direct_part());
    let x = DVec3::new(0.3, 0.6, 0.0);
    for f in [0u32, 100, 311] {
        assert_eq!(
            map.direct_irradiance(0, f, x, Vec3::Z),
            back.direct_irradiance(0, f, x, Vec3::Z)
        );
        assert_eq!(
            map.indirect_irradiance(0, f, x, Vec3::Z),
            back.indirect_irradiance(0, f, x, Vec3::Z)
        );
    }
    let without = common::solve(&scene, BasisPair::default(), &SolveOptions::default()).map;
    assert!(!without.has_direct_part() && without.indirect_irradiance(0, 0, x, Vec3::Z).is_none());
    let plain = dir.path().join("plain.irrmap");
    write_irrmap(&plain, &without, &scene, "builtin:plates").unwrap();
    let (a, b) = (
        std::fs::metadata(&path).unwrap().len(),
        std::fs::metadata(&plain).unwrap().len(),
    );
    let n_e = map.irradiance_count() as u64;
    let leaves = map.leaf_count() as u64;
    let curved = map.elements().iter().filter(|e| e.has_harmonics()).count() as u64;
    // The two solves are the same but for the direct part (the same leaves).
    assert_eq!(leaves, without.leaf_count() as u64);
    assert_eq!(a - b, 36 * n_e * leaves + 108 * n_e * curved);
}

#[test]
fn exr_images_hold_linear_radiance() {
    let scene = load_scene("builtin:plates").unwrap();
    let map = hand_map(&scene);
    let img = render(&scene, &map, &scene.camera.unwrap(), 40, 30).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("i.exr");
    write_image(&p, &img, 1.0).unwrap();
    let back = image::open(&p).unwrap().to_rgb32f();
    assert_eq!(back.dimensions(), (40, 30));
    for (k, px) in back.pixels().enumerate() {
        for c in 0..3 {
            let want = img.pixels[k].0[c] / std::f32::consts::PI;
            assert!((px.0[c] - want).abs() <= 1e-6 * want.abs().max(1.0), "{k}");
        }
    }
}

/// Re-seals a file after editing a field past the checksum test: the trailing CRC-32 (IEEE)
/// of every byte before it.
fn reseal(bytes: &mut [u8]) {
    let n = bytes.len() - 4;
    let crc = crc32fast::hash(&bytes[..n]);
    bytes[n..].copy_from_slice(&crc.to_le_bytes());
}

/// Writes `bytes` to `name` in `dir`, reads it back and returns the error message, which
/// must name the file.
fn refused(dir: &Path, name: &str, bytes: &[u8]) -> String {
    let p: PathBuf = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    let e = read_irrmap(&p).expect_err(name).to_string();
    assert!(e.contains(&p.display().to_string()), "{name}: {e}");
    assert_eq!(e.lines().count(), 1, "{e}");
    e
}

#[test]
fn corrupt_files_are_refused_naming_the_file() {
    let scene = load_scene("builtin:plates").unwrap();
    let map = hand_map(&scene);
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.irrmap");
    write_irrmap(&good, &map, &scene, "builtin:plates").unwrap();
    let bytes = std::fs::read(&good).unwrap();
    assert_eq!(&bytes[..8], &IRRMAP_MAGIC);
    let d = dir.path();

    let mut b = bytes.clone();
    b[0] = b'X';
    assert!(refused(d, "magic.irrmap", &b).contains("bad magic"));
    assert!(refused(d, "text.irrmap", b"hello, world, this is not a map").contains("bad magic"));

    let mut b = bytes.clone();
    b[8..12].copy_from_slice(&5u32.to_le_bytes());
    let e = refused(d, "version.irrmap", &b);
    assert!(e.contains("unknown .irrmap version 5"), "{e}");
    // Older files (version 1: FNV-1a trailer; version 2: no harmonics; version 3: no direct
    // part) are refused as older, before their checksum is read.
    for old in [1u32, 2, 3] {
        let mut b = bytes.clone();
        b[8..12].copy_from_slice(&old.to_le_bytes());
        let e = refused(d, "old.irrmap", &b);
        assert!(
            e.contains(&format!(
                ".irrmap version {old} is older than this build's version 4"
            )),
            "{e}"
        );
    }

    let n = bytes.len();
    for cut in [
        0,
        5,
        8,
        11,
        20,
        43,
        44,
        60,
        n / 3,
        n / 2,
        n - 9,
        n - 5,
        n - 1,
    ] {
        let e = refused(d, &format!("cut{cut}.irrmap"), &bytes[..cut]);
        assert!(e.contains("truncated"), "cut at {cut}: {e}");
    }
    let mut b = bytes.clone();
    b.push(0);
    assert!(refused(d, "long.irrmap", &b).contains("unexpected bytes"));

    for at in [n / 2, 100, n - 20] {
        let mut b = bytes.clone();
        b[at] ^= 0x10;
        let e = refused(d, &format!("flip{at}.irrmap"), &b);
        assert!(e.contains("checksum"), "flip at {at}: {e}");
    }

    // N_e that does not match the pair (with or without a valid checksum).
    let mut b = bytes.clone();
    b[24..28].copy_from_slice(&3u32.to_le_bytes());
    assert!(refused(d, "ne.irrmap", &b).contains("N_e = 3"));
    reseal(&mut b);
    assert!(refused(d, "ne_sealed.irrmap", &b).contains("N_e = 3"));

    // An invalid basis pair (quadratic radiosity, linear irradiance).
    let mut b = bytes.clone();
    b[12] = 3;
    b[13] = 1;
    reseal(&mut b);
    refused(d, "pair.irrmap", &b);

    // Structural checks behind a valid checksum: a face pointing past the elements, a
    // non-finite coefficient, a bad shape tag.
    let mut b = bytes.clone();
    let last_face = n - 4 - 4;
    b[last_face..last_face + 4].copy_from_slice(&1000u32.to_le_bytes());
    reseal(&mut b);
    assert!(refused(d, "face.irrmap", &b).contains("out of range"));

    let spec_len = "builtin:plates".len();
    let elements_at = 48 + spec_len + 4 * 2;
    let coeffs_at = elements_at + 152 * map.elements().len();
    let mut b = bytes.clone();
    b[coeffs_at..coeffs_at + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    reseal(&mut b);
    assert!(refused(d, "nan.irrmap", &b).contains("not finite"));

    let mut b = bytes.clone();
    b[elements_at] = 9;
    reseal(&mut b);
    assert!(refused(d, "tag.irrmap", &b).contains("shape tag 9"));

    // A split element (index 4) whose children would start after it.
    let mut b = bytes.clone();
    let split_children = elements_at + 152 * 4 + 8;
    b[split_children..split_children + 4].copy_from_slice(&2u32.to_le_bytes());
    reseal(&mut b);
    assert!(refused(d, "children.irrmap", &b).contains("children"));

    // The receiver (element 5) pointing at a second harmonics record that is not there; a
    // non-finite harmonic coefficient (after the 6 leaves' 6 coefficient vectors).
    let mut b = bytes.clone();
    let harmonics_index = elements_at + 152 * 5 + 16;
    b[harmonics_index..harmonics_index + 4].copy_from_slice(&1u32.to_le_bytes());
    reseal(&mut b);
    assert!(refused(d, "sh-index.irrmap", &b).contains("harmonics 1 out of range"));
    let sh_at = coeffs_at + 36 * 6 * 6;
    let mut b = bytes.clone();
    b[sh_at + 40..sh_at + 44].copy_from_slice(&f32::INFINITY.to_le_bytes());
    reseal(&mut b);
    assert!(refused(d, "sh-nan.irrmap", &b).contains("harmonic coefficient 0 is not finite"));

    // The good file still reads.
    read_irrmap(&good).unwrap();
}

#[test]
fn a_different_scene_is_refused() {
    let scene = load_scene("builtin:plates").unwrap();
    let map = hand_map(&scene);
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("m.irrmap");
    write_irrmap(&p, &map, &scene, "builtin:plates").unwrap();
    let file = read_irrmap(&p).unwrap();
    let furnace = load_scene("builtin:furnace").unwrap();
    let e = file.check_scene(&furnace).unwrap_err().to_string();
    assert!(
        e.contains(&p.display().to_string()) && e.contains("geometry"),
        "{e}"
    );
    // A moved instance is a different geometry too; a changed material is not.
    let mut moved = scene.clone();
    moved.instances[1].transform =
        hofcr::mesh::Similarity::new(glam::Quat::IDENTITY, 1.0, Vec3::new(0.0, 0.0, 0.5)).unwrap();
    assert!(file.check_scene(&moved).is_err());
    let mut recoloured = scene.clone();
    recoloured.instances[0].material_override = Some(hofcr::mesh::Material::default_grey());
    file.check_scene(&recoloured).unwrap();
}

#[test]
fn a_missing_file_is_an_io_error_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("absent.irrmap");
    let e = read_irrmap(&p).unwrap_err().to_string();
    assert!(
        e.contains("absent.irrmap") && e.contains("cannot read"),
        "{e}"
    );
}
