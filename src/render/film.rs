//! The rendered image and its output: a linear RGB f32 framebuffer, written
//! as an OpenEXR (RGB f32) and as a tonemapped 8-bit sRGB PNG (exposure,
//! clamp, sRGB OETF). Outputs are checked for writability before a render
//! starts and written atomically (temporary file in the same directory, then
//! rename), so an interrupted run never leaves a truncated image.

use glam::Vec3;
use std::path::{Path, PathBuf};

/// Why an image could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FilmError {
    #[error("output directory {dir} of {path} does not exist or is not a directory")]
    NoParentDir { path: PathBuf, dir: PathBuf },
    #[error("cannot write to {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot encode {path}: {reason}")]
    Encode { path: PathBuf, reason: String },
}

/// A linear-radiance RGB image, rows top to bottom.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<Vec3>,
}

impl Image {
    /// A black image.
    pub fn new(width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            pixels: vec![Vec3::ZERO; width as usize * height as usize],
        }
    }

    /// A black image, or the bytes its pixels would take if they cannot be
    /// allocated (a render's film: the allocator's failure is then an error,
    /// not an abort).
    pub fn try_new(width: u32, height: u32) -> Result<Self, usize> {
        let count = width as usize * height as usize;
        let bytes = count.saturating_mul(std::mem::size_of::<Vec3>());
        let mut pixels = Vec::new();
        pixels.try_reserve_exact(count).map_err(|_| bytes)?;
        pixels.resize(count, Vec3::ZERO);
        Ok(Self {
            width,
            height,
            pixels,
        })
    }

    /// The pixel at column `x`, row `y`.
    pub fn get(&self, x: u32, y: u32) -> Vec3 {
        self.pixels[y as usize * self.width as usize + x as usize]
    }

    /// Writes a linear RGB f32 OpenEXR, atomically: RLE-compressed 64×64
    /// tiles (the exr crate's default encoding) in increasing line order.
    /// The tiles are compressed in parallel; with the default's unspecified
    /// order they were written as they finished, so the same pixels gave
    /// different bytes from one run to the next. In increasing order the
    /// file is the same bytes for the same image.
    pub fn write_exr(&self, path: &Path) -> Result<(), FilmError> {
        use exr::prelude::{
            Encoding, Image as ExrImage, LineOrder, SpecificChannels, Vec2, WritableImage,
        };
        write_atomically(path, |tmp| {
            let w = self.width as usize;
            let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
                let p = self.pixels[y * w + x];
                (p.x, p.y, p.z)
            });
            let encoding = Encoding {
                line_order: LineOrder::Increasing,
                ..Encoding::FAST_LOSSLESS
            };
            ExrImage::from_encoded_channels((w, self.height as usize), encoding, channels)
                .write()
                .to_file(tmp)
                .map_err(|e| FilmError::Encode {
                    path: path.to_path_buf(),
                    reason: e.to_string(),
                })
        })
    }

    /// The 8-bit sRGB bytes (RGB interleaved) of `2^exposure · pixel`,
    /// clamped to [0, 1] before the sRGB transfer function. A value past
    /// f32's range is white (an exposure of 128 stops or more overflows
    /// the gain: every lit pixel is then +∞, and was drawn black), and a
    /// NaN (0 · ∞, an unlit pixel at such a gain) black.
    pub fn to_srgb8(&self, exposure: f32) -> Vec<u8> {
        self.srgb8(exposure).collect()
    }

    /// [`Self::to_srgb8`]'s bytes, one at a time.
    fn srgb8(&self, exposure: f32) -> impl Iterator<Item = u8> + '_ {
        let gain = exposure.exp2();
        self.pixels
            .iter()
            .flat_map(move |p| (*p * gain).to_array())
            .map(|c| {
                let c = if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
                (srgb_oetf(c) * 255.0 + 0.5) as u8
            })
    }

    /// Writes a tonemapped sRGB PNG, atomically. Its 8-bit pixels are a
    /// quarter of the image's memory; if that cannot be allocated, the
    /// error says so (a large film under a memory limit).
    pub fn write_png(&self, path: &Path, exposure: f32) -> Result<(), FilmError> {
        let bytes = self.pixels.len().saturating_mul(3);
        let mut rgb = Vec::new();
        rgb.try_reserve_exact(bytes)
            .map_err(|_| FilmError::Encode {
                path: path.to_path_buf(),
                reason: format!("out of memory for its {bytes}-byte sRGB pixels"),
            })?;
        rgb.extend(self.srgb8(exposure));
        write_png_rgb8(path, &rgb, self.width, self.height)
    }
}

