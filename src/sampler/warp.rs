//! The lat-long warp shared by the `jitter` and `sobol` baselines: a 2D
//! piecewise-constant distribution over the probe's pixels (pbrt's
//! `Distribution2D`: a marginal over rows, a conditional within each row)
//! that maps points of `[0, 1)²` to directions, plus its hemisphere
//! restriction.
//!
//! **Parameterisation.** As pbrt-v3 and Mitsuba: the function is
//! `p(u, v) ∝ L_ij · sin θ_j` with `θ_j` at the row's centre, sampled linearly
//! within a pixel in `(u, v)`; the density per steradian is
//! `pdf(ω) = p(u, v) / (2π² sin θ)` with `θ` the direction's own polar angle
//! (`sin θ` is floored at 1e-9 so the poles give a finite pdf). The first
//! coordinate of a point picks `u` (the column, conditional), the second `v`
//! (the row, marginal).
//!
//! **Zero luminance.** A probe whose luminance is 0 everywhere falls back to
//! the exactly uniform sphere (`z = 1 − 2ξ₂`, `φ = 2πξ₁`, pdf `1/4π`).
//!
//! **Hemisphere.** `P(H) = ∫_H pdf dω` is computed per call (and held for a
//! `pdf` in the same hemisphere that follows on the thread) row by row: at
//! a polar angle, the part of a row above the horizon is one `u`-interval
//! (closed form), whose probability is read off the row's conditional CDF
//! exactly; its variation over the row's height is integrated by the
//! midpoint rule in `v`, one midpoint a row on probes of `ADAPTIVE_ROWS`
//! (256) rows or more, on coarser ones a step per half column that the
//! interval's ends move by across the row. The (at most two) rows holding
//! the horizon's highest or lowest latitude, where the interval appears and
//! the integrand has a square-root kink, are split there, each piece with
//! its own midpoints: for a vertical normal this is exact, even for a row
//! whose centre lies on the horizon (a one-row probe, the middle row of an
//! odd height), which the plain rule would count as wholly above or wholly
//! below. The rule can misjudge a pixel that the horizon enters during a
//! row by as much as the pixel's probability: it put a lone bright pixel
//! the horizon cut wholly above or wholly below (`P(H)` 0 with a quarter of
//! a sun above). So the rows in which the interval's ends cross a large
//! step in probability or enter a bright pixel are made exact, counting the
//! pixels they enter by the share of their area above the horizon (module
//! `hot`; to about 1e-5 of a sun the horizon cuts, tested). Samplers draw
//! points on the whole sphere and keep those above the horizon (see
//! [`HemisphereDraw`]).

use crate::probe::Probe;
use crate::sampler::Hemisphere;
use crate::sampler::memo::{self, MemoKey};
use glam::Vec3;
use std::f64::consts::{FRAC_PI_2, PI, TAU};
use std::sync::Arc;

mod horizon;
use horizon::{
    ADAPTIVE_ROWS, Horizon, MAX_ROW_STEPS, Part, RowRule, one_step_midpoint, row_edges,
    turn_distance,
};
mod hot;
use hot::{HotPixels, Thresholds};

/// A piecewise-constant 1D distribution on `[0, 1)` with `n` equal bins.
#[derive(Clone, Debug)]
struct Distribution1D {
    /// `cdf[k]` = probability of bins `0..k`; `cdf[n] = 1`.
    cdf: Vec<f64>,
}

impl Distribution1D {
    /// From non-negative bin weights with a positive sum.
    fn new(weights: &[f64], sum: f64) -> Self {
        let mut cdf = Vec::with_capacity(weights.len() + 1);
        let mut acc = 0.0;
        cdf.push(0.0);
        for &w in weights {
            acc += w;
            cdf.push(acc / sum);
        }
        *cdf.last_mut().expect("non-empty") = 1.0;
        Self { cdf }
    }

    fn bins(&self) -> usize {
        self.cdf.len() - 1
    }

    fn bin_probability(&self, k: usize) -> f64 {
        self.cdf[k + 1] - self.cdf[k]
    }

    /// Continuous sample in `[0, 1)` and its bin.
    fn sample(&self, xi: f64) -> (f64, usize) {
        let n = self.bins();
        // The last k with cdf[k] <= xi, skipping empty bins.
        let k = self
            .cdf
            .partition_point(|&c| c <= xi)
            .saturating_sub(1)
            .min(n - 1);
        let p = self.bin_probability(k);
        let frac = if p > 0.0 {
            ((xi - self.cdf[k]) / p).clamp(0.0, 1.0)
        } else {
            0.5
        };
        let x = ((k as f64 + frac) / n as f64).min(1.0 - f64::EPSILON);
        (x, k)
    }

