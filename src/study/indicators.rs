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

use crate::cwt::maps::{self, MapPeak, MapReductions};
use crate::cwt::KernelSpec;
use crate::error::{Error, Result};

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

/// Every indicator a study can report, map and test: one table of names
/// (the `summary.csv` column and the study-file spelling), units and where
/// the value comes from. Map indicators come from one ΔW map
/// ([`Indicators`]); the two errors need the damaged element; the last three
/// are Monte-Carlo statistics of a scenario.
#[derive(Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(into = "&'static str")]
pub enum Indicator {
    /// max |ΔW| over the map (–).
    PeakAbsDiff,
    /// Time of that peak (s).
    PeakTime,
    /// Pseudo-frequency of that peak (Hz).
    PeakFreq,
    /// Front-axle position at that peak (m).
    PeakPosition,
    /// max |ΔW| within the band (–).
    BandPeakAbsDiff,
    /// Time of the band peak (s).
    BandPeakTime,
    /// Pseudo-frequency of the band peak (Hz).
    BandPeakFreq,
    /// Front-axle position at the band peak (m).
    BandPeakPosition,
    /// Half-maximum onset of the band envelope (s).
    OnsetTime,
    /// Damage-location estimate (m).
    Location,
    /// Location estimate minus the damaged element's centre (m).
    LocationError,
    /// Overall peak position minus the damaged element's centre (m).
    PeakPositionError,
    /// Monte-Carlo probability of detection at the stated false-alarm rate (–).
    Pd,
    /// Monte-Carlo ROC area (–).
    Auc,
    /// Monte-Carlo mean of the tested indicator on damaged runs (–).
    H1Mean,
}

impl Indicator {
    /// Every indicator, map indicators first.
    pub const ALL: [Indicator; 15] = [
        Indicator::PeakAbsDiff,
        Indicator::PeakTime,
        Indicator::PeakFreq,
        Indicator::PeakPosition,
        Indicator::BandPeakAbsDiff,
        Indicator::BandPeakTime,
        Indicator::BandPeakFreq,
        Indicator::BandPeakPosition,
        Indicator::OnsetTime,
        Indicator::Location,
        Indicator::LocationError,
        Indicator::PeakPositionError,
        Indicator::Pd,
        Indicator::Auc,
        Indicator::H1Mean,
    ];

    /// The map indicators (the first ten), in `summary.csv` column order.
    pub const MAP: &'static [Indicator] = Indicator::ALL.split_at(10).0;

