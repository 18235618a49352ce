//! The film's memory during a render. The tiles are written into the image
//! as they finish, so a render holds the image once, plus the tiles in
//! flight; until session 35 every tile's pixels were collected first and
//! copied into the image at the end, twice the image at the peak, so a
//! 16384² film (3.2 GB) aborted under a memory limit below about 6.4 GB.
//! A counting allocator measures the peak a render adds.

mod counting_alloc;
mod render_common;

use counting_alloc::{Counting, peak_added};
use polyomino::render::environment::build_sampler;
use polyomino::render::{RenderSettings, render};
use render_common::{FURNACE, scene_from};

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// The white-furnace scene on a 1024² film, 1 spp: the peak a render adds is the
/// image (12 bytes a pixel) and a little more, not twice the image.
#[test]
fn a_render_holds_its_image_once() {
    let scene =
        scene_from(&FURNACE.replace("width = 24\nheight = 24", "width = 1024\nheight = 1024"));
    let env = build_sampler(&scene.environment, "cosine").unwrap();
    let settings = RenderSettings {
        spp: 1,
        max_depth: 2,
        env_samples: 1,
        ..RenderSettings::default()
    };
    let progress = indicatif::ProgressBar::hidden();
    // Whatever the sampler builds once is built before the count starts.
    env.prepare(settings.env_hemisphere);
    let (added, (image, stats)) =
        peak_added(|| render(&scene, env.as_ref(), &settings, &progress).unwrap());
    let image_bytes = image.pixels.len() * std::mem::size_of_val(&image.pixels[0]);
    eprintln!(
        "1024² render: peak added {added} bytes, the image is {image_bytes} ({:.3}×)",
        added as f64 / image_bytes as f64
    );
    assert_eq!(stats.samples, 1024 * 1024);
    assert!(
        image
            .pixels
            .iter()
            .all(|p| p.is_finite() && p.min_element() > 0.0),
        "every pixel sees the sky or the lit sphere"
    );
    assert!(
        added >= image_bytes && added < image_bytes + image_bytes / 4,
        "peak added {added} bytes for an image of {image_bytes}"
    );
}
