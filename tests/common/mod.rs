//! Helpers shared by the integration test binaries (each declares `mod common;`): running
//! the binary, test files and data, solves through `PreparedScene::run` with short call
//! sites ([`solve`], [`shoot`], [`gather`], [`dense`]), and the error measures several
//! modules use (furnace, radiosity and Monte Carlo reference errors). Generated meshes are
//! in [`meshes`].
#![allow(dead_code)]

pub mod gltf_files;
pub mod meshes;

use hofcr::basis::BasisPair;
use hofcr::cluster::ClusterWeights;
use hofcr::mesh::{Mesh, MeshParts, Scene, Similarity, load_scene};
use hofcr::reference::{
    CACHE_DIR, CACHE_SAMPLES, ReferenceProbe, cached_reference, read_reference_probes,
    relative_surface_error, surface_probes,
};
use hofcr::solution::{IrradianceMap, Probe, probe_irradiance};
use hofcr::solver::{
    ElementMemory, FaceKeys, IterationReport, PreparedScene, SolveOptions, SolveStats, Solved,
    SolverKind, VisibilityKind,
};
use hofcr::visibility::{ExactVisibility, RayCounters, Visibility};
use std::path::PathBuf;
use std::process::{Command, Output};

/// Runs the `hofcr` binary with `args`.
pub fn hofcr(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hofcr"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// A run's standard error, as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The path of a scan in `../shared/data`, or `None` (with a printed reason) when absent.
pub fn shared_mesh(name: &str) -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data")
        .join(name);
    if p.exists() {
        Some(p)
    } else {
        println!(
            "skipped: {} is absent (the shared scans are not here)",
            p.display()
        );
        None
    }
}

/// `scenes/venus-room.toml` and its Monte Carlo reference, or `None` (with a printed reason)
/// where `../shared/data/venus.ply` is absent. The reference is not committed (data derived
/// from the Venus scan stays out of the repository): it is computed once, [`CACHE_SAMPLES`]
/// samples at 2 000 probes (about a minute on 2 cores), and cached under `target/hofcr-cache`
/// — the cache `hofcr chart` reads too.
pub fn venus_room() -> Option<(Scene, Vec<ReferenceProbe>)> {
    shared_mesh("venus.ply")?;
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let scene = load_scene(root.join("scenes/venus-room.toml").to_str()?).unwrap();
    let cached = cached_reference(
        &scene,
        "venus-room",
        CACHE_SAMPLES,
        &root.join(CACHE_DIR),
        &|_| {},
    )
    .unwrap();
    if let Some(s) = cached.computed_seconds {
        println!(
            "the Venus room's reference: computed in {s:.0} s, cached as {}",
            cached.path.display()
        );
    }
    Some((scene, cached.probes))
}

/// The path of `name` in `tests/data`.
pub fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// The rows of a per-vertex CSV (`docs/CLI.md`), read the way a consumer should: each row's
/// numeric columns by the header, and the row's object when the file has the `object`
/// column (the last one, CSV-quoted when it holds a comma, a quote or a line break; files
/// written before it existed lack it).
pub fn vertex_csv_rows(text: &str) -> Vec<(Vec<f64>, Option<String>)> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let has_object = header.last() == Some(&hofcr::solution::OBJECT_COLUMN);
    let numeric = header.len() - usize::from(has_object);
    lines
        .map(|line| {
            let mut fields = line.splitn(numeric + 1, ',');
            let values: Vec<f64> = fields
                .by_ref()
                .take(numeric)
                .map(|v| v.parse().unwrap_or_else(|_| panic!("'{v}' in {line}")))
                .collect();
            let object = fields.next().map(|o| match o.strip_prefix('"') {
                Some(q) => q.strip_suffix('"').unwrap_or(q).replace("\"\"", "\""),
                None => o.to_string(),
            });
            assert_eq!(object.is_some(), has_object, "{line}");
            (values, object)
        })
        .collect()
}

