//! Point-set analysis on the toroidal unit square: periodogram, radially
//! averaged power spectrum and anisotropy, normalised minimum and mean
//! nearest-neighbour distances, effective Nyquist frequency and oscillation
//! (Heck, Schlömer and Deussen 2013), low-frequency power and highest peak,
//! averaged over realisations of a pluggable [`PointSetSource`] (white noise,
//! jitter, Owen-scrambled Sobol, Lloyd and CCVT baselines; any closure through
//! [`FnSource`]) or over point sets given directly ([`analyse_sets`]); plus
//! the figures and tables `polyomino spectrum` writes. The exact definitions
//! are in [`radial`] and [`distance`].

pub mod ccvt;
pub mod compare;
pub mod distance;
pub mod font;
pub mod lloyd;
pub mod periodogram;
pub mod plot;
pub mod radial;
pub mod report;
pub mod sobol2d;
pub mod sources;
pub mod zoneplate;

pub use ccvt::{CcvtParams, MAX_CCVT_CAPACITY_POINTS, ccvt, check_ccvt};
pub use distance::{Spacing, hex_packing_distance, spacing};
pub use lloyd::{LloydParams, MAX_LLOYD_ITERATIONS, MAX_LLOYD_RASTER, check_lloyd, lloyd_relax};
pub use periodogram::{MAX_FREQUENCY, Periodogram};
pub use radial::RadialSpectrum;
pub use report::{Metrics, RunReport};
pub use sources::{
    CcvtRelaxed, FnSource, LloydRelaxed, OwenSobol, PointSetSource, SourceKind, StratifiedJitter,
    WhiteNoise, realisation_seed,
};

/// A point of the unit square `[0, 1)²`, `[x, y]`.
pub type Point2 = [f64; 2];

/// Why an analysis could not be run.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AnalysisError {
    /// A point is not finite or lies outside `[0, 1]²`.
    #[error("point {index} = ({x}, {y}) is not finite or lies outside the unit square [0, 1]²")]
    PointOutsideUnitSquare { index: usize, x: f64, y: f64 },
    /// Fewer than two points: no distances, no meaningful spectrum.
    #[error("a point set needs at least 2 points, got {0}")]
    TooFewPoints(usize),
    /// Realisations of different sizes cannot be averaged.
    #[error("all point sets must have the same size: expected {expected}, got {found}")]
    MismatchedSetSize { expected: usize, found: usize },
    /// Nothing to average.
    #[error("no point set was analysed (realisations must be at least 1)")]
    NoRealisations,
    /// A parameter is out of range.
    #[error("invalid {name} = {value}: {reason}")]
    InvalidParameter {
        name: &'static str,
        value: String,
        reason: &'static str,
    },
    /// The source name is not known.
    #[error("unknown point-set source `{0}` (known: white, jitter, sobol, lloyd, ccvt, polyomino)")]
    UnknownSource(String),
    /// The source is known but cannot be generated yet.
    #[error("point-set source `{source_name}` is not available yet: {reason}")]
    SourceNotAvailable {
        source_name: &'static str,
        reason: &'static str,
    },
}

/// Checks that `points` has at least 2 points, all finite and in `[0, 1]²`.
pub fn validate_points(points: &[Point2]) -> Result<(), AnalysisError> {
    if points.len() < 2 {
        return Err(AnalysisError::TooFewPoints(points.len()));
    }
    for (index, p) in points.iter().enumerate() {
        if !(0.0..=1.0).contains(&p[0]) || !(0.0..=1.0).contains(&p[1]) {
            return Err(AnalysisError::PointOutsideUnitSquare {
                index,
                x: p[0],
                y: p[1],
            });
        }
    }
    Ok(())
}

/// The default frequency range `F = ceil(6 √N)`: the oscillation window of
/// psa ends at about `ν_osc + 5√N ≈ 6√N` for blue noise.
pub fn default_max_frequency(n: usize) -> usize {
    ((n as f64).sqrt() * 6.0).ceil().max(1.0) as usize
}

