//! The HEALPix projection itself: the bijection between unit directions and face-local points
//! `(face, x, y)` on the 12 base faces, plus longitude/latitude helpers.
//!
//! Conventions (the standard HEALPix frame and nested orientation): `z` is the polar axis and the
//! longitude φ is measured from `+x` towards `+y`. Faces 0–3 form the north polar row, 4–7 the
//! equatorial row and 8–11 the south polar row; face `4 + q` is centred on φ = q·π/2 and faces `q`
//! and `8 + q` on φ = (q + ½)·π/2. On each face `(0, 0)` is the southernmost corner, `x` grows
//! towards the east corner and `y` towards the west corner, so `(1, 1)` is the northernmost corner.
//!
//! Internally a face is a diamond of the HEALPix projection plane `(X, Y)`, `X = 4φ/π ∈ [0, 8)`,
//! `Y ∈ [-2, 2]`, with `X = Xc + x − y`, `Y = Yc − 1 + x + y` for the face centre `(Xc, Yc)`.
//! The map `(x, y) ↦ direction` has constant Jacobian π/3: a rectangle of area `A` in `[0, 1]²`
//! covers exactly `A·π/3` steradians. Polar-cap formulas go through σ = √(3(1 − |z|)) computed
//! without cancellation (`1 − |z| = (x² + y²)/(r(r + |z|))` from the vector, `σ = (1 − x) + (1 − y)`
//! from face coordinates), so precision holds up to the poles.

use core::f64::consts::{FRAC_PI_2, TAU};

use glam::DVec3;

use crate::Error;
use crate::fastmath::{Octant, sin_cos_octant};

/// A point on one of the 12 HEALPix base faces, in face-local coordinates.
///
/// `face` is in `0..12`; `(x, y) ∈ [0, 1]²` with `(0, 0)` at the face's south corner, `x` towards
/// the east corner and `y` towards the west corner (standard nested orientation). Points on a
/// boundary shared by two faces have a valid representation on both.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FacePoint {
    /// Base face, `0..12`.
    pub face: u8,
    /// Coordinate along the south→east edge, in `[0, 1]`.
    pub x: f64,
    /// Coordinate along the south→west edge, in `[0, 1]`.
    pub y: f64,
}

impl FacePoint {
    /// Checks the face number and that (x, y) is finite and inside [0, 1]².
    pub(crate) fn validate(self) -> Result<(), Error> {
        if self.face >= 12 {
            return Err(Error::InvalidFace(self.face));
        }
        if !(self.x.is_finite() && self.y.is_finite()) {
            return Err(Error::NonFinite);
        }
        if !((0.0..=1.0).contains(&self.x) && (0.0..=1.0).contains(&self.y)) {
            return Err(Error::OutOfFace {
                face: self.face,
                x_bits: self.x.to_bits(),
                y_bits: self.y.to_bits(),
            });
        }
        Ok(())
    }
}

impl FacePoint {
    /// A face point; no validation happens until it is used (see [`face_to_vec`]).
    pub const fn new(face: u8, x: f64, y: f64) -> Self {
        Self { face, x, y }
    }
}

/// Maps a face-local point to the unit direction it represents.
///
/// Exact and continuous over the whole closed face, including `x` or `y` equal to 0 or 1 and the
/// pole corners. Errors: [`Error::InvalidFace`] for `face ≥ 12`, [`Error::NonFinite`] for NaN or
/// infinite coordinates, [`Error::OutOfFace`] for finite coordinates outside `[0, 1]`.
pub fn face_to_vec(p: FacePoint) -> Result<DVec3, Error> {
    p.validate()?;
    Ok(face_to_vec_unchecked(p.face, p.x, p.y))
}

