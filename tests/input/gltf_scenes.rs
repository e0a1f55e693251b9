//! glTF 2.0 scenes: what is read (node trees and their transforms, instancing, materials,
//! vertex colours, the camera), what is ignored with one warning per kind, and the malformed
//! files refused with one line naming the file.

use crate::common;

use common::gltf_files::{GltfBuilder, glb, trs_node};
use glam::Vec3;
use hofcr::mesh::load_scene;
use serde_json::json;
use std::path::{Path, PathBuf};

const TRIANGLE: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

/// A builder with one grey triangle mesh (mesh 0, material 0).
fn one_triangle() -> GltfBuilder {
    let mut g = GltfBuilder::default();
    let m = g.material("Grey", [0.5; 3], [0.0; 3], None);
    g.mesh("Tri", &TRIANGLE, &[[0, 1, 2]], Some(m));
    g
}

/// [`one_triangle`] placed once by an unnamed node.
fn placed_triangle() -> GltfBuilder {
    let mut g = one_triangle();
    g.node(json!({ "mesh": 0 }));
    g
}

fn write_glb(dir: &Path, name: &str, g: &GltfBuilder) -> PathBuf {
    let p = dir.join(name);
    g.write_glb(&p);
    p
}

/// The error loading `path` gives: one line, naming the file.
fn error_of(path: &Path) -> String {
    let e = load_scene(path.to_str().unwrap()).unwrap_err().to_string();
    let file = path.file_name().unwrap().to_string_lossy();
    assert!(e.contains(&*file) && !e.contains('\n'), "{e}");
    e
}

#[test]
fn node_trees_compose_and_meshes_are_shared() {
    let dir = tempfile::tempdir().unwrap();
    let mut g = one_triangle();
    // A parent (scale 2, moved by x + 1) with two children placing the same mesh: one
    // turned 90° about z, one as a column-major matrix (scale 0.5, moved by z + 1).
    let s = std::f32::consts::FRAC_1_SQRT_2;
    let a = g.child(trs_node("turned", 0, [0.0, 0.0, s, s], 1.0, [0.0; 3]));
    let b = g.child(json!({ "name": "matrix", "mesh": 0, "matrix": [
        0.0, 0.5, 0.0, 0.0,  -0.5, 0.0, 0.0, 0.0,  0.0, 0.0, 0.5, 0.0,  0.0, 0.0, 1.0, 1.0] }));
    g.node(json!({ "name": "group", "scale": [2.0, 2.0, 2.0], "translation": [1.0, 0.0, 0.0], "children": [a, b] }));
    let p = write_glb(dir.path(), "tree.glb", &g);
    let scene = load_scene(p.to_str().unwrap()).unwrap();
    assert_eq!((scene.models.len(), scene.instances.len()), (1, 2));
    let names: Vec<&str> = scene.blocks.iter().map(|b| b.name.as_str()).collect();
    assert_eq!(names, ["turned", "matrix"]);
    let world = |i: usize, v: usize| {
        let inst = &scene.instances[i];
        inst.transform
            .point(scene.model_of(inst).mesh.positions()[v])
    };
    // turned: (1, 0, 0) → rotated (0, 1, 0) → ×2 + (1, 0, 0) = (1, 2, 0).
    assert!((world(0, 1) - Vec3::new(1.0, 2.0, 0.0)).length() < 1e-6);
    // matrix: (1, 0, 0) → (0, 0.5, 0) + (0, 0, 1) → ×2 + (1, 0, 0) = (1, 1, 2).
    assert!(
        (world(1, 1) - Vec3::new(1.0, 1.0, 2.0)).length() < 1e-6,
        "{}",
        world(1, 1)
    );
    assert!((scene.instances[1].transform.scale() - 1.0).abs() < 1e-6);
}

