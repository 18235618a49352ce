//! The per-(sampler, spp) summary of a sweep: mean and sample standard
//! deviation across seeds of RMSE, relMSE and seconds, in the order the
//! samplers and spps were given. This is what the plots and the stdout
//! table show; [`rmse_at_time`] reads a sampler's error at a given render
//! time off its error-against-time curve, for equal-time comparisons.

use super::error::mean_and_sigma;
use super::runner::Run;

/// The statistics of one sampler at one spp across seeds.
#[derive(Clone, Debug, PartialEq)]
pub struct SummaryRow {
    pub sampler: String,
    pub spp: u32,
    pub seeds: usize,
    pub rmse_mean: f64,
    pub rmse_sigma: f64,
    pub relmse_mean: f64,
    pub relmse_sigma: f64,
    pub seconds_mean: f64,
    pub seconds_sigma: f64,
}

/// One row per (sampler, spp) present in `runs`, samplers in first-seen
/// order, spps ascending.
pub fn summarise(runs: &[Run]) -> Vec<SummaryRow> {
    let mut samplers: Vec<&str> = Vec::new();
    for r in runs {
        if !samplers.contains(&r.sampler.as_str()) {
            samplers.push(&r.sampler);
        }
    }
    let mut rows = Vec::new();
    for sampler in samplers {
        let mut spps: Vec<u32> = runs
            .iter()
            .filter(|r| r.sampler == sampler)
            .map(|r| r.spp)
            .collect();
        spps.sort_unstable();
        spps.dedup();
        for spp in spps {
            let group: Vec<&Run> = runs
                .iter()
                .filter(|r| r.sampler == sampler && r.spp == spp)
                .collect();
            let stat = |f: fn(&Run) -> f64| {
                mean_and_sigma(&group.iter().map(|r| f(r)).collect::<Vec<_>>())
            };
            let (rmse_mean, rmse_sigma) = stat(|r| r.rmse);
            let (relmse_mean, relmse_sigma) = stat(|r| r.relmse);
            let (seconds_mean, seconds_sigma) = stat(|r| r.seconds);
            rows.push(SummaryRow {
                sampler: sampler.to_owned(),
                spp,
                seeds: group.len(),
                rmse_mean,
                rmse_sigma,
                relmse_mean,
                relmse_sigma,
                seconds_mean,
                seconds_sigma,
            });
        }
    }
    rows
}

impl SummaryRow {
    /// The standard error of [`Self::rmse_mean`] relative to it:
    /// `σ / (√seeds · mean)`; NaN for one seed, whose spread is unknown.
    pub fn rmse_relative_error(&self) -> f64 {
        if self.seeds < 2 {
            return f64::NAN;
        }
        self.rmse_sigma / ((self.seeds as f64).sqrt() * self.rmse_mean)
    }
}

/// A ratio of two mean RMSEs and its standard error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ratio {
    pub value: f64,
    /// NaN where either mean's is unknown (one seed).
    pub standard_error: f64,
}

impl Ratio {
    /// `a / b` for two means with relative standard errors `ra` and `rb`,
    /// propagated to first order as if the two were independent:
    /// `(a/b)·√(ra² + rb²)`. Two samplers' renders of one seed share their
    /// camera and BSDF random streams, so their errors may correlate
    /// positively; then this overstates the ratio's uncertainty.
    pub fn of(a: f64, ra: f64, b: f64, rb: f64) -> Self {
        let value = a / b;
        Self {
            value,
            standard_error: value * ra.hypot(rb),
        }
    }
}

/// The mean RMSE of `sampler` at mean render time `seconds`, interpolated
/// linearly in log-log between the two of its (seconds, RMSE) points that
/// bracket it; `None` outside the measured time range (no extrapolation).
pub fn rmse_at_time(rows: &[SummaryRow], sampler: &str, seconds: f64) -> Option<f64> {
    rmse_and_error_at_time(rows, sampler, seconds).map(|(rmse, _)| rmse)
}

