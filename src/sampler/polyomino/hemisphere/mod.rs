//! The energy above the horizon of a shading normal, so that a
//! hemisphere-restricted call can set its expected sample count to n and its
//! pdf integrates to 1 over the hemisphere, without a pass over the whole
//! map: the map's hot cells are summed exactly ([`hot`]), the rest is
//! tabulated on a grid of normals and interpolated ([`grid`]).
//!
//! Exactness is not needed here for unbiasedness: the polyomino estimator's
//! weights are derived from the same constant that scales the acceptance
//! probabilities, so any positive constant gives an unbiased estimator. It
//! is needed for the expected count to be n and for the pdf to be a
//! density, which MIS in another renderer may rely on.

pub mod cell_share;
pub mod descent;
pub mod grid;
pub mod hot;

use descent::HorizonDescent;
use glam::DVec3;
use grid::NormalGrid;
use hot::HotSpots;
use std::cell::Cell;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};

/// Each [`HemisphereEnergy`]'s identity, for the memo below.
static NEXT_ID: AtomicU64 = AtomicU64::new(1);

/// Entries of each thread's memo.
const MEMO_SIZE: usize = 64;

thread_local! {
    /// Recent answers on this thread, direct-mapped by the normal's bits:
    /// (energy's id, normal's bits, energy). A renderer asks twice at each
    /// vertex (for its environment samples and for the pdf of its BSDF
    /// sample), and every vertex of a flat face asks for the same normal: a
    /// floor's horizon runs through the studio's lamps, where the hot spots
    /// cost a few thousand instructions a time.
    static MEMO: [Cell<(u64, [u64; 3], f64)>; MEMO_SIZE] =
        const { [const { Cell::new((0, [0; 3], 0.0)) }; MEMO_SIZE] };
}

/// The memo's slot for a normal's bits.
fn memo_slot(key: [u64; 3]) -> usize {
    let h = (key[0] ^ key[1].rotate_left(21) ^ key[2].rotate_left(42))
        .wrapping_mul(0x9E37_79B9_7F4A_7C15);
    (h >> 58) as usize % MEMO_SIZE
}

/// The energy above the horizon of any normal: the hot spots, and the
/// cold part's grid, built on first use.
#[derive(Debug)]
pub struct HemisphereEnergy {
    /// Unique among the live ones (copies share it: the same answers).
    id: u64,
    hot: HotSpots,
    /// The cold part's pyramid, kept for the grid's lazy build.
    cold: Vec<Vec<f64>>,
    /// The cold part's energy above the horizons of ±z at the sampler's
    /// depth, for the grid's pole nodes (see [`equator_split`]).
    poles: [f64; 2],
    grid: OnceLock<NormalGrid>,
}

/// The energy of `cold` (cells of depth `depth`, nested) above the
/// horizons of +z and of −z, at the sampler's density, which is even over
/// each cell of `fine` (the same map at depth `fine_depth`; `cold`'s own
/// cells if it is not that). Every HEALPix cell but those of the equator's
/// ring lies wholly on one side of it, and those are halved by it (their
/// east and west vertices are on it, and they are symmetric about it), so
/// only the coarse ring's finer cells are read. The grid's descent at
/// `depth` reads a coarse ring cell as half above or half below as a whole,
/// which on a sky lit above the horizon and black below is 4 times the
/// energy below the equator at 2 levels finer: the normaliser of a normal
/// at −Y was twice too large (session 37).
pub fn equator_split(cold: &[f64], depth: u8, fine: &[f64], fine_depth: u8) -> [f64; 2] {
    let refine = 2 * u32::from(fine_depth.saturating_sub(depth));
    let (fine, fine_depth, refine) =
        if fine_depth >= depth && fine.len() == cold.len() << refine && refine < 40 {
            (fine, fine_depth, refine)
        } else {
            (cold, depth, 0)
        };
    let side = |d: u8| 1u32 << d;
    // Which side of the equator a cell's centre is on: +1, 0 (the ring) or
    // −1, by its face's row and, in the equatorial faces, its diagonal.
    let hemisphere = |d: u8, index: u64| -> i32 {
        let cell = match healpix::face_cell(d, index) {
            Ok(cell) => cell,
            Err(_) => return 0,
        };
        match cell.face >> 2 {
            0 => 1,
            2 => -1,
            _ => (i64::from(cell.ix) + i64::from(cell.iy) + 1 - i64::from(side(d))).signum() as i32,
        }
    };
    let (mut north, mut total) = (0.0, 0.0);
    for (i, &e) in cold.iter().enumerate() {
        if e <= 0.0 {
            continue;
        }
        total += e;
        match hemisphere(depth, i as u64) {
            1 => north += e,
            -1 => {}
            _ => {
                // The ring: its finer cells, scaled to the coarse energy.
                let children = &fine[i << refine..(i + 1) << refine];
                let sum: f64 = children.iter().sum();
                if sum > 0.0 {
                    let above: f64 = children
                        .iter()
                        .enumerate()
                        .map(|(k, &f)| {
                            let index = ((i << refine) + k) as u64;
                            0.5 * f64::from(hemisphere(fine_depth, index) + 1) * f
                        })
                        .sum();
                    north += e * above / sum;
                } else {
                    north += 0.5 * e;
                }
            }
        }
    }
    [north, total - north]
}

