//! The hot spots of an energy map — its cells far brighter than the mean —
//! and their energy above a horizon, summed exactly for each normal.
//!
//! A compact bright source makes the energy above a horizon jump by its own
//! energy as the horizon sweeps across it, within its angular size. A grid
//! of normals 2.8° apart cannot follow that: on the studio probe the
//! interpolated energy was off by up to 13 % over random normals. So the
//! hottest cells of the grid's depth are taken out of the map before it is
//! tabulated, and are summed here for each normal, held in a tree of
//! bounding caps so that a horizon that misses a cluster of them costs one
//! dot product for all of it.
//!
//! A hot cell the horizon crosses counts by the fraction of its energy
//! above, modelled from the moments of its energy at the sampler's finer
//! depth: the energy's centroid, and its spread about it, as a ramp as wide
//! as a uniform square of that spread (a sun in one fine cell is a near
//! step at the sun; an evenly lit cell, the share of its area above).

use glam::DVec3;
use std::ops::Range;

/// The leaves of every leafy node, packed 4 at a time in f32 (the padding
/// has no energy), so that a node's leaves are summed 4 lanes at once: a
/// floor's horizon runs through the studio's lamps, and summing its leaves
/// one by one in f64 was most of a render's cost for the hot spots. f32 is
/// enough: it moves a dot product by about 1e-7, against ramps at least
/// 1e-3 wide.
#[derive(Clone, Debug, Default)]
struct Lanes {
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
    energy: Vec<f32>,
    /// 1 / half-width.
    inverse_width: Vec<f32>,
}

impl Lanes {
    fn push(&mut self, leaf: &Leaf) {
        self.x.push(leaf.centre.x as f32);
        self.y.push(leaf.centre.y as f32);
        self.z.push(leaf.centre.z as f32);
        self.energy.push(leaf.energy as f32);
        self.inverse_width.push((1.0 / leaf.half_width) as f32);
    }

    fn pad(&mut self) {
        while !self.x.len().is_multiple_of(4) {
            self.push(&Leaf {
                centre: DVec3::Z,
                energy: 0.0,
                half_width: 1.0,
            });
        }
    }

    /// The energy above the horizon of `n` of the leaves `range` (a
    /// multiple of 4 long).
    fn above(&self, n: [f32; 3], range: Range<usize>) -> f64 {
        let mut acc = [0.0f32; 4];
        let x = self.x[range.clone()].chunks_exact(4);
        let y = self.y[range.clone()].chunks_exact(4);
        let z = self.z[range.clone()].chunks_exact(4);
        let e = self.energy[range.clone()].chunks_exact(4);
        let k = self.inverse_width[range].chunks_exact(4);
        for ((((x, y), z), e), k) in x.zip(y).zip(z).zip(e).zip(k) {
            for j in 0..4 {
                let dot = n[0] * x[j] + n[1] * y[j] + n[2] * z[j];
                let w = (0.5 + 0.5 * dot * k[j]).clamp(0.0, 1.0);
                acc[j] += w * e[j];
            }
        }
        f64::from((acc[0] + acc[1]) + (acc[2] + acc[3]))
    }
}

/// A cell is hot when its energy exceeds this many times the mean cell's.
pub const HOT_RATIO: f64 = 16.0;

/// At most this many hot cells (the hottest), which bounds a call's cost on
/// a map that is mostly black around a wide bright region.
pub const MAX_HOT_CELLS: usize = 4096;

/// A node of the tree: a cap that holds the ramps of all the leaves below
/// it (their centroids, widened by their half-widths).
#[derive(Clone, Copy, Debug)]
struct Node {
    centre: DVec3,
    /// sin of the cap's angular radius (widened by 1e-9 rad against
    /// round-off), or 2 when the cap reaches past a hemisphere: then no
    /// horizon clears it.
    sin_radius: f64,
    energy: f64,
    /// Children: `nodes[children]`, or the packed leaves `lanes[children]`
    /// when `leafy`.
    children: (u32, u32),
    leafy: bool,
}

/// One hot cell: its energy, the energy's centroid and its half-width.
#[derive(Clone, Copy, Debug)]
struct Leaf {
    centre: DVec3,
    energy: f64,
    /// Half the width of the ramp (in sin of elevation) over which the cell
    /// goes from wholly below the horizon to wholly above; positive.
    half_width: f64,
}