    /// The CDF at continuous `x ∈ [0, 1]` (linear within a bin).
    fn cdf_at(&self, x: f64) -> f64 {
        let n = self.bins();
        let t = (x.clamp(0.0, 1.0) * n as f64).min(n as f64);
        let k = (t as usize).min(n - 1);
        self.cdf[k] + (t - k as f64) * self.bin_probability(k)
    }

    /// The probability of the (possibly wrapping) interval from `a` to `b`,
    /// both in `[0, 1)`, going upwards.
    fn interval(&self, a: f64, b: f64) -> f64 {
        if a <= b {
            self.cdf_at(b) - self.cdf_at(a)
        } else {
            1.0 - self.cdf_at(a) + self.cdf_at(b)
        }
    }
}

#[derive(Clone, Debug)]
enum Kind {
    Uniform,
    Luminance {
        marginal: Distribution1D,
        conditional: Vec<Distribution1D>,
        /// `w·h / Σ p_ij`: multiplies `p_ij` into a density on `[0,1)²`.
        norm: f64,
        /// `p_ij` row-major.
        weights: Vec<f32>,
        /// `(sin θ, cos θ)` at each row's midpoint, as the hemisphere
        /// probability's one-step midpoint rule takes it: computed once
        /// here rather than per row of every hemisphere call (the `sin_cos`
        /// was about half of a call's time), with the same arithmetic.
        row_midpoints: Vec<(f64, f64)>,
        /// The rows that `P(H)` makes exact where the horizon crosses them
        /// (boxed: seven tables, which would make `Kind` large).
        hot: Box<HotPixels>,
    },
}

/// The probe's luminance as a warp from `[0, 1)²` to the sphere.
///
/// `Debug` shows the probe and whether the warp is uniform, not the CDFs.
#[derive(Clone)]
pub struct LatLongWarp {
    probe: Arc<Probe>,
    kind: Kind,
    /// This warp's entries in the per-thread memo of hemisphere
    /// probabilities, which `pdf` finds after a call in the same hemisphere
    /// (each costs a pass over the probe's rows).
    memo: MemoKey,
}

const MIN_SIN_THETA: f64 = 1e-9;

impl std::fmt::Debug for LatLongWarp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LatLongWarp")
            .field("probe", &self.probe)
            .field("uniform", &self.is_uniform())
            .finish_non_exhaustive()
    }
}

impl LatLongWarp {
    /// Builds the marginal and conditional CDFs of `L·sin θ`.
    pub fn new(probe: Arc<Probe>) -> Self {
        let pixels = probe.width() * probe.height();
        Self::with_thresholds(probe, Thresholds::for_pixels(pixels))
    }

    /// [`LatLongWarp::new`], with the thresholds at which `P(H)` makes a
    /// row exact (see [`hot`]).
    fn with_thresholds(probe: Arc<Probe>, thresholds: Thresholds) -> Self {
        let (w, h) = (probe.width(), probe.height());
        let lum = probe.luminances();
        let mut weights = vec![0.0f32; w * h];
        let mut row_sums = vec![0.0f64; h];
        for j in 0..h {
            let sin_theta = (PI * (j as f64 + 0.5) / h as f64).sin();
            let mut sum = 0.0;
            for i in 0..w {
                let p = lum[j * w + i] as f64 * sin_theta;
                weights[j * w + i] = p as f32;
                sum += weights[j * w + i] as f64;
            }
            row_sums[j] = sum;
        }
        let total: f64 = row_sums.iter().sum();
        if !(total > 0.0 && total.is_finite()) {
            return Self {
                probe,
                kind: Kind::Uniform,
                memo: MemoKey::new(),
            };
        }
        let conditional = (0..h)
            .map(|j| {
                let row: Vec<f64> = weights[j * w..(j + 1) * w]
                    .iter()
                    .map(|&p| p as f64)
                    .collect();
                if row_sums[j] > 0.0 {
                    Distribution1D::new(&row, row_sums[j])
                } else {
                    Distribution1D::new(&vec![1.0; w], w as f64)
                }
            })
            .collect();
        Self {
            kind: Kind::Luminance {
                marginal: Distribution1D::new(&row_sums, total),
                conditional,
                norm: (w * h) as f64 / total,
                hot: Box::new(HotPixels::new(&weights, w, h, total, thresholds)),
                weights,
                row_midpoints: (0..h)
                    .map(|j| {
                        let (t0, t1) = row_edges(j, h);
                        one_step_midpoint(t0, t1).sin_cos()
                    })
                    .collect(),
            },
            probe,
            memo: MemoKey::new(),
        }
    }

