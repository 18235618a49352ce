//! The polyomino sampler's pdf on the shipped probes: it integrates to 1
//! over the sphere and over the hemisphere of any normal, which is what the
//! energy above a horizon ([`polyomino::sampler::polyomino::hemisphere`])
//! normalises it by; checked by brute force over the map's cells. Also the
//! warp baselines' hemisphere probability `P(H)` on coarse probes whose
//! pixel rows straddle the horizon, against a brute-force count.

use glam::{DVec3, Vec3};
use polyomino::probe::{Probe, ProbeOptions, world_to_healpix};
use polyomino::sampler::build::build;
use polyomino::sampler::jitter::JitterSampler;
use polyomino::sampler::polyomino::Placement;
use polyomino::sampler::polyomino::PolyominoSampler;
use polyomino::sampler::polyomino::hemisphere::descent::centre_weight;
use polyomino::sampler::{EnvSampler, Hemisphere};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;
use std::sync::Arc;

mod common;
use common::*;

/// Σ pdf·Ω over the cells of `depth`, optionally above a horizon. A cell
/// whose centre lies on the horizon (a whole ring of them for the ±Y
/// normals, on the equator) is half above it: it counts half, with the pdf
/// just above its centre (the pdf on the horizon itself is 0).
fn pdf_integral(s: &PolyominoSampler, depth: u8, h: Option<Hemisphere>) -> f64 {
    let omega = healpix::cell_solid_angle(depth);
    (0..healpix::n_cells(depth))
        .into_par_iter()
        .map(|i| {
            let c = polyomino::probe::healpix_to_world(healpix::center(depth, i).unwrap());
            match h {
                Some(h) if h.normal().dot(c).abs() < 1e-6 => {
                    let above = (c + 1e-4 * h.normal()).normalize();
                    0.5 * s.pdf(above, Some(h)) as f64 * omega
                }
                _ => s.pdf(c, h) as f64 * omega,
            }
        })
        .sum()
}

/// Normals at the hemisphere-energy table's nodes (the world axes) and
/// between them.
const TEST_NORMALS: [[f32; 3]; 6] = [
    [0.0, 1.0, 0.0],
    [0.0, -1.0, 0.0],
    [1.0, 0.0, 0.0],
    [1.0, 1.0, 1.0],
    [0.0, -1.0, 0.01],
    [0.2, 0.3, -0.9],
];

/// ∫ pdf over the sphere, and over the hemisphere of each of `TEST_NORMALS`,
/// by brute force: over the sphere at the map's depth (the pdf is constant
/// on its cells), over a hemisphere two levels finer, where the horizon
/// cuts the map's cells: at the map's own depth, counting each cut cell by
/// its centre misjudged the studio's (0, −1, 0.01) by 0.7 % (0.9905,
/// against 0.9960, 0.9970 and 0.9973 at one, two and three levels finer).
fn pdf_integrals(name: &str) -> (f64, Vec<([f32; 3], f64)>) {
    let probe = load(name);
    let (s, _) = sampler(&probe, Placement::Density);
    let depth = s.tables().depth();
    let whole = pdf_integral(&s, depth, None);
    println!("{name}: ∫ pdf over the sphere = {whole:.6}");
    let halves = TEST_NORMALS
        .iter()
        .map(|&normal| {
            let h = Hemisphere::new(Vec3::from(normal)).unwrap();
            let half = pdf_integral(&s, depth + 2, Some(h));
            println!("{name}: ∫ pdf over the hemisphere of {normal:?} = {half:.4}");
            (normal, half)
        })
        .collect();
    (whole, halves)
}

#[test]
fn pdf_integrates_to_one_over_sphere_and_hemisphere() {
    // (0, −1, 0.01) on the studio probe, 0.57° from the grid's node
    // (0, −1, 0), integrated to 0.975 when the whole map was interpolated
    // on the grid of normals: a softbox on its horizon.
    for name in SHIPPED_PROBES {
        let (whole, halves) = pdf_integrals(name);
        assert!((whole - 1.0).abs() < 1e-4, "{name}: {whole}");
        for (normal, half) in halves {
            assert!((half - 1.0).abs() < 0.005, "{name}, {normal:?}: {half}");
        }
    }
}

/// The normaliser of a hemisphere-restricted call, as a fraction of the
/// whole map's energy, read from the pdf: at a direction both pdfs cover,
/// pdf(ω) / pdf(ω | H) = E(H) / E.
fn energy_fraction_above(s: &PolyominoSampler, normal: Vec3) -> Option<f64> {
    let h = Hemisphere::new(normal).ok()?;
    let n = normal.normalize();
    let (whole, half) = (s.pdf(n, None) as f64, s.pdf(n, Some(h)) as f64);
    (whole > 0.0 && half > 0.0).then(|| whole / half)
}