#[test]
fn materials_vertex_colours_and_primitives() {
    let dir = tempfile::tempdir().unwrap();
    let mut g = GltfBuilder::default();
    let lamp = g.material("Lamp", [0.1, 0.2, 0.3], [1.0, 0.5, 0.25], Some(8.0));
    let plain = g.material("Plain", [0.5, 0.5, 0.5], [0.0, 0.0, 0.0], None);
    g.mesh("Lamp", &TRIANGLE, &[[0, 1, 2]], Some(lamp));
    // A mesh of two primitives: a coloured one (COLOR_0 × base colour) and one without a
    // material (grey 0.5).
    let pos = g.vec3(&TRIANGLE);
    let col = g.vec3(&[[1.0, 0.5, 0.0], [0.2, 0.2, 0.2], [1.0, 1.0, 1.0]]);
    let idx = g.indices(&[0, 1, 2]);
    g.meshes.push(json!({ "name": "Two", "primitives": [
        { "attributes": { "POSITION": pos, "COLOR_0": col }, "indices": idx, "material": plain },
        { "attributes": { "POSITION": pos } },
    ] }));
    g.node(json!({ "name": "lamp", "mesh": 0 }));
    g.node(json!({ "mesh": 1, "translation": [0.0, 0.0, 1.0] }));
    let p = dir.path().join("m.gltf");
    g.write_gltf(&p);
    let scene = load_scene(p.to_str().unwrap()).unwrap();
    let names: Vec<&str> = scene.blocks.iter().map(|b| b.name.as_str()).collect();
    // Unnamed node: its mesh's name; two primitives: NAME/k.
    assert_eq!(names, ["lamp", "Two/0", "Two/1"]);
    let m0 = scene.models[0].mesh.material_of(0);
    assert_eq!(m0.reflectance.0, [0.1, 0.2, 0.3]);
    assert_eq!(m0.emittance.0, [8.0, 4.0, 2.0]);
    let vr = scene.models[1].mesh.vertex_reflectance().unwrap();
    assert_eq!(vr[0].0, [0.5, 0.25, 0.0]);
    assert_eq!(vr[2].0, [0.5; 3]);
    assert_eq!(scene.models[2].mesh.material_of(0).reflectance.0, [0.5; 3]);
    assert!(
        scene
            .warnings
            .iter()
            .any(|w| w.contains("1 primitive without a material")),
        "{:?}",
        scene.warnings
    );
}

#[test]
fn unsupported_features_give_one_warning_per_kind() {
    let dir = tempfile::tempdir().unwrap();
    let mut g = GltfBuilder::default();
    for k in 0..3 {
        let m = g.material(&format!("T{k}"), [0.96, 0.5, 0.5], [0.0; 3], None);
        g.materials[m]["pbrMetallicRoughness"]["baseColorTexture"] = json!({ "index": 0 });
        g.materials[m]["doubleSided"] = json!(true);
        g.mesh(&format!("M{k}"), &TRIANGLE, &[[0, 1, 2]], Some(m));
        g.node(json!({ "name": format!("n{k}"), "mesh": k }));
    }
    let pos = g.vec3(&TRIANGLE);
    g.meshes.push(json!({ "name": "Lines", "primitives": [{ "attributes": { "POSITION": pos }, "mode": 1 }] }));
    g.node(json!({ "mesh": 3 }));
    g.cameras.push(json!({ "type": "orthographic", "orthographic": { "xmag": 1.0, "ymag": 1.0, "znear": 0.1, "zfar": 10.0 } }));
    g.node(json!({ "camera": 0 }));
    g.extensions_used.push("KHR_lights_punctual".into());
    let mut doc = g.json(None);
    doc["textures"] = json!([{ "source": 0 }]);
    doc["images"] = json!([{ "uri": "wood.png" }]);
    let p = dir.path().join("textured.glb");
    std::fs::write(&p, glb(&doc, &g.bin)).unwrap();
    let scene = load_scene(p.to_str().unwrap()).unwrap();
    assert_eq!(scene.instances.len(), 3);
    assert!(scene.camera.is_none());
    let w = &scene.warnings;
    let one = |needle: &str| {
        assert_eq!(
            w.iter().filter(|l| l.contains(needle)).count(),
            1,
            "{needle}: {w:?}"
        );
    };
    one("textured.glb: textures are ignored (3 materials use them)");
    one("double-sided materials are read as one-sided");
    one("3 base colours brighter than reflectance 0.95 clamped");
    one("1 primitive that are not TRIANGLES");
    one("orthographic cameras are ignored (1)");
    one("extensions ignored: KHR_lights_punctual");
    assert_eq!(
        scene.models[0].mesh.material_of(0).reflectance.0,
        [0.95, 0.5, 0.5]
    );
}

