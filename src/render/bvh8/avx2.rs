//! The AVX2 traversals of [`Bvh8`]: a node's 8 child boxes tested at once,
//! its hit leaves tested nearest first, and its hit inner children pushed
//! far to near (the nearest visited next without a trip through the stack);
//! closest hit carries each pending node's entry distance to drop those
//! entered past the nearest hit so far.

use super::pending::{PACK, Pending, PendingEntry};
use super::{Bvh8, Node8, ROBUST_EXIT, RayConsts, TriangleHit, WatertightRay, by_rank};
use glam::Vec3A;
use std::arch::x86_64::*;

/// The ray's entry distances into the node's 8 child boxes and the mask
/// of the boxes it meets within `(0, t_max]`.
#[inline]
#[target_feature(enable = "avx2")]
fn child_hits(node: &Node8, ray: &RayConsts, t_max: f32) -> (__m256, u32) {
    let axis = |k: usize| {
        let near = ray.near[k];
        let (near, far) = (&node.planes[k][near], &node.planes[k][near ^ 1]);
        let (o, inv) = (
            _mm256_set1_ps(ray.origin[k]),
            _mm256_set1_ps(ray.inverse[k]),
        );
        // SAFETY: `near` and `far` are 8 f32s each.
        let (near, far) = unsafe {
            (
                _mm256_loadu_ps(near.as_ptr()),
                _mm256_loadu_ps(far.as_ptr()),
            )
        };
        (
            _mm256_mul_ps(_mm256_sub_ps(near, o), inv),
            _mm256_mul_ps(_mm256_sub_ps(far, o), inv),
        )
    };
    let (x0, x1) = axis(0);
    let (y0, y1) = axis(1);
    let (z0, z1) = axis(2);
    let entry = _mm256_max_ps(
        _mm256_max_ps(x0, y0),
        _mm256_max_ps(z0, _mm256_setzero_ps()),
    );
    let exit = _mm256_min_ps(
        _mm256_min_ps(x1, y1),
        _mm256_min_ps(z1, _mm256_set1_ps(t_max)),
    );
    let exit = _mm256_mul_ps(exit, _mm256_set1_ps(ROBUST_EXIT));
    let mask = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(entry, exit)) as u32;
    (entry, mask)
}

/// The lanes of `by_slot` (one per child slot) in increasing rank
/// (rank = slot ^ `octant`), those of the ranks in `ranks` first.
#[inline]
#[target_feature(enable = "avx2")]
fn packed_by_rank(by_slot: __m256i, ranks: u32, octant: u32) -> __m256i {
    let lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    let rank_to_slot = _mm256_xor_si256(lane, _mm256_set1_epi32(octant as i32));
    // SAFETY: `PACK`'s rows are 8 u32s.
    let pack = unsafe { _mm256_loadu_si256(PACK[(ranks & 0xff) as usize].as_ptr().cast()) };
    _mm256_permutevar8x32_epi32(_mm256_permutevar8x32_epi32(by_slot, rank_to_slot), pack)
}

/// Pushes the inner children of `node` whose ranks are the bits of
/// `ranks` (slot = rank ^ `octant`), in increasing rank, so that the
/// highest pops first: with room for 8 more in place, as one permuted
/// 8-lane store (the lanes past the children are written but not
/// counted); else one by one.
#[inline]
#[target_feature(enable = "avx2")]
fn push_children<const N: usize>(
    pending: &mut Pending<u32, N>,
    node: &Node8,
    ranks: u32,
    octant: u32,
) {
    if pending.top + 8 <= N {
        // SAFETY: `child` is 8 u32s; the store writes 8 u32s from
        // `top`, below `N` (checked above).
        unsafe {
            let children = _mm256_loadu_si256(node.child.as_ptr().cast());
            let packed = packed_by_rank(children, ranks, octant);
            _mm256_storeu_si256(pending.stack.as_mut_ptr().add(pending.top).cast(), packed);
        }
        pending.top += ranks.count_ones() as usize;
        return;
    }
    let mut ranks = ranks;
    while ranks != 0 {
        let rank = ranks.trailing_zeros();
        ranks &= ranks - 1;
        pending.push(node.child[(rank ^ octant) as usize]);
    }
}

/// [`push_children`] for the closest-hit traversal: each child with its
/// entry distance from `entries` (by slot), the pairs interleaved into
/// two 8-lane stores.
#[inline]
#[target_feature(enable = "avx2")]
fn push_children_with_entries<const N: usize>(
    pending: &mut Pending<PendingEntry, N>,
    node: &Node8,
    ranks: u32,
    octant: u32,
    entries: __m256,
) {
    if pending.top + 8 <= N {
        // SAFETY: as in `push_children`; the two stores write 8
        // `PendingEntry`s (16 u32s) from `top`, below `N`.
        unsafe {
            let children = _mm256_loadu_si256(node.child.as_ptr().cast());
            let nodes = packed_by_rank(children, ranks, octant);
            // The distances' bits, moved as the nodes are.
            let distances = packed_by_rank(_mm256_castps_si256(entries), ranks, octant);
            // Pairs 0, 1, 4, 5 and 2, 3, 6, 7, then in order.
            let low = _mm256_unpacklo_epi32(nodes, distances);
            let high = _mm256_unpackhi_epi32(nodes, distances);
            let first = _mm256_permute2x128_si256::<0x20>(low, high);
            let second = _mm256_permute2x128_si256::<0x31>(low, high);
            let at = pending
                .stack
                .as_mut_ptr()
                .add(pending.top)
                .cast::<PendingEntry>();
            _mm256_storeu_si256(at.cast(), first);
            _mm256_storeu_si256(at.add(4).cast(), second);
        }
        pending.top += ranks.count_ones() as usize;
        return;
    }
    let mut entry = [0.0f32; 8];
    // SAFETY: `entry` has room for 8 f32s.
    unsafe { _mm256_storeu_ps(entry.as_mut_ptr(), entries) };
    let mut ranks = ranks;
    while ranks != 0 {
        let rank = ranks.trailing_zeros();
        ranks &= ranks - 1;
        let slot = (rank ^ octant) as usize;
        pending.push(PendingEntry {
            node: node.child[slot],
            entry: entry[slot],
        });
    }
}

