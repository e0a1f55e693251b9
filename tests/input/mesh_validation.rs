//! Every validation error of the foundation issue gives a clear one-line message naming the
//! file (and the line or element where known), never a panic.

use crate::common;

use common::write;
use hofcr::mesh::load_scene;

fn err(path: &std::path::Path) -> String {
    let e = load_scene(path.to_str().unwrap()).expect_err("should be refused");
    let s = e.to_string();
    assert!(!s.contains('\n'), "one line: {s}");
    s
}

const TRI: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";

#[test]
fn missing_file() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("nope.ply");
    let e = err(&p);
    assert!(e.contains("nope.ply") && e.contains("cannot read"), "{e}");
}

#[test]
fn garbled_syntax_names_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "g.obj", "v 0 0 0\nv 1 0 0\nv 0 1 zz\nf 1 2 3\n");
    let e = err(&p);
    assert!(e.contains("g.obj:3:") && e.contains("'zz'"), "{e}");
    let p = write(dir.path(), "g.toml", "[[object]\nmesh = 3\n");
    let e = err(&p);
    assert!(e.contains("g.toml:1:"), "{e}");
    let p = write(
        dir.path(),
        "g.ply",
        "ply\nformat ascii 1.0\nelement vertex x\nend_header\n",
    );
    let e = err(&p);
    assert!(e.contains("g.ply"), "{e}");
}

#[test]
fn face_index_out_of_range() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "o.obj", &format!("{TRI}f 1 2 4\n"));
    let e = err(&p);
    assert!(e.contains("o.obj:4:") && e.contains("out of range"), "{e}");
    let p = write(
        dir.path(),
        "o.ply",
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n",
    );
    let e = err(&p);
    assert!(
        e.contains("o.ply") && e.contains("face 0 uses vertex 3"),
        "{e}"
    );
}

#[test]
fn nan_and_infinite_coordinates() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        dir.path(),
        "n.obj",
        "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n",
    );
    let e = err(&p);
    assert!(e.contains("n.obj:2:") && e.contains("non-finite"), "{e}");
    let p = write(
        dir.path(),
        "i.obj",
        "v 0 0 0\nv 1 inf 0\nv 0 1 0\nf 1 2 3\n",
    );
    assert!(err(&p).contains("non-finite"));
}

#[test]
fn mtl_reflectance_outside_unit_interval_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "r.mtl", "newmtl hot\nKd 0.5 1.0 0.5\n");
    let p = write(
        dir.path(),
        "r.obj",
        &format!("mtllib r.mtl\n{TRI}usemtl hot\nf 1 2 3\n"),
    );
    let e = err(&p);
    assert!(
        e.contains("r.mtl") && e.contains("'hot'") && e.contains("[0, 1)"),
        "{e}"
    );
    write(dir.path(), "neg.mtl", "newmtl m\nKd -0.1 0.5 0.5\n");
    let p = write(
        dir.path(),
        "neg.obj",
        &format!("mtllib neg.mtl\n{TRI}usemtl m\nf 1 2 3\n"),
    );
    assert!(err(&p).contains("reflectance"));
}

#[test]
fn negative_or_non_finite_emittance_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "e.mtl", "newmtl lamp\nKd 0 0 0\nKe 1 -2 1\n");
    let p = write(
        dir.path(),
        "e.obj",
        &format!("mtllib e.mtl\n{TRI}usemtl lamp\nf 1 2 3\n"),
    );
    let e = err(&p);
    assert!(e.contains("e.mtl") && e.contains("emittance"), "{e}");
    let p = write(
        dir.path(),
        "l.toml",
        "[[light]]\ncorner = [0,0,0]\nedge_u = [1,0,0]\nedge_v = [0,1,0]\nemittance = [1, -1, 1]\n",
    );
    let e = err(&p);
    assert!(
        e.contains("l.toml") && e.contains("light 1") && e.contains("emittance"),
        "{e}"
    );
}

