//! Correctness of the polyomino environment sampler on the shipped probes:
//! χ² agreement of the sample histogram with n·P(cell), exact expected
//! counts, unbiased estimates of several integrands, and sane samples at the
//! edges of the input range. (The pdf's integrals are in `hemisphere_pdf.rs`,
//! the bias tables in `polyomino_bias.rs`, a one-pixel sun of 1e5× the sky
//! in `stress_sampler.rs`.)

use glam::{DVec3, Vec3};
use polyomino::importance::ImportanceMap;
use polyomino::probe::Probe;
use polyomino::sampler::polyomino::{Acceptance, Placement, PolyominoOptions, PolyominoSampler};
use polyomino::sampler::{EnvSample, EnvSampler, Hemisphere, SampleError};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;
use std::sync::Arc;

mod common;
use common::*;

/// Pearson's χ² of the histogram `counts` against the expected counts
/// `expected(k)`, over the bins expected to hold anything, and their number
/// (the degrees of freedom as the tests count them). A count in a bin
/// expected empty fails, with `empty` and the bin's index as the message.
fn chi_square(counts: &[u64], expected: impl Fn(usize) -> f64, empty: &str) -> (f64, f64) {
    let (mut chi2, mut dof) = (0.0, 0.0);
    for (k, &o) in counts.iter().enumerate() {
        let expect = expected(k);
        if expect > 0.0 {
            chi2 += (o as f64 - expect).powi(2) / expect;
            dof += 1.0;
        } else {
            assert_eq!(o, 0, "{empty} {k}");
        }
    }
    (chi2, dof)
}

/// Upper-tail probability of χ² with `k` degrees of freedom, by the
/// Wilson–Hilferty cube-root normal approximation (accurate for k ≳ 30).
fn chi2_p_value(chi2: f64, k: f64) -> f64 {
    let z = ((chi2 / k).cbrt() - (1.0 - 2.0 / (9.0 * k))) / (2.0 / (9.0 * k)).sqrt();
    0.5 * erfc(z / std::f64::consts::SQRT_2)
}

/// Complementary error function (Numerical Recipes' erfcc, |error| < 1.2e-7).
fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let r = t
        * (-z * z - 1.26551223
            + t * (1.00002368
                + t * (0.37409196
                    + t * (0.09678418
                        + t * (-0.18628806
                            + t * (0.27886807
                                + t * (-1.13520398
                                    + t * (1.48851513 + t * (-0.82215223 + t * 0.17087277)))))))))
            .exp();
    if x >= 0.0 { r } else { 2.0 - r }
}

/// [`SHIPPED_PROBES`] is every probe file in `scenes/probes`, so that the
/// tests over it cannot miss one added later.
#[test]
fn the_shipped_probe_list_names_every_probe_file() {
    let dir = format!("{}/scenes/probes", env!("CARGO_MANIFEST_DIR"));
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .expect("scenes/probes is readable")
        .map(|e| {
            e.expect("a directory entry")
                .file_name()
                .to_string_lossy()
                .into_owned()
        })
        .filter(|name| name.ends_with(".exr") || name.ends_with(".hdr"))
        .collect();
    files.sort();
    let mut listed: Vec<String> = SHIPPED_PROBES.iter().map(|s| s.to_string()).collect();
    listed.sort();
    assert_eq!(files, listed);
}

