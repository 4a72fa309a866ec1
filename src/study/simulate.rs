//! Simulate: crossing jobs → signals at fs, per study channel, in parallel
//! (rayon), with measurement noise where the study asks for it. Bridge models
//! are built once per distinct beam, keyed by the exact bits of its
//! specification, and shared by every crossing on it.

use std::collections::HashMap;
use std::sync::Arc;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::jobs::{approach_noise_seeds, channel_noise_seed, normal_pair, sensor_noise_seed};
use super::jobs::{CrossingJob, PassDraw};
use super::results::LiftInfo;
use super::signals::Channel;
pub use super::signals::{Noise, SignalPlan};
use crate::dsp::sinc::{ResamplePlan, Resampler};
use crate::error::{Error, Result};
use crate::physics::apparent_profile::{apparent_profile, detrend, profile_residual};
use crate::physics::beam::BeamSpec;
use crate::physics::bridge::BridgeModel;
use crate::physics::contact_point::{contact_point_motion, ContactSpectra};
use crate::physics::crossing::{
    simulate_driven, simulate_in_traffic, Crossing, CrossingSpec, Drive, Passing, SolverKind,
};
use crate::physics::lanes::{simulate_lanes, LaneJob};
use crate::physics::locked::{curvature, frame_to_grid, locked_axles};
use crate::physics::vehicle::Vehicle;

/// Identity of a beam: every field of its [`BeamSpec`], floats by their bits.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct BridgeKey(Vec<u64>);

impl BridgeKey {
    /// The key of a beam.
    pub fn of(b: &BeamSpec) -> Self {
        let mut v = vec![
            b.span.to_bits(),
            b.ej.to_bits(),
            b.mu.to_bits(),
            b.elements as u64,
            b.damping.to_bits(),
        ];
        match b.damage {
            Some(d) => v.extend([1, d.position.to_bits(), d.severity.to_bits()]),
            None => v.push(0),
        }
        for &(x, m) in &b.point_masses {
            v.extend([x.to_bits(), m.to_bits()]);
        }
        v.extend(b.extra_key_bits());
        BridgeKey(v)
    }
}

/// Bridge models built so far, by beam.
#[derive(Default)]
pub struct BridgeCache {
    models: HashMap<BridgeKey, Arc<BridgeModel>>,
}

impl BridgeCache {
    /// Builds (in parallel) the models the jobs need that are not cached yet.
    pub fn prepare(&mut self, jobs: &[CrossingJob]) -> Result<()> {
        let mut missing: Vec<(BridgeKey, &BeamSpec)> = Vec::new();
        for j in jobs {
            let k = BridgeKey::of(&j.setup.beam);
            if !self.models.contains_key(&k) && !missing.iter().any(|(x, _)| *x == k) {
                missing.push((k, &j.setup.beam));
            }
        }
        let built: Vec<(BridgeKey, Arc<BridgeModel>)> = missing
            .into_par_iter()
            .map(|(k, b)| Ok((k, Arc::new(BridgeModel::try_new(b)?))))
            .collect::<Result<_>>()?;
        self.models.extend(built);
        Ok(())
    }

    /// The model of a beam that [`BridgeCache::prepare`] has seen.
    pub fn get(&self, beam: &BeamSpec) -> &Arc<BridgeModel> {
        &self.models[&BridgeKey::of(beam)]
    }
}

/// Signals of one simulated crossing, per study channel, f32.
pub struct Simulated {
    /// One signal per channel (m/s²).
    pub signals: Vec<Vec<f32>>,
    /// Lift-off facts.
    pub lift: LiftInfo,
    /// Integration step used (s).
    pub dt: f64,
}

/// Jobs handed to a worker at once: one Monte-Carlo run of a study with
/// 4 groups × 16 passes, so that identical passes of a run meet.
const GROUP_JOBS: usize = 64;

/// Simulates every job in parallel, in job order; `done` is called after
/// each. Consecutive jobs go to the workers in groups of up to
/// [`GROUP_JOBS`], whose crossings are stepped together in SIMD lanes
/// ([`simulate_lanes`]; identical crossings of a group are simulated
/// once); each is bit-identical to the crossing run alone, so the results
/// do not depend on the grouping (nor on the threads). Groups shrink for
/// small studies, so every thread has work.
pub fn simulate_all(
    bridges: &BridgeCache,
    jobs: &[CrossingJob],
    plan: &SignalPlan,
    done: &(dyn Fn() + Sync),
) -> Result<Vec<Simulated>> {
    let per_thread = jobs.len().div_ceil(4 * rayon::current_num_threads()).max(1);
    let group = GROUP_JOBS.min(per_thread);
    let groups: Vec<Vec<Result<Simulated>>> = jobs
        .par_chunks(group)
        .map(|g| {
            let out = simulate_group(bridges, g, plan);
            g.iter().for_each(|_| done());
            out
        })
        .collect();
    groups.into_iter().flatten().collect()
}

