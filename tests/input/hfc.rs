//! The `.hfc` model file (`docs/CLI.md`): the tables survive a write and an open unchanged, a
//! bake from the `.hfc` equals the bake from its mesh byte for byte, broken files are
//! refused with one line naming the file, and `hofcr info` describes it.

use crate::common;

use common::hofcr;
use hofcr::cluster::{ClusterWeights, build_scene};
use hofcr::error::Source;
use hofcr::mesh::{Mesh, PlyEncoding, Rgb, load_scene, sculpture_surface, write_ply};
use hofcr::model::{read_hfc, write_hfc};
use proptest::prelude::*;
use std::path::{Path, PathBuf};
use std::process::Output;

fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "status {:?}: {}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The sculpture of `builtin:sculpture` alone, as a binary PLY (optionally with colours).
fn statue_ply(dir: &Path, n: usize, colours: bool) -> PathBuf {
    let mut parts = sculpture_surface(n);
    if colours {
        let v = parts.positions.len();
        parts.vertex_reflectance = Some(
            (0..v)
                .map(|i| Rgb([0.2 + 0.5 * (i % 7) as f32 / 7.0, 0.5, 0.3]))
                .collect(),
        );
    }
    let mesh = Mesh::new(&Source("statue".into()), parts).unwrap();
    let p = dir.join(if colours { "painted.ply" } else { "statue.ply" });
    write_ply(&p, &mesh, PlyEncoding::BinaryLittleEndian).unwrap();
    p
}

/// A one-object OBJ with an emitter (MTL `Ke`), an unused vertex and `v` lines out of
/// first-use order, so that the source vertex map and the unused list matter.
fn room_obj(dir: &Path) -> PathBuf {
    common::write(
        dir,
        "room.mtl",
        "newmtl floor\nKd 0.7 0.6 0.5\nnewmtl light\nKd 0 0 0\nKe 10 10 10\n",
    );
    common::write(
        dir,
        "room.obj",
        "mtllib room.mtl\n\
         v 5 5 5\n\
         v 0.25 0.25 1\nv 0.75 0.25 1\nv 0.75 0.75 1\nv 0.25 0.75 1\n\
         v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 0.5 0\n\
         usemtl floor\n\
         f 6 7 10\nf 7 8 10\nf 8 9 10\nf 9 6 10\n\
         usemtl light\n\
         f 2 5 4\nf 2 4 3\n",
    )
}

fn cluster_to(mesh: &Path, out: &Path) -> String {
    ok(&hofcr(&["cluster", s(mesh), "--out", s(out)]))
}

#[test]
fn round_trip_keeps_every_table_and_is_not_rebuilt() {
    let dir = tempfile::tempdir().unwrap();
    for colours in [false, true] {
        let ply = statue_ply(dir.path(), 2000, colours);
        let scene = load_scene(s(&ply)).unwrap();
        let w = ClusterWeights::default();
        let (built, _) = build_scene(&scene, &[], &w, &mut |_, _| {}).unwrap();
        let hfc = ply.with_extension("hfc");
        let bytes = write_hfc(&hfc, &scene, &built[0], &w).unwrap();
        assert_eq!(bytes, std::fs::metadata(&hfc).unwrap().len());
        // Written under a temporary name and renamed: nothing else is left in the folder.
        let names: Vec<String> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert!(names.iter().all(|n| !n.ends_with(".tmp")), "{names:?}");

        let file = read_hfc(&hfc).unwrap();
        let h = &*file.hierarchy;
        assert!(h.is_mapped() && file.model.mesh.is_mapped());
        assert_eq!(h, &built[0], "every hierarchy table and the depth");
        assert_eq!(*file.model.mesh, *scene.models[0].mesh, "the mesh");
        assert_eq!(file.model.mesh.vertex_reflectance().is_some(), colours);
        assert_eq!(file.weights, w);
        assert_eq!(file.source, s(&ply));
        assert_eq!(
            file.source_vertex_count as usize,
            scene.blocks[0].vertex_count as usize
        );

        // build_scene shares the stored hierarchy instead of building it again …
        let from_file = hofcr::model::load_scene(s(&hfc)).unwrap();
        let (reused, stats) =
            build_scene(&from_file.scene, &from_file.prebuilt, &w, &mut |_, _| {}).unwrap();
        assert!(reused[0].is_mapped(), "the prebuilt hierarchy is reused");
        assert_eq!(reused[0], built[0]);
        assert_eq!(stats.clusters, built[0].len());
        // … unless other weights are asked for.
        let other = ClusterWeights {
            planarity: 10.0,
            ..w
        };
        let (rebuilt, _) = build_scene(
            &from_file.scene,
            &from_file.prebuilt,
            &other,
            &mut |_, _| {},
        )
        .unwrap();
        assert!(!rebuilt[0].is_mapped());
    }
}

