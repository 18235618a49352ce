//! Where the hemisphere probability `P(H)` counts a row exactly: the rows
//! in which the horizon's ends cross a step in the probe's probability or
//! enter a bright pixel.
//!
//! A row's quadrature in `θ` (one midpoint on probes of
//! [`super::horizon::ADAPTIVE_ROWS`] rows or more) is exact for every pixel
//! the horizon does not enter during the row. On the pixels it enters, its
//! integrand (the row's CDF at the ends) has a kink wherever an end crosses
//! a column edge, of the size of the step in probability there, which the
//! rule misjudges by a share of the step: a lone bright pixel, whose two
//! edges are steps of all its probability, it counted wholly above or
//! wholly below (`P(H)` 0 with a quarter of a sun above).
//! Within a pixel the integrand is smooth, and the rule's error grows with
//! the pixel's probability and the curvature of the ends' path: small
//! unless the pixel is bright.
//!
//! So a row in which an end crosses a step of [`STEP`] or more, or enters a
//! pixel of [`BRIGHT`] or more, takes the pixels its ends enter out of the
//! rule (those of [`Thresholds::take_out`] or more) and counts them by the
//! share of their area, in `(u, θ)`, above the horizon, integrated in `u`
//! (Gauss–Legendre, adaptive). What the rule keeps in the row then has no
//! kink larger than in a row not made exact.
//!
//! The cost is a pass over the rows that have such steps or pixels (the
//! test for each is a few multiplications, no closed form), and a few
//! quadratures per row made exact; the other rows are not visited again.

use super::Distribution1D;
use super::horizon::{Horizon, Part, RowRule, wrap_turn};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// The step in probability between neighbouring pixels of a row (a share of
/// the whole) that an end crossing it makes the row exact… At 1e-4, with
/// up to 32 pixels taken out of a row, the worst `P(H)` of 1024 normals on
/// the studio was 3.1e-4 from exact instead of 1.4e-3 (on the 512 × 256
/// courtyard no better), but a call there cost about 10 % more
/// instructions, and 2.2 times as many for the normal (0.01, 1, 0).
pub(super) const STEP: f64 = 1e-3;
/// … and the probability of a pixel that an end entering it does (the
/// curvature error is a small share of the pixel's probability, falling
/// with the square of the row's height).
pub(super) const BRIGHT: f64 = 1e-2;
/// On a probe of few pixels, where those would be most of the steps and
/// pixels, and where the adaptive midpoints of
/// [`super::horizon::ADAPTIVE_ROWS`] already follow the ends across
/// columns, they are at least these multiples of the mean probability of a
/// pixel…
const STEP_OVER_MEAN: f64 = 8.0;
const BRIGHT_OVER_MEAN: f64 = 64.0;
/// … but never more than this, so that a pixel holding much of a tiny
/// probe's probability still makes a row exact.
const MOST: f64 = 0.25;
/// The most pixels a row made exact takes out of the rule, each a
/// quadrature. Where a cut lies in the row its ends can sweep half the
/// probe's width each, all of it for a nearly vertical normal (a horizon
/// near the equator), and on a bright band most of those pixels would be
/// taken out: such a row keeps the rule. (Taking out only some would leave
/// a kink of a kept pixel's whole probability at each boundary.) At 8, the
/// studio downsampled to 512 × 256 kept a `P(H)` 8.9e-3 from exact; at 16,
/// 1.0e-3.
const MAX_TAKEN_OUT: usize = 16;

/// The thresholds, shares of the whole probability.
#[derive(Clone, Copy, Debug)]
pub(super) struct Thresholds {
    /// A step that makes a row exact ([`STEP`]).
    pub(super) step: f64,
    /// A pixel that makes a row exact ([`BRIGHT`]).
    pub(super) bright: f64,
    /// The probability from which a pixel that an end enters in a row made
    /// exact is taken out of the rule: the step, so that what the rule
    /// keeps has no larger kinks than a row not made exact.
    pub(super) take_out: f64,
    /// [`MAX_TAKEN_OUT`].
    pub(super) max_taken_out: usize,
}

impl Thresholds {
    /// For a probe of `pixels` pixels.
    pub(super) fn for_pixels(pixels: usize) -> Self {
        let mean = 1.0 / pixels as f64;
        let step = STEP.max(STEP_OVER_MEAN * mean).min(MOST);
        Self {
            step,
            bright: BRIGHT.max(BRIGHT_OVER_MEAN * mean).min(MOST),
            take_out: step,
            max_taken_out: MAX_TAKEN_OUT,
        }
    }
}

