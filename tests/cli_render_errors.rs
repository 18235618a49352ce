//! Drives `polyomino render` with bad scene files, bad flags and
//! unwritable outputs, and checks issue 8's error contract (see
//! `cli_errors.rs`): each error names the file, key or flag, and its cause.

mod cli;

use cli::*;
use std::path::Path;
use std::process::Output;

/// The warning line of a successful run (exit 0) that names `file`.
fn warning_naming(out: &Output, file: &str) -> String {
    let err = stderr_of(out);
    assert_eq!(out.status.code(), Some(0), "{err}");
    err.lines()
        .find(|l| l.starts_with("polyomino: warning:") && l.contains(file))
        .unwrap_or_else(|| panic!("no warning names {file}:\n{err}"))
        .to_string()
}

#[test]
fn render_missing_scene_file_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let out = polyomino(dir.path(), &["render", "no-such-scene.toml"]);
    assert_bad_input(&out, &["no-such-scene.toml", "No such file"]);
}

/// A scene path that is a device or a directory is refused at once: from
/// /dev/zero the loader read 16.7 GB before it failed.
#[test]
fn render_scene_that_is_not_a_file_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = polyomino(dir.path(), &["render", "/dev/zero"]);
    assert_bad_input(&out, &["/dev/zero", "not a regular file"]);
    let out = polyomino(dir.path(), &["render", "."]);
    assert_bad_input(&out, &["a directory, not a file"]);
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
    assert_usage_error(&out, "halton");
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

/// A mesh or probe path that names a directory is reported as a directory,
/// not as a file that "does not exist" (it does).
#[test]
fn render_scene_naming_a_directory_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir(d.join("meshes")).unwrap();
    let text =
        format!("{SCENE_HEAD}[environment]\nconstant = [1, 1, 1]\n[[mesh]]\nobj = \"meshes\"\n");
    write(d, "mesh.toml", text.as_bytes());
    let out = polyomino(d, &["render", "mesh.toml"]);
    assert_bad_input(&out, &["mesh.toml", "mesh[0].obj", "is a directory"]);
    let text = format!("{SCENE_HEAD}[environment]\nprobe = \"meshes\"\n");
    write(d, "probe.toml", text.as_bytes());
    let out = polyomino(d, &["render", "probe.toml"]);
    assert_bad_input(&out, &["probe.toml", "environment.probe", "is a directory"]);
}

/// An OBJ that adds no triangle (empty, or only degenerate faces) is worth
/// a warning that names it: the render otherwise shows only the probe.
#[test]
fn render_warns_about_an_obj_without_triangles() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(d, "empty.obj", b"# nothing here\nv 0 0 0\n");
    let text =
        format!("{SCENE_HEAD}[environment]\nconstant = [1, 1, 1]\n[[mesh]]\nobj = \"empty.obj\"\n");
    write(d, "empty.toml", text.as_bytes());
    let out = polyomino(
        d,
        &[
            "render",
            "empty.toml",
            "--spp",
            "1",
            "--out",
            "o.exr",
            "--png",
            "o.png",
        ],
    );
    let warning = warning_naming(&out, "empty.obj");
    assert!(warning.contains("no triangles"), "{warning}");
}

/// An MTL that cannot be loaded is named in the warning, not only the OBJ
/// that asks for it (a user must know which file to fix).
#[test]
fn render_warning_about_a_missing_mtl_names_it() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(
        d,
        "tri.obj",
        b"mtllib looks.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n",
    );
    let text =
        format!("{SCENE_HEAD}[environment]\nconstant = [1, 1, 1]\n[[mesh]]\nobj = \"tri.obj\"\n");
    write(d, "tri.toml", text.as_bytes());
    let out = polyomino(
        d,
        &[
            "render", "tri.toml", "--spp", "1", "--out", "o.exr", "--png", "o.png",
        ],
    );
    let warning = warning_naming(&out, "tri.obj");
    assert!(warning.contains("looks.mtl"), "{warning}");
}

