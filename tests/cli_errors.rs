//! Drives the `polyomino` binary with bad inputs and checks the error
//! contract of issue 8: exit code 1 for a bad input, 2 for a usage error,
//! never 101 (a panic); a bad input gets a one-line `polyomino: error:` message
//! on stderr that names the offending file (or flag) and the cause. The
//! render and scene-file cases are in `cli_render_errors.rs`, broken probe
//! files in `cli_probe_errors.rs`.

mod cli;

use cli::*;
use std::process::Command;

#[test]
fn sample_missing_probe_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let out = polyomino(dir.path(), &["sample", "missing.exr"]);
    assert_bad_input(&out, &["missing.exr"]);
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
    // A flag's value outside its list: a usage error, as clap words it.
    assert_usage_error(&out, "halton");
    let err = stderr_of(&out);
    assert!(
        err.contains("independent") && err.contains("polyomino-density"),
        "{err}"
    );
}

#[test]
fn sample_bad_normals_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    write_small_exr(&dir.path().join("p.exr"));
    // Every one of them is wrong on its own: a usage error (exit 2).
    for normal in [
        "0,0,0",
        "1e-40,0,0",
        "nan,0,1",
        "inf,0,0",
        "a,b,c",
        "1,2",
        "1,2,3,4",
        "",
    ] {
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
    // Wrong on their own, so usage errors (exit 2) naming the flag.
    for (flag, value) in [
        ("--scale", "nan"),
        ("--scale", "-1"),
        ("--scale", "inf"),
        ("--rotation", "inf"),
        ("--rotation", "nan"),
    ] {
        let out = polyomino(dir.path(), &["sample", "p.exr", flag, value]);
        assert_usage_error(&out, flag);
    }
    let out = polyomino(dir.path(), &["sample", "p.exr", "--scale", "0", "-n", "4"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr_of(&out));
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
    assert_usage_error(&out, "99");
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
    assert_usage_error(&out, "100000");
    assert!(
        stderr_of(&out).contains("seed patches"),
        "{}",
        stderr_of(&out)
    );
    let out = polyomino(
        d,
        &["spectrum", "--source", "white", "-n", "0", "--out", "sp"],
    );
    assert_usage_error(&out, "--points");
    assert!(stderr_of(&out).contains("2..="), "{}", stderr_of(&out));
    assert!(!d.join("sp").exists());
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

/// Point-set analysis refuses sizes it cannot allocate, as a usage error
/// that names the flag (or, for the default that grows with -n, a bad
/// input naming the flag to give), instead of aborting on a failed
/// allocation.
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
    assert_usage_error(&polyomino_limited(d, &huge), "100000000000");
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
    assert_usage_error(&polyomino_limited(d, &wide), "--max-frequency");
    // The default range grows with -n: past the limit, the error says which
    // flag to give.
    let default_wide = [
        "spectrum", "--source", "white", "-n", "200000", "--out", "sp",
    ];
    assert_bad_input(
        &polyomino_limited(d, &default_wide),
        &["--max-frequency 2684", "default", "200000"],
    );
    assert!(!d.join("sp").exists());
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
    // (Names without an extension pass both flags' parsers.)
    let same = [
        "render", "ok.toml", "--spp", "1", "--out", "image", "--png", "image",
    ];
    assert_bad_input(&polyomino(d, &same), &["--out", "--png", "image"]);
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
    assert_usage_error(&out, "--scale");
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

/// `sample -n 0` draws nothing and says so with plain zeros: Rust's float
/// `sum` of nothing is −0.0, which printed as "Σ w·L -0.000000e0".
#[test]
fn sample_of_no_directions_prints_plain_zeros() {
    let dir = tempfile::tempdir().unwrap();
    let probe = committed_probe("courtyard-512.hdr");
    for sampler in ["polyomino", "jitter"] {
        let args = [
            "sample",
            probe.to_str().unwrap(),
            "-n",
            "0",
            "--sampler",
            sampler,
        ];
        let out = polyomino(dir.path(), &args);
        assert_eq!(out.status.code(), Some(0), "{}", stderr_of(&out));
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(stdout.contains("samples      0"), "{stdout}");
        assert!(!stdout.contains("-0"), "{stdout}");
    }
}

/// `--help` of each command that takes `--sampler` names every sampler
/// the library builds (render's listed only four of them).
#[test]
fn sampler_help_names_every_sampler() {
    let dir = std::env::temp_dir();
    for command in ["render", "sample"] {
        let out = polyomino(&dir, &[command, "--help"]);
        assert!(out.status.success(), "{command} --help failed");
        let help = String::from_utf8_lossy(&out.stdout);
        for name in polyomino::sampler::build::SAMPLER_NAMES {
            // The name as a word: not followed by more of a name.
            let named = help.match_indices(name).any(|(at, _)| {
                !help[at + name.len()..].starts_with(|c: char| c.is_alphanumeric() || c == '-')
            });
            assert!(named, "{command} --help does not name {name}:\n{help}");
        }
    }
}

/// `--csv /dev/stdout` writes to the stdout the tool was given, whatever it
/// is: a pipe (it failed: the link `/proc/self/fd/1` names `pipe:[…]`, which
/// was taken for a path), or a file opened for appending, whose earlier
/// lines stay (a rename used to replace the file, losing them). The same
/// holds for `/dev/fd/1` and `/dev/stderr`.
#[test]
fn csv_to_dev_stdout_goes_to_the_stream_it_names() {
    let dir = tempfile::tempdir().unwrap();
    let probe = dir.path().join("p.exr");
    write_small_exr(&probe);
    let probe = probe.to_str().unwrap();
    for name in ["/dev/stdout", "/dev/fd/1", "/proc/self/fd/1"] {
        let out = polyomino(dir.path(), &["sample", probe, "-n", "3", "--csv", name]);
        assert!(
            out.status.success(),
            "{name} to a pipe: {}",
            stderr_of(&out)
        );
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            text.starts_with("x,y,z,pdf,r,g,b,weight\n"),
            "{name}: {text}"
        );
        assert_eq!(text.lines().count(), 4, "{name}: {text}");
    }
    let out = polyomino(
        dir.path(),
        &["sample", probe, "-n", "3", "--csv", "/dev/stderr"],
    );
    assert!(out.status.success(), "{}", stderr_of(&out));
    assert!(stderr_of(&out).contains("x,y,z,pdf,r,g,b,weight"));

    let log = dir.path().join("log.txt");
    std::fs::write(&log, "EXISTING LINE\n").unwrap();
    let append = std::fs::OpenOptions::new().append(true).open(&log).unwrap();
    let status = Command::new(env!("CARGO_BIN_EXE_polyomino"))
        .args(["sample", probe, "-n", "3", "--csv", "/dev/stdout"])
        .stdout(append)
        .status()
        .unwrap();
    assert!(status.success());
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(text.starts_with("EXISTING LINE\nx,y,z,pdf"), "{text}");
    assert_eq!(text.lines().count(), 5, "{text}");
    assert!(log.is_file());
}

/// Counts and sizes past what the analysis commands can hold are refused
/// before any work, not a panic (capacity overflow, exit 101) or an abort
/// (a failed allocation, exit 134); a filter so wide that its weights
/// vanish is refused instead of printing NaN.
#[test]
fn analysis_counts_past_their_limits_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let huge = "18446744073709551615";
    for (args, flag) in [
        (
            &[
                "spectrum",
                "--source",
                "white",
                "-n",
                "16",
                "--realisations",
                huge,
            ][..],
            "--realisations",
        ),
        (
            &[
                "spectrum",
                "--source",
                "white",
                "-n",
                "16",
                "--realisations",
                "4294967296",
            ],
            "--realisations",
        ),
        (&["zoneplate", "--size", "16", "--seeds", huge], "--seeds"),
        (
            &["spectrum", "--source", "white", "-n", "4194305"],
            "--points",
        ),
        (
            &["spectrum", "--source", "white", "--max-frequency", "2049"],
            "--max-frequency",
        ),
        (
            &["spectrum", "--source", "lloyd", "--lloyd-iterations", huge],
            "--lloyd-iterations",
        ),
        (
            &["optimize", "--check", "--patch-limit", "0"],
            "--patch-limit",
        ),
        (
            &[
                "tiling", "--patch", "0", "--size", "100000", "--png", "t.png",
            ],
            "--size",
        ),
    ] {
        let out = polyomino(d, args);
        assert_usage_error(&out, flag);
    }
    // A σ outside (0, 64] pixels is wrong on its own: a usage error (it
    // was exit 1, bad input, until session 38's CLI review).
    for sigma in ["1e20", "0", "-1", "nan", "inf", "64.5"] {
        let out = polyomino(
            d,
            &[
                "zoneplate",
                "--size",
                "16",
                "--seeds",
                "1",
                "--sigma",
                sigma,
            ],
        );
        assert_usage_error(&out, "--sigma");
    }
    // Panels of the largest size at every drawable level: too many pixels.
    let out = polyomino(
        d,
        &[
            "tiling", "--patch", "0", "--level", "0..=7", "--size", "16384", "--png", "t.png",
        ],
    );
    assert_bad_input(&out, &["pixels"]);
}

/// A Radiance probe as large as the documented limit (16k×8k, Poly Haven's
/// largest) is not refused by the image crate's default 512 MiB memory
/// limit: this one's pixels are cut short, and the error says so rather
/// than "Memory limit exceeded".
#[test]
fn a_large_hdr_probe_is_read_up_to_the_documented_limit() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("big.hdr");
    let mut bytes = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 8192 +X 16384\n".to_vec();
    bytes.extend(std::iter::repeat_n([128u8, 128, 128, 129], 1000).flatten());
    std::fs::write(&path, bytes).unwrap();
    let out = polyomino(dir.path(), &["sample", path.to_str().unwrap(), "-n", "4"]);
    assert_bad_input(&out, &["big.hdr"]);
    let err = stderr_of(&out);
    assert!(!err.to_lowercase().contains("memory limit"), "{err}");
    // Past the limit, the header's size is what the error names.
    std::fs::write(
        &path,
        b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 100000 +X 200000\n\x80\x80\x80\x81",
    )
    .unwrap();
    let out = polyomino(dir.path(), &["sample", path.to_str().unwrap(), "-n", "4"]);
    assert_bad_input(&out, &["big.hdr", "200000×100000", "limit"]);
}
