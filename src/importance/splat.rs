//! The finest level of the importance map: a probe's luminance cut exactly
//! along rings of constant `z` at every HEALPix cell edge and added, piece by
//! piece, to the cells it overlaps (the resampling rule is in the parent
//! module's doc).
//!
//! **Work split.** The 12 base faces are disjoint blocks of the nested index,
//! so each face is one parallel task that owns its block: it walks the pixel
//! rows that meet the face and, along each sub-row, only the `tt` interval
//! where the ring lies in that face. No piece lists, no serial reduction, and
//! each block is summed in row order by one task, so the map is bit-identical
//! for any thread count. The same task then sums the face's pyramid.
//!
//! **Per piece.** Inside one face the cell edges along a ring are two
//! arithmetic progressions with the same step, so they alternate in a fixed
//! order, and the edge counters are the piece's local `(ix, iy)`: no point is
//! hashed and no edge compared with another. The luminance
//! integral over a piece is a difference of the row's cumulative integral
//! `C`, piecewise linear over the pixels and built once per (face, row) in
//! f64, so a piece costs O(1) however many pixels it spans (near the poles a
//! cell spans many pixels). `C` is built so that it is non-decreasing in
//! floating point too, so no piece gets a negative energy; the differences
//! carry a rounding error of order `ε·C`, i.e. a cell beside a hot pixel in
//! the same row may receive `~1e-16` of its energy.
//!
//! **Cost** (`cargo bench --bench importance`, 2 cores under load 5–6):
//! 1024×512 in 17 ms, 8192×4096 in 0.54 s, against 96 ms and 2.0 s for the
//! previous piece-list splat in the same session.

use super::cells;
use crate::probe::Probe;
use rayon::prelude::*;
use std::f64::consts::{FRAC_PI_2, PI};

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

/// One sub-row of a pixel row: the ring at `z = cos θ` (θ its mid-latitude),
/// standing for the band `[θa, θb]`.
#[derive(Clone, Copy, Debug)]
struct SubRow {
    z: f64,
    sin_theta: f64,
    /// Solid angle per unit of the pixel coordinate `p` (one pixel = 1):
    /// `(π/2)(cos θa − cos θb) · 4/w`.
    weight: f64,
}

/// The weight of a guard ring, as a share of the band of one sub-row at its
/// latitude.
const GUARD_SHARE: f64 = 0.01;

