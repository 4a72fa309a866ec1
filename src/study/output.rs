//! Study files on disk: `summary.csv` (one row per scenario and channel),
//! per-scenario `runs.csv` (Monte-Carlo), `montecarlo.csv`/`.json`,
//! heatmaps (`heatmap-<indicator>-<channel>.csv`/`.png`) and `manifest.json`.
//! Every file is written atomically ([`crate::io::write_atomic`]).

use std::io::Write;
use std::path::Path;

use super::indicators::Indicator;
use super::plot;
use super::results::{LiftInfo, RunReport, ScenarioResult};
use super::signals::Channel;
use super::spec::Study;
use crate::error::{Error, Result};

use crate::csv::{csv_field, fmt};

/// The summary columns of one scenario and channel, as (name, text) pairs.
pub fn row(study: &Study, r: &ScenarioResult, channel: usize) -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = vec![("id".into(), r.id.clone())];
    if study.has_cases {
        v.push(("case".into(), r.case.clone()));
    }
    for (k, x) in &r.swept {
        v.push((k.clone(), x.clone()));
    }
    v.push(("channel".into(), r.indicators[channel].0.clone()));
    let opt = |x: Option<f64>| x.map(fmt).unwrap_or_default();
    for &ind in Indicator::MAP {
        v.push((ind.column().into(), opt(r.value(ind, channel))));
    }
    // Which of the position columns estimates the damage on this channel.
    let estimate = Channel::parse(&r.indicators[channel].0, "channel")
        .map(|c| c.location_estimate().column())
        .unwrap_or_default();
    v.push(("location_estimate".into(), estimate.into()));
    v.push(("element_start_m".into(), opt(r.element_m.map(|e| e.0))));
    v.push(("element_end_m".into(), opt(r.element_m.map(|e| e.1))));
    for ind in [Indicator::LocationError, Indicator::PeakPositionError] {
        v.push((ind.column().into(), opt(r.value(ind, channel))));
    }
    v.push(("band_lo_hz".into(), fmt(r.band_hz[0])));
    v.push(("band_hi_hz".into(), fmt(r.band_hz[1])));
    v.push(("dt_s".into(), fmt(r.dt_s)));
    v.push(("min_wheel_load_n".into(), fmt(r.test_lift.min_wheel_load_n)));
    let lift = |l: &LiftInfo| {
        l.liftoff
            .iter()
            .map(|(a, t)| format!("axle{a}@{t:.3}s"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    v.push(("liftoff".into(), lift(&r.test_lift)));
    v.push(("reference_liftoff".into(), lift(&r.reference_lift)));
    if study.montecarlo.is_some() {
        if let Some(m) = r.primary_mc(channel) {
            let mut mc: Vec<(&str, f64)> = m.detection_columns().to_vec();
            mc[0].0 = "mc_runs";
            mc.push(("mc_location_median_m", m.location_median_m));
            mc.push(("mc_location_lo_m", m.location_lo_m));
            mc.push(("mc_location_hi_m", m.location_hi_m));
            mc.push((
                "mc_location_abs_error_median_m",
                m.location_abs_error_median_m,
            ));
            for (k, x) in mc {
                v.push((k.into(), fmt(x)));
            }
        }
    }
    v
}

fn write_rows(path: &Path, rows: &[Vec<(String, String)>]) -> Result<()> {
    crate::io::write_atomic(path, |w| {
        if let Some(first) = rows.first() {
            let head: Vec<String> = first.iter().map(|(k, _)| csv_field(k)).collect();
            writeln!(w, "{}", head.join(","))?;
        }
        for r in rows {
            let vals: Vec<String> = r.iter().map(|(_, v)| csv_field(v)).collect();
            writeln!(w, "{}", vals.join(","))?;
        }
        Ok(())
    })
}

/// Writes `summary.csv` for the finished scenarios.
pub fn write_summary(study: &Study, results: &[&ScenarioResult], out: &Path) -> Result<()> {
    let mut rows = Vec::new();
    for r in results {
        for c in 0..r.indicators.len() {
            rows.push(row(study, r, c));
        }
    }
    write_rows(&out.join("summary.csv"), &rows)
}

/// Whether a Monte-Carlo scenario draws anything per pass besides white
/// noise (speed jitter or a variability source), so that its
/// `passes.csv` is written.
pub fn draws_passes(study: &Study, s: &super::spec::Scenario) -> bool {
    study.montecarlo.is_some() && s.variability.any()
}

/// Writes one scenario's per-pass draws (`scenarios/<id>/passes.csv`), long
/// format: a row per (run, group, pass) with every drawn value, recomputed
/// from the seed rule ([`super::jobs`]) for runs `0..runs`.
pub fn write_passes_csv(path: &Path, study: &Study, scenario: usize, runs: usize) -> Result<()> {
    crate::io::write_atomic(path, |w| {
        writeln!(
            w,
            "run,group,pass,speed_mps,speed_change,accel_mps2,mass_factor,inertia_factor,temperature_c,ej_factor,wander_m,traffic_gap_m"
        )?;
        for run in 0..runs {
            let job = super::jobs::Job { scenario, run };
            for cj in super::jobs::crossing_jobs(study, job) {
                let d = cj.draw;
                writeln!(
                    w,
                    "{run},{},{},{},{},{},{},{},{},{},{},{}",
                    d.group,
                    d.pass,
                    fmt(d.speed),
                    fmt(d.speed_change),
                    fmt(d.accel),
                    fmt(d.mass_factor),
                    fmt(d.inertia_factor),
                    d.temperature.map(fmt).unwrap_or_default(),
                    fmt(d.ej_factor),
                    fmt(d.wander),
                    d.traffic.map(fmt).unwrap_or_default()
                )?;
            }
        }
        Ok(())
    })
}

/// Writes one scenario's Monte-Carlo runs.
pub fn write_runs_csv(
    path: &Path,
    study: &Study,
    seeds: &[(u64, u64)],
    h0: &[Vec<f64>],
    h1: &[Vec<f64>],
    loc: &[Vec<f64>],
) -> Result<()> {
    crate::io::write_atomic(path, |w| {
        let mut head = vec![
            "run".to_string(),
            "reference_road_seed".into(),
            "test_road_seed".into(),
        ];
        let tests = study.mc_tests();
        let nch = study.channels.len();
        for t in &tests {
            let stem = format!("{}_{}_k{}", t.channel, t.indicator, t.passes);
            head.push(format!("{stem}_h0"));
            head.push(format!("{stem}_h1"));
        }
        let passes = study
            .montecarlo
            .as_ref()
            .map_or(vec![1], |m| m.passes.clone());
        for k in &passes {
            for ch in &study.channels {
                head.push(format!("{}_k{k}_location_m", ch.name()));
            }
        }
        writeln!(w, "{}", head.join(","))?;
        let at = |v: &[f64], r: usize| v.get(r).copied().map(fmt).unwrap_or_default();
        for (r, s) in seeds.iter().enumerate() {
            let mut line = vec![r.to_string(), s.0.to_string(), s.1.to_string()];
            for t in 0..tests.len() {
                line.push(at(&h0[t], r));
                line.push(at(&h1[t], r));
            }
            for l in loc.iter().take(passes.len() * nch) {
                line.push(at(l, r));
            }
            writeln!(w, "{}", line.join(","))?;
        }
        Ok(())
    })
}

/// Heatmaps and Monte-Carlo tables, once every scenario is finished,
/// written into `out`; the scenarios' files are read from the first of
/// `sources` that holds each (see [`super::pod::analysis::pod`]).
pub fn write_study_outputs(
    study: &Study,
    results: &[&ScenarioResult],
    out: &Path,
    sources: &[&Path],
) -> Result<()> {
    for h in &study.output.heatmap {
        let ch_name = h
            .channel
            .clone()
            .unwrap_or_else(|| study.channels[0].name().to_string());
        let c = study
            .channels
            .iter()
            .position(|x| x.name() == ch_name)
            .unwrap_or(0);
        let mut xs: Vec<String> = Vec::new();
        let mut ys: Vec<String> = Vec::new();
        let mut cells: Vec<(String, String, f64)> = Vec::new();
        for r in results {
            let get = |k: &str| {
                r.swept
                    .iter()
                    .find(|(a, _)| a == k)
                    .map(|(_, v)| v.clone())
                    .unwrap_or_default()
            };
            let (x, y) = (get(&h.x), get(&h.y));
            if !xs.contains(&x) {
                xs.push(x.clone());
            }
            if !ys.contains(&y) {
                ys.push(y.clone());
            }
            let v = r.value(h.indicator, c).map(|v| {
                if h.indicator.mapped_as_magnitude() {
                    v.abs()
                } else {
                    v
                }
            });
            cells.push((x, y, v.unwrap_or(f64::NAN)));
        }
        // Several cells per (x, y) (other swept axes): keep the mean.
        let mut grid = vec![vec![f64::NAN; xs.len()]; ys.len()];
        for (yi, y) in ys.iter().enumerate() {
            for (xi, x) in xs.iter().enumerate() {
                let vals: Vec<f64> = cells
                    .iter()
                    .filter(|c| &c.0 == x && &c.1 == y)
                    .map(|c| c.2)
                    .collect();
                if !vals.is_empty() {
                    grid[yi][xi] = vals.iter().sum::<f64>() / vals.len() as f64;
                }
            }
        }
        let stem = format!("heatmap-{}-{}", h.indicator, ch_name);
        crate::io::write_atomic(&out.join(format!("{stem}.csv")), |w| {
            let head: Vec<String> = xs.iter().map(|x| format!("{}={}", h.x, x)).collect();
            writeln!(w, "{},{}", h.y, head.join(","))?;
            for (yi, y) in ys.iter().enumerate() {
                let vals: Vec<String> = grid[yi].iter().map(|&v| fmt(v)).collect();
                writeln!(w, "{},{}", y, vals.join(","))?;
            }
            Ok(())
        })?;
        if study.output.pictures {
            plot::heatmap_png(
                &out.join(format!("{stem}.png")),
                &xs,
                &ys,
                &grid,
                &h.x,
                &h.y,
                &format!("{}: {}, {ch_name}", study.name, h.indicator.heatmap_label()),
            )?;
        }
    }
    if let Some(plan) = &study.montecarlo {
        let mut rows = Vec::new();
        let mut json = Vec::new();
        for r in results {
            for t in r.montecarlo.iter() {
                let m = &t.stats;
                let mut rw: Vec<(String, String)> = vec![("id".into(), r.id.clone())];
                if study.has_cases {
                    rw.push(("case".into(), r.case.clone()));
                }
                for (k, x) in &r.swept {
                    rw.push((k.clone(), x.clone()));
                }
                rw.push(("channel".into(), t.channel.clone()));
                rw.push(("indicator".into(), t.indicator.clone()));
                rw.push(("passes".into(), t.passes.to_string()));
                for (k, x) in m.detection_columns() {
                    rw.push((k.into(), fmt(x)));
                }
                for (k, x) in [
                    ("location_median_m", m.location_median_m),
                    ("location_lo_m", m.location_lo_m),
                    ("location_hi_m", m.location_hi_m),
                    ("location_abs_error_median_m", m.location_abs_error_median_m),
                ] {
                    rw.push((k.into(), fmt(x)));
                }
                let b = r.bound_of(&t.channel, t.passes);
                if plan.bound {
                    rw.extend(bound_columns(b));
                }
                rows.push(rw);
                json.push(serde_json::json!({
                    "id": r.id, "label": r.label, "channel": t.channel,
                    "indicator": t.indicator, "passes": t.passes, "stats": m,
                    "bound": b,
                }));
            }
            if study.output.pictures && !r.montecarlo.is_empty() {
                detection_png(study, r, out)?;
            }
        }
        write_rows(&out.join("montecarlo.csv"), &rows)?;
        let doc = serde_json::json!({
            "indicators": plan.indicators,
            "passes": plan.passes,
            "pairing": plan.pairing,
            "snr_db": plan.snr_db,
            "noise_rms": plan.noise_rms,
            "speed_jitter": plan.speed_jitter,
            "false_alarm": plan.false_alarm,
            "bootstrap": plan.bootstrap,
            "bound": if plan.bound { BOUND_TEXT } else { "not computed (montecarlo.bound = false)" },
            "statistics": "threshold: (1 - false_alarm) quantile of h0 over the even runs; pfa: measured on the odd runs' h0 (held out); pd: fraction of h1 above the threshold; auc: Mann-Whitney over all runs; *_lo/*_hi: percentile-bootstrap 95 % intervals (h0 and h1 resampled apart, the threshold re-set on the resampled even half); location_lo/hi_m: 2.5-97.5 % of the runs' location estimates",
            "reference_distribution": reference_text(study),
            "scenarios": json,
        });
        write_json(&out.join("montecarlo.json"), &doc)?;
        write_passes(study, results, out)?;
        let groups = super::pod::analysis::pod(study, results, sources)?;
        super::pod::write::write_pod(study, &groups, out)?;
    }
    Ok(())
}

/// `passes.csv`: passes needed per (scenario, channel, indicator), see
/// [`super::passes`].
fn write_passes(study: &Study, results: &[&ScenarioResult], out: &Path) -> Result<()> {
    let Some(plan) = &study.montecarlo else {
        return Ok(());
    };
    let ks = |v: &[usize]| {
        v.iter()
            .map(|k| k.to_string())
            .collect::<Vec<_>>()
            .join(" ")
    };
    let mut rows = Vec::new();
    for r in results {
        for p in super::passes::passes_needed(r, plan.false_alarm) {
            let mut rw: Vec<(String, String)> = vec![("id".into(), r.id.clone())];
            if study.has_cases {
                rw.push(("case".into(), r.case.clone()));
            }
            for (k, x) in &r.swept {
                rw.push((k.clone(), x.clone()));
            }
            let opt = |v: Option<f64>| v.map_or(String::new(), fmt);
            rw.extend([
                ("channel".to_string(), p.channel.clone()),
                ("indicator".into(), p.indicator.clone()),
                (
                    "k_pd90".into(),
                    p.k_pd90.map_or(String::new(), |k| k.to_string()),
                ),
                ("fitted_k".into(), ks(&p.fitted)),
                ("dropped_k".into(), ks(&p.dropped)),
                ("d1".into(), opt(p.d1)),
                ("gamma".into(), opt(p.gamma)),
                ("fit_holds".into(), p.fit_holds.to_string()),
                ("k90".into(), opt(p.k90)),
                ("note".into(), p.note.clone()),
            ]);
            rows.push(rw);
        }
    }
    write_rows(&out.join("passes.csv"), &rows)
}

/// What the bound columns of `montecarlo.csv` and `montecarlo.json` are.
pub const BOUND_TEXT: &str = "linear (matched-filter) bound per (channel, K), src/study/bound.rs: features = dW at the band's lowest, middle and highest scale, 4-16 samples each while the channel's axle is on the bridge (bound_features = p); signature s = mean h1 - mean h0 and Ledoit-Wolf-shrunk covariance C of h0 from the even runs; bound_auc = Mann-Whitney AUC of t = s'C^-1 x on the odd runs (held out; half the runs of the indicators' auc, so a wider interval), bound_auc_lo/hi its percentile-bootstrap 95 % interval over the odd runs; bound_dprime = sqrt(d^2), d^2 = (n0-p-2)/(n0-1) s'S^-1 s - p(1/n0 + 1/n1) (plug-in bias removed; S the unshrunk even-run h0 covariance), and bound_auc_dprime = Phi(d'/sqrt 2), only where p <= n0/4; the Neyman-Pearson optimum only for a known signature in equal-covariance Gaussian noise: where the signature varies with the road an indicator may beat it; bound_quadratic_auc (lo/hi) = the held-out AUC of the Gaussian log-likelihood ratio with h0 and h1 each given its own even-run mean and Ledoit-Wolf covariance (the optimum for Gaussian hypotheses of unequal covariance, which a road-dependent signature adds to h1)";

/// The bound's columns of a `montecarlo.csv` row (empty values where the
/// scenario has none, or d′ is not reported).
fn bound_columns(b: Option<&crate::study::bound::Bound>) -> Vec<(String, String)> {
    let opt = |v: Option<f64>| v.map_or(String::new(), fmt);
    vec![
        (
            "bound_features".into(),
            b.map_or(String::new(), |b| b.features.to_string()),
        ),
        ("bound_auc".into(), opt(b.map(|b| b.auc))),
        ("bound_auc_lo".into(), opt(b.map(|b| b.auc_lo))),
        ("bound_auc_hi".into(), opt(b.map(|b| b.auc_hi))),
        ("bound_dprime".into(), opt(b.and_then(|b| b.dprime))),
        ("bound_auc_dprime".into(), opt(b.and_then(|b| b.auc_dprime))),
        (
            "bound_quadratic_auc".into(),
            opt(b.and_then(|b| b.quadratic).map(|q| q[0])),
        ),
        (
            "bound_quadratic_auc_lo".into(),
            opt(b.and_then(|b| b.quadratic).map(|q| q[1])),
        ),
        (
            "bound_quadratic_auc_hi".into(),
            opt(b.and_then(|b| b.quadratic).map(|q| q[2])),
        ),
    ]
}

/// `detection-<id>.png`: AUC of every tested (channel, indicator) against
/// the passes K, and each channel's linear bound, one heatmap per scenario.
fn detection_png(study: &Study, r: &ScenarioResult, out: &Path) -> Result<()> {
    let Some(plan) = &study.montecarlo else {
        return Ok(());
    };
    let xs: Vec<String> = plan.passes.iter().map(|k| k.to_string()).collect();
    let label = |t: &super::results::McResult| format!("{} {}", t.channel, t.indicator);
    // Rows: each tested (channel, indicator), then the channel's bounds.
    let mut ys: Vec<String> = Vec::new();
    let mut cells: Vec<(String, usize, f64)> = Vec::new();
    for t in &r.montecarlo {
        cells.push((label(t), t.passes, t.stats.auc));
    }
    for b in &r.bounds {
        cells.push((format!("{} linear bound", b.channel), b.passes, b.auc));
        if let Some([q, _, _]) = b.quadratic {
            cells.push((format!("{} quadratic bound", b.channel), b.passes, q));
        }
    }
    // Per channel (in study order): its indicators, then its two bounds.
    for ch in &study.channels {
        let mut rows: Vec<String> = r
            .montecarlo
            .iter()
            .filter(|t| t.channel == ch.name())
            .map(label)
            .collect();
        rows.push(format!("{} linear bound", ch.name()));
        rows.push(format!("{} quadratic bound", ch.name()));
        for y in rows {
            if !ys.contains(&y) && cells.iter().any(|c| c.0 == y) {
                ys.push(y);
            }
        }
    }
    let grid: Vec<Vec<f64>> = ys
        .iter()
        .map(|y| {
            plan.passes
                .iter()
                .map(|&k| {
                    cells
                        .iter()
                        .find(|c| &c.0 == y && c.1 == k)
                        .map_or(f64::NAN, |c| c.2)
                })
                .collect()
        })
        .collect();
    plot::heatmap_png(
        &out.join(format!("detection-{}.png", r.id)),
        &xs,
        &ys,
        &grid,
        "passes K",
        "channel, indicator",
        &format!("{}: AUC, {}", study.name, r.label),
    )
}

/// What the Monte-Carlo reference distribution is, in words.
pub fn reference_text(study: &Study) -> String {
    match &study.montecarlo {
        None => String::new(),
        Some(m) => {
            let road = match m.pairing {
                super::spec::Pairing::Paired => "the same road profile as the reference crossing",
                super::spec::Pairing::Independent => {
                    "a road profile independent of the reference crossing's"
                }
            };
            let mut noise = match (m.snr_db, m.noise_rms) {
                (Some(s), _) => {
                    format!("; every measured signal carries independent white noise at {s} dB SNR")
                }
                (_, Some(r)) => format!(
                    "; every measured signal carries independent white noise of {r} m/s² rms"
                ),
                _ => String::new(),
            };
            if m.speed_jitter > 0.0 {
                noise.push_str(&format!(
                    "; each pass's speed is the nominal one + {} m/s x N(0,1) (clamped to 3 sigma), recorded at the rate that puts its samples at the nominal pass's positions",
                    m.speed_jitter
                ));
            }
            format!(
                "per run one road and 4 x K passes: h1: indicator of mean(K damaged passes) - mean(K healthy reference passes); h0: mean(K healthy test passes) - mean(K other healthy reference passes), the two references independent; the tested crossings run on {road}{noise}"
            )
        }
    }
}

fn write_json(path: &Path, v: &serde_json::Value) -> Result<()> {
    let text =
        serde_json::to_string_pretty(v).map_err(|e| Error::Input(format!("internal: {e}")))?;
    crate::io::write_atomic(path, |w| w.write_all(text.as_bytes()))
}

/// The manifest's file name in a study's output folder.
pub const MANIFEST_FILE: &str = "manifest.json";

/// Manifest fields that describe the invocation, not the results: timings,
/// rate, the host's thread count, and the device counters of the
/// invocation(s) (a resumed or merged run counts only what its invocations
/// computed). Everything else in a merged manifest equals a one-machine run's.
pub const INVOCATION_FIELDS: &[&str] = &["timings_s", "crossings_per_s", "threads", "device"];

/// The file a merge writes beside the manifest: which shards it merged.
pub const MERGE_FILE: &str = "merge.json";

/// The format version of `manifest.json`: raised when a field changes
/// meaning or is removed.
pub const MANIFEST_FORMAT: u32 = 1;

/// Whether a study's output folder holds a file driveby writes at `rel`
/// (relative to the folder): the study tables and pictures at the top,
/// everything under `scenarios/`, `shards/` and the staging area. Inputs
/// may sit in the folder under any other name.
pub fn is_study_output(rel: &Path) -> bool {
    let mut parts = rel.components();
    let Some(first) = parts.next().and_then(|c| c.as_os_str().to_str()) else {
        return false;
    };
    if parts.next().is_some() {
        return [
            "scenarios",
            super::shard::SHARDS_DIR,
            crate::io::commit::STAGING_DIR,
        ]
        .contains(&first);
    }
    const FIXED: &[&str] = &[
        "summary.csv",
        MANIFEST_FILE,
        "montecarlo.csv",
        "montecarlo.json",
        "passes.csv",
        "pod.csv",
        "pod.json",
        MERGE_FILE,
        super::lock::LOCK_FILE,
    ];
    FIXED.contains(&first)
        || (["heatmap-", "detection-", "pod-"]
            .iter()
            .any(|p| first.starts_with(p))
            && (first.ends_with(".csv") || first.ends_with(".png")))
}

/// Writes `manifest.json`: study hash, program version, backend, seeds,
/// timings, and `files`, the set's files relative to the folder (empty in
/// the manifest a run stages when it starts; [`crate::io::commit`]).
pub fn write_manifest(
    study: &Study,
    report: &RunReport,
    hashes: &[String],
    files: &[String],
    out: &Path,
) -> Result<()> {
    let scenarios: Vec<serde_json::Value> = study
        .scenarios
        .iter()
        .zip(hashes)
        .map(|(s, h)| {
            let status = if report.computed.contains(&s.id) {
                "computed"
            } else if report.reused.contains(&s.id) {
                "reused"
            } else {
                "pending"
            };
            serde_json::json!({
                "id": s.id, "label": s.label(), "hash": h, "status": status,
                "road_seed": s.test.crossing.road.seed,
            })
        })
        .collect();
    let seeds = study.montecarlo.as_ref().map(|m| {
        serde_json::json!({
            "master_seed": m.seed,
            "runs": m.runs,
            "pairing": m.pairing,
            "rule": "run r simulates 4 groups g (0 reference of h1, 1 damaged test, 2 reference of h0, 3 healthy test) of K passes p: reference road seed = derive_seed(master, r, 0); test road seed = the same (paired) or derive_seed(master, r, 1) (independent); noise of crossing (g, p) = derive_seed(master, r, 10 + g + 4p), per sensor c derive_seed(that, c, 7) (white noise) and derive_seed(that, c, 8) (sensor model); variability source i (0 speed, 1 speed change, 2 mass, 3 inertia, 4 temperature, 5 wander, 6 traffic presence, 7 traffic gap) draws derive_seed(master, r, (i + 1)*1000000 + g + 4p) per pass and derive_seed(master, r, 9000000 + i) per run for its campaign offset (groups 1 and 3); derive_seed is SplitMix64 mixing (src/study/jobs.rs); every run's road seeds are listed in scenarios/<id>/runs.csv, every pass's drawn values in scenarios/<id>/passes.csv",
        })
    });
    let rate = if report.wall_s > 0.0 {
        report.crossings as f64 / report.wall_s
    } else {
        0.0
    };
    let doc = serde_json::json!({
        "format_version": MANIFEST_FORMAT,
        "study": study.name,
        "description": study.description,
        "study_sha256": study.hash,
        "program": crate::program_name(),
        "backend": report.backend,
        "adapter": report.adapter,
        "gpu_cost_model": report.gpu_cost_model,
        "threads": report.threads,
        "scenarios_total": study.scenarios.len(),
        "computed": report.computed.len(),
        "reused": report.reused.len(),
        "interrupted": report.interrupted,
        "crossings": report.crossings,
        "timings_s": {
            "wall": report.wall_s, "vbi": report.vbi_s, "transform": report.transform_s,
            "maps_indicators_writing": report.reduce_write_s,
            "overlap": report.overlap_s, "waiting_for_crossings": report.wait_s,
        },
        "crossings_per_s": rate,
        "device": {
            "coefficient_bytes": report.coefficient_bytes,
            "bytes_read_back": report.bytes_read_back,
            "fallback": report.backend_fallback,
        },
        "montecarlo": seeds,
        "reference_distribution": reference_text(study),
        "scenarios": scenarios,
        "files": files,
    });
    write_json(&out.join(MANIFEST_FILE), &doc)
}
