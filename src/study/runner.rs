//! The runner wires the stages of a study and does nothing else:
//! [`jobs`](super::jobs) (scenarios → (scenario, run) jobs → crossings with
//! their seeds) → [`simulate`](super::simulate) (rayon; bridge models cached
//! by a typed key) → [`reduce`](super::reduce) (transform through the
//! backend, ΔW, indicators, Monte-Carlo accumulation) → [`sink`](super::sink)
//! (maps, `result.json`, resume) and [`output`](super::output) (summary,
//! study tables, manifest).
//!
//! Work is cut into chunks of jobs (one job = one scenario, or one
//! Monte-Carlo run of a scenario: 2 or 3 crossings). For each chunk the
//! crossings run in parallel, their signals go to the transform backend in
//! batches of equal length, the ΔW maps are reduced to indicators and the
//! maps that are kept are written at once; nothing but indicators outlives
//! a chunk, so memory stays flat in the number of crossings. A scenario is
//! finished when its `result.json` is written (atomically, last); a rerun
//! skips every scenario whose `result.json` carries the same scenario hash.

use std::collections::HashMap;
use std::ops::Range;
use std::path::PathBuf;
use std::time::Instant;

use super::budget::{self, Estimate};
use super::jobs::{self, CrossingJob};
use super::lock::DirLock;
use super::output;
use super::preflight;
use super::prior::{self, Prior};
use super::reduce::{self, ScenarioAcc};
use super::results::{RunReport, ScenarioResult};
use super::shard::{Shard, ShardRecord, SHARDS_DIR};
use super::simulate::{self, BridgeCache};
use super::sink;
use super::spec::{Scenario, Study};
use super::transform::{BackendChoice, Transformer};
use crate::error::{Error, Result};
use crate::io::commit::{Commit, Staging};

/// How to run a study.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Output directory.
    pub out_dir: PathBuf,
    /// Transform backend.
    pub backend: BackendChoice,
    /// Worker threads (None: all cores).
    pub jobs: Option<usize>,
    /// Show a progress bar on stderr (hidden anyway when stderr is not a terminal).
    pub progress: bool,
    /// Stop after this many scenarios have been finished in this run
    /// (simulates an interruption; for tests).
    pub stop_after: Option<usize>,
    /// Stop after the chunk in which this many runs (jobs) have been reduced
    /// in this run, unfinished scenarios saved (simulates an interruption
    /// inside a Monte-Carlo scenario; for tests).
    pub stop_after_runs: Option<usize>,
    /// Benchmark aid: simulate every pending crossing exactly as a real run
    /// does (same chunks, same threads), then discard the signals: no
    /// transform, no files. Measures the VBI-only crossing rate.
    pub vbi_only: bool,
    /// Compute only this shard's share of the study's jobs, into
    /// `out_dir/shards/K-of-N/` (merged later by [`super::merge`]).
    pub shard: Option<Shard>,
    /// The study file, recorded in shard records (the merge's default).
    pub study_path: Option<PathBuf>,
    /// Use a folder that holds another study's results or another backend's
    /// (the latter are recomputed); see [`super::prior`].
    pub force: bool,
    /// Refuse a run whose estimated peak memory exceeds this (bytes; None:
    /// half the available memory); see [`super::budget`].
    pub memory_budget: Option<u64>,
    /// A GPU calibration file (`driveby bench cwt --backend gpu --calibrate`)
    /// whose constants drive the per-scale choice; recorded in the manifest.
    pub gpu_calibration: Option<PathBuf>,
    /// Set by another thread to stop the run after its current chunk, as an
    /// interruption: finished scenarios and partial runs stay staged for the
    /// rerun, nothing is committed, the lock is released (Ctrl-C in Python).
    pub cancel: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    /// Counters of this run's crossings that another thread may read while
    /// it works (the Python package's progress bar).
    pub counters: Option<std::sync::Arc<Counters>>,
}

/// How far a run is: its pending crossings and those simulated so far.
#[derive(Debug, Default)]
pub struct Counters {
    /// Crossings this run has to simulate (set when it starts).
    pub total: std::sync::atomic::AtomicUsize,
    /// Crossings simulated so far.
    pub done: std::sync::atomic::AtomicUsize,
}