impl Leaf {
    #[cfg(test)]
    /// The share of the cell's energy above a horizon its centroid is at
    /// `dot` (sin of elevation) above.
    fn weight(&self, dot: f64) -> f64 {
        (0.5 + 0.5 * dot / self.half_width).clamp(0.0, 1.0)
    }

    /// The leaf of a cell whose energy is `cells` (centre, energy) at a
    /// depth whose cells have half-width `half_width`, with `centre` as the
    /// centroid of a cell without energy.
    fn from_moments(cells: &[(DVec3, f64)], half_width: f64, centre: DVec3) -> Self {
        let energy: f64 = cells.iter().map(|c| c.1).sum();
        let centroid = cells
            .iter()
            .map(|&(c, e)| e * c)
            .sum::<DVec3>()
            .try_normalize()
            .unwrap_or(centre);
        // Per tangent axis: half the spread of the fine cells' centres about
        // the centroid (chord² ≈ angle²), plus each cell's own, (2h)²/12.
        let spread = if energy > 0.0 {
            cells
                .iter()
                .map(|&(c, e)| e * (c - centroid).length_squared())
                .sum::<f64>()
                / energy
        } else {
            0.0
        };
        let per_axis = 0.5 * spread + half_width * half_width / 3.0;
        // A uniform square of side w has per_axis = w²/12: half-width √(3 ·).
        Self {
            centre: centroid,
            energy,
            half_width: (3.0 * per_axis).sqrt().max(1e-12),
        }
    }
}

/// The hot cells of a map, as a tree of caps over their finer cells.
#[derive(Clone, Debug, Default)]
pub struct HotSpots {
    /// The roots are `nodes[roots]`.
    roots: (u32, u32),
    nodes: Vec<Node>,
    leaves: Vec<Leaf>,
    lanes: Lanes,
}

/// A small cap (about the leaves' mean direction) that holds every leaf's
/// ramp: a horizon that misses it leaves every leaf wholly on one side.
fn cap(leaves: &[Leaf]) -> (DVec3, f64) {
    let sum: DVec3 = leaves.iter().map(|l| l.centre).sum();
    let centre = sum.try_normalize().unwrap_or(leaves[0].centre);
    let radius = leaves
        .iter()
        .map(|l| l.centre.dot(centre).clamp(-1.0, 1.0).acos() + l.half_width.min(1.0).asin())
        .fold(0.0, f64::max)
        + 1e-9;
    let sin_radius = if radius < std::f64::consts::FRAC_PI_2 {
        radius.sin()
    } else {
        2.0
    };
    (centre, sin_radius)
}

