//! Tests of the lat-long warp: its distributions, its pdf and its hemisphere
//! probability.

use super::horizon::wrap_turn;
use super::hot::gauss_3;
use super::*;
use crate::probe::ProbeOptions;

/// On the shipped probes (256 to 1024 rows), the adaptive midpoints
/// move P(H) by less than 1e-4 (7.7e-5, 3.6e-5 and 1.1e-5 on the
/// courtyard's 512 × 256, the studio and the sunset): the one midpoint
/// per row that finer probes take is within that of it.
#[test]
fn adaptive_midpoints_change_nothing_on_fine_probes() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/probes");
    for name in ["courtyard-512.hdr", "studio.exr", "sunset.exr"] {
        let probe = Probe::load(dir.join(name), ProbeOptions::default()).unwrap();
        assert!(probe.height() >= ADAPTIVE_ROWS, "{name}");
        let warp = LatLongWarp::new(Arc::new(probe));
        let mut worst = 0.0f64;
        for k in 0..64 {
            let t = k as f32 * 0.61;
            let normal = Vec3::new(t.sin(), (1.7 * t).cos(), (0.3 * t).cos());
            let h = Hemisphere::new(normal).unwrap();
            let coarse = warp.hemisphere_probability_with(h, false);
            let fine = warp.hemisphere_probability_with(h, true);
            worst = worst.max((coarse - fine).abs());
        }
        assert!(worst < 1e-4, "{name}: {worst}");
    }
}

#[test]
fn distribution_1d_samples_and_cdf_agree() {
    let d = Distribution1D::new(&[1.0, 0.0, 3.0], 4.0);
    assert_eq!(d.sample(0.0).1, 0);
    assert_eq!(d.sample(0.3).1, 2);
    let (x, k) = d.sample(0.625);
    assert_eq!(k, 2);
    assert!((x - (2.0 + 0.5) / 3.0).abs() < 1e-12);
    assert!((d.cdf_at(x) - 0.625).abs() < 1e-12);
    assert!((d.interval(0.9, 0.1) - (0.25 * 0.3 + 0.75 * 0.3)).abs() < 1e-12);
}

#[test]
fn warp_pdf_matches_pdf_of_direction() {
    let p = Arc::new(
        Probe::from_pixels(
            8,
            4,
            (0..32).map(|k| [k as f32, 1.0, 0.5]).collect(),
            ProbeOptions::new().rotation_degrees(40.0),
        )
        .unwrap(),
    );
    let warp = LatLongWarp::new(p);
    for (a, b) in [(0.1, 0.2), (0.7, 0.9), (0.45, 0.5)] {
        let (d, pdf) = warp.warp(a, b);
        assert!((d.length() - 1.0).abs() < 1e-5);
        assert!(
            (warp.pdf(d) - pdf).abs() < 1e-4 * pdf,
            "{} vs {pdf}",
            warp.pdf(d)
        );
    }
}

#[test]
fn black_probe_is_uniform() {
    let p = Arc::new(Probe::constant(8, 4, Vec3::ZERO).unwrap());
    let warp = LatLongWarp::new(p);
    assert!(warp.is_uniform());
    let h = Hemisphere::new(Vec3::new(0.3, 0.4, 0.5)).unwrap();
    assert_eq!(warp.hemisphere_probability(h), 0.5);
}

#[test]
fn plan_bounds_the_work() {
    assert_eq!(HemisphereDraw::plan(10, None).draws, 10);
    assert_eq!(HemisphereDraw::plan(10, Some(0.5)).draws, 20);
    assert_eq!(
        HemisphereDraw::plan(10, Some(1e-9)).draws,
        10 * MAX_OVERSAMPLING
    );
    assert_eq!(HemisphereDraw::plan(10, Some(0.0)).draws, 0);
}

