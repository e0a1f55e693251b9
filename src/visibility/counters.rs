//! Work counters of visibility queries, for the statistics JSON (`rays` key).

use serde::Serialize;

/// Counts of the work visibility queries did: rays cast, BVH (or cluster) node tests and
/// triangle tests. Each thread keeps its own and they are merged with
/// [`RayCounters::merge`] (addition is associative and commutative on integers, so the
/// merged totals do not depend on the thread count).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct RayCounters {
    /// Rays (segments or half-lines) traced.
    pub rays: u64,
    /// Bounding-box tests.
    pub node_tests: u64,
    /// Ray–triangle (or point–triangle) tests.
    pub triangle_tests: u64,
}

impl RayCounters {
    /// Adds `other` into `self`.
    pub fn merge(&mut self, other: &RayCounters) {
        self.rays += other.rays;
        self.node_tests += other.node_tests;
        self.triangle_tests += other.triangle_tests;
    }
}

impl std::ops::Add for RayCounters {
    type Output = RayCounters;
    /// Field-wise sum.
    fn add(mut self, o: RayCounters) -> RayCounters {
        self.merge(&o);
        self
    }
}

impl std::iter::Sum for RayCounters {
    fn sum<I: Iterator<Item = RayCounters>>(iter: I) -> RayCounters {
        iter.fold(RayCounters::default(), |a, b| a + b)
    }
}
