//! The share of a small HEALPix cell's area above a horizon, for the hot
//! spots: the sampler's density is constant over each cell of its depth,
//! so a hot cell's energy above a horizon is the sum of its finer cells'
//! energies times these shares. A sun in one pixel lies in a few such
//! cells, and a horizon that cuts it must count what is above of each,
//! down to a sliver: a call's expected count is `n · (energy above) /
//! normaliser`, so a normaliser that reads a sliver as nothing makes the
//! count anything from 0 to thousands of times `n`.
//!
//! Most cells are taken as the parallelogram that is the face map's first
//! order image of their face square (the area is even over it, as over
//! the square), and the share of a parallelogram above a plane through the
//! origin is the trapezoidal distribution of a sum of two uniforms
//! ([`parallelogram_share_above`]: three dot products a cell). Where the
//! cell strays from its parallelogram by more than 5e-3 of its edge (2.5 %
//! of the cells of depth 8, all in the polar caps), it is a fan of flat
//! triangles from its centre to its 4 vertices, or to each edge's ends and
//! quarter points (16, the four cells at each pole, whose edges curve
//! most); on a flat triangle the height above the plane is linear, and its
//! share above exact ([`triangle_share_above`]).
//!
//! Every height is lifted by a little more than the model's largest gap to
//! the true edges, so that a part of the cell above the horizon is not read
//! as none, at the cost of counting a strip that thin as above: a cell the
//! horizon crosses reads up to 4e-3 of its area high at depths 7 to 9 (8e-3
//! at depth 4; up to 1.2e-2 at the poles), which a normaliser summed over a
//! sun's few cells carries as about as much of the sun.

use glam::DVec3;

/// The most points of the fan's boundary.
const AROUND: usize = 16;

/// The largest lift, as a fraction of the cell's edge, for which a cell is
/// taken as a parallelogram.
const PARALLELOGRAM_LIFT: f64 = 5e-3;

/// The largest lift, as a fraction of the cell's edge, for which the fan
/// takes the vertices alone.
const VERTEX_FAN_LIFT: f64 = 5e-3;

/// One cell's fan, and its bounds. The fan is boxed: a call reads every
/// lit cell's centre and reach near its horizon, and the fans of the few
/// it crosses (inline, 16 points and weights were 560 bytes a cell, and a
/// shading point's call on the courtyard read 390 KB of them).
#[derive(Clone, Debug)]
pub struct CellShape {
    centre: DVec3,
    /// sin of the largest angle from the centre to the fan's boundary, plus
    /// the lift: a horizon whose dot with the centre exceeds it leaves the
    /// whole cell above; below its negative, the whole cell below.
    sin_reach: f64,
    /// Added to every height (see the module doc).
    lift: f64,
    model: Model,
}

/// How a cell's area is laid out about its centre.
#[derive(Clone, Debug)]
enum Model {
    /// The parallelogram `centre + x·ex + y·ey`, `x, y ∈ [−½, ½]`: the
    /// face map's first-order image of the cell's face square, over which
    /// the area is even.
    Parallelogram { ex: DVec3, ey: DVec3 },
    /// A fan around the cell from a vertex, 1 or 4 points to an edge, each
    /// with the share of the fan's area of the triangle that joins the
    /// centre to it and the next point.
    Fan(Box<[(DVec3, f64)]>),
}

/// The probability that `d + x·gx + y·gy > 0` for `x`, `y` uniform on
/// `[−½, ½]`: the share of a parallelogram above a line, from the sum of two
/// uniforms' trapezoidal distribution.
pub fn parallelogram_share_above(d: f64, gx: f64, gy: f64) -> f64 {
    let (a, b) = (0.5 * gx.abs(), 0.5 * gy.abs());
    let (a, b) = (a.max(b), a.min(b));
    // The share is 1 − F(−d), F the distribution of x·gx + y·gy: the box
    // [−a, a] convolved with the box [−b, b], a trapezoid (piecewise, so as
    // not to cancel when b ≪ a, as the one-line sum of four corners does).
    let t = -d;
    let below = if t <= -(a + b) {
        0.0
    } else if t >= a + b {
        1.0
    } else if b == 0.0 {
        // Then a > 0: one uniform.
        (t + a) / (2.0 * a)
    } else if t < b - a {
        (t + a + b) * (t + a + b) / (8.0 * a * b)
    } else if t <= a - b {
        (t + a) / (2.0 * a)
    } else {
        1.0 - (a + b - t) * (a + b - t) / (8.0 * a * b)
    };
    1.0 - below
}

