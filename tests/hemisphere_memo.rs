//! The per-thread memo of hemisphere normalisers changes no answer: for every
//! sampler, a hemisphere's `pdf` right after a call in that hemisphere (the
//! memo's hit, as a renderer's MIS asks for it), after a call in another
//! hemisphere or by another sampler (a miss), and on a fresh thread (an
//! empty memo) are the same bits, and equal the pdf each sample came with.

use glam::Vec3;
use polyomino::probe::{Probe, ProbeOptions};
use polyomino::sampler::build::{SAMPLER_NAMES, build};
use polyomino::sampler::{EnvSample, EnvSampler, Hemisphere};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use std::path::Path;
use std::sync::Arc;

fn probe() -> Arc<Probe> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/probes/courtyard-512.hdr");
    Arc::new(Probe::load(path, ProbeOptions::default()).unwrap())
}

#[test]
fn pdfs_are_the_same_bits_whatever_the_memo_holds() {
    let probe = probe();
    let normals = [
        Vec3::new(0.3, 0.8, -0.2),
        Vec3::new(-0.7, -0.1, 0.5),
        Vec3::Y,
    ];
    let queries: Vec<Vec3> = (0..64)
        .map(|k| {
            let t = k as f32 * 0.61;
            Vec3::new(t.sin(), (1.7 * t).cos(), (0.9 * t).sin() + 0.1)
        })
        .collect();
    let samplers: Vec<(&str, Arc<dyn EnvSampler>)> = SAMPLER_NAMES
        .iter()
        .map(|&name| (name, Arc::from(build(name, probe.clone()).unwrap())))
        .collect();
    for (i, (name, sampler)) in samplers.iter().enumerate() {
        let other = &samplers[(i + 1) % samplers.len()].1;
        for &normal in &normals {
            let h = Hemisphere::new(normal).unwrap();
            let g = Hemisphere::new(-normal).unwrap();
            // An empty memo: a thread of its own.
            let cold: Vec<u32> = {
                let (sampler, queries) = (sampler.clone(), queries.clone());
                std::thread::spawn(move || {
                    queries
                        .iter()
                        .map(|&q| sampler.pdf(q, Some(h)).to_bits())
                        .collect()
                })
                .join()
                .unwrap()
            };
            assert!(
                cold.iter().any(|&b| f32::from_bits(b) > 0.0),
                "{name}: some query lies above {normal}"
            );
            let mut rng = Pcg64Mcg::seed_from_u64(7);
            let mut out: Vec<EnvSample> = Vec::new();
            for query in 0..queries.len() {
                // What the memo holds before each query: this hemisphere
                // (after a call in it), the opposite one, another sampler's.
                match query % 3 {
                    0 => sampler.sample(4, Some(h), &mut rng, &mut out).unwrap(),
                    1 => sampler.sample(4, Some(g), &mut rng, &mut out).unwrap(),
                    _ => other.sample(4, Some(h), &mut rng, &mut out).unwrap(),
                }
                let warm = sampler.pdf(queries[query], Some(h)).to_bits();
                assert_eq!(
                    warm,
                    cold[query],
                    "{name}: pdf of query {query} above {normal} after case {}",
                    query % 3
                );
                if query % 3 == 0 {
                    for s in &out {
                        assert_eq!(
                            s.pdf.to_bits(),
                            sampler.pdf(s.direction, Some(h)).to_bits(),
                            "{name}: a sample's pdf is pdf(direction) above {normal}"
                        );
                    }
                }
            }
        }
    }
}
