//! Property tests: round trips, index ↔ centre consistency, vertex adjacency, and totality
//! (no panic, errors for bad input) on arbitrary f64 input including NaN, ±∞, 0 and huge values.

mod common;

use common::angle;
use glam::DVec3;
use healpix::*;
use proptest::prelude::*;

fn unit_direction() -> impl Strategy<Value = DVec3> {
    (-1.0f64..=1.0, 0.0f64..std::f64::consts::TAU).prop_map(|(z, phi)| {
        let r = ((1.0 - z) * (1.0 + z)).sqrt();
        DVec3::new(r * phi.cos(), r * phi.sin(), z)
    })
}

fn face_point() -> impl Strategy<Value = FacePoint> {
    (0u8..12, 0.0f64..=1.0, 0.0f64..=1.0).prop_map(|(f, x, y)| FacePoint::new(f, x, y))
}

fn cell() -> impl Strategy<Value = (u8, u64)> {
    (0u8..=MAX_DEPTH).prop_flat_map(|d| (Just(d), 0..n_cells(d)))
}

/// Cell side at `depth` in radians, generously bounded (cells are at most ~1.3× the mean size).
fn max_cell_side(depth: u8) -> f64 {
    1.5 * cell_solid_angle(depth).sqrt()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(4000))]

    /// Every scale from 1e-300 to 1e300, drawn by its exponent: drawn
    /// uniformly in 1e-200..1e200, nearly every scale was above 1e190.
    #[test]
    fn vec_face_vec(v in unit_direction(), scale in (-300i32..=300).prop_map(|e| 10f64.powi(e))) {
        let p = vec_to_face(v * scale).unwrap();
        prop_assert!(p.face < 12 && (0.0..=1.0).contains(&p.x) && (0.0..=1.0).contains(&p.y));
        let w = face_to_vec(p).unwrap();
        prop_assert!(angle(v, w) < 1e-13);
    }

    #[test]
    fn face_vec_face(p in face_point()) {
        let v = face_to_vec(p).unwrap();
        let q = vec_to_face(v).unwrap();
        if q.face == p.face {
            prop_assert!((q.x - p.x).abs() < 1e-13 && (q.y - p.y).abs() < 1e-13, "{:?} {:?}", p, q);
        } else {
            // Only boundary points may change face, and then they map to the same direction.
            prop_assert!(p.x.min(p.y) < 1e-13 || p.x.max(p.y) > 1.0 - 1e-13, "{:?} {:?}", p, q);
            prop_assert!(angle(v, face_to_vec(q).unwrap()) < 1e-13);
        }
    }

    #[test]
    fn hash_of_centre_is_the_cell((depth, index) in cell()) {
        let c = center(depth, index).unwrap();
        prop_assert_eq!(hash(depth, c).unwrap(), index);
        let fp = center_face_point(depth, index).unwrap();
        prop_assert_eq!(face_point_to_index(depth, fp).unwrap(), index);
        prop_assert!(angle(face_to_vec(fp).unwrap(), c) < 1e-15);
        let fc = face_cell(depth, index).unwrap();
        prop_assert_eq!(nested_index(depth, fc).unwrap(), index);
    }

    #[test]
    fn vertices_surround_the_centre((depth, index) in cell()) {
        let c = center(depth, index).unwrap();
        let vs = vertices(depth, index).unwrap();
        let side = max_cell_side(depth);
        for (k, v) in vs.iter().enumerate() {
            prop_assert!((v.length() - 1.0).abs() < 1e-15);
            let d = angle(c, *v);
            prop_assert!(d > 0.0 && d < side, "vertex {} at {} rad, cell side {}", k, d, side);
            // Consecutive vertices are one cell side apart.
            let e = angle(*v, vs[(k + 1) % 4]);
            prop_assert!(e > 0.0 && e < 1.5 * side);
        }
        // Nudging the centre towards a vertex stays in the cell.
        for v in vs {
            prop_assert_eq!(hash(depth, c.lerp(v, 0.5)).unwrap(), index);
        }
    }

    #[test]
    fn neighbours_touch_the_cell((depth, index) in cell()) {
        let nb = neighbours(depth, index).unwrap();
        let c = center(depth, index).unwrap();
        let side = max_cell_side(depth);
        for n in nb.iter() {
            prop_assert!(n != index);
            let d = angle(c, center(depth, n).unwrap());
            prop_assert!(d < 2.5 * side, "neighbour {} of {} at {} rad", n, index, d);
            prop_assert!(neighbours(depth, n).unwrap().iter().any(|m| m == index));
        }
    }

    #[test]
    fn total_on_arbitrary_vectors(
        x in proptest::num::f64::ANY,
        y in proptest::num::f64::ANY,
        z in proptest::num::f64::ANY,
        depth in any::<u8>(),
    ) {
        let v = DVec3::new(x, y, z);
        let finite = v.is_finite();
        let zero = finite && v == DVec3::ZERO;
        for r in [
            vec_to_face(v).map(|_| ()),
            vec_to_lonlat(v).map(|_| ()),
            hash(depth.min(MAX_DEPTH), v).map(|_| ()),
            hash_with_offset(depth.min(MAX_DEPTH), v).map(|_| ()),
        ] {
            match r {
                Ok(()) => prop_assert!(finite && !zero),
                Err(Error::NonFinite) => prop_assert!(!finite),
                Err(Error::ZeroVector) => prop_assert!(zero),
                Err(e) => prop_assert!(false, "unexpected {}", e),
            }
        }
        if finite && !zero {
            let p = vec_to_face(v).unwrap();
            prop_assert!(p.face < 12 && (0.0..=1.0).contains(&p.x) && (0.0..=1.0).contains(&p.y));
            let (lon, lat) = vec_to_lonlat(v).unwrap();
            prop_assert!((0.0..std::f64::consts::TAU).contains(&lon));
            prop_assert!(lat.abs() <= std::f64::consts::FRAC_PI_2);
        }
        if depth > MAX_DEPTH {
            prop_assert_eq!(hash(depth, v), Err(Error::InvalidDepth(depth)));
        }
        let _ = lonlat_to_vec(x, y);
    }

    #[test]
    fn total_on_arbitrary_face_points(
        face in any::<u8>(),
        x in proptest::num::f64::ANY,
        y in proptest::num::f64::ANY,
        depth in any::<u8>(),
    ) {
        let p = FacePoint::new(face, x, y);
        let on_face = face < 12 && (0.0..=1.0).contains(&x) && (0.0..=1.0).contains(&y);
        match face_to_vec(p) {
            Ok(v) => {
                prop_assert!(on_face);
                prop_assert!((v.length() - 1.0).abs() < 1e-15);
            }
            Err(Error::InvalidFace(f)) => prop_assert!(f == face && face >= 12),
            Err(Error::NonFinite) => prop_assert!(!(x.is_finite() && y.is_finite())),
            Err(e @ Error::OutOfFace { .. }) => {
                prop_assert!(!on_face);
                let (ex, ey) = e.out_of_face_coordinates().unwrap();
                prop_assert!(ex.to_bits() == x.to_bits() && ey.to_bits() == y.to_bits());
            }
            Err(e) => prop_assert!(false, "unexpected {}", e),
        }
        let r = face_point_to_index(depth, p);
        prop_assert_eq!(r.is_ok(), on_face && depth <= MAX_DEPTH);
    }

    #[test]
    fn total_on_arbitrary_indices(depth in any::<u8>(), index in any::<u64>()) {
        let valid = depth <= MAX_DEPTH && index < n_cells(depth);
        prop_assert_eq!(center(depth, index).is_ok(), valid);
        prop_assert_eq!(vertices(depth, index).is_ok(), valid);
        prop_assert_eq!(neighbours(depth, index).is_ok(), valid);
        prop_assert_eq!(face_cell(depth, index).is_ok(), valid);
        let _ = n_cells(depth);
        prop_assert!(cell_solid_angle(depth) >= 0.0);
        if let Err(e) = center(depth, index) {
            prop_assert!(!e.to_string().is_empty());
        }
    }
}