#[test]
fn hemisphere_normaliser_matches_brute_force_over_random_normals() {
    // The energy above the horizon of 256 random normals on each probe,
    // against the sum over the map's cells, each evenly lit as the
    // sampler's density is: 4 cells a level finer each, counted by their
    // centres (3.1 M at depth 9). When the whole map was interpolated on the
    // grid of normals, 14 % of the studio's normals were off by more than
    // 0.5 %, and one by 13 %.
    for name in SHIPPED_PROBES {
        let probe = load(name);
        let (s, map) = sampler(&probe, Placement::Density);
        let depth = s.tables().depth();
        let cells: Vec<(DVec3, f64)> = map
            .level(depth)
            .iter()
            .enumerate()
            .flat_map(|(i, &e)| {
                (4 * i as u64..4 * i as u64 + 4)
                    .map(move |f| (healpix::center(depth + 1, f).unwrap(), 0.25 * e))
            })
            .collect();
        let total: f64 = cells.iter().map(|c| c.1).sum();
        let mut rng = Pcg64Mcg::seed_from_u64(11);
        let normals: Vec<Vec3> = (0..256)
            .map(|_| {
                let z: f32 = rng.random_range(-1.0..1.0);
                let p: f32 = rng.random_range(0.0..std::f32::consts::TAU);
                let r = (1.0 - z * z).sqrt();
                Vec3::new(r * p.cos(), z, r * p.sin())
            })
            .collect();
        let errors: Vec<f64> = normals
            .par_iter()
            .map(|&normal| {
                let n = world_to_healpix(normal.normalize());
                let truth: f64 = cells
                    .iter()
                    .map(|&(c, e)| centre_weight(n.dot(c)) * e)
                    .sum::<f64>()
                    / total;
                let got = energy_fraction_above(&s, normal).expect("the probes are lit everywhere");
                got / truth - 1.0
            })
            .collect();
        let worst = errors.iter().fold(0.0f64, |m, e| m.max(e.abs()));
        let mean = errors.iter().map(|e| e.abs()).sum::<f64>() / errors.len() as f64;
        println!(
            "{name}: relative error of the energy above a horizon over {} normals: mean {:.4} %, worst {:.4} %",
            errors.len(),
            100.0 * mean,
            100.0 * worst
        );
        assert!(worst < 0.01, "{name}: worst {worst}");
        assert!(mean < 1e-3, "{name}: mean {mean}");
    }
}

/// A coarse probe gets a shallow map (depth 0 or 1 for a 6×3 one), and the
/// hemisphere pdf must still integrate to 1 (a user review measured 0.874
/// at depth 0 and 0.964 at depth 1 for normals off the table's nodes).
/// Brute force at depth 6 at least, where the horizon cuts cells finely.
#[test]
fn hemisphere_pdf_integrates_to_one_on_coarse_probes() {
    for (w, h) in [(6usize, 3usize), (16, 8), (64, 32)] {
        let rgb = (0..w * h)
            .map(|k| {
                let l = 1.0 + 3.0 * (k % w) as f32 + 7.0 * (k / w) as f32;
                [l, 0.5 * l, 0.25 * l]
            })
            .collect();
        let probe = std::sync::Arc::new(
            polyomino::probe::Probe::from_pixels(w, h, rgb, Default::default()).unwrap(),
        );
        let (s, _) = sampler(&probe, Placement::Density);
        let depth = s.tables().depth();
        for normal in TEST_NORMALS.iter().chain(&[[0.3, -0.2, 0.93]]) {
            let hemisphere = Hemisphere::new(Vec3::from(*normal)).unwrap();
            let half = pdf_integral(&s, (depth + 2).max(6), Some(hemisphere));
            assert!(
                (half - 1.0).abs() < 0.005,
                "{w}×{h} (map depth {depth}), {normal:?}: {half}"
            );
        }
    }
}

/// A real probe's map built coarser than the hemisphere grid's depth 7 (as
/// the library allows): the hemisphere pdf integrates to 1 within 0.2 %.
/// The grid's nodes were taken at the map's own depth, and read 0.9506 to
/// 1.1539 at depths 0 to 2, 0.9901 at 3 and 1.0031 at 4 (session 38's
/// review; the map's cells are now spread evenly over depth 7's).
#[test]
fn hemisphere_pdf_integrates_to_one_on_maps_coarser_than_the_grid() {
    use polyomino::importance::ImportanceMap;
    use polyomino::sampler::polyomino::PolyominoOptions;
    let probe = load("courtyard-512.hdr");
    for depth in 0..=4u8 {
        let map = ImportanceMap::build_at_depth(&probe, depth);
        let s = PolyominoSampler::new(probe.clone(), &map, PolyominoOptions::new());
        for normal in [[0.2f32, 0.3, -0.9], [1.0, 1.0, 1.0], [0.0, -1.0, 0.01]] {
            let hemisphere = Hemisphere::new(Vec3::from(normal)).unwrap();
            let half = pdf_integral(&s, 9, Some(hemisphere));
            assert!(
                (half - 1.0).abs() < 2e-3,
                "map depth {depth}, {normal:?}: {half}"
            );
        }
    }
}

