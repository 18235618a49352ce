//! Writes the probe loader's seed corpus: tiny (4×2) lat-long probes in
//! every form the loader reads, so the fuzzer starts from valid files
//! rather than from scratch: OpenEXR RGB as f32 and f16 under several
//! compressions, a luminance-only `Y` EXR, a data window smaller than its
//! display window, a two-part file (the colour in one part, a depth in the
//! other), and a Radiance HDR.
//! Usage: `seed_probes DIR`.

use exr::prelude::*;
use std::path::Path;

/// A small but varied pattern: a bright sun pixel, a black one, gradients.
fn pixel(x: usize, y: usize) -> (f32, f32, f32) {
    match (x, y) {
        (1, 0) => (1.0e3, 9.0e2, 8.0e2),
        (3, 1) => (0.0, 0.0, 0.0),
        _ => (0.1 + 0.2 * x as f32, 0.05 + 0.3 * y as f32, 0.5),
    }
}

fn write_rgb_exr(path: &Path, compression: Compression, half: bool) {
    let encoding = Encoding {
        compression,
        ..Encoding::FAST_LOSSLESS
    };
    let result = if half {
        let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
            let (r, g, b) = pixel(x, y);
            (f16::from_f32(r), f16::from_f32(g), f16::from_f32(b))
        });
        Image::from_encoded_channels((4, 2), encoding, channels)
            .write()
            .to_file(path)
    } else {
        let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| pixel(x, y));
        Image::from_encoded_channels((4, 2), encoding, channels)
            .write()
            .to_file(path)
    };
    result.unwrap_or_else(|e| panic!("writing {}: {e}", path.display()));
}

fn main() {
    let dir = std::env::args_os().nth(1).expect("usage: seed_probes DIR");
    let dir = Path::new(&dir);
    std::fs::create_dir_all(dir).expect("creating the seed directory");
    for (name, compression) in [
        ("none", Compression::Uncompressed),
        ("rle", Compression::RLE),
        ("zip", Compression::ZIP16),
        ("piz", Compression::PIZ),
        ("pxr24", Compression::PXR24),
        ("b44", Compression::B44),
    ] {
        write_rgb_exr(
            &dir.join(format!("seed-f32-{name}.exr")),
            compression,
            false,
        );
        write_rgb_exr(&dir.join(format!("seed-f16-{name}.exr")), compression, true);
    }
    let luminance = SpecificChannels::build()
        .with_channel("Y")
        .with_pixel_fn(|Vec2(x, y): Vec2<usize>| (pixel(x, y).1,));
    Image::from_channels((4, 2), luminance)
        .write()
        .to_file(dir.join("seed-y.exr"))
        .expect("writing the Y seed");
    write_layers(
        &dir.join("seed-window.exr"),
        vec![float_layer("probe", &["B", "G", "R"], (3, 2), (2, 1))],
        (1, 0, 8, 4),
    );
    write_layers(
        &dir.join("seed-parts.exr"),
        vec![
            float_layer("depth", &["Z"], (4, 2), (0, 0)),
            float_layer("beauty", &["B", "G", "R"], (4, 2), (0, 0)),
        ],
        (0, 0, 4, 2),
    );
    let rgb: Vec<image::Rgb<f32>> = (0..8)
        .map(|i| {
            let (r, g, b) = pixel(i % 4, i / 4);
            image::Rgb([r, g, b])
        })
        .collect();
    let mut hdr = Vec::new();
    image::codecs::hdr::HdrEncoder::new(&mut hdr)
        .encode(&rgb, 4, 2)
        .expect("encoding the HDR seed");
    std::fs::write(dir.join("seed.hdr"), &hdr).expect("writing the HDR seed");
    // The same under the other signature Radiance files are written with.
    let rgbe: Vec<u8> = b"#?RGBE"
        .iter()
        .chain(&hdr[b"#?RADIANCE".len()..])
        .copied()
        .collect();
    std::fs::write(dir.join("seed-rgbe.hdr"), rgbe).expect("writing the #?RGBE seed");
}

/// A float layer of the seed pattern, `size` pixels at `position` in the
/// display window.
fn float_layer(
    name: &str,
    names: &[&str],
    size: (usize, usize),
    position: (i32, i32),
) -> Layer<AnyChannels<FlatSamples>> {
    let channels = names
        .iter()
        .enumerate()
        .map(|(c, n)| {
            let values = (0..size.0 * size.1)
                .map(|k| {
                    let (r, g, b) = pixel(k % size.0, k / size.0);
                    [b, g, r][c % 3]
                })
                .collect();
            AnyChannel::new(*n, FlatSamples::F32(values))
        })
        .collect();
    let mut attributes = LayerAttributes::named(name);
    attributes.layer_position = Vec2(position.0, position.1);
    Layer::new(
        size,
        attributes,
        Encoding::FAST_LOSSLESS,
        AnyChannels::sort(channels),
    )
}

/// Writes `layers` as one file (several parts if more than one) whose
/// display window is `(x, y, width, height)`.
fn write_layers(
    path: &Path,
    layers: Vec<Layer<AnyChannels<FlatSamples>>>,
    (x, y, width, height): (i32, i32, usize, usize),
) {
    let bounds = IntegerBounds::new((x, y), (width, height));
    let mut image = Image::from_layers(ImageAttributes::new(bounds), layers);
    image.attributes.display_window = bounds;
    image
        .write()
        .to_file(path)
        .unwrap_or_else(|e| panic!("writing {}: {e}", path.display()));
}
