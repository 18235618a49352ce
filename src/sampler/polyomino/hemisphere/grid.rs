//! The energy above the horizon of a normal, tabulated on a grid of normals
//! and interpolated: the part of the map whose energy above a horizon varies
//! smoothly with the normal (the hot spots, which make it jump, are summed
//! exactly by [`super::hot`]).

use super::descent::HorizonDescent;
use crate::probe::{fast_acos, fast_atan2};
use glam::DVec3;

/// Energy above the horizon on a latitude-longitude grid of normals in the
/// HEALPix frame, interpolated by Catmull–Rom splines in (θ, φ). The grid has
/// rows at θ = jπ/64 (the poles included, so the world's ±Y normals — floors
/// and ceilings — are exact nodes) and columns at φ = iπ/64, so the world's
/// ±X and ±Z normals are nodes too.
#[derive(Clone, Debug)]
pub struct NormalGrid {
    /// `energy[row * COLS + col]`.
    energy: Vec<f64>,
}

const ROWS: usize = 65;
const COLS: usize = 128;

/// Below this fraction of the map's energy, a node is not derived from its
/// antipode's energy (see [`NormalGrid::build`]): the difference would be
/// mostly the round-off of the sums, about 1e-15 of the total.
const DERIVED_FLOOR: f64 = 1e-9;

fn grid_normal(row: usize, col: usize) -> DVec3 {
    let theta = row as f64 * std::f64::consts::PI / (ROWS - 1) as f64;
    let phi = col as f64 * std::f64::consts::TAU / COLS as f64;
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    DVec3::new(st * cp, st * sp, ct)
}

/// Catmull–Rom weights of the nodes at −1, 0, 1, 2 for a point at `t` in
/// [0, 1] between nodes 0 and 1. They sum to 1, so a constant is exact.
fn catmull_rom(t: f64) -> [f64; 4] {
    let t2 = t * t;
    let t3 = t2 * t;
    [
        0.5 * (-t3 + 2.0 * t2 - t),
        0.5 * (3.0 * t3 - 5.0 * t2 + 2.0),
        0.5 * (-3.0 * t3 + 4.0 * t2 + t),
        0.5 * (t3 - t2),
    ]
}

impl NormalGrid {
    /// Tabulates the energy above each grid normal's horizon by `descent`.
    ///
    /// `parallel` spreads the normals over rayon's threads. The sampler's
    /// lazy build inside a `OnceLock` is serial on purpose: it often runs
    /// from a rayon task, and a rayon join in there lets the waiting worker
    /// steal a task that re-enters the same lock and waits for itself (the
    /// regression test is in `tests/stress_sampler.rs`). The result is the
    /// same either way.
    ///
    /// Half the nodes are descended. The node at (64 − row, col + 64) is the
    /// antipode of (row, col), and the energies above two opposite horizons
    /// add up to the whole map's (the descent's half weight on the horizon
    /// is symmetric too), so the second half is the total minus its
    /// antipode's energy. That difference is left to round-off only where
    /// it is tiny beside the total (an antipode with nearly everything
    /// above it); there, below `DERIVED_FLOOR` (1e-9) of the total, the node is
    /// descended after all, so that a horizon with nothing above it still
    /// reads exactly 0.
    pub fn build(descent: &HorizonDescent<'_>, parallel: bool) -> Self {
        let energy_above = |k: usize| descent.above(grid_normal(k / COLS, k % COLS));
        // The nodes descended: the rows above the equator and the first half
        // of the equator's, in node order (row-major), so the first `half`.
        let half = (ROWS / 2) * COLS + COLS / 2;
        let mut energy: Vec<f64> = if parallel {
            use rayon::prelude::*;
            (0..half).into_par_iter().map(energy_above).collect()
        } else {
            (0..half).map(energy_above).collect()
        };
        let total = descent.total();
        let derived = |k: usize, energy: &[f64]| {
            let (row, col) = (k / COLS, k % COLS);
            let antipode = (ROWS - 1 - row) * COLS + (col + COLS / 2) % COLS;
            let rest = total - energy[antipode];
            if rest >= DERIVED_FLOOR * total {
                rest
            } else {
                energy_above(k)
            }
        };
        for k in half..ROWS * COLS {
            let e = derived(k, &energy);
            energy.push(e);
        }
        Self { energy }
    }

