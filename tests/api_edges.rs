//! The edges of the public API found by a user review: probe sizes past the
//! pixel limit, rotations too large for f32 trigonometry, directions that
//! are not directions (NaN, infinite, zero), and `Debug` output. (The
//! review's hemisphere probability of a probe whose rows straddle the
//! horizon is in `hemisphere_pdf.rs`.)

use glam::Vec3;
use polyomino::probe::{MAX_PROBE_PIXELS, Probe, ProbeError, ProbeOptions, uv_to_direction};
use polyomino::sampler::build::{SAMPLER_NAMES, build};
use polyomino::sampler::independent::IndependentSampler;
use polyomino::sampler::jitter::JitterSampler;
use polyomino::sampler::polyomino::{PolyominoOptions, PolyominoSampler};
use polyomino::sampler::sobol::SobolSampler;
use polyomino::sampler::{EnvSampler, Hemisphere};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use std::path::Path;
use std::sync::Arc;

/// The smallest shipped probe (512×256).
fn small_probe() -> Arc<Probe> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/probes/courtyard-512.hdr");
    Arc::new(Probe::load(path, ProbeOptions::default()).unwrap())
}

/// A uniform `f32` in `[lo, hi)`.
fn uniform(rng: &mut Pcg64Mcg, lo: f32, hi: f32) -> f32 {
    let unit = (rand::Rng::next_u32(rng) >> 8) as f32 / (1u32 << 24) as f32;
    lo + (hi - lo) * unit
}

fn is_polyomino(name: &str) -> bool {
    name.starts_with("polyomino")
}

// ---- Finding 1: `Probe::constant` sizes -------------------------------------

#[test]
fn constant_refuses_an_overflowing_size_like_from_pixels() {
    let err = Probe::constant(usize::MAX, 2, Vec3::ONE).unwrap_err();
    assert!(
        matches!(
            err,
            ProbeError::TooLarge {
                width: usize::MAX,
                height: 2,
                ..
            }
        ),
        "{err:?}"
    );
    let msg = err.to_string();
    assert!(
        msg.contains(&usize::MAX.to_string()) && msg.contains("×2"),
        "{msg}"
    );
    // `from_pixels` reports the same size the same way.
    let same = Probe::from_pixels(usize::MAX, 2, Vec::new(), ProbeOptions::default()).unwrap_err();
    assert_eq!(same.to_string(), msg);
}

#[test]
fn constant_refuses_sizes_over_the_pixel_limit_before_allocating() {
    // 10¹⁰ pixels would be 120 GB of RGB.
    let err = Probe::constant(100_000, 100_000, Vec3::ONE).unwrap_err();
    match err {
        ProbeError::TooLarge { width, height, max } => {
            assert_eq!((width, height, max), (100_000, 100_000, MAX_PROBE_PIXELS));
        }
        other => panic!("{other:?}"),
    }
    // One pixel past the limit, as a single row.
    assert!(matches!(
        Probe::constant(MAX_PROBE_PIXELS + 1, 1, Vec3::ONE),
        Err(ProbeError::TooLarge { .. })
    ));
    // A zero side is `EmptySize`, which names no file: no file was read
    // (it carried a made-up path, "<pixels>", until session 26).
    for (width, height) in [(0, 4), (4, 0)] {
        let err = Probe::constant(width, height, Vec3::ONE).unwrap_err();
        assert!(
            matches!(err, ProbeError::EmptySize { width: w, height: h } if (w, h) == (width, height)),
            "{err:?}"
        );
        let px = vec![[1.0f32; 3]; 0];
        let err = Probe::from_pixels(width, height, px, ProbeOptions::new()).unwrap_err();
        let message = err.to_string();
        assert!(matches!(err, ProbeError::EmptySize { .. }), "{err:?}");
        assert_eq!(message, format!("probe of {width}×{height} has no pixels"));
    }
}

// ---- Finding 2: huge finite rotations ---------------------------------------

