//! Void-and-cluster ranking of the 4 children of every structural index
//! (paper §3, after Ulichney 1993), adapted to our thresholds.
//!
//! A child's code digit decides when, within an octave, it is accepted: at
//! expected count `v` the accepted children are those whose threshold
//! window contains their digit. The sampler shifts all thresholds by one
//! random amount per call, so the window of digits is cyclic: `{c, c+1, …,
//! c+m−1} mod 4` for a random start `c`. A good ranking therefore makes
//! every cyclic window of `m = 1, 2, 3` digits a well-spread point set, not
//! just the windows starting at 0. The energy of a ranking is the
//! void-and-cluster energy, a Gaussian of the distance summed over every
//! pair of children that share a window, with the Gaussian's width set by
//! that window's density; clusters raise it, voids are what remain when it
//! is low.
//!
//! The digits of all occurrences of an index are one table row, so the
//! energy of a row is summed over every occurrence in the test patches; the
//! rows are improved by coordinate descent (each row takes the best of the
//! 24 permutations given the others, half of the rows per sweep, chosen by
//! a hash, so that neighbours do not flip together). Sums are integers, so
//! the result does not depend on how the work is split.

// The energies are small fixed-size matrices indexed by digit and ordinal;
// index loops say what they compute more plainly than iterator chains.
#![allow(clippy::needless_range_loop)]

use super::patches::{LevelPieces, LevelPlan};
use super::relax::torus_position;
use super::voronoi::wrap_offset;
use crate::tables::RankTable;
use crate::tiling::{SeedPatch, TilingError};
use glam::DVec2;

/// The fixed-point scale of the accumulated energies.
const FIXED: f64 = 1_048_576.0;

/// All 24 permutations of 0..4.
fn permutations() -> Vec<[u8; 4]> {
    let mut out = Vec::with_capacity(24);
    for a in 0..4u8 {
        for b in 0..4u8 {
            for c in 0..4u8 {
                for d in 0..4u8 {
                    let p = [a, b, c, d];
                    let mut seen = [false; 4];
                    p.iter().for_each(|&x| seen[usize::from(x)] = true);
                    if seen.iter().all(|&s| s) {
                        out.push(p);
                    }
                }
            }
        }
    }
    out
}

/// `WINDOWS[m − 1][a][b]`: how many of the 4 cyclic windows of `m` digits
/// contain both digits `a` and `b`.
fn window_counts() -> [[[f64; 4]; 4]; 3] {
    let mut w = [[[0.0; 4]; 4]; 3];
    for m in 1..=3usize {
        for c in 0..4usize {
            let inside = |d: usize| (d + 4 - c) % 4 < m;
            for a in 0..4 {
                for b in 0..4 {
                    if inside(a) && inside(b) {
                        w[m - 1][a][b] += 1.0;
                    }
                }
            }
        }
    }
    w
}

/// The Gaussian widths, in child cells, for windows of 1, 2, 3 digits: 0.8
/// of the mean spacing of a set with `m` children per parent (20 cells).
fn sigmas() -> [f64; 3] {
    [1.0, 2.0, 3.0].map(|m: f64| 0.8 * (20.0 / m).sqrt())
}

/// One parent index's accumulated energies: `cost[o][a]` is the energy of
/// giving child ordinal `o` digit `a` against the neighbours outside its
/// family; `pairs[p][m]` the Gaussian between sibling pair `p` for window
/// size `m + 1`; `count` the occurrences.
#[derive(Clone, Copy, Debug, Default)]
pub struct RowEnergy {
    cost: [[i64; 4]; 4],
    pairs: [[i64; 3]; 6],
    count: i64,
}

impl RowEnergy {
    /// Whether the row was seen in the test patches (it has an energy).
    pub fn seen(&self) -> bool {
        self.count > 0
    }
}

const PAIRS: [(usize, usize); 6] = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];

/// A bucket grid over the unit torus for radius queries.
struct Buckets {
    side: usize,
    start: Vec<u32>,
    order: Vec<u32>,
}

impl Buckets {
    fn new(points: &[[f64; 2]], bucket: f64) -> Self {
        let side = ((1.0 / bucket).floor() as usize).max(1);
        let cell = |p: [f64; 2]| {
            let x = ((p[0] * side as f64) as usize).min(side - 1);
            let y = ((p[1] * side as f64) as usize).min(side - 1);
            y * side + x
        };
        let mut start = vec![0u32; side * side + 1];
        for &p in points {
            start[cell(p) + 1] += 1;
        }
        for c in 0..side * side {
            start[c + 1] += start[c];
        }
        let mut cursor = start.clone();
        let mut order = vec![0u32; points.len()];
        for (i, &p) in points.iter().enumerate() {
            let c = cell(p);
            order[cursor[c] as usize] = i as u32;
            cursor[c] += 1;
        }
        Self { side, start, order }
    }

