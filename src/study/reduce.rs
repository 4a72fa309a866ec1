//! Reduce: the transformed signals of a chunk of jobs → ΔW maps → indicators,
//! accumulated per scenario (Monte-Carlo samples h0 and h1, locations, seeds,
//! lift-off) until the scenario's last run, then its statistics. Nothing
//! here writes files; the maps a study keeps are handed to the sink.

use std::ops::Range;

use super::bound::{self, FeatureTaps, Features, OnBridge};
use super::indicators::{self, Indicators, MapGeometry};
use super::jobs::{CrossingJob, Job};
use super::results::{LiftInfo, McResult, ScenarioResult};
use super::simulate::Simulated;
use super::spec::{Channel, Scenario, Study};
use super::stats;
use super::transform::Transformer;
use crate::cwt::maps::scale_band;
use serde::{Deserialize, Serialize};

use crate::cwt::maps::{DiffMap, DiffRequest, Keep};
use crate::error::Result;
use crate::physics::beam::BeamSpec;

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

/// Band (Hz) of the contact-point channels: the study's, or
/// [`contact_band_rule`] with the first bending frequency of a simply
/// supported beam of the bridge's span, EJ and µ, `f_b = (π/2L²)√(EJ/µ)`
/// (a guide where supports differ).
pub fn contact_band(study: &Study, vehicle_hz: &[f64], beam: &BeamSpec) -> [f64; 2] {
    if let Some(b) = study.band_hz {
        return b;
    }
    let fb = std::f64::consts::PI / (2.0 * beam.span * beam.span) * (beam.ej / beam.mu).sqrt();
    contact_band_rule(vehicle_hz, Some(fb)).unwrap_or_else(|| band_for(study, vehicle_hz))
}

/// The contact-point channels' band (Hz) from the vehicle's frequencies
/// and, where known, the bridge's first frequency `bridge_hz`:
/// `[f_hi/2, f_hi]` with `f_hi = min(1.25·f_max of the vehicle, f_b/2)`.
/// With the vehicle's dynamics inverted, the band is kept below the
/// bridge's own vibration, which a damaged bridge changes everywhere in
/// time, not at the damage (measured by `studies/location-span-speed.toml`).
/// `None` for a vehicle without frequencies (a moving force).
pub fn contact_band_rule(vehicle_hz: &[f64], bridge_hz: Option<f64>) -> Option<[f64; 2]> {
    let fv = vehicle_hz.iter().cloned().fold(0.0, f64::max);
    let hi = (1.25 * fv).min(0.5 * bridge_hz.unwrap_or(f64::INFINITY));
    (hi > 0.0).then_some([0.5 * hi, hi])
}

/// The band (Hz) of channel `ch`: [`contact_band`] for the reconstructed
/// contact and profile channels, [`band_for`] for the measured ones and the
/// position-locked axles (an axle signal at the nominal speed, weighted as
/// the axle is: `driveby compare` gives them the measured channels' band).
pub fn channel_band(study: &Study, ch: Channel, vehicle_hz: &[f64], beam: &BeamSpec) -> [f64; 2] {
    if ch.derived() && !ch.locked_axle() {
        contact_band(study, vehicle_hz, beam)
    } else {
        band_for(study, vehicle_hz)
    }
}

/// What to keep of the maps of run 0.
fn keep_of(study: &Study, run: usize) -> Keep {
    Keep {
        diff: run == 0 && study.output.maps,
        coefficients: run == 0 && study.output.coefficient_maps,
    }
}

/// The difference maps of one channel of one job: (damaged test) −
/// reference, and for Monte-Carlo runs (healthy test) − (independent
/// healthy reference), each the mean of K passes.
pub struct ChannelMaps {
    /// The channel.
    pub channel: Channel,
    /// Passes K averaged (1 outside Monte-Carlo studies).
    pub passes: usize,
    /// Distance of the channel's axle behind the front axle (m).
    pub axle_offset: f64,
    /// Indicators of the test map.
    pub indicators: Indicators,
    /// The test map and what is kept of it.
    pub test: DiffMap,
    /// Indicators of the healthy test map (Monte-Carlo).
    pub healthy: Option<Indicators>,
    /// The linear bound's features of the test (h1) and the healthy test
    /// (h0) map (Monte-Carlo with `montecarlo.bound`).
    pub features: Option<[Vec<f32>; 2]>,
}