/// Everything measured on the realisations of one source.
#[derive(Clone, Debug)]
pub struct Analysis {
    /// The source name.
    pub name: String,
    /// The mean periodogram.
    pub periodogram: Periodogram,
    /// Its radial statistics.
    pub radial: RadialSpectrum,
    /// The spacing statistics of each realisation.
    pub spacings: Vec<Spacing>,
    /// The first realisation, for the dot plot.
    pub first_set: Vec<Point2>,
}

impl Analysis {
    /// The summary metrics (means over realisations where per-set).
    pub fn metrics(&self) -> Metrics {
        Metrics::of(self)
    }
}

/// Analyses point sets given directly (all of the same size) on the grid
/// `[−F, F]²` (`None`: [`default_max_frequency`]).
pub fn analyse_sets(
    name: &str,
    sets: &[Vec<Point2>],
    max_frequency: Option<usize>,
) -> Result<Analysis, AnalysisError> {
    let first = sets.first().ok_or(AnalysisError::NoRealisations)?;
    let f = max_frequency.unwrap_or_else(|| default_max_frequency(first.len()));
    let mut periodogram = Periodogram::new(f)?;
    let mut spacings = Vec::with_capacity(sets.len());
    for set in sets {
        periodogram.add(set)?;
        spacings.push(spacing(set)?);
    }
    Ok(Analysis {
        name: name.to_owned(),
        radial: RadialSpectrum::new(&periodogram)?,
        periodogram,
        spacings,
        first_set: first.clone(),
    })
}

/// The most realisations [`analyse_source`] and the zone plate's
/// `run_source` average.
pub const MAX_REALISATIONS: usize = 100_000;

/// The most points per set [`analyse_source`] takes.
pub const MAX_POINTS: usize = 1 << 22;

/// Refuses more than [`MAX_REALISATIONS`] realisations.
pub(crate) fn check_realisations(realisations: usize) -> Result<(), AnalysisError> {
    if realisations > MAX_REALISATIONS {
        return Err(AnalysisError::InvalidParameter {
            name: "realisations",
            value: realisations.to_string(),
            reason: "exceeds the maximum 100000",
        });
    }
    Ok(())
}

/// Analyses `realisations` sets of `n` points from `source`, realisation `i`
/// seeded with [`realisation_seed`]`(seed, i)`. Sets are generated one at a
/// time, so memory stays at one set plus the periodogram.
pub fn analyse_source(
    source: &dyn PointSetSource,
    n: usize,
    realisations: usize,
    seed: u64,
    max_frequency: Option<usize>,
) -> Result<Analysis, AnalysisError> {
    if realisations == 0 {
        return Err(AnalysisError::NoRealisations);
    }
    check_realisations(realisations)?;
    if n < 2 {
        return Err(AnalysisError::TooFewPoints(n));
    }
    if n > MAX_POINTS {
        return Err(AnalysisError::InvalidParameter {
            name: "point count",
            value: n.to_string(),
            reason: "exceeds the maximum 4194304 (2^22)",
        });
    }
    source.check(n)?;
    let f = max_frequency.unwrap_or_else(|| default_max_frequency(n));
    let mut periodogram = Periodogram::new(f)?;
    let mut spacings = Vec::with_capacity(realisations);
    let mut first_set = Vec::new();
    for i in 0..realisations {
        let set = source.generate(n, realisation_seed(seed, i))?;
        if set.len() != n {
            return Err(AnalysisError::MismatchedSetSize {
                expected: n,
                found: set.len(),
            });
        }
        periodogram.add(&set)?;
        spacings.push(spacing(&set)?);
        if i == 0 {
            first_set = set;
        }
    }
    Ok(Analysis {
        name: source.name().to_owned(),
        radial: RadialSpectrum::new(&periodogram)?,
        periodogram,
        spacings,
        first_set,
    })
}
