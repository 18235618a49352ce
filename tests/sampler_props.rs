//! Property tests of the environment samplers' contract (issue 8's
//! proptest on the sampler, over its public interface): for random counts,
//! horizons and seeds, every sample has a unit direction above the horizon,
//! a finite pdf > 0 that is the sampler's `pdf()` of that direction, and a
//! finite weight > 0; `pdf()` and `eval()` are finite everywhere, exactly at
//! the poles and at the HEALPix base faces' corners and edges included.

use glam::{DVec3, Vec3};
use polyomino::probe::{Probe, ProbeOptions, healpix_to_world};
use polyomino::sampler::build::build;
use polyomino::sampler::{EnvSampler, Hemisphere};
use proptest::prelude::*;
use rand::SeedableRng;
use std::sync::{Arc, OnceLock};

/// The samplers under test, on the courtyard probe: the command line's
/// `polyomino`, the library's default `polyomino-density`, and the three
/// baselines: the alias table (its hemisphere calls are slow, so it is
/// asked for fewer samples), stratified jitter and Owen-scrambled Sobol.
fn samplers() -> &'static [Box<dyn EnvSampler>] {
    static SAMPLERS: OnceLock<Vec<Box<dyn EnvSampler>>> = OnceLock::new();
    SAMPLERS.get_or_init(|| {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/probes/courtyard.exr");
        let probe = Arc::new(Probe::load(path, ProbeOptions::new()).unwrap());
        [
            "polyomino",
            "polyomino-density",
            "independent",
            "jitter",
            "sobol",
        ]
        .iter()
        .map(|name| {
            let s = build(name, probe.clone()).unwrap();
            s.prepare(true);
            s
        })
        .collect()
    })
}

/// A direction from two numbers in [0, 1): uniform on the sphere.
fn direction(u: f64, v: f64) -> Vec3 {
    let z = 1.0 - 2.0 * u;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = std::f64::consts::TAU * v;
    Vec3::new((r * phi.cos()) as f32, z as f32, (r * phi.sin()) as f32)
}

/// The poles, the base faces' 14 corners (the poles, 4 at z = ±2/3 and 4 on
/// the equator, in the HEALPix frame) and points on their edges.
fn special_directions() -> Vec<Vec3> {
    let mut out = vec![Vec3::Y, -Vec3::Y];
    let at = |z: f64, phi: f64| {
        let r = (1.0 - z * z).sqrt();
        healpix_to_world(DVec3::new(r * phi.cos(), r * phi.sin(), z))
    };
    let quarter = std::f64::consts::FRAC_PI_2;
    for k in 0..4 {
        let k = f64::from(k);
        out.push(at(2.0 / 3.0, k * quarter));
        out.push(at(-2.0 / 3.0, k * quarter));
        out.push(at(0.0, (k + 0.5) * quarter));
        // Edges: a polar face's meridian edge, and an equatorial face's
        // edge halfway between its corners.
        out.push(at(0.85, k * quarter));
        out.push(at(1.0 / 3.0, (k + 0.25) * quarter));
    }
    out
}

#[test]
fn pdf_and_eval_are_finite_at_poles_corners_and_edges() {
    for s in samplers() {
        for d in special_directions() {
            assert!((d.length() - 1.0).abs() < 1e-5, "{d}");
            let pdf = s.pdf(d, None);
            assert!(
                pdf.is_finite() && pdf > 0.0,
                "{}: pdf({d}) = {pdf}",
                s.name()
            );
            assert!(s.eval(d).is_finite(), "{}: eval({d})", s.name());
            for n in [d, -d, Vec3::Y] {
                let h = Hemisphere::new(n).unwrap();
                let p = s.pdf(d, Some(h));
                assert!(
                    p.is_finite() && p >= 0.0,
                    "{}: pdf({d}, {n}) = {p}",
                    s.name()
                );
                assert_eq!(
                    p == 0.0,
                    !h.contains(d),
                    "{}: pdf({d}, {n}) = {p}",
                    s.name()
                );
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(80))]

    #[test]
    fn every_sample_keeps_the_contract(
        which in 0usize..5,
        n in 0usize..300,
        (nu, nv) in (0.0f64..1.0, 0.0f64..1.0),
        restricted in any::<bool>(),
        seed in any::<u64>(),
    ) {
        let s = &samplers()[which];
        let n = if s.name() == "independent" && restricted { n.min(16) } else { n };
        let h = restricted.then(|| Hemisphere::new(direction(nu, nv)).unwrap());
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
        let mut out = Vec::new();
        s.sample(n, h, &mut rng, &mut out).unwrap();
        prop_assert!(out.len() <= 2 * n + 8, "{}: {} samples for n = {n}", s.name(), out.len());
        for e in &out {
            prop_assert!((e.direction.length() - 1.0).abs() < 1e-5, "{e:?}");
            prop_assert!(e.pdf.is_finite() && e.pdf > 0.0, "{e:?}");
            prop_assert!(e.weight.is_finite() && e.weight > 0.0, "{e:?}");
            prop_assert!(e.radiance.is_finite(), "{e:?}");
            if let Some(h) = h {
                prop_assert!(h.contains(e.direction), "{e:?} below {h:?}");
            }
            let pdf = s.pdf(e.direction, h);
            let tol = if e.direction.y.abs() > 0.999 { 2e-2 } else { 1e-3 };
            prop_assert!((pdf - e.pdf).abs() <= tol * e.pdf, "{}: {e:?} against pdf() {pdf}", s.name());
        }
    }
}