    /// Calls `f(j)` for every point in the 3×3 buckets around `p`
    /// (wrapping, each bucket once: with fewer than 3 buckets a side, the
    /// offsets −1 and +1 name one bucket). A bucket is at least the query
    /// radius wide, so these hold every point within it.
    fn around(&self, p: [f64; 2], mut f: impl FnMut(usize)) {
        let s = self.side as isize;
        let cx = ((p[0] * self.side as f64) as isize).min(s - 1);
        let cy = ((p[1] * self.side as f64) as isize).min(s - 1);
        // Until session 35 the reach was 0 below 3 buckets a side, which
        // left out every neighbour in the other buckets: at level 1 (the
        // radius 0.447 of the patch, 2 buckets a side) the ranking of the
        // roots' children saw half of its Gaussian weight.
        let reach = 1;
        let mut visited = [usize::MAX; 9];
        let mut n = 0;
        for dy in -reach..=reach {
            for dx in -reach..=reach {
                let c = ((cy + dy).rem_euclid(s) * s + (cx + dx).rem_euclid(s)) as usize;
                if visited[..n].contains(&c) {
                    continue;
                }
                visited[n] = c;
                n += 1;
                for k in self.start[c]..self.start[c + 1] {
                    f(self.order[k as usize] as usize);
                }
            }
        }
    }
}

/// The energies contributed by one patch's children at `level` (their
/// parents at `level − 1`), under the working digits `ranks` and positions
/// `uniform` (the one-column table).
pub fn patch_energies(
    patch: &SeedPatch,
    level: u8,
    ranks: &RankTable,
    uniform: &[DVec2],
) -> Result<Vec<(u32, RowEnergy)>, TilingError> {
    let layout = LevelPieces::build(patch, level, ranks)?;
    let pts: Vec<[f64; 2]> = layout
        .pieces
        .iter()
        .map(|p| torus_position(p, uniform[p.structural_index as usize]))
        .collect();
    let digits: Vec<u8> = (0..pts.len())
        .map(|i| ranks.digit(layout.parents[i], i % 4))
        .collect();
    let cell = 1.0 / (f64::from(crate::tiling::PATCH_SIDE) * f64::from(1u32 << level));
    let sig = sigmas().map(|s| s * cell);
    let radius = 2.5 * sig[0];
    let buckets = Buckets::new(&pts, radius.min(1.0));
    let w = window_counts();
    let gauss = |d2: f64| sig.map(|s| (-d2 / (2.0 * s * s)).exp());
    let mut out = Vec::with_capacity(pts.len() / 4);
    for family in 0..pts.len() / 4 {
        let mut e = RowEnergy {
            count: 1,
            ..RowEnergy::default()
        };
        let mut cost = [[0.0f64; 4]; 4];
        for o in 0..4 {
            let i = family * 4 + o;
            let p = pts[i];
            buckets.around(p, |j| {
                if j / 4 == family {
                    return;
                }
                let dx = wrap_offset(pts[j][0] - p[0]);
                let dy = wrap_offset(pts[j][1] - p[1]);
                let d2 = dx * dx + dy * dy;
                if d2 > radius * radius {
                    return;
                }
                let g = gauss(d2);
                let dj = usize::from(digits[j]);
                for (a, c) in cost[o].iter_mut().enumerate() {
                    *c += (0..3).map(|m| w[m][a][dj] * g[m]).sum::<f64>();
                }
            });
        }
        for (o, row) in cost.iter().enumerate() {
            for (a, &c) in row.iter().enumerate() {
                e.cost[o][a] = (c * FIXED).round() as i64;
            }
        }
        for (k, &(a, b)) in PAIRS.iter().enumerate() {
            let (pa, pb) = (pts[family * 4 + a], pts[family * 4 + b]);
            let dx = wrap_offset(pb[0] - pa[0]);
            let dy = wrap_offset(pb[1] - pa[1]);
            let g = gauss(dx * dx + dy * dy);
            for m in 0..3 {
                e.pairs[k][m] = (g[m] * FIXED).round() as i64;
            }
        }
        out.push((layout.parents[family * 4], e));
    }
    Ok(out)
}

/// Adds one row's energies into another.
pub fn add_energy(into: &mut RowEnergy, e: &RowEnergy) {
    for o in 0..4 {
        for a in 0..4 {
            into.cost[o][a] += e.cost[o][a];
        }
    }
    for k in 0..6 {
        for m in 0..3 {
            into.pairs[k][m] += e.pairs[k][m];
        }
    }
    into.count += e.count;
}

