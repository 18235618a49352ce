//! A hint to the processor to start loading a value's cache lines, for
//! tables read at places known a while before the read: the root tables of
//! the seed patch and symmetry a call picks per face (one of thousands),
//! the alias-table entry and summed-area rows of a drawn point, a sample's
//! probe pixel. Loaded on demand, each is a miss to main memory that the
//! work after it waits on; started early, they overlap each other and that
//! work. A hint only: it changes no result, and it is a no-op off x86-64.

/// Starts loading every cache line of `value`.
#[inline]
pub(crate) fn prefetch<T>(value: &T) {
    prefetch_bytes(std::ptr::from_ref(value).cast(), std::mem::size_of::<T>());
}

/// Starts loading every cache line of `values`.
#[inline]
pub(crate) fn prefetch_slice<T>(values: &[T]) {
    prefetch_bytes(values.as_ptr().cast(), std::mem::size_of_val(values));
}

/// Starts loading every cache line of `values[index]`; an index past the
/// end is not read (a hint, so a caller need not check it first).
#[inline]
pub(crate) fn prefetch_at<T>(values: &[T], index: usize) {
    if let Some(value) = values.get(index) {
        prefetch(value);
    }
}

/// Starts loading the cache lines of the `size` bytes from `start`.
#[inline]
fn prefetch_bytes(start: *const i8, size: usize) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        const LINE: usize = 64;
        // From the start of the first line the value touches to its last byte.
        let lead = start as usize % LINE;
        let first = start.wrapping_sub(lead);
        let mut offset = 0;
        while offset < lead + size.max(1) {
            // SAFETY: a prefetch is a hint that never faults, whatever the
            // address; these are the lines that hold the bytes.
            unsafe { _mm_prefetch::<_MM_HINT_T0>(first.wrapping_add(offset)) };
            offset += LINE;
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (start, size);
}
