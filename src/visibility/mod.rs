//! Visibility (report §3.3.1; `docs/MATH.md` "Visibility"): the [`Visibility`] trait, answered
//! exactly by [`ExactVisibility`] (ray–triangle tests over a binned-SAH BVH of every placed
//! triangle, collapsed 4-wide for rays) and, through the same trait, by the multiresolution
//! estimate through the face cluster hierarchy, [`MultiresVisibility`].
//!
//! A query is the transmittance τ(x, y) ∈ [0, 1] of the *open* segment x → y (1 = nothing in
//! between, 0 = blocked), with the triangles of an [`Exclusion`] ignored: the receiver's and
//! the emitter's own clusters, so that a transfer between two clusters is never blocked by
//! the clusters themselves. Every query adds to a [`RayCounters`] (rays, node tests, triangle
//! tests) that the solvers merge into their statistics.
//!
//! Robustness: all tests are in f32 world space with *relative* tolerances (a segment is
//! open by [`SEGMENT_EPSILON`] of its length at both ends plus a guard of a few ulps of its
//! end points; triangles are grown by 10⁻⁶ of their size so shared edges do not leak; boxes
//! are tested with NaN-safe slabs; a ray leaving a surface starts from
//! [`ExactVisibility::offset_origin`] or excludes its own triangle), so a scene scaled from
//! 1 mm to 10 km gives the same answers (bit for bit under power-of-two scales).

mod bvh;
mod counters;
mod exact;
mod exclusion;
mod multires;
mod self_transfer;
mod wide;

pub use counters::RayCounters;
pub(crate) use exact::closest_point_on_triangle;
pub use exact::{
    ExactVisibility, Hit, INTO_FACE, NearestPoint, SEGMENT_EPSILON, WorldTriangle,
    nearest_tie_slack,
};
pub use exclusion::{Exclusion, ExclusionItem};
pub use multires::{DEFAULT_RELATIVE_SPACING, MultiresVisibility, NodeSpacing};
pub use self_transfer::cluster_self_transfer;

use glam::Vec3;

/// A visibility oracle: the transmittance of open segments between surface points.
///
/// Implementations must be deterministic (the same answer for the same query, whatever the
/// thread) and `Sync`, since solvers query them from many threads at once.
pub trait Visibility: Sync {
    /// The transmittance τ ∈ [0, 1] of the open segment x → y: the product of the
    /// transmittances of everything it crosses, ignoring the triangles `exclude` names.
    /// 1 means unoccluded. Adds the work done to `counters` (one ray, plus node and
    /// triangle tests).
    fn transmittance(
        &self,
        x: Vec3,
        y: Vec3,
        exclude: &Exclusion,
        counters: &mut RayCounters,
    ) -> f32;

    /// True when the open segment x → y is fully blocked (τ = 0). The default calls
    /// [`Visibility::transmittance`].
    fn is_blocked(
        &self,
        x: Vec3,
        y: Vec3,
        exclude: &Exclusion,
        counters: &mut RayCounters,
    ) -> bool {
        self.transmittance(x, y, exclude, counters) <= 0.0
    }
}
