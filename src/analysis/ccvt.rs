//! Capacity-constrained Voronoi tessellation (CCVT) on the unit torus,
//! after Balzer, Schlömer and Deussen, "Capacity-Constrained Point
//! Distributions: A Variant of Lloyd's Method" (SIGGRAPH 2009): the
//! blue-noise reference without Lloyd's drift towards regular hexagonal
//! patches.
//!
//! The torus is discretised into `M ≈ c·N` capacity points (one uniform point
//! per cell of a `G × G` grid, `G = ceil(sqrt(c·N))`). Every site owns exactly
//! `⌊M/N⌋` or `⌈M/N⌉` of them at all times. One iteration visits every pair of
//! neighbouring sites (toroidal distance below 2.5 / √N), and swaps the
//! point of site `i` that most prefers `j` with the point of `j` that most
//! prefers `i` while the swap lowers `Σ |x − s(x)|²` (Balzer's heap step, done
//! with two sorted lists since the sites stay fixed during a pair), then moves
//! every site to the toroidal centroid of its points. It stops when an
//! iteration swaps nothing, or after `max_iterations`.
//!
//! Deviation from the paper, for cost: the paper starts from a random
//! assignment and visits all `N²/2` pairs; we start from a greedy
//! capacity-respecting nearest-site assignment of white-noise sites (each
//! capacity point, in order of distance, goes to the nearest of its candidate
//! sites with room left; the rest to the nearest site with room) and visit
//! neighbouring pairs only, which suffices once assignments are local. A pair
//! is skipped when neither site changed members since it was last stable
//! (exact: such a pair cannot swap).
//!
//! The capacity matters. One realisation at `N = 1024` (`polyomino spectrum
//! --source ccvt --realisations 1`), capacity → (δ_min, mean NN, max peak,
//! iterations): 32 → (0.55, 0.81, 1.80, converged); 128 → (0.68, 0.83, 2.02,
//! ~35); 256 → (0.67, 0.83, 2.04, converged); 512 → (0.71, 0.84, 2.08, 100,
//! not converged); 1024 → (0.72, 0.85, 2.45, 100). Balzer et al. use larger
//! capacities; 256 is the default here for cost (about 1 s per set at
//! `N = 1024`), and the sets get more regular (peakier) as it grows.

use super::{AnalysisError, Point2, distance::toroidal_distance_squared};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

/// How to run [`ccvt`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CcvtParams {
    /// Capacity points per site, `c`.
    pub capacity: usize,
    /// Upper bound on swap-and-move iterations.
    pub max_iterations: usize,
}

impl Default for CcvtParams {
    fn default() -> Self {
        Self {
            capacity: 256,
            max_iterations: 100,
        }
    }
}

/// The result of [`ccvt`]: the sites and how the run ended.
#[derive(Clone, Debug)]
pub struct CcvtResult {
    /// The relaxed sites in `[0, 1)²`.
    pub sites: Vec<Point2>,
    /// Iterations run.
    pub iterations: usize,
    /// Whether the last iteration swapped nothing (converged).
    pub converged: bool,
}

#[inline]
fn wrap_offset(d: f64) -> f64 {
    d - (d + 0.5).floor()
}

#[inline]
fn wrap_unit(v: f64) -> f64 {
    let w = v.rem_euclid(1.0);
    if w >= 1.0 { 0.0 } else { w }
}

/// Cell coordinates of `p` on a `g × g` grid.
fn cell_of(p: Point2, g: usize) -> (usize, usize) {
    let c = |v: f64| ((v * g as f64) as usize).min(g - 1);
    (c(p[0]), c(p[1]))
}

/// Sites bucketed by a `g × g` grid, for neighbourhood queries.
struct Buckets {
    g: usize,
    cells: Vec<Vec<u32>>,
}

impl Buckets {
    fn new(sites: &[Point2], g: usize) -> Self {
        let mut cells = vec![Vec::new(); g * g];
        for (i, &s) in sites.iter().enumerate() {
            let (x, y) = cell_of(s, g);
            cells[y * g + x].push(i as u32);
        }
        Self { g, cells }
    }