/// A nested pyramid whose finest level is `finest`: each parent is the sum
/// of its 4 children.
pub fn pyramid(finest: Vec<f64>) -> Vec<Vec<f64>> {
    let mut levels = vec![finest];
    while levels[0].len() > 12 {
        let parent = levels[0].chunks(4).map(|c| c.iter().sum()).collect();
        levels.insert(0, parent);
    }
    levels
}

impl HemisphereEnergy {
    /// Splits the map into hot spots and a cold part (a few milliseconds;
    /// the grid is built on first use, or by [`Self::prepare`]). `coarse`
    /// is the map at the grid's depth, `fine` the same map at the sampler's
    /// depth, both in nested order (see [`HotSpots::split`]).
    pub fn new(coarse: &[f64], coarse_depth: u8, fine: &[f64], fine_depth: u8) -> Self {
        let (hot, cold) = HotSpots::split(coarse, coarse_depth, fine, fine_depth);
        let poles = equator_split(&cold, coarse_depth, fine, fine_depth);
        Self {
            id: NEXT_ID.fetch_add(1, Ordering::Relaxed),
            hot,
            cold: pyramid(cold),
            poles,
            grid: OnceLock::new(),
        }
    }

    /// Builds the grid now, spread over rayon's threads when `parallel`
    /// (see [`NormalGrid::build`]), unless it is built already.
    pub fn prepare(&self, parallel: bool) {
        if self.grid.get().is_none() {
            let _ = self.grid.set(self.build_grid(parallel));
        }
    }

    fn grid(&self) -> &NormalGrid {
        self.grid.get_or_init(|| self.build_grid(false))
    }

    fn build_grid(&self, parallel: bool) -> NormalGrid {
        let mut grid = NormalGrid::build(&HorizonDescent::new(&self.cold), parallel);
        grid.set_poles(self.poles);
        grid
    }

    /// The energy above the horizon of `normal` (HEALPix frame, need not be
    /// unit); 0 for a zero or non-finite normal.
    pub fn above(&self, normal: DVec3) -> f64 {
        let len = normal.length();
        if !(len.is_finite() && len > 0.0) {
            return 0.0;
        }
        let key = normal.to_array().map(f64::to_bits);
        let slot = memo_slot(key);
        let (id, last_key, last) = MEMO.with(|m| m[slot].get());
        if id == self.id && last_key == key {
            return last;
        }
        let n = normal / len;
        let energy = self.grid().above(n) + self.hot.above(n);
        MEMO.with(|m| m[slot].set((self.id, key, energy)));
        energy
    }

    /// The whole map's energy (the sum of both parts).
    pub fn total(&self) -> f64 {
        self.cold[0].iter().sum::<f64>() + self.hot.above_all()
    }

