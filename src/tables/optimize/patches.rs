//! The test patches of the offline optimisation: which seed patches are
//! subdivided to which level ([`select_patches`]), and one patch's pieces at
//! one level with the thresholds the sampler would give them under a
//! working rank table ([`LevelPieces`]).
//!
//! Shallow levels use every seed patch: their structural indices are nearly
//! unique to their patch. Deep levels repeat the same few thousand indices in
//! every patch, so a quota of patches is enough there, topped up greedily
//! with every patch that brings an index no chosen patch has shown yet. The
//! index sets are propagated through the production table, without
//! geometry, so the selection is cheap.

use crate::structure::{StructuralIndex, children_of};
use crate::tables::RankTable;
use crate::tiling::{Pentomino, SeedPatch, TilingError, seed_patches};

/// The test patches of one level.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LevelPlan {
    /// Subdivision level.
    pub level: u8,
    /// Seed patches used, ascending.
    pub patches: Vec<usize>,
}

/// Chooses the patches per level `0..=max_level`: the first `quota[level]`
/// patches (of the first `patch_limit`) plus each later one that shows an
/// index not shown before at any level. Returns the plans and the number of
/// structural indices the plans show.
pub fn select_patches(
    max_level: u8,
    quota: &[usize],
    patch_limit: usize,
    index_count: usize,
) -> (Vec<LevelPlan>, usize) {
    let patches = &seed_patches()[..patch_limit.min(seed_patches().len())];
    let mut sets: Vec<Vec<StructuralIndex>> = patches
        .iter()
        .map(|p| {
            let mut s: Vec<_> = p.pieces.iter().map(|q| q.structural_index).collect();
            s.sort_unstable();
            s.dedup();
            s
        })
        .collect();
    let mut shown = vec![false; index_count];
    let mut shown_count = 0;
    let mut plans = Vec::new();
    for level in 0..=max_level {
        let q = quota.get(usize::from(level)).copied().unwrap_or(usize::MAX);
        let mut chosen = Vec::new();
        for (p, set) in sets.iter().enumerate() {
            let new = set
                .iter()
                .filter(|&&i| !shown.get(i as usize).copied().unwrap_or(true))
                .count();
            if p < q || new > 0 {
                chosen.push(p);
                for &i in set {
                    if let Some(s) = shown.get_mut(i as usize)
                        && !*s
                    {
                        *s = true;
                        shown_count += 1;
                    }
                }
            }
        }
        plans.push(LevelPlan {
            level,
            patches: chosen,
        });
        if level < max_level {
            for set in &mut sets {
                let mut next: Vec<_> = set.iter().flat_map(|&i| children_of(i)).collect();
                next.sort_unstable();
                next.dedup();
                *set = next;
            }
        }
    }
    (plans, shown_count)
}

/// One patch's pieces at one level, with their thresholds.
#[derive(Clone, Debug)]
pub struct LevelPieces {
    /// The pieces, in parent order (children of piece `i/4` of the level
    /// above, ordinal `i % 4`).
    pub pieces: Vec<Pentomino>,
    /// Each piece's parent's structural index (its own for level 0).
    pub parents: Vec<StructuralIndex>,
    /// Each piece's threshold as the sampler computes it, a 0.64
    /// fixed-point fraction: the newest code digit most significant, the
    /// root's rank least significant.
    pub thresholds: Vec<u64>,
}

/// The threshold offset of a root of rank `rank` (of 20) on the face of
/// rank 0, as in the sampler: `(rank·12)/240` as 0.64 fixed point.
pub fn root_offset(rank: u8) -> u64 {
    crate::sampler::polyomino::root_offset(rank, 0)
}

impl LevelPieces {
    /// Subdivides `patch` to `level`, with codes from `ranks`.
    pub fn build(patch: &SeedPatch, level: u8, ranks: &RankTable) -> Result<Self, TilingError> {
        let root_rank = crate::sampler::polyomino::root_ranks(patch);
        let mut pieces = patch.pieces.to_vec();
        let mut parents: Vec<_> = pieces.iter().map(|p| p.structural_index).collect();
        let mut thresholds: Vec<u64> = root_rank.iter().map(|&r| root_offset(r)).collect();
        for _ in 0..level {
            let mut next = Vec::with_capacity(pieces.len() * 4);
            let mut next_parents = Vec::with_capacity(pieces.len() * 4);
            let mut next_thresholds = Vec::with_capacity(pieces.len() * 4);
            for (p, &t) in pieces.iter().zip(&thresholds) {
                let children = p.children()?;
                for (o, c) in children.into_iter().enumerate() {
                    let digit = u64::from(ranks.digit(p.structural_index, o));
                    next.push(c);
                    next_parents.push(p.structural_index);
                    next_thresholds.push((digit << 62) | (t >> 2));
                }
            }
            pieces = next;
            parents = next_parents;
            thresholds = next_thresholds;
        }
        Ok(Self {
            pieces,
            parents,
            thresholds,
        })
    }

    /// Whether piece `i` is accepted at expected count `v ∈ (0, 1]` under the
    /// threshold shift `shift` (the sampler's rule).
    #[inline]
    pub fn accepted(&self, i: usize, v: f64, shift: u64) -> bool {
        let shifted = self.thresholds[i].wrapping_add(shift);
        (shifted as f64) < v * 18_446_744_073_709_551_616.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::structure::hierarchy;

    #[test]
    fn thresholds_match_the_sampler_codes() {
        // With the shipped ranks the optimiser's thresholds must be the
        // pieces' own code bits plus the root offset, as the sampler has them.
        let patch = &seed_patches()[3];
        let ranks = crate::tables::ranks();
        let root_rank = crate::sampler::polyomino::root_ranks(patch);
        let lp = LevelPieces::build(patch, 3, ranks).unwrap();
        assert_eq!(lp.pieces.len(), 20 * 64);
        for (i, p) in lp.pieces.iter().enumerate() {
            let root = root_rank[i / 64];
            assert_eq!(
                lp.thresholds[i],
                p.threshold_digits() + (root_offset(root) >> 6)
            );
        }
    }

    #[test]
    fn selection_covers_what_the_patches_show() {
        let n = hierarchy().index_count();
        let (plans, shown) = select_patches(2, &[4, 2, 1], 8, n);
        assert_eq!(plans.len(), 3);
        // Level 0 indices are nearly unique per patch, so all 8 are chosen.
        assert_eq!(plans[0].patches, (0..8).collect::<Vec<_>>());
        // Direct count of what those plans show.
        let mut all = std::collections::BTreeSet::new();
        for plan in &plans {
            for &p in &plan.patches {
                let lp =
                    LevelPieces::build(&seed_patches()[p], plan.level, &RankTable::identity(0))
                        .unwrap();
                all.extend(lp.pieces.iter().map(|q| q.structural_index));
            }
        }
        assert_eq!(all.len(), shown);
    }
}