/// Both acceptance rules, with the randomisation on, on every shipped probe.
#[test]
fn histogram_over_depth3_cells_passes_chi_square_for_every_probe() {
    let depth = 3u8;
    let runs = SHIPPED_PROBES.iter().flat_map(|&name| {
        [
            (name, Acceptance::Threshold),
            (name, Acceptance::Systematic),
        ]
    });
    for (name, acceptance) in runs {
        let probe = load(name);
        let (s, map) = sampler_with(&probe, Placement::Density, acceptance);
        // Every other call one sample short of SPLIT_BY_FACE_MIN, so that
        // both the calls walked on one thread and those split by face are
        // in the histogram.
        let split = polyomino::sampler::polyomino::SPLIT_BY_FACE_MIN;
        let n_of = |c: usize| {
            if c.is_multiple_of(2) {
                split
            } else {
                split - 1
            }
        };
        let calls = 256usize; // 10^6 samples
        let requested: usize = (0..calls).map(n_of).sum();
        let counts = (0..calls)
            .into_par_iter()
            .map(|c| {
                let mut rng = Pcg64Mcg::seed_from_u64(c as u64);
                let mut out = Vec::new();
                s.sample(n_of(c), None, &mut rng, &mut out).unwrap();
                let mut h = vec![0u64; healpix::n_cells(depth) as usize];
                for e in &out {
                    let v = polyomino::probe::world_to_healpix(e.direction);
                    h[healpix::hash(depth, v).unwrap() as usize] += 1;
                }
                h
            })
            .reduce(
                || vec![0u64; healpix::n_cells(depth) as usize],
                |a, b| a.iter().zip(&b).map(|(x, y)| x + y).collect(),
            );
        let total = map.total();
        let (chi2, dof) = chi_square(
            &counts,
            |i| requested as f64 * map.energy(depth, i as u64) / total,
            &format!("{name}: a sample landed in zero-importance cell"),
        );
        let p = chi2_p_value(chi2, dof);
        println!("{name} ({acceptance:?}): chi2 = {chi2:.1} over {dof} cells, p = {p:.3}");
        assert!(p > 0.01, "{name}: chi2 = {chi2:.1}, dof = {dof}, p = {p}");
    }
}

#[test]
fn expected_count_is_n() {
    let probe = load("courtyard.exr");
    let (s, _) = sampler(&probe, Placement::Density);
    for n in [1usize, 7, 64, 1000] {
        let calls = 4000;
        let (mean, se) = estimate(&s, n, None, calls, &|_| 0.0);
        assert_eq!(mean, 0.0);
        let _ = se;
        let (m, sd) = count_spread(&s, n, None, calls);
        let se = sd / (calls as f64).sqrt();
        println!("n = {n}: mean count {m:.4} ± {se:.4}, std per call {sd:.3}");
        assert!(
            (m - n as f64).abs() < 4.0 * se + 1e-9,
            "n = {n}: mean {m} ± {se}"
        );
    }
}

#[test]
fn hemisphere_restricted_samples_stay_above_and_stay_unbiased() {
    let probe = load("courtyard.exr");
    let (s, _) = sampler(&probe, Placement::Density);
    let normal = Vec3::new(0.2, 0.3, -0.9).normalize();
    let h = Hemisphere::new(normal).unwrap();
    // ∫_H L·cos dω by brute force over the probe.
    let truth = probe.integral_luminance_weighted(|d| d.dot(normal).max(0.0) as f64);
    let check = |s: &PolyominoSampler, n: usize, calls: usize, label: &str| {
        let (mean, se) = estimate(s, n, Some(h), calls, &|e| {
            assert!(e.direction.dot(normal) > 0.0);
            polyomino::probe::luminance(e.radiance) as f64 * e.direction.dot(normal) as f64
        });
        let bias = (mean - truth) / truth;
        println!(
            "{label}: bias {:+.4}% ± {:.4}%",
            100.0 * bias,
            100.0 * se / truth
        );
        assert!(
            bias.abs() < 0.005 && (mean - truth).abs() < 4.0 * se,
            "{label}: {mean} vs {truth} ± {se}"
        );
    };
    check(&s, 16, 40_000, "irradiance estimate");
    // Calls split by face (n = SPLIT_BY_FACE_MIN), under both rules.
    let n = polyomino::sampler::polyomino::SPLIT_BY_FACE_MIN;
    for acceptance in [Acceptance::Threshold, Acceptance::Systematic] {
        let (s, _) = sampler_with(&probe, Placement::Density, acceptance);
        check(
            &s,
            n,
            300,
            &format!("n = {n} ({acceptance:?}), split by face"),
        );
    }
}

