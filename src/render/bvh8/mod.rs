//! An uncompressed 8-wide BVH for AVX2 traversal, converted from obvhs'
//! CWBVH once it is built. obvhs stores each child box in 8-bit planes
//! relative to its node, which a CPU must widen and rescale for every node
//! it tests (about 65 instructions for 8 children); here the boxes are f32,
//! in structure-of-arrays order, so a node test is 6 subtractions and 6
//! multiplications on 8 lanes. Each box is the exact bound of what it holds
//! (its triangles' vertices, or its node's children's boxes), so it is
//! tighter than obvhs' quantised one, and never short of the geometry,
//! which obvhs' f32 quantisation can be by an ulp. The tree, its child
//! slots and their near-to-far order are obvhs'.
//!
//! A ray–box test is made robust as in pbrt-v4 (PBR 4th ed. §6.8.2): the
//! exit distance is scaled by `1 + 2γ₅` (pbrt's `1 + 2γ₃`, plus the rounding
//! of the factor and of its product), so that rounding does not lose a box
//! the ray touches. Closest-hit traversal drops a pending node whose entry
//! is past the nearest hit so far, with the same margin; occlusion stops at
//! the first hit. The answers are those of testing every triangle (tested
//! against that): the nearest distance, and whether anything is hit; of two
//! triangles at exactly the same distance either may be reported.

use crate::render::robust::gamma;
use crate::render::triangle::{TriangleHit, WatertightRay};
use glam::{Vec3, Vec3A};
use obvhs::cwbvh::CwBvh;

/// One node: 8 child slots, each an inner node, a leaf of up to 3
/// primitives, or empty.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub(crate) struct Node8 {
    /// Child boxes' lower (0) and upper (1) planes, `[axis][side][slot]`: an
    /// axis' two sides in one 64-byte line. An empty slot's
    /// box is inverted (+∞ below, −∞ above), which no ray enters.
    planes: [[[f32; 8]; 2]; 3],
    /// An inner child's node index, or a leaf's first primitive.
    child: [u32; 8],
    /// A leaf's primitive count (0 for inner and empty slots).
    count: [u8; 8],
    /// The slots holding inner nodes, and those holding leaves.
    inner: u8,
    leaves: u8,
}

impl Node8 {
    const EMPTY: Node8 = Node8 {
        planes: [[[f32::INFINITY; 8], [f32::NEG_INFINITY; 8]]; 3],
        child: [0; 8],
        count: [0; 8],
        inner: 0,
        leaves: 0,
    };
}

/// The tree: node 0 is the root, and every node's children come after it.
pub(crate) struct Bvh8 {
    /// Every inner slot's child is an index into `nodes`, and every leaf's
    /// primitives are below `primitives` (checked when converting), which
    /// the traversals rely on to index without bounds checks.
    nodes: Vec<Node8>,
    /// The length of the primitive slice the tree was converted with:
    /// every leaf refers below it.
    primitives: usize,
}

/// A box as (lower, upper) corners.
type Bounds = (Vec3, Vec3);

const EMPTY_BOUNDS: Bounds = (Vec3::INFINITY, Vec3::NEG_INFINITY);

fn union(a: Bounds, b: Bounds) -> Bounds {
    (a.0.min(b.0), a.1.max(b.1))
}

impl Bvh8 {
    /// The tree of `cw`, whose primitive `i` is the triangle `prims[i]`.
    /// `None` if `cw` is empty or not in the order the conversion relies on
    /// (each node's children after it), or refers past `prims`.
    pub(crate) fn from_cwbvh(cw: &CwBvh, prims: &[[Vec3A; 3]]) -> Option<Self> {
        let n = cw.nodes.len();
        if n == 0 {
            return None;
        }
        let mut nodes = vec![Node8::EMPTY; n];
        let mut bounds = vec![EMPTY_BOUNDS; n];
        // Children come after their parents, so a reverse sweep sees every
        // child's bounds before its parent needs them.
        for index in (0..n).rev() {
            let node = &cw.nodes[index];
            let mut out = Node8::EMPTY;
            let mut whole = EMPTY_BOUNDS;
            for slot in 0..8 {
                let meta = node.child_meta[slot];
                let b = if node.imask & (1 << slot) != 0 {
                    let below = u32::from(node.imask) & ((1u32 << slot) - 1);
                    let child = node.child_base_idx.checked_add(below.count_ones())?;
                    if child as usize <= index || child as usize >= n {
                        return None;
                    }
                    out.child[slot] = child;
                    out.inner |= 1 << slot;
                    bounds[child as usize]
                } else if meta != 0 {
                    let first = node
                        .primitive_base_idx
                        .checked_add(u32::from(meta & 0x1f))?;
                    let count = (meta >> 5).count_ones();
                    let mut b = EMPTY_BOUNDS;
                    for p in first..first.checked_add(count)? {
                        for v in prims.get(p as usize)? {
                            let v = Vec3::from(*v);
                            b = union(b, (v, v));
                        }
                    }
                    out.child[slot] = first;
                    out.count[slot] = count as u8;
                    out.leaves |= 1 << slot;
                    b
                } else {
                    continue;
                };
                for axis in 0..3 {
                    out.planes[axis][0][slot] = b.0[axis];
                    out.planes[axis][1][slot] = b.1[axis];
                }
                whole = union(whole, b);
            }
            nodes[index] = out;
            bounds[index] = whole;
        }
        Some(Self {
            nodes,
            primitives: prims.len(),
        })
    }
}

