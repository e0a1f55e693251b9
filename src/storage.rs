//! [`Table`]: the storage of the big immutable tables of a mesh and of its cluster hierarchy,
//! either owned by the heap or borrowed from a memory-mapped `.hfc` model file
//! ([`crate::model::read_hfc`]), so that a model opened from disk is paged in only where it
//! is read.
//!
//! A table is shared, never copied: [`Clone`] is an atomic reference-count increment for
//! both kinds, so the copies of a hierarchy that the solver's structures hold cost nothing.
//!
//! # Safety argument
//!
//! A table keeps a pointer and a length to the slice it was made from, and the owner of
//! that slice (`Arc<Vec<T>>` or `Arc<Mmap>`) alive next to it. The slice is formed once, in
//! safe code: [`Table::from_vec`] takes it from the vector, [`Table::mapped`] by
//! [`bytemuck::try_cast_slice`] of a range of the mapping, which checks the bounds, the
//! length (a whole number of `T`) and the alignment. Neither owner is ever written or
//! resized afterwards (a table gives out only shared references), and moving an `Arc`
//! does not move the heap buffer or the mapping it points to, so the pointer stays valid for
//! the table's life. The one `unsafe` block, in [`Deref`], rebuilds that slice.
//!
//! A mapped table relies on the file not being changed while it is mapped (the contract of
//! every memory map, see [`memmap2::Mmap::map`]): `hofcr` never writes a model file in place
//! (it writes a temporary file and renames it over the target, so an open mapping keeps the
//! old file).

use bytemuck::Pod;
use memmap2::Mmap;
use std::fmt;
use std::ops::Deref;
use std::ptr::NonNull;
use std::sync::Arc;

/// What keeps a table's memory alive.
enum Owner<T> {
    /// A heap vector, never mutated after the table was made.
    Owned(Arc<Vec<T>>),
    /// A read-only file mapping.
    Mapped(Arc<Mmap>),
}

/// An immutable table of plain values: a heap vector or a range of a memory-mapped file,
/// dereferencing to `&[T]` (see the module documentation).
pub struct Table<T> {
    /// The first element of the slice (dangling but aligned when empty).
    ptr: NonNull<T>,
    /// The number of elements.
    len: usize,
    /// Keeps the memory `ptr` points into alive.
    owner: Owner<T>,
}

// SAFETY: a table is a shared, read-only view like `Arc<[T]>`: sending or sharing it across
// threads only ever hands out `&T`, so it is `Send` and `Sync` exactly when `T` is `Sync`
// and `Send` (the owners, `Arc<Vec<T>>` and `Arc<Mmap>`, are both).
unsafe impl<T: Send + Sync> Send for Table<T> {}
// SAFETY: as for `Send` above.
unsafe impl<T: Send + Sync> Sync for Table<T> {}

impl<T> Table<T> {
    /// A table owning `v` (no copy).
    pub fn from_vec(v: Vec<T>) -> Table<T> {
        let owner = Arc::new(v);
        let ptr = NonNull::from(owner.as_slice()).cast::<T>();
        Table {
            ptr,
            len: owner.len(),
            owner: Owner::Owned(owner),
        }
    }

    /// True when the table borrows from a memory-mapped file.
    pub fn is_mapped(&self) -> bool {
        matches!(self.owner, Owner::Mapped(_))
    }

    /// The table as a slice (also available through [`Deref`]).
    pub fn as_slice(&self) -> &[T] {
        self
    }
}

impl<T: Pod> Table<T> {
    /// The `len` values of type `T` at byte `offset` of `map`, or a message saying why they
    /// cannot be: out of the mapping's bounds, or misaligned for `T`.
    pub fn mapped(map: &Arc<Mmap>, offset: usize, len: usize) -> Result<Table<T>, String> {
        let size = std::mem::size_of::<T>();
        let end = len
            .checked_mul(size)
            .and_then(|b| b.checked_add(offset))
            .filter(|&e| e <= map.len())
            .ok_or_else(|| {
                format!(
                    "{len} values of {size} bytes at offset {offset} run past the end of the \
                     {} mapped bytes",
                    map.len()
                )
            })?;
        let bytes = &map[offset..end];
        let slice: &[T] = if size == 0 || len == 0 {
            &[]
        } else {
            bytemuck::try_cast_slice(bytes)
                .map_err(|e| format!("the table at offset {offset} cannot be mapped: {e:?}"))?
        };
        Ok(Table {
            ptr: NonNull::from(slice).cast::<T>(),
            len: slice.len(),
            owner: Owner::Mapped(Arc::clone(map)),
        })
    }
}

impl<T> Deref for Table<T> {
    type Target = [T];

    fn deref(&self) -> &[T] {
        // SAFETY: `ptr` and `len` were taken from a valid `&[T]` into the memory `owner`
        // keeps alive and never changes (module documentation), and `self` holds `owner`
        // for at least as long as the returned borrow.
        unsafe { std::slice::from_raw_parts(self.ptr.as_ptr(), self.len) }
    }
}

impl<T> Clone for Table<T> {
    /// Shares the storage: a reference-count increment, never a copy.
    fn clone(&self) -> Self {
        Table {
            ptr: self.ptr,
            len: self.len,
            owner: match &self.owner {
                Owner::Owned(v) => Owner::Owned(Arc::clone(v)),
                Owner::Mapped(m) => Owner::Mapped(Arc::clone(m)),
            },
        }
    }
}

impl<T> From<Vec<T>> for Table<T> {
    fn from(v: Vec<T>) -> Self {
        Table::from_vec(v)
    }
}

impl<T> Default for Table<T> {
    fn default() -> Self {
        Table::from_vec(Vec::new())
    }
}

impl<T: fmt::Debug> fmt::Debug for Table<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

impl<T: PartialEq> PartialEq for Table<T> {
    /// Compares the values, wherever they are stored.
    fn eq(&self, other: &Self) -> bool {
        self[..] == other[..]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    #[test]
    fn owned_tables_share_on_clone() {
        let t = Table::from_vec(vec![1u32, 2, 3]);
        let c = t.clone();
        assert_eq!(&c[..], &[1, 2, 3]);
        assert_eq!(t.as_ptr(), c.as_ptr());
        assert!(!t.is_mapped());
        let e: Table<u32> = Table::default();
        assert!(e.is_empty());
    }

    #[test]
    fn mapped_tables_check_bounds_and_alignment() {
        let mut f = tempfile::tempfile().unwrap();
        let data: Vec<u8> = (0..64u8).collect();
        f.write_all(&data).unwrap();
        // SAFETY: the temporary file is private to this test and not changed while mapped.
        let map = Arc::new(unsafe { Mmap::map(&f) }.unwrap());
        let t: Table<u32> = Table::mapped(&map, 8, 4).unwrap();
        assert!(t.is_mapped());
        assert_eq!(t[0], u32::from_le_bytes([8, 9, 10, 11]));
        assert_eq!(t.clone(), t);
        assert!(Table::<u32>::mapped(&map, 60, 2).is_err(), "past the end");
        assert!(Table::<u32>::mapped(&map, 2, 1).is_err(), "misaligned");
        assert!(
            Table::<u32>::mapped(&map, usize::MAX, 2).is_err(),
            "overflow"
        );
        assert!(Table::<u32>::mapped(&map, 64, 0).unwrap().is_empty());
    }
}