/// One job's reduction, per study channel; `scales` and `n` give the maps' shape.
pub struct JobMaps {
    /// Scales (samples) of the maps.
    pub scales: Vec<f64>,
    /// Samples per row.
    pub n: usize,
    /// The tested vehicle's rigid-ground frequencies (Hz).
    pub vehicle_hz: Vec<f64>,
    /// The band (Hz) of the band indicators.
    pub band_hz: [f64; 2],
    /// Per K of `montecarlo.passes` (one K outside Monte-Carlo), per channel:
    /// entry `k·channels + c`.
    pub channels: Vec<ChannelMaps>,
}

/// 1/σ of a reference signal (population std about its mean, as
/// [`crate::cwt::prepare_signal`]), 1 for a constant signal.
fn common_scale(x: &[f32]) -> f64 {
    let n = x.len().max(1) as f64;
    let mean = x.iter().map(|&v| v as f64).sum::<f64>() / n;
    let var = x.iter().map(|&v| (v as f64 - mean).powi(2)).sum::<f64>() / n;
    if var > 0.0 {
        1.0 / var.sqrt()
    } else {
        1.0
    }
}

fn scale(x: Vec<f32>, s: f64) -> Vec<f32> {
    x.into_iter().map(|v| (v as f64 * s) as f32).collect()
}

/// The mean of passes `0..k` of group `g` (crossings `g·kmax + p`) of a
/// job's channel `c`, truncated to `n` samples.
fn pass_mean(
    sims: &[Simulated],
    base: usize,
    kmax: usize,
    g: usize,
    k: usize,
    c: usize,
    n: usize,
) -> Vec<f32> {
    if k == 1 {
        return sims[base + g * kmax].signals[c][..n].to_vec();
    }
    let mut acc = vec![0.0f64; n];
    for p in 0..k {
        for (a, &x) in acc
            .iter_mut()
            .zip(&sims[base + g * kmax + p].signals[c][..n])
        {
            *a += x as f64;
        }
    }
    acc.iter().map(|&a| (a / k as f64) as f32).collect()
}

/// The linear bound's features of the pair (`reference`, `other`): ΔW of
/// the two as the backend forms it (each divided by its own std when
/// `normalize`), at the rows and samples of `taps`.
fn pair_features(
    taps: &FeatureTaps,
    reference: &[f32],
    other: &[f32],
    normalize: bool,
) -> Result<Vec<f32>> {
    let r = crate::cwt::prepare_signal(0, reference, normalize)?;
    let o = crate::cwt::prepare_signal(1, other, normalize)?;
    let d: Vec<f64> = o.iter().zip(&r).map(|(a, b)| a - b).collect();
    Ok(taps.features(&d))
}

/// One batch for the backend: the pairs of a chunk that share (length, fs, band).
struct Group {
    n: usize,
    /// Each signal divided by its own std by the backend (the study's
    /// `normalize` on measured channels); derived channels arrive scaled.
    normalize: bool,
    fs: f64,
    scales: Vec<f64>,
    band: Range<usize>,
    references: Vec<f32>,
    others: Vec<f32>,
    reference_of: Vec<usize>,
    keep: Vec<Keep>,
    /// Per other signal: (job in chunk, slot k·channels + c, 0 test / 1 healthy).
    slots: Vec<(usize, usize, usize)>,
}

