//! Drives the `polyomino` binary with bad inputs and checks the error
//! contract of issue 8: exit code 1 for a bad input, 2 for a usage error,
//! never 101 (a panic); a bad input gets a one-line `polyomino: error:` message
//! on stderr that names the offending file (or flag) and the cause.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn polyomino(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_polyomino"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the polyomino binary runs")
}

fn stderr_of(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Exit code 1 and exactly one `polyomino: error:` line that contains every
/// one of `needles` (warnings may precede it).
fn assert_bad_input(out: &Output, needles: &[&str]) {
    let err = stderr_of(out);
    assert_ne!(out.status.code(), Some(101), "panicked:\n{err}");
    assert_eq!(out.status.code(), Some(1), "stderr:\n{err}");
    let errors: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("polyomino: error:"))
        .collect();
    assert_eq!(errors.len(), 1, "want one error line, got:\n{err}");
    let other: Vec<&str> = err
        .lines()
        .filter(|l| !l.starts_with("polyomino: error:") && !l.starts_with("polyomino: warning:"))
        .collect();
    assert!(other.is_empty(), "stray stderr lines:\n{err}");
    for needle in needles {
        assert!(
            errors[0].contains(needle),
            "error line lacks {needle:?}: {}",
            errors[0]
        );
    }
}

/// Exit code 2 (clap usage error) and a message mentioning `needle`.
fn assert_usage_error(out: &Output, needle: &str) {
    let err = stderr_of(out);
    assert_ne!(out.status.code(), Some(101), "panicked:\n{err}");
    assert_eq!(out.status.code(), Some(2), "stderr:\n{err}");
    assert!(err.contains(needle), "usage error lacks {needle:?}:\n{err}");
}

fn committed_probe(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes/probes")
        .join(name)
}

/// A small, valid lat-long EXR (a bright spot on a dim sky).
fn write_small_exr(path: &Path) {
    exr::prelude::write_rgb_file(path, 32, 16, |x, y| {
        let v = if (x, y) == (5, 4) { 100.0f32 } else { 0.5 };
        (v, v * 0.8, v * 0.6)
    })
    .expect("write test EXR");
}

const SCENE_HEAD: &str =
    "[camera]\neye = [0, 1, 4]\ntarget = [0, 0, 0]\n[film]\nwidth = 8\nheight = 8\n";

fn write(dir: &Path, name: &str, text: &[u8]) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write test file");
    path
}

#[test]
fn render_missing_scene_file_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let out = polyomino(dir.path(), &["render", "no-such-scene.toml"]);
    assert_bad_input(&out, &["no-such-scene.toml", "No such file"]);
}

fn unknown_key_scene(dir: &Path) {
    let text = format!("{SCENE_HEAD}[environment]\nconstant = [1, 1, 1]\nbrightnes = 2\n");
    write(dir, "unknown.toml", text.as_bytes());
}

#[test]
fn render_scene_with_unknown_key_is_bad_input_naming_key_and_file() {
    let dir = tempfile::tempdir().unwrap();
    unknown_key_scene(dir.path());
    let out = polyomino(dir.path(), &["render", "unknown.toml"]);
    let err = stderr_of(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.starts_with("polyomino: error:"), "{err}");
    assert!(
        err.contains("unknown.toml") && err.contains("brightnes"),
        "{err}"
    );
}

#[test]
fn render_scene_with_unknown_key_error_is_one_line() {
    let dir = tempfile::tempdir().unwrap();
    unknown_key_scene(dir.path());
    let out = polyomino(dir.path(), &["render", "unknown.toml"]);
    assert_bad_input(&out, &["unknown.toml", "brightnes"]);
}

#[test]
fn render_scene_with_missing_obj_names_it() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!(
        "{SCENE_HEAD}[environment]\nconstant = [1, 1, 1]\n[[mesh]]\nobj = \"meshes/gone.obj\"\n"
    );
    write(dir.path(), "mesh.toml", text.as_bytes());
    let out = polyomino(dir.path(), &["render", "mesh.toml"]);
    assert_bad_input(&out, &["mesh.toml", "gone.obj", "does not exist"]);
}