/// Writes 8-bit RGB pixels as a PNG at `path`, atomically. The PNG is
/// encoded in memory and then written with every error checked: the image
/// crate's file writer buffers its last bytes and drops the error of their
/// write, so on a full disk it left a truncated PNG and reported success.
pub fn write_png_rgb8(path: &Path, rgb: &[u8], width: u32, height: u32) -> Result<(), FilmError> {
    use image::ImageEncoder;
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(rgb, width, height, image::ExtendedColorType::Rgb8)
        .map_err(|e| FilmError::Encode {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
    write_bytes_atomically(path, &png)
}

/// Writes `bytes` to `path`, atomically, every error checked.
pub fn write_bytes_atomically(path: &Path, bytes: &[u8]) -> Result<(), FilmError> {
    write_atomically(path, |tmp| {
        std::fs::write(tmp, bytes).map_err(|source| FilmError::Io {
            path: path.to_path_buf(),
            source,
        })
    })
}

/// The sRGB opto-electronic transfer function for a linear value in [0, 1].
pub fn srgb_oetf(c: f32) -> f32 {
    if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    parent_dir(path).join(format!(".{name}.{}.tmp", std::process::id()))
}

/// Where a write to a path lands.
enum Destination {
    /// A regular file (or none yet): replaced by a rename, at the end of any
    /// symbolic links (so the link stays a link).
    Replace(PathBuf),
    /// Something other than a regular file or a directory (a FIFO, a
    /// terminal, `/dev/stdout`): written in place. There is no file there
    /// to keep whole, and a rename would put a plain file in its stead.
    InPlace(PathBuf),
    /// The process's own standard output (1) or error (2), named as
    /// `/dev/stdout`, `/dev/fd/1`, `/proc/self/fd/1` and the like: written
    /// through the descriptor the process was given, so that a shell's
    /// redirection keeps its meaning (`>>` appends, and what the shell
    /// writes before and after stays in order). Those names are links to
    /// `pipe:[…]` or to the redirected file, which are not paths to write.
    Stream(u8),
}

/// The standard stream a path names, if it names one: `/dev/stdout`,
/// `/dev/stderr`, and descriptor 1 or 2 under `/dev/fd`, `/proc/self/fd`,
/// `/proc/thread-self/fd` or `/proc/<this process>/fd`.
fn standard_stream(path: &Path) -> Option<u8> {
    let text = path.to_str()?;
    match text {
        "/dev/stdout" => return Some(1),
        "/dev/stderr" => return Some(2),
        _ => {}
    }
    let pid = std::process::id().to_string();
    let fd = ["/dev/fd/", "/proc/self/fd/", "/proc/thread-self/fd/"]
        .iter()
        .find_map(|dir| text.strip_prefix(dir))
        .or_else(|| {
            text.strip_prefix("/proc/")?
                .strip_prefix(pid.as_str())?
                .strip_prefix("/fd/")
        })?;
    match fd {
        "1" => Some(1),
        "2" => Some(2),
        _ => None,
    }
}

/// Whether `path` is a descriptor's link under `/dev/fd` or `/proc`, whose
/// target (`pipe:[…]`, `socket:[…]`, a file) is not a path to follow:
/// opening the link itself reaches what the descriptor holds.
fn is_descriptor_link(path: &Path) -> bool {
    path.starts_with("/dev/fd")
        || (path.starts_with("/proc") && path.components().any(|c| c.as_os_str() == "fd"))
}

/// The destination of a write to `path`, its symbolic links followed (up
/// to 40, as Linux does).
fn destination(path: &Path) -> Result<Destination, FilmError> {
    let mut target = path.to_path_buf();
    for _ in 0..40 {
        if let Some(stream) = standard_stream(&target) {
            return Ok(Destination::Stream(stream));
        }
        if is_descriptor_link(&target) {
            return Ok(Destination::InPlace(target));
        }
        let Ok(meta) = std::fs::symlink_metadata(&target) else {
            return Ok(Destination::Replace(target)); // a new file
        };
        let kind = meta.file_type();
        if kind.is_symlink() {
            let link = std::fs::read_link(&target).map_err(|source| FilmError::Io {
                path: path.to_path_buf(),
                source,
            })?;
            // A relative link is relative to the link's own directory (an
            // absolute one replaces the path whole).
            target = parent_dir(&target).join(link);
        } else if kind.is_file() || kind.is_dir() {
            return Ok(Destination::Replace(target));
        } else {
            return Ok(Destination::InPlace(target));
        }
    }
    Err(FilmError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::other("too many levels of symbolic links"),
    })
}

/// Whether `path` is written to the process's standard output (`/dev/stdout`,
/// `/dev/fd/1` and the like), so that a command prints its summary to
/// standard error instead of after the image's bytes.
pub fn is_standard_output(path: &Path) -> bool {
    matches!(destination(path), Ok(Destination::Stream(1)))
}

/// Whether two output paths name one file, so that one write would replace
/// the other: the same file already there (by device and inode, through
/// links and other spellings of the path), the same stream, or, for a file
/// not there yet, the same name in the same directory once both
/// directories are resolved.
pub fn same_output(a: &Path, b: &Path) -> bool {
    let (Ok(da), Ok(db)) = (destination(a), destination(b)) else {
        return a == b;
    };
    match (da, db) {
        (Destination::Stream(x), Destination::Stream(y)) => x == y,
        (
            Destination::Replace(x) | Destination::InPlace(x),
            Destination::Replace(y) | Destination::InPlace(y),
        ) => same_file(&x, &y),
        _ => false,
    }
}

fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    if let (Ok(ma), Ok(mb)) = (std::fs::metadata(a), std::fs::metadata(b)) {
        use std::os::unix::fs::MetadataExt;
        return (ma.dev(), ma.ino()) == (mb.dev(), mb.ino());
    }
    let resolved = |p: &Path| {
        std::fs::canonicalize(parent_dir(p))
            .ok()
            .map(|dir| dir.join(p.file_name().unwrap_or_default()))
    };
    match (resolved(a), resolved(b)) {
        (Some(x), Some(y)) => x == y,
        _ => a == b,
    }
}