/// [`face_to_vec`] without validation; `face < 12` and `(x, y) ∈ [0, 1]²` are the caller's duty.
#[inline]
pub(crate) fn face_to_vec_unchecked(face: u8, x: f64, y: f64) -> DVec3 {
    let row = face >> 2; // 0 north, 1 equatorial, 2 south
    let q = u32::from(face & 3);
    // Sum x + y decides between the equatorial band and the polar caps of the polar rows.
    let s = x + y;
    let d = x - y;
    match row {
        0 if s > 1.0 => {
            // North polar cap. σ = 2 − (x + y), from the exact complements.
            let sigma = (1.0 - x) + (1.0 - y);
            polar_vec(sigma, 2 * q + 1, d, 1.0)
        }
        2 if s < 1.0 => polar_vec(s, 2 * q + 1, d, -1.0),
        _ => {
            // Equatorial band: z = 2Y/3, φ = πX/4 with X = Xc + d and Y = Yc − 1 + s.
            let (xc, yc) = match row {
                0 => (2 * q + 1, 1.0),
                1 => (2 * q, 0.0),
                _ => (2 * q + 1, -1.0),
            };
            let z = (yc - 1.0 + s) * (2.0 / 3.0);
            let sin_theta = ((1.0 - z) * (1.0 + z)).sqrt();
            let (sin_phi, cos_phi) = sin_cos_octant(xc, d);
            DVec3::new(sin_theta * cos_phi, sin_theta * sin_phi, z)
        }
    }
}

/// Unit vector of the polar-cap point with cap parameter `sigma` = √(3(1 − |z|)) ∈ [0, 1],
/// quadrant centre abscissa `xc` (odd), plane offset `dx = X − Xc` (|dx| ≤ σ) and hemisphere
/// `sign`.
#[inline]
fn polar_vec(sigma: f64, xc: u32, dx: f64, sign: f64) -> DVec3 {
    if sigma <= 0.0 {
        return DVec3::new(0.0, 0.0, sign);
    }
    let t = (dx / sigma).clamp(-1.0, 1.0);
    let (sin_phi, cos_phi) = sin_cos_octant(xc, t);
    let s2 = sigma * sigma;
    // 1 − |z| = σ²/3 and sin θ = √((1 − |z|)(1 + |z|)) = σ·√(6 − σ²)/3, both cancellation-free.
    let sin_theta = sigma * (6.0 - s2).sqrt() * (1.0 / 3.0);
    let z = sign * (1.0 - s2 * (1.0 / 3.0));
    DVec3::new(sin_theta * cos_phi, sin_theta * sin_phi, z)
}

/// 2^k for `k ∈ [−1022, 1023]`, exactly.
#[inline]
fn pow2(k: i32) -> f64 {
    f64::from_bits(((k + 1023) as u64) << 52)
}

/// Rescales a finite, non-zero vector by an exact power of two (so the direction is unchanged to
/// the bit) when its largest component is outside `[2^-200, 2^200]`, so that squares and
/// products of lengths in [`project`] neither overflow nor underflow. Errors on NaN/∞ or the
/// zero vector.
#[inline(always)]
pub(crate) fn well_scaled(v: DVec3) -> Result<DVec3, Error> {
    // The common case is decided by a plain bool so the vector stays in registers; only the
    // cold path goes through a `Result`.
    if is_well_scaled(v) { Ok(v) } else { rescale(v) }
}

/// True for finite vectors whose largest component is in `[2^-200, 2^200]`.
#[inline(always)]
fn is_well_scaled(v: DVec3) -> bool {
    let m = v.abs().max_element();
    // The range test rules out ±∞; the sum is NaN iff some component is NaN.
    (pow2(-200)..=pow2(200)).contains(&m) && !(v.x + v.y + v.z).is_nan()
}

/// The rare path of [`well_scaled`]: non-finite, tiny, huge or zero vectors.
#[cold]
fn rescale(v: DVec3) -> Result<DVec3, Error> {
    if !v.is_finite() {
        return Err(Error::NonFinite);
    }
    // Bring subnormals into the normal range first (exact), then scale by 2^-exponent.
    let v = if v.abs().max_element() < pow2(-900) {
        v * pow2(900)
    } else {
        v
    };
    let m = v.abs().max_element();
    if m == 0.0 {
        return Err(Error::ZeroVector);
    }
    let exponent = ((m.to_bits() >> 52) & 0x7FF) as i32 - 1023;
    // Two steps so each factor stays a normal power of two.
    let half = exponent / 2;
    Ok(v * pow2(-half) * pow2(half - exponent))
}

