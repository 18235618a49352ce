//! ADAPTIVESAMP over the plane: the same walk, thresholds or cursor, and
//! placement as over the sphere, on the unit square with the importance of
//! an arbitrary image (issue 5: for the point-set analysis and the zone
//! plate). The square is laid on one HEALPix base face, whose face
//! coordinates are the square's, and the image is resampled into that
//! face's cells exactly (a box integral of the piecewise-constant image over
//! each cell); the other faces hold nothing, so no walk visits them.

use super::face_sat::{FaceSat, interleave, positive};
use super::{MAX_TABLE_DEPTH, PolyominoOptions, PolyominoSampler};
use crate::probe::Probe;
use crate::sampler::SampleError;
use glam::{DVec2, Vec3};
use std::sync::Arc;

/// The face the square is laid on.
const FACE: u8 = 0;

/// Why [`PlanarSampler::new`] refused an image.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum PlanarError {
    /// The image has no pixels.
    #[error("importance image is empty ({width}×{height})")]
    Empty { width: usize, height: usize },
    /// `width · height` is more than a `usize` can count.
    #[error("importance image of {width}×{height} has more pixels than this machine can address")]
    SizeOverflow { width: usize, height: usize },
    /// The slice's length is not `width · height`.
    #[error("importance image of {width}×{height} needs {expected} values, got {got}")]
    WrongLength {
        width: usize,
        height: usize,
        expected: usize,
        got: usize,
    },
    /// The image's summed-area table (8 bytes per pixel, while the sampler
    /// is built) could not be allocated.
    #[error(
        "importance image of {width}×{height}: out of memory for its {bytes}-byte summed-area table"
    )]
    OutOfMemory {
        width: usize,
        height: usize,
        bytes: usize,
    },
}

/// A polyomino sampler of the unit square `[0, 1)²`: points distributed
/// like an importance image (row 0 at the top, `y = 1`; column 0 at the
/// left, `x = 0`), blue noise where it is smooth. The density is the image
/// averaged over a grid of 2^d × 2^d cells, d = ⌈log₂ max(width, height)⌉
/// up to 9, and uniform inside each cell: exactly the image's when both
/// sides are powers of two up to 512; otherwise its box average over the
/// cells, which are no larger than a pixel up to 512 pixels a side and
/// 1/512 of the square past that.
///
/// ```
/// use polyomino::sampler::polyomino::{PlanarSampler, PolyominoOptions};
/// use rand::SeedableRng;
///
/// // Twice as dense on the right half as on the left.
/// let image = [1.0, 2.0];
/// let sampler = PlanarSampler::new(&image, 2, 1, PolyominoOptions::default()).unwrap();
/// let mut points = Vec::new();
/// let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
/// sampler.sample(3000, &mut rng, &mut points).unwrap();
/// let right = points.iter().filter(|p| p.x >= 0.5).count() as f64;
/// assert!((right / points.len() as f64 - 2.0 / 3.0).abs() < 0.05);
/// ```
pub struct PlanarSampler {
    inner: PolyominoSampler,
    /// The importance image's size, for `Debug`.
    image: (usize, usize),
}

/// Its options, image size and grid depth: the sphere sampler inside it
/// would show a 1×1 probe that only stands in for one.
impl std::fmt::Debug for PlanarSampler {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PlanarSampler")
            .field("options", &self.inner.options())
            .field("image", &self.image)
            .field("depth", &self.inner.tables().depth())
            .finish_non_exhaustive()
    }
}

