//! The finest level of the importance map: a probe's luminance integrated
//! exactly over the overlap of every lat-long pixel with every HEALPix cell
//! (the resampling rule is in the parent module's doc).
//!
//! **Bands.** Each pixel row is cut at every HEALPix ring latitude inside it
//! into bands ([`Band`]). Every cell corner lies on a ring latitude, so
//! inside a band no two cell edges cross: cut along the band's middle ring,
//! the band's pieces (one per cell it meets, in each face) are the regions
//! between two consecutive edges, the same two at every latitude of the
//! band. A piece's energy is the exact integral of the row's luminance over
//! it: a difference of its two edges' integrals `∫ C(x_e(z)) dz`, where `C`
//! is the row's cumulative luminance integral along the row, piecewise
//! linear over the pixels and built once per (face, row) in f64. The
//! equatorial cell edges are lines in `(φ, z)`, the polar ones curves of
//! closed form (`splat_band`), and each integral is a weighted mean of `C`
//! over the texels the edge sweeps across the band, times the band's height.
//! Neither the bands nor the texels an edge sweeps are sampled: a cell gets
//! its exact share of every pixel it meets, up to rounding (a constant
//! probe's cells equal their solid angles to 2e-13, tested).
//!
//! **Work split.** The 12 base faces are disjoint blocks of the nested index,
//! so each face is one parallel task that owns its block: it walks the pixel
//! rows that meet the face and, along each band, only the `tt` interval
//! where the band lies in that face. No piece lists, no serial reduction, and
//! each block is summed in row order by one task, so the map is bit-identical
//! for any thread count. The same task then sums the face's pyramid.
//!
//! **Per piece.** Inside one face the cell edges along a ring are two
//! arithmetic progressions with the same step, so they alternate in a fixed
//! order, and the edge counters are the piece's local `(ix, iy)`: no point is
//! hashed and no edge compared with another. A piece costs O(1) plus the
//! texels its edges sweep within the band (one or two, except near the
//! poles, where a cell spans many pixels). Differences of the edges'
//! integrals carry a rounding error of order `ε·C`, so a cell beside a hot
//! pixel in the same row may receive `~1e-16` of its energy; a difference
//! below 0 is dropped.
//!
//! **Cost** (`cargo bench --bench importance`): see README's performance
//! section.

use super::cells;
use crate::probe::Probe;
use rayon::prelude::*;
use std::f64::consts::PI;

/// `⌊x⌋` as an integer, for finite |x| < 2⁵¹: rounding by adding 1.5·2⁵²
/// and reading the mantissa, then stepping down if it rounded up. Cheaper
/// than `f64::floor` (a libm call on the x86-64 baseline) or a saturating
/// `as i64` cast, and these run several times per piece.
#[inline(always)]
fn floor_i64(x: f64) -> i64 {
    const MAGIC: f64 = 6_755_399_441_055_744.0;
    let r = (x + MAGIC).to_bits() as i64 - MAGIC.to_bits() as i64;
    r - ((r as f64) > x) as i64
}

/// One band of a pixel row: the part between two consecutive split
/// latitudes, which are the row's two edges and every HEALPix ring latitude
/// of the map's depth inside it. Every cell corner lies on a ring latitude,
/// so inside a band no two cell edges cross, no edge begins or ends, and
/// the cut of the band's middle ring into pieces holds at every latitude of
/// the band: each piece is a region between two edges, and its energy the
/// exact integral of the row's luminance over it.
#[derive(Clone, Copy, Debug)]
struct Band {
    /// `(z, sin θ)` at the band's top edge (smaller θ), middle and bottom.
    top: (f64, f64),
    mid: (f64, f64),
    bottom: (f64, f64),
    /// `cos θ_top − cos θ_bottom > 0`, computed without cancellation.
    dz: f64,
}

impl Band {
    /// The band between colatitudes `ta < tb`.
    fn between(ta: f64, tb: f64) -> Self {
        let at = |theta: f64| {
            let (sin_theta, z) = theta.sin_cos();
            (z, sin_theta.max(0.0))
        };
        Band {
            top: at(ta),
            mid: at(0.5 * (ta + tb)),
            bottom: at(tb),
            dz: 2.0 * (0.5 * (ta + tb)).sin() * (0.5 * (tb - ta)).sin(),
        }
    }
}

