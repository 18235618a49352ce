//! A hint to the processor to start loading a value's cache lines, for
//! the per-call tables a call picks at random (one seed patch and symmetry
//! per face, out of thousands) and reads only later: loaded on demand,
//! each is a miss to main memory that the walk waits on, one face after
//! another. Issued together at the start of a call, they overlap. A hint
//! only: it changes no result, and it is a no-op off x86-64.

/// Starts loading every cache line of `value`.
#[inline]
pub(crate) fn prefetch<T>(value: &T) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        const LINE: usize = 64;
        let start = std::ptr::from_ref(value).cast::<i8>();
        // From the start of the first line the value touches to its last byte.
        let lead = start as usize % LINE;
        let first = start.wrapping_sub(lead);
        let mut offset = 0;
        while offset < lead + std::mem::size_of::<T>().max(1) {
            // SAFETY: a prefetch is a hint that never faults, whatever the
            // address; these are the lines that hold `value`.
            unsafe { _mm_prefetch::<_MM_HINT_T0>(first.wrapping_add(offset)) };
            offset += LINE;
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = value;
}
