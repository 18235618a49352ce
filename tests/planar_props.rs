//! Property tests of the planar sampler (`PlanarSampler`, ADAPTIVESAMP over
//! the unit square) on random importance images: every point lies in
//! `[0, 1)²`; under density placement none lies in a pixel of zero
//! importance; systematic acceptance returns exactly `n` points, the
//! thresholds about `n`; and the same seed gives the same points.
//!
//! The images have power-of-two sides, so that the sampler's cells (a
//! square grid of side 2^⌈log₂ max(width, height)⌉) nest inside the
//! pixels: a cell then never straddles a lit pixel and a black one, and
//! density placement, uniform inside a cell, can keep out of every black
//! pixel.

use glam::DVec2;
use polyomino::sampler::polyomino::{Acceptance, Placement, PlanarSampler, PolyominoOptions};
use proptest::prelude::*;
use rand::SeedableRng;

/// The pixel (column, row from the top) that holds `p`, with y up.
fn pixel_of(p: DVec2, width: usize, height: usize) -> (usize, usize) {
    let column = ((p.x * width as f64) as usize).min(width - 1);
    let row_from_bottom = ((p.y * height as f64) as usize).min(height - 1);
    (column, height - 1 - row_from_bottom)
}

/// An image of `2^wk × 2^hk` pixels from `values`, where about `dark` of
/// every 4 pixels are black (and at least one is lit).
fn image(wk: u32, hk: u32, values: &[f32], dark: u8) -> (Vec<f32>, usize, usize) {
    let (width, height) = (1usize << wk, 1usize << hk);
    let mut pixels: Vec<f32> = (0..width * height)
        .map(|k| {
            let v = values[k % values.len()];
            // A cheap hash of the index decides which pixels are black.
            let h = (k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 62;
            if (h as u8) < dark { 0.0 } else { v }
        })
        .collect();
    if pixels.iter().all(|&v| v == 0.0) {
        pixels[0] = 1.0;
    }
    (pixels, width, height)
}

fn placement(k: u8) -> Placement {
    match k {
        0 => Placement::Density,
        1 => Placement::Tabulated,
        2 => Placement::TabulatedUniform,
        _ => Placement::Hybrid,
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn planar_points_keep_to_the_square_the_lit_pixels_and_the_count(
        wk in 0u32..6,
        hk in 0u32..6,
        values in prop::collection::vec(1e-3f32..1e3, 1..16),
        dark in 0u8..4,
        which in 0u8..4,
        systematic in any::<bool>(),
        n in 0usize..3000,
        seed in any::<u64>(),
    ) {
        let (pixels, width, height) = image(wk, hk, &values, dark);
        let acceptance = if systematic { Acceptance::Systematic } else { Acceptance::Threshold };
        let placement = placement(which);
        let options = PolyominoOptions::new().placement(placement).acceptance(acceptance);
        let sampler = PlanarSampler::new(&pixels, width, height, options).unwrap();
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
        let mut points = Vec::new();
        sampler.sample(n, &mut rng, &mut points).unwrap();
        if systematic {
            prop_assert_eq!(points.len(), n, "systematic acceptance returns exactly n");
        } else {
            prop_assert!(points.len() <= 2 * n + 8, "{} points for n = {n}", points.len());
        }
        for p in &points {
            prop_assert!((0.0..1.0).contains(&p.x) && (0.0..1.0).contains(&p.y), "{p:?}");
            if placement == Placement::Density {
                let (c, r) = pixel_of(*p, width, height);
                prop_assert!(
                    pixels[r * width + c] > 0.0,
                    "{p:?} in black pixel ({c}, {r}) of {width}×{height}"
                );
            }
        }
        // The same seed, the same points.
        let mut again = Vec::new();
        sampler
            .sample(n, &mut rand_pcg::Pcg64Mcg::seed_from_u64(seed), &mut again)
            .unwrap();
        prop_assert_eq!(points, again);
    }
}
