//! `hofcr bake`: solve a scene and write its outputs.

use crate::progress::{peak_heap_bytes, progress};
use crate::{BakeArgs, Outcome, load_scene_reporting};
use hofcr::bake::{BakeStats, GatherReport, VertexValues, solve_scene};
use hofcr::basis::BasisPair;
use hofcr::cluster::{ClusterWeights, PrebuiltHierarchy};
use hofcr::display::{
    GatherImage, Image, ImageGatherStats, automatic_camera, automatic_exposure, render,
    vertex_exposure, write_glb, write_image, write_radiosity_ply,
};
use hofcr::final_gather::{FinalGather, FinalGatherMode, GatherOptions, GatherStats};
use hofcr::mesh::{Camera, Rgb, Scene};
use hofcr::output::write_json;
use hofcr::reference::PointEstimate;
use hofcr::solution::{
    IrradianceMap, VertexTable, default_probes_out, probe_irradiance, read_probes, write_irrmap,
    write_probe_csv, write_vertex_csv,
};
use hofcr::solver::{SolveOptions, SolveStats, SolverKind};
use hofcr::visibility::ExactVisibility;
use std::time::Instant;

/// Which renderer draws image outputs (`--renderer`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Renderer {
    /// The per-pixel software rasteriser.
    Software,
    /// wgpu and WGSL (feature `gpu`).
    Gpu,
}

impl Renderer {
    /// The renderer of `--renderer NAME`, or the "not built" outcome for `gpu` in a build
    /// without the `gpu` feature.
    pub fn parse(name: &str) -> Result<Renderer, Outcome> {
        match name {
            "gpu" if cfg!(feature = "gpu") => Ok(Renderer::Gpu),
            "gpu" => Err(Outcome::NotImplemented(
                "--renderer gpu in this build: build with `cargo build --release --features gpu` \
                 (wgpu; no GPU needed, Mesa's lavapipe or llvmpipe do); --renderer software works"
                    .into(),
            )),
            _ => Ok(Renderer::Software),
        }
    }
}

/// Renders `map` on `scene` with `renderer`, printing the time (and the adapter).
pub fn render_with(
    renderer: Renderer,
    scene: &Scene,
    map: &IrradianceMap,
    camera: &Camera,
    size: [u32; 2],
) -> hofcr::Result<hofcr::display::Image> {
    let t = Instant::now();
    let image = match renderer {
        Renderer::Software => render(scene, map, camera, size[0], size[1])?,
        #[cfg(feature = "gpu")]
        Renderer::Gpu => {
            let gpu = hofcr::display::gpu::GpuRenderer::new()?;
            let (image, timings) = gpu.render(scene, map, camera, size[0], size[1])?;
            println!(
                "render (gpu: {}): {} pieces, upload built in {:.3} s, drawn and read back in {:.3} s",
                gpu.adapter(),
                timings.pieces,
                timings.prepare_seconds,
                timings.gpu_seconds
            );
            image
        }
        #[cfg(not(feature = "gpu"))]
        Renderer::Gpu => {
            return Err(hofcr::Error::Option(
                "--renderer gpu: this build has no GPU renderer (feature gpu)".into(),
            ));
        }
    };
    println!(
        "render: {}x{} in {:.3} s",
        size[0],
        size[1],
        t.elapsed().as_secs_f64()
    );
    Ok(image)
}

