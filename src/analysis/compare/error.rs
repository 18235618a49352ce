//! Image error against a reference: RMSE and relMSE over every pixel and
//! channel, accumulated in f64, less the reference's own noise (estimated
//! from its two independent halves), which would otherwise be counted in
//! every error and pull the ratios between samplers towards 1 at high spp. relMSE is the rendering literature's
//! relative mean squared error `mean((x − r)² / (r² + ε))` with
//! [`RELMSE_EPSILON`] `= 1e-2`, so dark pixels do not dominate.

use super::CompareError;
use crate::render::Image;

/// The ε of relMSE's denominator `r² + ε`.
pub const RELMSE_EPSILON: f64 = 1e-2;

/// RMSE and relMSE of one image against a reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImageError {
    /// `sqrt(mean((x − r)²))` over pixels and the three channels.
    pub rmse: f64,
    /// `mean((x − r)² / (r² + ε))` over pixels and the three channels.
    pub relmse: f64,
}

/// The reference's own expected squared error (its variance, estimated
/// from two independent halves), in the two measures: what the raw error
/// of an image against it holds on top of the image's own error.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ReferenceNoise {
    /// `mean(Var r)` over pixels and channels: the reference's MSE.
    pub mse: f64,
    /// `mean(Var r / (r² + ε))`: its share of relMSE.
    pub relmse: f64,
}

impl ReferenceNoise {
    /// The noise of the mean of two independent renders `a` (of `spp_a`
    /// samples per pixel) and `b` (`spp_b`): per pixel and channel,
    /// `Var(mean) = (a − b)² · spp_a·spp_b / (spp_a + spp_b)²`, unbiased
    /// (for equal halves, a quarter of `(a − b)²`). The relMSE share uses
    /// the mean `r` as the error does.
    pub fn from_halves(a: &Image, spp_a: u32, b: &Image, spp_b: u32) -> Self {
        let (ca, cb) = (f64::from(spp_a), f64::from(spp_b));
        let factor = ca * cb / ((ca + cb) * (ca + cb));
        let (mut mse, mut relmse) = (0.0f64, 0.0f64);
        for (pa, pb) in a.pixels.iter().zip(&b.pixels) {
            for (xa, xb) in pa.to_array().into_iter().zip(pb.to_array()) {
                let (xa, xb) = (f64::from(xa), f64::from(xb));
                let var = (xa - xb) * (xa - xb) * factor;
                let r = (xa * ca + xb * cb) / (ca + cb);
                mse += var;
                relmse += var / (r * r + RELMSE_EPSILON);
            }
        }
        let n = (a.pixels.len() * 3).max(1) as f64;
        Self {
            mse: mse / n,
            relmse: relmse / n,
        }
    }
}

/// The error of `image` against `reference` (same size required), less
/// the reference's own `noise` (clamped at 0): what it would read against
/// the noise-free image. Non-finite pixels make the result non-finite,
/// which the caller reports rather than hides.
pub fn image_error(
    image: &Image,
    reference: &Image,
    noise: ReferenceNoise,
) -> Result<ImageError, CompareError> {
    if (image.width, image.height) != (reference.width, reference.height)
        || image.pixels.len() != reference.pixels.len()
    {
        return Err(CompareError::SizeMismatch {
            image: (image.width, image.height),
            reference: (reference.width, reference.height),
        });
    }
    if image.pixels.is_empty() {
        return Err(CompareError::EmptyImage);
    }
    let (mut squared, mut relative) = (0.0f64, 0.0f64);
    for (x, r) in image.pixels.iter().zip(&reference.pixels) {
        for (xc, rc) in x.to_array().into_iter().zip(r.to_array()) {
            let (xc, rc) = (f64::from(xc), f64::from(rc));
            let d2 = (xc - rc) * (xc - rc);
            squared += d2;
            relative += d2 / (rc * rc + RELMSE_EPSILON);
        }
    }
    let n = (image.pixels.len() * 3) as f64;
    // `max` keeps a NaN (NaN.max(0) is 0), so the NaN is tested first.
    let less = |raw: f64, floor: f64| {
        if raw.is_nan() {
            raw
        } else {
            (raw - floor).max(0.0)
        }
    };
    Ok(ImageError {
        rmse: less(squared / n, noise.mse).sqrt(),
        relmse: less(relative / n, noise.relmse),
    })
}

