//! The anti-aliasing test of the paper's §3 (Fig. 8, after Kopf et al. 2006):
//! the zone plate `sin(x² + y²)` sampled with one sample per pixel, each
//! sample splatted into a square image with a truncated Gaussian and
//! normalised by the summed weights (a renderer's film), compared with the
//! same filter applied to the continuous function; the RMS error in dB.
//!
//! Definitions (all stated here once, used by the CLI and the tests):
//! - **Frequency scale.** For an `S × S` image with pixel coordinates
//!   `(u, v) ∈ [0, S]²` (origin at the first pixel's corner), the zone plate
//!   is `f = sin(x² + y²)` with `x = u·R/S`, `y = v·R/S` and `R = √(π S)`.
//!   The local frequency at distance `ρ` pixels from the origin is then
//!   exactly `ρ / S` cycles per pixel: Nyquist (½) is reached half-way along
//!   each edge, 1 cycle/px at the far edges, √2 cycles/px at the far corner.
//! - **Filter.** "Gaussian of 3-pixel width" is read as a Gaussian whose
//!   `±3σ` support is 3 px across: `σ = 0.5` px, truncated at `3σ = 1.5` px
//!   along each axis. The weight of a sample at offset `(dx, dy)` from a
//!   pixel centre is `g(dx)·g(dy)` with `g(d) = exp(−d²/2σ²)` for `|d| ≤ 3σ`,
//!   else 0. Why this reading: it puts the error at the paper's level
//!   (about −8 to −9 dB), whereas FWHM = 3 px (`σ ≈ 1.274`, available through
//!   [`GaussianFilter::from_fwhm`]) averages the aliasing noise over ~6×
//!   more samples and gives about −16 to −17 dB.
//! - **Reference.** The same weighted average applied to the continuous
//!   function, computed with `k × k` midpoint sub-samples per pixel (default
//!   16 × 16) through exactly the same separable weights.
//! - **Error.** `20·log10(RMS)` over all pixels, the signal being in
//!   `[−1, 1]`; a pixel no sample reaches reconstructs to 0.

use super::AnalysisError;
use super::Point2;
use super::sobol2d::OwenSobol2d;
use super::sources::{PointSetSource, StratifiedJitter, WhiteNoise, realisation_seed};
use rayon::prelude::*;

/// The paper's Fig. 8 filter width in pixels, read as the `±3σ` support.
pub const PAPER_FILTER_WIDTH: f64 = 3.0;

/// Default midpoint sub-samples per pixel side for the reference.
pub const DEFAULT_SUPERSAMPLING: usize = 16;

/// The zone plate `sin(x² + y²)` over an `S × S` image, at the frequency
/// scale of the module documentation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ZonePlate {
    size: usize,
    /// `(R / S)²`: `x² + y² = (u² + v²)·scale²`.
    scale_squared: f64,
}

impl ZonePlate {
    /// The zone plate for an image `size` pixels wide.
    pub fn new(size: usize) -> Result<Self, AnalysisError> {
        check_size(size)?;
        let s = size as f64;
        // R = √(π S) ⇒ (R/S)² = π / S.
        Ok(Self {
            size,
            scale_squared: std::f64::consts::PI / s,
        })
    }

    /// The image width in pixels.
    pub fn size(&self) -> usize {
        self.size
    }

    /// `R`, the extent of the function's domain `[0, R]²`.
    pub fn extent(&self) -> f64 {
        (self.scale_squared).sqrt() * self.size as f64
    }

    /// The value at pixel coordinates `(u, v)`.
    #[inline]
    pub fn value(&self, u: f64, v: f64) -> f64 {
        ((u * u + v * v) * self.scale_squared).sin()
    }
}

/// A separable Gaussian truncated at `3σ` along each axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaussianFilter {
    sigma: f64,
    radius: f64,
    inv_two_sigma_squared: f64,
}

