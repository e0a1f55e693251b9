//! Loaders on small files the tests write themselves, and on the shared scans.

use crate::common;

use common::{shared_mesh, write};
use hofcr::mesh::{Scene, load_scene, read_obj, read_ply};

fn load(p: &std::path::Path) -> hofcr::Result<Scene> {
    load_scene(p.to_str().unwrap())
}

#[test]
fn obj_with_mtl_objects_and_unused_vertices_keeps_file_order() {
    let dir = tempfile::tempdir().unwrap();
    write(
        dir.path(),
        "m.mtl",
        "newmtl wall\nKd 0.5 0.4 0.3\nnewmtl lamp\nKd 0 0 0\nKe 10 10 10\n",
    );
    let obj = write(
        dir.path(),
        "scene.obj",
        "mtllib m.mtl\n\
         v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n\
         v 7 7 7\n\
         o floor\nusemtl wall\nf 1 2 3 4\n\
         v 0 0 1\nv 0 1 1\nv 1 0 1\n\
         o lamp\nusemtl lamp\nf 6 7 8\n",
    );
    let s = load(&obj).unwrap();
    assert_eq!(s.models.len(), 2);
    assert_eq!(s.instances.len(), 2);
    assert_eq!(s.blocks.len(), 1, "one OBJ file is one output block");
    assert_eq!(s.blocks[0].vertex_count, 8);
    let unused: Vec<u32> = s.blocks[0].unused.iter().map(|u| u.0).collect();
    assert_eq!(unused, vec![4]);
    // Each model vertex maps back to its `v` line.
    let floor = &s.models[0];
    let lamp = &s.models[1];
    assert_eq!(floor.mesh.triangle_count(), 2);
    assert_eq!(
        (0..4).map(|v| floor.source_vertex(v)).collect::<Vec<_>>(),
        vec![0, 1, 2, 3]
    );
    assert_eq!(
        (0..3).map(|v| lamp.source_vertex(v)).collect::<Vec<_>>(),
        vec![5, 6, 7]
    );
    assert_eq!(lamp.mesh.positions()[1].to_array(), [0.0, 1.0, 1.0]);
    // Materials: Kd, Ke.
    assert_eq!(floor.mesh.material_of(0).reflectance.0, [0.5, 0.4, 0.3]);
    assert!(lamp.mesh.material_of(0).is_emitter());
    let p = s.emitted_power();
    assert!((p[0] - 5.0).abs() < 1e-6, "{p:?}");
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
}

#[test]
fn obj_without_mtl_is_grey_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let obj = write(dir.path(), "t.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    let s = load(&obj).unwrap();
    assert_eq!(s.models[0].mesh.material_of(0).reflectance.0, [0.5; 3]);
    assert!(s.warnings.iter().any(|w| w.contains("no material library")));
    assert!(s.warnings.iter().any(|w| w.contains("no emitter")));
}

#[test]
fn ply_ascii_binary_little_and_big_endian_agree() {
    let dir = tempfile::tempdir().unwrap();
    let header = |fmt: &str| {
        format!(
            "ply\nformat {fmt} 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
             property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n\
             element face 2\nproperty list uchar int vertex_indices\nend_header\n"
        )
    };
    let verts: [[f32; 3]; 4] = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.5],
    ];
    let cols: [[u8; 3]; 4] = [[200, 10, 10], [10, 200, 10], [10, 10, 200], [255, 255, 255]];
    let faces: [[i32; 3]; 2] = [[0, 1, 2], [0, 2, 3]];
    let mut ascii = header("ascii");
    for (v, c) in verts.iter().zip(&cols) {
        ascii += &format!("{} {} {} {} {} {}\n", v[0], v[1], v[2], c[0], c[1], c[2]);
    }
    for f in &faces {
        ascii += &format!("3 {} {} {}\n", f[0], f[1], f[2]);
    }
    let binary = |le: bool| {
        let mut b = header(if le {
            "binary_little_endian"
        } else {
            "binary_big_endian"
        })
        .into_bytes();
        for (v, c) in verts.iter().zip(&cols) {
            for x in v {
                b.extend(if le { x.to_le_bytes() } else { x.to_be_bytes() });
            }
            b.extend(c);
        }
        for f in &faces {
            b.push(3);
            for i in f {
                b.extend(if le { i.to_le_bytes() } else { i.to_be_bytes() });
            }
        }
        b
    };
    let pa = write(dir.path(), "a.ply", &ascii);
    let pl = dir.path().join("l.ply");
    std::fs::write(&pl, binary(true)).unwrap();
    let pb = dir.path().join("b.ply");
    std::fs::write(&pb, binary(false)).unwrap();
    let (a, _) = read_ply(&pa).unwrap();
    let (l, _) = read_ply(&pl).unwrap();
    let (b, _) = read_ply(&pb).unwrap();
    assert_eq!(a, l);
    assert_eq!(a, b);
    assert_eq!(a.triangles(), &[[0, 1, 2], [0, 2, 3]]);
    let vr = a.vertex_reflectance().unwrap();
    assert!((vr[0].0[0] - hofcr::mesh::srgb_to_linear(200.0 / 255.0)).abs() < 1e-6);
    assert_eq!(vr[3].0, [0.95; 3], "white is clamped to 0.95");
}