/// Simulates `jobs` as [`simulate_one`] does each, the crossings without
/// other traffic together in lanes.
fn simulate_group(
    bridges: &BridgeCache,
    jobs: &[CrossingJob],
    plan: &SignalPlan,
) -> Vec<Result<Simulated>> {
    let mut warm = WarmBridges::default();
    let passes: Vec<Result<Pass>> = jobs
        .iter()
        .map(|j| Pass::new(bridges.get(&j.setup.beam), j, &mut warm))
        .collect();
    let mut crossings: Vec<Option<Result<Crossing>>> = (0..jobs.len()).map(|_| None).collect();
    {
        let laned: Vec<(usize, LaneJob)> = passes
            .iter()
            .zip(jobs)
            .enumerate()
            .filter_map(|(k, (p, j))| match p {
                Ok(p) if j.other.is_none() => Some((k, p.lane_job(j))),
                _ => None,
            })
            .collect();
        let lane_jobs: Vec<LaneJob> = laned.iter().map(|(_, l)| *l).collect();
        for ((k, _), c) in laned.iter().zip(simulate_lanes(&lane_jobs)) {
            crossings[*k] = Some(c);
        }
    }
    passes
        .into_iter()
        .zip(jobs)
        .zip(crossings)
        .map(|((p, j), c)| {
            let p = p?;
            let c = match c {
                Some(c) => c?,
                None => p.crossing(j)?,
            };
            p.signals(j, plan, c)
        })
        .collect()
}

/// Bridges at the passes' temperatures, one per (model, stiffness factor)
/// among the passes one worker builds: the passes of a group at one
/// temperature (a campaign offset) drive over one model, so that
/// [`simulate_lanes`] meets them as the identical crossings they are.
/// [`BridgeModel::with_stiffness_factor`] is deterministic, so a shared
/// model has the bits of one made for each pass.
#[derive(Default)]
struct WarmBridges<'b>(Vec<(&'b BridgeModel, u64, Arc<BridgeModel>)>);

impl<'b> WarmBridges<'b> {
    /// `bridge` with its stiffness times `factor`.
    fn get(&mut self, bridge: &'b BridgeModel, factor: f64) -> Result<Arc<BridgeModel>> {
        let bits = factor.to_bits();
        if let Some((_, _, m)) = self
            .0
            .iter()
            .find(|(b, f, _)| std::ptr::eq(*b, bridge) && *f == bits)
        {
            return Ok(m.clone());
        }
        let m = Arc::new(bridge.with_stiffness_factor(factor)?);
        self.0.push((bridge, bits, m.clone()));
        Ok(m)
    }
}

/// A job's pass, ready to drive: the nominal vehicle, the vehicle as
/// driven (its drawn load), the bridge at the pass's temperature and the
/// crossing with the pass's road.
struct Pass<'b> {
    vehicle: Vehicle,
    driven: Vehicle,
    bridge: &'b BridgeModel,
    /// The bridge at another temperature than the model's, when drawn.
    warm: Option<Arc<BridgeModel>>,
    spec: CrossingSpec,
}

impl<'b> Pass<'b> {
    fn new(bridge: &'b BridgeModel, j: &CrossingJob, warm: &mut WarmBridges<'b>) -> Result<Self> {
        let vehicle = j.setup.vehicle.build("")?;
        let draw = &j.draw;
        let driven = if draw.mass_factor != 1.0 || draw.inertia_factor != 1.0 {
            vehicle.with_load(draw.mass_factor, draw.inertia_factor)
        } else {
            vehicle.clone()
        };
        let warm = if draw.ej_factor != 1.0 {
            Some(warm.get(bridge, draw.ej_factor)?)
        } else {
            None
        };
        let mut spec = j.setup.crossing.clone();
        if let Some(s) = j.road_seed {
            spec.road.seed = s;
        }
        spec.road.track = draw.wander;
        Ok(Pass {
            vehicle,
            driven,
            bridge,
            warm,
            spec,
        })
    }

