//! Position-locked axle channels of a measured record (`locked1`,
//! `locked2`, with `--vehicle`; [`crate::physics::locked`]): each axle's
//! signal as the vehicle would have measured it at the mean speed of the
//! comparison, re-synthesised from the surface curvature under its wheel
//! on the common position grid. A record's speed that varies within the
//! crossing, or from crossing to crossing, then leaves the road at the same
//! place in every record, and a baseline's road cancels from ΔW.
//!
//! The curvature needs the record's speed and acceleration at each sample:
//! central differences of its front-axle position x(t) at the common rate
//! (one-sided at the ends). The record is taken from its first sample, the
//! whole lead-in before the bridge, at most [`MAX_LEAD_M`] of it, so the
//! reconstruction's start effect falls before the bridge
//! ([`crate::physics::locked`] § Approach); the channel is cut to the
//! comparison's grid afterwards and transformed there.

use super::align::{Aligned, Window};
use crate::dsp::interp;
use crate::dsp::sinc::Resampler;
use crate::error::{Error, Result};
use crate::physics::contact_point::contact_point_motion;
use crate::physics::locked::{curvature, frame_to_grid, locked_axles};
use crate::physics::vehicle::Vehicle;

/// Longest stretch of a record before the window that the locked channels
/// take as their approach (m): a few of a vehicle body's decay times at
/// highway speed, and a bound on the FFT's length.
pub const MAX_LEAD_M: f64 = 200.0;

/// The window the locked channels align a record to: all of it before and
/// after `w`'s stretch of road, at most [`MAX_LEAD_M`] each way, with its
/// start on a point of the grid of spacing `dx` (m) (so the periodic frame
/// in time and on the grid mirror at the same place: a sub-sample offset
/// there would ring through the vehicle's body modes into the bridge).
/// `x` is the record's front-axle positions (m).
pub fn whole_window(x: &[f64], w: &Window, dx: f64) -> Window {
    let grid = |d: f64| (d.min(MAX_LEAD_M) / dx).floor().max(0.0) * dx;
    let before = grid(-x[0]);
    let after = grid(x[x.len() - 1] - w.length_m);
    Window {
        before_m: before,
        length_m: w.length_m,
        after_m: after,
    }
}

/// The speed (m/s) and acceleration (m/s²) at each sample of positions `x`
/// (m) sampled at `fs` Hz: central differences, one-sided at the ends.
pub fn speed_and_accel(x: &[f64], fs: f64) -> (Vec<f64>, Vec<f64>) {
    let diff = |y: &[f64]| -> Vec<f64> {
        let n = y.len();
        (0..n)
            .map(|k| {
                let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
                (y[b] - y[a]) * fs / (b - a) as f64
            })
            .collect()
    };
    let v = diff(x);
    let a = diff(&v);
    (v, a)
}

/// The locked channels (m/s², one per axle) of the record `a` (aligned from
/// its lead-in on, one channel per axle, front first) on the grid
/// x_j = j·`dx`, j = 0 … n−1 (m), at the nominal speed dx·fs, low-passed
/// at `cutoff_hz` there.
pub fn locked_on_grid(
    v: &Vehicle,
    a: &Aligned,
    cutoff_hz: f64,
    dx: f64,
    n: usize,
) -> Result<Vec<Vec<f64>>> {
    let slices: Vec<&[f64]> = a.signals.iter().map(|x| x.as_slice()).collect();
    let (acc, vel) = contact_point_motion(v, &slices, a.fs, cutoff_hz)?;
    let (speed, accel) = speed_and_accel(&a.x_front, a.fs);
    let x0 = a.x_front[0];
    let x1 = a.x_front[a.x_front.len() - 1];
    // The first grid point at or after the record's start (which
    // [`whole_window`] put on one).
    let j0 = (x0 / dx - 1e-6).ceil().min(0.0) as i64;
    let j1 = ((x1 / dx).floor() as i64).max(n as i64 - 1);
    let grid: Vec<f64> = (j0..=j1).map(|j| j as f64 * dx).collect();
    let times = a.times();
    let at = interp::linear_many(&a.x_front, &times, &grid);
    let plan = Resampler::between(a.fs, a.fs).plan(&times, &at);
    let frames: Vec<Vec<f64>> = acc
        .iter()
        .zip(&vel)
        .map(|(z, u)| frame_to_grid(&curvature(z, u, &speed, &accel), |h| plan.apply(h)))
        .collect();
    if frames.iter().flatten().any(|x| !x.is_finite()) {
        return Err(Error::Input(
            "the locked channels: the record's curvature is not finite on the grid".into(),
        ));
    }
    let c = dx * a.fs;
    let out = locked_axles(v, &frames, dx, c, cutoff_hz / c)?;
    let start = (-j0) as usize;
    Ok(out
        .into_iter()
        .map(|s| s[start..start + n].to_vec())
        .collect())
}
