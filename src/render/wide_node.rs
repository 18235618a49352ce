//! CWBVH traversal with the 8 children of a node tested at once in AVX2,
//! chosen at run time where the CPU has it (obvhs 0.4 compiles its node
//! test for the baseline x86-64, SSE2, which tests 4 children at a time and
//! widens the 48 quantised plane bytes to floats one by one). The arithmetic
//! is obvhs' own, operation for operation (multiply then add, the same
//! max/min operand order, its `1e-4` entry clamp), so the hit masks, the
//! traversal order and every image are the same as with obvhs' traversal;
//! only the instructions differ. Occlusion queries walk the tree with a
//! plain stack of node indices instead of obvhs' grouped traversal state
//! (a little cheaper per node, and the answer does not depend on the order,
//! as a shadow ray's extent never shrinks). Without AVX2 the caller uses
//! obvhs.

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use glam::UVec2;
    use obvhs::cwbvh::{CwBvh, node::CwBvhNode};
    use obvhs::ray::{Ray, RayHit};
    use std::arch::x86_64::*;

    /// obvhs' `cwbvh::node::EPSILON`: the least entry distance of a box.
    const ENTRY_CLAMP: f32 = 0.0001;

    /// The 8 quantised planes `q` as floats.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn widen(q: &[u8; 8]) -> __m256 {
        // SAFETY: `q` is 8 readable bytes, what `_mm_loadl_epi64` reads.
        let bytes = unsafe { _mm_loadl_epi64(q.as_ptr().cast::<__m128i>()) };
        _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(bytes))
    }

    /// The entry and exit distances of the ray along one axis, for the 8
    /// children: `(lo · scale + offset, hi · scale + offset)` with the
    /// planes swapped for a negative direction.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn slab(
        min: &[u8; 8],
        max: &[u8; 8],
        negative: bool,
        scale: f32,
        offset: f32,
    ) -> (__m256, __m256) {
        let (near, far) = if negative { (max, min) } else { (min, max) };
        let (scale, offset) = (_mm256_set1_ps(scale), _mm256_set1_ps(offset));
        (
            _mm256_add_ps(_mm256_mul_ps(widen(near), scale), offset),
            _mm256_add_ps(_mm256_mul_ps(widen(far), scale), offset),
        )
    }

    /// The 8-bit mask of the node's children whose boxes the ray enters,
    /// by child slot (empty slots included; their metadata is 0).
    #[inline]
    #[target_feature(enable = "avx2")]
    fn child_hits(node: &CwBvhNode, ray: &Ray) -> u32 {
        let scale = node.compute_extent() * ray.inv_direction;
        let offset = (glam::Vec3A::from(node.p) - ray.origin) * ray.inv_direction;
        let d = ray.direction;
        let (x0, x1) = slab(
            &node.child_min_x,
            &node.child_max_x,
            d.x < 0.0,
            scale.x,
            offset.x,
        );
        let (y0, y1) = slab(
            &node.child_min_y,
            &node.child_max_y,
            d.y < 0.0,
            scale.y,
            offset.y,
        );
        let (z0, z1) = slab(
            &node.child_min_z,
            &node.child_max_z,
            d.z < 0.0,
            scale.z,
            offset.z,
        );
        let entry = _mm256_max_ps(x0, _mm256_max_ps(y0, z0));
        let exit = _mm256_min_ps(x1, _mm256_min_ps(y1, z1));
        let entry = _mm256_max_ps(entry, _mm256_set1_ps(ENTRY_CLAMP));
        let exit = _mm256_min_ps(exit, _mm256_set1_ps(ray.tmax));
        _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OS>(entry, exit)) as u32
    }

    /// The node's hit mask for `ray`, as obvhs' `CwBvhNode::intersect_ray`
    /// computes it: children's traversal bits in the high byte, leaf
    /// primitives' bits below.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn intersect_node(node: &CwBvhNode, ray: &Ray, oct_inv4: u32) -> u32 {
        let mut hit = child_hits(node, ray);
        let (child_bits8, bit_index8) = node.get_child_and_index_bits(oct_inv4);
        let mut mask = 0u32;
        while hit != 0 {
            let shift = 8 * hit.trailing_zeros();
            let child_bits = (child_bits8 >> shift) as u32 & 0xff;
            let bit_index = (bit_index8 >> shift) as u32 & 0xff;
            mask |= child_bits << bit_index;
            hit &= hit - 1;
        }
        mask
    }

    /// An 8-bit mask by child slot rearranged by rank, bit `s ^ octant` for
    /// slot `s` (the XOR exchanges bits, pairs and nibbles).
    #[inline]
    fn by_rank(mut mask: u32, octant: u32) -> u32 {
        if octant & 1 != 0 {
            mask = ((mask & 0x55) << 1) | ((mask >> 1) & 0x55);
        }
        if octant & 2 != 0 {
            mask = ((mask & 0x33) << 2) | ((mask >> 2) & 0x33);
        }
        if octant & 4 != 0 {
            mask = ((mask & 0x0f) << 4) | ((mask >> 4) & 0x0f);
        }
        mask
    }

    /// Whether any primitive hits the ray (`intersection_fn` below
    /// `ray.tmax`). Children are visited near to far by the ray's octant, as
    /// obvhs orders them; the answer is the same in any order, as
    /// `ray.tmax` never shrinks. Pending nodes go on a `STACK`-entry array
    /// and, past it, on a heap vector, so a tree of any depth is walked
    /// whole (a BVH8 of depth d keeps at most 7d + 1 pending; obvhs' own
    /// stack holds 32 groups).
    ///
    /// # Safety
    /// The CPU must have AVX2.
    #[target_feature(enable = "avx2")]
    pub(crate) unsafe fn occluded<const STACK: usize, F: FnMut(&Ray, usize) -> f32>(
        bvh: &CwBvh,
        ray: &Ray,
        mut intersection_fn: F,
    ) -> bool {
        if bvh.nodes.is_empty() {
            return false;
        }
        // Child slot s is the (s ^ octant)-th nearest for this ray.
        let octant = bvh.new_traversal(ray.direction).oct_inv4 & 7;
        let mut stack = [0u32; STACK];
        let mut spill: Vec<u32> = Vec::new();
        // The root, node 0.
        let mut top = 0usize;
        if STACK > 0 {
            top = 1;
        } else {
            spill.push(0);
        }
        loop {
            let index = match spill.pop() {
                Some(index) => index,
                None if top > 0 => {
                    top -= 1;
                    stack[top]
                }
                None => return false,
            };
            let node = &bvh.nodes[index as usize];
            let hits = child_hits(node, ray);
            let inner = u32::from(node.imask);
            // Leaves first (nearest first, as obvhs tests a node's leaves
            // before its inner children), one pass over the set bits.
            let mut leaves = by_rank(hits & !inner, octant);
            while leaves != 0 {
                let slot = (31 - leaves.leading_zeros()) ^ octant;
                leaves &= !(1 << (slot ^ octant));
                let meta = node.child_meta[slot as usize];
                let first = node.primitive_base_idx + u32::from(meta & 0x1f);
                // An empty slot's metadata is 0: no primitives.
                for p in 0..(meta >> 5).count_ones() {
                    if intersection_fn(ray, (first + p) as usize) < ray.tmax {
                        return true;
                    }
                }
            }
            // Inner children pushed far to near, so the nearest pops first
            // (obvhs visits the highest rank first).
            let mut children = by_rank(hits & inner, octant);
            while children != 0 {
                let rank = children.trailing_zeros();
                children &= children - 1;
                let slot = rank ^ octant;
                let child = node.child_base_idx + (inner & ((1u32 << slot) - 1)).count_ones();
                if top < STACK {
                    stack[top] = child;
                    top += 1;
                } else {
                    spill.push(child);
                }
            }
        }
    }

    /// obvhs' `CwBvh::ray_traverse` with the AVX2 node test.
    ///
    /// # Safety
    /// The CPU must have AVX2.
    #[target_feature(enable = "avx2")]
    pub(crate) unsafe fn ray_traverse<F: FnMut(&Ray, usize) -> f32>(
        bvh: &CwBvh,
        ray: Ray,
        hit: &mut RayHit,
        mut intersection_fn: F,
    ) -> bool {
        let mut traverse_ray = ray;
        let mut state = bvh.new_traversal(ray.direction);
        let mut node;
        obvhs::traverse!(
            bvh,
            node,
            state,
            intersect_node(node, &traverse_ray, state.oct_inv4),
            {
                let t = intersection_fn(&traverse_ray, state.primitive_id as usize);
                if t < traverse_ray.tmax {
                    hit.primitive_id = state.primitive_id;
                    hit.t = t;
                    traverse_ray.tmax = t;
                }
            }
        );
        hit.t < ray.tmax
    }
}

