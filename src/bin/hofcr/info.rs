//! `hofcr info`: describes a scene, a `.irrmap` vector irradiance map or a `.hfc` model
//! file.

use crate::{Outcome, load_scene_reporting};
use std::time::Instant;

/// Runs `hofcr info TARGET`.
pub fn run(target: &str) -> hofcr::Result<Outcome> {
    let lower = target.to_ascii_lowercase();
    if lower.ends_with(".irrmap") {
        let file = hofcr::solution::read_irrmap(std::path::Path::new(target))?;
        print!("{}", describe_irrmap(&file));
        return Ok(Outcome::Done);
    }
    if lower.ends_with(".hfc") {
        let start = Instant::now();
        let file = hofcr::model::read_hfc(std::path::Path::new(target))?;
        let open = start.elapsed().as_secs_f64();
        print!("{}", describe_hfc(&file, open));
        return Ok(Outcome::Done);
    }
    let start = Instant::now();
    let loaded = load_scene_reporting(target)?;
    let load = start.elapsed().as_secs_f64();
    print!("{}", describe(&loaded.scene, load));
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
pub fn describe_irrmap(file: &hofcr::solution::IrrmapFile) -> String {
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
    let curved = map.elements().iter().filter(|e| e.has_harmonics()).count();
    s += &format!("leaves with harmonics: {curved}\n");
    s += &format!(
        "direct part: {}\n",
        if map.has_direct_part() {
            "kept (--final-gather direct can read it)"
        } else {
            "none"
        }
    );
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

/// The report printed by `hofcr info MODEL.hfc`: the file's version, counts, sections and
/// bytes, and the hierarchy's statistics (the keys of `hofcr cluster`).
pub fn describe_hfc(file: &hofcr::model::HfcFile, open_seconds: f64) -> String {
    let mesh = &file.model.mesh;
    let w = &file.weights;
    let mut s = String::new();
    s += &format!("model file: {}\n", file.path.display());
    s += &format!("format version: {}\n", file.version);
    s += &format!("source: {}\n", file.source);
    s += &format!("triangles: {}\n", mesh.triangle_count());
    s += &format!("vertices: {}\n", mesh.vertex_count());
    s += &format!(
        "source vertices: {} ({} unused)\n",
        file.source_vertex_count,
        file.unused.len()
    );
    s += &format!("materials: {}\n", mesh.materials().len());
    s += &format!(
        "vertex colours: {}\n",
        if mesh.vertex_reflectance().is_some() {
            "yes"
        } else {
            "no"
        }
    );
    s += &format!(
        "degenerate triangles dropped: {}\n",
        mesh.degenerate_dropped()
    );
    s += &format!(
        "cluster weights: {},{},{}\n",
        w.planarity, w.orientation, w.shape
    );
    let h = &file.hierarchy;
    let bytes = h.model_bytes();
    s += &format!("clusters: {}\n", h.len());
    s += &format!("internal clusters: {}\n", h.internal_count());
    s += &format!("depth: {}\n", h.depth());
    s += &format!("model_bytes: {bytes}\n");
    s += &format!(
        "bytes_per_triangle: {:.1}\n",
        bytes as f64 / h.triangle_count().max(1) as f64
    );

    s += &format!("bytes: {}\n", file.bytes);
    for sec in &file.sections {
        s += &format!(
            "section {}: {} bytes at offset {}\n",
            sec.name, sec.bytes, sec.offset
        );
    }
    s += &format!("open time: {open_seconds:.3} s\n");
    s
}