/// Transforms and reduces a chunk of jobs through the backend: every
/// (test − reference) map, and (healthy − reference) for Monte-Carlo runs,
/// batched by (length, fs, band). `jobs[ji]`'s crossings start at
/// `ji · crossings_per_job` in `cjobs`/`sims`. Also returns the bytes of
/// the coefficient maps the backend computed (f32): one map per pair when ΔW
/// is the transform of the difference signal, two when coefficient maps are
/// kept.
pub fn reduce_chunk(
    transformer: &mut Transformer,
    study: &Study,
    jobs: &[Job],
    cjobs: &[CrossingJob],
    sims: &[Simulated],
) -> Result<(Vec<JobMaps>, u64)> {
    let per_job = cjobs.len() / jobs.len().max(1);
    let mc = study.montecarlo.is_some();
    let passes: Vec<usize> = study
        .montecarlo
        .as_ref()
        .map_or(vec![1], |m| m.passes.clone());
    let kmax = *passes.last().expect("at least one K");
    let nch = study.channels.len();
    let mut groups: Vec<Group> = Vec::new();
    let with_bound = study.montecarlo.as_ref().is_some_and(|m| m.bound);
    // Per job: its maps (channels filled in below), band rows per channel,
    // wheelbase (m), and per slot the bound's features [h1, h0].
    #[allow(clippy::type_complexity)]
    let mut shells: Vec<(JobMaps, Vec<Range<usize>>, f64, Vec<Option<[Vec<f32>; 2]>>)> =
        Vec::with_capacity(jobs.len());
    for (ji, job) in jobs.iter().enumerate() {
        let s = &study.scenarios[job.scenario];
        let base = ji * per_job;
        // The nominal rate (a jittered pass is recorded at its own, onto the
        // nominal pass's positions); jittered lengths may differ by a sample.
        let fs = s.reference.crossing.fs;
        let n = sims[base..base + per_job]
            .iter()
            .map(|x| x.signals[0].len())
            .min()
            .unwrap_or(0);
        let scales = study.scales(fs);
        let vehicle = s.test.vehicle.build("")?;
        let vehicle_hz = vehicle.frequencies_hz();
        let band_hz = band_for(study, &vehicle_hz);
        let mut bands = Vec::with_capacity(nch);
        for ch in &study.channels {
            let b = channel_band(study, *ch, &vehicle_hz, &s.test.beam);
            bands.push(scale_band(
                &study.kernel,
                &scales,
                fs,
                b[0],
                b[1],
                "transform.band-hz",
            )?);
        }
        let taps: Vec<Option<FeatureTaps>> = if with_bound {
            study
                .channels
                .iter()
                .zip(&bands)
                .map(|(ch, band)| {
                    let g = OnBridge {
                        fs,
                        speed: s.test.crossing.speed,
                        axle_offset: ch.axle_offset(vehicle.wheelbase()),
                        span: s.test.beam.span,
                    };
                    FeatureTaps::new(&study.kernel, &scales, band.clone(), n, g).map(Some)
                })
                .collect::<Result<_>>()?
        } else {
            vec![None; nch]
        };
        let mut job_features = vec![None; passes.len() * nch];
        for (ki, &k) in passes.iter().enumerate() {
            for (c, band) in bands.iter().enumerate() {
                let derived = study.channels[c].derived();
                let normalize = study.normalize && !derived;
                let gi = match groups.iter().position(|g| {
                    g.n == n
                        && g.fs.to_bits() == fs.to_bits()
                        && g.band == *band
                        && g.normalize == normalize
                }) {
                    Some(g) => g,
                    None => {
                        groups.push(Group {
                            n,
                            normalize,
                            fs,
                            scales: scales.clone(),
                            band: band.clone(),
                            references: Vec::new(),
                            others: Vec::new(),
                            reference_of: Vec::new(),
                            keep: Vec::new(),
                            slots: Vec::new(),
                        });
                        groups.len() - 1
                    }
                };
                let g = &mut groups[gi];
                let slot = ki * nch + c;
                let r = g.references.len() / n;
                // A derived channel on a rough road is dominated by the road
                // both signals share: dividing each by its own std would leak
                // that road into ΔW by their small difference in std, so
                // both are divided by the reference's.
                let scaled = study.normalize && derived;
                let pair = |a: Vec<f32>, b: Vec<f32>| -> (Vec<f32>, Vec<f32>) {
                    if scaled {
                        let s = common_scale(&a);
                        (scale(a, s), scale(b, s))
                    } else {
                        (a, b)
                    }
                };
                let (ra, oa) = if mc {
                    pair(
                        pass_mean(sims, base, kmax, 0, k, c, n),
                        pass_mean(sims, base, kmax, 1, k, c, n),
                    )
                } else {
                    pair(
                        sims[base].signals[c][..n].to_vec(),
                        sims[base + 1].signals[c][..n].to_vec(),
                    )
                };
                let h1_features = match &taps[c] {
                    Some(t) if mc => Some(pair_features(t, &ra, &oa, normalize)?),
                    _ => None,
                };
                g.references.extend(ra);
                g.others.extend(oa);
                g.reference_of.push(r);
                g.keep.push(if ki == 0 {
                    keep_of(study, job.run)
                } else {
                    Keep::default()
                });
                g.slots.push((ji, slot, 0));
                if mc {
                    let r2 = g.references.len() / n;
                    let (rb, ob) = pair(
                        pass_mean(sims, base, kmax, 2, k, c, n),
                        pass_mean(sims, base, kmax, 3, k, c, n),
                    );
                    if let (Some(t), Some(f1)) = (&taps[c], h1_features) {
                        job_features[slot] = Some([f1, pair_features(t, &rb, &ob, normalize)?]);
                    }
                    g.references.extend(rb);
                    g.others.extend(ob);
                    g.reference_of.push(r2);
                    g.keep.push(Keep::default());
                    g.slots.push((ji, slot, 1));
                }
            }
        }
        let maps = JobMaps {
            scales,
            n,
            vehicle_hz,
            band_hz,
            channels: Vec::with_capacity(passes.len() * nch),
        };
        shells.push((maps, bands, vehicle.wheelbase(), job_features));
    }
    let slots = passes.len() * nch;
    let mut found: Vec<Vec<[Option<DiffMap>; 2]>> = (0..jobs.len())
        .map(|_| (0..slots).map(|_| [None, None]).collect())
        .collect();
    let mut coefficient_bytes = 0u64;
    for g in &groups {
        let scales = &g.scales;
        let maps_computed = if g.keep.iter().any(|k| k.coefficients) {
            (g.references.len() + g.others.len()) / g.n
        } else {
            g.others.len() / g.n
        };
        coefficient_bytes += (maps_computed * scales.len() * g.n * 4) as u64;
        let req = DiffRequest {
            references: &g.references,
            others: &g.others,
            reference_of: &g.reference_of,
            normalize: g.normalize,
            band: g.band.clone(),
            keep: &g.keep,
        };
        let maps = transformer.diff_maps(study.kernel, g.n, scales, &req)?;
        for (&(ji, c, k), m) in g.slots.iter().zip(maps) {
            found[ji][c][k] = Some(m);
        }
    }
    let mut out = Vec::with_capacity(jobs.len());
    for ((job, (mut maps, bands, wheelbase, mut job_features)), per_channel) in
        jobs.iter().zip(shells).zip(found)
    {
        let s = &study.scenarios[job.scenario];
        // The geometry of this scenario's maps, for an axle `axle_offset` m
        // behind the front one.
        let geometry = |scales, n, axle_offset, band| MapGeometry {
            kernel: study.kernel,
            scales,
            n,
            fs: s.test.crossing.fs,
            speed: s.test.crossing.speed,
            axle_offset,
            band,
            span: s.test.beam.span,
        };
        for (slot, [test, healthy]) in per_channel.into_iter().enumerate() {
            let ch = &study.channels[slot % nch];
            let band = &bands[slot % nch];
            let k = passes[slot / nch];
            let offset = ch.axle_offset(wheelbase);
            let geo = geometry(&maps.scales, maps.n, offset, band.clone());
            let test = test.expect("every test map is reduced");
            let indicators = indicators::from_reductions(&test.reductions, &test.band_row, &geo);
            let healthy =
                healthy.map(|h| indicators::from_reductions(&h.reductions, &h.band_row, &geo));
            maps.channels.push(ChannelMaps {
                channel: *ch,
                passes: k,
                axle_offset: offset,
                indicators,
                test,
                healthy,
                features: job_features[slot].take(),
            });
        }
        // Both contact points: the two-wheel location replaces each one's.
        let c1 = study.channels.iter().position(|c| *c == Channel::Contact1);
        let c2 = study.channels.iter().position(|c| *c == Channel::Contact2);
        if let (Some(c1), Some(c2)) = (c1, c2) {
            let geo = geometry(&maps.scales, maps.n, 0.0, bands[c1].clone());
            let tau = wheelbase / s.test.crossing.speed * s.test.crossing.fs;
            for ki in 0..passes.len() {
                let (a, b) = (ki * nch + c1, ki * nch + c2);
                let row = |i: usize| {
                    let t = &maps.channels[i].test;
                    (t.band_row.as_slice(), t.reductions.band_peak.scale_index)
                };
                if let Some(j) = indicators::joint_location(row(a), row(b), tau, &geo) {
                    for i in [a, b] {
                        maps.channels[i].indicators.set_location(j);
                    }
                }
            }
        }
        out.push(maps);
    }
    Ok((out, coefficient_bytes))
}

