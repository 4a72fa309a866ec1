//! Synthetic "measured" records from simulated crossings, for the worked
//! example and the tests: what real records have — their own sampling rate,
//! a start before the bridge and a clock offset, noise, units in g with the
//! 1 g offset. The crossing itself (with its speed varying within the
//! crossing, by the engine's constant acceleration of
//! [`crate::physics::traffic::Motion`]) comes from the engine; this module
//! only re-samples it as a data logger would.
//!
//! Before the entry the signal is 0: on a smooth road the vehicle rides at
//! its static state, where the engine starts each crossing. The record ends
//! [`EXAMPLE_RUN_OUT_M`] after the rear axle leaves the bridge (the engine
//! drives the vehicle on along the road, the bridge in free vibration).

use std::io::Write;
use std::path::Path;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::record::{Units, G0};
use crate::dsp::sinc::Resampler;
use crate::error::{Error, Result};
use crate::physics::beam::{BeamSpec, Damage, Preset};
use crate::physics::bridge::BridgeModel;
use crate::physics::crossing::DEFAULT_DT;
use crate::physics::road::RoadSpec;
use crate::physics::traffic::{simulate_traffic, Motion, TrafficSpec};
use crate::physics::vehicle::{Vehicle, VehicleSpec};

/// Nominal speed of the worked example (m/s).
pub const EXAMPLE_SPEED: f64 = 2.0;
/// Simulation output rate of the worked example (Hz), re-sampled to each record's rate.
pub const EXAMPLE_FS_SIM: f64 = 1000.0;
/// Noise of the worked example's measured records (dB).
pub const EXAMPLE_SNR_DB: f64 = 40.0;
/// Seed of every random draw of the shipped worked example.
pub const EXAMPLE_SEED: u64 = 15;
/// How far (m) the worked example's records run past the exit (the rear
/// axle's run-out, [`TrafficSpec::run_out`]): a record cut at the exit then
/// has samples on both sides of the cut, as a real one has.
pub const EXAMPLE_RUN_OUT_M: f64 = 2.0;

