//! The periodogram's memory: one block of points' phase tables at a time,
//! not every point's. Held for every point they were `8·N·(3F+2)` bytes
//! (31 MB here, 2 GiB at N = 100,000 and the default F, which aborted under
//! a memory limit). A counting allocator measures the peak one set adds.

mod counting_alloc;

use counting_alloc::{Counting, peak_added};
use polyomino::analysis::Periodogram;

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
    let (added, ()) = peak_added(|| periodogram.add(&points).unwrap());
    let all_phases = 8 * n * (3 * f + 2);
    let grid = 8 * (2 * f + 1) * (2 * f + 1);
    eprintln!("one set: peak added {added} bytes; every point's phases would be {all_phases}");
    assert!((periodogram.power(0, 0).unwrap() - n as f64).abs() < 1e-6 * n as f64);
    // The grid, the rows' sums, one block's tables and a little more.
    assert!(added < 4 * grid + 2_000_000, "peak added {added} bytes");
}