#[test]
fn render_scene_with_missing_probe_names_it() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!("{SCENE_HEAD}[environment]\nprobe = \"gone.exr\"\n");
    write(dir.path(), "probe.toml", text.as_bytes());
    let out = polyomino(dir.path(), &["render", "probe.toml"]);
    assert_bad_input(&out, &["probe.toml", "gone.exr", "does not exist"]);
}

#[test]
fn render_scene_with_garbage_probe_names_it() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "junk.exr", b"this is not an image at all");
    let text = format!("{SCENE_HEAD}[environment]\nprobe = \"junk.exr\"\n");
    write(dir.path(), "junk.toml", text.as_bytes());
    let out = polyomino(
        dir.path(),
        &["render", "junk.toml", "--out", "o.exr", "--png", "o.png"],
    );
    assert_bad_input(&out, &["junk.exr"]);
    assert!(!dir.path().join("o.exr").exists());
}

#[test]
fn render_output_in_missing_directory_fails_before_loading() {
    let dir = tempfile::tempdir().unwrap();
    // The scene itself is broken too: the output check must come first.
    let out = polyomino(
        dir.path(),
        &[
            "render",
            "no-such-scene.toml",
            "--out",
            "/nonexistent/dir/x.exr",
        ],
    );
    assert_bad_input(&out, &["/nonexistent/dir/x.exr"]);
}

#[test]
fn sample_missing_probe_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let out = polyomino(dir.path(), &["sample", "missing.exr"]);
    assert_bad_input(&out, &["missing.exr"]);
}

#[test]
fn sample_garbage_and_truncated_probes_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_small_exr(&d.join("good.exr"));
    let exr_bytes = std::fs::read(d.join("good.exr")).unwrap();
    let hdr_bytes = std::fs::read(committed_probe("courtyard-512.hdr")).unwrap();
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("garbage.exr", b"\x76\x2f\x31\x01 then garbage".to_vec()),
        ("garbage.hdr", b"#?RADIANCE\nthen garbage\n".to_vec()),
        (
            "noise.exr",
            (0..4096u32)
                .map(|i| (i.wrapping_mul(2654435761) >> 24) as u8)
                .collect(),
        ),
        (
            "header-only.exr",
            exr_bytes[..exr_bytes.len().min(200)].to_vec(),
        ),
        (
            "truncated.exr",
            exr_bytes[..exr_bytes.len() * 2 / 3].to_vec(),
        ),
        ("truncated.hdr", hdr_bytes[..hdr_bytes.len() / 2].to_vec()),
        (
            "header-only.hdr",
            hdr_bytes[..hdr_bytes.len().min(80)].to_vec(),
        ),
        ("zero.exr", Vec::new()),
        ("zero.hdr", Vec::new()),
    ];
    for (name, bytes) in &cases {
        write(d, name, bytes);
        let out = polyomino(d, &["sample", name, "-n", "16"]);
        assert_bad_input(&out, &[name]);
    }
    // Control: the untruncated file is accepted.
    let out = polyomino(d, &["sample", "good.exr", "-n", "16"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr_of(&out));
}

#[test]
fn sample_directory_instead_of_file_is_named() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("probe.exr")).unwrap();
    let out = polyomino(dir.path(), &["sample", "probe.exr"]);
    assert_bad_input(&out, &["probe.exr", "directory"]);
}

#[test]
fn sample_unknown_sampler_lists_the_valid_ones() {
    let dir = tempfile::tempdir().unwrap();
    write_small_exr(&dir.path().join("p.exr"));
    let out = polyomino(dir.path(), &["sample", "p.exr", "--sampler", "halton"]);
    assert_bad_input(&out, &["halton", "independent", "polyomino"]);
}

#[test]
fn sample_bad_normals_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    write_small_exr(&dir.path().join("p.exr"));
    for normal in ["0,0,0", "1e-40,0,0", "nan,0,1", "inf,0,0"] {
        let out = polyomino(dir.path(), &["sample", "p.exr", "--normal", normal]);
        assert_bad_input(&out, &["--normal"]);
    }
    for normal in ["a,b,c", "1,2", "1,2,3,4", ""] {
        let out = polyomino(dir.path(), &["sample", "p.exr", "--normal", normal]);
        assert_usage_error(&out, "--normal");
    }
}

