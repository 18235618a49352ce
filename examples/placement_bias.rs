//! Measures the bias of the placements of the polyomino sampler on the
//! courtyard probe: the estimate of a clamped cosine lobe about +Y (truth π)
//! and of the probe's own luminance integral (truth by brute force), as mean
//! ± standard error over 100,000 randomised calls at n = 16 and 256.
//!
//! `cargo run --release --example placement_bias`

use glam::DVec3;
use polyomino::importance::ImportanceMap;
use polyomino::probe::{Probe, ProbeOptions};
use polyomino::sampler::EnvSampler;
use polyomino::sampler::polyomino::{Acceptance, Placement, PolyominoOptions, PolyominoSampler};
use rand::SeedableRng;
use rayon::prelude::*;
use std::sync::Arc;
fn main() {
    let probe = Arc::new(
        Probe::load(
            concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/probes/courtyard.exr"),
            ProbeOptions::new(),
        )
        .unwrap(),
    );
    let map = ImportanceMap::build(&probe);
    for placement in [Placement::Tabulated, Placement::Hybrid, Placement::Density] {
        let s = PolyominoSampler::new(
            probe.clone(),
            &map,
            PolyominoOptions::new()
                .placement(placement)
                .acceptance(Acceptance::Threshold),
        );
        for n in [16usize, 256] {
            let calls = 100_000;
            let truth_cos = std::f64::consts::PI;
            let truth_l = probe.integral_luminance();
            let (a, a2, b, b2) = (0..calls)
                .into_par_iter()
                .map(|c| {
                    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(c as u64);
                    let mut out = Vec::new();
                    s.sample(n, None, &mut rng, &mut out).unwrap();
                    let e1: f64 = out
                        .iter()
                        .map(|x| x.weight as f64 * x.direction.as_dvec3().dot(DVec3::Y).max(0.0))
                        .sum();
                    let e2: f64 = out
                        .iter()
                        .map(|x| x.weight as f64 * polyomino::probe::luminance(x.radiance) as f64)
                        .sum();
                    (e1, e1 * e1, e2, e2 * e2)
                })
                .reduce(
                    || (0.0, 0.0, 0.0, 0.0),
                    |x, y| (x.0 + y.0, x.1 + y.1, x.2 + y.2, x.3 + y.3),
                );
            let k = calls as f64;
            let (m1, m2) = (a / k, b / k);
            let se1 = ((a2 / k - m1 * m1) / k).sqrt();
            let se2 = ((b2 / k - m2 * m2) / k).sqrt();
            println!(
                "{placement:?} n={n}: cosine bias {:+.3}% ± {:.3}%, probe bias {:+.3}% ± {:.3}%",
                100.0 * (m1 / truth_cos - 1.0),
                100.0 * se1 / truth_cos,
                100.0 * (m2 / truth_l - 1.0),
                100.0 * se2 / truth_l
            );
        }
    }
}