    /// How many cells of the grid's depth are hot.
    pub fn hot_cells(&self) -> usize {
        self.hot.hot_cells()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// A sky brighter towards +z with a sun of a third of the energy in one
    /// cell of depth 8 and a softbox of 40× the sky, near the equator.
    fn fine_map() -> Vec<f64> {
        let depth = 8;
        let mut fine: Vec<f64> = (0..healpix::n_cells(depth))
            .map(|i| 1.5 + healpix::center(depth, i).unwrap().z)
            .collect();
        let sky: f64 = fine.iter().sum();
        let sun = healpix::hash(depth, DVec3::new(0.3, 0.9, 0.05).normalize()).unwrap();
        fine[sun as usize] += 0.5 * sky;
        let softbox = healpix::hash(depth, DVec3::new(-0.8, 0.1, -0.1).normalize()).unwrap();
        let first = (softbox & !63) as usize;
        for e in &mut fine[first..first + 64] {
            *e *= 40.0;
        }
        fine
    }

    #[test]
    fn energy_above_matches_the_descent_of_the_whole_map() {
        let fine = fine_map();
        let coarse: Vec<f64> = fine.chunks(16).map(|c| c.iter().sum()).collect();
        let energy = HemisphereEnergy::new(&coarse, 6, &fine, 8);
        energy.prepare(true);
        // The truth: each depth-8 cell evenly lit (as the sampler's density
        // is), by 16 cells of depth 10 counted by their centres, but for the
        // sun's cell, which is a third of the map: by 300² points of it.
        let sun = healpix::hash(8, DVec3::new(0.3, 0.9, 0.05).normalize()).unwrap();
        let mut without_sun = fine.clone();
        let sun_energy = std::mem::take(&mut without_sun[sun as usize]);
        let levels = pyramid(without_sun.iter().flat_map(|&e| [e / 16.0; 16]).collect());
        let exact = HorizonDescent::new(&levels);
        let sun_cell = healpix::face_cell(8, sun).unwrap();
        let sun_points: Vec<DVec3> = (0..300 * 300)
            .map(|k| {
                let x = (f64::from(sun_cell.ix) + ((k % 300) as f64 + 0.5) / 300.0) / 256.0;
                let y = (f64::from(sun_cell.iy) + ((k / 300) as f64 + 0.5) / 300.0) / 256.0;
                healpix::face_to_vec(healpix::FacePoint::new(sun_cell.face, x, y)).unwrap()
            })
            .collect();
        let sun_above = |n: DVec3| {
            let above = sun_points.iter().filter(|p| n.dot(**p) > 0.0).count();
            sun_energy * above as f64 / sun_points.len() as f64
        };
        // The grid alone, over the whole map, as before the hot spots.
        let grid_alone = NormalGrid::build(&HorizonDescent::new(&pyramid(coarse)), true);
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(5);
        let (mut worst, mut worst_grid_alone) = (0.0f64, 0.0f64);
        let sun_centre = healpix::center(8, sun).unwrap();
        for k in 0..1200 {
            let z: f64 = rng.random_range(-1.0..1.0);
            let p: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            let r = (1.0 - z * z).sqrt();
            let mut n = DVec3::new(r * p.cos(), r * p.sin(), z);
            if k >= 1000 {
                // Horizons through the sun.
                n = sun_centre.cross(n).normalize();
            }
            let truth = exact.above(n) + sun_above(n);
            worst = worst.max((energy.above(n) / truth - 1.0).abs());
            worst_grid_alone = worst_grid_alone.max((grid_alone.above(n) / truth - 1.0).abs());
        }
        println!("worst relative error {worst:.2e}, grid alone {worst_grid_alone:.2e}");
        assert!(worst < 3e-3, "{worst}");
        assert!(worst_grid_alone > 0.05, "{worst_grid_alone}");
        let total: f64 = levels[0].iter().sum::<f64>() + sun_energy;
        assert!((energy.total() - total).abs() < 1e-12 * total);
    }

    /// A sky lit evenly above the horizon and black below, at depth 8 with
    /// the grid at depth 6: the pole nodes are the finer map's own energy
    /// above (they read 4 times the energy below at −z, the grid's depth's,
    /// before session 37), and normals within 3° of −z against the truth.
    #[test]
    fn normals_by_a_pole_see_the_finer_maps_horizon() {
        let (coarse_depth, depth) = (6u8, 8u8);
        let omega = healpix::cell_solid_angle(depth);
        // Lit where the centre is above; the equator's ring half lit.
        let fine: Vec<f64> = (0..healpix::n_cells(depth))
            .map(|i| descent::centre_weight(healpix::center(depth, i).unwrap().z) * omega)
            .collect();
        let coarse: Vec<f64> = fine.chunks(16).map(|c| c.iter().sum()).collect();
        let energy = HemisphereEnergy::new(&coarse, coarse_depth, &fine, depth);
        assert_eq!(energy.hot_cells(), 0);
        // The truth: each depth-8 cell evenly lit, by 16 cells of depth 10.
        let levels = pyramid(fine.iter().flat_map(|&e| [e / 16.0; 16]).collect());
        let exact = HorizonDescent::new(&levels);
        for n in [DVec3::Z, DVec3::NEG_Z] {
            let (got, truth) = (energy.above(n), exact.above(n));
            assert!(
                (got - truth).abs() < 1e-12 * exact.total(),
                "{n}: {got} vs {truth}"
            );
        }
        let (mut tip, mut worst) = (0.0f64, 0.0f64);
        for degrees in [0.1, 0.3, 0.7, 1.2, 2.0, 3.0] {
            let alpha = f64::to_radians(degrees);
            for k in 0..6 {
                let phi = 0.4 + k as f64;
                let n = DVec3::new(
                    alpha.sin() * phi.cos(),
                    alpha.sin() * phi.sin(),
                    -alpha.cos(),
                );
                let error = (energy.above(n) / exact.above(n) - 1.0).abs();
                if degrees < 1.0 {
                    tip = tip.max(error);
                } else {
                    worst = worst.max(error);
                }
            }
        }
        println!("by −z: worst {tip:.3} within 1°, {worst:.3} from 1° to 3°");
        assert!(tip < 0.06, "{tip}");
        assert!(worst < 0.02, "{worst}");
    }

    #[test]
    fn a_zero_or_non_finite_normal_has_no_energy_above() {
        let fine = fine_map();
        let coarse: Vec<f64> = fine.chunks(4).map(|c| c.iter().sum()).collect();
        let energy = HemisphereEnergy::new(&coarse, 7, &fine, 8);
        for n in [DVec3::ZERO, DVec3::NAN, DVec3::new(f64::INFINITY, 0.0, 0.0)] {
            assert_eq!(energy.above(n), 0.0);
        }
        // Not unit: the same as its direction.
        let n = DVec3::new(0.3, -2.0, 0.5);
        assert_eq!(energy.above(n), energy.above(n.normalize()));
    }
}