fn hot_pixel_probe(rotation: f64) -> Probe {
    let (w, h) = (64, 32);
    let mut px = vec![[0.0f32; 3]; w * h];
    px[11 * w + 37] = [100.0, 100.0, 100.0];
    Probe::from_pixels(w, h, px, ProbeOptions::new().rotation_degrees(rotation)).unwrap()
}

const HUGE_ROTATIONS: [f64; 4] = [1e17, 1e20, -1e300, 720.5];

#[test]
fn huge_rotations_evaluate_like_their_reduced_angle() {
    for r in HUGE_ROTATIONS {
        let reduced = r.rem_euclid(360.0);
        let (p, q) = (hot_pixel_probe(r), hot_pixel_probe(reduced));
        assert_eq!(p.rotation_turns(), q.rotation_turns(), "rotation {r}");
        let mut rng = Pcg64Mcg::seed_from_u64(5);
        let mut lit = 0;
        for k in 0..20_000 {
            // Random directions, and the hot pixel's neighbourhood densely.
            let d = if k % 2 == 0 {
                Vec3::new(
                    uniform(&mut rng, -1.0, 1.0),
                    uniform(&mut rng, -1.0, 1.0),
                    uniform(&mut rng, -1.0, 1.0),
                )
            } else {
                let u = (37.0 + uniform(&mut rng, -1.0, 2.0)) / 64.0;
                let v = (11.0 + uniform(&mut rng, -1.0, 2.0)) / 32.0;
                q.uv_to_direction(u, v)
            };
            assert_eq!(p.eval(d), q.eval(d), "rotation {r}, direction {d}");
            lit += (q.eval(d) != Vec3::ZERO) as usize;
        }
        assert!(
            lit > 1000,
            "rotation {r}: only {lit} directions hit the hot pixel"
        );
    }
}

#[test]
fn huge_rotations_move_texels_by_the_reported_turns() {
    // The importance map places texel `u` at world `u − turns`
    // (`rotation_turns`); the rotation itself must agree.
    for r in HUGE_ROTATIONS {
        let p = hot_pixel_probe(r);
        let turns = p.rotation_turns() as f32;
        for (u, v) in [(0.1f32, 0.3f32), (0.55, 0.5), (0.9, 0.8)] {
            let got = p.uv_to_direction(u, v);
            let want = uv_to_direction(u - turns, v);
            assert!(
                (got - want).length() < 1e-5,
                "rotation {r}: {got} vs {want}"
            );
        }
    }
}

#[test]
fn huge_rotation_importance_map_finds_the_hot_pixel() {
    let probe = Arc::new(hot_pixel_probe(1e17));
    let truth = probe.integral_luminance();
    let sampler = build("independent", probe.clone()).unwrap();
    let mut rng = Pcg64Mcg::seed_from_u64(9);
    let (mut hits, mut sum, calls) = (0usize, 0.0f64, 8);
    let mut out = Vec::new();
    for _ in 0..calls {
        sampler.sample(4000, None, &mut rng, &mut out).unwrap();
        for s in &out {
            hits += (s.radiance != Vec3::ZERO) as usize;
            sum += s.weight as f64 * polyomino::probe::luminance(s.radiance) as f64;
        }
    }
    let mean = sum / calls as f64;
    assert!(hits > 8000, "{hits} of 32000 samples on the hot pixel");
    assert!(
        (mean - truth).abs() < 0.1 * truth,
        "E[Σ w L] = {mean}, ∫ L = {truth}"
    );
}

// ---- Finding 3: directions that are not directions --------------------------

const INVALID: [Vec3; 9] = [
    Vec3::NAN,
    Vec3::new(f32::NAN, 0.0, 1.0),
    Vec3::new(0.0, f32::NAN, 0.0),
    Vec3::new(f32::INFINITY, 0.0, 0.0),
    Vec3::new(0.0, f32::NEG_INFINITY, 0.0),
    Vec3::new(f32::INFINITY, f32::NEG_INFINITY, 0.0),
    Vec3::INFINITY,
    Vec3::ZERO,
    Vec3::new(-0.0, 0.0, -0.0),
];