/// The bands of every pixel row, row-major, and where each row's bands
/// start (`starts[j]..starts[j + 1]`).
fn bands_table(height: usize, depth: u8) -> (Vec<Band>, Vec<usize>) {
    let n = (1u64 << depth) as f64;
    // Vertex latitudes θ of rings 1..4N−1, ascending.
    let ring_theta: Vec<f64> = (1..4 * (1u64 << depth))
        .map(|i| {
            let i = i as f64;
            // θ from z where z is exact, from 1 − |z| = i²/(3N²) in the caps
            // (z itself loses the small rings' latitudes near the poles).
            if i <= n {
                2.0 * (i / (6.0f64.sqrt() * n)).asin()
            } else if i < 3.0 * n {
                (4.0 / 3.0 - 2.0 * i / (3.0 * n)).clamp(-1.0, 1.0).acos()
            } else {
                let k = 4.0 * n - i;
                PI - 2.0 * (k / (6.0f64.sqrt() * n)).asin()
            }
        })
        .collect();
    let mut out = Vec::new();
    let mut starts = vec![0];
    let mut edges = Vec::new();
    for j in 0..height {
        let (t0, t1) = (
            PI * j as f64 / height as f64,
            PI * (j + 1) as f64 / height as f64,
        );
        let inside =
            ring_theta.partition_point(|&t| t <= t0)..ring_theta.partition_point(|&t| t < t1);
        edges.clear();
        edges.push(t0);
        edges.extend_from_slice(&ring_theta[inside]);
        edges.push(t1);
        for pair in edges.windows(2) {
            let (ta, tb) = (pair[0], pair[1]);
            if tb > ta {
                out.push(Band::between(ta, tb));
            }
        }
        starts.push(out.len());
    }
    (out, starts)
}

/// Where a ring lies inside one base face: a `tt` interval and how to find
/// the local cell of a point in it.
#[derive(Clone, Copy, Debug)]
enum FaceRing {
    /// `|z| ≤ 2/3`: edges are the lines `nside(0.5 + tt ∓ 0.75 z) ∈ ℤ`.
    Equatorial {
        lo: f64,
        hi: f64,
        /// `d lo / dz` and `d hi / dz` (±0.75: the face's edges are cell
        /// edges of the two families).
        lo_slope: f64,
        hi_slope: f64,
        /// The `z` the interval is for.
        z: f64,
        /// `nside · 0.75 z`.
        t2: f64,
        /// The face's first `jp` and `jm` line indices (`ifp·nside`, `ifm·nside`).
        jp0: i64,
        jm0: i64,
    },
    /// `|z| > 2/3`: the face is the quadrant `[lo, lo + 1]`; edges at
    /// `tp·tmp ∈ ℤ` and `(1 − tp)·tmp ∈ ℤ`.
    Polar { lo: f64, tmp: f64, north: bool },
}

impl FaceRing {
    /// The part of the ring `(z, sin θ)` inside `face`, if any. Shared
    /// boundaries between faces are computed by the same expression, so the
    /// faces' intervals tile the ring.
    fn new(face: u8, z: f64, sin_theta: f64, nside: f64) -> Option<Self> {
        let row = face / 4;
        let g = (face % 4) as f64;
        let c = 0.75 * z.abs();
        let n = nside as i64;
        let gi = (face % 4) as i64;
        let polar = z.abs() > 2.0 / 3.0;
        let polar_ring = |north| FaceRing::Polar {
            lo: g,
            tmp: nside * 3f64.sqrt() * sin_theta / (1.0 + z.abs()).sqrt(),
            north,
        };
        let equatorial = |lo: f64, hi: f64, ifp: i64, ifm: i64| {
            // `lo` and `hi` move with `c = 0.75|z|` by ∓1 or ±1.
            let dc = 0.75 * z.signum();
            let (lo_slope, hi_slope) = if row == 1 { (dc, -dc) } else { (-dc, dc) };
            (hi > lo).then_some(FaceRing::Equatorial {
                lo,
                hi,
                lo_slope,
                hi_slope,
                z,
                t2: nside * (z * 0.75),
                jp0: ifp * n,
                jm0: ifm * n,
            })
        };
        match row {
            0 if z > 0.0 => {
                if polar {
                    Some(polar_ring(true))
                } else {
                    equatorial((g + 0.5) - c, (g + 0.5) + c, gi, gi + 1)
                }
            }
            1 if !polar => equatorial((g - 0.5) + c, (g + 0.5) - c, gi, gi),
            2 if z < 0.0 => {
                if polar {
                    Some(polar_ring(false))
                } else {
                    equatorial((g + 0.5) - c, (g + 0.5) + c, gi + 1, gi)
                }
            }
            _ => None,
        }
    }