/// MTL colours tobj cannot read on its own: `Kd 0.8` (one value for all
/// three channels, as the MTL specification allows) made the render panic
/// (exit 101); it renders, and an empty `Kd` is a warning that names the
/// MTL and its line, with the grey default.
#[test]
fn mtl_colours_with_fewer_than_three_values_do_not_crash() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let obj = b"mtllib looks.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n";
    write(d, "tri.obj", obj);
    let text =
        format!("{SCENE_HEAD}[environment]\nconstant = [1, 1, 1]\n[[mesh]]\nobj = \"tri.obj\"\n");
    write(d, "tri.toml", text.as_bytes());
    let render = || {
        polyomino(
            d,
            &[
                "render", "tri.toml", "--spp", "1", "--out", "o.exr", "--png", "o.png",
            ],
        )
    };
    write(d, "looks.mtl", b"newmtl red\nKd 0.8\nKa 0\nKs 0.1\n");
    let out = render();
    let err = stderr_of(&out);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(!err.contains("warning"), "{err}");
    write(d, "looks.mtl", b"newmtl red\n\nKd\n");
    let out = render();
    let warning = warning_naming(&out, "tri.obj");
    assert!(
        warning.contains("looks.mtl: line 3: `Kd` takes 1 or 3 numbers, found 0"),
        "{warning}"
    );
}

/// `--out` writes OpenEXR and `--png` writes PNG, whatever the name says:
/// `--out x.png` wrote EXR bytes into a file named .png. A name whose
/// extension is another format is a usage error, before any work.
#[test]
fn render_outputs_with_the_wrong_extension_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let text = format!("{SCENE_HEAD}[environment]\nconstant = [1, 1, 1]\n");
    write(d, "ok.toml", text.as_bytes());
    let out = polyomino(
        d,
        &["render", "ok.toml", "--out", "x.png", "--png", "y.png"],
    );
    assert_usage_error(&out, "--out");
    assert!(stderr_of(&out).contains(".exr"), "{}", stderr_of(&out));
    let out = polyomino(
        d,
        &["render", "ok.toml", "--out", "x.exr", "--png", "y.jpg"],
    );
    assert_usage_error(&out, "--png");
    assert!(stderr_of(&out).contains(".png"), "{}", stderr_of(&out));
    let out = polyomino(d, &["sample", "x.exr", "-n", "4", "--png", "y.exr"]);
    assert_usage_error(&out, "--png");
    assert!(!d.join("x.exr").exists() && !d.join("x.png").exists());
    // Upper-case extensions and names without one are fine.
    let out = polyomino(
        d,
        &[
            "render", "ok.toml", "--spp", "1", "--out", "X.EXR", "--png", "picture",
        ],
    );
    assert_eq!(out.status.code(), Some(0), "{}", stderr_of(&out));
}

/// `render.env_samples` out of range is an error naming the scene file and
/// the key; `--env-samples` out of range is a usage error naming the flag.
/// (Both were reported by the integrator as a bare `env_samples`.)
#[test]
fn env_samples_out_of_range_are_named_where_they_come_from() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for bad in ["0", "5000"] {
        let text = format!(
            "{SCENE_HEAD}[environment]\nconstant = [1, 1, 1]\n[render]\nenv_samples = {bad}\n"
        );
        write(d, "env.toml", text.as_bytes());
        let out = polyomino(
            d,
            &["render", "env.toml", "--out", "o.exr", "--png", "o.png"],
        );
        assert_bad_input(&out, &["env.toml", "render.env_samples", bad]);
    }
    let text = format!("{SCENE_HEAD}[environment]\nconstant = [1, 1, 1]\n");
    write(d, "ok.toml", text.as_bytes());
    for bad in ["0", "5000"] {
        let out = polyomino(d, &["render", "ok.toml", "--env-samples", bad]);
        assert_usage_error(&out, "--env-samples");
    }
}

