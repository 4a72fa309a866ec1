//! Aligning records: offset removal, resampling *in time* to a common rate,
//! cutting to the bridge window, and carrying a map's time axis onto a
//! common position grid.
//!
//! Vehicle and bridge frequencies are temporal, so every record is
//! resampled and transformed in time; only the finished map is moved to
//! position, row by row, through the record's own front-axle position
//! `x(t)` (from its position or speed channel, or entry/exit times at a
//! constant speed).
//!
//! Interpolators (see [`crate::dsp`]):
//! * samples → common rate, and map rows → position grid: the
//!   Kaiser-windowed sinc of [`crate::dsp::sinc`] (error < 2·10⁻⁴ of the
//!   amplitude for content below 0.75 of its cutoff, which is 0.9 × the
//!   lower Nyquist frequency);
//! * `x(t)` and its inverse `t(x)`: piecewise-linear
//!   ([`crate::dsp::interp`], error ≤ h²/8·max|x''|).

use super::record::{Record, G0};
use crate::dsp::interp;
use crate::dsp::sinc::Resampler;
use crate::error::{Error, Result};

/// What is removed from each channel before filtering.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Offset {
    /// The record's mean (DC), whatever its cause (gravity, sensor bias).
    Mean,
    /// Exactly 1 g (9.80665 m/s²), for accelerometers that sense gravity.
    Gravity,
}

impl Offset {
    /// Parses `mean` or `1g`; `key` names the option.
    pub fn parse(s: &str, key: &str) -> Result<Self> {
        match s {
            "mean" => Ok(Offset::Mean),
            "1g" => Ok(Offset::Gravity),
            o => Err(Error::invalid(key, o, "must be mean or 1g")),
        }
    }

    /// Its spelling.
    pub fn name(self) -> &'static str {
        match self {
            Offset::Mean => "mean",
            Offset::Gravity => "1g",
        }
    }
}

/// The stretch of road a record is cut to, as front-axle positions (m from
/// the left support): from `−before_m` to `length_m + after_m`, where
/// `length_m` = span + vehicle length (the last axle leaves the bridge).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Window {
    /// Margin before the entry (m).
    pub before_m: f64,
    /// Span plus the front-to-rear axle distance (m).
    pub length_m: f64,
    /// Margin after the last axle leaves (m).
    pub after_m: f64,
}

/// A record cut to the window and resampled to the common rate.
#[derive(Debug, Clone, PartialEq)]
pub struct Aligned {
    /// Common rate (Hz).
    pub fs: f64,
    /// Front-axle position at each common sample (m), strictly increasing.
    pub x_front: Vec<f64>,
    /// Per channel: the signal at the common rate, offset removed (m/s²).
    pub signals: Vec<Vec<f64>>,
    /// Record-clock time of the first common sample (s).
    pub t0: f64,
    /// Record-clock time of the front axle's entry (s).
    pub entry_s: f64,
    /// Mean speed over `[0, length_m]` (m/s).
    pub mean_speed: f64,
    /// Slowest and fastest speed between samples over the window (m/s).
    pub speed_range: (f64, f64),
}

impl Aligned {
    /// Common-sample times relative to the first (s).
    pub fn times(&self) -> Vec<f64> {
        (0..self.x_front.len())
            .map(|k| k as f64 / self.fs)
            .collect()
    }
}

