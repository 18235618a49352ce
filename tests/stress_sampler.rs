//! Stress tests of the `EnvSampler` contract for every sampler in the factory
//! (issue 8): n = 0, n = 1 and n = 2^24, hemispheres along ±Y, a HEALPix face corner
//! and the polar-cap boundary, degenerate normals refused, huge counts
//! refused, unbiased hemisphere estimates, determinism for a given seed, and
//! the polyomino sampler under a sun of 1e5× the sky in one pixel.

use glam::{DVec3, Vec3};
use polyomino::probe::{Probe, ProbeOptions, healpix_to_world, luminance};
use polyomino::sampler::build::{SAMPLER_NAMES, build};
use polyomino::sampler::polyomino::{Acceptance, Placement};
use polyomino::sampler::{EnvSample, EnvSampler, Hemisphere, SampleError};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use std::sync::Arc;

mod common;
use common::sampler_with;

/// A smooth sky with a soft bright lobe, so that estimates converge quickly.
fn test_probe() -> Arc<Probe> {
    let (w, h) = (128, 64);
    let rgb = (0..h)
        .flat_map(|j| (0..w).map(move |i| (i, j)))
        .map(|(i, j)| {
            let u = (i as f32 + 0.5) / w as f32;
            let v = (j as f32 + 0.5) / h as f32;
            let lobe = 20.0 * (-((u - 0.3).powi(2) + (v - 0.35).powi(2)) * 60.0).exp();
            let sky = 0.2 + 0.8 * (1.0 - v);
            [sky + lobe, sky + 0.5 * lobe, sky + 0.25 * lobe]
        })
        .collect();
    Arc::new(Probe::from_pixels(w, h, rgb, ProbeOptions::default()).unwrap())
}

fn samplers(probe: &Arc<Probe>) -> Vec<Box<dyn EnvSampler>> {
    SAMPLER_NAMES
        .iter()
        .map(|name| build(name, probe.clone()).unwrap())
        .collect()
}

/// The normals of issue 8: ±Y (the HEALPix poles, where the 4 polar faces
/// meet), the world direction of HEALPix z = 2/3 at φ = 0 (a base-face
/// corner, where two polar and two equatorial faces meet), and (1,1,1)/√3,
/// a direction off the world's axes (a cube's corner, inside a polar face,
/// not a HEALPix corner).
fn test_normals() -> Vec<Vec3> {
    let z = 2.0f64 / 3.0;
    let cap = healpix_to_world(DVec3::new((1.0 - z * z).sqrt(), 0.0, z));
    assert!((cap.length() - 1.0).abs() < 1e-5);
    vec![Vec3::Y, -Vec3::Y, Vec3::ONE / 3f32.sqrt(), cap]
}

fn junk() -> EnvSample {
    EnvSample {
        direction: Vec3::X,
        pdf: 1.0,
        weight: 1.0,
        radiance: Vec3::ONE,
    }
}

#[test]
fn zero_samples_gives_nothing_and_clears_the_output() {
    let probe = test_probe();
    let mut rng = Pcg64Mcg::seed_from_u64(1);
    for sampler in samplers(&probe) {
        for h in [None, Some(Hemisphere::new(Vec3::Y).unwrap())] {
            let mut out = vec![junk(); 3];
            sampler.sample(0, h, &mut rng, &mut out).unwrap();
            assert!(out.is_empty(), "{}: {out:?}", sampler.name());
        }
    }
}

#[test]
fn one_sample_over_the_sphere() {
    let probe = test_probe();
    let mut rng = Pcg64Mcg::seed_from_u64(2);
    let mut out = vec![junk()];
    for sampler in samplers(&probe) {
        let calls = 2000;
        let mut count = 0usize;
        for _ in 0..calls {
            sampler.sample(1, None, &mut rng, &mut out).unwrap();
            count += out.len();
            for s in &out {
                assert!(s.pdf > 0.0 && s.weight > 0.0 && s.pdf.is_finite());
                assert!((s.direction.length() - 1.0).abs() < 1e-4);
            }
            // Systematic acceptance returns exactly n over the sphere.
            if !sampler.name().starts_with("polyomino") || sampler.name() == "polyomino-systematic"
            {
                assert_eq!(out.len(), 1, "{}", sampler.name());
            }
        }
        // The polyomino sampler's count is random with mean n.
        let mean = count as f64 / calls as f64;
        assert!(
            (mean - 1.0).abs() < 0.1,
            "{}: mean count {mean} for n = 1",
            sampler.name()
        );
    }
}

