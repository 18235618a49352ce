//! Ray queries against the scene's triangles: an obvhs compressed wide BVH8
//! (CWBVH, built in parallel), closest-hit traversal for path segments and
//! early-exit occlusion traversal for shadow rays, with the watertight
//! triangle test of [`crate::render::triangle`] instead of obvhs' own
//! Möller–Trumbore. Where the CPU has AVX2 the tree is traversed in its f32
//! form (module `bvh8`), else by obvhs. Hits carry their point and
//! its rounding-error bound for
//! [`crate::render::robust::offset_ray_origin`].
//!
//! obvhs 0.4's node test clamps every box entry distance to an absolute
//! `1e-4` (`cwbvh::node::EPSILON`), so boxes closer than that to a ray's
//! origin are skipped: a scene 1e-6 units across is invisible, and at any
//! scale nearby geometry is lost. The BVH therefore lives in a space scaled
//! by a power of two (exact in floating point) that puts the scene's largest
//! coordinate near 2^24: there 1e-4 is below the rounding of any coordinate
//! of the scene, and every result is the same as unscaled arithmetic.

use crate::render::bvh8::{self, Bvh8, RayConsts};
use crate::render::robust::barycentric_point_error;
use crate::render::triangle::WatertightRay;
use glam::{Vec2, Vec3, Vec3A};
use obvhs::{
    BvhBuildParams,
    cwbvh::{CwBvh, builder::build_cwbvh_from_tris},
    ray::{Ray, RayHit},
    triangle::Triangle,
};
use std::time::Duration;

/// log2 of the largest coordinate magnitude in BVH space. Large enough that
/// obvhs' 1e-4 entry clamp (2^-13.3) is below the ulp (2^-23 relative) of
/// the largest coordinate; small enough that the watertight test's cubic
/// terms (2^72 here, more for far-away ray origins) stay far from overflow.
const BVH_SPACE_EXPONENT: i32 = 24;

/// 2^k as an f32, exactly, for k in the normal range.
fn power_of_two(k: i32) -> f32 {
    f32::from_bits(((k.clamp(-126, 127) + 127) as u32) << 23)
}

/// The obvhs ray for a segment. Negative zeros in the direction are turned
/// into positive ones (`-0.0 + 0.0 = +0.0`): obvhs 0.4 picks the traversal
/// octant from `direction < 0` but the inverse direction from the sign bit,
/// so a `-0.0` component (e.g. a ray along `-Vec3::Z`) misses everything.
#[inline]
fn make_ray(origin: Vec3, direction: Vec3, t_max: f32) -> Ray {
    Ray::new(
        Vec3A::from(origin),
        Vec3A::from(direction + Vec3::ZERO),
        0.0,
        t_max,
    )
}

/// A closest hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Distance along the (unit) ray direction.
    pub t: f32,
    /// Index of the triangle in the scene's triangle list.
    pub triangle: u32,
    /// Barycentric weights of the second and third vertex; the first has
    /// `1 - u - v`.
    pub barycentric: Vec2,
    /// The hit point, interpolated from the vertices by the barycentrics.
    pub point: Vec3,
    /// Per-component bound on the rounding error of `point`.
    pub point_error: Vec3,
    /// The triangle's index in the BVH's primitive order, for
    /// [`Accel::closest_hit_from`] and [`Accel::occluded_from`].
    primitive: u32,
}

/// The acceleration structure. An empty scene has no BVH and every ray misses.
pub struct Accel {
    bvh: Option<CwBvh>,
    /// Triangle vertices in BVH primitive order, in BVH space.
    vertices: Vec<[Vec3A; 3]>,
    /// Scene index of each entry of `vertices`.
    scene_index: Vec<u32>,
    /// World-to-BVH-space scale (a power of two) and its inverse.
    scale: f32,
    inv_scale: f32,
    /// The same tree with f32 child boxes, for the AVX2 traversal
    /// (module `bvh8`), where the CPU has AVX2.
    bvh8: Option<Bvh8>,
    /// Whether traversal uses `bvh8` (the same answers either way, up to
    /// which of two triangles at exactly the same distance is reported).
    wide: bool,
}