    #[cfg(test)]
    fn interval(&self) -> (f64, f64) {
        match *self {
            FaceRing::Equatorial { lo, hi, .. } => (lo, hi),
            FaceRing::Polar { lo, .. } => (lo, lo + 1.0),
        }
    }

    /// The interval at another `z` of the same band, where the face's
    /// edges are the same lines (a polar face's are meridians).
    fn interval_at(&self, z_other: f64) -> (f64, f64) {
        match *self {
            FaceRing::Equatorial {
                lo,
                hi,
                lo_slope,
                hi_slope,
                z,
                ..
            } => (lo + lo_slope * (z_other - z), hi + hi_slope * (z_other - z)),
            FaceRing::Polar { lo, .. } => (lo, lo + 1.0),
        }
    }
}

/// A pixel row's cumulative luminance integral over the texels one face
/// needs. Positions are in the local texel coordinate
/// `x = (tt − tt_base)·w/4 − k0`: it increases with `tt`, texel `lum[m]`
/// covers `x ∈ [m, m + 1)`, and `p = x + k0 ∈ [k, k + 1)` is probe texel
/// `(−k−1) mod w` (the row runs against `tt`).
struct RowCumulative {
    tt_base: f64,
    scale: f64,
    /// `p`-index of `lum[0]`.
    k0: i64,
    /// `prefix[m] = Σ_{i<m} lum[i]`, one longer than `lum`.
    prefix: Vec<f64>,
    lum: Vec<f64>,
    /// `lum.len() − 1`, the largest `x` [`Self::at`] accepts.
    x_max: f64,
}

