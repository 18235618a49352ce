//! Tests of the importance build's splat (one task per base face, cumulative
//! row integrals): tight energy conservation with a sun in the row, a hot
//! pixel inside one cell landing wholly in that cell, agreement with a
//! brute-force area average over each cell, each cell's exact share of a
//! lone lit pixel, and bit-identical maps for any thread count on a rotated
//! probe.

use polyomino::importance::{ImportanceMap, cells, face_xy_to_world};
use polyomino::probe::{Probe, ProbeOptions, uv_to_direction};
use std::path::Path;

fn shipped(name: &str, options: ProbeOptions) -> Probe {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes/probes")
        .join(name);
    Probe::load(path, options).unwrap()
}

/// A sky gradient with a 1e5× sun a few pixels wide and a dark band, so that
/// rows mix huge and tiny values and some rows are entirely zero.
fn sky_with_sun(w: usize, h: usize) -> Probe {
    let mut px = Vec::with_capacity(w * h);
    for j in 0..h {
        for i in 0..w {
            let (u, v) = ((i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / h as f32);
            let mut l = if v > 0.8 { 0.0 } else { 0.1 + (1.0 - v) };
            if (u - 0.61).abs() < 0.004 && (v - 0.3).abs() < 0.008 {
                l = 1e5;
            }
            px.push([l, l, l]);
        }
    }
    Probe::from_pixels(w, h, px, ProbeOptions::default()).unwrap()
}

#[test]
fn energy_is_conserved_to_1e_12() {
    let mut probes = vec![
        ("sky", sky_with_sun(512, 256)),
        (
            "courtyard",
            shipped("courtyard.exr", ProbeOptions::default()),
        ),
        (
            "studio rotated",
            shipped("studio.exr", ProbeOptions::new().rotation_degrees(-123.4)),
        ),
    ];
    probes.push((
        "sunset rotated",
        shipped("sunset.exr", ProbeOptions::new().rotation_degrees(90.0)),
    ));
    for (name, p) in &probes {
        let want = p.integral_luminance();
        for depth in [2u8, 6, ImportanceMap::build(p).depth()] {
            let m = ImportanceMap::build_at_depth(p, depth);
            let got: f64 = m.level(depth).iter().sum();
            let rel = (got / want - 1.0).abs();
            assert!(rel <= 1e-12, "{name} depth {depth}: relative error {rel:e}");
            assert!(m.level(depth).iter().all(|e| e.is_finite() && *e >= 0.0));
        }
    }
}

#[test]
fn a_hot_pixel_inside_one_cell_lands_in_that_cell() {
    let (w, h) = (512usize, 256usize);
    let depth = 3u8;
    let base = vec![[1.0f32; 3]; w * h];
    let p0 = Probe::from_pixels(w, h, base.clone(), ProbeOptions::default()).unwrap();
    let m0 = ImportanceMap::build_at_depth(&p0, depth);
    let mut checked = 0;
    // Pixels in the north cap, the equatorial belt and the south cap.
    for (hi, hj) in [
        (37usize, 20usize),
        (300, 128),
        (123, 90),
        (450, 240),
        (5, 200),
    ] {
        let corners = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0), (0.5, 0.5)]
            .map(|(a, b)| uv_to_direction((hi as f32 + a) / w as f32, (hj as f32 + b) / h as f32));
        let cell = m0.cell_of(corners[4]).expect("a direction");
        if corners.iter().any(|&c| m0.cell_of(c) != Some(cell)) {
            continue; // straddles a cell edge: not this test's case
        }
        checked += 1;
        let mut hot = base.clone();
        hot[hj * w + hi] = [1e5; 3];
        let p1 = Probe::from_pixels(w, h, hot, ProbeOptions::default()).unwrap();
        let m1 = ImportanceMap::build_at_depth(&p1, depth);
        let want = (1e5 - 1.0) * p1.pixel_solid_angle(hj);
        let got = m1.energy(depth, cell) - m0.energy(depth, cell);
        assert!(
            (got / want - 1.0).abs() < 1e-9,
            "pixel ({hi}, {hj}): cell {cell} got {got}, want {want}"
        );
        let elsewhere: f64 = m0
            .level(depth)
            .iter()
            .zip(m1.level(depth))
            .enumerate()
            .filter(|(i, _)| *i as u64 != cell)
            .map(|(_, (a, b))| (b - a).abs())
            .sum();
        assert!(
            elsewhere <= 1e-9 * want,
            "pixel ({hi}, {hj}): {elsewhere:e} elsewhere"
        );
    }
    assert!(checked >= 3, "only {checked} pixels lay inside one cell");
}

#[test]
fn cells_hold_the_area_average_of_the_probe() {
    // A lat-long checkerboard of 64×64-texel blocks: any misplaced piece
    // (wrong face, mirrored cell, shifted longitude) moves energy between
    // dark and bright blocks. Each cell's mean is compared with a 64×64 grid
    // average over the cell's equal-area face coordinates. (Until session
    // 36 the latitude midpoint rule changed a cell's effective area by up to
    // 1.2 %, and the test divided by the constant probe's map to remove
    // that; the overlaps are exact now, so the cell's solid angle is used.)
    let (w, h) = (1024usize, 512usize);
    let mut px = Vec::with_capacity(w * h);
    for j in 0..h {
        for i in 0..w {
            let l = if (i / 64 + j / 64) % 2 == 0 { 4.0 } else { 0.5 };
            px.push([l, l, l]);
        }
    }
    for rotation in [0.0, 47.0] {
        let p = Probe::from_pixels(
            w,
            h,
            px.clone(),
            ProbeOptions::new().rotation_degrees(rotation),
        )
        .unwrap();
        let depth = 2u8;
        let m = ImportanceMap::build_at_depth(&p, depth);
        let area = cells::cell_solid_angle(depth);
        let nside = (1u64 << depth) as f64;
        let grid = 64;
        let mut worst: f64 = 0.0;
        for index in 0..cells::n_cells(depth) {
            let (face, ix, iy) = cells::unnest(depth, index);
            let mut sum = 0.0;
            for a in 0..grid {
                for b in 0..grid {
                    let x = (ix as f64 + (a as f64 + 0.5) / grid as f64) / nside;
                    let y = (iy as f64 + (b as f64 + 0.5) / grid as f64) / nside;
                    sum += p.eval_luminance(face_xy_to_world(face, x, y)) as f64;
                }
            }
            let brute = sum / (grid * grid) as f64;
            let ours = m.energy(depth, index) / area;
            worst = worst.max((ours - brute).abs() / brute);
        }
        eprintln!("rotation {rotation}: worst relative deviation from the area average {worst:.4}");
        // The grid errs by up to ~1/64 of a cell near block edges.
        assert!(worst < 0.02, "rotation {rotation}: worst {worst}");
    }
}