#[test]
fn toml_scene_order_instancing_transforms_and_overrides() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("meshes")).unwrap();
    write(
        &dir.path().join("meshes"),
        "tri.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 5 5\nf 1 2 3\n",
    );
    let toml = write(
        dir.path(),
        "s.toml",
        r#"
[[object]]
mesh = "meshes/tri.obj"

[[light]]
corner = [0.0, 0.0, 2.0]
edge_u = [0.0, 1.0, 0.0]
edge_v = [1.0, 0.0, 0.0]
emittance = [3.0, 3.0, 3.0]

[[object]]   # the same mesh again: stored once
mesh = "meshes/tri.obj"
translate = [10.0, 0.0, 0.0]
rotate = [0.0, 0.0, 90.0]
scale = [2.0, 2.0, 2.0]
material = { reflectance = [0.1, 0.2, 0.3] }

[camera]
eye = [5.0, 0.0, 1.0]
at = [0.0, 0.0, 0.0]
fov = 30.0
"#,
    );
    let s = load(&toml).unwrap();
    assert_eq!(s.models.len(), 2, "mesh stored once, plus the light");
    assert_eq!(s.instances.len(), 3);
    assert_eq!(s.instances[0].model, s.instances[2].model);
    // Output blocks in file order: object, light, object.
    let blocks: Vec<String> = s.blocks.iter().map(|b| b.source.to_string()).collect();
    assert!(
        blocks[0].ends_with("tri.obj")
            && blocks[1].contains("light 1")
            && blocks[2].ends_with("tri.obj"),
        "{blocks:?}"
    );
    assert_eq!(s.blocks[0].vertex_count, 4);
    assert_eq!(s.blocks[2].unused.len(), 1);
    // The unused vertex (5,5,5) is placed by the second instance's transform.
    let p = s.blocks[2].unused[0].1;
    let expect = glam::Vec3::new(10.0 - 10.0, 10.0, 10.0);
    assert!((p - expect).length() < 1e-4, "{p}");
    // Scale 2 quadruples the area; the override replaces the material.
    let inst = &s.instances[2];
    let a = s.world_area_vector(inst, 0);
    assert!((a.length() - 2.0).abs() < 1e-6 && (a.z - 2.0).abs() < 1e-6);
    assert_eq!(s.material(inst, 0).reflectance.0, [0.1, 0.2, 0.3]);
    // The light emits downwards (edge_u × edge_v = −z) with 3 W.
    let light = &s.instances[1];
    assert!(s.world_area_vector(light, 0).z < 0.0);
    assert!((s.emitted_power()[1] - 3.0).abs() < 1e-6);
    let cam = s.camera.unwrap();
    assert_eq!(cam.fov_deg, 30.0);
    assert_eq!(cam.up, glam::Vec3::Z);
}

#[test]
fn venus_room_scene_references_the_shared_scan() {
    if shared_mesh("venus.ply").is_none() {
        return;
    }
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/venus-room.toml");
    let s = load_scene(path).unwrap();
    assert_eq!(s.triangle_count(), 100_000 + 3 * 512 + 32);
    assert_eq!(s.vertex_count(), 50_002 + 3 * 289 + 25);
    let b = s.bounds();
    assert!((b.min.z + 0.55).abs() < 1e-6);
    // The head rests above the floor.
    let venus = &s.instances[0];
    let zmin = s
        .model_of(venus)
        .mesh
        .positions()
        .iter()
        .map(|&p| venus.transform.point(p).z)
        .fold(f32::INFINITY, f32::min);
    assert!(zmin > -0.55 && zmin < -0.54, "{zmin}");
    assert!((s.emitted_power()[0] - 14.4).abs() < 1e-4);
    // The override makes the PLY's "no material" warning moot: none is raised.
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
}

