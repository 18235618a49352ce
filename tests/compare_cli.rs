//! `polyomino compare` through the binary on a tiny scene (16×16 film, the
//! 512-wide courtyard probe): the CSV's header and row count, finite errors,
//! the plots and crops, the reference cache (hit on a second run without a
//! re-render, miss when --reference-spp changes), error falling with spp,
//! `--replot` from the CSV alone, and one-line exit-1 errors for bad inputs
//! before anything is rendered.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const HEADER: &str = "scene,probe,sampler,spp,seed,rmse,relmse,seconds,rays";

fn probe() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/probes/courtyard-512.hdr")
}

/// A diffuse sphere on a plane, 16×16, lit by the courtyard.
fn tiny_scene(dir: &Path) -> PathBuf {
    let path = dir.join("tiny.toml");
    let text = format!(
        r#"[camera]
eye = [0.0, 1.2, 3.0]
target = [0.0, 0.4, 0.0]
fov = 40

[film]
width = 16
height = 16

[environment]
probe = "{}"

[[sphere]]
center = [0.0, 0.5, 0.0]
radius = 0.5
albedo = [0.7, 0.7, 0.7]

[[plane]]
size = 10
albedo = [0.5, 0.5, 0.5]

[render]
env_samples = 4
"#,
        probe().display()
    );
    std::fs::write(&path, text).unwrap();
    path
}

