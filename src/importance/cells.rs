//! The HEALPix nested-cell arithmetic the importance map and the baseline
//! samplers run in their hot loops, in the HEALPix frame (z polar, φ from +x):
//! the nested index of a point given as `(z, φ)` (with `z` and `sin θ` given,
//! for precision near the poles) or as a vector, the bit interleaving of the
//! nested index (a table for the importance build's splat), and the
//! continuous inverse, face-local `(x, y) ∈ [0, 1]²` to a unit vector.
//!
//! These are the standard HEALPix formulas (Górski et al. 2005; nested index
//! `face·4^d + interleave(ix, iy)` with `ix` in the even bits). They are a
//! specialised fast path, not a second HEALPix library: the tests check them
//! against the `cdshealpix` crate, cell by cell.

use glam::DVec3;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, TAU};

/// Row (`jrll`) and column (`jpll`) of each base face in the HEALPix layout.
const JRLL: [i32; 12] = [2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4];
const JPLL: [i32; 12] = [1, 3, 5, 7, 0, 2, 4, 6, 1, 3, 5, 7];

/// How near a cell edge (in face units) a sampler's placed point must lie
/// for its f32 direction to be looked up again: about 40 times the distance
/// that rounding to f32 moves a point (an f32 unit vector is within 1e-7 rad
/// of the f64 one, and the face coordinates move by at most a few times
/// that). Nearer an edge, the direction may round into the neighbouring
/// cell, whose pdf is the one `pdf(direction)` reports.
pub(crate) const EDGE_MARGIN: f64 = 4e-6;

/// Whether the face point `(x, y)` lies within [`EDGE_MARGIN`] of an edge
/// of its cell in a grid of `side` cells per face side (face edges
/// included): there its f32 direction may round into the neighbouring
/// cell, so a sampler looks the direction's own cell up again.
#[inline]
pub(crate) fn near_cell_edge(x: f64, y: f64, side: f64) -> bool {
    /// 1.5 · 2^52: adding and subtracting it rounds an f64 below 2^51 to
    /// the nearest integer (`round` is a libm call on baseline x86-64, and
    /// a float-to-integer conversion saturates with branches).
    const ROUND: f64 = 6_755_399_441_055_744.0;
    let margin = EDGE_MARGIN * side;
    let near = |t: f64| {
        let u = t * side;
        (u - ((u + ROUND) - ROUND)).abs() < margin
    };
    near(x) || near(y)
}

/// Number of cells at `depth`: `12·4^depth`.
pub fn n_cells(depth: u8) -> u64 {
    12u64 << (2 * depth as u32)
}

/// Solid angle of one cell at `depth`: `4π / n_cells`.
pub fn cell_solid_angle(depth: u8) -> f64 {
    4.0 * std::f64::consts::PI / n_cells(depth) as f64
}

/// Spreads the low 32 bits of `v` into the even bits.
#[inline]
fn spread(v: u64) -> u64 {
    let mut x = v & 0xFFFF_FFFF;
    x = (x | (x << 16)) & 0x0000_FFFF_0000_FFFF;
    x = (x | (x << 8)) & 0x00FF_00FF_00FF_00FF;
    x = (x | (x << 4)) & 0x0F0F_0F0F_0F0F_0F0F;
    x = (x | (x << 2)) & 0x3333_3333_3333_3333;
    (x | (x << 1)) & 0x5555_5555_5555_5555
}

/// Gathers the even bits of `v` into the low 32 bits.
#[inline]
fn compact(v: u64) -> u64 {
    let mut x = v & 0x5555_5555_5555_5555;
    x = (x | (x >> 1)) & 0x3333_3333_3333_3333;
    x = (x | (x >> 2)) & 0x0F0F_0F0F_0F0F_0F0F;
    x = (x | (x >> 4)) & 0x00FF_00FF_00FF_00FF;
    x = (x | (x >> 8)) & 0x0000_FFFF_0000_FFFF;
    (x | (x >> 16)) & 0x0000_0000_FFFF_FFFF
}

/// [`spread`] of every 12-bit value, for the hot loops (depth ≤ 12).
static SPREAD_12: [u32; 4096] = {
    let mut t = [0u32; 4096];
    let mut v = 0;
    while v < 4096 {
        let mut bit = 0;
        let mut out = 0u32;
        while bit < 12 {
            out |= ((v >> bit) & 1) << (2 * bit);
            bit += 1;
        }
        t[v as usize] = out;
        v += 1;
    }
    t
};

/// [`spread`] of a value < 2¹² by table lookup (the importance build's hot loop).
#[inline]
pub(crate) fn spread12(v: u32) -> u32 {
    SPREAD_12[v as usize]
}

/// Nested index of `(face, ix, iy)` at `depth`.
#[inline]
pub fn nest(depth: u8, face: u8, ix: u32, iy: u32) -> u64 {
    let local = if ix < 4096 && iy < 4096 {
        (SPREAD_12[ix as usize] | (SPREAD_12[iy as usize] << 1)) as u64
    } else {
        spread(ix as u64) | (spread(iy as u64) << 1)
    };
    ((face as u64) << (2 * depth as u32)) | local
}

