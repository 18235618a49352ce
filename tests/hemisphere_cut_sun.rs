//! A hemisphere call whose horizon cuts a lone sun on a black sky: the
//! expected count stays n and the estimate of the light above stays
//! unbiased. Session 36's review found the polyomino sampler returning no
//! samples at one such normal and 4,337 × n at another (its hot spots' ramp
//! ended before the sun's cells left the hemisphere); these tests failed
//! then (0 and 69,394 samples for n = 16). The jitter and Sobol warps'
//! `P(H)`, one midpoint latitude a row, put such a sun wholly above or
//! below (0 samples with a quarter of it above); their test failed until
//! the rows the horizon's ends cross a bright pixel in were made exact.

use glam::{DVec3, Vec3};
use polyomino::probe::{Probe, ProbeOptions};
use polyomino::sampler::Hemisphere;
use polyomino::sampler::build::build;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use std::f64::consts::PI;
use std::sync::Arc;

const W: usize = 1024;
const H: usize = 512;
/// The sun's pixel, column and row.
const SUN: (usize, usize) = (300, 160);
const SUN_RADIANCE: f32 = 1e5;

fn lone_sun() -> Arc<Probe> {
    let mut px = vec![[0.0f32; 3]; W * H];
    px[SUN.1 * W + SUN.0] = [SUN_RADIANCE; 3];
    Arc::new(Probe::from_pixels(W, H, px, ProbeOptions::new()).unwrap())
}

/// Points spread evenly in solid angle over the sun's pixel (`m`² of them,
/// even in φ and in cos θ).
fn sun_points(m: usize) -> Vec<DVec3> {
    let (u0, v0) = (SUN.0 as f64 / W as f64, SUN.1 as f64 / H as f64);
    let (c0, c1) = ((PI * v0).cos(), (PI * (v0 + 1.0 / H as f64)).cos());
    let mut points = Vec::with_capacity(m * m);
    for i in 0..m {
        for j in 0..m {
            let phi = 2.0 * PI * (u0 + (i as f64 + 0.5) / (m as f64 * W as f64));
            let c = c0 + (c1 - c0) * (j as f64 + 0.5) / m as f64;
            let s = (1.0 - c * c).sqrt();
            // Mitsuba's convention (README): d = (sin φ sin θ, cos θ, −cos φ sin θ).
            points.push(DVec3::new(phi.sin() * s, c, -phi.cos() * s));
        }
    }
    points
}

/// The light above the horizon of `normal` (red channel), by brute force
/// over the sun's pixel.
fn light_above(normal: DVec3, points: &[DVec3]) -> f64 {
    let (v0, v1) = (SUN.1 as f64 / H as f64, (SUN.1 + 1) as f64 / H as f64);
    let solid_angle = 2.0 * PI / W as f64 * ((PI * v0).cos() - (PI * v1).cos());
    let above = points.iter().filter(|p| normal.dot(**p) > 0.0).count();
    f64::from(SUN_RADIANCE) * solid_angle * above as f64 / points.len() as f64
}

/// The mean count per call over `n`, and the mean estimate with its
/// standard error, over `calls` seeds.
fn run(sampler: &str, normal: Vec3, n: usize, calls: u64) -> (f64, f64, f64) {
    let s = build(sampler, lone_sun()).unwrap();
    let hemisphere = Hemisphere::new(normal).unwrap();
    let mut out = Vec::new();
    let (mut count, mut sum, mut sum2) = (0usize, 0.0f64, 0.0f64);
    for seed in 0..calls {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        s.sample(n, Some(hemisphere), &mut rng, &mut out).unwrap();
        count += out.len();
        let e: f64 = out
            .iter()
            .map(|x| f64::from(x.weight) * f64::from(x.radiance.x))
            .sum();
        sum += e;
        sum2 += e * e;
    }
    let c = calls as f64;
    let mean = sum / c;
    let se = ((sum2 / c - mean * mean).max(0.0) / (c - 1.0)).sqrt();
    (count as f64 / (c * n as f64), mean, se)
}

/// The review's two normals, and 12 more whose horizons pass through random
/// points of the sun's pixel.
fn cutting_normals() -> Vec<Vec3> {
    let mut normals = vec![
        Vec3::new(-0.5726648, 0.5950004, 0.56394106),
        Vec3::new(-0.57253283, 0.595092, 0.5639785),
    ];
    let points = sun_points(64);
    let mut rng = Pcg64Mcg::seed_from_u64(11);
    for _ in 0..12 {
        let through = points[rng.random_range(0..points.len())];
        let other = DVec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        let n = through.cross(other).normalize();
        normals.push(n.as_vec3());
    }
    normals
}

#[test]
fn polyomino_keeps_n_and_its_estimate_when_the_horizon_cuts_a_sun() {
    let points = sun_points(400);
    let mut worst_count = 0.0f64;
    for normal in cutting_normals() {
        let truth = light_above(normal.as_dvec3(), &points);
        let (count, mean, se) = run("polyomino", normal, 16, 200);
        println!("{normal}: count/n {count:.4}, estimate {mean:.5} ± {se:.5}, truth {truth:.5}");
        worst_count = worst_count.max((count - 1.0).abs());
        if truth > 1e-3 {
            // All but a sliver below: the expected count is n.
            assert!((count - 1.0).abs() < 0.05, "{normal}: count/n {count}");
        }
        assert!(
            (mean - truth).abs() < 4.0 * se + 2e-3 * truth + 1e-9,
            "{normal}: {mean} ± {se} vs {truth}"
        );
    }
    println!("worst count/n off by {worst_count:.4}");
}

/// The warps draw `n / P(H)` points on the sphere (at most
/// `MAX_OVERSAMPLING` = 64 n) and keep those above, so the expected count
/// is n wherever a 64th or more of the sun is above.
#[test]
fn jitter_and_sobol_keep_n_and_their_estimate_when_the_horizon_cuts_a_sun() {
    let points = sun_points(400);
    let sun = light_above(DVec3::Y, &points) + light_above(-DVec3::Y, &points);
    let mut normals = cutting_normals();
    // session 36's reproducer: a quarter of the sun above, P(H) was 0.
    normals.push(Vec3::new(-0.36341152, 0.7495047, -0.5533307));
    for sampler in ["jitter", "sobol"] {
        for &normal in &normals {
            let truth = light_above(normal.as_dvec3(), &points);
            let (count, mean, se) = run(sampler, normal, 16, 200);
            println!(
                "{sampler} {normal}: share above {:.4}, count/n {count:.4}, \
                 estimate {mean:.5} ± {se:.5}, truth {truth:.5}",
                truth / sun
            );
            if truth > sun / 48.0 {
                assert!(
                    (count - 1.0).abs() < 0.05,
                    "{sampler} {normal}: count/n {count}"
                );
            }
            assert!(
                (mean - truth).abs() < 4.0 * se + 2e-3 * truth + 1e-9,
                "{sampler} {normal}: {mean} ± {se} vs {truth}"
            );
        }
    }
}
