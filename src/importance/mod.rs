//! Importance on the sphere: a probe's luminance resampled, area-weighted,
//! into a HEALPix nested map, with a pyramid of f64 sums at every depth so that
//! the expected sample count of any region costs a few lookups.
//!
//! **Resampling.** Each lat-long pixel `(i, j)` carries the energy
//! `L_ij · Ω_j` (luminance times its exact solid angle), and each cell gets,
//! of every pixel it meets, the share of that energy it overlaps: the
//! integral of the luminance over the overlap, exact in longitude and in
//! latitude. Each pixel row is cut at the HEALPix ring latitudes inside it
//! into bands in which no two cell edges cross, so each band is cut into
//! pieces that lie in one cell each, bounded by cell edges of closed form,
//! and each piece adds `∫ L dω` over it to its cell (`splat/`, one
//! parallel task per base face). Energy is conserved (up to f64 rounding),
//! a single hot pixel's energy lands in the cells it overlaps, each in
//! proportion to its overlap, and a cell's value divided by its solid angle
//! is the area-weighted mean luminance of the pixels it overlaps. Until
//! session 36 the latitude was a midpoint rule (6 sub-rows per cell
//! height), with thin guard rings for the cells the midpoints missed: a
//! uniform probe's cells were within 1.2 % of it, and a cell's share of a
//! lone lit pixel could be a fraction of its overlap, which left the
//! estimate unbiased but heavy-tailed where lit pixels meet black ones.
//!
//! **Depth rule.** The finest depth `D` is the smallest depth whose cells are
//! no larger than one lat-long pixel at the equator, `Ω_cell ≤ 2π²/(w h)`,
//! at least [`MIN_IMPORTANCE_DEPTH`] (4, for probes up to 128×64) and at
//! most [`MAX_IMPORTANCE_DEPTH`] (1024×512 → 8, 2048×1024 → 9, 4096×2048
//! and above → 10).
//!
//! **Frame.** Cells live in the HEALPix frame given by
//! [`crate::probe::world_to_healpix`]; the probe's rotation is applied.
//!
//! **Accuracy.** On a constant probe every finest cell's energy is its solid
//! angle to 2e-13 (tested at depths 3–8 on six shapes); a lone lit pixel's
//! share in each cell agrees with a brute-force overlap to the brute
//! force's own resolution (`tests/importance_build.rs`).
//!
//! **Determinism.** Each base face's block is summed by one task in row
//! order, and the pyramid is summed child by child, so the map is
//! bit-identical for any thread count.

// Internal: public for the integration tests and benches, not the
// library API (hidden from the docs; its functions assume valid depths,
// faces and indices).
#[doc(hidden)]
pub mod cells;
mod splat;

use crate::probe::{Probe, healpix_to_world, is_direction, world_to_healpix};
use glam::{DVec3, Vec3};
use std::f64::consts::PI;

/// The deepest finest level the depth rule may pick (12.6 M cells, 100 MB of f64).
pub const MAX_IMPORTANCE_DEPTH: u8 = 10;

/// The shallowest finest level the depth rule picks (3,072 cells, 24 kB):
/// a coarse probe's few pixels would give a map of 12 or 48 cells, on which
/// the energy above a horizon, and so a hemisphere-restricted call's pdf
/// normaliser, is too coarse (the hemisphere pdf integrated to 0.87–1.02).
pub const MIN_IMPORTANCE_DEPTH: u8 = 4;

/// The finest depth for a `width`×`height` lat-long probe (see the module doc).
pub fn depth_for_resolution(width: usize, height: usize) -> u8 {
    let pixel = 2.0 * PI * PI / (width as f64 * height as f64);
    let mut depth = MIN_IMPORTANCE_DEPTH;
    while depth < MAX_IMPORTANCE_DEPTH && cells::cell_solid_angle(depth) > pixel {
        depth += 1;
    }
    depth
}

/// A probe's luminance as energies (`∫_cell L dω`) on HEALPix cells at every
/// depth `0..=depth`.
///
/// `Debug` prints the depth and the total energy, not the cells.
#[derive(Clone)]
pub struct ImportanceMap {
    depth: u8,
    /// `levels[d][index]` = energy of cell `index` at depth `d`.
    levels: Vec<Vec<f64>>,
}