/// Checks, before any rendering, that `path` can be written: its directory
/// exists and accepts a new file (probed by creating and removing the
/// temporary file the atomic write will use). A path that is not a regular
/// file (a FIFO, `/dev/stdout`) is not probed: opening a FIFO waits for its
/// reader.
pub fn check_writable(path: &Path) -> Result<(), FilmError> {
    let target = match destination(path)? {
        Destination::Replace(target) => target,
        Destination::InPlace(_) => return Ok(()),
        // Its spool file goes in the temporary directory.
        Destination::Stream(_) => std::env::temp_dir().join("spool"),
    };
    let dir = parent_dir(&target);
    if !dir.is_dir() {
        return Err(FilmError::NoParentDir {
            path: path.to_path_buf(),
            dir,
        });
    }
    if target.is_dir() {
        return Err(FilmError::Io {
            path: path.to_path_buf(),
            source: std::io::Error::new(std::io::ErrorKind::IsADirectory, "is a directory"),
        });
    }
    let tmp = temp_path(&target);
    std::fs::File::create(&tmp).map_err(|source| FilmError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let _ = std::fs::remove_file(&tmp);
    Ok(())
}

/// Writes `path` atomically: `write` fills a temporary file in the same
/// directory, which is then renamed over `path`, so an interrupted run never
/// leaves a truncated file where a good one stood. Any output of the tool
/// (images, CSVs) goes through here. A symbolic link is followed, and the
/// file it names replaced; a path that is not a regular file (a FIFO,
/// `/dev/stdout`) is written in place, through a spool file: the encoders
/// write to a path, an EXR's seeks (a FIFO cannot), and on an error the exr
/// crate deletes the path it wrote, which must not be the FIFO or device.
pub fn write_atomically<E: From<FilmError>>(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), E> {
    check_writable(path)?;
    let target = match destination(path)? {
        Destination::InPlace(target) => return write_via_spool(path, Sink::Path(target), write),
        Destination::Stream(stream) => return write_via_spool(path, Sink::Stream(stream), write),
        Destination::Replace(target) => target,
    };
    let tmp = temp_path(&target);
    if let Err(e) = write(&tmp) {
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    std::fs::rename(&tmp, &target).map_err(|source| {
        let _ = std::fs::remove_file(&tmp);
        E::from(FilmError::Io {
            path: path.to_path_buf(),
            source,
        })
    })
}

/// Where [`write_via_spool`] copies its spool file.
enum Sink {
    /// A FIFO, terminal or device, opened for writing.
    Path(PathBuf),
    /// Standard output (1) or error (2).
    Stream(u8),
}

/// Writes through a spool file in the temporary directory (the encoders
/// write to a path, and an EXR's may seek), then copies it to `sink`: a
/// path written in place, or standard output or error, whose descriptor,
/// and so its position and mode, the shell chose.
fn write_via_spool<E: From<FilmError>>(
    path: &Path,
    sink: Sink,
    write: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), E> {
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    let spool = std::env::temp_dir().join(format!(".polyomino-{}-{name}.tmp", std::process::id()));
    let result = write(&spool).and_then(|()| {
        let io = |source| {
            E::from(FilmError::Io {
                path: path.to_path_buf(),
                source,
            })
        };
        let mut file = std::fs::File::open(&spool).map_err(io)?;
        let mut out: Box<dyn std::io::Write> = match &sink {
            Sink::Path(target) => Box::new(
                std::fs::OpenOptions::new()
                    .write(true)
                    .open(target)
                    .map_err(io)?,
            ),
            Sink::Stream(1) => Box::new(std::io::stdout().lock()),
            Sink::Stream(_) => Box::new(std::io::stderr().lock()),
        };
        std::io::copy(&mut file, &mut out)
            .and_then(|_| out.flush())
            .map_err(io)
    });
    let _ = std::fs::remove_file(&spool);
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two spellings of one output are one output: `oo` and `./oo`, a link
    /// and the file it names, the same stream; two names are not.
    #[test]
    fn same_output_sees_through_spellings_and_links() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let a = d.join("a.png");
        assert!(same_output(&a, &d.join(".").join("a.png")));
        assert!(!same_output(&a, &d.join("b.png")));
        std::fs::write(&a, "x").unwrap();
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink(&a, d.join("link.png")).unwrap();
            assert!(same_output(&a, &d.join("link.png")));
        }
        assert!(same_output(
            Path::new("/dev/stdout"),
            Path::new("/dev/fd/1")
        ));
        assert!(!same_output(
            Path::new("/dev/stdout"),
            Path::new("/dev/stderr")
        ));
        assert!(is_standard_output(Path::new("/dev/stdout")));
        assert!(!is_standard_output(&a));
    }

    #[test]
    fn a_failed_atomic_write_leaves_the_old_file_and_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.csv");
        std::fs::write(&path, "good\n").unwrap();
        let result: Result<(), FilmError> = write_atomically(&path, |tmp| {
            std::fs::write(tmp, "trunc").unwrap();
            Err(FilmError::Io {
                path: tmp.to_path_buf(),
                source: std::io::Error::other("interrupted"),
            })
        });
        assert!(result.is_err());
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "good\n");
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(
            names,
            vec![std::ffi::OsString::from("out.csv")],
            "temporary left behind"
        );
        let ok: Result<(), FilmError> = write_atomically(&path, |tmp| {
            std::fs::write(tmp, "new\n").map_err(|source| FilmError::Io {
                path: tmp.to_path_buf(),
                source,
            })
        });
        ok.unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "new\n");
    }

    /// An exposure whose gain overflows f32 draws lit pixels white, not
    /// black (`--exposure 128` turned every lit pixel black), and unlit
    /// ones stay black.
    #[test]
    fn a_huge_exposure_saturates_to_white() {
        let mut image = Image::new(2, 1);
        image.pixels[0] = Vec3::new(0.25, 1e-30, 0.0);
        assert_eq!(image.to_srgb8(127.0)[..3], [255, 255, 0]);
        for exposure in [128.0, 1e30, f32::INFINITY] {
            assert_eq!(
                image.to_srgb8(exposure),
                [255, 255, 0, 0, 0, 0],
                "{exposure}"
            );
        }
        assert_eq!(image.to_srgb8(-1e30), [0; 6]);
    }

    #[test]
    fn srgb_curve_endpoints_and_continuity() {
        assert_eq!(srgb_oetf(0.0), 0.0);
        assert!((srgb_oetf(1.0) - 1.0).abs() < 1e-6);
        let below = 12.92 * 0.003_130_8;
        let above = 1.055 * 0.003_130_8f32.powf(1.0 / 2.4) - 0.055;
        assert!((below - above).abs() < 1e-4);
        // Linear 0.5 is about 188/255 in sRGB.
        let img = Image {
            width: 1,
            height: 1,
            pixels: vec![Vec3::new(0.5, 4.0, f32::NAN)],
        };
        assert_eq!(img.to_srgb8(0.0), vec![188, 255, 0]);
        assert_eq!(img.to_srgb8(-1.0)[0], 137);
    }

    #[test]
    fn exr_and_png_round_trip_and_leave_no_temp_files() {
        let dir = tempfile::tempdir().unwrap();
        let mut img = Image::new(3, 2);
        img.pixels[4] = Vec3::new(1.5, 0.25, 100.0);
        let exr_path = dir.path().join("a.exr");
        let png_path = dir.path().join("a.png");
        img.write_exr(&exr_path).unwrap();
        img.write_png(&png_path, 0.0).unwrap();
        let back = exr::prelude::read_first_rgba_layer_from_file(
            &exr_path,
            |res, _| vec![Vec3::ZERO; res.width() * res.height()],
            |px: &mut Vec<Vec3>, pos, (r, g, b, _a): (f32, f32, f32, f32)| {
                px[pos.y() * 3 + pos.x()] = Vec3::new(r, g, b)
            },
        )
        .unwrap();
        assert_eq!(back.layer_data.channel_data.pixels, img.pixels);
        let png = image::open(&png_path).unwrap().to_rgb8();
        assert_eq!(png.get_pixel(1, 1).0, [255, 137, 255]);
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 2, "{names:?}");
    }

    /// The same image gives the same EXR bytes on every write: the tiles
    /// are compressed in parallel, and written in any order they finish
    /// unless the line order is fixed, which moved the offset table and
    /// the tiles from one run to the next with the same pixels.
    #[test]
    fn exr_bytes_are_the_same_on_every_write() {
        let dir = tempfile::tempdir().unwrap();
        let (w, h) = (640u32, 640u32);
        let mut img = Image::new(w, h);
        for (k, p) in img.pixels.iter_mut().enumerate() {
            // Content that compresses unevenly from tile to tile.
            let (x, y) = ((k as u32 % w) as f32, (k as u32 / w) as f32);
            let noisy = ((k as u32).wrapping_mul(2_654_435_761) >> 8) as f32 / 16_777_216.0;
            *p = if ((x * y).sqrt() as u32).is_multiple_of(3) {
                Vec3::splat(noisy)
            } else {
                Vec3::new(x, y, 1.0)
            };
        }
        let first_path = dir.path().join("first.exr");
        img.write_exr(&first_path).unwrap();
        let first = std::fs::read(&first_path).unwrap();
        for k in 0..12 {
            let path = dir.path().join(format!("{k}.exr"));
            img.write_exr(&path).unwrap();
            assert!(std::fs::read(&path).unwrap() == first, "write {k} differs");
        }
    }

    #[test]
    fn missing_directory_is_reported_before_writing() {
        let err = check_writable(Path::new("/nonexistent-dir/out.exr")).unwrap_err();
        assert!(err.to_string().contains("/nonexistent-dir"), "{err}");
    }

    /// A write to a symbolic link replaces the file it names, not the link
    /// (which a rename over the link would turn into a plain file), and
    /// creates it when the link dangles.
    #[cfg(unix)]
    #[test]
    fn a_write_through_a_symbolic_link_keeps_the_link() {
        let dir = tempfile::tempdir().unwrap();
        let (real, link) = (dir.path().join("real.csv"), dir.path().join("link.csv"));
        std::fs::write(&real, "old\n").unwrap();
        std::os::unix::fs::symlink("real.csv", &link).unwrap();
        let written: Result<(), FilmError> = write_atomically(&link, |tmp| {
            std::fs::write(tmp, "new\n").map_err(|source| FilmError::Io {
                path: tmp.to_path_buf(),
                source,
            })
        });
        written.unwrap();
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(std::fs::read_to_string(&real).unwrap(), "new\n");
        // A dangling link: its target is created, the link kept.
        let (missing, dangling) = (dir.path().join("made.csv"), dir.path().join("dangling.csv"));
        std::os::unix::fs::symlink(&missing, &dangling).unwrap();
        let written: Result<(), FilmError> = write_atomically(&dangling, |tmp| {
            std::fs::write(tmp, "made\n").unwrap();
            Ok(())
        });
        written.unwrap();
        assert!(
            std::fs::symlink_metadata(&dangling)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(std::fs::read_to_string(&missing).unwrap(), "made\n");
        let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(left.len(), 4, "no temporary file is left: {left:?}");
    }

    /// A path that is not a regular file (here a FIFO; a terminal or
    /// `/dev/stdout` alike) is written in place: a rename would replace the
    /// special file with a plain one, and the reader would get nothing.
    #[cfg(unix)]
    #[test]
    fn a_write_to_a_fifo_goes_through_it() {
        use std::os::unix::fs::FileTypeExt;
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("pipe");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if !made.is_ok_and(|s| s.success()) {
            eprintln!("mkfifo unavailable; skipped");
            return;
        }
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
        };
        let written: Result<(), FilmError> = write_atomically(&fifo, |tmp| {
            std::fs::write(tmp, "through\n").unwrap();
            Ok(())
        });
        written.unwrap();
        // Checked before joining: a reader of a replaced FIFO never returns.
        let kind = std::fs::symlink_metadata(&fifo).unwrap().file_type();
        assert!(kind.is_fifo(), "the FIFO was replaced: {kind:?}");
        assert_eq!(reader.join().unwrap(), "through\n");
    }
}
