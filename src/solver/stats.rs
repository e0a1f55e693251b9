//! Solve statistics: the stats JSON of `docs/CLI.md` (`bake --stats`), filled by every solver.

use serde::Serialize;

/// What a solve reports. Keys are the contract of `docs/CLI.md`.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct SolveStats {
    /// The solver that ran (shoot, gather, dense).
    pub solver: String,
    /// The basis pair, `radiosity/irradiance`.
    pub basis: String,
    /// Placed triangles.
    pub triangles: usize,
    /// Face clusters over all models (0 for the dense solver, which uses none).
    pub clusters: usize,
    /// Placed vertices.
    pub vertices: usize,
    /// Seconds spent before the iteration (hierarchies, BVH, couplings for dense).
    pub preprocess_seconds: f64,
    /// Seconds spent iterating.
    pub solve_seconds: f64,
    /// Iterations (sweeps) run.
    pub iterations: u32,
    /// True when the convergence criterion was met.
    pub converged: bool,
    /// The final residual: the largest radiosity change of the last iteration relative to
    /// the largest emittance.
    pub residual: f64,
    /// Solution elements, internal ones included.
    pub elements: usize,
    /// Leaf elements.
    pub leaf_elements: usize,
    /// Links (element pairs) evaluated.
    pub links: u64,
    /// Links kept in memory (gathering and dense solvers).
    pub links_stored: u64,
    /// Bytes the stored links hold (gathering: emitter ids, refinement gaps and the f32
    /// coupling vectors, 8 + 12 N_e N_b per link, with their vectors' headers and spare
    /// capacity; dense: its coupling matrix). 0 for shooting, which stores none.
    pub link_bytes: u64,
    /// Visibility rays traced.
    pub rays: u64,
    /// Negative radiosities clamped to zero (`docs/MATH.md` "No negative radiosity").
    pub clamps: u64,
    /// Bytes of the geometric model (meshes and cluster tables).
    pub model_bytes: u64,
    /// Bytes of the solution (elements, coefficients, stored links).
    pub solution_bytes: u64,
    /// Peak heap bytes of the process, when a counting allocator measured it (0 otherwise).
    pub peak_heap_bytes: u64,
    /// Links (and self-links) whose error stayed above the threshold but whose elements
    /// were all at a floor (minimum area, sub-face depth, element budget): accepted anyway.
    pub accepted_at_floor: u64,
    /// True when `--max-elements` stopped refinement (the documented stop).
    pub element_budget_reached: bool,
    /// The solution bytes the report's formula (§4) gives for the same elements.
    pub formula_bytes: u64,
}