#[test]
fn bake_from_hfc_equals_bake_from_the_obj() {
    let dir = tempfile::tempdir().unwrap();
    let obj = room_obj(dir.path());
    let hfc = dir.path().join("room.hfc");
    cluster_to(&obj, &hfc);
    let (a, b) = (dir.path().join("a.csv"), dir.path().join("b.csv"));
    ok(&hofcr(&["bake", s(&obj), "--out", s(&a)]));
    ok(&hofcr(&["bake", s(&hfc), "--out", s(&b)]));
    let (ta, tb) = (
        std::fs::read_to_string(&a).unwrap(),
        std::fs::read_to_string(&b).unwrap(),
    );
    assert_eq!(ta.lines().count(), 11, "header + the 10 `v` lines:\n{ta}");
    assert!(ta.lines().nth(1).unwrap().starts_with("0,5,5,5,"), "{ta}");
    // Lit: the floor's rows are not all zero.
    assert!(ta.lines().skip(6).any(|l| !l.ends_with(",0,0,0")), "{ta}");
    assert_eq!(ta, tb, "CSV byte for byte");
}

#[test]
fn toml_scene_with_an_hfc_mesh_bakes_like_the_ply() {
    let dir = tempfile::tempdir().unwrap();
    let ply = statue_ply(dir.path(), 2000, false);
    let hfc = dir.path().join("statue.hfc");
    cluster_to(&ply, &hfc);
    let toml = |mesh: &str| {
        format!(
            "[[object]]\nname = \"statue\"\nmesh = \"{mesh}\"\n\n\
             [[object]]\nname = \"floor\"\nrectangle = {{ corner = [-1.5, -1.5, -0.56], \
             edge_u = [3.0, 0.0, 0.0], edge_v = [0.0, 3.0, 0.0], subdivisions = 4 }}\n\
             material = {{ reflectance = [0.6, 0.6, 0.6] }}\n\n\
             [[light]]\ncorner = [-0.3, -0.3, 1.5]\nedge_u = [0.0, 0.6, 0.0]\n\
             edge_v = [0.6, 0.0, 0.0]\nemittance = [20.0, 20.0, 20.0]\n"
        )
    };
    let ta = common::write(dir.path(), "a.toml", &toml("statue.ply"));
    let tb = common::write(dir.path(), "b.toml", &toml("statue.hfc"));
    let (a, b) = (dir.path().join("a.csv"), dir.path().join("b.csv"));
    ok(&hofcr(&["bake", s(&ta), "--out", s(&a)]));
    ok(&hofcr(&["bake", s(&tb), "--out", s(&b)]));
    assert_eq!(
        std::fs::read(&a).unwrap(),
        std::fs::read(&b).unwrap(),
        "CSV byte for byte"
    );
    // The bare model too (a PLY alone has no emitter: dark, but the rows must match).
    let (c, d) = (dir.path().join("c.csv"), dir.path().join("d.csv"));
    ok(&hofcr(&["bake", s(&ply), "--out", s(&c)]));
    ok(&hofcr(&["bake", s(&hfc), "--out", s(&d)]));
    assert_eq!(std::fs::read(&c).unwrap(), std::fs::read(&d).unwrap());
}

/// Writes a good file and returns its path and bytes.
fn good_file(dir: &Path) -> (PathBuf, Vec<u8>) {
    let obj = room_obj(dir);
    let hfc = dir.join("good.hfc");
    cluster_to(&obj, &hfc);
    let bytes = std::fs::read(&hfc).unwrap();
    (hfc, bytes)
}

/// `read_hfc`, `hofcr info` and `hofcr bake` all refuse `bytes` with one line naming the
/// file and containing `what`.
fn refused(dir: &Path, name: &str, bytes: &[u8], what: &str) {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    let e = read_hfc(&p).unwrap_err().to_string();
    assert!(e.contains(s(&p)) && e.contains(what), "{name}: {e}");
    assert_eq!(e.lines().count(), 1, "{e}");
    for args in [
        vec!["info", s(&p)],
        vec!["bake", s(&p), "--out", "never.csv"],
    ] {
        let o = hofcr(&args);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(
            err.starts_with("error: ") && err.contains(s(&p)) && err.contains(what),
            "{err}"
        );
    }
}

