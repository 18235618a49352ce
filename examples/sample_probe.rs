//! Library use in a dozen lines: load a light probe, draw 16 blue-noise
//! directions over the hemisphere of a surface facing up, and evaluate the
//! sampler's pdf for MIS.
//!
//! `cargo run --release --example sample_probe [PROBE]`

use glam::Vec3;
use polyomino::probe::{Probe, ProbeOptions};
use polyomino::sampler::{Hemisphere, build::build};
use rand::SeedableRng;
use std::sync::Arc;

fn main() -> anyhow::Result<()> {
    let path = std::env::args().nth(1).unwrap_or_else(|| {
        concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/probes/courtyard.exr").into()
    });
    let probe = Arc::new(Probe::load(
        &path,
        ProbeOptions::new().rotation_degrees(0.0),
    )?);
    let sampler = build("polyomino", probe)?;
    // Optional: build the sampler's lookup tables now, on all threads. Do it
    // before a parallel loop shares the sampler; otherwise the first calls
    // build what they need, one at a time.
    sampler.prepare(true);

    let up = Hemisphere::new(Vec3::Y)?;
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(7);
    let mut samples = Vec::new();
    sampler.sample(16, Some(up), &mut rng, &mut samples)?;

    // Σ weight · L · cos estimates the irradiance ∫ L cos dω of an upward surface.
    let mut irradiance = 0.0;
    for s in &samples {
        let cos = s.direction.y;
        irradiance += s.weight * polyomino::probe::luminance(s.radiance) * cos;
        println!(
            "direction {:+.3} {:+.3} {:+.3}  pdf {:.4}/sr  weight {:.4}",
            s.direction.x, s.direction.y, s.direction.z, s.pdf, s.weight
        );
    }
    println!(
        "{} samples; irradiance estimate {irradiance:.4}",
        samples.len()
    );
    // The pdf answers for any direction, e.g. a BSDF-sampled one, for MIS.
    let d = Vec3::new(0.2, 0.9, 0.1).normalize();
    println!("pdf towards {d}: {:.4}/sr", sampler.pdf(d, Some(up)));
    Ok(())
}