/// What a traversal needs of a ray: origin, safe inverse direction, the
/// direction's sign per axis and its octant (which orders a node's slots
/// near to far, as in obvhs).
#[derive(Clone, Copy, Debug)]
pub(crate) struct RayConsts {
    origin: Vec3,
    inverse: Vec3,
    /// Per axis, which plane of a box the ray meets first: 0 for the lower
    /// (a positive direction, −0 included), 1 for the upper.
    near: [usize; 3],
    octant: u32,
}

impl RayConsts {
    /// For `origin + t·direction` (finite, non-zero direction).
    pub(crate) fn new(origin: Vec3, direction: Vec3) -> Self {
        // A zero component gives a large finite inverse rather than ∞, so
        // that 0 · ∞ never makes a NaN (a box plane through the origin),
        // with the sign the planes are chosen by (−0 counts as positive).
        // 1e20 keeps distances finite for coordinates up to 1e18; a true
        // inverse past it differs only for an origin within 1e-12 of a
        // plane the ray runs along, which it leaves at once either way.
        let safe = |d: f32| {
            if d.abs() >= 1e-20 {
                1.0 / d
            } else if d < 0.0 {
                -1e20
            } else {
                1e20
            }
        };
        let negative = [direction.x < 0.0, direction.y < 0.0, direction.z < 0.0];
        let octant =
            u32::from(!negative[0]) << 2 | u32::from(!negative[1]) << 1 | u32::from(!negative[2]);
        Self {
            origin,
            inverse: Vec3::new(safe(direction.x), safe(direction.y), safe(direction.z)),
            near: negative.map(usize::from),
            octant,
        }
    }
}

/// An 8-bit mask by child slot rearranged by rank, bit `s ^ octant` for
/// slot `s`: one read of a 2 kB table (the three conditional exchanges of
/// bits, pairs and nibbles it replaces cost 8 % of a render's instructions).
#[inline]
fn by_rank(mask: u32, octant: u32) -> u32 {
    u32::from(BY_RANK[(octant & 7) as usize][(mask & 0xff) as usize])
}

/// [`by_rank`]'s table, `[octant][mask]`.
static BY_RANK: [[u8; 256]; 8] = {
    let mut table = [[0u8; 256]; 8];
    let mut octant = 0;
    while octant < 8 {
        let mut mask = 0;
        while mask < 256 {
            let mut ranked = 0u8;
            let mut slot = 0;
            while slot < 8 {
                if mask & (1 << slot) != 0 {
                    ranked |= 1 << (slot ^ octant);
                }
                slot += 1;
            }
            table[octant][mask] = ranked;
            mask += 1;
        }
        octant += 1;
    }
    table
};

/// The factor on a box's exit distance (and on the nearest hit's, when a
/// pending box's entry is compared with it) that covers the rounding of the
/// slab distances: pbrt-v4's `1 + 2γ₃`, with two more roundings for the
/// factor itself and its product.
const ROBUST_EXIT: f32 = 1.0 + 2.0 * gamma(5);

/// Pending nodes a traversal keeps on its own stack before it spills to the
/// heap: a BVH8 of depth d keeps at most 7d + 1, so this holds depth 36
/// (the part in place is not initialised, so its size costs nothing).
const STACK: usize = 256;

#[cfg(target_arch = "x86_64")]
mod avx2;
#[cfg(target_arch = "x86_64")]
mod pending;

/// Whether this CPU runs the AVX2 traversal (the answer is cached by
/// `std`).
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

impl Bvh8 {
    /// Whether the AVX2 traversals may run over `prims`: the CPU has AVX2,
    /// and `prims` holds every primitive the leaves refer to (what their
    /// unchecked reads rely on).
    #[cfg(target_arch = "x86_64")]
    #[inline]
    fn traversable(&self, prims: &[[Vec3A; 3]]) -> bool {
        available() && prims.len() >= self.primitives
    }

    /// Whether the ray `triangle` (`ray` the same) hits one of `prims`, the
    /// triangles by primitive index, below `t_max`; `None` where the CPU
    /// lacks AVX2 or `prims` is shorter than the tree's primitives (the
    /// caller then asks obvhs).
    #[inline]
    pub(crate) fn occluded(
        &self,
        ray: &RayConsts,
        triangle: &WatertightRay,
        prims: &[[Vec3A; 3]],
        t_max: f32,
    ) -> Option<bool> {
        self.occluded_with::<STACK>(ray, triangle, prims, t_max)
    }