impl HotSpots {
    /// Takes the hot cells out of `coarse`, the cell energies of depth
    /// `coarse_depth` (nested order), and returns them with what is left of
    /// `coarse`. The hot cells' moments are read from `fine`, the same map
    /// at depth `fine_depth` ≥ `coarse_depth`; if it is not that (wrong
    /// length), each hot cell is taken as evenly lit.
    pub fn split(
        coarse: &[f64],
        coarse_depth: u8,
        fine: &[f64],
        fine_depth: u8,
    ) -> (Self, Vec<f64>) {
        let mut cold = coarse.to_vec();
        let total: f64 = coarse.iter().sum();
        let mean = total / coarse.len().max(1) as f64;
        let mut hot: Vec<usize> = (0..coarse.len())
            .filter(|&i| coarse[i] > HOT_RATIO * mean)
            .collect();
        if hot.len() > MAX_HOT_CELLS {
            // The hottest; ties by index, so the choice is deterministic.
            hot.sort_by(|&a, &b| coarse[b].total_cmp(&coarse[a]).then(a.cmp(&b)));
            hot.truncate(MAX_HOT_CELLS);
            hot.sort_unstable();
        }
        let refine = 2 * u32::from(fine_depth.saturating_sub(coarse_depth));
        let (fine, fine_depth, refine) =
            if fine_depth >= coarse_depth && fine.len() == coarse.len() << refine {
                (fine, fine_depth, refine)
            } else {
                (coarse, coarse_depth, 0)
            };
        let half_width = 0.5 * healpix::cell_solid_angle(fine_depth).sqrt();
        // In nested order, so that each node's leaves are contiguous.
        let mut cells = Vec::with_capacity(1 << refine);
        let leaves = hot
            .iter()
            .map(|&i| {
                cold[i] = 0.0;
                cells.clear();
                cells.extend(((i << refine)..((i + 1) << refine)).map(|f| {
                    (
                        healpix::center(fine_depth, f as u64).unwrap_or(DVec3::Z),
                        fine[f],
                    )
                }));
                let centre = healpix::center(coarse_depth, i as u64).unwrap_or(DVec3::Z);
                let mut leaf = Leaf::from_moments(&cells, half_width, centre);
                // The coarse map's own energy, so that the parts sum to it.
                leaf.energy = coarse[i];
                leaf
            })
            .collect();
        // Group by ancestors two levels apart, from the top, the last two
        // levels above the leaves (at most 16 leaves per group).
        let mut depths: Vec<u8> = (0..coarse_depth.saturating_sub(1))
            .rev()
            .step_by(2)
            .collect();
        depths.reverse();
        if depths.is_empty() {
            depths.push(0);
        }
        let mut spots = Self {
            leaves,
            ..Self::default()
        };
        let index: Vec<u64> = hot.iter().map(|&i| i as u64).collect();
        spots.roots = spots.push_groups(&index, 0..hot.len(), &depths, coarse_depth);
        // Pack each leafy node's leaves, and point it at them.
        for k in 0..spots.nodes.len() {
            let node = spots.nodes[k];
            if node.leafy {
                let first = spots.lanes.x.len() as u32;
                for leaf in &spots.leaves[node.children.0 as usize..node.children.1 as usize] {
                    spots.lanes.push(leaf);
                }
                spots.lanes.pad();
                spots.nodes[k].children = (first, spots.lanes.x.len() as u32);
            }
        }
        (spots, cold)
    }

    /// Allocates the nodes that group `leaves[range]` by their ancestors at
    /// `depths[0]`, contiguously, then their subtrees; returns their span.
    fn push_groups(
        &mut self,
        index: &[u64],
        range: Range<usize>,
        depths: &[u8],
        leaf_depth: u8,
    ) -> (u32, u32) {
        let shift = 2 * u32::from(leaf_depth - depths[0]);
        let mut groups = vec![];
        let mut start = range.start;
        for k in range.clone() {
            if index[k] >> shift != index[start] >> shift {
                groups.push(start..k);
                start = k;
            }
        }
        if start < range.end {
            groups.push(start..range.end);
        }
        let first = self.nodes.len();
        let count = groups.len();
        let placeholder = Node {
            centre: DVec3::Z,
            sin_radius: 2.0,
            energy: 0.0,
            children: (0, 0),
            leafy: true,
        };
        self.nodes.resize(first + groups.len(), placeholder);
        for (j, group) in groups.into_iter().enumerate() {
            let leaves = &self.leaves[group.clone()];
            let (centre, sin_radius) = cap(leaves);
            let energy = leaves.iter().map(|l| l.energy).sum();
            let (children, leafy) = if depths.len() > 1 {
                (
                    self.push_groups(index, group, &depths[1..], leaf_depth),
                    false,
                )
            } else {
                ((group.start as u32, group.end as u32), true)
            };
            self.nodes[first + j] = Node {
                centre,
                sin_radius,
                energy,
                children,
                leafy,
            };
        }
        (first as u32, (first + count) as u32)
    }

    /// The hot cells' whole energy.
    pub fn above_all(&self) -> f64 {
        let (a, b) = self.roots;
        self.nodes[a as usize..b as usize]
            .iter()
            .map(|n| n.energy)
            .sum()
    }

    /// How many cells of the coarse depth are hot.
    pub fn hot_cells(&self) -> usize {
        self.leaves.len()
    }

    /// The hot cells' energy above the horizon of the unit normal `n`.
    pub fn above(&self, n: DVec3) -> f64 {
        self.sum_above(n, n.as_vec3().to_array(), self.roots)
    }