    /// The probe the warp was built from.
    pub fn probe(&self) -> &Arc<Probe> {
        &self.probe
    }

    /// Whether the probe was all black and the warp is the uniform sphere.
    pub fn is_uniform(&self) -> bool {
        matches!(self.kind, Kind::Uniform)
    }

    /// Maps a point of `[0, 1)²` to a unit world direction and its density
    /// per steradian over the sphere.
    pub fn warp(&self, xi_u: f64, xi_v: f64) -> (Vec3, f64) {
        match &self.kind {
            Kind::Uniform => {
                let z = 1.0 - 2.0 * xi_v;
                let r = ((1.0 - z) * (1.0 + z)).max(0.0).sqrt();
                let (s, c) = (TAU * xi_u).sin_cos();
                (
                    Vec3::new((r * c) as f32, z as f32, (r * s) as f32),
                    1.0 / (4.0 * PI),
                )
            }
            Kind::Luminance {
                marginal,
                conditional,
                norm,
                weights,
                ..
            } => {
                let (v, j) = marginal.sample(xi_v);
                let (u, i) = conditional[j].sample(xi_u);
                let w = self.probe.width();
                let p_uv = weights[j * w + i] as f64 * norm;
                let sin_theta = (PI * v).sin().max(MIN_SIN_THETA);
                let dir = self.probe.uv_to_direction(u as f32, v as f32).normalize();
                (dir, p_uv / (2.0 * PI * PI * sin_theta))
            }
        }
    }

    /// The density per steradian over the sphere at a world direction (of
    /// any length); 0 for a vector that is not a direction
    /// ([`crate::probe::is_direction`]), which the lat-long lookup would
    /// otherwise send to pixel (0, 0).
    pub fn pdf(&self, direction: Vec3) -> f64 {
        if !crate::probe::is_direction(direction) {
            return 0.0;
        }
        match &self.kind {
            Kind::Uniform => 1.0 / (4.0 * PI),
            Kind::Luminance { norm, weights, .. } => {
                let (u, v) = self.probe.direction_to_uv(direction);
                let (i, j) = self.probe.pixel_of_uv(u, v);
                let p_uv = weights[j * self.probe.width() + i] as f64 * norm;
                let sin_theta = (PI * v as f64).sin().max(MIN_SIN_THETA);
                p_uv / (2.0 * PI * PI * sin_theta)
            }
        }
    }

    /// `P(H)`, the probability that a sample on the sphere lands above the
    /// horizon of `hemisphere` (see the module doc for the approximation).
    pub fn hemisphere_probability(&self, hemisphere: Hemisphere) -> f64 {
        memo::normaliser(&self.memo, hemisphere.normal(), || {
            self.hemisphere_probability_with(hemisphere, self.probe.height() < ADAPTIVE_ROWS)
        })
    }

