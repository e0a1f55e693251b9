//! `hofcr`: the command-line tool (`docs/CLI.md`).

mod bake_cmd;
mod chart;
mod cluster_cmd;
mod demo_cmd;
mod info;
mod progress;
mod reference_cmd;
mod render_cmd;

use clap::{Args, Parser, Subcommand};
use hofcr::basis::{BasisKind, HalfSpaceRule};
use hofcr::final_gather::{FinalGatherMode, GatherOptions};
use hofcr::solver::{
    ClusterNormal, Directional, EmitterEstimate, EmitterVariation, HarmonicPush, LinkCubature,
    LinkRadiosity, NodePlane, SelfTransfer, SolveOptions, SolverKind, UnfilledNear, VisibilityKind,
};
use std::path::PathBuf;
use std::process::ExitCode;

#[global_allocator]
static ALLOCATOR: hofcr::heap::CountingAllocator = hofcr::heap::CountingAllocator;

/// Hierarchical higher-order face cluster radiosity.
#[derive(Parser)]
#[command(name = "hofcr", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The main job: bake the built-in sculpture scene, write an image, print timings.
    Demo {
        /// Folder for the outputs.
        #[arg(long, default_value = "out")]
        out: PathBuf,
    },
    /// Solve a scene and write its outputs (by extension: .csv .ply .glb .png .exr .hdr .irrmap).
    Bake(Box<BakeArgs>),
    /// Build the face cluster hierarchy of every model of a mesh or scene.
    Cluster(ClusterArgs),
    /// The Monte Carlo yardstick: per-vertex (and per-probe) irradiance with exact visibility.
    Reference(ReferenceArgs),
    /// Re-render a vector irradiance map against its scene.
    Render(RenderArgs),
    /// The speed/accuracy charts and tables (PNG, SVG, CSV, Markdown).
    Chart(Box<chart::ChartArgs>),
    /// Describe a scene, a .hfc model file or a .irrmap vector irradiance map.
    Info {
        /// MODEL.hfc, SCENE (path or builtin:NAME[:TRIANGLES]) or MAP.irrmap.
        target: String,
    },
}

fn parse_switch<T>(s: &str) -> Result<T, String>
where
    T: std::str::FromStr,
    T::Err: std::fmt::Display,
{
    s.parse().map_err(|e: T::Err| e.to_string())
}

/// The library's solve defaults, which the flags of `bake` take.
const DEFAULTS: SolveOptions = SolveOptions::DEFAULT;