    fn sum_above(&self, n: DVec3, n32: [f32; 3], (first, end): (u32, u32)) -> f64 {
        let mut sum = 0.0;
        for node in &self.nodes[first as usize..end as usize] {
            let dot = n.dot(node.centre);
            if dot > node.sin_radius {
                sum += node.energy;
            } else if dot < -node.sin_radius {
            } else if node.leafy {
                let (a, b) = node.children;
                sum += self.lanes.above(n32, a as usize..b as usize);
            } else {
                sum += self.sum_above(n, n32, node.children);
            }
        }
        sum
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    const COARSE: u8 = 5;
    const FINE: u8 = 7;

    /// A dim sky with a sun in one fine cell, a bright patch of 6 coarse
    /// cells of 100× the mean and a softbox of 10 of 20×, at depth `FINE`;
    /// and the same map summed to depth `COARSE`.
    fn map() -> (Vec<f64>, Vec<f64>) {
        let n = healpix::n_cells(FINE) as usize;
        let mut fine = vec![1.0; n];
        fine[12_345] = 1e4;
        fine[40_000..40_000 + 16 * 6].fill(100.0);
        fine[100_000..100_000 + 16 * 10].fill(20.0);
        let coarse = fine.chunks(16).map(|c| c.iter().sum()).collect();
        (coarse, fine)
    }

    fn random_normal(rng: &mut impl rand::Rng) -> DVec3 {
        let z: f64 = rng.random_range(-1.0..1.0);
        let p: f64 = rng.random_range(0.0..std::f64::consts::TAU);
        let r = (1.0 - z * z).sqrt();
        DVec3::new(r * p.cos(), r * p.sin(), z)
    }

    #[test]
    fn split_takes_out_exactly_the_hot_cells() {
        let (coarse, fine) = map();
        let (hot, cold) = HotSpots::split(&coarse, COARSE, &fine, FINE);
        let mean = coarse.iter().sum::<f64>() / coarse.len() as f64;
        let expected: Vec<usize> = (0..coarse.len())
            .filter(|&i| coarse[i] > HOT_RATIO * mean)
            .collect();
        // The sun's cell, 6 bright cells and 10 softbox cells (the softbox's
        // 320 per coarse cell is 18× the mean coarse cell, 17.8).
        assert_eq!(expected.len(), 17);
        assert_eq!(hot.hot_cells(), 17);
        for i in 0..coarse.len() {
            let want = if expected.contains(&i) {
                0.0
            } else {
                coarse[i]
            };
            assert_eq!(cold[i], want, "cell {i}");
        }
        let total: f64 = coarse.iter().sum();
        let parts = cold.iter().sum::<f64>() + hot.above_all();
        assert!((parts - total).abs() < 1e-12 * total, "{parts} vs {total}");
        // One leaf per hot cell: the sun's is a near step at the sun (its
        // spread is its fine cell's own); an evenly lit cell's is as wide as
        // the cell.
        assert_eq!(hot.leaves.len(), 17);
        let fine_half = 0.5 * healpix::cell_solid_angle(FINE).sqrt();
        let coarse_half = 0.5 * healpix::cell_solid_angle(COARSE).sqrt();
        let sun = hot.leaves.iter().find(|l| l.energy > 1e4).unwrap();
        let sun_centre = healpix::center(FINE, 12_345).unwrap();
        assert!(sun.centre.angle_between(sun_centre) < 0.01 * fine_half);
        assert!(
            sun.half_width < 1.05 * fine_half,
            "{} vs {fine_half}",
            sun.half_width
        );
        let softbox = hot.leaves.iter().find(|l| l.energy == 320.0).unwrap();
        let ratio = softbox.half_width / coarse_half;
        assert!((0.85..1.15).contains(&ratio), "{ratio}");
    }

    #[test]
    fn energy_above_equals_the_sum_over_the_leaves() {
        let (coarse, fine) = map();
        let (hot, _) = HotSpots::split(&coarse, COARSE, &fine, FINE);
        let brute = |n: DVec3| -> f64 {
            hot.leaves
                .iter()
                .map(|l| l.weight(n.dot(l.centre)) * l.energy)
                .sum()
        };
        let all = hot.above_all();
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
        let sun = hot.leaves.iter().find(|l| l.energy > 1e4).unwrap();
        // Random normals, and normals whose horizon passes through the sun's
        // centroid (it counts half) or just beside it.
        let mut normals: Vec<DVec3> = (0..2000).map(|_| random_normal(&mut rng)).collect();
        let mut through_sun = vec![];
        for _ in 0..200 {
            let t = sun.centre.cross(random_normal(&mut rng)).normalize();
            through_sun.push(t);
            normals.extend([
                t,
                (t + 1e-6 * sun.centre).normalize(),
                (t - 1e-6 * sun.centre).normalize(),
            ]);
        }
        // The leaves are summed in f32: 1e-5 of the whole hot energy.
        for n in normals {
            let (got, want) = (hot.above(n), brute(n));
            assert!((got - want).abs() <= 1e-5 * all, "{n}: {got} vs {want}");
        }
        for t in through_sun {
            let others: f64 = hot
                .leaves
                .iter()
                .filter(|l| l.energy <= 1e4)
                .map(|l| l.weight(t.dot(l.centre)) * l.energy)
                .sum();
            let half = hot.above(t) - others;
            assert!(
                (half - 0.5 * sun.energy).abs() < 1e-3 * sun.energy,
                "{half}"
            );
        }
    }

    #[test]
    fn an_evenly_lit_cell_counts_about_its_share_of_area_above() {
        // Horizons through one evenly lit hot cell: the ramp against the
        // share of the cell above, from 256 cells two levels finer counted
        // by their centres.
        let (coarse, fine) = map();
        let (hot, _) = HotSpots::split(&coarse, COARSE, &fine, FINE);
        let cell = 40_000 / 16 + 2;
        let centre = healpix::center(COARSE, cell as u64).unwrap();
        let leaf = hot
            .leaves
            .iter()
            .min_by(|a, b| {
                a.centre
                    .angle_between(centre)
                    .total_cmp(&b.centre.angle_between(centre))
            })
            .unwrap();
        assert_eq!(leaf.energy, 1600.0);
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(9);
        let mut worst = 0.0f64;
        for _ in 0..2000 {
            // A horizon through a random point of the cell's neighbourhood.
            let through = (centre + 0.03 * random_normal(&mut rng)).normalize();
            let n = through.cross(random_normal(&mut rng)).normalize();
            let exact: f64 = (cell * 256..cell * 256 + 256)
                .map(|f| {
                    let c = healpix::center(FINE + 2, f as u64).unwrap();
                    super::super::descent::centre_weight(n.dot(c)) * fine[f / 16] / 16.0
                })
                .sum();
            let modelled = leaf.weight(n.dot(leaf.centre)) * leaf.energy;
            worst = worst.max((modelled - exact).abs() / leaf.energy);
        }
        assert!(worst < 0.15, "{worst}");
    }

    #[test]
    fn at_most_max_hot_cells_are_taken_the_hottest() {
        // 10 000 lit cells of distinct energies and the rest black: each lit
        // cell is about 20× the mean, so all are hot, and only the 4096
        // brightest are taken.
        let n = healpix::n_cells(FINE) as usize;
        let mut fine = vec![0.0; n];
        for k in 0..10_000 {
            fine[k * 19] = 1.0 + k as f64 * 1e-4;
        }
        let (hot, cold) = HotSpots::split(&fine, FINE, &fine, FINE);
        assert_eq!(hot.hot_cells(), MAX_HOT_CELLS);
        let kept_lit = (0..10_000).filter(|&k| cold[k * 19] > 0.0).count();
        assert_eq!(kept_lit, 10_000 - MAX_HOT_CELLS);
        // What stays cold is the dimmest.
        assert!((0..10_000 - MAX_HOT_CELLS).all(|k| cold[k * 19] > 0.0));
    }

    #[test]
    fn a_map_without_hot_cells_has_no_hot_spots() {
        let fine = vec![2.0; healpix::n_cells(FINE) as usize];
        let (hot, cold) = HotSpots::split(&fine, FINE, &fine, FINE);
        assert_eq!(hot.hot_cells(), 0);
        assert_eq!(hot.above(DVec3::Z), 0.0);
        assert_eq!(cold, fine);
    }
}