impl PlanarSampler {
    /// The sampler of `importance`, a `width`×`height` image in row-major
    /// order (negative and non-finite values count as 0; an image with no
    /// importance anywhere samples uniformly). The cells are no larger than
    /// a pixel, up to 512² of them (the sphere's table depth 9); the image's
    /// summed-area table takes 8 bytes per pixel while it is built.
    pub fn new(
        importance: &[f32],
        width: usize,
        height: usize,
        options: PolyominoOptions,
    ) -> Result<Self, PlanarError> {
        if width == 0 || height == 0 {
            return Err(PlanarError::Empty { width, height });
        }
        let Some(expected) = width.checked_mul(height) else {
            return Err(PlanarError::SizeOverflow { width, height });
        };
        if expected != importance.len() {
            return Err(PlanarError::WrongLength {
                width,
                height,
                expected,
                got: importance.len(),
            });
        }
        let depth = (usize::BITS - (width.max(height) - 1).leading_zeros()) as u8;
        let depth = depth.min(MAX_TABLE_DEPTH);
        let integral = ImageIntegral::new(importance, width, height)?;
        let side = 1u64 << depth;
        let per_face = side * side;
        let mut cells = vec![0.0f64; per_face as usize];
        for iy in 0..side {
            for ix in 0..side {
                let (x0, y0) = (ix as f64 / side as f64, iy as f64 / side as f64);
                let (x1, y1) = ((ix + 1) as f64 / side as f64, (iy + 1) as f64 / side as f64);
                cells[interleave(ix as u32, iy as u32) as usize] =
                    integral.over(x0, y0, x1, y1).max(0.0);
            }
        }
        let uniform = !positive(cells.iter().sum::<f64>());
        let sat = FaceSat::from_cell_energies(depth, |index| {
            if index / per_face != u64::from(FACE) {
                0.0
            } else if uniform {
                1.0
            } else {
                cells[(index % per_face) as usize]
            }
        });
        // The sphere sampler needs a probe for radiance and a hemisphere
        // energy for restricted calls, neither of which the plane uses.
        let probe = Arc::new(Probe::constant(1, 1, Vec3::ZERO).expect("a 1×1 probe"));
        let hemisphere = PolyominoSampler::uniform_hemisphere(0);
        Ok(Self {
            inner: PolyominoSampler::from_tables(probe, sat, hemisphere, options),
            image: (width, height),
        })
    }

    /// About `n` points of `[0, 1)²` (exactly `n` under systematic
    /// acceptance) into `out`, distributed like the importance, randomised
    /// from `rng` as the sphere's calls are.
    pub fn sample(
        &self,
        n: usize,
        rng: &mut dyn rand::Rng,
        out: &mut Vec<DVec2>,
    ) -> Result<(), SampleError> {
        // Face coordinates (x, y) are the square's, y up.
        self.inner.sample_face_points(FACE, n, rng, out)
    }
}

/// The integral of a piecewise-constant image over rectangles of the unit
/// square, from its summed-area table: exact (bilinear inside a pixel).
struct ImageIntegral {
    width: usize,
    height: usize,
    /// `sums[r·(width+1) + c]`: the image's sum over the `r` bottom rows and
    /// `c` left columns, in pixel units.
    sums: Vec<f64>,
}

impl ImageIntegral {
    /// The table of `image`, or why it could not be allocated.
    fn new(image: &[f32], width: usize, height: usize) -> Result<Self, PlanarError> {
        let stride = width + 1;
        // No overflow: `width · height` values of `image` are in memory.
        let len = stride * (height + 1);
        let mut sums = Vec::new();
        sums.try_reserve_exact(len)
            .map_err(|_| PlanarError::OutOfMemory {
                width,
                height,
                bytes: len.saturating_mul(size_of::<f64>()),
            })?;
        sums.resize(len, 0.0f64);
        for r in 0..height {
            // Row r from the bottom is the image's row height − 1 − r.
            let row = &image[(height - 1 - r) * width..(height - r) * width];
            let mut acc = 0.0f64;
            for (c, &v) in row.iter().enumerate() {
                acc += if v.is_finite() && v > 0.0 {
                    f64::from(v)
                } else {
                    0.0
                };
                sums[(r + 1) * stride + c + 1] = sums[r * stride + c + 1] + acc;
            }
        }
        Ok(Self {
            width,
            height,
            sums,
        })
    }

    /// The integral from (0, 0) to (x, y) of the unit square, in pixel
    /// units: bilinear in the pixel holding (x, y).
    fn to(&self, x: f64, y: f64) -> f64 {
        let (px, py) = (x * self.width as f64, y * self.height as f64);
        let c = (px.floor() as usize).min(self.width - 1);
        let r = (py.floor() as usize).min(self.height - 1);
        let (fx, fy) = (px - c as f64, py - r as f64);
        let stride = self.width + 1;
        let s = |r: usize, c: usize| self.sums[r * stride + c];
        let (s00, s01, s10, s11) = (s(r, c), s(r, c + 1), s(r + 1, c), s(r + 1, c + 1));
        s00 + fx * (s01 - s00) + fy * (s10 - s00) + fx * fy * (s11 - s10 - s01 + s00)
    }

