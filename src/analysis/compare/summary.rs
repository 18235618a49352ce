//! The per-(sampler, spp) summary of a sweep: mean and sample standard
//! deviation across seeds of RMSE, relMSE and seconds, in the order the
//! samplers and spps were given. This is what the plots and the stdout
//! table show.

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