impl RunOptions {
    /// A run of `backend` into `out_dir` with every other option at its
    /// default: all cores, no progress bar, no interruption, no shard, no
    /// force, the default memory budget, the stated GPU cost model.
    pub fn new(out_dir: impl Into<PathBuf>, backend: BackendChoice) -> Self {
        RunOptions {
            out_dir: out_dir.into(),
            backend,
            jobs: None,
            progress: false,
            stop_after: None,
            stop_after_runs: None,
            vbi_only: false,
            shard: None,
            study_path: None,
            force: false,
            memory_budget: None,
            gpu_calibration: None,
            cancel: None,
            counters: None,
        }
    }

    /// Whether [`RunOptions::cancel`] has been set.
    fn cancelled(&self) -> bool {
        self.cancel
            .as_ref()
            .is_some_and(|c| c.load(std::sync::atomic::Ordering::Relaxed))
    }
}

/// What `driveby run --check` reports: the study's size, its estimated
/// peak memory and an ETA.
#[derive(Debug, Clone)]
pub struct CheckReport {
    /// Size and memory.
    pub estimate: Estimate,
    /// The memory budget applied (bytes).
    pub budget: u64,
    /// Estimated wall time of the crossings (s): one timed crossing of the
    /// first scenario, scaled by integration steps and threads (transforms
    /// add typically 5–15 %).
    pub eta_s: f64,
    /// Threads.
    pub threads: usize,
}

/// Validates a study and estimates its cost without writing anything:
/// every check a run makes before its first crossing, plus one timed crossing.
pub fn check(study: &Study, opts: &RunOptions) -> Result<CheckReport> {
    let threads = threads_of(opts)?;
    let share = Share::of(study, opts);
    let preflight::Cleared {
        estimate,
        budget: limit,
    } = preflight::check(study, threads, share.jobs(), opts.memory_budget)?;
    let mut eta_s = 0.0;
    if let Some(s) = study.scenarios.first() {
        let setup = &s.test;
        let v = setup.vehicle.build("")?;
        let model = crate::physics::bridge::BridgeModel::try_new(&setup.beam)?;
        let t0 = Instant::now();
        crate::physics::crossing::simulate(&model, &v, &setup.crossing)?;
        let per_step = t0.elapsed().as_secs_f64()
            / crate::physics::crossing::size(setup.beam.span, &v, &setup.crossing)
                .1
                .max(1) as f64;
        eta_s = per_step * estimate.steps as f64 / threads as f64;
    }
    Ok(CheckReport {
        estimate,
        budget: limit,
        eta_s,
        threads,
    })
}

/// The thread count a run uses: `--jobs`, or every core; at most [`budget::MAX_THREADS`].
fn threads_of(opts: &RunOptions) -> Result<usize> {
    let t = opts.jobs.unwrap_or_else(rayon::current_num_threads);
    if t == 0 || t > budget::MAX_THREADS {
        return Err(Error::invalid(
            "--jobs",
            t,
            format!("must be 1 to {}", budget::MAX_THREADS),
        ));
    }
    Ok(t)
}

/// What one invocation owns: the folder it writes and, per scenario, the
/// runs it computes (empty when another shard computes them).
struct Share {
    dir: PathBuf,
    runs: Vec<Range<usize>>,
}

impl Share {
    /// Jobs this invocation computes.
    fn jobs(&self) -> u64 {
        self.runs.iter().map(|r| r.len() as u64).sum()
    }

    fn of(study: &Study, opts: &RunOptions) -> Share {
        let runs = study.montecarlo.as_ref().map_or(1, |m| m.runs);
        let n = study.scenarios.len();
        match opts.shard {
            None => Share {
                dir: opts.out_dir.clone(),
                runs: vec![0..runs; n],
            },
            Some(shard) => Share {
                dir: opts.out_dir.join(SHARDS_DIR).join(shard.dir_name()),
                runs: (0..n).map(|i| shard.scenario_runs(n, runs, i)).collect(),
            },
        }
    }
}

/// Hash of everything that determines a scenario's results, the program's
/// sources included ([`crate::SOURCE_DIGEST`]).
pub fn scenario_hash(study: &Study, s: &Scenario) -> String {
    use sha2::Digest;
    let text = format!(
        "{}|{}|{:?}|{:?}|{:?}|{:?}|{:?}|{}|{:?}|{:?}|{}|{}|{}|{}",
        env!("CARGO_PKG_VERSION"),
        crate::SOURCE_DIGEST,
        s.test,
        s.reference,
        study.frequencies,
        study.explicit_scales,
        study.channels,
        study.normalize,
        study.band_hz,
        study.montecarlo,
        study.output.maps,
        study.output.pictures,
        study.output.coefficient_maps,
        study.output.x_axis
    );
    format!("{:x}", sha2::Sha256::digest(text.as_bytes()))
}