#[test]
fn shared_scans_load_with_their_published_counts() {
    let cases = [
        ("bunny.ply", 35_947, 69_451, 1_113),
        ("venus.ply", 50_002, 100_000, 0),
        ("nefertiti.ply", 35_002, 70_000, 0),
        ("bunny_small.ply", 3_301, 6_598, 0),
        ("bunny_res4.ply", 453, 948, 0),
    ];
    for (name, v, t, unused) in cases {
        let Some(p) = shared_mesh(name) else { continue };
        let (mesh, _) = read_ply(&p).unwrap();
        assert_eq!(mesh.vertex_count(), v, "{name}");
        assert_eq!(
            mesh.triangle_count() + mesh.degenerate_dropped(),
            t,
            "{name}"
        );
        let s = load(&p).unwrap();
        assert_eq!(s.blocks[0].unused.len(), unused, "{name}");
    }
    // The dragon's 108 zero-area triangles are dropped and counted.
    if let Some(p) = shared_mesh("dragon.ply") {
        let s = load(&p).unwrap();
        assert!(s.degenerate_dropped() >= 108, "{}", s.degenerate_dropped());
        assert_eq!(s.triangle_count() + s.degenerate_dropped(), 871_414);
        assert!(s.warnings.iter().any(|w| w.contains("degenerate")));
    }
}

#[test]
fn obj_reader_and_tobj_agree_on_geometry() {
    // tobj re-indexes positions, so compare the triangles' corner positions.
    let dir = tempfile::tempdir().unwrap();
    let obj = write(
        dir.path(),
        "t.obj",
        "v 9 9 9\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 2 3 4 5\nf -4 -2 -1\n",
    );
    let ours = read_obj(&obj).unwrap();
    let (models, _) = tobj::load_obj(&obj, &tobj::GPU_LOAD_OPTIONS).unwrap();
    let theirs = &models[0].mesh;
    let (m, _) = &ours.objects[0];
    assert_eq!(m.triangle_count() * 3, theirs.indices.len());
    for (t, tri) in m.triangles().iter().enumerate() {
        for (k, &v) in tri.iter().enumerate() {
            let p = m.positions()[v as usize];
            let i = theirs.indices[3 * t + k] as usize;
            let q = &theirs.positions[3 * i..3 * i + 3];
            assert_eq!(p.to_array(), [q[0], q[1], q[2]]);
        }
    }
}

#[test]
fn toml_inline_arrays_of_tables_load_too() {
    let dir = tempfile::tempdir().unwrap();
    let toml = write(
        dir.path(),
        "inline.toml",
        "object = [ { rectangle = { corner = [0, 0, 0], edge_u = [1, 0, 0], edge_v = [0, 1, 0], subdivisions = 2 } } ]\n\
         light = [ { corner = [0, 0, 1], edge_u = [0, 1, 0], edge_v = [1, 0, 0], emittance = [2, 2, 2] } ]\n",
    );
    let s = load(&toml).unwrap();
    assert_eq!(s.instances.len(), 2);
    assert_eq!(s.triangle_count(), 8 + 2);
    assert!((s.emitted_power()[0] - 2.0).abs() < 1e-6);
}

#[test]
fn the_small_room_scene_loads() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/small-room.toml");
    let s = load_scene(path).unwrap();
    assert_eq!(s.instances.len(), 5);
    assert_eq!(s.triangle_count(), 3 * 128 + 12 + 2);
    // The cube is scaled by 0.6: six faces of 0.36 m².
    let cube = &s.instances[3];
    let area: f64 = (0..12).map(|t| s.world_area_vector(cube, t).length()).sum();
    assert!((area - 6.0 * 0.36).abs() < 1e-5, "{area}");
    assert!((s.emitted_power()[0] - 0.25 * 30.0).abs() < 1e-4);
}
