//! [`Snapshot`]: the tree as it stood when a shooting iteration began, which every shooter
//! of that iteration reads (the determinism of `docs/ARCHITECTURE.md` "Parallel and
//! deterministic").

use super::data::{ElementData, TreeContext};
use super::node::ElementNode;
use super::spread::leaf_spreads;
use crate::basis::{Basis, SubBasis};
use crate::error::{Error, Result};
use crate::oracle::AreaBounds;
use crate::rgb::Rgb;
use crate::transport::ElementShape;
use std::sync::{Arc, OnceLock};

/// Marks "none" in the u32 snapshot references.
pub(crate) const NONE: u32 = u32::MAX;

/// One element of a [`Snapshot`].
pub struct SnapshotEntry<R: SubBasis<E>, E: Basis> {
    /// What the element is.
    pub data: Arc<ElementData<R, E>>,
    /// Its ΔB when the iteration began.
    pub unshot: R::Array<Rgb>,
    /// The id of its first child, NONE for a leaf.
    pub first_child: u32,
    /// Its number of children (0 for a leaf).
    pub children: u8,
    /// Half the range of its leaves' constant ΔB coefficient, per channel.
    pub spread: Rgb,
    /// Its basis domain in world space, made when first asked for ([`Snapshot::shape`]).
    shape: OnceLock<ElementShape>,
    /// Its projected-area bounds, made when first asked for ([`Snapshot::bounds`]).
    bounds: OnceLock<AreaBounds>,
}

/// The tree as it stood when an iteration began: what every shooter reads (`docs/MATH.md`
/// "Parallel and deterministic"). Ids: the top-level elements 0 … T−1, then every
/// element's children consecutively, breadth first.
pub struct Snapshot<R: SubBasis<E>, E: Basis> {
    entries: Vec<SnapshotEntry<R, E>>,
    top: usize,
}

impl<R: SubBasis<E>, E: Basis> Snapshot<R, E> {
    /// The entry of `id`.
    pub fn entry(&self, id: u32) -> &SnapshotEntry<R, E> {
        &self.entries[id as usize]
    }

    /// The basis domain of `id` in world space (made once per snapshot, on first use).
    pub fn shape(&self, id: u32, ctx: &TreeContext<'_, E>) -> &ElementShape {
        let e = &self.entries[id as usize];
        e.shape.get_or_init(|| e.data.shape(ctx))
    }

    /// The projected-area bounds of `id` (made once per snapshot, on first use).
    pub fn bounds(&self, id: u32, ctx: &TreeContext<'_, E>) -> &AreaBounds {
        let e = &self.entries[id as usize];
        e.bounds.get_or_init(|| e.data.geometry(ctx).bounds)
    }

    /// The ids of `id`'s children (empty for a leaf).
    pub fn children(&self, id: u32) -> std::ops::Range<u32> {
        let e = &self.entries[id as usize];
        if e.children == 0 {
            0..0
        } else {
            e.first_child..e.first_child + u32::from(e.children)
        }
    }

    /// The ids of the top-level elements.
    pub fn top_level(&self) -> std::ops::Range<u32> {
        0..self.top as u32
    }

    /// Elements in the snapshot.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True when the snapshot holds no element.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The trees of `top` as they stand, for the next iteration's shooters. Errors past
    /// 2³² − 2 elements.
    pub fn take(top: &[ElementNode<R, E>]) -> Result<Snapshot<R, E>> {
        let mut nodes: Vec<&ElementNode<R, E>> = top.iter().collect();
        let mut entries = Vec::with_capacity(nodes.len());
        let mut next = 0;
        while next < nodes.len() {
            let node = nodes[next];
            let first = nodes.len();
            nodes.extend(node.children.iter());
            if nodes.len() >= NONE as usize {
                return Err(Error::Option("more than 2^32 - 2 solution elements".into()));
            }
            entries.push(SnapshotEntry {
                data: Arc::clone(&node.data),
                unshot: node.unshot,
                first_child: if node.children.is_empty() {
                    NONE
                } else {
                    first as u32
                },
                children: node.children.len() as u8,
                spread: Rgb([0.0; 3]),
                shape: OnceLock::new(),
                bounds: OnceLock::new(),
            });
            next += 1;
        }
        let spreads = leaf_spreads(
            entries.len(),
            |id| {
                let e = &entries[id];
                if e.children == 0 {
                    0..0
                } else {
                    e.first_child as usize..e.first_child as usize + e.children as usize
                }
            },
            |id| entries[id].unshot.as_ref()[0],
        );
        for (e, s) in entries.iter_mut().zip(spreads) {
            e.spread = s;
        }
        Ok(Snapshot {
            entries,
            top: top.len(),
        })
    }
}