/// The tabulated row midpoints give the hemisphere probability's one-step
/// midpoint rule bit for bit: for every row of a probe and many horizons,
/// the rule at the tabulated sin, cos is the rule of one step it replaced.
#[test]
fn tabulated_row_midpoints_are_the_one_step_rule_exactly() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/probes/studio.exr");
    let probe = Probe::load(path, ProbeOptions::default()).unwrap();
    let warp = LatLongWarp::new(Arc::new(probe));
    let Kind::Luminance {
        conditional,
        row_midpoints,
        ..
    } = &warp.kind
    else {
        panic!("the studio has luminance");
    };
    let h = conditional.len();
    assert_eq!(row_midpoints.len(), h);
    for k in 0..16 {
        let t = k as f64 * 0.77;
        let horizon = Horizon {
            rho: t.sin().abs(),
            phi0: 2.1 * t,
            y: t.cos(),
        };
        for (j, row) in conditional.iter().enumerate() {
            let (t0, t1) = row_edges(j, h);
            let (sin, cos) = row_midpoints[j];
            let fraction = |part| row.probability_of(part);
            let tabulated = horizon.row_integral(RowRule::Midpoint { sin, cos }, t0, t1, fraction);
            let rule = horizon.row_integral(RowRule::Steps(1), t0, t1, fraction);
            assert_eq!(tabulated.to_bits(), rule.to_bits(), "row {j}, horizon {k}");
        }
    }
}

/// `wrap_turn` is `rem_euclid(1.0)` bit for bit, inside its fast range
/// (−1, 2), at its edges and outside it.
#[test]
fn wrap_turn_is_rem_euclid_exactly() {
    let mut xs: Vec<f64> = vec![
        -0.0,
        0.0,
        1.0,
        -1.0,
        2.0,
        -1e-17,
        1.0 - 1e-17,
        -0.75,
        1.25,
        0.999_999_999_999_999_9,
        -0.999_999_999_999_999_9,
        1.999_999_999_999_999_8,
        5.5,
        -3.25,
        f64::MIN_POSITIVE,
        -f64::MIN_POSITIVE,
    ];
    xs.extend((0..20_000).map(|k| -1.5 + 3.5 * (k as f64 * 0.618_033_988_749_895).fract()));
    for x in xs {
        assert_eq!(wrap_turn(x).to_bits(), x.rem_euclid(1.0).to_bits(), "{x:e}");
    }
}

/// A probe black but for `lit`'s pixels `(i, j, luminance)`.
fn sparse_probe(w: usize, h: usize, lit: &[(usize, usize, f32)]) -> Arc<Probe> {
    let mut px = vec![[0.0f32; 3]; w * h];
    for &(i, j, l) in lit {
        px[j * w + i] = [l; 3];
    }
    Arc::new(Probe::from_pixels(w, h, px, ProbeOptions::new()).unwrap())
}

/// `P(H)` by brute force: the warp's density is uniform in `(u, v)` within
/// a pixel, so each lit pixel counts with its probability times the share
/// of `k × k` points in it whose directions (in f64) lie above the horizon.
/// The points are a grid whose rows are shifted in `u` and columns in `v`
/// by a Kronecker sequence: a plain grid misjudges a horizon along one of
/// its axes (a meridian) by up to half a grid step, `0.5 / k`, these points
/// by about `(log k) / k²`.
fn brute_force_p_h(warp: &LatLongWarp, hemisphere: Hemisphere, k: usize) -> f64 {
    let Kind::Luminance { weights, .. } = &warp.kind else {
        panic!("the probe has luminance");
    };
    let (w, h) = (warp.probe.width() as f64, warp.probe.height() as f64);
    let n = warp
        .probe
        .world_to_probe_frame(hemisphere.normal())
        .as_dvec3();
    let total: f64 = weights.iter().map(|&p| p as f64).sum();
    let steps = |turn: f64, cells: f64, start: usize| -> Vec<(f64, f64)> {
        let start = start as f64;
        (0..k)
            .map(|a| (turn * (start + (a as f64 + 0.5) / k as f64) / cells).sin_cos())
            .collect()
    };
    let shifts = |turn: f64, cells: f64, alpha: f64| -> Vec<(f64, f64)> {
        (0..k)
            .map(|a| (turn * ((a as f64 * alpha).fract() - 0.5) / (k as f64 * cells)).sin_cos())
            .collect()
    };
    // Each row's shift in φ, each column's in θ.
    let (row_shifts, column_shifts) = (
        shifts(TAU, w, 0.618_033_988_749_895),
        shifts(PI, h, 0.754_877_666_246_692_7),
    );
    let mut sum = 0.0;
    for (index, &p) in weights.iter().enumerate().filter(|(_, p)| **p > 0.0) {
        let (i, j) = (index % w as usize, index / w as usize);
        let (longitudes, latitudes) = (steps(TAU, w, i), steps(PI, h, j));
        let mut above = 0usize;
        for (&(sin_b, cos_b), &(sin_d, cos_d)) in latitudes.iter().zip(&row_shifts) {
            for (&(sin_a, cos_a), &(sin_e, cos_e)) in longitudes.iter().zip(&column_shifts) {
                // The angles' sums, and the direction
                // (sin φ sin θ, cos θ, −cos φ sin θ).
                let (sin_p, cos_p) = (sin_a * cos_d + cos_a * sin_d, cos_a * cos_d - sin_a * sin_d);
                let (sin_t, cos_t) = (sin_b * cos_e + cos_b * sin_e, cos_b * cos_e - sin_b * sin_e);
                above += (n.x * sin_p * sin_t + n.y * cos_t - n.z * cos_p * sin_t > 0.0) as usize;
            }
        }
        sum += p as f64 / total * above as f64 / (k * k) as f64;
    }
    sum
}

