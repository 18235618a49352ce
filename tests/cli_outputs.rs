//! Outputs that cannot be written whole, and outputs that are not regular
//! files: a write that fails is an error (exit 1) that leaves the old file
//! as it was, and a FIFO or device is written through, not replaced or
//! deleted. (Linux: the tests use /dev/full, mkfifo and bash's ulimit.)
#![cfg(target_os = "linux")]

mod cli;

use cli::*;
use std::os::unix::fs::FileTypeExt;
use std::path::Path;
use std::process::Command;

/// `s.toml` in `dir`: the small scene head under a constant sky.
fn constant_scene(dir: &Path) {
    let text = format!("{SCENE_HEAD}[environment]\nconstant = [1, 1, 1]\n");
    write(dir, "s.toml", text.as_bytes());
}

/// Renders [`constant_scene`] at 1 spp to `o.exr` and the PNG `png`.
fn render_constant_scene(dir: &Path, png: &str) -> std::process::Output {
    polyomino(
        dir,
        &[
            "render", "s.toml", "--spp", "1", "--out", "o.exr", "--png", png,
        ],
    )
}

/// A PNG that does not fit the disk: the image crate's file writer dropped
/// the error of its last buffered bytes, so a truncated PNG replaced the
/// good one and the run exited 0. Simulated with a file-size limit of
/// 1 KiB (the 64-pixel tiling PNG is about 2 kB).
#[test]
fn a_png_that_does_not_fit_is_an_error_and_the_old_one_stays() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let args = [
        "tiling", "--patch", "0", "--level", "2", "--size", "64", "--png", "t.png",
    ];
    let out = polyomino(d, &args);
    assert_eq!(out.status.code(), Some(0), "{}", stderr_of(&out));
    let good = std::fs::read(d.join("t.png")).unwrap();
    assert!(good.len() > 1024, "{} bytes", good.len());
    let mut limited = args.to_vec();
    limited[2] = "1";
    let out = Command::new("bash")
        .arg("-c")
        .arg("trap '' XFSZ; ulimit -f 1; exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_polyomino"))
        .args(&limited)
        .current_dir(d)
        .output()
        .unwrap();
    assert_bad_input(&out, &["t.png"]);
    assert_eq!(std::fs::read(d.join("t.png")).unwrap(), good);
    let leftovers: Vec<_> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| n.to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

/// A device that refuses the bytes (/dev/full) is an error, not a silent
/// exit 0. (Only PNGs are sent there: before the spool, the exr crate
/// deleted the path it failed to write, which as root removed /dev/full
/// itself; the FIFO test below checks that path is kept.)
#[test]
fn a_full_device_is_an_error_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    constant_scene(d);
    let out = render_constant_scene(d, "/dev/full");
    assert_bad_input(&out, &["/dev/full", "No space left on device"]);
    let kind = std::fs::metadata("/dev/full").unwrap().file_type();
    assert!(kind.is_char_device(), "/dev/full is no longer a device");
    let out = polyomino(
        d,
        &[
            "sample",
            committed_probe("courtyard-512.hdr").to_str().unwrap(),
            "-n",
            "4",
            "--png",
            "/dev/full",
        ],
    );
    assert_bad_input(&out, &["/dev/full"]);
}

/// An EXR written to a FIFO arrives whole and the FIFO stays a FIFO: the
/// exr crate seeks back to write its offset table, which a FIFO cannot,
/// and then deleted the FIFO. It now goes through a spool file.
#[test]
fn an_exr_can_be_written_to_a_fifo() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    constant_scene(d);
    let fifo = d.join("f.exr");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    // The reader is bounded in time, so a failure cannot hang the test.
    let reader = Command::new("timeout")
        .args(["60", "cat"])
        .arg(&fifo)
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let out = polyomino(
        d,
        &[
            "render", "s.toml", "--spp", "1", "--out", "f.exr", "--png", "o.png",
        ],
    );
    let got = reader.wait_with_output().unwrap().stdout;
    assert_eq!(out.status.code(), Some(0), "{}", stderr_of(&out));
    assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
    let out = polyomino(
        d,
        &[
            "render", "s.toml", "--spp", "1", "--out", "r.exr", "--png", "o.png",
        ],
    );
    assert_eq!(out.status.code(), Some(0), "{}", stderr_of(&out));
    assert_eq!(got, std::fs::read(d.join("r.exr")).unwrap());
}