/// The worked example's records (docs/compare.md): the paper's half-car
/// crossing the 15 m span (Table 1) on a smooth road, healthy and with 10 %
/// stiffness loss in the element at L/2 ([7.5, 8.0] m); 10 baseline and 5
/// current crossings, each entering at 2 m/s and accelerating uniformly
/// (engine: [`crate::physics::traffic`]) to an exit speed drawn in
/// 2 m/s × (1 ± `amplitude`). Written to `dir/measured/` as real records
/// (200 or 256 Hz, 2–4 s of lead-in, a clock offset of 100–1000 s,
/// [`EXAMPLE_SNR_DB`] noise, g with the 1 g offset; columns
/// `t_s,x_front_m,axle1_acc [g],axle2_acc [g]`) and to `dir/clean/` as the
/// same crossings clean (100 Hz from the entry, m/s², no noise). Every
/// draw (exit speeds, rates, lead-ins, clock offsets, noise) comes from
/// `seed` ([`EXAMPLE_SEED`] for the shipped example). Returns the vehicle's
/// wheelbase (m).
pub fn worked_example(dir: &Path, amplitude: f64, seed: u64) -> Result<f64> {
    const SPEED: f64 = EXAMPLE_SPEED;
    const FS_SIM: f64 = EXAMPLE_FS_SIM;
    const SNR_DB: f64 = EXAMPLE_SNR_DB;
    for d in ["measured", "clean"] {
        std::fs::create_dir_all(dir.join(d)).map_err(|e| Error::io(dir.join(d), e))?;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (vehicle, bridges, length) = example_setup(7.5, 0.10)?;
    for (role, count, bridge) in [("baseline", 10, &bridges[0]), ("current", 5, &bridges[1])] {
        for i in 0..count {
            // Entry at the nominal speed, then a constant acceleration to an
            // exit speed drawn in 2 m/s ± amplitude.
            let v0 = SPEED;
            let v1 = SPEED * (1.0 + amplitude * rng.random_range(-1.0..1.0));
            let motion = Motion {
                start: 0.0,
                speed: v0,
                accel: (v1 * v1 - v0 * v0) / (2.0 * length),
            };
            let sim = example_crossing(bridge, &vehicle, motion, RoadSpec::default())?;
            let signals = [sim.axles[0].acc.as_slice(), sim.axles[1].acc.as_slice()];
            // Before the entry the vehicle drove at its entry speed.
            let x = |t: f64| {
                if t < 0.0 {
                    v0 * t
                } else {
                    v0 * t + 0.5 * motion.accel * t * t
                }
            };
            let real = Synth {
                fs_hz: if i % 2 == 0 { 200.0 } else { 256.0 },
                lead_s: rng.random_range(2.0..4.0),
                clock_at_entry_s: rng.random_range(100.0..1000.0),
                snr_db: Some(SNR_DB),
                noise_seed: rng.random(),
                units: Units::G,
            };
            let clean = Synth {
                fs_hz: 100.0,
                lead_s: 0.0,
                clock_at_entry_s: 0.0,
                snr_db: None,
                units: Units::MetresPerSecond2,
                ..real.clone()
            };
            let names = ["axle1_acc", "axle2_acc"];
            let file = format!("{role}_{:02}.csv", i + 1);
            write_csv(
                &dir.join("measured").join(&file),
                &measured(&signals, FS_SIM, 0.0, x, &real),
                &names,
                Units::G,
            )?;
            write_csv(
                &dir.join("clean").join(&file),
                &measured(&signals, FS_SIM, 0.0, x, &clean),
                &names,
                Units::MetresPerSecond2,
            )?;
        }
    }
    Ok(vehicle.wheelbase())
}

/// The synthetic sets' vehicle (the paper half-car), the healthy 15 m span
/// and the same span with `severity` at `position` (m), and the length the
/// front axle travels over the bridge until the rear axle leaves (m).
fn example_setup(position: f64, severity: f64) -> Result<(Vehicle, [BridgeModel; 2], f64)> {
    let vehicle = VehicleSpec::default().build("")?;
    let healthy = BeamSpec::preset(Preset::Span15)?;
    let mut damaged = healthy.clone();
    damaged.damage = Some(Damage { position, severity });
    let length = healthy.span + vehicle.wheelbase();
    Ok((
        vehicle,
        [BridgeModel::new(&healthy), BridgeModel::new(&damaged)],
        length,
    ))
}

/// One crossing of `bridge` by `vehicle` moving by `motion` over `road`,
/// by the traffic engine at [`EXAMPLE_FS_SIM`], running
/// [`EXAMPLE_RUN_OUT_M`] past the exit.
fn example_crossing(
    bridge: &BridgeModel,
    vehicle: &Vehicle,
    motion: Motion,
    road: RoadSpec,
) -> Result<crate::physics::traffic::Traffic> {
    let spec = TrafficSpec {
        motions: vec![motion],
        dt: DEFAULT_DT,
        fs: EXAMPLE_FS_SIM,
        road,
        contact: Default::default(),
        run_out: EXAMPLE_RUN_OUT_M,
    };
    simulate_traffic(bridge, std::slice::from_ref(vehicle), &spec)
}

/// A set of measured records as a data logger would take them on a real
/// bridge: one rough road under every crossing (the same seed), each
/// crossing driven from `approach_m` before the entry at a speed drawn in
/// `speed` × (1 ± `amplitude`) at the start and accelerating uniformly to
/// another such speed at the exit (traffic engine,
/// [`crate::physics::traffic`]), recorded from `lead_s` before the entry at
/// `fs_hz` with `snr_db` of noise, in g with the 1 g offset. Baselines on
/// the healthy 15 m span (MODEL.md), currents with `severity` at
/// `damage_at_m` (the element holding it).
#[derive(Debug, Clone, PartialEq)]
pub struct LoggerSet {
    /// The road (its seed is every crossing's).
    pub road: RoadSpec,
    /// Nominal speed (m/s).
    pub speed: f64,
    /// Half-range of the start and exit speeds, relative.
    pub amplitude: f64,
    /// Distance driven before the entry (m).
    pub approach_m: f64,
    /// Recording starts this long before the entry (s).
    pub lead_s: f64,
    /// Logger rate (Hz).
    pub fs_hz: f64,
    /// Noise (dB).
    pub snr_db: f64,
    /// Stiffness loss of the currents.
    pub severity: f64,
    /// Position of the damage (m).
    pub damage_at_m: f64,
    /// Baseline and current records.
    pub counts: (usize, usize),
    /// Seed of the speeds, lead-ins' clock offsets and the noise.
    pub seed: u64,
}

/// Writes a [`LoggerSet`] to `dir` as `baseline_NN.csv`, `current_NN.csv`
/// (columns `t_s,x_front_m,axle1_acc [g],axle2_acc [g]`) and returns the
/// vehicle's wheelbase (m).
pub fn logger_set(dir: &Path, set: &LoggerSet) -> Result<f64> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let mut rng = ChaCha8Rng::seed_from_u64(set.seed);
    let (vehicle, bridges, length) = example_setup(set.damage_at_m, set.severity)?;
    let travel = set.approach_m + length;
    let roles = [
        ("baseline", set.counts.0, &bridges[0]),
        ("current", set.counts.1, &bridges[1]),
    ];
    for (role, count, bridge) in roles {
        for i in 0..count {
            let mut draw = || set.speed * (1.0 + set.amplitude * rng.random_range(-1.0..1.0));
            let (v0, v1) = (draw(), draw());
            let motion = Motion {
                start: -set.approach_m,
                speed: v0,
                accel: (v1 * v1 - v0 * v0) / (2.0 * travel),
            };
            let sim = example_crossing(bridge, &vehicle, motion, set.road.clone())?;
            let signals = [sim.axles[0].acc.as_slice(), sim.axles[1].acc.as_slice()];
            // Entry time in the engine's clock (0 at the start).
            let t_entry = motion.time_at(0.0).unwrap_or(0.0);
            let x = |t: f64| motion.x(t + t_entry);
            let real = Synth {
                fs_hz: set.fs_hz,
                lead_s: set.lead_s.min(t_entry),
                clock_at_entry_s: rng.random_range(100.0..1000.0),
                snr_db: Some(set.snr_db),
                noise_seed: rng.random(),
                units: Units::G,
            };
            write_csv(
                &dir.join(format!("{role}_{:02}.csv", i + 1)),
                &measured(&signals, EXAMPLE_FS_SIM, -t_entry, x, &real),
                &["axle1_acc", "axle2_acc"],
                Units::G,
            )?;
        }
    }
    Ok(vehicle.wheelbase())
}

