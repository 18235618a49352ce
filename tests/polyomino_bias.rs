//! Unbiasedness of the polyomino sampler's estimator `Σ w f` (issue 5's
//! bias test): a clamped cosine lobe, a Phong lobe at the sun, the probe
//! and the probe under a half-sky mask, at n = 4, 16 and 256, under both
//! acceptance rules. Each case runs until the standard error resolves
//! 0.1 % of the brute-force integral, and its bias must be below 0.5 %.

use glam::{DVec3, Vec3};
use polyomino::probe::Probe;
use polyomino::sampler::EnvSample;
use polyomino::sampler::polyomino::{Acceptance, Placement, PolyominoSampler};

mod common;
use common::*;

/// The brightest pixel's direction (the sun of sunset.exr).
fn brightest(probe: &Probe) -> Vec3 {
    let (mut best, mut at) = (0.0f32, (0, 0));
    for j in 0..probe.height() {
        for i in 0..probe.width() {
            let l = probe.pixel_luminance(i, j);
            if l > best {
                best = l;
                at = (i, j);
            }
        }
    }
    probe.uv_to_direction(
        (at.0 as f32 + 0.5) / probe.width() as f32,
        (at.1 as f32 + 0.5) / probe.height() as f32,
    )
}

/// Runs calls until the standard error resolves 0.1% of `truth`, then
/// checks the bias is below 0.5%. After a first batch, the calls still
/// needed follow from the spread per call measured so far (with a 15 %
/// margin, and at most twice). The cosine lobe at n = 4 is the costliest:
/// about 4.8 × its integral per call, so about 23 M calls (a minute on the
/// 2-core machine), because luminance-driven samples reach the dim half
/// of the sky rarely and with large weights.
fn check_unbiased(
    s: &PolyominoSampler,
    label: &str,
    truth: f64,
    f: &(dyn Fn(&EnvSample) -> f64 + Sync),
) {
    const BUDGET: usize = 40_000_000;
    for n in [4usize, 16, 256] {
        let mut sums = Sums::default().add(s, n, None, 20_000, f);
        for _ in 0..2 {
            let (_, se) = sums.mean_and_error();
            if se <= 1e-3 * truth {
                break;
            }
            let per_call = se * (sums.calls as f64).sqrt();
            let needed = (1.15 * (per_call / (1e-3 * truth)).powi(2)).ceil() as usize;
            let more = needed.min(BUDGET).saturating_sub(sums.calls).max(1);
            sums = sums.add(s, n, None, more, f);
        }
        let (mean, se) = sums.mean_and_error();
        let bias = (mean - truth) / truth;
        println!(
            "{label:46} n = {n:3}: bias {:+.4}% ± {:.4}% (standard error, {} calls)",
            100.0 * bias,
            100.0 * se / truth,
            sums.calls
        );
        assert!(
            se <= 1e-3 * truth,
            "{label}, n = {n}: the standard error {:.4}% is above 0.1% after {} calls",
            100.0 * se / truth,
            sums.calls
        );
        assert!(
            bias.abs() < 0.005,
            "{label}, n = {n}: bias {:+.4}% ± {:.4}%",
            100.0 * bias,
            100.0 * se / truth
        );
    }
}

/// The courtyard's clamped cosine, probe and half-masked probe, under
/// `acceptance`.
fn courtyard_integrands_are_unbiased(acceptance: Acceptance) {
    let probe = load("courtyard.exr");
    let (s, _) = sampler_with(&probe, Placement::Density, acceptance);
    let label = |what: &str| format!("courtyard, {acceptance:?}: {what}");
    // A surface facing up: the irradiance integrand. ∫ max(0, ω·a) dω = π.
    let axis = DVec3::Y;
    check_unbiased(
        &s,
        &label("clamped cosine"),
        std::f64::consts::PI,
        &move |e| e.direction.as_dvec3().dot(axis).max(0.0),
    );
    check_unbiased(
        &s,
        &label("probe"),
        probe.integral_luminance(),
        &luminance_of,
    );
    // Half the sky blocked: world x > 0 is u ∈ (0, ½), whole pixel columns.
    let masked = probe.integral_luminance_weighted(|d| if d.x > 0.0 { 0.0 } else { 1.0 });
    check_unbiased(&s, &label("probe × half-sky mask"), masked, &|e| {
        if e.direction.x > 0.0 {
            0.0
        } else {
            luminance_of(e)
        }
    });
}

