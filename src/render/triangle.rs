//! Watertight ray–triangle intersection (Woop, Benthin and Wald, "Watertight
//! Ray/Triangle Intersection", JCGT 2013, as used by pbrt-v4): the ray is
//! made the +z axis of a sheared frame, so the three edge functions of a
//! triangle are evaluated from the same vertex coordinates for both
//! triangles that share an edge; a ray through an edge or vertex is then
//! never missed by all the triangles around it (Möller–Trumbore, which
//! obvhs 0.4 ships, computes each triangle's edges separately and lets rays
//! slip through the cracks). Edge values that round to zero are recomputed
//! in f64, and hits closer than the error bound of `t` are rejected, so a
//! ray leaving an offset origin never re-hits its own triangle. Where that
//! bound does not leave the sign of `t` known (a triangle much larger than
//! its distance to the ray), `t` and the barycentrics are computed again in
//! f64; each hit carries the error bound of its `t`.

use crate::render::robust::gamma;
use glam::{DVec2, DVec3, Vec3, Vec3A};

/// A ray in the sheared frame of the watertight test, built once per ray.
#[derive(Clone, Copy, Debug)]
pub struct WatertightRay {
    origin: Vec3A,
    /// The axis of the direction's largest component: the frame's z; x and
    /// y follow cyclically (keeping the frame right-handed).
    kz: usize,
    /// Shear taking the direction to +z: `(-dx/dz, -dy/dz, 1/dz)` in the
    /// permuted axes.
    shear: Vec3,
    /// The primitive the ray leaves from, which the traversals do not test
    /// (`u32::MAX` for none): see [`WatertightRay::leaving`].
    leaving: u32,
}

/// A hit: distance along the ray's direction and the barycentric weights
/// of the three vertices.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleHit {
    pub t: f32,
    /// A bound on the error of `t` along the ray the test works with: the
    /// given one, its direction within the rounding of the shear.
    pub t_error: f32,
    pub barycentric: [f32; 3],
}

impl TriangleHit {
    /// The hit point `origin + t·direction` computed in f32, with a
    /// per-component bound on its distance from the triangle: t's error,
    /// the shear's rounding (which tilts the tested ray by up to two
    /// roundings of each component) and the two roundings of the product
    /// and sum.
    #[inline]
    pub fn point_along(&self, origin: Vec3, direction: Vec3) -> (Vec3, Vec3) {
        let along = self.t * direction;
        let point = origin + along;
        let error = direction.abs() * (self.t_error + gamma(2) * self.t)
            + gamma(2) * (origin.abs() + along.abs());
        (point, error)
    }
}

impl WatertightRay {
    /// The sheared frame of `origin + t·direction`; `direction` must be
    /// finite and non-zero (it need not be unit: `t` is in its units).
    #[inline]
    pub fn new(origin: Vec3, direction: Vec3) -> Self {
        let kz = direction.abs().max_position();
        let kx = (kz + 1) % 3;
        let ky = (kx + 1) % 3;
        let d = direction.to_array();
        let (dx, dy, dz) = (d[kx], d[ky], d[kz]);
        Self {
            origin: Vec3A::from(origin),
            kz,
            shear: Vec3::new(-dx / dz, -dy / dz, 1.0 / dz),
            leaving: u32::MAX,
        }
    }

    /// The same ray, leaving the surface of primitive `primitive` from an
    /// origin offset past its hit point's error to the side the ray goes
    /// ([`crate::render::robust::offset_ray_origin`]). The ray cannot meet
    /// that (flat) triangle again at t > 0, so it is not tested: its test
    /// would only find a distance within rounding of 0, which for a large
    /// triangle (a floor) takes the f64 path every time. `primitive` is a
    /// BVH slot; copies of the triangle in other slots are still tested.
    #[inline]
    #[must_use = "the ray is returned, not changed in place"]
    pub fn leaving(mut self, primitive: u32) -> Self {
        self.leaving = primitive;
        self
    }

    /// Whether the traversals test primitive `p`.
    #[inline(always)]
    pub fn tests(&self, p: u32) -> bool {
        p != self.leaving
    }

