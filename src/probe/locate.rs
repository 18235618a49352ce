//! Which lat-long pixel holds a direction, without the f64 `acos` and
//! `atan2` of [`super::direction_to_uv`]: polynomial estimates of θ and φ
//! (accurate to about 1e-8 rad, a small fraction of any pixel) give the row
//! and column, and the pixel's exact boundaries, tabulated as the cosines of
//! the row edges and the unit vectors of the column edges, correct the
//! estimate by a step where it falls next to an edge. The result is the pixel
//! of the exact angles, so it agrees with `direction_to_uv` everywhere except
//! within that function's own f32 rounding of an edge. Every sample of every
//! sampler reads the probe through this, as does every ray that escapes the
//! scene.

use glam::{DVec2, DVec3};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// Pixel edges of one probe's lat-long grid.
#[derive(Clone, Debug)]
pub(super) struct PixelGrid {
    width: usize,
    height: usize,
    /// `cos(π j / height)` for j in 0..=height: row j holds
    /// `row_edge[j + 1] < cos θ ≤ row_edge[j]`.
    row_edge: Vec<f64>,
    /// `(cos φ_i, sin φ_i)` with `φ_i = 2π i / width`, i in 0..=width: column
    /// i holds `φ_i ≤ φ < φ_{i+1}`.
    column_edge: Vec<DVec2>,
}

/// Correction steps past the estimate before falling back to the libm
/// angles; one suffices unless a pixel is narrower than the estimates' error.
const MAX_STEPS: usize = 4;

/// Below this many columns they are found from the libm angle.
const MIN_CORRECTED_WIDTH: usize = 8;

/// The most rows or columns the edge tables are built for (1 MB of column
/// edges): a probe past it, which only an extreme aspect ratio makes (the
/// loader allows 2^28 pixels), finds its pixels the libm way instead of
/// doubling its memory with the tables.
const MAX_TABULATED_SIDE: usize = 1 << 16;

impl PixelGrid {
    pub(super) fn new(width: usize, height: usize) -> Self {
        if width > MAX_TABULATED_SIDE || height > MAX_TABULATED_SIDE {
            return Self {
                width,
                height,
                row_edge: Vec::new(),
                column_edge: Vec::new(),
            };
        }
        let row_edge = (0..=height)
            .map(|j| match j {
                0 => 1.0,
                j if j == height => -1.0,
                j => (PI * j as f64 / height as f64).cos(),
            })
            .collect();
        let column_edge = (0..=width)
            .map(|i| {
                if i == 0 || i == width {
                    // φ = 0 and 2π: the same edge, exactly.
                    return DVec2::X;
                }
                let (sin, cos) = (TAU * i as f64 / width as f64).sin_cos();
                DVec2::new(cos, sin)
            })
            .collect();
        Self {
            width,
            height,
            row_edge,
            column_edge,
        }
    }

    /// The pixel `(i, j)` holding direction `d` (unrotated probe frame, need
    /// not be unit), or `None` when `d` is zero or not finite or lies on the
    /// polar axis, where the column is a matter of convention that
    /// `direction_to_uv` settles, or the grid is too large to be tabulated.
    #[inline]
    pub(super) fn pixel_of(&self, d: DVec3) -> Option<(usize, usize)> {
        // φ = atan2(x, −z): the point (a, b) = (−z, x) of the φ plane.
        let (a, b) = (-d.z, d.x);
        let len = d.length();
        if self.row_edge.is_empty() || !(len.is_finite() && len > 0.0) || (a == 0.0 && b == 0.0) {
            return None;
        }
        Some((self.column(a, b)?, self.row((d.y / len).clamp(-1.0, 1.0))))
    }

    /// The row holding `cos θ = c`.
    #[inline]
    fn row(&self, c: f64) -> usize {
        let last = self.height - 1;
        let estimate = acos(c) * (self.height as f64 / PI);
        let mut j = (estimate as usize).min(last);
        while j > 0 && c > self.row_edge[j] {
            j -= 1;
        }
        while j < last && c <= self.row_edge[j + 1] {
            j += 1;
        }
        j
    }

