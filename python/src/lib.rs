//! The Python package `hofcr` (`python/hofcr.pyi` documents it): `bake(scene, **options)`
//! solves a scene as `hofcr bake` does, through the library's shared pipeline
//! ([`hofcr::bake`]), and returns its per-vertex values as numpy arrays, its statistics
//! (the `--stats` JSON) as a dict and the solved map for `E(x, n)` queries.

use hofcr::bake::{BakeStats, GatherReport, VertexValues, solve_scene};
use hofcr::basis::{BasisKind, BasisPair, HalfSpaceRule};
use hofcr::cluster::ClusterWeights;
use hofcr::final_gather::{FinalGather, FinalGatherMode, GatherOptions};
use hofcr::model::{LoadedScene, load_scene};
use hofcr::solution::{IrradianceMap, Probe, VertexRow, VertexTable, probe_irradiance};
use hofcr::solver::{
    ClusterNormal, Directional, EmitterEstimate, EmitterVariation, HarmonicPush, IterationReport,
    LinkCubature, LinkRadiosity, NodePlane, SelfTransfer, SolveOptions, SolverKind, UnfilledNear,
    VisibilityKind,
};
use hofcr::visibility::ExactVisibility;
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyByteArray, PyDict};
use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::sync::OnceLock;

#[global_allocator]
static ALLOCATOR: hofcr::heap::CountingAllocator = hofcr::heap::CountingAllocator;

create_exception!(
    hofcr,
    HofcrError,
    PyRuntimeError,
    "An error of the hofcr library: bad input (a file, a scene, an option) or a failed \
     solve, with the one-line message `hofcr` prints after `error: `."
);

/// The library's error as a [`HofcrError`] with the command-line tool's message.
fn to_py(e: &hofcr::Error) -> PyErr {
    HofcrError::new_err(e.flag_message())
}

/// A switch (`solver="shoot"`) parsed by the library's `FromStr`, refused as the library
/// refuses a setting.
fn switch<T>(name: &'static str, value: &str) -> PyResult<T>
where
    T: std::str::FromStr,
    T::Err: std::fmt::Display,
{
    value
        .parse()
        .map_err(|e: T::Err| to_py(&hofcr::Error::setting(name, e.to_string())))
}

/// The panic payload that unwinds a solve out of a callback that raised (no panic hook
/// runs for `resume_unwind`).
struct CallbackRaised;

/// Everything `bake` needs, parsed and validated before the scene is read.
struct Plan {
    pair: BasisPair,
    options: SolveOptions,
    gather: GatherOptions,
    weights: ClusterWeights,
}

/// Where the solved scene is kept for `irradiance_at`.
struct Solved {
    loaded: LoadedScene,
    map: IrradianceMap,
    /// The exact structure for nearest-point queries, built at the first query.
    nearest: OnceLock<hofcr::Result<ExactVisibility>>,
}

/// The result of `bake`: per-vertex arrays in the rows of the CSV of `hofcr bake`
/// (`docs/CLI.md`), the statistics and the solved map.
#[pyclass(frozen, module = "hofcr", name = "BakeResult")]
struct BakeResult {
    #[pyo3(get)]
    positions: Py<PyAny>,
    #[pyo3(get)]
    normals: Py<PyAny>,
    #[pyo3(get)]
    irradiance: Py<PyAny>,
    #[pyo3(get)]
    radiosity: Py<PyAny>,
    #[pyo3(get)]
    irradiance_std_error: Option<Py<PyAny>>,
    #[pyo3(get)]
    vertex_ids: Py<PyAny>,
    #[pyo3(get)]
    object_ids: Py<PyAny>,
    #[pyo3(get)]
    object_names: Vec<String>,
    #[pyo3(get)]
    stats: Py<PyDict>,
    solved: Solved,
}

#[pymethods]
impl BakeResult {
    /// E(x, n): the irradiance about each normal at the surface point nearest each point,
    /// from the solved map (as `--probes` measures it); (K, 3) arrays in, (K, 3) out.
    fn irradiance_at<'py>(
        &self,
        py: Python<'py>,
        points: &Bound<'py, PyAny>,
        normals: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let points = rows_of_three(py, "points", points)?;
        let normals = rows_of_three(py, "normals", normals)?;
        if points.len() != normals.len() {
            return Err(PyValueError::new_err(format!(
                "points and normals differ in length: {} and {}",
                points.len(),
                normals.len()
            )));
        }
        let mut probes = Vec::with_capacity(points.len());
        for (k, (p, n)) in points.iter().zip(&normals).enumerate() {
            let position = glam::Vec3::from(p.map(|v| v as f32));
            let normal = glam::Vec3::from(n.map(|v| v as f32));
            if !position.is_finite() || !normal.is_finite() || normal.length_squared() == 0.0 {
                return Err(PyValueError::new_err(format!(
                    "point {k}: coordinates must be finite and the normal non-zero"
                )));
            }
            probes.push(Probe {
                position,
                normal: normal.normalize(),
            });
        }
        let solved = &self.solved;
        let values = py.detach(|| {
            let nearest = solved
                .nearest
                .get_or_init(|| ExactVisibility::build(&solved.loaded.scene, None))
                .as_ref()
                .map_err(|e| e.flag_message())?;
            Ok::<_, String>(probe_irradiance(&solved.map, nearest, &probes))
        });
        let values = values.map_err(HofcrError::new_err)?;
        rgb_array(py, values.iter().map(|v| v.0))
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        let stats = self.stats.bind(py);
        let get = |k: &str| {
            stats
                .get_item(k)
                .ok()
                .flatten()
                .map_or_else(String::new, |v| v.to_string())
        };
        format!(
            "<hofcr.BakeResult {} vertices, {} objects, basis {}, solver {}, {} leaf elements>",
            self.object_ids.bind(py).len().unwrap_or(0),
            self.object_names.len(),
            get("basis"),
            get("solver"),
            get("leaf_elements")
        )
    }
}

