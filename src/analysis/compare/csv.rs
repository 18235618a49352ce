//! `results.csv` of a comparison: one row per render with exactly the
//! columns [`HEADER`], fields quoted (RFC 4180) only when they contain a
//! comma, quote or line break, floats in Rust's shortest round-trip form.
//! Written atomically through [`crate::render::film::write_atomically`].

use super::CompareError;
use super::runner::Run;
use crate::render::film;
use std::path::Path;

/// The header line, without its newline.
pub const HEADER: &str = "scene,probe,sampler,spp,seed,rmse,relmse,seconds,rays";

fn field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_owned()
    }
}

/// The CSV text of `runs` of scene `scene` lit by `probe`.
pub fn to_csv(scene: &str, probe: &str, runs: &[Run]) -> String {
    let mut out = String::with_capacity(64 * (runs.len() + 1));
    out.push_str(HEADER);
    out.push('\n');
    let (scene, probe) = (field(scene), field(probe));
    for r in runs {
        out.push_str(&format!(
            "{scene},{probe},{},{},{},{},{},{},{}\n",
            field(&r.sampler),
            r.spp,
            r.seed,
            r.rmse,
            r.relmse,
            r.seconds,
            r.rays
        ));
    }
    out
}

/// Writes [`to_csv`] to `path` atomically.
pub fn write_csv(path: &Path, scene: &str, probe: &str, runs: &[Run]) -> Result<(), CompareError> {
    let text = to_csv(scene, probe, runs);
    film::write_atomically(path, |tmp| {
        std::fs::write(tmp, &text).map_err(|e| CompareError::Write {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_then_one_row_per_run_with_quoting() {
        let runs = vec![
            Run {
                sampler: "jitter".into(),
                spp: 4,
                seed: 1,
                rmse: 0.25,
                relmse: 1e-3,
                seconds: 1.5,
                rays: 1234,
            },
            Run {
                sampler: "sobol".into(),
                spp: 16,
                seed: 0,
                rmse: 0.125,
                relmse: 2.0,
                seconds: 0.5,
                rays: 7,
            },
        ];
        let text = to_csv("validation", "probes/a,b \"x\".exr", &runs);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3);
        assert_eq!(lines[0], HEADER);
        assert_eq!(
            lines[1],
            "validation,\"probes/a,b \"\"x\"\".exr\",jitter,4,1,0.25,0.001,1.5,1234"
        );
        assert!(
            lines[2].ends_with(",sobol,16,0,0.125,2,0.5,7"),
            "{}",
            lines[2]
        );
    }

    #[test]
    fn written_file_has_the_text() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("results.csv");
        write_csv(&path, "s", "p", &[]).unwrap();
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            format!("{HEADER}\n")
        );
    }
}
