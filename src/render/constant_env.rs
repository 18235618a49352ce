//! A constant (uniform-radiance) environment with its own exact samplers:
//! uniform over the sphere or hemisphere, or cosine-weighted over the
//! hemisphere. It is the environment of white-furnace tests and of scenes
//! that declare `[environment] constant = [r, g, b]`.

use crate::render::material::Frame;
use crate::render::rng::uniform_f32;
use crate::sampler::{EnvSample, EnvSampler, Hemisphere, SampleError};
use glam::Vec3;
use std::f32::consts::{FRAC_1_PI, PI};

/// How a [`ConstantEnvironment`] distributes its directions when restricted
/// to a hemisphere (unrestricted calls are always uniform over the sphere).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConstantSampling {
    /// Uniform over the hemisphere, density 1/(2π).
    Uniform,
    /// Cosine-weighted around the normal, density cos θ/π.
    Cosine,
}

/// The largest count one call accepts; bounds the allocation a caller can ask for.
pub const MAX_CONSTANT_SAMPLES: usize = 1 << 20;

/// An environment of the same radiance in every direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConstantEnvironment {
    radiance: Vec3,
    sampling: ConstantSampling,
}

impl ConstantEnvironment {
    /// An environment of radiance `radiance` sampled by `sampling`. A
    /// negative, NaN or infinite channel is 0, as a probe's bad pixels are.
    pub fn new(radiance: Vec3, sampling: ConstantSampling) -> Self {
        let valid = radiance.cmpge(Vec3::ZERO) & radiance.is_finite_mask();
        Self {
            radiance: Vec3::select(valid, radiance, Vec3::ZERO),
            sampling,
        }
    }

    /// The radiance in every direction.
    pub fn radiance(&self) -> Vec3 {
        self.radiance
    }
}

impl EnvSampler for ConstantEnvironment {
    fn name(&self) -> &'static str {
        match self.sampling {
            ConstantSampling::Uniform => "uniform",
            ConstantSampling::Cosine => "cosine",
        }
    }

    fn sample(
        &self,
        n: usize,
        hemisphere: Option<Hemisphere>,
        rng: &mut dyn rand::Rng,
        out: &mut Vec<EnvSample>,
    ) -> Result<(), SampleError> {
        out.clear();
        if n > MAX_CONSTANT_SAMPLES {
            return Err(SampleError::TooManySamples {
                requested: n,
                max: MAX_CONSTANT_SAMPLES,
            });
        }
        out.reserve(n);
        let frame = hemisphere.map(|h| Frame::from_normal(h.normal()));
        for _ in 0..n {
            let (u1, u2) = (uniform_f32(rng), uniform_f32(rng));
            let phi = 2.0 * PI * u2;
            let (sin_phi, cos_phi) = phi.sin_cos();
            let (direction, pdf) = match (frame, self.sampling) {
                (None, _) => {
                    let z = 1.0 - 2.0 * u1;
                    let r = (1.0 - z * z).max(0.0).sqrt();
                    (Vec3::new(r * cos_phi, r * sin_phi, z), 0.25 * FRAC_1_PI)
                }
                (Some(f), ConstantSampling::Uniform) => {
                    // z in (0, 1]: 1 - u1 never reaches 0, so the direction is
                    // strictly above the horizon.
                    let z = 1.0 - u1;
                    let r = (1.0 - z * z).max(0.0).sqrt();
                    (
                        f.to_world(Vec3::new(r * cos_phi, r * sin_phi, z)),
                        0.5 * FRAC_1_PI,
                    )
                }
                (Some(f), ConstantSampling::Cosine) => {
                    let r = u1.sqrt();
                    let z = (1.0 - u1).sqrt();
                    (
                        f.to_world(Vec3::new(r * cos_phi, r * sin_phi, z)),
                        z * FRAC_1_PI,
                    )
                }
            };
            if pdf <= 0.0 {
                continue;
            }
            out.push(EnvSample {
                direction,
                pdf,
                weight: 1.0 / (n as f32 * pdf),
                radiance: self.radiance,
            });
        }
        Ok(())
    }

    fn pdf(&self, direction: Vec3, hemisphere: Option<Hemisphere>) -> f32 {
        // The trait's contract: no density for what is not a direction, and
        // the direction of any length is that of its normalisation.
        if !crate::sampler::is_direction(direction) {
            return 0.0;
        }
        match hemisphere {
            None => 0.25 * FRAC_1_PI,
            Some(h) => {
                if !h.contains(direction) {
                    return 0.0;
                }
                // Scaled by its largest component first, so that a finite
                // direction's squared length neither under- nor overflows.
                let unit = (direction / direction.abs().max_element()).normalize();
                let cos = h.normal().dot(unit);
                if cos <= 0.0 {
                    0.0
                } else {
                    match self.sampling {
                        ConstantSampling::Uniform => 0.5 * FRAC_1_PI,
                        ConstantSampling::Cosine => cos * FRAC_1_PI,
                    }
                }
            }
        }
    }

    fn eval(&self, direction: Vec3) -> Vec3 {
        if crate::sampler::is_direction(direction) {
            self.radiance
        } else {
            Vec3::ZERO
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::rng::sample_rng;

    /// Bad channels are 0, as a probe's bad pixels are: no NaN, negative or
    /// infinite radiance reaches a sample or `eval`.
    #[test]
    fn bad_radiance_channels_are_zero() {
        let env = ConstantEnvironment::new(
            Vec3::new(f32::NAN, -1.0, f32::INFINITY),
            ConstantSampling::Cosine,
        );
        assert_eq!(env.radiance(), Vec3::ZERO);
        let env = ConstantEnvironment::new(
            Vec3::new(0.5, f32::NEG_INFINITY, 2.0),
            ConstantSampling::Uniform,
        );
        assert_eq!(env.eval(Vec3::Y), Vec3::new(0.5, 0.0, 2.0));
        let mut out = Vec::new();
        env.sample(16, None, &mut sample_rng(1, 2, 3), &mut out)
            .unwrap();
        assert!(out.iter().all(|s| s.radiance == Vec3::new(0.5, 0.0, 2.0)));
    }

    #[test]
    fn samples_stay_in_the_hemisphere_and_weights_integrate_cosine() {
        let h = Hemisphere::new(Vec3::new(0.3, 1.0, -0.2)).unwrap();
        for sampling in [ConstantSampling::Uniform, ConstantSampling::Cosine] {
            let env = ConstantEnvironment::new(Vec3::ONE, sampling);
            let mut rng = sample_rng(1, 2, 3);
            let mut out = Vec::new();
            let n = 50_000;
            env.sample(n, Some(h), &mut rng, &mut out).unwrap();
            assert_eq!(out.len(), n);
            let mut cos_integral = 0.0f64;
            for s in &out {
                assert!(h.contains(s.direction));
                assert!((s.pdf - env.pdf(s.direction, Some(h))).abs() < 1e-5);
                cos_integral += f64::from(s.weight * h.normal().dot(s.direction));
            }
            // ∫ cos over the hemisphere is π.
            assert!(
                (cos_integral - std::f64::consts::PI).abs() < 0.02,
                "{sampling:?}: {cos_integral}"
            );
            assert_eq!(env.pdf(-h.normal(), Some(h)), 0.0);
        }
    }

    #[test]
    fn refuses_huge_counts() {
        let env = ConstantEnvironment::new(Vec3::ONE, ConstantSampling::Uniform);
        let mut rng = sample_rng(0, 0, 0);
        let mut out = Vec::new();
        assert!(env.sample(usize::MAX, None, &mut rng, &mut out).is_err());
    }
}