fn compare(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_polyomino"))
        .arg("compare")
        .args(args)
        .output()
        .expect("the binary runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// (sampler, spp, seed, rmse, relmse, seconds, rays) of each CSV row.
fn rows(csv: &str) -> Vec<(String, u32, u64, f64, f64, f64, u64)> {
    csv.lines()
        .skip(1)
        .map(|line| {
            let f: Vec<&str> = line.split(',').collect();
            assert_eq!(f.len(), 9, "{line}");
            assert_eq!((f[0], f[1]), ("tiny", "courtyard-512.hdr"), "{line}");
            (
                f[2].to_owned(),
                f[3].parse().unwrap(),
                f[4].parse().unwrap(),
                f[5].parse().unwrap(),
                f[6].parse().unwrap(),
                f[7].parse().unwrap(),
                f[8].parse().unwrap(),
            )
        })
        .collect()
}

#[test]
fn tiny_run_writes_results_and_caches_the_reference() {
    let dir = tempfile::tempdir().unwrap();
    let scene = tiny_scene(dir.path());
    let out = dir.path().join("out");
    let out_s = out.to_str().unwrap();
    let base = [
        scene.to_str().unwrap(),
        "--spp",
        "1,4",
        "--seeds",
        "2",
        "--direct-only",
        "--out",
        out_s,
        "--crop-spp",
        "4",
    ];
    let first = compare(&[&base[..], &["--reference-spp", "64"]].concat());
    assert!(first.status.success(), "{}", stderr(&first));
    let text = stdout(&first);
    assert!(
        text.contains("reference: rendering (no cached reference"),
        "{text}"
    );

    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    assert_eq!(csv.lines().next(), Some(HEADER));
    let rows = rows(&csv);
    assert_eq!(rows.len(), 4 * 2 * 2, "{csv}");
    for sampler in ["polyomino", "jitter", "independent", "sobol"] {
        for spp in [1, 4] {
            for seed in [0, 1] {
                let n = rows
                    .iter()
                    .filter(|r| r.0 == sampler && r.1 == spp && r.2 == seed)
                    .count();
                assert_eq!(n, 1, "{sampler} {spp} {seed}");
            }
        }
    }
    for r in &rows {
        assert!(r.3.is_finite() && r.3 > 0.0, "rmse {r:?}");
        assert!(r.4.is_finite() && r.4 > 0.0, "relmse {r:?}");
        assert!(r.5 > 0.0, "seconds {r:?}");
        // At least one camera ray per pixel sample.
        assert!(r.6 >= 256 * u64::from(r.1), "rays {r:?}");
    }
    for png in ["error-vs-spp.png", "error-vs-time.png", "crops-4spp.png"] {
        let image = image::open(out.join(png)).unwrap_or_else(|e| panic!("{png}: {e}"));
        assert!(image.width() > 100 && image.height() > 50, "{png}");
    }
    // The same plots as SVG, with a legend entry per sampler.
    for svg in ["error-vs-spp.svg", "error-vs-time.svg"] {
        let text = std::fs::read_to_string(out.join(svg)).unwrap_or_else(|e| panic!("{svg}: {e}"));
        assert!(
            text.starts_with("<svg") && text.trim_end().ends_with("</svg>"),
            "{svg}"
        );
        for sampler in ["polyomino", "jitter"] {
            let label = text
                .split("<text")
                .skip(1)
                .filter_map(|t| Some(t[t.find('>')? + 1..t.find("</text>")?].trim()))
                .any(|t| t == sampler);
            assert!(label, "{svg}: no legend entry {sampler}");
        }
    }
    let reference = out.join("reference.exr");
    let mtime = std::fs::metadata(&reference).unwrap().modified().unwrap();
    let record = std::fs::read_to_string(out.join("reference.toml")).unwrap();
    assert!(record.contains("spp = 64"), "{record}");
    // Two halves of 32 spp beside their mean, and the noise they show,
    // which the errors leave out.
    for half in ["reference-a.exr", "reference-b.exr"] {
        assert!(out.join(half).is_file(), "{half}");
    }
    let noise = text
        .lines()
        .find_map(|l| l.strip_prefix("reference: its own noise, RMSE "))
        .unwrap_or_else(|| panic!("no noise line:\n{text}"));
    let noise: f64 = noise.split_whitespace().next().unwrap().parse().unwrap();
    assert!(noise > 0.0 && noise < rows.iter().map(|r| r.3).fold(f64::INFINITY, f64::min));

    let second = compare(&[&base[..], &["--reference-spp", "64"]].concat());
    assert!(second.status.success(), "{}", stderr(&second));
    let text = stdout(&second);
    assert!(text.contains("reference: cached"), "{text}");
    assert!(!text.contains("reference: rendering"), "{text}");
    assert_eq!(
        std::fs::metadata(&reference).unwrap().modified().unwrap(),
        mtime,
        "a cached reference was rewritten"
    );

    let third = compare(&[&base[..], &["--reference-spp", "32"]].concat());
    assert!(third.status.success(), "{}", stderr(&third));
    let text = stdout(&third);
    assert!(
        text.contains("reference: rendering (parameters changed: spp 64 → 32"),
        "{text}"
    );
    let record = std::fs::read_to_string(out.join("reference.toml")).unwrap();
    assert!(record.contains("spp = 32"), "{record}");
}

/// The cached reference is keyed on what the scene loads, not only on the
/// scene file: an edited MTL (or OBJ) renders it again. Before, only the
/// scene file was hashed, and a reference of the old material was reused.
#[test]
fn an_edited_mtl_renders_the_reference_again() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("quad.obj"),
        "mtllib m.mtl\nv -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nusemtl a\nf 1 4 3 2\n",
    )
    .unwrap();
    std::fs::write(d.join("m.mtl"), "newmtl a\nKd 0.5 0.5 0.5\n").unwrap();
    let scene = d.join("quad.toml");
    std::fs::write(
        &scene,
        "[camera]\neye = [0, 2, 2]\ntarget = [0, 0, 0]\n[film]\nwidth = 8\nheight = 8\n\
         [environment]\nconstant = [1, 1, 1]\n[[mesh]]\nobj = \"quad.obj\"\n",
    )
    .unwrap();
    let out = d.join("out");
    let args = [
        scene.to_str().unwrap(),
        "--samplers",
        "independent",
        "--spp",
        "1",
        "--seeds",
        "1",
        "--reference-spp",
        "4",
        "--direct-only",
        "--out",
        out.to_str().unwrap(),
    ];
    let run = |expect: &str| {
        let o = compare(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(stdout(&o).contains(expect), "{expect}: {}", stdout(&o));
    };
    run("reference: rendering (no cached reference");
    run("reference: cached");
    std::fs::write(d.join("m.mtl"), "newmtl a\nKd 0.8 0.2 0.2\n").unwrap();
    run("reference: rendering (parameters changed: geometry_hash");
}

#[test]
fn independent_error_falls_with_spp() {
    let dir = tempfile::tempdir().unwrap();
    let scene = tiny_scene(dir.path());
    let out = dir.path().join("out");
    let o = compare(&[
        scene.to_str().unwrap(),
        "--samplers",
        "independent",
        "--spp",
        "1,16",
        "--seeds",
        "4",
        "--reference-spp",
        "256",
        "--direct-only",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = rows(&std::fs::read_to_string(out.join("results.csv")).unwrap());
    let mean = |spp: u32| {
        let v: Vec<f64> = rows.iter().filter(|r| r.1 == spp).map(|r| r.3).collect();
        assert_eq!(v.len(), 4);
        v.iter().sum::<f64>() / 4.0
    };
    let (one, sixteen) = (mean(1), mean(16));
    // Monte Carlo: RMSE ∝ 1/√spp, so about a quarter (plus the reference's
    // own noise); half is a wide margin.
    assert!(sixteen < 0.5 * one, "1 spp {one}, 16 spp {sixteen}");
}

#[test]
fn bad_inputs_exit_1_with_a_one_line_cause_before_rendering() {
    let dir = tempfile::tempdir().unwrap();
    let scene = tiny_scene(dir.path());
    let scene_s = scene.to_str().unwrap();
    let out = dir.path().join("out");
    let out_s = out.to_str().unwrap();
    let file = dir.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let not_a_dir = file.join("sub");
    let missing = dir.path().join("missing.toml");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec![missing.to_str().unwrap(), "--out", out_s],
            "missing.toml",
        ),
        (
            vec![scene_s, "--out", not_a_dir.to_str().unwrap()],
            "a-file",
        ),
    ];
    // Values a flag cannot take are usage errors (exit 2), as clap words
    // them; nothing is rendered either.
    let usage: Vec<(Vec<&str>, &str)> = vec![
        (
            vec![scene_s, "--samplers", "polyomino,halton", "--out", out_s],
            "halton",
        ),
        (vec![scene_s, "--spp", "1,0", "--out", out_s], "--spp"),
        (vec![scene_s, "--spp", "4,x", "--out", out_s], "\"x\""),
        (vec![scene_s, "--seeds", "0", "--out", out_s], "--seeds"),
        (
            vec![scene_s, "--reference-spp", "0", "--out", out_s],
            "--reference-spp",
        ),
        (vec![scene_s, "--width", "0", "--out", out_s], "--width"),
        (
            vec![scene_s, "--height", "20000", "--out", out_s],
            "--height",
        ),
    ];
    for (args, cause) in usage {
        let o = compare(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(cause), "{args:?}: {err}");
        assert!(!out.join("reference.exr").exists(), "{args:?} rendered");
    }
    for (args, cause) in cases {
        let o = compare(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(cause), "{args:?}: {err}");
        assert!(
            !out.join("reference.exr").exists(),
            "{args:?} rendered before failing"
        );
        assert!(!stdout(&o).contains("reference:"), "{args:?}");
    }
}

/// `--replot` redraws the plots from results.csv alone: the same bytes as
/// the run that wrote it, the tables printed again, nothing rendered; with
/// no results.csv, or a broken one, it fails naming the file.
#[test]
fn replot_redraws_the_plots_from_the_csv_alone() {
    let dir = tempfile::tempdir().unwrap();
    let scene = tiny_scene(dir.path());
    let out = dir.path().join("out");
    let (scene_s, out_s) = (scene.to_str().unwrap(), out.to_str().unwrap());
    let run = compare(&[
        scene_s,
        "--spp",
        "1,4",
        "--seeds",
        "2",
        "--direct-only",
        "--reference-spp",
        "16",
        "--out",
        out_s,
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    let plots = [
        "error-vs-spp.png",
        "error-vs-spp.svg",
        "error-vs-time.png",
        "error-vs-time.svg",
    ];
    let before: Vec<Vec<u8>> = plots
        .iter()
        .map(|p| std::fs::read(out.join(p)).unwrap())
        .collect();
    for p in plots {
        std::fs::remove_file(out.join(p)).unwrap();
    }
    let reference = std::fs::metadata(out.join("reference.exr"))
        .unwrap()
        .modified()
        .unwrap();
    let replot = compare(&[scene_s, "--replot", "--out", out_s]);
    assert!(replot.status.success(), "{}", stderr(&replot));
    for (p, bytes) in plots.iter().zip(&before) {
        assert!(std::fs::read(out.join(p)).unwrap() == *bytes, "{p} differs");
    }
    let text = stdout(&replot);
    assert!(text.contains("RMSE / other sampler's RMSE"), "{text}");
    assert!(!text.contains("reference:"), "{text}");
    // With 2 seeds every equal-spp ratio has a standard error: the ratio
    // table's rows (after its header) read `spp  r ± e ...`.
    let table: Vec<&str> = text
        .lines()
        .skip_while(|l| !l.contains("RMSE / other sampler's RMSE"))
        .skip(2)
        .take(2)
        .collect();
    assert_eq!(table.len(), 2, "{text}");
    for line in table {
        let first = line
            .split_whitespace()
            .nth(1)
            .zip(line.split_whitespace().nth(3));
        let (ratio, error) = first.unwrap_or_else(|| panic!("{line}"));
        let (ratio, error): (f64, f64) = (ratio.parse().unwrap(), error.parse().unwrap());
        assert!(ratio > 0.0 && error.is_finite() && error >= 0.0, "{line}");
        assert!(line.contains(" ± "), "{line}");
    }
    assert_eq!(
        std::fs::metadata(out.join("reference.exr"))
            .unwrap()
            .modified()
            .unwrap(),
        reference
    );

    std::fs::write(out.join("results.csv"), "scene,probe\n").unwrap();
    let broken = compare(&[scene_s, "--replot", "--out", out_s]);
    assert_eq!(broken.status.code(), Some(1));
    assert!(
        stderr(&broken).contains("results.csv"),
        "{}",
        stderr(&broken)
    );
    std::fs::remove_file(out.join("results.csv")).unwrap();
    let missing = compare(&[scene_s, "--replot", "--out", out_s]);
    assert_eq!(missing.status.code(), Some(1));
    assert!(
        stderr(&missing).contains("results.csv"),
        "{}",
        stderr(&missing)
    );
}

/// A sky of 3e38, near f32's largest value, four samples a pixel: every
/// pixel of the render and of the reference is exactly that radiance, so
/// the error is 0. Until session 38 the film summed in f32 (the render's
/// pixels infinite) and so did the reference's mean of its halves, and the
/// run stopped with exit 1 on a non-finite error.
#[test]
fn a_sky_near_f32s_largest_value_compares_with_no_error() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("bright.toml");
    std::fs::write(
        &scene,
        "[camera]\neye = [0, 1, 4]\ntarget = [0, 0, 0]\n[film]\nwidth = 8\nheight = 8\n\
         [environment]\nconstant = [3e38, 3e38, 3e38]\n",
    )
    .unwrap();
    let out = dir.path().join("out");
    let o = compare(&[
        scene.to_str().unwrap(),
        "--samplers",
        "jitter",
        "--spp",
        "4",
        "--reference-spp",
        "2",
        "--seeds",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let row = csv.lines().nth(1).expect("one result row");
    println!("{}\n{row}", csv.lines().next().unwrap());
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let fields: Vec<&str> = row.split(',').collect();
    let rmse = header
        .iter()
        .position(|&h| h == "rmse")
        .expect("an rmse column");
    assert_eq!(fields[rmse].parse::<f64>().unwrap(), 0.0, "{row}");
}
