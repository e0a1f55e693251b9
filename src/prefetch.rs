//! A cache prefetch hint for the memory-latency-bound loops (the multiresolution visibility
//! descent, the greedy contraction). A hint only: it reads nothing, cannot fault and
//! changes no result; on targets other than x86_64 it does nothing.

/// Asks the processor to bring the cache line holding `p` into all cache levels. `p` need
/// not be valid or aligned (a prefetch never faults).
#[inline(always)]
pub(crate) fn prefetch<T>(p: *const T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: `_mm_prefetch` reads no memory and cannot fault, whatever the address.
    unsafe {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        _mm_prefetch::<_MM_HINT_T0>(p.cast());
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}