/// The rows with steps or bright pixels that make them exact, and the sines
/// and cosines of the pixel edges that finding what the horizon's ends
/// enter takes.
#[derive(Clone, Debug)]
pub(super) struct HotPixels {
    /// The rows with steps or bright pixels, ascending.
    rows: Vec<usize>,
    /// `rows[r]`'s steps are `steps[step_starts[r]..step_starts[r + 1]]`,
    /// each the `(sin φ, cos φ)` of its column edge.
    step_starts: Vec<usize>,
    steps: Vec<(f64, f64)>,
    /// Likewise its bright pixels, by column.
    bright_starts: Vec<usize>,
    bright: Vec<usize>,
    /// `(sin θ, cos θ)` at the `h + 1` row edges.
    row_edges: Vec<(f64, f64)>,
    /// `(sin φ, cos φ)` at the `w + 1` column edges.
    column_edges: Vec<(f64, f64)>,
    /// [`Thresholds::take_out`] and [`Thresholds::max_taken_out`].
    take_out: f64,
    max_taken_out: usize,
}

impl HotPixels {
    /// For the `w × h` weights `p_ij` (row-major) of sum `total`.
    pub(super) fn new(weights: &[f32], w: usize, h: usize, total: f64, at: Thresholds) -> Self {
        let edges = |n: usize, turn: f64| -> Vec<(f64, f64)> {
            (0..=n)
                .map(|k| (turn * k as f64 / n as f64).sin_cos())
                .collect()
        };
        let column_edges = edges(w, TAU);
        let mut hot = Self {
            rows: vec![],
            step_starts: vec![0],
            steps: vec![],
            bright_starts: vec![0],
            bright: vec![],
            row_edges: edges(h, PI),
            column_edges,
            take_out: at.take_out,
            max_taken_out: at.max_taken_out,
        };
        for (j, row) in weights.chunks_exact(w).enumerate() {
            let p = |i: usize| row[i] as f64 / total;
            let steps = (0..w).filter(|&e| (p(e) - p((e + w - 1) % w)).abs() >= at.step);
            let (before, bright_before) = (hot.steps.len(), hot.bright.len());
            hot.steps.extend(steps.map(|e| hot.column_edges[e]));
            hot.bright.extend((0..w).filter(|&i| p(i) >= at.bright));
            if hot.steps.len() > before || hot.bright.len() > bright_before {
                hot.rows.push(j);
                hot.step_starts.push(hot.steps.len());
                hot.bright_starts.push(hot.bright.len());
            }
        }
        hot
    }

    /// Whether no row is ever made exact.
    pub(super) fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Calls `visit(j, (k0, k1))` for each row `j`, ascending, in which the
    /// horizon's ends cross a step or enter a bright pixel; `k0`, `k1` are
    /// what [`HotPixels::exact_correction`] takes. `(sin φ0, cos φ0)` are
    /// those of the horizon's `phi0`.
    pub(super) fn for_each_made_exact(
        &self,
        horizon: &Horizon,
        (sin_phi0, cos_phi0): (f64, f64),
        mut visit: impl FnMut(usize, (f64, f64)),
    ) {
        if horizon.rho == 0.0 {
            return; // A latitude circle: the rule's split there is exact.
        }
        let w = self.column_edges.len() - 1;
        // sin(φ − φ0) at a column edge.
        let relative = |(s, c): (f64, f64)| s * cos_phi0 - c * sin_phi0;
        let mut last = (usize::MAX, 0.0);
        for (r, &j) in self.rows.iter().enumerate() {
            // The horizon's ends at polar angle θ are where sin(φ − φ0) =
            // k(θ), which is monotone in θ: over the row they visit exactly
            // the longitudes where sin(φ − φ0) lies between its values at
            // the row's edges (clamped to ±1, the tangent point where they
            // appear). A row's upper edge is often the next one's lower.
            let k0 = if last.0 == j {
                last.1
            } else {
                end_sine(horizon, self.row_edges[j])
            };
            let k1 = end_sine(horizon, self.row_edges[j + 1]);
            last = (j + 1, k1);
            let (k_lo, k_hi) = (k0.min(k1), k0.max(k1));
            if k_lo >= 1.0 || k_hi <= -1.0 {
                continue; // Wholly above or below over the whole row.
            }
            let crosses = |&edge: &(f64, f64)| {
                let s = relative(edge);
                s >= k_lo && s <= k_hi
            };
            let enters = |&i: &usize| {
                if w < 3 {
                    return true; // A column as wide as half the circle.
                }
                let (e0, e1) = (self.column_edges[i], self.column_edges[i + 1]);
                let (s0, s1) = (relative(e0), relative(e1));
                // The range of sin(φ − φ0) over the column (narrower than
                // π): up to ±1 where cos(φ − φ0) changes sign in it.
                let (mut lo, mut hi) = (s0.min(s1), s0.max(s1));
                let cos = |(s, c): (f64, f64)| c * cos_phi0 + s * sin_phi0;
                if (cos(e0) > 0.0) != (cos(e1) > 0.0) {
                    if s0 + s1 > 0.0 {
                        hi = 1.0;
                    } else {
                        lo = -1.0;
                    }
                }
                hi >= k_lo && lo <= k_hi
            };
            let steps = &self.steps[self.step_starts[r]..self.step_starts[r + 1]];
            let bright = &self.bright[self.bright_starts[r]..self.bright_starts[r + 1]];
            if steps.iter().any(crosses) || bright.iter().any(enters) {
                visit(j, (k0, k1));
            }
        }
    }