/// One simulated chunk, handed from the simulate stage to the reduce stage.
struct Batch {
    cjobs: Vec<CrossingJob>,
    sims: Vec<simulate::Simulated>,
    vbi_s: f64,
}

/// Runs a study; see the module docs.
pub fn run(study: &Study, opts: &RunOptions) -> Result<RunReport> {
    let threads = threads_of(opts)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Backend(format!("thread pool: {e}")))?;
    // A failed run leaves no empty folders behind that it created (its
    // staging area is cleared or kept by `run_inner`).
    let dir = Share::of(study, opts).dir;
    let mut created = None;
    for a in dir.ancestors().filter(|a| !a.as_os_str().is_empty()) {
        if a.exists() {
            break;
        }
        created = Some(a.to_path_buf());
    }
    // The stages enter the pool themselves: the reduce stage (this thread)
    // must not occupy a pool worker while it waits for the simulate stage.
    let r = run_inner(study, opts, threads, &pool);
    if let (Err(_), Some(top)) = (&r, created) {
        for a in dir.ancestors() {
            if std::fs::remove_dir(a).is_err() || a == top {
                break;
            }
        }
    }
    r
}

/// Where a run stands before its first crossing: what is finished, what
/// is half done, what is pending (see [`Resume::load`]).
struct Resume {
    /// Scenario hashes, in scenario order.
    hashes: Vec<String>,
    /// Finished scenarios' results (whole runs only).
    results: Vec<Option<ScenarioResult>>,
    /// Whether each scenario needs nothing more from this invocation.
    done: Vec<bool>,
    /// Scenarios finished by an earlier invocation and reused.
    reused: Vec<String>,
    /// Whether each scenario's reused result is the visible (committed)
    /// one, which stays in place; otherwise it is staged or computed now.
    visible: Vec<bool>,
    /// Unfinished Monte-Carlo scenarios, resumed after their last saved run.
    accs: HashMap<usize, ScenarioAcc>,
    /// The jobs still to compute, in order.
    jobs: Vec<jobs::Job>,
}