/// The options of `bake` (the command-line contract of `docs/CLI.md`).
#[derive(Args, Debug)]
pub struct BakeArgs {
    /// SCENE: a path (.obj, .ply, .toml, .gltf, .glb, .hfc) or builtin:NAME[:TRIANGLES].
    pub scene: String,
    /// Radiosity basis.
    #[arg(long, default_value = "constant", value_parser = parse_switch::<BasisKind>)]
    pub radiosity_basis: BasisKind,
    /// Irradiance basis.
    #[arg(long, default_value = "linear", value_parser = parse_switch::<BasisKind>)]
    pub irradiance_basis: BasisKind,
    /// Solver: shoot, gather or dense.
    #[arg(long, default_value_t = DEFAULTS.solver, value_parser = parse_switch::<SolverKind>)]
    pub solver: SolverKind,
    /// Link error threshold, relative to the largest emitted power of an object.
    #[arg(long, allow_negative_numbers = true, default_value_t = DEFAULTS.link_error)]
    pub link_error: f64,
    /// Convergence tolerance, relative to the largest emittance.
    #[arg(long, allow_negative_numbers = true, default_value_t = DEFAULTS.tolerance)]
    pub tolerance: f64,
    /// Iteration cap.
    #[arg(long)]
    pub max_iterations: Option<u32>,
    /// Visibility: exact (a BVH of the triangles) or multires (through the cluster
    /// hierarchy, the report's).
    #[arg(long, default_value_t = DEFAULTS.visibility, value_parser = parse_switch::<VisibilityKind>)]
    pub visibility: VisibilityKind,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Minimum element area, as a fraction of the scene's total area.
    #[arg(long, allow_negative_numbers = true, default_value_t = DEFAULTS.min_area)]
    pub min_area: f64,
    /// Maximum sub-face subdivision depth below a leaf triangle.
    #[arg(long, default_value_t = DEFAULTS.max_depth)]
    pub max_depth: u32,
    /// Element budget.
    #[arg(long)]
    pub max_elements: Option<u64>,
    /// Visibility stop rule factor κ.
    #[arg(long, allow_negative_numbers = true, default_value_t = DEFAULTS.kappa)]
    pub kappa: f64,
    /// Cluster cost weights P,O,S (planarity, orientation, shape).
    #[arg(long)]
    pub cluster_weights: Option<String>,
    /// Renderer for image outputs: software or gpu.
    #[arg(long, default_value = "software", value_parser = ["software", "gpu"])]
    pub renderer: String,
    /// Camera EYE_X,EYE_Y,EYE_Z,AT_X,AT_Y,AT_Z,FOV_DEG.
    #[arg(long, value_parser = parse_camera, allow_hyphen_values = true)]
    pub camera: Option<[f32; 7]>,
    /// Image width in pixels.
    #[arg(long, default_value_t = 1280, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub width: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 720, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub height: u32,
    /// Emitter projected-area estimate: energy or mean (the report's).
    #[arg(long, default_value_t = DEFAULTS.emitter_estimate, value_parser = parse_switch::<EmitterEstimate>)]
    pub emitter_estimate: EmitterEstimate,
    /// Cluster normal: sum (Σ A n) or unit (the report's).
    #[arg(long, default_value_t = DEFAULTS.cluster_normal, value_parser = parse_switch::<ClusterNormal>)]
    pub cluster_normal: ClusterNormal,
    /// Self-transfer factor: rays (estimated between the cluster's own faces), midpoint (of
    /// the bounds) or upper (the report's).
    #[arg(long, default_value_t = DEFAULTS.self_transfer, value_parser = parse_switch::<SelfTransfer>)]
    pub self_transfer: SelfTransfer,
    /// Half-space rule on push: on or off.
    #[arg(long, default_value_t = DEFAULTS.half_space_push, value_parser = parse_switch::<HalfSpaceRule>)]
    pub half_space_push: HalfSpaceRule,
    /// Directional irradiance of curved elements: vector (the report's), fluence,
    /// harmonics or hybrid.
    #[arg(long, default_value_t = DEFAULTS.directional, value_parser = parse_switch::<Directional>)]
    pub directional: Directional,
    /// Whether the oracle bounds the radiosity an emitter's mean hides: on or off (the
    /// report's).
    #[arg(long, default_value_t = DEFAULTS.emitter_variation, value_parser = parse_switch::<EmitterVariation>)]
    pub emitter_variation: EmitterVariation,
    /// A near link from a planar cluster that does not fill its rectangle (nodes off its
    /// faces): refine (its emitter, while it can be) or accept (judged by its node bounds, the
    /// report's).
    #[arg(long, default_value_t = DEFAULTS.unfilled_near, value_parser = parse_switch::<UnfilledNear>)]
    pub unfilled_near: UnfilledNear,
    /// Where a concave cluster's cubature nodes lie: outline (on the plane of its outline,
    /// estimated from its faces' curvature, when it emits and when it receives), emitter
    /// (there when it emits only) or box (its box's mid-rectangle, the report's; convex
    /// clusters keep it either way).
    #[arg(long, default_value_t = DEFAULTS.node_plane, value_parser = parse_switch::<NodePlane>)]
    pub node_plane: NodePlane,
    /// How a curved parent's harmonics reach its children: power (the push matrix, then a
    /// uniform irradiance that keeps the power its faces take) or basis (the push matrix
    /// alone).
    #[arg(long, default_value_t = DEFAULTS.harmonic_push, value_parser = parse_switch::<HarmonicPush>)]
    pub harmonic_push: HarmonicPush,
    /// Which radiosity a link reads from an emitter with children: leaves (the finest under
    /// the coupling's nodes) or element (the report's).
    #[arg(long, default_value_t = DEFAULTS.link_radiosity, value_parser = parse_switch::<LinkRadiosity>)]
    pub link_radiosity: LinkRadiosity,
    /// Cubature points per axis of a link: equal (one rule for both sides, the report's) or
    /// receiver (one more on a planar receiver, whose nodes sample its shadows).
    #[arg(long, default_value_t = DEFAULTS.link_cubature, value_parser = parse_switch::<LinkCubature>)]
    pub link_cubature: LinkCubature,
    /// Set the error-decomposition switches above and the visibility to the report's
    /// choices.
    #[arg(long)]
    pub paper_literal: bool,
    /// The final gather.
    #[command(flatten)]
    pub gather: GatherArgs,
    /// Output files (by extension); repeatable.
    #[arg(long, required = true)]
    pub out: Vec<PathBuf>,
    /// Statistics JSON file.
    #[arg(long)]
    pub stats: Option<PathBuf>,
    /// Probe points CSV (x,y,z,nx,ny,nz).
    #[arg(long)]
    pub probes: Option<PathBuf>,
    /// Where the probe results go (default: PROBES with .out.csv).
    #[arg(long)]
    pub probes_out: Option<PathBuf>,
}