    /// Sites in the `(2r+1)²` cells around `p` (each once, even when the
    /// neighbourhood wraps onto itself).
    fn around(&self, p: Point2, r: usize, out: &mut Vec<u32>) {
        out.clear();
        let g = self.g as isize;
        let (cx, cy) = cell_of(p, self.g);
        let span = (2 * r + 1).min(self.g) as isize;
        let start = -(r as isize).min((span - 1) / 2);
        for dy in start..start + span {
            for dx in start..start + span {
                let x = (cx as isize + dx).rem_euclid(g) as usize;
                let y = (cy as isize + dy).rem_euclid(g) as usize;
                out.extend_from_slice(&self.cells[y * self.g + x]);
            }
        }
    }
}

/// The most capacity points (`N · capacity`) [`ccvt`] takes: each holds
/// about 160 bytes while the sites are assigned (its position and its 9
/// candidate sites), so this is about 1.3 GB; at the default capacity,
/// 32,768 sites.
pub const MAX_CCVT_CAPACITY_POINTS: usize = 1 << 23;

/// Whether [`ccvt`] takes `n` sites under `params`, before any work.
pub fn check_ccvt(n: usize, params: CcvtParams) -> Result<(), AnalysisError> {
    if n < 2 {
        return Err(AnalysisError::TooFewPoints(n));
    }
    if params.capacity < 4 {
        return Err(AnalysisError::InvalidParameter {
            name: "capacity",
            value: params.capacity.to_string(),
            reason: "CCVT needs at least 4 capacity points per site",
        });
    }
    if n.checked_mul(params.capacity)
        .is_none_or(|m| m > MAX_CCVT_CAPACITY_POINTS)
    {
        return Err(AnalysisError::InvalidParameter {
            name: "n",
            value: n.to_string(),
            reason: "N · capacity is more than MAX_CCVT_CAPACITY_POINTS (2^23; \
                     32768 sites at the default capacity of 256)",
        });
    }
    Ok(())
}

/// Relaxes `n` white-noise sites drawn from `seed` into a CCVT.
pub fn ccvt(n: usize, seed: u64, params: CcvtParams) -> Result<CcvtResult, AnalysisError> {
    check_ccvt(n, params)?;
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut sites: Vec<Point2> = (0..n).map(|_| [rng.random(), rng.random()]).collect();
    let side = ((n * params.capacity) as f64).sqrt().ceil() as usize;
    let points: Vec<Point2> = (0..side * side)
        .map(|i| {
            let (x, y) = (i % side, i / side);
            [
                wrap_unit((x as f64 + rng.random::<f64>()) / side as f64),
                wrap_unit((y as f64 + rng.random::<f64>()) / side as f64),
            ]
        })
        .collect();
    let m = points.len();
    let capacity_of = |i: usize| m / n + usize::from(i < m % n);

    // Greedy capacity-respecting nearest assignment.
    let g = (n as f64).sqrt().floor().max(1.0) as usize;
    let buckets = Buckets::new(&sites, g);
    let mut candidates: Vec<(f64, u32, u32)> = Vec::with_capacity(m * 9);
    let mut near = Vec::new();
    for (p, &x) in points.iter().enumerate() {
        buckets.around(x, 1, &mut near);
        for &s in &near {
            let d = toroidal_distance_squared(x, sites[s as usize]);
            candidates.push((d, p as u32, s));
        }
    }
    candidates.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
    let mut owner = vec![u32::MAX; m];
    let mut room: Vec<usize> = (0..n).map(capacity_of).collect();
    for &(_, p, s) in &candidates {
        if owner[p as usize] == u32::MAX && room[s as usize] > 0 {
            owner[p as usize] = s;
            room[s as usize] -= 1;
        }
    }
    for p in 0..m {
        if owner[p] == u32::MAX {
            let s = (0..n)
                .filter(|&s| room[s] > 0)
                .min_by(|&a, &b| {
                    toroidal_distance_squared(points[p], sites[a])
                        .total_cmp(&toroidal_distance_squared(points[p], sites[b]))
                })
                .expect("capacities sum to the number of capacity points, so one has room");
            owner[p] = s as u32;
            room[s] -= 1;
        }
    }
    let mut members: Vec<Vec<u32>> = vec![Vec::new(); n];
    for (p, &s) in owner.iter().enumerate() {
        members[s as usize].push(p as u32);
    }
    move_to_centroids(&mut sites, &members, &points);

    let neighbour_radius2 = (2.5 / (n as f64).sqrt()).powi(2);
    let mut iterations = 0;
    let mut converged = false;
    let mut gains_i: Vec<(f64, usize)> = Vec::new();
    let mut gains_j: Vec<(f64, usize)> = Vec::new();
    let mut changed_prev = vec![true; n];
    while iterations < params.max_iterations {
        iterations += 1;
        let buckets = Buckets::new(&sites, g);
        let reach = (2.5 / (n as f64).sqrt() * g as f64).ceil() as usize;
        let mut swaps = 0usize;
        let mut changed_now = vec![false; n];
        for i in 0..n {
            buckets.around(sites[i], reach, &mut near);
            for &j in near.iter() {
                let j = j as usize;
                if j <= i || toroidal_distance_squared(sites[i], sites[j]) > neighbour_radius2 {
                    continue;
                }
                // A pair whose sites and members are unchanged since it was last
                // found stable cannot swap now.
                if !(changed_prev[i] || changed_prev[j] || changed_now[i] || changed_now[j]) {
                    continue;
                }
                let (si, sj) = (sites[i], sites[j]);
                gains_i.clear();
                gains_i.extend(members[i].iter().enumerate().map(|(slot, &p)| {
                    let x = points[p as usize];
                    (
                        toroidal_distance_squared(x, si) - toroidal_distance_squared(x, sj),
                        slot,
                    )
                }));
                gains_j.clear();
                gains_j.extend(members[j].iter().enumerate().map(|(slot, &p)| {
                    let x = points[p as usize];
                    (
                        toroidal_distance_squared(x, sj) - toroidal_distance_squared(x, si),
                        slot,
                    )
                }));
                let best = |g: &[(f64, usize)]| g.iter().map(|e| e.0).fold(f64::MIN, f64::max);
                if best(&gains_i) + best(&gains_j) <= 0.0 {
                    continue;
                }
                gains_i.sort_unstable_by(|a, b| b.0.total_cmp(&a.0));
                gains_j.sort_unstable_by(|a, b| b.0.total_cmp(&a.0));
                for (&(gi, a), &(gj, b)) in gains_i.iter().zip(gains_j.iter()) {
                    if gi + gj <= 0.0 {
                        break;
                    }
                    let (pa, pb) = (members[i][a], members[j][b]);
                    members[i][a] = pb;
                    members[j][b] = pa;
                    changed_now[i] = true;
                    changed_now[j] = true;
                    swaps += 1;
                }
            }
        }
        changed_prev = changed_now;
        move_to_centroids(&mut sites, &members, &points);
        if swaps == 0 {
            converged = true;
            break;
        }
    }
    Ok(CcvtResult {
        sites,
        iterations,
        converged,
    })
}

