//! Reduce: the transformed signals of a chunk of jobs → ΔW maps → indicators,
//! accumulated per scenario (Monte-Carlo samples h0 and h1, locations, seeds,
//! lift-off) until the scenario's last run, then its statistics. Nothing
//! here writes files; the maps a study keeps are handed to the sink.

use std::ops::Range;

use super::indicators::{self, band_rows, Indicators, MapGeometry};
use super::jobs::{CrossingJob, Job};
use super::results::{LiftInfo, ScenarioResult};
use super::simulate::Simulated;
use super::spec::{Channel, Scenario, Study};
use super::stats::{self, McStats};
use super::transform::Transformer;
use crate::error::Result;

/// Band (Hz) of a scenario: the study's, or around the vehicle frequencies.
pub fn band_for(study: &Study, vehicle_hz: &[f64]) -> [f64; 2] {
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

/// Coefficients of a chunk's crossings: per crossing, `[channel][scale][sample]`.
pub struct Transformed {
    coeffs: Vec<Vec<f32>>,
    scales: Vec<Vec<f64>>,
}

/// Transforms every crossing's signals, batched by (length, fs).
pub fn transform_chunk(
    transformer: &mut Transformer,
    study: &Study,
    jobs: &[CrossingJob],
    sims: &[Simulated],
) -> Result<Transformed> {
    let nch = study.channels.len();
    let mut groups: Vec<((usize, u64), Vec<usize>)> = Vec::new();
    for (i, (j, s)) in jobs.iter().zip(sims).enumerate() {
        let key = (s.signals[0].len(), j.setup.crossing.fs.to_bits());
        match groups.iter_mut().find(|g| g.0 == key) {
            Some(g) => g.1.push(i),
            None => groups.push((key, vec![i])),
        }
    }
    let mut coeffs: Vec<Vec<f32>> = vec![Vec::new(); sims.len()];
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
            coeffs[i] = outb[m * per..(m + 1) * per].to_vec();
            scales_of[i] = scales.clone();
        }
    }
    Ok(Transformed {
        coeffs,
        scales: scales_of,
    })
}

/// What a scenario has gathered so far.
pub struct ScenarioAcc {
    /// Per channel: the indicator of (healthy test) − (reference), per run.
    pub h0: Vec<Vec<f64>>,
    /// Per channel: the indicator of (damaged test) − (reference), per run.
    pub h1: Vec<Vec<f64>>,
    /// Per channel: the location estimate of each run (m).
    pub loc: Vec<Vec<f64>>,
    /// Per run: (reference road seed, test road seed).
    pub seeds: Vec<(u64, u64)>,
    /// Per channel: run 0's indicators.
    pub first: Vec<Option<Indicators>>,
    /// Worst lift-off of the tested crossings.
    pub test_lift: LiftInfo,
    /// Worst lift-off of the reference crossings.
    pub reference_lift: LiftInfo,
    /// Samples per signal.
    pub samples: usize,
    /// Integration step (s).
    pub dt: f64,
    /// Runs reduced.
    pub done_jobs: usize,
    /// Vehicle rigid-ground frequencies (Hz).
    pub vehicle_hz: Vec<f64>,
    /// Band (Hz).
    pub band_hz: [f64; 2],
}

/// One channel's difference map of a run whose maps are kept (run 0).
pub struct ChannelMaps<'a> {
    /// The channel.
    pub channel: Channel,
    /// ΔW = W_test − W_reference, `[scale][sample]`.
    pub dw: Vec<f32>,
    /// W of the reference crossing.
    pub w_reference: &'a [f32],
    /// W of the tested crossing.
    pub w_test: &'a [f32],
    /// Its indicators.
    pub indicators: Indicators,
    /// Distance of the channel's axle behind the front axle (m).
    pub axle_offset: f64,
}

/// The reduction of one job: the maps to keep (run 0 only) and their scales.
pub struct JobMaps<'a> {
    /// Scales (samples) of the maps.
    pub scales: &'a [f64],
    /// Samples per row.
    pub n: usize,
    /// Per channel, for run 0; empty otherwise.
    pub channels: Vec<ChannelMaps<'a>>,
}