    /// The column holding the angle of `(a, b)` (not both zero).
    #[inline]
    fn column(&self, a: f64, b: f64) -> Option<usize> {
        let w = self.width;
        if w < MIN_CORRECTED_WIDTH {
            // Columns of a quarter turn or more: the edge tests below would
            // compare angles a half turn apart.
            let phi = b.atan2(a).rem_euclid(TAU);
            return Some(((phi * (w as f64 / TAU)) as usize).min(w - 1));
        }
        let mut phi = atan2(b, a);
        if phi < 0.0 {
            phi += TAU;
        }
        let mut i = ((phi * (w as f64 / TAU)) as usize).min(w - 1);
        // `side(k) ≥ 0`: the point's angle is at least φ_k (the angles lie
        // within a few pixels of each other, far less than a half turn).
        let side = |k: usize| {
            let e = self.column_edge[k];
            e.x * b - e.y * a
        };
        for _ in 0..MAX_STEPS {
            if side(i) < 0.0 {
                i = (i + w - 1) % w;
            } else if side(i + 1) >= 0.0 {
                i = (i + 1) % w;
            } else {
                return Some(i);
            }
        }
        None
    }
}

/// `acos(x)` for x in [−1, 1] to about 2e-8 rad (Abramowitz and Stegun
/// 4.4.46).
#[inline]
pub(crate) fn acos(x: f64) -> f64 {
    let t = x.abs();
    let p = 1.570_796_305_0
        + t * (-0.214_598_801_6
            + t * (0.088_978_987_4
                + t * (-0.050_174_304_6
                    + t * (0.030_891_881_0
                        + t * (-0.017_088_125_6 + t * (0.006_670_090_1 - t * 0.001_262_491_1))))));
    let r = (1.0 - t).max(0.0).sqrt() * p;
    if x < 0.0 { PI - r } else { r }
}