    /// [`LatLongWarp::hemisphere_probability`], with (`adaptive`) or
    /// without the extra midpoints of the rows whose part above moves across
    /// columns. Without them, each row off the cuts takes one midpoint.
    fn hemisphere_probability_with(&self, hemisphere: Hemisphere, adaptive: bool) -> f64 {
        match &self.kind {
            Kind::Uniform => 0.5,
            Kind::Luminance {
                marginal,
                conditional,
                row_midpoints,
                hot,
                ..
            } => {
                // The normal in the probe's unrotated frame.
                let normal = self
                    .probe
                    .world_to_probe_frame(hemisphere.normal())
                    .as_dvec3();
                let horizon = Horizon {
                    rho: (normal.x * normal.x + normal.z * normal.z).sqrt(),
                    phi0: normal.z.atan2(normal.x),
                    y: normal.y,
                };
                // The horizon's highest and lowest polar angles, θ_n ∓ 90°
                // folded into [0, π]: outside [lo, hi] a row is wholly above
                // or below, inside its part above is one interval in u.
                let theta_n = (normal.y / normal.length()).clamp(-1.0, 1.0).acos();
                let lo = (FRAC_PI_2 - theta_n).abs();
                let cuts = [lo, PI - lo];
                let (w, h) = (self.probe.width() as f64, self.probe.height());
                // The row's samples are uniform in v, hence in θ. A row
                // holding a cut is split there, so that each piece lies on
                // one side of it (for a vertical normal, wholly above or
                // below: exact even for a one-row probe, whose centre is on
                // the horizon). Elsewhere the midpoint rule, with (adaptive)
                // a step per half column that the part's ends, at the row's
                // edges, move by across the row (the fraction has a kink at
                // each column edge they cross).
                let rule_of = |j: usize, (t0, t1): (f64, f64), edges: Option<(Part, Part)>| {
                    if cuts.iter().any(|&c| c > t0 && c < t1) {
                        return RowRule::Split(cuts);
                    }
                    let steps = match edges {
                        Some((Part::Between(a0, b0), Part::Between(a1, b1))) => {
                            let moved = turn_distance(a0, a1).max(turn_distance(b0, b1));
                            ((2.0 * w * moved).ceil() as usize).clamp(1, MAX_ROW_STEPS)
                        }
                        _ => 1,
                    };
                    if steps == 1 {
                        let (sin, cos) = row_midpoints[j];
                        RowRule::Midpoint { sin, cos }
                    } else {
                        RowRule::Steps(steps)
                    }
                };
                let mut total = 0.0;
                let mut top = if adaptive {
                    horizon.part(0.0)
                } else {
                    Part::All
                };
                for (j, row) in conditional.iter().enumerate() {
                    let (t0, t1) = row_edges(j, h);
                    // The part's ends at the row's edges (adaptive only:
                    // they cost two closed forms per row).
                    let edges = if adaptive {
                        let bottom = horizon.part(t1);
                        let edges = (top, bottom);
                        top = bottom;
                        Some(edges)
                    } else {
                        None
                    };
                    let pj = marginal.bin_probability(j);
                    if pj <= 0.0 {
                        continue;
                    }
                    let frac = match rule_of(j, (t0, t1), edges) {
                        // The common case by hand: LLVM called the closure
                        // instead of inlining it, 12 % more instructions.
                        RowRule::Midpoint { sin, cos } => {
                            (t1 - t0) * row.probability_of(horizon.part_at(sin, cos))
                        }
                        rule => horizon.row_integral(rule, t0, t1, |part| row.probability_of(part)),
                    };
                    total += pj * frac / (t1 - t0);
                }
                // The rows in which the horizon's ends cross a step in
                // probability or enter a bright pixel, made exact (see
                // `hot`): a second pass, over those rows only, so that the
                // first stays as it was.
                if !hot.is_empty() {
                    let sin_cos_phi0 = horizon.phi0.sin_cos();
                    hot.for_each_made_exact(&horizon, sin_cos_phi0, |j, sines| {
                        let pj = marginal.bin_probability(j);
                        if pj <= 0.0 {
                            return;
                        }
                        let (t0, t1) = row_edges(j, h);
                        let edges = adaptive.then(|| (horizon.part(t0), horizon.part(t1)));
                        let rule = rule_of(j, (t0, t1), edges);
                        let row = (&conditional[j], pj);
                        if let Some(correction) =
                            hot.exact_correction(row, &horizon, sines, (t0, t1), rule)
                        {
                            total += pj * correction / (t1 - t0);
                        }
                    });
                }
                total.clamp(0.0, 1.0)
            }
        }
    }
}

/// How many points to draw on the sphere so that about `n` land in the
/// hemisphere, and what to report: draws `N = ⌈n / P(H)⌉` points, capped at
/// `MAX_OVERSAMPLING · n` (so a near-empty hemisphere returns fewer than `n`),
/// keeps those above the horizon, reports `pdf_h = pdf / P(H)` and weights
/// `1/(N · pdf)`. The weight is exactly unbiased whatever `P(H)` is, because
/// each of the `N` points is marginally distributed as `pdf` and the kept sum
/// equals `(1/N) Σ f·1_H / pdf` over all of them.
#[derive(Clone, Copy, Debug)]
pub struct HemisphereDraw {
    /// Points to draw on the sphere.
    pub draws: usize,
    /// `P(H)`, or 1 without restriction.
    pub probability: f64,
}

/// Draw budget per requested sample for a near-empty hemisphere.
pub const MAX_OVERSAMPLING: usize = 64;

impl HemisphereDraw {
    /// The draw plan for `n` samples with hemisphere probability `p_h`
    /// (`None`: the whole sphere).
    pub fn plan(n: usize, p_h: Option<f64>) -> Self {
        match p_h {
            None => Self {
                draws: n,
                probability: 1.0,
            },
            Some(p) if p > 0.0 => {
                let want = (n as f64 / p).ceil();
                let cap = (n.saturating_mul(MAX_OVERSAMPLING)) as f64;
                Self {
                    draws: want.min(cap).max(n as f64) as usize,
                    probability: p,
                }
            }
            Some(_) => Self {
                draws: 0,
                probability: 0.0,
            },
        }
    }
}

