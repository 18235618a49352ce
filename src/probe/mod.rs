//! HDR light probes: loading lat-long OpenEXR and Radiance files, Mitsuba 3's
//! direction convention (+Y up), rotation and scale, and the clamping and
//! counting of bad (negative, NaN, infinite) pixels.
//!
//! Convention (see [`convention`]): `φ = 2πu`, `θ = πv`,
//! `d = (sin φ sin θ, cos θ, −cos φ sin θ)`, `u` the column coordinate in
//! `[0, 1)` with pixel centres at `(i + 0.5)/w`, `v` the row coordinate with
//! row 0 the top of the sky (`θ = 0`, +Y). The optional rotation is a
//! right-handed rotation about +Y (Mitsuba's `rotate([0, 1, 0], angle)`), and
//! the scale multiplies every pixel.
//!
//! Bad pixels: every channel value that is negative, NaN, +Inf or −Inf is set
//! to 0 — +Inf too, because an infinite radiance has no finite importance and
//! would poison every sum. A pixel with at least one such channel counts once
//! in [`Probe::bad_pixels`]; the library never prints, the caller reports it.
//!
//! The probe as a function on the sphere is piecewise constant over its
//! pixels: [`Probe::eval`] returns the nearest pixel (the one containing the
//! direction), and that is the function the brute-force references
//! ([`Probe::integral_luminance`]) integrate exactly, with each pixel's exact
//! solid angle [`Probe::pixel_solid_angle`].

pub mod convention;
mod error;
mod exr_structure;
mod integral;
mod load;
mod locate;
mod options;

pub use convention::{
    direction_to_uv, healpix_to_world, is_direction, uv_to_direction, world_to_healpix,
};
pub use error::ProbeError;
pub use load::{MAX_PROBE_PIXELS, MAX_PROBE_SIDE};
pub use options::ProbeOptions;

use convention::RotationY;
use glam::Vec3;
use locate::PixelGrid;
/// Polynomial `acos` and `atan2` to about 1e-8 rad, for lookups on grids far
/// coarser than that (the sampler's hemisphere-energy table).
pub(crate) use locate::{acos as fast_acos, atan2 as fast_atan2};
use std::path::{Path, PathBuf};

/// Rec. 709 / sRGB luminance `Y = 0.2126 R + 0.7152 G + 0.0722 B`.
pub fn luminance(rgb: Vec3) -> f32 {
    0.2126 * rgb.x + 0.7152 * rgb.y + 0.0722 * rgb.z
}

/// A lat-long HDR environment, clamped, scaled and placed in the world.
///
/// Its `Debug` output names the size, options, bad-pixel count and file,
/// not the pixels (which would be megabytes).
#[derive(Clone)]
pub struct Probe {
    width: usize,
    height: usize,
    rgb: Vec<[f32; 3]>,
    luminance: Vec<f32>,
    row_solid_angle: Vec<f64>,
    bad_pixels: usize,
    /// Pixels that overflowed f32 when scaled (set to 0).
    overflowed_pixels: usize,
    /// Pixels of an OpenEXR display window its data window does not cover.
    uncovered_pixels: usize,
    rotation: RotationY,
    /// The pixels' edges, for finding the pixel of a direction.
    grid: PixelGrid,
    options: ProbeOptions,
    path: Option<PathBuf>,
}

impl Probe {
    /// Loads a lat-long probe from an OpenEXR or Radiance `.hdr` file.
    pub fn load(path: impl AsRef<Path>, options: ProbeOptions) -> Result<Self, ProbeError> {
        let path = path.as_ref();
        let raw = load::load_raw(path, options.pixel_limit())?;
        let mut probe = Self::from_pixels(raw.width, raw.height, raw.rgb, options).map_err(
            |err| match err {
                ProbeError::EmptySize { width, height } => ProbeError::EmptyImage {
                    path: path.to_path_buf(),
                    width,
                    height,
                },
                // As the OpenEXR header check words it, naming the file.
                ProbeError::TooLarge { width, height, max } => ProbeError::UnsupportedFormat {
                    path: path.to_path_buf(),
                    reason: format!("it has {width}×{height} pixels, more than the limit of {max}"),
                },
                other => other,
            },
        )?;
        probe.path = Some(path.to_path_buf());
        probe.uncovered_pixels = raw.uncovered;
        Ok(probe)
    }

