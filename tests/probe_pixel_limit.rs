//! `ProbeOptions::max_pixels`: a caller loading files it does not trust (a
//! fuzzer, a service) bounds what a load may allocate below the loader's own
//! limit. A 600-byte OpenEXR whose display window claims 5×33554431 pixels
//! took 11 s and 3.7 GB to load as a mostly black probe, which is within
//! `MAX_PROBE_PIXELS` and so accepted; with a lower limit it is refused from
//! its header, before anything is allocated.

use exr::prelude::*;
use polyomino::probe::{MAX_PROBE_PIXELS, Probe, ProbeError, ProbeOptions};

/// An RGB image of `data` pixels (all 1) at the origin of a `display`
/// display window.
fn write_exr(path: &std::path::Path, data: (usize, usize), display: (usize, usize)) {
    let channels = ["B", "G", "R"]
        .iter()
        .map(|n| AnyChannel::new(*n, FlatSamples::F32(vec![1.0; data.0 * data.1])))
        .collect();
    let layer = Layer::new(
        data,
        LayerAttributes::named("probe"),
        Encoding::FAST_LOSSLESS,
        AnyChannels::sort(channels),
    );
    let mut image = Image::from_layer(layer);
    image.attributes.display_window = IntegerBounds::new((0, 0), display);
    image.write().to_file(path).unwrap();
}

#[test]
fn the_default_limit_is_the_loaders_and_a_higher_one_is_clamped_to_it() {
    assert_eq!(ProbeOptions::default().max_pixels, MAX_PROBE_PIXELS);
    assert_eq!(
        ProbeOptions::new().max_pixels(usize::MAX).max_pixels,
        MAX_PROBE_PIXELS
    );
    assert_eq!(ProbeOptions::new().max_pixels(64).max_pixels, 64);
}

#[test]
fn a_display_window_past_the_callers_limit_is_refused_from_the_header() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("wide.exr");
    write_exr(&path, (4, 2), (512, 256));
    // The loader's own limit takes it: the data is placed, the rest black.
    let p = Probe::load(&path, ProbeOptions::default()).unwrap();
    assert_eq!((p.width(), p.height()), (512, 256));
    assert_eq!(p.uncovered_pixels(), 512 * 256 - 8);
    // At its exact size it still loads; one pixel less and it is refused.
    Probe::load(&path, ProbeOptions::new().max_pixels(512 * 256)).unwrap();
    let err = Probe::load(&path, ProbeOptions::new().max_pixels(512 * 256 - 1)).unwrap_err();
    let msg = err.to_string();
    assert!(
        matches!(err, ProbeError::UnsupportedFormat { .. }),
        "{err:?}"
    );
    assert!(
        msg.contains("wide.exr")
            && msg.contains("display window")
            && msg.contains("512×256")
            && msg.contains(&(512 * 256 - 1).to_string()),
        "{msg}"
    );
}

/// The data window is held to the limit too, when it is the larger window
/// (its pixels outside the display window are decoded, then dropped).
#[test]
fn a_data_window_past_the_callers_limit_is_refused_from_the_header() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cropped.exr");
    write_exr(&path, (64, 32), (4, 2));
    let p = Probe::load(&path, ProbeOptions::new().max_pixels(64 * 32)).unwrap();
    assert_eq!((p.width(), p.height()), (4, 2));
    let msg = Probe::load(&path, ProbeOptions::new().max_pixels(64 * 32 - 1))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("cropped.exr") && msg.contains("data window") && msg.contains("64×32"),
        "{msg}"
    );
}

/// The field is public: a value set past `MAX_PROBE_PIXELS` directly still
/// means `MAX_PROBE_PIXELS`.
#[test]
fn a_limit_set_directly_past_the_loaders_is_the_loaders() {
    let mut options = ProbeOptions::default();
    options.max_pixels = usize::MAX;
    let err = Probe::from_pixels(MAX_PROBE_PIXELS + 1, 1, Vec::new(), options).unwrap_err();
    assert!(
        matches!(err, ProbeError::TooLarge { max, .. } if max == MAX_PROBE_PIXELS),
        "{err:?}"
    );
}

#[test]
fn a_radiance_hdr_past_the_callers_limit_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("probe.hdr");
    let pixels = vec![image::Rgb([0.5f32, 0.5, 0.5]); 64 * 32];
    let file = std::fs::File::create(&path).unwrap();
    image::codecs::hdr::HdrEncoder::new(std::io::BufWriter::new(file))
        .encode(&pixels, 64, 32)
        .unwrap();
    Probe::load(&path, ProbeOptions::new().max_pixels(64 * 32)).unwrap();
    let msg = Probe::load(&path, ProbeOptions::new().max_pixels(64 * 31))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("probe.hdr") && msg.contains("64×32") && msg.contains("1984"),
        "{msg}"
    );
}

#[test]
fn from_pixels_keeps_the_same_limit() {
    let rgb = vec![[1.0f32; 3]; 8 * 4];
    let err =
        Probe::from_pixels(8, 4, rgb.clone(), ProbeOptions::new().max_pixels(31)).unwrap_err();
    assert!(
        matches!(
            err,
            ProbeError::TooLarge {
                width: 8,
                height: 4,
                max: 31
            }
        ),
        "{err:?}"
    );
    Probe::from_pixels(8, 4, rgb, ProbeOptions::new().max_pixels(32)).unwrap();
}

/// A probe one pixel wide and very tall is within the pixel limit but not
/// a light probe: the importance build keeps a table per pixel row (about
/// 140 bytes), so a 341-byte EXR whose display window was 1 × 2^26 pixels
/// made a `polyomino sample` abort for lack of memory (session 38's CLI
/// review). A side past `MAX_PROBE_SIDE` is refused from the header.
#[test]
fn a_side_past_the_limit_is_refused_from_the_header() {
    use polyomino::probe::MAX_PROBE_SIDE;
    let dir = tempfile::tempdir().unwrap();
    for (display, refused) in [
        ((1, MAX_PROBE_SIDE + 1), true),
        ((MAX_PROBE_SIDE + 1, 1), true),
        ((2, MAX_PROBE_SIDE), false),
    ] {
        let path = dir.path().join("long.exr");
        write_exr(&path, (1, 1), display);
        match Probe::load(&path, ProbeOptions::default()) {
            Ok(p) => {
                assert!(!refused, "{display:?} loaded");
                assert_eq!((p.width(), p.height()), display);
            }
            Err(err) => {
                let msg = err.to_string();
                assert!(refused, "{display:?}: {msg}");
                assert!(
                    msg.contains("long.exr")
                        && msg.contains("display window")
                        && msg.contains(&MAX_PROBE_SIDE.to_string()),
                    "{msg}"
                );
            }
        }
    }
    let err = Probe::constant(1, MAX_PROBE_SIDE + 1, glam::Vec3::ONE).unwrap_err();
    assert!(
        err.to_string().contains(&MAX_PROBE_SIDE.to_string()),
        "{err}"
    );
    Probe::constant(MAX_PROBE_SIDE, 1, glam::Vec3::ONE).unwrap();
}
