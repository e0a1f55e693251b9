//! Solvers (report §3.4, Algorithm 1; DESIGN §3 "Shooting", "Gathering"): the element
//! hierarchy over the face clusters, the linkless shooting solver, the Jacobi gathering
//! solver, the dense Galerkin reference solver, convergence and statistics.
//!
//! So far only the options exist ([`SolveOptions`]); the issues on transport, hierarchical
//! vector radiosity and Jacobi gathering build the solvers.

mod options;

pub use options::{
    ClusterNormal, EmitterEstimate, SelfTransfer, SolveOptions, SolverKind, VisibilityKind,
};