impl Accel {
    /// Builds a CWBVH over `triangles` (finite vertices; obvhs' slowest,
    /// best-quality preset with spatial pre-splits and its parallel PLOC
    /// build).
    pub fn build(triangles: &[Triangle]) -> Self {
        if triangles.is_empty() {
            return Self {
                bvh: None,
                vertices: Vec::new(),
                scene_index: Vec::new(),
                scale: 1.0,
                inv_scale: 1.0,
                bvh8: None,
                wide: false,
            };
        }
        let largest = triangles
            .iter()
            .map(|t| t.v0.abs().max(t.v1.abs()).max(t.v2.abs()).max_element())
            .fold(0.0f32, f32::max);
        let exponent = if largest > 0.0 && largest.is_finite() {
            largest.log2().ceil() as i32
        } else {
            0
        };
        let k = (BVH_SPACE_EXPONENT - exponent).clamp(-120, 120);
        let (scale, inv_scale) = (power_of_two(k), power_of_two(-k));
        let scaled: Vec<Triangle> = triangles
            .iter()
            .map(|t| Triangle {
                v0: t.v0 * scale,
                v1: t.v1 * scale,
                v2: t.v2 * scale,
            })
            .collect();
        let bvh = build_cwbvh_from_tris(
            &scaled,
            BvhBuildParams::very_slow_build(),
            &mut Duration::default(),
        );
        let scene_index = bvh.primitive_indices.clone();
        let vertices = scene_index
            .iter()
            .map(|&i| {
                let t = &scaled[i as usize];
                [t.v0, t.v1, t.v2]
            })
            .collect::<Vec<_>>();
        let bvh8 = bvh8::available()
            .then(|| Bvh8::from_cwbvh(&bvh, &vertices))
            .flatten();
        Self {
            wide: bvh8.is_some(),
            bvh8,
            bvh: Some(bvh),
            vertices,
            scene_index,
            scale,
            inv_scale,
        }
    }

    /// Turns the AVX2 traversal on (where the CPU has it) or off, for
    /// comparing it with obvhs' own; it is on by default where available.
    pub fn set_wide_traversal(&mut self, enabled: bool) {
        self.wide = enabled && self.bvh8.is_some();
    }

    /// Whether traversal uses the AVX2 traversal.
    pub fn wide_traversal(&self) -> bool {
        self.wide
    }

    /// Whether there is no geometry at all.
    pub fn is_empty(&self) -> bool {
        self.bvh.is_none()
    }

    /// The closest hit of the ray `origin + t·direction`, `0 < t < t_max`.
    /// `direction` must be unit length and finite.
    #[inline]
    pub fn closest_hit(&self, origin: Vec3, direction: Vec3, t_max: f32) -> Option<Hit> {
        self.closest(origin, direction, t_max, u32::MAX)
    }

    /// [`Accel::closest_hit`] for a ray leaving the surface at `from`, its
    /// origin offset from `from.point` to the side `direction` goes
    /// ([`crate::render::robust::offset_ray_origin`]): the BVH slot `from`
    /// was found in is not tested, as the ray cannot meet that triangle
    /// again. A copy of the triangle that the spatial pre-splits put in
    /// another leaf is still tested, and rejected by its error bound as
    /// any self-hit is.
    #[inline]
    pub fn closest_hit_from(
        &self,
        from: &Hit,
        origin: Vec3,
        direction: Vec3,
        t_max: f32,
    ) -> Option<Hit> {
        self.closest(origin, direction, t_max, from.primitive)
    }

    /// [`Accel::occluded`] for a ray leaving the surface at `from`, as in
    /// [`Accel::closest_hit_from`].
    #[inline]
    pub fn occluded_from(&self, from: &Hit, origin: Vec3, direction: Vec3, t_max: f32) -> bool {
        self.occluded_leaving(origin, direction, t_max, from.primitive)
    }