    /// A probe from row-major linear RGB pixels (row 0 at the top), for tests
    /// and synthetic environments. Bad values are clamped and counted as for a
    /// file.
    ///
    /// # Errors
    ///
    /// [`ProbeError::EmptySize`] for a zero side, [`ProbeError::TooLarge`]
    /// past the options' pixel limit, [`ProbeError::PixelCount`] when `rgb`
    /// does not hold `width · height` pixels, and
    /// [`ProbeError::InvalidOption`] for a negative or non-finite scale or a
    /// non-finite rotation.
    pub fn from_pixels(
        width: usize,
        height: usize,
        mut rgb: Vec<[f32; 3]>,
        options: ProbeOptions,
    ) -> Result<Self, ProbeError> {
        let expected = checked_pixel_count(width, height, options.pixel_limit())?;
        if rgb.len() != expected {
            return Err(ProbeError::PixelCount {
                width,
                height,
                expected,
                got: rgb.len(),
            });
        }
        if !(options.scale.is_finite() && options.scale >= 0.0) {
            return Err(ProbeError::InvalidOption {
                name: "scale",
                value: options.scale.to_string(),
                reason: "must be finite and ≥ 0",
            });
        }
        if !options.rotation_degrees.is_finite() {
            return Err(ProbeError::InvalidOption {
                name: "rotation",
                value: options.rotation_degrees.to_string(),
                reason: "must be finite",
            });
        }
        let (mut bad_pixels, mut overflowed_pixels) = (0, 0);
        for px in &mut rgb {
            let (mut bad, mut overflowed) = (false, false);
            for c in px.iter_mut() {
                // Clamp before and after scaling: a huge scale can overflow
                // to +Inf, which is the scale's doing, not the file's.
                if !(c.is_finite() && *c >= 0.0) {
                    *c = 0.0;
                    bad = true;
                }
                *c *= options.scale;
                if !c.is_finite() {
                    *c = 0.0;
                    overflowed = true;
                }
            }
            bad_pixels += bad as usize;
            overflowed_pixels += (overflowed && !bad) as usize;
        }
        let luminance = rgb
            .iter()
            .map(|p| luminance(Vec3::from_array(*p)).max(0.0))
            .map(|l| if l.is_finite() { l } else { 0.0 })
            .collect();
        let dphi = std::f64::consts::TAU / width as f64;
        let row_solid_angle = (0..height)
            .map(|j| {
                // cos t0 − cos t1 without its cancellation in the rows at
                // the poles (2e-9 relative on a 1×16384 probe's first row),
                // from the mirror row in the northern half (sin near π
                // loses its relative precision).
                let k = j.min(height - 1 - j);
                let t0 = std::f64::consts::PI * k as f64 / height as f64;
                let t1 = std::f64::consts::PI * (k + 1) as f64 / height as f64;
                dphi * 2.0 * (0.5 * (t0 + t1)).sin() * (0.5 * (t1 - t0)).sin()
            })
            .collect();
        Ok(Self {
            width,
            height,
            rgb,
            luminance,
            row_solid_angle,
            bad_pixels,
            overflowed_pixels,
            uncovered_pixels: 0,
            rotation: RotationY::from_degrees(options.rotation_degrees),
            grid: PixelGrid::new(width, height),
            options,
            path: None,
        })
    }

    /// A constant environment of radiance `rgb` (a `width`×`height` image).
    /// The size is checked before the pixels are allocated, with the errors
    /// of [`Probe::from_pixels`]: `EmptySize` for a zero side, `TooLarge`
    /// past [`MAX_PROBE_PIXELS`].
    pub fn constant(width: usize, height: usize, rgb: Vec3) -> Result<Self, ProbeError> {
        let pixels = checked_pixel_count(width, height, MAX_PROBE_PIXELS)?;
        Self::from_pixels(
            width,
            height,
            vec![rgb.to_array(); pixels],
            ProbeOptions::default(),
        )
    }