#[test]
fn sample_huge_counts_are_refused_without_allocating() {
    let dir = tempfile::tempdir().unwrap();
    write_small_exr(&dir.path().join("p.exr"));
    for n in ["100000000000000", &usize::MAX.to_string()] {
        let out = polyomino(dir.path(), &["sample", "p.exr", "-n", n]);
        assert_bad_input(&out, &[n, "exceeds"]);
    }
    let out = polyomino(dir.path(), &["sample", "p.exr", "-n", "-5"]);
    assert_usage_error(&out, "-5");
}

#[test]
fn sample_outputs_in_missing_directory_are_named() {
    let dir = tempfile::tempdir().unwrap();
    write_small_exr(&dir.path().join("p.exr"));
    for flag in ["--png", "--csv"] {
        let target = format!("/nonexistent/dir/x.{}", &flag[2..]);
        let out = polyomino(dir.path(), &["sample", "p.exr", "-n", "4", flag, &target]);
        assert_bad_input(&out, &[&target]);
    }
}

/// The output path must be checked before any work: with a valid probe and a
/// count the sampler refuses, the error must be about the output, not the count.
#[test]
fn sample_unwritable_output_fails_before_work() {
    let dir = tempfile::tempdir().unwrap();
    write_small_exr(&dir.path().join("p.exr"));
    for flag in ["--png", "--csv"] {
        let target = format!("/nonexistent/dir/x.{}", &flag[2..]);
        let out = polyomino(
            dir.path(),
            &["sample", "p.exr", "-n", "100000000000000", flag, &target],
        );
        assert_bad_input(&out, &[&target]);
    }
}

#[test]
fn sample_bad_probe_options_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    write_small_exr(&dir.path().join("p.exr"));
    let out = polyomino(dir.path(), &["sample", "p.exr", "--scale", "nan"]);
    assert_bad_input(&out, &["scale"]);
    let out = polyomino(dir.path(), &["sample", "p.exr", "--rotation", "inf"]);
    assert_bad_input(&out, &["rotation"]);
}

#[test]
fn unknown_subcommands_and_flags_are_usage_errors() {
    let dir = tempfile::tempdir().unwrap();
    write_small_exr(&dir.path().join("p.exr"));
    assert_usage_error(&polyomino(dir.path(), &["bogus"]), "bogus");
    assert_usage_error(&polyomino(dir.path(), &[]), "Usage");
    assert_usage_error(
        &polyomino(dir.path(), &["sample", "p.exr", "--bogus"]),
        "--bogus",
    );
    assert_usage_error(
        &polyomino(dir.path(), &["render", "x.toml", "--spp", "many"]),
        "--spp",
    );
    assert_usage_error(&polyomino(dir.path(), &["sample"]), "PROBE");
    assert_usage_error(
        &polyomino(dir.path(), &["tiling", "--level", "abc", "--png", "t.png"]),
        "--level",
    );
    assert_usage_error(
        &polyomino(dir.path(), &["tiling", "--level", "1", "--png", "t.png"]),
        "--patch",
    );
    assert_usage_error(
        &polyomino(dir.path(), &["spectrum", "--source", "halton"]),
        "halton",
    );
}

#[test]
fn tiling_and_spectrum_bad_values_are_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = polyomino(
        d,
        &["tiling", "--patch", "0", "--level", "99", "--png", "t.png"],
    );
    assert_bad_input(&out, &["--level", "99"]);
    let out = polyomino(
        d,
        &[
            "tiling",
            "--patch",
            "0",
            "--level",
            "1",
            "--png",
            "/nonexistent/d/t.png",
        ],
    );
    assert_bad_input(&out, &["/nonexistent/d/t.png"]);
    let out = polyomino(d, &["tiling", "--patch", "100000", "--png", "t.png"]);
    assert_bad_input(&out, &["--patch 100000", "out of range"]);
    let out = polyomino(
        d,
        &["spectrum", "--source", "white", "-n", "0", "--out", "sp"],
    );
    assert_bad_input(&out, &["2 points"]);
}

/// Runs the binary under a 2 GiB address-space limit (through `sh -c ulimit`),
/// so that a runaway allocation fails fast instead of exhausting the machine.
fn polyomino_limited(dir: &Path, args: &[&str]) -> Output {
    Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 2097152; exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_polyomino"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("sh runs")
}