    #[inline]
    fn closest(&self, origin: Vec3, direction: Vec3, t_max: f32, leaving: u32) -> Option<Hit> {
        let bvh = self.bvh.as_ref()?;
        let origin = origin * self.scale;
        let t_max = t_max * self.scale;
        let watertight = WatertightRay::new(origin, direction).leaving(leaving);
        let wide = match (&self.bvh8, self.wide) {
            (Some(bvh8), true) => bvh8.closest(
                &RayConsts::new(origin, direction),
                &watertight,
                &self.vertices,
                t_max,
            ),
            _ => None,
        };
        let closest = wide.unwrap_or_else(|| {
            let ray = make_ray(origin, direction, t_max);
            let mut closest = None;
            bvh.ray_traverse(ray, &mut RayHit::none(), |r, id| {
                if !watertight.tests(id as u32) {
                    return f32::INFINITY;
                }
                match watertight.intersect(&self.vertices[id], r.tmax) {
                    Some(h) => {
                        closest = Some((id, h));
                        h.t
                    }
                    None => f32::INFINITY,
                }
            });
            closest
        });
        let (id, h) = closest?;
        let v = self.vertices[id].map(Vec3::from);
        let b = h.barycentric;
        // The hit point from the barycentrics, or along the ray, whichever
        // is known better: interpolating the vertices of a triangle far
        // larger than the hit's distance (a ground plane of 1e10 seen from
        // 1 above it) is off by up to γ₇ times their size, while o + t·d is
        // off by t's error and two roundings.
        let interpolated = b[0] * v[0] + b[1] * v[1] + b[2] * v[2];
        let interpolated_error = barycentric_point_error(b, v);
        let (along, along_error) = h.point_along(origin, direction);
        let (point, point_error) = if along_error.max_element() < interpolated_error.max_element() {
            (along, along_error)
        } else {
            (interpolated, interpolated_error)
        };
        Some(Hit {
            t: h.t * self.inv_scale,
            triangle: self.scene_index[id],
            barycentric: Vec2::new(b[1], b[2]),
            point: point * self.inv_scale,
            point_error: point_error * self.inv_scale,
            primitive: id as u32,
        })
    }

    /// Whether anything lies on the segment `origin + t·direction`, `0 < t < t_max`.
    #[inline]
    pub fn occluded(&self, origin: Vec3, direction: Vec3, t_max: f32) -> bool {
        self.occluded_leaving(origin, direction, t_max, u32::MAX)
    }

    #[inline]
    fn occluded_leaving(&self, origin: Vec3, direction: Vec3, t_max: f32, leaving: u32) -> bool {
        let Some(bvh) = self.bvh.as_ref() else {
            return false;
        };
        let origin = origin * self.scale;
        let t_max = t_max * self.scale;
        let watertight = WatertightRay::new(origin, direction).leaving(leaving);
        if let (Some(bvh8), true) = (&self.bvh8, self.wide)
            && let Some(hit) = bvh8.occluded(
                &RayConsts::new(origin, direction),
                &watertight,
                &self.vertices,
                t_max,
            )
        {
            return hit;
        }
        let ray = make_ray(origin, direction, t_max);
        !bvh.ray_traverse_miss(ray, |r, id| {
            if !watertight.tests(id as u32) {
                return f32::INFINITY;
            }
            watertight
                .intersect(&self.vertices[id], r.tmax)
                .map_or(f32::INFINITY, |h| h.t)
        })
    }
}

