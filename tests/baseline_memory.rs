//! The warp baselines' memory in a hemisphere: a call draws up to 64·n
//! points when little of the probe's light is above the horizon, and those
//! points are warped as they are drawn, never held at once. Held, they
//! were 16 bytes each: at n = 2^26 a 64 GiB allocation, which aborted the
//! process instead of returning an error. A counting allocator measures the
//! peak a call adds.

mod counting_alloc;

use counting_alloc::{Counting, peak_added};
use polyomino::probe::{Probe, ProbeOptions};
use polyomino::sampler::jitter::JitterSampler;
use polyomino::sampler::sobol::SobolSampler;
use polyomino::sampler::{EnvSample, EnvSampler, Hemisphere};
use rand::SeedableRng;
use std::sync::Arc;

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// A probe whose upper half is a hundred times dimmer than its lower half:
/// the +Y hemisphere holds about 1 % of the light, so a call there draws
/// the most points the plan allows, 64·n, and keeps about 0.63·n.
fn dim_sky() -> Arc<Probe> {
    let (w, h) = (64, 32);
    let rgb = (0..w * h)
        .map(|i| if i / w < h / 2 { [0.01; 3] } else { [1.0; 3] })
        .collect();
    Arc::new(Probe::from_pixels(w, h, rgb, ProbeOptions::new()).unwrap())
}

#[test]
fn a_hemisphere_call_holds_no_more_than_its_samples() {
    let probe = dim_sky();
    let samplers: [Box<dyn EnvSampler>; 2] = [
        Box::new(JitterSampler::new(probe.clone())),
        Box::new(SobolSampler::new(probe)),
    ];
    let up = Some(Hemisphere::new(glam::Vec3::Y).unwrap());
    let n = 8192;
    let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
    for sampler in &samplers {
        let mut out = Vec::with_capacity(2 * n);
        // Warm up whatever a sampler builds on its first call.
        sampler.sample(n, up, &mut rng, &mut out).unwrap();
        let (added, ()) = peak_added(|| sampler.sample(n, up, &mut rng, &mut out).unwrap());
        // 64·n points of 16 bytes held at once would be 8 MiB; the output,
        // reserved beforehand, is all a call may need.
        let held_points = 64 * n * 16;
        eprintln!(
            "{}: {} samples kept, peak added {added} bytes ({held_points} if the points were held)",
            sampler.name(),
            out.len()
        );
        assert!(
            !out.is_empty() && out.len() < 2 * n,
            "{} samples",
            out.len()
        );
        assert!(
            added < n * std::mem::size_of::<EnvSample>(),
            "{}: a call added {added} bytes at its peak",
            sampler.name()
        );
    }
}