/// What a scenario has gathered so far; saved between chunks
/// (`partial.json`) so that an interrupted Monte-Carlo scenario resumes
/// after its last finished run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScenarioAcc {
    /// Per Monte-Carlo test ([`Study::mc_tests`]): the indicator of
    /// (healthy test) − (independent healthy reference), per run.
    pub h0: Vec<Vec<f64>>,
    /// Per test: the indicator of (damaged test) − (reference), per run.
    pub h1: Vec<Vec<f64>>,
    /// Per (K, channel) slot `k·channels + c`: the location estimate of each run (m).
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
    /// First run this accumulator holds (0 unless it is a shard's part).
    #[serde(default)]
    pub start_run: usize,
    /// Runs reduced: `start_run .. start_run + done_jobs`.
    pub done_jobs: usize,
    /// Vehicle rigid-ground frequencies (Hz).
    pub vehicle_hz: Vec<f64>,
    /// Band (Hz); the high end clamped to f64::MAX (a moving force's band is unbounded).
    pub band_hz: [f64; 2],
    /// Per (K, channel) slot: the linear bound's features of every run
    /// (empty without `montecarlo.bound`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub features: Vec<Features>,
}

impl ScenarioAcc {
    /// Whether a part read from disk has the study's shape: one `h0`/`h1` list
    /// per Monte-Carlo test, run 0's indicators per channel, a location list
    /// for every (K, channel) slot a test reads and no more bound slots than
    /// (K, channel) pairs. The reduction indexes these lists by the study's
    /// tests, so a damaged or edited part is refused here, by name (and a run
    /// does not resume from, or reuse, one: [`ScenarioAcc::sound`]).
    pub fn fits(&self, study: &Study) -> std::result::Result<(), String> {
        let part = self;
        let nch = study.channels.len();
        let tests = study.mc_tests();
        let slots = tests
            .iter()
            .map(|t| t.passes_index * nch + t.channel_index + 1)
            .max()
            .unwrap_or(0);
        let pairs = study.montecarlo.as_ref().map_or(0, |m| m.passes.len()) * nch;
        if part.h1.len() != tests.len() {
            return Err(format!(
                "{} h1 lists for the study's {} Monte-Carlo tests",
                part.h1.len(),
                tests.len()
            ));
        }
        if part.first.len() != nch {
            return Err(format!(
                "run-0 indicators of {} channels for the study's {nch}",
                part.first.len()
            ));
        }
        if part.loc.len() < slots {
            return Err(format!(
                "location lists of {} slots; the study's tests read {slots}",
                part.loc.len()
            ));
        }
        if part.features.len() > pairs {
            return Err(format!(
                "bound features of {} slots for the study's {pairs} (K, channel) pairs",
                part.features.len()
            ));
        }
        Ok(())
    }