#[cfg(test)]
mod traversal_tests;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::geometry::{Geometry, Transform};
    use crate::render::material::Material;
    use crate::render::meshgen::uv_sphere;
    use proptest::prelude::*;

    fn tri(a: Vec3, b: Vec3, c: Vec3) -> Triangle {
        Triangle {
            v0: a.into(),
            v1: b.into(),
            v2: c.into(),
        }
    }

    #[test]
    fn barycentrics_reconstruct_the_hit_point() {
        let (a, b, c) = (
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(2.0, -1.0, 0.0),
            Vec3::new(-1.0, 3.0, 0.0),
        );
        let accel = Accel::build(&[tri(a, b, c)]);
        let origin = Vec3::new(0.3, 0.2, 5.0);
        let hit = accel
            .closest_hit(origin, -Vec3::Z, f32::INFINITY)
            .expect("hit");
        assert!((hit.t - 5.0).abs() < 1e-5);
        let Vec2 { x: u, y: v } = hit.barycentric;
        let p = (1.0 - u - v) * a + u * b + v * c;
        assert!((p - Vec3::new(0.3, 0.2, 0.0)).length() < 1e-5, "{p}");
    }

    #[test]
    fn axis_aligned_rays_with_negative_zeros_hit() {
        let accel = Accel::build(&[tri(
            Vec3::new(-1.0, -1.0, -2.0),
            Vec3::new(1.0, -1.0, -2.0),
            Vec3::new(0.0, 1.0, -2.0),
        )]);
        // -Vec3::Z is (-0, -0, -1).
        let hit = accel
            .closest_hit(Vec3::ZERO, -Vec3::Z, f32::INFINITY)
            .expect("hit");
        assert!((hit.t - 2.0).abs() < 1e-6);
        assert!(accel.occluded(Vec3::ZERO, -Vec3::Z, f32::INFINITY));
    }

    /// Triangles up to the coordinate limit are hit where they are, by both
    /// queries (a ground plane of 2e12 was missed once it was kept).
    #[test]
    fn huge_triangles_are_hit() {
        for h in [5e9f32, 1e12] {
            let accel = Accel::build(&[
                tri(
                    Vec3::new(-h, 0.0, h),
                    Vec3::new(h, 0.0, h),
                    Vec3::new(h, 0.0, -h),
                ),
                tri(
                    Vec3::new(-h, 0.0, h),
                    Vec3::new(h, 0.0, -h),
                    Vec3::new(-h, 0.0, -h),
                ),
            ]);
            let origin = Vec3::new(0.0, 1.0, 0.0);
            let d = Vec3::new(0.1, -1.0, -0.3).normalize();
            let hit = accel.closest_hit(origin, d, f32::INFINITY).expect("hit");
            let p = origin + hit.t * d;
            assert!(
                p.y.abs() < 1e-5 && (hit.t - 1.0 / -d.y).abs() < 1e-5,
                "h {h}: t {} at {p}",
                hit.t
            );
            assert!(accel.occluded(origin, d, f32::INFINITY), "h {h}");
        }
    }

    /// A ray leaving a hit does not meet its own triangle again and still
    /// meets the others: from the floor up to a ceiling, and back down.
    #[test]
    fn rays_leaving_a_hit_skip_only_its_triangle() {
        let floor = tri(
            Vec3::new(-5.0, 0.0, 5.0),
            Vec3::new(5.0, 0.0, 5.0),
            Vec3::new(0.0, 0.0, -5.0),
        );
        let ceiling = tri(
            Vec3::new(-5.0, 2.0, 5.0),
            Vec3::new(0.0, 2.0, -5.0),
            Vec3::new(5.0, 2.0, 5.0),
        );
        let accel = Accel::build(&[floor, ceiling]);
        let down = accel
            .closest_hit(Vec3::new(0.1, 1.0, 0.2), -Vec3::Y, f32::INFINITY)
            .expect("floor");
        assert_eq!(down.triangle, 0);
        let spawn = crate::render::robust::offset_ray_origin(
            down.point,
            down.point_error,
            Vec3::Y,
            Vec3::Y,
        );
        let up = accel
            .closest_hit_from(&down, spawn, Vec3::Y, f32::INFINITY)
            .expect("ceiling");
        assert_eq!(up.triangle, 1);
        assert!((up.t - 2.0).abs() < 1e-5);
        assert!(accel.occluded_from(&down, spawn, Vec3::Y, f32::INFINITY));
        assert!(!accel.occluded_from(&down, spawn, Vec3::Y, 1.9));
        // The skip is what passes the floor, not the error bound: from below
        // the floor, a plain ray hits it, and one marked as leaving it goes
        // through to the ceiling.
        let below = Vec3::new(0.1, -1.0, 0.2);
        let plain = accel
            .closest_hit(below, Vec3::Y, f32::INFINITY)
            .expect("floor");
        assert_eq!(plain.triangle, 0);
        let through = accel
            .closest_hit_from(&down, below, Vec3::Y, f32::INFINITY)
            .expect("ceiling");
        assert_eq!(through.triangle, 1);
        assert!((through.t - 3.0).abs() < 1e-5);
        assert!(accel.occluded(below, Vec3::Y, 0.5 * (1.0 + 3.0)));
        assert!(!accel.occluded_from(&down, below, Vec3::Y, 0.5 * (1.0 + 3.0)));
    }

    #[test]
    fn empty_scene_misses() {
        let accel = Accel::build(&[]);
        assert!(accel.is_empty());
        assert!(
            accel
                .closest_hit(Vec3::ZERO, Vec3::X, f32::INFINITY)
                .is_none()
        );
        assert!(!accel.occluded(Vec3::ZERO, Vec3::X, f32::INFINITY));
    }

    #[test]
    fn closest_of_several_and_occlusion_respects_t_max() {
        let t = |z: f32| {
            tri(
                Vec3::new(-1.0, -1.0, z),
                Vec3::new(1.0, -1.0, z),
                Vec3::new(0.0, 1.0, z),
            )
        };
        let accel = Accel::build(&[t(-3.0), t(-1.0), t(-2.0)]);
        let hit = accel
            .closest_hit(Vec3::ZERO, -Vec3::Z, f32::INFINITY)
            .unwrap();
        assert_eq!(hit.triangle, 1);
        assert!(accel.occluded(Vec3::ZERO, -Vec3::Z, 1.5));
        assert!(!accel.occluded(Vec3::ZERO, -Vec3::Z, 0.5));
        assert!(!accel.occluded(Vec3::ZERO, Vec3::Z, f32::INFINITY));
    }

    /// obvhs alone skips boxes within 1e-4 of the ray origin; in BVH space
    /// nothing is lost: a 1e-6-unit triangle 2e-6 away, and at scale 1 a
    /// triangle 5e-5 away in a scene that also reaches out to 1e3.
    #[test]
    fn geometry_closer_than_obvhs_clamp_is_hit() {
        let small = |k: f32, z: f32| {
            tri(
                Vec3::new(-k, -k, z),
                Vec3::new(k, -k, z),
                Vec3::new(0.0, k, z),
            )
        };
        let accel = Accel::build(&[small(1e-6, -2e-6)]);
        let hit = accel
            .closest_hit(Vec3::ZERO, -Vec3::Z, f32::INFINITY)
            .expect("tiny hit");
        assert!((hit.t - 2e-6).abs() < 1e-12, "t = {}", hit.t);
        assert!((hit.point - Vec3::new(0.0, 0.0, -2e-6)).length() < 1e-12);
        assert!(accel.occluded(Vec3::ZERO, -Vec3::Z, f32::INFINITY));
        let accel = Accel::build(&[small(1.0, -5e-5), small(1.0, -1e3)]);
        let hit = accel
            .closest_hit(Vec3::ZERO, -Vec3::Z, f32::INFINITY)
            .expect("near hit");
        assert_eq!(hit.triangle, 0);
        assert!((hit.t - 5e-5).abs() < 1e-9, "t = {}", hit.t);
        assert!(accel.occluded(Vec3::ZERO, -Vec3::Z, 1e-4));
    }

    /// The reported error bound covers the hit point's distance from the
    /// exact plane of the triangle.
    #[test]
    fn hit_point_error_bounds_the_distance_to_the_plane() {
        let (a, b, c) = (
            Vec3::new(1e4, 0.3, -2.0),
            Vec3::new(1e4 + 1.0, 0.1, -2.5),
            Vec3::new(1e4 + 0.2, 1.3, -1.5),
        );
        let accel = Accel::build(&[tri(a, b, c)]);
        let n = (b - a).as_dvec3().cross((c - a).as_dvec3()).normalize();
        for i in 0..64 {
            let s = i as f32 / 64.0;
            let target = a + 0.3 * s * (b - a) + 0.4 * (1.0 - s) * (c - a);
            let origin = Vec3::new(1e4 - 3.0, 5.0, 4.0);
            let d = (target - origin).normalize();
            let hit = accel.closest_hit(origin, d, f32::INFINITY).expect("hit");
            let off_plane = (hit.point.as_dvec3() - a.as_dvec3()).dot(n).abs();
            let bound = hit.point_error.as_dvec3().dot(n.abs());
            assert!(off_plane <= bound, "{off_plane} > {bound}");
        }
    }

    /// Three shadow rays recorded leaving the inside of the scene's unit
    /// sphere (256 × 128 segments) through the cracks of obvhs'
    /// Möller–Trumbore test, each near an edge on the far side: the
    /// watertight test must stop them.
    #[test]
    fn rays_that_slipped_through_moller_trumbore_cracks_hit() {
        let mut g = Geometry::default();
        g.add_mesh_data(
            &uv_sphere(Vec3::ZERO, 1.0, 256, 128),
            &Transform::IDENTITY,
            Material::DEFAULT_GREY,
        );
        let accel = Accel::build(&g.triangles);
        for (o, d) in [
            (
                Vec3::new(0.06587552, -0.2480503, -0.96619385),
                Vec3::new(-0.8060296, 0.10082268, 0.5832248),
            ),
            (
                Vec3::new(-0.69244677, -0.090480916, -0.7153102),
                Vec3::new(0.47175488, 0.86120486, 0.18913904),
            ),
            (
                Vec3::new(0.8115163, 0.40974578, 0.4158693),
                Vec3::new(-0.6689521, -0.6982657, 0.25480998),
            ),
        ] {
            let hit = accel.closest_hit(o, d, f32::INFINITY);
            assert!(hit.is_some(), "ray {o} → {d} escapes the closed sphere");
            assert!(accel.occluded(o, d, f32::INFINITY));
            // It ends on the sphere, where the chord sagitta allows.
            let p = o + hit.unwrap().t * d;
            assert!((p.length() - 1.0).abs() < 1e-3, "{p}");
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// Rays from outside a sphere towards its centre hit it at distance
        /// |o| - r (up to tessellation), and the hit point lies on the mesh.
        #[test]
        fn rays_towards_a_sphere_hit_it(x in -1.0f32..1.0, y in -1.0f32..1.0, z in -1.0f32..1.0) {
            let dir_out = Vec3::new(x, y, z);
            prop_assume!(dir_out.length() > 0.1);
            let dir_out = dir_out.normalize();
            let mut g = Geometry::default();
            g.add_mesh_data(&uv_sphere(Vec3::ZERO, 1.0, 64, 32), &Transform::IDENTITY, Material::DEFAULT_GREY);
            let accel = Accel::build(&g.triangles);
            let origin = dir_out * 4.0;
            let hit = accel.closest_hit(origin, -dir_out, f32::INFINITY);
            prop_assert!(hit.is_some());
            let hit = hit.unwrap();
            // Chord sagitta of a 64×32 sphere is below 0.005.
            prop_assert!((hit.t - 3.0).abs() < 0.006, "t = {}", hit.t);
            prop_assert!(accel.occluded(origin, -dir_out, 10.0));
        }
    }
}
