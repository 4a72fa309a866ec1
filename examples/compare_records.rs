//! The worked example of `driveby compare` (docs/compare.md): simulates the
//! paper's half-car crossing the 15 m span at 2 m/s on a smooth road, healthy
//! and with 10 % stiffness loss in the element at L/2, and writes
//! 10 baseline and 5 current "measured" records as real ones are: 200 or
//! 256 Hz, random start before the bridge and clock offset, a speed that
//! varies within each crossing (entry at 2 m/s, then a constant
//! acceleration to an exit speed drawn in 2 m/s ± 5 %, simulated by the
//! engine), white
//! noise at 40 dB SNR, units g with the 1 g offset. It also writes the same crossings *clean* (100 Hz,
//! m/s², no noise, starting at the entry) for the comparison that the
//! studies' pipeline makes on clean signals with the same speed profiles.
//!
//! `cargo run --example compare_records -- DIR` (every draw from seed 15).

use std::path::PathBuf;

use driveby::compare::record::Units;
use driveby::compare::synth::{measured, write_csv, Synth};
use driveby::physics::beam::{BeamSpec, Damage, Preset};
use driveby::physics::bridge::BridgeModel;
use driveby::physics::crossing::DEFAULT_DT;
use driveby::physics::road::RoadSpec;
use driveby::physics::traffic::{simulate_traffic, Motion, TrafficSpec};
use driveby::physics::vehicle::VehicleSpec;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Nominal speed (m/s).
const SPEED: f64 = 2.0;
/// Simulation output rate (Hz), resampled to each record's rate.
const FS_SIM: f64 = 1000.0;
/// Noise (dB).
const SNR_DB: f64 = 40.0;
/// Seed of every random draw.
const SEED: u64 = 15;

fn main() -> driveby::Result<()> {
    let mut args = std::env::args().skip(1);
    let dir = PathBuf::from(args.next().unwrap_or_else(|| "out/compare-example".into()));
    // Relative speed variation (default ±5 %).
    let amplitude: f64 = args.next().map_or(Ok(0.05), |a| a.parse()).unwrap_or(0.05);
    for d in ["measured", "clean"] {
        std::fs::create_dir_all(dir.join(d)).map_err(|e| driveby::Error::io(dir.join(d), e))?;
    }
    let vehicle = VehicleSpec::default().build("")?;
    let healthy = BeamSpec::preset(Preset::Span15)?;
    let mut damaged = healthy.clone();
    damaged.damage = Some(Damage {
        position: 7.5,
        severity: 0.10,
    });
    let bridges = [BridgeModel::new(&healthy), BridgeModel::new(&damaged)];
    let length = healthy.span + vehicle.wheelbase();
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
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
            let spec = TrafficSpec {
                motions: vec![motion],
                dt: DEFAULT_DT,
                fs: FS_SIM,
                road: RoadSpec::default(),
                contact: Default::default(),
            };
            let sim = simulate_traffic(bridge, std::slice::from_ref(&vehicle), &spec)?;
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
                &measured(&signals, FS_SIM, x, &real),
                &names,
                Units::G,
            )?;
            write_csv(
                &dir.join("clean").join(&file),
                &measured(&signals, FS_SIM, x, &clean),
                &names,
                Units::MetresPerSecond2,
            )?;
        }
    }
    eprintln!(
        "compare_records: 10 baseline + 5 current records in {} (measured/ and clean/); wheelbase {} m",
        dir.display(),
        vehicle.wheelbase()
    );
    Ok(())
}