/// Standard output or error that cannot be written (redirected to a full
/// disk) ends the run with code 1, not a panic's 101.
#[test]
fn a_full_standard_stream_exits_1_not_101() {
    let dir = tempfile::tempdir().unwrap();
    let full = || {
        std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap()
    };
    let probe = committed_probe("courtyard-512.hdr");
    let run = |args: &[&str], stdout_full: bool| {
        let mut command = Command::new(env!("CARGO_BIN_EXE_polyomino"));
        command.args(args).current_dir(dir.path());
        if stdout_full {
            command.stdout(full());
        } else {
            command.stderr(full());
        }
        command.output().unwrap()
    };
    let out = run(&["sample", probe.to_str().unwrap(), "-n", "4"], true);
    assert_eq!(out.status.code(), Some(1), "{}", stderr_of(&out));
    assert!(
        stderr_of(&out).contains("failed printing to stdout"),
        "{}",
        stderr_of(&out)
    );
    let out = run(&["render", "no-such-scene.toml"], false);
    assert_eq!(out.status.code(), Some(1));
}

/// Two flags naming one file through different spellings are refused
/// before any work (`--out oo --png ./oo` wrote the PNG over the EXR), and
/// an image sent to standard output is not followed there by the summary.
#[test]
fn one_file_named_twice_is_refused_and_stdout_images_stay_whole() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    constant_scene(d);
    let out = polyomino(d, &["render", "s.toml", "--out", "oo", "--png", "./oo"]);
    assert_bad_input(&out, &["--out oo", "--png ./oo", "one file"]);
    assert!(!d.join("oo").exists());
    let probe = committed_probe("courtyard-512.hdr");
    let probe = probe.to_str().unwrap();
    let out = polyomino(
        d,
        &[
            "sample", probe, "-n", "4", "--csv", "x.png", "--png", "./x.png",
        ],
    );
    assert_bad_input(&out, &["one file"]);
    let out = render_constant_scene(d, "/dev/stdout");
    assert_eq!(out.status.code(), Some(0), "{}", stderr_of(&out));
    assert!(out.stdout.starts_with(b"\x89PNG") && out.stdout.ends_with(b"IEND\xaeB`\x82"));
    assert!(
        stderr_of(&out).contains("rendered s.toml"),
        "{}",
        stderr_of(&out)
    );
    let out = polyomino(d, &["sample", probe, "-n", "4", "--png", "/dev/stdout"]);
    assert!(out.stdout.starts_with(b"\x89PNG") && out.stdout.ends_with(b"IEND\xaeB`\x82"));
    assert!(stderr_of(&out).contains("Σ w·L"), "{}", stderr_of(&out));
}

/// A film larger than the memory there is (16384², 3.2 GB of pixels, under
/// a 2 GiB address-space limit) is an error that names its size, before any
/// work, and no output is written: the film's allocation used to abort the
/// process (exit 134).
#[test]
fn a_film_too_large_for_memory_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let text = "[camera]\neye = [0, 1, 4]\ntarget = [0, 0, 0]\n[film]\nwidth = 16384\n\
                height = 16384\n[environment]\nconstant = [1, 1, 1]\n";
    write(d, "big.toml", text.as_bytes());
    let out = polyomino_limited(d, &["render", "big.toml", "--spp", "1"]);
    assert_bad_input(&out, &["16384×16384", "allocated"]);
    assert!(!d.join("render.exr").exists() && !d.join("render.png").exists());
}