fn hemispheres() -> [Hemisphere; 4] {
    [Vec3::Y, Vec3::NEG_Y, Vec3::X, Vec3::new(0.3, -0.2, 0.9)].map(|n| Hemisphere::new(n).unwrap())
}

fn check_invalid_directions(names: impl Iterator<Item = &'static str>) {
    let probe = small_probe();
    // Pixel (0, 0) is lit: a lookup that falls back to it would show.
    assert!(probe.pixel(0, 0) != Vec3::ZERO);
    let mut checked = 0;
    for name in names {
        let s = build(name, probe.clone()).unwrap();
        for d in INVALID {
            assert_eq!(s.pdf(d, None), 0.0, "{name}: pdf({d})");
            for h in hemispheres() {
                assert_eq!(s.pdf(d, Some(h)), 0.0, "{name}: pdf({d}, {h:?})");
            }
            assert_eq!(s.eval(d), Vec3::ZERO, "{name}: eval({d})");
        }
        checked += 1;
    }
    assert!(checked > 0);
}

#[test]
fn baselines_give_invalid_directions_zero_pdf_and_black() {
    check_invalid_directions(SAMPLER_NAMES.iter().copied().filter(|n| !is_polyomino(n)));
}

#[test]
fn polyomino_samplers_give_invalid_directions_zero_pdf_and_black() {
    check_invalid_directions(SAMPLER_NAMES.iter().copied().filter(|n| is_polyomino(n)));
}

#[test]
fn probe_eval_of_invalid_directions_is_black() {
    let probe = small_probe();
    for d in INVALID {
        assert_eq!(probe.eval(d), Vec3::ZERO, "eval({d})");
        assert_eq!(probe.eval_luminance(d), 0.0, "eval_luminance({d})");
        assert_eq!(
            probe.pixel_at(probe.pixel_index(d)),
            Vec3::ZERO,
            "pixel_at({d})"
        );
    }
}

#[test]
fn hemispheres_contain_no_invalid_direction() {
    for h in hemispheres() {
        for d in INVALID {
            assert!(!h.contains(d), "{h:?} contains {d}");
        }
        // Valid directions, of any length, still count.
        assert!(h.contains(h.normal()) && h.contains(h.normal() * 1e30));
        assert!(h.contains(h.normal() * 1e-30) && !h.contains(-h.normal()));
    }
}

/// Finite directions need not be unit: scaling by a power of two (exact in
/// f32, and far enough that f32 `length()` under- or overflows) changes
/// neither the pdf nor the radiance, for every sampler.
#[test]
fn every_sampler_ignores_the_length_of_a_finite_direction() {
    let probe = small_probe();
    let mut rng = Pcg64Mcg::seed_from_u64(17);
    let dirs: Vec<Vec3> = (0..200)
        .map(|_| {
            Vec3::new(
                uniform(&mut rng, -1.0, 1.0),
                uniform(&mut rng, -1.0, 1.0),
                uniform(&mut rng, -1.0, 1.0),
            )
            .normalize()
        })
        .collect();
    for &name in SAMPLER_NAMES {
        let s = build(name, probe.clone()).unwrap();
        for &d in &dirs {
            for scale in [2f32.powi(-100), 2f32.powi(100)] {
                let e = d * scale;
                assert_eq!(s.pdf(e, None), s.pdf(d, None), "{name}: {d} × {scale}");
                let h = hemispheres()[3];
                assert_eq!(
                    s.pdf(e, Some(h)),
                    s.pdf(d, Some(h)),
                    "{name}: {d} × {scale}"
                );
                assert_eq!(s.eval(e), s.eval(d), "{name}: {d} × {scale}");
            }
        }
    }
}

// ---- Finding 4: Debug -------------------------------------------------------

#[test]
fn probe_debug_is_short_and_names_size_options_and_bad_pixels() {
    let probe = small_probe();
    let text = format!("{probe:?}");
    assert!(
        text.len() < 400,
        "{} bytes: {}",
        text.len(),
        &text[..400.min(text.len())]
    );
    for part in [
        "width: 512",
        "height: 256",
        "rotation_degrees",
        "bad_pixels",
        "courtyard-512.hdr",
    ] {
        assert!(text.contains(part), "{part} missing from {text}");
    }
}

