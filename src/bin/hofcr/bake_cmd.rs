//! `hofcr bake`: solve a scene and write its outputs.

use crate::progress::peak_heap_bytes;
use crate::{BakeArgs, Outcome, load_scene_reporting};
use hofcr::basis::BasisPair;
use hofcr::display::{
    VertexTable, automatic_camera, automatic_exposure, default_probes_out, read_probes, render,
    vertex_exposure, write_glb, write_image, write_probe_csv, write_radiosity_ply,
    write_vertex_csv,
};
use hofcr::mesh::{Camera, Rgb, Scene};
use hofcr::output::write_json;
use hofcr::solver::{SolverKind, VisibilityKind, solve_dense};
use hofcr::visibility::{ExactVisibility, MultiresVisibility, RayCounters};
use std::time::Instant;

/// The output types `bake` writes today; the others come with the irradiance-map issue.
const WRITTEN_NOW: [&str; 5] = ["csv", "ply", "glb", "png", "hdr"];

/// Runs `hofcr bake`.
pub fn run(args: &BakeArgs) -> hofcr::Result<Outcome> {
    let options = args.solve_options()?;
    let weights = match &args.cluster_weights {
        Some(w) => w.parse::<hofcr::cluster::ClusterWeights>()?,
        None => hofcr::cluster::ClusterWeights::default(),
    };
    let pair = BasisPair::new(args.radiosity_basis, args.irradiance_basis)
        .map_err(|e| hofcr::Error::Option(e.to_string()))?;
    for o in &args.out {
        let ext = o
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        if !WRITTEN_NOW.contains(&ext.as_str()) {
            return Ok(Outcome::NotImplemented(format!(
                "writing .{ext} from bake (issue on the vector irradiance map); .csv, .ply, .glb, .png and .hdr work"
            )));
        }
    }
    let probes = match &args.probes {
        Some(p) => Some(read_probes(p)?),
        None => None,
    };
    let start = Instant::now();
    let scene = load_scene_reporting(&args.scene)?;
    let load_seconds = start.elapsed().as_secs_f64();
    if options.solver != SolverKind::Dense {
        return Ok(Outcome::NotImplemented(format!(
            "bake with --solver {} (issues on hierarchical radiosity and on gathering); \
             --solver dense works",
            options.solver
        )));
    }
    let t = Instant::now();
    // Nearest-point queries for the probes use the exact structure in either mode.
    let vis = ExactVisibility::build(&scene, None)?;
    let (map, mut stats) = if options.visibility == VisibilityKind::Multires {
        // The dense solver's exclusions use keys = mesh face index: `None` face keys.
        let (hierarchies, _) = hofcr::cluster::build_scene(&scene, &weights, &mut |_, _| {})?;
        let multires = MultiresVisibility::new(&scene, hierarchies, None, options.kappa as f32)?;
        let build_seconds = t.elapsed().as_secs_f64();
        let (map, mut stats) = solve_dense(&scene, pair, &options, &multires)?;
        stats.preprocess_seconds += build_seconds;
        stats.model_bytes += multires.bytes() as u64;
        (map, stats)
    } else {
        let bvh_seconds = t.elapsed().as_secs_f64();
        let (map, mut stats) = solve_dense(&scene, pair, &options, &vis)?;
        stats.preprocess_seconds += bvh_seconds;
        stats.model_bytes += vis.bytes() as u64;
        (map, stats)
    };

    let table = VertexTable::new(&scene);
    let irr = map.vertex_irradiance(&table);
    let mut image = None;
    for o in &args.out {
        let ext = o
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        if ext == "csv" {
            write_vertex_csv(o, &table, &irr, None)?;
            continue;
        }
        if ext == "ply" || ext == "glb" {
            let rad: Vec<Rgb> = table
                .rows()
                .iter()
                .zip(&irr)
                .map(|(r, e)| r.radiosity(*e))
                .collect();
            let exposure = vertex_exposure(&rad);
            if ext == "ply" {
                write_radiosity_ply(o, &scene, &table, &irr, exposure)?;
            } else {
                write_glb(o, &scene, &table, &irr, exposure)?;
            }
            continue;
        }
        if image.is_none() {
            let camera = camera_for(&scene, args.camera);
            let t = Instant::now();
            let img = render(&scene, &map, &camera, args.width, args.height)?;
            println!(
                "render: {}x{} in {:.3} s",
                args.width,
                args.height,
                t.elapsed().as_secs_f64()
            );
            image = Some(img);
        }
        if let Some(img) = &image {
            write_image(o, img, automatic_exposure(img))?;
        }
    }
    if let (Some(path), Some(probes)) = (&args.probes, &probes) {
        let mut counters = RayCounters::default();
        let values: Vec<Rgb> = probes
            .iter()
            .map(|p| match vis.nearest_point(p.position, &mut counters) {
                Some(n) => map.irradiance(n.instance, n.face, n.point.as_dvec3(), p.normal),
                None => Rgb::ZERO,
            })
            .collect();
        let out = args
            .probes_out
            .clone()
            .unwrap_or_else(|| default_probes_out(path));
        write_probe_csv(&out, probes, &values, None)?;
    }
    stats.peak_heap_bytes = peak_heap_bytes();
    if let Some(path) = &args.stats {
        write_json(path, &stats)?;
    }
    println!(
        "bake: {} ({}), {} triangles, {} leaf elements, {} links, {} rays",
        args.scene, pair, stats.triangles, stats.leaf_elements, stats.links, stats.rays
    );
    println!(
        "load {load_seconds:.3} s, preprocess {:.3} s, solve {:.3} s ({} iterations, residual {:.2e}, {})",
        stats.preprocess_seconds,
        stats.solve_seconds,
        stats.iterations,
        stats.residual,
        if stats.converged {
            "converged"
        } else {
            "NOT converged"
        }
    );
    Ok(Outcome::Done)
}

/// The camera of `--camera`, else the scene's, else an automatic framing.
pub fn camera_for(scene: &Scene, given: Option<[f32; 7]>) -> Camera {
    match given {
        Some(c) => Camera {
            eye: glam::Vec3::new(c[0], c[1], c[2]),
            at: glam::Vec3::new(c[3], c[4], c[5]),
            up: scene.camera.map(|c| c.up).unwrap_or(glam::Vec3::Z),
            fov_deg: c[6],
        },
        None => scene.camera.unwrap_or_else(|| automatic_camera(scene)),
    }
}
