//! Face cluster hierarchy (report §3.1, §4; DESIGN §3 "Cluster construction", "Element
//! frames"): greedy dual-edge contraction into a binary tree of face clusters per model, each
//! with an oriented box, areas, projected-area bounds and material bounds, stored in compact
//! depth-first tables.
//!
//! Not built yet: the issue on the face cluster hierarchy fills this module.