use obvhs::cwbvh::CwBvh;
use obvhs::ray::{Ray, RayHit};

/// Whether this CPU runs the AVX2 traversal (checked once; the answer is
/// cached by `std`).
#[inline]
pub(crate) fn available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Closest-hit traversal: obvhs' `ray_traverse`, with the AVX2 node test
/// when `wide` and the CPU has AVX2.
#[inline]
pub(crate) fn ray_traverse<F: FnMut(&Ray, usize) -> f32>(
    bvh: &CwBvh,
    wide: bool,
    ray: Ray,
    hit: &mut RayHit,
    intersection_fn: F,
) -> bool {
    #[cfg(target_arch = "x86_64")]
    if wide && available() {
        // SAFETY: the CPU has AVX2.
        return unsafe { avx2::ray_traverse(bvh, ray, hit, intersection_fn) };
    }
    let _ = wide;
    bvh.ray_traverse(ray, hit, intersection_fn)
}

/// Pending nodes an occlusion walk keeps on its own stack before it spills
/// to the heap: a BVH8 of depth 9 needs at most 64 (the knot scene's is
/// shallower); a larger array costs its zeroing on every ray.
const OCCLUSION_STACK: usize = 64;

/// Occlusion traversal, true if the ray misses every primitive: the AVX2
/// walk when `wide` and the CPU has AVX2, else obvhs' `ray_traverse_miss`.
#[inline]
pub(crate) fn ray_traverse_miss<F: FnMut(&Ray, usize) -> f32>(
    bvh: &CwBvh,
    wide: bool,
    ray: Ray,
    intersection_fn: F,
) -> bool {
    ray_traverse_miss_with::<OCCLUSION_STACK, F>(bvh, wide, ray, intersection_fn)
}

/// [`ray_traverse_miss`] with a stack of `STACK` entries before the heap
/// (small ones test the spill).
#[inline]
pub(crate) fn ray_traverse_miss_with<const STACK: usize, F: FnMut(&Ray, usize) -> f32>(
    bvh: &CwBvh,
    wide: bool,
    ray: Ray,
    intersection_fn: F,
) -> bool {
    #[cfg(target_arch = "x86_64")]
    if wide && available() {
        // SAFETY: the CPU has AVX2.
        return !unsafe { avx2::occluded::<STACK, F>(bvh, &ray, intersection_fn) };
    }
    let _ = wide;
    bvh.ray_traverse_miss(ray, intersection_fn)
}
