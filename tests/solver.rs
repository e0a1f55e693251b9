//! The solvers through their one front door (`hofcr::solver::PreparedScene::run`):
//! shooting, gathering, the dense ground truth, custom oracles, and the stability cases
//! (`cargo test --test solver`).

mod common;

/// One module per former test file, in `tests/solver/`.
mod solver {
    mod curved;
    mod dense_solver;
    mod gathering;
    mod oracle;
    mod shooting;
    mod stability;
}