    /// [`Bvh8::occluded`] with `N` pending nodes in place before the heap.
    #[inline]
    pub(crate) fn occluded_with<const N: usize>(
        &self,
        ray: &RayConsts,
        triangle: &WatertightRay,
        prims: &[[Vec3A; 3]],
        t_max: f32,
    ) -> Option<bool> {
        #[cfg(target_arch = "x86_64")]
        if self.traversable(prims) {
            // SAFETY: checked by `traversable`.
            return Some(unsafe { avx2::occluded::<N>(self, ray, triangle, prims, t_max) });
        }
        let _ = (ray, triangle, prims, t_max);
        None
    }

    /// The nearest hit of the ray `triangle` (`ray` the same) with `prims`
    /// below `t_max`, with its primitive index; the outer `None` where the
    /// CPU lacks AVX2 or `prims` is shorter than the tree's primitives.
    #[inline]
    pub(crate) fn closest(
        &self,
        ray: &RayConsts,
        triangle: &WatertightRay,
        prims: &[[Vec3A; 3]],
        t_max: f32,
    ) -> Option<Option<(usize, TriangleHit)>> {
        self.closest_with::<STACK>(ray, triangle, prims, t_max)
    }

    /// [`Bvh8::closest`] with `N` pending nodes in place before the heap.
    #[inline]
    pub(crate) fn closest_with<const N: usize>(
        &self,
        ray: &RayConsts,
        triangle: &WatertightRay,
        prims: &[[Vec3A; 3]],
        t_max: f32,
    ) -> Option<Option<(usize, TriangleHit)>> {
        #[cfg(target_arch = "x86_64")]
        if self.traversable(prims) {
            // SAFETY: checked by `traversable`.
            return Some(unsafe { avx2::closest::<N>(self, ray, triangle, prims, t_max) });
        }
        let _ = (ray, triangle, prims, t_max);
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tree the conversion cannot trust is refused, not misread: no
    /// nodes, a child before its parent, a leaf past the primitives.
    #[test]
    fn malformed_trees_are_refused() {
        use obvhs::cwbvh::node::CwBvhNode;
        let tri = [[Vec3A::ZERO, Vec3A::X, Vec3A::Y]];
        assert!(Bvh8::from_cwbvh(&CwBvh::default(), &tri).is_none());
        let leaf = CwBvhNode {
            child_meta: [0b0010_0000, 0, 0, 0, 0, 0, 0, 0], // one primitive at 0
            ..CwBvhNode::default()
        };
        let one = CwBvh {
            nodes: vec![leaf],
            ..CwBvh::default()
        };
        assert!(Bvh8::from_cwbvh(&one, &tri).is_some());
        assert!(
            Bvh8::from_cwbvh(&one, &[]).is_none(),
            "leaf past the primitives"
        );
        let cycle = CwBvhNode {
            imask: 1,
            child_meta: [0b0011_1000, 0, 0, 0, 0, 0, 0, 0], // inner, slot 0
            child_base_idx: 0,                              // itself
            ..CwBvhNode::default()
        };
        let looped = CwBvh {
            nodes: vec![cycle],
            ..CwBvh::default()
        };
        assert!(
            Bvh8::from_cwbvh(&looped, &tri).is_none(),
            "child before parent"
        );
    }

    /// Traversal with fewer primitives than the leaves refer to is refused
    /// (it would read past them), not attempted.
    #[test]
    fn traversal_needs_every_primitive() {
        use obvhs::cwbvh::node::CwBvhNode;
        let tris = [[Vec3A::ZERO, Vec3A::X, Vec3A::Y]; 2];
        let leaf = CwBvhNode {
            child_meta: [0b0110_0000, 0, 0, 0, 0, 0, 0, 0], // primitives 0 and 1
            ..CwBvhNode::default()
        };
        let cw = CwBvh {
            nodes: vec![leaf],
            ..CwBvh::default()
        };
        let bvh = Bvh8::from_cwbvh(&cw, &tris).expect("a valid tree");
        let (o, d) = (Vec3::new(0.2, 0.2, 1.0), -Vec3::Z);
        let (ray, w) = (RayConsts::new(o, d), WatertightRay::new(o, d));
        if available() {
            assert_eq!(bvh.occluded(&ray, &w, &tris, f32::INFINITY), Some(true));
            assert!(bvh.closest(&ray, &w, &tris, f32::INFINITY).is_some());
        }
        assert_eq!(bvh.occluded(&ray, &w, &tris[..1], f32::INFINITY), None);
        assert!(bvh.closest(&ray, &w, &tris[..1], f32::INFINITY).is_none());
    }

    #[test]
    fn by_rank_is_the_xor_permutation_of_bits() {
        for octant in 0..8 {
            for mask in 0..256u32 {
                let expected = (0..8)
                    .filter(|s| mask & (1 << s) != 0)
                    .fold(0, |m, s| m | 1 << (s ^ octant));
                assert_eq!(by_rank(mask, octant), expected, "{mask:#b} ^ {octant}");
            }
        }
    }
}
