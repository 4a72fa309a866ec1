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
//! when the rear axle leaves the bridge (where the engine's crossing ends).

use std::io::Write;
use std::path::Path;

use super::record::{Units, G0};
use crate::dsp::sinc::Resampler;
use crate::error::Result;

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

/// A measured record of `signals` (each sampled at `fs_sim` Hz from the
/// entry, t = 0); `x_front(t)` is the front axle's position (m) at time t
/// (s from the entry, also before it).
pub fn measured(
    signals: &[&[f64]],
    fs_sim: f64,
    x_front: impl Fn(f64) -> f64,
    s: &Synth,
) -> SynthRecord {
    let n_sim = signals[0].len();
    let t_end = (n_sim - 1) as f64 / fs_sim;
    // The simulated signal with zeros before the entry, on its own times.
    let pad = ((s.lead_s + 1.0) * fs_sim).ceil() as usize;
    let t_sim: Vec<f64> = (0..pad + n_sim)
        .map(|k| (k as f64 - pad as f64) / fs_sim)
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
                crate::study::simulate::add_noise(&mut m, snr, s.noise_seed + ch as u64);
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