#[test]
fn hemisphere_samples_stay_above_the_horizon_and_are_unbiased() {
    let probe = test_probe();
    let mut rng = Pcg64Mcg::seed_from_u64(3);
    let mut out = Vec::new();
    let mut failures = Vec::new();
    for normal in test_normals() {
        let h = Hemisphere::new(normal).unwrap();
        let reference =
            probe.integral_luminance_weighted(|d| if h.contains(d) { 1.0 } else { 0.0 });
        assert!(reference > 0.0);
        for sampler in samplers(&probe) {
            let name = sampler.name();
            let calls = 64;
            let mut estimate = 0.0f64;
            for _ in 0..calls {
                sampler.sample(256, Some(h), &mut rng, &mut out).unwrap();
                for s in &out {
                    assert!(
                        h.normal().dot(s.direction) >= 0.0,
                        "{name} {normal}: {s:?} below the horizon"
                    );
                    assert!(s.pdf.is_finite() && s.pdf > 0.0, "{name}: {s:?}");
                    assert!(s.weight.is_finite() && s.weight > 0.0, "{name}: {s:?}");
                    estimate += f64::from(s.weight) * f64::from(luminance(s.radiance));
                }
            }
            estimate /= calls as f64;
            let rel = (estimate / reference - 1.0).abs();
            if rel > 0.03 {
                failures.push(format!(
                    "{name} around {normal}: Σ w·L = {estimate:.5} vs ∫_H L = {reference:.5}"
                ));
            }
            // Directions below the horizon have zero density.
            for below in [
                -normal,
                (-normal + 0.3 * normal.any_orthonormal_vector()).normalize(),
            ] {
                assert_eq!(sampler.pdf(below, Some(h)), 0.0, "{name} {normal} {below}");
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn degenerate_normals_are_refused() {
    for normal in [
        Vec3::ZERO,
        Vec3::new(-0.0, 0.0, -0.0),
        Vec3::new(1e-40, 0.0, 0.0),
        Vec3::new(f32::MIN_POSITIVE / 2.0, f32::MIN_POSITIVE / 2.0, 0.0),
        Vec3::new(f32::NAN, 1.0, 0.0),
        Vec3::new(0.0, f32::INFINITY, 0.0),
        Vec3::new(0.0, 0.0, f32::NEG_INFINITY),
    ] {
        assert!(
            matches!(Hemisphere::new(normal), Err(SampleError::InvalidNormal(_))),
            "{normal}"
        );
    }
    // Non-unit but ordinary normals are normalised.
    let h = Hemisphere::new(Vec3::new(0.0, -7.0, 0.0)).unwrap();
    assert_eq!(h.normal(), -Vec3::Y);
}

/// Finite, non-zero, non-denormal normals whose squared length under- or
/// overflows f32 are still valid directions.
#[test]
fn extreme_but_valid_normals_are_accepted() {
    for normal in [
        Vec3::new(1e30, 0.0, 0.0),
        Vec3::new(0.0, 1e-25, 0.0),
        Vec3::splat(f32::MAX),
    ] {
        let h = Hemisphere::new(normal).unwrap_or_else(|e| panic!("{normal}: {e}"));
        let expected = (normal / normal.abs().max_element()).normalize();
        assert!(
            h.normal().distance(expected) < 1e-5,
            "{normal}: {}",
            h.normal()
        );
    }
}

/// Issue 8's largest count, 2^24 directions in one call over the sphere, for
/// the command line's samplers and the library's default: every sample
/// sane, the count n (exactly, where the sampler promises it), and
/// Σ w·L within 0.5 % of ∫ L dω. The polyomino samplers also at the largest
/// count a call is split by face for.
#[test]
fn sixteen_million_samples_in_one_call() {
    use polyomino::sampler::polyomino::SPLIT_BY_FACE_MAX;
    let probe = test_probe();
    let truth = probe.integral_luminance_weighted(|_| 1.0);
    let mut out = Vec::new();
    let runs = [
        ("polyomino", 1usize << 24),
        ("polyomino", SPLIT_BY_FACE_MAX),
        ("polyomino-density", 1 << 24),
        ("polyomino-density", SPLIT_BY_FACE_MAX),
        ("independent", 1 << 24),
        ("jitter", 1 << 24),
        ("sobol", 1 << 24),
    ];
    for (k, (name, n)) in runs.into_iter().enumerate() {
        let sampler = build(name, probe.clone()).unwrap();
        let mut rng = Pcg64Mcg::seed_from_u64(40 + k as u64);
        sampler.sample(n, None, &mut rng, &mut out).unwrap();
        let exact = name != "polyomino-density";
        if exact {
            assert_eq!(out.len(), n, "{name}");
        } else {
            let sd = (n as f64).sqrt();
            assert!(
                (out.len() as f64 - n as f64).abs() < 6.0 * sd,
                "{name}: {}",
                out.len()
            );
        }
        let mut estimate = 0.0f64;
        for s in &out {
            assert!(
                s.pdf.is_finite() && s.pdf > 0.0 && s.weight.is_finite() && s.weight > 0.0,
                "{name}: {s:?}"
            );
            assert!((s.direction.length() - 1.0).abs() < 1e-4, "{name}: {s:?}");
            estimate += f64::from(s.weight) * f64::from(luminance(s.radiance));
        }
        let error = (estimate - truth) / truth;
        println!(
            "{name}, n = {n}: {} samples, Σ w·L off by {:+.4} %",
            out.len(),
            100.0 * error
        );
        assert!(
            error.abs() < 0.005,
            "{name}, n = {n}: {estimate} against {truth}"
        );
    }
}

#[test]
fn huge_counts_are_refused() {
    let probe = test_probe();
    let mut rng = Pcg64Mcg::seed_from_u64(4);
    let mut out = vec![junk()];
    for sampler in samplers(&probe) {
        for h in [None, Some(Hemisphere::new(Vec3::Y).unwrap())] {
            let err = sampler.sample(usize::MAX, h, &mut rng, &mut out);
            assert!(
                matches!(err, Err(SampleError::TooManySamples { .. })),
                "{}: {err:?}",
                sampler.name()
            );
        }
    }
}

#[test]
fn same_seed_same_samples_other_seed_other_samples() {
    let probe = test_probe();
    let h = Some(Hemisphere::new(Vec3::ONE).unwrap());
    for sampler in samplers(&probe) {
        for hemisphere in [None, h] {
            let draw = |seed: u64| {
                let mut rng = Pcg64Mcg::seed_from_u64(seed);
                let mut out = Vec::new();
                sampler.sample(128, hemisphere, &mut rng, &mut out).unwrap();
                // A second call from the same stream must also repeat.
                let mut second = Vec::new();
                sampler
                    .sample(16, hemisphere, &mut rng, &mut second)
                    .unwrap();
                out.extend(second);
                out
            };
            let (a, b, c) = (draw(11), draw(11), draw(12));
            assert!(!a.is_empty());
            assert_eq!(a, b, "{}: same seed differs", sampler.name());
            assert_ne!(a, c, "{}: seeds 11 and 12 agree", sampler.name());
        }
    }
}

/// Regression: the polyomino sampler's lazily built tables (the hemisphere
/// energies, the lattice cells' alias tables) were built with rayon inside
/// `OnceLock::get_or_init`. A rayon worker waiting for that build could steal
/// another task that called the sampler, re-enter the same lock and wait for
/// itself forever. First calls from many tasks of a rayon pool, over the
/// sphere and in hemispheres, at counts that reach every alias level, must
/// all return.
#[test]
fn first_calls_from_many_rayon_tasks_do_not_deadlock_on_lazy_tables() {
    use rayon::prelude::*;
    let probe = Arc::new(
        Probe::load(
            concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/probes/courtyard.exr"),
            ProbeOptions::default(),
        )
        .unwrap(),
    );
    for round in 0..4u64 {
        let sampler: Arc<dyn EnvSampler> = Arc::from(build("polyomino", probe.clone()).unwrap());
        // Odd rounds: one call first, so that the pool's tasks find some
        // tables built and others not.
        if round % 2 == 1 {
            let mut rng = Pcg64Mcg::seed_from_u64(round);
            sampler.sample(1, None, &mut rng, &mut Vec::new()).unwrap();
        }
        let (done, finished) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(12)
                .build()
                .unwrap();
            let returned = pool.install(|| {
                (0..4000u64)
                    .into_par_iter()
                    .map(|k| {
                        let mut rng = Pcg64Mcg::seed_from_u64(k + 10_000 * round);
                        let mut out: Vec<EnvSample> = Vec::new();
                        let h = (round >= 2 && k % 3 == 0).then(|| {
                            Hemisphere::new(Vec3::new(0.3, 1.0, k as f32 * 0.01 - 0.2)).unwrap()
                        });
                        let n = 1 + (k as usize) % 512;
                        sampler.sample(n, h, &mut rng, &mut out).map(|_| out.len())
                    })
                    .filter(Result::is_ok)
                    .count()
            });
            done.send(returned).ok();
        });
        let returned = finished.recv_timeout(std::time::Duration::from_secs(120));
        assert_eq!(
            returned,
            Ok(4000),
            "round {round}: calls from a rayon pool did not all return within 120 s \
             (a lazily built table deadlocked)"
        );
    }
}

/// Issue 5's hot spot: a sun of 1e5× the sky in one pixel of a 1024×512
/// probe, holding 19 % of the energy. Calls of every size return their
/// samples (exactly n under systematic acceptance), Σ w·L stays unbiased,
/// and no weight exceeds the sky's `E / (n·L_sky)` by more than the
/// importance map's accuracy on a uniform sky (cell means within 1.5 % of it,
/// `importance`'s module doc): the sun takes samples from the sky without
/// making the sky's weights blow up.
#[test]
fn a_sun_of_1e5_times_the_sky_in_one_pixel() {
    let (w, h) = (1024usize, 512usize);
    let sun = (300usize, 140usize);
    let rgb = (0..w * h)
        .map(|k| {
            if (k % w, k / w) == sun {
                [1e5; 3]
            } else {
                [1.0; 3]
            }
        })
        .collect();
    let probe =
        Arc::new(Probe::from_pixels(w, h, rgb, polyomino::probe::ProbeOptions::new()).unwrap());
    let total = probe.integral_luminance();
    let sun_share = 1e5 * probe.pixel_solid_angle(sun.1) / total;
    assert!(sun_share > 0.1, "the sun holds {sun_share} of the energy");
    for acceptance in [Acceptance::Threshold, Acceptance::Systematic] {
        let (s, _) = sampler_with(&probe, Placement::Density, acceptance);
        for (n, calls) in [(4usize, 4000usize), (16, 1000), (65536, 8)] {
            let mut rng = Pcg64Mcg::seed_from_u64(n as u64);
            let mut out = Vec::new();
            let mut max_weight = 0.0f64;
            let estimates: Vec<f64> = (0..calls)
                .map(|_| {
                    s.sample(n, None, &mut rng, &mut out).unwrap();
                    if acceptance == Acceptance::Systematic {
                        assert_eq!(out.len(), n);
                    }
                    out.iter()
                        .map(|e| {
                            assert!(
                                e.weight.is_finite() && e.weight > 0.0 && e.pdf > 0.0,
                                "{e:?}"
                            );
                            max_weight = max_weight.max(f64::from(e.weight));
                            f64::from(e.weight) * f64::from(polyomino::probe::luminance(e.radiance))
                        })
                        .sum()
                })
                .collect();
            let mean = estimates.iter().sum::<f64>() / calls as f64;
            let var =
                estimates.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (calls - 1) as f64;
            let se = (var / calls as f64).sqrt();
            let sky_weight = total / n as f64; // L_sky = 1
            println!(
                "{acceptance:?}, n = {n}: Σ w·L {:+.3} % ± {:.3} %, largest weight {:.4}× the sky's",
                100.0 * (mean / total - 1.0),
                100.0 * se / total,
                max_weight / sky_weight
            );
            assert!(
                max_weight <= sky_weight / 0.985,
                "{max_weight} against {sky_weight}"
            );
            assert!(
                (mean - total).abs() < 4.0 * se + 1e-3 * total,
                "{mean} ± {se} against {total}"
            );
        }
    }
}
