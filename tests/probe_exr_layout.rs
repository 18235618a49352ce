//! OpenEXR layouts beyond one part whose data fills its display window: a
//! data window inside (or partly outside) the display window, several parts,
//! and luminance/chroma (Y, RY, BY) files. Each was misread before: the data
//! window was stretched over the whole sphere, the first part was taken
//! whatever it held, and a chroma file loaded as grey.

use exr::prelude::*;
use polyomino::probe::{Probe, ProbeOptions};
use std::path::Path;

/// A `width`×`height` float layer named `name` at `position` in the display
/// window, with channels `names` whose values are `base + k` for pixel k
/// (times the channel's multiplier `1, 2, 3…`).
fn layer(
    name: &str,
    names: &[&str],
    (width, height): (usize, usize),
    position: (i32, i32),
    base: f32,
) -> Layer<AnyChannels<FlatSamples>> {
    let channels = names
        .iter()
        .enumerate()
        .map(|(c, n)| {
            let values = (0..width * height)
                .map(|k| (base + k as f32) * (c + 1) as f32)
                .collect();
            AnyChannel::new(*n, FlatSamples::F32(values))
        })
        .collect();
    let mut attributes = LayerAttributes::named(name);
    attributes.layer_position = Vec2(position.0, position.1);
    Layer::new(
        (width, height),
        attributes,
        Encoding::FAST_LOSSLESS,
        AnyChannels::sort(channels),
    )
}

fn write(
    path: &Path,
    layers: Vec<Layer<AnyChannels<FlatSamples>>>,
    display: (i32, i32, usize, usize),
) {
    let mut image = Image::from_layers(
        ImageAttributes::new(IntegerBounds::new(
            (display.0, display.1),
            (display.2, display.3),
        )),
        layers,
    );
    image.attributes.display_window =
        IntegerBounds::new((display.0, display.1), (display.2, display.3));
    image.write().to_file(path).unwrap();
}

/// The display window is the lat-long frame: a data window inside it is
/// placed where it lies, the pixels it does not cover are black and counted
/// (OpenEXR's rule: the display window without data shows the background),
/// and data outside the display window is not part of the map.
#[test]
fn a_data_window_is_placed_in_its_display_window() {
    let dir = tempfile::tempdir().unwrap();
    let inside = dir.path().join("inside.exr");
    write(
        &inside,
        vec![layer("probe", &["B", "G", "R"], (4, 2), (3, 1), 1.0)],
        (1, 0, 8, 4),
    );
    let p = Probe::load(&inside, ProbeOptions::default()).unwrap();
    assert_eq!((p.width(), p.height()), (8, 4));
    assert_eq!(p.uncovered_pixels(), 8 * 4 - 4 * 2);
    for j in 0..4 {
        for i in 0..8 {
            // Display pixel (i, j) is at (1 + i, j); the data starts at (3, 1).
            let (x, y) = (1 + i as i32 - 3, j as i32 - 1);
            let want = if (0..4).contains(&x) && (0..2).contains(&y) {
                // Channels are sorted B, G, R: B is ×1, G ×2, R ×3.
                let v = 1.0 + (y * 4 + x) as f32;
                glam::Vec3::new(3.0 * v, 2.0 * v, v)
            } else {
                glam::Vec3::ZERO
            };
            assert_eq!(p.pixel(i, j), want, "display pixel ({i}, {j})");
        }
    }

    // Data hanging over the display window's left edge is cropped.
    let over = dir.path().join("over.exr");
    write(
        &over,
        vec![layer("probe", &["B", "G", "R"], (4, 2), (-2, 0), 1.0)],
        (0, 0, 4, 2),
    );
    let p = Probe::load(&over, ProbeOptions::default()).unwrap();
    assert_eq!((p.width(), p.height()), (4, 2));
    assert_eq!(p.uncovered_pixels(), 4);
    for j in 0..2 {
        for i in 0..4 {
            let x = i as i32 + 2;
            let want = if x < 4 {
                let v = 1.0 + (j as i32 * 4 + x) as f32;
                glam::Vec3::new(3.0 * v, 2.0 * v, v)
            } else {
                glam::Vec3::ZERO
            };
            assert_eq!(p.pixel(i, j), want, "display pixel ({i}, {j})");
        }
    }

    // A file whose data fills its display window has nothing uncovered.
    let full = dir.path().join("full.exr");
    write(
        &full,
        vec![layer("probe", &["B", "G", "R"], (4, 2), (5, -3), 1.0)],
        (5, -3, 4, 2),
    );
    let p = Probe::load(&full, ProbeOptions::default()).unwrap();
    assert_eq!((p.width(), p.height(), p.uncovered_pixels()), (4, 2, 0));
    assert_eq!(p.pixel(1, 1), glam::Vec3::new(18.0, 12.0, 6.0));
}