/// The widest filter [`GaussianFilter::from_sigma`] takes, in pixels: its
/// ±3σ support is then 384 px across, wider than any zone plate needs (and
/// much wider ones lose their weights to underflow, which printed NaN).
pub const MAX_SIGMA: f64 = 64.0;

/// A Gaussian's full width at half maximum over its standard deviation,
/// 2√(2 ln 2).
fn fwhm_per_sigma() -> f64 {
    2.0 * (2.0 * std::f64::consts::LN_2).sqrt()
}

impl GaussianFilter {
    /// The filter with full width at half maximum `fwhm` pixels.
    pub fn from_fwhm(fwhm: f64) -> Result<Self, AnalysisError> {
        if !(fwhm.is_finite() && fwhm > 0.0) {
            return Err(AnalysisError::InvalidParameter {
                name: "fwhm",
                value: fwhm.to_string(),
                reason: "the filter width must be a positive finite number of pixels",
            });
        }
        if fwhm / fwhm_per_sigma() > MAX_SIGMA {
            return Err(AnalysisError::InvalidParameter {
                name: "fwhm",
                value: fwhm.to_string(),
                reason: "the filter is wider than the largest, σ = 64 pixels (FWHM 150.7)",
            });
        }
        Ok(Self::with_fwhm(fwhm))
    }

    /// The filter of a checked width (`from_sigma` checks σ itself: its
    /// round trip through the FWHM may land an ulp past [`MAX_SIGMA`]).
    fn with_fwhm(fwhm: f64) -> Self {
        let sigma = fwhm / fwhm_per_sigma();
        Self {
            sigma,
            radius: 3.0 * sigma,
            inv_two_sigma_squared: 1.0 / (2.0 * sigma * sigma),
        }
    }

    /// The filter with standard deviation `sigma` pixels (still cut at `3σ`).
    /// `sigma = 0.5` is the other reading of "3 pixels wide": a support
    /// `±3σ` that is 3 px across.
    pub fn from_sigma(sigma: f64) -> Result<Self, AnalysisError> {
        if !(sigma.is_finite() && sigma > 0.0 && sigma <= MAX_SIGMA) {
            return Err(AnalysisError::InvalidParameter {
                name: "sigma",
                value: sigma.to_string(),
                reason: "the filter's standard deviation must lie in (0, 64] pixels",
            });
        }
        Ok(Self::with_fwhm(sigma * fwhm_per_sigma()))
    }

    /// The paper's filter: a `±3σ` support [`PAPER_FILTER_WIDTH`] px across.
    pub fn paper() -> Self {
        Self::from_sigma(PAPER_FILTER_WIDTH / 6.0).expect("0.5 px is a valid σ")
    }

    /// The standard deviation in pixels.
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// The truncation radius (`3σ`) in pixels.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// The 1-D weight at offset `d` pixels.
    #[inline]
    pub fn weight(&self, d: f64) -> f64 {
        if d.abs() <= self.radius {
            (-d * d * self.inv_two_sigma_squared).exp()
        } else {
            0.0
        }
    }

    /// The pixel indices in `0..size` whose centres `i + ½` lie within the
    /// radius of coordinate `c`.
    #[inline]
    fn pixel_span(&self, c: f64, size: usize) -> std::ops::Range<usize> {
        let lo = (c - self.radius - 0.5).ceil().max(0.0) as usize;
        let hi = ((c + self.radius - 0.5).floor() + 1.0).clamp(0.0, size as f64) as usize;
        lo.min(hi)..hi
    }
}

/// A square grey image, row-major, row 0 at `v ∈ [0, 1)`.
#[derive(Clone, Debug, PartialEq)]
pub struct GreyImage {
    /// Width and height in pixels.
    pub size: usize,
    /// `size²` values, row-major.
    pub data: Vec<f64>,
}

impl GreyImage {
    /// The value of pixel `(column, row)`.
    pub fn get(&self, column: usize, row: usize) -> f64 {
        self.data[row * self.size + column]
    }