/// `--threads` past what any machine has is a usage error, not an attempt
/// to start that many threads.
#[test]
fn render_threads_are_bounded() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let text = format!("{SCENE_HEAD}[environment]\nconstant = [1, 1, 1]\n");
    write(d, "ok.toml", text.as_bytes());
    for bad in ["0", "100000"] {
        let out = polyomino(d, &["render", "ok.toml", "--threads", bad]);
        assert_usage_error(&out, "--threads");
    }
}

/// A flag outside its fixed range is a usage error (exit 2) in `render`
/// and `compare` alike: `render --spp 0` and `compare --threads 0` or
/// `--env-samples 0` were bad input (exit 1) while `render --threads 0`
/// was a usage error (a user review).
#[test]
fn out_of_range_counts_are_usage_errors_in_render_and_compare() {
    let dir = tempfile::tempdir().unwrap();
    for (args, flag) in [
        (&["render", "s.toml", "--spp", "0"][..], "--spp"),
        (&["compare", "s.toml", "--threads", "0"], "--threads"),
        (&["compare", "s.toml", "--threads", "5000"], "--threads"),
        (
            &["compare", "s.toml", "--env-samples", "0"],
            "--env-samples",
        ),
        (
            &["compare", "s.toml", "--env-samples", "1025"],
            "--env-samples",
        ),
        (&["compare", "s.toml", "--max-depth", "0"], "--max-depth"),
    ] {
        let out = polyomino(dir.path(), args);
        assert_usage_error(&out, flag);
    }
}

/// Directories that refuse new files, for the read-only output tests: a
/// temporary directory made read-only (skipped when this process may write
/// it anyway, as root may), and `/sys`, which refuses a new file even to
/// root. Each is checked to refuse one first; at least one must be found.
#[cfg(unix)]
fn read_only_dirs(scratch: &std::path::Path) -> Vec<std::path::PathBuf> {
    use std::os::unix::fs::PermissionsExt;
    let locked = scratch.join("locked");
    std::fs::create_dir(&locked).unwrap();
    std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o555)).unwrap();
    let refuses = |dir: &std::path::Path| {
        let probe = dir.join("polyomino-write-probe");
        let refused = std::fs::File::create(&probe).is_err();
        if !refused {
            let _ = std::fs::remove_file(&probe);
        }
        refused
    };
    let dirs: Vec<_> = [locked, "/sys".into()]
        .into_iter()
        .filter(|d| d.is_dir() && refuses(d))
        .collect();
    assert!(!dirs.is_empty(), "no read-only directory to test with");
    dirs
}

/// An output in a read-only directory is a bad input named before anything
/// is rendered (the scene is broken too, and its error must not come
/// first), for `render`'s EXR and PNG and `sample`'s CSV and PNG.
#[cfg(unix)]
#[test]
fn outputs_in_read_only_directories_fail_before_work() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_small_exr(&d.join("p.exr"));
    for ro in read_only_dirs(d) {
        for (flag, file) in [("--out", "x.exr"), ("--png", "x.png")] {
            let target = ro.join(file).display().to_string();
            let out = polyomino(d, &["render", "no-such-scene.toml", flag, &target]);
            assert_bad_input(&out, &[&target]);
        }
        for (flag, file) in [("--csv", "x.csv"), ("--png", "x.png")] {
            let target = ro.join(file).display().to_string();
            let out = polyomino(
                d,
                &["sample", "p.exr", "-n", "100000000000000", flag, &target],
            );
            assert_bad_input(&out, &[&target]);
        }
    }
    // Let the temporary directory be removed.
    use std::os::unix::fs::PermissionsExt;
    let _ = std::fs::set_permissions(d.join("locked"), std::fs::Permissions::from_mode(0o755));
}