/// Warps one point through `warp` into `out`, if it lies above the
/// horizon of `hemisphere` (see [`HemisphereDraw`] for pdf and weight).
#[inline]
fn emit_point(
    warp: &LatLongWarp,
    (a, b): (f64, f64),
    plan: HemisphereDraw,
    hemisphere: Option<Hemisphere>,
    out: &mut Vec<crate::sampler::EnvSample>,
) {
    let (dir, _) = warp.warp(a, b);
    // The pdf of the f32 direction itself, not of (a, b): a point on a
    // pixel edge can round into the neighbouring pixel, and the sample
    // must agree with `pdf(direction)` and `eval(direction)` (MIS).
    let pdf = warp.pdf(dir);
    if hemisphere.is_some_and(|h| !h.contains(dir)) || pdf.is_nan() || pdf <= 0.0 {
        return;
    }
    let (pdf, weight) = (
        (pdf / plan.probability) as f32,
        (1.0 / (plan.draws as f64 * pdf)) as f32,
    );
    // That rounding can also land in a pixel so much dimmer (a probe of
    // 1e-30..1e30) that its pdf underflows f32 to 0 and the weight
    // overflows to ∞: a direction the warp draws with probability about
    // 1e-60, which no f32 weight can carry. It is dropped.
    if !(pdf > 0.0 && weight.is_finite()) {
        return;
    }
    out.push(crate::sampler::EnvSample {
        direction: dir,
        pdf,
        weight,
        radiance: warp.probe().eval(dir),
    });
}

#[doc(hidden)] // internal to the warp baselines
/// A point set for [`sample_warped`]: it hands its first `count` points in
/// `[0, 1)²`, drawn from the RNG, to the visitor one at a time (so that a
/// hemisphere call's up to [`MAX_OVERSAMPLING`]·n draws are never held in
/// memory at once).
pub type PointSet = fn(usize, &mut dyn rand::Rng, &mut dyn FnMut((f64, f64)));

#[doc(hidden)] // internal to the warp baselines
/// The whole of `EnvSampler::sample` for a warp-based sampler: the count
/// check, the hemisphere plan, `points` for the planned number of draws, and
/// the warp. `max` is the sampler's per-call limit.
pub fn sample_warped(
    warp: &LatLongWarp,
    (n, max): (usize, usize),
    hemisphere: Option<Hemisphere>,
    points: PointSet,
    rng: &mut dyn rand::Rng,
    out: &mut Vec<crate::sampler::EnvSample>,
) -> Result<(), crate::sampler::SampleError> {
    out.clear();
    crate::sampler::SampleError::check_count(n, max)?;
    crate::sampler::SampleError::reserve(out, n, n)?;
    let plan = HemisphereDraw::plan(n, hemisphere.map(|h| warp.hemisphere_probability(h)));
    points(plan.draws, rng, &mut |point| {
        emit_point(warp, point, plan, hemisphere, out)
    });
    Ok(())
}

/// The trait's `pdf` for a warp-based sampler.
pub fn warp_pdf(warp: &LatLongWarp, direction: Vec3, hemisphere: Option<Hemisphere>) -> f32 {
    let pdf = warp.pdf(direction);
    match hemisphere {
        None => pdf as f32,
        Some(h) if h.contains(direction) => {
            let p = warp.hemisphere_probability(h);
            if p > 0.0 { (pdf / p) as f32 } else { 0.0 }
        }
        Some(_) => 0.0,
    }
}

/// The short `Debug` of a warp-based sampler: its type, name and probe size
/// (and whether the warp fell back to uniform), not the CDFs.
pub(crate) fn debug_warp_sampler(
    f: &mut std::fmt::Formatter<'_>,
    type_name: &str,
    name: &str,
    warp: &LatLongWarp,
) -> std::fmt::Result {
    let probe = warp.probe();
    f.debug_struct(type_name)
        .field("name", &name)
        .field("probe", &(probe.width(), probe.height()))
        .field("uniform", &warp.is_uniform())
        .finish_non_exhaustive()
}

/// A uniform `f64` in `[0, 1)` from the caller's RNG (53 bits).
#[inline]
pub fn uniform_f64(rng: &mut dyn rand::Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

#[cfg(test)]
mod tests;
