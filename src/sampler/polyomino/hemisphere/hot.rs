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
//! A hot cell the horizon crosses counts exactly what is above of it at
//! the sampler's density, which is constant over each cell of the sampler's
//! finer depth: the sum of its lit finer cells' energies times their shares
//! of area above ([`CellShape`]). A sun in one pixel lights a few of them;
//! until session 37 a ramp over the energy's spread stood in, which ended
//! short of the cells' corners and read a sun the horizon cut as nothing
//! (session 36's review; `tests/hemisphere_cut_sun.rs`).

use super::cell_share::CellShape;
use glam::DVec3;
use std::ops::Range;

/// A cell is hot when its energy exceeds this many times the mean cell's.
pub const HOT_RATIO: f64 = 16.0;

/// At most this many hot cells (the hottest), which bounds a call's cost on
/// a map that is mostly black around a wide bright region.
pub const MAX_HOT_CELLS: usize = 4096;

/// A node of the tree: a cap that holds every cell of the leaves below it.
#[derive(Clone, Copy, Debug)]
struct Node {
    centre: DVec3,
    /// sin of the cap's angular radius (widened by 1e-9 rad against
    /// round-off), or 2 when the cap reaches past a hemisphere: then no
    /// horizon clears it.
    sin_radius: f64,
    energy: f64,
    /// Children: `nodes[children]`, or `leaves[children]` when `leafy`.
    children: (u32, u32),
    leafy: bool,
}

/// One hot cell: its energy, the lit finer cells that hold it, and a cap
/// about their energy's centroid that holds them all.
#[derive(Clone, Copy, Debug)]
struct Leaf {
    centre: DVec3,
    /// The cap's angular radius.
    reach: f64,
    /// sin of `reach`, or 2 past a right angle.
    sin_reach: f64,
    energy: f64,
    /// Its finer cells: `cells[cells]`.
    cells: (u32, u32),
}

/// A lit finer cell of a hot cell: its fan and its energy.
#[derive(Clone, Debug)]
struct LitCell {
    shape: CellShape,
    energy: f64,
}

/// sin of an angle, or 2 (no horizon clears the cap) past a right angle.
fn sin_or_two(angle: f64) -> f64 {
    if angle < std::f64::consts::FRAC_PI_2 {
        angle.sin()
    } else {
        2.0
    }
}

/// The angle between two unit vectors, accurate when it is small.
fn angle(a: DVec3, b: DVec3) -> f64 {
    a.cross(b).length().atan2(a.dot(b))
}