/// `(face, ix, iy)` of a nested index at `depth`.
#[inline]
pub fn unnest(depth: u8, index: u64) -> (u8, u32, u32) {
    let shift = 2 * depth as u32;
    let face = (index >> shift) as u8;
    let local = index & ((1u64 << shift) - 1);
    (face, compact(local) as u32, compact(local >> 1) as u32)
}

/// Nested index at `depth` of the point with `z = cos θ`, `sin θ = sin_theta`
/// (both given, for precision near the poles) and longitude `phi` (any real;
/// reduced mod 2π). `depth` ≤ 29.
#[inline]
pub fn hash_z_phi(depth: u8, z: f64, sin_theta: f64, phi: f64) -> u64 {
    let tt = (phi * (1.0 / FRAC_PI_2)).rem_euclid(4.0);
    hash_z_tt(depth, z, sin_theta, tt)
}

/// As [`hash_z_phi`], with `tt = φ/(π/2)` already reduced to `[0, 4)`.
#[inline]
pub fn hash_z_tt(depth: u8, z: f64, sin_theta: f64, tt: f64) -> u64 {
    let nside = (1u64 << depth) as f64;
    let nmax = (1i64 << depth) - 1;
    let za = z.abs();
    let (face, ix, iy);
    if za <= 2.0 / 3.0 {
        let t1 = nside * (0.5 + tt);
        let t2 = nside * (z * 0.75);
        let jp = (t1 - t2).floor() as i64; // ascending edge line index
        let jm = (t1 + t2).floor() as i64; // descending edge line index
        let ifp = jp >> depth;
        let ifm = jm >> depth;
        face = if ifp == ifm {
            (ifp | 4) as u8
        } else if ifp < ifm {
            ifp as u8
        } else {
            (ifm + 8) as u8
        };
        ix = jm & nmax;
        iy = nmax - (jp & nmax);
    } else {
        let ntt = (tt as i64).min(3);
        let tp = tt - ntt as f64;
        // sqrt(3 (1 − |z|)) = √3 sin θ / sqrt(1 + |z|), precise near the pole.
        let tmp = nside * 3f64.sqrt() * sin_theta / (1.0 + za).sqrt();
        let jp = ((tp * tmp) as i64).min(nmax);
        let jm = (((1.0 - tp) * tmp) as i64).min(nmax);
        if z > 0.0 {
            face = ntt as u8;
            ix = nmax - jm;
            iy = nmax - jp;
        } else {
            face = (ntt + 8) as u8;
            ix = jp;
            iy = jm;
        }
    }
    // Guard the rounding cases at face seams (face 12 from tt ≈ 4, etc.).
    let face = face.min(11);
    nest(
        depth,
        face,
        ix.clamp(0, nmax) as u32,
        iy.clamp(0, nmax) as u32,
    )
}

/// Nested index at `depth` of a (not necessarily unit) HEALPix-frame vector.
/// A zero or non-finite vector maps to cell 0.
#[inline]
pub fn hash_vec(depth: u8, v: DVec3) -> u64 {
    let len = v.length();
    if !(len.is_finite() && len > 0.0) {
        return 0;
    }
    let z = (v.z / len).clamp(-1.0, 1.0);
    let sin_theta = (v.x * v.x + v.y * v.y).sqrt() / len;
    hash_z_phi(depth, z, sin_theta, v.y.atan2(v.x))
}

/// Unit HEALPix-frame vector of face-local coordinates `(x, y) ∈ [0, 1]²` on
/// base face `face` (`x` along `ix`, `y` along `iy`). The map is equal-area:
/// uniform `(x, y)` gives uniform directions over the face.
#[inline]
pub fn face_xy_to_vec(face: u8, x: f64, y: f64) -> DVec3 {
    let f = face as usize;
    let jr = JRLL[f] as f64 - x - y; // ring coordinate, 0 (north pole) .. 4 (south pole)
    let jp = JPLL[f] as f64 + x - y;
    let (z, sin_theta, phi);
    if jr < 1.0 {
        // North polar cap: 1 − z = jr²/3.
        let one_minus_z = jr * jr / 3.0;
        z = 1.0 - one_minus_z;
        sin_theta = (one_minus_z * (2.0 - one_minus_z)).max(0.0).sqrt();
        phi = if jr > 0.0 {
            FRAC_PI_4 * (JPLL[f] as f64 + (x - y) / jr)
        } else {
            0.0
        };
    } else if jr > 3.0 {
        let jr_s = 4.0 - jr;
        let one_plus_z = jr_s * jr_s / 3.0;
        z = one_plus_z - 1.0;
        sin_theta = (one_plus_z * (2.0 - one_plus_z)).max(0.0).sqrt();
        phi = if jr_s > 0.0 {
            FRAC_PI_4 * (JPLL[f] as f64 + (x - y) / jr_s)
        } else {
            0.0
        };
    } else {
        z = (2.0 - jr) * (2.0 / 3.0);
        sin_theta = ((1.0 - z) * (1.0 + z)).max(0.0).sqrt();
        phi = FRAC_PI_4 * jp;
    }
    let phi = phi.rem_euclid(TAU);
    let (s, c) = phi.sin_cos();
    DVec3::new(sin_theta * c, sin_theta * s, z)
}

