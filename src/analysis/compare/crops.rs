//! Side-by-side crops of a comparison: the same square region of the
//! reference and of every sampler's image at one spp, tonemapped like
//! `polyomino render`'s PNG, enlarged by pixel replication and labelled.
//! The region is the one where the samplers go most wrong: the square that
//! maximises the sum over the samplers' images of the per-pixel relative
//! squared error `Σ_c (x − r)² / (r² + ε)` against the reference (found
//! with a summed-area table), so the crop shows noise where there is noise
//! to show rather than a flat patch of sky.

use super::CompareError;
use super::error::relative_error_map;
use crate::analysis::font::{PlotError, draw_label, text_size};
use crate::render::Image;
use image::{Rgb, RgbImage};

/// A square region of the film.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CropRect {
    pub x: u32,
    pub y: u32,
    pub side: u32,
}

/// The `side × side` window (clamped to the film) with the largest sum of
/// `weights` (row-major, `width × height`); ties go to the first in
/// row-major order.
pub fn largest_window(weights: &[f64], width: u32, height: u32, side: u32) -> CropRect {
    let side = side.clamp(1, width.min(height).max(1));
    let (w, h) = (width as usize, height as usize);
    // sat[(y)(w+1) + x] = sum of weights[..y][..x].
    let mut sat = vec![0.0f64; (w + 1) * (h + 1)];
    for y in 0..h {
        let mut row = 0.0;
        for x in 0..w {
            row += weights[y * w + x];
            sat[(y + 1) * (w + 1) + x + 1] = sat[y * (w + 1) + x + 1] + row;
        }
    }
    let s = side as usize;
    let mut best = (f64::NEG_INFINITY, 0usize, 0usize);
    for y in 0..=(h - s) {
        for x in 0..=(w - s) {
            let sum = sat[(y + s) * (w + 1) + x + s]
                - sat[y * (w + 1) + x + s]
                - sat[(y + s) * (w + 1) + x]
                + sat[y * (w + 1) + x];
            if sum > best.0 {
                best = (sum, x, y);
            }
        }
    }
    CropRect {
        x: best.1 as u32,
        y: best.2 as u32,
        side,
    }
}

/// The crop of largest total relative error of `images` against `reference`.
pub fn choose_crop(
    reference: &Image,
    images: &[&Image],
    side: u32,
) -> Result<CropRect, CompareError> {
    let mut total = vec![0.0f64; reference.pixels.len()];
    for image in images {
        for (t, e) in total.iter_mut().zip(relative_error_map(image, reference)?) {
            *t += e;
        }
    }
    Ok(largest_window(
        &total,
        reference.width,
        reference.height,
        side,
    ))
}

/// Label text size in pixels, and the gap around panels and labels.
const LABEL_SIZE: f64 = 18.0;
const GAP: u32 = 8;

/// The panels `(label, image)` cropped to `rect`, each enlarged to about
/// `panel` pixels, side by side with their labels centred underneath.
pub fn crops_image(
    panels: &[(&str, &Image)],
    rect: CropRect,
    exposure: f32,
    panel: u32,
) -> Result<RgbImage, PlotError> {
    let zoom = (panel / rect.side).max(1);
    let size = rect.side * zoom;
    // The layout box's height is the same for any text.
    let label_h = text_size("reference", LABEL_SIZE)?.1 + 2 * GAP;
    let n = panels.len() as u32;
    let width = n * size + (n + 1) * GAP;
    let mut out = RgbImage::from_pixel(width, size + GAP + label_h, Rgb([255, 255, 255]));
    for (i, (label, image)) in panels.iter().enumerate() {
        let srgb = image.to_srgb8(exposure);
        let x0 = GAP + i as u32 * (size + GAP);
        for cy in 0..rect.side {
            for cx in 0..rect.side {
                let (sx, sy) = (rect.x + cx, rect.y + cy);
                if sx >= image.width || sy >= image.height {
                    continue;
                }
                let k = 3 * (sy as usize * image.width as usize + sx as usize);
                let c = Rgb([srgb[k], srgb[k + 1], srgb[k + 2]]);
                for dy in 0..zoom {
                    for dx in 0..zoom {
                        out.put_pixel(x0 + cx * zoom + dx, GAP + cy * zoom + dy, c);
                    }
                }
            }
        }
        let (tw, _) = text_size(label, LABEL_SIZE)?;
        let x = i64::from(x0) + (i64::from(size) - i64::from(tw)) / 2;
        let y = i64::from(GAP + size + GAP);
        let clamp = |v: i64| v.clamp(i64::from(i32::MIN), i64::from(i32::MAX)) as i32;
        draw_label(
            &mut out,
            (clamp(x), clamp(y)),
            label,
            Rgb([0, 0, 0]),
            LABEL_SIZE,
        )?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn largest_window_finds_the_hot_spot() {
        let (w, h) = (10, 8);
        let mut weights = vec![0.1; w * h];
        weights[5 * w + 7] = 5.0;
        weights[6 * w + 8] = 5.0;
        let r = largest_window(&weights, w as u32, h as u32, 3);
        assert_eq!(r.side, 3);
        // The window must cover both hot pixels (7,5) and (8,6).
        assert!(r.x <= 7 && r.x + 3 > 8 && r.y <= 5 && r.y + 3 > 6, "{r:?}");
        // A side larger than the film is clamped.
        assert_eq!(largest_window(&weights, w as u32, h as u32, 100).side, 8);
    }

    #[test]
    fn crop_is_where_the_images_differ_from_the_reference() {
        let reference = Image {
            width: 16,
            height: 16,
            pixels: vec![Vec3::ONE; 256],
        };
        let mut noisy = reference.clone();
        noisy.pixels[12 * 16 + 2] = Vec3::splat(4.0);
        let r = choose_crop(&reference, &[&noisy, &reference], 4).unwrap();
        assert!(
            r.x <= 2 && r.x + 4 > 2 && r.y <= 12 && r.y + 4 > 12,
            "{r:?}"
        );
    }

    #[test]
    fn panels_are_laid_side_by_side_and_enlarged() {
        let mut a = Image::new(4, 4);
        a.pixels[4 + 1] = Vec3::ONE; // white at (1, 1): row 1 starts at 4
        let b = Image {
            width: 4,
            height: 4,
            pixels: vec![Vec3::ONE; 16],
        };
        let rect = CropRect {
            x: 1,
            y: 1,
            side: 2,
        };
        let out = crops_image(&[("a", &a), ("b", &b)], rect, 0.0, 20).unwrap();
        // zoom 10: panel 20 px, two panels and three gaps across.
        assert_eq!(out.width(), 2 * 20 + 3 * GAP);
        // Panel a: its top-left crop pixel is (1, 1) = white; the next is black.
        assert_eq!(out.get_pixel(GAP + 2, GAP + 2).0, [255, 255, 255]);
        assert_eq!(out.get_pixel(GAP + 12, GAP + 2).0, [0, 0, 0]);
        // Panel b is white throughout.
        assert_eq!(
            out.get_pixel(2 * GAP + 20 + 15, GAP + 15).0,
            [255, 255, 255]
        );
        // Each label is inked in the strip under its own panel.
        let label_rows = GAP + 20 + GAP..out.height();
        for x_range in [GAP..GAP + 20, 2 * GAP + 20..2 * GAP + 40] {
            let inked = x_range
                .flat_map(|x| label_rows.clone().map(move |y| (x, y)))
                .filter(|&(x, y)| out.get_pixel(x, y).0 != [255, 255, 255])
                .count();
            assert!(inked > 5, "{inked} label pixels");
        }
    }
}