#[test]
fn every_sample_is_finite_and_unit_and_limits_are_errors() {
    let probe = load("studio.exr");
    let (s, _) = sampler(&probe, Placement::Density);
    let mut rng = Pcg64Mcg::seed_from_u64(7);
    let mut out = vec![];
    s.sample(0, None, &mut rng, &mut out).unwrap();
    assert!(out.is_empty());
    assert!(matches!(
        s.sample(usize::MAX, None, &mut rng, &mut out),
        Err(SampleError::TooManySamples { .. })
    ));
    let corner = Vec3::new(1.0, 1.0, 1.0).normalize();
    for normal in [None, Some(Vec3::Y), Some(-Vec3::Y), Some(corner)] {
        let h = normal.map(|n| Hemisphere::new(n).unwrap());
        for n in [1usize, 2, 100_000] {
            s.sample(n, h, &mut rng, &mut out).unwrap();
            for e in &out {
                assert!((e.direction.length() - 1.0).abs() < 1e-5, "{e:?}");
                assert!(e.pdf.is_finite() && e.pdf > 0.0, "{e:?}");
                assert!(e.weight.is_finite() && e.weight > 0.0, "{e:?}");
                assert!(e.radiance.is_finite(), "{e:?}");
                if let Some(h) = h {
                    assert!(h.contains(e.direction));
                }
            }
        }
    }
}

#[test]
fn deterministic_mode_repeats_and_random_mode_varies() {
    let probe = load("courtyard.exr");
    let map = ImportanceMap::build(&probe);
    let fixed = PolyominoSampler::new(
        probe.clone(),
        &map,
        PolyominoOptions::new()
            .placement(Placement::Tabulated)
            .randomise(false)
            .acceptance(Acceptance::Threshold),
    );
    let (mut a, mut b) = (vec![], vec![]);
    fixed
        .sample(256, None, &mut Pcg64Mcg::seed_from_u64(1), &mut a)
        .unwrap();
    fixed
        .sample(256, None, &mut Pcg64Mcg::seed_from_u64(2), &mut b)
        .unwrap();
    assert_eq!(a, b);
    let (s, _) = sampler(&probe, Placement::Density);
    s.sample(256, None, &mut Pcg64Mcg::seed_from_u64(1), &mut a)
        .unwrap();
    s.sample(256, None, &mut Pcg64Mcg::seed_from_u64(1), &mut b)
        .unwrap();
    assert_eq!(a, b, "same seed, same samples");
    s.sample(256, None, &mut Pcg64Mcg::seed_from_u64(2), &mut b)
        .unwrap();
    assert_ne!(a, b);
}

#[test]
fn an_all_black_probe_samples_uniformly_over_sphere_and_hemisphere() {
    let probe = Arc::new(Probe::constant(64, 32, Vec3::ZERO).unwrap());
    let (s, _) = sampler(&probe, Placement::Density);
    let sphere = 1.0 / (4.0 * std::f64::consts::PI);
    let dirs = [Vec3::Y, Vec3::new(0.3, -0.4, 0.8).normalize(), Vec3::X];
    for d in dirs {
        let p = s.pdf(d, None) as f64;
        assert!((p - sphere).abs() < 1e-6 * sphere, "{d}: {p}");
    }
    for normal in dirs {
        let h = Hemisphere::new(normal).unwrap();
        let up = (normal + Vec3::new(0.01, 0.02, 0.03)).normalize();
        let p = s.pdf(up, Some(h)) as f64;
        assert!((p - 2.0 * sphere).abs() < 5e-3 * sphere, "{normal}: {p}");
        let mut out = vec![];
        s.sample(1000, Some(h), &mut Pcg64Mcg::seed_from_u64(3), &mut out)
            .unwrap();
        assert!((out.len() as f64 - 1000.0).abs() < 100.0, "{}", out.len());
        let total: f64 = out.iter().map(|e| e.weight as f64).sum();
        assert!((total - std::f64::consts::TAU).abs() < 0.1, "Σw = {total}");
    }
}

