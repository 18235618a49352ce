//! How a terminal pentomino of expected count `v` is accepted: the paper's
//! thresholding of its base-4 code, or systematic sampling along the
//! traversal order.
//!
//! Both accept each terminal piece with probability exactly `v` over the
//! call's random shift `s`, so both are unbiased with the same weights. They
//! differ in the *joint* law of the accepted set:
//!
//! - [`Acceptance::Threshold`] (the paper): accept when `frac(code + s) < v`.
//!   Where `v` is constant, the accepted pieces are a window of the
//!   void-and-cluster ranking, which is what makes them blue noise; but where
//!   `v` varies, the windows of neighbouring pieces no longer fit together,
//!   and the number of samples a call returns fluctuates (on the courtyard
//!   probe, a standard deviation of 1.5 samples at n = 4 and 2.4 at
//!   n = 16). With the weight `1/(n·pdf)`, that fluctuation is error in
//!   every estimate.
//! - [`Acceptance::Systematic`]: the terminal pieces are laid end to end in
//!   traversal order (depth first, so each parent's children are
//!   consecutive and spatially together), each over a length `v`, and a
//!   piece is accepted once for every point of `s + ℤ` that falls in its
//!   length. The count is then `n` exactly on the sphere, and every stretch
//!   of the traversal carrying mass 1 holds exactly one sample: a
//!   stratification along the hierarchy, as systematic resampling along a
//!   space-filling curve, in place of the code thresholds.

/// The acceptance rule of terminal pentominoes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub enum Acceptance {
    /// The paper's code thresholds, shifted by the call's random offset.
    #[default]
    Threshold,
    /// Systematic sampling along the traversal order: exact counts.
    Systematic,
}

/// The running position of systematic acceptance within one call, kept as
/// its fractional part (the integer part is the count so far, which the
/// caller has), so that precision does not fall as the count grows.
#[derive(Clone, Copy, Debug)]
pub struct Systematic {
    fraction: f64,
}

impl Systematic {
    /// Starts at the call's shift `s ∈ [0, 1)`, a 0.64 fixed-point fraction.
    pub fn new(shift: u64) -> Self {
        Self {
            // 53 significant bits, so that the start stays below 1.
            fraction: (shift >> 11) as f64 * (1.0 / (1u64 << 53) as f64),
        }
    }

    /// Lays the next terminal piece (expected count `v ≥ 0`) and returns how
    /// many points of `s + ℤ` fall in it: `floor(c + v) − floor(c)`.
    #[inline]
    pub fn accept(&mut self, v: f64) -> usize {
        let end = self.fraction + v;
        if end < 1.0 {
            // The common case, kept off the float–integer round trip so that
            // the chain from piece to piece is one addition.
            self.fraction = end;
            return 0;
        }
        // `end ≥ 1`, so truncation is the floor.
        let count = end as usize;
        self.fraction = end - count as f64;
        count
    }
    /// Lays a piece of expected count `v` that takes no sample, if it takes
    /// none: the same arithmetic as [`Systematic::accept`] returning 0, so a
    /// caller may pass over the piece instead of visiting it. `false` (and
    /// nothing changed) if a point of `s + ℤ` falls in it.
    #[inline]
    pub fn pass(&mut self, v: f64) -> bool {
        let end = self.fraction + v;
        if end < 1.0 {
            self.fraction = end;
            true
        } else {
            false
        }
    }

    /// [`Systematic::skip`] for a region whose count `v` is known only up to
    /// an absolute `slack` as well (a difference of sums, as the rest of a
    /// face is): skipped only when `v + slack` holds no point either.
    #[inline]
    pub fn skip_within(&mut self, v: f64, slack: f64) -> bool {
        // The margin is relative for large v, absolute (a few ulps of 1) for
        // tiny ones.
        if self.fraction + v * (1.0 + 1e-9) + slack + 4.0 * f64::EPSILON < 1.0 {
            self.fraction += v.max(0.0);
            true
        } else {
            false
        }
    }

