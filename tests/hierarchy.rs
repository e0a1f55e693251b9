//! The face cluster hierarchy and the bases over it: construction invariants, the shared
//! scans, clustering time, and the basis functions with their push/pull and memory
//! formulas (`cargo test --test hierarchy`).

mod common;

/// One module per former test file, in `tests/hierarchy/`.
mod hierarchy {
    mod basis;
    mod cluster;
    mod cluster_scans;
    mod cluster_timing;
    mod cluster_util;
}