    /// An 8-bit picture mapping `[−1, 1]` to `[0, 255]` (clamped).
    pub fn to_png_image(&self) -> image::GrayImage {
        let side = self.size as u32;
        image::GrayImage::from_fn(side, side, |x, y| {
            let v = self.get(x as usize, y as usize);
            image::Luma([((v.clamp(-1.0, 1.0) + 1.0) * 127.5).round() as u8])
        })
    }
}

/// The RMS difference of two images of the same size, in dB:
/// `20·log10(√(mean (a − b)²))`.
pub fn rms_error_db(a: &GreyImage, b: &GreyImage) -> Result<f64, AnalysisError> {
    if a.size != b.size {
        return Err(AnalysisError::InvalidParameter {
            name: "size",
            value: format!("{} vs {}", a.size, b.size),
            reason: "the images compared must have the same size",
        });
    }
    let squared: f64 = a
        .data
        .iter()
        .zip(&b.data)
        .map(|(x, y)| (x - y) * (x - y))
        .sum();
    let rms = (squared / a.data.len() as f64).sqrt();
    Ok(20.0 * rms.log10())
}

/// The most values the reference's row pass holds (`size² · supersampling`,
/// 8 bytes each): 2 GiB. At the default supersampling of 16 that is a
/// 4096-pixel image; at 1, the largest, 16384.
pub const MAX_REFERENCE_VALUES: usize = 1 << 28;

fn check_size(size: usize) -> Result<(), AnalysisError> {
    if !(1..=1 << 14).contains(&size) {
        return Err(AnalysisError::InvalidParameter {
            name: "size",
            value: size.to_string(),
            reason: "the image must be between 1 and 16384 pixels wide",
        });
    }
    Ok(())
}

/// Splats `f` at each sample (pixel coordinates in `[0, S]²`) into an
/// `S × S` image with `filter`, normalising by the summed weights.
///
/// Parallel over output rows: samples are bucketed by row first, so each row
/// gathers from the few buckets its filter reaches.
pub fn reconstruct<F>(
    size: usize,
    filter: &GaussianFilter,
    samples: &[Point2],
    f: F,
) -> Result<GreyImage, AnalysisError>
where
    F: Fn(f64, f64) -> f64 + Sync,
{
    check_size(size)?;
    let s = size as f64;
    let mut buckets: Vec<Vec<(f64, f64, f64)>> = vec![Vec::new(); size];
    for (index, p) in samples.iter().enumerate() {
        if !((0.0..=s).contains(&p[0]) && (0.0..=s).contains(&p[1])) {
            return Err(AnalysisError::PointOutsideUnitSquare {
                index,
                x: p[0] / s,
                y: p[1] / s,
            });
        }
        let row = (p[1] as usize).min(size - 1);
        buckets[row].push((p[0], p[1], f(p[0], p[1])));
    }
    let reach = filter.radius().ceil() as usize + 1;
    let mut data = vec![0.0; size * size];
    data.par_chunks_mut(size)
        .enumerate()
        .for_each(|(row, out)| {
            let cy = row as f64 + 0.5;
            let mut weights = vec![0.0; size];
            let first = row.saturating_sub(reach);
            let last = (row + reach).min(size - 1);
            for bucket in &buckets[first..=last] {
                for &(x, y, value) in bucket {
                    let wy = filter.weight(y - cy);
                    if wy == 0.0 {
                        continue;
                    }
                    for column in filter.pixel_span(x, size) {
                        let w = wy * filter.weight(x - (column as f64 + 0.5));
                        out[column] += w * value;
                        weights[column] += w;
                    }
                }
            }
            for (v, w) in out.iter_mut().zip(&weights) {
                // A pixel no sample reaches stays 0, as on a renderer's film.
                if *w > 0.0 {
                    *v /= w;
                }
            }
        });
    Ok(GreyImage { size, data })
}

