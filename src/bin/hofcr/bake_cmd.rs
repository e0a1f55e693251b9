//! `hofcr bake`: solve a scene and write its outputs.

use crate::progress::peak_heap_bytes;
use crate::{BakeArgs, Outcome, load_scene_reporting};
use hofcr::basis::BasisPair;
use hofcr::display::{
    VertexTable, default_probes_out, read_probes, write_probe_csv, write_vertex_csv,
};
use hofcr::mesh::Rgb;
use hofcr::output::write_json;
use hofcr::solver::{SolverKind, VisibilityKind, solve_dense};
use hofcr::visibility::{ExactVisibility, MultiresVisibility, RayCounters};
use std::time::Instant;

/// The output types `bake` writes today; the others come with the irradiance-map issue.
const WRITTEN_NOW: [&str; 1] = ["csv"];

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
                "writing .{ext} from bake (issue on the vector irradiance map); .csv works"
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
    for o in &args.out {
        write_vertex_csv(o, &table, &irr, None)?;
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
