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

/// `OFFSETS[k]` = k/240 as 0.64 fixed point, exactly (floor).
const OFFSETS: [u64; 240] = {
    let mut table = [0u64; 240];
    let mut k = 0;
    while k < 240 {
        table[k] = (((k as u128) << 64) / 240) as u64;
        k += 1;
    }
    table
};

/// The threshold offset of a root of rank `rank` (of 20) on the face of rank
/// `face_rank` (of 12): `(rank·12 + face rank)/240` as a 0.64 fixed-point
/// fraction, the least significant part of the threshold of every piece
/// below it. Out-of-range ranks wrap (never produced by the ranking).
#[inline]
pub fn root_offset(rank: u8, face_rank: u8) -> u64 {
    OFFSETS[(usize::from(rank) * 12 + usize::from(face_rank)) % 240]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn root_offsets_are_exact_and_ordered() {
        let mut last = None;
        for k in 0..240u64 {
            let (rank, face) = ((k / 12) as u8, (k % 12) as u8);
            let offset = root_offset(rank, face);
            // offset = floor(k·2^64 / 240): offset·240 ≤ k·2^64 < (offset + 1)·240.
            let scaled = u128::from(k) << 64;
            assert!(u128::from(offset) * 240 <= scaled);
            assert!(scaled < (u128::from(offset) + 1) * 240);
            assert!(last.is_none_or(|l| l < offset));
            last = Some(offset);
        }
    }
}