    /// Column name in `summary.csv`, spelling in study files.
    pub fn column(self) -> &'static str {
        match self {
            Indicator::PeakAbsDiff => "peak_abs_diff",
            Indicator::PeakTime => "peak_time_s",
            Indicator::PeakFreq => "peak_freq_hz",
            Indicator::PeakPosition => "peak_position_m",
            Indicator::BandPeakAbsDiff => "band_peak_abs_diff",
            Indicator::BandPeakTime => "band_peak_time_s",
            Indicator::BandPeakFreq => "band_peak_freq_hz",
            Indicator::BandPeakPosition => "band_peak_position_m",
            Indicator::OnsetTime => "onset_time_s",
            Indicator::Location => "location_m",
            Indicator::LocationError => "location_error_m",
            Indicator::PeakPositionError => "peak_position_error_m",
            Indicator::Pd => "pd",
            Indicator::Auc => "auc",
            Indicator::H1Mean => "h1_mean",
        }
    }

    /// Unit of the value (`-` when dimensionless).
    pub fn unit(self) -> &'static str {
        match self {
            Indicator::PeakTime | Indicator::BandPeakTime | Indicator::OnsetTime => "s",
            Indicator::PeakFreq | Indicator::BandPeakFreq => "Hz",
            Indicator::PeakPosition
            | Indicator::BandPeakPosition
            | Indicator::Location
            | Indicator::LocationError
            | Indicator::PeakPositionError => "m",
            _ => "-",
        }
    }

    /// Whether a heatmap shows its magnitude (the signed errors).
    pub fn mapped_as_magnitude(self) -> bool {
        matches!(
            self,
            Indicator::LocationError | Indicator::PeakPositionError
        )
    }

    /// Whether a Monte-Carlo block may test it (a |ΔW| magnitude).
    pub fn testable(self) -> bool {
        matches!(self, Indicator::PeakAbsDiff | Indicator::BandPeakAbsDiff)
    }

    /// Parses a column name; `key` names the field in errors.
    pub fn parse(s: &str, key: &str) -> Result<Self> {
        Indicator::ALL
            .into_iter()
            .find(|i| i.column() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = Indicator::ALL.iter().map(|i| i.column()).collect();
                Error::invalid(key, s, format!("must be one of {names:?}"))
            })
    }

    /// Its value in one map's indicators, for the map indicators.
    pub fn of_map(self, i: &Indicators) -> Option<f64> {
        Some(match self {
            Indicator::PeakAbsDiff => i.peak_abs_diff,
            Indicator::PeakTime => i.peak_time_s,
            Indicator::PeakFreq => i.peak_freq_hz,
            Indicator::PeakPosition => i.peak_position_m,
            Indicator::BandPeakAbsDiff => i.band_peak_abs_diff,
            Indicator::BandPeakTime => i.band_peak_time_s,
            Indicator::BandPeakFreq => i.band_peak_freq_hz,
            Indicator::BandPeakPosition => i.band_peak_position_m,
            Indicator::OnsetTime => i.onset_time_s,
            Indicator::Location => i.location_m,
            _ => return None,
        })
    }
}

impl From<Indicator> for &'static str {
    fn from(i: Indicator) -> Self {
        i.column()
    }
}

/// Debug prints the quoted column name, as the study file spells it (and as
/// scenario hashes have always seen it).
impl std::fmt::Debug for Indicator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:?}", self.column())
    }
}

impl std::fmt::Display for Indicator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.column())
    }
}

/// Geometry needed to turn samples into times and positions.
#[derive(Debug, Clone)]
pub struct MapGeometry<'a> {
    /// The wavelet and precision (for the rows' frequencies).
    pub kernel: KernelSpec,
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
        peak_freq_hz: g
            .kernel
            .scale_to_frequency(g.scales[r.peak.scale_index], g.fs),
        peak_position_m: g.speed * time(r.peak.sample),
        band_peak_abs_diff: r.band_peak.value as f64,
        band_peak_time_s: time(r.band_peak.sample),
        band_peak_freq_hz: g
            .kernel
            .scale_to_frequency(g.scales[r.band_peak.scale_index], g.fs),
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
    fn indicator_table_round_trips_and_is_unique() {
        let mut seen = std::collections::BTreeSet::new();
        for i in Indicator::ALL {
            assert_eq!(Indicator::parse(i.column(), "k").unwrap(), i);
            assert!(seen.insert(i.column()), "duplicate column {}", i.column());
            assert!(!i.unit().is_empty());
        }
        assert_eq!(Indicator::MAP.len(), 10);
        assert!(Indicator::MAP.iter().all(|i| i.of_map(&Indicators {
            peak_abs_diff: 1.0,
            peak_time_s: 1.0,
            peak_freq_hz: 1.0,
            peak_position_m: 1.0,
            band_peak_abs_diff: 1.0,
            band_peak_time_s: 1.0,
            band_peak_freq_hz: 1.0,
            band_peak_position_m: 1.0,
            onset_time_s: 1.0,
            location_m: 1.0,
        }) == Some(1.0)));
        let e = Indicator::parse("nope", "output.heatmap.indicator").unwrap_err();
        assert!(e.to_string().contains("output.heatmap.indicator"));
        assert!(Indicator::PeakAbsDiff.testable() && !Indicator::Auc.testable());
    }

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
            kernel: KernelSpec::default(),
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
