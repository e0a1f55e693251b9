//! Scene files baked from outside: the CSV's `object` column on TOML scenes (named objects,
//! an instanced mesh), and a glTF scene that bakes to the CSV of its TOML twin.

use crate::common;

use common::{hofcr, stderr, write};

/// Bakes `scene` to a CSV with the dense solver (exact, quick on a few triangles) and
/// returns the CSV's text.
fn bake_csv(scene: &std::path::Path, csv: &std::path::Path) -> String {
    let o = hofcr(&[
        "bake",
        scene.to_str().unwrap(),
        "--solver",
        "dense",
        "--visibility",
        "exact",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::read_to_string(csv).unwrap()
}

/// A TOML scene of a named floor, a mesh placed twice without names and a light: each row
/// names its object, the two instances are told apart, and (object, vertex) is unique.
#[test]
fn toml_rows_name_their_objects_and_instances() {
    let _heap = super::examples::heap_shared();
    let dir = tempfile::tempdir().unwrap();
    write(
        dir.path(),
        "statue.obj",
        "v 0 0 0.1\nv 0.2 0 0.1\nv 0 0.2 0.1\nv 9 9 9\nf 1 2 3\n",
    );
    let toml = write(
        dir.path(),
        "room.toml",
        "[[object]]\nname = \"floor\"\n\
         rectangle = { corner = [-1, -1, 0], edge_u = [2, 0, 0], edge_v = [0, 2, 0], subdivisions = 2 }\n\n\
         [[object]]\nmesh = \"statue.obj\"\n\n\
         [[object]]\nmesh = \"statue.obj\"\ntranslate = [0.5, 0, 0]\n\n\
         [[light]]\nname = \"lamp, north\"\ncorner = [-0.25, -0.25, 1]\n\
         edge_u = [0, 0.5, 0]\nedge_v = [0.5, 0, 0]\nemittance = [5, 5, 5]\n",
    );
    let text = bake_csv(&toml, &dir.path().join("room.csv"));
    assert!(text.lines().next().unwrap().ends_with(",rad_b,object"));
    let rows = common::vertex_csv_rows(&text);
    let objects: Vec<&str> = rows.iter().map(|r| r.1.as_deref().unwrap()).collect();
    let expect: Vec<&str> = [
        ("floor", 9),
        ("statue#1", 4),
        ("statue#2", 4),
        ("lamp, north", 4),
    ]
    .iter()
    .flat_map(|&(n, k)| std::iter::repeat_n(n, k))
    .collect();
    assert_eq!(objects, expect);
    // The vertex column restarts per object; (object, vertex) does not repeat.
    let keys: std::collections::BTreeSet<(&str, u64)> = rows
        .iter()
        .zip(&objects)
        .map(|(r, o)| (*o, r.0[0] as u64))
        .collect();
    assert_eq!(keys.len(), rows.len());
    // The instances' rows differ by their translation; vertex 3 is unused in both.
    let statue: Vec<&Vec<f64>> = rows[9..17].iter().map(|r| &r.0).collect();
    assert_eq!(statue[0][1..4], [0.0, 0.0, 0.1]);
    assert_eq!(statue[4][1..4], [0.5, 0.0, 0.1]);
    assert_eq!(statue[3][1..4], [9.0, 9.0, 9.0]);
    assert!(statue[0][7] > 0.0, "the statue is lit: {:?}", statue[0]);
    // The comma in the light's name is quoted.
    assert!(text.ends_with(",\"lamp, north\"\n"), "{text}");
}

/// A `rectangle_grid`-like patch: (n + 1)² vertices, 2n² triangles facing u × v.
fn grid(corner: [f32; 3], u: [f32; 3], v: [f32; 3], n: u32) -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
    let mut p = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let (a, b) = (i as f32 / n as f32, j as f32 / n as f32);
            p.push([0, 1, 2].map(|c| corner[c] + a * u[c] + b * v[c]));
        }
    }
    let mut t = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let k = j * (n + 1) + i;
            t.push([k, k + 1, k + n + 2]);
            t.push([k, k + n + 2, k + n + 1]);
        }
    }
    (p, t)
}

/// An ASCII PLY of a mesh (positions written in shortest round-trip form, so they read back
/// as the same f32).
fn ply(positions: &[[f32; 3]], triangles: &[[u32; 3]]) -> String {
    let mut s = format!(
        "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\n\
         property float z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
        positions.len(),
        triangles.len()
    );
    for p in positions {
        s += &format!("{} {} {}\n", p[0], p[1], p[2]);
    }
    for t in triangles {
        s += &format!("3 {} {} {}\n", t[0], t[1], t[2]);
    }
    s
}