/// Runs `hofcr bake`.
pub fn run(args: &BakeArgs) -> hofcr::Result<Outcome> {
    let renderer = match Renderer::parse(&args.renderer) {
        Ok(r) => r,
        Err(outcome) => return Ok(outcome),
    };
    let options = args.solve_options()?;
    let gather = args.gather.options()?;
    if gather.mode != FinalGatherMode::Off
        && renderer == Renderer::Gpu
        && args.out.iter().any(|o| has_extension(o, &IMAGE_OUTPUTS))
    {
        return Err(hofcr::Error::setting(
            "renderer",
            "gpu draws the map; with --final-gather the images are gathered per pixel by the \
             software renderer (leave --renderer out)",
        ));
    }
    let weights = match &args.cluster_weights {
        Some(w) => w.parse::<ClusterWeights>()?,
        None => ClusterWeights::default(),
    };
    let pair = BasisPair::new(args.radiosity_basis, args.irradiance_basis)
        .map_err(|e| hofcr::Error::Option(e.to_string()))?;
    // The output extensions were checked by the caller (`BAKE_OUTPUTS`).
    let probes = match &args.probes {
        Some(p) => Some(read_probes(p)?),
        None => None,
    };
    let start = Instant::now();
    let loaded = load_scene_reporting(&args.scene)?;
    let scene = &loaded.scene;
    let load_seconds = start.elapsed().as_secs_f64();
    let (map, mut stats) = solve(scene, &loaded.prebuilt, pair, &options, &weights)?;
    let camera = camera_for(scene, args.camera);
    let table = VertexTable::new(scene);
    let gatherer = match gather.mode {
        FinalGatherMode::Off => None,
        _ => Some(FinalGather::new(scene, &map)?),
    };
    let mut gather_stats = None;
    let mut gathered_vertices = None;
    let vertex_outputs = args
        .out
        .iter()
        .any(|o| has_extension(o, &["csv", "ply", "glb"]));
    let vertex_values = match &gatherer {
        Some(fg) if vertex_outputs => {
            let bar = progress(table.len() as u64, "final gather");
            let (est, s) = fg.vertices(&table, &gather, &|k| bar.inc(k))?;
            bar.finish_and_clear();
            say_gather(&s, gather.mode, fg.emitter_triangles());
            gather_stats = Some(s);
            let v = VertexValues::gathered(&est);
            gathered_vertices = Some(est);
            v
        }
        Some(_) => {
            // No vertex output: the gather runs where the images need it.
            gather_stats = Some(GatherStats {
                mode: gather.mode.to_string(),
                ..GatherStats::default()
            });
            VertexValues::from_map(&map, &table)
        }
        None => VertexValues::from_map(&map, &table),
    };
    let shading = match &gatherer {
        None => Shading::Map(renderer),
        Some(fg) => Shading::Gathered {
            gather: fg,
            options: &gather,
            vertices: gathered_vertices.as_deref(),
        },
    };
    let image_stats = write_outputs(
        scene,
        &args.scene,
        &map,
        &table,
        &vertex_values,
        &args.out,
        &camera,
        [args.width, args.height],
        &shading,
    )?;
    if let (Some(path), Some(probes)) = (&args.probes, &probes) {
        let out = args
            .probes_out
            .clone()
            .unwrap_or_else(|| default_probes_out(path));
        match &gatherer {
            None => {
                // Nearest-point queries use the exact structure whatever the solve's
                // visibility.
                let nearest = ExactVisibility::build(scene, None)?;
                let values = probe_irradiance(&map, &nearest, probes);
                write_probe_csv(&out, probes, &values, None)?;
            }
            Some(fg) => {
                let (est, s) = fg.probes(probes, &gather, &|_| {})?;
                let v = VertexValues::gathered(&est);
                write_probe_csv(&out, probes, &v.irradiance, v.columns())?;
                if let Some(g) = &mut gather_stats {
                    g.seconds += s.seconds;
                }
            }
        }
    }
    stats.peak_heap_bytes = peak_heap_bytes();
    if let Some(path) = &args.stats {
        write_json(
            path,
            &BakeStats {
                solve: &stats,
                final_gather: gather_stats.as_ref().map(|v| GatherReport {
                    vertices: v,
                    image: image_stats.as_ref(),
                }),
            },
        )?;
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

/// How images are shaded: from the map by a renderer, or by the final gather.
pub enum Shading<'a> {
    /// b = e + ρ max(0, n·E(x)) per pixel from the map.
    Map(Renderer),
    /// Gathered per pixel, or per vertex on triangles finer than the image
    /// ([`GatherImage`]); `vertices` are the vertex table's gathered values when the bake
    /// computed them.
    Gathered {
        gather: &'a FinalGather<'a>,
        options: &'a GatherOptions,
        vertices: Option<&'a [PointEstimate]>,
    },
}

/// Draws the image of `shading`, printing the time (and the gather's summary).
pub fn shade_image(
    shading: &Shading,
    scene: &Scene,
    map: &IrradianceMap,
    table: &VertexTable,
    camera: &Camera,
    size: [u32; 2],
) -> hofcr::Result<(Image, Option<ImageGatherStats>)> {
    match shading {
        Shading::Map(renderer) => Ok((render_with(*renderer, scene, map, camera, size)?, None)),
        Shading::Gathered {
            gather,
            options,
            vertices,
        } => {
            let plan = GatherImage::new(scene, table, camera, size[0], size[1])?;
            let bar = progress(
                plan.points_to_gather(vertices.is_some()),
                "final gather (image)",
            );
            let (image, s) = plan.shade(gather, table, *vertices, options, &|k| bar.inc(k))?;
            bar.finish_and_clear();
            println!(
                "render: {}x{} gathered in {:.3} s: {} pixels at their own point ({}), {} from \
                 {} gathered vertices, {} shadow rays, {} indirect rays, stated error {:.2}% mean",
                size[0],
                size[1],
                s.seconds,
                s.pixels_gathered,
                indirect_source(options.mode, s.records),
                s.pixels_from_vertices,
                s.vertices_gathered,
                s.shadow_rays,
                s.gather_rays,
                100.0 * s.mean_relative_std_error
            );
            Ok((image, Some(s)))
        }
    }
}

/// The image outputs' extensions.
const IMAGE_OUTPUTS: [&str; 3] = ["png", "exr", "hdr"];

/// True when `path` ends in one of `extensions` (any case).
fn has_extension(path: &std::path::Path, extensions: &[&str]) -> bool {
    path.extension()
        .is_some_and(|e| extensions.iter().any(|x| e.eq_ignore_ascii_case(x)))
}

/// Prints the final gather's summary line.
fn say_gather(s: &GatherStats, mode: FinalGatherMode, emitters: usize) {
    println!(
        "final gather ({}): {} points ({}) in {:.3} s, {} shadow rays ({} emitting triangles), \
         {} indirect rays, stated error {:.2}% mean, {:.2}% max, {} points at a ray cap",
        s.mode,
        s.points,
        indirect_source(mode, s.records),
        s.seconds,
        s.shadow_rays,
        emitters,
        s.gather_rays,
        100.0 * s.mean_relative_std_error,
        100.0 * s.max_relative_std_error,
        s.points_at_cap
    );
}

/// Where the gathered points' indirect light came from, in words.
fn indirect_source(mode: FinalGatherMode, records: u64) -> String {
    match mode {
        FinalGatherMode::Full => format!("{records} gathered the indirect light"),
        _ => "the indirect part from the map".into(),
    }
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

/// Prepares the scene (cluster hierarchies and visibility) and runs `options.solver` with a
/// progress bar and a log line per iteration (for gathering, a sweep; its "unshot power" is
/// the sweep's change Σ A |B′ − B|).
fn solve(
    scene: &Scene,
    prebuilt: &[Option<PrebuiltHierarchy>],
    pair: BasisPair,
    options: &SolveOptions,
    weights: &ClusterWeights,
) -> hofcr::Result<(IrradianceMap, SolveStats)> {
    let bar = progress(scene.triangle_count() as u64, "clusters");
    let mut bar_iterations = None;
    let mut on_iteration = |r: &hofcr::solver::IterationReport| {
        let spinner = bar_iterations.get_or_insert_with(|| {
            bar.finish_and_clear();
            progress(
                u64::from(
                    options
                        .max_iterations
                        .unwrap_or(hofcr::solver::DEFAULT_MAX_ITERATIONS),
                ),
                "iterations",
            )
        });
        spinner.suspend(|| {
            println!(
                "iteration {:>3}: unshot power {:.4e} W, residual {:.2e}, {} elements, \
                     {} leaves, {} links, {} rays, {:.3} s",
                r.iteration,
                r.unshot_power,
                r.residual,
                r.elements,
                r.leaves,
                r.links,
                r.rays,
                r.seconds
            )
        });
        spinner.inc(1);
    };
    let (map, stats) = solve_scene(
        scene,
        prebuilt,
        pair,
        options,
        weights,
        &mut |d, _| bar.set_position(d as u64),
        &mut on_iteration,
    )?;
    bar.finish_and_clear();
    if let Some(s) = bar_iterations {
        s.finish_and_clear();
    }
    if options.solver != SolverKind::Dense {
        println!(
            "preprocess: {} clusters and {} visibility in {:.3} s",
            stats.clusters, options.visibility, stats.preprocess_seconds
        );
    }
    if options.solver == SolverKind::Gather {
        println!(
            "gather: {} links stored, {} link bytes",
            stats.links_stored, stats.link_bytes
        );
    }
    if stats.element_budget_reached {
        eprintln!(
            "warning: --max-elements {} stopped refinement; the solution is coarser than \
             --link-error asks",
            options.max_elements.unwrap_or(0)
        );
    }
    Ok((map, stats))
}

/// Writes every output of `outs` by extension: per-vertex CSV, `.irrmap`, `.ply`/`.glb` with
/// vertex colours (all three from `values`), and images shaded by `shading` (drawn once for
/// all image outputs) with `camera` at `size` pixels. Returns the image's gather, if any.
#[allow(clippy::too_many_arguments)]
pub fn write_outputs(
    scene: &Scene,
    scene_spec: &str,
    map: &IrradianceMap,
    table: &VertexTable,
    values: &VertexValues,
    outs: &[std::path::PathBuf],
    camera: &Camera,
    size: [u32; 2],
    shading: &Shading,
) -> hofcr::Result<Option<ImageGatherStats>> {
    let irr = &values.irradiance;
    let mut image = None;
    let mut image_stats = None;
    for o in outs {
        let ext = o
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        if ext == "csv" {
            write_vertex_csv(o, table, irr, values.columns())?;
            continue;
        }
        if ext == "irrmap" {
            write_irrmap(o, map, scene, scene_spec)?;
            continue;
        }
        if ext == "ply" || ext == "glb" {
            let rad: Vec<Rgb> = table
                .rows()
                .iter()
                .zip(irr)
                .map(|(r, e)| r.radiosity(*e))
                .collect();
            let exposure = vertex_exposure(&rad);
            if ext == "ply" {
                write_radiosity_ply(o, scene, table, irr, exposure)?;
            } else {
                write_glb(o, scene, table, irr, exposure)?;
            }
            continue;
        }
        if image.is_none() {
            let (img, s) = shade_image(shading, scene, map, table, camera, size)?;
            image = Some(img);
            image_stats = s;
        }
        if let Some(img) = &image {
            write_image(o, img, automatic_exposure(img))?;
        }
    }
    Ok(image_stats)
}