    /// The node at `row` (extended past the poles: row −1 is row 1 seen
    /// across the pole, half a turn round) and `col` (any integer).
    fn node(&self, row: isize, col: isize) -> f64 {
        let last = (ROWS - 1) as isize;
        let (row, col) = if row < 0 {
            (-row, col + (COLS / 2) as isize)
        } else if row > last {
            (2 * last - row, col + (COLS / 2) as isize)
        } else {
            (row, col)
        };
        self.energy[row as usize * COLS + col.rem_euclid(COLS as isize) as usize]
    }

    /// The grid coordinates (row, column) of the unit normal `n`.
    fn coordinates(n: DVec3) -> (f64, f64) {
        // The polynomial angles (1e-8 rad, on a grid of 2.8°): libm's
        // `acos` and `atan2` were 2 % of an n = 4 hemisphere call.
        let theta = fast_acos(n.z.clamp(-1.0, 1.0));
        let mut phi = if n.x == 0.0 && n.y == 0.0 {
            0.0 // a pole: every column is the same normal
        } else {
            fast_atan2(n.y, n.x)
        };
        if phi < 0.0 {
            phi += std::f64::consts::TAU;
        }
        let r = (theta / std::f64::consts::PI * (ROWS - 1) as f64).clamp(0.0, (ROWS - 1) as f64);
        (r, phi / std::f64::consts::TAU * COLS as f64)
    }

    /// The tabulated energy above the horizon of the unit normal `n`
    /// (HEALPix frame), never negative: a spline may undershoot near 0.
    pub fn above(&self, n: DVec3) -> f64 {
        let (r, c) = Self::coordinates(n);
        let r0 = (r as usize).min(ROWS - 2);
        let c0 = c.floor();
        let wr = catmull_rom(r - r0 as f64);
        let wc = catmull_rom((c - c0).clamp(0.0, 1.0));
        let (r0, c0) = (r0 as isize, c0 as isize);
        let mut sum = 0.0;
        for (i, wr) in wr.iter().enumerate() {
            let row = r0 - 1 + i as isize;
            let line: f64 = wc
                .iter()
                .enumerate()
                .map(|(j, wc)| wc * self.node(row, c0 - 1 + j as isize))
                .sum();
            sum += wr * line;
        }
        sum.max(0.0)
    }

    /// The tabulated energy, bilinear in (θ, φ) (for comparison).
    #[cfg(test)]
    pub fn above_bilinear(&self, n: DVec3) -> f64 {
        let (r, c) = Self::coordinates(n);
        let r0 = (r as usize).min(ROWS - 2);
        let fr = r - r0 as f64;
        let c0 = c.floor();
        let fc = (c - c0).clamp(0.0, 1.0);
        let (r0, c0) = (r0 as isize, c0 as isize);
        let lo = self.node(r0, c0) + fc * (self.node(r0, c0 + 1) - self.node(r0, c0));
        let hi = self.node(r0 + 1, c0) + fc * (self.node(r0 + 1, c0 + 1) - self.node(r0 + 1, c0));
        lo + fr * (hi - lo)
    }
}

#[cfg(test)]
mod tests {
    use super::super::descent::centre_weight;
    use super::super::pyramid;
    use super::*;

    /// A smooth, lopsided energy: brighter towards +x and +z.
    fn energy(depth: u8) -> impl Fn(u64) -> f64 + Sync {
        move |i| {
            let c = healpix::center(depth, i).unwrap();
            (1.0 + 0.8 * c.x + 0.5 * c.z).max(0.0) * healpix::cell_solid_angle(depth)
        }
    }

