//! What `polyomino sample` writes: the CSV's rows are the library's samples
//! for the same probe, sampler and seed, column for column
//! (`x,y,z,pdf,r,g,b,weight`, values that read back bit for bit), and the
//! PNG is the tonemapped probe with a red dot on each sample's pixel and
//! nothing else changed.

mod cli;

use cli::*;
use polyomino::probe::{Probe, ProbeOptions};
use polyomino::sampler::build::build;
use polyomino::sampler::{EnvSample, Hemisphere};
use rand::SeedableRng;
use std::sync::Arc;

fn library_samples(
    probe: &Arc<Probe>,
    n: usize,
    seed: u64,
    h: Option<Hemisphere>,
) -> Vec<EnvSample> {
    let sampler = build("polyomino", probe.clone()).unwrap();
    sampler.prepare(h.is_some());
    let mut out = Vec::new();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    sampler.sample(n, h, &mut rng, &mut out).unwrap();
    out
}

#[test]
fn csv_rows_are_the_library_samples_and_the_png_marks_them() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let path = committed_probe("courtyard.exr");
    let probe_arg = path.to_str().unwrap();
    let probe = Arc::new(Probe::load(&path, ProbeOptions::new()).unwrap());
    for (normal, h) in [
        (None, None),
        (Some("0,1,0"), Some(Hemisphere::new(glam::Vec3::Y).unwrap())),
    ] {
        let mut args = vec!["sample", probe_arg, "-n", "64", "--seed", "3"];
        args.extend(["--csv", "s.csv", "--png", "s.png"]);
        if let Some(n) = normal {
            args.extend(["--normal", n]);
        }
        let out = polyomino(d, &args);
        assert!(out.status.success(), "{}", stderr_of(&out));

        let want = library_samples(&probe, 64, 3, h);
        let text = std::fs::read_to_string(d.join("s.csv")).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("x,y,z,pdf,r,g,b,weight"));
        let rows: Vec<Vec<f32>> = lines
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect();
        assert_eq!(rows.len(), want.len(), "{normal:?}");
        for (row, s) in rows.iter().zip(&want) {
            let (d, c) = (s.direction, s.radiance);
            let expected = [d.x, d.y, d.z, s.pdf, c.x, c.y, c.z, s.weight];
            assert_eq!(
                row.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                expected.map(f32::to_bits).to_vec(),
                "{normal:?}: {row:?} against {expected:?}"
            );
        }

        // The same probe with no sample drawn: the plain tonemapped image.
        let mut plain_args = vec!["sample", probe_arg, "-n", "0", "--png", "plain.png"];
        plain_args.extend(["--csv", "plain.csv"]);
        let out = polyomino(d, &plain_args);
        assert!(out.status.success(), "{}", stderr_of(&out));
        let marked = image::open(d.join("s.png")).unwrap().to_rgb8();
        let plain = image::open(d.join("plain.png")).unwrap().to_rgb8();
        assert_eq!(
            marked.dimensions(),
            (probe.width() as u32, probe.height() as u32)
        );
        assert_eq!(marked.dimensions(), plain.dimensions());
        let mut dots = vec![false; probe.width() * probe.height()];
        for s in &want {
            let (i, j) = probe.pixel_of(s.direction);
            assert_eq!(marked.get_pixel(i as u32, j as u32).0, [255, 0, 0], "{s:?}");
            // Its 3×3 dot, wrapping in longitude, clipped at the poles.
            for dj in -1i64..=1 {
                let jj = j as i64 + dj;
                if (0..probe.height() as i64).contains(&jj) {
                    for di in -1i64..=1 {
                        let ii = (i as i64 + di).rem_euclid(probe.width() as i64);
                        dots[jj as usize * probe.width() + ii as usize] = true;
                    }
                }
            }
        }
        let mut changed = 0;
        for (k, (m, p)) in marked.pixels().zip(plain.pixels()).enumerate() {
            if dots[k] {
                assert_eq!(m.0, [255, 0, 0]);
                changed += usize::from(m != p);
            } else {
                assert_eq!(m, p, "pixel {k} changed outside the dots");
            }
        }
        assert!(changed > 0, "no dot differs from the probe");
        // And the plain image is the probe, not black.
        assert!(plain.pixels().any(|p| p.0 != [0, 0, 0]));
    }
}