    /// Image width in pixels (the `u` direction).
    pub fn width(&self) -> usize {
        self.width
    }

    /// Image height in pixels (the `v` direction).
    pub fn height(&self) -> usize {
        self.height
    }

    /// The file this probe was loaded from, if any.
    pub fn path(&self) -> Option<&Path> {
        self.path.as_deref()
    }

    /// The options it was placed with.
    pub fn options(&self) -> ProbeOptions {
        self.options
    }

    /// The rotation turns in `[0, 1)`: the probe's texel at `u` lies at world
    /// lat-long coordinate `u − turns`.
    pub fn rotation_turns(&self) -> f64 {
        self.rotation.turns()
    }

    /// How many pixels had a negative, NaN or infinite channel (clamped to 0).
    pub fn bad_pixels(&self) -> usize {
        self.bad_pixels
    }

    /// How many of the other pixels overflowed f32 when multiplied by the
    /// scale option (set to 0).
    pub fn overflowed_pixels(&self) -> usize {
        self.overflowed_pixels
    }

    /// How many pixels of an OpenEXR file's display window (the lat-long
    /// frame) its data window does not cover: they are black, as OpenEXR
    /// shows them. 0 for every other probe.
    pub fn uncovered_pixels(&self) -> usize {
        self.uncovered_pixels
    }

    /// What to tell the user about how the pixels were read, one line each
    /// (clamped pixels, and display-window pixels without data), naming the
    /// file; empty for a clean probe. The library never prints them.
    pub fn load_warnings(&self) -> Vec<String> {
        let name = self
            .path
            .as_ref()
            .map_or_else(|| "probe".to_string(), |p| p.display().to_string());
        let mut warnings = Vec::new();
        if self.bad_pixels > 0 {
            warnings.push(format!(
                "{name}: {} pixel(s) with negative, NaN or infinite values clamped to 0",
                self.bad_pixels
            ));
        }
        if self.overflowed_pixels > 0 {
            warnings.push(format!(
                "{name}: {} pixel(s) overflow f32 at scale {:e} and were set to 0",
                self.overflowed_pixels, self.options.scale
            ));
        }
        if self.uncovered_pixels > 0 {
            warnings.push(format!(
                "{name}: {} of its {}×{} display-window pixels are outside its data window and black",
                self.uncovered_pixels, self.width, self.height
            ));
        }
        warnings
    }

    /// The (clamped, scaled) radiance of pixel column `i`, row `j`.
    ///
    /// # Panics
    /// If `i ≥ width` or `j ≥ height`, like slice indexing (a column past
    /// the width is not read as the next row's pixel).
    pub fn pixel(&self, i: usize, j: usize) -> Vec3 {
        Vec3::from_array(self.rgb[self.pixel_index_checked(i, j)])
    }

    /// The luminance of pixel column `i`, row `j`.
    ///
    /// # Panics
    /// If `i ≥ width` or `j ≥ height`, as [`Probe::pixel`].
    pub fn pixel_luminance(&self, i: usize, j: usize) -> f32 {
        self.luminance[self.pixel_index_checked(i, j)]
    }

    /// The row-major index of pixel `(i, j)`, which must lie in the image.
    fn pixel_index_checked(&self, i: usize, j: usize) -> usize {
        assert!(
            i < self.width && j < self.height,
            "pixel ({i}, {j}) is outside the {}×{} probe",
            self.width,
            self.height
        );
        j * self.width + i
    }

    /// All pixel luminances, row-major from the top row.
    pub fn luminances(&self) -> &[f32] {
        &self.luminance
    }

    /// All pixels, row-major from the top row.
    pub fn pixels(&self) -> &[[f32; 3]] {
        &self.rgb
    }

    /// The exact solid angle of one pixel in row `j`:
    /// `(2π/w)(cos θ_j − cos θ_{j+1})`. The row sums over all rows give 4π.
    ///
    /// # Panics
    /// If `row ≥ height`, like slice indexing.
    pub fn pixel_solid_angle(&self, row: usize) -> f64 {
        self.row_solid_angle[row]
    }