/// The sub-rows of every pixel row, row-major, and where each row's
/// sub-rows start (`starts[j]..starts[j + 1]`): `sub_v` midpoint rings,
/// then guard rings at the row's two edges and at every HEALPix ring
/// latitude of `depth` inside the row, each weighted [`GUARD_SHARE`] of a
/// sub-row's band there; the midpoint rings are scaled down so that the
/// row's total stays its solid angle.
///
/// Why the guards: a midpoint ring gives energy only to the cells it
/// crosses, so a cell whose overlap with a pixel is thinner in latitude
/// than the gap between two midpoints got none of that pixel's energy. When
/// the cell's other pixels are black its pdf was 0 where the radiance is
/// not, a bias of every HEALPix sampler: −0.23 % for a lone hot pixel of a
/// 64×32 probe, up to −7.8 % for one in a 1024×512 probe's polar row
/// (found by a review in session 35). Every cell corner lies on a ring
/// latitude, so between two consecutive guards a cell only widens or only
/// narrows, and an overlap of positive area reaches a guard where the cell
/// is wider: every cell that meets a pixel is crossed. The guards' weight is
/// small (a larger one moves the cells of a uniform probe off their mean),
/// so such a sliver cell's energy is below its true share, often 20×: its
/// rare samples carry large weights. The estimate is unbiased, but where a
/// lit pixel meets black ones, as in a synthetic sun on a black sky, its
/// error is heavy-tailed (most calls miss the sliver: on that 64×32 probe,
/// 20 calls of 10⁵ samples still read 0.9976 ± 0.0002).
fn sub_rows_table(
    width: usize,
    height: usize,
    sub_v: usize,
    depth: u8,
) -> (Vec<SubRow>, Vec<usize>) {
    let dtheta = PI / (height * sub_v) as f64;
    let per_p = 4.0 / width as f64;
    let n = (1u64 << depth) as f64;
    // Vertex latitudes θ of rings 1..4N−1.
    let ring_theta: Vec<f64> = (1..4 * (1u64 << depth))
        .map(|i| {
            let i = i as f64;
            let z = if i <= n {
                1.0 - i * i / (3.0 * n * n)
            } else if i < 3.0 * n {
                4.0 / 3.0 - 2.0 * i / (3.0 * n)
            } else {
                let k = 4.0 * n - i;
                -(1.0 - k * k / (3.0 * n * n))
            };
            z.clamp(-1.0, 1.0).acos()
        })
        .collect();
    let mut out = Vec::new();
    let mut starts = vec![0];
    for j in 0..height {
        let (t0, t1) = (
            PI * j as f64 / height as f64,
            PI * (j + 1) as f64 / height as f64,
        );
        // `ring_theta` ascends (z descends with the ring number).
        let inside =
            ring_theta.partition_point(|&t| t <= t0)..ring_theta.partition_point(|&t| t < t1);
        let mut guards = vec![t0, t1];
        guards.extend_from_slice(&ring_theta[inside]);
        // Each guard stands for a share of one sub-row's band at its
        // latitude (0 at a pole, where none is needed); the midpoints keep
        // the rest of the row's solid angle, so the row's total is exact.
        let g: Vec<(f64, f64, f64)> = guards
            .iter()
            .map(|&t| {
                let (sin_theta, z) = t.sin_cos();
                let sin_theta = sin_theta.max(0.0);
                (
                    z,
                    sin_theta,
                    GUARD_SHARE * FRAC_PI_2 * sin_theta * dtheta * per_p,
                )
            })
            .collect();
        let row = FRAC_PI_2 * (t0.cos() - t1.cos()) * per_p;
        let scale = 1.0 - g.iter().map(|x| x.2).sum::<f64>() / row;
        for s in 0..sub_v {
            let k = j * sub_v + s;
            let ta = dtheta * k as f64;
            let tb = dtheta * (k + 1) as f64;
            let (sin_theta, z) = (0.5 * (ta + tb)).sin_cos();
            out.push(SubRow {
                z,
                sin_theta,
                weight: scale * FRAC_PI_2 * (ta.cos() - tb.cos()) * per_p,
            });
        }
        for (z, sin_theta, weight) in g {
            out.push(SubRow {
                z,
                sin_theta,
                weight,
            });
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
            (hi > lo).then_some(FaceRing::Equatorial {
                lo,
                hi,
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

    fn interval(&self) -> (f64, f64) {
        match *self {
            FaceRing::Equatorial { lo, hi, .. } => (lo, hi),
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

/// Local nested index of `(ix, iy)` (`ix` in the even bits), both < 2¹².
#[inline(always)]
fn interleave(ix: i64, iy: i64) -> usize {
    (cells::spread12(ix as u32) | (cells::spread12(iy as u32) << 1)) as usize
}

/// Adds one sub-row's pieces inside one face to the face's block. The edge
/// counters also give each piece's cell: between two edges the line indices
/// `jp`, `jm` are the next edges' indices minus one (equatorial), or the
/// ascending edges passed and the next descending one (polar), so no point is
/// hashed. Edges are placed in the row's local texel coordinate `x`.
#[inline]
fn splat_ring(
    block: &mut [f64],
    ring: FaceRing,
    row: &RowCumulative,
    weight: f64,
    nside: f64,
    nmax: i64,
) {
    match ring {
        FaceRing::Equatorial {
            lo,
            hi,
            t2,
            jp0,
            jm0,
        } => {
            // Edge families: tt = kp/nside − s_p and tt = km/nside − s_m,
            // i.e. x = kp·dx − c_p and x = km·dx − c_m.
            let inv = 1.0 / nside;
            let s_p = 0.5 - t2 * inv;
            let s_m = 0.5 + t2 * inv;
            let dx = inv * row.scale;
            let c_p = (s_p + row.tt_base) * row.scale + row.k0 as f64;
            let c_m = (s_m + row.tt_base) * row.scale + row.k0 as f64;
            let mut kp = floor_i64((lo + s_p) * nside) + 1;
            let mut km = floor_i64((lo + s_m) * nside) + 1;
            let (mut kp_f, mut km_f) = (kp as f64, km as f64);
            let (mut t, hi) = (row.x(lo), row.x(hi));
            let mut c_prev = row.at(t);
            // Adds the piece from `t` to `edge` (cut at `hi`) to cell
            // `(ix, iy)`; true once `hi` is reached.
            let mut piece = |edge: f64, ix: i64, iy: i64| {
                let edge = edge.min(hi);
                if edge > t {
                    let c = row.at(edge);
                    let e = c - c_prev;
                    if e > 0.0 {
                        block[interleave(ix, iy)] += e * weight;
                    }
                    c_prev = c;
                    t = edge;
                }
                edge >= hi
            };
            // Both families step by dx and the first edges of both lie in
            // (lo, lo + dx], so they alternate in a fixed order along the
            // ring: no comparison per edge. (A rounding-level swap only
            // moves an ulp-wide sliver to the neighbouring cell.)
            let ix_of = |km: i64| (km - 1 - jm0).clamp(0, nmax);
            let iy_of = |kp: i64| (nmax - (kp - 1 - jp0)).clamp(0, nmax);
            if kp_f * dx - c_p <= km_f * dx - c_m {
                loop {
                    if piece(kp_f * dx - c_p, ix_of(km), iy_of(kp)) {
                        break;
                    }
                    kp += 1;
                    kp_f += 1.0;
                    if piece(km_f * dx - c_m, ix_of(km), iy_of(kp)) {
                        break;
                    }
                    km += 1;
                    km_f += 1.0;
                }
            } else {
                loop {
                    if piece(km_f * dx - c_m, ix_of(km), iy_of(kp)) {
                        break;
                    }
                    km += 1;
                    km_f += 1.0;
                    if piece(kp_f * dx - c_p, ix_of(km), iy_of(kp)) {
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
            let (mut t, hi) = (row.x(lo), row.x(lo + 1.0));
            let x_lo = t;
            let x_top = x_lo + row.scale;
            let mut c_prev = row.at(t);
            let mut piece = |edge: f64, jp: i64, jm: i64| {
                let edge = edge.min(hi);
                if edge > t {
                    let c = row.at(edge);
                    let e = c - c_prev;
                    if e > 0.0 {
                        let (jp, jm) = (jp.clamp(0, nmax), jm.clamp(0, nmax));
                        let (ix, iy) = if north {
                            (nmax - jm, nmax - jp)
                        } else {
                            (jp, jm)
                        };
                        block[interleave(ix, iy)] += e * weight;
                    }
                    c_prev = c;
                    t = edge;
                }
            };
            // Both families have k_max edges, dx apart, and the first
            // descending edge (tp = (tmp − k_max)/tmp ≤ 1/tmp) comes no later
            // than the first ascending one, so they alternate descending,
            // ascending, … and the piece's cell is (jp, jm) = (ka − 1, kb).
            let (mut ka, mut kb) = (1i64, k_max);
            for _ in 0..k_max {
                piece(x_top - kb as f64 * dx, ka - 1, kb);
                kb -= 1;
                piece(x_lo + ka as f64 * dx, ka - 1, kb);
                ka += 1;
            }
            piece(hi, ka - 1, kb);
        }
    }
}

/// One face's block of the finest level: every row that meets the face, every
/// sub-row's part of the ring inside it.
fn splat_face(
    face: u8,
    block: &mut [f64],
    probe: &Probe,
    depth: u8,
    sub_rows: &[SubRow],
    starts: &[usize],
) {
    let (w, h) = (probe.width(), probe.height());
    let lum = probe.luminances();
    let nside = (1u64 << depth) as f64;
    let nmax = (1i64 << depth) - 1;
    // HEALPix longitude along a row: φ_h = π − φ_world and φ_world = 2πu − 2π·turns,
    // so tt = φ_h/(π/2) = 2 + 4·turns − 4u (unwrapped).
    let mut row_c = RowCumulative::new(2.0 + 4.0 * probe.rotation_turns(), w);
    let mut rings: Vec<Option<FaceRing>> = Vec::new();
    for j in 0..h {
        let subs = &sub_rows[starts[j]..starts[j + 1]];
        rings.clear();
        rings.extend(
            subs.iter()
                .map(|s| FaceRing::new(face, s.z, s.sin_theta, nside)),
        );
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for r in rings.iter().flatten() {
            let (a, b) = r.interval();
            lo = lo.min(a);
            hi = hi.max(b);
        }
        if lo > hi || row_c.load(&lum[j * w..(j + 1) * w], lo, hi) <= 0.0 {
            continue;
        }
        for (s, r) in subs.iter().zip(&rings) {
            if let Some(ring) = *r {
                splat_ring(block, ring, &row_c, s.weight, nside, nmax);
            }
        }
    }
}

/// Every level `0..=depth` (≤ 12) with `sub_v` sub-rows per pixel row: the
/// energy `∫_cell L dω` of every cell, in nested order, `levels[d]` at depth
/// `d`. Each face's task splats its finest block and then sums its own
/// pyramid (a face's cells are one block at every depth), while the block is
/// still in cache.
pub(super) fn levels(probe: &Probe, depth: u8, sub_v: usize) -> Vec<Vec<f64>> {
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
    let (sub_rows, starts) = sub_rows_table(probe.width(), probe.height(), sub_v, depth);
    faces
        .into_par_iter()
        .enumerate()
        .for_each(|(face, mut blocks)| {
            splat_face(
                face as u8,
                blocks[depth as usize],
                probe,
                depth,
                &sub_rows,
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
                        splat_ring(&mut block, ring, &row_c, 1.0, nside, nmax);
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