#[test]
fn planar_sampler_covers_the_unit_square_with_exact_expected_count() {
    // The density placement: exact expected count and uniform coverage.
    let source = polyomino::analysis::sources::PolyominoPlanar::new(Placement::Density).unwrap();
    use polyomino::analysis::sources::PointSetSource;
    let n = 500usize;
    let calls = 400u64;
    let mut total = 0usize;
    let mut quadrants = [0usize; 4];
    for seed in 0..calls {
        let points = source.generate(n, seed).unwrap();
        total += points.len();
        for p in &points {
            assert!(
                (0.0..1.0).contains(&p[0]) && (0.0..1.0).contains(&p[1]),
                "{p:?}"
            );
            quadrants[usize::from(p[0] >= 0.5) + 2 * usize::from(p[1] >= 0.5)] += 1;
        }
    }
    let mean = total as f64 / calls as f64;
    assert!((mean - n as f64).abs() < 2.0, "mean count {mean}");
    for q in quadrants {
        let share = q as f64 / total as f64;
        assert!((share - 0.25).abs() < 0.005, "{quadrants:?}");
    }
}

#[test]
fn tabulated_positions_lower_the_variance_and_hybrid_keeps_the_bias_small() {
    let probe = load("courtyard.exr");
    let (density, _) = sampler(&probe, Placement::Density);
    let (tabulated, _) = sampler(&probe, Placement::Tabulated);
    let (hybrid, _) = sampler(&probe, Placement::Hybrid);
    // A smooth integrand (the clamped cosine about +Y): the optimised,
    // blue-noise positions must beat random placement inside the same
    // pentominoes. Measured: standard error 0.73× density's at n = 16.
    let cosine = |e: &EnvSample| e.direction.as_dvec3().dot(DVec3::Y).max(0.0);
    let calls = 20_000;
    let (_, se_density) = estimate(&density, 16, None, calls, &cosine);
    let (_, se_tabulated) = estimate(&tabulated, 16, None, calls, &cosine);
    println!("cosine, n = 16: standard error density {se_density:.5}, tabulated {se_tabulated:.5}");
    assert!(
        se_tabulated < 0.85 * se_density,
        "tabulated {se_tabulated} vs density {se_density}"
    );
    // The probe itself at n = 256: the tabulated quadrature point can be
    // biased at the sun's edge (it depends on the table: −2.0 % with the
    // first tables, −0.2 % with the shipped ones); the hybrid placement,
    // which uses it only where the importance is nearly constant, must stay
    // within 0.5 %.
    let truth = probe.integral_luminance();
    let (mean_t, se_t) = estimate(&tabulated, 256, None, 8_000, &luminance_of);
    let (mean_h, se_h) = estimate(&hybrid, 256, None, 8_000, &luminance_of);
    let (bias_t, bias_h) = (mean_t / truth - 1.0, mean_h / truth - 1.0);
    println!(
        "probe, n = 256: bias tabulated {:+.3}% ± {:.3}%, hybrid {:+.3}% ± {:.3}%",
        100.0 * bias_t,
        100.0 * se_t / truth,
        100.0 * bias_h,
        100.0 * se_h / truth
    );
    assert!(bias_h.abs() < 0.005, "hybrid bias {bias_h}");
    assert!(
        bias_t.is_finite() && bias_t.abs() < 0.1,
        "tabulated bias {bias_t}"
    );
}

