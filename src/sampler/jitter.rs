//! The `jitter` baseline: a stratified (jittered) grid in `[0, 1)²` warped
//! through the lat-long luminance distribution ([`LatLongWarp`]).
//!
//! **Grid for any count.** `N` points use an `a × b` grid with
//! `a = ⌊√N⌋` columns and `b = ⌊N / a⌋` rows, one jittered point per stratum,
//! and the remaining `N − a·b` (< a + 1) points uniform over the square. Every
//! point is marginally uniform on `[0, 1)²`, so `w = 1/(N·pdf)` is unbiased.
//!
//! **Hemisphere.** Draws `N ≥ n` points on the whole sphere and keeps those
//! above the horizon ([`HemisphereDraw`](crate::sampler::warp::HemisphereDraw)); the kept ones stay stratified.

use crate::probe::Probe;
use crate::sampler::warp::{LatLongWarp, debug_warp_sampler, sample_warped, uniform_f64, warp_pdf};
use crate::sampler::{EnvSample, EnvSampler, Hemisphere, SampleError};
use glam::Vec3;
use std::sync::Arc;

/// Largest `n` per call.
pub const MAX_SAMPLES: usize = 1 << 26;

/// Jittered-grid baseline.
///
/// `Debug` prints the name and the probe's size, not the warp's tables.
pub struct JitterSampler {
    warp: Arc<LatLongWarp>,
}

impl JitterSampler {
    /// Builds the lat-long warp of `probe`.
    pub fn new(probe: Arc<Probe>) -> Self {
        Self::from_warp(Arc::new(LatLongWarp::new(probe)))
    }

    /// Shares an existing warp.
    pub fn from_warp(warp: Arc<LatLongWarp>) -> Self {
        Self { warp }
    }
}

/// The `N` jittered points (see the module doc), from the caller's RNG.
pub fn jittered_points(count: usize, rng: &mut dyn rand::Rng) -> Vec<(f64, f64)> {
    let mut points = Vec::with_capacity(count);
    visit_jittered_points(count, rng, &mut |p| points.push(p));
    points
}

/// [`jittered_points`] handed to `visit` one at a time, in the same order.
pub fn visit_jittered_points(
    count: usize,
    rng: &mut dyn rand::Rng,
    visit: &mut dyn FnMut((f64, f64)),
) {
    if count == 0 {
        return;
    }
    let a = (count as f64).sqrt().floor().max(1.0) as usize;
    let a = if a * a > count { a - 1 } else { a }.max(1);
    let b = count / a;
    let (inv_a, inv_b) = (1.0 / a as f64, 1.0 / b as f64);
    for row in 0..b {
        for col in 0..a {
            let x = (col as f64 + uniform_f64(rng)) * inv_a;
            let y = (row as f64 + uniform_f64(rng)) * inv_b;
            visit((x.min(1.0 - f64::EPSILON), y.min(1.0 - f64::EPSILON)));
        }
    }
    for _ in a * b..count {
        visit((uniform_f64(rng), uniform_f64(rng)));
    }
}

impl std::fmt::Debug for JitterSampler {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        debug_warp_sampler(f, "JitterSampler", self.name(), &self.warp)
    }
}

impl EnvSampler for JitterSampler {
    fn name(&self) -> &'static str {
        "jitter"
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
            visit_jittered_points,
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
    fn jittered_points_fill_every_stratum_once() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        for count in [1usize, 2, 7, 16, 17, 1000] {
            let pts = jittered_points(count, &mut rng);
            assert_eq!(pts.len(), count);
            assert!(
                pts.iter()
                    .all(|&(x, y)| (0.0..1.0).contains(&x) && (0.0..1.0).contains(&y))
            );
            let a = (count as f64).sqrt().floor() as usize;
            let b = count / a;
            let mut seen = vec![0u8; a * b];
            for &(x, y) in &pts[..a * b] {
                seen[(y * b as f64) as usize * a + (x * a as f64) as usize] += 1;
            }
            assert!(seen.iter().all(|&s| s == 1), "count {count}");
        }
    }
}