#[test]
fn baseline_samplers_debug_names_and_probe_size() {
    let probe = small_probe();
    let map = Arc::new(polyomino::importance::ImportanceMap::build(&probe));
    let texts = [
        format!("{:?}", IndependentSampler::new(probe.clone(), map)),
        format!("{:?}", JitterSampler::new(probe.clone())),
        format!("{:?}", SobolSampler::new(probe.clone())),
    ];
    for (text, name) in texts.iter().zip(["independent", "jitter", "sobol"]) {
        assert!(text.len() < 200, "{text}");
        assert!(
            text.contains(&format!("{name:?}")) && text.contains("(512, 256)"),
            "{text}"
        );
    }
    // The polyomino sampler prints its name, options, probe size and table
    // depth, not its tables (megabytes).
    let map = polyomino::importance::ImportanceMap::build(&probe);
    let poly = PolyominoSampler::new(probe.clone(), &map, PolyominoOptions::default());
    let text = format!("{poly:?}");
    assert!(text.len() < 400, "{text}");
    for part in ["polyomino-density", "(512, 256)", "Threshold", "depth"] {
        assert!(text.contains(part), "{part} missing from {text}");
    }
    // The shared warp prints the probe, not its CDFs.
    let warp = polyomino::sampler::warp::LatLongWarp::new(probe);
    assert!(format!("{warp:?}").len() < 400);
}

/// The renderer's constant environment keeps the same contract: no density
/// and no radiance for what is not a direction, and the cosine density of a
/// direction of any length is that of its normalisation.
#[test]
fn constant_environments_keep_the_direction_contract() {
    use polyomino::render::Environment;
    use polyomino::render::environment::build_sampler;
    let environment = Environment::Constant(Vec3::splat(2.0));
    for name in ["uniform", "cosine"] {
        let s = build_sampler(&environment, name).unwrap();
        for d in INVALID {
            assert_eq!(s.pdf(d, None), 0.0, "{name}: pdf({d})");
            for h in hemispheres() {
                assert_eq!(s.pdf(d, Some(h)), 0.0, "{name}: pdf({d}, {h:?})");
            }
            assert_eq!(s.eval(d), Vec3::ZERO, "{name}: eval({d})");
        }
        let d = Vec3::new(0.3, 0.8, -0.2);
        for h in hemispheres() {
            let unit = s.pdf(d.normalize(), Some(h));
            for scale in [1e-20, 0.5, 3.0, 1e20] {
                let scaled = s.pdf(d * scale, Some(h));
                assert!(
                    (scaled - unit).abs() <= 1e-6 * unit,
                    "{name}: {scaled} vs {unit}"
                );
            }
        }
        assert_eq!(s.eval(d * 7.0), Vec3::splat(2.0));
    }
}

/// The importance map answers for directions only: a NaN, infinite or zero
/// vector has no cell and no density (they fell back to cell 0, whose
/// density they reported).
#[test]
fn importance_map_lookups_of_invalid_directions_have_no_cell() {
    let probe = small_probe();
    let map = polyomino::importance::ImportanceMap::build_at_depth(&probe, 3);
    assert!(map.cell_of(Vec3::Y).is_some());
    assert!(map.density(Vec3::Y) >= 0.0);
    for d in INVALID {
        assert_eq!(map.cell_of(d), None, "cell_of({d})");
        assert_eq!(map.density(d), 0.0, "density({d})");
    }
}

/// Every sampler behind the trait object prints a short `Debug` line, so a
/// `Box<dyn EnvSampler>` can be logged or held in a `Debug` struct.
#[test]
fn boxed_samplers_print_a_short_debug_line() {
    let probe = small_probe();
    for name in SAMPLER_NAMES {
        let s: Box<dyn EnvSampler> = build(name, probe.clone()).unwrap();
        let text = format!("{s:?}");
        assert!(!text.is_empty() && text.len() < 400, "{name}: {text}");
    }
}

