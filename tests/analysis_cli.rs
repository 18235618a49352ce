//! `polyomino spectrum` end to end: the JSON parses and holds every metric for
//! every source (the polyomino sampler included), the files are written, and
//! an unwritable output fails before the analysis.

use polyomino::analysis::report::METRIC_FIELDS;
use std::process::Command;

fn spectrum(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_polyomino"))
        .arg("spectrum")
        .args(args)
        .output()
        .expect("run polyomino spectrum")
}

#[test]
fn json_lists_every_metric_for_every_source() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let run = spectrum(&[
        "--source",
        "all",
        "-n",
        "256",
        "--realisations",
        "2",
        "--lloyd-iterations",
        "3",
        "--max-frequency",
        "48",
        "--out",
        out,
        "--json",
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&run.stdout).expect("valid JSON");
    assert_eq!(json["points"], 256);
    assert_eq!(json["realisations"], 2);
    let sources = json["sources"].as_array().unwrap();
    let names: Vec<&str> = sources
        .iter()
        .map(|s| s["source"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "polyomino",
            "polyomino-density",
            "white",
            "jitter",
            "sobol",
            "lloyd",
            "ccvt"
        ]
    );
    for s in sources {
        let object = s.as_object().unwrap();
        for field in METRIC_FIELDS {
            assert!(object.contains_key(field), "{field} missing in {s}");
        }
        assert!(s["min_distance"].as_f64().unwrap() >= 0.0);
        assert!(s["max_peak"].as_f64().unwrap() > 0.0);
        assert_eq!(s["max_frequency"], 48);
        let name = s["source"].as_str().unwrap();
        for file in [
            format!("{name}-periodogram.png"),
            format!("{name}-points.png"),
            format!("{name}-radial.csv"),
        ] {
            assert!(dir.path().join(&file).is_file(), "{file} not written");
        }
        let csv = std::fs::read_to_string(dir.path().join(format!("{name}-radial.csv"))).unwrap();
        assert_eq!(csv.lines().count(), 1 + 48, "one row per annulus");
    }
    assert!(dir.path().join("radial.png").is_file());
    let svg = std::fs::read_to_string(dir.path().join("radial.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("<polyline"));
}

#[test]
fn polyomino_source_is_analysed() {
    let dir = tempfile::tempdir().unwrap();
    let run = spectrum(&[
        "--source",
        "polyomino",
        "-n",
        "1024",
        "--realisations",
        "4",
        "--max-frequency",
        "64",
        "--out",
        dir.path().to_str().unwrap(),
        "--json",
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&run.stdout).expect("valid JSON");
    let text = json.to_string();
    assert!(text.contains("polyomino"), "{text}");
    assert!(dir.path().join("polyomino-periodogram.png").is_file());
}

#[test]
fn table_is_printed_without_json() {
    let dir = tempfile::tempdir().unwrap();
    let run = spectrum(&[
        "--source",
        "jitter",
        "-n",
        "64",
        "--realisations",
        "2",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(run.status.success());
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(stdout.lines().next().unwrap().starts_with("source"));
    assert!(stdout.contains("jitter"));
}

/// An output that cannot be written fails before the analysis, with exit
/// code 1 and a message naming it, and nothing else is written.
#[test]
fn an_unwritable_output_fails_before_any_analysis() {
    for blocked in ["radial.svg", "lloyd-points.png"] {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir(dir.path().join(blocked)).unwrap();
        let run = spectrum(&[
            "--source",
            "lloyd",
            "-n",
            "256",
            "--realisations",
            "2",
            "--out",
            dir.path().to_str().unwrap(),
        ]);
        assert_eq!(run.status.code(), Some(1), "{blocked}");
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert!(stderr.contains(blocked), "{blocked}: {stderr}");
        assert!(run.stdout.is_empty(), "{blocked}: the analysis ran");
        let written: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(written.len(), 1, "{blocked}: {written:?}");
    }
}

/// A source that cannot make sets of `-n` points fails before any source
/// runs and before the output directory is made: `--source all -n 1000`
/// wrote the polyomino and white-noise files and then failed at jitter (not
/// a square), and a CCVT of more sites than its memory bound aborted.
#[test]
fn a_source_that_cannot_take_n_fails_before_any_work() {
    for (source, n, needle) in [
        ("all", "1000", "jitter"),
        ("sobol", "70000", "2^16"),
        ("ccvt", "40000", "MAX_CCVT_CAPACITY_POINTS"),
        ("lloyd", "4000000", "MAX_LLOYD_RASTER"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("sp");
        let run = spectrum(&[
            "--source",
            source,
            "-n",
            n,
            "--realisations",
            "1",
            "--max-frequency",
            "4",
            "--out",
            out.to_str().unwrap(),
        ]);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(1), "{source} -n {n}: {stderr}");
        assert!(stderr.contains(needle), "{source} -n {n}: {stderr}");
        assert!(!out.exists(), "{source} -n {n}: outputs were made");
    }
}
