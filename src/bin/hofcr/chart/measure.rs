//! One measured solve: its error against the yardstick, its times, elements and memory.

use hofcr::basis::BasisPair;
use hofcr::mesh::Scene;
use hofcr::reference::{VertexYardstick, Yardstick};
use hofcr::solution::IrradianceMap;
use hofcr::solver::{IterationReport, LinkCubature, PreparedScene, SolveOptions, SolverKind};

/// A scene and its yardstick.
pub struct Bench {
    /// Short name (file names, legends).
    pub name: String,
    /// The SCENE spec as given.
    pub spec: String,
    /// The scene.
    pub scene: Scene,
    /// The hierarchies its `.hfc` models brought.
    pub prebuilt: Vec<Option<hofcr::cluster::PrebuiltHierarchy>>,
    /// Its reference probes.
    pub yardstick: Yardstick,
    /// Its per-vertex reference at every [`hofcr::reference::CACHE_VERTEX_STRIDE`]-th vertex.
    pub vertices: VertexYardstick,
}

impl Bench {
    /// The scene prepared for solves with `options` (its visibility kind and κ), the
    /// default cluster weights, no progress.
    pub fn prepare(&self, options: &SolveOptions) -> hofcr::Result<PreparedScene<'_>> {
        PreparedScene::with_prebuilt(
            &self.scene,
            &self.prebuilt,
            options,
            &hofcr::cluster::ClusterWeights::default(),
            &mut |_, _| {},
        )
    }
}

/// What one solve measured.
#[derive(Clone, Debug)]
pub struct Run {
    /// The basis pair.
    pub pair: BasisPair,
    /// The solver (shoot or gather).
    pub solver: SolverKind,
    /// The link error.
    pub link_error: f64,
    /// The links' cubature.
    pub link_cubature: LinkCubature,
    /// Relative surface error against the yardstick.
    pub error: f64,
    /// Σ estimate / Σ reference luminance.
    pub mean_ratio: f64,
    /// Seconds of the preparation (hierarchies and visibility).
    pub preprocess_seconds: f64,
    /// Seconds of the solve.
    pub solve_seconds: f64,
    /// Iterations (sweeps).
    pub iterations: u32,
    /// Whether the tolerance was met.
    pub converged: bool,
    /// Leaf elements.
    pub leaves: usize,
    /// All elements.
    pub elements: usize,
    /// Bytes of the solution as stored.
    pub solution_bytes: u64,
    /// Bytes the report's formula gives for the same elements.
    pub formula_bytes: u64,
    /// The solve's peak heap above the heap held before it.
    pub peak_heap_bytes: u64,
    /// Every iteration's report.
    pub reports: Vec<IterationReport>,
}

/// Solves `prepared` with `options` (its solver and link error) for `pair` and measures
/// the map against `yardstick`; returns the measurements and the map.
pub fn measure(
    prepared: &PreparedScene,
    yardstick: &Yardstick,
    pair: BasisPair,
    options: &SolveOptions,
) -> hofcr::Result<(Run, IrradianceMap)> {
    let mut reports = Vec::new();
    let mut record = |r: &IterationReport| reports.push(*r);
    let before = hofcr::heap::start_peak();
    let result = prepared.run(pair, options, None, &mut record)?;
    let peak = hofcr::heap::peak_heap_bytes().saturating_sub(before);
    let map = IrradianceMap::from(result.leaves);
    let e = yardstick.error(&map)?;
    let s = &result.stats;
    let run = Run {
        pair,
        solver: options.solver,
        link_error: options.link_error,
        link_cubature: options.link_cubature,
        error: e.relative,
        mean_ratio: e.mean_ratio,
        preprocess_seconds: prepared.seconds(),
        solve_seconds: s.solve_seconds,
        iterations: s.iterations,
        converged: s.converged,
        leaves: s.leaf_elements,
        elements: s.elements,
        solution_bytes: s.solution_bytes,
        formula_bytes: s.formula_bytes,
        peak_heap_bytes: peak,
        reports,
    };
    Ok((run, map))
}

impl Run {
    /// One log line.
    pub fn line(&self, scene: &str) -> String {
        format!(
            "{scene}: {} {}{} link error {:e}: error {:.2}% in {:.3} s ({} iterations{}), {} leaves, {} elements",
            self.solver,
            self.pair,
            if self.link_cubature == LinkCubature::Receiver {
                " --link-cubature receiver"
            } else {
                ""
            },
            self.link_error,
            100.0 * self.error,
            self.solve_seconds,
            self.iterations,
            if self.converged {
                ""
            } else {
                ", not converged"
            },
            self.leaves,
            self.elements
        )
    }
}

/// Bytes in KB or MB, three significant digits.
pub fn bytes(b: u64) -> String {
    let b = b as f64;
    if b >= 1e6 {
        format!("{:.2} MB", b / 1e6)
    } else {
        format!("{:.0} KB", b / 1e3)
    }
}
