//! Helpers shared by the polyomino sampler's integration tests: the shipped
//! probes, samplers built on them, and estimates of `Σ w f` over
//! randomised calls. (Each test crate uses its own subset.)
#![allow(dead_code)]

use polyomino::importance::ImportanceMap;
use polyomino::probe::{Probe, ProbeOptions};
use polyomino::sampler::polyomino::{Acceptance, Placement, PolyominoOptions, PolyominoSampler};
use polyomino::sampler::{EnvSample, EnvSampler, Hemisphere};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;
use std::sync::Arc;

pub const PROBES: [&str; 3] = ["courtyard.exr", "sunset.exr", "studio.exr"];

/// Every probe shipped in `scenes/probes`: [`PROBES`], the studio in its
/// original float DWAB encoding, and the courtyard as a 512×256 Radiance
/// file (a coarser importance map).
pub const SHIPPED_PROBES: [&str; 5] = [
    "courtyard.exr",
    "sunset.exr",
    "studio.exr",
    "studio-dwab.exr",
    "courtyard-512.hdr",
];

pub fn load(name: &str) -> Arc<Probe> {
    let path = format!("{}/scenes/probes/{name}", env!("CARGO_MANIFEST_DIR"));
    Arc::new(Probe::load(&path, ProbeOptions::new()).expect("shipped probe loads"))
}

pub fn sampler(probe: &Arc<Probe>, placement: Placement) -> (PolyominoSampler, ImportanceMap) {
    sampler_with(probe, placement, Acceptance::Threshold)
}

pub fn sampler_with(
    probe: &Arc<Probe>,
    placement: Placement,
    acceptance: Acceptance,
) -> (PolyominoSampler, ImportanceMap) {
    let map = ImportanceMap::build(probe);
    let s = PolyominoSampler::new(
        probe.clone(),
        &map,
        PolyominoOptions::new()
            .placement(placement)
            .acceptance(acceptance),
    );
    (s, map)
}

/// Mean and standard error of `Σ w f` over randomised calls.
pub fn estimate(
    s: &PolyominoSampler,
    n: usize,
    hemisphere: Option<Hemisphere>,
    calls: usize,
    f: &(dyn Fn(&EnvSample) -> f64 + Sync),
) -> (f64, f64) {
    Sums::default()
        .add(s, n, hemisphere, calls, f)
        .mean_and_error()
}

/// Running sums of `Σ w f` and its square over calls 0, 1, 2, … (call `c`
/// seeded with `0xB1A5 + c`), so that more calls extend the same sequence.
#[derive(Clone, Copy, Default)]
pub struct Sums {
    pub calls: usize,
    sum: f64,
    sum2: f64,
}

impl Sums {
    /// The next `more` calls added.
    pub fn add(
        self,
        s: &PolyominoSampler,
        n: usize,
        hemisphere: Option<Hemisphere>,
        more: usize,
        f: &(dyn Fn(&EnvSample) -> f64 + Sync),
    ) -> Sums {
        let (sum, sum2) = (self.calls..self.calls + more)
            .into_par_iter()
            .map(|c| {
                let mut rng = Pcg64Mcg::seed_from_u64(0xB1A5 + c as u64);
                let mut out = Vec::new();
                s.sample(n, hemisphere, &mut rng, &mut out).unwrap();
                let e: f64 = out.iter().map(|x| x.weight as f64 * f(x)).sum();
                (e, e * e)
            })
            .reduce(|| (0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
        Sums {
            calls: self.calls + more,
            sum: self.sum + sum,
            sum2: self.sum2 + sum2,
        }
    }

    /// The mean, and its standard error.
    pub fn mean_and_error(&self) -> (f64, f64) {
        let calls = self.calls as f64;
        let mean = self.sum / calls;
        let var = (self.sum2 / calls - mean * mean).max(0.0);
        (mean, (var / calls).sqrt())
    }
}

pub fn luminance_of(e: &EnvSample) -> f64 {
    polyomino::probe::luminance(e.radiance) as f64
}