/// The primitives of the nearest leaf left in `leaves` (a mask by rank),
/// which it is taken out of.
#[inline]
fn next_leaf(node: &Node8, leaves: &mut u32, octant: u32) -> Option<std::ops::Range<u32>> {
    if *leaves == 0 {
        return None;
    }
    let rank = 31 - leaves.leading_zeros();
    *leaves &= !(1 << rank);
    let slot = (rank ^ octant) as usize;
    let first = node.child[slot];
    Some(first..first + u32::from(node.count[slot]))
}

/// Whether `triangle` hits one of the triangles `prims` (by primitive
/// index) below `t_max`.
///
/// # Safety
/// The CPU must have AVX2, and `prims` must hold `bvh.primitives`
/// entries.
#[target_feature(enable = "avx2")]
pub(super) unsafe fn occluded<const N: usize>(
    bvh: &Bvh8,
    ray: &RayConsts,
    triangle: &WatertightRay,
    prims: &[[Vec3A; 3]],
    t_max: f32,
) -> bool {
    let mut pending = Pending::<u32, N>::empty();
    let mut index = 0; // the root
    loop {
        // SAFETY: `index` is the root or an inner slot's child, which
        // the conversion checked is within `nodes`.
        let node = unsafe { bvh.nodes.get_unchecked(index as usize) };
        let (_, hits) = child_hits(node, ray, t_max);
        // Leaves nearest first, then the nearest inner child, the others
        // pushed far to near so that the nearest of them pops first.
        let mut leaves = by_rank(hits & u32::from(node.leaves), ray.octant);
        while let Some(range) = next_leaf(node, &mut leaves, ray.octant) {
            for p in range.filter(|&p| triangle.tests(p)) {
                // SAFETY: leaves refer below `bvh.primitives`, and
                // `prims` is at least that long (checked by the caller).
                let prim = unsafe { prims.get_unchecked(p as usize) };
                if triangle.intersect(prim, t_max).is_some() {
                    return true;
                }
            }
        }
        let mut children = by_rank(hits & u32::from(node.inner), ray.octant);
        if children != 0 {
            // Visited next without a trip through the stack: the order
            // is the one pushing it last and popping it would give.
            let nearest = 31 - children.leading_zeros();
            children &= !(1 << nearest);
            push_children(&mut pending, node, children, ray.octant);
            index = node.child[(nearest ^ ray.octant) as usize];
            continue;
        }
        match pending.pop() {
            Some(next) => index = next,
            None => return false,
        }
    }
}

/// The nearest hit of `triangle` with the triangles `prims` below
/// `t_max`, with its primitive index.
///
/// # Safety
/// The CPU must have AVX2, and `prims` must hold `bvh.primitives`
/// entries.
#[target_feature(enable = "avx2")]
pub(super) unsafe fn closest<const N: usize>(
    bvh: &Bvh8,
    ray: &RayConsts,
    triangle: &WatertightRay,
    prims: &[[Vec3A; 3]],
    mut t_max: f32,
) -> Option<(usize, TriangleHit)> {
    let mut best = None;
    let mut pending = Pending::<PendingEntry, N>::empty();
    let mut next = Some(PendingEntry {
        node: 0, // the root
        entry: 0.0,
    });
    while let Some(PendingEntry { node: index, entry }) = next.take().or_else(|| pending.pop()) {
        if entry > t_max * ROBUST_EXIT {
            continue; // entered only past the nearest hit so far
        }
        // SAFETY: `index` is the root or an inner slot's child, which
        // the conversion checked is within `nodes`.
        let node = unsafe { bvh.nodes.get_unchecked(index as usize) };
        let (entries, hits) = child_hits(node, ray, t_max);
        let mut leaves = by_rank(hits & u32::from(node.leaves), ray.octant);
        while let Some(range) = next_leaf(node, &mut leaves, ray.octant) {
            for p in range.filter(|&p| triangle.tests(p)) {
                // SAFETY: as in `occluded`.
                let prim = unsafe { prims.get_unchecked(p as usize) };
                if let Some(h) = triangle.intersect(prim, t_max) {
                    t_max = h.t;
                    best = Some((p as usize, h));
                }
            }
        }
        let mut children = by_rank(hits & u32::from(node.inner), ray.octant);
        if children != 0 {
            let mut entry = [0.0f32; 8];
            // SAFETY: `entry` has room for 8 f32s.
            unsafe { _mm256_storeu_ps(entry.as_mut_ptr(), entries) };
            // The nearest is taken next without a trip through the stack
            // (the order pushing it last and popping it would give), its
            // entry checked against the nearest hit the same way.
            let nearest = 31 - children.leading_zeros();
            children &= !(1 << nearest);
            push_children_with_entries(&mut pending, node, children, ray.octant, entries);
            let slot = (nearest ^ ray.octant) as usize;
            next = Some(PendingEntry {
                node: node.child[slot],
                entry: entry[slot],
            });
        }
    }
    best
}