impl std::fmt::Debug for ImportanceMap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ImportanceMap")
            .field("depth", &self.depth)
            .field("cells", &self.levels.last().map_or(0, Vec::len))
            .field(
                "total",
                &self.levels.first().map_or(0.0, |l| l.iter().sum::<f64>()),
            )
            .finish_non_exhaustive()
    }
}

impl ImportanceMap {
    /// Builds the map at the depth chosen by [`depth_for_resolution`].
    pub fn build(probe: &Probe) -> Self {
        Self::build_at_depth(probe, depth_for_resolution(probe.width(), probe.height()))
    }

    /// Builds the map with finest depth `depth` (clamped to
    /// [`MAX_IMPORTANCE_DEPTH`] + 2, so that indices fit in `u32`).
    pub fn build_at_depth(probe: &Probe, depth: u8) -> Self {
        let depth = depth.min(MAX_IMPORTANCE_DEPTH + 2);
        let levels = splat::levels(probe, depth);
        Self { depth, levels }
    }

    /// The finest depth.
    pub fn depth(&self) -> u8 {
        self.depth
    }

    /// `∫_cell L dω` of cell `index` at `depth ≤ self.depth()`; 0 for an
    /// out-of-range depth or index.
    pub fn energy(&self, depth: u8, index: u64) -> f64 {
        self.levels
            .get(depth as usize)
            .and_then(|l| l.get(index as usize))
            .copied()
            .unwrap_or(0.0)
    }

    /// All cell energies at `depth` (empty for an out-of-range depth).
    pub fn level(&self, depth: u8) -> &[f64] {
        self.levels
            .get(depth as usize)
            .map_or(&[], |l| l.as_slice())
    }

    /// `∫ L dω` over the sphere (the sum of the 12 base cells).
    pub fn total(&self) -> f64 {
        self.levels[0].iter().sum()
    }

    /// The finest cell containing a world direction (any length); `None`
    /// for a vector that is not a direction (NaN, infinite or zero).
    pub fn cell_of(&self, direction: Vec3) -> Option<u64> {
        is_direction(direction).then(|| cells::hash_vec(self.depth, world_to_healpix(direction)))
    }

    /// The mean luminance of the finest cell containing a world direction;
    /// 0 for a vector that is not a direction.
    pub fn density(&self, direction: Vec3) -> f64 {
        self.cell_of(direction).map_or(0.0, |cell| {
            self.energy(self.depth, cell) / cells::cell_solid_angle(self.depth)
        })
    }

    /// The world direction of a cell's centre.
    ///
    /// # Panics
    ///
    /// For a depth past 29 or an index of no cell at `depth` (at least
    /// `12·4^depth`).
    pub fn cell_center_world(depth: u8, index: u64) -> Vec3 {
        healpix_to_world(cells::cell_center(depth, index))
    }
}

/// The unit world direction of face-local `(x, y)` on base `face`.
///
/// # Panics
///
/// For a face past 11.
pub fn face_xy_to_world(face: u8, x: f64, y: f64) -> Vec3 {
    healpix_to_world(cells::face_xy_to_vec(face, x, y))
}