/// How to make a measured record.
#[derive(Debug, Clone, PartialEq)]
pub struct Synth {
    /// Record sampling rate (Hz).
    pub fs_hz: f64,
    /// Recording starts this long before the entry (s, ≥ 0).
    pub lead_s: f64,
    /// Record-clock time of the entry (s): the clock offset.
    pub clock_at_entry_s: f64,
    /// Signal-to-noise ratio (dB) of added white noise, against each
    /// channel's standard deviation over the record
    /// ([`crate::study::simulate::add_noise`]); `None`: clean.
    pub snr_db: Option<f64>,
    /// Seed of the noise (channel `k` uses `seed + k`).
    pub noise_seed: u64,
    /// Units written; in g the accelerometer's 1 g is added.
    pub units: Units,
}

/// A synthetic record: clock time (s), front-axle position (m), channels (in `units`).
#[derive(Debug, Clone, PartialEq)]
pub struct SynthRecord {
    /// Clock time (s).
    pub t: Vec<f64>,
    /// Front-axle position (m from the left support).
    pub x_front: Vec<f64>,
    /// Channels.
    pub channels: Vec<Vec<f64>>,
}

/// A measured record of `signals` (each sampled at `fs_sim` Hz from
/// `t_first` s, ≤ 0, t = 0 at the entry); `x_front(t)` is the front axle's
/// position (m) at time t (s from the entry, also before it). Before
/// `t_first` the signal is 0 (the vehicle at its static state).
pub fn measured(
    signals: &[&[f64]],
    fs_sim: f64,
    t_first: f64,
    x_front: impl Fn(f64) -> f64,
    s: &Synth,
) -> SynthRecord {
    let n_sim = signals[0].len();
    let t_end = t_first + (n_sim - 1) as f64 / fs_sim;
    // The simulated signal with zeros before its start, on its own times.
    let pad = ((s.lead_s + 1.0 + t_first) * fs_sim).ceil().max(0.0) as usize;
    let t_sim: Vec<f64> = (0..pad + n_sim)
        .map(|k| t_first + (k as f64 - pad as f64) / fs_sim)
        .collect();
    let at: Vec<f64> = (0..)
        .map(|k| -s.lead_s + k as f64 / s.fs_hz)
        .take_while(|&t| t <= t_end)
        .collect();
    let plan = Resampler::between(fs_sim, s.fs_hz).plan(&t_sim, &at);
    let channels = signals
        .iter()
        .enumerate()
        .map(|(ch, sig)| {
            let mut padded = vec![0.0; pad];
            padded.extend_from_slice(sig);
            let mut m = plan.apply(&padded);
            if let Some(snr) = s.snr_db {
                crate::study::simulate::add_noise(
                    &mut m,
                    crate::study::signals::Noise::SnrDb(snr),
                    s.noise_seed + ch as u64,
                );
            }
            match s.units {
                Units::MetresPerSecond2 => m,
                Units::G => m.iter().map(|v| v / G0 + 1.0).collect(),
            }
        })
        .collect();
    SynthRecord {
        t: at.iter().map(|t| t + s.clock_at_entry_s).collect(),
        x_front: at.iter().map(|&t| x_front(t)).collect(),
        channels,
    }
}

/// Writes a record as CSV: `t_s,x_front_m,<name> [<unit>]…`.
pub fn write_csv(path: &Path, r: &SynthRecord, names: &[&str], units: Units) -> Result<()> {
    crate::io::write_atomic(path, |w| {
        write!(w, "t_s,x_front_m")?;
        for n in names {
            write!(w, ",{n} [{}]", units.name())?;
        }
        writeln!(w)?;
        for k in 0..r.t.len() {
            write!(w, "{},{}", r.t[k], r.x_front[k])?;
            for c in &r.channels {
                write!(w, ",{:e}", c[k])?;
            }
            writeln!(w)?;
        }
        Ok(())
    })
}
