//! [`Tally`]: the integer counts of a task's work (links, rays, clamps, floor acceptances),
//! summed in any order to the same total.

use crate::visibility::RayCounters;

/// The work one task counted; integers, so the sum is the same in any order.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Tally {
    pub(crate) links: u64,
    pub(crate) counters: RayCounters,
    pub(crate) clamps: u64,
    pub(crate) floor_accepts: u64,
    pub(crate) budget_reached: bool,
}

impl Tally {
    pub(crate) fn add(&mut self, other: &Tally) {
        self.links += other.links;
        self.counters.merge(&other.counters);
        self.clamps += other.clamps;
        self.floor_accepts += other.floor_accepts;
        self.budget_reached |= other.budget_reached;
    }
}