    /// Whether a saved accumulator (part.json or partial.json) can be used as
    /// it is: the study's shape ([`ScenarioAcc::fits`]) and every list of its run
    /// count ([`ScenarioAcc::check_lengths`]).
    pub fn sound(&self, study: &Study) -> bool {
        self.fits(study).is_ok() && self.check_lengths().is_ok()
    }

    /// The runs this accumulator holds.
    pub fn runs(&self) -> std::ops::Range<usize> {
        self.start_run..self.start_run.saturating_add(self.done_jobs)
    }

    /// Checks that every per-run list holds `done_jobs` entries (a part
    /// read from disk may have been damaged or edited): per test `h1` and
    /// `h0` (`h0` may be empty: no healthy maps), per slot `loc`, the seeds,
    /// and per bound slot `p × done_jobs` features of each hypothesis; and
    /// that there are as many `h0` lists as `h1`. Names the list that is
    /// wrong, so that `append` and [`finish`] never see mismatched lengths.
    pub fn check_lengths(&self) -> std::result::Result<(), String> {
        let n = self.done_jobs;
        let bad = |what: String, len: usize, want: usize| {
            Err(format!(
                "{what} holds {len} values for runs {}..{} ({want} expected)",
                self.start_run,
                self.start_run.saturating_add(n)
            ))
        };
        if self.h0.len() != self.h1.len() {
            return Err(format!(
                "{} h0 lists for {} h1 lists (one of each per test)",
                self.h0.len(),
                self.h1.len()
            ));
        }
        for (t, (h0, h1)) in self.h0.iter().zip(&self.h1).enumerate() {
            if h1.len() != n {
                return bad(format!("h1 of test {t}"), h1.len(), n);
            }
            if !h0.is_empty() && h0.len() != n {
                return bad(format!("h0 of test {t}"), h0.len(), n);
            }
        }
        for (k, loc) in self.loc.iter().enumerate() {
            if loc.len() != n {
                return bad(format!("loc of slot {k}"), loc.len(), n);
            }
        }
        if self.seeds.len() != n {
            return bad("seeds".into(), self.seeds.len(), n);
        }
        for (k, f) in self.features.iter().enumerate() {
            let want = f.p.saturating_mul(n);
            if f.h0.len() != want {
                return bad(format!("bound features h0 of slot {k}"), f.h0.len(), want);
            }
            if f.h1.len() != want {
                return bad(format!("bound features h1 of slot {k}"), f.h1.len(), want);
            }
        }
        Ok(())
    }