/// Writes `text` to `name` inside `dir` and returns the path.
pub fn write(dir: &std::path::Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// A solve as the tests use it: the map of its leaves, with the rest of its [`Solved`].
#[derive(Clone, Debug, PartialEq)]
pub struct Solution {
    /// The solved leaves, as an irradiance map.
    pub map: IrradianceMap,
    /// The statistics.
    pub stats: SolveStats,
    /// The element hierarchy's bytes.
    pub memory: ElementMemory,
    /// The report of every iteration.
    pub iterations: Vec<IterationReport>,
}

impl From<Solved> for Solution {
    fn from(s: Solved) -> Solution {
        Solution {
            map: IrradianceMap::from(s.leaves),
            stats: s.stats,
            memory: s.memory,
            iterations: s.iterations,
        }
    }
}

/// `m` with its vertex positions multiplied by `s` (rounded anew).
pub fn scaled_mesh(m: &Mesh, s: f32) -> Mesh {
    let parts = MeshParts {
        name: m.name().into(),
        positions: m.positions().iter().map(|p| *p * s).collect(),
        triangles: m.triangles().to_vec(),
        triangle_materials: m.triangle_materials().to_vec(),
        materials: m.materials().to_vec(),
        vertex_reflectance: m.vertex_reflectance().map(<[_]>::to_vec),
    };
    Mesh::new(&hofcr::error::Source("scaled".into()), parts).expect("a scaled valid mesh is valid")
}

/// `scene` with every model's vertex positions (and every instance's translation)
/// multiplied by `s`: the same scene at another size, rounded anew.
pub fn scaled_positions(scene: &Scene, s: f32) -> Scene {
    let mut out = scene.clone();
    for m in &mut out.models {
        m.mesh = std::sync::Arc::new(scaled_mesh(&m.mesh, s));
    }
    for i in &mut out.instances {
        let t = i.transform;
        i.transform = Similarity::new(t.rotation(), t.scale(), t.translation() * s).unwrap();
    }
    out
}

/// A solve by `options.solver` (prepared with the default cluster weights, the report's
/// oracle, no progress reporting).
pub fn solve(scene: &Scene, pair: BasisPair, options: &SolveOptions) -> Solution {
    solve_reporting(scene, pair, options, &mut |_| {})
}

/// [`solve`], calling `on_iteration` after every iteration.
pub fn solve_reporting(
    scene: &Scene,
    pair: BasisPair,
    options: &SolveOptions,
    on_iteration: &mut dyn FnMut(&IterationReport),
) -> Solution {
    PreparedScene::new(scene, options, &ClusterWeights::default(), &mut |_, _| {})
        .unwrap()
        .run(pair, options, None, on_iteration)
        .unwrap()
        .into()
}

/// `options` with `solver`.
pub fn with_solver(options: &SolveOptions, solver: SolverKind) -> SolveOptions {
    SolveOptions {
        solver,
        ..options.clone()
    }
}

/// A shooting solve ([`solve`] with [`SolverKind::Shoot`]).
pub fn shoot(scene: &Scene, pair: BasisPair, options: &SolveOptions) -> Solution {
    solve(scene, pair, &with_solver(options, SolverKind::Shoot))
}

/// A gathering solve ([`solve`] with [`SolverKind::Gather`]).
pub fn gather(scene: &Scene, pair: BasisPair, options: &SolveOptions) -> Solution {
    solve(scene, pair, &with_solver(options, SolverKind::Gather))
}

/// The dense solver on the visibility structure `vis` (keyed by mesh face, as built with
/// `None` keys; cloned into the preparation).
pub fn try_dense<V: Visibility + Clone + 'static>(
    scene: &Scene,
    pair: BasisPair,
    options: &SolveOptions,
    vis: &V,
) -> hofcr::Result<Solved> {
    PreparedScene::from_parts(scene, Vec::new(), Box::new(vis.clone()), FaceKeys::Mesh)?.run(
        pair,
        &with_solver(options, SolverKind::Dense),
        None,
        &mut |_| {},
    )
}

/// [`try_dense`]'s map and statistics (what `solve_dense` returned).
pub fn dense<V: Visibility + Clone + 'static>(
    scene: &Scene,
    pair: BasisPair,
    options: &SolveOptions,
    vis: &V,
) -> (IrradianceMap, SolveStats) {
    let s = try_dense(scene, pair, options, vis).unwrap();
    (IrradianceMap::from(s.leaves), s.stats)
}

