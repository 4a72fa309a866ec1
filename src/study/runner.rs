//! Scenarios → crossings (rayon) → batched transform → ΔW and indicators →
//! files. Work is cut into chunks of *jobs* (one job = one scenario, or one
//! Monte-Carlo run of a scenario: 2 or 3 crossings). For each chunk the
//! crossings run in parallel, their signals go to the transform backend in
//! batches of equal length, the ΔW maps are reduced to indicators and the
//! maps that are kept are written at once; nothing but indicators outlives
//! a chunk, so memory stays flat in the number of crossings. A scenario is
//! finished when its `result.json` is written (atomically, last); a rerun
//! skips every scenario whose `result.json` carries the same scenario hash.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::indicators::{self, band_rows, Indicators, MapGeometry};
use super::output;
use super::plot;
use super::spec::{derive_seed, Channel, CrossingSetup, Pairing, Scenario, Study};
use super::stats::{self, McStats};
use super::transform::{BackendChoice, Transformer};
use crate::error::{Error, Result};
use crate::physics::bridge::BridgeModel;
use crate::physics::crossing::{simulate, Crossing};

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
    /// Benchmark aid: simulate every pending crossing exactly as a real run
    /// does (same chunks, same threads), then discard the signals: no
    /// transform, no files. Measures the VBI-only crossing rate.
    pub vbi_only: bool,
}

/// What a run did.
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    /// Scenarios computed in this run.
    pub computed: Vec<String>,
    /// Scenarios found finished on disk and reused.
    pub reused: Vec<String>,
    /// Crossings simulated in this run.
    pub crossings: usize,
    /// Wall time (s).
    pub wall_s: f64,
    /// Wall time spent simulating crossings (s).
    pub vbi_s: f64,
    /// Wall time spent in the transform (s).
    pub transform_s: f64,
    /// Wall time spent in ΔW, indicators and writing (s).
    pub reduce_write_s: f64,
    /// Backend name.
    pub backend: String,
    /// Adapter.
    pub adapter: String,
    /// Threads.
    pub threads: usize,
    /// True when the run stopped early (`stop_after`).
    pub interrupted: bool,
}

/// Lift-off facts of one crossing.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct LiftInfo {
    /// Smallest wheel load over all axles (N).
    pub min_wheel_load_n: f64,
    /// Axles that lifted off (1-based), with the first time (s).
    pub liftoff: Vec<(usize, f64)>,
}

/// The finished result of one scenario, as stored in `result.json`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct ScenarioResult {
    /// Scenario id (`s0000`).
    pub id: String,
    /// Human label.
    pub label: String,
    /// Scenario hash (inputs + program version).
    pub hash: String,
    /// Case label.
    pub case: String,
    /// Swept values.
    pub swept: Vec<(String, String)>,
    /// Per channel (in study order): the indicators (Monte-Carlo: of run 0).
    pub indicators: Vec<(String, Indicators)>,
    /// Per channel: Monte-Carlo statistics.
    pub montecarlo: Vec<(String, McStats)>,
    /// Damaged element of the tested bridge (m), if any.
    pub element_m: Option<(f64, f64)>,
    /// Samples per signal.
    pub samples: usize,
    /// Crossings simulated.
    pub crossings: usize,
    /// Lift-off in the tested crossing (Monte-Carlo: worst over runs).
    pub test_lift: LiftInfo,
    /// Lift-off in the reference crossing (Monte-Carlo: worst over runs).
    pub reference_lift: LiftInfo,
    /// Vehicle rigid-ground frequencies (Hz).
    pub vehicle_hz: Vec<f64>,
    /// Band used (Hz).
    pub band_hz: [f64; 2],
    /// Integration step used (s).
    pub dt_s: f64,
}

/// One crossing to simulate.
struct CrossingJob {
    setup: CrossingSetup,
    road_seed: Option<u64>,
    noise_seed: Option<u64>,
}