impl RowCumulative {
    fn new(tt_base: f64, width: usize) -> Self {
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
    fn x(&self, tt: f64) -> f64 {
        (tt - self.tt_base) * self.scale - self.k0 as f64
    }

    /// Loads the texels covering `tt ∈ [lo, hi]` of `row`, and one more on
    /// each side; returns their sum.
    fn load(&mut self, row: &[f32], lo: f64, hi: f64) -> f64 {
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
    /// pads a texel on each side, so the clamp never acts on the `x` the
    /// splat asks for; it makes the conversion below sound.
    #[inline(always)]
    fn at(&self, x: f64) -> f64 {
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
        let (mut m, mut p) = self.texel(a);
        let (last, b) = self.texel(b);
        let (mut sum, mut length) = (0.0, 0.0);
        loop {
            let q = if m < last { (m + 1) as f64 } else { b };
            if q > p {
                sum += (q - p) * (self.prefix[m] + self.lum[m] * (0.5 * (p + q) - m as f64));
                length += q - p;
            }
            if m >= last {
                break;
            }
            p = q;
            m += 1;
        }
        if length > 0.0 {
            sum / length
        } else {
            self.at(a)
        }
    }

    /// `∫ C(x(z)) dz` over a band of height `dz`, for an edge that runs
    /// linearly in `z` from `x = a` at one end of the band to `b` at the
    /// other: `dz` times the mean of `C` over the span.
    fn linear_edge(&self, a: f64, b: f64, dz: f64) -> f64 {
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
    fn polar_edge(&self, origin: f64, ascending: bool, ya: f64, yb: f64) -> f64 {
        let (xa, xb) = if ascending {
            (origin + ya, origin + yb)
        } else {
            (origin - yb, origin - ya)
        };
        let (mut m, mut p) = self.texel(xa);
        let (last, xb) = self.texel(xb);
        let (mut sum, mut weight) = (0.0, 0.0);
        loop {
            let q = if m < last { (m + 1) as f64 } else { xb };
            if q > p {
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
            }
            if m >= last {
                break;
            }
            p = q;
            m += 1;
        }
        if weight > 0.0 {
            sum / weight
        } else {
            self.at(xa)
        }
    }
}

/// Local nested index of `(ix, iy)` (`ix` in the even bits), both < 2¹².
#[inline(always)]
fn interleave(ix: i64, iy: i64) -> usize {
    (cells::spread12(ix as u32) | (cells::spread12(iy as u32) << 1)) as usize
}

/// A cell edge of a polar face, for [`splat_band`].
#[derive(Clone, Copy)]
enum PolarEdge {
    /// The face's own edge at `x`: a meridian.
    Fixed(f64),
    /// The ascending edge `tp = k/tmp`.
    Ascending(i64),
    /// The descending edge `tp = 1 − k/tmp`.
    Descending(i64),
}

/// Adds one band's pieces inside one face to the face's block. The band's
/// middle ring (`ring`) gives the order of the edges along it and each
/// piece's cell, as a ring at that latitude would be cut; the band has no
/// crossing of edges (see [`Band`]), so every piece is the region between
/// the same two edges at every latitude of the band. A piece's energy is
/// `weight · (G_right − G_left)`, where `G_e = ∫_band C(x_e(z)) dz` for an
/// edge at `x_e(z)`, exact for the piecewise linear `C`: differences of the
/// edges' integrals, as a ring's pieces are differences of `C`. The edge
/// counters also give each piece's cell: between two edges the line indices
/// `jp`, `jm` are the next edges' indices minus one (equatorial), or the
/// ascending edges passed and the next descending one (polar), so no point is
/// hashed. Edges are placed in the row's local texel coordinate `x`.
///
/// **The edges' integrals.** An equatorial edge (and an equatorial face's
/// own edge) is a line in `(x, z)`, so `G` is `dz` times the mean of `C`
/// over the span it sweeps. A polar edge `tp = k/tmp` lies at
/// `y = x − x_lo = scale·k/tmp` with `1 − |z| = tmp²/(3N²)`, so that
/// `dz = 2(scale·k)²/(3N²) · dy/y³` and `G = 2(scale·k)²/(3N²) ∫ C dy/y³`
/// over the `y` it sweeps: `dz` times the mean of `C` weighted by `1/y³`
/// ([`RowCumulative::polar_edge`]); a descending edge the same from
/// `x_top`. A polar face's own edges are meridians: `G = C(x)·dz`. Both
/// means are taken with the weights they divide by, so that `G` of an edge
/// that sweeps no texel edge is `dz·C` exactly however thin the band, and
/// the pieces of a constant row come out as their exact areas.
#[inline]
fn splat_band(
    block: &mut [f64],
    ring: FaceRing,
    row: &RowCumulative,
    band: &Band,
    weight: f64,
    nside: f64,
    nmax: i64,
) {
    let dz = band.dz;
    let mut add = |e: f64, ix: i64, iy: i64| {
        if e > 0.0 {
            block[interleave(ix, iy)] += e * weight;
        }
    };
    match ring {
        FaceRing::Equatorial {
            lo,
            hi,
            t2,
            jp0,
            jm0,
            ..
        } => {
            // Edge families: tt = kp/nside − s_p and tt = km/nside − s_m,
            // i.e. x = kp·dx − c_p and x = km·dx − c_m, with
            // s_p = 0.5 − 0.75z and s_m = 0.5 + 0.75z.
            let inv = 1.0 / nside;
            let s_p = 0.5 - t2 * inv;
            let s_m = 0.5 + t2 * inv;
            let dx = inv * row.scale;
            let c_of = |s: f64| (s + row.tt_base) * row.scale + row.k0 as f64;
            let (c_p, c_m) = (c_of(s_p), c_of(s_m));
            let (z_top, z_bottom) = (band.top.0, band.bottom.0);
            let (cp_top, cp_bottom) = (c_of(0.5 - 0.75 * z_top), c_of(0.5 - 0.75 * z_bottom));
            let (cm_top, cm_bottom) = (c_of(0.5 + 0.75 * z_top), c_of(0.5 + 0.75 * z_bottom));
            let (lo_top, hi_top) = ring.interval_at(z_top);
            let (lo_bottom, hi_bottom) = ring.interval_at(z_bottom);
            let (hi_a, hi_b) = (row.x(hi_top), row.x(hi_bottom));
            let mut kp = floor_i64((lo + s_p) * nside) + 1;
            let mut km = floor_i64((lo + s_m) * nside) + 1;
            let (mut kp_f, mut km_f) = (kp as f64, km as f64);
            let (mut t, hi) = (row.x(lo), row.x(hi));
            let mut g_prev = row.linear_edge(row.x(lo_top), row.x(lo_bottom), dz);
            // Adds the piece from `t` to the edge at `edge` (at the band's
            // middle; `a` and `b` at its ends), cut at `hi`, to cell
            // `(ix, iy)`; true once `hi` is reached.
            let mut piece = |edge: f64, a: f64, b: f64, ix: i64, iy: i64| {
                let last = edge >= hi;
                let (edge, a, b) = if last { (hi, hi_a, hi_b) } else { (edge, a, b) };
                if edge > t {
                    let g = row.linear_edge(a, b, dz);
                    add(g - g_prev, ix, iy);
                    g_prev = g;
                    t = edge;
                }
                last
            };
            // Both families step by dx and the first edges of both lie in
            // (lo, lo + dx], so they alternate in a fixed order along the
            // ring: no comparison per edge. (A rounding-level swap only
            // moves an ulp-wide sliver to the neighbouring cell.)
            let ix_of = |km: i64| (km - 1 - jm0).clamp(0, nmax);
            let iy_of = |kp: i64| (nmax - (kp - 1 - jp0)).clamp(0, nmax);
            let p_edge = |kp_f: f64, km: i64, kp: i64| {
                let at = kp_f * dx;
                (at - c_p, at - cp_top, at - cp_bottom, ix_of(km), iy_of(kp))
            };
            let m_edge = |km_f: f64, km: i64, kp: i64| {
                let at = km_f * dx;
                (at - c_m, at - cm_top, at - cm_bottom, ix_of(km), iy_of(kp))
            };
            if kp_f * dx - c_p <= km_f * dx - c_m {
                loop {
                    let (e, a, b, ix, iy) = p_edge(kp_f, km, kp);
                    if piece(e, a, b, ix, iy) {
                        break;
                    }
                    kp += 1;
                    kp_f += 1.0;
                    let (e, a, b, ix, iy) = m_edge(km_f, km, kp);
                    if piece(e, a, b, ix, iy) {
                        break;
                    }
                    km += 1;
                    km_f += 1.0;
                }
            } else {
                loop {
                    let (e, a, b, ix, iy) = m_edge(km_f, km, kp);
                    if piece(e, a, b, ix, iy) {
                        break;
                    }
                    km += 1;
                    km_f += 1.0;
                    let (e, a, b, ix, iy) = p_edge(kp_f, km, kp);
                    if piece(e, a, b, ix, iy) {
                        break;
                    }
                    kp += 1;
                    kp_f += 1.0;
                }
            }
        }
        FaceRing::Polar { lo, tmp, north } => {
            // Ascending edges at tp = ka/tmp, descending at tp = 1 − kb/tmp,
            // for integers 1 ≤ k ≤ k_max, the largest integer below tmp.
            let k_max = (-floor_i64(-tmp) - 1).max(0);
            let dx = if tmp > 0.0 { row.scale / tmp } else { 0.0 };
            let x_lo = row.x(lo);
            let x_top = x_lo + row.scale;
            // `tmp` at the band's ends, the smaller one nearer the pole;
            // both within [k_max, k_max + 1] (up to rounding), so at least
            // 1 wherever there is an edge.
            let tmp_at = |(z, sin_theta): (f64, f64)| {
                nside * 3f64.sqrt() * sin_theta / (1.0 + z.abs()).sqrt()
            };
            let (ta, tb) = (tmp_at(band.top), tmp_at(band.bottom));
            let (tmp_near, tmp_far) = if ta <= tb { (ta, tb) } else { (tb, ta) };
            let at_middle = |edge: PolarEdge| match edge {
                PolarEdge::Fixed(x) => x,
                PolarEdge::Ascending(k) => x_lo + k as f64 * dx,
                PolarEdge::Descending(k) => x_top - k as f64 * dx,
            };
            let integral = |edge: PolarEdge| match edge {
                PolarEdge::Fixed(x) => row.at(x) * dz,
                PolarEdge::Ascending(k) | PolarEdge::Descending(k) => {
                    let ascending = matches!(edge, PolarEdge::Ascending(_));
                    let origin = if ascending { x_lo } else { x_top };
                    let y = row.scale * k as f64;
                    dz * row.polar_edge(origin, ascending, y / tmp_far, y / tmp_near.max(1.0))
                }
            };
            let mut t = x_lo;
            let mut g_prev = integral(PolarEdge::Fixed(x_lo));
            let mut piece = |edge: PolarEdge, jp: i64, jm: i64| {
                let mut at = at_middle(edge);
                let edge = if at >= x_top {
                    at = x_top;
                    PolarEdge::Fixed(x_top)
                } else {
                    edge
                };
                if at > t {
                    let g = integral(edge);
                    let (jp, jm) = (jp.clamp(0, nmax), jm.clamp(0, nmax));
                    let (ix, iy) = if north {
                        (nmax - jm, nmax - jp)
                    } else {
                        (jp, jm)
                    };
                    add(g - g_prev, ix, iy);
                    g_prev = g;
                    t = at;
                }
            };
            // Both families have k_max edges, dx apart, and the first
            // descending edge (tp = (tmp − k_max)/tmp ≤ 1/tmp) comes no later
            // than the first ascending one, so they alternate descending,
            // ascending, … and the piece's cell is (jp, jm) = (ka − 1, kb).
            let (mut ka, mut kb) = (1i64, k_max);
            for _ in 0..k_max {
                piece(PolarEdge::Descending(kb), ka - 1, kb);
                kb -= 1;
                piece(PolarEdge::Ascending(ka), ka - 1, kb);
                ka += 1;
            }
            piece(PolarEdge::Fixed(x_top), ka - 1, kb);
        }
    }
}

/// One face's block of the finest level: every row that meets the face, every
/// band's part of it inside the face.
fn splat_face(
    face: u8,
    block: &mut [f64],
    probe: &Probe,
    depth: u8,
    bands: &[Band],
    starts: &[usize],
) {
    let (w, h) = (probe.width(), probe.height());
    let lum = probe.luminances();
    let nside = (1u64 << depth) as f64;
    let nmax = (1i64 << depth) - 1;
    // Solid angle per texel of longitude and unit of z.
    let weight = 2.0 * PI / w as f64;
    // HEALPix longitude along a row: φ_h = π − φ_world and φ_world = 2πu − 2π·turns,
    // so tt = φ_h/(π/2) = 2 + 4·turns − 4u (unwrapped).
    let mut row_c = RowCumulative::new(2.0 + 4.0 * probe.rotation_turns(), w);
    let mut rings: Vec<Option<FaceRing>> = Vec::new();
    for j in 0..h {
        let row_bands = &bands[starts[j]..starts[j + 1]];
        rings.clear();
        rings.extend(
            row_bands
                .iter()
                .map(|b| FaceRing::new(face, b.mid.0, b.mid.1, nside)),
        );
        // The texels the face's intervals reach anywhere in the row's bands
        // (an equatorial face's widen or narrow across a band).
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (b, r) in row_bands.iter().zip(&rings) {
            if let Some(r) = r {
                for z in [b.top.0, b.mid.0, b.bottom.0] {
                    let (a, c) = r.interval_at(z);
                    lo = lo.min(a);
                    hi = hi.max(c);
                }
            }
        }
        if lo > hi || row_c.load(&lum[j * w..(j + 1) * w], lo, hi) <= 0.0 {
            continue;
        }
        for (b, r) in row_bands.iter().zip(&rings) {
            if let Some(ring) = *r {
                splat_band(block, ring, &row_c, b, weight, nside, nmax);
            }
        }
    }
}

/// Every level `0..=depth` (≤ 12): the energy `∫_cell L dω` of every cell,
/// in nested order, `levels[d]` at depth `d`. Each face's task splats its
/// finest block and then sums its own pyramid (a face's cells are one block
/// at every depth), while the block is still in cache.
pub(super) fn levels(probe: &Probe, depth: u8) -> Vec<Vec<f64>> {
    let mut levels: Vec<Vec<f64>> = (0..=depth)
        .map(|d| vec![0.0f64; 12usize << (2 * d as u32)])
        .collect();
    // faces[f][d] = face f's block of level d.
    let mut faces: Vec<Vec<&mut [f64]>> = (0..12).map(|_| Vec::new()).collect();
    for level in levels.iter_mut() {
        let per_face = level.len() / 12;
        for (blocks, block) in faces.iter_mut().zip(level.chunks_mut(per_face)) {
            blocks.push(block);
        }
    }
    let (bands, starts) = bands_table(probe.height(), depth);
    faces
        .into_par_iter()
        .enumerate()
        .for_each(|(face, mut blocks)| {
            splat_face(
                face as u8,
                blocks[depth as usize],
                probe,
                depth,
                &bands,
                &starts,
            );
            for d in (0..depth as usize).rev() {
                let (coarse, fine) = blocks.split_at_mut(d + 1);
                for (parent, c) in coarse[d].iter_mut().zip(fine[0].chunks_exact(4)) {
                    *parent = (c[0] + c[1]) + (c[2] + c[3]);
                }
            }
        });
    levels
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn floor_matches_std() {
        for x in [
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            2.999_999_999,
            -2.000_000_001,
            1e15 + 0.5,
            -1e15 - 0.5,
        ] {
            assert_eq!(floor_i64(x), x.floor() as i64, "{x}");
        }
        let mut x = -1000.0;
        while x < 1000.0 {
            assert_eq!(floor_i64(x), x.floor() as i64, "{x}");
            x += 0.123_456_789;
        }
    }

    #[test]
    fn face_intervals_tile_every_ring() {
        for depth in [0u8, 3, 8] {
            let nside = (1u64 << depth) as f64;
            for zi in 0..97 {
                let theta = PI * (zi as f64 + 0.5) / 97.0;
                let (s, z) = theta.sin_cos();
                let mut parts: Vec<(f64, f64)> = (0..12)
                    .filter_map(|f| FaceRing::new(f, z, s, nside))
                    .map(|r| r.interval())
                    .map(|(a, b)| {
                        if a < -0.25 {
                            (a + 4.0, b + 4.0)
                        } else {
                            (a, b)
                        }
                    })
                    .collect();
                parts.sort_by(|a, b| a.0.total_cmp(&b.0));
                let total: f64 = parts.iter().map(|(a, b)| b - a).sum();
                assert!((total - 4.0).abs() < 1e-12, "z {z}: {total}");
                for pair in parts.windows(2) {
                    assert!((pair[0].1 - pair[1].0).abs() < 1e-12, "z {z}: {parts:?}");
                }
            }
        }
    }

    #[test]
    fn pieces_land_in_the_cell_the_hash_gives() {
        // A single-texel-wide bright column per face-ring piece check: for
        // every face and ring, the local cell of a point inside the face's
        // interval equals the nested hash of that point.
        for depth in [0u8, 2, 7] {
            let nside = (1u64 << depth) as f64;
            let nmax = (1i64 << depth) - 1;
            for zi in 0..61 {
                let theta = PI * (zi as f64 + 0.31) / 61.0;
                let (s, z) = theta.sin_cos();
                for face in 0..12u8 {
                    let Some(ring) = FaceRing::new(face, z, s, nside) else {
                        continue;
                    };
                    let (lo, hi) = ring.interval();
                    for f in [0.013, 0.29, 0.5, 0.77, 0.991] {
                        let tt = lo + f * (hi - lo);
                        // Splat a unit of energy at tt through a one-texel row.
                        let mut block = vec![0.0; 1usize << (2 * depth)];
                        let width = 4096usize;
                        let mut row_c = RowCumulative::new(0.0, width);
                        let mut row = vec![0.0f32; width];
                        let p = tt * width as f64 / 4.0;
                        row[(-(p.floor() as i64) - 1).rem_euclid(width as i64) as usize] = 1.0;
                        row_c.load(&row, lo, hi);
                        // A band a hair thick about the ring.
                        let band = Band::between(theta - 1e-9, theta + 1e-9);
                        splat_band(&mut block, ring, &row_c, &band, 1.0, nside, nmax);
                        let local = block.iter().position(|&e| e > 0.0).expect("energy");
                        let want = cells::hash_z_phi(depth, z, s, tt * FRAC_PI_2);
                        let got = ((face as u64) << (2 * depth)) | local as u64;
                        // The texel may straddle a cell edge: then the hash of
                        // tt is one of the cells that received energy.
                        let received: Vec<u64> = block
                            .iter()
                            .enumerate()
                            .filter(|(_, e)| **e > 0.0)
                            .map(|(i, _)| ((face as u64) << (2 * depth)) | i as u64)
                            .collect();
                        assert!(
                            received.contains(&want),
                            "depth {depth} face {face} z {z} tt {tt}: {got} {received:?} vs {want}"
                        );
                    }
                }
            }
        }
    }
}
