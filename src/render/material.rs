//! Surface materials of the path tracer: a Lambertian diffuse lobe plus an
//! optional energy-normalised Phong glossy lobe (from an MTL's Kd, Ks and Ns),
//! and optional emission (Ke). Owns BSDF evaluation, importance sampling and
//! the matching sampling density, all in world space around a shading normal.

use glam::Vec3;
use std::f32::consts::{FRAC_1_PI, PI};

/// An orthonormal frame around a unit normal (Duff et al. 2017, branchless).
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    pub tangent: Vec3,
    pub bitangent: Vec3,
    pub normal: Vec3,
}

impl Frame {
    /// The frame whose third axis is the unit vector `normal`.
    #[inline]
    pub fn from_normal(normal: Vec3) -> Self {
        let sign = 1.0f32.copysign(normal.z);
        let a = -1.0 / (sign + normal.z);
        let b = normal.x * normal.y * a;
        let tangent = Vec3::new(
            1.0 + sign * normal.x * normal.x * a,
            sign * b,
            -sign * normal.x,
        );
        let bitangent = Vec3::new(b, sign + normal.y * normal.y * a, -normal.y);
        Self {
            tangent,
            bitangent,
            normal,
        }
    }

    /// Local (x, y, z) coordinates to world space.
    #[inline]
    pub fn to_world(&self, local: Vec3) -> Vec3 {
        self.tangent * local.x + self.bitangent * local.y + self.normal * local.z
    }
}

/// A direction sampled from a BSDF.
#[derive(Clone, Copy, Debug)]
pub struct BsdfSample {
    /// Unit direction away from the surface.
    pub direction: Vec3,
    /// BSDF value f(wo, wi) (without the cosine).
    pub value: Vec3,
    /// Solid-angle density of the whole mixture at `direction`.
    pub pdf: f32,
}

/// The largest Phong exponent a material keeps; larger ones are clamped
/// (past it the lobe is narrower than the probe's pixels anyway).
pub const MAX_EXPONENT: f32 = 1.0e4;

/// A diffuse + normalised-Phong material with optional emission.
///
/// `f(wo, wi) = Kd/π + Ks·(e+2)/(2π)·max(0, r·wi)^e`, with `r` the mirror
/// direction of `wo` and `e` the Phong exponent (MTL `Ns`). Kd + Ks is scaled
/// down per channel to at most 1 so the material never creates energy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    pub diffuse: Vec3,
    pub specular: Vec3,
    pub exponent: f32,
    pub emission: Vec3,
    /// Probability of sampling the glossy lobe (from the lobes' luminances).
    specular_probability: f32,
}

fn luminance(c: Vec3) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

impl Material {
    /// The default material of an OBJ without MTL: grey diffuse, albedo 0.5.
    pub const DEFAULT_GREY: Material = Material {
        diffuse: Vec3::splat(0.5),
        specular: Vec3::ZERO,
        exponent: 0.0,
        emission: Vec3::ZERO,
        specular_probability: 0.0,
    };

    /// A purely diffuse material. Albedo components are clamped to [0, 1].
    pub fn diffuse(albedo: Vec3) -> Self {
        Self::new(albedo, Vec3::ZERO, 0.0, Vec3::ZERO)
    }

    /// A material from MTL-style parameters: `kd` diffuse albedo, `ks`
    /// glossy albedo, `ns` Phong exponent, `ke` emitted radiance. Negative or
    /// non-finite inputs are treated as 0; Kd + Ks is rescaled to ≤ 1.
    pub fn new(kd: Vec3, ks: Vec3, ns: f32, ke: Vec3) -> Self {
        let clean = |v: Vec3| Vec3::select(v.cmpge(Vec3::ZERO) & v.is_finite_mask(), v, Vec3::ZERO);
        let mut kd = clean(kd);
        let mut ks = clean(ks);
        let total = kd + ks;
        for i in 0..3 {
            if total[i] > 1.0 {
                kd[i] /= total[i];
                ks[i] /= total[i];
            }
        }
        let exponent = if ns.is_finite() {
            ns.clamp(0.0, MAX_EXPONENT)
        } else {
            0.0
        };
        let (ld, ls) = (luminance(kd), luminance(ks));
        let specular_probability = if ld + ls > 0.0 { ls / (ld + ls) } else { 0.0 };
        Self {
            diffuse: kd,
            specular: ks,
            exponent,
            emission: clean(ke),
            specular_probability,
        }
    }

    /// Whether the material reflects nothing (paths end on it).
    pub fn is_black(&self) -> bool {
        self.diffuse == Vec3::ZERO && self.specular == Vec3::ZERO
    }