/// The planar sampler of an image this process could hold but not twice
/// over: run by the test below under a 2 GiB address-space limit, where the
/// 800 MB image fits and its 1.6 GB summed-area table does not.
#[test]
#[ignore = "run under an address-space limit by the test below"]
fn planar_sampler_out_of_memory_inner() {
    use polyomino::sampler::polyomino::{PlanarError, PlanarSampler};
    let (width, height) = (20_000, 10_000);
    let image = vec![1.0f32; width * height];
    let result = PlanarSampler::new(&image, width, height, PolyominoOptions::default());
    let err = result.expect_err("the table does not fit");
    assert!(
        matches!(err, PlanarError::OutOfMemory { width: 20_000, height: 10_000, bytes }
            if bytes == 20_001 * 10_001 * 8),
        "{err:?}"
    );
    let message = err.to_string();
    assert!(
        message.contains("20000×10000") && message.contains("out of memory"),
        "{message}"
    );
    println!("refused: {message}");
}

/// An image whose summed-area table cannot be allocated is an error that
/// names its size, not an abort (the inner test, in a child process under
/// `ulimit -v`).
#[cfg(unix)]
#[test]
fn planar_sampler_refuses_an_image_whose_table_does_not_fit() {
    let exe = std::env::current_exe().expect("the test binary's path");
    let out = std::process::Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -v 2097152 && exec '{}' --exact planar_sampler_out_of_memory_inner \
             --ignored --nocapture --test-threads 1",
            exe.display()
        ))
        .output()
        .expect("sh runs");
    let text =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{:?}\n{text}", out.status);
    assert!(
        text.contains("refused: importance image of 20000×10000"),
        "{text}"
    );
    assert!(text.contains("1 passed"), "{text}");
}

// ---- Session 25's review ------------------------------------------------------

/// A face index past the 12 base faces is an error that names it, not a
/// silent sample of face 11 (it was clamped).
#[test]
fn face_points_of_a_face_that_does_not_exist_are_an_error() {
    let probe = small_probe();
    let map = polyomino::importance::ImportanceMap::build(&probe);
    let poly = PolyominoSampler::new(probe, &map, PolyominoOptions::default());
    let mut rng = Pcg64Mcg::seed_from_u64(5);
    let mut out = vec![glam::DVec2::ZERO; 3];
    for face in [12u8, 255] {
        let err = poly
            .sample_face_points(face, 16, &mut rng, &mut out)
            .unwrap_err();
        assert_eq!(err, polyomino::sampler::SampleError::InvalidFace(face));
        assert!(err.to_string().contains(&face.to_string()), "{err}");
        assert!(out.is_empty(), "the buffer is cleared");
    }
    poly.sample_face_points(11, 16, &mut rng, &mut out).unwrap();
    assert!(!out.is_empty());
}

/// A direction whose components are near `f32::MAX` is still its direction
/// on a rotated probe: the f32 rotation overflowed to infinity there, and
/// the lookup fell back to pixel (0, 0).
#[test]
fn a_rotated_probe_looks_up_directions_near_f32_max() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/probes/courtyard-512.hdr");
    let probe = Arc::new(Probe::load(path, ProbeOptions::new().rotation_degrees(30.0)).unwrap());
    let mut rng = Pcg64Mcg::seed_from_u64(23);
    // A direction and the same times 2^127: components up to 1.99 · 2^127,
    // finite; rotated by 30°, a pair of them can sum past f32::MAX.
    let mut pair = || {
        let d = Vec3::new(
            uniform(&mut rng, -1.99, 1.99),
            uniform(&mut rng, -1.99, 1.99),
            uniform(&mut rng, -1.99, 1.99),
        );
        (d, d * 2f32.powi(127))
    };
    let mut overflowing = 0;
    for _ in 0..500 {
        let (d, e) = pair();
        assert!(e.is_finite());
        overflowing += usize::from(!probe.world_to_probe_frame(e).is_finite());
        assert_eq!(probe.eval(e), probe.eval(d), "{d} × 2^127");
        assert_eq!(probe.direction_to_uv(e), probe.direction_to_uv(d), "{d}");
    }
    assert!(
        overflowing > 50,
        "the test reaches the overflow ({overflowing})"
    );
    for &name in SAMPLER_NAMES {
        let s = build(name, probe.clone()).unwrap();
        for _ in 0..50 {
            let (d, e) = pair();
            assert_eq!(s.eval(e), s.eval(d), "{name}: {d} × 2^127");
            assert_eq!(s.pdf(e, None), s.pdf(d, None), "{name}: {d} × 2^127");
        }
    }
}

