//! A horizon in the lat-long warp's frame and what the hemisphere
//! probability `P(H)` needs of it: the part of a latitude circle above it
//! (one `u`-interval, in closed form) and that part's probability under a
//! row's conditional distribution, integrated over a row's polar angles.

use super::Distribution1D;
use std::f64::consts::{PI, TAU};

/// The polar angles of row `j`'s edges, of `h` rows.
#[inline]
pub(super) fn row_edges(j: usize, h: usize) -> (f64, f64) {
    (PI * j as f64 / h as f64, PI * (j + 1) as f64 / h as f64)
}

/// The midpoint that [`Horizon::integral_above`] takes over `[t0, t1]` in
/// one step, in its arithmetic.
#[inline]
pub(super) fn one_step_midpoint(t0: f64, t1: f64) -> f64 {
    let step = (t1 - t0) / 1.0;
    t0 + 0.5 * step
}

/// A horizon in the probe's unrotated frame: above it are the directions
/// at polar angle `θ`, longitude `φ` with `ρ·sin θ·sin(φ − φ0) + y·cos θ > 0`
/// (`ρ`, `y` the normal's horizontal length and vertical component).
pub(super) struct Horizon {
    pub(super) rho: f64,
    pub(super) phi0: f64,
    pub(super) y: f64,
}

/// Midpoints per piece of a row split at a tangency, where the fraction
/// above grows like the square root of the distance to the cut.
pub(super) const SPLIT_ROW_STEPS: usize = 16;

/// The most midpoints for any other row.
pub(super) const MAX_ROW_STEPS: usize = 32;

/// Probes with fewer rows than this take the adaptive midpoints of
/// [`super::LatLongWarp::hemisphere_probability`]. On a finer probe they cost
/// 5× per hemisphere call (jitter, n = 16 in a hemisphere: 127 µs against
/// 25.6 µs before they were added, in a slower phase of the machine), and
/// move P(H) on the shipped probes by less than 1e-4 over the 64 normals of
/// the test, by up to 1.4e-3 over 1024 others (the studio). A lone bright
/// pixel the horizon cuts, which the one midpoint misjudged by up to all of
/// its probability, is counted exactly either way (see `hot`).
pub(super) const ADAPTIVE_ROWS: usize = 256;

/// The part of a latitude circle above a horizon.
#[derive(Clone, Copy)]
pub(super) enum Part {
    All,
    Nothing,
    /// The `u`-interval from the first to the second (both in `[0, 1)`,
    /// upwards, possibly wrapping).
    Between(f64, f64),
}

/// `x.rem_euclid(1.0)`, the same bits, without its `fmod` (a libm call on
/// baseline x86-64, twice per row of every hemisphere probability) for the
/// `x` in (−1, 2) that [`Horizon::part_at`] gives (`φ0 ∈ [−π, π]` plus or
/// minus at most `3π/2`, over 2π): there it is one exact addition or
/// subtraction of 1, as `fmod` and `rem_euclid`'s own correction make it.
#[inline]
pub(super) fn wrap_turn(x: f64) -> f64 {
    if !(x > -1.0 && x < 2.0) {
        x.rem_euclid(1.0)
    } else if x < 0.0 {
        x + 1.0
    } else if x >= 1.0 {
        x - 1.0
    } else {
        x
    }
}

/// The distance between two `u` coordinates on the circle, in turns.
pub(super) fn turn_distance(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(1.0);
    d.min(1.0 - d)
}

/// The quadrature in `θ` that one row of the hemisphere probability takes.
#[derive(Clone, Copy)]
pub(super) enum RowRule {
    /// One midpoint, whose `(sin θ, cos θ)` are given (tabulated).
    Midpoint { sin: f64, cos: f64 },
    /// This many equal midpoint steps over the row.
    Steps(usize),
    /// Split at those of the horizon's extreme polar angles that lie inside
    /// the row, [`SPLIT_ROW_STEPS`] midpoints per piece.
    Split([f64; 2]),
}

impl Horizon {
    /// `∫ f(part above at θ) dθ` over the row `[t0, t1]` by `rule`.
    #[inline]
    pub(super) fn row_integral(
        &self,
        rule: RowRule,
        t0: f64,
        t1: f64,
        f: impl Fn(Part) -> f64,
    ) -> f64 {
        match rule {
            RowRule::Midpoint { sin, cos } => (t1 - t0) * f(self.part_at(sin, cos)),
            RowRule::Steps(steps) => self.integral_of(t0, t1, steps, &f),
            RowRule::Split(cuts) => {
                let mut start = t0;
                let mut sum = 0.0;
                for end in cuts.into_iter().filter(|&c| c > t0 && c < t1).chain([t1]) {
                    if end > start {
                        sum += self.integral_of(start, end, SPLIT_ROW_STEPS, &f);
                        start = end;
                    }
                }
                sum
            }
        }
    }

    /// `∫ f(part above at θ) dθ` over `[start, end]`, by the midpoint rule
    /// with `steps` equal steps.
    fn integral_of(&self, start: f64, end: f64, steps: usize, f: &impl Fn(Part) -> f64) -> f64 {
        let step = (end - start) / steps as f64;
        (0..steps)
            .map(|k| step * f(self.part(start + (k as f64 + 0.5) * step)))
            .sum()
    }

    /// The part of the latitude circle at polar angle `theta` above the
    /// horizon, in closed form.
    pub(super) fn part(&self, theta: f64) -> Part {
        let (s, c) = theta.sin_cos();
        self.part_at(s, c)
    }

    /// [`Horizon::part`] given the polar angle's sine and cosine.
    #[inline]
    pub(super) fn part_at(&self, s: f64, c: f64) -> Part {
        let a = s * self.rho;
        let b = self.y * c;
        // Above: a·sin(φ − φ0) + b > 0.
        if a <= 1e-15 * b.abs().max(1e-300) || a == 0.0 {
            return if b > 0.0 { Part::All } else { Part::Nothing };
        }
        let k = -b / a;
        if k <= -1.0 {
            Part::All
        } else if k >= 1.0 {
            Part::Nothing
        } else {
            let asin = k.asin();
            let ua = wrap_turn((self.phi0 + asin) / TAU);
            let ub = wrap_turn((self.phi0 + PI - asin) / TAU);
            Part::Between(ua, ub)
        }
    }
}

impl Distribution1D {
    /// The probability of a part of the latitude circle.
    #[inline]
    pub(super) fn probability_of(&self, part: Part) -> f64 {
        match part {
            Part::All => 1.0,
            Part::Nothing => 0.0,
            Part::Between(ua, ub) => self.interval(ua, ub),
        }
    }
}
