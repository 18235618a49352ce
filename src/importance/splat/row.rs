//! A pixel row's cumulative luminance integral `C` along the row, and the
//! exact integrals of it along cell edges that the splat's pieces are
//! differences of.

use super::floor_i64;

/// A pixel row's cumulative luminance integral over the texels one face
/// needs. Positions are in the local texel coordinate
/// `x = (tt − tt_base)·w/4 − k0`: it increases with `tt`, texel `lum[m]`
/// covers `x ∈ [m, m + 1)`, and `p = x + k0 ∈ [k, k + 1)` is probe texel
/// `(−k−1) mod w` (the row runs against `tt`).
pub(super) struct RowCumulative {
    pub(super) tt_base: f64,
    pub(super) scale: f64,
    /// `p`-index of `lum[0]`.
    pub(super) k0: i64,
    /// `prefix[m] = Σ_{i<m} lum[i]`, one longer than `lum`.
    prefix: Vec<f64>,
    lum: Vec<f64>,
    /// `lum.len() − 1`, the largest `x` [`Self::at`] accepts.
    x_max: f64,
}

impl RowCumulative {
    pub(super) fn new(tt_base: f64, width: usize) -> Self {
        Self {
            tt_base,
            scale: width as f64 / 4.0,
            k0: 0,
            prefix: Vec::with_capacity(width + 3),
            lum: Vec::with_capacity(width + 2),
            x_max: 0.0,
        }
    }

    /// The local coordinate of `tt`.
    #[inline(always)]
    pub(super) fn x(&self, tt: f64) -> f64 {
        (tt - self.tt_base) * self.scale - self.k0 as f64
    }

    /// Loads the texels covering `tt ∈ [lo, hi]` of `row`, and one more on
    /// each side; returns their sum.
    pub(super) fn load(&mut self, row: &[f32], lo: f64, hi: f64) -> f64 {
        let w = row.len() as i64;
        let p = |tt: f64| (tt - self.tt_base) * self.scale;
        self.k0 = floor_i64(p(lo)) - 1;
        let n = (floor_i64(p(hi)) + 2 - self.k0) as usize;
        self.lum.resize(n, 0.0);
        self.prefix.resize(n + 1, 0.0);
        // Texel of p-index k is (−k−1) mod w: walk it down with a wrap
        // instead of a division per texel.
        let mut texel = (-self.k0 - 1).rem_euclid(w) as usize;
        let mut sum = 0.0;
        for (l, next) in self.lum.iter_mut().zip(&mut self.prefix[1..]) {
            *l = row[texel] as f64;
            sum += *l;
            *next = sum;
            texel = if texel == 0 { row.len() - 1 } else { texel - 1 };
        }
        self.x_max = (n - 1) as f64;
        sum
    }

    /// `C(x) = ∫ L dx` from the first loaded texel's left edge. Monotone in
    /// floating point: `prefix[m] + lum[m]·f` with `f = x − ⌊x⌋ ∈ [0, 1)`
    /// (exact) never exceeds `prefix[m + 1] = prefix[m] + lum[m]`. `load`
    /// pads a texel before the span and the rest of the last texel's after
    /// it (`x_max` is that texel's left edge, and its `lum` is not read past
    /// it), so the clamp never acts on the `x` the splat asks for (a review
    /// counted none over many shapes); it makes the conversion below sound.
    #[inline(always)]
    pub(super) fn at(&self, x: f64) -> f64 {
        // `max` maps NaN to 0, so `x` is finite and in [0, x_max].
        let x = x.max(0.0).min(self.x_max);
        // SAFETY: x is finite, ≥ 0 and ≤ x_max < 2⁶³, so the truncation is
        // representable.
        let m = unsafe { x.to_int_unchecked::<i64>() };
        let f = x - m as f64;
        let m = m as usize;
        self.prefix[m] + self.lum[m] * f
    }
}