/// The sunset's Phong lobe at the sun and its probe, under `acceptance`.
fn sunset_integrands_are_unbiased(acceptance: Acceptance) {
    let probe = load("sunset.exr");
    let (s, _) = sampler_with(&probe, Placement::Density, acceptance);
    let label = |what: &str| format!("sunset, {acceptance:?}: {what}");
    let sun = brightest(&probe).as_dvec3();
    let k = 50.0;
    // ∫ max(0, ω·s)^k dω = 2π/(k+1).
    check_unbiased(
        &s,
        &label("Phong lobe at the sun"),
        std::f64::consts::TAU / (k + 1.0),
        &move |e| e.direction.as_dvec3().dot(sun).max(0.0).powf(k),
    );
    check_unbiased(
        &s,
        &label("probe"),
        probe.integral_luminance(),
        &luminance_of,
    );
}

#[test]
fn estimates_are_unbiased_for_a_cosine_lobe_the_probe_and_a_masked_probe() {
    courtyard_integrands_are_unbiased(Acceptance::Threshold);
}

#[test]
fn estimates_are_unbiased_for_a_phong_lobe_at_the_sun_and_the_sunset_probe() {
    sunset_integrands_are_unbiased(Acceptance::Threshold);
}

/// The same integrands under systematic acceptance, the renderer's sampler.
#[test]
fn systematic_estimates_are_unbiased_for_the_courtyard_integrands() {
    courtyard_integrands_are_unbiased(Acceptance::Systematic);
}

#[test]
fn systematic_estimates_are_unbiased_for_the_sunset_integrands() {
    sunset_integrands_are_unbiased(Acceptance::Systematic);
}

/// The 14 directions where 3 or 4 HEALPix base faces meet (the world's
/// ±Y poles, 4 on the equator, 8 at y = ±2/3), where the tiling's seed
/// patches meet at their corners.
fn face_vertices() -> Vec<DVec3> {
    use std::f64::consts::FRAC_PI_2;
    let mut v = vec![DVec3::Y, -DVec3::Y];
    // HEALPix (x, y, z) is the world's (z, x, y); φ = atan2(world x, world z).
    let at = |z: f64, phi: f64| {
        let r = (1.0 - z * z).sqrt();
        DVec3::new(r * phi.sin(), z, r * phi.cos())
    };
    for k in 0..4 {
        let phi = k as f64 * FRAC_PI_2;
        v.push(at(0.0, phi + FRAC_PI_2 / 2.0));
        v.push(at(2.0 / 3.0, phi));
        v.push(at(-2.0 / 3.0, phi));
    }
    v
}

/// Density placement on a constant sky at the face vertices: a Phong lobe
/// (k = 50, about 8° wide, narrower than the pieces at n = 64) centred on
/// each vertex, estimated within 4 standard errors. The tabulated
/// placements fail this (README, Status: −26 % at +Y for n = 64, −8 % for
/// n = 256, holes in their mean density there).
#[test]
fn density_placement_is_unbiased_at_the_face_vertices() {
    let probe = std::sync::Arc::new(Probe::constant(64, 32, Vec3::ONE).unwrap());
    let k = 50.0;
    let truth = std::f64::consts::TAU / (k + 1.0);
    for acceptance in [Acceptance::Threshold, Acceptance::Systematic] {
        let (s, _) = sampler_with(&probe, Placement::Density, acceptance);
        for n in [64usize, 256] {
            let mut worst = 0.0f64;
            for axis in face_vertices() {
                let f = move |e: &EnvSample| e.direction.as_dvec3().dot(axis).max(0.0).powf(k);
                let (mean, se) = estimate(&s, n, None, 3000, &f);
                let bias = (mean - truth) / truth;
                worst = worst.max(bias.abs() / (se / truth));
                assert!(
                    (mean - truth).abs() < 4.0 * se,
                    "{acceptance:?}, n = {n}, lobe at {axis}: bias {:+.2}% ± {:.2}%",
                    100.0 * bias,
                    100.0 * se / truth
                );
            }
            println!("{acceptance:?}, n = {n}: worst |bias| {worst:.2} standard errors");
        }
    }
}
