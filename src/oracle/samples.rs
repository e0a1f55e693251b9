//! [`LinkSamples`]: what the coupling of one link saw, node pair by node pair — the input an
//! [`Oracle`](super::Oracle) judges a link by, whatever its rule.

use crate::transport::PairObserver;
use glam::DVec3;

/// A receiver cubature node x_p of a link and the basis values there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReceiverNode {
    /// The point x (world).
    pub x: DVec3,
    /// Its cubature weight (a share of the receiver's area).
    pub w: f64,
    /// Φ_α(x) for the first [`ReceiverNode::count`] irradiance basis functions.
    pub phi: [f64; 10],
    /// How many of `phi` are set (N_e).
    pub count: usize,
    /// Its emitter samples: `start..end` of [`LinkSamples`]' sample list.
    start: usize,
    end: usize,
}

/// An emitter node y_q as seen from one receiver node.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EmitterSample {
    /// The point y (world).
    pub y: DVec3,
    /// Its cubature weight w_q on the emitter.
    pub w: f64,
    /// The visibility τ(x, y) ∈ [0, 1] the coupling used.
    pub visibility: f64,
    /// The solid angle w_q Â_j(−ω) τ / r² the node stood for at x (0 when not traced).
    pub solid_angle: f64,
    /// True when a visibility query was made (false for a pair the facing test skipped).
    pub traced: bool,
}

/// The node pairs of one link's coupling, in the order the coupling visited them
/// ([`crate::transport::coupling_observed`] fills them; reuse one value across links).
#[derive(Clone, Debug, Default)]
pub struct LinkSamples {
    receivers: Vec<ReceiverNode>,
    samples: Vec<EmitterSample>,
}

impl LinkSamples {
    /// Forgets the previous link's samples (keeps the allocations).
    pub fn clear(&mut self) {
        self.receivers.clear();
        self.samples.clear();
    }

    /// The receiver nodes with the emitter samples seen from each.
    pub fn receivers(&self) -> impl Iterator<Item = (&ReceiverNode, &[EmitterSample])> {
        self.receivers
            .iter()
            .map(|r| (r, &self.samples[r.start..r.end]))
    }
}

impl PairObserver for LinkSamples {
    fn receiver_node(&mut self, x: DVec3, w: f64, phi: &[f64]) {
        let mut values = [0.0; 10];
        let count = phi.len().min(10);
        values[..count].copy_from_slice(&phi[..count]);
        let at = self.samples.len();
        self.receivers.push(ReceiverNode {
            x,
            w,
            phi: values,
            count,
            start: at,
            end: at,
        });
    }

    fn emitter_node(&mut self, y: DVec3, w: f64, visibility: f64, solid_angle: f64, traced: bool) {
        let Some(r) = self.receivers.last_mut() else {
            return;
        };
        self.samples.push(EmitterSample {
            y,
            w,
            visibility,
            solid_angle,
            traced,
        });
        r.end = self.samples.len();
    }
}
