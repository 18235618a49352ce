//! The traversals' agreement tests: the AVX2 walk of the f32 tree (module
//! `bvh8`) is on where the CPU has AVX2, and answers as obvhs' own
//! traversal and as testing every triangle do, on the knot scene and on
//! flat faces lying on box planes, with stacks small enough to spill.

use super::*;
use crate::render::geometry::{Geometry, Transform};
use crate::render::material::Material;
use crate::render::meshgen::uv_sphere;
use crate::render::triangle::TriangleHit;

/// A uniformly random unit vector (by rejection, away from 0).
fn random_unit(rng: &mut rand_pcg::Pcg64Mcg) -> Vec3 {
    use rand::RngExt;
    loop {
        let v = Vec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        if (0.01..=1.0).contains(&v.length_squared()) {
            return v.normalize();
        }
    }
}

/// The six axis directions, the negative ones with negative zeros
/// (`-Vec3::X` is (−1, −0, −0)), which both traversals must treat as
/// positive ones.
fn axes() -> [Vec3; 6] {
    [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z]
}

/// The scene's knot on a floor.
fn knot_on_a_floor() -> Geometry {
    use crate::render::meshgen::{TorusKnot, ground_plane};
    let mut g = Geometry::default();
    g.add_mesh_data(
        &TorusKnot::SCENE.mesh(),
        &Transform::IDENTITY,
        Material::DEFAULT_GREY,
    );
    g.add_mesh_data(
        &ground_plane(Vec3::new(0.0, -0.5, 0.0), 12.0),
        &Transform::IDENTITY,
        Material::DEFAULT_GREY,
    );
    g
}

/// 20,000 segments on [`knot_on_a_floor`]: from all around it and from
/// its triangles' centres (as shadow rays leave it), a tenth along the
/// axes, a third ending at distance 1.
fn test_segments(g: &Geometry) -> Vec<(Vec3, Vec3, f32)> {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(7);
    let unit = random_unit;
    (0..20_000)
        .map(|i| {
            let origin = if i % 2 == 0 {
                3.0 * unit(&mut rng)
            } else {
                // From the knot towards elsewhere, as shadow rays leave it.
                let t = &g.triangles[rng.random_range(0..g.triangles.len())];
                Vec3::from((t.v0 + t.v1 + t.v2) / 3.0)
            };
            let direction = if i % 10 == 0 {
                axes()[i / 10 % 6]
            } else {
                unit(&mut rng)
            };
            let t_max = if i % 3 == 0 { 1.0 } else { f32::INFINITY };
            (origin, direction, t_max)
        })
        .collect()
}

/// Where the CPU has AVX2, traversal uses it.
#[test]
fn wide_traversal_is_on_where_the_cpu_has_avx2() {
    let accel = Accel::build(&knot_on_a_floor().triangles);
    assert_eq!(accel.wide_traversal(), bvh8::available());
    #[cfg(target_arch = "x86_64")]
    assert_eq!(
        accel.wide_traversal(),
        std::arch::is_x86_feature_detected!("avx2")
    );
}

/// The AVX2 traversal of the f32 tree answers as obvhs' does: the same
/// occlusion, and the same nearest hit (the same triangle, or another
/// at exactly the same distance), on [`test_segments`].
#[test]
fn avx2_traversal_agrees_with_obvhs() {
    let g = knot_on_a_floor();
    let mut accel = Accel::build(&g.triangles);
    if !accel.wide_traversal() {
        eprintln!("no AVX2 on this CPU: only obvhs' traversal is used");
        return;
    }
    let (mut hits, mut blocked, mut ties) = (0, 0, 0);
    for (origin, direction, t_max) in test_segments(&g) {
        accel.set_wide_traversal(true);
        let (a, oa) = (
            accel.closest_hit(origin, direction, t_max),
            accel.occluded(origin, direction, t_max),
        );
        accel.set_wide_traversal(false);
        let (b, ob) = (
            accel.closest_hit(origin, direction, t_max),
            accel.occluded(origin, direction, t_max),
        );
        assert_eq!(oa, ob, "ray {origin} → {direction}");
        assert_eq!(a.is_some(), b.is_some(), "ray {origin} → {direction}");
        if let (Some(a), Some(b)) = (a, b) {
            assert_eq!(a.t, b.t, "ray {origin} → {direction}");
            if a.triangle == b.triangle {
                assert_eq!(a, b);
            } else {
                ties += 1;
            }
        }
        hits += usize::from(a.is_some());
        blocked += usize::from(oa);
    }
    // Both outcomes are well represented; ties are rare.
    assert!((4000..16_000).contains(&hits), "{hits} hits");
    assert!((4000..16_000).contains(&blocked), "{blocked} occluded");
    assert!(ties < 20, "{ties} ties");
}