    #[test]
    fn interpolated_energy_matches_brute_force_for_arbitrary_normals() {
        let levels = pyramid((0..healpix::n_cells(7)).map(energy(7)).collect());
        let descent = HorizonDescent::new(&levels);
        let grid = NormalGrid::build(&descent, true);
        // The serial build (the sampler's lazy one) gives the same grid.
        let serial = NormalGrid::build(&descent, false);
        assert!(
            grid.energy
                .iter()
                .zip(&serial.energy)
                .all(|(a, b)| a.to_bits() == b.to_bits()),
            "parallel and serial builds differ"
        );
        let fine = 9u8;
        let e = energy(fine);
        // Both poles (where the polynomial atan2 is undefined, and where the
        // spline reaches across the pole), a normal in the x-z plane and
        // arbitrary ones.
        for n in [
            DVec3::Z,
            DVec3::NEG_Z,
            DVec3::new(0.01, 0.02, 1.0).normalize(),
            DVec3::new(-0.02, 0.01, -1.0).normalize(),
            DVec3::new(-0.6, 0.0, 0.8),
            DVec3::new(0.3, -0.2, 0.93).normalize(),
            DVec3::new(1.0, 1.0, 1.0).normalize(),
            DVec3::new(-0.7, 0.1, -0.2).normalize(),
        ] {
            let truth: f64 = (0..healpix::n_cells(fine))
                .map(|i| centre_weight(healpix::center(fine, i).unwrap().dot(n)) * e(i))
                .sum();
            let spline = grid.above(n);
            let bilinear = grid.above_bilinear(n);
            println!(
                "{n}: spline {:+.2e}, bilinear {:+.2e}",
                spline / truth - 1.0,
                bilinear / truth - 1.0
            );
            assert!(
                (spline - truth).abs() < 1e-4 * truth,
                "{n}: {spline} vs {truth}"
            );
            assert!(
                (bilinear - truth).abs() < 5e-4 * truth,
                "{n}: {bilinear} vs {truth}"
            );
        }
    }

    /// The nodes derived from their antipodes equal a descent of their own
    /// up to round-off of the total; and where nothing is above a node's
    /// horizon (a map black below the equator, seen by normals pointing
    /// down), the node is exactly 0, not round-off.
    #[test]
    fn nodes_derived_from_their_antipodes_match_their_own_descent() {
        let lopsided = pyramid((0..healpix::n_cells(6)).map(energy(6)).collect());
        let upper_only = pyramid(
            (0..healpix::n_cells(6))
                .map(|i| {
                    let z = healpix::center(6, i).unwrap().z;
                    // Uneven values, whose partial sums round.
                    let v = (i.wrapping_mul(2_654_435_761) % 1000) as f64 / 7.0 + 0.3;
                    if z > 0.0 { v } else { 0.0 }
                })
                .collect(),
        );
        for levels in [&lopsided, &upper_only] {
            let descent = HorizonDescent::new(levels);
            let grid = NormalGrid::build(&descent, false);
            let total = descent.total();
            let mut worst = 0.0f64;
            for k in 0..ROWS * COLS {
                let own = descent.above(grid_normal(k / COLS, k % COLS));
                worst = worst.max((grid.energy[k] - own).abs());
                if own == 0.0 {
                    assert_eq!(grid.energy[k], 0.0, "node {k}");
                }
            }
            assert!(worst <= 1e-12 * total, "{worst} of {total}");
        }
        // The upper-only map seen from the south pole: nothing above.
        let descent = HorizonDescent::new(&upper_only);
        let grid = NormalGrid::build(&descent, false);
        assert!((0..COLS).all(|c| grid.energy[(ROWS - 1) * COLS + c] == 0.0));
        assert_eq!(grid.above(DVec3::NEG_Z), 0.0);
    }

    #[test]
    fn catmull_rom_weights_sum_to_one_and_interpolate_the_nodes() {
        for t in [0.0, 0.25, 0.5, 0.9, 1.0] {
            let w = catmull_rom(t);
            assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-15, "{t}: {w:?}");
        }
        assert_eq!(catmull_rom(0.0), [0.0, 1.0, 0.0, 0.0]);
        assert_eq!(catmull_rom(1.0), [0.0, 0.0, 1.0, 0.0]);
    }
}
