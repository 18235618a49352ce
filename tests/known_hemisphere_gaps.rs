//! Known problems, not yet fixed, written as the tests that will pass once
//! they are (README, Status, "Known and not fixed"; found by a review in
//! session 36). They are ignored so that CI stays meaningful; run them with
//! `cargo test --release --test known_hemisphere_gaps -- --ignored`. The
//! polyomino sampler's two, fixed in session 37, are now in
//! `tests/hemisphere_cut_sun.rs`.
//!
//! The probe: 1024×512, black but for one pixel of 1e5 at (300, 160). For
//! the normals below, the horizon passes through that pixel.

use glam::Vec3;
use polyomino::probe::{Probe, ProbeOptions};
use polyomino::sampler::Hemisphere;
use polyomino::sampler::build::build;
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use std::sync::Arc;

fn lone_sun() -> Arc<Probe> {
    let (w, h) = (1024usize, 512usize);
    let mut px = vec![[0.0f32; 3]; w * h];
    px[160 * w + 300] = [1e5; 3];
    Arc::new(Probe::from_pixels(w, h, px, ProbeOptions::new()).unwrap())
}

/// The mean number of samples per call of `n` over `calls` seeds.
fn mean_count(sampler: &str, normal: Vec3, n: usize, calls: u64) -> f64 {
    let s = build(sampler, lone_sun()).unwrap();
    let hemisphere = Hemisphere::new(normal).unwrap();
    let mut out = Vec::new();
    let mut total = 0usize;
    for seed in 0..calls {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        s.sample(n, Some(hemisphere), &mut rng, &mut out).unwrap();
        total += out.len();
    }
    total as f64 / calls as f64
}

/// A quarter of the sun is above this horizon, but the warp's one midpoint
/// latitude a row puts it all below: P(H) = 0 and no samples.
#[test]
#[ignore = "known: the warp's P(H) takes one midpoint latitude a row from 256 rows up"]
fn jitter_and_sobol_sample_a_sun_the_horizon_cuts() {
    for sampler in ["jitter", "sobol"] {
        let count = mean_count(
            sampler,
            Vec3::new(-0.36341152, 0.7495047, -0.5533307),
            16,
            20,
        );
        assert!(count > 8.0, "{sampler}: {count} samples per call of 16");
    }
}