/// The done-when test of glTF scenes: a Blender-style `.gltf` (several meshes, one placed
/// twice by rotated and scaled nodes, an emissive quad with an emission strength, a camera;
/// the buffer embedded as base64) bakes to the same CSV, byte for byte and with the same
/// object names, as the TOML scene that places the same meshes (PLY files) the same way;
/// and the `.glb` that bake writes reads back as a scene.
#[test]
fn gltf_scene_bakes_to_the_csv_of_its_toml_twin() {
    use common::gltf_files::{GltfBuilder, trs_node};
    use hofcr::mesh::Similarity;
    let _heap = super::examples::heap_shared();
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let floor = grid([-1.0, -1.0, 0.0], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0], 3);
    let wall = grid([-1.0, -1.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 1.5], 2);
    let lamp = grid([-0.3, -0.3, 1.2], [0.0, 0.6, 0.0], [0.6, 0.0, 0.0], 1);
    let statue = (
        vec![
            [0.0, 0.0, 0.0],
            [0.2, 0.0, 0.0],
            [0.0, 0.2, 0.0],
            [0.0, 0.0, 0.2],
        ],
        vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
    );
    // (TOML rotate in degrees, scale, translate) of the two statues.
    let placements = [
        ([0.0f32, 0.0, 30.0], 1.5f32, [0.3f32, -0.2, 0.0]),
        ([10.0, 0.0, -45.0], 0.8, [-0.4, 0.3, 0.1]),
    ];

    let mut g = GltfBuilder::default();
    let m_floor = g.material("Floor", [0.7, 0.7, 0.7], [0.0; 3], None);
    let m_wall = g.material("Wall", [0.2, 0.5, 0.8], [0.0; 3], None);
    let m_statue = g.material("Clay", [0.8, 0.5, 0.3], [0.0; 3], None);
    let m_lamp = g.material("Emission", [0.0; 3], [1.0; 3], Some(20.0));
    let floor_mesh = g.mesh("Plane", &floor.0, &floor.1, Some(m_floor));
    let wall_mesh = g.mesh("Plane.001", &wall.0, &wall.1, Some(m_wall));
    let statue_mesh = g.mesh("Tetra", &statue.0, &statue.1, Some(m_statue));
    let lamp_mesh = g.mesh("Light", &lamp.0, &lamp.1, Some(m_lamp));
    g.node(trs_node(
        "floor",
        floor_mesh,
        [0.0, 0.0, 0.0, 1.0],
        1.0,
        [0.0; 3],
    ));
    g.node(trs_node(
        "wall",
        wall_mesh,
        [0.0, 0.0, 0.0, 1.0],
        1.0,
        [0.0; 3],
    ));
    for (deg, s, t) in placements {
        let q = Similarity::rotation_xyz_degrees(deg).to_array();
        g.node(trs_node("statue", statue_mesh, q, s, t));
    }
    g.node(trs_node(
        "lamp",
        lamp_mesh,
        [0.0, 0.0, 0.0, 1.0],
        1.0,
        [0.0; 3],
    ));
    // Blender's camera: at (3, 0, 0.6) looking down −x, +z up (rotation −90° about z after
    // 90° about x: the local −Z axis to −x, local +Y to +z).
    g.cameras.push(serde_json::json!({
        "type": "perspective",
        "perspective": { "yfov": 0.6981317, "aspectRatio": 1.7777778, "znear": 0.1, "zfar": 100.0 }
    }));
    let q = Similarity::rotation_xyz_degrees([90.0, 0.0, 90.0]).to_array();
    g.node(serde_json::json!({ "name": "Camera", "camera": 0, "rotation": q, "translation": [3.0, 0.0, 0.6] }));
    let gltf = d.join("room.gltf");
    g.write_gltf(&gltf);

    for (name, (p, t)) in [
        ("floor", &floor),
        ("wall", &wall),
        ("statue", &statue),
        ("lamp", &lamp),
    ] {
        write(d, &format!("{name}.ply"), &ply(p, t));
    }
    let mut toml = String::from(
        "[[object]]\nname = \"floor\"\nmesh = \"floor.ply\"\nmaterial = { reflectance = [0.7, 0.7, 0.7] }\n\n\
         [[object]]\nname = \"wall\"\nmesh = \"wall.ply\"\nmaterial = { reflectance = [0.2, 0.5, 0.8] }\n\n",
    );
    for (deg, s, t) in placements {
        toml += &format!(
            "[[object]]\nmesh = \"statue.ply\"\nrotate = {deg:?}\nscale = {s:?}\ntranslate = {t:?}\n\
             material = {{ reflectance = [0.8, 0.5, 0.3] }}\n\n"
        );
    }
    toml += "[[object]]\nname = \"lamp\"\nmesh = \"lamp.ply\"\n\
             material = { reflectance = [0, 0, 0], emittance = [20, 20, 20] }\n\n\
             [camera]\neye = [3.0, 0.0, 0.6]\nat = [2.0, 0.0, 0.6]\nfov = 40.0\n";
    let toml = write(d, "room.toml", &toml);

    // The scene as read: the camera, and one model for the statue's two instances.
    let scene = hofcr::mesh::load_scene(gltf.to_str().unwrap()).unwrap();
    assert_eq!((scene.models.len(), scene.instances.len()), (4, 5));
    assert_eq!(scene.instances[2].model, scene.instances[3].model);
    let cam = scene.camera.unwrap();
    assert!(
        (cam.eye - glam::Vec3::new(3.0, 0.0, 0.6)).length() < 1e-6,
        "{cam:?}"
    );
    assert!(
        (cam.at - glam::Vec3::new(2.0, 0.0, 0.6)).length() < 1e-6,
        "{cam:?}"
    );
    assert!((cam.up - glam::Vec3::Z).length() < 1e-6 && (cam.fov_deg - 40.0).abs() < 1e-4);
    assert!(scene.warnings.is_empty(), "{:?}", scene.warnings);

    let glb = d.join("baked.glb");
    let o = hofcr(&[
        "bake",
        gltf.to_str().unwrap(),
        "--out",
        d.join("gltf.csv").to_str().unwrap(),
        "--out",
        glb.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
    let o = hofcr(&[
        "bake",
        toml.to_str().unwrap(),
        "--out",
        d.join("toml.csv").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let from_gltf = std::fs::read_to_string(d.join("gltf.csv")).unwrap();
    let from_toml = std::fs::read_to_string(d.join("toml.csv")).unwrap();
    assert_eq!(from_gltf.lines().count(), 1 + 16 + 9 + 4 + 4 + 4);
    assert!(
        from_gltf == from_toml,
        "the glTF and TOML bakes differ:\n{from_gltf}\n---\n{from_toml}"
    );
    let rows = common::vertex_csv_rows(&from_gltf);
    let objects: Vec<&str> = rows.iter().map(|r| r.1.as_deref().unwrap()).collect();
    assert_eq!(
        [
            objects[0],
            objects[16],
            objects[25],
            objects[29],
            objects[33]
        ],
        ["floor", "wall", "statue#1", "statue#2", "lamp"]
    );
    assert!(rows[..16].iter().all(|r| r.0[7] > 0.0), "the floor is lit");

    // The baked .glb reads back: its geometry in world space, one object, the baked vertex
    // colours as its reflectance (clamped to 0.95), and no emitter.
    let back = hofcr::mesh::load_scene(glb.to_str().unwrap()).unwrap();
    assert_eq!((back.models.len(), back.instances.len()), (1, 1));
    assert_eq!(back.triangle_count(), scene.triangle_count());
    assert_eq!(back.blocks[0].name, "node0");
    let mesh = &back.models[0].mesh;
    let placed: Vec<glam::Vec3> = scene
        .instances
        .iter()
        .flat_map(|i| {
            let m = &scene.model_of(i).mesh;
            m.positions()
                .iter()
                .map(|p| i.transform.point(*p))
                .collect::<Vec<_>>()
        })
        .collect();
    assert_eq!(mesh.positions(), &placed[..]);
    let refl = mesh.vertex_reflectance().unwrap();
    assert!(
        refl.iter()
            .all(|c| c.0.iter().all(|&v| (0.0..=0.95).contains(&v)))
    );
    assert!(
        refl.iter().any(|c| c.0[0] > 0.1),
        "the bake's colours are its reflectance"
    );
    assert_eq!(back.emitters().0, 0);
    assert!(
        back.warnings.iter().any(|w| w.contains("no emitter")),
        "{:?}",
        back.warnings
    );
}
