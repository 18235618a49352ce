//! The probe's brute-force integrals, the references the tests and
//! `polyomino sample` compare estimates against: of the luminance, of the
//! luminance against a weight (finely subdivided where the probe is
//! coarse), and of the RGB radiance.

use super::Probe;
use glam::{DVec3, Vec3};

impl Probe {
    /// The brute-force `∫ L dω` over the sphere of the piecewise-constant
    /// luminance: `Σ L_ij Ω_j`, summed in f64 in a fixed order.
    pub fn integral_luminance(&self) -> f64 {
        (0..self.height)
            .map(|j| {
                let row = &self.luminance[j * self.width..(j + 1) * self.width];
                row.iter().map(|&l| l as f64).sum::<f64>() * self.row_solid_angle[j]
            })
            .sum()
    }

    /// The brute-force `∫ f(ω) L(ω) dω` of the piecewise-constant luminance
    /// against a weight `f`: the midpoint rule on a grid of
    /// [`Probe::integral_subdivisions`]² cells per pixel, each weighted by
    /// its exact solid angle, so that an `f` that changes inside a pixel (a
    /// horizon, a lobe) is resolved on coarse probes too; on probes 2048 or
    /// more pixels wide, one cell per pixel.
    pub fn integral_luminance_weighted(&self, f: impl Fn(Vec3) -> f64) -> f64 {
        // With one cell per pixel this is the per-pixel midpoint rule, with
        // the same solid angles as `row_solid_angle`.
        let sub = self.integral_subdivisions();
        let (columns, rows) = ((self.width * sub) as f64, (self.height * sub) as f64);
        let dphi = std::f64::consts::TAU / columns;
        let mut total = 0.0;
        for j in 0..self.height * sub {
            let (theta0, theta1) = (
                std::f64::consts::PI * j as f64 / rows,
                std::f64::consts::PI * (j + 1) as f64 / rows,
            );
            let solid_angle = (theta0.cos() - theta1.cos()) * dphi;
            let v = ((j as f64 + 0.5) / rows) as f32;
            let luminance = &self.luminance[(j / sub) * self.width..(j / sub + 1) * self.width];
            let mut row = 0.0;
            for i in 0..self.width * sub {
                let l = luminance[i / sub];
                if l > 0.0 {
                    let u = ((i as f64 + 0.5) / columns) as f32;
                    row += l as f64 * f(self.uv_to_direction(u, v));
                }
            }
            total += row * solid_angle;
        }
        total
    }

    /// Cells per pixel side in [`Probe::integral_luminance_weighted`]: enough
    /// for 2048 cells around the equator, at most 512.
    pub fn integral_subdivisions(&self) -> usize {
        2048usize.div_ceil(self.width).clamp(1, 512)
    }

    /// The brute-force `∫ L_rgb dω` over the sphere.
    pub fn integral_radiance(&self) -> DVec3 {
        let mut total = DVec3::ZERO;
        for j in 0..self.height {
            let mut row = DVec3::ZERO;
            for p in &self.rgb[j * self.width..(j + 1) * self.width] {
                row += Vec3::from_array(*p).as_dvec3();
            }
            total += row * self.row_solid_angle[j];
        }
        total
    }
}
