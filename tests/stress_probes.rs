//! Stress tests of hostile probes (issue 8): all-black, a single 1e30 pixel,
//! 1×1 and 2×1 images, a non-2:1 aspect ratio, NaN/±Inf/negative pixels and a
//! 1e-30..1e30 dynamic range, built in memory and loaded from EXR files. For
//! each, the importance map must be finite and every sampler must return unit
//! directions with finite positive pdfs and weights, over the sphere and in
//! hemispheres, and a finite pdf for any direction.

use glam::Vec3;
use polyomino::importance::ImportanceMap;
use polyomino::probe::{Probe, ProbeOptions};
use polyomino::sampler::build::{SAMPLER_NAMES, build};
use polyomino::sampler::{EnvSample, Hemisphere};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use std::path::Path;
use std::sync::Arc;

fn random_direction(rng: &mut Pcg64Mcg) -> Vec3 {
    let z: f32 = rng.random_range(-1.0..=1.0);
    let phi: f32 = rng.random_range(0.0..std::f32::consts::TAU);
    let r = (1.0 - z * z).max(0.0).sqrt();
    Vec3::new(r * phi.cos(), z, r * phi.sin())
}

fn check_sample(case: &str, name: &str, h: Option<Hemisphere>, s: &EnvSample) {
    let ctx = format!("{case} / {name} / {h:?}: {s:?}");
    assert!(s.direction.is_finite(), "{ctx}");
    assert!((s.direction.length() - 1.0).abs() < 1e-4, "not unit: {ctx}");
    assert!(s.pdf.is_finite() && s.pdf > 0.0, "pdf: {ctx}");
    assert!(s.weight.is_finite() && s.weight > 0.0, "weight: {ctx}");
    assert!(
        s.radiance.is_finite() && s.radiance.min_element() >= 0.0,
        "radiance: {ctx}"
    );
    if let Some(h) = h {
        assert!(h.normal().dot(s.direction) >= 0.0, "below horizon: {ctx}");
    }
}

/// Builds the importance map and every sampler for `probe` and checks their
/// samples and densities.
fn stress(case: &str, probe: Probe) {
    let map = ImportanceMap::build(&probe);
    assert!(
        map.total().is_finite() && map.total() >= 0.0,
        "{case}: importance total {}",
        map.total()
    );
    let probe = Arc::new(probe);
    let hemispheres = [
        None,
        Some(Hemisphere::new(Vec3::Y).unwrap()),
        Some(Hemisphere::new(Vec3::new(0.3, -0.8, 0.5)).unwrap()),
    ];
    let mut rng = Pcg64Mcg::seed_from_u64(7);
    let mut out = Vec::new();
    for &name in SAMPLER_NAMES {
        let sampler = build(name, probe.clone()).unwrap();
        for h in hemispheres {
            for n in [1usize, 16, 4096] {
                sampler
                    .sample(n, h, &mut rng, &mut out)
                    .unwrap_or_else(|e| panic!("{case} / {name} / n={n}: {e}"));
                // In a hemisphere the samplers draw over the sphere and cull, so
                // a call may legitimately return nothing; over the sphere it may
                // not, except that the polyomino sampler's count is random with
                // mean n (one draw at n = 1 can come back empty).
                let random_count = name.starts_with("polyomino") && n == 1;
                assert!(
                    h.is_some() || random_count || !out.is_empty(),
                    "{case} / {name} / n={n}: no samples over the sphere"
                );
                assert!(
                    out.len() <= 2 * n + 16,
                    "{case} / {name} / n={n}: {} samples",
                    out.len()
                );
                let mut estimate = 0.0f64;
                for s in &out {
                    check_sample(case, name, h, s);
                    // The density the sampler reports for its own sample must
                    // agree with its pdf() (MIS depends on it).
                    // Near the poles the lat-long warps lose f32 precision in
                    // the direction (pdf ∝ 1/sin θ), so allow 2 % there. (A
                    // direction rounded into a neighbouring pixel was a bug
                    // of the warps, fixed; `warp_samples_stay_in_their_pixel`
                    // is its regression test.)
                    let pdf = sampler.pdf(s.direction, h);
                    let tol = if s.direction.y.abs() > 0.999 {
                        2e-2
                    } else {
                        1e-3
                    };
                    assert!(
                        (pdf - s.pdf).abs() <= tol * s.pdf,
                        "{case} / {name} / {h:?}: sample pdf {} vs pdf() {pdf} at {}",
                        s.pdf,
                        s.direction
                    );
                    estimate += f64::from(s.weight) * f64::from(s.radiance.max_element());
                }
                assert!(estimate.is_finite(), "{case} / {name}: Σ w·L = {estimate}");
            }
            for _ in 0..256 {
                let d = random_direction(&mut rng);
                let pdf = sampler.pdf(d, h);
                assert!(
                    pdf.is_finite() && pdf >= 0.0,
                    "{case} / {name} / {h:?}: pdf({d}) = {pdf}"
                );
                let l = sampler.eval(d);
                assert!(l.is_finite(), "{case} / {name}: eval({d}) = {l}");
            }
        }
    }
}