#[test]
fn rotated_build_is_identical_for_any_thread_count() {
    let p = shipped("studio.exr", ProbeOptions::new().rotation_degrees(211.0));
    let maps: Vec<ImportanceMap> = [1usize, 2, 3]
        .iter()
        .map(|&n| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap()
                .install(|| ImportanceMap::build(&p))
        })
        .collect();
    for m in &maps[1..] {
        for d in 0..=maps[0].depth() {
            assert!(
                maps[0]
                    .level(d)
                    .iter()
                    .zip(m.level(d))
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "depth {d}"
            );
        }
    }
}

/// The overlap of one lat-long pixel with every HEALPix cell, by brute
/// force: a `g`×`g` grid of points equally spaced in the pixel's equal-area
/// coordinates (`u`, `cos θ`), each standing for `1/g²` of its solid angle,
/// hashed to its cell. A cell edge through the pixel misplaces at most about
/// one grid row of points, so each cell's share errs by `~1/g`.
fn brute_overlaps(p: &Probe, map: &ImportanceMap, i: usize, j: usize, g: usize) -> Vec<(u64, f64)> {
    let (w, h) = (p.width() as f64, p.height() as f64);
    let (z_top, z_bottom) = (
        (std::f64::consts::PI * j as f64 / h).cos(),
        (std::f64::consts::PI * (j + 1) as f64 / h).cos(),
    );
    let mut counts = std::collections::HashMap::new();
    for b in 0..g {
        let z = z_top - (b as f64 + 0.5) / g as f64 * (z_top - z_bottom);
        let v = z.clamp(-1.0, 1.0).acos() / std::f64::consts::PI;
        for a in 0..g {
            let u = (i as f64 + (a as f64 + 0.5) / g as f64) / w;
            let cell = map
                .cell_of(p.uv_to_direction(u as f32, v as f32))
                .expect("a direction");
            *counts.entry(cell).or_insert(0u64) += 1;
        }
    }
    let mut out: Vec<(u64, f64)> = counts
        .into_iter()
        .map(|(c, n)| (c, n as f64 / (g * g) as f64))
        .collect();
    out.sort_by_key(|x| x.0);
    out
}

/// A lone lit pixel gives every cell the exact share of its solid angle that
/// the cell overlaps: checked against [`brute_overlaps`] for pixels at a
/// pole, in the polar caps, across the cap's edge (`|z| = 2/3`) and on the
/// equator, unrotated and rotated. Until session 36 the splat took the
/// overlap exactly in longitude only (a midpoint rule in latitude, plus thin
/// guard rings for the cells the midpoints missed), and a cell's share of a
/// pixel could be off by several per cent of the pixel.
#[test]
fn a_lone_pixel_gives_each_cell_its_exact_overlap() {
    let (w, h) = (64usize, 32usize);
    let g = 1000;
    let mut worst: f64 = 0.0;
    for rotation in [0.0, 31.7] {
        // Rows 0 and 31 touch the poles; 3 and 28 lie in the caps; 6 and
        // 25 straddle |z| = 2/3 (θ = 48.2°, rows 6.86 and 24.1); 15 and 16
        // meet at the equator.
        for (i, j) in [
            (5, 0),
            (40, 31),
            (17, 3),
            (60, 28),
            (9, 6),
            (33, 24),
            (1, 15),
            (63, 16),
        ] {
            let mut px = vec![[0.0f32; 3]; w * h];
            px[j * w + i] = [1.0; 3];
            let p = Probe::from_pixels(w, h, px, ProbeOptions::new().rotation_degrees(rotation))
                .unwrap();
            let map = ImportanceMap::build(&p);
            let depth = map.depth();
            let pixel = p.integral_luminance();
            let brute = brute_overlaps(&p, &map, i, j, g);
            let ours: Vec<(u64, f64)> = map
                .level(depth)
                .iter()
                .enumerate()
                .filter(|(_, e)| **e > 0.0)
                .map(|(c, e)| (c as u64, e / pixel))
                .collect();
            let share =
                |list: &[(u64, f64)], c: u64| list.iter().find(|x| x.0 == c).map_or(0.0, |x| x.1);
            for &(c, _) in brute.iter().chain(&ours) {
                let (a, b) = (share(&ours, c), share(&brute, c));
                worst = worst.max((a - b).abs());
                assert!(
                    (a - b).abs() <= 2.0 / g as f64,
                    "rotation {rotation}, pixel ({i}, {j}), cell {c}: share {a:.5} against {b:.5} by brute force"
                );
            }
        }
    }
    eprintln!("worst difference from the brute-force share: {worst:.2e} of the pixel");
}