    /// A world direction in the probe's unrotated frame (rotation undone).
    pub fn world_to_probe_frame(&self, direction: Vec3) -> Vec3 {
        self.rotation.invert(direction)
    }

    /// A direction of the probe's unrotated frame in the world (rotation applied).
    pub fn probe_to_world_frame(&self, direction: Vec3) -> Vec3 {
        self.rotation.apply(direction)
    }

    /// World direction of probe coordinates `(u, v)`, rotation applied.
    pub fn uv_to_direction(&self, u: f32, v: f32) -> Vec3 {
        self.rotation.apply(uv_to_direction(u, v))
    }

    /// Probe coordinates `(u, v)` of a world direction (of any length),
    /// rotation undone.
    pub fn direction_to_uv(&self, direction: Vec3) -> (f32, f32) {
        direction_to_uv(self.unrotated(direction))
    }

    /// A world direction (of any length) in the probe's unrotated frame,
    /// for lookups: the f32 rotation of a direction whose components are
    /// near `f32::MAX` can overflow, and of one whose components are
    /// subnormal rounds them off its direction (4.9° for (4, 0, 6) × 2^-149
    /// at 37°), so it is first scaled by a power of two into range
    /// ([`convention::in_unit_range`]: exact, so it is the direction it was,
    /// and rotates to the same direction as any power-of-two multiple of it).
    #[inline]
    fn unrotated(&self, direction: Vec3) -> Vec3 {
        self.rotation.invert(convention::in_unit_range(direction))
    }

    /// The pixel `(i, j)` containing a world direction: the pixel of its
    /// exact angles, found from polynomial estimates of θ and φ corrected
    /// against the tabulated pixel edges; on the polar axis, for zero or
    /// non-finite directions and when the correction does not settle
    /// (a grid of fewer than 8 columns, pathological input), that of
    /// [`direction_to_uv`].
    pub fn pixel_of(&self, direction: Vec3) -> (usize, usize) {
        let unrotated = self.unrotated(direction);
        self.grid.pixel_of(unrotated.as_dvec3()).unwrap_or_else(|| {
            let (u, v) = direction_to_uv(unrotated);
            self.pixel_of_uv(u, v)
        })
    }

    /// The pixel `(i, j)` containing probe coordinates `(u, v)` (clamped).
    pub fn pixel_of_uv(&self, u: f32, v: f32) -> (usize, usize) {
        let i = ((u * self.width as f32) as usize).min(self.width - 1);
        let j = ((v * self.height as f32).max(0.0) as usize).min(self.height - 1);
        (i, j)
    }

    /// The index (`j · width + i`) of the pixel containing a world
    /// direction, for [`Probe::pixel_at`]: a caller evaluating many
    /// directions can compute all their indices first, so that the pixel
    /// reads, which miss the cache, are issued together. A direction that
    /// is not one ([`is_direction`]) gets `usize::MAX`, past the last pixel,
    /// so that `pixel_at` gives black, as [`Probe::eval`] does.
    #[inline]
    pub fn pixel_index(&self, direction: Vec3) -> usize {
        if !is_direction(direction) {
            return usize::MAX;
        }
        let (i, j) = self.pixel_of(direction);
        j * self.width + i
    }

    /// Starts loading pixel `index` (see [`Probe::pixel_index`]) into the
    /// cache, for a caller that reads it with [`Probe::pixel_at`] later: a
    /// hint, which changes nothing else.
    #[inline]
    pub fn prefetch_pixel(&self, index: usize) {
        crate::prefetch::prefetch_at(&self.rgb, index);
    }

    /// The radiance of the pixel with index `index` (see
    /// [`Probe::pixel_index`]); black past the last pixel.
    #[inline]
    pub fn pixel_at(&self, index: usize) -> Vec3 {
        self.rgb
            .get(index)
            .map_or(Vec3::ZERO, |&p| Vec3::from_array(p))
    }