/// Calls of `SPLIT_BY_FACE_MIN` samples or more are split by face across
/// rayon's threads: with 1 and with 2 threads they return the same samples,
/// bit for bit, over the sphere and in a hemisphere, every one of them sane;
/// systematic acceptance still returns exactly `n` over the sphere; and
/// another seed gives other samples.
#[test]
fn calls_split_by_face_do_not_depend_on_the_thread_count() {
    use polyomino::sampler::polyomino::SPLIT_BY_FACE_MIN;
    let probe = load("courtyard.exr");
    for acceptance in [Acceptance::Threshold, Acceptance::Systematic] {
        let (s, _) = sampler_with(&probe, Placement::Density, acceptance);
        let run_in = |h: Option<Hemisphere>, threads: usize, n: usize, seed: u64| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let mut out = Vec::new();
                s.sample(n, h, &mut Pcg64Mcg::seed_from_u64(seed), &mut out)
                    .unwrap();
                out
            })
        };
        let run = |threads, n, seed| run_in(None, threads, n, seed);
        // In a hemisphere too (there the count varies).
        let h = Hemisphere::new(Vec3::new(0.3, 1.0, -0.2)).unwrap();
        let one = run_in(Some(h), 1, 65536, 4);
        assert!(
            one == run_in(Some(h), 2, 65536, 4),
            "{acceptance:?}: hemisphere"
        );
        assert!(
            one.iter().all(|e| h.contains(e.direction)),
            "{acceptance:?}"
        );
        assert!((one.len() as f64 - 65536.0).abs() < 2000.0, "{}", one.len());
        for (n, seed) in [(SPLIT_BY_FACE_MIN, 1u64), (65536, 2), (100_000, 3)] {
            let one = run(1, n, seed);
            let two = run(2, n, seed);
            assert!(
                one == two,
                "{acceptance:?}, n = {n}: 1 and 2 threads differ"
            );
            if acceptance == Acceptance::Systematic {
                assert_eq!(one.len(), n, "systematic, n = {n}");
            } else {
                let (len, n) = (one.len() as f64, n as f64);
                assert!(
                    (len - n).abs() < 6.0 * n.sqrt(),
                    "thresholds: {len} for {n}"
                );
            }
            for e in &one {
                assert!((e.direction.length() - 1.0).abs() < 1e-5, "{e:?}");
                assert!(e.pdf.is_finite() && e.pdf > 0.0, "{e:?}");
                assert!(e.weight.is_finite() && e.weight > 0.0, "{e:?}");
            }
            assert!(
                run(2, n, seed + 100) != one,
                "{acceptance:?}, n = {n}: seed ignored"
            );
        }
    }
}

/// The count of samples a call returns, over `calls` randomised calls: mean
/// and standard deviation per call.
fn count_spread(s: &PolyominoSampler, n: usize, h: Option<Hemisphere>, calls: usize) -> (f64, f64) {
    let counts: Vec<usize> = (0..calls)
        .into_par_iter()
        .map(|c| {
            let mut rng = Pcg64Mcg::seed_from_u64(0xC0 + c as u64);
            let mut out = Vec::new();
            s.sample(n, h, &mut rng, &mut out).unwrap();
            out.len()
        })
        .collect();
    let m = counts.iter().sum::<usize>() as f64 / calls as f64;
    let var = counts.iter().map(|&k| (k as f64 - m).powi(2)).sum::<f64>() / calls as f64;
    (m, var.sqrt())
}

