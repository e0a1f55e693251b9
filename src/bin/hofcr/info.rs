//! `hofcr info`: describes a scene or a `.irrmap` vector irradiance map (and, once its issue
//! lands, a `.hfc` model file).

use crate::{Outcome, load_scene_reporting};
use std::time::Instant;

/// Runs `hofcr info TARGET`.
pub fn run(target: &str) -> hofcr::Result<Outcome> {
    let lower = target.to_ascii_lowercase();
    if lower.ends_with(".irrmap") {
        let file = hofcr::display::read_irrmap(std::path::Path::new(target))?;
        print!("{}", describe_irrmap(&file));
        return Ok(Outcome::Done);
    }
    if lower.ends_with(".hfc") {
        return Ok(Outcome::NotImplemented(
            "reading .hfc model files (issue on performance and scale)".into(),
        ));
    }
    let start = Instant::now();
    let scene = load_scene_reporting(target)?;
    let load = start.elapsed().as_secs_f64();
    print!("{}", describe(&scene, load));
    Ok(Outcome::Done)
}

/// The report printed by `hofcr info SCENE`.
pub fn describe(scene: &hofcr::mesh::Scene, load_seconds: f64) -> String {
    let b = scene.bounds();
    let p = scene.emitted_power();
    let (emitting_objects, emitting_tris) = scene.emitters();
    let fmt3 = |v: glam::Vec3| format!("({:.6}, {:.6}, {:.6})", v.x, v.y, v.z);
    let mut s = String::new();
    s += &format!("scene: {}\n", scene.name);
    s += &format!("triangles: {}\n", scene.triangle_count());
    s += &format!("vertices: {}\n", scene.vertex_count());
    s += &format!("objects: {}\n", scene.blocks.len());
    s += &format!("models: {}\n", scene.models.len());
    s += &format!("instances: {}\n", scene.instances.len());
    s += &format!("materials: {}\n", scene.material_count());
    s += &format!("emitters: {emitting_objects} objects, {emitting_tris} triangles\n");
    s += &format!(
        "emitted power: {:.6} W (r {:.6}, g {:.6}, b {:.6})\n",
        (p[0] + p[1] + p[2]) / 3.0,
        p[0],
        p[1],
        p[2]
    );
    s += &format!("bounding box: min {} max {}\n", fmt3(b.min), fmt3(b.max));
    s += &format!("surface area: {:.6} m2\n", scene.total_area());
    s += &format!(
        "degenerate triangles dropped: {}\n",
        scene.degenerate_dropped()
    );
    s += &format!("load time: {load_seconds:.3} s\n");
    s
}

/// The report printed by `hofcr info MAP.irrmap`.
pub fn describe_irrmap(file: &hofcr::display::IrrmapFile) -> String {
    let map = &file.map;
    let pair = map.pair();
    let faces: Vec<String> = (0..map.instance_count())
        .map(|i| map.face_count(i as u32).to_string())
        .collect();
    let max_depth = map.elements().iter().map(|e| e.depth).max().unwrap_or(0);
    let p = map.absorbed_power();
    let mut s = String::new();
    s += &format!("irradiance map: {}\n", file.path.display());
    s += &format!("format version: {}\n", file.version);
    s += &format!(
        "basis pair: {pair} (radiosity {}, irradiance {}, N_e = {})\n",
        pair.radiosity(),
        pair.irradiance(),
        map.irradiance_count()
    );
    s += &format!("scene: {}\n", file.scene_spec);
    s += &format!("geometry hash: {:016x}\n", file.geometry_hash);
    s += &format!("elements: {}\n", map.elements().len());
    s += &format!("leaf elements: {}\n", map.leaf_count());
    s += &format!("max depth: {max_depth}\n");
    s += &format!("instances: {}\n", map.instance_count());
    s += &format!("faces per instance: {}\n", faces.join(", "));
    s += &format!("leaf area: {:.6} m2\n", map.leaf_area());
    s += &format!(
        "absorbed power: {:.6} W (r {:.6}, g {:.6}, b {:.6})\n",
        (p[0] + p[1] + p[2]) / 3.0,
        p[0],
        p[1],
        p[2]
    );
    s += &format!("bytes: {}\n", file.bytes);
    s
}