#[test]
fn broken_files_are_refused_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let (_, good) = good_file(dir.path());
    let n = good.len();
    for cut in [0, 5, 8, 11, 96, 200, 435, n / 2, n - 4, n - 1] {
        refused(
            dir.path(),
            &format!("cut{cut}.hfc"),
            &good[..cut],
            "truncated",
        );
    }
    for at in [100, 500, n / 2, n - 40, n - 2] {
        let mut b = good.clone();
        b[at] ^= 0x10;
        refused(
            dir.path(),
            &format!("flip{at}.hfc"),
            &b,
            "checksum mismatch",
        );
    }
    let mut b = good.clone();
    b[8..12].copy_from_slice(&2u32.to_le_bytes());
    refused(dir.path(), "v2.hfc", &b, "unknown .hfc version 2");
    let mut b = good.clone();
    b[..8].copy_from_slice(b"HOFCRIRR");
    refused(dir.path(), "magic.hfc", &b, "bad magic");
    refused(dir.path(), "text.hfc", b"hello", "bad magic");
    let mut b = good.clone();
    b.extend_from_slice(&[0; 8]);
    refused(dir.path(), "long.hfc", &b, "unexpected bytes");

    // A consistent checksum over inconsistent content: the content checks catch it.
    let mut b = good.clone();
    let positions = u64::from_le_bytes(b[96 + 8..96 + 16].try_into().unwrap()) as usize;
    let triangles = u64::from_le_bytes(b[120 + 8..120 + 16].try_into().unwrap()) as usize;
    assert!(positions >= 432 && triangles > positions);
    b[triangles..triangles + 4].copy_from_slice(&1000u32.to_le_bytes());
    let crc = crc32fast::hash(&b[..n - 4]);
    b[n - 4..].copy_from_slice(&crc.to_le_bytes());
    refused(dir.path(), "index.hfc", &b, "out of range");
}

#[test]
fn cluster_refuses_a_scene_of_several_models_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("c.hfc");
    let o = hofcr(&["cluster", "builtin:cornell", "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("builtin:cornell") && err.contains("holds one model"),
        "{err}"
    );
    let o = hofcr(&[
        "cluster",
        "builtin:plates",
        "--out",
        s(&dir.path().join("p.obj")),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn info_describes_the_model_file() {
    let dir = tempfile::tempdir().unwrap();
    let (hfc, good) = good_file(dir.path());
    let out = ok(&hofcr(&["info", s(&hfc)]));
    for key in [
        format!("model file: {}", s(&hfc)),
        "format version: 1".into(),
        "triangles: 6".into(),
        "vertices: 9".into(),
        "source vertices: 10 (1 unused)".into(),
        "materials: 2".into(),
        "vertex colours: no".into(),
        "cluster weights: 1000,100,1".into(),
        "clusters: 11".into(),
        "internal clusters: 5".into(),
        "depth: ".into(),
        "model_bytes: ".into(),
        "bytes_per_triangle: ".into(),
        format!("bytes: {}", good.len()),
        "section positions: 108 bytes at offset 448".into(),
        "section nodes: 540 bytes at offset ".into(),
        "section summaries: ".into(),
        "open time: ".into(),
    ] {
        assert!(out.contains(&key), "missing '{key}' in:\n{out}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Any single flipped byte or cut is refused, never a panic.
    #[test]
    fn any_flip_or_cut_is_refused(at in 0usize..10_000, bit in 0u8..8, cut in 0usize..10_000) {
        let dir = tempfile::tempdir().unwrap();
        let mesh = Mesh::new(&Source("s".into()), sculpture_surface(12)).unwrap();
        let ply = dir.path().join("s.ply");
        write_ply(&ply, &mesh, PlyEncoding::BinaryLittleEndian).unwrap();
        let scene = load_scene(s(&ply)).unwrap();
        let w = ClusterWeights::default();
        let (h, _) = build_scene(&scene, &[], &w, &mut |_, _| {}).unwrap();
        let p = dir.path().join("s.hfc");
        write_hfc(&p, &scene, &h[0], &w).unwrap();
        let good = std::fs::read(&p).unwrap();
        let mut b = good.clone();
        let at = at % b.len();
        b[at] ^= 1 << bit;
        std::fs::write(&p, &b).unwrap();
        prop_assert!(read_hfc(&p).is_err());
        std::fs::write(&p, &good[..cut % good.len()]).unwrap();
        prop_assert!(read_hfc(&p).is_err());
    }
}
