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

/// Quadratic Lagrange weights of the nodes at 0, 1, 2 for a point at `t`.
fn quadratic(t: f64) -> [f64; 3] {
    [
        0.5 * (t - 1.0) * (t - 2.0),
        t * (2.0 - t),
        0.5 * t * (t - 1.0),
    ]
}

/// The weights of rows `r0 − 1 ..= r0 + 2` for a point `t` past row `r0`,
/// and whether they weight the rows' squares: Catmull–Rom, but for the two
/// intervals that touch a pole, a quadratic through the pole and the next
/// two rows on the same side, of the squares.
///
/// The energy above is often not smooth across a pole. On a sky lit above
/// the horizon and black below, the energy above a normal tilted by α from
/// straight down is about 2α (α/π of the whole), whichever way it tilts: a
/// cone, its tip rounded over about half a map cell, which the spline
/// reaching across the pole missed by up to 40 % within 2° of −Y (session
/// 36's review). Along one column from the pole it is smooth, and its
/// square is nearly quadratic even at the tip (`f² ≈ f₀² + 4α²`), while the
/// square of any smooth positive function is as smooth.
fn row_weights(r0: usize, t: f64) -> ([f64; 4], bool) {
    if r0 == 0 {
        let [w0, w1, w2] = quadratic(t);
        ([0.0, w0, w1, w2], true)
    } else if r0 == ROWS - 2 {
        let [w0, w1, w2] = quadratic(1.0 - t);
        ([w2, w1, w0, 0.0], true)
    } else {
        (catmull_rom(t), false)
    }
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

    /// Replaces the pole nodes' energies (rows 0 and the last, every
    /// column) by `[above +z, above −z]`.
    pub fn set_poles(&mut self, poles: [f64; 2]) {
        for col in 0..COLS {
            self.energy[col] = poles[0];
            self.energy[(ROWS - 1) * COLS + col] = poles[1];
        }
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
        self.above_with(n, row_weights)
    }

    /// [`Self::above`] with the rows weighted by `row_weights(r0, t)`:
    /// each row is interpolated along φ by Catmull–Rom, then the rows (or
    /// their squares) are weighted, so that the result is continuous where
    /// a polar interval meets the next.
    fn above_with(&self, n: DVec3, row_weights: impl Fn(usize, f64) -> ([f64; 4], bool)) -> f64 {
        let (r, c) = Self::coordinates(n);
        let r0 = (r as usize).min(ROWS - 2);
        let c0 = c.floor();
        let (wr, squares) = row_weights(r0, r - r0 as f64);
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
            sum += if squares { wr * line * line } else { wr * line };
        }
        if squares {
            sum.max(0.0).sqrt()
        } else {
            sum.max(0.0)
        }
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

    /// A map lit evenly above the equator and black below, seen by normals
    /// within 3° of either pole: the energy above is a cone about the south
    /// pole (about α/π of the whole at a tilt α), which the spline across
    /// the pole rounded off (by 30 % here, 40 % in session 36's review of
    /// the sampler); against the map's cells, each evenly lit, by 16 cells
    /// two levels finer.
    #[test]
    fn the_energy_above_keeps_its_cone_at_a_pole() {
        let depth = 7u8;
        let omega = healpix::cell_solid_angle(depth);
        let upper: Vec<f64> = (0..healpix::n_cells(depth))
            .map(|i| centre_weight(healpix::center(depth, i).unwrap().z) * omega)
            .collect();
        let levels = pyramid(upper.clone());
        let grid = NormalGrid::build(&HorizonDescent::new(&levels), true);
        let fine = depth + 2;
        let cells: Vec<(DVec3, f64)> = (0..healpix::n_cells(fine))
            .map(|f| {
                (
                    healpix::center(fine, f).unwrap(),
                    upper[(f / 16) as usize] / 16.0,
                )
            })
            .filter(|c| c.1 > 0.0)
            .collect();
        // The worst within 0.5° (a cell and a bit: the tip), the worst
        // beyond, and the worst of the spline across the pole.
        let (mut tip, mut worst, mut worst_across) = (0.0f64, 0.0f64, 0.0f64);
        for degrees in [0.3, 0.7, 1.2, 2.0, 2.6, 3.0] {
            let alpha = f64::to_radians(degrees);
            for k in 0..8 {
                let phi = 0.3 + k as f64 * std::f64::consts::FRAC_PI_4;
                let tilt = DVec3::new(alpha.sin() * phi.cos(), alpha.sin() * phi.sin(), 0.0);
                for n in [tilt - alpha.cos() * DVec3::Z, tilt + alpha.cos() * DVec3::Z] {
                    let truth: f64 = cells
                        .iter()
                        .map(|&(c, e)| centre_weight(n.dot(c)) * e)
                        .sum();
                    let error = (grid.above(n) / truth - 1.0).abs();
                    let across =
                        (grid.above_with(n, |_, t| (catmull_rom(t), false)) / truth - 1.0).abs();
                    if degrees < 0.5 {
                        tip = tip.max(error);
                    } else {
                        worst = worst.max(error);
                    }
                    worst_across = worst_across.max(across);
                }
            }
        }
        println!(
            "worst {worst:.2e} past 0.5°, {tip:.2e} at the tip; \
             with the spline across the pole {worst_across:.2e}"
        );
        assert!(worst < 0.04, "{worst}");
        assert!(tip < 0.15, "{tip}");
        assert!(worst_across > 0.25, "{worst_across}");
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