    /// The integral over `[x0, x1) × [y0, y1)`.
    fn over(&self, x0: f64, y0: f64, x1: f64, y1: f64) -> f64 {
        self.to(x1, y1) - self.to(x0, y1) - self.to(x1, y0) + self.to(x0, y0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn the_image_integral_is_exact_over_any_rectangle() {
        // 3×2, row 0 on top: [1 2 3; 4 5 6].
        let image = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let g = ImageIntegral::new(&image, 3, 2).unwrap();
        assert!((g.over(0.0, 0.0, 1.0, 1.0) - 21.0).abs() < 1e-12);
        // The bottom row (4 5 6) is y in [0, ½).
        assert!((g.over(0.0, 0.0, 1.0, 0.5) - 15.0).abs() < 1e-12);
        // Half of the top-left pixel's width and all its height: ½ · 1.
        assert!((g.over(0.0, 0.5, 1.0 / 6.0, 1.0) - 0.5).abs() < 1e-12);
        // A rectangle across four pixels: a quarter of each of 1, 2, 4, 5.
        let v = g.over(1.0 / 6.0, 0.25, 0.5, 0.75);
        assert!((v - 0.25 * (1.0 + 2.0 + 4.0 + 5.0)).abs() < 1e-12, "{v}");
    }

    #[test]
    fn bad_images_are_refused() {
        let o = PolyominoOptions::default();
        assert_eq!(
            PlanarSampler::new(&[], 0, 4, o).unwrap_err(),
            PlanarError::Empty {
                width: 0,
                height: 4
            }
        );
        assert!(matches!(
            PlanarSampler::new(&[1.0; 5], 2, 3, o),
            Err(PlanarError::WrongLength {
                expected: 6,
                got: 5,
                ..
            })
        ));
        assert_eq!(
            PlanarSampler::new(&[1.0], usize::MAX, 2, o).unwrap_err(),
            PlanarError::SizeOverflow {
                width: usize::MAX,
                height: 2
            }
        );
    }

    /// Ramps in x and in y (row 0 on top) put the points' mean at 2/3 on
    /// the ramp's axis and ½ on the other; a black or NaN image samples
    /// uniformly; every point is in the square.
    #[test]
    fn points_follow_the_image_with_row_zero_on_top() {
        let (w, h) = (64usize, 48usize);
        let ramp_x: Vec<f32> = (0..w * h).map(|k| (k % w) as f32 + 0.5).collect();
        let ramp_y: Vec<f32> = (0..w * h).map(|k| (h - k / w) as f32 - 0.5).collect();
        let black = vec![0.0f32; w * h];
        let nan = vec![f32::NAN; w * h];
        let cases = [
            (ramp_x, [2.0 / 3.0, 0.5]),
            (ramp_y, [0.5, 2.0 / 3.0]),
            (black, [0.5, 0.5]),
            (nan, [0.5, 0.5]),
        ];
        for (k, (image, want)) in cases.into_iter().enumerate() {
            let s = PlanarSampler::new(&image, w, h, PolyominoOptions::default()).unwrap();
            let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(k as u64);
            let (mut sum, mut count) = (DVec2::ZERO, 0usize);
            let mut out = Vec::new();
            for _ in 0..20 {
                s.sample(2000, &mut rng, &mut out).unwrap();
                for p in &out {
                    assert!(
                        (0.0..1.0).contains(&p.x) && (0.0..1.0).contains(&p.y),
                        "{p}"
                    );
                }
                sum += out.iter().sum::<DVec2>();
                count += out.len();
            }
            let mean = sum / count as f64;
            assert!(
                (mean.x - want[0]).abs() < 0.01 && (mean.y - want[1]).abs() < 0.01,
                "case {k}: mean {mean} against {want:?}"
            );
        }
    }
}