/// The AVX2 traversal finds what testing every triangle finds (the
/// nearest distance, and whether anything blocks the segment), on a
/// sphere, a floor, an axis-aligned box and a ceiling, whose flat faces
/// lie on box planes, from rays all around, along the axes and grazing
/// the box's top.
#[test]
fn avx2_traversal_agrees_with_brute_force() {
    use crate::render::meshgen::{MeshData, ground_plane};
    use rand::SeedableRng;
    let mut g = Geometry::default();
    let grey = Material::DEFAULT_GREY;
    g.add_mesh_data(
        &uv_sphere(Vec3::ZERO, 0.5, 64, 32),
        &Transform::IDENTITY,
        grey,
    );
    g.add_mesh_data(
        &ground_plane(Vec3::new(0.0, -0.5, 0.0), 12.0),
        &Transform::IDENTITY,
        grey,
    );
    g.add_mesh_data(
        &ground_plane(Vec3::new(0.0, 2.0, 0.0), 3.0),
        &Transform::IDENTITY,
        grey,
    );
    let (lo, hi) = (Vec3::new(1.0, -0.5, -0.25), Vec3::new(1.5, 0.0, 0.25));
    let corner = |i: u32| {
        Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        )
    };
    let cube = MeshData {
        positions: (0..8).map(corner).collect(),
        normals: Vec::new(),
        triangles: Vec::new(),
        quads: vec![
            [0, 1, 3, 2],
            [4, 6, 7, 5],
            [0, 4, 5, 1],
            [2, 3, 7, 6],
            [0, 2, 6, 4],
            [1, 5, 7, 3],
        ],
    };
    g.add_mesh_data(&cube, &Transform::IDENTITY, grey);
    let accel = Accel::build(&g.triangles);
    let Some(bvh8) = accel.bvh8.as_ref() else {
        eprintln!("no AVX2 on this CPU: only obvhs' traversal is used");
        return;
    };
    let prims = &accel.vertices;
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(11);
    let mut unit = || random_unit(&mut rng);
    let (mut hits, mut blocked) = (0, 0);
    for i in 0..6000 {
        let (origin, direction) = match i % 4 {
            0 => (3.0 * unit(), unit()),
            1 => (0.2 * unit(), unit()),
            // Across the box's top face, level with it or just above.
            2 => (
                Vec3::new(0.6, [0.0, 1e-7, -1e-7][i / 4 % 3], 0.1 * unit().z),
                (Vec3::X + 0.01 * unit()).normalize(),
            ),
            _ => (2.0 * unit(), axes()[i / 4 % 6]),
        };
        let t_max = if i % 5 == 0 { 1.5 } else { f32::INFINITY };
        let origin = origin * accel.scale;
        let t_max = t_max * accel.scale;
        let consts = RayConsts::new(origin, direction);
        let w = WatertightRay::new(origin, direction);
        let nearest = prims
            .iter()
            .filter_map(|v| w.intersect(v, t_max))
            .map(|h| h.t)
            .reduce(f32::min);
        let found = bvh8.closest(&consts, &w, prims, t_max).expect("AVX2");
        assert_eq!(
            found.map(|(_, h)| h.t),
            nearest,
            "ray {origin} → {direction}"
        );
        let occluded = bvh8.occluded(&consts, &w, prims, t_max).expect("AVX2");
        assert_eq!(occluded, nearest.is_some(), "ray {origin} → {direction}");
        hits += usize::from(nearest.is_some());
        blocked += usize::from(occluded);
    }
    assert!((1500..5500).contains(&hits), "{hits} hits");
    assert_eq!(hits, blocked);
}

/// The traversals spill to the heap past their stacks: with room for 0,
/// 1 or 2 pending nodes only, they answer as obvhs does.
#[test]
fn avx2_traversal_with_a_tiny_stack_agrees_with_obvhs() {
    let g = knot_on_a_floor();
    let accel = Accel::build(&g.triangles);
    let (Some(bvh), Some(bvh8)) = (accel.bvh.as_ref(), accel.bvh8.as_ref()) else {
        eprintln!("no AVX2 on this CPU: only obvhs' traversal is used");
        return;
    };
    let prims = &accel.vertices;
    let mut blocked = 0;
    for (origin, direction, t_max) in test_segments(&g).into_iter().step_by(4) {
        let origin = origin * accel.scale;
        let ray = make_ray(origin, direction, t_max * accel.scale);
        let consts = RayConsts::new(origin, direction);
        let w = WatertightRay::new(origin, direction);
        let test = |r: &Ray, id: usize| {
            w.intersect(&prims[id], r.tmax)
                .map_or(f32::INFINITY, |h| h.t)
        };
        let missed = bvh.ray_traverse_miss(ray, test);
        let mut nearest = RayHit::none();
        bvh.ray_traverse(ray, &mut nearest, test);
        let nearest = (nearest.t < ray.tmax).then_some(nearest.t);
        let t_of = |c: Option<Option<(usize, TriangleHit)>>| c.expect("AVX2").map(|(_, h)| h.t);
        let t = ray.tmax;
        assert_eq!(
            bvh8.occluded_with::<0>(&consts, &w, prims, t),
            Some(!missed)
        );
        assert_eq!(
            bvh8.occluded_with::<1>(&consts, &w, prims, t),
            Some(!missed)
        );
        assert_eq!(
            bvh8.occluded_with::<2>(&consts, &w, prims, t),
            Some(!missed)
        );
        // Room for the 8-lane push of a node's children only near the
        // bottom of the stack (9, 12), and always (the default).
        for occluded in [
            bvh8.occluded_with::<9>(&consts, &w, prims, t),
            bvh8.occluded_with::<12>(&consts, &w, prims, t),
            bvh8.occluded(&consts, &w, prims, t),
        ] {
            assert_eq!(occluded, Some(!missed));
        }
        assert_eq!(t_of(bvh8.closest_with::<0>(&consts, &w, prims, t)), nearest);
        assert_eq!(t_of(bvh8.closest_with::<1>(&consts, &w, prims, t)), nearest);
        assert_eq!(t_of(bvh8.closest_with::<2>(&consts, &w, prims, t)), nearest);
        for closest in [
            bvh8.closest_with::<9>(&consts, &w, prims, t),
            bvh8.closest_with::<12>(&consts, &w, prims, t),
            bvh8.closest(&consts, &w, prims, t),
        ] {
            assert_eq!(t_of(closest), nearest);
        }
        blocked += usize::from(!missed);
    }
    assert!((1000..4000).contains(&blocked), "{blocked} occluded");
}
