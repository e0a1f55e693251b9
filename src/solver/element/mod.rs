//! The solution element hierarchy (report §3.4.1, Fig. 3.3), separate from the face cluster
//! hierarchy it refers to: a top-level element per instance on its model's root cluster,
//! children made lazily where the oracle asks (a cluster element's two children are its
//! cluster's; below a one-triangle cluster, sub-face elements by 4-way midpoint
//! subdivision up to `--max-depth`).
//!
//! An element is its [`ElementData`] (what it is: domain, push matrix, emittance; fixed and
//! shared) and its [`ElementNode`] (its solution state, owned by its parent). Shooters read
//! a [`Snapshot`]; [`ElementGeometry`] is computed from the data on demand;
//! [`ElementTree::memory`] counts the bytes; [`ElementTree::fill_leaves`] exports the leaves.
//! The frames and the push-pull rules are derived in `docs/MATH.md` ("Element frames",
//! "Below the leaves", "Push/pull").

mod data;
mod export;
mod geometry;
mod memory;
mod node;
mod snapshot;
mod spread;
mod tree;

pub use data::{ElementData, TreeContext};
pub use geometry::ElementGeometry;
pub use memory::ElementMemory;
pub use node::ElementNode;
pub use snapshot::{Snapshot, SnapshotEntry};
pub use tree::ElementTree;

pub(crate) use node::swap_unshot;
pub(crate) use snapshot::NONE;
pub(crate) use spread::leaf_spreads;
pub(crate) use tree::census;
