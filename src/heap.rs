//! Heap accounting (`docs/ARCHITECTURE.md` "Dependencies": memory is measured with a counting allocator, not guessed):
//! [`CountingAllocator`] forwards to the system allocator and keeps the live and the peak
//! heap bytes. A binary opts in with
//!
//! ```ignore
//! #[global_allocator]
//! static ALLOCATOR: hofcr::heap::CountingAllocator = hofcr::heap::CountingAllocator;
//! ```
//!
//! and reads [`peak_heap_bytes`]; [`start_peak`] measures the peak of one phase above what
//! was live before it. Without it the counters stay at zero.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};

/// The system allocator with live and peak heap bytes.
pub struct CountingAllocator;

static LIVE: AtomicU64 = AtomicU64::new(0);
static PEAK: AtomicU64 = AtomicU64::new(0);

// SAFETY: every call forwards to `System` with the caller's layout; the counters only
// observe sizes.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller upholds `GlobalAlloc::alloc`'s contract, passed on unchanged.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let live =
                LIVE.fetch_add(layout.size() as u64, Ordering::Relaxed) + layout.size() as u64;
            PEAK.fetch_max(live, Ordering::Relaxed);
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) };
        LIVE.fetch_sub(layout.size() as u64, Ordering::Relaxed);
    }
}

/// The largest number of heap bytes live at once so far (0 without the allocator).
pub fn peak_heap_bytes() -> u64 {
    PEAK.load(Ordering::Relaxed)
}

/// The heap bytes live now (0 without the allocator).
pub fn live_heap_bytes() -> u64 {
    LIVE.load(Ordering::Relaxed)
}

/// Starts measuring a phase: resets the peak to what is live now and returns that, so that
/// `peak_heap_bytes() - start` is the phase's peak above it.
pub fn start_peak() -> u64 {
    let live = LIVE.load(Ordering::Relaxed);
    PEAK.store(live, Ordering::Relaxed);
    live
}
