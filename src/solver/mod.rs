//! Solvers (report §3.4): the element hierarchy over the face clusters, the linkless
//! shooting solver, the Jacobi gathering solver and the dense Galerkin ground truth.
//!
//! Prepare a scene once ([`PreparedScene::new`]: cluster hierarchies and visibility), then
//! solve it through the one front door, [`PreparedScene::run`], for any [`BasisPair`],
//! [`SolverKind`] and [`SolveOptions`], with the report's oracle or one of your own
//! ([`crate::oracle::Oracle`]). A solve returns [`Solved`]: its [`LeafTable`] (make an
//! [`IrradianceMap`](crate::solution::IrradianceMap) of it), its [`SolveStats`] and a report
//! per iteration. Inside, one driver owns the loop and each hierarchical solver supplies
//! one sweep; the math is in `docs/MATH.md` ("Shooting", "Gathering").
//!
//! [`BasisPair`]: crate::basis::BasisPair

mod dense;
mod driver;
mod element;
mod gather;
mod leaf_table;
mod linker;
mod node_radiosity;
mod options;
mod prepared;
mod received;
mod reflector;
mod shoot;
mod stats;
mod tally;
mod totals;

pub use dense::{DEFAULT_DENSE_ELEMENTS, DENSE_TOLERANCE, MAX_DENSE_MATRIX_BYTES};
pub use driver::{DEFAULT_MAX_ITERATIONS, IterationReport};
pub use element::{
    ElementData, ElementGeometry, ElementMemory, ElementNode, ElementTree, Snapshot, SnapshotEntry,
    TreeContext,
};
pub use gather::stored_link_bytes;
pub(crate) use leaf_table::DirectPart;
pub use leaf_table::{LeafData, LeafTable, MapElement};
pub use linker::{MIN_LINK_ORDER, SHOOTING_NEAR_FIELD};
pub use options::{
    ClusterNormal, Directional, EmitterEstimate, EmitterVariation, HarmonicPush, LinkCubature,
    LinkRadiosity, NodePlane, SelfTransfer, SolveOptions, SolverKind, UnfilledNear, VisibilityKind,
};
pub use prepared::{FaceKeys, PreparedScene, Solved, face_keys};
pub use stats::SolveStats;
pub use totals::{SceneTotals, largest_emittance, largest_object_power};