/// Rewrites the `dataWindow` and `displayWindow` of an EXR to `w`×`h`.
fn patch_exr_size(bytes: &mut [u8], w: i32, h: i32) {
    for key in [&b"dataWindow\0box2i\0"[..], &b"displayWindow\0box2i\0"[..]] {
        let at = bytes
            .windows(key.len())
            .position(|win| win == key)
            .expect("attribute present")
            + key.len()
            + 4;
        for (k, v) in [0i32, 0, w - 1, h - 1].into_iter().enumerate() {
            bytes[at + 4 * k..at + 4 * k + 4].copy_from_slice(&v.to_le_bytes());
        }
    }
}

#[test]
fn hdr_header_claiming_a_huge_image_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let mut bytes = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 50000 +X 100000\n".to_vec();
    bytes.extend_from_slice(&[2, 2, 0, 1, 255, 255]);
    write(dir.path(), "huge.hdr", &bytes);
    let out = polyomino_limited(dir.path(), &["sample", "huge.hdr", "-n", "4"]);
    assert_bad_input(&out, &["huge.hdr"]);
}

/// A corrupted (or hostile) EXR header that claims 100000×50000 pixels makes
/// the exr crate allocate all channels up front (10 GB): under a 2 GiB limit
/// the process aborts (SIGABRT, "memory allocation of 10000000000 bytes
/// failed"); without one it grows until killed. The loader should read the
/// header first and refuse sizes beyond a pixel budget.
#[test]
fn exr_header_claiming_a_huge_image_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    write_small_exr(&dir.path().join("small.exr"));
    let mut bytes = std::fs::read(dir.path().join("small.exr")).unwrap();
    patch_exr_size(&mut bytes, 100_000, 50_000);
    write(dir.path(), "huge.exr", &bytes);
    let out = polyomino_limited(dir.path(), &["sample", "huge.exr", "-n", "4"]);
    assert_bad_input(&out, &["huge.exr"]);
}

#[test]
fn exr_header_with_inconsistent_size_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    write_small_exr(&dir.path().join("small.exr"));
    let mut bytes = std::fs::read(dir.path().join("small.exr")).unwrap();
    patch_exr_size(&mut bytes, 1, 1);
    write(dir.path(), "shrunk.exr", &bytes);
    let out = polyomino_limited(dir.path(), &["sample", "shrunk.exr", "-n", "4"]);
    assert_bad_input(&out, &["shrunk.exr"]);
}

/// Every prefix of a valid EXR and HDR is refused with a message, never a
/// panic or an abort.
#[test]
fn every_truncation_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_small_exr(&d.join("good.exr"));
    let exr_bytes = std::fs::read(d.join("good.exr")).unwrap();
    let hdr_bytes = std::fs::read(committed_probe("courtyard-512.hdr")).unwrap();
    for (name, bytes) in [("cut.exr", &exr_bytes), ("cut.hdr", &hdr_bytes)] {
        for k in 1..24 {
            let len = bytes.len() * k / 24;
            write(d, name, &bytes[..len]);
            let out = polyomino_limited(d, &["sample", name, "-n", "4"]);
            let err = stderr_of(&out);
            assert_eq!(out.status.code(), Some(1), "{name} cut at {len}: {err}");
            assert!(err.contains(name), "{name} cut at {len}: {err}");
        }
    }
}

#[test]
fn render_bad_sampler_and_unwritable_png_are_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let text = format!("{SCENE_HEAD}[environment]\nconstant = [1, 1, 1]\n");
    write(d, "ok.toml", text.as_bytes());
    let out = polyomino(
        d,
        &[
            "render",
            "ok.toml",
            "--sampler",
            "halton",
            "--out",
            "o.exr",
            "--png",
            "o.png",
        ],
    );
    assert_bad_input(&out, &["halton"]);
    let out = polyomino(d, &["render", "ok.toml", "--png", "/nonexistent/dir/x.png"]);
    assert_bad_input(&out, &["/nonexistent/dir/x.png"]);
    // Control: the same scene renders.
    let out = polyomino(
        d,
        &[
            "render", "ok.toml", "--spp", "1", "--out", "o.exr", "--png", "o.png",
        ],
    );
    assert_eq!(out.status.code(), Some(0), "{}", stderr_of(&out));
    assert!(d.join("o.exr").is_file() && d.join("o.png").is_file());
}

