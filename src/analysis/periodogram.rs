//! The periodogram of point sets on the unit torus,
//! `P(f) = |Σ_j exp(−2πi f·x_j)|² / N` on the integer frequency grid
//! `f ∈ [−F, F]²`, averaged over realisations, by a direct (exact) DFT.
//!
//! The sum is separable, `exp(−2πi(f_x x + f_y y)) = e_x(f_x) · e_y(f_y)`, so
//! one realisation is a complex matrix product of the `(F+1) × N` table of
//! `e_y` by the `N × (2F+1)` table of `e_x`; only `f_y ≥ 0` is computed,
//! since `P(−f) = P(f)` for real point sets. Tables are computed in f64
//! (phase reduced mod 1 before `sin_cos`) and the products accumulate in f32
//! per block of 256 points, then in f64; the unit test holds it to 1e-4
//! relative against a direct f64 sum, and the regular-grid test sees
//! `P < 1e-6` where the exact value is 0. Rows are shared out with rayon.

use super::{AnalysisError, Point2, validate_points};
use rayon::prelude::*;

/// Rows of the frequency grid computed together, so each row of the `e_x`
/// table is loaded once per block instead of once per row.
const ROWS_PER_TASK: usize = 4;
/// Points accumulated in f32 before the partial sums are added in f64.
const POINTS_PER_BLOCK: usize = 256;

/// The mean periodogram of one or more equal-size point sets.
#[derive(Clone, Debug)]
pub struct Periodogram {
    max_frequency: usize,
    /// Sum over realisations of `P`, row-major, `(2F+1)²`, index
    /// `(f_y + F) · (2F+1) + (f_x + F)`.
    sum: Vec<f64>,
    realisations: usize,
    points_per_set: Option<usize>,
    /// The radially averaged power of each added set on its own (annuli of
    /// [`super::radial::annulus_of`]), to estimate the realisation noise of the mean.
    radial_per_set: Vec<Vec<f64>>,
}

/// The largest `F` a periodogram accepts: its grid of `(2F+1)²` f64 sums
/// is then 134 MB (and each point set costs `n·(2F+1)²` terms to add).
pub const MAX_FREQUENCY: usize = 2048;

impl Periodogram {
    /// An empty accumulator on the grid `[−F, F]²` with `F = max_frequency`
    /// (at most [`MAX_FREQUENCY`]).
    pub fn new(max_frequency: usize) -> Result<Self, AnalysisError> {
        if max_frequency == 0 {
            return Err(AnalysisError::InvalidParameter {
                name: "max_frequency",
                value: "0".into(),
                reason: "must be at least 1",
            });
        }
        if max_frequency > MAX_FREQUENCY {
            return Err(AnalysisError::InvalidParameter {
                name: "max_frequency",
                value: max_frequency.to_string(),
                reason: "exceeds the maximum 2048 (a grid of 134 MB)",
            });
        }
        let side = 2 * max_frequency + 1;
        Ok(Self {
            max_frequency,
            sum: vec![0.0; side * side],
            realisations: 0,
            points_per_set: None,
            radial_per_set: Vec::new(),
        })
    }

    /// `F`: the grid covers integer frequencies `[−F, F]²`.
    pub fn max_frequency(&self) -> usize {
        self.max_frequency
    }

    /// The grid side, `2F + 1`.
    pub fn side(&self) -> usize {
        2 * self.max_frequency + 1
    }

    /// How many point sets were added.
    pub fn realisations(&self) -> usize {
        self.realisations
    }

    /// The size of the point sets added, if any.
    pub fn points_per_set(&self) -> Option<usize> {
        self.points_per_set
    }

    /// The radial power of each added set on its own: one vector per set,
    /// entry `k − 1` for the annulus of radius `k = 1..=F`.
    pub fn radial_per_set(&self) -> &[Vec<f64>] {
        &self.radial_per_set
    }

    /// Adds the periodogram of one point set. All sets must have the same size.
    pub fn add(&mut self, points: &[Point2]) -> Result<(), AnalysisError> {
        validate_points(points)?;
        if let Some(n) = self.points_per_set
            && n != points.len()
        {
            return Err(AnalysisError::MismatchedSetSize {
                expected: n,
                found: points.len(),
            });
        }
        self.points_per_set = Some(points.len());
        let single = single_periodogram(points, self.max_frequency);
        self.radial_per_set
            .push(super::radial::annulus_means(&single, self.max_frequency));
        self.sum.iter_mut().zip(&single).for_each(|(s, p)| *s += p);
        self.realisations += 1;
        Ok(())
    }

    /// The mean power at integer frequency `(fx, fy)`, `None` outside the grid
    /// or before any set was added. `P(0, 0) = N` (the DC term) is kept here;
    /// the radial statistics and the image leave it out.
    pub fn power(&self, fx: i64, fy: i64) -> Option<f64> {
        let f = self.max_frequency as i64;
        if self.realisations == 0 || fx.abs() > f || fy.abs() > f {
            return None;
        }
        let side = self.side() as i64;
        let index = (fy + f) * side + (fx + f);
        Some(self.sum[index as usize] / self.realisations as f64)
    }

    /// The mean power grid, row-major `(2F+1)²`, row `fy + F`, column `fx + F`.
    pub fn mean_grid(&self) -> Vec<f64> {
        let scale = 1.0 / self.realisations.max(1) as f64;
        self.sum.iter().map(|s| s * scale).collect()
    }
}