impl Resume {
    /// Reads what `share`'s folder holds of this study: its committed
    /// results (visible) and its staging area's resume state (nothing when
    /// `recompute`, a shard's whole-run results never, a VBI-only run none),
    /// and prunes the staging area to what is reused.
    fn load(
        study: &Study,
        opts: &RunOptions,
        share: &Share,
        recompute: bool,
        staging: Option<&Staging>,
    ) -> Result<Resume> {
        let n = study.scenarios.len();
        let vis = share.dir.join("scenarios");
        let stg = staging.map(|s| s.root().join("scenarios"));
        let hashes: Vec<String> = study
            .scenarios
            .iter()
            .map(|s| scenario_hash(study, s))
            .collect();
        let reading = !opts.vbi_only && !recompute;
        let (mut results, mut visible) = (vec![None; n], vec![false; n]);
        if reading && opts.shard.is_none() {
            let v = sink::finished(study, &vis, &hashes);
            let s = stg.as_ref().map(|d| sink::finished(study, d, &hashes));
            for (i, r) in v.into_iter().enumerate() {
                visible[i] = r.is_some();
                results[i] = r.or_else(|| s.as_ref().and_then(|s| s[i].clone()));
            }
        }
        // A shard's scenario is finished when its part holds exactly its runs.
        let part_in = |d: &std::path::Path, i: usize| {
            sink::read_acc(&d.join(&study.scenarios[i].id), sink::PART, &hashes[i])
                .ok()
                .flatten()
                .is_some_and(|a| a.runs() == share.runs[i] && a.sound(study))
        };
        let mut staged_done = vec![false; n];
        let done: Vec<bool> = (0..n)
            .map(|i| {
                if share.runs[i].is_empty() || results[i].is_some() {
                    staged_done[i] = results[i].is_some() && !visible[i];
                    return true;
                }
                if opts.shard.is_none() || !reading {
                    return false;
                }
                if part_in(&vis, i) {
                    visible[i] = true;
                    return true;
                }
                staged_done[i] = stg.as_ref().is_some_and(|d| part_in(d, i));
                staged_done[i]
            })
            .collect();
        let reused: Vec<String> = study
            .scenarios
            .iter()
            .enumerate()
            .filter(|&(i, _)| done[i] && !share.runs[i].is_empty())
            .map(|(_, s)| s.id.clone())
            .collect();
        let pending: Vec<usize> = (0..n).filter(|&i| !done[i]).collect();
        // Unfinished Monte-Carlo scenarios resume after their last saved run.
        let mut accs: HashMap<usize, ScenarioAcc> = HashMap::new();
        if let (true, Some(d), Some(_)) = (reading, &stg, &study.montecarlo) {
            for &i in &pending {
                let s = &study.scenarios[i];
                let saved = sink::read_acc(&d.join(&s.id), sink::PARTIAL, &hashes[i]);
                if let Ok(Some(acc)) = saved {
                    let r = &share.runs[i];
                    // A damaged or edited partial is no resume point: the
                    // scenario starts over.
                    if acc.start_run == r.start && acc.runs().end < r.end && acc.sound(study) {
                        accs.insert(i, acc);
                    }
                }
            }
        }
        // The staging area keeps what is reused, and the record it staged
        // (whose counters a shard continues); the rest is stale.
        if let Some(st) = staging {
            let mut keep: Vec<String> = (0..n)
                .filter(|&i| staged_done[i] || accs.contains_key(&i))
                .map(|i| format!("scenarios/{}", study.scenarios[i].id))
                .collect();
            keep.push(record_file(opts).to_string());
            st.keep_only(&keep)?;
        }
        let jobs: Vec<jobs::Job> = jobs::pending_jobs(study, &pending)
            .into_iter()
            .filter(|j| share.runs[j.scenario].contains(&j.run))
            .filter(|j| accs.get(&j.scenario).is_none_or(|a| j.run >= a.runs().end))
            .collect();
        Ok(Resume {
            hashes,
            results,
            done,
            reused,
            visible,
            accs,
            jobs,
        })
    }
}

/// Stage clocks and counters of the chunk loop.
#[derive(Default)]
struct Progress {
    computed: Vec<String>,
    crossings: usize,
    vbi_s: f64,
    transform_s: f64,
    reduce_s: f64,
    wait_s: f64,
    coefficient_bytes: u64,
    interrupted: bool,
    /// Stage time that ran concurrently with another stage (s).
    overlap_s: f64,
}

fn run_inner(
    study: &Study,
    opts: &RunOptions,
    threads: usize,
    pool: &rayon::ThreadPool,
) -> Result<RunReport> {
    let t_start = Instant::now();
    let share = Share::of(study, opts);
    preflight::check(study, threads, share.jobs(), opts.memory_budget)?;
    if opts.vbi_only {
        return run_stages(study, opts, threads, pool, &share, None, t_start);
    }
    crate::io::commit::refuse_inputs_at(&share.dir, &study.inputs, &output::is_study_output)?;
    // One writer per folder; a whole run leaves the shards' folders to them.
    let lock = DirLock::acquire(&share.dir, &[SHARDS_DIR])?;
    let staging = Staging::open(&share.dir)?;
    let r = run_stages(study, opts, threads, pool, &share, Some(&staging), t_start);
    if r.is_err() {
        // The visible folder is as it was; finished work stays staged for a rerun.
        if staging.holds(&["result.json", sink::PARTIAL, sink::PART]) {
            eprintln!(
                "driveby: {}: nothing visible changed; the work this run finished is kept in {} for a rerun",
                share.dir.display(),
                staging.root().display()
            );
        } else {
            let _ = staging.clear();
        }
    }
    drop(lock);
    r
}

/// The record file of a run's folder: the manifest, or a shard's record.
fn record_file(opts: &RunOptions) -> &'static str {
    if opts.shard.is_some() {
        super::shard::RECORD_FILE
    } else {
        output::MANIFEST_FILE
    }
}