    /// Whether the material emits light.
    pub fn is_emissive(&self) -> bool {
        self.emission != Vec3::ZERO
    }

    fn mirror(wo: Vec3, n: Vec3) -> Vec3 {
        2.0 * n.dot(wo) * n - wo
    }

    /// The BSDF value for outgoing `wo` and incident `wi` (both unit, pointing
    /// away from the surface) around the unit shading normal `n`; zero when
    /// `wi` is below the shading horizon.
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3, n: Vec3) -> Vec3 {
        self.eval_pdf(wo, wi, n).0
    }

    /// [`Material::eval`] and [`Material::pdf`] together, with the glossy
    /// lobe's power computed once (the integrator asks for both at every
    /// environment sample, and [`Material::sample`] for its direction).
    #[inline]
    pub fn eval_pdf(&self, wo: Vec3, wi: Vec3, n: Vec3) -> (Vec3, f32) {
        let cos = n.dot(wi);
        if cos <= 0.0 {
            return (Vec3::ZERO, 0.0);
        }
        let ps = self.specular_probability;
        let mut f = self.diffuse * FRAC_1_PI;
        let mut pdf = (1.0 - ps) * cos * FRAC_1_PI;
        if ps > 0.0 {
            let c = Self::mirror(wo, n).dot(wi);
            if c > 0.0 {
                let lobe = c.powf(self.exponent);
                f += self.specular * ((self.exponent + 2.0) * (0.5 * FRAC_1_PI) * lobe);
                pdf += ps * (self.exponent + 1.0) * (0.5 * FRAC_1_PI) * lobe;
            }
        }
        (f, pdf)
    }

    /// The solid-angle density with which [`Material::sample`] returns `wi`.
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3, n: Vec3) -> f32 {
        self.eval_pdf(wo, wi, n).1
    }

    /// Samples an incident direction from the mixture of a cosine-weighted
    /// lobe (diffuse) and a cos^e lobe around the mirror direction (glossy),
    /// chosen by `u[0]`. `None` when the sample falls below the shading
    /// horizon or the material is black: the path ends there.
    #[inline]
    pub fn sample(&self, wo: Vec3, n: Vec3, u: [f32; 3]) -> Option<BsdfSample> {
        if self.is_black() {
            return None;
        }
        let phi = 2.0 * PI * u[2];
        let (sin_phi, cos_phi) = phi.sin_cos();
        let wi = if u[0] < self.specular_probability {
            let cos_t = u[1].powf(1.0 / (self.exponent + 1.0));
            let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
            let axis = Self::mirror(wo, n);
            Frame::from_normal(axis).to_world(Vec3::new(sin_t * cos_phi, sin_t * sin_phi, cos_t))
        } else {
            let r = u[1].sqrt();
            let z = (1.0 - u[1]).max(0.0).sqrt();
            Frame::from_normal(n).to_world(Vec3::new(r * cos_phi, r * sin_phi, z))
        };
        let (value, pdf) = self.eval_pdf(wo, wi, n);
        if pdf <= 0.0 || !pdf.is_finite() {
            return None;
        }
        Some(BsdfSample {
            direction: wi,
            value,
            pdf,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::rng::{sample_rng, uniform_f32};

    fn sphere_dir(u1: f32, u2: f32) -> Vec3 {
        let z = 1.0 - 2.0 * u1;
        let r = (1.0 - z * z).max(0.0).sqrt();
        let phi = 2.0 * PI * u2;
        Vec3::new(r * phi.cos(), r * phi.sin(), z)
    }

    /// `eval_pdf` is `eval` and `pdf`, bit for bit, for diffuse, glossy and
    /// mixed materials, above and below the surface and off the lobe.
    #[test]
    fn eval_pdf_is_eval_and_pdf() {
        let n = Vec3::new(0.2, 0.9, -0.1).normalize();
        let materials = [
            Material::DEFAULT_GREY,
            Material::new(Vec3::splat(0.3), Vec3::splat(0.4), 60.0, Vec3::ZERO),
            Material::new(Vec3::ZERO, Vec3::splat(0.9), 800.0, Vec3::ZERO),
        ];
        let mut count = 0;
        for m in materials {
            for i in 0..2000 {
                let a = i as f32 * 0.618_034;
                let dir = |t: f32| Vec3::new(t.sin(), (1.7 * t).cos(), (0.3 * t).sin()).normalize();
                let (wo, wi) = (dir(a), dir(a * 1.37 + 0.5));
                let (f, pdf) = m.eval_pdf(wo, wi, n);
                assert_eq!(
                    f.to_array().map(f32::to_bits),
                    m.eval(wo, wi, n).to_array().map(f32::to_bits)
                );
                assert_eq!(pdf.to_bits(), m.pdf(wo, wi, n).to_bits());
                count += usize::from(pdf > 0.0);
            }
        }
        assert!(count > 1000, "{count} directions above the surface");
    }

    #[test]
    fn frame_is_orthonormal() {
        for n in [
            Vec3::Z,
            -Vec3::Z,
            Vec3::X,
            Vec3::new(0.3, -0.4, 0.5).normalize(),
        ] {
            let f = Frame::from_normal(n);
            assert!((f.tangent.length() - 1.0).abs() < 1e-5);
            assert!((f.bitangent.length() - 1.0).abs() < 1e-5);
            assert!(f.tangent.dot(f.bitangent).abs() < 1e-5);
            assert!(f.tangent.dot(n).abs() < 1e-5);
            assert!((f.tangent.cross(f.bitangent) - n).length() < 1e-5);
        }
    }

    /// The sampling density must integrate to 1 over the sphere and the
    /// reflectance ∫ f cos must not exceed Kd + Ks (checked by uniform
    /// Monte Carlo over the sphere, independent of `sample`).
    #[test]
    fn pdf_integrates_to_one_and_energy_is_conserved() {
        let n = Vec3::new(0.2, 0.9, -0.1).normalize();
        let wo = Vec3::new(-0.5, 0.6, 0.3).normalize();
        let m = Material::new(Vec3::splat(0.3), Vec3::splat(0.6), 20.0, Vec3::ZERO);
        let mut rng = sample_rng(3, 0, 0);
        let count = 400_000;
        let (mut pdf_sum, mut refl_sum) = (0.0f64, 0.0f64);
        for _ in 0..count {
            let wi = sphere_dir(uniform_f32(&mut rng), uniform_f32(&mut rng));
            pdf_sum += f64::from(m.pdf(wo, wi, n));
            refl_sum += f64::from(m.eval(wo, wi, n).x * n.dot(wi).max(0.0));
        }
        let scale = 4.0 * std::f64::consts::PI / f64::from(count);
        let pdf_integral = pdf_sum * scale;
        let reflectance = refl_sum * scale;
        // Exponent 20 lobes are narrow; uniform MC has ~1% relative error here.
        assert!((pdf_integral - 1.0).abs() < 0.03, "∫pdf = {pdf_integral}");
        assert!(reflectance < 0.9 * 1.03, "reflectance {reflectance}");
        assert!(reflectance > 0.3, "reflectance {reflectance}");
    }

    /// The estimator f·cos/pdf with directions from `sample` must agree with
    /// the uniform-sphere estimate of the reflectance: this ties `sample` to
    /// `pdf`.
    #[test]
    fn importance_sampling_matches_uniform_estimate() {
        let n = Vec3::Y;
        let wo = Vec3::new(0.6, 0.8, 0.0);
        let m = Material::new(Vec3::splat(0.25), Vec3::splat(0.5), 8.0, Vec3::ZERO);
        let mut rng = sample_rng(5, 0, 0);
        let count = 200_000;
        let mut is_sum = 0.0f64;
        let mut uni_sum = 0.0f64;
        for _ in 0..count {
            let u = [
                uniform_f32(&mut rng),
                uniform_f32(&mut rng),
                uniform_f32(&mut rng),
            ];
            if let Some(s) = m.sample(wo, n, u) {
                assert!((s.direction.length() - 1.0).abs() < 1e-4);
                is_sum += f64::from(s.value.x * n.dot(s.direction) / s.pdf);
            }
            let wi = sphere_dir(uniform_f32(&mut rng), uniform_f32(&mut rng));
            uni_sum +=
                f64::from(m.eval(wo, wi, n).x * n.dot(wi).max(0.0)) * 4.0 * std::f64::consts::PI;
        }
        let a = is_sum / f64::from(count);
        let b = uni_sum / f64::from(count);
        assert!((a - b).abs() < 0.02 * b, "importance {a} vs uniform {b}");
    }

    #[test]
    fn energy_is_rescaled_and_bad_inputs_are_zeroed() {
        let m = Material::new(
            Vec3::splat(0.8),
            Vec3::splat(0.8),
            f32::NAN,
            Vec3::splat(-1.0),
        );
        assert!((m.diffuse.x + m.specular.x - 1.0).abs() < 1e-6);
        assert_eq!(m.exponent, 0.0);
        assert_eq!(m.emission, Vec3::ZERO);
        assert!(Material::diffuse(Vec3::ZERO).is_black());
    }
}