/// Per-pixel relative squared error `Σ_c (x − r)² / (r² + ε)` (summed over
/// channels), the map the crop chooser maximises.
pub fn relative_error_map(image: &Image, reference: &Image) -> Result<Vec<f64>, CompareError> {
    if (image.width, image.height) != (reference.width, reference.height) {
        return Err(CompareError::SizeMismatch {
            image: (image.width, image.height),
            reference: (reference.width, reference.height),
        });
    }
    Ok(image
        .pixels
        .iter()
        .zip(&reference.pixels)
        .map(|(x, r)| {
            x.to_array()
                .into_iter()
                .zip(r.to_array())
                .map(|(xc, rc)| {
                    let d = f64::from(xc) - f64::from(rc);
                    let v = d * d / (f64::from(rc) * f64::from(rc) + RELMSE_EPSILON);
                    if v.is_finite() { v } else { 0.0 }
                })
                .sum()
        })
        .collect())
}

/// Mean and sample standard deviation (n − 1 in the denominator; 0 for a
/// single value) of `values`.
pub fn mean_and_sigma(values: &[f64]) -> (f64, f64) {
    if values.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    if values.len() < 2 {
        return (mean, 0.0);
    }
    let var = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;
    use rand::{RngExt, SeedableRng};

    const NONE: ReferenceNoise = ReferenceNoise {
        mse: 0.0,
        relmse: 0.0,
    };

    fn filled(w: u32, h: u32, v: Vec3) -> Image {
        Image {
            width: w,
            height: h,
            pixels: vec![v; (w * h) as usize],
        }
    }

    #[test]
    fn constant_offset_gives_that_rmse() {
        let reference = filled(4, 3, Vec3::ONE);
        let image = filled(4, 3, Vec3::splat(1.1));
        let e = image_error(&image, &reference, NONE).unwrap();
        assert!((e.rmse - 0.1).abs() < 1e-6, "{e:?}");
        // 0.01 / (1 + 0.01) per channel.
        assert!((e.relmse - 0.01 / 1.01).abs() < 1e-7, "{e:?}");
    }

    #[test]
    fn identical_images_have_zero_error() {
        let reference = filled(2, 2, Vec3::new(0.3, 2.0, 0.0));
        let e = image_error(&reference, &reference, NONE).unwrap();
        assert_eq!(e.rmse, 0.0);
        assert_eq!(e.relmse, 0.0);
    }

    #[test]
    fn one_wrong_channel_of_two_pixels() {
        // Reference black; one channel of one pixel off by 3: squared error
        // 9 over 6 values → rmse √1.5, relmse 9 / ε / 6 = 150.
        let reference = filled(2, 1, Vec3::ZERO);
        let mut image = reference.clone();
        image.pixels[1] = Vec3::new(0.0, 3.0, 0.0);
        let e = image_error(&image, &reference, NONE).unwrap();
        assert!((e.rmse - 1.5f64.sqrt()).abs() < 1e-12, "{e:?}");
        assert!((e.relmse - 150.0).abs() < 1e-9, "{e:?}");
        let map = relative_error_map(&image, &reference).unwrap();
        assert_eq!(map[0], 0.0);
        assert!((map[1] - 900.0).abs() < 1e-9);
    }

    #[test]
    fn relmse_weights_dark_pixels_by_epsilon() {
        // Reference 10: error 1 gives 1/(100 + 0.01) per channel, far less
        // than the same error on a black reference (1/0.01).
        let bright = image_error(
            &filled(1, 1, Vec3::splat(11.0)),
            &filled(1, 1, Vec3::splat(10.0)),
            NONE,
        )
        .unwrap();
        assert!((bright.relmse - 1.0 / 100.01).abs() < 1e-12);
        assert!((bright.rmse - 1.0).abs() < 1e-12);
        let dark = image_error(&filled(1, 1, Vec3::ONE), &filled(1, 1, Vec3::ZERO), NONE).unwrap();
        assert!((dark.relmse - 100.0).abs() < 1e-9);
    }

    #[test]
    fn mismatched_sizes_and_non_finite_pixels_are_reported() {
        let err =
            image_error(&filled(2, 2, Vec3::ONE), &filled(2, 3, Vec3::ONE), NONE).unwrap_err();
        assert!(err.to_string().contains("2x3"), "{err}");
        let mut image = filled(2, 2, Vec3::ONE);
        image.pixels[0].x = f32::NAN;
        let e = image_error(&image, &filled(2, 2, Vec3::ONE), NONE).unwrap();
        assert!(e.rmse.is_nan());
    }

    /// The correction makes the error read as against the noise-free image:
    /// a reference of two independent noisy halves (σ² per half-pixel),
    /// an image with its own noise; the corrected MSE is the image's own
    /// variance, the raw one that plus the reference's.
    #[test]
    fn the_reference_noise_is_estimated_from_its_halves_and_taken_out() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        let (w, h) = (200, 200);
        let truth = |i: usize| Vec3::new(0.5, 1.0 + (i % 7) as f32 * 0.1, 2.0);
        let noisy = |rng: &mut rand_pcg::Pcg64, sigma: f32| {
            let mut image = filled(w, h, Vec3::ZERO);
            for (i, p) in image.pixels.iter_mut().enumerate() {
                let mut n = || sigma * (rng.random::<f32>() - 0.5) * 12f32.sqrt();
                *p = truth(i) + Vec3::new(n(), n(), n());
            }
            image
        };
        // Halves of 64 and 32 spp: per-half σ² ∝ 1/spp.
        let (a, b) = (noisy(&mut rng, 0.08), noisy(&mut rng, 0.08 * 2f32.sqrt()));
        let noise = ReferenceNoise::from_halves(&a, 64, &b, 32);
        // The mean's variance: 0.08² · 64/96.
        let expected = 0.0064 * 64.0 / 96.0;
        assert!(
            (noise.mse / expected - 1.0).abs() < 0.03,
            "{noise:?} vs {expected}"
        );
        let mut reference = a.clone();
        for (r, q) in reference.pixels.iter_mut().zip(&b.pixels) {
            *r = (*r * 64.0 + *q * 32.0) / 96.0;
        }
        let image = noisy(&mut rng, 0.1);
        let raw = image_error(&image, &reference, NONE).unwrap();
        let corrected = image_error(&image, &reference, noise).unwrap();
        assert!(
            (raw.rmse.powi(2) / (0.01 + expected) - 1.0).abs() < 0.03,
            "{raw:?}"
        );
        assert!(
            (corrected.rmse.powi(2) / 0.01 - 1.0).abs() < 0.03,
            "{corrected:?}"
        );
        assert!(corrected.relmse < raw.relmse && corrected.relmse > 0.0);
        // An image as good as the reference cannot read below 0.
        let e = image_error(&reference, &reference, noise).unwrap();
        assert_eq!((e.rmse, e.relmse), (0.0, 0.0));
    }

    #[test]
    fn mean_and_sample_sigma() {
        let (m, s) = mean_and_sigma(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(m, 2.5);
        assert!((s - (5.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert_eq!(mean_and_sigma(&[7.0]), (7.0, 0.0));
        assert!(mean_and_sigma(&[]).0.is_nan());
    }
}
