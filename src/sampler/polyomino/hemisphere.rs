//! The energy above the horizon of a shading normal, as a lookup table over
//! normals, so that a hemisphere-restricted call can set its expected sample
//! count to n without a pass over the whole map.
//!
//! Exactness is not needed here for unbiasedness: the polyomino estimator's
//! weights are derived from the same constant that scales the acceptance
//! probabilities, so any positive constant gives an unbiased estimator. The
//! table only makes the expected count close to n and the reported pdf
//! integrate to close to 1 over the hemisphere.

use super::face_sat::positive;
use crate::probe::{fast_acos, fast_atan2};
use glam::DVec3;

/// Energy above the horizon on a latitude-longitude grid of normals in the
/// HEALPix frame, bilinearly interpolated. The grid has rows at θ = jπ/64
/// (the poles included, so the world's ±Y normals — floors and ceilings — are
/// exact nodes) and columns at φ = iπ/64, so the world's ±X and ±Z normals are
/// nodes too.
#[derive(Clone, Debug)]
pub struct HemisphereEnergy {
    /// `energy[row * COLS + col]`.
    energy: Vec<f64>,
}

const ROWS: usize = 65;
const COLS: usize = 128;

fn grid_normal(row: usize, col: usize) -> DVec3 {
    let theta = row as f64 * std::f64::consts::PI / (ROWS - 1) as f64;
    let phi = col as f64 * std::f64::consts::TAU / COLS as f64;
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    DVec3::new(st * cp, st * sp, ct)
}

impl HemisphereEnergy {
    /// Tabulates the energy above each grid normal's horizon from an energy
    /// pyramid (`levels[d][index]`, nested, depths `0..levels.len()`). Each
    /// normal descends the pyramid: a cell farther from the horizon than its
    /// radius is wholly above or below; only cells the horizon may cross are
    /// refined, down to the finest level, where the centre decides.
    ///
    /// `parallel` spreads the normals over rayon's threads. The sampler's
    /// lazy build inside a `OnceLock` is serial on purpose: it often runs
    /// from a rayon task, and a rayon join in there lets the waiting worker
    /// steal a task that re-enters the same lock and waits for itself (the
    /// regression test is in `tests/stress_sampler.rs`). The result is the
    /// same either way.
    pub fn build(levels: &[Vec<f64>], parallel: bool) -> Self {
        let finest = levels.len().saturating_sub(1);
        // Cell centres of every level, so that the descent does no trigonometry.
        let centres: Vec<Vec<DVec3>> = (0..=finest)
            .map(|d| {
                (0..healpix::n_cells(d as u8))
                    .map(|i| healpix::center(d as u8, i).unwrap_or(DVec3::Z))
                    .collect()
            })
            .collect();
        // sin of a safe bound on each level's cell radius: 1.6× the base
        // faces' largest centre-to-vertex angle (acos(2/3) ≈ 0.8411), halved
        // per level.
        let reach: Vec<f64> = (0..=finest)
            .map(|d| {
                (1.6 * 0.8411 / (1u64 << d) as f64)
                    .min(std::f64::consts::FRAC_PI_2)
                    .sin()
            })
            .collect();
        let energy_above = |k: usize| {
            let n = grid_normal(k / COLS, k % COLS);
            let mut sum = 0.0;
            let mut stack: Vec<(usize, u64)> = (0..12).map(|f| (0, f)).collect();
            while let Some((d, i)) = stack.pop() {
                let e = levels[d][i as usize];
                if !positive(e) {
                    continue;
                }
                let dot = n.dot(centres[d][i as usize]);
                if dot > reach[d] {
                    sum += e;
                } else if dot < -reach[d] {
                } else if d == finest {
                    // Centres on the horizon (up to round-off) count half.
                    if dot > 1e-12 {
                        sum += e;
                    } else if dot >= -1e-12 {
                        sum += 0.5 * e;
                    }
                } else {
                    stack.extend((0..4).map(|c| (d + 1, 4 * i + c)));
                }
            }
            sum
        };
        let energy = if parallel {
            use rayon::prelude::*;
            (0..ROWS * COLS).into_par_iter().map(energy_above).collect()
        } else {
            (0..ROWS * COLS).map(energy_above).collect()
        };
        Self { energy }
    }

    /// The energy above the horizon of `normal` (HEALPix frame, need not be
    /// unit), bilinear in (θ, φ).
    pub fn above(&self, normal: DVec3) -> f64 {
        let len = normal.length();
        if !(len.is_finite() && len > 0.0) {
            return 0.0;
        }
        let n = normal / len;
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
        let c = phi / std::f64::consts::TAU * COLS as f64;
        let r0 = (r as usize).min(ROWS - 2);
        let fr = r - r0 as f64;
        let c0 = (c as usize) % COLS;
        let fc = (c - c.floor()).clamp(0.0, 1.0);
        let c1 = (c0 + 1) % COLS;
        let at = |row: usize, col: usize| self.energy[row * COLS + col];
        let lo = at(r0, c0) + fc * (at(r0, c1) - at(r0, c0));
        let hi = at(r0 + 1, c0) + fc * (at(r0 + 1, c1) - at(r0 + 1, c0));
        lo + fr * (hi - lo)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A smooth, lopsided energy: brighter towards +x and +z.
    fn energy(depth: u8) -> impl Fn(u64) -> f64 + Sync {
        move |i| {
            let c = healpix::center(depth, i).unwrap();
            (1.0 + 0.8 * c.x + 0.5 * c.z).max(0.0) * healpix::cell_solid_angle(depth)
        }
    }

    #[test]
    fn tabulated_energy_matches_brute_force_for_arbitrary_normals() {
        // A consistent pyramid: each parent is the sum of its 4 children.
        let mut levels: Vec<Vec<f64>> = vec![(0..healpix::n_cells(7)).map(energy(7)).collect()];
        while levels[0].len() > 12 {
            let parent = levels[0].chunks(4).map(|c| c.iter().sum()).collect();
            levels.insert(0, parent);
        }
        let table = HemisphereEnergy::build(&levels, true);
        // The serial build (the sampler's lazy one) gives the same table.
        let serial = HemisphereEnergy::build(&levels, false);
        assert!(
            table
                .energy
                .iter()
                .zip(&serial.energy)
                .all(|(a, b)| a.to_bits() == b.to_bits()),
            "parallel and serial builds differ"
        );
        let fine = 9u8;
        let e = energy(fine);
        // Both poles (where the polynomial atan2 is undefined), a normal in
        // the x-z plane and arbitrary ones.
        for n in [
            DVec3::Z,
            DVec3::NEG_Z,
            DVec3::new(-0.6, 0.0, 0.8),
            DVec3::new(0.3, -0.2, 0.93).normalize(),
            DVec3::new(1.0, 1.0, 1.0).normalize(),
            DVec3::new(-0.7, 0.1, -0.2).normalize(),
        ] {
            let truth: f64 = (0..healpix::n_cells(fine))
                .map(|i| {
                    let d = healpix::center(fine, i).unwrap().dot(n);
                    let w = if d > 1e-12 {
                        1.0
                    } else if d >= -1e-12 {
                        0.5
                    } else {
                        0.0
                    };
                    w * e(i)
                })
                .sum();
            let got = table.above(n);
            assert!((got - truth).abs() < 2e-3 * truth, "{n}: {got} vs {truth}");
        }
    }
}