/// A small corner for the dense comparisons: a 1 m floor and wall (4×4 grids of triangle
/// pairs, ρ = 0.6) under a 0.3 m square light of 10 W/m².
pub fn corner_scene() -> Scene {
    let dir = tempfile::tempdir().unwrap();
    let toml = write(
        dir.path(),
        "corner.toml",
        "[[object]]\nname = \"floor\"\nrectangle = { corner = [0, 0, 0], edge_u = [1, 0, 0], edge_v = [0, 1, 0], subdivisions = 4 }\n\
         material = { reflectance = [0.6, 0.6, 0.6] }\n\
         [[object]]\nname = \"wall\"\nrectangle = { corner = [0, 0, 0], edge_u = [0, 1, 0], edge_v = [0, 0, 1], subdivisions = 4 }\n\
         material = { reflectance = [0.6, 0.6, 0.6] }\n\
         [[light]]\ncorner = [0.3, 0.3, 0.9]\nedge_u = [0.0, 0.3, 0.0]\nedge_v = [0.3, 0.0, 0.0]\nemittance = [10.0, 10.0, 10.0]\n",
    );
    hofcr::mesh::load_scene(toml.to_str().unwrap()).unwrap()
}

/// The dense solver's map of `scene` (at most 4 096 elements, exact visibility `vis`).
pub fn dense_map(scene: &Scene, pair: BasisPair, vis: &ExactVisibility) -> IrradianceMap {
    let options = SolveOptions {
        max_elements: Some(4096),
        visibility: VisibilityKind::Exact,
        ..SolveOptions::default()
    };
    dense(scene, pair, &options, vis).0
}

/// Runs `f` on a rayon pool of `threads` threads (the determinism tests).
pub fn on_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

/// Irradiance max(0, n·E) of `map` at `probes`.
pub fn irradiance(map: &IrradianceMap, vis: &ExactVisibility, probes: &[Probe]) -> Vec<[f64; 3]> {
    probe_irradiance(map, vis, probes)
        .into_iter()
        .map(|c| c.0.map(f64::from))
        .collect()
}

/// Radiosity b = e + ρ max(0, n·E) of `map` at each probe's nearest surface point.
pub fn probe_radiosity(scene: &Scene, map: &IrradianceMap, probes: &[Probe]) -> Vec<[f64; 3]> {
    let vis = ExactVisibility::build(scene, None).unwrap();
    let mut counters = RayCounters::default();
    probes
        .iter()
        .map(|p| {
            let n = vis.nearest_point(p.position, &mut counters).unwrap();
            let b = map.radiosity(scene, n.instance, n.face, n.point.as_dvec3(), p.normal);
            b.0.map(f64::from)
        })
        .collect()
}

/// The relative surface error of the radiosity of `map` against `exact(probe)` over 1 500
/// surface probes.
pub fn radiosity_error(
    scene: &Scene,
    map: &IrradianceMap,
    exact: &dyn Fn(&Probe) -> [f64; 3],
) -> f64 {
    let probes = surface_probes(scene, 1500, 7);
    let est = probe_radiosity(scene, map, &probes);
    let truth: Vec<[f64; 3]> = probes.iter().map(exact).collect();
    relative_surface_error(&truth, &est).unwrap()
}

/// The furnace error: [`radiosity_error`] against the constant radiosity `b`.
pub fn furnace_error(scene: &Scene, map: &IrradianceMap, b: f64) -> f64 {
    radiosity_error(scene, map, &|_| [b; 3])
}

/// The relative surface error of the irradiance of `map` at the cached Monte Carlo probes
/// of `tests/data/<file>`.
pub fn reference_error(scene: &Scene, map: &IrradianceMap, file: &str) -> f64 {
    let reference = read_reference_probes(&data(file)).unwrap();
    probes_error(scene, map, &reference)
}

/// The relative surface error of `map` against `reference`.
pub fn probes_error(scene: &Scene, map: &IrradianceMap, reference: &[ReferenceProbe]) -> f64 {
    let probes: Vec<Probe> = reference.iter().map(|p| p.probe).collect();
    let vis = ExactVisibility::build(scene, None).unwrap();
    let est = irradiance(map, &vis, &probes);
    let refv: Vec<[f64; 3]> = reference.iter().map(|p| p.irradiance).collect();
    relative_surface_error(&refv, &est).unwrap()
}