impl BakeArgs {
    /// The solve options these arguments describe, validated.
    pub fn solve_options(&self) -> hofcr::Result<SolveOptions> {
        let mut o = SolveOptions {
            solver: self.solver,
            link_error: self.link_error,
            tolerance: self.tolerance,
            max_iterations: self.max_iterations,
            visibility: self.visibility,
            threads: self.threads,
            min_area: self.min_area,
            max_depth: self.max_depth,
            max_elements: self.max_elements,
            kappa: self.kappa,
            emitter_estimate: self.emitter_estimate,
            cluster_normal: self.cluster_normal,
            self_transfer: self.self_transfer,
            half_space_push: self.half_space_push,
            directional: self.directional,
            emitter_variation: self.emitter_variation,
            unfilled_near: self.unfilled_near,
            node_plane: self.node_plane,
            harmonic_push: self.harmonic_push,
            link_radiosity: self.link_radiosity,
            link_cubature: self.link_cubature,
            // A `.irrmap` keeps it too, so that a later gather can read it.
            direct_part: self.gather.final_gather == FinalGatherMode::Direct
                || self.out.iter().any(|o| {
                    o.extension()
                        .is_some_and(|e| e.eq_ignore_ascii_case("irrmap"))
                }),
        };
        if self.paper_literal {
            o = o.paper_literal();
        }
        o.validate()?;
        Ok(o)
    }
}

/// The final gather's options, for `bake` and `render`.
#[derive(Args, Debug)]
pub struct GatherArgs {
    /// Final gather at the output points: off, direct or full (the direct light exactly
    /// and one bounce gathered from the map).
    #[arg(long, default_value = "off", value_parser = parse_switch::<FinalGatherMode>)]
    pub final_gather: FinalGatherMode,
    /// The final gather's target relative standard error per point.
    #[arg(long, allow_negative_numbers = true, default_value_t = GatherOptions::DEFAULT.target_error)]
    pub gather_error: f64,
    /// Bounces the final gather traces before it reads the map (full).
    #[arg(long, default_value_t = GatherOptions::DEFAULT.bounces)]
    pub gather_bounces: u32,
    /// The final gather's irradiance cache accuracy a (full; 0: every point gathers).
    #[arg(long, allow_negative_numbers = true, default_value_t = GatherOptions::DEFAULT.cache)]
    pub gather_cache: f64,
}

impl GatherArgs {
    /// The final gather's options, validated (the mode off when no gather runs).
    pub fn options(&self) -> hofcr::Result<GatherOptions> {
        let g = GatherOptions {
            mode: self.final_gather,
            target_error: self.gather_error,
            bounces: self.gather_bounces,
            cache: self.gather_cache,
            ..GatherOptions::DEFAULT
        };
        g.check()?;
        Ok(g)
    }
}

/// The options of `cluster`.
#[derive(Args, Debug)]
pub struct ClusterArgs {
    /// MESH: a mesh file or any SCENE.
    pub mesh: String,
    /// The .hfc model file to write (MESH must then be one model: a .ply, an .obj with one
    /// object, or a .hfc).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Statistics JSON file.
    #[arg(long)]
    pub stats: Option<PathBuf>,
    /// Cluster cost weights P,O,S.
    #[arg(long)]
    pub cluster_weights: Option<String>,
}

/// The options of `reference`.
#[derive(Args, Debug)]
pub struct ReferenceArgs {
    /// SCENE.
    pub scene: String,
    /// Paths per vertex (and per probe).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub samples: u64,
    /// The run seed (default: the fixed one every reference uses); another seed gives an
    /// independent run, which is how two references measure each other.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output CSV.
    #[arg(long)]
    pub out: PathBuf,
    /// Probe points CSV.
    #[arg(long)]
    pub probes: Option<PathBuf>,
    /// Where the probe results go.
    #[arg(long)]
    pub probes_out: Option<PathBuf>,
    /// Worker threads.
    #[arg(long)]
    pub threads: Option<usize>,
}

/// The options of `render`.
#[derive(Args, Debug)]
pub struct RenderArgs {
    /// MAP.irrmap.
    pub map: PathBuf,
    /// The scene the map was baked from.
    #[arg(long)]
    pub scene: String,
    /// Output image (.png, .exr, .hdr).
    #[arg(long)]
    pub out: PathBuf,
    /// Camera EYE_X,EYE_Y,EYE_Z,AT_X,AT_Y,AT_Z,FOV_DEG.
    #[arg(long, value_parser = parse_camera, allow_hyphen_values = true)]
    pub camera: Option<[f32; 7]>,
    /// Renderer: software or gpu.
    #[arg(long, default_value = "software", value_parser = ["software", "gpu"])]
    pub renderer: String,
    /// Image width.
    #[arg(long, default_value_t = 1280, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub width: u32,
    /// Image height.
    #[arg(long, default_value_t = 720, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub height: u32,
    /// The final gather (per pixel, or per vertex on triangles finer than the image).
    #[command(flatten)]
    pub gather: GatherArgs,
}

