//! Polynomial kernels for the only transcendental functions the projection needs, on the reduced
//! ranges it needs them: the longitude in projection units `X = 4φ/π` from `(x, y)` (an `atan2`),
//! and `(sin, cos)` of `(k + t)·π/4` for integer `k` and `t ∈ [−1, 1]`.
//!
//! Why not `f64::atan2` / `f64::sin_cos`: those are general-range libm calls and dominate the cost
//! of `hash` and `center`; on these small ranges near-minimax polynomials (Chebyshev fits computed
//! with mpmath at 50 digits, truncation error ≤ 2.5·10⁻¹⁸ in exact arithmetic) reach within a few
//! ulp of the true values with a handful of multiply-adds and no call. Evaluated in f64 (against a
//! double-double reference, 2·10⁶ points, session 35): `X` within 3.4 ulp (1.9·10⁻¹⁶ absolute,
//! mostly the rounding of the coefficient 4/π), the quarter-π sine and cosine within 1.5 and 1.2
//! ulp, the octant's within 3.2·10⁻¹⁶ absolute: about 10⁻¹⁶ rad of direction. Accuracy versus libm
//! is checked in the unit tests below.

use core::f64::consts::FRAC_1_SQRT_2;

/// tan(π/8): the reduction threshold that keeps the atan argument within ±tan(π/8).
const TAN_PI_8: f64 = 0.41421356237309503;

/// (4/π)·atan(√s)/√s on s ∈ [0, tan²(π/8)], increasing powers of s; truncation error 1.6e-18
/// (with its coefficients rounded to f64, 3.3e-17: the rounding of 4/π).
const ATAN_X: [f64; 12] = [
    core::f64::consts::FRAC_2_PI * 2.0, // 4/π, as fitted
    -0.42441318157838487,
    0.2546479089462799,
    -0.18189136345129195,
    0.1414710558636348,
    -0.11574889314407025,
    0.09793816295200183,
    -0.08483533733777557,
    0.07444476661415464,
    -0.06410891559538259,
    0.04833886711631351,
    -0.022670535831656992,
];

/// sin(π√s/4)/√s on s ∈ [0, 1]; max abs error 2.5e-18.
const SIN_QUARTER_PI: [f64; 7] = [
    core::f64::consts::FRAC_PI_4, // the fit reproduces π/4 to the last bit
    -0.08074551218828054,
    0.002490394570188844,
    -3.657620415891387e-05,
    3.133616225433416e-07,
    -1.7571500746983935e-09,
    6.877360573166326e-12,
];

/// cos(π√s/4) on s ∈ [0, 1]; max abs error 3.0e-20.
const COS_QUARTER_PI: [f64; 8] = [
    1.0,
    -0.30842513753404244,
    0.01585434424381542,
    -0.00032599188692673765,
    3.590860446027952e-06,
    -2.4611364033652597e-08,
    1.1500512028217341e-10,
    -3.8581890073416675e-13,
];

/// Horner evaluation, written out so the compiler sees a fixed-length chain.
#[inline(always)]
fn horner<const N: usize>(c: &[f64; N], s: f64) -> f64 {
    let mut acc = c[N - 1];
    let mut i = N - 1;
    while i > 0 {
        i -= 1;
        acc = acc * s + c[i];
    }
    acc
}

/// Estrin evaluation of the degree-11 [`ATAN_X`] polynomial: the same value as Horner to within
/// rounding, but a dependency chain of ~5 multiply-adds instead of 11 (it sits on `hash`'s
/// critical path).
#[inline(always)]
fn atan_x_poly(s: f64) -> f64 {
    let c = &ATAN_X;
    let s2 = s * s;
    let s4 = s2 * s2;
    let p01 = c[0] + c[1] * s;
    let p23 = c[2] + c[3] * s;
    let p45 = c[4] + c[5] * s;
    let p67 = c[6] + c[7] * s;
    let p89 = c[8] + c[9] * s;
    let pab = c[10] + c[11] * s;
    let p03 = p01 + p23 * s2;
    let p47 = p45 + p67 * s2;
    let p8b = p89 + pab * s2;
    p03 + (p47 + p8b * s4) * s4
}

/// Octant assembly of `X = base + sign·u`, indexed by `(x < 0) << 2 | (y < 0) << 1 | (|y| > |x|)`.
#[cfg(test)]
const OCTANT_BASE: [f64; 8] = [0.0, 2.0, 8.0, 6.0, 4.0, 2.0, 4.0, 6.0];
const OCTANT_SIGN: [f64; 8] = [1.0, -1.0, -1.0, 1.0, -1.0, 1.0, 1.0, -1.0];

