//! README's performance figures from the benches' own results: reads what
//! criterion kept of its last runs (`target/criterion/**/new/`), prints every
//! benchmark's time and throughput, then the issues' goals with the measured
//! figure, the ratio against the alias-table sampler and the gap. A ratio is
//! only meaningful between rows of one run (this machine's speed moves by
//! 10–30 % within minutes), so each goal line says how far apart in time
//! its two rows were measured, and warns past 15 minutes.
//!
//! ```sh
//! cargo bench --bench samplers -- --warm-up-time 1 --measurement-time 3 'sample/(polyomino|independent)/'
//! cargo bench --bench render -- --warm-up-time 1 --measurement-time 4
//! cargo bench --bench importance
//! cargo run --release --example perf_table
//! ```
//!
//! An optional argument names another criterion directory.

use anyhow::{Context, Result};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::SystemTime;

/// What criterion's `benchmark.json` says of a benchmark.
#[derive(Deserialize)]
struct BenchmarkId {
    full_id: String,
    /// `{"Elements": n}` where the bench counts elements (or bytes, which
    /// no bench here does).
    throughput: Option<BTreeMap<String, serde_json::Value>>,
}

/// The part of criterion's `estimates.json` used here.
#[derive(Deserialize)]
struct Estimates {
    mean: Estimate,
    /// The time per iteration fitted across sample sizes, which criterion
    /// reports where it has one (linear sampling); `null` otherwise.
    slope: Option<Estimate>,
}

#[derive(Deserialize)]
struct Estimate {
    point_estimate: f64,
    confidence_interval: Interval,
}

#[derive(Deserialize)]
struct Interval {
    lower_bound: f64,
    upper_bound: f64,
}

/// One benchmark's last run.
struct Run {
    /// Time per iteration in ns as criterion reports it (the slope, else
    /// the mean), with its 95 % interval.
    time: Estimate,
    /// Elements per iteration, where the bench declared them.
    elements: Option<u64>,
    /// When criterion wrote the estimate.
    measured: SystemTime,
}

impl Run {
    fn per_second(&self) -> Option<f64> {
        self.elements
            .map(|n| n as f64 / (self.time.point_estimate * 1e-9))
    }
}

/// Every benchmark under `root` with a `new/` result, by full id.
fn collect(root: &Path) -> Result<BTreeMap<String, Run>> {
    let mut runs = BTreeMap::new();
    let mut pending = vec![root.to_path_buf()];
    while let Some(dir) = pending.pop() {
        let entries =
            std::fs::read_dir(&dir).with_context(|| format!("reading {}", dir.display()))?;
        for entry in entries {
            let path = entry?.path();
            if !path.is_dir() {
                continue;
            }
            if path.file_name().is_some_and(|n| n == "new") {
                if let Some((id, run)) = read_run(&path)? {
                    runs.insert(id, run);
                }
            } else if path
                .file_name()
                .is_none_or(|n| n != "base" && n != "report")
            {
                pending.push(path);
            }
        }
    }
    Ok(runs)
}

fn read_run(new: &Path) -> Result<Option<(String, Run)>> {
    let (id_path, estimates_path) = (new.join("benchmark.json"), new.join("estimates.json"));
    if !id_path.exists() || !estimates_path.exists() {
        return Ok(None);
    }
    let read = |p: &PathBuf| {
        std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))
    };
    let id: BenchmarkId = serde_json::from_str(&read(&id_path)?)
        .with_context(|| format!("parsing {}", id_path.display()))?;
    let estimates: Estimates = serde_json::from_str(&read(&estimates_path)?)
        .with_context(|| format!("parsing {}", estimates_path.display()))?;
    let measured = std::fs::metadata(&estimates_path)?.modified()?;
    Ok(Some((
        id.full_id,
        Run {
            time: estimates.slope.unwrap_or(estimates.mean),
            elements: id
                .throughput
                .as_ref()
                .and_then(|t| t.get("Elements"))
                .and_then(serde_json::Value::as_u64),
            measured,
        },
    )))
}

/// A time in the unit that suits it.
fn time(ns: f64) -> String {
    match ns {
        ns if ns >= 1e9 => format!("{:.3} s", ns * 1e-9),
        ns if ns >= 1e6 => format!("{:.2} ms", ns * 1e-6),
        ns if ns >= 1e3 => format!("{:.2} µs", ns * 1e-3),
        ns => format!("{ns:.1} ns"),
    }
}