#[test]
fn empty_meshes_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "empty.obj", TRI);
    assert!(err(&p).contains("no faces"));
    let p = write(
        dir.path(),
        "empty.ply",
        "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n",
    );
    assert!(err(&p).contains("no faces"));
    let p = write(dir.path(), "empty.toml", "# nothing\n");
    assert!(err(&p).contains("no objects"));
    let p = write(
        dir.path(),
        "flat.obj",
        "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n",
    );
    assert!(err(&p).contains("degenerate"));
}

#[test]
fn non_uniform_scale_and_mirroring_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "t.obj", &format!("{TRI}f 1 2 3\n"));
    let p = write(
        dir.path(),
        "s.toml",
        "[[object]]\nmesh = \"t.obj\"\nscale = [1.0, 2.0, 1.0]\n",
    );
    let e = err(&p);
    assert!(
        e.contains("s.toml") && e.contains("object 1") && e.contains("non-uniform"),
        "{e}"
    );
    let p = write(
        dir.path(),
        "m.toml",
        "[[object]]\nmesh = \"t.obj\"\nscale = -1.0\n",
    );
    let e = err(&p);
    assert!(e.contains("mirroring"), "{e}");
    let p = write(
        dir.path(),
        "m3.toml",
        "[[object]]\nmesh = \"t.obj\"\nscale = [-1.0, -1.0, -1.0]\n",
    );
    assert!(err(&p).contains("mirroring"));
}

#[test]
fn toml_mistakes_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        dir.path(),
        "u.toml",
        "[[object]]\nmesh = \"t.obj\"\nscael = 2.0\n",
    );
    let e = err(&p);
    assert!(e.contains("u.toml:") && e.contains("scael"), "{e}");
    let p = write(dir.path(), "x.toml", "[[object]]\nmesh = \"missing.ply\"\n");
    let e = err(&p);
    assert!(
        e.contains("x.toml") && e.contains("missing.ply") && e.contains("cannot read"),
        "{e}"
    );
    let p = write(
        dir.path(),
        "d.toml",
        "[[light]]\ncorner = [0,0,0]\nedge_u = [1,0,0]\nedge_v = [2,0,0]\nemittance = [1,1,1]\n",
    );
    assert!(err(&p).contains("degenerate"));
    let p = write(
        dir.path(),
        "r.toml",
        "[[object]]\nrectangle = { corner = [0,0,0], edge_u = [1,0,0], edge_v = [0,1,0] }\nmaterial = { reflectance = [1.5, 0, 0] }\n",
    );
    assert!(err(&p).contains("[0, 1)"));
}

#[test]
fn degenerate_triangles_are_dropped_with_a_warning_relative_to_size() {
    let dir = tempfile::tempdir().unwrap();
    // A 1 mm model: its real triangles stay, the collinear one goes.
    let p = write(
        dir.path(),
        "mm.obj",
        "v 0 0 0\nv 0.001 0 0\nv 0 0.001 0\nv 0.002 0 0\nf 1 2 3\nf 1 2 4\nf 1 1 3\n",
    );
    let s = load_scene(p.to_str().unwrap()).unwrap();
    assert_eq!(s.triangle_count(), 1);
    assert_eq!(s.degenerate_dropped(), 2);
    assert!(
        s.warnings
            .iter()
            .any(|w| w.contains("dropped 2 degenerate")),
        "{:?}",
        s.warnings
    );
}

#[test]
fn unknown_builtin_and_bad_counts() {
    let e = load_scene("builtin:teapot").unwrap_err().to_string();
    assert!(e.contains("builtin:teapot") && e.contains("cornell"), "{e}");
    assert!(load_scene("builtin:sculpture:many").is_err());
    assert!(load_scene("builtin:sculpture:3").is_err());
    assert!(load_scene("builtin:cornell:100").is_err());
    assert!(
        load_scene("scene.stl")
            .unwrap_err()
            .to_string()
            .contains("unknown scene type")
    );
}
