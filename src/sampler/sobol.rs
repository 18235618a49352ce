//! The `sobol` baseline, pbrt-v4's default: the 2D Owen-scrambled Sobol
//! sequence (`sobol_burley`, dimensions 0 and 1) warped through the lat-long
//! luminance distribution ([`LatLongWarp`]). The scramble seed is a fresh
//! `u32` from the caller's RNG per call.
//!
//! `sobol_burley` serves at most 2¹⁶ points per seed, so a call needing more
//! points uses consecutive blocks of 2¹⁶, each with its own seed; every point
//! is still marginally uniform, so `w = 1/(N·pdf)` stays unbiased.
//! Hemisphere restriction as for `jitter` ([`HemisphereDraw`](crate::sampler::warp::HemisphereDraw)).

use crate::probe::Probe;
use crate::sampler::warp::{LatLongWarp, debug_warp_sampler, sample_warped, warp_pdf};
use crate::sampler::{EnvSample, EnvSampler, Hemisphere, SampleError};
use glam::Vec3;
use std::sync::Arc;

/// Largest `n` per call.
pub const MAX_SAMPLES: usize = 1 << 26;

/// Points per scramble seed.
const BLOCK: usize = 1 << 16;

/// Owen-scrambled Sobol baseline.
///
/// `Debug` prints the name and the probe's size, not the warp's tables.
pub struct SobolSampler {
    warp: Arc<LatLongWarp>,
}

impl SobolSampler {
    /// Builds the lat-long warp of `probe`.
    pub fn new(probe: Arc<Probe>) -> Self {
        Self::from_warp(Arc::new(LatLongWarp::new(probe)))
    }

    /// Shares an existing warp.
    pub fn from_warp(warp: Arc<LatLongWarp>) -> Self {
        Self { warp }
    }
}

/// The first `count` points of the 2D scrambled Sobol sequence, seeded from `rng`.
pub fn sobol_points(count: usize, rng: &mut dyn rand::Rng) -> Vec<(f64, f64)> {
    let mut points = Vec::with_capacity(count);
    visit_sobol_points(count, rng, &mut |p| points.push(p));
    points
}

/// [`sobol_points`] handed to `visit` one at a time, in the same order.
pub fn visit_sobol_points(
    count: usize,
    rng: &mut dyn rand::Rng,
    visit: &mut dyn FnMut((f64, f64)),
) {
    let mut start = 0;
    while start < count {
        let seed = rng.next_u32();
        let end = (start + BLOCK).min(count);
        for k in 0..(end - start) as u32 {
            let x = sobol_burley::sample(k, 0, seed) as f64;
            let y = sobol_burley::sample(k, 1, seed) as f64;
            visit((x, y));
        }
        start = end;
    }
}

impl std::fmt::Debug for SobolSampler {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        debug_warp_sampler(f, "SobolSampler", self.name(), &self.warp)
    }
}

impl EnvSampler for SobolSampler {
    fn name(&self) -> &'static str {
        "sobol"
    }

    fn sample(
        &self,
        n: usize,
        hemisphere: Option<Hemisphere>,
        rng: &mut dyn rand::Rng,
        out: &mut Vec<EnvSample>,
    ) -> Result<(), SampleError> {
        sample_warped(
            &self.warp,
            (n, MAX_SAMPLES),
            hemisphere,
            visit_sobol_points,
            rng,
            out,
        )
    }

    fn pdf(&self, direction: Vec3, hemisphere: Option<Hemisphere>) -> f32 {
        warp_pdf(&self.warp, direction, hemisphere)
    }

    fn eval(&self, direction: Vec3) -> Vec3 {
        self.warp.probe().eval(direction)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn sobol_points_are_stratified_in_elementary_intervals() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
        let pts = sobol_points(256, &mut rng);
        // A (0,2)-sequence: every 16×16 grid cell holds exactly one of the first 256.
        let mut seen = [0u8; 256];
        for &(x, y) in &pts {
            seen[(y * 16.0) as usize * 16 + (x * 16.0) as usize] += 1;
        }
        assert!(seen.iter().all(|&s| s == 1));
        assert_eq!(sobol_points(70_000, &mut rng).len(), 70_000);
    }
}