/// [`rmse_at_time`] with the relative standard error of the interpolated
/// value: the bracketing points' relative errors interpolated with the same
/// weights (the points are independent renders, so this is at most the
/// larger of the two; an upper bound of the interpolant's own error).
pub fn rmse_and_error_at_time(
    rows: &[SummaryRow],
    sampler: &str,
    seconds: f64,
) -> Option<(f64, f64)> {
    let mut points: Vec<(f64, f64, f64)> = rows
        .iter()
        .filter(|r| r.sampler == sampler && r.seconds_mean > 0.0 && r.rmse_mean > 0.0)
        .map(|r| {
            (
                r.seconds_mean.ln(),
                r.rmse_mean.ln(),
                r.rmse_relative_error(),
            )
        })
        .collect();
    if seconds.is_nan() || seconds <= 0.0 || points.is_empty() {
        return None;
    }
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    let t = seconds.ln();
    if let Some(p) = points.iter().find(|p| p.0 == t) {
        return Some((p.1.exp(), p.2));
    }
    points.windows(2).find_map(|w| {
        let ((t0, e0, r0), (t1, e1, r1)) = (w[0], w[1]);
        (t0 < t && t < t1).then(|| {
            let f = (t - t0) / (t1 - t0);
            ((e0 + f * (e1 - e0)).exp(), r0 + f * (r1 - r0))
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(sampler: &str, spp: u32, seed: u64, rmse: f64, seconds: f64) -> Run {
        Run {
            sampler: sampler.into(),
            spp,
            seed,
            rmse,
            relmse: rmse * 2.0,
            seconds,
            rays: 10,
        }
    }

    #[test]
    fn ratios_carry_the_standard_error_of_both_means() {
        // RMSEs 1, 2 and 3 over three seeds: mean 2, σ 1, so the mean's
        // relative standard error is 1/(√3·2).
        let runs: Vec<Run> = [1.0, 2.0, 3.0]
            .iter()
            .enumerate()
            .map(|(k, &e)| run("a", 4, k as u64, e, 1.0))
            .chain((0..3).map(|k| run("b", 4, k, 4.0, 1.0)))
            .collect();
        let rows = summarise(&runs);
        let ra = rows[0].rmse_relative_error();
        assert!((ra - 1.0 / (2.0 * 3f64.sqrt())).abs() < 1e-12, "{ra}");
        assert_eq!(rows[1].rmse_relative_error(), 0.0);
        let ratio = Ratio::of(rows[0].rmse_mean, ra, rows[1].rmse_mean, 0.0);
        assert_eq!(ratio.value, 0.5);
        assert!((ratio.standard_error - 0.5 * ra).abs() < 1e-12);
        let both = Ratio::of(1.0, 0.03, 2.0, 0.04);
        assert!((both.standard_error - 0.5 * 0.05).abs() < 1e-12);
        // One seed: no spread, so no error.
        let single = summarise(&[run("c", 4, 0, 1.0, 1.0)]);
        assert!(single[0].rmse_relative_error().is_nan());
    }

    #[test]
    fn the_interpolated_error_lies_between_the_bracketing_points() {
        let runs: Vec<Run> = [(1.0, 0.9, 1.1), (4.0, 0.45, 0.65)]
            .iter()
            .flat_map(|&(t, lo, hi)| [run("a", t as u32, 0, lo, t), run("a", t as u32, 1, hi, t)])
            .collect();
        let rows = summarise(&runs);
        let (r0, r1) = (rows[0].rmse_relative_error(), rows[1].rmse_relative_error());
        let (rmse, rel) = rmse_and_error_at_time(&rows, "a", 2.0).unwrap();
        assert!((rmse - rmse_at_time(&rows, "a", 2.0).unwrap()).abs() < 1e-15);
        assert!((rel - 0.5 * (r0 + r1)).abs() < 1e-12, "{rel} {r0} {r1}");
        assert!(rmse_and_error_at_time(&rows, "a", 8.0).is_none());
    }

    #[test]
    fn rmse_at_time_interpolates_in_log_log_and_refuses_to_extrapolate() {
        // rmse = 1/sqrt(t): a straight line in log-log, so interpolation is exact.
        let runs: Vec<Run> = [1.0, 4.0, 16.0]
            .iter()
            .enumerate()
            .map(|(i, &t): (usize, &f64)| run("a", 1 << i, 0, 1.0 / t.sqrt(), t))
            .collect();
        let rows = summarise(&runs);
        assert!((rmse_at_time(&rows, "a", 2.0).unwrap() - 2f64.sqrt().recip()).abs() < 1e-12);
        assert!((rmse_at_time(&rows, "a", 9.0).unwrap() - 1.0 / 3.0).abs() < 1e-12);
        assert_eq!(rmse_at_time(&rows, "a", 4.0), Some(0.5));
        assert_eq!(rmse_at_time(&rows, "a", 0.5), None);
        assert_eq!(rmse_at_time(&rows, "a", 17.0), None);
        assert_eq!(rmse_at_time(&rows, "b", 2.0), None);
    }

    #[test]
    fn groups_by_sampler_and_spp_with_mean_and_sigma() {
        let runs = vec![
            run("b", 4, 0, 1.0, 0.5),
            run("a", 1, 0, 3.0, 0.1),
            run("b", 4, 1, 3.0, 1.5),
            run("b", 1, 0, 9.0, 0.2),
        ];
        let rows = summarise(&runs);
        let keys: Vec<(&str, u32)> = rows.iter().map(|r| (r.sampler.as_str(), r.spp)).collect();
        assert_eq!(keys, vec![("b", 1), ("b", 4), ("a", 1)]);
        let b4 = &rows[1];
        assert_eq!(b4.seeds, 2);
        assert_eq!(b4.rmse_mean, 2.0);
        assert!((b4.rmse_sigma - 2f64.sqrt()).abs() < 1e-12);
        assert_eq!(b4.relmse_mean, 4.0);
        assert_eq!(b4.seconds_mean, 1.0);
        assert_eq!(rows[0].rmse_sigma, 0.0);
    }
}