/// A direction whose components are subnormal is still its direction on a
/// rotated probe and for a hemisphere: the f32 rotation and dot product
/// rounded its components to a few multiples of the smallest subnormal
/// (4.9° off for (4, 0, 6) × 2^-149 at 37°), and `contains` read
/// `(2^-149, 0, 0)` as below a horizon whose normal has x = 0.4 (session
/// 38's review).
#[test]
fn a_rotated_probe_looks_up_subnormal_directions() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/probes/courtyard-512.hdr");
    let probe = Arc::new(Probe::load(path, ProbeOptions::new().rotation_degrees(37.0)).unwrap());
    let mut rng = Pcg64Mcg::seed_from_u64(29);
    // Integer components below 2^20, and the same times 2^-149: exact
    // subnormals, the same direction.
    let tiny = 2f32.powi(-149);
    let mut pair = || {
        let mut k = || uniform(&mut rng, -1e6, 1e6).round();
        let d = Vec3::new(k(), k(), k());
        (d, d * tiny)
    };
    for _ in 0..500 {
        let (d, e) = pair();
        if d == Vec3::ZERO {
            continue;
        }
        assert_eq!(e / tiny, d, "exact");
        assert_eq!(probe.eval(e), probe.eval(d), "{d} × 2^-149");
        assert_eq!(probe.direction_to_uv(e), probe.direction_to_uv(d), "{d}");
        assert_eq!(probe.pixel_of(e), probe.pixel_of(d), "{d}");
    }
    let (d, e) = (Vec3::new(4.0, 0.0, 6.0), Vec3::new(4.0, 0.0, 6.0) * tiny);
    assert_eq!(probe.pixel_of(e), probe.pixel_of(d));
    let hemisphere = Hemisphere::new(Vec3::new(0.4, 0.9165, 0.0)).unwrap();
    assert!(hemisphere.contains(Vec3::X * tiny));
    assert!(!hemisphere.contains(-Vec3::X * tiny));
    for &name in SAMPLER_NAMES {
        let s = build(name, probe.clone()).unwrap();
        for _ in 0..50 {
            let (d, e) = pair();
            if d == Vec3::ZERO {
                continue;
            }
            assert_eq!(s.eval(e), s.eval(d), "{name}: {d} × 2^-149");
            assert_eq!(s.pdf(e, None), s.pdf(d, None), "{name}: {d} × 2^-149");
            assert_eq!(
                s.pdf(e, Some(hemisphere)),
                s.pdf(d, Some(hemisphere)),
                "{name}: {d} × 2^-149 in a hemisphere"
            );
        }
    }
}

/// The planar sampler's `Debug` names its image's size and options, not
/// the 1×1 probe its sphere sampler holds in place of one.
#[test]
fn planar_sampler_debug_names_its_image() {
    use polyomino::sampler::polyomino::PlanarSampler;
    let image = vec![1.0f32; 6 * 3];
    let s = PlanarSampler::new(&image, 6, 3, PolyominoOptions::default()).unwrap();
    let text = format!("{s:?}");
    assert!(
        text.starts_with("PlanarSampler") && text.contains("(6, 3)") && !text.contains("(1, 1)"),
        "{text}"
    );
    assert!(text.contains("Threshold") && text.len() < 300, "{text}");
}