/// The share of a flat triangle's area where a linear function, `h` at its
/// vertices, is positive.
pub fn triangle_share_above(h: [f64; 3]) -> f64 {
    // Sorted a ≥ b ≥ c by three compare-swaps (a NaN height, which a unit
    // normal never gives, falls through to a share in [0, 1] or NaN, which
    // the caller's clamp keeps).
    let [mut a, mut b, mut c] = h;
    if a < b {
        (a, b) = (b, a);
    }
    if b < c {
        (b, c) = (c, b);
    }
    if a < b {
        (a, b) = (b, a);
    }
    if c >= 0.0 {
        1.0
    } else if a <= 0.0 {
        0.0
    } else if b <= 0.0 {
        // Only the corner at `a` is above: a similar triangle, scaled by
        // the fractions of the two edges from it that lie above.
        (a / (a - b)) * (a / (a - c))
    } else {
        // Only the corner at `c` is below.
        1.0 - (c / (c - b)) * (c / (c - a))
    }
}

impl CellShape {
    /// The fan of cell `index` at `depth`; `None` for an invalid cell.
    pub fn new(depth: u8, index: u64) -> Option<Self> {
        let cell = healpix::face_cell(depth, index).ok()?;
        let side = f64::from(1u32 << depth);
        let point = |dx: f64, dy: f64| {
            let x = ((f64::from(cell.ix) + dx) / side).min(1.0);
            let y = ((f64::from(cell.iy) + dy) / side).min(1.0);
            healpix::face_to_vec(healpix::FacePoint::new(cell.face, x, y)).ok()
        };
        let centre = point(0.5, 0.5)?;
        // Counter-clockwise in (x, y) from (0, 0): up the edge y = 0, …
        let corners = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)];
        let mut boundary = [DVec3::ZERO; AROUND];
        for (k, b) in boundary.iter_mut().enumerate() {
            let (edge, t) = (k / 4, (k % 4) as f64 / 4.0);
            let (a, c) = (corners[edge], corners[(edge + 1) % 4]);
            *b = point(a.0 + t * (c.0 - a.0), a.1 + t * (c.1 - a.1))?;
        }
        // The gap between a chord and the edge it spans, at the point of the
        // edge halfway between the chord's ends, along the sphere.
        let gap = |a: DVec3, m: DVec3, c: DVec3| {
            let along = (c - a).normalize_or_zero();
            let off = (m - a) - (m - a).dot(along) * along;
            (off - off.dot(m) * m).length()
        };
        let at = |k: usize| boundary[k % AROUND];
        // For a fan of the vertices, each edge's gap is at its midpoint,
        // measured (1.2 times it, for the round-off of a measure).
        let full_gap = (0..4)
            .map(|e| gap(at(4 * e), at(4 * e + 2), at(4 * e + 4)))
            .fold(0.0, f64::max);
        let edge = (0..4)
            .map(|e| at(4 * e).distance(at(4 * e + 4)))
            .fold(f64::INFINITY, f64::min);
        let reach = boundary
            .iter()
            .map(|b| b.cross(centre).length().atan2(b.dot(centre)))
            .fold(0.0, f64::max);
        let shape = |model: Model, lift: f64| {
            Some(Self {
                centre,
                sin_reach: reach.min(std::f64::consts::FRAC_PI_2).sin() + lift,
                lift,
                model,
            })
        };
        // The parallelogram through the edges' midpoints, and how far the
        // boundary strays from it along the sphere (1.2 times that, for the
        // round-off of a measure, as for the fans' gaps).
        let (ex, ey) = (at(6) - at(14), at(10) - at(2));
        let strays = (0..AROUND)
            .map(|k| {
                let (edge, t) = (k / 4, (k % 4) as f64 / 4.0);
                let (a, c) = (corners[edge], corners[(edge + 1) % 4]);
                let (x, y) = (a.0 + t * (c.0 - a.0) - 0.5, a.1 + t * (c.1 - a.1) - 0.5);
                let off = boundary[k] - (centre + x * ex + y * ey);
                (off - off.dot(boundary[k]) * boundary[k]).length()
            })
            .fold(0.0, f64::max);
        if 1.2 * strays < PARALLELOGRAM_LIFT * edge {
            return shape(Model::Parallelogram { ex, ey }, 1.2 * strays + 1e-15);
        }
        let (points, lift) = if 1.2 * full_gap < VERTEX_FAN_LIFT * edge {
            for k in 1..4 {
                boundary[k] = boundary[4 * k];
            }
            (4, 1.2 * full_gap + 1e-15)
        } else {
            // A smooth edge bows off a chord half as long by about a quarter
            // of the half edge's gap (exactly, for a circle): 1.2 times the
            // fan's largest gap is about 0.3 times that.
            let half_gap = (0..8)
                .map(|h| gap(at(2 * h), at(2 * h + 1), at(2 * h + 2)))
                .fold(0.0, f64::max);
            (AROUND, 0.3 * half_gap + 1e-15)
        };
        let mut weights = [0.0; AROUND];
        for k in 0..points {
            let (b0, b1) = (boundary[k], boundary[(k + 1) % points]);
            weights[k] = (b0 - centre).cross(b1 - centre).length();
        }
        let area: f64 = weights.iter().sum();
        if area.is_nan() || area <= 0.0 {
            return None;
        }
        let fan = (0..points)
            .map(|k| (boundary[k], weights[k] / area))
            .collect();
        shape(Model::Fan(fan), lift)
    }

    /// How many points the fan has, 0 for a parallelogram.
    #[cfg(test)]
    fn fan_points(&self) -> usize {
        match &self.model {
            Model::Parallelogram { .. } => 0,
            Model::Fan(fan) => fan.len(),
        }
    }

    /// The cell's centre.
    pub fn centre(&self) -> DVec3 {
        self.centre
    }

    /// sin of an angle from the centre that holds the whole cell (see
    /// `sin_reach`).
    pub fn sin_reach(&self) -> f64 {
        self.sin_reach
    }

    /// The share of the cell's area above the horizon of the unit normal `n`.
    pub fn share_above(&self, n: DVec3) -> f64 {
        let dot = n.dot(self.centre);
        // Most cells of a hot cell the horizon crosses are wholly on one
        // side of it.
        if dot > self.sin_reach {
            return 1.0;
        }
        if dot < -self.sin_reach {
            return 0.0;
        }
        let fan = match &self.model {
            Model::Parallelogram { ex, ey } => {
                return parallelogram_share_above(dot + self.lift, n.dot(*ex), n.dot(*ey));
            }
            Model::Fan(fan) => fan,
        };
        let centre = dot + self.lift;
        let Some(&(last, _)) = fan.last() else {
            return 0.0;
        };
        let mut previous = n.dot(last) + self.lift;
        let mut share = 0.0;
        // Triangle k joins points k and k + 1; walked from the last point's.
        let mut weight = fan[fan.len() - 1].1;
        for &(point, next_weight) in fan.iter() {
            let height = n.dot(point) + self.lift;
            share += weight * triangle_share_above([centre, previous, height]);
            previous = height;
            weight = next_weight;
        }
        share.clamp(0.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    fn random_unit(rng: &mut impl rand::Rng) -> DVec3 {
        let z: f64 = rng.random_range(-1.0..1.0);
        let p: f64 = rng.random_range(0.0..std::f64::consts::TAU);
        let r = (1.0 - z * z).sqrt();
        DVec3::new(r * p.cos(), r * p.sin(), z)
    }

    #[test]
    fn a_triangle_share_is_its_area_above_by_brute_force() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
        for _ in 0..200 {
            let h: [f64; 3] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
            // Uniform points of the triangle by folded barycentrics.
            let m = 200_000;
            let above = (0..m)
                .filter(|_| {
                    let (mut u, mut v): (f64, f64) = (rng.random(), rng.random());
                    if u + v > 1.0 {
                        (u, v) = (1.0 - u, 1.0 - v);
                    }
                    (1.0 - u - v) * h[0] + u * h[1] + v * h[2] > 0.0
                })
                .count();
            let brute = above as f64 / m as f64;
            let share = triangle_share_above(h);
            assert!((share - brute).abs() < 5e-3, "{h:?}: {share} vs {brute}");
        }
        assert_eq!(triangle_share_above([1.0, 2.0, 0.0]), 1.0);
        assert_eq!(triangle_share_above([-1.0, 0.0, 0.0]), 0.0);
        assert_eq!(triangle_share_above([1.0, -1.0, -1.0]), 0.25);
    }

    #[test]
    fn a_parallelogram_share_is_its_area_above_by_brute_force() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(4);
        for k in 0..300 {
            let d: f64 = rng.random_range(-1.0..1.0);
            let mut g: [f64; 2] = std::array::from_fn(|_| rng.random_range(-2.0..2.0));
            if k % 10 == 0 {
                g[k % 20 / 10] = 0.0;
            }
            let m = 400;
            let mut above = 0usize;
            for i in 0..m {
                for j in 0..m {
                    let (x, y) = (
                        (i as f64 + 0.5) / m as f64 - 0.5,
                        (j as f64 + 0.5) / m as f64 - 0.5,
                    );
                    above += usize::from(d + x * g[0] + y * g[1] > 0.0);
                }
            }
            let brute = above as f64 / (m * m) as f64;
            let share = parallelogram_share_above(d, g[0], g[1]);
            assert!(
                (share - brute).abs() < 5e-3,
                "{d} {g:?}: {share} vs {brute}"
            );
        }
        assert_eq!(parallelogram_share_above(0.1, 0.0, 0.0), 1.0);
        assert_eq!(parallelogram_share_above(-0.1, 0.0, 0.0), 0.0);
        assert_eq!(parallelogram_share_above(0.0, 1.0, 1.0), 0.5);
    }

    /// The share of cell `index` at `depth` above the horizon of `n`, from
    /// `m`² points spread evenly over its face square (equal areas on the
    /// sphere), by their own side.
    fn brute_share(depth: u8, index: u64, n: DVec3, m: usize) -> f64 {
        let cell = healpix::face_cell(depth, index).unwrap();
        let side = f64::from(1u32 << depth);
        let mut above = 0usize;
        for i in 0..m {
            for j in 0..m {
                let x = (f64::from(cell.ix) + (i as f64 + 0.5) / m as f64) / side;
                let y = (f64::from(cell.iy) + (j as f64 + 0.5) / m as f64) / side;
                let v = healpix::face_to_vec(healpix::FacePoint::new(cell.face, x, y)).unwrap();
                above += usize::from(n.dot(v) > 0.0);
            }
        }
        above as f64 / (m * m) as f64
    }

    /// The midpoint of edge `e` of a cell (from vertex `e` to `e + 1`, in
    /// `healpix::vertices`' order).
    fn edge_midpoint(depth: u8, index: u64, e: usize) -> DVec3 {
        let cell = healpix::face_cell(depth, index).unwrap();
        let side = f64::from(1u32 << depth);
        let (dx, dy) = [(0.5, 0.0), (1.0, 0.5), (0.5, 1.0), (0.0, 0.5)][e];
        let x = (f64::from(cell.ix) + dx) / side;
        let y = (f64::from(cell.iy) + dy) / side;
        healpix::face_to_vec(healpix::FacePoint::new(cell.face, x, y)).unwrap()
    }

    /// Horizons through random points of cells of several depths (the
    /// cells at the poles and by |z| = 2/3 among them), and horizons along
    /// an edge just inside it, leaving a sliver above: the fan's share
    /// against 400² points of the cell. Within 5e-3 of the cell at depths 7
    /// and 9, 1e-2 at depth 4 (0.26 rad wide) and 2e-2 at the poles, and a
    /// sliver never read as less than half of it.
    #[test]
    fn a_cells_share_above_matches_its_points() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(2);
        // The worst at depth 4, at depths 7 and 9, and at the poles.
        let (mut worst_coarse, mut worst, mut worst_at_poles, mut slivers) =
            (0.0f64, 0.0f64, 0.0f64, 0);
        let mut cells: Vec<(u8, u64, bool)> = vec![];
        for depth in [4u8, 7, 9] {
            for pole in [DVec3::new(1e-4, 2e-4, 1.0), DVec3::new(-3e-4, 1e-4, -1.0)] {
                cells.push((depth, healpix::hash(depth, pole.normalize()).unwrap(), true));
            }
            let by_two_thirds = DVec3::new(0.6, 0.3, 0.6667).normalize();
            cells.push((depth, healpix::hash(depth, by_two_thirds).unwrap(), false));
            for _ in 0..6 {
                cells.push((depth, rng.random_range(0..healpix::n_cells(depth)), false));
            }
        }
        for &(depth, index, at_pole) in &cells {
            let shape = CellShape::new(depth, index).unwrap();
            let vertices = healpix::vertices(depth, index).unwrap();
            for t in 0..12 {
                let (n, sliver) = if t < 8 {
                    let w: [f64; 4] = std::array::from_fn(|_| rng.random::<f64>());
                    let through = (0..4)
                        .map(|k| w[k] * vertices[k])
                        .sum::<DVec3>()
                        .normalize();
                    (through.cross(random_unit(&mut rng)).normalize(), false)
                } else {
                    // Along edge t − 8, 1e-3 of the way in from its midpoint.
                    let e = t - 8;
                    let m = edge_midpoint(depth, index, e);
                    let through = (m + 1e-3 * (shape.centre - m)).normalize();
                    let along = vertices[(e + 1) % 4] - vertices[e];
                    let n = through.cross(along).normalize();
                    // The sliver's side: the centre below.
                    (if n.dot(shape.centre) > 0.0 { -n } else { n }, true)
                };
                for n in [n, -n] {
                    let (share, brute) = (shape.share_above(n), brute_share(depth, index, n, 400));
                    let error = (share - brute).abs();
                    if at_pole {
                        worst_at_poles = worst_at_poles.max(error);
                    } else if depth == 4 {
                        worst_coarse = worst_coarse.max(error);
                    } else {
                        worst = worst.max(error);
                    }
                    assert!(share >= 0.5 * brute, "{depth}/{index}: {share} vs {brute}");
                    slivers += usize::from(sliver && brute > 0.0 && brute < 0.01);
                }
            }
        }
        println!(
            "worst {worst:.2e}, at depth 4 {worst_coarse:.2e}, at the poles {worst_at_poles:.2e}, \
             {slivers} slivers"
        );
        assert!(worst < 5e-3, "{worst}");
        assert!(worst_coarse < 1e-2, "{worst_coarse}");
        assert!(worst_at_poles < 2e-2, "{worst_at_poles}");
        assert!(slivers >= 10, "{slivers}");
    }

    #[test]
    fn a_cell_far_from_the_horizon_is_wholly_on_its_side() {
        let shape = CellShape::new(5, 1234).unwrap();
        let c = shape.centre();
        assert_eq!(shape.share_above(c), 1.0);
        assert_eq!(shape.share_above(-c), 0.0);
        assert!(CellShape::new(5, healpix::n_cells(5)).is_none());
    }

    /// The module doc's models: a parallelogram for all but a few per cent
    /// of the cells at depths 8 and 9, a fan of 16 triangles for the four
    /// at each pole.
    #[test]
    fn fine_cells_are_mostly_parallelograms() {
        for depth in [8u8, 9] {
            let sampled: Vec<CellShape> = (0..healpix::n_cells(depth))
                .step_by(37)
                .map(|index| CellShape::new(depth, index).unwrap())
                .collect();
            let fans = sampled.iter().filter(|s| s.fan_points() > 0).count();
            let far = sampled
                .iter()
                .filter(|s| s.fan_points() > 0)
                .map(|s| s.centre.z.abs())
                .fold(1.0, f64::min);
            println!(
                "depth {depth}: {fans} of {} sampled cells take a fan, down to |z| = {far:.3}",
                sampled.len()
            );
            assert!(fans * 20 < sampled.len(), "{depth}: {fans}");
            // Only in the polar caps.
            assert!(far > 2.0 / 3.0 - 0.01, "{depth}: {far}");
            for pole in [DVec3::Z, DVec3::NEG_Z] {
                let index = healpix::hash(depth, (pole + DVec3::new(1e-6, 2e-6, 0.0)).normalize());
                assert_eq!(
                    CellShape::new(depth, index.unwrap()).unwrap().fan_points(),
                    AROUND
                );
            }
        }
    }
}