/// With constant radiance every warp-based sampler's density is uniform in
/// `(u, v)`, so each pole's hemisphere has probability exactly ½: the
/// restricted pdf is twice the sphere's, and sampling serves about `n`.
#[test]
fn warp_hemisphere_probability_of_rows_on_the_horizon() {
    for (w, h) in [(1, 1), (2, 1), (4, 3), (8, 5)] {
        let probe = Arc::new(Probe::constant(w, h, Vec3::ONE).unwrap());
        for name in ["jitter", "sobol"] {
            let s = build(name, probe.clone()).unwrap();
            for normal in [Vec3::Y, Vec3::NEG_Y] {
                let hemi = Hemisphere::new(normal).unwrap();
                let d = Vec3::new(0.3, 0.5, 0.2).normalize() * normal.y.signum();
                let (full, restricted) = (s.pdf(d, None), s.pdf(d, Some(hemi)));
                assert!(
                    (restricted / full - 2.0).abs() < 1e-6,
                    "{name} {w}×{h} {normal}: pdf {restricted} vs {full} on the sphere"
                );
                let mut rng = Pcg64Mcg::seed_from_u64(23);
                let mut out = Vec::new();
                s.sample(4096, Some(hemi), &mut rng, &mut out).unwrap();
                assert!(
                    out.len().abs_diff(4096) < 200,
                    "{name} {w}×{h} {normal}: {} samples",
                    out.len()
                );
                // Σ w estimates the hemisphere's solid angle, 2π.
                let omega: f64 = out.iter().map(|x| x.weight as f64).sum();
                assert!(
                    (omega - std::f64::consts::TAU).abs() < 0.1,
                    "{name}: {omega}"
                );
            }
        }
    }
}

/// `P(H)` of the lat-long warp against a brute-force count over each pixel
/// (the warp's density is uniform in `(u, v)` inside a pixel), on coarse
/// rotated probes whose rows are tall, for tilted and vertical normals.
#[test]
fn warp_hemisphere_probability_matches_brute_force_on_coarse_probes() {
    for (w, h) in [(3usize, 1usize), (4, 3), (8, 5)] {
        let px: Vec<[f32; 3]> = (0..w * h)
            .map(|k| [((k * 7919) % 13) as f32 + 0.5; 3])
            .collect();
        let options = ProbeOptions::new().rotation_degrees(17.0);
        let probe = Arc::new(Probe::from_pixels(w, h, px, options).unwrap());
        let s = JitterSampler::new(probe.clone());
        // The warp's pixel weights: luminance × sin θ at the row's centre.
        let weight = |i: usize, j: usize| {
            let sin = (std::f64::consts::PI * (j as f64 + 0.5) / h as f64).sin();
            probe.pixel_luminance(i, j) as f64 * sin
        };
        let total: f64 = (0..h)
            .flat_map(|j| (0..w).map(move |i| (i, j)))
            .map(|(i, j)| weight(i, j))
            .sum();
        let normals = [
            Vec3::new(0.3, 0.8, 0.2),
            Vec3::new(0.9, 0.1, 0.0),
            Vec3::new(0.01, 1.0, 0.0),
            Vec3::new(0.2, -1.0, 0.3),
            Vec3::Y,
        ];
        for n in normals {
            let hemi = Hemisphere::new(n).unwrap();
            let k = 300;
            let mut brute = 0.0;
            for j in 0..h {
                for i in 0..w {
                    let mut above = 0;
                    for a in 0..k {
                        for b in 0..k {
                            let u = (i as f32 + (a as f32 + 0.5) / k as f32) / w as f32;
                            let v = (j as f32 + (b as f32 + 0.5) / k as f32) / h as f32;
                            above += hemi.contains(probe.uv_to_direction(u, v)) as usize;
                        }
                    }
                    brute += weight(i, j) / total * above as f64 / (k * k) as f64;
                }
            }
            let d = hemi.normal();
            let p_h = s.pdf(d, None) as f64 / s.pdf(d, Some(hemi)) as f64;
            assert!(
                (p_h - brute).abs() < 3e-3,
                "{w}×{h} {n}: P(H) {p_h} vs {brute}"
            );
        }
    }
}