/// Maps a direction to the face-local point it falls on.
///
/// The input need not be unit length (it is normalised implicitly); NaN/∞ components give
/// [`Error::NonFinite`] and the zero vector [`Error::ZeroVector`]. Points on a boundary between
/// faces go to the face that owns that boundary in the nested scheme (a cell owns its south→east
/// and south→west edges), matching cdshealpix's `hash`; on polar-cap meridians the eastern face
/// wins (its `y = 1` edge in the north cap, its `x = 0` edge in the south cap).
pub fn vec_to_face(v: DVec3) -> Result<FacePoint, Error> {
    let v = well_scaled(v)?;
    let (face, x, y) = project(v);
    Ok(FacePoint { face, x, y })
}

/// Core projection of a finite, well-scaled, non-zero vector to `(face, x, y)`, `(x, y) ∈ [0, 1]²`.
#[inline]
pub(crate) fn project(v: DVec3) -> (u8, f64, f64) {
    let rho2 = v.x * v.x + v.y * v.y;
    let r = (rho2 + v.z * v.z).sqrt();
    let abs_z = v.z.abs();
    let oct = Octant::of(v.x, v.y);
    let (q, t) = oct.quadrant(oct.num / oct.den);
    let (face, x, y) = if abs_z * 3.0 > 2.0 * r {
        // Polar cap: σ = √(3(1 − |z|)) with 1 − |z| = ρ²/(r(r + |z|)), cancellation-free.
        let sigma = (3.0 * rho2 / (r * (r + abs_z))).sqrt();
        let a = 0.5 * sigma * (1.0 - t);
        let b = 0.5 * sigma * (1.0 + t);
        if v.z > 0.0 {
            (q, 1.0 - a, 1.0 - b)
        } else {
            (q + 8, b, a)
        }
    } else {
        // Equatorial band: Y = 3z/2 ∈ [-1, 1]; the quadrant square splits into four triangles.
        let big_y = 1.5 * v.z / r;
        let a = t + big_y; // 2x − 2·[below "\\"]
        let b = big_y - t; // 2y − 2·[below "/"]
        // idx 0 north face q, 1 equatorial east of the quadrant centre, 2 equatorial west of it,
        // 3 south face q.
        let a_neg = u8::from(a < 0.0);
        let b_neg = u8::from(b < 0.0);
        let idx = usize::from((a_neg << 1) | b_neg);
        const ROW: [u8; 4] = [0, 4, 4, 8];
        const SHIFT: [u8; 4] = [0, 1, 0, 0];
        let face = ROW[idx] + ((q + SHIFT[idx]) & 3);
        let a = a + 2.0 * f64::from(a_neg);
        let b = b + 2.0 * f64::from(b_neg);
        (face, 0.5 * a, 0.5 * b)
    };
    (face, x.clamp(0.0, 1.0), y.clamp(0.0, 1.0))
}

/// Unit direction of longitude `lon` and latitude `lat` (radians) in the HEALPix frame:
/// `(cos lat cos lon, cos lat sin lon, sin lat)`. Any finite angles are accepted (a latitude
/// beyond ±π/2 simply continues over the pole); NaN/∞ gives [`Error::NonFinite`].
pub fn lonlat_to_vec(lon: f64, lat: f64) -> Result<DVec3, Error> {
    if !(lon.is_finite() && lat.is_finite()) {
        return Err(Error::NonFinite);
    }
    let (sin_lat, cos_lat) = lat.sin_cos();
    let (sin_lon, cos_lon) = lon.sin_cos();
    Ok(DVec3::new(cos_lat * cos_lon, cos_lat * sin_lon, sin_lat))
}

/// Longitude in `[0, 2π)` and latitude in `[-π/2, π/2]` (radians) of a direction; non-unit input
/// is fine. The latitude is computed as `atan2(z, ρ)`, accurate near the poles. Errors as
/// [`vec_to_face`].
pub fn vec_to_lonlat(v: DVec3) -> Result<(f64, f64), Error> {
    let v = well_scaled(v)?;
    let mut lon = v.y.atan2(v.x);
    if lon < 0.0 {
        lon += TAU;
        if lon >= TAU {
            lon = 0.0;
        }
    }
    let lat = v.z.atan2((v.x * v.x + v.y * v.y).sqrt());
    debug_assert!((0.0..TAU).contains(&lon) && (-FRAC_PI_2..=FRAC_PI_2).contains(&lat));
    Ok((lon, lat))
}