    /// The vertex translated to the ray origin, permuted to (KX, KY, KZ) and
    /// sheared in x and y (z keeps its unsheared value, scaled later only on
    /// a hit). Plain multiply-add, not `mul_add`: without a target FMA that
    /// is a libm call, and watertightness needs only the same arithmetic for
    /// every triangle sharing the vertex.
    #[inline(always)]
    fn transform<const KX: usize, const KY: usize, const KZ: usize>(&self, p: Vec3A) -> Vec3 {
        let a = (p - self.origin).to_array();
        let z = a[KZ];
        Vec3::new(a[KX] + self.shear.x * z, a[KY] + self.shear.y * z, z)
    }

    /// The hit of this ray with triangle `v`, if any, with `0 < t < t_max`.
    /// Always inlined: the AVX2 traversal calls it from code compiled for
    /// AVX2, where a call would also cost the switch between instruction
    /// sets (about 25 % of the knot workload's time as a call).
    #[inline(always)]
    pub fn intersect(&self, v: &[Vec3A; 3], t_max: f32) -> Option<TriangleHit> {
        // The permutation as constants, one predictable branch per test.
        match self.kz {
            0 => self.intersect_permuted::<1, 2, 0>(v, t_max),
            1 => self.intersect_permuted::<2, 0, 1>(v, t_max),
            _ => self.intersect_permuted::<0, 1, 2>(v, t_max),
        }
    }

    #[inline(always)]
    fn intersect_permuted<const KX: usize, const KY: usize, const KZ: usize>(
        &self,
        v: &[Vec3A; 3],
        t_max: f32,
    ) -> Option<TriangleHit> {
        let p0 = self.transform::<KX, KY, KZ>(v[0]);
        let p1 = self.transform::<KX, KY, KZ>(v[1]);
        let p2 = self.transform::<KX, KY, KZ>(v[2]);
        // Edge functions: twice the signed areas seen from the ray.
        let mut e0 = p1.x * p2.y - p1.y * p2.x;
        let mut e1 = p2.x * p0.y - p2.y * p0.x;
        let mut e2 = p0.x * p1.y - p0.y * p1.x;
        // Comparisons joined by `|` and `&` rather than `||` and `&&`, here
        // and in the sign test below: the same answers, but the compiler
        // need not branch on each one (the sign test was a chain of up to
        // six branches, whose outcomes vary from triangle to triangle; it is
        // now two, and the render 8–11 % faster). The range test further
        // down, reached by far fewer triangles, gained nothing so.
        if (e0 == 0.0) | (e1 == 0.0) | (e2 == 0.0) {
            // On an edge in f32: decide it exactly enough in f64, the same
            // way for both triangles of the edge.
            let cross = |a: Vec3, b: Vec3| {
                let (a, b) = (
                    DVec2::new(a.x.into(), a.y.into()),
                    DVec2::new(b.x.into(), b.y.into()),
                );
                (a.x * b.y - a.y * b.x) as f32
            };
            e0 = cross(p1, p2);
            e1 = cross(p2, p0);
            e2 = cross(p0, p1);
        }
        if ((e0 < 0.0) | (e1 < 0.0) | (e2 < 0.0)) & ((e0 > 0.0) | (e1 > 0.0) | (e2 > 0.0)) {
            return None;
        }
        let det = e0 + e1 + e2;
        if det == 0.0 {
            return None;
        }
        let sz = self.shear.z;
        let (z0, z1, z2) = (p0.z * sz, p1.z * sz, p2.z * sz);
        let t_scaled = e0 * z0 + e1 * z1 + e2 * z2;
        // The error bound of t_scaled (PBR 4th ed. §6.8.4's bound on t,
        // times |det|): bounds on the errors of the transformed z, x, y, of
        // the edge functions and of their sum with the z's.
        let max_z = z0.abs().max(z1.abs()).max(z2.abs());
        let delta_z = gamma(3) * max_z;
        let max_x = p0.x.abs().max(p1.x.abs()).max(p2.x.abs());
        let max_y = p0.y.abs().max(p1.y.abs()).max(p2.y.abs());
        let delta_x = gamma(5) * (max_x + max_z);
        let delta_y = gamma(5) * (max_y + max_z);
        let delta_e = 2.0 * (gamma(2) * max_x * max_y + delta_y * max_x + delta_x * max_y);
        let max_e = e0.abs().max(e1.abs()).max(e2.abs());
        let delta_scaled = 3.0 * (gamma(3) * max_e * max_z + delta_e * max_z + delta_z * max_e);
        // (false for a NaN or an overflow)
        let sign_known = t_scaled.abs() > delta_scaled;
        if !sign_known {
            // The sign of t is not known in f32 (or something overflowed):
            // a ray near a triangle far larger than its distance to it (a
            // ground plane of 1e6 seen from 1 above it), or leaving a
            // surface. Decide it in f64.
            return self.intersect_precise::<KX, KY, KZ>(v, t_max);
        }
        // Range test before the division (t = t_scaled / det).
        if det < 0.0 && (t_scaled >= 0.0 || t_scaled < t_max * det) {
            return None;
        }
        if det > 0.0 && (t_scaled <= 0.0 || t_scaled > t_max * det) {
            return None;
        }
        let inv_det = 1.0 / det;
        let t = t_scaled * inv_det;
        if t.is_nan() || t >= t_max {
            return None;
        }
        Some(TriangleHit {
            t,
            t_error: delta_scaled * inv_det.abs() + gamma(1) * t,
            barycentric: [e0 * inv_det, e1 * inv_det, e2 * inv_det],
        })
    }