    /// Passes over a whole region of expected count `v` (the sum of its
    /// terminal pieces' counts, known only up to round-off) when no point of
    /// `s + ℤ` can fall in it, without visiting its pieces: `true` if it was
    /// skipped. The margin covers the round-off between `v` and the pieces'
    /// own sum, so a skipped region really holds no sample.
    #[inline]
    pub fn skip(&mut self, v: f64) -> bool {
        self.skip_within(v, 0.0)
    }
}

/// Under the thresholds, the ranks (bit `r` for rank `r` of 20) of a face's
/// roots that the shifted thresholds may keep, when no root there can hold
/// `v_bound` samples or more; `None` when `v_bound ≥ 1` (a root may then be
/// subdivided, which no threshold decides).
///
/// A terminal root of count `v` and threshold offset `o` is kept when
/// `(o + shift) as f64 < v·2^64` (`Call::threshold_count`; a root's code
/// digits are 0). With `v ≤ v_bound`, a root whose shifted offset `x` is at
/// least `limit` fails that test, whatever its `v`: `limit` is
/// `floor(v_bound·2^64) + 1`, at least `v_bound·2^64`, and rounding to f64
/// is monotone, so `x as f64 ≥ limit as f64 ≥ v_bound·2^64 ≥ v·2^64`. The
/// threshold offsets depend on the rank and the face's rank alone, so the
/// ranks kept are known before the face's patch is read, and a face with
/// none is passed over (at n = 4, most of the 12).
pub fn threshold_root_ranks(v_bound: f64, shift: u64, offset: impl Fn(u8) -> u64) -> Option<u32> {
    const TWO_64: f64 = 18_446_744_073_709_551_616.0;
    // `None` for a NaN bound too.
    if v_bound.partial_cmp(&1.0) != Some(std::cmp::Ordering::Less) {
        return None;
    }
    // v_bound·2^64 < 2^64 here, so the truncation is exact and the +1 stays
    // in range (a negative bound truncates to 0: no rank is kept).
    let limit = (v_bound * TWO_64) as u64 + 1;
    Some((0..20u8).fold(0, |mask, rank| {
        mask | u32::from(offset(rank).wrapping_add(shift) < limit) << rank
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn threshold_root_ranks_holds_every_rank_a_bounded_root_can_take() {
        // Every rank whose shifted offset passes the thresholds' test for
        // some v ≤ v_bound is in the mask: v_bound itself is the largest.
        const TWO_64: f64 = 18_446_744_073_709_551_616.0;
        let offset = |rank: u8| crate::sampler::polyomino::root_offset(rank, 7);
        let mut state = 0x1234_5678_u64;
        let (mut some, mut none) = (0, 0);
        for i in 0..20_000 {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            let shift = if i % 7 == 0 { 0 } else { state };
            let v_bound = match i % 4 {
                0 => (state >> 11) as f64 / (1u64 << 53) as f64,
                1 => (state >> 40) as f64 / (1u64 << 30) as f64, // ≈ 1e-9..0.016
                2 => 1.0 - f64::EPSILON / 2.0 * (i % 3) as f64,
                _ => 0.0,
            };
            let Some(mask) = threshold_root_ranks(v_bound, shift, offset) else {
                assert!(v_bound >= 1.0);
                continue;
            };
            for rank in 0..20u8 {
                let shifted = offset(rank).wrapping_add(shift) as f64;
                if shifted < v_bound * TWO_64 {
                    assert!(mask & 1 << rank != 0, "rank {rank}, {v_bound}, {shift}");
                }
            }
            some += usize::from(mask != 0);
            none += usize::from(mask == 0);
        }
        assert!(some > 1000 && none > 1000, "{some} {none}");
        assert_eq!(threshold_root_ranks(1.0, 5, offset), None);
        assert_eq!(threshold_root_ranks(f64::NAN, 5, offset), None);
        assert_eq!(threshold_root_ranks(-1.0, 5, offset), Some(0));
    }

    #[test]
    fn a_skipped_region_holds_no_sample_and_advances_the_position() {
        let pieces = [0.1, 0.25, 0.2];
        let sum: f64 = pieces.iter().sum();
        let (mut skipped, mut close_calls) = (0, 0);
        for k in 0..4000u64 {
            let shift = k.wrapping_mul(0x9E37_79B9_7F4A_7C15);
            // The region's mass as the caller knows it: the pieces' sum up
            // to round-off, either way.
            let total = sum * (1.0 + if k % 2 == 0 { 1e-13 } else { -1e-13 });
            let (mut visited, mut skipping) = (Systematic::new(shift), Systematic::new(shift));
            let count: usize = pieces.iter().map(|&v| visited.accept(v)).sum();
            if skipping.skip(total) {
                skipped += 1;
                assert_eq!(count, 0, "shift {shift}: a skipped region had a sample");
                assert!((skipping.fraction - visited.fraction).abs() < 1e-12);
            } else if count == 0 {
                // Not skipped though empty: only within the margin of 1.
                assert!(visited.fraction > 1.0 - 1e-8, "{}", visited.fraction);
                close_calls += 1;
            }
        }
        // About 1 − 0.55 of the shifts leave room for the region.
        assert!((1600..2000).contains(&skipped), "{skipped}");
        assert!(close_calls < 4, "{close_calls}");
    }

    #[test]
    fn skipping_within_a_slack_never_skips_a_sample() {
        // The rest of a face, known as the face's total minus the pieces laid
        // so far: off from the rest's own sum by up to the slack.
        let pieces = [0.05, 0.125, 0.3, 0.0625];
        let rest: f64 = pieces.iter().sum();
        let slack = 1e-3;
        let (mut skipped, mut refused_in_slack) = (0, 0);
        for k in 0..4000u64 {
            let shift = k.wrapping_mul(0x9E37_79B9_7F4A_7C15);
            let known = rest + slack * ((k % 5) as f64 / 2.0 - 1.0);
            let (mut visited, mut skipping) = (Systematic::new(shift), Systematic::new(shift));
            let count: usize = pieces.iter().map(|&v| visited.accept(v)).sum();
            if skipping.skip_within(known, slack) {
                skipped += 1;
                assert_eq!(count, 0, "shift {shift}: a skipped rest held a sample");
                assert!((skipping.fraction - visited.fraction).abs() <= slack + 1e-12);
            } else if count == 0 {
                assert!(visited.fraction > 1.0 - 3.0 * slack, "{}", visited.fraction);
                refused_in_slack += 1;
            }
        }
        // The rest is 0.5375 of the unit: about 46 % of the shifts skip it.
        assert!((1700..2000).contains(&skipped), "{skipped}");
        assert!(refused_in_slack < 40, "{refused_in_slack}");
    }

    #[test]
    fn passing_over_a_piece_is_visiting_it_when_it_takes_no_sample() {
        for k in 0..2000u64 {
            let start = Systematic::new(k.wrapping_mul(0x9E37_79B9_7F4A_7C15));
            let v = (k % 97) as f64 / 97.0;
            let (mut passed, mut visited) = (start, start);
            let count = visited.accept(v);
            assert_eq!(passed.pass(v), count == 0);
            if count == 0 {
                assert_eq!(passed.fraction.to_bits(), visited.fraction.to_bits());
            } else {
                assert_eq!(passed.fraction.to_bits(), start.fraction.to_bits());
            }
        }
    }

    #[test]
    fn systematic_counts_are_exact_and_each_piece_has_probability_v() {
        let v = [0.3, 0.05, 0.7, 0.45, 0.5, 1.6, 0.4];
        let total: f64 = v.iter().sum(); // 4.0
        let shifts = 4096u64;
        let mut hits = [0u64; 7];
        for k in 0..shifts {
            let mut s = Systematic::new((k << 52) + (1 << 51));
            let counts: Vec<usize> = v.iter().map(|&x| s.accept(x)).collect();
            assert_eq!(counts.iter().sum::<usize>(), total.round() as usize);
            for (h, c) in hits.iter_mut().zip(&counts) {
                *h += *c as u64;
            }
        }
        for (h, &x) in hits.iter().zip(&v) {
            let mean = *h as f64 / shifts as f64;
            assert!((mean - x).abs() < 1e-3, "{mean} vs {x}");
        }
    }
}