/// The stages of a run whose folder is locked (`staging`: its staging
/// area; `None` for a VBI-only run, which writes nothing).
fn run_stages(
    study: &Study,
    opts: &RunOptions,
    threads: usize,
    pool: &rayon::ThreadPool,
    share: &Share,
    staging: Option<&Staging>,
    t_start: Instant,
) -> Result<RunReport> {
    let mut transformer = make_transformer(opts, pool)?;
    let recompute = staging.is_some() && check_prior(study, opts, share, &transformer)?;
    if let Some(st) = staging {
        // Staged work of another study or backend is not this run's to resume.
        let staged = Prior::read(st.root(), record_file(opts));
        if recompute
            || staged
                .is_some_and(|p| p.study_sha256 != study.hash || p.backend != transformer.name())
        {
            st.clear()?;
        }
    }
    let mut resume = Resume::load(study, opts, share, recompute, staging)?;
    // The provenance first (staged), so that a run killed at any point leaves it.
    if let Some(st) = staging {
        write_provenance(study, opts, st, &transformer, &resume, threads)?;
    }
    let total_crossings = resume.jobs.len() * jobs::crossings_per_job(study);
    let bar = progress_bar(study, opts, total_crossings);
    if let Some(c) = &opts.counters {
        c.total
            .store(total_crossings, std::sync::atomic::Ordering::Relaxed);
    }
    let stage_dir = staging.map_or(share.dir.as_path(), |s| s.root());
    let progress = run_chunks(
        study,
        opts,
        threads,
        pool,
        share,
        stage_dir,
        &mut transformer,
        &mut resume,
        &bar,
    )?;
    bar.finish_and_clear();
    let Some(staging) = staging else {
        return Ok(vbi_only_report(&progress, &resume, threads, t_start));
    };
    let report = RunReport {
        computed: progress.computed,
        reused: resume.reused.clone(),
        crossings: progress.crossings,
        wall_s: t_start.elapsed().as_secs_f64(),
        vbi_s: progress.vbi_s,
        transform_s: progress.transform_s,
        coefficient_bytes: progress.coefficient_bytes,
        bytes_read_back: transformer.bytes_read_back(),
        backend_fallback: transformer.fell_back(),
        reduce_write_s: progress.reduce_s,
        overlap_s: progress.overlap_s,
        wait_s: progress.wait_s,
        backend: transformer.name(),
        adapter: transformer.adapter(),
        threads,
        interrupted: progress.interrupted,
        gpu_cost_model: transformer.gpu_cost_model(),
    };
    finish(study, opts, share, staging, &resume, &report)?;
    Ok(report)
}

/// The transform backend, made on the pool so that the CPU backend sizes
/// itself to it (the CPU one for a VBI-only run, which transforms nothing).
fn make_transformer(opts: &RunOptions, pool: &rayon::ThreadPool) -> Result<Transformer> {
    pool.install(|| {
        if opts.vbi_only {
            Transformer::new(BackendChoice::Cpu)
        } else {
            Transformer::with_gpu_calibration(opts.backend, opts.gpu_calibration.as_deref())
        }
    })
}

/// What the folder holds: another study's or another backend's results?
/// True when its results are to be recomputed ([`prior::check`]).
fn check_prior(
    study: &Study,
    opts: &RunOptions,
    share: &Share,
    transformer: &Transformer,
) -> Result<bool> {
    prior::check(
        Prior::read(&share.dir, record_file(opts)).as_ref(),
        study,
        &transformer.name(),
        opts.force,
        &share.dir,
    )
}

/// Stages the provenance of a run that has started: the manifest, or the
/// shard's record (counters continued from the staged or committed one).
fn write_provenance(
    study: &Study,
    opts: &RunOptions,
    staging: &Staging,
    transformer: &Transformer,
    resume: &Resume,
    threads: usize,
) -> Result<()> {
    let mut start = RunReport::started(
        transformer.name(),
        transformer.adapter(),
        threads,
        resume.reused.clone(),
    );
    start.gpu_cost_model = transformer.gpu_cost_model();
    let root = staging.root();
    std::fs::create_dir_all(root).map_err(|e| Error::io(root, e))?;
    match opts.shard {
        Some(shard) => ShardRecord::new(
            study,
            shard,
            &start,
            false,
            true,
            opts.study_path.as_deref(),
            &[root, staging.out()],
        )
        .write(root),
        None => output::write_manifest(study, &start, &resume.hashes, &[], root),
    }
}