    /// What to add to row `j`'s `∫ fraction above dθ` over its polar angles
    /// `[t0, t1]` by `rule` (`row` its conditional distribution, `pj` its
    /// probability) to count the pixels its ends enter (of
    /// [`Thresholds::take_out`] or more) exactly; `(k0, k1)` from
    /// [`HotPixels::for_each_made_exact`]. `None` (the rule stays) if they
    /// are more than [`MAX_TAKEN_OUT`].
    #[inline(never)]
    pub(super) fn exact_correction(
        &self,
        (row, pj): (&Distribution1D, f64),
        horizon: &Horizon,
        (k0, k1): (f64, f64),
        (t0, t1): (f64, f64),
        rule: RowRule,
    ) -> Option<f64> {
        let w = self.column_edges.len() - 1;
        // The ends' longitudes at the row's edges, where the part above
        // within a column starts or stops filling its height, and the
        // columns between them.
        let alphas = [k0.asin(), k1.asin()];
        let ends = [
            wrap_turn((horizon.phi0 + alphas[0]) / TAU),
            wrap_turn((horizon.phi0 + PI - alphas[0]) / TAU),
            wrap_turn((horizon.phi0 + alphas[1]) / TAU),
            wrap_turn((horizon.phi0 + PI - alphas[1]) / TAU),
        ];
        let (a_lo, a_hi) = (alphas[0].min(alphas[1]), alphas[0].max(alphas[1]));
        // In columns counted from φ = 0 without wrapping: the end rising
        // from φ0 − 90° visits a0..=a1, the other b0..=b1; they can share
        // only the columns of φ0 ± 90°, where both meet at a cut.
        let column = |alpha: f64| ((horizon.phi0 + alpha) / TAU * w as f64).floor() as i64;
        let a0 = column(a_lo);
        let a1 = column(a_hi).min(a0 + w as i64 - 1); // One column: once.
        let (mut b0, mut b1) = (column(PI - a_hi), column(PI - a_lo));
        if b0 == a1 {
            b0 += 1;
        }
        b1 = b1.min(a0 + w as i64 - 1);
        let take_out = self.take_out / pj;
        // On the stack: this runs per row made exact, in every call.
        let mut taken = [(0usize, 0.0f64); MAX_TAKEN_OUT];
        let mut count = 0;
        for c in (a0..=a1).chain(b0..=b1) {
            let i = c.rem_euclid(w as i64) as usize;
            let p = row.bin_probability(i);
            if p > 0.0 && p >= take_out {
                if count == self.max_taken_out.min(MAX_TAKEN_OUT) {
                    return None;
                }
                taken[count] = (i, p);
                count += 1;
            }
        }
        let entered = &taken[..count];
        let exact: f64 = entered
            .iter()
            .map(|&(i, p)| p * horizon.share_above(i, w, (t0, t1), &ends))
            .sum();
        let by_rule = horizon.row_integral(rule, t0, t1, |part| {
            entered
                .iter()
                .map(|&(i, p)| p * column_share(part, i, w))
                .sum::<f64>()
        });
        Some((t1 - t0) * exact - by_rule)
    }
}

