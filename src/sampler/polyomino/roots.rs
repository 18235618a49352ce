//! The ranks of the level-0 pieces: the least significant part of every
//! threshold. Level-0 codes are all 0, so without a rank all 20 roots of a
//! patch (and the 12 faces' patches) would share one threshold; the ranks
//! order them farthest-point first within the patch and across the faces,
//! so any prefix of the order is spread evenly.

use super::frame;
use crate::tiling::SeedPatch;
use glam::DVec3;

/// Farthest-point order of `points` (starting nearest to `start`): each next
/// point is the one farthest from all chosen so far, which spreads any prefix
/// of the order evenly, like void-and-cluster ranks.
pub(super) fn farthest_point_order<const N: usize>(points: &[DVec3; N], start: DVec3) -> [u8; N] {
    let mut chosen = [false; N];
    let mut rank = [0u8; N];
    let mut dist = [f64::INFINITY; N];
    let mut next = (0..N)
        .min_by(|&a, &b| {
            points[a]
                .distance(start)
                .total_cmp(&points[b].distance(start))
        })
        .unwrap_or(0);
    for r in 0..N {
        chosen[next] = true;
        rank[next] = r as u8;
        for i in 0..N {
            dist[i] = dist[i].min(points[i].distance(points[next]));
        }
        next = (0..N)
            .filter(|&i| !chosen[i])
            .max_by(|&a, &b| dist[a].total_cmp(&dist[b]).then(b.cmp(&a)))
            .unwrap_or(0);
    }
    rank
}

/// Ranks of the 20 level-0 pieces of a patch. Level-0 codes are all 0, so
/// without a rank every root would share one threshold and be accepted or
/// rejected together; the rank becomes the least significant part of each
/// piece's threshold.
pub fn root_ranks(patch: &SeedPatch) -> [u8; 20] {
    let centroids = patch.pieces.map(|p| {
        let c = p.position(crate::tables::P_CENTROID.x, crate::tables::P_CENTROID.y);
        DVec3::new(c.x, c.y, 0.0) / frame::PATCH_UNITS
    });
    farthest_point_order(&centroids, DVec3::new(0.5, 0.5, 0.0))
}

/// Ranks of the 12 base faces, farthest-point ordered on the sphere.
pub(super) fn face_ranks() -> [u8; 12] {
    let centres = std::array::from_fn(|f| healpix::center(0, f as u64).unwrap_or(DVec3::Z));
    farthest_point_order(&centres, DVec3::Z)
}
