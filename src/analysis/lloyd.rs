//! Toroidal Lloyd relaxation on a discrete Voronoi diagram: one of the two
//! relaxed blue-noise references the analysis compares against (the other
//! is [`super::ccvt`](mod@super::ccvt)).
//!
//! Each iteration assigns every pixel centre of a `G × G` raster of the unit
//! torus to its nearest site (grid search, [`NeighbourGrid`]) and moves each
//! site to the centroid of its pixels, offsets taken on the torus (each pixel
//! relative to its site, wrapped into `[−½, ½)²`). This is Lloyd's algorithm
//! (centroidal Voronoi tessellation) with the Voronoi cells rasterised; the
//! centroid quantisation is about a pixel over the square root of the
//! pixels per cell, far below the spacing at the default 128 pixels per site.
//! It is not the capacity-constrained variant of Balzer et al. 2009: fully
//! converged Lloyd drifts towards locally hexagonal, hence more regular and
//! peakier, arrangements, so the iteration count is kept moderate (50).

use super::{AnalysisError, Point2, distance::NeighbourGrid, validate_points};
use rayon::prelude::*;

/// The most iterations [`lloyd_relax`] runs: 200 times the default, far
/// past convergence; a count beyond it is a typo that would run for days.
pub const MAX_LLOYD_ITERATIONS: usize = 10_000;

/// The most raster pixels (`N · pixels_per_point`) [`lloyd_relax`] takes:
/// its owner map is 4 bytes per pixel, so this is 1 GiB (2,097,152 points
/// at the default 128 pixels a point).
pub const MAX_LLOYD_RASTER: usize = 1 << 28;

/// How to run [`lloyd_relax`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LloydParams {
    /// Lloyd iterations.
    pub iterations: usize,
    /// Raster pixels per site (the raster side is `ceil(sqrt(N · this))`).
    pub pixels_per_point: usize,
}

impl Default for LloydParams {
    fn default() -> Self {
        Self {
            iterations: 50,
            pixels_per_point: 128,
        }
    }
}

/// Whether [`lloyd_relax`] takes `n` points under `params`, before any
/// work (the points themselves are checked when given).
pub fn check_lloyd(n: usize, params: LloydParams) -> Result<(), AnalysisError> {
    if n < 2 {
        return Err(AnalysisError::TooFewPoints(n));
    }
    if params.pixels_per_point == 0 {
        return Err(AnalysisError::InvalidParameter {
            name: "pixels_per_point",
            value: "0".into(),
            reason: "must be at least 1",
        });
    }
    if params.iterations > MAX_LLOYD_ITERATIONS {
        return Err(AnalysisError::InvalidParameter {
            name: "iterations",
            value: params.iterations.to_string(),
            reason: "more than MAX_LLOYD_ITERATIONS (10000)",
        });
    }
    n.checked_mul(params.pixels_per_point)
        .filter(|&p| p <= MAX_LLOYD_RASTER)
        .map(|_| ())
        .ok_or_else(|| AnalysisError::InvalidParameter {
            name: "pixels_per_point",
            value: params.pixels_per_point.to_string(),
            reason: "N · pixels_per_point is more than MAX_LLOYD_RASTER (2^28) pixels",
        })
}

