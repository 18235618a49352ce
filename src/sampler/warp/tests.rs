//! Tests of the lat-long warp: its distributions, its pdf and its hemisphere
//! probability.

use super::horizon::wrap_turn;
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
/// `(t1 − t0) · fraction at the tabulated sin, cos` is the `integral_above`
/// of one step it replaced.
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
            let tabulated = (t1 - t0) * horizon.fraction_above_at(row, sin, cos);
            let rule = horizon.integral_above(row, t0, t1, 1);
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
