//! Transparent huge pages for the large tables, as a global allocator.
//! A render reads tables of tens of megabytes at random places (the
//! summed-area and lattice tables, the probe's pixels, the BVH, the root
//! orders), and with 4 kB pages most of those reads also miss the TLB: a
//! page walk before the cache miss itself. [`HugePages`] serves every
//! allocation of 2 MiB or more, on Linux, from a mapping of its own,
//! aligned to 2 MiB and advised as huge pages (`madvise(MADV_HUGEPAGE)`)
//! before anything touches it, so that the kernel backs it with huge pages
//! from the first write and a few hundred TLB entries cover every table.
//! (Advising what the system allocator returns is not enough: glibc serves
//! large blocks from its heap once its mmap threshold has grown, memory
//! already touched, and its blocks' ends are not aligned.) Smaller
//! allocations, and every allocation off Linux, go to the system allocator
//! unchanged. The kernel's `madvise` mode of transparent huge pages (a
//! common default) waits for the advice; in `always` mode it changes
//! nothing, in `never` it is ignored. The `polyomino` binary and the
//! benches install it; a program using the library installs it with
//! `#[global_allocator]` (see [`HugePages`]). It changes no result.

use std::alloc::{GlobalAlloc, Layout, System};

/// The huge-page size: 2 MiB, x86-64's (and 4 kB-page arm64's).
/// Allocations from this size up (with an alignment of at most this) get
/// mappings of their own, rounded up to whole huge pages.
pub const HUGE_PAGE: usize = 2 << 20;

/// The system allocator, with huge pages for large allocations.
///
/// ```
/// #[global_allocator]
/// static ALLOCATOR: polyomino::HugePages = polyomino::HugePages;
///
/// let table = vec![0.0f64; 1 << 22]; // 32 MiB, on huge pages where the kernel can
/// assert_eq!(table.len(), 1 << 22);
/// ```
#[derive(Clone, Copy, Debug, Default)]
pub struct HugePages;

/// Whether `layout` is served by a mapping of its own (on Linux).
#[inline]
fn is_large(layout: Layout) -> bool {
    cfg!(target_os = "linux") && layout.size() >= HUGE_PAGE && layout.align() <= HUGE_PAGE
}

/// The length of a large allocation's mapping: whole huge pages.
#[inline]
fn mapped_len(size: usize) -> Option<usize> {
    size.checked_next_multiple_of(HUGE_PAGE)
}

/// A zeroed mapping of `size` bytes rounded up to whole huge pages,
/// aligned to [`HUGE_PAGE`] and advised as huge pages, or null.
#[cfg(target_os = "linux")]
fn map(size: usize) -> *mut u8 {
    let Some(len) = mapped_len(size) else {
        return std::ptr::null_mut();
    };
    let Some(over) = len.checked_add(HUGE_PAGE) else {
        return std::ptr::null_mut();
    };
    // SAFETY: an anonymous private mapping at an address of the kernel's
    // choosing touches no existing memory.
    let raw = unsafe {
        libc::mmap(
            std::ptr::null_mut(),
            over,
            libc::PROT_READ | libc::PROT_WRITE,
            libc::MAP_PRIVATE | libc::MAP_ANONYMOUS,
            -1,
            0,
        )
    };
    if raw == libc::MAP_FAILED {
        return std::ptr::null_mut();
    }
    // Mapped one huge page longer than needed, so that an aligned run of
    // `len` bytes lies inside; the slack before and after it is returned.
    let raw = raw.cast::<u8>();
    let lead = (raw as usize).next_multiple_of(HUGE_PAGE) - raw as usize;
    let start = raw.wrapping_add(lead);
    // SAFETY: both ranges are the page-aligned ends of the mapping just
    // made, outside the part kept; nothing else refers to them.
    unsafe {
        if lead > 0 {
            libc::munmap(raw.cast(), lead);
        }
        if over - lead - len > 0 {
            libc::munmap(start.wrapping_add(len).cast(), over - lead - len);
        }
        // The advice's result is ignored: a kernel without transparent
        // huge pages refuses it, and the pages stay small.
        libc::madvise(start.cast(), len, libc::MADV_HUGEPAGE);
    }
    start
}

#[cfg(not(target_os = "linux"))]
fn map(_size: usize) -> *mut u8 {
    std::ptr::null_mut()
}