    /// The bridge the pass drives over.
    fn bridge(&self) -> &BridgeModel {
        self.warm.as_deref().unwrap_or(self.bridge)
    }

    /// The pass's crossing as a lane of [`simulate_lanes`] (no other traffic).
    fn lane_job<'p>(&'p self, j: &CrossingJob) -> LaneJob<'p> {
        LaneJob {
            bridge: self.bridge(),
            vehicle: &self.driven,
            spec: &self.spec,
            accel: j.draw.accel,
        }
    }

    /// The pass's crossing run alone: through the fleet solver on the
    /// pass's own grid when another vehicle is on the bridge (constant
    /// speed: traffic with a speed change is refused), else as a lane would.
    fn crossing(&self, j: &CrossingJob) -> Result<Crossing> {
        let (bridge, driven, spec) = (self.bridge(), &self.driven, &self.spec);
        match j.other {
            Some(o) => {
                let other = crate::physics::vehicle::VehicleSpec {
                    kind: Some(o.kind),
                    ..Default::default()
                }
                .build("montecarlo.variability.traffic-vehicle ")?;
                let motion = crate::physics::grid::Motion {
                    start: o.start,
                    speed: o.speed,
                    accel: 0.0,
                };
                simulate_in_traffic(
                    bridge,
                    driven,
                    spec,
                    &[Passing {
                        vehicle: other,
                        motion,
                    }],
                )
            }
            None => simulate_driven(bridge, driven, spec, j.draw.accel, SolverKind::Modal),
        }
    }
}

/// Simulates one crossing job and extracts the study channels: the
/// measured sensors first, each with its own noise (seeded per sensor) and
/// through the study's sensor model, then the derived channels from the
/// noisy axle signals with the *nominal* vehicle (a user never knows the
/// exact one). The pass itself runs with its drawn load, bridge
/// temperature and speed change ([`super::jobs::PassDraw`]). A pass whose
/// speed changes is recorded in time and every channel is then resampled
/// to the common position grid with the windowed sinc of
/// [`crate::dsp::sinc`], so that passes still average sample by sample. A
/// pass with another vehicle on the bridge runs through the fleet solver on
/// the same grid ([`simulate_in_traffic`]).
pub fn simulate_one(bridge: &BridgeModel, j: &CrossingJob, plan: &SignalPlan) -> Result<Simulated> {
    let p = Pass::new(bridge, j, &mut WarmBridges::default())?;
    let c = p.crossing(j)?;
    p.signals(j, plan, c)
}

