//! The software renderer: per-pixel b from the irradiance map, depth order, near-plane
//! clipping, and the image files.

use crate::common;

use hofcr::basis::BasisPair;
use hofcr::display::{automatic_exposure, render, write_image};
use hofcr::mesh::load_scene;
use hofcr::solver::SolveOptions;
use hofcr::visibility::ExactVisibility;

/// The furnace solved by the dense solver at one element per triangle.
fn furnace() -> (hofcr::mesh::Scene, hofcr::solution::IrradianceMap) {
    let scene = load_scene("builtin:furnace").unwrap();
    let vis = ExactVisibility::build(&scene, None).unwrap();
    let opts = SolveOptions {
        max_elements: Some(192),
        ..SolveOptions::default()
    };
    let (map, _) = common::dense(&scene, BasisPair::default(), &opts, &vis);
    (scene, map)
}

#[test]
fn furnace_from_inside_is_b_equal_two_at_every_pixel() {
    let (scene, map) = furnace();
    // The scene's camera is inside the box: every pixel sees a wall, across the near plane.
    let cam = scene.camera.unwrap();
    let img = render(&scene, &map, &cam, 96, 64).unwrap();
    assert!(img.covered.iter().all(|&c| c), "holes in the image");
    for p in &img.pixels {
        assert!(p.0.iter().all(|v| (v - 2.0).abs() < 2e-3), "{p:?}");
    }
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("f.png");
    write_image(&png, &img, automatic_exposure(&img)).unwrap();
    let back = image::open(&png).unwrap().to_rgb8();
    assert_eq!(back.dimensions(), (96, 64));
    let hdr = dir.path().join("f.hdr");
    write_image(&hdr, &img, 1.0).unwrap();
    let back = image::open(&hdr).unwrap().to_rgb32f();
    let v = back.get_pixel(10, 10).0[0];
    assert!((v - 2.0 / std::f32::consts::PI).abs() < 0.01, "{v}");
    assert!(write_image(&dir.path().join("f.bmp"), &img, 1.0).is_err());
}

#[test]
fn the_nearest_surface_wins_and_backs_are_black() {
    let dir = tempfile::tempdir().unwrap();
    // A red light in front of a green light, both facing the camera on −y… and a third
    // rectangle seen from behind.
    let toml = common::write(
        dir.path(),
        "depth.toml",
        "[[light]]\ncorner = [-0.5, 0.0, -0.5]\nedge_u = [1, 0, 0]\nedge_v = [0, 0, 1]\nemittance = [5, 0, 0]\n\n\
         [[light]]\ncorner = [-2.0, 2.0, -2.0]\nedge_u = [4, 0, 0]\nedge_v = [0, 0, 4]\nemittance = [0, 5, 0]\n\n\
         [[light]]\ncorner = [1.2, -1.0, -0.3]\nedge_u = [0, 0, 0.6]\nedge_v = [0.6, 0, 0]\nemittance = [0, 0, 5]\n\n\
         [camera]\neye = [0, -5, 0]\nat = [0, 0, 0]\nfov = 60\n",
    );
    let scene = load_scene(toml.to_str().unwrap()).unwrap();
    let vis = ExactVisibility::build(&scene, None).unwrap();
    let (map, _) = common::dense(&scene, BasisPair::default(), &SolveOptions::default(), &vis);
    let img = render(&scene, &map, &scene.camera.unwrap(), 101, 101).unwrap();
    let at = |x: u32, y: u32| img.pixels[(y * 101 + x) as usize].0;
    assert_eq!(
        at(50, 50),
        [5.0, 0.0, 0.0],
        "the near red light hides the green one"
    );
    assert_eq!(at(50, 30), [0.0, 5.0, 0.0], "green around it");
    // The blue light faces away from the camera (+y): its back is black, not blue.
    // x = 1.5 at distance 4 through a 60° field of view.
    let blue_px = ((1.0 + 1.5 / (4.0 * 30f32.to_radians().tan())) * 50.5) as u32;
    assert_eq!(at(blue_px, 50), [0.0, 0.0, 0.0]);
}

