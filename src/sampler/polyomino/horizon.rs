//! Where a face rectangle lies against a hemisphere's horizon, for culling
//! whole subtrees below it: a conservative test on the rectangle's corners,
//! and, for the level-0 lattice cells that make up the roots, precomputed
//! bounding caps that answer with one dot product each.

use super::frame::Rect;
use glam::DVec3;
use std::f64::consts::FRAC_PI_2;
use std::sync::OnceLock;

/// How a piece relates to the horizon.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum Side {
    Above,
    Below,
    Straddles,
}

/// Classifies a face rectangle against a horizon (HEALPix-frame normal),
/// conservatively: corners are tested, with a margin of 1.5× the rectangle's
/// largest corner-to-corner chord for the curvature of HEALPix edges.
pub(super) fn side_of(face: u8, r: Rect, normal: DVec3) -> Side {
    let corners = [(r.0, r.1), (r.2, r.1), (r.2, r.3), (r.0, r.3)]
        .map(|(x, y)| healpix::face_to_vec(healpix::FacePoint { face, x, y }).unwrap_or(DVec3::Z));
    let chord = corners[0]
        .distance(corners[2])
        .max(corners[1].distance(corners[3]));
    let margin = 1.5 * chord;
    let dots = corners.map(|c| c.dot(normal));
    let lo = dots.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = dots.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if hi < -margin {
        Side::Below
    } else if lo > margin {
        Side::Above
    } else {
        Side::Straddles
    }
}

/// The union of a pentomino's two rectangles.
pub(super) fn bounds(r: &[Rect; 2]) -> Rect {
    (
        r[0].0.min(r[1].0),
        r[0].1.min(r[1].1),
        r[0].2.max(r[1].2),
        r[0].3.max(r[1].3),
    )
}

/// A spherical cap holding a face rectangle: every point of it lies within
/// the angle ρ of `centre`. Kept as sin ρ, since the cap lies wholly above a
/// horizon exactly when `centre · normal > sin ρ` (below when `< −sin ρ`).
#[derive(Clone, Copy, Debug)]
pub(super) struct Cap {
    centre: DVec3,
    sin_radius: f64,
}

/// Boundary samples per rectangle edge for [`Cap::of_rect`].
const CAP_EDGE_STEPS: usize = 32;

impl Cap {
    /// The cap about the rectangle's centre through its farthest point. The
    /// angle from the centre has no maximum inside the rectangle (its only
    /// critical points on the sphere are the centre and its antipode), so
    /// the farthest point is on the boundary: sampled along each edge, plus
    /// twice the largest step between samples, which bounds how much farther
    /// any boundary point between two samples can be.
    pub(super) fn of_rect(face: u8, r: Rect) -> Self {
        let point = |x: f64, y: f64| {
            healpix::face_to_vec(healpix::FacePoint { face, x, y }).unwrap_or(DVec3::Z)
        };
        let angle = |a: DVec3, b: DVec3| a.cross(b).length().atan2(a.dot(b));
        let centre = point(0.5 * (r.0 + r.2), 0.5 * (r.1 + r.3));
        let corners = [(r.0, r.1), (r.2, r.1), (r.2, r.3), (r.0, r.3)];
        let (mut radius, mut step) = (0.0f64, 0.0f64);
        for e in 0..4 {
            let (a, b) = (corners[e], corners[(e + 1) % 4]);
            let mut previous = point(a.0, a.1);
            for s in 0..=CAP_EDGE_STEPS {
                let t = s as f64 / CAP_EDGE_STEPS as f64;
                let p = point(a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
                radius = radius.max(angle(centre, p));
                step = step.max(angle(previous, p));
                previous = p;
            }
        }
        // The 2 steps (about 7e-3 rad for a level-0 lattice cell) also cover
        // the round-off of `side`'s dot product and a normal that is unit
        // only to f32 (1e-7 relative); 1e-9 rad is for caps whose boundary
        // samples are all equidistant.
        let rho = radius + 2.0 * step + 1e-9;
        Self {
            centre,
            // Past a right angle the cap decides nothing.
            sin_radius: if rho < FRAC_PI_2 { rho.sin() } else { 2.0 },
        }
    }

    /// The cap against a horizon (HEALPix-frame normal, unit length).
    #[inline]
    pub(super) fn side(&self, normal: DVec3) -> Side {
        let d = self.centre.dot(normal);
        if d < -self.sin_radius {
            Side::Below
        } else if d > self.sin_radius {
            Side::Above
        } else {
            Side::Straddles
        }
    }
}

/// The caps of the 12 faces' level-0 lattice cells, `[face · 100 + cy · 10 +
/// cx]` (geometry only, so built once per process).
pub(super) fn lattice_cell_caps() -> &'static [Cap] {
    static CAPS: OnceLock<Vec<Cap>> = OnceLock::new();
    CAPS.get_or_init(|| {
        (0..1200)
            .map(|k| {
                let (face, cell) = ((k / 100) as u8, k % 100);
                let (cx, cy) = ((cell % 10) as f64, (cell / 10) as f64);
                Cap::of_rect(
                    face,
                    (cx / 10.0, cy / 10.0, (cx + 1.0) / 10.0, (cy + 1.0) / 10.0),
                )
            })
            .collect()
    })
}

