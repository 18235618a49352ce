//! Loader tests: every shipped probe in scenes/probes, synthetic OpenEXR files
//! in every channel layout and sample type we claim, and broken files.

use exr::prelude::*;
use polyomino::probe::{Probe, ProbeError, ProbeOptions};
use std::path::{Path, PathBuf};

mod cli;

fn probe_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes/probes")
        .join(name)
}

fn load(name: &str) -> Probe {
    Probe::load(probe_path(name), ProbeOptions::default()).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn assert_clean(p: &Probe) {
    assert!(
        p.pixels()
            .iter()
            .flatten()
            .all(|c| c.is_finite() && *c >= 0.0)
    );
    assert!(p.luminances().iter().all(|l| l.is_finite() && *l >= 0.0));
    assert!(p.integral_luminance() > 0.0);
}

#[test]
fn shipped_probes_load_with_published_bad_pixel_counts() {
    // Published in scenes/probes/README.md.
    for (name, bad) in [
        ("courtyard.exr", 1188),
        ("sunset.exr", 5),
        ("studio.exr", 3),
    ] {
        let p = load(name);
        assert_eq!((p.width(), p.height()), (1024, 512), "{name}");
        assert_eq!(p.bad_pixels(), bad, "{name}");
        assert_clean(&p);
    }
}

#[test]
fn dwab_and_hdr_probes_load() {
    let dwab = load("studio-dwab.exr");
    assert_eq!((dwab.width(), dwab.height()), (1024, 512));
    assert_clean(&dwab);
    // The half-float PIZ studio was converted from this original: their
    // integrals agree to half precision.
    let half = load("studio.exr");
    let (a, b) = (dwab.integral_luminance(), half.integral_luminance());
    assert!((a - b).abs() / b < 0.01, "dwab {a} vs half {b}");

    let hdr = load("courtyard-512.hdr");
    assert_eq!((hdr.width(), hdr.height()), (512, 256));
    assert_clean(&hdr);
    let full = load("courtyard.exr");
    let (a, b) = (hdr.integral_luminance(), full.integral_luminance());
    assert!((a - b).abs() / b < 0.05, "hdr {a} vs exr {b}");
}

#[test]
fn max_over_mean_matches_the_readme_roughly() {
    for (name, ratio) in [
        ("courtyard.exr", 90.0),
        ("sunset.exr", 5400.0),
        ("studio.exr", 440.0),
    ] {
        let p = load(name);
        let l = p.luminances();
        let max = l.iter().cloned().fold(0.0f32, f32::max) as f64;
        // Mean over the sphere (solid-angle weighted).
        let mean = p.integral_luminance() / (4.0 * std::f64::consts::PI);
        let got = max / mean;
        assert!(
            got > ratio * 0.5 && got < ratio * 2.0,
            "{name}: max/mean {got}"
        );
    }
}

fn write_exr(path: &Path, channels: Vec<AnyChannel<FlatSamples>>, compression: Compression) {
    let layer = Layer::new(
        (4, 2),
        LayerAttributes::named("probe"),
        Encoding {
            compression,
            ..Encoding::default()
        },
        AnyChannels::sort(channels.into_iter().collect()),
    );
    Image::from_layer(layer).write().to_file(path).unwrap();
}

fn values() -> Vec<f32> {
    vec![0.5, 1.0, 2.0, 4.0, 8.0, 16.0, -1.0, 0.25]
}

/// File name, channels, compression, and the per-channel multiplier of the values.
type SyntheticCase = (
    &'static str,
    Vec<AnyChannel<FlatSamples>>,
    Compression,
    [f32; 3],
);

#[test]
fn synthetic_exrs_half_float_rgb_rgba_y_zip_piz() {
    let dir = tempfile::tempdir().unwrap();
    let v = values();
    let half = |s: f32| FlatSamples::F16(v.iter().map(|x| f16::from_f32(x * s)).collect());
    let float = |s: f32| FlatSamples::F32(v.iter().map(|x| x * s).collect());
    let cases: Vec<SyntheticCase> = vec![
        (
            "rgb_half_zip.exr",
            vec![
                AnyChannel::new("R", half(1.0)),
                AnyChannel::new("G", half(2.0)),
                AnyChannel::new("B", half(3.0)),
            ],
            Compression::ZIP16,
            [1.0, 2.0, 3.0],
        ),
        (
            "rgba_float_piz.exr",
            vec![
                AnyChannel::new("R", float(1.0)),
                AnyChannel::new("G", float(2.0)),
                AnyChannel::new("B", float(3.0)),
                AnyChannel::new("A", float(0.0)),
            ],
            Compression::PIZ,
            [1.0, 2.0, 3.0],
        ),
        (
            "y_half_piz.exr",
            vec![AnyChannel::new("Y", half(1.0))],
            Compression::PIZ,
            [1.0, 1.0, 1.0],
        ),
        (
            "y_float_zip.exr",
            vec![AnyChannel::new("Y", float(1.0))],
            Compression::ZIP1,
            [1.0, 1.0, 1.0],
        ),
    ];
    for (name, channels, compression, mult) in cases {
        let path = dir.path().join(name);
        write_exr(&path, channels, compression);
        let p = Probe::load(&path, ProbeOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!((p.width(), p.height()), (4, 2), "{name}");
        // Pixel 6 (column 2, row 1) is negative in every channel.
        assert_eq!(p.bad_pixels(), 1, "{name}");
        for (k, &x) in v.iter().enumerate() {
            let got = p.pixel(k % 4, k / 4);
            let want = glam::Vec3::from_array(mult) * x.max(0.0);
            assert_eq!(got, want, "{name} pixel {k}");
        }
    }
}

#[test]
fn missing_garbage_and_truncated_files_are_errors_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nope.exr");
    let err = Probe::load(&missing, ProbeOptions::default()).unwrap_err();
    assert!(matches!(err, ProbeError::Io { .. }));
    assert!(err.to_string().contains("nope.exr"), "{err}");

    let garbage = dir.path().join("garbage.exr");
    std::fs::write(&garbage, b"this is not an image at all").unwrap();
    let err = Probe::load(&garbage, ProbeOptions::default()).unwrap_err();
    assert!(matches!(err, ProbeError::UnsupportedFormat { .. }), "{err}");
    assert!(err.to_string().contains("garbage.exr"), "{err}");

    let bytes = std::fs::read(probe_path("courtyard.exr")).unwrap();
    let truncated = dir.path().join("truncated.exr");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    let err = Probe::load(&truncated, ProbeOptions::default()).unwrap_err();
    // Found before exr reads the chunks: the first chunk past the cut claims
    // more bytes than the file has left.
    assert!(matches!(err, ProbeError::UnsupportedFormat { .. }), "{err}");
    assert!(
        err.to_string().contains("truncated.exr") && err.to_string().contains("truncated"),
        "{err}"
    );

    let header_only = dir.path().join("header_only.exr");
    std::fs::write(&header_only, &bytes[..200]).unwrap();
    let err = Probe::load(&header_only, ProbeOptions::default()).unwrap_err();
    assert!(err.to_string().contains("header_only.exr"), "{err}");

    let hdr = std::fs::read(probe_path("courtyard-512.hdr")).unwrap();
    let truncated_hdr = dir.path().join("truncated.hdr");
    std::fs::write(&truncated_hdr, &hdr[..hdr.len() / 3]).unwrap();
    let err = Probe::load(&truncated_hdr, ProbeOptions::default()).unwrap_err();
    assert!(err.to_string().contains("truncated.hdr"), "{err}");

    let empty = dir.path().join("empty.hdr");
    std::fs::write(&empty, b"").unwrap();
    let err = Probe::load(&empty, ProbeOptions::default()).unwrap_err();
    assert!(err.to_string().contains("empty.hdr"), "{err}");
}

#[test]
fn no_channels_we_understand_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("depth.exr");
    write_exr(
        &path,
        vec![AnyChannel::new("Z", FlatSamples::F32(values()))],
        Compression::Uncompressed,
    );
    let err = Probe::load(&path, ProbeOptions::default()).unwrap_err();
    assert!(matches!(err, ProbeError::UnsupportedFormat { .. }), "{err}");
    assert!(
        err.to_string().contains("depth.exr") && err.to_string().contains('Z'),
        "{err}"
    );
}