impl RowCumulative {
    /// The texel holding `x` (clamped to the loaded ones), and `x` clamped.
    #[inline(always)]
    fn texel(&self, x: f64) -> (usize, f64) {
        let x = x.max(0.0).min(self.x_max);
        // SAFETY: as in `at`.
        let m = unsafe { x.to_int_unchecked::<i64>() } as usize;
        (m, x)
    }

    /// The mean of `C` over `[a, b]` (`a ≤ b`; `C(a)` if they are equal):
    /// texel by texel, where `C` is linear, each texel's part as its length
    /// times `C` at its middle, divided by the sum of those lengths. A
    /// weighted mean of values of `C` with the weights it is divided by, so
    /// it stays between them however thin the span (dividing by `b − a`
    /// instead erred by `ε·x / (b − a)` on thin bands).
    fn mean(&self, a: f64, b: f64) -> f64 {
        let (mut sum, mut length) = (0.0, 0.0);
        self.for_each_segment(a, b, |m, p, q| {
            sum += (q - p) * (self.prefix[m] + self.lum[m] * (0.5 * (p + q) - m as f64));
            length += q - p;
        });
        if length > 0.0 {
            sum / length
        } else {
            self.at(a)
        }
    }

    /// Calls `f(m, p, q)` for each texel `m` that `[a, b]` (`a ≤ b`, both
    /// clamped to the loaded texels) meets with positive length, `[p, q]`
    /// being its part, in order.
    #[inline(always)]
    fn for_each_segment(&self, a: f64, b: f64, mut f: impl FnMut(usize, f64, f64)) {
        let (mut m, mut p) = self.texel(a);
        let (last, b) = self.texel(b);
        loop {
            let q = if m < last { (m + 1) as f64 } else { b };
            if q > p {
                f(m, p, q);
            }
            if m >= last {
                break;
            }
            p = q;
            m += 1;
        }
    }

    /// `∫ C(x(z)) dz` over a band of height `dz`, for an edge that runs
    /// linearly in `z` from `x = a` at one end of the band to `b` at the
    /// other: `dz` times the mean of `C` over the span.
    pub(super) fn linear_edge(&self, a: f64, b: f64, dz: f64) -> f64 {
        let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
        dz * self.mean(lo, hi)
    }

    /// The mean of `C(x)` weighted by `1/y³` over `y ∈ [ya, yb]`
    /// (`0 < ya ≤ yb`), where `x = origin + y` (`ascending`) or
    /// `x = origin − y`: a polar cell edge's band integral over `dz` (see
    /// `splat_band`). Texel by texel, `C` is linear in `y`,
    /// `c0 + c1·(y − ys)` on `[ys, ye]`, and its integral against `1/y³` is
    /// `c0·w0 + c1·w1` with `w0 = d·(ys + ye)/(2ys²ye²) = ∫ dy/y³` and
    /// `w1 = d²/(2·ys·ye²)`, `d = ye − ys`, written so that no term cancels
    /// when `d` is small; the sum is divided by the `w0`s' own sum, as in
    /// [`Self::mean`].
    pub(super) fn polar_edge(&self, origin: f64, ascending: bool, ya: f64, yb: f64) -> f64 {
        let (xa, xb) = if ascending {
            (origin + ya, origin + yb)
        } else {
            (origin - yb, origin - ya)
        };
        let (mut sum, mut weight) = (0.0, 0.0);
        self.for_each_segment(xa, xb, |m, p, q| {
            let l = self.lum[m];
            let c = |x: f64| self.prefix[m] + l * (x - m as f64);
            // The segment's end nearer the origin is `ys`.
            let (ys, ye, c0, c1) = if ascending {
                (p - origin, q - origin, c(p), l)
            } else {
                (origin - q, origin - p, c(q), -l)
            };
            if ys > 0.0 {
                let d = ye - ys;
                let ye2 = ye * ye;
                let w0 = d * (ys + ye) / (2.0 * ys * ys * ye2);
                let w1 = d * d / (2.0 * ys * ye2);
                sum += c0 * w0 + c1 * w1;
                weight += w0;
            }
        });
        if weight > 0.0 {
            sum / weight
        } else {
            self.at(xa)
        }
    }
}
