//! `driveby run STUDY.toml [--out DIR] [--backend auto|cpu|gpu] [--jobs N]
//! [--shard K/N|auto [--shard-count N]] [--merge [--allow-mixed]]`.

use std::io::IsTerminal;
use std::path::PathBuf;

use crate::error::{Error, Result};
use crate::study::merge::{self, MergeOptions};
use crate::study::runner::{self, RunOptions};
use crate::study::shard::Shard;
use crate::study::spec::Study;
use crate::study::transform::BackendChoice;

/// Options of `driveby run`.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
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
    /// Compute only shard K of N (0-based) of the study's (scenario, run)
    /// jobs, into DIR/shards/K-of-N/; `auto` reads a Slurm array task's
    /// SLURM_ARRAY_TASK_ID/COUNT or a Kubernetes Indexed Job's
    /// JOB_COMPLETION_INDEX. Merge the shards with --merge.
    #[arg(long, value_name = "K/N|auto", allow_hyphen_values = true)]
    pub shard: Option<String>,
    /// Shard count for `--shard auto` where the scheduler does not give it
    /// (Kubernetes; also read from DRIVEBY_SHARD_COUNT).
    #[arg(long, value_name = "N", requires = "shard")]
    pub shard_count: Option<usize>,
    /// Merge the finished shards in DIR/shards/ into the study's outputs
    /// (byte-identical to a one-machine run) instead of computing.
    #[arg(long, conflicts_with_all = ["shard", "vbi_only"])]
    pub merge: bool,
    /// With --merge: the shard count, when DIR/shards/ holds several.
    #[arg(long, value_name = "N", requires = "merge")]
    pub shards: Option<usize>,
    /// With --merge: accept shards computed on different CPU kernel paths or
    /// backends (results then agree to rounding, not bit for bit).
    #[arg(long, requires = "merge")]
    pub allow_mixed: bool,
    /// Use an output folder that holds another study file's results (its
    /// scenarios with unchanged inputs are reused) or another backend's
    /// (they are recomputed); refused without it.
    #[arg(long)]
    pub force: bool,
    /// Validate only: print scenarios, jobs, crossings, the estimated peak
    /// memory and an ETA (from one timed crossing); write nothing.
    #[arg(long, conflicts_with = "merge")]
    pub check: bool,
    /// Refuse to start when the estimated peak memory exceeds this (e.g.
    /// 512M, 8G; default: half the memory available now).
    #[arg(long, value_name = "SIZE")]
    pub memory_budget: Option<String>,
    /// Replace the study's `montecarlo.runs` (e.g. to run a shipped
    /// Monte-Carlo study small); recorded in the study hash.
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    pub runs: Option<i64>,
    /// GPU only: choose direct or FFT per scale with the constants of this
    /// calibration file (`driveby bench cwt --backend gpu --calibrate FILE`
    /// on this adapter); recorded in manifest.json. Refused on the CPU
    /// backend and on another adapter than the file's.
    #[arg(long, value_name = "FILE")]
    pub gpu_calibration: Option<PathBuf>,
}

/// The shard a `--shard` value names (`K/N`, or `auto` from the environment).
pub fn parse_shard(value: &str, count: Option<usize>) -> Result<Shard> {
    if value == "auto" {
        Shard::from_env(count, &|k| std::env::var(k).ok())
    } else {
        if count.is_some() {
            return Err(Error::invalid(
                "--shard-count",
                count.unwrap_or(0),
                "applies only to --shard auto",
            ));
        }
        Shard::parse(value, "--shard")
    }
}

/// What one `driveby run` did, for the CLI's lines and the Python package.
#[derive(Debug, Clone)]
pub enum Outcome {
    /// `--check`: the study is valid; its size, memory and ETA.
    Checked {
        /// The study's name.
        study: String,
        /// The check's report.
        report: runner::CheckReport,
    },
    /// `--vbi-only`: the crossings were simulated and discarded.
    VbiOnly(crate::study::results::RunReport),
    /// A run (or a shard's share) into `out`.
    Ran {
        /// The report.
        report: crate::study::results::RunReport,
        /// The output folder.
        out: PathBuf,
    },
    /// `--merge`: the shards were merged into `out`.
    Merged {
        /// The output folder.
        out: PathBuf,
    },
}