#[test]
fn ply_export_carries_radiosity_and_colours() {
    use hofcr::display::{vertex_exposure, write_radiosity_ply};
    use hofcr::solution::VertexTable;
    let (scene, map) = furnace();
    let table = VertexTable::new(&scene);
    let irr = map.vertex_irradiance(&table);
    let rad: Vec<_> = table
        .rows()
        .iter()
        .zip(&irr)
        .map(|(r, e)| r.radiosity(*e))
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("f.ply");
    write_radiosity_ply(&path, &scene, &table, &irr, vertex_exposure(&rad)).unwrap();
    // Our own reader sees the geometry and the colours…
    let (mesh, _) = hofcr::mesh::read_ply(&path).unwrap();
    assert_eq!(mesh.triangle_count(), 192);
    assert_eq!(mesh.positions(), scene.models[0].mesh.positions());
    let c0 = mesh.vertex_reflectance().unwrap()[0];
    assert!(mesh.vertex_reflectance().unwrap().iter().all(|c| *c == c0));
    // …and the float radiosity is there for anyone who wants numbers.
    #[derive(serde::Deserialize)]
    struct V {
        rad_r: f32,
        rad_g: f32,
        rad_b: f32,
    }
    let mut r = serde_ply::PlyReader::from_reader(std::io::BufReader::new(
        std::fs::File::open(&path).unwrap(),
    ))
    .unwrap();
    let vs: Vec<V> = r.next_element().unwrap();
    assert_eq!(vs.len(), 98);
    assert!(vs.iter().all(|v| {
        [v.rad_r, v.rad_g, v.rad_b]
            .iter()
            .all(|b| (b - 2.0).abs() < 1e-3)
    }));
}

#[test]
fn glb_reads_back_with_the_same_vertex_colours() {
    use hofcr::display::write_glb;
    use hofcr::solution::VertexTable;
    let dir = tempfile::tempdir().unwrap();
    let scene = load_scene(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenes/small-room.toml"
    ))
    .unwrap();
    // Any per-row values will do: the test is about the file, not the solution.
    let table = VertexTable::new(&scene);
    let irr: Vec<hofcr::mesh::Rgb> = (0..table.len())
        .map(|i| hofcr::mesh::Rgb([0.01 * (i % 50) as f32, 0.5, 0.002 * (i % 300) as f32]))
        .collect();
    let path = dir.path().join("room.glb");
    write_glb(&path, &scene, &table, &irr, 0.8).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let gltf = gltf::Gltf::from_slice(&bytes).unwrap();
    let blob = gltf.blob.clone().unwrap();
    let mesh = gltf.meshes().next().unwrap();
    let prim = mesh.primitives().next().unwrap();
    let reader = prim.reader(|_| Some(&blob[..]));
    let positions: Vec<[f32; 3]> = reader.read_positions().unwrap().collect();
    let colours: Vec<[f32; 3]> = reader.read_colors(0).unwrap().into_rgb_f32().collect();
    let indices: Vec<u32> = reader.read_indices().unwrap().into_u32().collect();
    let n: usize = scene
        .instances
        .iter()
        .map(|i| scene.model_of(i).mesh.vertex_count())
        .sum();
    assert_eq!(positions.len(), n);
    assert_eq!(indices.len(), 3 * scene.triangle_count());
    // Vertex k of the first instance is row k of the first block.
    for k in 0..scene.models[0].mesh.vertex_count() {
        let row = &table.rows()[k];
        let want = row.radiosity(irr[k]).0.map(|c| (c * 0.8).clamp(0.0, 1.0));
        assert_eq!(colours[k], want, "vertex {k}");
        assert_eq!(positions[k], row.position.to_array());
    }
}
