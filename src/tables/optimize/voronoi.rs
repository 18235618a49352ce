//! One discrete Lloyd step on the unit torus: every point of a jittered
//! raster goes to its nearest site, and each site learns the mean offset of
//! its raster points, i.e. the centroid of its Voronoi cell. The raster is
//! jittered (one uniform point per raster cell, from a seeded generator), so
//! the centroid estimates carry no systematic lattice error: averaged over
//! occurrences and iterations they converge to the true centroids.

use crate::analysis::distance::NeighbourGrid;
use crate::tiling::generator::SplitMix64;

/// A site's Voronoi-cell statistics: the summed offsets of its raster points
/// from the site (wrapped on the torus) and their count.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CellSums {
    /// Σ dx.
    pub dx: f64,
    /// Σ dy.
    pub dy: f64,
    /// Raster points won.
    pub count: u32,
}

impl CellSums {
    /// The centroid's offset from the site, if the cell won any point.
    pub fn centroid_offset(&self) -> Option<[f64; 2]> {
        (self.count > 0).then(|| {
            let n = f64::from(self.count);
            [self.dx / n, self.dy / n]
        })
    }
}

/// `d` wrapped into `[−½, ½)`.
#[inline]
pub fn wrap_offset(d: f64) -> f64 {
    d - (d + 0.5).floor()
}

/// Voronoi-cell sums of `sites` (in `[0, 1)²`) over a `side × side`
/// jittered raster of the torus.
pub fn voronoi_sums(sites: &[[f64; 2]], side: usize, seed: u64) -> Vec<CellSums> {
    let mut sums = vec![CellSums::default(); sites.len()];
    if sites.is_empty() || side == 0 {
        return sums;
    }
    let grid = NeighbourGrid::new(sites);
    let step = 1.0 / side as f64;
    let mut rng = SplitMix64::new(seed);
    let mut unit = move || (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
    for row in 0..side {
        for col in 0..side {
            let q = [(col as f64 + unit()) * step, (row as f64 + unit()) * step];
            if let Some((i, _)) = grid.nearest(q, None) {
                let s = &mut sums[i];
                s.dx += wrap_offset(q[0] - sites[i][0]);
                s.dy += wrap_offset(q[1] - sites[i][1]);
                s.count += 1;
            }
        }
    }
    sums
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_regular_lattice_is_a_fixed_point() {
        // Sites at the centres of a 4×4 grid: every Voronoi cell is a square
        // centred on its site, so the centroid offsets are ~0.
        let sites: Vec<[f64; 2]> = (0..16)
            .map(|i| [((i % 4) as f64 + 0.5) / 4.0, ((i / 4) as f64 + 0.5) / 4.0])
            .collect();
        let sums = voronoi_sums(&sites, 128, 7);
        for s in &sums {
            let [dx, dy] = s.centroid_offset().unwrap();
            assert!(dx.abs() < 4e-3 && dy.abs() < 4e-3, "{dx} {dy}");
            assert!((f64::from(s.count) - 1024.0).abs() < 40.0);
        }
    }

    #[test]
    fn two_sites_pull_apart_across_the_seam() {
        // Sites at x = 0.05 and 0.15 on one row: on the torus the first
        // one's cell reaches back across x = 0 to 0.6, so its centroid lies
        // left of it (wrapped), the second one's right of it.
        let sites = [[0.05, 0.5], [0.15, 0.5]];
        let sums = voronoi_sums(&sites, 200, 1);
        assert!(sums[0].centroid_offset().unwrap()[0] < -0.1);
        assert!(sums[1].centroid_offset().unwrap()[0] > 0.1);
        assert_eq!(sums[0].count + sums[1].count, 200 * 200);
    }
}