/// The same filter applied to the continuous `f`: `k × k` midpoint
/// sub-samples per pixel, weighted exactly as [`reconstruct`] weights samples.
/// Separable: a pass along each dense row, then along columns.
pub fn reference<F>(
    size: usize,
    filter: &GaussianFilter,
    supersampling: usize,
    f: F,
) -> Result<GreyImage, AnalysisError>
where
    F: Fn(f64, f64) -> f64 + Sync,
{
    check_size(size)?;
    if !(1..=64).contains(&supersampling) {
        return Err(AnalysisError::InvalidParameter {
            name: "supersampling",
            value: supersampling.to_string(),
            reason: "sub-samples per pixel side must be between 1 and 64",
        });
    }
    if size * size * supersampling > MAX_REFERENCE_VALUES {
        return Err(AnalysisError::InvalidParameter {
            name: "supersampling",
            value: supersampling.to_string(),
            reason: "the reference's row pass holds size² · supersampling values of 8 bytes, \
                     at most 2^28 (2 GiB): lower --size or --supersampling",
        });
    }
    let k = supersampling;
    let dense = size * k;
    let coordinate = |a: usize| (a as f64 + 0.5) / k as f64;
    // Horizontal weights of dense column `a` for pixel column `i`, shared by
    // every dense row (and, by symmetry, by the vertical pass).
    let spans: Vec<(usize, Vec<f64>)> = (0..size)
        .map(|i| {
            let c = i as f64 + 0.5;
            let lo = ((c - filter.radius()) * k as f64 - 0.5).ceil().max(0.0) as usize;
            let hi = (((c + filter.radius()) * k as f64 - 0.5).floor() as usize + 1).min(dense);
            let w = (lo..hi).map(|a| filter.weight(coordinate(a) - c)).collect();
            (lo, w)
        })
        .collect();
    let sums: Vec<f64> = spans.iter().map(|(_, w)| w.iter().sum()).collect();
    // A filter narrower than the sub-sample spacing can miss every
    // sub-sample of a pixel (σ = 0.01 at k = 2: 3σ < 1/(2k)); its weights
    // would sum to 0 and the reference be NaN.
    if sums.iter().any(|&sum| sum.is_nan() || sum <= 0.0) {
        return Err(AnalysisError::InvalidParameter {
            name: "sigma",
            value: filter.sigma().to_string(),
            reason: "the filter is narrower than the reference's sub-sample spacing, so no \
                     sub-sample falls inside it: raise --sigma or --supersampling",
        });
    }

    // Row pass: horizontal[b][i] = Σ_a w_i(a) f(u_a, v_b).
    let mut horizontal = vec![0.0; dense * size];
    horizontal
        .par_chunks_mut(size)
        .enumerate()
        .for_each(|(b, out)| {
            let v = coordinate(b);
            let row: Vec<f64> = (0..dense).map(|a| f(coordinate(a), v)).collect();
            for (o, (lo, w)) in out.iter_mut().zip(&spans) {
                *o = w.iter().zip(&row[*lo..]).map(|(w, x)| w * x).sum();
            }
        });
    // Column pass and normalisation.
    let mut data = vec![0.0; size * size];
    data.par_chunks_mut(size).enumerate().for_each(|(j, out)| {
        let (lo, w) = &spans[j];
        for (b, wb) in w.iter().enumerate() {
            let src = &horizontal[(lo + b) * size..(lo + b + 1) * size];
            for (o, x) in out.iter_mut().zip(src) {
                *o += wb * x;
            }
        }
        for (o, sx) in out.iter_mut().zip(&sums) {
            *o /= sx * sums[j];
        }
    });
    Ok(GreyImage { size, data })
}

/// The samplers compared, one sample per pixel on average.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ZonePlateSampler {
    /// One jittered sample per pixel.
    Jitter,
    /// Independent uniform samples.
    Independent,
    /// Owen-scrambled Sobol, 32-bit indices ([`OwenSobol2d`]).
    Sobol,
    /// The planar polyomino sampler at the tabulated positions.
    Polyomino,
}

