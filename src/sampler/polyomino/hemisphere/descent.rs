//! The energy above a horizon by descent of an energy pyramid: the exact
//! reference the normal grid is tabulated from, and the tests' oracle.

use super::super::face_sat::positive;
use glam::DVec3;

/// The energy above a horizon, by descent of an energy pyramid
/// (`levels[d][index]`, nested, depths `0..levels.len()`): a cell farther
/// from the horizon than its radius is wholly above or below; only cells the
/// horizon may cross are refined, down to the finest level, where the centre
/// decides (a centre on the horizon, up to round-off, counts half).
pub struct HorizonDescent<'a> {
    levels: &'a [Vec<f64>],
    /// Cell centres of every level, so that the descent does no trigonometry.
    centres: Vec<Vec<DVec3>>,
    /// sin of a safe bound on each level's cell radius: 1.6× the base
    /// faces' largest centre-to-vertex angle (acos(2/3) ≈ 0.8411), halved
    /// per level.
    reach: Vec<f64>,
}

/// The weight of a finest-level cell whose centre is at `dot` above a
/// horizon: 1 above, 0 below, ½ on it up to round-off.
pub fn centre_weight(dot: f64) -> f64 {
    if dot > 1e-12 {
        1.0
    } else if dot >= -1e-12 {
        0.5
    } else {
        0.0
    }
}

impl<'a> HorizonDescent<'a> {
    /// Precomputes the pyramid's cell centres.
    pub fn new(levels: &'a [Vec<f64>]) -> Self {
        let finest = levels.len().saturating_sub(1);
        let centres = (0..=finest)
            .map(|d| {
                (0..healpix::n_cells(d as u8))
                    .map(|i| healpix::center(d as u8, i).unwrap_or(DVec3::Z))
                    .collect()
            })
            .collect();
        let reach = (0..=finest)
            .map(|d| {
                (1.6 * 0.8411 / (1u64 << d) as f64)
                    .min(std::f64::consts::FRAC_PI_2)
                    .sin()
            })
            .collect();
        Self {
            levels,
            centres,
            reach,
        }
    }

    /// The energy of the whole map, as the descent counts it (the positive
    /// base cells'): the energies above two opposite horizons add up to it,
    /// up to round-off.
    pub fn total(&self) -> f64 {
        self.levels
            .first()
            .map_or(0.0, |base| base.iter().filter(|&&e| positive(e)).sum())
    }

    /// The energy above the horizon of the unit normal `n` (HEALPix frame).
    pub fn above(&self, n: DVec3) -> f64 {
        let finest = self.levels.len().saturating_sub(1);
        let mut sum = 0.0;
        let mut stack: Vec<(usize, u64)> = (0..12).map(|f| (0, f)).collect();
        while let Some((d, i)) = stack.pop() {
            let e = self.levels[d][i as usize];
            if !positive(e) {
                continue;
            }
            let dot = n.dot(self.centres[d][i as usize]);
            if dot > self.reach[d] {
                sum += e;
            } else if dot < -self.reach[d] {
            } else if d == finest {
                sum += centre_weight(dot) * e;
            } else {
                stack.extend((0..4).map(|c| (d + 1, 4 * i + c)));
            }
        }
        sum
    }
}