/// `sin(φ − φ0)` at the horizon's ends on the latitude circle of
/// `(sin θ, cos θ)`, clamped to `[−1, 1]` (±1 where the circle is wholly
/// above or below), as [`Horizon::part_at`] finds it.
pub(super) fn end_sine(horizon: &Horizon, (s, c): (f64, f64)) -> f64 {
    let a = s * horizon.rho;
    let b = horizon.y * c;
    if a <= 1e-15 * b.abs().max(1e-300) || a == 0.0 {
        return if b > 0.0 { -1.0 } else { 1.0 };
    }
    (-b / a).clamp(-1.0, 1.0)
}

/// The share of column `i` (of `w`) in `part`.
fn column_share(part: Part, i: usize, w: usize) -> f64 {
    let (u0, u1) = (i as f64 / w as f64, (i + 1) as f64 / w as f64);
    let overlap = |a: f64, b: f64| (b.min(u1) - a.max(u0)).max(0.0);
    match part {
        Part::All => 1.0,
        Part::Nothing => 0.0,
        Part::Between(a, b) if a <= b => overlap(a, b) * w as f64,
        Part::Between(a, b) => (overlap(a, 1.0) + overlap(0.0, b)) * w as f64,
    }
}

/// Gauss–Legendre's outer nodes on `[−1, 1]` (the third is 0) and the
/// weights of the outer and middle nodes.
const GAUSS_3: (f64, f64, f64) = (0.774_596_669_241_483_4, 5.0 / 9.0, 8.0 / 9.0);

/// Halvings at most in [`Horizon::share_above`]'s adaptive quadrature.
const MAX_HALVINGS: u32 = 24;

/// Room for [`Horizon::pieces`]: the column's ends, four crossings, four
/// extreme and steepest points, and four per factor of 4 between `|y|/ρ`
/// (at least 1e-18 of the column) and the column's width.
pub(super) const MAX_CUTS: usize = 2 + 4 + 4 + 4 * 30;

/// Gauss–Legendre with three nodes over `[a, b]`, given `f` at the middle
/// one; also the second difference of the three values.
fn gauss_3_with(f: &impl Fn(f64) -> f64, a: f64, b: f64, f_mid: f64) -> (f64, f64) {
    let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
    let (f0, f2) = (f(mid - half * GAUSS_3.0), f(mid + half * GAUSS_3.0));
    (
        half * (GAUSS_3.1 * (f0 + f2) + GAUSS_3.2 * f_mid),
        f0 - 2.0 * f_mid + f2,
    )
}

pub(super) fn gauss_3(f: &impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    gauss_3_with(f, a, b, f(0.5 * (a + b))).0
}

/// `∫ f` over `[a, b]` to about `tolerance`, by halving until Gauss–Legendre
/// on the halves agrees with it on the whole (`whole`).
fn adaptive_gauss(
    f: &impl Fn(f64) -> f64,
    (a, b): (f64, f64),
    whole: f64,
    tolerance: f64,
    depth: u32,
) -> f64 {
    let mid = 0.5 * (a + b);
    let (left, right) = (gauss_3(f, a, mid), gauss_3(f, mid, b));
    if depth == 0 || (left + right - whole).abs() <= tolerance {
        left + right
    } else {
        adaptive_gauss(f, (a, mid), left, 0.5 * tolerance, depth - 1)
            + adaptive_gauss(f, (mid, b), right, 0.5 * tolerance, depth - 1)
    }
}

impl Horizon {
    /// The height, within `[t0, t1]`, of the polar angles above the horizon
    /// at longitude `u` (in turns); see [`Horizon::share_above`].
    pub(super) fn height_above(&self, u: f64, (t0, t1): (f64, f64)) -> f64 {
        let s = (TAU * u - self.phi0).sin();
        if self.y >= 0.0 {
            // |y|: atan2(−0, x < 0) is −π.
            (self.y.abs().atan2(-self.rho * s) - t0).clamp(0.0, t1 - t0)
        } else {
            (t1 - (-self.y).atan2(self.rho * s)).clamp(0.0, t1 - t0)
        }
    }