/// The longitude reduced to one octant, before the division: `atan2(y, x)` is
/// `OCTANT_BASE + OCTANT_SIGN·(offset + (4/π)·atan(num/den))`, `|num/den| ≤ tan(π/8)`.
/// Split from the final `atan` step (`Octant::finish` in the tests) so a caller can fuse
/// `num/den` with its own divisions.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Octant {
    /// Numerator of the reduced atan argument.
    pub num: f64,
    /// Denominator of the reduced atan argument; `> 0` (1 for the origin).
    pub den: f64,
    /// 1 when the argument was reduced by π/4, else 0.
    big: f64,
    idx: usize,
}

impl Octant {
    /// Octant reduction of the longitude of `(x, y)`; finite inputs only.
    #[inline]
    pub(crate) fn of(x: f64, y: f64) -> Self {
        let ax = x.abs();
        let ay = y.abs();
        let swap = ay > ax;
        let (lo, hi) = if swap { (ax, ay) } else { (ay, ax) };
        // atan(lo/hi) = π/4 + atan((lo − hi)/(lo + hi)) keeps the argument within ±tan(π/8).
        // `big` is 1.0 or 0.0 from a sign bit (copysign compiles to bit masks): random
        // directions take each side half the time, and the backend would turn a `bool`-based
        // select into a badly mispredicted branch. Products by 0/1 and sums with 0 are exact.
        let big = 0.5 - 0.5 * 1f64.copysign(TAN_PI_8 * hi - lo); // 0 when lo ≤ tan(π/8)·hi
        let num = lo - big * hi;
        let den = hi + big * lo;
        let den = if den > 0.0 { den } else { 1.0 };
        let idx = (usize::from(x < 0.0) << 2) | (usize::from(y < 0.0) << 1) | usize::from(swap);
        Self { num, den, big, idx }
    }

    /// `4φ/π ∈ [0, 8]` given `b = num/den` (computed by the caller).
    #[cfg(test)]
    #[inline]
    pub(crate) fn finish(self, b: f64) -> f64 {
        OCTANT_BASE[self.idx] + OCTANT_SIGN[self.idx] * self.reduced(b)
    }

    /// `(4/π)·atan(lo/hi) ∈ [0, 1]` given `b = num/den`.
    #[inline(always)]
    fn reduced(self, b: f64) -> f64 {
        self.big + b * atan_x_poly(b * b)
    }

    /// The quadrant `q = ⌊X/2⌋ mod 4` of `X = 4φ/π` and the offset `t = X − (2q + 1) ∈ [−1, 1)`,
    /// given `b = num/den`. Taken straight from the octant (no float → int → float round trip on
    /// the critical path, and no rounding of `X` itself); a point exactly on a quadrant boundary
    /// goes to the eastern quadrant at `t = −1`, as `⌊X/2⌋` would put it.
    #[inline]
    pub(crate) fn quadrant(self, b: f64) -> (u8, f64) {
        // Octants where X = base − u have t = 1 − u in quadrant base/2 − 1; the others
        // (X = base + u) have t = u − 1 in quadrant base/2.
        const QUADRANT: [u8; 8] = [0, 0, 3, 3, 1, 1, 2, 2];
        let sign = OCTANT_SIGN[self.idx];
        let mut q = QUADRANT[self.idx];
        let mut t = sign * (self.reduced(b) - 1.0);
        if t >= 1.0 {
            // u = 0 in a "base − u" octant: X = base exactly (a meridian φ = kπ/2).
            q += 1;
            t = -1.0;
        }
        (q & 3, t)
    }
}

/// `4φ/π ∈ [0, 8]` for the longitude φ = atan2(y, x) taken in `[0, 2π)`; 8 only for points a
/// rounding away below the `+x` half-plane. Finite inputs only; `(0, 0)` gives 0.
#[cfg(test)]
pub(crate) fn longitude_x(x: f64, y: f64) -> f64 {
    let o = Octant::of(x, y);
    o.finish(o.num / o.den)
}

/// `(sin, cos)` of `t·π/4` for `t ∈ [−1, 1]`.
#[inline(always)]
fn sin_cos_quarter_pi(t: f64) -> (f64, f64) {
    let s = t * t;
    (t * horner(&SIN_QUARTER_PI, s), horner(&COS_QUARTER_PI, s))
}