impl ZonePlateSampler {
    /// All four, in table order.
    pub const ALL: [Self; 4] = [
        Self::Jitter,
        Self::Independent,
        Self::Sobol,
        Self::Polyomino,
    ];

    /// The name used in tables and file names.
    pub fn name(self) -> &'static str {
        match self {
            Self::Jitter => "jitter",
            Self::Independent => "independent",
            Self::Sobol => "sobol",
            Self::Polyomino => "polyomino",
        }
    }

    /// The paper's Fig. 8 figure, where it reports this sampler.
    pub fn paper_db(self) -> Option<f64> {
        match self {
            Self::Jitter => Some(-8.1218),
            Self::Polyomino => Some(-8.4118),
            Self::Independent | Self::Sobol => None,
        }
    }

    /// The point-set source behind this sampler.
    pub fn source(self) -> Result<Box<dyn PointSetSource>, AnalysisError> {
        Ok(match self {
            Self::Jitter => Box::new(StratifiedJitter),
            Self::Independent => Box::new(WhiteNoise),
            Self::Sobol => Box::new(OwenSobol2d),
            Self::Polyomino => Box::new(super::sources::PolyominoPlanar::new(
                crate::sampler::polyomino::Placement::Tabulated,
            )?),
        })
    }
}

/// One sampler's result over several seeds.
#[derive(Clone, Debug)]
pub struct ZonePlateResult {
    /// The sampler name.
    pub name: String,
    /// The error of each seed, dB.
    pub db: Vec<f64>,
    /// The sample count of each seed.
    pub sample_counts: Vec<usize>,
    /// The reconstruction of the first seed.
    pub first_image: GreyImage,
}

impl ZonePlateResult {
    /// The mean error, dB.
    pub fn mean_db(&self) -> f64 {
        self.db.iter().sum::<f64>() / self.db.len() as f64
    }

    /// The sample standard deviation of the error (0 for one seed), dB.
    pub fn std_db(&self) -> f64 {
        let n = self.db.len();
        if n < 2 {
            return 0.0;
        }
        let m = self.mean_db();
        (self.db.iter().map(|d| (d - m) * (d - m)).sum::<f64>() / (n - 1) as f64).sqrt()
    }
}

/// The zone-plate test for one source: `seeds` realisations of `size²`
/// points in the unit square, seed `i` from [`realisation_seed`]`(seed, i)`,
/// each scaled to pixels, reconstructed and compared with `reference`.
pub fn run_source(
    source: &dyn PointSetSource,
    reference: &GreyImage,
    filter: &GaussianFilter,
    seeds: usize,
    seed: u64,
) -> Result<ZonePlateResult, AnalysisError> {
    if seeds == 0 {
        return Err(AnalysisError::NoRealisations);
    }
    super::check_realisations(seeds)?;
    let size = reference.size;
    let plate = ZonePlate::new(size)?;
    let s = size as f64;
    let mut db = Vec::with_capacity(seeds);
    let mut sample_counts = Vec::with_capacity(seeds);
    let mut first_image = None;
    for i in 0..seeds {
        let points: Vec<Point2> = source
            .generate(size * size, realisation_seed(seed, i))?
            .into_iter()
            .map(|p| [p[0] * s, p[1] * s])
            .collect();
        let image = reconstruct(size, filter, &points, |u, v| plate.value(u, v))?;
        db.push(rms_error_db(&image, reference)?);
        sample_counts.push(points.len());
        if first_image.is_none() {
            first_image = Some(image);
        }
    }
    Ok(ZonePlateResult {
        name: source.name().to_owned(),
        db,
        sample_counts,
        first_image: first_image.expect("seeds ≥ 1"),
    })
}