fn rate(per_second: f64) -> String {
    format!("{:.3} M/s", per_second * 1e-6)
}

/// How far apart in time two rows were measured, with a warning past 15
/// minutes.
fn apart(a: &Run, b: &Run) -> String {
    let seconds = match a.measured.duration_since(b.measured) {
        Ok(d) => d.as_secs(),
        Err(e) => e.duration().as_secs(),
    };
    let minutes = seconds as f64 / 60.0;
    if minutes > 15.0 {
        format!("measured {minutes:.0} min apart: NOT the same run, rerun both")
    } else {
        format!("measured {minutes:.1} min apart")
    }
}

fn main() -> Result<()> {
    let root = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("target/criterion"));
    let runs = collect(&root)?;
    if runs.is_empty() {
        anyhow::bail!(
            "no criterion results under {}: run the benches first (see this example's header)",
            root.display()
        );
    }
    println!("| benchmark | time per iteration (95 % interval) | throughput |");
    println!("| --- | --- | --- |");
    for (id, run) in &runs {
        println!(
            "| {id} | {} ({} – {}) | {} |",
            time(run.time.point_estimate),
            time(run.time.confidence_interval.lower_bound),
            time(run.time.confidence_interval.upper_bound),
            run.per_second().map_or_else(String::new, rate)
        );
    }
    println!();
    println!("Goals (issues 5 and 6):");
    let get = |id: &str| runs.get(id);
    // Issue 5: bulk throughput on one core, as a ratio against the alias table.
    match (
        get("sample/polyomino/sphere/n65536"),
        get("sample/independent/sphere/n65536"),
    ) {
        (Some(p), Some(a)) => {
            let (p_rate, a_rate) = (p.per_second().unwrap_or(0.0), a.per_second().unwrap_or(0.0));
            println!(
                "- bulk n = 65536 over the sphere: {} ({:.2}× the alias table's {}); goal 30 M/s, {:.1}× short ({})",
                rate(p_rate),
                p_rate / a_rate,
                rate(a_rate),
                30e6 / p_rate,
                apart(p, a)
            );
        }
        _ => println!("- bulk: no run of sample/{{polyomino,independent}}/sphere/n65536"),
    }
    match (
        get("sample/polyomino/hemisphere/n16"),
        get("sample/independent/hemisphere/n16"),
    ) {
        (Some(p), Some(a)) => {
            let ratio = p.time.point_estimate / a.time.point_estimate;
            println!(
                "- n = 16 in a hemisphere: {} per call, {ratio:.3}× the alias table's {}; goal ≤ 1.5×, {} ({})",
                time(p.time.point_estimate),
                time(a.time.point_estimate),
                if ratio <= 1.5 { "met" } else { "not met" },
                apart(p, a)
            );
        }
        _ => println!(
            "- n = 16 hemisphere: no run of sample/{{polyomino,independent}}/hemisphere/n16"
        ),
    }
    for (id, label) in [
        (
            "render/knot-constant-cosine",
            "renderer, knot, constant environment",
        ),
        (
            "render/knot-studio-polyomino-hemisphere",
            "renderer, knot, studio probe, polyomino",
        ),
    ] {
        match get(id).and_then(Run::per_second) {
            Some(r) => println!(
                "- {label}: {:.3} M primary + shadow rays/s; goal 10 M/s, {:.1}× short",
                r * 1e-6,
                10e6 / r
            ),
            None => println!("- {label}: no run of {id}"),
        }
    }
    for (id, goal_ns, label) in [
        (
            "importance_build/courtyard_1024x512",
            50e6,
            "importance build, 1024×512",
        ),
        (
            "importance_build/synthetic_8192x4096",
            1e9,
            "importance build, 8192×4096",
        ),
    ] {
        match get(id) {
            Some(r) => println!(
                "- {label}: {}; goal {}, {}",
                time(r.time.point_estimate),
                time(goal_ns),
                if r.time.point_estimate <= goal_ns {
                    "met"
                } else {
                    "not met"
                }
            ),
            None => println!("- {label}: no run of {id}"),
        }
    }
    Ok(())
}
