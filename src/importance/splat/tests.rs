use super::*;
use std::f64::consts::FRAC_PI_2;

#[test]
fn floor_matches_std() {
    for x in [
        0.0,
        -0.0,
        0.5,
        -0.5,
        1.0,
        -1.0,
        2.999_999_999,
        -2.000_000_001,
        1e15 + 0.5,
        -1e15 - 0.5,
    ] {
        assert_eq!(floor_i64(x), x.floor() as i64, "{x}");
    }
    let mut x = -1000.0;
    while x < 1000.0 {
        assert_eq!(floor_i64(x), x.floor() as i64, "{x}");
        x += 0.123_456_789;
    }
}

#[test]
fn face_intervals_tile_every_ring() {
    for depth in [0u8, 3, 8] {
        let nside = (1u64 << depth) as f64;
        for zi in 0..97 {
            let theta = PI * (zi as f64 + 0.5) / 97.0;
            let (s, z) = theta.sin_cos();
            let mut parts: Vec<(f64, f64)> = (0..12)
                .filter_map(|f| FaceRing::new(f, z, s, nside))
                .map(|r| r.interval_at(z))
                .map(|(a, b)| {
                    if a < -0.25 {
                        (a + 4.0, b + 4.0)
                    } else {
                        (a, b)
                    }
                })
                .collect();
            parts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let total: f64 = parts.iter().map(|(a, b)| b - a).sum();
            assert!((total - 4.0).abs() < 1e-12, "z {z}: {total}");
            for pair in parts.windows(2) {
                assert!((pair[0].1 - pair[1].0).abs() < 1e-12, "z {z}: {parts:?}");
            }
        }
    }
}

#[test]
fn pieces_land_in_the_cell_the_hash_gives() {
    // A single-texel-wide bright column per face-ring piece check: for
    // every face and ring, the local cell of a point inside the face's
    // interval equals the nested hash of that point.
    for depth in [0u8, 2, 7] {
        let nside = (1u64 << depth) as f64;
        let nmax = (1i64 << depth) - 1;
        for zi in 0..61 {
            let theta = PI * (zi as f64 + 0.31) / 61.0;
            let (s, z) = theta.sin_cos();
            for face in 0..12u8 {
                let Some(ring) = FaceRing::new(face, z, s, nside) else {
                    continue;
                };
                let (lo, hi) = ring.interval_at(z);
                for f in [0.013, 0.29, 0.5, 0.77, 0.991] {
                    let tt = lo + f * (hi - lo);
                    // Splat a unit of energy at tt through a one-texel row.
                    let mut block = vec![0.0; 1usize << (2 * depth)];
                    let width = 4096usize;
                    let mut row_c = RowCumulative::new(0.0, width);
                    let mut row = vec![0.0f32; width];
                    let p = tt * width as f64 / 4.0;
                    row[(-(p.floor() as i64) - 1).rem_euclid(width as i64) as usize] = 1.0;
                    row_c.load(&row, lo, hi);
                    // A band a hair thick about the ring.
                    let band = Band::between(theta - 1e-9, theta + 1e-9);
                    splat_band(&mut block, ring, &row_c, &band, 1.0, nside, nmax);
                    let local = block.iter().position(|&e| e > 0.0).expect("energy");
                    let want = cells::hash_z_phi(depth, z, s, tt * FRAC_PI_2);
                    let got = ((face as u64) << (2 * depth)) | local as u64;
                    // The texel may straddle a cell edge: then the hash of
                    // tt is one of the cells that received energy.
                    let received: Vec<u64> = block
                        .iter()
                        .enumerate()
                        .filter(|(_, e)| **e > 0.0)
                        .map(|(i, _)| ((face as u64) << (2 * depth)) | i as u64)
                        .collect();
                    assert!(
                        received.contains(&want),
                        "depth {depth} face {face} z {z} tt {tt}: {got} {received:?} vs {want}"
                    );
                }
            }
        }
    }
}