/// The energy of a row under the digits `perm` (child ordinal → digit), in
/// the fixed-point unit.
/// `w` is [`window_counts`], made once by the caller.
fn row_energy(e: &RowEnergy, perm: [u8; 4], w: &[[[f64; 4]; 4]; 3]) -> f64 {
    let mut total = 0.0;
    for (o, &a) in perm.iter().enumerate() {
        total += e.cost[o][usize::from(a)] as f64;
    }
    for (k, &(a, b)) in PAIRS.iter().enumerate() {
        let (da, db) = (usize::from(perm[a]), usize::from(perm[b]));
        for m in 0..3 {
            // Sibling terms are shared by both children, each counted once
            // from each side, as the neighbour terms are.
            total += 2.0 * w[m][da][db] * e.pairs[k][m] as f64;
        }
    }
    total
}

/// One coordinate-descent sweep: the rows selected by `(hash(row, sweep) &
/// 1) == 0` take their best permutation. Returns how many changed.
pub fn improve_rows(digits: &mut [[u8; 4]], energies: &[RowEnergy], sweep: u64) -> usize {
    let perms = permutations();
    let w = window_counts();
    let mut changed = 0;
    for (row, (d, e)) in digits.iter_mut().zip(energies).enumerate() {
        if e.count == 0 {
            continue;
        }
        let h = crate::tiling::generator::SplitMix64::new((row as u64) << 8 ^ sweep).next_u64();
        if h & 1 != 0 {
            continue;
        }
        let mut best = (row_energy(e, *d, &w), *d);
        for &p in &perms {
            let v = row_energy(e, p, &w);
            if v < best.0 {
                best = (v, p);
            }
        }
        if best.1 != *d {
            *d = best.1;
            changed += 1;
        }
    }
    changed
}

/// The jobs of one sweep: every (ranking patch, level ≥ 1) of the plans.
pub fn jobs(plans: &[LevelPlan]) -> Vec<(usize, u8)> {
    plans
        .iter()
        .filter(|p| p.level >= 1)
        .flat_map(|p| p.rank_patches.iter().map(move |&q| (q, p.level)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn window_counts_are_cyclic() {
        let w = window_counts();
        // A single digit is in m of the 4 windows of size m.
        for m in 1..=3 {
            for a in 0..4 {
                assert_eq!(w[m - 1][a][a], m as f64);
            }
        }
        // Windows of 1 never hold two digits; of 3, digits 0 and 2 share 2.
        assert_eq!(w[0][0][1], 0.0);
        assert_eq!(w[2][0][2], 2.0);
        assert_eq!(w[1][0][1], 1.0);
        assert_eq!(w[1][0][2], 0.0);
        assert_eq!(permutations().len(), 24);
    }

    /// The buckets find every point within the radius on the torus, as a
    /// search over all points does, at every bucket count from 1 to 20 a
    /// side: radius 0.447 is level 1's (2 buckets a side).
    #[test]
    fn buckets_find_every_point_within_the_radius() {
        let mut rng = crate::tiling::generator::SplitMix64::new(7);
        let mut unit = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        let points: Vec<[f64; 2]> = (0..80).map(|_| [unit(), unit()]).collect();
        for radius in [1.0, 0.6, 0.447, 0.34, 0.2, 0.05] {
            let buckets = Buckets::new(&points, radius);
            for &p in &points {
                let near = |q: &[f64; 2]| {
                    let (dx, dy) = (wrap_offset(q[0] - p[0]), wrap_offset(q[1] - p[1]));
                    dx * dx + dy * dy <= radius * radius
                };
                let mut found = Vec::new();
                buckets.around(p, |j| found.push(j));
                let mut unique = found.clone();
                unique.sort_unstable();
                unique.dedup();
                assert_eq!(unique.len(), found.len(), "a point visited twice");
                let want: Vec<usize> = (0..points.len()).filter(|&j| near(&points[j])).collect();
                let got: Vec<usize> = unique.into_iter().filter(|&j| near(&points[j])).collect();
                assert_eq!(got, want, "radius {radius}, point {p:?}");
            }
        }
    }

    #[test]
    fn the_best_row_separates_the_closest_siblings() {
        // Siblings 0 and 1 are very close, 2 and 3 far from everything: a
        // good ranking never puts 0 and 1 in adjacent digits (which share
        // the windows of 2), the cluster ends up split by a void.
        let mut e = RowEnergy {
            count: 1,
            ..RowEnergy::default()
        };
        e.pairs[0] = [1_000_000, 1_000_000, 1_000_000];
        let mut digits = vec![[0, 1, 2, 3]];
        // sweep 0 may skip the row by the hash; try a few sweeps.
        for s in 0..8 {
            improve_rows(&mut digits, &[e], s);
        }
        let d = digits[0];
        let gap = (i32::from(d[0]) - i32::from(d[1])).rem_euclid(4);
        assert_eq!(gap, 2, "digits {d:?}");
    }
}