/// Unit HEALPix-frame vector of the centre of cell `index` at `depth`.
pub fn cell_center(depth: u8, index: u64) -> DVec3 {
    let (face, ix, iy) = unnest(depth, index);
    let inv = 1.0 / (1u64 << depth) as f64;
    face_xy_to_vec(face, (ix as f64 + 0.5) * inv, (iy as f64 + 0.5) * inv)
}

/// An upper bound on the angular radius (radians) of any cell at `depth`,
/// measured from its centre: the base faces' largest centre-to-vertex angle
/// (acos(2/3) ≈ 0.84) halves with each depth up to HEALPix's bounded
/// distortion, for which a factor 1.6 is a safe margin (checked in the tests).
pub fn cell_radius_bound(depth: u8) -> f64 {
    (1.6 * 0.8411 / (1u64 << depth) as f64).min(std::f64::consts::PI)
}

#[cfg(test)]
mod tests {
    use super::*;
    use cdshealpix::nested;

    fn lonlat(v: DVec3) -> (f64, f64) {
        let lon = v.y.atan2(v.x).rem_euclid(TAU);
        let lat = v.z.clamp(-1.0, 1.0).asin();
        (lon, lat)
    }

    #[test]
    fn spread_table_matches_bit_ops() {
        for v in [0u32, 1, 2, 1000, 4095] {
            assert_eq!(SPREAD_12[v as usize] as u64, spread(v as u64));
        }
        assert_eq!(
            nest(13, 3, 5000, 4097),
            (3 << 26) | spread(5000) | (spread(4097) << 1)
        );
    }

    #[test]
    fn nest_unnest_round_trip() {
        for depth in [0u8, 1, 5, 12] {
            for idx in [0u64, 1, 7, n_cells(depth) / 3, n_cells(depth) - 1] {
                let (f, x, y) = unnest(depth, idx);
                assert_eq!(nest(depth, f, x, y), idx);
            }
        }
    }

    #[test]
    fn hash_matches_cdshealpix() {
        let mut state = 0x1234_5678u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for depth in [0u8, 1, 3, 8, 10] {
            let layer = nested::get(depth);
            for _ in 0..20_000 {
                let z = 2.0 * next() - 1.0;
                let phi = TAU * next();
                let s = (1.0 - z * z).sqrt();
                let ours = hash_z_phi(depth, z, s, phi);
                let theirs = layer.hash(phi, z.asin());
                assert_eq!(ours, theirs, "depth {depth} z {z} phi {phi}");
            }
        }
    }

    #[test]
    fn centers_match_cdshealpix_and_hash_back() {
        for depth in [0u8, 2, 6] {
            let layer = nested::get(depth);
            for idx in (0..n_cells(depth)).step_by(7) {
                let c = cell_center(depth, idx);
                assert!((c.length() - 1.0).abs() < 1e-12);
                let (lon, lat) = layer.center(idx);
                let (lon2, lat2) = lonlat(c);
                let dlon = (lon - lon2).abs().min(TAU - (lon - lon2).abs());
                assert!(
                    dlon * lat.cos() < 1e-9 && (lat - lat2).abs() < 1e-9,
                    "{depth} {idx}"
                );
                assert_eq!(hash_vec(depth, c), idx);
            }
        }
    }

    #[test]
    fn face_points_hash_into_their_cell_and_stay_within_the_radius_bound() {
        for depth in [0u8, 1, 4, 9] {
            let nside = (1u64 << depth) as f64;
            let r = cell_radius_bound(depth);
            for idx in (0..n_cells(depth)).step_by(((n_cells(depth) / 3000).max(1)) as usize) {
                let (f, ix, iy) = unnest(depth, idx);
                let c = cell_center(depth, idx);
                for (a, b) in [
                    (0.1, 0.1),
                    (0.9, 0.2),
                    (0.5, 0.95),
                    (0.0, 0.0),
                    (1.0, 1.0),
                    (0.0, 1.0),
                ] {
                    let v = face_xy_to_vec(f, (ix as f64 + a) / nside, (iy as f64 + b) / nside);
                    assert!((v.length() - 1.0).abs() < 1e-12);
                    assert!(c.angle_between(v) <= r, "depth {depth} cell {idx}");
                    if a > 0.0 && a < 1.0 && b > 0.0 && b < 1.0 {
                        assert_eq!(hash_vec(depth, v), idx, "depth {depth} ({a},{b})");
                    }
                }
            }
        }
    }

    #[test]
    fn degenerate_vectors_do_not_panic() {
        assert_eq!(hash_vec(5, DVec3::ZERO), 0);
        assert_eq!(hash_vec(5, DVec3::splat(f64::NAN)), 0);
        assert!(hash_vec(5, DVec3::Z) < n_cells(5));
        assert!(hash_vec(5, -DVec3::Z) < n_cells(5));
    }
}