/// Moves each site to the toroidal centroid of its capacity points (offsets
/// taken relative to the current site, wrapped into `[−½, ½)²`).
fn move_to_centroids(sites: &mut [Point2], members: &[Vec<u32>], points: &[Point2]) {
    for (s, list) in sites.iter_mut().zip(members) {
        if list.is_empty() {
            continue;
        }
        let (mut dx, mut dy) = (0.0, 0.0);
        for &p in list {
            let x = points[p as usize];
            dx += wrap_offset(x[0] - s[0]);
            dy += wrap_offset(x[1] - s[1]);
        }
        let k = list.len() as f64;
        *s = [wrap_unit(s[0] + dx / k), wrap_unit(s[1] + dy / k)];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::distance::spacing;

    #[test]
    fn ccvt_spreads_points_and_converges() {
        let result = ccvt(
            256,
            5,
            CcvtParams {
                capacity: 32,
                max_iterations: 60,
            },
        )
        .unwrap();
        assert_eq!(result.sites.len(), 256);
        assert!(
            result
                .sites
                .iter()
                .all(|p| (0.0..1.0).contains(&p[0]) && (0.0..1.0).contains(&p[1]))
        );
        let s = spacing(&result.sites).unwrap();
        assert!(s.min_distance > 0.5, "{s:?}");
        assert!(s.mean_nearest_neighbour > 0.75, "{s:?}");
        assert!(result.converged, "{} iterations", result.iterations);
    }

    #[test]
    fn rejects_tiny_inputs() {
        assert!(ccvt(1, 0, CcvtParams::default()).is_err());
        assert!(
            ccvt(
                10,
                0,
                CcvtParams {
                    capacity: 2,
                    max_iterations: 1
                }
            )
            .is_err()
        );
    }
}