/// The reference image of the zone plate at `size` through `filter`.
pub fn zone_plate_reference(
    size: usize,
    filter: &GaussianFilter,
    supersampling: usize,
) -> Result<GreyImage, AnalysisError> {
    let plate = ZonePlate::new(size)?;
    reference(size, filter, supersampling, |u, v| plate.value(u, v))
}

#[cfg(test)]
mod tests {
    /// A filter that misses every sub-sample of a pixel is an error, not a
    /// NaN reference (`--sigma 0.01` printed NaN for every sampler).
    #[test]
    fn a_filter_narrower_than_the_sub_samples_is_refused() {
        for (sigma, k) in [(0.01, 2), (0.05, 2), (1e-30, 4)] {
            let filter = super::GaussianFilter::from_sigma(sigma).unwrap();
            let err = super::reference(16, &filter, k, |_, _| 1.0).unwrap_err();
            assert!(err.to_string().contains("sub-sample"), "{sigma} {k}: {err}");
        }
        let filter = super::GaussianFilter::from_sigma(0.3).unwrap();
        let image = super::reference(16, &filter, 2, |_, _| 1.0).unwrap();
        assert!(image.data.iter().all(|v| (v - 1.0).abs() < 1e-12));
    }

    use super::*;

    #[test]
    fn local_frequency_is_distance_over_size() {
        // Phase derivative of (u²+v²)·π/S along u is 2πu/S: u/S cycles per px.
        let plate = ZonePlate::new(512).unwrap();
        let u = 256.0;
        let phase = |u: f64| u * u * plate.scale_squared;
        let cycles_per_px = (phase(u + 1e-3) - phase(u - 1e-3)) / 2e-3 / std::f64::consts::TAU;
        assert!((cycles_per_px - 0.5).abs() < 1e-9, "{cycles_per_px}");
        assert!((plate.extent() - (std::f64::consts::PI * 512.0).sqrt()).abs() < 1e-9);
    }

    #[test]
    fn filter_has_the_stated_half_maximum() {
        let paper = GaussianFilter::paper();
        assert_eq!((paper.sigma(), paper.radius()), (0.5, 1.5));
        let g = GaussianFilter::from_fwhm(3.0).unwrap();
        let same = GaussianFilter::from_sigma(g.sigma()).unwrap();
        assert!((same.radius() - g.radius()).abs() < 1e-12);
        assert!(GaussianFilter::from_sigma(0.0).is_err());
        assert!((g.weight(1.5) - 0.5).abs() < 1e-12);
        assert_eq!(g.weight(g.radius() + 1e-9), 0.0);
        assert!(GaussianFilter::from_fwhm(-1.0).is_err());
    }

    #[test]
    fn pixel_span_matches_the_weights() {
        let g = GaussianFilter::paper();
        for &c in &[0.0, 0.3, 5.5, 9.99, 10.0] {
            let span = g.pixel_span(c, 10);
            for i in 0..10 {
                let inside = g.weight(c - (i as f64 + 0.5)) > 0.0;
                assert_eq!(span.contains(&i), inside, "c = {c}, i = {i}");
            }
        }
    }

    #[test]
    fn reconstruction_of_a_constant_is_that_constant() {
        let points: Vec<Point2> = (0..64 * 64)
            .map(|i| [(i % 64) as f64 * 0.5 + 0.1, (i / 64) as f64 * 0.5 + 0.2])
            .collect();
        let image = reconstruct(32, &GaussianFilter::paper(), &points, |_, _| 0.625).unwrap();
        assert!(image.data.iter().all(|v| (v - 0.625).abs() < 1e-12));
    }

    #[test]
    fn samples_outside_the_image_are_refused() {
        let err = reconstruct(8, &GaussianFilter::paper(), &[[9.0, 1.0]], |_, _| 0.0);
        assert!(matches!(
            err,
            Err(AnalysisError::PointOutsideUnitSquare { index: 0, .. })
        ));
    }
}