/// Signals of one simulated crossing, per study channel, f32.
struct Simulated {
    signals: Vec<Vec<f32>>,
    lift: LiftInfo,
    dt: f64,
}

/// Per-scenario accumulator while its jobs run.
struct Acc {
    h0: Vec<Vec<f64>>,
    h1: Vec<Vec<f64>>,
    loc: Vec<Vec<f64>>,
    seeds: Vec<(u64, u64)>,
    first: Vec<Option<Indicators>>,
    test_lift: LiftInfo,
    reference_lift: LiftInfo,
    samples: usize,
    dt: f64,
    done_jobs: usize,
}

fn worst(a: &mut LiftInfo, b: &LiftInfo, first: bool) {
    if first || b.min_wheel_load_n < a.min_wheel_load_n {
        a.min_wheel_load_n = b.min_wheel_load_n;
    }
    for l in &b.liftoff {
        if !a.liftoff.iter().any(|x| x.0 == l.0) {
            a.liftoff.push(*l);
        }
    }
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

/// Band (Hz) of a scenario: the study's, or around the vehicle frequencies.
fn band_for(study: &Study, vehicle_hz: &[f64]) -> [f64; 2] {
    if let Some(b) = study.band_hz {
        return b;
    }
    let lo = vehicle_hz.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = vehicle_hz.iter().cloned().fold(0.0, f64::max);
    if vehicle_hz.is_empty() {
        // A moving force has no frequency of its own: use the whole map.
        [0.0, f64::INFINITY]
    } else {
        [0.75 * lo, 1.25 * hi]
    }
}

/// Runs a study; see the module docs.
pub fn run(study: &Study, opts: &RunOptions) -> Result<RunReport> {
    let threads = opts.jobs.unwrap_or_else(rayon::current_num_threads).max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Backend(format!("thread pool: {e}")))?;
    pool.install(|| run_inner(study, opts, threads))
}