fn parse_camera(s: &str) -> Result<[f32; 7], String> {
    let v: Vec<f32> = s
        .split(',')
        .map(|t| {
            t.trim()
                .parse::<f32>()
                .map_err(|_| format!("'{t}' is not a number"))
        })
        .collect::<Result<_, _>>()?;
    let arr: [f32; 7] = v.try_into().map_err(|v: Vec<f32>| {
        format!(
            "expected 7 numbers EYE_X,EYE_Y,EYE_Z,AT_X,AT_Y,AT_Z,FOV_DEG, got {}",
            v.len()
        )
    })?;
    if arr.iter().any(|x| !x.is_finite()) || !(arr[6] > 0.0 && arr[6] < 180.0) {
        return Err("camera values must be finite and the field of view in (0, 180)".into());
    }
    Ok(arr)
}

/// What a subcommand run ended with.
pub enum Outcome {
    /// Success.
    Done,
    /// The machinery is not built yet: exit status 2.
    NotImplemented(String),
}

/// The extensions `bake --out` accepts.
const BAKE_OUTPUTS: [&str; 7] = ["csv", "ply", "glb", "png", "exr", "hdr", "irrmap"];

/// Loads a scene (with the hierarchies its `.hfc` models bring) and prints its warnings to
/// stderr.
pub fn load_scene_reporting(spec: &str) -> hofcr::Result<hofcr::model::LoadedScene> {
    let loaded = hofcr::model::load_scene(spec)?;
    for w in &loaded.scene.warnings {
        eprintln!("warning: {w}");
    }
    Ok(loaded)
}

fn check_out_extensions(outs: &[PathBuf], allowed: &[&str]) -> hofcr::Result<()> {
    for o in outs {
        let ext = o
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        if !allowed.contains(&ext.as_str()) {
            return Err(hofcr::Error::Option(format!(
                "{}: unknown output type (expected one of .{})",
                o.display(),
                allowed.join(", .")
            )));
        }
    }
    Ok(())
}

fn set_threads(threads: Option<usize>) -> hofcr::Result<()> {
    if let Some(n) = threads {
        if n == 0 {
            return Err(hofcr::Error::Option("--threads must be at least 1".into()));
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .map_err(|e| hofcr::Error::Option(format!("--threads: {e}")))?;
    }
    Ok(())
}

fn run(cli: Cli) -> hofcr::Result<Outcome> {
    match cli.command {
        Command::Demo { out } => demo_cmd::run(&out),
        Command::Bake(args) => {
            args.solve_options()?;
            check_out_extensions(&args.out, &BAKE_OUTPUTS)?;
            set_threads(args.threads)?;
            bake_cmd::run(&args)
        }
        Command::Cluster(args) => {
            if let Some(o) = &args.out {
                check_out_extensions(std::slice::from_ref(o), &["hfc"])?;
            }
            cluster_cmd::run(&args)
        }
        Command::Reference(args) => {
            check_out_extensions(std::slice::from_ref(&args.out), &["csv"])?;
            set_threads(args.threads)?;
            reference_cmd::run(&args)
        }
        Command::Render(args) => {
            check_out_extensions(std::slice::from_ref(&args.out), &["png", "exr", "hdr"])?;
            render_cmd::run(&args)
        }
        Command::Chart(args) => {
            set_threads(args.threads)?;
            chart::run(&args)
        }
        Command::Info { target } => info::run(&target),
    }
}

fn main() -> ExitCode {
    // Rust ignores SIGPIPE, so printing into a closed pipe (`hofcr info … | head`) would
    // panic; the default action ends the process quietly, as command-line tools do.
    #[cfg(unix)]
    // SAFETY: called first thing in main, before any thread exists; SIG_DFL is a valid
    // disposition for SIGPIPE.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    // Ctrl-C (or SIGTERM, SIGHUP) while an output is being written removes its temporary
    // file before the process ends (`docs/CLI.md`: nothing half-written is left behind).
    hofcr::output::remove_temporaries_on_interrupt();
    let cli = Cli::parse();
    match run(cli) {
        Ok(Outcome::Done) => ExitCode::SUCCESS,
        Ok(Outcome::NotImplemented(what)) => {
            eprintln!("not implemented yet: {what}");
            ExitCode::from(2)
        }
        Err(e) => {
            eprintln!("error: {}", e.flag_message());
            ExitCode::FAILURE
        }
    }
}
