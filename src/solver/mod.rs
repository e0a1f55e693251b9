//! Solvers (report §3.4, Algorithm 1; DESIGN §3 "Shooting", "Gathering"): the element
//! hierarchy over the face clusters, the linkless shooting solver, the Jacobi gathering
//! solver, the dense Galerkin reference solver, convergence and statistics.
//!
//! So far: the options ([`SolveOptions`]), the statistics ([`SolveStats`]) and the dense
//! Galerkin ground truth ([`solve_dense`]); the issues on hierarchical vector radiosity and
//! Jacobi gathering build the hierarchical solvers.

mod dense;
mod options;
mod stats;

pub use dense::{DEFAULT_DENSE_ELEMENTS, DENSE_TOLERANCE, MAX_DENSE_MATRIX_BYTES, solve_dense};
pub use options::{
    ClusterNormal, EmitterEstimate, SelfTransfer, SolveOptions, SolverKind, VisibilityKind,
};
pub use stats::SolveStats;