#[test]
fn render_zero_byte_and_directory_scenes_are_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(d, "empty.toml", b"");
    // TOML errors span several lines (see the ignored one-line test above).
    let out = polyomino(d, &["render", "empty.toml"]);
    let err = stderr_of(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.starts_with("polyomino: error: invalid scene file empty.toml"),
        "{err}"
    );
    assert!(err.contains("camera"), "{err}");
    std::fs::create_dir(d.join("dir.toml")).unwrap();
    assert_bad_input(&polyomino(d, &["render", "dir.toml"]), &["dir.toml"]);
    write(d, "binary.toml", &[0xff, 0xfe, 0x00, 0x01]);
    assert_bad_input(&polyomino(d, &["render", "binary.toml"]), &["binary.toml"]);
}

/// `SceneError::Read` prints its io error in its own message *and* exposes
/// it as `source`, so the CLI's `{:#}` chain prints the cause twice:
/// "cannot read scene file x.toml: No such file or directory (os error 2):
/// No such file or directory (os error 2)".
#[test]
fn error_line_does_not_repeat_its_cause() {
    let dir = tempfile::tempdir().unwrap();
    let out = polyomino(dir.path(), &["render", "no-such-scene.toml"]);
    let err = stderr_of(&out);
    assert_eq!(err.matches("No such file").count(), 1, "{err}");
}

/// The error line names each cause once, whatever the error: a camera the
/// scene describes badly, an output path that is a directory (both printed
/// their cause twice: the message holds it, and so does its source).
#[test]
fn no_error_line_repeats_its_cause() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let text = "[camera]\neye = [0, 1, 4]\ntarget = [0, 0, 0]\nfov = 0\n\
                [film]\nwidth = 8\nheight = 8\n[environment]\nconstant = [1, 1, 1]\n";
    write(d, "fov.toml", text.as_bytes());
    let out = polyomino(
        d,
        &["render", "fov.toml", "--out", "o.exr", "--png", "o.png"],
    );
    assert_bad_input(&out, &["fov.toml", "fov"]);
    assert_eq!(
        stderr_of(&out).matches("must lie in").count(),
        1,
        "{}",
        stderr_of(&out)
    );
    std::fs::create_dir(d.join("taken")).unwrap();
    let probe = committed_probe("courtyard.exr");
    let probe = probe.to_str().unwrap();
    let out = polyomino(d, &["sample", probe, "-n", "2", "--csv", "taken"]);
    assert_bad_input(&out, &["taken"]);
    assert_eq!(
        stderr_of(&out).matches("directory").count(),
        1,
        "{}",
        stderr_of(&out)
    );
}

/// Output to a pipe its reader has closed (`polyomino sample … | head -0`)
/// ends the run quietly, as other Unix tools do, and never panics (exit
/// code 101: "failed printing to stdout").
#[cfg(unix)]
#[test]
fn a_closed_stdout_is_not_a_panic() {
    use std::os::unix::process::ExitStatusExt;
    let probe = committed_probe("courtyard.exr");
    for sampler in ["jitter", "polyomino"] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_polyomino"))
            .args([
                "sample",
                probe.to_str().unwrap(),
                "-n",
                "5",
                "--sampler",
                sampler,
            ])
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take()); // the reader goes away before any output
        let out = child.wait_with_output().unwrap();
        let err = stderr_of(&out);
        assert_ne!(out.status.code(), Some(101), "panicked:\n{err}");
        // Killed by SIGPIPE (13), as `yes | head` is, or done before it.
        assert!(
            out.status.signal() == Some(13) || out.status.code() == Some(0),
            "{:?}: {err}",
            out.status
        );
        assert!(!err.contains("panicked"), "{err}");
    }
}

/// Point-set analysis refuses sizes it cannot allocate, with a message
/// that names the flag, instead of aborting on a failed allocation.
#[test]
fn spectrum_refuses_sizes_past_its_limits() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let huge = [
        "spectrum",
        "--source",
        "white",
        "-n",
        "100000000000",
        "--out",
        "sp",
    ];
    assert_bad_input(&polyomino_limited(d, &huge), &["-n", "100000000000"]);
    let wide = [
        "spectrum",
        "--source",
        "white",
        "-n",
        "16",
        "--max-frequency",
        "100000",
        "--out",
        "sp",
    ];
    assert_bad_input(&polyomino_limited(d, &wide), &["--max-frequency", "100000"]);
}