/// `atan2(y, x)` in (−π, π] to about 1e-8 rad (Abramowitz and Stegun
/// 4.4.49 on the octant-reduced ratio); NaN at (0, 0).
#[inline]
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    let (ax, ay) = (x.abs(), y.abs());
    let (small, large) = if ay > ax { (ax, ay) } else { (ay, ax) };
    let t = small / large;
    let t2 = t * t;
    let p = 1.0
        + t2 * (-0.333_331_452_8
            + t2 * (0.199_935_508_5
                + t2 * (-0.142_088_994_4
                    + t2 * (0.106_562_639_3
                        + t2 * (-0.075_289_640_0
                            + t2 * (0.042_909_613_8
                                + t2 * (-0.016_165_736_7 + t2 * 0.002_866_225_7)))))));
    let mut r = t * p;
    if ay > ax {
        r = FRAC_PI_2 - r;
    }
    if x < 0.0 {
        r = PI - r;
    }
    if y < 0.0 { -r } else { r }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::probe::direction_to_uv;
    use proptest::prelude::*;

    #[test]
    fn polynomial_angles_are_within_their_error_bounds() {
        for k in 0..=20_000 {
            let x = -1.0 + 2.0 * k as f64 / 20_000.0;
            assert!((acos(x) - x.acos()).abs() < 3e-8, "acos {x}");
            let phi = -PI + TAU * k as f64 / 20_000.0;
            let (s, c) = phi.sin_cos();
            for scale in [1e-30, 1.0, 1e30] {
                let got = atan2(scale * s, scale * c);
                let want = (scale * s).atan2(scale * c);
                assert!((got - want).abs() < 3e-8, "atan2 at {phi}: {got} vs {want}");
            }
        }
    }

    /// The pixel of the exact angles, computed the slow way in f64.
    fn reference(grid: &PixelGrid, d: DVec3) -> (usize, usize) {
        let d = d.normalize();
        let theta = d.y.clamp(-1.0, 1.0).acos();
        let mut phi = d.x.atan2(-d.z);
        if phi < 0.0 {
            phi += TAU;
        }
        let i = ((phi / TAU * grid.width as f64) as usize).min(grid.width - 1);
        let j = ((theta / PI * grid.height as f64) as usize).min(grid.height - 1);
        (i, j)
    }

    /// How far (in pixels) the exact angles of `d` are from the nearest
    /// pixel edge.
    fn edge_distance(grid: &PixelGrid, d: DVec3) -> f64 {
        let d = d.normalize();
        let theta = d.y.clamp(-1.0, 1.0).acos() / PI * grid.height as f64;
        let phi = d.x.atan2(-d.z).rem_euclid(TAU) / TAU * grid.width as f64;
        let frac = |x: f64| (x - x.round()).abs();
        frac(theta).min(frac(phi))
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(4000))]
        /// Away from the edges (1e-9 of a pixel) the grid finds the pixel of
        /// the exact angles, and so does `direction_to_uv` away from its own
        /// f32 rounding, for any grid size.
        #[test]
        fn the_grid_finds_the_pixel_of_the_exact_angles(
            width in 1usize..5000,
            height in 1usize..2500,
            x in -1.0f64..1.0,
            y in -1.0f64..1.0,
            z in -1.0f64..1.0,
        ) {
            let d = DVec3::new(x, y, z);
            prop_assume!(d.length() > 1e-3 && (x != 0.0 || z != 0.0));
            let grid = PixelGrid::new(width, height);
            let got = grid.pixel_of(d).expect("off the axis");
            let distance = edge_distance(&grid, d);
            if distance > 1e-9 {
                prop_assert_eq!(got, reference(&grid, d));
            }
            // direction_to_uv rounds through f32 (the direction, u, u·w):
            // up to about 1e-7 of a turn.
            if distance > 1e-4 + 2e-7 * width.max(height) as f64 {
                let (u, v) = direction_to_uv(d.as_vec3());
                let i = ((u * width as f32) as usize).min(width - 1);
                let j = ((v * height as f32).max(0.0) as usize).min(height - 1);
                prop_assert_eq!(got, (i, j));
            }
        }
    }

    /// Directions 1e-11 rad to either side of every row and column edge of
    /// a 1024×512 grid land on their own side: closer than the polynomial
    /// estimates' error, so this is the edge correction's work.
    #[test]
    fn directions_next_to_an_edge_land_on_their_side_of_it() {
        let (w, h) = (1024, 512);
        let grid = PixelGrid::new(w, h);
        let direction = |theta: f64, phi: f64| {
            DVec3::new(
                phi.sin() * theta.sin(),
                theta.cos(),
                -phi.cos() * theta.sin(),
            )
        };
        let mut corrected = 0;
        for j in 1..h {
            let edge = PI * j as f64 / h as f64;
            let phi = 0.3 + j as f64 * 1e-3;
            for (offset, want) in [(1e-11, j), (-1e-11, j - 1)] {
                let got = grid.pixel_of(direction(edge + offset, phi)).unwrap().1;
                assert_eq!(got, want, "row edge {j}, offset {offset}");
                corrected +=
                    usize::from(((acos((edge + offset).cos()) * h as f64 / PI) as usize) != want);
            }
        }
        for i in 0..w {
            let edge = TAU * i as f64 / w as f64;
            for (offset, want) in [(1e-11, i), (-1e-11, (i + w - 1) % w)] {
                let got = grid.pixel_of(direction(1.1, edge + offset)).unwrap().0;
                assert_eq!(got, want, "column edge {i}, offset {offset}");
            }
        }
        // The estimates alone would have put some of them on the wrong side.
        assert!(corrected > 10, "{corrected}");
    }

    #[test]
    fn directions_on_pixel_edges_and_the_axis() {
        let grid = PixelGrid::new(8, 4);
        // Exactly on a column edge: the column whose left edge it is. φ = π/2
        // is the edge between columns 1 and 2 at width 8 (+X: a = 0, b = 1).
        assert_eq!(grid.pixel_of(DVec3::X), Some((2, 2)));
        // −Z is φ = 0, the left edge of column 0, and the equator, the top
        // edge of row 2.
        assert_eq!(grid.pixel_of(-DVec3::Z), Some((0, 2)));
        // Just short of φ = 2π: the last column (direction_to_uv's f32 u
        // rounds it up to 1 and wraps it to column 0).
        for w in [8, 9, 1024, 4097] {
            let grid = PixelGrid::new(w, 4);
            assert_eq!(
                grid.pixel_of(DVec3::new(-1e-17, 0.3, -1.0)).map(|p| p.0),
                Some(w - 1)
            );
        }
        // The poles have no column here.
        assert_eq!(grid.pixel_of(DVec3::Y), None);
        assert_eq!(grid.pixel_of(DVec3::new(0.0, -3.0, 0.0)), None);
        assert_eq!(grid.pixel_of(DVec3::ZERO), None);
        assert_eq!(grid.pixel_of(DVec3::new(f64::NAN, 0.0, 1.0)), None);
        // Near the poles, the top and bottom rows.
        assert_eq!(
            grid.pixel_of(DVec3::new(1e-9, 1.0, 0.0)).map(|p| p.1),
            Some(0)
        );
        assert_eq!(
            grid.pixel_of(DVec3::new(1e-9, -1.0, 0.0)).map(|p| p.1),
            Some(3)
        );
        // Past the tabulated size: no tables, and the caller's libm path.
        let wide = PixelGrid::new(MAX_TABULATED_SIDE + 1, 1);
        assert!(wide.row_edge.is_empty() && wide.column_edge.is_empty());
        assert_eq!(wide.pixel_of(DVec3::new(0.3, -0.2, 0.9)), None);
        // A 1×1 grid holds everything.
        let one = PixelGrid::new(1, 1);
        assert_eq!(one.pixel_of(DVec3::new(0.3, -0.2, 0.9)), Some((0, 0)));
    }
}
