//! Importance-map tests: exact energy conservation on real and synthetic
//! probes, a hot pixel's energy landing in the cells it overlaps, pyramid
//! consistency, and determinism across thread counts.

use glam::Vec3;
use polyomino::importance::{ImportanceMap, cells};
use polyomino::probe::{Probe, ProbeOptions, uv_to_direction, world_to_healpix};
use std::path::Path;

fn shipped(name: &str) -> Probe {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes/probes")
        .join(name);
    Probe::load(path, ProbeOptions::default()).unwrap()
}

fn pixel_energy_total(p: &Probe) -> f64 {
    p.integral_luminance()
}

#[test]
fn energy_is_conserved_on_shipped_probes() {
    for name in ["courtyard.exr", "sunset.exr", "studio.exr"] {
        let p = shipped(name);
        let m = ImportanceMap::build(&p);
        assert_eq!(m.depth(), 8);
        let want = pixel_energy_total(&p);
        let finest: f64 = m.level(m.depth()).iter().sum();
        assert!(
            (finest - want).abs() <= 1e-9 * want,
            "{name}: {finest} vs {want}"
        );
        assert!((m.total() - want).abs() <= 1e-9 * want, "{name}");
        assert!(
            m.level(m.depth())
                .iter()
                .all(|e| e.is_finite() && *e >= 0.0)
        );
    }
}

/// A constant sky gives every finest cell its solid angle's share,
/// whatever the probe's aspect ratio. Very wide, short probes (a pixel row
/// many cells tall) had their latitude sub-rows capped at 64 per row, about
/// one cell height apart, so cells that no sub-row crossed got no energy:
/// a pdf of 0 under a radiance of 1, and the HEALPix samplers' estimate of
/// a constant sky 5–6 % low (found by a review in session 35).
#[test]
fn a_constant_sky_fills_every_cell_at_any_aspect_ratio() {
    for (w, h) in [(16384, 1), (16384, 2), (65536, 4), (1, 16384), (64, 32)] {
        let p = Probe::constant(w, h, Vec3::ONE).unwrap();
        let m = ImportanceMap::build(&p);
        let cell = cells::cell_solid_angle(m.depth());
        let (lo, hi) = m
            .level(m.depth())
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(lo, hi), &e| {
                (lo.min(e / cell), hi.max(e / cell))
            });
        eprintln!(
            "{w}×{h}: depth {}, cell energy / solid angle in [{lo:.12}, {hi:.12}]",
            m.depth()
        );
        // Exact overlaps on any shape (the latitude midpoint rule used
        // until session 36 was within 1.2 %).
        assert!(lo > 1.0 - 1e-9 && hi < 1.0 + 1e-9, "{w}×{h}: [{lo}, {hi}]");
        let want = 4.0 * std::f64::consts::PI;
        assert!(
            (m.total() - want).abs() <= 1e-9 * want,
            "{w}×{h}: {}",
            m.total()
        );
        // The probe's own integral agrees to rounding on every shape.
        let integral = p.integral_luminance();
        assert!(
            (m.total() - integral).abs() <= 1e-12 * integral,
            "{w}×{h}: map {} against the probe's integral {integral}",
            m.total()
        );
    }
}

#[test]
fn rotated_probe_conserves_energy() {
    let p = Probe::load(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/probes/sunset.exr"),
        ProbeOptions::new().rotation_degrees(33.0).scale(0.5),
    )
    .unwrap();
    let m = ImportanceMap::build(&p);
    let want = pixel_energy_total(&p);
    assert!((m.total() - want).abs() <= 1e-9 * want);
}

#[test]
fn pyramid_parent_is_the_sum_of_its_children() {
    let p = shipped("studio.exr");
    let m = ImportanceMap::build(&p);
    for d in 0..m.depth() {
        for (i, &e) in m.level(d).iter().enumerate() {
            let c: f64 = (0..4).map(|k| m.energy(d + 1, 4 * i as u64 + k)).sum();
            assert!(
                (e - c).abs() <= 1e-12 * e.abs().max(1e-300),
                "depth {d} cell {i}"
            );
        }
    }
    assert_eq!(m.energy(0, 12), 0.0);
    assert_eq!(m.energy(m.depth() + 1, 0), 0.0);
}