#[test]
fn malformed_files_are_one_line_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let write = |name: &str, bytes: &[u8]| {
        let p = d.join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    };
    let e = error_of(&write("junk.gltf", b"{ not json"));
    assert!(e.contains("not a glTF file"), "{e}");
    let good = glb(&placed_triangle().json(None), &placed_triangle().bin);
    let e = error_of(&write("cut.glb", &good[..good.len() - 8]));
    assert!(e.contains("not a glTF file"), "{e}");
    assert!(error_of(&write("empty.glb", b"")).contains("not a glTF file"));

    // A missing external buffer, and a buffer shorter than its byteLength.
    let g = placed_triangle();
    let p = d.join("ext.gltf");
    std::fs::write(
        &p,
        serde_json::to_vec(&g.json(Some("missing.bin".into()))).unwrap(),
    )
    .unwrap();
    let e = error_of(&p);
    assert!(
        e.contains("buffer 0: cannot read") && e.contains("missing.bin"),
        "{e}"
    );
    let mut doc = g.json(None);
    doc["buffers"][0]["byteLength"] = json!(g.bin.len() + 400);
    let e = error_of(&write("short.glb", &glb(&doc, &g.bin)));
    assert!(
        e.contains("buffer 0 holds") && e.contains("byteLength"),
        "{e}"
    );
    let mut doc = g.json(None);
    doc["accessors"][0]["count"] = json!(1_000_000_000u64);
    let e = error_of(&write("count.glb", &glb(&doc, &g.bin)));
    assert!(
        e.contains("accessor 0 (POSITION)") && e.contains("run past"),
        "{e}"
    );

    // Out-of-range indices, NaN positions.
    let mut g = GltfBuilder::default();
    g.mesh("Bad", &TRIANGLE, &[[0, 1, 5]], None);
    g.node(json!({ "mesh": 0 }));
    let e = error_of(&write_glb(d, "index.glb", &g));
    assert!(e.contains("face 0 uses vertex 5"), "{e}");
    let mut g = GltfBuilder::default();
    g.mesh(
        "Nan",
        &[[0.0, 0.0, 0.0], [f32::NAN, 0.0, 0.0], [0.0, 1.0, 0.0]],
        &[[0, 1, 2]],
        None,
    );
    g.node(json!({ "mesh": 0 }));
    let e = error_of(&write_glb(d, "nan.glb", &g));
    assert!(e.contains("vertex 1 has a non-finite coordinate"), "{e}");

    // Transforms other than similarities, named by their node.
    let mut g = one_triangle();
    g.node(json!({ "name": "Stretched", "mesh": 0, "scale": [1.0, 2.0, 1.0] }));
    let e = error_of(&write_glb(d, "scale.glb", &g));
    assert!(
        e.contains("node 'Stretched' (node 0): scale [1, 2, 1] is not allowed"),
        "{e}"
    );
    let mut g = one_triangle();
    g.node(json!({ "mesh": 0, "scale": [-1.0, -1.0, -1.0] }));
    assert!(error_of(&write_glb(d, "mirror.glb", &g)).contains("node 0: scale [-1, -1, -1]"));
    for (name, m) in [
        (
            "mirror-matrix",
            [
                -1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
            ],
        ),
        (
            "shear",
            [
                1.0, 0.0, 0.0, 0.0, 0.5, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
            ],
        ),
        (
            "projective",
            [
                1.0, 0.0, 0.0, 0.5, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
            ],
        ),
    ] {
        let mut g = one_triangle();
        g.node(json!({ "name": name, "mesh": 0, "matrix": m }));
        let e = error_of(&write_glb(d, &format!("{name}.glb"), &g));
        assert!(
            e.contains(&format!("node '{name}' (node 0)")) && e.contains("similarity"),
            "{e}"
        );
    }

    // A cycle in the node tree, an extension the reader needs but lacks, no scene, no mesh.
    let mut g = one_triangle();
    g.node(json!({ "name": "a", "children": [1] }));
    g.child(json!({ "name": "b", "mesh": 0, "children": [0] }));
    let e = error_of(&write_glb(d, "cycle.glb", &g));
    assert!(e.contains("node 'a' (node 0) is reached twice"), "{e}");
    let g = placed_triangle();
    let mut doc = g.json(None);
    doc["extensionsRequired"] = json!(["KHR_draco_mesh_compression"]);
    doc["extensionsUsed"] = json!(["KHR_draco_mesh_compression"]);
    let e = error_of(&write("draco.glb", &glb(&doc, &g.bin)));
    assert!(e.contains("requires an extension"), "{e}");
    let mut doc = g.json(None);
    doc.as_object_mut().unwrap().remove("scene");
    doc.as_object_mut().unwrap().remove("scenes");
    assert!(error_of(&write("noscene.glb", &glb(&doc, &g.bin))).contains("has no scene"));
    let e = error_of(&write_glb(d, "nomesh.glb", &one_triangle()));
    assert!(e.contains("places no triangle mesh"), "{e}");
}
