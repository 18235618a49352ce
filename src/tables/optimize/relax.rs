//! Lloyd relaxation of the position table (paper §3): lay every test patch
//! out with the current table, relax the accepted points of each patch
//! towards their Voronoi centroids on the patch's torus, and move each
//! table entry to the mean of its occurrences' centroids, expressed in the
//! pentomino's own frame and kept inside the P. Each accepted piece trains
//! the entry of its context column (its family's accepted siblings, or a
//! root's importance index; see [`crate::tables`]), the one the sampler
//! reads for it.
//!
//! The sums over occurrences are integers (positions in 1/2^32 of a cell),
//! so the result does not depend on how rayon splits the work.

use super::patches::LevelPieces;
use super::voronoi::voronoi_sums;
use crate::tables::{RankTable, family_context, root_context};
use crate::tiling::{Pentomino, SeedPatch, TilingError};
use glam::DVec2;

/// The fixed-point scale of the accumulated positions.
const FIXED: f64 = 4_294_967_296.0;

/// One density at which a patch is relaxed: the expected count `v` of every
/// piece (pieces are accepted by the sampler's threshold rule at `v`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Window {
    /// Expected count per piece; ≥ 1 accepts every piece.
    pub v: f64,
    /// Threshold shift.
    pub shift: u64,
}

/// Integer sums of one table entry's relaxed positions.
pub type EntrySums = [i64; 3];

/// A job's contribution: `(table slot, sums)` pairs.
pub type Contribution = Vec<(u32, EntrySums)>;

/// Keeps a canonical position inside the P, `margin` cells from its border:
/// unchanged if it is, else the nearest such point.
pub fn clamp_into_p(k: DVec2, margin: f64) -> DVec2 {
    let lo = DVec2::splat(margin);
    let square = k.clamp(lo, DVec2::splat(2.0 - margin));
    let column = k.clamp(lo, DVec2::new(1.0 - margin, 3.0 - margin));
    if square.distance_squared(k) <= column.distance_squared(k) {
        square
    } else {
        column
    }
}

/// The canonical-frame displacement of a patch-space offset `d` (in units
/// of the patch side) for piece `p`: the inverse (transposed) orientation,
/// in cells of the piece's level.
fn canonical_offset(p: &Pentomino, d: [f64; 2]) -> DVec2 {
    let m = p.orientation.matrix();
    let cells = f64::from(crate::tiling::PATCH_SIDE) * f64::from(1u32 << p.level);
    let (x, y) = (d[0] * cells, d[1] * cells);
    DVec2::new(
        f64::from(m[0]) * x + f64::from(m[2]) * y,
        f64::from(m[1]) * x + f64::from(m[3]) * y,
    )
}

/// The unit-torus position of a canonical point of piece `p`.
pub fn torus_position(p: &Pentomino, k: DVec2) -> [f64; 2] {
    let q = p.position(k.x, k.y) / crate::sampler::polyomino::frame::PATCH_UNITS;
    [q.x.rem_euclid(1.0), q.y.rem_euclid(1.0)]
}

/// Relaxes one patch at one level in each window: one Lloyd step of the
/// accepted points, from the positions `table[index · columns + context]`,
/// where the context is the piece's [`family_context`] (level ≥ 1) or
/// [`root_context`] (level 0), or 0 for a one-column table.
/// `raster_per_cell` raster points per cell side sample the Voronoi cells.
#[allow(clippy::too_many_arguments)]
pub fn relax_patch(
    patch: &SeedPatch,
    level: u8,
    ranks: &RankTable,
    table: &[DVec2],
    columns: usize,
    windows: &[Window],
    raster_per_cell: usize,
    seed: u64,
) -> Result<Contribution, TilingError> {
    let layout = LevelPieces::build(patch, level, ranks)?;
    let side = crate::tiling::PATCH_SIDE as usize * (1usize << level) * raster_per_cell;
    let mut out = Vec::new();
    let mut sites = Vec::new();
    let mut members = Vec::new();
    let mut accepted = Vec::with_capacity(layout.pieces.len());
    for (w, window) in windows.iter().enumerate() {
        sites.clear();
        members.clear();
        accepted.clear();
        accepted.extend(
            (0..layout.pieces.len())
                .map(|i| window.v >= 1.0 || layout.accepted(i, window.v, window.shift)),
        );
        for (i, p) in layout.pieces.iter().enumerate() {
            if accepted[i] {
                let context = if columns == 1 {
                    0
                } else {
                    trained_column(level, i, &accepted, window.v)
                };
                let slot = p.structural_index as usize * columns + context.min(columns - 1);
                let k = table[slot];
                sites.push(torus_position(p, k));
                members.push((i, slot, k));
            }
        }
        let sums = voronoi_sums(&sites, side, seed ^ (w as u64).wrapping_mul(0x9E37_79B9));
        for (&(i, slot, k), s) in members.iter().zip(&sums) {
            let Some(d) = s.centroid_offset() else {
                continue;
            };
            let moved = k + canonical_offset(&layout.pieces[i], d);
            out.push((
                slot as u32,
                [
                    (moved.x * FIXED).round() as i64,
                    (moved.y * FIXED).round() as i64,
                    1,
                ],
            ));
        }
    }
    Ok(out)
}

