//! Command-line interface: one module per subcommand. Each parses its
//! options, validates them into library types and calls the library.

use clap::{Parser, Subcommand};

use crate::error::Result;

pub mod bench;
pub mod bridge_args;
pub mod compare;
pub mod cwt;
pub mod devices;
pub mod merge;
pub mod modes;
pub mod paired;
pub mod run;
pub mod simulate;
pub mod slurm;
pub mod traffic;
pub mod vehicle_args;

/// driveby: drive-by bridge monitoring — vehicle–bridge interaction, Morlet CWT
/// damage maps and Monte-Carlo studies.
#[derive(Debug, Parser)]
#[command(name = "driveby", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Natural frequencies of a bridge model (Hz).
    Modes(modes::Args),
    /// Simulate one vehicle crossing and write its responses as CSV.
    Simulate(Box<simulate::Args>),
    /// Morlet continuous wavelet transform of CSV columns to .npy.
    Cwt(cwt::Args),
    /// Throughput benchmarks.
    Bench(bench::Args),
    /// List the GPU adapters wgpu can see.
    Devices(devices::Args),
    /// Run a study file (sweeps, Monte-Carlo, maps, heatmaps).
    Run(run::Args),
    /// Merge the finished shards of a study into its outputs.
    Merge(merge::Args),
    /// Write (and with --submit, submit) a Slurm job array for a study, plus its merge job.
    Slurm(slurm::Args),
    /// Compare two Monte-Carlo tests of a finished study on the same runs: ΔAUC, ΔPD with paired intervals.
    Paired(paired::Args),
    /// Compare measured crossings (CSV/.npy records) with a healthy baseline: ΔW maps, z-scores, indicators.
    Compare(Box<compare::Args>),
}

/// Joins each long option and a following word that starts with a single
/// `-` into one `--option=word` (`--dt -1e-3` becomes `--dt=-1e-3`,
/// `--band-hz -1:2` becomes `--band-hz=-1:2`, `--speed -inf` becomes
/// `--speed=-inf`), before clap sees them. clap takes such a word for a
/// short flag ("unexpected argument '-1'") unless it is a plain number, so
/// a negative value never reached the option's own check, which names the
/// option, the value and the range. driveby has no short options but
/// clap's `-h` and `-V`, which are left alone, as are `-` (stdin) and the
/// words after a bare `--`. A flag given such a word is still refused, by
/// clap ("unexpected value").
pub fn join_negative_values<I>(args: I) -> Vec<std::ffi::OsString>
where
    I: IntoIterator<Item = std::ffi::OsString>,
{
    let mut out: Vec<std::ffi::OsString> = Vec::new();
    let mut it = args.into_iter().peekable();
    while let Some(a) = it.next() {
        let text = a.to_str().unwrap_or("");
        if text == "--" {
            out.push(a);
            out.extend(it);
            break;
        }
        let is_long = text.len() > 2 && text.starts_with("--") && !text.contains('=');
        let hyphen_value = |w: &std::ffi::OsString| {
            let w = w.to_string_lossy();
            w.len() >= 2 && w.starts_with('-') && !w.starts_with("--") && w != "-h" && w != "-V"
        };
        match it.peek() {
            Some(next) if is_long && hyphen_value(next) => {
                let mut joined = a.clone();
                joined.push("=");
                joined.push(next);
                out.push(joined);
                it.next();
            }
            _ => out.push(a),
        }
    }
    out
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Modes(a) => modes::run(a),
        Command::Simulate(a) => simulate::run(*a),
        Command::Cwt(a) => cwt::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Devices(a) => devices::run(a),
        Command::Run(a) => run::run(a),
        Command::Merge(a) => merge::run(a),
        Command::Slurm(a) => slurm::run(a),
        Command::Compare(a) => compare::run(*a),
        Command::Paired(a) => paired::run(a),
    }
}