/// Runs `driveby run`: [`outcome`], then its lines.
pub fn run(args: Args) -> Result<()> {
    match outcome(args)? {
        Outcome::Checked { study, report: c } => {
            let e = &c.estimate;
            println!(
                "driveby run --check: {} — {} scenarios, {} jobs, {} crossings ({} integration steps); \
                 longest signal {} samples × {} scales",
                study, e.scenarios, e.jobs, e.crossings, e.steps, e.max_samples, e.scales
            );
            println!(
                "  memory: about {:.0} MiB at peak (budget {:.0} MiB)",
                e.memory_bytes as f64 / 1048576.0,
                c.budget as f64 / 1048576.0
            );
            println!(
                "  ETA: about {:.1} s for the crossings on {} threads (one timed crossing, scaled by steps; transforms add 5–15 %)",
                c.eta_s, c.threads
            );
            println!("  valid; nothing written");
        }
        Outcome::VbiOnly(r) => eprintln!(
            "driveby run --vbi-only: {} crossings in {:.2} s ({:.1} crossings/s, {} threads); nothing written",
            r.crossings,
            r.wall_s,
            r.crossings as f64 / r.wall_s.max(1e-9),
            r.threads
        ),
        Outcome::Ran { report: r, out } => {
            let rate = if r.wall_s > 0.0 {
                r.crossings as f64 / r.wall_s
            } else {
                0.0
            };
            eprintln!(
                "driveby run: {} computed, {} reused, {} crossings in {:.2} s ({:.1} crossings/s; vbi {:.2} s, transform {:.2} s [{}, {} threads], maps+writing {:.2} s) → {}",
                r.computed.len(),
                r.reused.len(),
                r.crossings,
                r.wall_s,
                rate,
                r.vbi_s,
                r.transform_s,
                r.backend,
                r.threads,
                r.reduce_write_s,
                out.display()
            );
        }
        Outcome::Merged { .. } => {}
    }
    Ok(())
}

/// What another thread may do to a run: stop it after its current chunk,
/// as an interruption ([`RunOptions::cancel`]), and read how far it is
/// ([`RunOptions::counters`]).
#[derive(Debug, Default, Clone)]
pub struct Watch {
    /// See [`RunOptions::cancel`].
    pub cancel: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    /// See [`RunOptions::counters`].
    pub counters: Option<std::sync::Arc<crate::study::runner::Counters>>,
}

/// Does what `driveby run` asks (check, VBI-only, run, shard or merge) and
/// says what it did; only the start line goes to stderr here.
pub fn outcome(args: Args) -> Result<Outcome> {
    let study = Study::load_with_runs(&args.study, args.runs)?;
    let path = args.study.clone();
    outcome_with(study, Some(path), args, Watch::default())
}

/// [`outcome`] for a study already read (`study_path`: its file, where it
/// has one: shard records name it), e.g. one built in Python; `args.study`
/// and `args.runs` are not read again; `watch` lets another thread stop the
/// run or follow it.
pub fn outcome_with(
    study: Study,
    study_path: Option<PathBuf>,
    args: Args,
    watch: Watch,
) -> Result<Outcome> {
    let memory_budget = match &args.memory_budget {
        Some(t) => Some(crate::study::budget::parse_bytes(t, "--memory-budget")?),
        None => None,
    };
    let shard = match &args.shard {
        Some(v) => Some(parse_shard(v, args.shard_count)?),
        None => None,
    };
    let out = args
        .out
        .unwrap_or_else(|| PathBuf::from("out").join(&study.name));
    if args.merge {
        merge_into(&study, &out, args.shards, args.allow_mixed, args.force)?;
        return Ok(Outcome::Merged { out });
    }
    let opts = RunOptions {
        out_dir: out.clone(),
        backend: args.backend,
        jobs: args.jobs,
        progress: std::io::stderr().is_terminal(),
        stop_after: None,
        stop_after_runs: None,
        vbi_only: args.vbi_only,
        shard,
        study_path,
        force: args.force,
        memory_budget,
        gpu_calibration: args.gpu_calibration.clone(),
        cancel: watch.cancel,
        counters: watch.counters,
    };
    if args.check {
        let report = runner::check(&study, &opts)?;
        return Ok(Outcome::Checked {
            study: study.name.clone(),
            report,
        });
    }
    match shard {
        None => eprintln!(
            "driveby run: {} — {} scenarios, {} crossings",
            study.name,
            study.scenarios.len(),
            study.crossings()
        ),
        Some(s) => {
            let runs = study.montecarlo.as_ref().map_or(1, |m| m.runs);
            let jobs = s.jobs(study.scenarios.len() * runs);
            eprintln!(
                "driveby run: {} shard {s} — jobs {}..{} of {} ({} crossings) → {}",
                study.name,
                jobs.start,
                jobs.end,
                study.scenarios.len() * runs,
                jobs.len() * study.crossings_per_scenario() / runs,
                out.join(crate::study::shard::SHARDS_DIR)
                    .join(s.dir_name())
                    .display()
            );
        }
    }
    let report = runner::run(&study, &opts)?;
    if args.vbi_only {
        return Ok(Outcome::VbiOnly(report));
    }
    Ok(Outcome::Ran { report, out })
}

/// Merges the shards in `out` into the study's outputs (`run --merge`, `merge`).
pub fn merge_into(
    study: &Study,
    out: &std::path::Path,
    count: Option<usize>,
    allow_mixed: bool,
    force: bool,
) -> Result<()> {
    let r = merge::merge(
        study,
        &MergeOptions {
            out_dir: out.to_path_buf(),
            count,
            allow_mixed,
            force,
        },
    )?;
    eprintln!(
        "driveby merge: {} shards of {} → {} scenarios in {}{}",
        r.shards,
        study.name,
        r.scenarios,
        out.display(),
        if r.mixed.is_some() {
            " (mixed kernels: agree to rounding)"
        } else {
            ""
        }
    );
    Ok(())
}