/// The column that piece `i` of a [`LevelPieces`] layout at `level` trains
/// when the pieces `accepted` are kept at expected count `v`: its
/// [`family_context`] (level ≥ 1; the layout is in parent order, so its
/// siblings are `i & !3 .. +4`), or a root's [`root_context`].
pub fn trained_column(level: u8, i: usize, accepted: &[bool], v: f64) -> usize {
    if level == 0 {
        return root_context(v);
    }
    let family = i & !3;
    let mask = (0..4).fold(0u8, |m, o| m | (u8::from(accepted[family + o]) << o));
    family_context(i & 3, mask)
}

/// Adds a contribution into the table-wide sums.
pub fn accumulate(sums: &mut [EntrySums], contribution: &Contribution) {
    for &(slot, s) in contribution {
        let a = &mut sums[slot as usize];
        a[0] += s[0];
        a[1] += s[1];
        a[2] += s[2];
    }
}

/// Moves every entry that has sums to their mean, kept inside the P; returns
/// which entries moved.
pub fn update(table: &mut [DVec2], sums: &[EntrySums], margin: f64) -> Vec<bool> {
    table
        .iter_mut()
        .zip(sums)
        .map(|(k, s)| {
            if s[2] == 0 {
                return false;
            }
            let n = s[2] as f64 * FIXED;
            *k = clamp_into_p(DVec2::new(s[0] as f64 / n, s[1] as f64 / n), margin);
            true
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tiling::pentomino::canonical_contains;
    use crate::tiling::seed_patches;

    #[test]
    fn clamping_keeps_inside_points_and_pulls_outside_ones_in() {
        let inside = DVec2::new(0.5, 2.5);
        assert_eq!(clamp_into_p(inside, 0.02), inside);
        for p in [
            DVec2::new(1.5, 2.5),
            DVec2::new(-1.0, 4.0),
            DVec2::new(3.0, 0.5),
        ] {
            let q = clamp_into_p(p, 0.02);
            assert!(canonical_contains(q.x, q.y), "{p} → {q}");
        }
        // The notch corner (1.5, 2.5) is equally far from both arms.
        assert!(clamp_into_p(DVec2::new(1.6, 2.2), 0.0).distance(DVec2::new(1.6, 2.0)) < 1e-12);
    }

    #[test]
    fn canonical_offsets_invert_the_orientation() {
        // A small patch-space step from a piece's point, mapped back to the
        // canonical frame, must land where the forward map sends it.
        let patch = &seed_patches()[0];
        for p in patch.pieces.iter().flat_map(|p| p.children().unwrap()) {
            let k = DVec2::new(0.6, 1.1);
            let a = torus_position(&p, k);
            let step = DVec2::new(0.03, -0.02);
            let b = torus_position(&p, k + step);
            let d = [b[0] - a[0], b[1] - a[1]];
            let back = canonical_offset(&p, d);
            assert!(back.distance(step) < 1e-9, "{back} vs {step}");
        }
    }

    #[test]
    fn relaxation_spreads_a_uniform_patch() {
        // All points at the centroid: one Lloyd step with all pieces accepted
        // moves entries, and the relaxed points are further from their
        // nearest neighbours on average.
        use crate::analysis::distance::nearest_neighbour_distances;
        let patch = &seed_patches()[5];
        let n = crate::structure::hierarchy().index_count();
        let mut table = vec![crate::tables::P_CENTROID; n];
        let ranks = RankTable::identity(n);
        let windows = [Window { v: 2.0, shift: 0 }];
        let layout = LevelPieces::build(patch, 2, &ranks).unwrap();
        let mean_nn = |t: &[DVec2]| {
            let pts: Vec<_> = layout
                .pieces
                .iter()
                .map(|p| torus_position(p, t[p.structural_index as usize]))
                .collect();
            let d = nearest_neighbour_distances(&pts).unwrap();
            d.iter().sum::<f64>() / d.len() as f64
        };
        let before = mean_nn(&table);
        for it in 0..4 {
            let c = relax_patch(patch, 2, &ranks, &table, 1, &windows, 4, it).unwrap();
            let mut sums = vec![[0i64; 3]; n];
            accumulate(&mut sums, &c);
            let moved = update(&mut table, &sums, 0.02);
            assert!(moved.iter().filter(|&&m| m).count() > 100);
        }
        let after = mean_nn(&table);
        assert!(after > before * 1.02, "mean NN {before} → {after}");
        for k in &table {
            assert!(canonical_contains(k.x, k.y));
        }
    }
}
