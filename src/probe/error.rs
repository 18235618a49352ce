//! Why a probe could not be loaded or built: one error type for the loaders
//! and the constructors, each variant naming its file and cause.

use std::path::PathBuf;

/// Why a probe could not be loaded or built. Every variant that concerns a
/// file names it.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ProbeError {
    /// The file could not be opened or read.
    #[error("cannot read probe {path}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The OpenEXR decoder refused the file (truncated, corrupted, unsupported).
    #[error("cannot decode OpenEXR probe {path}")]
    Exr {
        path: PathBuf,
        source: exr::error::Error,
    },
    /// The Radiance HDR decoder refused the file.
    #[error("cannot decode Radiance HDR probe {path}")]
    Hdr {
        path: PathBuf,
        source: image::ImageError,
    },
    /// The file is not a format or layout this loader understands.
    #[error("unsupported probe {path}: {reason}")]
    UnsupportedFormat { path: PathBuf, reason: String },
    /// The image has no pixels.
    #[error("probe {path} is empty ({width}×{height})")]
    EmptyImage {
        path: PathBuf,
        width: usize,
        height: usize,
    },
    /// `from_pixels` or `constant` was given a size with a zero side (a
    /// file of no pixels is [`ProbeError::EmptyImage`], naming the file).
    #[error("probe of {width}×{height} has no pixels")]
    EmptySize { width: usize, height: usize },
    /// The size's pixel count overflows `usize` or exceeds `max`: the
    /// options' `max_pixels` (at most
    /// [`MAX_PROBE_PIXELS`](super::MAX_PROBE_PIXELS)). Refused before
    /// anything is allocated for it. From `from_pixels` and `constant`; a
    /// file past the same limit is [`ProbeError::UnsupportedFormat`], whose
    /// message names the file and its size.
    #[error("probe of {width}×{height} pixels is larger than the limit of {max} pixels")]
    TooLarge {
        width: usize,
        height: usize,
        max: usize,
    },
    /// A side exceeds [`MAX_PROBE_SIDE`](super::MAX_PROBE_SIDE). From
    /// `from_pixels` and `constant`; a file is
    /// [`ProbeError::UnsupportedFormat`], naming the file and its size.
    #[error("probe of {width}×{height} pixels has a side longer than the limit of {max_side}")]
    TooLong {
        width: usize,
        height: usize,
        max_side: usize,
    },
    /// `from_pixels` got a pixel count that does not match its size.
    #[error("probe of {width}×{height} needs {expected} pixels, got {got}")]
    PixelCount {
        width: usize,
        height: usize,
        expected: usize,
        got: usize,
    },
    /// An option is out of range.
    #[error("probe option {name} = {value} is invalid: {reason}")]
    InvalidOption {
        name: &'static str,
        value: String,
        reason: &'static str,
    },
}