#[test]
fn hot_pixel_energy_lands_in_the_cells_it_overlaps() {
    let (w, h) = (256usize, 128usize);
    let base = vec![[1.0f32; 3]; w * h];
    let (hi, hj) = (77usize, 40usize);
    let mut hot = base.clone();
    hot[hj * w + hi] = [1e5; 3];
    let p0 = Probe::from_pixels(w, h, base, ProbeOptions::default()).unwrap();
    let p1 = Probe::from_pixels(w, h, hot, ProbeOptions::default()).unwrap();
    let depth = 6; // the default would be 6 for 256×128
    let (m0, m1) = (
        ImportanceMap::build_at_depth(&p0, depth),
        ImportanceMap::build_at_depth(&p1, depth),
    );
    let excess_want = (1e5 - 1.0) * p1.pixel_solid_angle(hj);
    // The pixel's bounding cap: centre direction and the largest angle to its corners.
    let centre = uv_to_direction((hi as f32 + 0.5) / w as f32, (hj as f32 + 0.5) / h as f32);
    let corners = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)]
        .map(|(a, b)| uv_to_direction((hi as f32 + a) / w as f32, (hj as f32 + b) / h as f32));
    let pixel_radius = corners
        .iter()
        .map(|c| c.angle_between(centre))
        .fold(0.0f32, f32::max) as f64;
    let reach = pixel_radius + cells::cell_radius_bound(depth) + 1e-6;
    let c = world_to_healpix(centre);
    let mut excess_total = 0.0;
    let mut touched = 0;
    for (i, (&a, &b)) in m0.level(depth).iter().zip(m1.level(depth)).enumerate() {
        let excess = b - a;
        if excess.abs() > 1e-9 * excess_want {
            touched += 1;
            let cc = cells::cell_center(depth, i as u64);
            assert!(
                cc.angle_between(c) <= reach,
                "cell {i} got {excess} far from the pixel"
            );
        }
        excess_total += excess;
    }
    assert!(touched >= 1);
    assert!(
        (excess_total - excess_want).abs() <= 1e-9 * excess_want,
        "{excess_total} vs {excess_want}"
    );
    // And the cell containing the pixel centre got a share.
    let hot_cell = m1.cell_of(centre).expect("a direction");
    assert!(m1.energy(depth, hot_cell) - m0.energy(depth, hot_cell) > 0.0);
}

#[test]
fn density_is_mean_luminance_of_the_finest_cell() {
    let p = Probe::constant(512, 256, Vec3::new(2.0, 2.0, 2.0)).unwrap();
    let m = ImportanceMap::build(&p);
    for d in [Vec3::Y, Vec3::X, Vec3::new(0.3, -0.8, 0.2).normalize()] {
        assert!((m.density(d) - 2.0).abs() < 0.1, "{}", m.density(d));
    }
    // Every finest cell of a constant probe has the constant as its mean, to
    // rounding, at depths 7, 8 and 9 (until session 36 the latitude midpoint
    // rule, 6 sub-rows per cell height, was within 1.2 %).
    for (w, h) in [(512usize, 256usize), (1024, 512), (2048, 1024)] {
        let p = Probe::constant(w, h, Vec3::new(2.0, 2.0, 2.0)).unwrap();
        let m = ImportanceMap::build(&p);
        let omega = cells::cell_solid_angle(m.depth());
        let worst = m
            .level(m.depth())
            .iter()
            .map(|e| (e / omega / 2.0 - 1.0).abs())
            .fold(0.0f64, f64::max);
        eprintln!(
            "{w}x{h}, depth {}: worst relative deviation {worst}",
            m.depth()
        );
        assert!(worst < 1e-9, "{w}x{h}: worst relative deviation {worst}");
    }
}

#[test]
fn build_is_deterministic_across_thread_counts() {
    let p = shipped("sunset.exr");
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let a = one.install(|| ImportanceMap::build(&p));
    let b = two.install(|| ImportanceMap::build(&p));
    for d in 0..=a.depth() {
        assert!(
            a.level(d)
                .iter()
                .zip(b.level(d))
                .all(|(x, y)| x.to_bits() == y.to_bits())
        );
    }
}

#[test]
fn fast_cell_arithmetic_agrees_with_the_healpix_crate() {
    // The importance module's hot-loop hashing must index the same cells as
    // the workspace's healpix crate, which the polyomino sampler uses.
    let mut state = 0x9E37_79B9u64;
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for depth in [0u8, 4, 8, 10] {
        for _ in 0..20_000 {
            let z = 2.0 * next() - 1.0;
            let phi = std::f64::consts::TAU * next();
            let s = (1.0 - z * z).sqrt();
            let v = glam::DVec3::new(s * phi.cos(), s * phi.sin(), z);
            assert_eq!(
                cells::hash_vec(depth, v),
                healpix::hash(depth, v).unwrap(),
                "depth {depth} {v}"
            );
        }
        for i in (0..cells::n_cells(depth)).step_by(997) {
            let ours = cells::cell_center(depth, i);
            let theirs = healpix::center(depth, i).unwrap();
            let a = (ours - theirs).length();
            assert!(
                a < 1e-12,
                "depth {depth} cell {i}: |Δ| = {a}, ours {ours} theirs {theirs}"
            );
        }
        assert_eq!(cells::n_cells(depth), healpix::n_cells(depth));
        let rel = cells::cell_solid_angle(depth) / healpix::cell_solid_angle(depth) - 1.0;
        assert!(rel.abs() < 1e-14);
    }
}
