//! The paper's Figure 6a–c on the unit square, with the planar sampler: an
//! importance ramp that spans exactly one octave (density ∝ 4^x, so level-3
//! pentominoes go from an expected count of ¼ at the left edge to 1 at the
//! right), sampled by the polyomino sampler with
//! (b) the uniform table positions and the void-and-cluster ranks, before the
//! per-sub-octave relaxation, and (c) the positions relaxed across the
//! octave, read in each piece's family context. A random-inside-the-pentomino panel is drawn for
//! comparison. Writes `docs/ramp-octave.png` (panels left to right: the ramp,
//! density placement, before, after).
//!
//! `cargo run --release --example importance_ramp`

use image::{Rgb, RgbImage};
use polyomino::sampler::polyomino::{Acceptance, Placement, PlanarSampler, PolyominoOptions};
use rand::SeedableRng;

const PANEL: u32 = 420;
const GAP: u32 = 12;

fn main() -> anyhow::Result<()> {
    // The importance 4^x over the unit square, one value per column (the
    // planar sampler integrates the image exactly over its cells).
    let columns = 512usize;
    let ramp: Vec<f32> = (0..columns)
        .map(|i| 4f32.powf((i as f32 + 0.5) / columns as f32))
        .collect();
    // Energy ∫₀¹ 4^x dx = 3/ln 4; a level-3 piece (5/6400 of the square)
    // at x = 0 gets v = n · (5/6400) / (3/ln 4) = ¼ for this n.
    let n = (0.25 * 6400.0 / 5.0 * 3.0 / 4f64.ln()).round() as usize;
    let mut panels = vec![ramp_panel()];
    for placement in [
        Placement::Density,
        Placement::TabulatedUniform,
        Placement::Tabulated,
    ] {
        let sampler = PlanarSampler::new(
            &ramp,
            columns,
            1,
            PolyominoOptions::new()
                .placement(placement)
                .acceptance(Acceptance::Threshold),
        )?;
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(7);
        let mut points = Vec::new();
        sampler.sample(n, &mut rng, &mut points)?;
        println!("{placement:?}: {} points (n = {n})", points.len());
        panels.push(dots(&points));
    }
    let width = panels.len() as u32 * PANEL + (panels.len() as u32 - 1) * GAP;
    let mut out = RgbImage::from_pixel(width, PANEL, Rgb([255, 255, 255]));
    for (k, p) in panels.iter().enumerate() {
        image::imageops::replace(&mut out, p, i64::from(k as u32 * (PANEL + GAP)), 0);
    }
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/ramp-octave.png");
    polyomino::render::film::write_atomically::<anyhow::Error>(&path, |tmp| {
        out.save_with_format(tmp, image::ImageFormat::Png)?;
        Ok(())
    })?;
    println!("wrote {}", path.display());
    Ok(())
}

/// The ramp itself, grey 4^x normalised to the octave.
fn ramp_panel() -> RgbImage {
    RgbImage::from_fn(PANEL, PANEL, |x, _| {
        let t = (x as f32 + 0.5) / PANEL as f32;
        let g = (255.0 * (1.0 - (4f32.powf(t) - 1.0) / 3.0)) as u8;
        Rgb([g, g, g])
    })
}

/// Face points as dots, +y up.
fn dots(points: &[glam::DVec2]) -> RgbImage {
    let mut img = RgbImage::from_pixel(PANEL, PANEL, Rgb([255, 255, 255]));
    let r = 1.6f64;
    for p in points {
        let (cx, cy) = (p.x * f64::from(PANEL), (1.0 - p.y) * f64::from(PANEL));
        for dy in -2i64..=2 {
            for dx in -2i64..=2 {
                let (x, y) = (cx.floor() as i64 + dx, cy.floor() as i64 + dy);
                let (ex, ey) = (x as f64 + 0.5 - cx, y as f64 + 0.5 - cy);
                if ex * ex + ey * ey <= r * r
                    && (0..i64::from(PANEL)).contains(&x)
                    && (0..i64::from(PANEL)).contains(&y)
                {
                    img.put_pixel(x as u32, y as u32, Rgb([0, 0, 0]));
                }
            }
        }
    }
    img
}