fn from_pixels(w: usize, h: usize, f: impl Fn(usize, usize) -> [f32; 3]) -> Probe {
    let rgb = (0..h)
        .flat_map(|j| (0..w).map(move |i| (i, j)))
        .map(|(i, j)| f(i, j))
        .collect();
    Probe::from_pixels(w, h, rgb, ProbeOptions::default()).unwrap()
}

#[test]
fn all_black_probe() {
    let probe = Probe::constant(64, 32, Vec3::ZERO).unwrap();
    assert_eq!(probe.integral_luminance(), 0.0);
    stress("all black", probe);
}

#[test]
fn single_pixel_of_1e30() {
    let probe = from_pixels(64, 32, |i, j| {
        if (i, j) == (40, 10) {
            [1e30; 3]
        } else {
            [0.0; 3]
        }
    });
    assert_eq!(probe.bad_pixels(), 0);
    assert!(probe.integral_luminance().is_finite());
    stress("single 1e30 pixel", probe);
}

#[test]
fn tiny_images() {
    stress("1x1", from_pixels(1, 1, |_, _| [2.0, 1.0, 0.5]));
    stress(
        "2x1",
        from_pixels(2, 1, |i, _| if i == 0 { [5.0; 3] } else { [0.1; 3] }),
    );
    stress(
        "1x2",
        from_pixels(1, 2, |_, j| if j == 0 { [5.0; 3] } else { [0.0; 3] }),
    );
}

/// `from_pixels` accepts any aspect ratio (it maps the image to the full
/// lat-long domain); the samplers must cope.
#[test]
fn non_two_to_one_aspect_is_accepted() {
    for (w, h) in [(16, 16), (7, 13), (100, 3)] {
        let probe = from_pixels(w, h, |i, j| [(i + 2 * j) as f32 * 0.1; 3]);
        assert_eq!((probe.width(), probe.height()), (w, h));
        stress(&format!("{w}x{h}"), probe);
    }
}

#[test]
fn non_finite_and_negative_pixels_are_clamped_and_counted() {
    let bad = [
        [f32::NAN, 1.0, 1.0],
        [f32::INFINITY, 0.0, 0.0],
        [0.0, f32::NEG_INFINITY, 0.0],
        [-1.0, 2.0, 2.0],
        [-0.0, 1.0, 1.0],
    ];
    let probe = from_pixels(32, 16, |i, j| {
        if j == 3 && i < bad.len() {
            bad[i]
        } else {
            [0.5; 3]
        }
    });
    // -0.0 is not negative: four pixels are bad.
    assert_eq!(probe.bad_pixels(), 4);
    for i in 0..bad.len() {
        let p = probe.pixel(i, 3);
        assert!(p.is_finite() && p.min_element() >= 0.0, "{i}: {p}");
    }
    assert_eq!(probe.pixel(3, 3), Vec3::new(0.0, 2.0, 2.0));
    stress("NaN/Inf/negative", probe);
}

#[test]
fn huge_dynamic_range() {
    let probe = from_pixels(64, 32, |i, j| {
        // 1e-30 .. 1e30 in steps of 10 across the image.
        let k = (i + 64 * j) % 61;
        [10f32.powi(k as i32 - 30); 3]
    });
    assert_eq!(probe.bad_pixels(), 0);
    assert!(probe.integral_luminance().is_finite());
    stress("1e-30..1e30", probe);
}

/// A huge scale overflows finite pixels to +Inf: they must be clamped too,
/// and are counted as the scale's overflow, not as the file's bad pixels.
#[test]
fn scale_overflow_is_clamped() {
    let probe =
        Probe::from_pixels(8, 4, vec![[1e30; 3]; 32], ProbeOptions::new().scale(1e20)).unwrap();
    assert_eq!((probe.bad_pixels(), probe.overflowed_pixels()), (0, 32));
    stress("scale overflow", probe);
}

fn write_exr(path: &Path, w: usize, h: usize, f: impl Fn(usize, usize) -> [f32; 3] + Sync) {
    exr::prelude::write_rgb_file(path, w, h, |x, y| {
        let [r, g, b] = f(x, y);
        (r, g, b)
    })
    .expect("write test EXR");
}