    /// The distance and barycentrics of a triangle that the f32 test found
    /// around the ray but whose `t` it could not tell the sign of, in f64:
    /// the same sheared frame and edge functions from the same f32 vertices
    /// and ray, with f64's error bounds. Whether the ray passes through the
    /// triangle stays the f32 edge test's decision, which is consistent
    /// across shared edges (watertightness). A hit within f64's error of 0
    /// is rejected.
    #[inline(always)]
    fn intersect_precise<const KX: usize, const KY: usize, const KZ: usize>(
        &self,
        v: &[Vec3A; 3],
        t_max: f32,
    ) -> Option<TriangleHit> {
        // The f32 shear, exactly: the frame of a ray whose direction is the
        // given one to within the shear's rounding (an ulp), in which the
        // edge test was decided.
        let o = Vec3::from(self.origin).as_dvec3().to_array();
        let shear = self.shear.as_dvec3();
        let transform = |p: Vec3A| {
            let p = Vec3::from(p).as_dvec3().to_array();
            let a = [p[0] - o[0], p[1] - o[1], p[2] - o[2]];
            let z = a[KZ];
            DVec3::new(a[KX] + shear.x * z, a[KY] + shear.y * z, z)
        };
        let (p0, p1, p2) = (transform(v[0]), transform(v[1]), transform(v[2]));
        let e0 = p1.x * p2.y - p1.y * p2.x;
        let e1 = p2.x * p0.y - p2.y * p0.x;
        let e2 = p0.x * p1.y - p0.y * p1.x;
        let det = e0 + e1 + e2;
        if det == 0.0 {
            return None;
        }
        let (z0, z1, z2) = (p0.z * shear.z, p1.z * shear.z, p2.z * shear.z);
        let t_scaled = e0 * z0 + e1 * z1 + e2 * z2;
        let max_z = z0.abs().max(z1.abs()).max(z2.abs());
        let delta_z = gamma64(3) * max_z;
        let max_x = p0.x.abs().max(p1.x.abs()).max(p2.x.abs());
        let max_y = p0.y.abs().max(p1.y.abs()).max(p2.y.abs());
        let delta_x = gamma64(5) * (max_x + max_z);
        let delta_y = gamma64(5) * (max_y + max_z);
        let delta_e = 2.0 * (gamma64(2) * max_x * max_y + delta_y * max_x + delta_x * max_y);
        let max_e = e0.abs().max(e1.abs()).max(e2.abs());
        let delta_scaled = 3.0 * (gamma64(3) * max_e * max_z + delta_e * max_z + delta_z * max_e);
        // t > 0 beyond its error, and below t_max.
        let ahead = t_scaled * det.signum() > delta_scaled;
        if !ahead {
            return None;
        }
        let inv_det = 1.0 / det;
        let t = t_scaled * inv_det;
        // f32 rounds t to nearest; a hit that rounds up to t_max is past it.
        let t32 = t as f32;
        let within = t32 > 0.0 && t32 < t_max;
        if !within {
            return None;
        }
        Some(TriangleHit {
            t: t32,
            t_error: (delta_scaled * inv_det.abs()) as f32 + gamma(1) * t32,
            barycentric: [
                (e0 * inv_det) as f32,
                (e1 * inv_det) as f32,
                (e2 * inv_det) as f32,
            ],
        })
    }
}

