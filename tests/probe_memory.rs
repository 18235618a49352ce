//! The loader's memory: a probe is decoded once and its pixels are taken
//! from the decoder's buffers without further full-size copies. Until
//! session 35 the OpenEXR path copied each channel into a vector of its own
//! before interleaving them (36 bytes a pixel at the peak), and the
//! Radiance path copied the decoded image (24). A counting allocator measures
//! the peak a load adds, for an uncompressed f32 EXR and a Radiance file of
//! 2048×1024 pixels.

mod counting_alloc;

use counting_alloc::{Counting, peak_added};
use polyomino::probe::{Probe, ProbeOptions};

#[global_allocator]
static ALLOCATOR: Counting = Counting;

const W: usize = 2048;
const H: usize = 1024;

fn pixel(x: usize, y: usize) -> [f32; 3] {
    let v = 0.25 + ((x * 7 + y * 13) % 97) as f32 / 97.0;
    [v, 0.5 * v, 2.0 * v]
}

/// Loads `path` and returns the peak bytes the load added per pixel.
fn peak_per_pixel(path: &std::path::Path) -> f64 {
    let (added, probe) = peak_added(|| Probe::load(path, ProbeOptions::new()).unwrap());
    assert_eq!((probe.width(), probe.height()), (W, H));
    let p = probe.pixel(5, 3);
    let want = pixel(5, 3);
    assert!(
        (p.x - want[0]).abs() < 0.02 * want[0],
        "{p} against {want:?}"
    );
    added as f64 / (W * H) as f64
}

#[test]
fn loading_a_probe_copies_its_pixels_once() {
    let dir = tempfile::tempdir().unwrap();
    let exr_path = dir.path().join("probe.exr");
    {
        use exr::prelude::*;
        let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
            let p = pixel(x, y);
            (p[0], p[1], p[2])
        });
        let encoding = Encoding {
            compression: Compression::Uncompressed,
            ..Encoding::default()
        };
        Image::from_encoded_channels((W, H), encoding, channels)
            .write()
            .to_file(&exr_path)
            .unwrap();
    }
    let hdr_path = dir.path().join("probe.hdr");
    {
        let rgb: Vec<f32> = (0..W * H).flat_map(|i| pixel(i % W, i / W)).collect();
        let img = image::Rgb32FImage::from_raw(W as u32, H as u32, rgb).unwrap();
        img.save_with_format(&hdr_path, image::ImageFormat::Hdr)
            .unwrap();
    }
    let exr = peak_per_pixel(&exr_path);
    let hdr = peak_per_pixel(&hdr_path);
    eprintln!("peak added per pixel: EXR {exr:.1} bytes, Radiance {hdr:.1} bytes");
    // The probe keeps 16 bytes a pixel (RGB and luminance). An EXR's
    // decoded channels (12 bytes a pixel here) live beside the interleaved
    // pixels (12) until those are made; a Radiance file's decoded buffer
    // becomes the pixels. Measured: 24.0 and 16.0 (36.0 and 24.0 before).
    assert!(exr <= 25.0, "EXR: {exr:.1} bytes a pixel");
    assert!(hdr <= 17.0, "Radiance: {hdr:.1} bytes a pixel");
}