/// A (K, 3) array of floats (anything `numpy.asarray` takes), read through numpy's own
/// conversion and its bytes (no numpy crate: see Cargo.toml).
fn rows_of_three(py: Python<'_>, name: &str, a: &Bound<'_, PyAny>) -> PyResult<Vec<[f64; 3]>> {
    let np = py.import("numpy")?;
    let a = np
        .call_method1("ascontiguousarray", (a, "<f8"))
        .map_err(|_| PyValueError::new_err(format!("{name} must be a (K, 3) array of numbers")))?;
    let shape: Vec<usize> = a.getattr("shape")?.extract()?;
    if shape.len() != 2 || shape[1] != 3 {
        return Err(PyValueError::new_err(format!(
            "{name} must be a (K, 3) array, got shape {shape:?}"
        )));
    }
    let bytes: Vec<u8> = a.call_method0("tobytes")?.extract()?;
    let values: Vec<f64> = bytes
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
        .collect();
    Ok(values.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
}

/// A numpy array of `dtype` and `shape` over the little-endian `bytes` (its own, writable
/// buffer).
fn numpy_array<'py>(
    py: Python<'py>,
    bytes: &[u8],
    dtype: &str,
    shape: &[usize],
) -> PyResult<Bound<'py, PyAny>> {
    let buffer = PyByteArray::new(py, bytes);
    py.import("numpy")?
        .call_method1("frombuffer", (buffer, dtype))?
        .call_method1("reshape", (shape.to_vec(),))
}

/// A (K, 3) float64 array of `rows`.
fn rgb_array<'py>(
    py: Python<'py>,
    rows: impl ExactSizeIterator<Item = [f32; 3]>,
) -> PyResult<Bound<'py, PyAny>> {
    let n = rows.len();
    let bytes: Vec<u8> = rows
        .flat_map(|r| r.map(|v| f64::from(v).to_le_bytes()))
        .flatten()
        .collect();
    numpy_array(py, &bytes, "<f8", &[n, 3])
}

/// A (K,) int64 array of `values`.
fn id_array<'py>(py: Python<'py>, values: &[i64]) -> PyResult<Bound<'py, PyAny>> {
    let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    numpy_array(py, &bytes, "<i8", &[values.len()])
}

