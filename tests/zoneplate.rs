//! The zone-plate anti-aliasing test (`polyomino::analysis::zoneplate` and
//! `polyomino zoneplate`) at small sizes: the reference filter reproduces a
//! constant, more samples mean less error, jitter beats independent samples,
//! and the command prints all four samplers and writes the pictures.

use polyomino::analysis::sources::{PointSetSource, StratifiedJitter, WhiteNoise};
use polyomino::analysis::zoneplate::{self, GaussianFilter, ZonePlate};
use std::process::Command;

const SIZE: usize = 128;

#[test]
fn reference_of_a_constant_is_that_constant() {
    let image = zoneplate::reference(SIZE, &GaussianFilter::paper(), 8, |_, _| -0.375).unwrap();
    assert_eq!(image.data.len(), SIZE * SIZE);
    let worst = image
        .data
        .iter()
        .map(|v| (v + 0.375).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-12, "worst deviation {worst}");
}

#[test]
fn reference_converges_with_supersampling() {
    // The zone plate peaks at √2 cycles/px: 8 and 16 sub-samples per side
    // both resolve it, so they must agree far better than the sampler errors.
    let plate = ZonePlate::new(SIZE).unwrap();
    let f = |u: f64, v: f64| plate.value(u, v);
    let coarse = zoneplate::reference(SIZE, &GaussianFilter::paper(), 8, f).unwrap();
    let fine = zoneplate::reference(SIZE, &GaussianFilter::paper(), 16, f).unwrap();
    let db = zoneplate::rms_error_db(&coarse, &fine).unwrap();
    assert!(db < -40.0, "8 vs 16 sub-samples differ by {db:.2} dB");
}

fn mean_db(source: &dyn PointSetSource, n: usize, seeds: usize) -> f64 {
    let reference = zoneplate::zone_plate_reference(SIZE, &GaussianFilter::paper(), 16).unwrap();
    let filter = GaussianFilter::paper();
    let plate = ZonePlate::new(SIZE).unwrap();
    let s = SIZE as f64;
    let mut total = 0.0;
    for seed in 0..seeds as u64 {
        let points: Vec<[f64; 2]> = source
            .generate(n, seed + 11)
            .unwrap()
            .into_iter()
            .map(|p| [p[0] * s, p[1] * s])
            .collect();
        let image =
            zoneplate::reconstruct(SIZE, &filter, &points, |u, v| plate.value(u, v)).unwrap();
        total += zoneplate::rms_error_db(&image, &reference).unwrap();
    }
    total / seeds as f64
}

#[test]
fn dense_sampling_is_much_better_than_one_sample_per_pixel() {
    let one = mean_db(&StratifiedJitter, SIZE * SIZE, 2);
    let sixteen = mean_db(&StratifiedJitter, 16 * SIZE * SIZE, 2);
    // Aliasing noise power falls about as 1/N: 16× the samples ≈ −12 dB.
    assert!(
        sixteen < one - 8.0,
        "16 spp {sixteen:.2} dB vs 1 spp {one:.2} dB"
    );
}

#[test]
fn jitter_beats_independent_samples() {
    let jitter = mean_db(&StratifiedJitter, SIZE * SIZE, 3);
    let independent = mean_db(&WhiteNoise, SIZE * SIZE, 3);
    assert!(
        jitter < independent - 0.3,
        "jitter {jitter:.2} dB vs independent {independent:.2} dB"
    );
}

#[test]
fn command_prints_every_sampler_and_writes_the_pictures() {
    let dir = tempfile::tempdir().unwrap();
    let output = Command::new(env!("CARGO_BIN_EXE_polyomino"))
        .args(["zoneplate", "--size", "64", "--seeds", "2", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    for name in ["jitter", "independent", "sobol", "polyomino"] {
        let row = stdout
            .lines()
            .find(|l| l.split_whitespace().next() == Some(name))
            .unwrap_or_else(|| panic!("no row for {name} in\n{stdout}"));
        let db: f64 = row.split_whitespace().nth(1).unwrap().parse().unwrap();
        assert!(db.is_finite() && db < 0.0, "{row}");
        let png = image::open(dir.path().join(format!("zoneplate-{name}.png"))).unwrap();
        assert_eq!((png.width(), png.height()), (64, 64));
    }
    let reference = image::open(dir.path().join("zoneplate-reference.png")).unwrap();
    assert_eq!(reference.width(), 64);
}

#[test]
fn command_refuses_a_zero_size() {
    let dir = tempfile::tempdir().unwrap();
    let output = Command::new(env!("CARGO_BIN_EXE_polyomino"))
        .args(["zoneplate", "--size", "0", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2), "a usage error");
    assert!(String::from_utf8_lossy(&output.stderr).contains("--size"));
}

/// The largest size at the default supersampling would hold 2^32 reference
/// values (34 GB, an abort): refused before any work or output, naming both
/// flags; at supersampling 1 the same size is within the bound.
#[test]
fn command_refuses_a_reference_past_its_memory_bound() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("zp");
    let output = Command::new(env!("CARGO_BIN_EXE_polyomino"))
        .args(["zoneplate", "--size", "16384", "--seeds", "1", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("--size 16384") && stderr.contains("--supersampling 16"),
        "{stderr}"
    );
    assert!(!out.exists());
    let err = polyomino::analysis::zoneplate::reference(
        16384,
        &polyomino::analysis::zoneplate::GaussianFilter::paper(),
        2,
        |_, _| 0.0,
    )
    .unwrap_err();
    assert!(err.to_string().contains("2^28"), "{err}");
    // At supersampling 1 the largest size is exactly at the bound.
    assert_eq!(
        16384 * 16384,
        polyomino::analysis::zoneplate::MAX_REFERENCE_VALUES
    );
}
