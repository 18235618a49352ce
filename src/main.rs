//! The `polyomino` command-line tool.

mod cli;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Huge pages for the large tables (see [`polyomino::HugePages`]).
#[global_allocator]
static ALLOCATOR: polyomino::HugePages = polyomino::HugePages;

/// Blue-noise importance sampling of HDR environment maps with P-pentomino tilings.
#[derive(Debug, Parser)]
#[command(name = "polyomino", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Draw a seed patch of the P-pentomino tiling at a subdivision level.
    Tiling(cli::tiling::Args),
    /// Analyse planar point sets: periodogram, radial power, spacing and psa metrics.
    Spectrum(cli::spectrum::Args),
    /// Path-trace a scene file lit by an environment sampler.
    Render(cli::render::Args),
    /// Draw environment samples from a probe; write CSV, a PNG, or a summary.
    Sample(cli::sample::Args),
    /// Offline optimisation: regenerate the position and rank tables.
    Optimize(cli::optimize::Args),
    /// Run time against error: every sampler at every spp over seeds, against a cached reference.
    Compare(cli::compare::Args),
    /// Anti-aliasing test: zone plate, one sample per pixel, RMS error in dB per sampler.
    Zoneplate(cli::zoneplate::Args),
}

/// Restores the default action of SIGPIPE, which the Rust runtime ignores:
/// output to a pipe whose reader has gone (`polyomino sample … | head -1`)
/// then ends the process quietly, as it does other Unix tools, where
/// `println!` would panic on the write's error. Files are never written
/// through a pipe, so nothing half-written is left by it.
#[cfg(unix)]
fn default_sigpipe() {
    unsafe extern "C" {
        fn signal(signum: i32, handler: usize) -> usize;
    }
    const SIGPIPE: i32 = 13;
    const SIG_DFL: usize = 0;
    // SAFETY: setting a signal's disposition to its default is
    // async-signal-safe, and done before any other thread starts.
    unsafe {
        signal(SIGPIPE, SIG_DFL);
    }
}

/// Makes a failed write to standard output or error (a full disk behind a
/// redirection, `> /dev/full`) exit with code 1 and a message, where
/// `println!` and `eprintln!` panic (exit 101). Any other panic is a bug,
/// and is reported as the default hook does.
fn exit_1_on_a_failed_print() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let message = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if message.starts_with("failed printing to std") {
            use std::io::Write;
            // Standard error itself may be the stream that failed.
            let _ = writeln!(std::io::stderr(), "polyomino: error: {message}");
            std::process::exit(1);
        }
        default(info);
    }));
}

/// The error and its causes on one line, each cause once: a message that
/// already quotes its source (`cannot write to x: is a directory`) does not
/// get it appended again.
fn error_line(err: &anyhow::Error) -> String {
    let mut line = err.to_string();
    for cause in err.chain().skip(1) {
        let cause = cause.to_string();
        if !line.contains(&cause) {
            line.push_str(": ");
            line.push_str(&cause);
        }
    }
    line
}

fn main() -> ExitCode {
    #[cfg(unix)]
    default_sigpipe();
    exit_1_on_a_failed_print();
    // clap exits with code 2 on a usage error, after printing it.
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Tiling(args) => cli::tiling::run(args),
        Command::Spectrum(args) => cli::spectrum::run(args),
        Command::Render(args) => cli::render::run(args),
        Command::Sample(args) => cli::sample::run(args),
        Command::Zoneplate(args) => cli::zoneplate::run(args),
        Command::Compare(args) => cli::compare::run(args),
        Command::Optimize(args) => cli::optimize::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            // One line on stderr that names the cause chain; exit code 1 for bad input.
            eprintln!("polyomino: error: {}", error_line(&err));
            ExitCode::from(1)
        }
    }
}