/// Relaxes `points` in place by `params.iterations` discrete Lloyd steps on
/// the unit torus.
pub fn lloyd_relax(points: &mut [Point2], params: LloydParams) -> Result<(), AnalysisError> {
    validate_points(points)?;
    check_lloyd(points.len(), params)?;
    let n = points.len();
    // Checked above: no overflow, at most MAX_LLOYD_RASTER.
    let pixels = n * params.pixels_per_point;
    let side = (pixels as f64).sqrt().ceil() as usize;
    let pixel = 1.0 / side as f64;
    for _ in 0..params.iterations {
        let grid = NeighbourGrid::new(points);
        let sites: &[Point2] = points;
        // Nearest site of every pixel in parallel, then the sums in a fixed
        // order, so the result does not depend on thread scheduling.
        let mut owner = vec![u32::MAX; side * side];
        owner
            .par_chunks_mut(side)
            .enumerate()
            .for_each(|(row, out)| {
                let y = (row as f64 + 0.5) * pixel;
                for (col, o) in out.iter_mut().enumerate() {
                    let q = [(col as f64 + 0.5) * pixel, y];
                    if let Some((i, _)) = grid.nearest(q, None) {
                        *o = i as u32;
                    }
                }
            });
        let mut sums = vec![[0.0f64; 3]; n];
        for (k, &i) in owner.iter().enumerate() {
            if i == u32::MAX {
                continue;
            }
            let q = [
                ((k % side) as f64 + 0.5) * pixel,
                ((k / side) as f64 + 0.5) * pixel,
            ];
            let s = sites[i as usize];
            let acc = &mut sums[i as usize];
            acc[0] += wrap_offset(q[0] - s[0]);
            acc[1] += wrap_offset(q[1] - s[1]);
            acc[2] += 1.0;
        }
        for (p, s) in points.iter_mut().zip(&sums) {
            // A site that won no pixel (a near-duplicate) stays where it is.
            if s[2] > 0.0 {
                p[0] = wrap_unit(p[0] + s[0] / s[2]);
                p[1] = wrap_unit(p[1] + s[1] / s[2]);
            }
        }
    }
    Ok(())
}

/// `d` wrapped into `[−½, ½)`.
#[inline]
fn wrap_offset(d: f64) -> f64 {
    d - (d + 0.5).floor()
}

/// `v` wrapped into `[0, 1)`.
#[inline]
fn wrap_unit(v: f64) -> f64 {
    let w = v.rem_euclid(1.0);
    // rem_euclid can round up to exactly 1.0 for tiny negative inputs.
    if w >= 1.0 { 0.0 } else { w }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::distance::spacing;
    use rand::{RngExt, SeedableRng};
    use rand_pcg::Pcg64;

    #[test]
    fn wrapping_helpers() {
        assert!((wrap_offset(0.7) + 0.3).abs() < 1e-15);
        assert!((wrap_offset(-0.7) - 0.3).abs() < 1e-15);
        assert_eq!(wrap_unit(-1e-20), 0.0);
        assert!((wrap_unit(1.25) - 0.25).abs() < 1e-15);
    }

    #[test]
    fn relaxation_spreads_white_noise() {
        let mut rng = Pcg64::seed_from_u64(3);
        let mut points: Vec<Point2> = (0..256).map(|_| [rng.random(), rng.random()]).collect();
        let before = spacing(&points).unwrap();
        lloyd_relax(
            &mut points,
            LloydParams {
                iterations: 20,
                pixels_per_point: 64,
            },
        )
        .unwrap();
        let after = spacing(&points).unwrap();
        assert!(
            points
                .iter()
                .all(|p| (0.0..1.0).contains(&p[0]) && (0.0..1.0).contains(&p[1]))
        );
        assert!(after.min_distance > 0.5, "{after:?}");
        assert!(after.mean_nearest_neighbour > before.mean_nearest_neighbour + 0.2);
    }

    /// Counts past the limits are refused before any work, the points left
    /// as they were; the limits themselves run.
    #[test]
    fn counts_past_the_limits_are_refused() {
        let mut points: Vec<Point2> = vec![[0.1, 0.2], [0.6, 0.7]];
        let before = points.clone();
        for params in [
            LloydParams {
                iterations: MAX_LLOYD_ITERATIONS + 1,
                pixels_per_point: 4,
            },
            LloydParams {
                iterations: 1,
                pixels_per_point: MAX_LLOYD_RASTER / 2 + 1,
            },
            LloydParams {
                iterations: 1,
                pixels_per_point: usize::MAX,
            },
        ] {
            let err = lloyd_relax(&mut points, params).unwrap_err();
            assert!(
                matches!(err, AnalysisError::InvalidParameter { .. }),
                "{params:?}: {err}"
            );
            assert_eq!(points, before);
        }
        lloyd_relax(
            &mut points,
            LloydParams {
                iterations: MAX_LLOYD_ITERATIONS,
                pixels_per_point: 1,
            },
        )
        .unwrap();
    }
}
