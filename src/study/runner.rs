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
use std::path::PathBuf;
use std::time::Instant;

use super::jobs::{self, CrossingJob};
use super::output;
use super::reduce::{self, ScenarioAcc};
use super::results::{RunReport, ScenarioResult};
use super::simulate::{self, BridgeCache};
use super::sink;
use super::spec::{Channel, Scenario, Study};
use super::transform::{BackendChoice, Transformer};
use crate::cwt::maps::scale_band;
use crate::error::{Error, Result};
use crate::physics::road::RoadProfile;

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
}

/// Hash of everything that determines a scenario's results.
pub fn scenario_hash(study: &Study, s: &Scenario) -> String {
    use sha2::Digest;
    let text = format!(
        "{}|{:?}|{:?}|{:?}|{:?}|{:?}|{}|{:?}|{:?}|{}|{}|{}|{}",
        env!("CARGO_PKG_VERSION"),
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
    let threads = opts.jobs.unwrap_or_else(rayon::current_num_threads).max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Backend(format!("thread pool: {e}")))?;
    // The stages enter the pool themselves: the reduce stage (this thread)
    // must not occupy a pool worker while it waits for the simulate stage.
    run_inner(study, opts, threads, &pool)
}

/// Checks, before any crossing runs, that every scenario's band holds at
/// least one of the transform's frequencies and that its vehicle builds.
fn preflight(study: &Study) -> Result<()> {
    for s in &study.scenarios {
        let v = s.test.vehicle.build("")?;
        let band = reduce::band_for(study, &v.frequencies_hz());
        let scales = study.scales(s.test.crossing.fs);
        scale_band(
            &study.kernel,
            &scales,
            s.test.crossing.fs,
            band[0],
            band[1],
            "transform.band-hz",
        )
        .map_err(|e| match e {
            Error::Invalid {
                name,
                value,
                allowed,
            } => Error::Invalid {
                name: format!("{name} (scenario {}: {})", s.id, s.label()),
                value,
                allowed,
            },
            other => other,
        })?;
        // A road from file must cover every axle's travel, reference included.
        for setup in [&s.test, &s.reference] {
            let cs = &setup.crossing;
            if cs.road.file.is_some() {
                let v = setup.vehicle.build("")?;
                let (lo, hi) = crate::physics::crossing::travel(setup.beam.span, &v, cs);
                RoadProfile::new(&cs.road)
                    .require(lo, hi)
                    .map_err(|e| Error::Input(format!("scenario {} ({}): {e}", s.id, s.label())))?;
            }
        }
        if study.channels.contains(&Channel::Axle2) && v.axles.len() < 2 {
            return Err(Error::invalid(
                "output.channels",
                "axle2",
                format!("vehicle {} of scenario {} has one axle", v.name, s.id),
            ));
        }
    }
    Ok(())
}

