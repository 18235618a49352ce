//! The direction conventions, in one place: Mitsuba 3's lat-long mapping
//! between image coordinates `(u, v)` and world directions (+Y up), the
//! rotation of a probe about +Y, and the proper rotation between the world
//! frame and the HEALPix frame (z polar) that the importance map and the
//! samplers use.
//!
//! Lat-long mapping (Mitsuba 3's `envmap`): `φ = 2πu`, `θ = πv`,
//! `d = (sin φ sin θ, cos θ, −cos φ sin θ)`. `u` is the column coordinate in
//! `[0, 1)` (pixel `i` has its centre at `(i + 0.5)/w`), `v` is the row
//! coordinate (row 0 is the top of the sky, `θ = 0`, direction +Y). At
//! `u = 0, v = ½` the direction is −Z.
//!
//! World → HEALPix: `healpix (x, y, z) = (world.z, world.x, world.y)`, a
//! cyclic permutation of the axes (determinant +1, so a proper rotation). The
//! HEALPix pole is the world's up axis, and a lat-long row (fixed `θ`) is a
//! HEALPix ring of constant `z = cos θ`, with HEALPix longitude
//! `φ_h = atan2(world.x, world.z) = π − φ` (mod 2π).

use glam::{DVec3, Vec3};
use std::f64::consts::{PI, TAU};

/// The world direction (+Y up) of lat-long coordinates `(u, v)`, before any
/// probe rotation. `u` wraps; `v` is clamped to `[0, 1]`.
pub fn uv_to_direction(u: f32, v: f32) -> Vec3 {
    let phi = std::f32::consts::TAU * u;
    let theta = std::f32::consts::PI * v.clamp(0.0, 1.0);
    let (sin_phi, cos_phi) = phi.sin_cos();
    let (sin_theta, cos_theta) = theta.sin_cos();
    Vec3::new(sin_phi * sin_theta, cos_theta, -cos_phi * sin_theta)
}

/// The lat-long coordinates `(u, v)` of a world direction (need not be unit),
/// before any probe rotation: `u ∈ [0, 1)`, `v ∈ [0, 1]`. A zero or non-finite
/// direction maps to `(0, 0)` rather than NaN.
pub fn direction_to_uv(direction: Vec3) -> (f32, f32) {
    let d = direction.as_dvec3();
    let len = d.length();
    if !(len.is_finite() && len > 0.0) {
        return (0.0, 0.0);
    }
    let cos_theta = (d.y / len).clamp(-1.0, 1.0);
    let theta = cos_theta.acos();
    let mut phi = d.x.atan2(-d.z);
    if phi < 0.0 {
        phi += TAU;
    }
    let mut u = (phi / TAU) as f32;
    if u >= 1.0 {
        // f64 → f32 rounding can land exactly on 1.
        u = 0.0;
    }
    (u, (theta / PI) as f32)
}

/// Whether `direction` is a direction at all: every component finite and
/// not all zero. Its length does not matter (every finite non-zero f32
/// vector has a finite f64 normalisation, which is what locates pixels and
/// cells). This is the contract of [`crate::sampler::EnvSampler::pdf`] and
/// `eval`, and of [`super::Probe::eval`]: anything else has density 0 and
/// radiance black.
#[inline]
pub fn is_direction(direction: Vec3) -> bool {
    direction.is_finite() && direction != Vec3::ZERO
}

/// `direction` times a power of two (exact: the same direction) that
/// brings its largest component within `[2^-64, 2^64]`, so that f32
/// arithmetic on it (a rotation, a dot product) neither overflows nor
/// rounds subnormal components to a few multiples of the smallest one;
/// unchanged if it is zero or not finite, or already in range.
#[inline]
pub fn in_unit_range(direction: Vec3) -> Vec3 {
    const LOW: f32 = 5.421_011e-20; // 2^-64
    const HIGH: f32 = 1.844_674_4e19; // 2^64
    let largest = direction.abs().max_element();
    if (LOW..=HIGH).contains(&largest) || !largest.is_finite() || largest == 0.0 {
        return direction;
    }
    if largest > HIGH {
        return direction * LOW;
    }
    // At least 2^-149: two steps at most.
    let mut scaled = direction * HIGH;
    if scaled.abs().max_element() < LOW {
        scaled *= HIGH;
    }
    scaled
}

/// The HEALPix-frame vector (z polar) of a world direction (+Y up).
pub fn world_to_healpix(world: Vec3) -> DVec3 {
    let w = world.as_dvec3();
    DVec3::new(w.z, w.x, w.y)
}

/// The world direction (+Y up) of a HEALPix-frame vector (z polar); the
/// inverse of [`world_to_healpix`].
pub fn healpix_to_world(healpix: DVec3) -> Vec3 {
    Vec3::new(healpix.y as f32, healpix.z as f32, healpix.x as f32)
}

/// A right-handed rotation about world +Y, as Mitsuba's
/// `to_world = rotate([0, 1, 0], angle)`: a probe texel whose unrotated
/// direction is `d(u, v)` appears in world direction `R·d(u, v) = d(u − angle/360°, v)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotationY {
    cos: f32,
    sin: f32,
    /// The angle as a fraction of a full turn, for the lat-long shortcut.
    turns: f64,
}

