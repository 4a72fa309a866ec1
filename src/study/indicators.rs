//! What a study keeps from one difference map ΔW (`[scale][sample]`, f32,
//! dimensionless): the overall peak of |ΔW|, the peak within the band around
//! the vehicle's own frequencies, and the damage-location estimate.
//!
//! # Location estimate (`location_m`)
//!
//! The raw |ΔW| peak at the vehicle frequency lags the damaged element: the
//! vehicle is a lightly damped 2 Hz oscillator, and the change it picks up
//! when its axle crosses the damaged element rings on for about its own
//! impulse-response rise time (≈ 0.625 s for the paper's half-car, i.e.
//! 1.25 m at 2 m/s and ≈ 3.2 m at 5 m/s). The *start* of that response is
//! not delayed. driveby therefore takes the row of the band peak (the scale
//! within the band whose |ΔW| is largest, ≈ the vehicle's bounce frequency),
//! forms the upper envelope `e(t)` of its |ΔW| (linear through the local
//! maxima, which removes the ripple of the real Morlet coefficients at twice
//! the row frequency), walks back from the band peak to the first sample
//! where `e` falls below half the peak,
//! interpolates the half-maximum crossing time `t_½` linearly, and reports
//! the channel's axle position at that time: `location_m = c·t_½ − offset`
//! (offset 0 for axle 1 and the midspan channel, the wheelbase for axle 2).
//! MODEL.md §10 records that this half-maximum onset falls inside the
//! damaged element; `tests/studies.rs` checks it within 0.5 m of the element
//! centre on the 15 m span at 2 and 5 m/s.

use std::ops::Range;

use serde::{Deserialize, Serialize};

use crate::cwt::kernel::scale_to_frequency;
use crate::cwt::maps::{self, MapPeak, MapReductions};

/// Indicators of one ΔW map. Times in s from bridge entry, positions in m
/// from the left support, frequencies in Hz, |ΔW| dimensionless.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Indicators {
    /// max |ΔW| over the whole map.
    pub peak_abs_diff: f64,
    /// Time of the overall peak (s).
    pub peak_time_s: f64,
    /// Pseudo-frequency of the overall peak's scale (Hz).
    pub peak_freq_hz: f64,
    /// Front-axle position at the overall peak (m).
    pub peak_position_m: f64,
    /// max |ΔW| within the band.
    pub band_peak_abs_diff: f64,
    /// Time of the band peak (s).
    pub band_peak_time_s: f64,
    /// Pseudo-frequency of the band peak (Hz).
    pub band_peak_freq_hz: f64,
    /// Front-axle position at the band peak (m).
    pub band_peak_position_m: f64,
    /// Half-maximum onset time of the band envelope (s).
    pub onset_time_s: f64,
    /// Damage-location estimate: the channel's axle position at the onset (m).
    pub location_m: f64,
}

/// Geometry needed to turn samples into times and positions.
#[derive(Debug, Clone)]
pub struct MapGeometry<'a> {
    /// Scales (samples), one per row.
    pub scales: &'a [f64],
    /// Samples per row.
    pub n: usize,
    /// Sampling rate (Hz).
    pub fs: f64,
    /// Vehicle speed (m/s).
    pub speed: f64,
    /// Distance of the channel's axle behind the front axle (m).
    pub axle_offset: f64,
    /// Rows of the band.
    pub band: Range<usize>,
}

/// Computes the [`Indicators`] of one map `[scales × n]`: its peaks by the
/// rules of [`crate::cwt::maps`] (the one peak search), then
/// [`from_reductions`].
pub fn compute(map: &[f32], g: &MapGeometry) -> Indicators {
    let (n, ns) = (g.n, g.scales.len());
    let peak = maps::peak_abs(map, ns, n, 0..ns).unwrap_or(MapPeak::ZERO);
    let band_peak = maps::peak_abs(map, ns, n, g.band.clone()).unwrap_or(MapPeak {
        scale_index: g.band.start,
        ..MapPeak::ZERO
    });
    let row = band_peak.scale_index;
    from_reductions(
        &MapReductions { peak, band_peak },
        &map[row * n..(row + 1) * n],
        g,
    )
}

