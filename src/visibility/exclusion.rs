//! Triangles a visibility query ignores: the receiver's and the emitter's own clusters
//! (`docs/MATH.md` "Visibility").

use std::ops::Range;

/// One excluded set: the triangles of `instance` whose key (see
/// [`ExactVisibility::build`](super::ExactVisibility::build)) lies in `keys`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ExclusionItem {
    /// The instance index in [`Scene::instances`](crate::mesh::Scene::instances).
    pub instance: u32,
    /// The half-open key range start..end.
    pub keys: Range<u32>,
}

/// Up to two [`ExclusionItem`]s whose triangles a query ignores: a face cluster's faces are
/// one key range when the keys are the cluster table's depth-first face order.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Exclusion {
    items: [Option<(u32, u32, u32)>; 2],
}

impl Exclusion {
    /// Excludes nothing.
    pub const NONE: Exclusion = Exclusion {
        items: [None, None],
    };

    /// Excludes the triangles of `instance` with keys in `keys`.
    pub fn one(instance: u32, keys: Range<u32>) -> Exclusion {
        Exclusion {
            items: [Some((instance, keys.start, keys.end)), None],
        }
    }

    /// Excludes two key ranges (typically the receiver's and the emitter's clusters).
    pub fn two(a: ExclusionItem, b: ExclusionItem) -> Exclusion {
        Exclusion {
            items: [
                Some((a.instance, a.keys.start, a.keys.end)),
                Some((b.instance, b.keys.start, b.keys.end)),
            ],
        }
    }

    /// Excludes one triangle key of one instance (for instance the triangle a ray leaves).
    pub fn triangle(instance: u32, key: u32) -> Exclusion {
        Exclusion::one(instance, key..key.saturating_add(1))
    }

    /// The same exclusion with one more item, replacing the second if two are set.
    pub fn with(mut self, item: ExclusionItem) -> Exclusion {
        let slot = if self.items[0].is_none() { 0 } else { 1 };
        self.items[slot] = Some((item.instance, item.keys.start, item.keys.end));
        self
    }

    /// The items, in order.
    pub fn items(&self) -> impl Iterator<Item = ExclusionItem> + '_ {
        self.items
            .iter()
            .flatten()
            .map(|&(instance, s, e)| ExclusionItem {
                instance,
                keys: s..e,
            })
    }

    /// True when the triangle (`instance`, `key`) is ignored.
    #[inline]
    pub fn excludes(&self, instance: u32, key: u32) -> bool {
        self.items
            .iter()
            .flatten()
            .any(|&(i, s, e)| i == instance && key >= s && key < e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_are_half_open_and_per_instance() {
        let e = Exclusion::two(
            ExclusionItem {
                instance: 1,
                keys: 3..5,
            },
            ExclusionItem {
                instance: 2,
                keys: 0..1,
            },
        );
        assert!(!e.excludes(1, 2));
        assert!(e.excludes(1, 3) && e.excludes(1, 4));
        assert!(!e.excludes(1, 5));
        assert!(e.excludes(2, 0) && !e.excludes(0, 0));
        assert!(!Exclusion::NONE.excludes(0, 0));
        assert_eq!(Exclusion::triangle(0, 7).items().count(), 1);
    }
}