impl Pass<'_> {
    /// The study channels of the pass's crossing `c` (see [`simulate_one`]).
    fn signals(&self, j: &CrossingJob, plan: &SignalPlan, c: Crossing) -> Result<Simulated> {
        let (vehicle, spec, draw) = (&self.vehicle, &self.spec, &j.draw);
        let bridge = self.bridge();
        let noisy = |sensor: usize, src: &[f64]| -> Vec<f64> {
            let mut x = src.to_vec();
            if let Some(seed) = j.noise_seed {
                let seeds = (
                    channel_noise_seed(seed, sensor),
                    sensor_noise_seed(seed, sensor),
                );
                through_sensor(j, plan, spec.fs, &mut x, seeds, None);
            }
            x
        };
        let axles: Vec<Vec<f64>> = c
            .axle_acc
            .iter()
            .enumerate()
            .map(|(i, a)| noisy(i, a))
            .collect();
        let need_axle2 = |name: &str| -> Result<()> {
            if axles.len() < 2 {
                return Err(Error::invalid(
                    "output.channels",
                    name,
                    format!("vehicle {} has one axle", vehicle.name),
                ));
            }
            Ok(())
        };
        let cutoff = j.cutoff_hz;
        let slices: Vec<&[f64]> = axles.iter().map(|a| a.as_slice()).collect();
        // The common position grid: spacing c/fs of the nominal pass (m).
        let dx = j.nominal.0 / j.nominal.1;
        let to_grid = PositionGrid::new(&c, draw, spec, dx, bridge.span() + vehicle.wheelbase());
        // One reconstruction of the pass's contact-point spectra serves the
        // contact, residual and profile channels.
        let mut spectra: Option<ContactSpectra> = None;
        let make_spectra = || ContactSpectra::new(vehicle, &slices, spec.fs, cutoff);
        let mut contact: Option<Vec<Vec<f64>>> = None;
        let mut disp: Option<Vec<Vec<f64>>> = None;
        let mut locked: Option<Vec<Vec<f64>>> = None;
        let mut signals = Vec::with_capacity(plan.channels.len());
        for ch in &plan.channels {
            let x: Vec<f64> = match ch {
                Channel::Axle1 => to_grid.map(&axles[0]),
                Channel::Axle2 => {
                    need_axle2("axle2")?;
                    to_grid.map(&axles[1])
                }
                Channel::Midspan => to_grid.map(&noisy(2, &c.mid_acc)),
                Channel::Contact1 | Channel::Contact2 => {
                    if *ch == Channel::Contact2 {
                        need_axle2("contact2")?;
                    }
                    if contact.is_none() {
                        contact = Some(once(&mut spectra, make_spectra)?.response()?);
                    }
                    let k = usize::from(*ch == Channel::Contact2);
                    to_grid.map(&contact.as_ref().expect("set above")[k])
                }
                Channel::Residual => {
                    need_axle2("residual")?;
                    to_grid.map(
                        &once(&mut spectra, make_spectra)?
                            .residual(vehicle, spec.fs, spec.speed)?,
                    )
                }
                Channel::Locked1 | Channel::Locked2 => {
                    if *ch == Channel::Locked2 {
                        need_axle2("locked2")?;
                    }
                    if locked.is_none() {
                        locked = Some(locked_channels(j, plan, &c, vehicle, &to_grid, dx)?);
                    }
                    let k = usize::from(*ch == Channel::Locked2);
                    locked.as_ref().expect("set above")[k].clone()
                }
                Channel::Profile1 | Channel::Profile2 | Channel::ProfileResidual => {
                    if *ch != Channel::Profile1 {
                        need_axle2(ch.name())?;
                    }
                    if disp.is_none() {
                        // The double integral's free line is a line in time; for a
                        // pass whose speed changes it is not one in position, so it
                        // is removed here, before the record goes to the grid.
                        let mut z = once(&mut spectra, make_spectra)?.displacement(spec.fs)?;
                        z.iter_mut().for_each(|z| detrend(z));
                        disp = Some(z.iter().map(|z| to_grid.map(z)).collect());
                    }
                    let z = disp.as_ref().expect("set above");
                    match ch {
                        Channel::Profile1 => apparent_profile(&z[0], dx, j.profile_cut)?,
                        Channel::Profile2 => apparent_profile(&z[1], dx, j.profile_cut)?,
                        _ => {
                            profile_residual(&z[0], &z[1], dx, j.profile_cut, vehicle.wheelbase())?
                        }
                    }
                }
            };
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
}

/// `slot`'s value, made by `make` the first time it is asked for.
fn once<T>(slot: &mut Option<T>, make: impl FnOnce() -> Result<T>) -> Result<&T> {
    if slot.is_none() {
        *slot = Some(make()?);
    }
    Ok(slot.as_ref().expect("set above"))
}

/// Records `x` (m/s², at `fs` Hz) through the pass's sensor: the study's
/// white noise (seed `seeds.0`; at rms `level` m/s² where given, else at
/// the study's level for this record) and the sensor model (seed
/// `seeds.1`).
fn through_sensor(
    j: &CrossingJob,
    plan: &SignalPlan,
    fs: f64,
    x: &mut [f64],
    seeds: (u64, u64),
    level: Option<f64>,
) {
    if let Some(noise) = plan.noise {
        add_noise(x, level.map_or(noise, Noise::Rms), seeds.0);
    }
    if let Some(m) = &j.sensor {
        m.record(x, fs, seeds.1);
    }
}

/// The position-locked axle channels of one pass
/// ([`crate::physics::locked`]): the sensor's record from the start of the
/// approach (the approach's part with its own noise draw, an independent
/// stretch of the same sensor process at the record's level, so the
/// bridge part is the axle channel's sample for sample), reconstructed,
/// carried to the grid, put back through the vehicle at the nominal speed
/// and cut to the bridge.
fn locked_channels(
    j: &CrossingJob,
    plan: &SignalPlan,
    c: &Crossing,
    vehicle: &crate::physics::vehicle::Vehicle,
    to_grid: &PositionGrid,
    dx: f64,
) -> Result<Vec<Vec<f64>>> {
    let spec = &j.setup.crossing;
    let lead = c.approach_axle_acc.first().map_or(0, |a| a.len());
    let records: Vec<Vec<f64>> = c
        .axle_acc
        .iter()
        .zip(&c.approach_axle_acc)
        .enumerate()
        .map(|(i, (a, pre))| {
            let mut bridge = a.clone();
            let mut before = pre.clone();
            if let Some(seed) = j.noise_seed {
                let level = plan.noise.map(|n| noise_sigma(&bridge, n));
                let seeds = (channel_noise_seed(seed, i), sensor_noise_seed(seed, i));
                through_sensor(j, plan, spec.fs, &mut bridge, seeds, None);
                let seeds = approach_noise_seeds(seed, i);
                through_sensor(j, plan, spec.fs, &mut before, seeds, level);
            }
            before.extend(bridge);
            before
        })
        .collect();
    let slices: Vec<&[f64]> = records.iter().map(|a| a.as_slice()).collect();
    let (acc, vel) = contact_point_motion(vehicle, &slices, spec.fs, j.cutoff_hz)?;
    // Constant speed on the approach, then the pass's acceleration.
    let drive = Drive {
        speed: spec.speed,
        accel: j.draw.accel,
    };
    let (speed, accel): (Vec<f64>, Vec<f64>) = (0..records[0].len())
        .map(|k| {
            let t = (k as f64 - lead as f64) / spec.fs;
            (drive.v(t), if t > 0.0 { drive.accel } else { 0.0 })
        })
        .unzip();
    let zpp: Vec<Vec<f64>> = acc
        .iter()
        .zip(&vel)
        .map(|(a, u)| {
            let zpp = curvature(a, u, &speed, &accel);
            frame_to_grid(&zpp, |half| {
                let mut g = half[..lead].to_vec();
                g.extend(to_grid.map(&half[lead..]));
                g
            })
        })
        .collect();
    // One band in cycles/m for every pass: the nominal pass's.
    let lowpass = j.cutoff_hz / j.draw.speed;
    let mut out = locked_axles(vehicle, &zpp, dx, j.nominal.0, lowpass)?;
    out.iter_mut().for_each(|x| {
        x.drain(..lead);
    });
    Ok(out)
}

/// Carries a pass's signals (sampled in time at the pass's fs) to the
/// common position grid x_n = n·Δx of the nominal pass: the identity for a
/// constant-speed pass (position-synchronous sampling already put sample n
/// at x_n), sinc resampling at the times t(x_n) for one whose speed changes.
struct PositionGrid {
    plan: Option<ResamplePlan>,
}

impl PositionGrid {
    fn new(c: &Crossing, draw: &PassDraw, spec: &CrossingSpec, dx: f64, travel: f64) -> Self {
        if !draw.accelerates() {
            return PositionGrid { plan: None };
        }
        let drive = Drive {
            speed: spec.speed,
            accel: draw.accel,
        };
        let v_exit = drive.time_at(travel).map_or(spec.speed, |t| drive.v(t));
        let v_min = spec.speed.min(v_exit);
        let n = (travel / dx + 1e-9).floor() as usize + 1;
        let at: Vec<f64> = (0..n)
            .map(|k| drive.time_at(k as f64 * dx).unwrap_or(0.0))
            .collect();
        // Output times come at v(t)/Δx per second: a decelerating pass is
        // sampled more sparsely than it was recorded, so the kernel's cut
        // follows the lower of the two rates (the anti-alias filter).
        let kernel = Resampler::between(spec.fs, spec.fs * (v_min / spec.speed).min(1.0));
        PositionGrid {
            plan: Some(kernel.plan(&c.t, &at)),
        }
    }

    fn map(&self, x: &[f64]) -> Vec<f64> {
        match &self.plan {
            None => x.to_vec(),
            Some(p) => p.apply(x),
        }
    }
}

/// Adds white Gaussian noise: standard deviation `std(x)·10^(−snr/20)`
/// ([`Noise::SnrDb`]) or the given rms ([`Noise::Rms`], m/s²).
pub fn add_noise(x: &mut [f64], noise: Noise, seed: u64) {
    let sigma = noise_sigma(x, noise);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut i = 0;
    while i < x.len() {
        let (a, b) = normal_pair(&mut rng);
        x[i] += sigma * a;
        if i + 1 < x.len() {
            x[i + 1] += sigma * b;
        }
        i += 2;
    }
}

/// The rms (m/s²) of the noise `noise` adds to the record `x`.
pub fn noise_sigma(x: &[f64], noise: Noise) -> f64 {
    match noise {
        Noise::SnrDb(snr_db) => {
            let n = x.len() as f64;
            let mean = x.iter().sum::<f64>() / n;
            let sd = (x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n).sqrt();
            sd * 10f64.powf(-snr_db / 20.0)
        }
        Noise::Rms(r) => r,
    }
}