/// The colour of a multi-layer EXR (pbrt-v4's G-buffer film writes the
/// beauty as R, G, B beside `Albedo.R`...) comes from one layer: the
/// unprefixed channels when there are any, else the one layer that has R, G
/// and B. Channels of two layers were mixed (R from `AO.R`, G and B from
/// `beauty`), or an AOV read as the colour (the probe loaded black). Two
/// layers that could each be the colour are an error that names them.
#[test]
fn multi_layer_exrs_take_their_colour_from_one_layer() {
    let dir = tempfile::tempdir().unwrap();
    let v = values();
    let float = |s: f32| FlatSamples::F32(v.iter().map(|x| x * s).collect());
    let cases: Vec<(&str, Vec<AnyChannel<FlatSamples>>)> = vec![
        (
            "aov.exr",
            vec![
                AnyChannel::new("Albedo.B", float(0.0)),
                AnyChannel::new("Albedo.G", float(0.0)),
                AnyChannel::new("Albedo.R", float(0.0)),
                AnyChannel::new("R", float(1.0)),
                AnyChannel::new("G", float(2.0)),
                AnyChannel::new("B", float(3.0)),
            ],
        ),
        (
            "mixed.exr",
            vec![
                AnyChannel::new("AO.R", float(0.0)),
                AnyChannel::new("beauty.R", float(1.0)),
                AnyChannel::new("beauty.G", float(2.0)),
                AnyChannel::new("beauty.B", float(3.0)),
            ],
        ),
        (
            "grey_and_albedo.exr",
            vec![
                AnyChannel::new("Albedo.R", float(0.0)),
                AnyChannel::new("Albedo.G", float(0.0)),
                AnyChannel::new("Albedo.B", float(0.0)),
                AnyChannel::new("Y", float(1.0)),
            ],
        ),
    ];
    for (name, channels) in cases {
        let path = dir.path().join(name);
        write_exr(&path, channels, Compression::ZIP1);
        let p = Probe::load(&path, ProbeOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        let mult = if name.starts_with("grey") {
            [1.0; 3]
        } else {
            [1.0, 2.0, 3.0]
        };
        for (k, &x) in v.iter().enumerate() {
            let want = glam::Vec3::from_array(mult) * x.max(0.0);
            assert_eq!(p.pixel(k % 4, k / 4), want, "{name} pixel {k}");
        }
    }
    let path = dir.path().join("two.exr");
    let channels = ["diffuse", "specular"]
        .iter()
        .flat_map(|layer| {
            ["R", "G", "B"].map(|c| AnyChannel::new(format!("{layer}.{c}").as_str(), float(1.0)))
        })
        .collect();
    write_exr(&path, channels, Compression::ZIP1);
    let err = Probe::load(&path, ProbeOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("two.exr") && err.contains("diffuse") && err.contains("specular"),
        "{err}"
    );
}

/// The brute-force ∫ f L dω resolves an f that varies inside a pixel (the
/// hemisphere's edge, which `polyomino sample --normal` compares against):
/// on a 6×3 probe the per-pixel midpoint rule put a horizon through pixel
/// centres wholly above it and read 135.6 for an integral of 119.3. Checked
/// against an independent fine quadrature of the nearest-pixel radiance.
#[test]
fn the_weighted_integral_resolves_a_horizon_inside_pixels() {
    let (w, h) = (6usize, 3usize);
    let rgb = (0..w * h)
        .map(|k| {
            let l = 1.0 + 3.0 * (k % w) as f32 + 7.0 * (k / w) as f32;
            [l, l, l]
        })
        .collect();
    let probe = Probe::from_pixels(w, h, rgb, ProbeOptions::default()).unwrap();
    for normal in [
        glam::Vec3::new(0.0, -1.0, 0.01),
        glam::Vec3::new(0.3, -0.2, 0.93),
        glam::Vec3::Y,
    ] {
        let normal = normal.normalize();
        let above = |d: glam::Vec3| if d.dot(normal) > 0.0 { 1.0 } else { 0.0 };
        let got = probe.integral_luminance_weighted(above);
        // Midpoints of a 2400×1200 grid in (φ, θ), weighted by sin θ.
        let (nu, nv) = (2400usize, 1200usize);
        let (dphi, dtheta) = (
            std::f64::consts::TAU / nu as f64,
            std::f64::consts::PI / nv as f64,
        );
        let mut want = 0.0;
        for j in 0..nv {
            let theta = (j as f64 + 0.5) * dtheta;
            for i in 0..nu {
                let phi = (i as f64 + 0.5) * dphi;
                let d = glam::DVec3::new(
                    phi.sin() * theta.sin(),
                    theta.cos(),
                    -phi.cos() * theta.sin(),
                )
                .as_vec3();
                want += probe.eval_luminance(d) as f64 * above(d) * theta.sin() * dphi * dtheta;
            }
        }
        assert!(
            (got - want).abs() < 2e-3 * want,
            "normal {normal}: {got} against {want}"
        );
    }
}

/// An EXR compressed with a method exr does not decode (HTJ2K, OpenEXR
/// 3.4's compressions 10 and 11) is refused with an error that names the
/// file, and whose source names the compression.
#[test]
fn an_exr_compression_exr_cannot_decode_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let zip = dir.path().join("zip.exr");
    cli::write_exr_claiming_compression(&zip, 3);
    assert!(
        Probe::load(&zip, ProbeOptions::default()).is_ok(),
        "ZIP16 as written"
    );
    for (code, name) in [(10u8, "HTJ2K256"), (11, "HTJ2K32")] {
        let path = dir.path().join(format!("{name}.exr"));
        cli::write_exr_claiming_compression(&path, code);
        let err = Probe::load(&path, ProbeOptions::default()).unwrap_err();
        // The message names the file, its source the cause (the chain the
        // command line prints).
        let mut text = err.to_string();
        let mut cause = std::error::Error::source(&err);
        while let Some(c) = cause {
            text += &format!(": {c}");
            cause = c.source();
        }
        println!("{text}");
        assert!(matches!(err, ProbeError::Exr { .. }), "{err:?}");
        assert!(err.to_string().contains(&format!("{name}.exr")), "{err}");
        assert!(text.to_lowercase().contains("j2k"), "{text}");
    }
}