/// Checks, before any crossing runs, that every scenario's band holds at
/// least one of the transform's frequencies and that its vehicle builds.
fn preflight(study: &Study) -> Result<()> {
    for s in &study.scenarios {
        let v = s.test.vehicle.build("")?;
        let band = band_for(study, &v.frequencies_hz());
        let scales = study.scales(s.test.crossing.fs);
        band_rows(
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

fn run_inner(study: &Study, opts: &RunOptions, threads: usize) -> Result<RunReport> {
    let t_start = Instant::now();
    preflight(study)?;
    let out = &opts.out_dir;
    let sdir = out.join("scenarios");
    if !opts.vbi_only {
        std::fs::create_dir_all(&sdir).map_err(|e| Error::io(&sdir, e))?;
    }
    let mut transformer = Transformer::new(if opts.vbi_only {
        BackendChoice::Cpu
    } else {
        opts.backend
    })?;

    // Resume: which scenarios are finished?
    let hashes: Vec<String> = study
        .scenarios
        .iter()
        .map(|s| scenario_hash(study, s))
        .collect();
    let mut results: Vec<Option<ScenarioResult>> = vec![None; study.scenarios.len()];
    let mut reused = Vec::new();
    for (i, s) in study.scenarios.iter().enumerate() {
        if opts.vbi_only {
            break;
        }
        let p = sdir.join(&s.id).join("result.json");
        if let Ok(text) = std::fs::read_to_string(&p) {
            if let Ok(r) = serde_json::from_str::<ScenarioResult>(&text) {
                if r.hash == hashes[i] {
                    results[i] = Some(r);
                    reused.push(s.id.clone());
                }
            }
        }
    }
    let pending: Vec<usize> = (0..study.scenarios.len())
        .filter(|&i| results[i].is_none())
        .collect();
    let runs = study.montecarlo.as_ref().map_or(1, |m| m.runs);
    let per_job = if study.montecarlo.is_some() { 3 } else { 2 };
    let jobs: Vec<(usize, usize)> = pending
        .iter()
        .flat_map(|&s| (0..runs).map(move |r| (s, r)))
        .collect();
    let total_crossings = jobs.len() * per_job;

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

    let mut bridges: HashMap<String, Arc<BridgeModel>> = HashMap::new();
    let mut accs: HashMap<usize, Acc> = HashMap::new();
    let mut computed = Vec::new();
    let (mut vbi_s, mut transform_s, mut reduce_s) = (0.0, 0.0, 0.0);
    let mut crossings_done = 0usize;
    let chunk_jobs = (8 * threads).max(8);
    let mut interrupted = false;
    let mut last_summary = Instant::now();

    'chunks: for chunk in jobs.chunks(chunk_jobs) {
        // Crossing jobs of this chunk.
        let mut cjobs: Vec<CrossingJob> = Vec::with_capacity(chunk.len() * per_job);
        for &(si, r) in chunk {
            let s = &study.scenarios[si];
            match &study.montecarlo {
                None => {
                    cjobs.push(CrossingJob {
                        setup: s.reference.clone(),
                        road_seed: None,
                        noise_seed: None,
                    });
                    cjobs.push(CrossingJob {
                        setup: s.test.clone(),
                        road_seed: None,
                        noise_seed: None,
                    });
                }
                Some(mc) => {
                    let r64 = r as u64;
                    let ref_seed = derive_seed(mc.seed, r64, 0);
                    let test_seed = match mc.pairing {
                        Pairing::Paired => ref_seed,
                        Pairing::Independent => derive_seed(mc.seed, r64, 1),
                    };
                    let noise = |k: u64| mc.snr_db.map(|_| derive_seed(mc.seed, r64, 10 + k));
                    cjobs.push(CrossingJob {
                        setup: s.reference.clone(),
                        road_seed: Some(ref_seed),
                        noise_seed: noise(0),
                    });
                    cjobs.push(CrossingJob {
                        setup: s.test.clone(),
                        road_seed: Some(test_seed),
                        noise_seed: noise(1),
                    });
                    cjobs.push(CrossingJob {
                        setup: s.reference.clone(),
                        road_seed: Some(test_seed),
                        noise_seed: noise(2),
                    });
                }
            }
        }
        // Bridges (built once per distinct BeamSpec).
        let t0 = Instant::now();
        let missing: Vec<(String, crate::physics::beam::BeamSpec)> = {
            let mut m: Vec<(String, crate::physics::beam::BeamSpec)> = Vec::new();
            for j in &cjobs {
                let k = format!("{:?}", j.setup.beam);
                if !bridges.contains_key(&k) && !m.iter().any(|(x, _)| *x == k) {
                    m.push((k, j.setup.beam.clone()));
                }
            }
            m
        };
        let built: Vec<(String, Arc<BridgeModel>)> = missing
            .into_par_iter()
            .map(|(k, b)| (k, Arc::new(BridgeModel::new(&b))))
            .collect();
        bridges.extend(built);
        let snr = study.montecarlo.as_ref().and_then(|m| m.snr_db);
        let sims: Vec<Simulated> = cjobs
            .par_iter()
            .map(|j| {
                let bridge = &bridges[&format!("{:?}", j.setup.beam)];
                let s = simulate_one(bridge, j, &study.channels, snr);
                bar.inc(1);
                s
            })
            .collect::<Result<_>>()?;
        vbi_s += t0.elapsed().as_secs_f64();
        crossings_done += sims.len();
        if opts.vbi_only {
            continue;
        }

        // Transform, grouped by (length, fs).
        let t1 = Instant::now();
        let nch = study.channels.len();
        let mut groups: Vec<((usize, u64), Vec<usize>)> = Vec::new();
        for (i, (j, s)) in cjobs.iter().zip(&sims).enumerate() {
            let key = (s.signals[0].len(), j.setup.crossing.fs.to_bits());
            match groups.iter_mut().find(|g| g.0 == key) {
                Some(g) => g.1.push(i),
                None => groups.push((key, vec![i])),
            }
        }
        let mut coeffs: Vec<Option<Vec<f32>>> = vec![None; sims.len()];
        let mut scales_of: Vec<Vec<f64>> = vec![Vec::new(); sims.len()];
        for ((n, fsb), members) in &groups {
            let fs = f64::from_bits(*fsb);
            let scales = study.scales(fs);
            let ns = scales.len();
            let mut input = Vec::with_capacity(members.len() * nch * n);
            for &i in members {
                for ch in &sims[i].signals {
                    input.extend_from_slice(ch);
                }
            }
            let mut outb = vec![0.0f32; members.len() * nch * ns * n];
            transformer.transform(*n, &scales, &input, study.normalize, &mut outb)?;
            let per = nch * ns * n;
            for (m, &i) in members.iter().enumerate() {
                coeffs[i] = Some(outb[m * per..(m + 1) * per].to_vec());
                scales_of[i] = scales.clone();
            }
        }
        transform_s += t1.elapsed().as_secs_f64();

        // ΔW, indicators, maps.
        let t2 = Instant::now();
        for (ji, &(si, r)) in chunk.iter().enumerate() {
            let s = &study.scenarios[si];
            let base = ji * per_job;
            let w_ref = coeffs[base].as_deref().expect("transformed");
            let w_test = coeffs[base + 1].as_deref().expect("transformed");
            let scales = &scales_of[base];
            let n = sims[base].signals[0].len();
            let ns = scales.len();
            let fs = s.test.crossing.fs;
            let vehicle = s.test.vehicle.build("")?;
            let vhz = vehicle.frequencies_hz();
            let band_hz = band_for(study, &vhz);
            let band = band_rows(scales, fs, band_hz[0], band_hz[1], "transform.band-hz")?;
            let acc = accs.entry(si).or_insert_with(|| Acc {
                h0: vec![Vec::new(); nch],
                h1: vec![Vec::new(); nch],
                loc: vec![Vec::new(); nch],
                seeds: Vec::new(),
                first: vec![None; nch],
                test_lift: LiftInfo::default(),
                reference_lift: LiftInfo::default(),
                samples: n,
                dt: sims[base + 1].dt,
                done_jobs: 0,
            });
            worst(&mut acc.test_lift, &sims[base + 1].lift, acc.done_jobs == 0);
            worst(
                &mut acc.reference_lift,
                &sims[base].lift,
                acc.done_jobs == 0,
            );
            if let Some(j) = cjobs.get(base + 1) {
                acc.seeds
                    .push((cjobs[base].road_seed.unwrap_or(0), j.road_seed.unwrap_or(0)));
            }
            let len = ns * n;
            let mut dw = vec![0.0f32; len];
            let dir = sdir.join(&s.id);
            for (c, ch) in study.channels.iter().enumerate() {
                let offset = match ch {
                    Channel::Axle2 => vehicle.wheelbase(),
                    _ => 0.0,
                };
                let geo = MapGeometry {
                    scales,
                    n,
                    fs,
                    speed: s.test.crossing.speed,
                    axle_offset: offset,
                    band: band.clone(),
                };
                let wr = &w_ref[c * len..(c + 1) * len];
                let wt = &w_test[c * len..(c + 1) * len];
                for ((d, &a), &b) in dw.iter_mut().zip(wt).zip(wr) {
                    *d = a - b;
                }
                let ind = indicators::compute(&dw, &geo);
                let value = |i: &Indicators| match study
                    .montecarlo
                    .as_ref()
                    .map(|m| m.indicator.as_str())
                {
                    Some("peak_abs_diff") => i.peak_abs_diff,
                    _ => i.band_peak_abs_diff,
                };
                acc.h1[c].push(value(&ind));
                acc.loc[c].push(ind.location_m);
                if study.montecarlo.is_some() {
                    let wh =
                        &coeffs[base + 2].as_deref().expect("transformed")[c * len..(c + 1) * len];
                    let mut d0 = vec![0.0f32; len];
                    for ((d, &a), &b) in d0.iter_mut().zip(wh).zip(wr) {
                        *d = a - b;
                    }
                    acc.h0[c].push(value(&indicators::compute(&d0, &geo)));
                }
                if r == 0 {
                    acc.first[c] = Some(ind);
                    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
                    let mut maps: Vec<(&str, &[f32], bool)> = Vec::new();
                    if study.output.maps {
                        maps.push(("dw", &dw, true));
                    }
                    if study.output.coefficient_maps {
                        maps.push(("w-reference", wr, false));
                        maps.push(("w-test", wt, false));
                    }
                    for (kind, data, is_diff) in maps {
                        let stem = format!("{}-{}", kind, ch.name());
                        let npy = dir.join(format!("{stem}.npy"));
                        crate::io::write_npy(&npy, &[ns, n], data)?;
                        output::readable(&npy)?;
                        if study.output.pictures {
                            let what = if is_diff {
                                "|ΔW|"
                            } else if kind == "w-reference" {
                                "|W| reference"
                            } else {
                                "|W|"
                            };
                            let title =
                                format!("{} {}: {} of {}", study.name, s.id, what, ch.name());
                            plot::map_png(
                                &dir.join(format!("{stem}.png")),
                                &plot::MapPicture {
                                    data,
                                    scales,
                                    n,
                                    fs,
                                    speed: s.test.crossing.speed,
                                    axle_offset: offset,
                                    by_position: study.output.x_axis == "position",
                                    title: &title,
                                    subtitle: &s.label(),
                                    element: s.test.beam.damaged_element_range(),
                                    marker: if is_diff && s.test.beam.damage.is_some() {
                                        Some((ind.location_m, ind.band_peak_position_m - offset))
                                    } else {
                                        None
                                    },
                                },
                            )?;
                        }
                    }
                }
            }
            acc.done_jobs += 1;
            if acc.done_jobs == runs {
                let acc = accs.remove(&si).expect("present");
                let res = finish_scenario(study, s, &hashes[si], acc, &vhz, band_hz, &dir)?;
                results[si] = Some(res);
                computed.push(s.id.clone());
                if let Some(k) = opts.stop_after {
                    if computed.len() >= k {
                        interrupted = true;
                        reduce_s += t2.elapsed().as_secs_f64();
                        break 'chunks;
                    }
                }
            }
        }
        // Keep summary.csv current on long runs (at most every 5 s), so an
        // interrupted run leaves a summary of what it finished.
        if last_summary.elapsed().as_secs_f64() > 5.0 {
            let finished: Vec<&ScenarioResult> = results.iter().flatten().collect();
            output::write_summary(study, &finished, out)?;
            last_summary = Instant::now();
        }
        reduce_s += t2.elapsed().as_secs_f64();
    }
    bar.finish_and_clear();
    if opts.vbi_only {
        return Ok(RunReport {
            computed: Vec::new(),
            reused,
            crossings: crossings_done,
            wall_s: t_start.elapsed().as_secs_f64(),
            vbi_s,
            transform_s: 0.0,
            reduce_write_s: 0.0,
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
        reduce_write_s: reduce_s,
        backend: transformer.name(),
        adapter: transformer.adapter().to_string(),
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

fn simulate_one(
    bridge: &BridgeModel,
    j: &CrossingJob,
    channels: &[Channel],
    snr_db: Option<f64>,
) -> Result<Simulated> {
    let vehicle = j.setup.vehicle.build("")?;
    let mut spec = j.setup.crossing.clone();
    if let Some(s) = j.road_seed {
        spec.road.seed = s;
    }
    let c: Crossing = simulate(bridge, &vehicle, &spec)?;
    let mut signals = Vec::with_capacity(channels.len());
    for (k, ch) in channels.iter().enumerate() {
        let src: &[f64] = match ch {
            Channel::Axle1 => &c.axle_acc[0],
            Channel::Axle2 => c.axle_acc.get(1).ok_or_else(|| {
                Error::invalid(
                    "output.channels",
                    "axle2",
                    format!("vehicle {} has one axle", vehicle.name),
                )
            })?,
            Channel::Midspan => &c.mid_acc,
        };
        let mut x: Vec<f64> = src.to_vec();
        if let (Some(snr), Some(seed)) = (snr_db, j.noise_seed) {
            add_noise(&mut x, snr, derive_seed(seed, k as u64, 7));
        }
        signals.push(x.iter().map(|&v| v as f32).collect());
    }
    let lift = LiftInfo {
        min_wheel_load_n: c
            .min_wheel_load
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min),
        liftoff: c.liftoff.iter().map(|l| (l.axle + 1, l.time)).collect(),
    };
    Ok(Simulated {
        signals,
        lift,
        dt: c.dt,
    })
}

/// Adds white Gaussian noise with standard deviation `std(x)·10^(−snr/20)`.
pub fn add_noise(x: &mut [f64], snr_db: f64, seed: u64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let sd = (x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n).sqrt();
    let sigma = sd * 10f64.powf(-snr_db / 20.0);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut i = 0;
    while i < x.len() {
        // Box–Muller: two independent standard normals per pair of uniforms.
        let u1: f64 = 1.0 - rng.random::<f64>();
        let u2: f64 = rng.random::<f64>();
        let r = (-2.0 * u1.ln()).sqrt();
        let th = std::f64::consts::TAU * u2;
        x[i] += sigma * r * th.cos();
        if i + 1 < x.len() {
            x[i + 1] += sigma * r * th.sin();
        }
        i += 2;
    }
}

fn finish_scenario(
    study: &Study,
    s: &Scenario,
    hash: &str,
    acc: Acc,
    vhz: &[f64],
    band_hz: [f64; 2],
    dir: &Path,
) -> Result<ScenarioResult> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let mut mc = Vec::new();
    if let Some(plan) = &study.montecarlo {
        for (c, ch) in study.channels.iter().enumerate() {
            let st = stats::mc_stats(
                &acc.h0[c],
                &acc.h1[c],
                &acc.loc[c],
                plan.false_alarm,
                s.test.beam.damaged_element_range(),
            );
            if study.output.pictures {
                plot::histogram_png(
                    &dir.join(format!("histogram-{}.png", ch.name())),
                    &acc.h0[c],
                    &acc.h1[c],
                    st.threshold,
                    &format!("{} {}: {} {}", study.name, s.id, plan.indicator, ch.name()),
                    &format!(
                        "{}; PD {:.3} at PFA {}, AUC {:.3}",
                        s.label(),
                        st.pd,
                        plan.false_alarm,
                        st.auc
                    ),
                )?;
            }
            mc.push((ch.name().to_string(), st));
        }
        output::write_runs_csv(
            &dir.join("runs.csv"),
            study,
            &acc.seeds,
            &acc.h0,
            &acc.h1,
            &acc.loc,
        )?;
    }
    let res = ScenarioResult {
        id: s.id.clone(),
        label: s.label(),
        hash: hash.to_string(),
        case: s.case.clone(),
        swept: s.swept.clone(),
        indicators: study
            .channels
            .iter()
            .zip(&acc.first)
            .map(|(ch, i)| (ch.name().to_string(), i.expect("run 0 computed")))
            .collect(),
        montecarlo: mc,
        element_m: s.test.beam.damaged_element_range(),
        samples: acc.samples,
        crossings: study.crossings_per_scenario(),
        test_lift: acc.test_lift,
        reference_lift: acc.reference_lift,
        vehicle_hz: vhz.to_vec(),
        band_hz: [band_hz[0], band_hz[1].min(f64::MAX)],
        dt_s: acc.dt,
    };
    let json =
        serde_json::to_string_pretty(&res).map_err(|e| Error::Input(format!("internal: {e}")))?;
    let path = dir.join("result.json");
    crate::io::write_atomic(&path, |w| {
        use std::io::Write;
        w.write_all(json.as_bytes())
    })?;
    output::readable(&path)?;
    Ok(res)
}