/// A progress bar on stderr over `total` crossings, or a hidden one.
fn progress_bar(study: &Study, opts: &RunOptions, total: usize) -> indicatif::ProgressBar {
    if !opts.progress {
        return indicatif::ProgressBar::hidden();
    }
    let b = indicatif::ProgressBar::with_draw_target(
        Some(total as u64),
        indicatif::ProgressDrawTarget::stderr(),
    );
    b.set_style(
        indicatif::ProgressStyle::with_template(
            "{msg} [{bar:30}] {pos}/{len} crossings, {per_sec}, ETA {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    b.set_message(study.name.clone());
    b
}

/// The chunk loop: simulate → reduce as a two-stage pipeline. A producer
/// thread simulates chunk k + 1 (on the pool) while this thread transforms,
/// reduces and writes chunk k. The queue holds one chunk, so at most three
/// chunks of signals are alive at once.
#[allow(clippy::too_many_arguments)]
fn run_chunks(
    study: &Study,
    opts: &RunOptions,
    threads: usize,
    pool: &rayon::ThreadPool,
    share: &Share,
    stage_dir: &std::path::Path,
    transformer: &mut Transformer,
    resume: &mut Resume,
    bar: &indicatif::ProgressBar,
) -> Result<Progress> {
    let sdir = stage_dir.join("scenarios");
    let per_job = jobs::crossings_per_job(study);
    let mut p = Progress::default();
    let mut runs_done = 0usize;
    let chunk_jobs = (8 * threads).max(8);
    let mut last_summary = Instant::now();
    let signal_plan = study.signal_plan();
    let all_jobs = std::mem::take(&mut resume.jobs);
    let chunks: Vec<&[jobs::Job]> = all_jobs.chunks(chunk_jobs).collect();
    let loop_start = Instant::now();

    std::thread::scope(|scope| -> Result<()> {
        let (tx, rx) = std::sync::mpsc::sync_channel::<Result<Batch>>(1);
        let chunks = &chunks;
        scope.spawn(move || {
            let mut bridges = BridgeCache::default();
            for chunk in chunks {
                let t0 = Instant::now();
                let batch = pool.install(|| -> Result<Batch> {
                    let cjobs: Vec<CrossingJob> = chunk
                        .iter()
                        .flat_map(|&j| jobs::crossing_jobs(study, j))
                        .collect();
                    bridges.prepare(&cjobs)?;
                    let sims = simulate::simulate_all(&bridges, &cjobs, &signal_plan, &|| {
                        bar.inc(1);
                        if let Some(c) = &opts.counters {
                            c.done.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        }
                    })?;
                    Ok(Batch {
                        cjobs,
                        sims,
                        vbi_s: t0.elapsed().as_secs_f64(),
                    })
                });
                let failed = batch.is_err();
                if tx.send(batch).is_err() || failed {
                    break;
                }
            }
        });
        for chunk in chunks.iter() {
            let tw = Instant::now();
            let Ok(batch) = rx.recv() else { break };
            p.wait_s += tw.elapsed().as_secs_f64();
            let Batch {
                cjobs,
                sims,
                vbi_s: v,
            } = batch?;
            p.vbi_s += v;
            p.crossings += sims.len();
            if opts.vbi_only {
                if opts.cancelled() {
                    p.interrupted = true;
                    break;
                }
                continue;
            }

            let t1 = Instant::now();
            let (reduced, bytes) = reduce::reduce_chunk(transformer, study, chunk, &cjobs, &sims)?;
            p.transform_s += t1.elapsed().as_secs_f64();
            p.coefficient_bytes += bytes;

            let t2 = Instant::now();
            for (ji, (&job, maps)) in chunk.iter().zip(&reduced).enumerate() {
                let s = &study.scenarios[job.scenario];
                let dir = sdir.join(&s.id);
                let mut acc = resume.accs.remove(&job.scenario);
                reduce::accumulate(study, job, ji * per_job, &cjobs, &sims, maps, &mut acc);
                sink::write_maps(study, s, &dir, maps)?;
                let acc = acc.expect("created by accumulate");
                if acc.runs().end < share.runs[job.scenario].end {
                    resume.accs.insert(job.scenario, acc);
                    continue;
                }
                let hash = &resume.hashes[job.scenario];
                if opts.shard.is_some() {
                    sink::write_acc(&dir, sink::PART, hash, &acc)?;
                    sink::remove(&dir, sink::PARTIAL)?;
                } else {
                    let res = reduce::finish(study, s, hash, &acc);
                    sink::write_scenario(study, s, &dir, &acc, &res)?;
                    resume.results[job.scenario] = Some(res);
                }
                resume.done[job.scenario] = true;
                p.computed.push(s.id.clone());
                if opts.stop_after.is_some_and(|k| p.computed.len() >= k) {
                    p.interrupted = true;
                    break;
                }
            }
            if p.interrupted {
                p.reduce_s += t2.elapsed().as_secs_f64();
                break;
            }
            runs_done += chunk.len();
            // Save unfinished scenarios, so an interruption loses at most a chunk.
            for (&si, acc) in &resume.accs {
                let dir = sdir.join(&study.scenarios[si].id);
                sink::write_acc(&dir, sink::PARTIAL, &resume.hashes[si], acc)?;
            }
            // Keep the staged summary.csv current on long runs (at most every
            // 5 s): what the run has finished, readable while it runs.
            if opts.shard.is_none() && last_summary.elapsed().as_secs_f64() > 5.0 {
                let finished: Vec<&ScenarioResult> = resume.results.iter().flatten().collect();
                output::write_summary(study, &finished, stage_dir)?;
                last_summary = Instant::now();
            }
            p.reduce_s += t2.elapsed().as_secs_f64();
            if opts.stop_after_runs.is_some_and(|k| runs_done >= k) || opts.cancelled() {
                p.interrupted = true;
                break;
            }
        }
        Ok(())
    })?;
    p.overlap_s =
        (p.vbi_s + p.transform_s + p.reduce_s - loop_start.elapsed().as_secs_f64()).max(0.0);
    Ok(p)
}

/// The report of a VBI-only run: crossings and their time, nothing written.
fn vbi_only_report(p: &Progress, resume: &Resume, threads: usize, t_start: Instant) -> RunReport {
    RunReport {
        computed: Vec::new(),
        reused: resume.reused.clone(),
        crossings: p.crossings,
        wall_s: t_start.elapsed().as_secs_f64(),
        vbi_s: p.vbi_s,
        transform_s: 0.0,
        coefficient_bytes: 0,
        bytes_read_back: 0,
        backend_fallback: None,
        reduce_write_s: 0.0,
        overlap_s: p.overlap_s,
        wait_s: p.wait_s,
        backend: "none (vbi-only)".into(),
        adapter: String::new(),
        threads,
        interrupted: false,
        gpu_cost_model: None,
    }
}

/// Writes what a finished (or interrupted) run leaves into the staging
/// area — the shard's record, or the summary, the study tables (complete
/// runs) and the manifest — and commits a complete run's set. An
/// interrupted run commits nothing: its state stays staged for the rerun.
fn finish(
    study: &Study,
    opts: &RunOptions,
    share: &Share,
    staging: &Staging,
    resume: &Resume,
    report: &RunReport,
) -> Result<()> {
    let root = staging.root();
    let record = record_file(opts);
    let earlier = crate::io::commit::listed(&share.dir, record);
    // The committed files of the scenarios reused in place stay in the set.
    let kept: Vec<String> =
        earlier
            .iter()
            .filter(|f| {
                study.scenarios.iter().enumerate().any(|(i, s)| {
                    resume.visible[i] && f.starts_with(&format!("scenarios/{}/", s.id))
                })
            })
            .cloned()
            .collect();
    let commit = Commit {
        record,
        kept,
        earlier,
        inputs: study.inputs.clone(),
        hidden: &[sink::PARTIAL],
    };
    let complete = !report.interrupted && resume.done.iter().all(|&d| d);
    if let Some(shard) = opts.shard {
        let mut rec = ShardRecord::new(
            study,
            shard,
            report,
            complete,
            false,
            opts.study_path.as_deref(),
            &[root, &share.dir],
        );
        if !complete {
            return rec.write(root);
        }
        staging.commit(commit, |files| {
            rec.files = files.to_vec();
            rec.write(root)
        })
    } else {
        let finished: Vec<&ScenarioResult> = resume.results.iter().flatten().collect();
        output::write_summary(study, &finished, root)?;
        if !complete {
            return output::write_manifest(study, report, &resume.hashes, &[], root);
        }
        output::write_study_outputs(study, &finished, root, &[root, &share.dir])?;
        staging.commit(commit, |files| {
            output::write_manifest(study, report, &resume.hashes, files, root)
        })
    }
}