impl RotationY {
    /// A rotation by `degrees` about +Y (finite; any size).
    ///
    /// The angle is reduced to `[0°, 360°)` first, once, and both the
    /// rotation's cos/sin and [`RotationY::turns`] (which the importance
    /// map's lat-long shortcut uses) come from the reduced angle, so the two
    /// agree for any angle. `rem_euclid` on f64 is exact, whereas without
    /// it a huge angle (1e17°) gives `turns` from a quotient rounded to a
    /// multiple of 1/32 turn and cos/sin of radians that differ from it.
    pub fn from_degrees(degrees: f64) -> Self {
        let reduced = degrees.rem_euclid(360.0);
        // `rem_euclid` may round a tiny negative angle up to 360 itself.
        let reduced = if reduced >= 360.0 { 0.0 } else { reduced };
        let radians = reduced.to_radians();
        let turns = reduced / 360.0;
        let turns = if turns >= 1.0 { 0.0 } else { turns };
        Self {
            cos: radians.cos() as f32,
            sin: radians.sin() as f32,
            turns,
        }
    }

    /// The angle as a fraction of a full turn, in `[0, 1)`.
    pub fn turns(self) -> f64 {
        self.turns
    }

    /// Probe frame → world frame.
    pub fn apply(self, d: Vec3) -> Vec3 {
        Vec3::new(
            self.cos * d.x + self.sin * d.z,
            d.y,
            -self.sin * d.x + self.cos * d.z,
        )
    }

    /// World frame → probe frame.
    pub fn invert(self, d: Vec3) -> Vec3 {
        Vec3::new(
            self.cos * d.x - self.sin * d.z,
            d.y,
            self.sin * d.x + self.cos * d.z,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Into range by an exact power of two; in range, zero and non-finite
    /// unchanged.
    #[test]
    fn in_unit_range_scales_by_a_power_of_two() {
        let tiny = f32::from_bits(1);
        for d in [
            Vec3::new(4.0, 0.0, -6.0) * tiny,
            Vec3::new(tiny, 0.0, 0.0),
            Vec3::new(1e-30, -3e-31, 0.0),
            Vec3::new(f32::MAX, -f32::MAX, 1.0),
            Vec3::new(3e25, 1.0, -2e20),
        ] {
            let r = in_unit_range(d);
            let largest = r.abs().max_element();
            assert!(
                (2f32.powi(-64)..=2f32.powi(64)).contains(&largest),
                "{d} → {r}"
            );
            let scale = f64::from(largest) / f64::from(d.abs().max_element());
            assert_eq!(scale.log2().fract(), 0.0, "a power of two: {scale}");
            // Each component scaled exactly, but for those that underflow.
            for (a, b) in d.to_array().into_iter().zip(r.to_array()) {
                let exact = f64::from(a) * scale;
                if exact == 0.0 || exact.abs() >= f64::from(f32::MIN_POSITIVE) {
                    assert_eq!(exact, f64::from(b), "{d} → {r}");
                }
            }
        }
        for d in [
            Vec3::ONE,
            Vec3::ZERO,
            Vec3::new(f32::NAN, 1.0, 0.0),
            Vec3::INFINITY,
        ] {
            assert_eq!(
                in_unit_range(d).to_array().map(f32::to_bits),
                d.to_array().map(f32::to_bits)
            );
        }
    }

    #[test]
    fn row_zero_is_up_and_u_zero_is_minus_z() {
        assert!((uv_to_direction(0.3, 0.0) - Vec3::Y).length() < 1e-6);
        assert!((uv_to_direction(0.3, 1.0) + Vec3::Y).length() < 1e-6);
        assert!((uv_to_direction(0.0, 0.5) - Vec3::NEG_Z).length() < 1e-6);
        // φ = π/2: d = (1, 0, 0).
        assert!((uv_to_direction(0.25, 0.5) - Vec3::X).length() < 1e-6);
    }

    #[test]
    fn uv_round_trip() {
        for i in 0..64 {
            for j in 1..32 {
                let (u, v) = ((i as f32 + 0.5) / 64.0, (j as f32) / 32.0);
                let (u2, v2) = direction_to_uv(uv_to_direction(u, v));
                let du = (u - u2).abs().min(1.0 - (u - u2).abs());
                assert!(du < 1e-5 && (v - v2).abs() < 1e-5, "{u},{v} -> {u2},{v2}");
            }
        }
        assert_eq!(direction_to_uv(Vec3::ZERO), (0.0, 0.0));
        assert_eq!(direction_to_uv(Vec3::splat(f32::NAN)), (0.0, 0.0));
    }

    #[test]
    fn healpix_frame_round_trips_and_is_proper() {
        let d = Vec3::new(0.3, -0.5, 0.8).normalize();
        assert!((healpix_to_world(world_to_healpix(d)) - d).length() < 1e-6);
        let (x, y, z) = (
            world_to_healpix(Vec3::X),
            world_to_healpix(Vec3::Y),
            world_to_healpix(Vec3::Z),
        );
        // Right-handed: image of X × image of Y = image of Z.
        assert!((x.cross(y) - z).length() < 1e-12);
        // World up is the HEALPix pole.
        assert_eq!(y, DVec3::Z);
        // φ_h = π − φ along a ring.
        let u = 0.1f32;
        let h = world_to_healpix(uv_to_direction(u, 0.5));
        let phi_h = h.y.atan2(h.x).rem_euclid(TAU);
        assert!((phi_h - (PI - TAU * u as f64).rem_euclid(TAU)).abs() < 1e-6);
    }

    #[test]
    fn rotation_moves_features_as_documented() {
        let r = RotationY::from_degrees(90.0);
        let d = uv_to_direction(0.5, 0.3);
        let moved = r.apply(d);
        assert!((moved - uv_to_direction(0.25, 0.3)).length() < 1e-5);
        assert!((r.invert(moved) - d).length() < 1e-6);
        // +90° right-handed about Y takes +Z to +X.
        assert!((r.apply(Vec3::Z) - Vec3::X).length() < 1e-6);
    }
}