    /// Appends `next`, which holds the runs that follow this one's (a later
    /// shard's part of the same scenario): the result equals accumulating
    /// every run in one go, since every field is a per-run list in run order,
    /// run 0's values, or a worst case (min, first lift-off per axle).
    pub fn append(&mut self, next: ScenarioAcc) -> std::result::Result<(), String> {
        self.check_lengths()?;
        next.check_lengths()?;
        if (self.h0.len(), self.loc.len(), self.first.len())
            != (next.h0.len(), next.loc.len(), next.first.len())
        {
            return Err(format!(
                "{} tests, {} slots and {} channels do not follow {} tests, {} slots and {} channels",
                next.h0.len(),
                next.loc.len(),
                next.first.len(),
                self.h0.len(),
                self.loc.len(),
                self.first.len()
            ));
        }
        for (t, (mine, theirs)) in self.h0.iter().zip(&next.h0).enumerate() {
            if mine.is_empty() != theirs.is_empty() {
                return Err(format!(
                    "test {t}: healthy (h0) indicators in one part and not the other"
                ));
            }
        }
        if next.start_run != self.runs().end {
            return Err(format!(
                "runs {}..{} do not follow runs {}..{}",
                next.start_run,
                next.runs().end,
                self.start_run,
                self.runs().end
            ));
        }
        for (c, (h0, h1)) in next.h0.into_iter().zip(next.h1).enumerate() {
            self.h0[c].extend(h0);
            self.h1[c].extend(h1);
        }
        for (c, loc) in next.loc.into_iter().enumerate() {
            self.loc[c].extend(loc);
        }
        if self.features.len() != next.features.len() {
            return Err(format!(
                "bound features of {} slots do not follow {} slots",
                next.features.len(),
                self.features.len()
            ));
        }
        for (mine, theirs) in self.features.iter_mut().zip(next.features) {
            if mine.p != theirs.p {
                return Err(format!(
                    "bound features of {} per run do not follow {} per run",
                    theirs.p, mine.p
                ));
            }
            mine.h0.extend(theirs.h0);
            mine.h1.extend(theirs.h1);
        }
        self.seeds.extend(next.seeds);
        for (mine, theirs) in self.first.iter_mut().zip(next.first) {
            if mine.is_none() {
                *mine = theirs;
            }
        }
        self.test_lift.merge_worst(&next.test_lift, false);
        self.reference_lift.merge_worst(&next.reference_lift, false);
        self.done_jobs += next.done_jobs;
        Ok(())
    }
}