/// `(sin, cos)` of `(k + t)·π/4` for integer `k` (any `u32`, taken modulo 8) and `t ∈ [−1, 1]`.
#[inline]
pub(crate) fn sin_cos_octant(k: u32, t: f64) -> (f64, f64) {
    let (mut s, mut c) = sin_cos_quarter_pi(t);
    if k & 1 == 1 {
        // Rotate by π/4.
        (s, c) = ((s + c) * FRAC_1_SQRT_2, (c - s) * FRAC_1_SQRT_2);
    }
    match (k >> 1) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::{FRAC_PI_4, TAU};

    /// Deterministic points in [0, 1) (splitmix64).
    fn points(n: usize, mut state: u64) -> impl Iterator<Item = f64> {
        (0..n).map(move |_| {
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        })
    }

    #[test]
    fn longitude_matches_libm_atan2() {
        let mut worst = 0f64;
        let mut check = |x: f64, y: f64| {
            let mut phi = y.atan2(x);
            if phi < 0.0 {
                phi += TAU;
            }
            let ours = longitude_x(x, y) * FRAC_PI_4;
            // Compare on the circle: φ near 0 and near 2π are the same direction.
            let d = (ours - phi).abs();
            worst = worst.max(d.min((d - TAU).abs()));
        };
        for p in points(200_000, 1) {
            let a = p * TAU;
            check(a.cos(), a.sin());
            check(a.cos() * 1e-300, a.sin() * 1e-300);
        }
        for (x, y) in [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0), (1.0, 1.0)] {
            check(x, y);
            check(x, -y);
            check(-x, y);
        }
        assert!(worst < 2e-15, "worst longitude error {worst:e} rad");
        assert_eq!(longitude_x(1.0, 0.0), 0.0);
        assert_eq!(longitude_x(0.0, 1.0), 2.0);
        assert_eq!(longitude_x(-1.0, 0.0), 4.0);
        assert_eq!(longitude_x(0.0, -1.0), 6.0);
        assert_eq!(longitude_x(1.0, 1.0), 1.0);
        assert_eq!(longitude_x(0.0, 0.0), 0.0);
    }

    #[test]
    fn quadrant_and_offset_match_the_longitude() {
        let reference = |x: f64, y: f64| {
            let big_x = longitude_x(x, y);
            let q2 = (big_x * 0.5) as u32;
            ((q2 & 3) as u8, big_x - f64::from(2 * q2 + 1))
        };
        let check = |x: f64, y: f64| {
            let o = Octant::of(x, y);
            let (q, t) = o.quadrant(o.num / o.den);
            let (q_ref, t_ref) = reference(x, y);
            assert!((-1.0..1.0).contains(&t), "({x}, {y}): t = {t}");
            // Same quadrant and offset, or the same point named from the neighbouring quadrant
            // when X rounds onto a quadrant boundary.
            let same = q == q_ref && (t - t_ref).abs() < 4e-15;
            let wrapped = (q + 3) & 3 == q_ref && t < -1.0 + 4e-15 && t_ref > 1.0 - 4e-15;
            let wrapped_back = (q_ref + 3) & 3 == q && t_ref < -1.0 + 4e-15 && t > 1.0 - 4e-15;
            assert!(
                same || wrapped || wrapped_back,
                "({x}, {y}): {q} {t} vs {q_ref} {t_ref}"
            );
        };
        for p in points(100_000, 4) {
            let a = p * TAU;
            check(a.cos(), a.sin());
        }
        for (x, y) in [
            (1.0, 0.0),
            (0.0, 1.0),
            (-1.0, 0.0),
            (0.0, -1.0),
            (1.0, -1e-300),
        ] {
            check(x, y);
        }
        // Exact meridians φ = kπ/2 belong to the quadrant east of them, at t = −1.
        let at = |x: f64, y: f64| {
            let o = Octant::of(x, y);
            o.quadrant(o.num / o.den)
        };
        assert_eq!(at(1.0, 0.0), (0, -1.0));
        assert_eq!(at(0.0, 1.0), (1, -1.0));
        assert_eq!(at(-1.0, 0.0), (2, -1.0));
        assert_eq!(at(0.0, -1.0), (3, -1.0));
        assert_eq!(at(1.0, 1.0), (0, 0.0));
    }

    #[test]
    fn estrin_and_horner_agree() {
        for p in points(10_000, 3) {
            let s = p * TAN_PI_8 * TAN_PI_8;
            let (e, h) = (atan_x_poly(s), horner(&ATAN_X, s));
            assert!((e - h).abs() <= 4.0 * f64::EPSILON, "s = {s}: {e} vs {h}");
        }
    }

    #[test]
    fn octant_sin_cos_match_libm() {
        let mut worst_reduced = 0f64;
        let mut worst = 0f64;
        for p in points(100_000, 2) {
            let t = 2.0 * p - 1.0;
            let (s, c) = sin_cos_quarter_pi(t);
            let (s_ref, c_ref) = (t * FRAC_PI_4).sin_cos();
            worst_reduced = worst_reduced.max((s - s_ref).abs()).max((c - c_ref).abs());
            for k in 0..8u32 {
                let (s, c) = sin_cos_octant(k, t);
                // The reference's own argument (k + t)·π/4 carries up to ~4e-16 of rounding.
                let (s_ref, c_ref) = ((f64::from(k) + t) * FRAC_PI_4).sin_cos();
                worst = worst.max((s - s_ref).abs()).max((c - c_ref).abs());
            }
        }
        assert!(
            worst_reduced < 2.5e-16,
            "worst reduced sin/cos error {worst_reduced:e}"
        );
        assert!(worst < 1.5e-15, "worst sin/cos error {worst:e}");
        assert_eq!(sin_cos_octant(0, 0.0), (0.0, 1.0));
        assert_eq!(sin_cos_octant(2, 0.0), (1.0, -0.0));
    }
}
