//! `driveby merge DIR [--study STUDY.toml] [--shards N] [--allow-mixed]`:
//! the finished shards of a study rebuilt into its outputs (the same as
//! `driveby run STUDY --merge --out DIR`).

use std::path::PathBuf;

use crate::error::{Error, Result};
use crate::study::merge;
use crate::study::shard::{Shard, ShardRecord, SHARDS_DIR};
use crate::study::spec::Study;

/// Options of `driveby merge`.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// The study's output folder, holding shards/K-of-N/.
    pub dir: PathBuf,
    /// The study file (default: the one the shards recorded).
    #[arg(long)]
    pub study: Option<PathBuf>,
    /// Shard count, when DIR/shards/ holds shards of several counts.
    #[arg(long, value_name = "N")]
    pub shards: Option<usize>,
    /// Accept shards computed on different CPU kernel paths or backends
    /// (results then agree to rounding, not bit for bit).
    #[arg(long)]
    pub allow_mixed: bool,
    /// Merge into a folder holding another study file's results (refused
    /// without it, as `run` refuses).
    #[arg(long)]
    pub force: bool,
    /// The `--runs` the shards were run with (replaces the study's
    /// `montecarlo.runs`; the study hash must match the shards').
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    pub runs: Option<i64>,
}

/// Runs `driveby merge`.
pub fn run(args: Args) -> Result<()> {
    let study_path = match args.study {
        Some(p) => p,
        None => recorded_study(&args.dir, args.shards)?,
    };
    let study = Study::load_with_runs(&study_path, args.runs)?;
    super::run::merge_into(&study, &args.dir, args.shards, args.allow_mixed, args.force)
}

/// The study file the shards in `dir` recorded.
fn recorded_study(dir: &std::path::Path, count: Option<usize>) -> Result<PathBuf> {
    let counts = merge::shard_counts(dir);
    let n = count.or_else(|| counts.last().copied()).ok_or_else(|| {
        Error::Input(format!(
            "{}: no {SHARDS_DIR}/K-of-N folders to merge",
            dir.display()
        ))
    })?;
    (0..n)
        .filter_map(|k| {
            let s = Shard::new(k, n, "--shards").ok()?;
            ShardRecord::read(&dir.join(SHARDS_DIR).join(s.dir_name()))?.study_path
        })
        .next()
        .map(PathBuf::from)
        .ok_or_else(|| {
            Error::Input(format!(
                "{}: no shard recorded its study file; give --study STUDY.toml",
                dir.display()
            ))
        })
}