impl Leaf {
    /// The leaf of a hot cell of energy `energy` whose finer cells are
    /// `lit` (their energies scaled to sum to it), with `centre` as the
    /// centroid of a cell without energy.
    fn new(lit: &[LitCell], energy: f64, cells: (u32, u32), centre: DVec3) -> Self {
        let centroid = lit
            .iter()
            .map(|c| c.energy * c.shape.centre())
            .sum::<DVec3>()
            .try_normalize()
            .unwrap_or(centre);
        let reach = lit
            .iter()
            .map(|c| angle(centroid, c.shape.centre()) + c.shape.sin_reach().min(1.0).asin())
            .fold(0.0, f64::max);
        Self {
            centre: centroid,
            reach,
            sin_reach: sin_or_two(reach),
            energy,
            cells,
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
    cells: Vec<LitCell>,
}

/// A small cap (about the leaves' mean direction) that holds every leaf's
/// cap: a horizon that misses it leaves every leaf wholly on one side.
fn cap(leaves: &[Leaf]) -> (DVec3, f64) {
    let sum: DVec3 = leaves.iter().map(|l| l.centre).sum();
    let centre = sum.try_normalize().unwrap_or(leaves[0].centre);
    let radius = leaves
        .iter()
        .map(|l| angle(l.centre, centre) + l.reach)
        .fold(0.0, f64::max)
        + 1e-9;
    (centre, sin_or_two(radius))
}

impl HotSpots {
    /// Takes the hot cells out of `coarse`, the cell energies of depth
    /// `coarse_depth` (nested order), and returns them with what is left of
    /// `coarse`. The hot cells' lit finer cells are read from `fine`, the
    /// same map at depth `fine_depth` ≥ `coarse_depth` (the sampler's);
    /// if it is not that (wrong length), each hot cell is taken as evenly
    /// lit.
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
        // In nested order, so that each node's leaves are contiguous.
        let mut lit: Vec<LitCell> = vec![];
        let leaves = hot
            .iter()
            .map(|&i| {
                cold[i] = 0.0;
                let first = lit.len();
                let finer = (i << refine)..((i + 1) << refine);
                let sum: f64 = fine[finer.clone()].iter().sum();
                if sum > 0.0 {
                    // Scaled to the coarse map's own energy, so that the
                    // parts sum to it.
                    let scale = coarse[i] / sum;
                    lit.extend(finer.filter(|&f| fine[f] > 0.0).filter_map(|f| {
                        let shape = CellShape::new(fine_depth, f as u64)?;
                        Some(LitCell {
                            shape,
                            energy: fine[f] * scale,
                        })
                    }));
                } else if let Some(shape) = CellShape::new(coarse_depth, i as u64) {
                    // No finer energy (round-off): evenly lit.
                    lit.push(LitCell {
                        shape,
                        energy: coarse[i],
                    });
                }
                let centre = healpix::center(coarse_depth, i as u64).unwrap_or(DVec3::Z);
                let span = (first as u32, lit.len() as u32);
                Leaf::new(&lit[first..], coarse[i], span, centre)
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
        spots.cells = lit;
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
        self.sum_above(n, self.roots)
    }

    fn sum_above(&self, n: DVec3, (first, end): (u32, u32)) -> f64 {
        let mut sum = 0.0;
        for node in &self.nodes[first as usize..end as usize] {
            let dot = n.dot(node.centre);
            if dot > node.sin_radius {
                sum += node.energy;
            } else if dot < -node.sin_radius {
            } else if node.leafy {
                let (a, b) = node.children;
                sum += self.leaves[a as usize..b as usize]
                    .iter()
                    .map(|leaf| self.leaf_above(leaf, n))
                    .sum::<f64>();
            } else {
                sum += self.sum_above(n, node.children);
            }
        }
        sum
    }

    /// One hot cell's energy above the horizon of `n`.
    fn leaf_above(&self, leaf: &Leaf, n: DVec3) -> f64 {
        let dot = n.dot(leaf.centre);
        if dot > leaf.sin_reach {
            leaf.energy
        } else if dot < -leaf.sin_reach {
            0.0
        } else {
            let (a, b) = leaf.cells;
            self.cells[a as usize..b as usize]
                .iter()
                .map(|c| c.energy * c.shape.share_above(n))
                .sum()
        }
    }

    /// The hot cells' energy above the horizon of `n`, cell by cell,
    /// without the tree: the tree's oracle.
    #[cfg(test)]
    fn above_by_cells(&self, n: DVec3) -> f64 {
        self.cells
            .iter()
            .map(|c| c.energy * c.shape.share_above(n))
            .sum()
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
        // Each leaf holds its 16 finer cells, with the coarse cell's energy.
        assert_eq!(hot.cells.len(), 17 * 16);
        for leaf in &hot.leaves {
            let (a, b) = leaf.cells;
            let sum: f64 = hot.cells[a as usize..b as usize]
                .iter()
                .map(|c| c.energy)
                .sum();
            assert!((sum - leaf.energy).abs() < 1e-12 * leaf.energy);
        }
        // The sun's leaf: its cap about the sun's fine cell, as wide as the
        // dim cells around it reach (the whole coarse cell), not just the sun.
        let sun = hot.leaves.iter().find(|l| l.energy > 1e4).unwrap();
        let sun_centre = healpix::center(FINE, 12_345).unwrap();
        let fine_side = healpix::cell_solid_angle(FINE).sqrt();
        assert!(sun.centre.angle_between(sun_centre) < 0.01 * fine_side);
        let coarse_side = healpix::cell_solid_angle(COARSE).sqrt();
        assert!(sun.reach > 0.5 * coarse_side && sun.reach < 2.0 * coarse_side);
    }

    #[test]
    fn the_tree_sums_what_the_cells_hold() {
        let (coarse, fine) = map();
        let (hot, _) = HotSpots::split(&coarse, COARSE, &fine, FINE);
        let all = hot.above_all();
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
        let sun = hot.leaves.iter().find(|l| l.energy > 1e4).unwrap();
        // Random normals, and normals whose horizon passes through the sun
        // or just beside it.
        let mut normals: Vec<DVec3> = (0..2000).map(|_| random_normal(&mut rng)).collect();
        for _ in 0..200 {
            let t = sun.centre.cross(random_normal(&mut rng)).normalize();
            normals.extend([
                t,
                (t + 1e-6 * sun.centre).normalize(),
                (t - 1e-6 * sun.centre).normalize(),
            ]);
        }
        for n in normals {
            let (got, want) = (hot.above(n), hot.above_by_cells(n));
            assert!((got - want).abs() <= 1e-12 * all, "{n}: {got} vs {want}");
        }
        // A horizon through the sun's cell counts about half of it.
        let sun_cell = (sun.cells.0..sun.cells.1)
            .map(|k| &hot.cells[k as usize])
            .find(|c| c.energy > 1e3)
            .unwrap();
        for _ in 0..200 {
            let t = sun_cell
                .shape
                .centre()
                .cross(random_normal(&mut rng))
                .normalize();
            let share = sun_cell.shape.share_above(t);
            assert!((share - 0.5).abs() < 0.02, "{share}");
        }
    }

    /// The energy above of a hot cell by `m`² points evenly over its face
    /// square, each with its finer cell's density.
    fn brute_above(fine: &[f64], cell: usize, n: DVec3, m: usize) -> f64 {
        let fc = healpix::face_cell(COARSE, cell as u64).unwrap();
        let side = f64::from(1u32 << COARSE);
        let mut sum = 0.0;
        for i in 0..m {
            for j in 0..m {
                let x = (f64::from(fc.ix) + (i as f64 + 0.5) / m as f64) / side;
                let y = (f64::from(fc.iy) + (j as f64 + 0.5) / m as f64) / side;
                let p = healpix::FacePoint::new(fc.face, x, y);
                let v = healpix::face_to_vec(p).unwrap();
                if n.dot(v) > 0.0 {
                    let f = healpix::face_point_to_index(FINE, p).unwrap() as usize;
                    sum += fine[f] * 16.0;
                }
            }
        }
        sum / (m * m) as f64
    }

    #[test]
    fn a_hot_cell_counts_its_energy_above_exactly() {
        // Horizons through the sun's coarse cell and an evenly lit one: the
        // leaves' sums against 512² points of the cell.
        let (coarse, fine) = map();
        let (hot, _) = HotSpots::split(&coarse, COARSE, &fine, FINE);
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(9);
        for cell in [12_345 / 16, 40_000 / 16 + 2] {
            let centre = healpix::center(COARSE, cell as u64).unwrap();
            // The leaf nearest the cell (its centroid is inside it).
            let leaf = hot
                .leaves
                .iter()
                .min_by(|a, b| {
                    let (da, db) = (
                        a.centre.angle_between(centre),
                        b.centre.angle_between(centre),
                    );
                    da.total_cmp(&db)
                })
                .unwrap();
            assert_eq!(leaf.energy, coarse[cell]);
            let mut worst = 0.0f64;
            for k in 0..100 {
                // Through a random point of the cell, or through the sun.
                let through = if k % 4 == 0 {
                    leaf.centre
                } else {
                    (centre + 0.02 * random_normal(&mut rng)).normalize()
                };
                let n = through.cross(random_normal(&mut rng)).normalize();
                let brute = brute_above(&fine, cell, n, 512);
                worst = worst.max((hot.leaf_above(leaf, n) - brute).abs() / leaf.energy);
            }
            println!("cell {cell}: worst {worst:.2e} of its energy");
            assert!(worst < 5e-3, "cell {cell}: {worst}");
        }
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
