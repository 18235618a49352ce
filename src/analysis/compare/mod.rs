//! Run time against error: the machinery behind `polyomino compare`. A
//! reference image is rendered once (independent sampler, MIS, high spp, the
//! environment sampled over the whole sphere) and cached with the parameters
//! that made it ([`reference`](mod@reference)); every sampler is then rendered at every spp
//! over several seeds, each render timed and its rays counted ([`runner`]);
//! each image's RMSE and relMSE against the reference ([`error`]; relMSE is
//! `mean over pixels and channels of (x − ref)² / (ref² + ε)`, `ε = 1e-2`)
//! go to a CSV ([`csv`]) and a per-(sampler, spp) summary ([`summary`]); and
//! side-by-side crops of one spp ([`crops`]) show what the numbers mean.
//! The log-log plots are drawn by [`crate::analysis::plot::log_log_band_plot`].

pub mod crops;
pub mod csv;
pub mod error;
pub mod reference;
pub mod runner;
pub mod summary;

pub use error::{
    ImageError, RELMSE_EPSILON, ReferenceNoise, image_error, mean_and_sigma, relative_error_map,
};
pub use reference::{REFERENCE_SEED, Reference, ReferenceParams, ReferenceStatus};
pub use runner::{Run, SweepConfig, sweep};
pub use summary::{Ratio, SummaryRow, rmse_and_error_at_time, rmse_at_time, summarise};

use std::path::PathBuf;

/// Why a comparison could not be run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CompareError {
    #[error("image is {}x{} but the reference is {}x{}", image.0, image.1, reference.0, reference.1)]
    SizeMismatch {
        image: (u32, u32),
        reference: (u32, u32),
    },
    #[error("an image with no pixels has no error")]
    EmptyImage,
    #[error("cannot read {path}: {reason}")]
    Read { path: PathBuf, reason: String },
    #[error("cannot write {path}: {reason}")]
    Write { path: PathBuf, reason: String },
    #[error("results row {row}: {reason}")]
    Csv { row: usize, reason: String },
    #[error(transparent)]
    Film(#[from] crate::render::film::FilmError),
    #[error(transparent)]
    Render(#[from] crate::render::RenderError),
    #[error(transparent)]
    Environment(#[from] crate::render::environment::EnvironmentError),
    /// A render's error against the reference is not finite (its pixels
    /// overflowed f32): no figure can be drawn from it, and `--replot`
    /// would refuse the row.
    #[error(
        "the {sampler} render at {spp} spp, seed {seed}, has an error that is not finite \
         (RMSE {rmse}): its radiance overflowed"
    )]
    NonFiniteError {
        sampler: String,
        spp: u32,
        seed: u64,
        rmse: f64,
    },
    #[error("invalid {name} = {value}: {reason}")]
    InvalidParameter {
        name: &'static str,
        value: String,
        reason: String,
    },
}