fn run_inner(
    study: &Study,
    opts: &RunOptions,
    threads: usize,
    pool: &rayon::ThreadPool,
) -> Result<RunReport> {
    let t_start = Instant::now();
    preflight(study)?;
    let out = &opts.out_dir;
    let sdir = out.join("scenarios");
    if !opts.vbi_only {
        std::fs::create_dir_all(&sdir).map_err(|e| Error::io(&sdir, e))?;
    }
    // Made on the pool, so that the CPU backend sizes itself to it.
    let mut transformer = pool.install(|| {
        Transformer::new(if opts.vbi_only {
            BackendChoice::Cpu
        } else {
            opts.backend
        })
    })?;

    // Resume: which scenarios are finished?
    let hashes: Vec<String> = study
        .scenarios
        .iter()
        .map(|s| scenario_hash(study, s))
        .collect();
    let mut results: Vec<Option<ScenarioResult>> = if opts.vbi_only {
        vec![None; study.scenarios.len()]
    } else {
        sink::finished(study, &sdir, &hashes)
    };
    let reused: Vec<String> = study
        .scenarios
        .iter()
        .zip(&results)
        .filter(|(_, r)| r.is_some())
        .map(|(s, _)| s.id.clone())
        .collect();
    let pending: Vec<usize> = (0..study.scenarios.len())
        .filter(|&i| results[i].is_none())
        .collect();
    let runs = study.montecarlo.as_ref().map_or(1, |m| m.runs);
    let per_job = jobs::crossings_per_job(study);
    // Unfinished Monte-Carlo scenarios resume after their last saved run.
    let mut accs: HashMap<usize, ScenarioAcc> = HashMap::new();
    if !opts.vbi_only && study.montecarlo.is_some() {
        for &i in &pending {
            let s = &study.scenarios[i];
            if let Some(acc) = sink::read_partial(&sdir.join(&s.id), &hashes[i]) {
                if acc.done_jobs < runs {
                    accs.insert(i, acc);
                }
            }
        }
    }
    let all_jobs: Vec<jobs::Job> = jobs::pending_jobs(study, &pending)
        .into_iter()
        .filter(|j| accs.get(&j.scenario).is_none_or(|a| j.run >= a.done_jobs))
        .collect();
    let total_crossings = all_jobs.len() * per_job;

    let bar = if opts.progress {
        let b = indicatif::ProgressBar::with_draw_target(
            Some(total_crossings as u64),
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
    } else {
        indicatif::ProgressBar::hidden()
    };

    let mut computed = Vec::new();
    let mut runs_done = 0usize;
    let (mut vbi_s, mut transform_s, mut reduce_s, mut wait_s) = (0.0, 0.0, 0.0, 0.0);
    let mut coefficient_bytes = 0u64;
    let mut crossings_done = 0usize;
    let chunk_jobs = (8 * threads).max(8);
    let mut interrupted = false;
    let mut last_summary = Instant::now();
    let snr = study.montecarlo.as_ref().and_then(|m| m.snr_db);
    let chunks: Vec<&[jobs::Job]> = all_jobs.chunks(chunk_jobs).collect();
    let loop_start = Instant::now();

    // Simulate → reduce as a two-stage pipeline: a producer thread simulates
    // chunk k + 1 (on the pool) while this thread transforms, reduces and
    // writes chunk k. The queue holds one chunk, so at most three chunks of
    // signals are alive at once.
    std::thread::scope(|scope| -> Result<()> {
        let (tx, rx) = std::sync::mpsc::sync_channel::<Result<Batch>>(1);
        let (chunks, bar) = (&chunks, &bar);
        scope.spawn(move || {
            let mut bridges = BridgeCache::default();
            for chunk in chunks {
                let t0 = Instant::now();
                let batch = pool.install(|| -> Result<Batch> {
                    let cjobs: Vec<CrossingJob> = chunk
                        .iter()
                        .flat_map(|&j| jobs::crossing_jobs(study, j))
                        .collect();
                    bridges.prepare(&cjobs);
                    let sims =
                        simulate::simulate_all(&bridges, &cjobs, &study.channels, snr, &|| {
                            bar.inc(1)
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
            wait_s += tw.elapsed().as_secs_f64();
            let Batch {
                cjobs,
                sims,
                vbi_s: v,
            } = batch?;
            vbi_s += v;
            crossings_done += sims.len();
            if opts.vbi_only {
                continue;
            }

            let t1 = Instant::now();
            let (reduced, bytes) =
                reduce::reduce_chunk(&mut transformer, study, chunk, &cjobs, &sims)?;
            transform_s += t1.elapsed().as_secs_f64();
            coefficient_bytes += bytes;

            let t2 = Instant::now();
            for (ji, (&job, maps)) in chunk.iter().zip(&reduced).enumerate() {
                let s = &study.scenarios[job.scenario];
                let dir = sdir.join(&s.id);
                let mut acc = accs.remove(&job.scenario);
                reduce::accumulate(study, job, ji * per_job, &cjobs, &sims, maps, &mut acc);
                sink::write_maps(study, s, &dir, maps)?;
                let acc = acc.expect("created by accumulate");
                if acc.done_jobs < runs {
                    accs.insert(job.scenario, acc);
                    continue;
                }
                let res = reduce::finish(study, s, &hashes[job.scenario], &acc);
                sink::write_scenario(study, s, &dir, &acc, &res)?;
                results[job.scenario] = Some(res);
                computed.push(s.id.clone());
                if opts.stop_after.is_some_and(|k| computed.len() >= k) {
                    interrupted = true;
                    break;
                }
            }
            if interrupted {
                reduce_s += t2.elapsed().as_secs_f64();
                break;
            }
            runs_done += chunk.len();
            // Save unfinished scenarios, so an interruption loses at most a chunk.
            for (&si, acc) in &accs {
                sink::write_partial(&sdir.join(&study.scenarios[si].id), &hashes[si], acc)?;
            }
            // Keep summary.csv current on long runs (at most every 5 s), so an
            // interrupted run leaves a summary of what it finished.
            if last_summary.elapsed().as_secs_f64() > 5.0 {
                let finished: Vec<&ScenarioResult> = results.iter().flatten().collect();
                output::write_summary(study, &finished, out)?;
                last_summary = Instant::now();
            }
            reduce_s += t2.elapsed().as_secs_f64();
            if opts.stop_after_runs.is_some_and(|k| runs_done >= k) {
                interrupted = true;
                break;
            }
        }
        Ok(())
    })?;
    // Stage time that ran concurrently with another stage (s).
    let overlap_s = (vbi_s + transform_s + reduce_s - loop_start.elapsed().as_secs_f64()).max(0.0);
    bar.finish_and_clear();
    if opts.vbi_only {
        return Ok(RunReport {
            computed: Vec::new(),
            reused,
            crossings: crossings_done,
            wall_s: t_start.elapsed().as_secs_f64(),
            vbi_s,
            transform_s: 0.0,
            coefficient_bytes: 0,
            bytes_read_back: 0,
            backend_fallback: None,
            reduce_write_s: 0.0,
            overlap_s,
            wait_s,
            backend: "none (vbi-only)".into(),
            adapter: String::new(),
            threads,
            interrupted: false,
        });
    }

    let report = RunReport {
        computed,
        reused,
        crossings: crossings_done,
        wall_s: t_start.elapsed().as_secs_f64(),
        vbi_s,
        transform_s,
        coefficient_bytes,
        bytes_read_back: transformer.bytes_read_back(),
        backend_fallback: transformer.fell_back(),
        reduce_write_s: reduce_s,
        overlap_s,
        wait_s,
        backend: transformer.name(),
        adapter: transformer.adapter(),
        threads,
        interrupted,
    };
    let finished: Vec<&ScenarioResult> = results.iter().flatten().collect();
    output::write_summary(study, &finished, out)?;
    if !interrupted {
        output::write_study_outputs(study, &finished, out)?;
    }
    output::write_manifest(study, &report, &hashes, out)?;
    Ok(report)
}
