//! The periodogram's memory: one block of points' phase tables at a time,
//! not every point's. Held for every point they were `8·N·(3F+2)` bytes
//! (31 MB here, 2 GiB at N = 100,000 and the default F, which aborted under
//! a memory limit). A counting allocator measures the peak one set adds.

use polyomino::analysis::Periodogram;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

/// The system allocator, counting the bytes live and their peak.
struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every call is passed on to `System` unchanged; only counted.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract is `System`'s.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let live = LIVE.fetch_add(layout.size(), Ordering::SeqCst) + layout.size();
            PEAK.fetch_max(live, Ordering::SeqCst);
        }
        p
    }

    unsafe fn dealloc(&self, p: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(p, layout) };
        LIVE.fetch_sub(layout.size(), Ordering::SeqCst);
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

#[test]
fn a_periodogram_holds_one_block_of_phases() {
    let (n, f) = (20_000usize, 64usize);
    let points: Vec<[f64; 2]> = (0..n)
        .map(|i| {
            let t = i as f64;
            [(t * 0.618_034).fract(), (t * 0.414_214 + 0.1).fract()]
        })
        .collect();
    let mut periodogram = Periodogram::new(f).unwrap();
    let before = LIVE.load(Ordering::SeqCst);
    PEAK.store(before, Ordering::SeqCst);
    periodogram.add(&points).unwrap();
    let added = PEAK.load(Ordering::SeqCst) - before;
    let all_phases = 8 * n * (3 * f + 2);
    let grid = 8 * (2 * f + 1) * (2 * f + 1);
    eprintln!("one set: peak added {added} bytes; every point's phases would be {all_phases}");
    assert!((periodogram.power(0, 0).unwrap() - n as f64).abs() < 1e-6 * n as f64);
    // The grid, the rows' sums, one block's tables and a little more.
    assert!(added < 4 * grid + 2_000_000, "peak added {added} bytes");
}