/// Normals whose horizon passes through the point `(u, v)` of the probe's
/// (unrotated) frame, leaving it at each angle `β` to the latitude circle:
/// at `β = 0` the point is the horizon's highest or lowest, at `β = π/2`
/// the horizon runs along the meridian.
fn normals_through(u: f64, v: f64, betas: &[f64]) -> Vec<Vec3> {
    let ((sin_p, cos_p), (sin_t, cos_t)) = ((TAU * u).sin_cos(), (PI * v).sin_cos());
    let d = glam::DVec3::new(sin_p * sin_t, cos_t, -cos_p * sin_t);
    let east = glam::DVec3::new(cos_p, 0.0, sin_p);
    let south = glam::DVec3::new(sin_p * cos_t, -sin_t, -cos_p * cos_t);
    betas
        .iter()
        .map(|&beta| d.cross(beta.cos() * east + beta.sin() * south).as_vec3())
        .collect()
}

/// A lone very bright pixel the horizon cuts (the probe of
/// `tests/hemisphere_cut_sun.rs`, and others): `P(H)` is the share of
/// that pixel above the horizon, to 1e-4 of the brute force, wherever in
/// the pixel the horizon passes and at any angle, on probes finer and
/// coarser than [`ADAPTIVE_ROWS`], and at the pole. The one midpoint latitude per row put
/// such a pixel wholly above or below (`P(H)` 0 for the first normal,
/// whose horizon leaves a quarter of the pixel above).
#[test]
fn p_h_of_a_lone_sun_the_horizon_cuts_matches_brute_force() {
    let betas = [0.0, 0.02, 0.3, 0.9, 1.4, FRAC_PI_2];
    let mut failures = vec![];
    let probes = [
        (1024, 512, 300, 160),
        (1024, 512, 700, 0),
        (512, 256, 77, 201),
        (64, 32, 20, 9),
    ];
    for (w, h, i, j) in probes {
        let warp = LatLongWarp::new(sparse_probe(w, h, &[(i, j, 1e5)]));
        let mut normals = vec![];
        if (w, h, j) == (1024, 512, 160) {
            normals.push(Vec3::new(-0.36341152, 0.7495047, -0.5533307));
        }
        for (a, b) in [(0.5, 0.5), (0.2, 0.7), (0.85, 0.15)] {
            let (u, v) = ((i as f64 + a) / w as f64, (j as f64 + b) / h as f64);
            normals.extend(normals_through(u, v, &betas));
        }
        let mut worst = 0.0f64;
        for normal in normals {
            let hemisphere = Hemisphere::new(normal).unwrap();
            let p_h = warp.hemisphere_probability(hemisphere);
            let brute = brute_force_p_h(&warp, hemisphere, 2048);
            let error = (p_h - brute).abs() / brute.max(1e-3);
            println!("{w}×{h} {normal}: P(H) {p_h:.6} vs {brute:.6}, error {error:.2e}");
            // (A NaN fails too.)
            if error.is_nan() || error >= 1e-4 {
                failures.push(format!("{w}×{h} {normal}: P(H) {p_h} vs {brute}"));
            }
            worst = worst.max(error);
        }
        println!("{w}×{h}: worst relative error {worst:.2e}");
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// `Horizon::share_above` against a fine quadrature of the same height
/// above on the same pieces (Gauss–Legendre on 256 panels of each), for
/// pixels of probes from 3 to 1024 columns wide, at random, and horizons
/// from nearly vertical to horizontal: its shortcut (three nodes on a line) and
/// its halving agree to 1e-7 of the pixel (1.9e-8 when written). Whether
/// the pieces are right is the brute force's to check, in
/// `p_h_of_a_lone_sun_the_horizon_cuts_matches_brute_force`.
#[test]
fn share_above_matches_a_fine_quadrature() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(5);
    let mut worst = 0.0f64;
    for k in 0..6000 {
        let (w, h) = [(1024, 512), (64, 32), (8, 5), (3, 1)][k % 4];
        let y: f64 =
            [0.0, 1e-9, 1e-3, 0.3, 0.9, 0.9999][k / 4 % 6] * if k % 3 == 0 { -1.0 } else { 1.0 };
        let horizon = Horizon {
            rho: (1.0 - y * y).sqrt(),
            phi0: TAU * (rng.next_u64() as f64 / u64::MAX as f64) - PI,
            y,
        };
        let (i, j) = (
            (rng.next_u64() % w as u64) as usize,
            (rng.next_u64() % h as u64) as usize,
        );
        let (t0, t1) = row_edges(j, h);
        let ends = [t0, t1].map(|t| match horizon.part(t) {
            Part::Between(a, b) => [a, b],
            _ => [-1.0; 2],
        });
        let ends = [ends[0][0], ends[0][1], ends[1][0], ends[1][1]];
        let share = horizon.share_above(i, w, (t0, t1), &ends);
        // The same pieces, each by many panels.
        let (u0, u1) = (i as f64 / w as f64, (i + 1) as f64 / w as f64);
        let (cuts, n) = horizon.pieces((u0, u1), &ends);
        let height_above = |u: f64| horizon.height_above(u, (t0, t1));
        let mut area = 0.0;
        for piece in cuts[..n].windows(2) {
            let step = (piece[1] - piece[0]) / 256.0;
            area += (0..256)
                .map(|n| {
                    let a = piece[0] + n as f64 * step;
                    gauss_3(&height_above, a, a + step)
                })
                .sum::<f64>();
        }
        let fine = area / ((u1 - u0) * (t1 - t0));
        if (share - fine).abs() > worst {
            worst = (share - fine).abs();
            println!("{w}×{h} ({i}, {j}), y {y}: {share} vs {fine}");
        }
    }
    assert!(worst < 1e-7, "{worst}");
}

/// On the sunset (a low sun, 2 % of the probability in 4 pixels), the rows
/// made exact bring `P(H)` to within 2e-4 of the exact value (every row
/// made exact, no limits) over 64 normals; the one midpoint a row alone
/// was off by up to 6.9e-4 over 1024 of them.
#[test]
fn rows_made_exact_bring_the_sunset_close_to_the_exact_p_h() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/probes/sunset.exr");
    let probe = Arc::new(Probe::load(path, ProbeOptions::default()).unwrap());
    let warp = LatLongWarp::new(probe.clone());
    let everywhere = Thresholds {
        step: 0.0,
        bright: 0.0,
        take_out: 0.0,
        max_taken_out: usize::MAX,
    };
    let exact = LatLongWarp::with_thresholds(probe, everywhere);
    let mut worst = 0.0f64;
    for k in 0..64 {
        let t = k as f32 * 0.37 * 16.0;
        let normal = Vec3::new(t.sin(), 0.5 + (t * 1.3).cos(), (t * 0.7).sin());
        let h = Hemisphere::new(normal).unwrap();
        let (p_h, truth) = (
            warp.hemisphere_probability_with(h, false),
            exact.hemisphere_probability_with(h, false),
        );
        worst = worst.max((p_h - truth).abs());
    }
    println!("worst |P(H) − exact| {worst:.2e}");
    assert!(worst < 2e-4, "{worst}");
}
