//! [`ElementMemory`]: the bytes an element hierarchy holds, split as the report's formula
//! (§4) counts them and the rest.

use super::node::ElementNode;
use super::tree::ElementTree;
use crate::basis::{Basis, PushPull, RgbVector, SubBasis};
use crate::rgb::Rgb;
use serde::Serialize;

/// The bytes of an element hierarchy: the part the report's formula counts and the rest.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct ElementMemory {
    /// Internal elements.
    pub internal: usize,
    /// Leaf elements.
    pub leaves: usize,
    /// The formula of report §4 (`docs/MATH.md` "Memory"): (12 + 24 N_b + 4 N_e²) per element
    /// plus 36 N_e per leaf.
    pub formula_bytes: usize,
    /// The bytes held for what the formula counts (records' references, ΔB and ΔB′,
    /// matrices, leaf irradiance), at their actual sizes and capacities.
    pub counted_bytes: usize,
    /// Everything else: sub-face corners, emittance slots, free irradiance slots and the
    /// fields the formula leaves out.
    pub rest_bytes: usize,
}

impl ElementMemory {
    /// counted + rest.
    pub fn total(&self) -> usize {
        self.counted_bytes + self.rest_bytes
    }
}

impl<R: SubBasis<E>, E: Basis> ElementTree<'_, R, E> {
    /// The bytes held, split as the report's formula counts them and the rest.
    pub fn memory(&self) -> ElementMemory {
        use std::mem::size_of;
        let (mut n, mut leaves, mut matrices, mut node_bytes) = (0, 0, 0, 0);
        for t in &self.top {
            let (a, b, c, d) = t.census();
            n += a;
            leaves += b;
            matrices += c;
            node_bytes += d;
        }
        let internal = n - leaves;
        let formula = n * (12 + 24 * R::N + 4 * E::N * E::N) + leaves * 36 * E::N;
        // What the formula counts, as stored: 12 bytes of references per element, ΔB and
        // ΔB′, one matrix per cluster child, and the irradiance of every leaf.
        let counted = n * (12 + 2 * size_of::<R::Array<Rgb>>())
            + matrices * size_of::<PushPull<E>>()
            + leaves * size_of::<E::Array<RgbVector>>();
        // Everything: the nodes, their leaf irradiance, and every element's data (made by
        // receivers or by shooters' refinements), with its geometry.
        let held = node_bytes
            + self.top.capacity() * size_of::<ElementNode<R, E>>()
            + self.top.iter().map(|t| t.data.bytes_below()).sum::<usize>();
        ElementMemory {
            internal,
            leaves,
            formula_bytes: formula,
            counted_bytes: counted,
            rest_bytes: held.saturating_sub(counted),
        }
    }
}
