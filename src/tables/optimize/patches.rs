//! The test patches of the offline optimisation: which seed patches are
//! subdivided to which level ([`select_patches`]), and one patch's pieces at
//! one level with the thresholds the sampler would give them under a
//! working rank table ([`LevelPieces`]).
//!
//! Shallow levels use every seed patch: their structural indices are nearly
//! unique to their patch. Deep levels repeat the same few thousand indices in
//! every patch, so a quota of patches is enough there, topped up greedily
//! with every patch that brings an index no chosen patch has shown yet. The
//! ranking needs more: a row is ranked from the children of its index's
//! pieces, so each level's ranking also takes every patch whose pieces one
//! level up hold an index no ranking patch has had as a parent yet. The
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
    /// Seed patches whose pieces at this level rank their parents' rows
    /// (level ≥ 1; empty at level 0), ascending: `patches` and those whose
    /// pieces one level up hold an index not yet ranked.
    pub rank_patches: Vec<usize>,
}

/// Chooses the patches per level `0..=max_level`: the first `quota[level]`
/// patches (of the first `patch_limit`) plus each later one that shows an
/// index not shown before at any level; for the ranking, those plus each
/// one with a piece one level up whose index has not been a ranked parent
/// yet. Returns the plans and the number of structural indices the plans
/// show. (Until session 35 the ranking took `patches` only, and 2,861 rows
/// of the shipped table were never ranked.)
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
    let mut ranked = vec![false; index_count];
    let mut shown_count = 0;
    let mut plans = Vec::new();
    // The index sets of the level above (the parents), for the ranking.
    let mut parent_sets: Vec<Vec<StructuralIndex>> = Vec::new();
    let unmarked = |marks: &[bool], set: &[StructuralIndex]| {
        set.iter()
            .any(|&i| !marks.get(i as usize).copied().unwrap_or(true))
    };
    let mark = |marks: &mut [bool], set: &[StructuralIndex]| {
        let mut newly = 0;
        for &i in set {
            if let Some(m) = marks.get_mut(i as usize)
                && !*m
            {
                *m = true;
                newly += 1;
            }
        }
        newly
    };
    for level in 0..=max_level {
        // Past the quota's list, its last entry (deep levels repeat the
        // same indices; every patch there would take days).
        let q = quota
            .get(usize::from(level))
            .or(quota.last())
            .copied()
            .unwrap_or(usize::MAX);
        let (mut chosen, mut rank_patches) = (Vec::new(), Vec::new());
        for (p, set) in sets.iter().enumerate() {
            let shows_new = unmarked(&shown, set);
            let ranks_new = level >= 1 && unmarked(&ranked, &parent_sets[p]);
            if p < q || shows_new {
                chosen.push(p);
                shown_count += mark(&mut shown, set);
            }
            if level >= 1 && (p < q || shows_new || ranks_new) {
                rank_patches.push(p);
                mark(&mut ranked, &parent_sets[p]);
            }
        }
        plans.push(LevelPlan {
            level,
            patches: chosen,
            rank_patches,
        });
        if level < max_level {
            let next_sets = sets
                .iter()
                .map(|set| {
                    let mut next: Vec<_> = set.iter().flat_map(|&i| children_of(i)).collect();
                    next.sort_unstable();
                    next.dedup();
                    next
                })
                .collect();
            parent_sets = std::mem::replace(&mut sets, next_sets);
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

    /// Every index shown above the deepest level is ranked: some ranking
    /// patch has it as a parent one level down. Before session 35 the
    /// ranking took only the patches chosen for showing, and left rows out.
    #[test]
    fn the_ranking_sees_every_parent_above_the_deepest_level() {
        let n = hierarchy().index_count();
        let (plans, _) = select_patches(4, &[48, 8, 2, 1, 1], 96, n);
        let pieces = |p: usize, level: u8| {
            LevelPieces::build(&seed_patches()[p], level, &RankTable::identity(0)).unwrap()
        };
        let mut parents_shown = std::collections::BTreeSet::new();
        for plan in &plans[..plans.len() - 1] {
            for &p in &plan.patches {
                parents_shown.extend(
                    pieces(p, plan.level)
                        .pieces
                        .iter()
                        .map(|q| q.structural_index),
                );
            }
        }
        let mut ranked = std::collections::BTreeSet::new();
        for plan in &plans[1..] {
            assert!(plan.patches.iter().all(|p| plan.rank_patches.contains(p)));
            for &p in &plan.rank_patches {
                ranked.extend(pieces(p, plan.level).parents);
            }
        }
        assert!(plans[0].rank_patches.is_empty());
        let missing = parents_shown.difference(&ranked).count();
        assert_eq!(missing, 0, "{missing} rows never ranked");
        // The configuration leaves rows out without the top-up.
        let extra: usize = plans
            .iter()
            .map(|p| p.rank_patches.len().saturating_sub(p.patches.len()))
            .sum();
        assert!(extra > 0, "the test should need the top-up");
    }
}
