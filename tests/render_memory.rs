//! The film's memory during a render. The tiles are written into the image
//! as they finish, so a render holds the image once, plus the tiles in
//! flight; until session 35 every tile's pixels were collected first and
//! copied into the image at the end, twice the image at the peak, so a
//! 16384² film (3.2 GB) aborted under a memory limit below about 6.4 GB.
//! A counting allocator measures the peak a render adds.

mod render_common;

use polyomino::render::environment::build_sampler;
use polyomino::render::{RenderSettings, render};
use render_common::scene_from;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

/// The system allocator, counting the bytes live and their peak.
struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every call is passed on to `System` unchanged; only counted.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract is `System`'s.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let live = LIVE.fetch_add(layout.size(), Ordering::SeqCst) + layout.size();
            PEAK.fetch_max(live, Ordering::SeqCst);
        }
        p
    }

    unsafe fn dealloc(&self, p: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(p, layout) };
        LIVE.fetch_sub(layout.size(), Ordering::SeqCst);
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// A 1024² film of sky and one sphere, 1 spp: the peak a render adds is the
/// image (12 bytes a pixel) and a little more, not twice the image.
#[test]
fn a_render_holds_its_image_once() {
    let scene = scene_from(
        r#"
[camera]
eye = [0, 0, 4]
target = [0, 0, 0]
fov = 34
[film]
width = 1024
height = 1024
[environment]
constant = [1, 1, 1]
[[sphere]]
center = [0, 0, 0]
radius = 1
albedo = [0.5, 0.5, 0.5]
"#,
    );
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
    let before = LIVE.load(Ordering::SeqCst);
    PEAK.store(before, Ordering::SeqCst);
    let (image, stats) = render(&scene, env.as_ref(), &settings, &progress).unwrap();
    let added = PEAK.load(Ordering::SeqCst) - before;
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