/// A union of cells against a horizon: below (above) when all of them are.
#[inline]
pub(super) fn side_of_cells(sides: impl Iterator<Item = Side>) -> Side {
    let (mut below, mut above) = (true, true);
    for s in sides {
        below &= s == Side::Below;
        above &= s == Side::Above;
    }
    if below {
        Side::Below
    } else if above {
        Side::Above
    } else {
        Side::Straddles
    }
}

/// [`lattice_cell_caps`] by face, `[face][cy · 10 + cx]`, each face's 100
/// padded to 256 with caps that decide nothing (never read), so that a
/// root's `u8` cell index needs no bounds check.
pub(super) fn face_cell_caps() -> &'static [[Cap; 256]] {
    static CAPS: OnceLock<Vec<[Cap; 256]>> = OnceLock::new();
    CAPS.get_or_init(|| {
        let caps = lattice_cell_caps();
        let undecided = Cap {
            centre: DVec3::Z,
            sin_radius: 2.0,
        };
        (0..12)
            .map(|face| {
                std::array::from_fn(|cell| {
                    caps.get(face * 100 + cell)
                        .filter(|_| cell < 100)
                        .copied()
                        .unwrap_or(undecided)
                })
            })
            .collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every cell's boundary, sampled 6× finer than the caps were built
    /// from, lies inside its cap with room for the round-off `side` must
    /// absorb (1e-7 rad); so does the whole cell, as the farthest point is on
    /// the boundary. Without the margin over the sampled radius the room at
    /// the corners, which are sampled exactly, would be 0.
    #[test]
    fn every_lattice_cell_lies_inside_its_cap_with_room() {
        let steps = 6 * CAP_EDGE_STEPS;
        for (k, cap) in lattice_cell_caps().iter().enumerate() {
            let rho = cap.sin_radius.min(1.0).asin();
            let (face, cell) = ((k / 100) as u8, k % 100);
            let (x0, y0) = ((cell % 10) as f64 / 10.0, (cell / 10) as f64 / 10.0);
            for s in 0..=steps {
                let t = s as f64 / steps as f64 / 10.0;
                for (x, y) in [
                    (x0 + t, y0),
                    (x0 + t, y0 + 0.1),
                    (x0, y0 + t),
                    (x0 + 0.1, y0 + t),
                ] {
                    let p = healpix::face_to_vec(healpix::FacePoint {
                        face,
                        x: x.min(1.0),
                        y: y.min(1.0),
                    })
                    .unwrap();
                    let angle = cap.centre.cross(p).length().atan2(cap.centre.dot(p));
                    assert!(angle + 1e-7 <= rho, "cell {k}: {angle} against {rho}");
                }
            }
        }
    }

    /// The per-face caps are the lattice caps, and their padding decides
    /// nothing against any horizon.
    #[test]
    fn face_cell_caps_are_the_lattice_caps_padded_with_undecided_ones() {
        let (all, by_face) = (lattice_cell_caps(), face_cell_caps());
        assert_eq!(by_face.len(), 12);
        let normals = [DVec3::X, DVec3::NEG_Y, DVec3::Z, DVec3::new(0.6, -0.0, 0.8)];
        for (face, caps) in by_face.iter().enumerate() {
            for (cell, cap) in caps.iter().enumerate() {
                if cell < 100 {
                    let want = all[face * 100 + cell];
                    assert_eq!((cap.centre, cap.sin_radius), (want.centre, want.sin_radius));
                } else {
                    for n in normals {
                        assert!(cap.side(n) == Side::Straddles, "face {face} cell {cell}");
                    }
                }
            }
        }
    }

    /// Every point of a lattice cell, on a fine grid including its edges,
    /// lies inside its cap; a horizon the cap calls below (above) has every
    /// such point below (above); and the caps are tight enough to decide
    /// most cells against a random horizon.
    #[test]
    fn lattice_cell_caps_hold_their_cells_and_decide_the_horizon() {
        let caps = lattice_cell_caps();
        let mut state = 0x1234_5678_u64;
        let mut next = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let (mut decided, mut tested) = (0, 0);
        for k in (0..1200).step_by(7) {
            let (face, cell) = ((k / 100) as u8, k % 100);
            let (cx, cy) = ((cell % 10) as f64, (cell / 10) as f64);
            let points: Vec<DVec3> = (0..=40)
                .flat_map(|i| (0..=40).map(move |j| (i, j)))
                .map(|(i, j)| {
                    let (x, y) = ((cx + i as f64 / 40.0) / 10.0, (cy + j as f64 / 40.0) / 10.0);
                    healpix::face_to_vec(healpix::FacePoint { face, x, y }).unwrap()
                })
                .collect();
            for _ in 0..20 {
                let normal = DVec3::new(next(), next(), next()).normalize();
                let side = caps[k].side(normal);
                tested += 1;
                match side {
                    Side::Below => assert!(points.iter().all(|p| p.dot(normal) < 0.0), "cell {k}"),
                    Side::Above => assert!(points.iter().all(|p| p.dot(normal) > 0.0), "cell {k}"),
                    Side::Straddles => continue,
                }
                decided += 1;
            }
            // A horizon through the cell's centre cuts it: never decided.
            let centre = caps[k].centre;
            let across = centre.cross(DVec3::new(0.3, 0.5, 0.7)).normalize();
            assert!(caps[k].side(across) == Side::Straddles, "cell {k}");
        }
        // A cell is about 6° across: a random horizon misses most of them.
        assert!(decided * 10 > tested * 8, "{decided} of {tested}");
    }
}
