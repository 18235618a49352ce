//! Where a face rectangle lies against a hemisphere's horizon, for culling
//! whole subtrees below it: a conservative test on the rectangle's corners.

use super::frame::Rect;
use glam::DVec3;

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