/// The iteration report as the dict the callback gets.
fn report_dict<'py>(py: Python<'py>, r: &IterationReport) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("iteration", r.iteration)?;
    d.set_item("unshot_power", r.unshot_power)?;
    d.set_item("residual", r.residual)?;
    d.set_item("elements", r.elements)?;
    d.set_item("leaves", r.leaves)?;
    d.set_item("links", r.links)?;
    d.set_item("rays", r.rays)?;
    d.set_item("seconds", r.seconds)?;
    Ok(d)
}

/// Solves `scene` (a path or `builtin:NAME[:TRIANGLES]`) as `hofcr bake SCENE` does, with
/// the options of `bake` as keywords (their defaults the command line's, `docs/CLI.md`,
/// read from the library's `SolveOptions::DEFAULT` and `GatherOptions::DEFAULT`).
#[pyfunction]
#[pyo3(signature = (
    scene,
    *,
    radiosity_basis = "constant",
    irradiance_basis = "linear",
    solver = SolveOptions::DEFAULT.solver.as_str(),
    link_error = SolveOptions::DEFAULT.link_error,
    tolerance = SolveOptions::DEFAULT.tolerance,
    max_iterations = None,
    visibility = SolveOptions::DEFAULT.visibility.as_str(),
    threads = None,
    min_area = SolveOptions::DEFAULT.min_area,
    max_depth = SolveOptions::DEFAULT.max_depth,
    max_elements = None,
    kappa = SolveOptions::DEFAULT.kappa,
    cluster_weights = None,
    emitter_estimate = SolveOptions::DEFAULT.emitter_estimate.as_str(),
    cluster_normal = SolveOptions::DEFAULT.cluster_normal.as_str(),
    self_transfer = SolveOptions::DEFAULT.self_transfer.as_str(),
    half_space_push = SolveOptions::DEFAULT.half_space_push.as_str(),
    directional = SolveOptions::DEFAULT.directional.as_str(),
    emitter_variation = SolveOptions::DEFAULT.emitter_variation.as_str(),
    unfilled_near = SolveOptions::DEFAULT.unfilled_near.as_str(),
    node_plane = SolveOptions::DEFAULT.node_plane.as_str(),
    harmonic_push = SolveOptions::DEFAULT.harmonic_push.as_str(),
    link_radiosity = SolveOptions::DEFAULT.link_radiosity.as_str(),
    link_cubature = SolveOptions::DEFAULT.link_cubature.as_str(),
    paper_literal = false,
    final_gather = GatherOptions::DEFAULT.mode.as_str(),
    gather_error = GatherOptions::DEFAULT.target_error,
    gather_bounces = GatherOptions::DEFAULT.bounces,
    gather_cache = GatherOptions::DEFAULT.cache,
    on_iteration = None,
))]
#[allow(clippy::too_many_arguments)]
fn bake(
    py: Python<'_>,
    scene: &Bound<'_, PyAny>,
    radiosity_basis: &str,
    irradiance_basis: &str,
    solver: &str,
    link_error: f64,
    tolerance: f64,
    max_iterations: Option<u32>,
    visibility: &str,
    threads: Option<usize>,
    min_area: f64,
    max_depth: u32,
    max_elements: Option<u64>,
    kappa: f64,
    cluster_weights: Option<&Bound<'_, PyAny>>,
    emitter_estimate: &str,
    cluster_normal: &str,
    self_transfer: &str,
    half_space_push: &str,
    directional: &str,
    emitter_variation: &str,
    unfilled_near: &str,
    node_plane: &str,
    harmonic_push: &str,
    link_radiosity: &str,
    link_cubature: &str,
    paper_literal: bool,
    final_gather: &str,
    gather_error: f64,
    gather_bounces: u32,
    gather_cache: f64,
    on_iteration: Option<Bound<'_, PyAny>>,
) -> PyResult<BakeResult> {
    // The scene: a str or an os.PathLike.
    let spec: String = match scene.extract::<String>() {
        Ok(s) => s,
        Err(_) => match scene.extract::<std::path::PathBuf>() {
            Ok(p) => p.to_string_lossy().into_owned(),
            Err(_) => {
                return Err(PyTypeError::new_err(
                    "scene must be a path (str or os.PathLike) or 'builtin:NAME[:TRIANGLES]'",
                ));
            }
        },
    };
    if let Some(cb) = &on_iteration
        && !cb.is_callable()
    {
        return Err(PyTypeError::new_err("on_iteration must be callable"));
    }
    let weights = match cluster_weights {
        None => ClusterWeights::default(),
        Some(w) => {
            let text = match w.extract::<String>() {
                Ok(s) => s,
                Err(_) => {
                    let [p, o, s]: [f64; 3] = w.extract().map_err(|_| {
                        PyTypeError::new_err(
                            "cluster_weights must be 'P,O,S' or a sequence of three numbers",
                        )
                    })?;
                    format!("{p},{o},{s}")
                }
            };
            text.parse::<ClusterWeights>().map_err(|e| to_py(&e))?
        }
    };
    let mode: FinalGatherMode = switch("final_gather", final_gather)?;
    let mut options = SolveOptions {
        solver: switch::<SolverKind>("solver", solver)?,
        link_error,
        tolerance,
        max_iterations,
        visibility: switch::<VisibilityKind>("visibility", visibility)?,
        threads,
        min_area,
        max_depth,
        max_elements,
        kappa,
        emitter_estimate: switch::<EmitterEstimate>("emitter_estimate", emitter_estimate)?,
        cluster_normal: switch::<ClusterNormal>("cluster_normal", cluster_normal)?,
        self_transfer: switch::<SelfTransfer>("self_transfer", self_transfer)?,
        half_space_push: switch::<HalfSpaceRule>("half_space_push", half_space_push)?,
        directional: switch::<Directional>("directional", directional)?,
        emitter_variation: switch::<EmitterVariation>("emitter_variation", emitter_variation)?,
        unfilled_near: switch::<UnfilledNear>("unfilled_near", unfilled_near)?,
        node_plane: switch::<NodePlane>("node_plane", node_plane)?,
        harmonic_push: switch::<HarmonicPush>("harmonic_push", harmonic_push)?,
        link_radiosity: switch::<LinkRadiosity>("link_radiosity", link_radiosity)?,
        link_cubature: switch::<LinkCubature>("link_cubature", link_cubature)?,
        // As `bake` without an `.irrmap` output: the direct part only for the gather that
        // reads it.
        direct_part: mode == FinalGatherMode::Direct,
    };
    if paper_literal {
        options = options.paper_literal();
    }
    options.validate().map_err(|e| to_py(&e))?;
    let gather = GatherOptions {
        mode,
        target_error: gather_error,
        bounces: gather_bounces,
        cache: gather_cache,
        ..GatherOptions::DEFAULT
    };
    gather.check().map_err(|e| to_py(&e))?;
    let pair = BasisPair::new(
        switch::<BasisKind>("radiosity_basis", radiosity_basis)?,
        switch::<BasisKind>("irradiance_basis", irradiance_basis)?,
    )
    .map_err(|e| to_py(&hofcr::Error::Option(e.to_string())))?;
    let plan = Plan {
        pair,
        options,
        gather,
        weights,
    };
    run_bake(py, &spec, &plan, on_iteration)
}

