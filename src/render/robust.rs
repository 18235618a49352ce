//! Floating-point robustness of ray spawning: the γ(n) bound of n rounded
//! operations, the error bound of a hit point interpolated from barycentrics,
//! and the origin offset that puts a new ray's origin just past that error
//! box on the side of the surface the ray leaves towards (the construction
//! of pbrt-v4, "Robust spawned ray origins", PBR 4th ed. §6.8.6). Offsets
//! are proportional to the hit point's own rounding error, so they scale
//! with the scene: no absolute epsilon, hence no acne at 1e7 units and no
//! origin pushed through a 1e-6-unit object.

use glam::Vec3;

/// Unit roundoff of f32 (half an ulp of 1).
const UNIT_ROUNDOFF: f32 = f32::EPSILON * 0.5;

/// γ(n) = n·u / (1 − n·u): bounds the relative error of n chained f32
/// roundings (Higham). Meaningful for n·u < 1, i.e. any small n.
#[inline]
pub const fn gamma(n: u32) -> f32 {
    let nu = n as f32 * UNIT_ROUNDOFF;
    nu / (1.0 - nu)
}

/// Absolute error bound of `b0·p0 + b1·p1 + b2·p2` evaluated in f32 with
/// barycentrics summing to 1 (per component: γ(7)·Σ|bᵢ·pᵢ|).
#[inline]
pub fn barycentric_point_error(b: [f32; 3], p: [Vec3; 3]) -> Vec3 {
    gamma(7) * ((b[0] * p[0]).abs() + (b[1] * p[1]).abs() + (b[2] * p[2]).abs())
}

/// The origin for a ray leaving the surface point `p` (whose components are
/// within `error` of the exact point) in direction `w`: `p` moved along the
/// geometric normal `ng` past the error box, to the side of `w` (`w·ng < 0`
/// moves it behind the surface, as a transmitted ray needs), each moved
/// component then rounded one more ulp away from `p` so that the rounding of
/// the addition cannot pull it back into the box. `ng` need not face `w`.
#[inline]
pub fn offset_ray_origin(p: Vec3, error: Vec3, ng: Vec3, w: Vec3) -> Vec3 {
    let distance = ng.abs().dot(error);
    let mut offset = distance * ng;
    if w.dot(ng) < 0.0 {
        offset = -offset;
    }
    let moved = p + offset;
    let away = |x: f32, o: f32| {
        if o > 0.0 {
            x.next_up()
        } else if o < 0.0 {
            x.next_down()
        } else {
            x
        }
    };
    Vec3::new(
        away(moved.x, offset.x),
        away(moved.y, offset.y),
        away(moved.z, offset.z),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn gamma_grows_with_the_number_of_operations() {
        assert!(gamma(1) > UNIT_ROUNDOFF && gamma(1) < 1.0001 * UNIT_ROUNDOFF);
        assert!(gamma(3) < gamma(5) && gamma(5) < gamma(7));
        assert!(gamma(7) > 7.0 * UNIT_ROUNDOFF);
    }

    #[test]
    fn offset_follows_the_new_direction_not_the_normal_orientation() {
        let p = Vec3::new(1.0, 2.0, 3.0);
        let err = Vec3::splat(1e-6);
        let out = offset_ray_origin(p, err, Vec3::Z, Vec3::new(0.0, 0.6, 0.8));
        let back = offset_ray_origin(p, err, Vec3::Z, Vec3::new(0.0, 0.6, -0.8));
        assert!(out.z > p.z + 1e-6 && back.z < p.z - 1e-6, "{out} {back}");
        // Flipping the normal does not change the side.
        assert_eq!(
            offset_ray_origin(p, err, -Vec3::Z, Vec3::new(0.0, 0.6, 0.8)),
            out
        );
        // Components the normal does not move stay put.
        assert_eq!((out.x, out.y), (p.x, p.y));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]
        /// At any scale, the offset origin lies strictly outside the error
        /// box around the point, on the side of the ray: the signed distance
        /// of every corner of the box to the offset origin, along the normal,
        /// has the sign of the ray.
        #[test]
        fn offset_origin_clears_the_error_box(
            exponent in -30i32..30,
            px in -1.0f32..1.0, py in -1.0f32..1.0, pz in -1.0f32..1.0,
            nx in -1.0f32..1.0, ny in -1.0f32..1.0, nz in -1.0f32..1.0,
            up in any::<bool>(),
        ) {
            let n = Vec3::new(nx, ny, nz);
            prop_assume!(n.length() > 0.1);
            let n = n.normalize();
            let scale = 2f32.powi(exponent);
            let p = Vec3::new(px, py, pz) * scale;
            let b = [0.2f32, 0.3, 0.5];
            let verts = [p * 1.5, p * 0.5, p];
            let err = barycentric_point_error(b, verts);
            let w = if up { n } else { -n };
            let o = offset_ray_origin(p, err, n, w);
            // Exact enough in f64: the corners and the dot product.
            for corner in 0..8 {
                let s = |bit: u32| if corner & (1 << bit) != 0 { 1.0 } else { -1.0 };
                let c = p.as_dvec3() + err.as_dvec3() * glam::DVec3::new(s(0), s(1), s(2));
                let along = (o.as_dvec3() - c).dot(w.as_dvec3());
                prop_assert!(along > 0.0, "corner {c} origin {o} w {w}");
            }
        }
    }
}