/// γ(n) for f64 roundings.
const fn gamma64(n: u32) -> f64 {
    let nu = n as f64 * (f64::EPSILON * 0.5);
    nu / (1.0 - nu)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn tri(a: Vec3, b: Vec3, c: Vec3) -> [Vec3A; 3] {
        [a.into(), b.into(), c.into()]
    }

    #[test]
    fn hit_distance_and_barycentrics() {
        let (a, b, c) = (
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(2.0, -1.0, 0.0),
            Vec3::new(-1.0, 3.0, 0.0),
        );
        let o = Vec3::new(0.3, 0.2, 5.0);
        let hit = WatertightRay::new(o, -Vec3::Z)
            .intersect(&tri(a, b, c), f32::INFINITY)
            .expect("hit");
        assert!((hit.t - 5.0).abs() < 1e-6);
        let [b0, b1, b2] = hit.barycentric;
        assert!((b0 + b1 + b2 - 1.0).abs() < 1e-6);
        let p = b0 * a + b1 * b + b2 * c;
        assert!((p - Vec3::new(0.3, 0.2, 0.0)).length() < 1e-6, "{p}");
        // Both windings, and t_max bounds the range.
        assert!(
            WatertightRay::new(o, -Vec3::Z)
                .intersect(&tri(a, c, b), f32::INFINITY)
                .is_some()
        );
        assert!(
            WatertightRay::new(o, -Vec3::Z)
                .intersect(&tri(a, b, c), 4.9)
                .is_none()
        );
        assert!(
            WatertightRay::new(o, Vec3::Z)
                .intersect(&tri(a, b, c), f32::INFINITY)
                .is_none()
        );
    }

    #[test]
    fn a_ray_through_a_shared_vertex_hits_one_of_the_fan() {
        // A fan of 16 triangles around the origin, seen along -z from above
        // the shared vertex and the shared edges.
        let fan: Vec<[Vec3A; 3]> = (0..16)
            .map(|i| {
                let a = |k: u32| {
                    let phi = std::f32::consts::TAU * k as f32 / 16.0;
                    Vec3::new(phi.cos(), phi.sin(), 0.1)
                };
                tri(Vec3::ZERO, a(i), a(i + 1))
            })
            .collect();
        for (x, y) in [(0.0f32, 0.0f32), (0.5, 0.0), (0.0, 0.5), (-0.5, 0.0)] {
            let ray = WatertightRay::new(Vec3::new(x, y, 1.0), -Vec3::Z);
            let hits = fan
                .iter()
                .filter(|t| ray.intersect(t, f32::INFINITY).is_some())
                .count();
            assert!(hits >= 1, "ray through ({x}, {y}) slips through the fan");
        }
    }

    /// A ray 1 unit above a triangle 1e10 across, at a shallow angle: the
    /// f32 test cannot tell the sign of its t (8) and hands it to f64,
    /// which finds it; the rejection of hits within rounding of 0 still
    /// holds there (a ray leaving the triangle's plane upwards misses).
    #[test]
    fn a_hit_on_a_huge_triangle_is_found_in_f64() {
        let h = 5e9f32;
        let big = tri(
            Vec3::new(-h, 0.0, h),
            Vec3::new(h, 0.0, h),
            Vec3::new(0.0, 0.0, -h),
        );
        let o = Vec3::new(0.0, 1.0, 0.0);
        let d = Vec3::new(0.0, -0.125, -1.0).normalize();
        let hit = WatertightRay::new(o, d)
            .intersect(&big, f32::INFINITY)
            .expect("hit");
        let exact = 1.0 / f64::from(-d.y);
        assert!((f64::from(hit.t) - exact).abs() < 1e-5, "t {}", hit.t);
        assert!(f64::from(hit.t_error) >= (f64::from(hit.t) - exact).abs());
        // Far below the γ₇ · 5e9 ≈ 2e3 of interpolating its vertices.
        assert!(hit.t_error < 1e-3, "t_error {}", hit.t_error);
        let up = WatertightRay::new(
            Vec3::new(0.0, 1e-6, 0.0),
            Vec3::new(0.0, 0.125, -1.0).normalize(),
        );
        assert!(up.intersect(&big, f32::INFINITY).is_none());
    }

    /// A ray leaving a primitive is not tested against it.
    #[test]
    fn leaving_marks_the_one_primitive_not_tested() {
        let ray = WatertightRay::new(Vec3::ZERO, Vec3::X);
        assert!(ray.tests(0) && ray.tests(7));
        let leaving = ray.leaving(7);
        assert!(leaving.tests(0) && !leaving.tests(7));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]
        /// The point along the ray and its error bound contain a point of
        /// the triangle's plane (the exact plane of the f32 vertices, in
        /// f64), at any scale and for triangles up to 1e6 times larger than
        /// their distance: both the f32 and the f64 paths. The spawn offset
        /// relies on it.
        #[test]
        fn t_error_bounds_the_error_of_t(
            exponent in -30i32..30,
            size in 0i32..20,
            ax in -1.0f32..1.0, az in -1.0f32..1.0,
            bx in -1.0f32..1.0, bz in -1.0f32..1.0,
            cx in -1.0f32..1.0, cz in -1.0f32..1.0,
            tilt in -0.5f32..0.5,
            dx in -1.0f32..1.0, dz in -1.0f32..1.0,
        ) {
            let k = 2f32.powi(exponent);
            let s = k * 2f32.powi(size);
            let corner = |x: f32, z: f32| Vec3::new(x * s, tilt * x * s, z * s);
            let t3 = tri(corner(ax, az), corner(bx, bz), corner(cx, cz));
            let o = Vec3::new(0.0, k, 0.0);
            let d = Vec3::new(dx, -1.0, dz).normalize();
            if let Some(hit) = WatertightRay::new(o, d).intersect(&t3, f32::INFINITY) {
                let v: Vec<DVec3> = t3.iter().map(|p| Vec3::from(*p).as_dvec3()).collect();
                let n = (v[1] - v[0]).cross(v[2] - v[0]).normalize();
                let (point, error) = hit.point_along(o, d);
                let distance = n.dot(point.as_dvec3() - v[0]).abs();
                let allowed = n.abs().dot(error.as_dvec3());
                // The slack is the f64 rounding of this check itself: the
                // normal and the dot product, a few ulps of |point - v0|.
                let slack = 8.0 * f64::EPSILON * (point.as_dvec3() - v[0]).length();
                prop_assert!(
                    distance <= allowed * (1.0 + 1e-9) + slack,
                    "t {} ± {}: the point is {distance} from the plane, allowed {allowed}",
                    hit.t, hit.t_error
                );
            }
        }

        /// Watertightness: a ray aimed at a point of the shared edge of two
        /// triangles, at any scale, hits at least one of them.
        #[test]
        fn rays_through_a_shared_edge_hit_a_triangle(
            exponent in -40i32..30,
            s in 0.0f32..=1.0,
            ox in -1.0f32..1.0, oy in -1.0f32..1.0, oz in -1.0f32..1.0,
            ax in -1.0f32..1.0, ay in -1.0f32..1.0, az in -1.0f32..1.0,
            bx in -1.0f32..1.0, by in -1.0f32..1.0, bz in -1.0f32..1.0,
        ) {
            let k = 2f32.powi(exponent);
            let (a, b) = (Vec3::new(ax, ay, az) * k, Vec3::new(bx, by, bz) * k);
            let o = Vec3::new(ox, oy, oz) * 4.0 * k;
            let edge_point = a + s * (b - a);
            let d = edge_point - o;
            prop_assume!(d.length() > 0.05 * k && (b - a).length() > 0.05 * k);
            // Two apices on opposite sides of the plane through the edge and
            // the ray: seen along the ray, the triangles share the edge and
            // cover both sides of it.
            let side = (b - a).cross(d).normalize_or_zero() * k;
            prop_assume!(side != Vec3::ZERO);
            let mid = a + 0.5 * (b - a);
            let t1 = tri(a, b, mid + side);
            let t2 = tri(b, a, mid - side);
            let ray = WatertightRay::new(o, d.normalize());
            let h1 = ray.intersect(&t1, f32::INFINITY);
            let h2 = ray.intersect(&t2, f32::INFINITY);
            prop_assert!(h1.is_some() || h2.is_some(), "ray {o} → {edge_point} slips between");
        }
    }
}