/// Loads, solves and (optionally) gathers with the GIL released, taking it back only for
/// the callback; then builds the result's arrays.
fn run_bake(
    py: Python<'_>,
    spec: &str,
    plan: &Plan,
    on_iteration: Option<Bound<'_, PyAny>>,
) -> PyResult<BakeResult> {
    let callback: Option<Py<PyAny>> = on_iteration.map(Bound::unbind);
    let mut raised: Option<PyErr> = None;
    let outcome = py.detach(|| {
        let mut work = || -> hofcr::Result<_> {
            let loaded = load_scene(spec)?;
            for w in &loaded.scene.warnings {
                eprintln!("warning: {w}");
            }
            let scene = &loaded.scene;
            let mut report = |r: &IterationReport| {
                let Some(cb) = &callback else { return };
                let failed = Python::attach(|py| {
                    let call = report_dict(py, r).and_then(|d| cb.bind(py).call1((d,)));
                    call.and_then(|_| py.check_signals()).err()
                });
                if let Some(e) = failed {
                    raised = Some(e);
                    resume_unwind(Box::new(CallbackRaised));
                }
            };
            let (map, mut stats) = solve_scene(
                scene,
                &loaded.prebuilt,
                plan.pair,
                &plan.options,
                &plan.weights,
                &mut |_, _| {},
                &mut report,
            )?;
            let table = VertexTable::new(scene);
            let (values, gather_stats) = match plan.gather.mode {
                FinalGatherMode::Off => (VertexValues::from_map(&map, &table), None),
                _ => {
                    let fg = FinalGather::new(scene, &map)?;
                    let (est, s) = fg.vertices(&table, &plan.gather, &|_| {})?;
                    (VertexValues::gathered(&est), Some(s))
                }
            };
            stats.peak_heap_bytes = hofcr::heap::peak_heap_bytes();
            let stats_json = serde_json::to_string(&BakeStats {
                solve: &stats,
                final_gather: gather_stats.as_ref().map(|v| GatherReport {
                    vertices: v,
                    image: None,
                }),
            })
            .map_err(|e| hofcr::Error::Option(format!("statistics: {e}")))?;
            Ok((loaded, map, table, values, stats_json))
        };
        let run = || match plan.options.threads {
            None => work(),
            Some(n) => rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| hofcr::Error::Option(format!("--threads: {e}")))?
                .install(work),
        };
        catch_unwind(AssertUnwindSafe(run))
    });
    let (loaded, map, table, values, stats_json) = match outcome {
        Ok(Ok(v)) => v,
        Ok(Err(e)) => return Err(to_py(&e)),
        Err(payload) => {
            if payload.is::<CallbackRaised>()
                && let Some(e) = raised
            {
                return Err(e);
            }
            resume_unwind(payload)
        }
    };
    let rows = table.rows();
    // `value(i, row)` per row, zeros at unused rows (as the CSV writes them).
    let used = |value: &dyn Fn(usize, &VertexRow) -> [f32; 3]| {
        let per_row = rows.iter().enumerate();
        per_row
            .map(|(i, r)| if r.is_unused() { [0.0; 3] } else { value(i, r) })
            .collect::<Vec<_>>()
    };
    let positions = rgb_array(py, rows.iter().map(|r| r.position.to_array()))?;
    let normals = rgb_array(py, rows.iter().map(|r| r.normal.to_array()))?;
    let irr = used(&|i, _| values.irradiance[i].0);
    let rad = used(&|i, r| r.radiosity(values.irradiance[i]).0);
    let std_error = match &values.std_error {
        None => None,
        Some(se) => Some(rgb_array(py, used(&|i, _| se[i].0).into_iter())?.unbind()),
    };
    let vertex_ids: Vec<i64> = rows.iter().map(|r| i64::from(r.index)).collect();
    let object_ids: Vec<i64> = rows.iter().map(|r| i64::from(r.block)).collect();
    let object_names = loaded.scene.blocks.iter().map(|b| b.name.clone()).collect();
    let stats = py
        .import("json")?
        .call_method1("loads", (stats_json,))?
        .cast_into::<PyDict>()?
        .unbind();
    Ok(BakeResult {
        positions: positions.unbind(),
        normals: normals.unbind(),
        irradiance: rgb_array(py, irr.into_iter())?.unbind(),
        radiosity: rgb_array(py, rad.into_iter())?.unbind(),
        irradiance_std_error: std_error,
        vertex_ids: id_array(py, &vertex_ids)?.unbind(),
        object_ids: id_array(py, &object_ids)?.unbind(),
        object_names,
        stats,
        solved: Solved {
            loaded,
            map,
            nearest: OnceLock::new(),
        },
    })
}

/// Hierarchical higher-order face cluster radiosity.
#[pymodule]
#[pyo3(name = "hofcr")]
fn hofcr_py(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(bake, m)?)?;
    m.add_class::<BakeResult>()?;
    m.add("HofcrError", m.py().get_type::<HofcrError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