/// `e(f, v) = exp(−2πi f v)` for `f` in `frequencies`, split into (re, im),
/// f32, written over `re` and `im` (cleared first).
fn phase_table(
    values: impl Iterator<Item = f64>,
    frequencies: &[i64],
    re: &mut Vec<f32>,
    im: &mut Vec<f32>,
) {
    re.clear();
    im.clear();
    for v in values {
        for &f in frequencies {
            // Reduce the phase mod 1 in f64 first, so sin_cos sees a small argument.
            let turns = (f as f64 * v).rem_euclid(1.0);
            let (s, c) = (std::f64::consts::TAU * turns).sin_cos();
            re.push(c as f32);
            im.push(-s as f32);
        }
    }
}

/// The periodogram of one point set on `[−F, F]²`, row-major, not averaged.
///
/// The points are taken in blocks of [`POINTS_PER_BLOCK`]: each block's
/// phase tables are made, then every task of [`ROWS_PER_TASK`] rows adds
/// the block's sums (in f32) into its rows' f64 accumulators. Only one
/// block's tables are held; held for every point, they took `8·N·(3F+2)`
/// bytes (2 GiB at N = 100,000 and the default F, an abort under a memory
/// limit), more than the periodogram itself.
fn single_periodogram(points: &[Point2], max_frequency: usize) -> Vec<f64> {
    let f = max_frequency as i64;
    let side = 2 * max_frequency + 1;
    let n = points.len();
    let fx_values: Vec<i64> = (-f..=f).collect();
    let fy_values: Vec<i64> = (0..=f).collect();
    let rows = max_frequency + 1;
    let inv_n = 1.0 / n as f64;

    // Row fy ≥ 0 of the sums, real and imaginary parts side by side.
    let mut acc = vec![[0.0f64; 2]; rows * side];
    // ex: point-major, side entries per point. ey: point-major, F+1 entries per point.
    let (mut ex_re, mut ex_im, mut ey_re, mut ey_im) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for block in points.chunks(POINTS_PER_BLOCK) {
        phase_table(
            block.iter().map(|p| p[0]),
            &fx_values,
            &mut ex_re,
            &mut ex_im,
        );
        phase_table(
            block.iter().map(|p| p[1]),
            &fy_values,
            &mut ey_re,
            &mut ey_im,
        );
        let (ex_re, ex_im, ey_re, ey_im) = (&ex_re, &ex_im, &ey_re, &ey_im);
        acc.par_chunks_mut(ROWS_PER_TASK * side)
            .enumerate()
            .for_each(|(task, out)| {
                let first_row = task * ROWS_PER_TASK;
                let row_count = out.len() / side;
                let mut blk_re = vec![0.0f32; row_count * side];
                let mut blk_im = vec![0.0f32; row_count * side];
                for j in 0..block.len() {
                    let bre = &ex_re[j * side..(j + 1) * side];
                    let bim = &ex_im[j * side..(j + 1) * side];
                    for r in 0..row_count {
                        let a_re = ey_re[j * rows + first_row + r];
                        let a_im = ey_im[j * rows + first_row + r];
                        let ore = &mut blk_re[r * side..(r + 1) * side];
                        let oim = &mut blk_im[r * side..(r + 1) * side];
                        for k in 0..side {
                            ore[k] += a_re * bre[k] - a_im * bim[k];
                            oim[k] += a_re * bim[k] + a_im * bre[k];
                        }
                    }
                }
                for (k, a) in out.iter_mut().enumerate() {
                    a[0] += blk_re[k] as f64;
                    a[1] += blk_im[k] as f64;
                }
            });
    }
    let upper: Vec<f64> = acc
        .iter()
        .map(|[re, im]| (re * re + im * im) * inv_n)
        .collect();

    // Row fy ≥ 0 is upper[fy]; row −fy mirrors it: P(−fx, −fy) = P(fx, fy).
    let mut grid = vec![0.0f64; side * side];
    for fy in 0..=max_frequency {
        let src = &upper[fy * side..(fy + 1) * side];
        let top = (max_frequency + fy) * side;
        grid[top..top + side].copy_from_slice(src);
        let bottom = (max_frequency - fy) * side;
        for (k, &p) in src.iter().enumerate() {
            grid[bottom + (side - 1 - k)] = p;
        }
    }
    grid
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Direct evaluation of `|Σ exp(−2πi f·x)|² / N` in f64, for one frequency.
    fn direct(points: &[Point2], fx: i64, fy: i64) -> f64 {
        let (mut re, mut im) = (0.0f64, 0.0f64);
        for p in points {
            let phase = std::f64::consts::TAU * (fx as f64 * p[0] + fy as f64 * p[1]);
            re += phase.cos();
            im -= phase.sin();
        }
        (re * re + im * im) / points.len() as f64
    }

    #[test]
    fn matches_direct_sum_everywhere_including_mirrored_rows() {
        let points: Vec<Point2> = (0..300)
            .map(|i| {
                let t = i as f64;
                [(t * 0.618_034).fract(), (t * t * 0.001_37 + 0.1).fract()]
            })
            .collect();
        let mut p = Periodogram::new(9).unwrap();
        p.add(&points).unwrap();
        for fy in -9..=9 {
            for fx in -9..=9 {
                let want = direct(&points, fx, fy);
                let got = p.power(fx, fy).unwrap();
                assert!(
                    (got - want).abs() <= 1e-4 * want.max(1.0),
                    "({fx},{fy}): {got} vs {want}"
                );
            }
        }
        assert!((p.power(0, 0).unwrap() - 300.0).abs() < 1e-3);
        assert!(p.power(10, 0).is_none());
    }

    #[test]
    fn refuses_sets_of_different_sizes() {
        let mut p = Periodogram::new(2).unwrap();
        p.add(&[[0.1, 0.1], [0.5, 0.5]]).unwrap();
        assert!(matches!(
            p.add(&[[0.1, 0.1], [0.5, 0.5], [0.7, 0.2]]),
            Err(AnalysisError::MismatchedSetSize { .. })
        ));
        assert!(Periodogram::new(0).is_err());
    }
}
