//! `results.csv` of a comparison: one row per render with exactly the
//! columns [`HEADER`], fields quoted (RFC 4180) only when they contain a
//! comma, quote or line break, floats in Rust's shortest round-trip form.
//! Written atomically through [`crate::render::film::write_atomically`],
//! and read back by [`from_csv`] for `polyomino compare --replot`.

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
    Ok(film::write_bytes_atomically(path, text.as_bytes())?)
}

/// A `results.csv` read back: the scene and probe of its first row, and
/// its runs in file order.
#[derive(Clone, Debug, PartialEq)]
pub struct ResultsCsv {
    pub scene: String,
    pub probe: String,
    pub runs: Vec<Run>,
}

/// The records of RFC 4180 text: fields split at commas outside quotes,
/// records at line ends (LF or CRLF) outside quotes, `""` inside quotes a
/// quote. Blank lines are skipped.
fn records(text: &str) -> Result<Vec<Vec<String>>, String> {
    let (mut records, mut record, mut field) = (Vec::new(), Vec::new(), String::new());
    let mut chars = text.chars().peekable();
    let mut quoted = false;
    while let Some(c) = chars.next() {
        if quoted {
            if c != '"' {
                field.push(c);
            } else if chars.peek() == Some(&'"') {
                chars.next();
                field.push('"');
            } else {
                quoted = false;
            }
            continue;
        }
        match c {
            '"' if field.is_empty() => quoted = true,
            ',' => record.push(std::mem::take(&mut field)),
            '\r' if chars.peek() == Some(&'\n') => {}
            '\n' => {
                record.push(std::mem::take(&mut field));
                if record.len() > 1 || !record[0].is_empty() {
                    records.push(std::mem::take(&mut record));
                }
                record.clear(); // a blank line's one empty field
            }
            _ => field.push(c),
        }
    }
    if quoted {
        return Err(format!(
            "a quoted field is not closed (record {})",
            records.len() + 1
        ));
    }
    if !field.is_empty() || !record.is_empty() {
        record.push(field);
        records.push(record);
    }
    Ok(records)
}

/// The run of one row's fields (as many as [`HEADER`] has), or what is
/// wrong with the first field that is not a number, or not one a run can
/// have: spp 0, or an error or a time that is negative, NaN or infinite
/// (a plot or a mean would carry it into every figure of its sampler).
fn parse_run(fields: &[String]) -> Result<Run, String> {
    fn name(k: usize) -> &'static str {
        HEADER.split(',').nth(k).unwrap_or("field")
    }
    fn number<T: std::str::FromStr>(fields: &[String], k: usize) -> Result<T, String> {
        fields[k]
            .parse()
            .map_err(|_| format!("{} `{}` is not a number", name(k), fields[k]))
    }
    fn measure(fields: &[String], k: usize) -> Result<f64, String> {
        let v: f64 = number(fields, k)?;
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(format!(
                "{} `{}` is not a finite value ≥ 0",
                name(k),
                fields[k]
            ))
        }
    }
    let spp: u32 = number(fields, 3)?;
    if spp == 0 {
        return Err("spp `0`: a render takes at least 1 sample per pixel".into());
    }
    Ok(Run {
        sampler: fields[2].clone(),
        spp,
        seed: number(fields, 4)?,
        rmse: measure(fields, 5)?,
        relmse: measure(fields, 6)?,
        seconds: measure(fields, 7)?,
        rays: number(fields, 8)?,
    })
}