#[test]
fn systematic_acceptance_returns_exactly_n_on_the_sphere_and_stays_unbiased() {
    let probe = load("courtyard.exr");
    let (threshold, _) = sampler(&probe, Placement::Density);
    let (systematic, _) = sampler_with(&probe, Placement::Density, Acceptance::Systematic);
    for n in [1usize, 4, 16, 100, 4096] {
        let mut rng = Pcg64Mcg::seed_from_u64(n as u64);
        let mut out = Vec::new();
        for _ in 0..200 {
            systematic.sample(n, None, &mut rng, &mut out).unwrap();
            assert_eq!(out.len(), n, "systematic acceptance, n = {n}");
        }
    }
    // For the record (README): how much the thresholds' count spreads.
    for n in [1usize, 4, 16, 100] {
        let (mean, sd) = count_spread(&threshold, n, None, 4000);
        println!(
            "n = {n}: thresholds give {mean:.3} ± {sd:.3} samples per call, systematic exactly {n}"
        );
    }
    // Restricted to a hemisphere, pieces across the horizon still lose the
    // points that land below it, so the count varies, but by less.
    let h = Hemisphere::new(Vec3::new(0.3, 1.0, -0.2)).unwrap();
    let (m_t, sd_t) = count_spread(&threshold, 16, Some(h), 8000);
    let (m_s, sd_s) = count_spread(&systematic, 16, Some(h), 8000);
    println!(
        "hemisphere, n = 16: thresholds {m_t:.3} ± {sd_t:.3}, systematic {m_s:.3} ± {sd_s:.3}"
    );
    assert!(sd_s < sd_t, "systematic {sd_s} vs thresholds {sd_t}");
    for m in [m_t, m_s] {
        assert!((m - 16.0).abs() < 0.1, "mean count {m}");
    }
    // The renderer's case: n = 4 in a hemisphere, where most faces are
    // passed over whole. ∫_H L·cos dω by brute force.
    for normal in [
        Vec3::new(0.2, 0.3, -0.9),
        Vec3::new(0.0, -1.0, 0.0),
        Vec3::new(1.0, 1.0, 1.0),
    ] {
        let normal = normal.normalize();
        let h = Hemisphere::new(normal).unwrap();
        let truth = probe.integral_luminance_weighted(|d| d.dot(normal).max(0.0) as f64);
        let (mean, se) = estimate(&systematic, 4, Some(h), 160_000, &|e| {
            assert!(e.direction.dot(normal) > 0.0);
            luminance_of(e) * e.direction.dot(normal) as f64
        });
        let bias = (mean - truth) / truth;
        println!(
            "systematic, hemisphere of {normal}, n = 4: bias {:+.4}% ± {:.4}%",
            100.0 * bias,
            100.0 * se / truth
        );
        assert!(
            (mean - truth).abs() < 4.0 * se,
            "{normal}: {mean} vs {truth} ± {se}"
        );
        if se < 1e-3 * truth {
            assert!(bias.abs() < 0.005, "{normal}: bias {bias}");
        }
    }
    // That every piece is still accepted with probability v, unbiased for
    // the same integrands as the thresholds, is `tests/polyomino_bias.rs`.
}

/// The planar variant (issue 5: the same algorithm over the unit square with
/// an arbitrary importance image): the histogram of its points over the
/// pixels of a random 16×16 image (one cell per pixel) passes χ² against
/// n·(pixel's share) at p = 0.01, under both acceptance rules, randomised.
#[test]
fn planar_points_over_an_arbitrary_image_pass_chi_square() {
    use polyomino::sampler::polyomino::PlanarSampler;
    let (w, h) = (16usize, 16usize);
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let image: Vec<f32> = (0..w * h)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            // Some black pixels, and a 100:1 range among the others.
            let u = (state >> 11) as f32 / (1u64 << 53) as f32;
            if u < 0.1 { 0.0 } else { 10f32.powf(2.0 * u) }
        })
        .collect();
    let total: f64 = image.iter().map(|&v| f64::from(v)).sum();
    for acceptance in [Acceptance::Threshold, Acceptance::Systematic] {
        let options = PolyominoOptions::new().acceptance(acceptance);
        let s = PlanarSampler::new(&image, w, h, options).unwrap();
        let mut counts = vec![0u64; w * h];
        let mut rng = Pcg64Mcg::seed_from_u64(9);
        let mut out = Vec::new();
        let mut drawn = 0usize;
        for _ in 0..100 {
            s.sample(1000, &mut rng, &mut out).unwrap();
            if acceptance == Acceptance::Systematic {
                assert_eq!(out.len(), 1000, "systematic: exactly n");
            }
            drawn += out.len();
            for p in &out {
                // Row 0 is the top: the row from the bottom is ⌊y·h⌋.
                let (i, from_bottom) = ((p.x * w as f64) as usize, (p.y * h as f64) as usize);
                counts[(h - 1 - from_bottom.min(h - 1)) * w + i.min(w - 1)] += 1;
            }
        }
        let (chi2, dof) = chi_square(
            &counts,
            |k| drawn as f64 * f64::from(image[k]) / total,
            &format!("{acceptance:?}: a point in black pixel"),
        );
        let p = chi2_p_value(chi2, dof);
        println!("planar ({acceptance:?}): chi2 = {chi2:.1} over {dof} pixels, p = {p:.3}");
        assert!(
            p > 0.01,
            "{acceptance:?}: chi2 = {chi2:.1}, dof = {dof}, p = {p}"
        );
    }
}
