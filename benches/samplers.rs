//! Sampler throughput: every sampler in `SAMPLERS` at n = 16 and n = 65536
//! per call, on the whole sphere and restricted to a hemisphere. Adding a
//! sampler is one more name in `SAMPLERS` (built through `sampler::build::build`).
//! Criterion reports time per call; the throughput line gives samples/s.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::Vec3;
use polyomino::probe::{Probe, ProbeOptions};
use polyomino::sampler::{EnvSample, Hemisphere, build::build};
use rand::SeedableRng;
use std::hint::black_box;
use std::path::Path;
use std::sync::Arc;

const SAMPLERS: &[&str] = &[
    "polyomino",
    "polyomino-density",
    "independent",
    "jitter",
    "sobol",
];

fn samplers(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/probes/courtyard.exr");
    let probe = Arc::new(Probe::load(path, ProbeOptions::default()).unwrap());
    let hemisphere = Hemisphere::new(Vec3::new(0.3, 1.0, -0.2)).unwrap();
    for &name in SAMPLERS {
        let sampler = build(name, probe.clone()).unwrap();
        let mut group = c.benchmark_group(format!("sample/{name}"));
        for n in [16usize, 65536] {
            group.throughput(Throughput::Elements(n as u64));
            if n > 1000 {
                group.sample_size(20);
            }
            for (label, h) in [("sphere", None), ("hemisphere", Some(hemisphere))] {
                let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
                let mut out: Vec<EnvSample> = Vec::with_capacity(n);
                group.bench_function(format!("{label}/n{n}"), |b| {
                    b.iter(|| {
                        sampler.sample(n, h, &mut rng, &mut out).unwrap();
                        black_box(out.len())
                    })
                });
            }
        }
        group.finish();
    }
}

criterion_group!(benches, samplers);
criterion_main!(benches);