/// Adds one job's reduction to its scenario's accumulator (created on the
/// scenario's first run); its crossings start at `base`.
pub fn accumulate(
    study: &Study,
    job: Job,
    base: usize,
    jobs: &[CrossingJob],
    sims: &[Simulated],
    maps: &JobMaps,
    acc: &mut Option<ScenarioAcc>,
) {
    let tests = study.mc_tests();
    let nch = study.channels.len();
    let acc = acc.get_or_insert_with(|| ScenarioAcc {
        h0: vec![Vec::new(); tests.len()],
        h1: vec![Vec::new(); tests.len()],
        loc: vec![Vec::new(); maps.channels.len()],
        seeds: Vec::new(),
        first: vec![None; nch],
        test_lift: LiftInfo::default(),
        reference_lift: LiftInfo::default(),
        samples: maps.n,
        dt: sims[base + 1].dt,
        start_run: job.run,
        done_jobs: 0,
        vehicle_hz: maps.vehicle_hz.clone(),
        band_hz: [maps.band_hz[0], maps.band_hz[1].min(f64::MAX)],
        features: maps
            .channels
            .iter()
            .filter_map(|m| m.features.as_ref())
            .map(|[f1, _]| Features {
                p: f1.len(),
                ..Features::default()
            })
            .collect(),
    });
    let first = acc.done_jobs == 0;
    acc.test_lift.merge_worst(&sims[base + 1].lift, first);
    acc.reference_lift.merge_worst(&sims[base].lift, first);
    let kmax = study.montecarlo.as_ref().map_or(1, |m| m.max_passes());
    acc.seeds.push((
        jobs[base].road_seed.unwrap_or(0),
        jobs[base + kmax].road_seed.unwrap_or(0),
    ));
    for (f, [h1, h0]) in acc
        .features
        .iter_mut()
        .zip(maps.channels.iter().filter_map(|m| m.features.as_ref()))
    {
        f.h1.extend_from_slice(h1);
        f.h0.extend_from_slice(h0);
    }
    for (slot, m) in maps.channels.iter().enumerate() {
        acc.loc[slot].push(m.indicators.location_m);
        if job.run == 0 && slot < nch {
            acc.first[slot] = Some(m.indicators);
        }
    }
    for (t, test) in tests.iter().enumerate() {
        let m = &maps.channels[test.passes_index * nch + test.channel_index];
        let of = |i: &Indicators| test.indicator.of_map(i).unwrap_or(i.band_peak_abs_diff);
        acc.h1[t].push(of(&m.indicators));
        if let Some(h) = &m.healthy {
            acc.h0[t].push(of(h));
        }
    }
    acc.done_jobs += 1;
}

/// The bootstrap seed of test `t` of scenario `id`: from the master seed
/// and the scenario's id (stable however the study is split).
pub fn bootstrap_seed(master: u64, id: &str, t: usize) -> u64 {
    let h = id.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x100_0000_01b3)
    });
    super::jobs::derive_seed(master, h, 5000 + t as u64)
}

/// A scenario's result from its accumulator: run 0's indicators and, for
/// Monte-Carlo studies, the statistics per channel.
pub fn finish(study: &Study, s: &Scenario, hash: &str, acc: &ScenarioAcc) -> ScenarioResult {
    let mut mc: Vec<McResult> = Vec::new();
    if let Some(plan) = &study.montecarlo {
        let nch = study.channels.len();
        for (t, test) in study.mc_tests().iter().enumerate() {
            let st = stats::mc_stats(
                &acc.h0[t],
                &acc.h1[t],
                &acc.loc[test.passes_index * nch + test.channel_index],
                plan.false_alarm,
                s.test.beam.damaged_element_range(),
                plan.bootstrap,
                bootstrap_seed(plan.seed, &s.id, t),
            );
            mc.push(McResult {
                channel: test.channel.to_string(),
                indicator: test.indicator.column().to_string(),
                passes: test.passes,
                stats: st,
            });
        }
    }
    let bounds = match &study.montecarlo {
        Some(plan) if plan.bound => acc
            .features
            .iter()
            .enumerate()
            .filter_map(|(slot, f)| {
                let nch = study.channels.len();
                bound::bound(
                    study.channels[slot % nch].name(),
                    plan.passes[slot / nch],
                    f,
                    plan.bootstrap,
                    bootstrap_seed(plan.seed, &s.id, bound::BOUND_STREAM + slot),
                )
            })
            .collect(),
        _ => Vec::new(),
    };
    ScenarioResult {
        format_version: super::results::RESULT_FORMAT,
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
        bounds,
    }
}