#[test]
fn hostile_exr_files_load_and_sample() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    type Case = (&'static str, usize, usize, fn(usize, usize) -> [f32; 3]);
    let cases: [Case; 5] = [
        ("black.exr", 32, 16, |_, _| [0.0; 3]),
        ("one.exr", 1, 1, |_, _| [3.0; 3]),
        ("two.exr", 2, 1, |i, _| [i as f32; 3]),
        ("square.exr", 16, 16, |i, _| [i as f32; 3]),
        ("hot.exr", 32, 16, |i, j| {
            if (i, j) == (3, 3) {
                [1e30; 3]
            } else {
                [1e-30; 3]
            }
        }),
    ];
    for (name, w, h, f) in cases {
        let path = d.join(name);
        write_exr(&path, w, h, f);
        let probe =
            Probe::load(&path, ProbeOptions::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!((probe.width(), probe.height()), (w, h), "{name}");
        assert_eq!(probe.path(), Some(path.as_path()));
        stress(name, probe);
    }
}

#[test]
fn non_finite_exr_pixels_are_clamped_and_counted() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.exr");
    write_exr(&path, 16, 8, |i, j| match (i, j) {
        (0, 0) => [f32::NAN; 3],
        (1, 0) => [f32::INFINITY, 1.0, 1.0],
        (2, 0) => [1.0, f32::NEG_INFINITY, 1.0],
        (3, 0) => [-5.0, 1.0, 1.0],
        _ => [1.0; 3],
    });
    let probe = Probe::load(&path, ProbeOptions::default()).unwrap();
    assert_eq!(probe.bad_pixels(), 4);
    assert!(
        probe
            .pixels()
            .iter()
            .flatten()
            .all(|c| c.is_finite() && *c >= 0.0)
    );
    stress("bad.exr", probe);
}

#[test]
fn zero_sized_probes_are_refused() {
    assert!(Probe::from_pixels(0, 4, Vec::new(), ProbeOptions::default()).is_err());
    assert!(Probe::from_pixels(4, 0, Vec::new(), ProbeOptions::default()).is_err());
    assert!(Probe::from_pixels(4, 2, vec![[1.0; 3]; 7], ProbeOptions::default()).is_err());
    assert!(Probe::from_pixels(usize::MAX, 2, Vec::new(), ProbeOptions::default()).is_err());
    assert!(Probe::constant(0, 0, Vec3::ONE).is_err());
}

/// With one lit pixel and the rest black, every sample of a warp-based
/// sampler lies in that pixel, so each must carry its radiance and a non-zero
/// `pdf()`. Regression test: the warps used to compute the pdf from the f64
/// (u, v) they drew but return the direction rounded to f32, which can fall
/// into the neighbouring (black) pixel (radiance 0 with a non-zero pdf, and
/// `pdf()` of its own direction 0: a bias and a MIS inconsistency).
#[test]
fn warp_samples_stay_in_their_pixel() {
    let probe = Arc::new(from_pixels(64, 32, |i, j| {
        if (i, j) == (40, 10) {
            [1.0; 3]
        } else {
            [0.0; 3]
        }
    }));
    let mut rng = Pcg64Mcg::seed_from_u64(3);
    let mut out = Vec::new();
    let mut failures: Vec<String> = Vec::new();
    // Only the pixel-exact warps: the HEALPix samplers spread a pixel's
    // energy over the cells it overlaps by design.
    for name in ["jitter", "sobol"] {
        let sampler = build(name, probe.clone()).unwrap();
        let (mut total, mut stray) = (0usize, 0usize);
        for _ in 0..16 {
            sampler.sample(4096, None, &mut rng, &mut out).unwrap();
            total += out.len();
            stray += out
                .iter()
                .filter(|s| s.radiance == Vec3::ZERO || sampler.pdf(s.direction, None) == 0.0)
                .count();
        }
        if stray > 0 {
            failures.push(format!(
                "{name}: {stray} of {total} samples left the lit pixel"
            ));
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
}

/// The process's peak resident memory in bytes (Linux `VmHWM`), if known.
fn peak_resident_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// A 16384×8192 map (the largest common probe size): building every sampler
/// and drawing from it must work, with the memory peak reported and bounded.
/// Measured: 17 s and a 3.79 GB peak in --release.
#[test]
fn huge_map_builds_and_samples() {
    let (w, h) = (16384usize, 8192usize);
    let rgb: Vec<[f32; 3]> = (0..w * h)
        .map(|k| {
            let (i, j) = (k % w, k / w);
            if (i / 64 + j / 64) % 7 == 0 {
                [50.0; 3]
            } else {
                [0.1; 3]
            }
        })
        .collect();
    let probe = Arc::new(Probe::from_pixels(w, h, rgb, ProbeOptions::default()).unwrap());
    let mut rng = Pcg64Mcg::seed_from_u64(5);
    let mut out = Vec::new();
    for &name in SAMPLER_NAMES {
        let sampler = build(name, probe.clone()).unwrap();
        for hemi in [None, Some(Hemisphere::new(Vec3::ONE).unwrap())] {
            sampler.sample(4096, hemi, &mut rng, &mut out).unwrap();
            assert!(!out.is_empty(), "{name}");
            for s in &out {
                check_sample("16k×8k", name, hemi, s);
            }
        }
    }
    // The probe alone is 1.6 GB of RGB f32 plus its luminance; every
    // sampler's tables together must stay within a few times that.
    if let Some(peak) = peak_resident_bytes() {
        println!("16k×8k: peak resident memory {:.2} GB", peak as f64 / 1e9);
        assert!(peak < 8_000_000_000, "peak resident memory {peak} bytes");
    }
}