/// Of several parts, the one that holds a colour is used; two that could
/// each be the colour are an error that names them.
#[test]
fn a_multi_part_exr_takes_the_part_that_holds_the_colour() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("parts.exr");
    write(
        &path,
        vec![
            layer("depth", &["Z"], (4, 2), (0, 0), 100.0),
            layer("rgba", &["B", "G", "R"], (4, 2), (0, 0), 1.0),
        ],
        (0, 0, 4, 2),
    );
    let p = Probe::load(&path, ProbeOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(p.pixel(2, 1), glam::Vec3::new(21.0, 14.0, 7.0));

    let two = dir.path().join("two_parts.exr");
    write(
        &two,
        vec![
            layer("beauty", &["B", "G", "R"], (4, 2), (0, 0), 1.0),
            layer("albedo", &["B", "G", "R"], (4, 2), (0, 0), 0.0),
        ],
        (0, 0, 4, 2),
    );
    let err = Probe::load(&two, ProbeOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("two_parts.exr") && err.contains("beauty") && err.contains("albedo"),
        "{err}"
    );
}

/// A part whose colour is ambiguous (two layers with R, G, B) is refused,
/// not passed over for another part that has a colour (that part, an
/// albedo here, was loaded as the environment without a word).
#[test]
fn an_ambiguous_part_is_refused_not_passed_over() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("lights.exr");
    write(
        &path,
        vec![
            layer(
                "lights",
                &["fill.B", "fill.G", "fill.R", "key.B", "key.G", "key.R"],
                (4, 2),
                (0, 0),
                1.0,
            ),
            layer("albedo", &["B", "G", "R"], (4, 2), (0, 0), 0.5),
        ],
        (0, 0, 4, 2),
    );
    let err = Probe::load(&path, ProbeOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("lights.exr") && err.contains("key") && err.contains("fill"),
        "{err}"
    );
}

/// A luminance/chroma file (Y with RY and BY, as OpenEXR's RgbaYca writes)
/// is refused with its cause rather than loaded as its grey Y.
#[test]
fn a_luminance_chroma_exr_is_refused_not_read_as_grey() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("yca.exr");
    write(
        &path,
        vec![layer("probe", &["BY", "RY", "Y"], (4, 2), (0, 0), 1.0)],
        (0, 0, 4, 2),
    );
    let err = Probe::load(&path, ProbeOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("yca.exr") && err.contains("RY") && err.contains("BY"),
        "{err}"
    );
    // Y alone is still a grey probe.
    let grey = dir.path().join("y.exr");
    write(
        &grey,
        vec![layer("probe", &["Y"], (4, 2), (0, 0), 1.0)],
        (0, 0, 4, 2),
    );
    let p = Probe::load(&grey, ProbeOptions::default()).unwrap();
    assert_eq!(p.pixel(3, 0), glam::Vec3::splat(4.0));
}

/// `polyomino sample` tells the user, once, that part of the map is black
/// because the file's data window does not cover it.
#[test]
fn sample_warns_about_a_display_window_without_data() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("inside.exr");
    write(
        &path,
        vec![layer("probe", &["B", "G", "R"], (4, 2), (2, 1), 1.0)],
        (0, 0, 8, 4),
    );
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_polyomino"))
        .args(["sample", path.to_str().unwrap(), "-n", "4"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    let warnings: Vec<&str> = err.lines().filter(|l| l.contains("data window")).collect();
    assert_eq!(warnings.len(), 1, "{err}");
    assert!(
        warnings[0].starts_with("polyomino: warning: ")
            && warnings[0].contains("inside.exr")
            && warnings[0].contains("24 of its 8×4"),
        "{err}"
    );
}