    /// The ends of [`Horizon::share_above`]'s pieces of `[u0, u1]`,
    /// ascending (and how many): split at the crossings of the row's edges
    /// (`ends`), where `θ_h` is extreme (φ0 ± 90°) and where it is steepest
    /// (φ0 and φ0 + 180°: for a nearly horizontal normal it turns there
    /// within `|y|/ρ` radians, for `y = 0` it jumps), and towards a steepest
    /// point in pieces growing by 4 from `|y|/ρ`, on each of which `θ_h` is
    /// as smooth as on its own scale.
    pub(super) fn pieces(&self, (u0, u1): (f64, f64), ends: &[f64; 4]) -> ([f64; MAX_CUTS], usize) {
        let mut cuts = [u1; MAX_CUTS];
        cuts[0] = u0;
        let mut n = 1;
        let mut cut = |u: f64| {
            if u > u0 && u < u1 && n < MAX_CUTS - 1 {
                cuts[n] = u;
                n += 1;
            }
        };
        for &e in ends {
            cut(e);
        }
        let turn = |phi: f64| wrap_turn(phi / TAU);
        for quarter in [-FRAC_PI_2, FRAC_PI_2] {
            cut(turn(self.phi0 + quarter));
        }
        for steepest in [turn(self.phi0), turn(self.phi0 + PI)] {
            cut(steepest);
            if self.y == 0.0 || self.rho == 0.0 {
                continue; // A step, or no steepness at all.
            }
            // Closer than 1e-18 of the column, pieces matter no more.
            let mut d = (self.y.abs() / self.rho / TAU).max(1e-18 * (u1 - u0));
            while d < u1 - u0 {
                for u in [
                    steepest - d,
                    steepest + d,
                    steepest - d + 1.0,
                    steepest + d - 1.0,
                ] {
                    cut(u);
                }
                d *= 4.0;
            }
        }
        cuts[..n + 1].sort_by(f64::total_cmp);
        (cuts, n + 1)
    }

    /// The share of the area, in `(u, θ)`, of the pixel in column `i` (of
    /// `w`) and polar angles `[t0, t1]` above the horizon; `ends` holds the
    /// longitudes (in turns) where the horizon crosses `θ = t0` and `t1`
    /// (any others are harmless).
    ///
    /// Above the horizon at longitude `φ` are the polar angles below
    /// `θ_h(φ) = atan2(|y|, −ρ·sin(φ − φ0))` for `y ≥ 0`, above
    /// `atan2(−y, ρ·sin(φ − φ0))` for `y < 0`; `θ_h` is smooth (a great
    /// circle's latitude, its highest and lowest points included, where the
    /// midpoint rule in `θ` meets a square root). Between two crossings of
    /// the row's edges the height above is `θ_h − t0` (or `t1 − θ_h`)
    /// throughout, or 0 or the whole height throughout.
    pub(super) fn share_above(
        &self,
        i: usize,
        w: usize,
        (t0, t1): (f64, f64),
        ends: &[f64; 4],
    ) -> f64 {
        let (u0, u1) = (i as f64 / w as f64, (i + 1) as f64 / w as f64);
        let height = t1 - t0;
        let height_above = |u: f64| self.height_above(u, (t0, t1));
        let (cuts, n) = self.pieces((u0, u1), ends);
        let cuts = &cuts[..n];
        let tolerance = 1e-12 * (u1 - u0) * height;
        let area: f64 = cuts
            .windows(2)
            .filter(|piece| piece[1] > piece[0])
            .map(|piece| {
                let (a, b) = (piece[0], piece[1]);
                let mid = height_above(0.5 * (a + b));
                if mid <= 0.0 || mid >= height {
                    return mid * (b - a);
                }
                // Three nodes whose values lie on a line to 1e-4 of the
                // height are on a piece of the curve far shorter than its
                // scale (an atan of a sine: its n-th derivatives grow like
                // n! / scale^n), where the rule is good to 2e-8 of the
                // pixel (tested; at 1e-6, 2e-11, for three times the
                // evaluations on most pieces); otherwise halve.
                let (whole, bend) = gauss_3_with(&height_above, a, b, mid);
                if bend.abs() <= 1e-4 * height {
                    whole
                } else {
                    adaptive_gauss(&height_above, (a, b), whole, tolerance, MAX_HALVINGS)
                }
            })
            .sum();
        (area / ((u1 - u0) * height)).clamp(0.0, 1.0)
    }
}