    /// The radiance in world direction `direction` (of any length): the
    /// pixel containing it (nearest-pixel lookup, no filtering). Black for a
    /// direction that is not one ([`is_direction`]: a NaN or infinite
    /// component, or zero), rather than the pixel such a vector would fall
    /// back to in [`Probe::pixel_of`]: no radiance arrives from no direction.
    pub fn eval(&self, direction: Vec3) -> Vec3 {
        self.pixel_at(self.pixel_index(direction))
    }

    /// The luminance in world direction `direction` (nearest pixel); 0 for
    /// a direction that is not one, as for [`Probe::eval`].
    pub fn eval_luminance(&self, direction: Vec3) -> f32 {
        self.luminance
            .get(self.pixel_index(direction))
            .copied()
            .unwrap_or(0.0)
    }
}

impl std::fmt::Debug for Probe {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Probe")
            .field("width", &self.width)
            .field("height", &self.height)
            .field("options", &self.options)
            .field("bad_pixels", &self.bad_pixels)
            .field("overflowed_pixels", &self.overflowed_pixels)
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

/// `width · height` for a probe of that size: `EmptySize` for a zero
/// side, `TooLarge` when it overflows or exceeds `max` (at most
/// [`MAX_PROBE_PIXELS`]).
fn checked_pixel_count(width: usize, height: usize, max: usize) -> Result<usize, ProbeError> {
    if width == 0 || height == 0 {
        return Err(ProbeError::EmptySize { width, height });
    }
    let pixels = width
        .checked_mul(height)
        .filter(|&n| n <= max)
        .ok_or(ProbeError::TooLarge { width, height, max })?;
    if width.max(height) > MAX_PROBE_SIDE {
        return Err(ProbeError::TooLong {
            width,
            height,
            max_side: MAX_PROBE_SIDE,
        });
    }
    Ok(pixels)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_values_are_clamped_and_counted_once_per_pixel() {
        let px = vec![
            [1.0, 2.0, 3.0],
            [-1.0, f32::NAN, 1.0],
            [f32::INFINITY, 0.5, 0.5],
            [f32::NEG_INFINITY, 0.0, 0.0],
        ];
        let p = Probe::from_pixels(2, 2, px, ProbeOptions::default().scale(2.0)).unwrap();
        assert_eq!(p.bad_pixels(), 3);
        assert_eq!(p.pixel(0, 0), Vec3::new(2.0, 4.0, 6.0));
        assert_eq!(p.pixel(1, 0), Vec3::new(0.0, 0.0, 2.0));
        assert_eq!(p.pixel(0, 1), Vec3::new(0.0, 1.0, 1.0));
        assert!(p.luminances().iter().all(|l| l.is_finite() && *l >= 0.0));
    }

    /// A column past the width is refused, not read as the next row's
    /// pixel (it was: `pixel(2, 0)` of a 2×2 probe gave pixel (0, 1)).
    #[test]
    fn a_pixel_outside_the_image_panics_like_slice_indexing() {
        let p = Probe::from_pixels(2, 2, vec![[1.0; 3]; 4], ProbeOptions::default()).unwrap();
        assert_eq!(p.pixel(1, 1), Vec3::ONE);
        for (i, j) in [(2, 0), (0, 2), (usize::MAX, 0)] {
            let pixel = std::panic::catch_unwind(|| p.pixel(i, j));
            let luminance = std::panic::catch_unwind(|| p.pixel_luminance(i, j));
            assert!(pixel.is_err() && luminance.is_err(), "({i}, {j})");
        }
    }

    /// A pixel that overflows f32 when scaled is set to 0 and counted as
    /// such, not blamed on the file (`--scale 3e38` reported the
    /// courtyard's pixels as "negative, NaN or infinite").
    #[test]
    fn scale_overflow_is_counted_apart_from_bad_pixels() {
        let p = Probe::from_pixels(
            2,
            1,
            vec![[1e30, 1.0, 1.0], [f32::NAN, 1.0, 1.0]],
            ProbeOptions::new().scale(1e10),
        )
        .unwrap();
        assert_eq!((p.bad_pixels(), p.overflowed_pixels()), (1, 1));
        assert_eq!(p.pixel(0, 0).x, 0.0);
        let warnings = p.load_warnings().join("\n");
        assert!(
            warnings.contains("1 pixel(s) with negative, NaN")
                && warnings.contains("1 pixel(s) overflow")
                && warnings.contains("scale 1e10"),
            "{warnings}"
        );
    }

    #[test]
    fn invalid_inputs_are_errors() {
        assert!(Probe::from_pixels(0, 1, vec![], ProbeOptions::default()).is_err());
        assert!(Probe::from_pixels(2, 2, vec![[0.0; 3]; 3], ProbeOptions::default()).is_err());
        assert!(Probe::from_pixels(1, 1, vec![[0.0; 3]], ProbeOptions::new().scale(-1.0)).is_err());
        assert!(
            Probe::from_pixels(
                1,
                1,
                vec![[0.0; 3]],
                ProbeOptions::new().rotation_degrees(f64::NAN)
            )
            .is_err()
        );
    }

    #[test]
    fn solid_angles_sum_to_four_pi_and_constant_integrates() {
        let p = Probe::constant(64, 32, Vec3::splat(2.0)).unwrap();
        let total: f64 = (0..32).map(|j| p.pixel_solid_angle(j) * 64.0).sum();
        assert!((total - 4.0 * std::f64::consts::PI).abs() < 1e-12);
        assert!((p.integral_luminance() - 8.0 * std::f64::consts::PI).abs() < 1e-9);
    }

    /// A polar row's solid angle to rounding: `cos θ_0 − cos θ_1` cancelled
    /// there (2e-9 relative in a 1×16384 probe's first row, found by a
    /// review in session 36).
    #[test]
    fn polar_rows_solid_angles_do_not_cancel() {
        for h in [16384usize, 4096, 7] {
            let p = Probe::constant(1, h, Vec3::ONE).unwrap();
            let half = std::f64::consts::PI / (2.0 * h as f64);
            let exact = std::f64::consts::TAU * 2.0 * half.sin() * half.sin();
            for row in [0, h - 1] {
                let got = p.pixel_solid_angle(row);
                assert!(
                    (got / exact - 1.0).abs() < 1e-14,
                    "1×{h}, row {row}: {got:e} against {exact:e}"
                );
            }
        }
    }

    #[test]
    fn eval_finds_the_pixel_and_follows_rotation() {
        let (w, h) = (8, 4);
        let mut px = vec![[0.0; 3]; w * h];
        px[w + 2] = [5.0, 5.0, 5.0]; // column 2, row 1
        let dir = uv_to_direction(2.5 / w as f32, 1.5 / h as f32);
        let p = Probe::from_pixels(w, h, px.clone(), ProbeOptions::default()).unwrap();
        assert_eq!(p.eval(dir), Vec3::splat(5.0));
        assert_eq!(p.pixel_of(dir), (2, 1));
        // Rotated by 90°: the texel moves to u − 1/4, i.e. two columns left.
        let r = Probe::from_pixels(w, h, px, ProbeOptions::new().rotation_degrees(90.0)).unwrap();
        let moved = uv_to_direction(0.5 / w as f32, 1.5 / h as f32);
        assert_eq!(r.eval(moved), Vec3::splat(5.0));
        assert_eq!(r.eval(dir), Vec3::ZERO);
        let (u, v) = r.direction_to_uv(r.uv_to_direction(0.3, 0.6));
        assert!((u - 0.3).abs() < 1e-5 && (v - 0.6).abs() < 1e-5);
    }

    #[test]
    fn pixels_are_found_with_and_without_the_edge_tables() {
        // 70,000 columns is past the edge tables' size: the libm path.
        for w in [64usize, 70_000] {
            let px: Vec<[f32; 3]> = (0..w * 2).map(|k| [k as f32; 3]).collect();
            let p = Probe::from_pixels(w, 2, px, ProbeOptions::default()).unwrap();
            for (i, j) in [(0, 0), (w / 3, 1), (w - 1, 1), (w / 2, 0)] {
                let dir = uv_to_direction((i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / 2.0);
                assert_eq!(p.pixel_of(dir), (i, j), "width {w}");
                assert_eq!(p.eval(dir), Vec3::splat((j * w + i) as f32));
            }
        }
    }
}