/// The HEALPix-frame vector of a world direction (re-exported for samplers).
pub fn to_healpix(direction: Vec3) -> DVec3 {
    world_to_healpix(direction)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::probe::ProbeOptions;

    /// `Debug` is one short line, not the cells (23 MB for a 1024×512
    /// probe's map).
    #[test]
    fn debug_prints_the_depth_and_total_not_the_cells() {
        let probe = Probe::constant(64, 32, glam::Vec3::ONE).unwrap();
        let text = format!("{:?}", ImportanceMap::build_at_depth(&probe, 5));
        assert!(
            text.starts_with("ImportanceMap { depth: 5, cells: 12288, total: 12.56"),
            "{text}"
        );
        assert!(text.len() < 100, "{text}");
    }

    #[test]
    fn depth_rule() {
        assert_eq!(depth_for_resolution(1024, 512), 8);
        assert_eq!(depth_for_resolution(2048, 1024), 9);
        assert_eq!(depth_for_resolution(8192, 4096), MAX_IMPORTANCE_DEPTH);
        assert_eq!(depth_for_resolution(4, 2), MIN_IMPORTANCE_DEPTH);
        assert_eq!(depth_for_resolution(64, 32), MIN_IMPORTANCE_DEPTH);
        assert_eq!(depth_for_resolution(256, 128), 6);
        // The rule's defining property.
        for (w, h) in [(256usize, 128usize), (1024, 512), (300, 150)] {
            let d = depth_for_resolution(w, h);
            let pixel = 2.0 * PI * PI / (w * h) as f64;
            assert!(cells::cell_solid_angle(d) <= pixel);
            assert!(d == MIN_IMPORTANCE_DEPTH || cells::cell_solid_angle(d - 1) > pixel);
        }
    }

    #[test]
    fn constant_probe_gives_equal_cells() {
        // Exact overlaps: every cell's energy is its solid angle, to
        // rounding, on any shape and at any depth (the latitude midpoint
        // rule used until session 36 was within 1.2 %).
        for (w, h, depth) in [
            (256, 128, 3u8),
            (256, 128, 7),
            (1024, 512, 8),
            (7, 3, 5),
            (1, 1, 4),
            (300, 7, 6),
        ] {
            let p = Probe::constant(w, h, Vec3::ONE).unwrap();
            let m = ImportanceMap::build_at_depth(&p, depth);
            let omega = cells::cell_solid_angle(depth);
            let worst = m
                .level(depth)
                .iter()
                .map(|&e| (e / omega - 1.0).abs())
                .fold(0.0f64, f64::max);
            eprintln!("{w}×{h} at depth {depth}: worst {worst:e}");
            assert!(worst < 1e-9, "{w}×{h} at depth {depth}: {worst:e}");
            assert!((m.total() - 4.0 * PI).abs() < 1e-9);
        }
    }

    #[test]
    fn rotation_moves_energy_with_the_features() {
        let (w, h) = (64, 32);
        let mut px = vec![[0.0f32; 3]; w * h];
        px[10 * w + 5] = [1.0; 3];
        let dir = crate::probe::uv_to_direction(5.5 / w as f32, 10.5 / h as f32);
        let rotated =
            Probe::from_pixels(w, h, px, ProbeOptions::new().rotation_degrees(-70.0)).unwrap();
        let m = ImportanceMap::build_at_depth(&rotated, 4);
        let world_dir = rotated.uv_to_direction(5.5 / w as f32, 10.5 / h as f32);
        assert!(m.density(world_dir) > 0.0);
        assert_eq!(m.density(dir), 0.0);
    }

    /// A cell that meets a lit pixel with positive area gets energy, so the
    /// pdf is never 0 where the radiance is not: a single hot pixel of a
    /// 64×32 probe at (10, 5) had 0.23 % of its solid angle in two cells of
    /// no energy (no midpoint sub-row crossed their thin overlap), and the
    /// polyomino and independent estimates of it read 0.9977.
    #[test]
    fn every_cell_under_a_lit_pixel_has_energy() {
        for (w, h, i, j) in [
            (64usize, 32usize, 10usize, 5usize),
            (64, 32, 7, 1),
            (128, 64, 15, 62),
            (256, 128, 93, 0),
        ] {
            let mut px = vec![[0.0f32; 3]; w * h];
            px[j * w + i] = [1.0; 3];
            let probe = Probe::from_pixels(w, h, px, ProbeOptions::new()).unwrap();
            let map = ImportanceMap::build(&probe);
            let sub = 400;
            let mut missed = 0;
            for b in 0..sub {
                let v = ((j as f64 + (b as f64 + 0.5) / sub as f64) / h as f64) as f32;
                for a in 0..sub {
                    let u = ((i as f64 + (a as f64 + 0.5) / sub as f64) / w as f64) as f32;
                    let d = probe.uv_to_direction(u, v);
                    assert_eq!(probe.pixel_of(d), (i, j));
                    missed += usize::from(map.density(d) == 0.0);
                }
            }
            assert_eq!(
                missed,
                0,
                "{w}×{h} pixel ({i}, {j}): {missed} of {} points in cells of no energy",
                sub * sub
            );
        }
    }
}
