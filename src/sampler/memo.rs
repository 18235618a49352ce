//! The per-thread memo of the last hemisphere normaliser a sampler worked
//! out: its hemisphere's energy or probability, which a hemisphere call
//! needs and `pdf(ω, hemisphere)` needs again. A renderer asks for both at
//! one vertex, on one thread, one after the other (the call for the
//! vertex's environment samples, then the pdf of its BSDF ray that escapes,
//! for MIS), so one entry per thread serves them; any other order only
//! means working it out again. The value is a pure function of the sampler
//! and the normal, so a hit returns the bits a recomputation would: samples,
//! pdfs and images are the same with or without it.

use glam::Vec3;
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

/// Identifies one sampler's normalisers in the memo. Each [`MemoKey::new`]
/// is distinct for the life of the process (a dropped sampler's key is
/// never reused, as its address could be); a clone shares its sampler's
/// key, which is right, as a clone has the same normalisers.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct MemoKey(u64);

impl MemoKey {
    pub(crate) fn new() -> Self {
        /// 0 is the empty memo's key, never handed out.
        static NEXT: AtomicU64 = AtomicU64::new(1);
        Self(NEXT.fetch_add(1, Ordering::Relaxed))
    }
}

/// The memo's one entry: a sampler's key, a normal's bits, the normaliser.
type Entry = (u64, [u32; 3], f64);

thread_local! {
    static LAST: Cell<Entry> = const { Cell::new((0, [0; 3], 0.0)) };
}

/// The normaliser of `key`'s sampler for the hemisphere of `normal`: the
/// memo's, if it holds that pair, else `compute()`, which it then holds.
#[inline]
pub(crate) fn normaliser(key: &MemoKey, normal: Vec3, compute: impl FnOnce() -> f64) -> f64 {
    let bits = normal.to_array().map(f32::to_bits);
    // A thread being torn down has no memo: compute.
    let held = LAST.try_with(Cell::get).ok();
    if let Some((k, b, value)) = held
        && k == key.0
        && b == bits
    {
        return value;
    }
    let value = compute();
    let _ = LAST.try_with(|last| last.set((key.0, bits, value)));
    value
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hit returns the held value without computing; another normal or
    /// another sampler computes, even one whose normal bits match.
    #[test]
    fn holds_one_pair_per_thread() {
        let (a, b) = (MemoKey::new(), MemoKey::new());
        assert_ne!(a, b);
        let n = Vec3::new(0.0, 1.0, 0.0);
        assert_eq!(normaliser(&a, n, || 2.0), 2.0);
        assert_eq!(normaliser(&a, n, || panic!("held")), 2.0);
        assert_eq!(normaliser(&b, n, || 3.0), 3.0, "another sampler");
        assert_eq!(normaliser(&a, n, || 4.0), 4.0, "displaced by b");
        assert_eq!(normaliser(&a, -n, || 5.0), 5.0, "another normal");
        // -0.0 and 0.0 are different bits, so a different entry: harmless.
        let m = Vec3::new(-0.0, 1.0, 0.0);
        assert_eq!(normaliser(&a, m, || 6.0), 6.0);
        assert_eq!(normaliser(&a.clone(), m, || panic!("a clone shares")), 6.0);
        std::thread::spawn(move || {
            assert_eq!(normaliser(&a, m, || 7.0), 7.0, "each thread its own");
        })
        .join()
        .unwrap();
    }
}
