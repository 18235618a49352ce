//! How a probe is placed in the world and how large it may be: the options
//! every probe load and construction takes, with their builder methods.

use super::MAX_PROBE_PIXELS;

/// How a probe is placed in the world (rotation about +Y and a radiance
/// scale), and how large a probe may be. Built from
/// [`ProbeOptions::new`] and its setters (or by setting the public fields
/// of a default); `#[non_exhaustive]`, so that an option added later does
/// not break a caller.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct ProbeOptions {
    /// Right-handed rotation about world +Y, in degrees.
    pub rotation_degrees: f64,
    /// Multiplies every pixel; must be finite and ≥ 0.
    pub scale: f32,
    /// The most pixels a probe may have (an OpenEXR's display and data
    /// windows each): a file whose header claims more is refused before
    /// anything is allocated for it. [`MAX_PROBE_PIXELS`] by default, and
    /// never more; lower it to load untrusted files, where a few hundred
    /// bytes can claim a display window of 2^28 black pixels (gigabytes).
    pub max_pixels: usize,
}

impl Default for ProbeOptions {
    fn default() -> Self {
        Self {
            rotation_degrees: 0.0,
            scale: 1.0,
            max_pixels: MAX_PROBE_PIXELS,
        }
    }
}

impl ProbeOptions {
    /// The identity placement.
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets the rotation about +Y, in degrees.
    #[must_use = "the options are returned, not changed in place"]
    pub fn rotation_degrees(mut self, degrees: f64) -> Self {
        self.rotation_degrees = degrees;
        self
    }

    /// Sets the radiance scale.
    #[must_use = "the options are returned, not changed in place"]
    pub fn scale(mut self, scale: f32) -> Self {
        self.scale = scale;
        self
    }

    /// Sets the most pixels a probe may have, at most [`MAX_PROBE_PIXELS`]
    /// (a larger value is clamped to it).
    #[must_use = "the options are returned, not changed in place"]
    pub fn max_pixels(mut self, pixels: usize) -> Self {
        self.max_pixels = pixels.min(MAX_PROBE_PIXELS);
        self
    }

    /// The limit that applies: `max_pixels`, never past [`MAX_PROBE_PIXELS`]
    /// (the field is public and may have been set directly).
    pub(crate) fn pixel_limit(&self) -> usize {
        self.max_pixels.min(MAX_PROBE_PIXELS)
    }
}
