//! Sampler throughput: every sampler in `SAMPLERS` at n = 16 and n = 65536
//! per call, on the whole sphere and restricted to a hemisphere, and at
//! n = 4 in the hemispheres of 1024 different normals in turn (the
//! renderer's per-shading-point workload). Adding a
//! sampler is one more name in `SAMPLERS` (built through `sampler::build::build`).
//! Criterion reports time per call; the throughput line gives samples/s.
//!
//! Every row runs on one thread, as the goals count: the polyomino
//! sampler splits calls of 4096 samples or more by face across rayon's
//! threads, so those rows run in a one-thread pool. The
//! `{sphere,hemisphere}-2threads/n65536` rows are the same polyomino calls
//! in a pool of two.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::Vec3;
use polyomino::probe::{Probe, ProbeOptions};
use polyomino::sampler::{EnvSample, Hemisphere, build::build};
use rand::SeedableRng;
use std::hint::black_box;
use std::path::Path;
use std::sync::Arc;

/// The allocator the `polyomino` binary runs with (huge pages for the
/// large tables), so that the figures are the tool's.
#[global_allocator]
static ALLOCATOR: polyomino::HugePages = polyomino::HugePages;

const SAMPLERS: &[&str] = &[
    "polyomino",
    "polyomino-density",
    "independent",
    "jitter",
    "sobol",
];

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a rayon pool")
}

fn samplers(c: &mut Criterion) {
    let (one_thread, two_threads) = (pool(1), pool(2));
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/probes/courtyard.exr");
    let probe = Arc::new(Probe::load(path, ProbeOptions::default()).unwrap());
    // The hemisphere rows alternate between two normals one ulp apart, so
    // that no call finds its normaliser in the samplers' per-thread memo (a
    // repeated normal would: the alias table's n = 16 call then took 6 µs
    // instead of 290). Each call works it out, as a renderer's calls do;
    // the two normals cost the same.
    let hemispheres = {
        let a = Hemisphere::new(Vec3::new(0.3, 1.0, -0.2)).unwrap();
        let b = Hemisphere::new(Vec3::new(0.3f32.next_up(), 1.0, -0.2)).unwrap();
        assert_ne!(a.normal(), b.normal(), "the two normals differ");
        [a, b]
    };
    for &name in SAMPLERS {
        let sampler = build(name, probe.clone()).unwrap();
        let mut group = c.benchmark_group(format!("sample/{name}"));
        for n in [16usize, 65536] {
            group.throughput(Throughput::Elements(n as u64));
            if n > 1000 {
                group.sample_size(20);
            }
            let mut rows = vec![
                ("sphere", None, &one_thread),
                ("hemisphere", Some(hemispheres), &one_thread),
            ];
            if n > 1000 && name.starts_with("polyomino") {
                rows.push(("sphere-2threads", None, &two_threads));
                rows.push(("hemisphere-2threads", Some(hemispheres), &two_threads));
            }
            for (label, pair, pool) in rows {
                let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
                let mut out: Vec<EnvSample> = Vec::with_capacity(n);
                let mut call = 0usize;
                group.bench_function(format!("{label}/n{n}"), |b| {
                    b.iter(|| {
                        call += 1;
                        let h = pair.map(|pair: [Hemisphere; 2]| pair[call % 2]);
                        // (Handing a call of n = 16 to the pool would cost
                        // about as much as the call; those never split.)
                        if n > 1000 {
                            pool.install(|| sampler.sample(n, h, &mut rng, &mut out))
                        } else {
                            sampler.sample(n, h, &mut rng, &mut out)
                        }
                        .unwrap();
                        black_box(out.len())
                    })
                });
            }
        }
        // The renderer's workload: 4 directions per shading point, each call
        // with the next of 1024 different normals.
        let normals: Vec<Hemisphere> = (0..1024)
            .map(|i| {
                let t = i as f32 * 0.37;
                Hemisphere::new(Vec3::new(t.sin(), 0.5 + (t * 1.3).cos(), (t * 0.7).sin())).unwrap()
            })
            .collect();
        let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
        let mut out: Vec<EnvSample> = Vec::with_capacity(8);
        let mut k = 0usize;
        group.throughput(Throughput::Elements(4));
        group.bench_function("shading-points/n4", |b| {
            b.iter(|| {
                k = (k + 1) % normals.len();
                sampler
                    .sample(4, Some(normals[k]), &mut rng, &mut out)
                    .unwrap();
                black_box(out.len())
            })
        });
        group.finish();
    }
}

criterion_group!(benches, samplers);
criterion_main!(benches);