/// Cuts `rec` to `w` and resamples it to `fs` (Hz): offsets removed, then
/// the windowed-sinc low-pass/interpolation of [`Resampler::between`].
/// Refuses a record that does not cover the window or stands still in it.
pub fn align(rec: &Record, fs: f64, w: &Window, offset: Offset) -> Result<Aligned> {
    let name = &rec.name;
    let (xa, xb) = (-w.before_m, w.length_m + w.after_m);
    let m = rec.x_front.len();
    let (x0, x1) = (rec.x_front[0], rec.x_front[m - 1]);
    // A record sampled up to the moment the window ends may stop short of
    // it by less than a sample: two of its first and last position steps
    // are tolerated (the window end is then where the record ends).
    let tol_a = 2.0 * (rec.x_front[1] - x0);
    let tol_b = 2.0 * (x1 - rec.x_front[m - 2]);
    if x0 > xa + tol_a || x1 < xb - tol_b {
        return Err(Error::Input(format!(
            "{name}: does not cover the bridge: its front axle goes from {x0:.3} m to {x1:.3} m, \
             the window needs {xa} m to {xb} m (span + vehicle length, margins included)"
        )));
    }
    // The samples that bracket the window: [i0, i1].
    let i0 = rec.x_front.partition_point(|&x| x <= xa).saturating_sub(1);
    let i1 = rec
        .x_front
        .partition_point(|&x| x < xb)
        .min(rec.t.len() - 1);
    // Two samples at least bracket the window (the checks above give that
    // for finite positions; kept so that no input can index past them).
    if i1 <= i0 {
        return Err(Error::Input(format!(
            "{name}: does not cover the bridge: no two samples bracket the window {xa} m to {xb} m"
        )));
    }
    let (t_w, x_w) = (&rec.t[i0..=i1], &rec.x_front[i0..=i1]);
    if let Err(k) = interp::check_increasing(x_w) {
        return Err(Error::Input(format!(
            "{name}: row {}: the vehicle stands still on the bridge window (position {} m twice): \
             a record must move forwards over the bridge",
            i0 + k + 1,
            x_w[k]
        )));
    }
    let ta = interp::linear(x_w, t_w, xa.max(x0));
    let tb = interp::linear(x_w, t_w, xb.min(x1));
    let n = ((tb - ta) * fs).ceil() as usize + 1;
    let at: Vec<f64> = (0..n).map(|k| ta + k as f64 / fs).collect();
    // The last common sample may lie up to 1/fs past the record's end:
    // continue x(t) there at the last step's speed, so that it keeps rising.
    let (te, xe) = (t_w[t_w.len() - 1], x_w[x_w.len() - 1]);
    let v_end = (xe - x_w[x_w.len() - 2]) / (te - t_w[t_w.len() - 2]);
    let x_front: Vec<f64> = at
        .iter()
        .map(|&t| {
            if t > te {
                xe + v_end * (t - te)
            } else {
                interp::linear(t_w, x_w, t)
            }
        })
        .collect();
    let plan = Resampler::between(rec.fs, fs).plan(&rec.t, &at);
    let signals = rec
        .channels
        .iter()
        .map(|c| {
            let off = match offset {
                Offset::Mean => c.iter().sum::<f64>() / c.len() as f64,
                Offset::Gravity => G0,
            };
            let shifted: Vec<f64> = c.iter().map(|v| v - off).collect();
            plan.apply(&shifted)
        })
        .collect();
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for k in 0..t_w.len() - 1 {
        let v = (x_w[k + 1] - x_w[k]) / (t_w[k + 1] - t_w[k]);
        lo = lo.min(v);
        hi = hi.max(v);
    }
    let entry_s = interp::linear(x_w, t_w, 0.0);
    let exit_s = interp::linear(x_w, t_w, w.length_m.min(x1));
    Ok(Aligned {
        fs,
        x_front,
        signals,
        t0: ta,
        entry_s,
        mean_speed: (w.length_m.min(x1) - 0.0f64.max(x0)) / (exit_s - entry_s),
        speed_range: (lo, hi),
    })
}

/// Carries a map (`[rows × a.x_front.len()]`, on the common times of `a`)
/// onto the front-axle positions `grid` (m, inside the window): each grid
/// point's time from the inverse of `x(t)` (linear), each row's value there
/// by the windowed sinc at the common rate. Returns `[rows × grid.len()]`.
pub fn map_to_grid(map: &[f32], rows: usize, a: &Aligned, grid: &[f64]) -> Vec<f32> {
    let n = a.x_front.len();
    debug_assert_eq!(map.len(), rows * n);
    let times = a.times();
    let at = interp::linear_many(&a.x_front, &times, grid);
    let plan = Resampler::between(a.fs, a.fs).plan(&times, &at);
    let ng = grid.len();
    let mut out = vec![0.0f32; rows * ng];
    for (r, o) in out.chunks_exact_mut(ng).enumerate() {
        plan.apply_f32(&map[r * n..(r + 1) * n], o);
    }
    out
}