/// A render reports the probe's clamped pixels once, as `sample` does (the
/// courtyard probe has 1,188 negative pixels from lossy compression).
#[test]
fn render_warns_about_clamped_probe_pixels() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let probe = committed_probe("courtyard.exr");
    let text = format!(
        "{SCENE_HEAD}[environment]\nprobe = {:?}\n[render]\nspp = 1\nsampler = \"independent\"\n",
        probe.to_str().unwrap()
    );
    write(d, "probe.toml", text.as_bytes());
    let out = polyomino(
        d,
        &["render", "probe.toml", "--out", "o.exr", "--png", "o.png"],
    );
    assert_eq!(out.status.code(), Some(0), "{}", stderr_of(&out));
    let err = stderr_of(&out);
    let warnings: Vec<&str> = err.lines().filter(|l| l.contains("clamped")).collect();
    assert_eq!(warnings.len(), 1, "{err}");
    assert!(warnings[0].starts_with("polyomino: warning:") && warnings[0].contains("1188"));
}

/// Flags the scene file would refuse are refused on the command line too
/// (`--max-depth 0` rendered as depth 1; `--exposure nan` wrote a black
/// PNG), and negative values parse without `=` (`--normal -1,0,0`).
#[test]
fn render_and_sample_flags_are_checked_like_the_scene() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let text = format!("{SCENE_HEAD}[environment]\nconstant = [1, 1, 1]\n");
    write(d, "ok.toml", text.as_bytes());
    let base = [
        "render", "ok.toml", "--spp", "1", "--out", "o.exr", "--png", "o.png",
    ];
    let with = |extra: &[&str]| {
        let args: Vec<&str> = base.iter().chain(extra).copied().collect();
        polyomino(d, &args)
    };
    assert_usage_error(&with(&["--max-depth", "0"]), "--max-depth");
    let same = [
        "render", "ok.toml", "--spp", "1", "--out", "o.exr", "--png", "o.exr",
    ];
    assert_bad_input(&polyomino(d, &same), &["--out", "--png", "o.exr"]);
    for bad in ["nan", "inf", "-inf"] {
        assert_usage_error(&with(&["--exposure", bad]), "--exposure");
    }
    assert_eq!(with(&["--exposure", "-1.5"]).status.code(), Some(0));
    let probe = committed_probe("courtyard.exr");
    let probe = probe.to_str().unwrap();
    let out = polyomino(
        d,
        &[
            "sample", probe, "-n", "4", "--normal", "-1,0,0", "--scale", "2",
        ],
    );
    assert_eq!(out.status.code(), Some(0), "{}", stderr_of(&out));
    let out = polyomino(d, &["sample", probe, "-n", "4", "--scale", "-1"]);
    assert_bad_input(&out, &["scale"]);
}

/// `sample` uses the tool's own sampler unless told otherwise, and its help
/// lists every sampler name.
#[test]
fn sample_defaults_to_polyomino_and_lists_every_sampler() {
    let dir = tempfile::tempdir().unwrap();
    let probe = committed_probe("courtyard.exr");
    let out = polyomino(dir.path(), &["sample", probe.to_str().unwrap(), "-n", "4"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr_of(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("polyomino"), "{stdout}");
    let help = polyomino(dir.path(), &["sample", "--help"]);
    let help = String::from_utf8_lossy(&help.stdout);
    for name in polyomino::sampler::build::SAMPLER_NAMES {
        assert!(help.contains(name), "sample --help lacks {name}:\n{help}");
    }
}

/// A count the sampler takes but memory cannot hold is an error naming the
/// memory, not an abort (Vec::reserve aborted the process; polyomino
/// reserves n + n/4 samples of 32 bytes, 2.7 GB at the CLI's largest n).
#[test]
fn sample_counts_past_memory_are_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let probe = committed_probe("courtyard-512.hdr");
    for sampler in ["polyomino", "jitter", "independent"] {
        let args = [
            "sample",
            probe.to_str().unwrap(),
            "-n",
            "67108864",
            "--sampler",
            sampler,
        ];
        let out = polyomino_limited(dir.path(), &args);
        assert_bad_input(&out, &["67108864", "memory"]);
    }
}
