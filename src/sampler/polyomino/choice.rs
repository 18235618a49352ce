//! The random choices of the paper's pseudo-non-deterministic mode (§4)
//! that a call makes per face: which seed patch covers it and under which
//! of the square's 8 symmetries. (The threshold shift is the call's own.)

use crate::tiling::Symmetry;

/// Bits one choice takes from a 64-bit draw: 3 for the symmetry, up to 13
/// for the patch.
const CHOICE_BITS: u32 = 16;

/// The seed patches (of `count`) and symmetries of the 12 faces of one
/// call, in the order the faces are visited; patch 0 unturned for every
/// face when not `randomise`.
///
/// A choice takes 13 bits for the shipped 1024 patches (10 for the patch,
/// 3 for the symmetry), so one 64-bit draw makes 4 choices from disjoint
/// 16-bit slices, each uniform and independent of the others: 3 draws per
/// call instead of 12 (about 3 % of an n = 4 hemisphere call). A count that
/// is not a power of two, or past 2^13, takes a draw per face
/// ([`patch_choice`]).
pub(super) fn patch_choices(
    count: usize,
    randomise: bool,
    rng: &mut dyn rand::Rng,
) -> [(usize, Symmetry); 12] {
    if !randomise || !count.is_power_of_two() || count > 1 << (CHOICE_BITS - 3) {
        return std::array::from_fn(|_| patch_choice(count, randomise, rng));
    }
    let mut choices = [(0, Symmetry::IDENTITY); 12];
    for group in choices.chunks_mut(4) {
        let r = rng.next_u64();
        for (k, choice) in group.iter_mut().enumerate() {
            *choice = from_bits(r >> (CHOICE_BITS * k as u32), count);
        }
    }
    choices
}

/// The seed patch (of `count`) and symmetry of one face, from a draw of its
/// own; patch 0 unturned when not `randomise`.
pub(super) fn patch_choice(
    count: usize,
    randomise: bool,
    rng: &mut dyn rand::Rng,
) -> (usize, Symmetry) {
    if !randomise || count == 0 {
        return (0, Symmetry::IDENTITY);
    }
    let r = rng.next_u64();
    if count.is_power_of_two() {
        return from_bits(r, count);
    }
    // The remainder of 61 bits: uniform up to count / 2^61.
    (
        ((r >> 3) % count as u64) as usize,
        Symmetry::from_index((r & 7) as u8),
    )
}

/// A choice from the low bits of `bits`: the symmetry from 3, the patch
/// from the next log2(`count`) (`count` a power of two).
#[inline]
fn from_bits(bits: u64, count: usize) -> (usize, Symmetry) {
    (
        ((bits >> 3) as usize) & (count - 1),
        Symmetry::from_index((bits & 7) as u8),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// Each face's patch and symmetry are uniform, and the 4 faces that
    /// share a draw are independent: the joint histogram of two of them
    /// passes a χ² test, as do each face's own (p = 0.001 bounds).
    #[test]
    fn choices_are_uniform_and_independent_across_faces() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
        let calls = 64_000usize;
        let mut symmetry = [[0usize; 8]; 12];
        let mut patch_bucket = [[0usize; 16]; 12];
        // Faces 0 and 1 share a draw; their symmetries jointly.
        let mut joint = [[0usize; 8]; 8];
        for _ in 0..calls {
            let c = patch_choices(1024, true, &mut rng);
            for (f, &(patch, s)) in c.iter().enumerate() {
                assert!(patch < 1024);
                symmetry[f][usize::from(s.index())] += 1;
                patch_bucket[f][patch / 64] += 1;
            }
            joint[usize::from(c[0].1.index())][usize::from(c[1].1.index())] += 1;
        }
        let chi2 = |counts: &[usize]| {
            let e = calls as f64 / counts.len() as f64;
            counts
                .iter()
                .map(|&c| (c as f64 - e).powi(2) / e)
                .sum::<f64>()
        };
        // χ² quantiles at p = 0.001: 7 dof 24.3, 15 dof 37.7, 63 dof 103.4.
        for f in 0..12 {
            assert!(chi2(&symmetry[f]) < 24.3, "face {f}: {:?}", symmetry[f]);
            assert!(
                chi2(&patch_bucket[f]) < 37.7,
                "face {f}: {:?}",
                patch_bucket[f]
            );
        }
        let flat: Vec<usize> = joint.iter().flatten().copied().collect();
        assert!(chi2(&flat) < 103.4, "{joint:?}");
    }

    /// The 12 choices come from 3 draws, and a deterministic call makes none.
    #[test]
    fn a_call_takes_three_draws_or_none() {
        let mut a = rand_pcg::Pcg64::seed_from_u64(5);
        let mut b = a.clone();
        let _ = patch_choices(1024, true, &mut a);
        for _ in 0..3 {
            let _ = rand::Rng::next_u64(&mut b);
        }
        assert_eq!(rand::Rng::next_u64(&mut a), rand::Rng::next_u64(&mut b));
        let mut c = b.clone();
        assert_eq!(
            patch_choices(1024, false, &mut b),
            [(0, Symmetry::IDENTITY); 12]
        );
        assert_eq!(rand::Rng::next_u64(&mut b), rand::Rng::next_u64(&mut c));
    }

    /// A count that is not a power of two takes the remainder of a draw
    /// per face, and every index is in range.
    #[test]
    fn other_counts_stay_in_range() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(2);
        let mut seen = [false; 5];
        for _ in 0..200 {
            for (patch, _) in patch_choices(5, true, &mut rng) {
                seen[patch] = true;
            }
        }
        assert!(seen.iter().all(|&s| s), "{seen:?}");
        assert_eq!(patch_choice(0, true, &mut rng).0, 0);
    }
}
