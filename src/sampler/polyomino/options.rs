//! The polyomino sampler's options: where an accepted pentomino's point
//! goes ([`Placement`]), how terminal pentominoes are accepted
//! ([`Acceptance`]), and whether a call is randomised (paper §4), gathered
//! in [`PolyominoOptions`] with its builder setters.

use super::Acceptance;

/// Where the point of an accepted pentomino goes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub enum Placement {
    /// Density-proportional inside the pentomino; unbiased.
    #[default]
    Density,
    /// The paper's tabulated position; a quadrature point.
    Tabulated,
    /// Ablation: the tabulated uniform (octave-end) position in every
    /// context, as before the per-sub-octave relaxation (the
    /// paper's Figure 6b).
    TabulatedUniform,
    /// The tabulated position where the importance is nearly constant over
    /// the pentomino (its 4 children's energies within
    /// [`HYBRID_UNIFORMITY`] of each other), density placement elsewhere:
    /// blue noise where the quadrature point is safe, no bias at the sharp
    /// features (a sun's edge) where it is not.
    Hybrid,
}

/// The largest ratio between the energies of a pentomino's 4 children for
/// which [`Placement::Hybrid`] uses the tabulated position.
pub const HYBRID_UNIFORMITY: f64 = 1.25;

/// Options of the polyomino sampler, built by [`PolyominoOptions::new`]
/// and its setters (`#[non_exhaustive]`: an option added later is not a
/// breaking change).
///
/// ```
/// use polyomino::sampler::polyomino::{Acceptance, Placement, PolyominoOptions};
/// let options = PolyominoOptions::new()
///     .acceptance(Acceptance::Systematic)
///     .placement(Placement::Density);
/// assert!(options.randomise);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct PolyominoOptions {
    /// Placement inside accepted pentominoes.
    pub placement: Placement,
    /// Pseudo-non-deterministic mode: a random seed patch and symmetry per
    /// face and a random shift per call. Off: patch 0, the identity
    /// and a zero shift, so every call returns the same directions.
    pub randomise: bool,
    /// How terminal pentominoes are accepted. The default is the paper's
    /// thresholds; the sampler factory's `polyomino` (the renderer's
    /// default) asks for [`Acceptance::Systematic`].
    pub acceptance: Acceptance,
}

impl Default for PolyominoOptions {
    fn default() -> Self {
        Self {
            placement: Placement::Density,
            randomise: true,
            acceptance: Acceptance::Threshold,
        }
    }
}

impl PolyominoOptions {
    /// The defaults: density placement, randomised, the paper's thresholds.
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets where accepted pentominoes' points go.
    #[must_use = "the options are returned, not changed in place"]
    pub fn placement(mut self, placement: Placement) -> Self {
        self.placement = placement;
        self
    }

    /// Sets the pseudo-non-deterministic mode: a random seed patch and
    /// symmetry per face and a random shift per call, or none.
    #[must_use = "the options are returned, not changed in place"]
    pub fn randomise(mut self, randomise: bool) -> Self {
        self.randomise = randomise;
        self
    }

    /// Sets how terminal pentominoes are accepted.
    #[must_use = "the options are returned, not changed in place"]
    pub fn acceptance(mut self, acceptance: Acceptance) -> Self {
        self.acceptance = acceptance;
        self
    }
}
