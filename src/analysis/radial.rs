//! Radial statistics of a mean periodogram: the radially averaged power
//! spectrum and anisotropy over annuli of width 1, the disc means of the
//! power, and the spectral metrics derived from them — effective Nyquist
//! frequency and oscillation (Heck, Schlömer and Deussen 2013, as computed by
//! their psa tool), low-frequency power and the highest radial peak.
//!
//! Definitions (all frequencies are integer cycles per unit length on the
//! torus, `N` points per set, `R` sets averaged):
//!
//! * Annulus `k = 1..=F` holds the lattice frequencies `f ≠ 0` with
//!   `round(|f|) = k`, i.e. `k − ½ ≤ |f| < k + ½`; it is complete for `k ≤ F`.
//!   The radial power `P_r(k)` is the mean of the (realisation-averaged)
//!   periodogram over the annulus; white noise has `E[P] = 1` at every `f ≠ 0`.
//! * Anisotropy `A(k) = 10 log10(s²(k) / P_r(k)²)` dB, `s²` the unbiased
//!   variance of the periodogram within the annulus (Lagae and Dutré 2008;
//!   psa). An isotropic set averaged over `R` realisations sits near
//!   `−10 log10 R` dB, the level of white noise.
//! * Disc mean `C(ρ)`: the mean periodogram over all lattice `f` with
//!   `0 < |f| ≤ ρ`, evaluated at every distinct lattice radius. psa computes
//!   the same quantity from its continuous radial power as `(2/ρ²)∫₀^ρ P(ν)ν dν`.
//! * Effective Nyquist frequency (psa's rule): let `ρ₁` be the first lattice
//!   radius `≥ √N/2` with `C(ρ₁) > 0.5`, and `ρ₀` the largest radius `≤ ρ₁`
//!   with `C(ρ₀) < 0.1`. The low-power disc has radius `ρ₀`, a signal of
//!   frequency up to `ρ₀/2` is sampled without aliasing into the disc, and
//!   psa reports `ν_eff = (ρ₀/2) / (√N/2) = ρ₀/√N`, i.e. relative to the Nyquist
//!   frequency `√N/2` of the `√N × √N` grid. We report the same number. It is
//!   0 when no radius has `C < 0.1` (white noise), `None` when `C` never
//!   exceeds 0.5 within the grid.
//! * Oscillation (psa's rule): `ν_osc` is the first annulus where the radial
//!   power reaches 0.98 (or, if it never does, where it is largest); over the
//!   annuli `ν_osc ≤ k ≤ min(ν_osc + 5√N, F)` (psa: ten times `√N/2`),
//!   `oscillation = 10 · sqrt(Σ w_k [(P_r(k) − 1)² − v_k] / Σ w_k)` with
//!   `w_k` the number of lattice points in annulus `k` (the discrete form of
//!   psa's `2πν dν` weighting). `v_k`, our addition, is the variance of the
//!   mean `P_r(k)` over the `R` realisations (sample variance / R): it removes
//!   the expected contribution of estimation noise, which psa avoids instead by
//!   deriving a smooth spectrum from the radial distribution function. Without
//!   it white noise at `R = 10`, `N = 1024`, `F = 192` would read about 0.2
//!   (10 · sqrt of the weighted mean of `v_k ≈ 1/(R π k)`) instead of 0.
//! * Low-frequency power: `C(ρ₀/2)`, the mean power over the disc of half the
//!   low-power radius (half the effective Nyquist frequency in the units of
//!   the brief, `ν_eff·√N / 2`), relative to white noise = 1. Area-weighted,
//!   hence stricter than an unweighted mean of the annuli. `None` when the
//!   disc holds no lattice frequency (e.g. `ν_eff = 0`).
//! * Max peak: the largest `P_r(k)` over `k = 1..=F`.

use super::{AnalysisError, periodogram::Periodogram};

/// The annulus of lattice frequency `(fx, fy)`: `round(|f|)`, or `None` for
/// the DC term and beyond the last complete annulus `F`.
#[inline]
pub fn annulus_of(fx: i64, fy: i64, max_frequency: usize) -> Option<usize> {
    let k = (((fx * fx + fy * fy) as f64).sqrt()).round() as usize;
    (k != 0 && k <= max_frequency).then_some(k)
}

/// The mean of a row-major `(2F+1)²` grid over each annulus `k = 1..=F`
/// (entry `k − 1`).
pub fn annulus_means(grid: &[f64], max_frequency: usize) -> Vec<f64> {
    let (sum, count) = annulus_sums(grid, max_frequency);
    sum.iter()
        .zip(&count)
        .map(|(&s, &c)| s / c.max(1) as f64)
        .collect()
}

fn annulus_sums(grid: &[f64], max_frequency: usize) -> (Vec<f64>, Vec<usize>) {
    let f = max_frequency as i64;
    let side = 2 * max_frequency + 1;
    let mut sum = vec![0.0; max_frequency];
    let mut count = vec![0usize; max_frequency];
    for fy in -f..=f {
        for fx in -f..=f {
            if let Some(k) = annulus_of(fx, fy, max_frequency) {
                sum[k - 1] += grid[((fy + f) as usize) * side + (fx + f) as usize];
                count[k - 1] += 1;
            }
        }
    }
    (sum, count)
}