/// Parses what [`to_csv`] writes: the header [`HEADER`], then one run per
/// row. An error names the row (1 is the header) and the field.
pub fn from_csv(text: &str) -> Result<ResultsCsv, CompareError> {
    let error = |row: usize, reason: String| CompareError::Csv { row, reason };
    let records = records(text).map_err(|reason| error(0, reason))?;
    let header: Vec<&str> = HEADER.split(',').collect();
    match records.first() {
        Some(first) if first.iter().map(String::as_str).eq(header.iter().copied()) => {}
        Some(first) => {
            return Err(error(
                1,
                format!("header is `{}`, not `{HEADER}`", first.join(",")),
            ));
        }
        None => return Err(error(1, "the file is empty".into())),
    }
    let mut parsed = ResultsCsv {
        scene: String::new(),
        probe: String::new(),
        runs: Vec::with_capacity(records.len() - 1),
    };
    for (i, fields) in records.iter().enumerate().skip(1) {
        let row = i + 1;
        if fields.len() != header.len() {
            return Err(error(
                row,
                format!("{} fields, not {}", fields.len(), header.len()),
            ));
        }
        let run = parse_run(fields).map_err(|reason| error(row, reason))?;
        if parsed.runs.is_empty() {
            parsed.scene = fields[0].clone();
            parsed.probe = fields[1].clone();
        }
        parsed.runs.push(run);
    }
    Ok(parsed)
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

    fn run(sampler: &str, spp: u32, seed: u64, rmse: f64) -> Run {
        Run {
            sampler: sampler.into(),
            spp,
            seed,
            rmse,
            relmse: rmse * rmse,
            seconds: 0.1 * f64::from(spp),
            rays: 1000 * u64::from(spp),
        }
    }

    #[test]
    fn what_is_written_reads_back_exactly() {
        let runs = vec![
            run("polyomino", 4, 0, 0.1 + 0.2),
            run("jitter", 16, 3, 1e-300),
            run("odd, \"name\"\nhere", 1, u64::MAX, 0.0),
        ];
        let text = to_csv("knot", "probes/a,b \"x\".exr", &runs);
        let back = from_csv(&text).unwrap();
        assert_eq!(back.scene, "knot");
        assert_eq!(back.probe, "probes/a,b \"x\".exr");
        assert_eq!(back.runs.len(), 3);
        assert_eq!(back.runs, runs, "floats round-trip bit for bit");
        // CRLF line ends and a trailing blank line read the same.
        let crlf = text.replace('\n', "\r\n") + "\r\n";
        assert_eq!(from_csv(&crlf).unwrap().runs[..2], runs[..2]);
    }

    #[test]
    fn bad_files_name_the_row_and_the_field() {
        let good = to_csv("s", "p", &[run("jitter", 4, 0, 0.5)]);
        let message = |text: &str| from_csv(text).unwrap_err().to_string();
        assert!(message("").contains("empty"), "{}", message(""));
        assert!(message("a,b\n").contains("header"), "{}", message("a,b\n"));
        let short = format!("{HEADER}\ns,p,jitter,4\n");
        assert!(
            message(&short).contains("row 2: 4 fields"),
            "{}",
            message(&short)
        );
        let bad_spp = good.replace(",4,0,", ",four,0,");
        assert!(
            message(&bad_spp).contains("spp `four`"),
            "{}",
            message(&bad_spp)
        );
        // Values no render has: the row and the field are named.
        for (bad, field) in [
            (run("jitter", 4, 0, f64::NAN), "rmse `NaN`"),
            (run("jitter", 4, 0, -0.5), "rmse `-0.5`"),
            (run("jitter", 4, 0, f64::INFINITY), "rmse `inf`"),
        ] {
            let text = to_csv("s", "p", &[run("jitter", 4, 1, 0.5), bad]);
            let m = message(&text);
            assert!(m.contains("row 3") && m.contains(field), "{m}");
        }
        let mut slow = run("jitter", 4, 0, 0.5);
        slow.seconds = f64::NAN;
        let m = message(&to_csv("s", "p", &[slow]));
        assert!(m.contains("seconds `NaN`"), "{m}");
        let m = message(&good.replace(",4,0,", ",0,0,"));
        assert!(m.contains("row 2: spp `0`"), "{m}");
        let open_quote = format!("{HEADER}\ns,\"p,jitter,4,0,1,1,1,1\n");
        assert!(
            message(&open_quote).contains("not closed"),
            "{}",
            message(&open_quote)
        );
    }
}