/// Returns the mapping of a large allocation of `size` bytes at `ptr`.
///
/// # Safety
/// `ptr` must come from [`map`] with this `size`, and not be used after.
#[cfg(target_os = "linux")]
unsafe fn unmap(ptr: *mut u8, size: usize) {
    if let Some(len) = mapped_len(size) {
        // SAFETY: `ptr` and `len` are the mapping `map` made (the caller's
        // contract).
        unsafe { libc::munmap(ptr.cast(), len) };
    }
}

#[cfg(not(target_os = "linux"))]
unsafe fn unmap(_ptr: *mut u8, _size: usize) {}

// SAFETY: large layouts (`is_large`) are served by `map` (aligned to
// `HUGE_PAGE`, at least their alignment) and returned by `unmap`, every
// other by `System`; `dealloc` and `realloc` receive the layout the block
// was made with, so each block goes back the way it came.
unsafe impl GlobalAlloc for HugePages {
    #[inline]
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if is_large(layout) {
            map(layout.size())
        } else {
            // SAFETY: the caller's contract is `GlobalAlloc::alloc`'s.
            unsafe { System.alloc(layout) }
        }
    }

    #[inline]
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if is_large(layout) {
            map(layout.size()) // anonymous mappings start zeroed
        } else {
            // SAFETY: as in `alloc`.
            unsafe { System.alloc_zeroed(layout) }
        }
    }

    #[inline]
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        if is_large(layout) {
            // SAFETY: a large block came from `map` with this size.
            unsafe { unmap(ptr, layout.size()) }
        } else {
            // SAFETY: any other came from `System` with this layout.
            unsafe { System.dealloc(ptr, layout) }
        }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: `new_size` is non-zero and fits `isize` once rounded to
        // the alignment (the caller's contract).
        let new_layout = unsafe { Layout::from_size_align_unchecked(new_size, layout.align()) };
        match (is_large(layout), is_large(new_layout)) {
            // SAFETY: both small: `System`'s block, resized by `System`.
            (false, false) => unsafe { System.realloc(ptr, layout, new_size) },
            // The same whole huge pages: the mapping already holds it.
            (true, true) if mapped_len(layout.size()) == mapped_len(new_size) => ptr,
            _ => {
                // SAFETY: `new_layout` is valid (above).
                let moved = unsafe { self.alloc(new_layout) };
                if !moved.is_null() {
                    // SAFETY: both blocks hold at least the bytes copied,
                    // and are distinct; the old one goes back the way it
                    // came (its own layout).
                    unsafe {
                        std::ptr::copy_nonoverlapping(ptr, moved, layout.size().min(new_size));
                        self.dealloc(ptr, layout);
                    }
                }
                moved
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn large_means_a_huge_page_or_more_at_most_so_aligned() {
        let layout = |size, align| Layout::from_size_align(size, align).unwrap();
        let linux = cfg!(target_os = "linux");
        assert!(!is_large(layout(HUGE_PAGE - 1, 8)));
        assert_eq!(is_large(layout(HUGE_PAGE, 8)), linux);
        assert_eq!(is_large(layout(HUGE_PAGE, HUGE_PAGE)), linux);
        assert!(!is_large(layout(4 * HUGE_PAGE, 2 * HUGE_PAGE)));
        assert_eq!(mapped_len(HUGE_PAGE), Some(HUGE_PAGE));
        assert_eq!(mapped_len(HUGE_PAGE + 1), Some(2 * HUGE_PAGE));
        assert_eq!(mapped_len(usize::MAX), None);
    }

    /// A mapping is aligned to a huge page, zeroed and writable to its
    /// last byte; an impossible size is refused, not wrapped.
    #[cfg(target_os = "linux")]
    #[test]
    fn mappings_are_aligned_zeroed_and_whole() {
        for size in [HUGE_PAGE, HUGE_PAGE + 1, 5 * HUGE_PAGE - 4096] {
            let block = map(size);
            assert!(!block.is_null());
            assert_eq!(block as usize % HUGE_PAGE, 0, "{size}");
            let len = mapped_len(size).unwrap();
            // SAFETY: `block` is a fresh mapping of `len` bytes, returned
            // below.
            unsafe {
                let bytes = std::slice::from_raw_parts_mut(block, len);
                assert!(bytes.iter().step_by(4096).all(|&b| b == 0));
                bytes[len - 1] = 1;
                assert_eq!(bytes[len - 1], 1);
                unmap(block, size);
            }
        }
        assert!(map(usize::MAX - 10).is_null());
        assert!(
            map(usize::MAX - HUGE_PAGE).is_null(),
            "no wrap past the slack"
        );
    }
}