/// The radial statistics of a mean periodogram (see the module doc for the
/// definitions).
#[derive(Clone, Debug)]
pub struct RadialSpectrum {
    points_per_set: usize,
    realisations: usize,
    /// `P_r(k)` for `k = 1..=F` at index `k − 1`.
    power: Vec<f64>,
    /// `A(k)` in dB (NaN where the power is 0).
    anisotropy_db: Vec<f64>,
    /// Lattice frequencies per annulus.
    count: Vec<usize>,
    /// Variance of the mean `P_r(k)` across realisations (0 when `R < 2`).
    variance_of_mean: Vec<f64>,
    /// Distinct lattice radii `0 < ρ ≤ F`, ascending.
    disc_radius: Vec<f64>,
    /// `C(ρ)` at each of `disc_radius`.
    disc_mean: Vec<f64>,
}

impl RadialSpectrum {
    /// Radial statistics of `periodogram`, which must hold at least one set.
    pub fn new(periodogram: &Periodogram) -> Result<Self, AnalysisError> {
        let n = periodogram
            .points_per_set()
            .ok_or(AnalysisError::NoRealisations)?;
        let f = periodogram.max_frequency();
        let fi = f as i64;
        let side = periodogram.side();
        let grid = periodogram.mean_grid();
        let (sum, count) = annulus_sums(&grid, f);
        let power: Vec<f64> = sum
            .iter()
            .zip(&count)
            .map(|(&s, &c)| s / c.max(1) as f64)
            .collect();

        let mut squares = vec![0.0; f];
        let mut lattice: Vec<(i64, f64)> = Vec::new();
        for fy in -fi..=fi {
            for fx in -fi..=fi {
                let p = grid[((fy + fi) as usize) * side + (fx + fi) as usize];
                if let Some(k) = annulus_of(fx, fy, f) {
                    let d = p - power[k - 1];
                    squares[k - 1] += d * d;
                }
                let r2 = fx * fx + fy * fy;
                if r2 != 0 && r2 <= fi * fi {
                    lattice.push((r2, p));
                }
            }
        }
        let anisotropy_db = squares
            .iter()
            .zip(&count)
            .zip(&power)
            .map(|((&sq, &c), &p)| {
                let variance = sq / (c.max(2) - 1) as f64;
                10.0 * (variance / (p * p)).log10()
            })
            .collect();

        lattice.sort_unstable_by_key(|&(r2, _)| r2);
        let mut disc_radius = Vec::new();
        let mut disc_mean = Vec::new();
        let (mut running_sum, mut running_count) = (0.0, 0usize);
        for (i, &(r2, p)) in lattice.iter().enumerate() {
            running_sum += p;
            running_count += 1;
            if lattice.get(i + 1).is_none_or(|&(next, _)| next != r2) {
                disc_radius.push((r2 as f64).sqrt());
                disc_mean.push(running_sum / running_count as f64);
            }
        }

        let sets = periodogram.radial_per_set();
        let r = sets.len();
        let variance_of_mean = (0..f)
            .map(|k| {
                if r < 2 {
                    return 0.0;
                }
                let mean = sets.iter().map(|s| s[k]).sum::<f64>() / r as f64;
                let var = sets.iter().map(|s| (s[k] - mean).powi(2)).sum::<f64>() / (r - 1) as f64;
                var / r as f64
            })
            .collect();

        Ok(Self {
            points_per_set: n,
            realisations: periodogram.realisations(),
            power,
            anisotropy_db,
            count,
            variance_of_mean,
            disc_radius,
            disc_mean,
        })
    }

    /// A spectrum of `level` at every annulus `1..=max_frequency`, for
    /// testing what draws spectra.
    #[cfg(test)]
    pub(crate) fn flat(points_per_set: usize, max_frequency: usize, level: f64) -> Self {
        Self {
            points_per_set,
            realisations: 1,
            power: vec![level; max_frequency],
            anisotropy_db: vec![0.0; max_frequency],
            count: vec![1; max_frequency],
            variance_of_mean: vec![0.0; max_frequency],
            disc_radius: Vec::new(),
            disc_mean: Vec::new(),
        }
    }

    /// Points per set, `N`.
    pub fn points_per_set(&self) -> usize {
        self.points_per_set
    }

    /// Number of sets averaged, `R`.
    pub fn realisations(&self) -> usize {
        self.realisations
    }

    /// `F`, the last annulus.
    pub fn max_frequency(&self) -> usize {
        self.power.len()
    }

    /// `P_r(k)` for `k = 1..=F` at index `k − 1`.
    pub fn power(&self) -> &[f64] {
        &self.power
    }

