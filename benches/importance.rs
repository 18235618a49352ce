//! The importance-map build: a real 1024×512 probe (goal ≤ 50 ms) and a
//! synthetic 8192×4096 probe (goal ≤ 1 s), on the global rayon pool; the
//! 1024×512 build also on one thread, to show the single-core cost and the
//! scaling. Probes are made outside the timed loop.

use criterion::{Criterion, criterion_group, criterion_main};
use polyomino::importance::ImportanceMap;
use polyomino::probe::{Probe, ProbeOptions};
use std::hint::black_box;
use std::path::Path;

/// The allocator the `polyomino` binary runs with (huge pages for the
/// large tables), so that the figures are the tool's.
#[global_allocator]
static ALLOCATOR: polyomino::HugePages = polyomino::HugePages;

fn synthetic(width: usize, height: usize) -> Probe {
    // A smooth sky with a sun: every pixel non-zero, so no row is skipped.
    let mut px = Vec::with_capacity(width * height);
    for j in 0..height {
        for i in 0..width {
            let (u, v) = (i as f32 / width as f32, j as f32 / height as f32);
            let sun = if (u - 0.3).abs() < 0.002 && (v - 0.2).abs() < 0.004 {
                5e4
            } else {
                0.0
            };
            let l = 0.2 + (1.0 - v) * 2.0 + sun;
            px.push([l, l * 0.9, l * 0.8]);
        }
    }
    Probe::from_pixels(width, height, px, ProbeOptions::default()).unwrap()
}

fn importance(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/probes/courtyard.exr");
    let courtyard = Probe::load(path, ProbeOptions::default()).unwrap();
    let mut group = c.benchmark_group("importance_build");
    group.sample_size(20);
    group.bench_function("courtyard_1024x512", |b| {
        b.iter(|| black_box(ImportanceMap::build(black_box(&courtyard))))
    });
    let one_thread = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    group.bench_function("courtyard_1024x512_one_thread", |b| {
        b.iter(|| one_thread.install(|| black_box(ImportanceMap::build(black_box(&courtyard)))))
    });
    let big = synthetic(8192, 4096);
    group.sample_size(10);
    group.bench_function("synthetic_8192x4096", |b| {
        b.iter(|| black_box(ImportanceMap::build(black_box(&big))))
    });
    group.finish();
}

criterion_group!(benches, importance);
criterion_main!(benches);