/// The indicator a Monte-Carlo block tests.
fn tested(study: &Study, i: &Indicators) -> f64 {
    match study.montecarlo.as_ref().map(|m| m.indicator.as_str()) {
        Some("peak_abs_diff") => i.peak_abs_diff,
        _ => i.band_peak_abs_diff,
    }
}

/// Reduces one job: its crossings start at `base` in the chunk's order.
/// Creates the scenario's accumulator on its first run.
pub fn reduce_job<'a>(
    study: &Study,
    job: Job,
    base: usize,
    jobs: &[CrossingJob],
    sims: &[Simulated],
    t: &'a Transformed,
    acc: &mut Option<ScenarioAcc>,
) -> Result<JobMaps<'a>> {
    let s = &study.scenarios[job.scenario];
    let nch = study.channels.len();
    let w_ref = &t.coeffs[base];
    let w_test = &t.coeffs[base + 1];
    let scales = &t.scales[base];
    let n = sims[base].signals[0].len();
    let ns = scales.len();
    let fs = s.test.crossing.fs;
    let vehicle = s.test.vehicle.build("")?;
    let vhz = vehicle.frequencies_hz();
    let band_hz = band_for(study, &vhz);
    let band: Range<usize> = band_rows(scales, fs, band_hz[0], band_hz[1], "transform.band-hz")?;
    let acc = acc.get_or_insert_with(|| ScenarioAcc {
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
        vehicle_hz: vhz.clone(),
        band_hz,
    });
    let first = acc.done_jobs == 0;
    acc.test_lift.merge_worst(&sims[base + 1].lift, first);
    acc.reference_lift.merge_worst(&sims[base].lift, first);
    acc.seeds.push((
        jobs[base].road_seed.unwrap_or(0),
        jobs[base + 1].road_seed.unwrap_or(0),
    ));
    let len = ns * n;
    let mut kept = Vec::new();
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
        let dw: Vec<f32> = wt.iter().zip(wr).map(|(&a, &b)| a - b).collect();
        let ind = indicators::compute(&dw, &geo);
        acc.h1[c].push(tested(study, &ind));
        acc.loc[c].push(ind.location_m);
        if study.montecarlo.is_some() {
            let wh = &t.coeffs[base + 2][c * len..(c + 1) * len];
            let d0: Vec<f32> = wh.iter().zip(wr).map(|(&a, &b)| a - b).collect();
            acc.h0[c].push(tested(study, &indicators::compute(&d0, &geo)));
        }
        if job.run == 0 {
            acc.first[c] = Some(ind);
            kept.push(ChannelMaps {
                channel: *ch,
                dw,
                w_reference: wr,
                w_test: wt,
                indicators: ind,
                axle_offset: offset,
            });
        }
    }
    acc.done_jobs += 1;
    Ok(JobMaps {
        scales,
        n,
        channels: kept,
    })
}

/// A scenario's result from its accumulator: run 0's indicators and, for
/// Monte-Carlo studies, the statistics per channel.
pub fn finish(study: &Study, s: &Scenario, hash: &str, acc: &ScenarioAcc) -> ScenarioResult {
    let mut mc: Vec<(String, McStats)> = Vec::new();
    if let Some(plan) = &study.montecarlo {
        for (c, ch) in study.channels.iter().enumerate() {
            let st = stats::mc_stats(
                &acc.h0[c],
                &acc.h1[c],
                &acc.loc[c],
                plan.false_alarm,
                s.test.beam.damaged_element_range(),
            );
            mc.push((ch.name().to_string(), st));
        }
    }
    ScenarioResult {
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
        test_lift: acc.test_lift.clone(),
        reference_lift: acc.reference_lift.clone(),
        vehicle_hz: acc.vehicle_hz.clone(),
        band_hz: [acc.band_hz[0], acc.band_hz[1].min(f64::MAX)],
        dt_s: acc.dt,
    }
}