    /// `A(k)` in dB for `k = 1..=F` at index `k − 1`.
    pub fn anisotropy_db(&self) -> &[f64] {
        &self.anisotropy_db
    }

    /// Lattice frequencies in annulus `k` at index `k − 1`.
    pub fn counts(&self) -> &[usize] {
        &self.count
    }

    /// Standard error of `P_r(k)` across realisations (0 when `R < 2`).
    pub fn standard_error(&self) -> Vec<f64> {
        self.variance_of_mean.iter().map(|v| v.sqrt()).collect()
    }

    /// `C(ρ)`: the mean power over lattice frequencies `0 < |f| ≤ radius`,
    /// `None` when there are none (`radius < 1`) or `radius > F`.
    pub fn disc_mean(&self, radius: f64) -> Option<f64> {
        if radius > self.max_frequency() as f64 {
            return None;
        }
        let last = self.disc_radius.partition_point(|&r| r <= radius + 1e-9);
        last.checked_sub(1).map(|i| self.disc_mean[i])
    }

    /// The effective Nyquist frequency relative to `√N/2` (psa's number,
    /// `ρ₀/√N`; see the module doc). `None` if `C` never exceeds 0.5 on the grid.
    pub fn effective_nyquist(&self) -> Option<f64> {
        let sqrt_n = (self.points_per_set as f64).sqrt();
        let start = self.disc_radius.partition_point(|&r| r < sqrt_n / 2.0);
        let above = (start..self.disc_radius.len()).find(|&i| self.disc_mean[i] > 0.5)?;
        let low = (0..=above).rev().find(|&i| self.disc_mean[i] < 0.1);
        Some(low.map_or(0.0, |i| self.disc_radius[i] / sqrt_n))
    }

    /// Mean power over the disc of half the low-power radius, `C(ρ₀/2)`,
    /// relative to white noise = 1. `None` when `ν_eff` is unknown or the disc
    /// holds no lattice frequency.
    pub fn low_frequency_power(&self) -> Option<f64> {
        let sqrt_n = (self.points_per_set as f64).sqrt();
        let rho0 = self.effective_nyquist()? * sqrt_n;
        self.disc_mean(rho0 / 2.0)
    }

    /// The oscillation metric (see the module doc), with the annulus range it
    /// was measured over. `None` when that range is empty.
    pub fn oscillation(&self) -> Option<(f64, std::ops::RangeInclusive<usize>)> {
        let sqrt_n = (self.points_per_set as f64).sqrt();
        let (mut best_k, mut best_p) = (1usize, f64::NEG_INFINITY);
        for (i, &p) in self.power.iter().enumerate() {
            if p > best_p {
                best_p = p;
                best_k = i + 1;
            }
            if best_p >= 0.98 {
                break;
            }
        }
        let last = ((best_k as f64 + 5.0 * sqrt_n).floor() as usize).min(self.max_frequency());
        if last <= best_k {
            return None;
        }
        let (mut weighted, mut weight) = (0.0, 0.0);
        for k in best_k..=last {
            let w = self.count[k - 1] as f64;
            let d = self.power[k - 1] - 1.0;
            weighted += w * (d * d - self.variance_of_mean[k - 1]);
            weight += w;
        }
        Some((10.0 * (weighted / weight).max(0.0).sqrt(), best_k..=last))
    }

    /// The largest radial power `P_r(k)`, `k = 1..=F`.
    pub fn max_peak(&self) -> f64 {
        self.power.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn annuli_partition_the_disc_and_skip_dc() {
        assert_eq!(annulus_of(0, 0, 5), None);
        assert_eq!(annulus_of(1, 1, 5), Some(1));
        assert_eq!(annulus_of(3, 4, 5), Some(5));
        assert_eq!(annulus_of(5, 5, 5), None);
        // Every lattice point with round(|f|) = k <= F lies in the grid.
        let f = 12usize;
        let grid = vec![1.0; (2 * f + 1) * (2 * f + 1)];
        let means = annulus_means(&grid, f);
        assert!(means.iter().all(|&m| (m - 1.0).abs() < 1e-15));
    }

    #[test]
    fn disc_mean_of_a_known_grid() {
        // A single set of 2 points at (0,0) and (1/2, 0): P(f) = 2 cos²(π fx) / ...
        // = |1 + e^{-iπ fx}|² / 2, i.e. 2 for even fx and 0 for odd fx.
        let mut p = Periodogram::new(3).unwrap();
        p.add(&[[0.0, 0.0], [0.5, 0.0]]).unwrap();
        let radial = RadialSpectrum::new(&p).unwrap();
        // Radius 1: (±1, 0) → 0, (0, ±1) → 2: mean 1.
        assert!((radial.disc_mean(1.0).unwrap() - 1.0).abs() < 1e-6);
        // Radius √2 adds (±1, ±1) → 0: mean 4/8.
        assert!((radial.disc_mean(1.5).unwrap() - 0.5).abs() < 1e-6);
        assert_eq!(radial.disc_mean(0.5), None);
        assert_eq!(radial.disc_mean(3.5), None);
    }
}
