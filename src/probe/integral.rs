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
    /// [`Probe::integral_subdivisions`] cells per pixel, each weighted by
    /// its exact solid angle, so that an `f` that changes inside a pixel (a
    /// horizon, a lobe) is resolved on coarse probes too; on probes of
    /// 2048×1024 pixels or more, one cell per pixel.
    pub fn integral_luminance_weighted(&self, f: impl Fn(Vec3) -> f64) -> f64 {
        // With one cell per pixel this is the per-pixel midpoint rule, with
        // the same solid angles as `row_solid_angle`.
        let (sub_u, sub_v) = self.integral_subdivisions();
        let (columns, rows) = ((self.width * sub_u) as f64, (self.height * sub_v) as f64);
        let dphi = std::f64::consts::TAU / columns;
        let mut total = 0.0;
        for j in 0..self.height * sub_v {
            let (theta0, theta1) = (
                std::f64::consts::PI * j as f64 / rows,
                std::f64::consts::PI * (j + 1) as f64 / rows,
            );
            let solid_angle = (theta0.cos() - theta1.cos()) * dphi;
            let v = ((j as f64 + 0.5) / rows) as f32;
            let row_start = (j / sub_v) * self.width;
            let luminance = &self.luminance[row_start..row_start + self.width];
            let mut row = 0.0;
            for i in 0..self.width * sub_u {
                let l = luminance[i / sub_u];
                if l > 0.0 {
                    let u = ((i as f64 + 0.5) / columns) as f32;
                    row += l as f64 * f(self.uv_to_direction(u, v));
                }
            }
            total += row * solid_angle;
        }
        total
    }

    /// Cells per pixel along u and along v in
    /// [`Probe::integral_luminance_weighted`]: enough for a grid of at least
    /// 2048 × 1024 cells, at most 512 per pixel side. Each axis has its own
    /// count: one count for both, set by the width, made a 2×2048 probe a
    /// grid of 2048 × 2^21 cells (20 s for `sample --normal`).
    pub fn integral_subdivisions(&self) -> (usize, usize) {
        (
            2048usize.div_ceil(self.width).clamp(1, 512),
            1024usize.div_ceil(self.height).clamp(1, 512),
        )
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

#[cfg(test)]
mod tests {
    use crate::probe::Probe;
    use glam::Vec3;

    /// Each axis is subdivided for its own resolution, and the integral of
    /// a clamped cosine over a constant sky is π on every shape. With one
    /// count for both axes, set by the width, a 2×2048 probe was 512 × 512
    /// cells per pixel, 2^30 in all.
    #[test]
    fn each_axis_has_its_own_subdivisions() {
        for ((w, h), want) in [
            ((1024, 512), (2, 2)),
            ((512, 256), (4, 4)),
            ((2, 2048), (512, 1)),
            ((4096, 1), (1, 512)),
            ((1, 1), (512, 512)),
        ] {
            let probe = Probe::constant(w, h, Vec3::ONE).unwrap();
            assert_eq!(probe.integral_subdivisions(), want, "{w}×{h}");
            let up = Vec3::new(0.3, 0.8, -0.52).normalize();
            let cosine = probe.integral_luminance_weighted(|d| f64::from(d.dot(up).max(0.0)));
            assert!(
                (cosine - std::f64::consts::PI).abs() < 2e-3,
                "{w}×{h}: {cosine}"
            );
        }
    }
}