/// A render killed mid-run (SIGKILL, which no handler can tidy up after)
/// leaves the outputs that stood before it exactly as they were, and no
/// temporary file beside them: nothing is opened at the outputs' paths
/// until the image is finished.
#[test]
fn a_render_killed_mid_run_leaves_the_old_outputs_whole() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scene = "[camera]\neye = [0, 1, 4]\ntarget = [0, 0, 0]\n[film]\nwidth = 256\n\
                 height = 256\n[environment]\nconstant = [1, 1, 1]\n\
                 [[sphere]]\ncenter = [0, 0, 0]\nradius = 1\n";
    write(d, "long.toml", scene.as_bytes());
    let old_exr = write(d, "out.exr", b"the previous EXR");
    let old_png = write(d, "out.png", b"the previous PNG");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_polyomino"))
        .args([
            "render",
            "long.toml",
            "--spp",
            "1000000",
            "--out",
            "out.exr",
            "--png",
            "out.png",
        ])
        .current_dir(d)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the polyomino binary runs");
    std::thread::sleep(std::time::Duration::from_millis(1500));
    // Still rendering (a million samples per pixel), so the kill lands
    // mid-run and not after a failure.
    let early = child.try_wait().expect("the child can be waited on");
    child.kill().expect("the child can be killed");
    let status = child.wait().expect("the child can be waited on");
    let mut err = String::new();
    use std::io::Read;
    let _ = child.stderr.take().map(|mut s| s.read_to_string(&mut err));
    assert!(early.is_none(), "ended before the kill: {early:?}\n{err}");
    assert_eq!(status.code(), None, "{err}");
    assert_eq!(std::fs::read(&old_exr).unwrap(), b"the previous EXR");
    assert_eq!(std::fs::read(&old_png).unwrap(), b"the previous PNG");
    let mut names: Vec<_> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["long.toml", "out.exr", "out.png"]);
}

/// A scene whose triangles would pass the renderer's limit is refused with
/// the count before any is made: each `[[sphere]]` is 65,024 triangles and
/// about 25 MB, and a thousand of them made obvhs's BVH build panic on a
/// failed allocation (exit 101) or the process be killed (session 38's CLI
/// review).
#[test]
fn render_scene_past_the_triangle_limit_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = format!("{SCENE_HEAD}[environment]\nconstant = [1, 1, 1]\n");
    for i in 0..600 {
        text.push_str(&format!("[[sphere]]\ncenter = [{i}, 0, 0]\nradius = 0.4\n"));
    }
    std::fs::write(dir.path().join("balls.toml"), text).unwrap();
    let out = polyomino(dir.path(), &["render", "balls.toml"]);
    assert_bad_input(&out, &["balls.toml", "39014400 triangles", "limit"]);
}

/// A scene's `render.sampler` that names no sampler is bad input naming the
/// key, before the probe is loaded (it was refused only when the
/// environment was built, without naming the key; session 38's CLI
/// review); `uniform` and `cosine` exist only for a constant environment.
#[test]
fn render_scene_with_unknown_sampler_names_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!(
        "{SCENE_HEAD}[environment]\nconstant = [1, 1, 1]\n[render]\nsampler = \"nosuch\"\n"
    );
    std::fs::write(dir.path().join("s.toml"), text).unwrap();
    let out = polyomino(dir.path(), &["render", "s.toml"]);
    assert_bad_input(&out, &["s.toml", "render.sampler", "nosuch", "jitter"]);
    // A probe that is not there: the sampler is named first.
    let text = format!(
        "{SCENE_HEAD}[environment]\nprobe = \"missing.exr\"\n[render]\nsampler = \"cosine\"\n"
    );
    std::fs::write(dir.path().join("p.toml"), text).unwrap();
    let out = polyomino(dir.path(), &["render", "p.toml"]);
    assert_bad_input(
        &out,
        &["p.toml", "render.sampler", "cosine", "constant environment"],
    );
}