/// The [`Indicators`] of a map from its peaks and the row of its band peak
/// (`n` values of ΔW): times and positions from the samples, the location
/// from the half-maximum onset of that row's envelope.
pub fn from_reductions(r: &MapReductions, band_row: &[f32], g: &MapGeometry) -> Indicators {
    let env = upper_envelope(band_row);
    let onset = half_max_onset(&env, r.band_peak.sample);
    let t_onset = onset / g.fs;
    let time = |k: usize| k as f64 / g.fs;
    Indicators {
        peak_abs_diff: r.peak.value as f64,
        peak_time_s: time(r.peak.sample),
        peak_freq_hz: scale_to_frequency(g.scales[r.peak.scale_index], g.fs),
        peak_position_m: g.speed * time(r.peak.sample),
        band_peak_abs_diff: r.band_peak.value as f64,
        band_peak_time_s: time(r.band_peak.sample),
        band_peak_freq_hz: scale_to_frequency(g.scales[r.band_peak.scale_index], g.fs),
        band_peak_position_m: g.speed * time(r.band_peak.sample),
        onset_time_s: t_onset,
        location_m: g.speed * t_onset - g.axle_offset,
    }
}

/// Upper envelope of |x|: the linear interpolation through its local maxima
/// (and the end points). The real Morlet coefficients oscillate at twice the
/// row's frequency; the envelope removes those ripples.
pub fn upper_envelope(x: &[f32]) -> Vec<f32> {
    let a: Vec<f32> = x.iter().map(|v| v.abs()).collect();
    let n = a.len();
    if n < 3 {
        return a;
    }
    let mut knots = vec![0usize];
    for i in 1..n - 1 {
        if a[i] >= a[i - 1] && a[i] >= a[i + 1] && a[i] > 0.0 {
            knots.push(i);
        }
    }
    knots.push(n - 1);
    let mut out = vec![0.0f32; n];
    for w in knots.windows(2) {
        let (i, j) = (w[0], w[1]);
        for (k, o) in out.iter_mut().enumerate().take(j + 1).skip(i) {
            let f = if j > i {
                (k - i) as f32 / (j - i) as f32
            } else {
                0.0
            };
            *o = a[i] + (a[j] - a[i]) * f;
        }
    }
    out
}

/// The (fractional) sample at which `env` last rises through half of
/// `env[peak]` before `peak`, linearly interpolated; 0 when it never falls
/// below half before the peak.
pub fn half_max_onset(env: &[f32], peak: usize) -> f64 {
    if env.is_empty() {
        return 0.0;
    }
    let half = env[peak] / 2.0;
    let mut k = peak;
    while k > 0 && env[k - 1] >= half {
        k -= 1;
    }
    if k == 0 {
        return 0.0;
    }
    // env[k-1] < half <= env[k]
    let (a, b) = (env[k - 1] as f64, env[k] as f64);
    let frac = if b > a {
        (half as f64 - a) / (b - a)
    } else {
        1.0
    };
    (k - 1) as f64 + frac
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn onset_interpolates() {
        let env = [0.0, 0.1, 0.4, 0.8, 1.0, 0.7];
        let k = half_max_onset(&env, 4);
        assert!((k - 2.25).abs() < 1e-6, "{k}");
        assert_eq!(half_max_onset(&[1.0, 0.9, 0.8], 0), 0.0);
    }

    #[test]
    fn peaks_and_band() {
        let scales = [10.0, 20.0, 40.0];
        let n = 4;
        let mut map = vec![0.0f32; 12];
        map[1] = -3.0; // row 0, sample 1
        map[2 * n + 3] = 2.0; // row 2, sample 3
        let g = MapGeometry {
            scales: &scales,
            n,
            fs: 100.0,
            speed: 2.0,
            axle_offset: 0.0,
            band: 1..3,
        };
        let ind = compute(&map, &g);
        assert_eq!(ind.peak_abs_diff, 3.0);
        assert_eq!(ind.peak_time_s, 0.01);
        assert_eq!(ind.band_peak_abs_diff, 2.0);
        assert!((ind.band_peak_position_m - 0.06).abs() < 1e-12);
        assert!((ind.band_peak_freq_hz - 0.8125 * 100.0 / 40.0).abs() < 1e-12);
    }
}
