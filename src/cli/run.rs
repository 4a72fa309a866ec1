//! `driveby run STUDY.toml [--out DIR] [--backend auto|cpu|gpu] [--jobs N]`.

use std::io::IsTerminal;
use std::path::PathBuf;

use crate::error::{Error, Result};
use crate::study::runner::{self, RunOptions};
use crate::study::spec::Study;
use crate::study::transform::BackendChoice;

/// Options of `driveby run`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The study file (TOML; format in docs/studies.md).
    pub study: PathBuf,
    /// Output directory (default `out/<study name>/`). Rerunning into the same
    /// directory resumes: finished scenarios are not recomputed.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Transform backend.
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    pub backend: BackendChoice,
    /// Worker threads for the crossings and the CPU transform (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Benchmark aid: simulate the crossings only (no transform, no files)
    /// and report the VBI-only crossing rate.
    #[arg(long)]
    pub vbi_only: bool,
}

/// Runs `driveby run`.
pub fn run(args: Args) -> Result<()> {
    if args.jobs == Some(0) {
        return Err(Error::invalid("--jobs", 0, "must be at least 1"));
    }
    let study = Study::load(&args.study)?;
    let out = args
        .out
        .unwrap_or_else(|| PathBuf::from("out").join(&study.name));
    let opts = RunOptions {
        out_dir: out.clone(),
        backend: args.backend,
        jobs: args.jobs,
        progress: std::io::stderr().is_terminal(),
        stop_after: None,
        stop_after_runs: None,
        vbi_only: args.vbi_only,
    };
    eprintln!(
        "driveby run: {} — {} scenarios, {} crossings",
        study.name,
        study.scenarios.len(),
        study.crossings()
    );
    let r = runner::run(&study, &opts)?;
    if args.vbi_only {
        eprintln!(
            "driveby run --vbi-only: {} crossings in {:.2} s ({:.1} crossings/s, {} threads); nothing written",
            r.crossings,
            r.wall_s,
            r.crossings as f64 / r.wall_s.max(1e-9),
            r.threads
        );
        return Ok(());
    }
    let rate = if r.wall_s > 0.0 {
        r.crossings as f64 / r.wall_s
    } else {
        0.0
    };
    eprintln!(
        "driveby run: {} computed, {} reused, {} crossings in {:.2} s ({:.1} crossings/s; vbi {:.2} s, transform {:.2} s [{}], maps+writing {:.2} s) → {}",
        r.computed.len(),
        r.reused.len(),
        r.crossings,
        r.wall_s,
        rate,
        r.vbi_s,
        r.transform_s,
        r.backend,
        r.reduce_write_s,
        out.display()
    );
    Ok(())
}
