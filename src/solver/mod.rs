//! Solvers (report §3.4, Algorithm 1; DESIGN §3 "Shooting", "Gathering"): the element
//! hierarchy over the face clusters, the linkless shooting solver, the Jacobi gathering
//! solver, the dense Galerkin reference solver, convergence and statistics.
//!
//! Built: the options ([`SolveOptions`]), the statistics ([`SolveStats`]), the element
//! hierarchy ([`ElementTree`]), the linkless shooting solver ([`solve_shooting`]), the
//! Jacobi gathering solver over stored links ([`solve_gathering`]) and the dense Galerkin
//! ground truth ([`solve_dense`]). The two hierarchical solvers share the link computation,
//! the facing test and the leaf update (`link`).

mod dense;
mod elements;
mod gather;
mod link;
mod options;
mod shoot;
mod stats;

pub use dense::{DEFAULT_DENSE_ELEMENTS, DENSE_TOLERANCE, MAX_DENSE_MATRIX_BYTES, solve_dense};
pub use elements::{
    ElementData, ElementGeometry, ElementMemory, ElementNode, ElementTree, Snapshot, SnapshotEntry,
    TreeContext,
};
pub use gather::{GatheringResult, gather_scene, solve_gathering, stored_link_bytes};
pub use link::{DEFAULT_MAX_ITERATIONS, MIN_LINK_ORDER, SHOOTING_NEAR_FIELD};
pub use options::{
    ClusterNormal, EmitterEstimate, SelfTransfer, SolveOptions, SolverKind, VisibilityKind,
};
pub use shoot::{
    IterationReport, PreparedScene, SceneTotals, ShootingResult, face_keys, largest_emittance,
    largest_object_power, shoot_scene, solve_shooting, solve_shooting_with_oracle,
};
pub use stats::SolveStats;
