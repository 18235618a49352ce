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
//! probe's cells equal their solid angles to 2e-13 at depths up to 8 and
//! 9e-13 at 10, tested to 1e-9).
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

mod bands;
mod row;

use super::cells;
use crate::probe::Probe;
use bands::{Band, FaceRing, bands_table};
use rayon::prelude::*;
use row::RowCumulative;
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
            let p_first = kp_f * dx - c_p <= km_f * dx - c_m;
            // The next edge of one family (`p`: the kp family, else km),
            // then that family's counter moved on; true once `hi` is reached.
            let mut step = |p: bool| {
                let (at, c, c_top, c_bottom) = if p {
                    (kp_f * dx, c_p, cp_top, cp_bottom)
                } else {
                    (km_f * dx, c_m, cm_top, cm_bottom)
                };
                if piece(at - c, at - c_top, at - c_bottom, ix_of(km), iy_of(kp)) {
                    return true;
                }
                if p {
                    kp += 1;
                    kp_f += 1.0;
                } else {
                    km += 1;
                    km_f += 1.0;
                }
                false
            };
            while !step(p_first) && !step(!p_first) {}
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
mod tests;
