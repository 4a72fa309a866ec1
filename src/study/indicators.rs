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
//! centre on the 15 m span at 2 and 5 m/s. It is kept as `onset_location_m`.
//!
//! # Location with an interval (`location_m`, `location_lo_m`, `location_hi_m`)
//! On a contact-point channel (`contact1`, `contact2`, `residual`) the
//! vehicle's own dynamics have been inverted
//! ([`crate::physics::contact_point`]), so the response to the damaged
//! element is no longer delayed by the vehicle's ringing: the quasi-static
//! deflection difference under the wheel peaks, with a cusp, where the
//! wheel is over the damage. `location_m` is the channel's axle position at
//! the maximum of the band-peak row's envelope (parabolic refinement over
//! three samples), and the interval is where that envelope stays above half
//! its peak (the half-maximum crossings on both sides, interpolated
//! linearly): the wavelet's resolution at the band's scale, widened by
//! noise. All three are clamped to the bridge, [0, L]. On a raw axle
//! channel the same rule is computed but lags (use `onset_location_m`).
//! When a study has both `contact1` and `contact2`, both channels report
//! the two-wheel location of [`joint_location`] instead, which rejects the
//! bridge's time-locked vibration.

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
    /// Rms over the record of ΔW along the band-peak row (–): integrates a
    /// change spread over the whole crossing, where the peak picks the
    /// largest excursion of the noise.
    pub band_rms_diff: f64,
    /// Half-maximum onset time of the band envelope (s).
    pub onset_time_s: f64,
    /// Half-maximum-onset location estimate (the paper-style method) (m).
    pub onset_location_m: f64,
    /// Damage-location estimate: the axle position at the envelope peak, in [0, L] (m).
    pub location_m: f64,
    /// Low end of the location's half-maximum interval, in [0, L] (m).
    pub location_lo_m: f64,
    /// High end of the location's half-maximum interval, in [0, L] (m).
    pub location_hi_m: f64,
}

impl Indicators {
    /// Replaces the location and its interval with `(lo, location, hi)`
    /// (m), e.g. the two-wheel estimate of [`joint_location`].
    pub fn set_location(&mut self, (lo, location, hi): (f64, f64, f64)) {
        self.location_lo_m = lo;
        self.location_m = location;
        self.location_hi_m = hi;
    }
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
    /// Rms of ΔW along the band-peak row (–).
    BandRmsDiff,
    /// Half-maximum onset of the band envelope (s).
    OnsetTime,
    /// Half-maximum-onset location estimate (m).
    OnsetLocation,
    /// Damage-location estimate (m).
    Location,
    /// Low end of its interval (m).
    LocationLo,
    /// High end of its interval (m).
    LocationHi,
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
    pub const ALL: [Indicator; 19] = [
        Indicator::PeakAbsDiff,
        Indicator::PeakTime,
        Indicator::PeakFreq,
        Indicator::PeakPosition,
        Indicator::BandPeakAbsDiff,
        Indicator::BandPeakTime,
        Indicator::BandPeakFreq,
        Indicator::BandPeakPosition,
        Indicator::BandRmsDiff,
        Indicator::OnsetTime,
        Indicator::OnsetLocation,
        Indicator::Location,
        Indicator::LocationLo,
        Indicator::LocationHi,
        Indicator::LocationError,
        Indicator::PeakPositionError,
        Indicator::Pd,
        Indicator::Auc,
        Indicator::H1Mean,
    ];

    /// The map indicators (the first fourteen), in `summary.csv` column order.
    pub const MAP: &'static [Indicator] = Indicator::ALL.split_at(14).0;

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
            Indicator::BandRmsDiff => "band_rms_diff",
            Indicator::OnsetTime => "onset_time_s",
            Indicator::OnsetLocation => "onset_location_m",
            Indicator::Location => "location_m",
            Indicator::LocationLo => "location_lo_m",
            Indicator::LocationHi => "location_hi_m",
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
            | Indicator::OnsetLocation
            | Indicator::Location
            | Indicator::LocationLo
            | Indicator::LocationHi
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

    /// The label of a heatmap of it: the column, between bars where the
    /// heatmap shows its magnitude, and its unit in brackets unless
    /// dimensionless (`|location_error_m| [m]`, `peak_freq_hz [Hz]`,
    /// `peak_abs_diff`).
    pub fn heatmap_label(self) -> String {
        let name = if self.mapped_as_magnitude() {
            format!("|{}|", self.column())
        } else {
            self.column().to_string()
        };
        match self.unit() {
            "-" => name,
            unit => format!("{name} [{unit}]"),
        }
    }

    /// Whether a Monte-Carlo block may test it (a |ΔW| magnitude).
    pub fn testable(self) -> bool {
        matches!(
            self,
            Indicator::PeakAbsDiff | Indicator::BandPeakAbsDiff | Indicator::BandRmsDiff
        )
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
            Indicator::BandRmsDiff => i.band_rms_diff,
            Indicator::OnsetTime => i.onset_time_s,
            Indicator::OnsetLocation => i.onset_location_m,
            Indicator::Location => i.location_m,
            Indicator::LocationLo => i.location_lo_m,
            Indicator::LocationHi => i.location_hi_m,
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
    /// Span (m): locations are clamped to [0, span].
    pub span: f64,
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
    let at = |k: f64| (g.speed * k / g.fs - g.axle_offset).clamp(0.0, g.span.max(0.0));
    let (lo, peak, hi) = half_max_interval(&env, r.band_peak.sample);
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
        band_rms_diff: if band_row.is_empty() {
            0.0
        } else {
            (band_row.iter().map(|&v| v as f64 * v as f64).sum::<f64>() / band_row.len() as f64)
                .sqrt()
        },
        onset_time_s: t_onset,
        onset_location_m: g.speed * t_onset - g.axle_offset,
        location_m: at(peak),
        location_lo_m: at(lo),
        location_hi_m: at(hi),
    }
}

/// Location from both wheels (the contact-point channels `contact1` and
/// `contact2` of one map pair): the damaged element leaves a
/// position-locked mark under each wheel, the front at `t`, the rear at
/// `t + τ` (`tau` samples: wheelbase/speed·fs), while the bridge's own
/// vibration is locked to time, not position. The joint envelope
/// `E(t) = √(e₁(t)·e₂(t + τ))` (e₂ linearly interpolated) of the rows
/// `front` and `rear` (each `(ΔW values, row index)`) keeps what both wheels
/// saw at one place.
///
/// The search leaves out the supports' cones of influence: each wheel's
/// contact acceleration has a kink where it passes a support (the bridge's
/// slope there, changed by damage anywhere and, in time, by the speed and
/// the bridge's vibration), and the rear wheel's record ends at the exit.
/// `location_m` is the front axle's position at the largest local maximum
/// of `E` at least [`Wavelet::coi_scales`] × the rows' larger scale from
/// either support (the whole span where no such maximum exists), refined by
/// a parabola; the interval is its half-maximum extent
/// ([`half_max_interval`]); all clamped to [0, L]. Returns (lo, location,
/// hi) in m, or `None` when the record is shorter than the delay.
///
/// [`Wavelet::coi_scales`]: crate::cwt::Wavelet::coi_scales
pub fn joint_location(
    front: (&[f32], usize),
    rear: (&[f32], usize),
    tau: f64,
    g: &MapGeometry,
) -> Option<(f64, f64, f64)> {
    let (e1, e2) = (upper_envelope(front.0), upper_envelope(rear.0));
    let n = e1.len().min(e2.len());
    if tau.is_nan() || tau < 0.0 || tau + 1.0 >= n as f64 {
        return None;
    }
    let m = n - tau.ceil() as usize;
    let joint: Vec<f32> = (0..m)
        .map(|t| {
            let x = t as f64 + tau;
            let i = (x.floor() as usize).min(n - 1);
            let f = x - i as f64;
            let r = if i + 1 < n {
                e2[i] as f64 * (1.0 - f) + e2[i + 1] as f64 * f
            } else {
                e2[i] as f64
            };
            (e1[t] as f64 * r).max(0.0).sqrt() as f32
        })
        .collect();
    // The supports' cones of influence, in samples (a sample is speed/fs m).
    let scale = |row: usize| g.scales.get(row).copied().unwrap_or(0.0);
    let guard = g.kernel.wavelet.coi_scales() * scale(front.1).max(scale(rear.1));
    let last = g.span * g.fs / g.speed;
    let local_max = (1..m.saturating_sub(1))
        .filter(|&k| (k as f64) >= guard && (k as f64) <= last - guard)
        .filter(|&k| joint[k] >= joint[k - 1] && joint[k] >= joint[k + 1])
        .max_by(|&a, &b| joint[a].total_cmp(&joint[b]));
    let k = local_max.unwrap_or_else(|| {
        joint
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map_or(0, |(k, _)| k)
    });
    let (lo, pk, hi) = half_max_interval(&joint, k);
    let at = |k: f64| (g.speed * k / g.fs).clamp(0.0, g.span.max(0.0));
    Some((at(lo), at(pk), at(hi)))
}

/// The half-maximum interval of `env` around sample `k` (a sample at or
/// next to its maximum): `(left crossing, refined peak, right crossing)`
/// in fractional samples; the peak by a parabola through the envelope's
/// maximum and its neighbours, the crossings linearly interpolated (the
/// record's ends where `env` stays above half).
pub fn half_max_interval(env: &[f32], k: usize) -> (f64, f64, f64) {
    let n = env.len();
    if n == 0 {
        return (0.0, 0.0, 0.0);
    }
    // Climb to the local maximum of the envelope from k.
    let mut p = k.min(n - 1);
    while p + 1 < n && env[p + 1] > env[p] {
        p += 1;
    }
    while p > 0 && env[p - 1] > env[p] {
        p -= 1;
    }
    let peak = if p > 0 && p + 1 < n {
        let (a, b, c) = (env[p - 1] as f64, env[p] as f64, env[p + 1] as f64);
        let d = a - 2.0 * b + c;
        if d < 0.0 {
            p as f64 + (0.5 * (a - c) / d).clamp(-0.5, 0.5)
        } else {
            p as f64
        }
    } else {
        p as f64
    };
    let left = half_max_onset(env, p);
    let rev: Vec<f32> = env.iter().rev().copied().collect();
    // Mirrored: 0 (the record's end) when it never falls below half.
    let right = (n - 1) as f64 - half_max_onset(&rev, n - 1 - p);
    (left, peak, right)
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

    /// A map geometry of the default wavelet: `n` samples at `fs` Hz, the
    /// vehicle at `speed` m/s, the channel's axle `axle_offset` m behind,
    /// rows `band`, span `span` m.
    fn geometry(
        scales: &[f64],
        n: usize,
        fs: f64,
        speed: f64,
        axle_offset: f64,
        band: Range<usize>,
        span: f64,
    ) -> MapGeometry<'_> {
        MapGeometry {
            kernel: KernelSpec::default(),
            scales,
            n,
            fs,
            speed,
            axle_offset,
            band,
            span,
        }
    }

    #[test]
    fn indicator_table_round_trips_and_is_unique() {
        let mut seen = std::collections::BTreeSet::new();
        for i in Indicator::ALL {
            assert_eq!(Indicator::parse(i.column(), "k").unwrap(), i);
            assert!(seen.insert(i.column()), "duplicate column {}", i.column());
            assert!(!i.unit().is_empty());
        }
    }

    /// Serialised (study echoes, JSON outputs) and Debug-printed (what the
    /// scenario hashes see) as the quoted column name, the study file's
    /// spelling: a change here would rename every JSON value and change
    /// every scenario hash, so every finished scenario would run again.
    #[test]
    fn serialised_and_debug_forms_are_the_quoted_column() {
        for i in Indicator::ALL {
            let quoted = format!("\"{}\"", i.column());
            assert_eq!(serde_json::to_string(&i).unwrap(), quoted);
            assert_eq!(format!("{i:?}"), quoted);
            assert_eq!(format!("{i}"), i.column());
        }
    }

    /// Units and heatmap labels against the columns' naming rule, written
    /// here independently of the table: a name ending in `_s` is in s, `_hz`
    /// in Hz, `_m` in m, anything else dimensionless; the signed errors
    /// (`*_error_m`) are mapped as magnitudes, nothing else is.
    #[test]
    fn units_and_heatmap_labels_follow_the_column_names() {
        for i in Indicator::ALL {
            let c = i.column();
            let unit = if c.ends_with("_s") {
                "s"
            } else if c.ends_with("_hz") {
                "Hz"
            } else if c.ends_with("_m") {
                "m"
            } else {
                "-"
            };
            assert_eq!(i.unit(), unit, "{c}");
            assert_eq!(i.mapped_as_magnitude(), c.ends_with("_error_m"), "{c}");
        }
        assert_eq!(
            Indicator::LocationError.heatmap_label(),
            "|location_error_m| [m]"
        );
        assert_eq!(Indicator::PeakFreq.heatmap_label(), "peak_freq_hz [Hz]");
        assert_eq!(Indicator::OnsetTime.heatmap_label(), "onset_time_s [s]");
        assert_eq!(Indicator::PeakAbsDiff.heatmap_label(), "peak_abs_diff");
        assert_eq!(Indicator::MAP.len(), 14);
        assert!(Indicator::MAP.iter().all(|i| i.of_map(&Indicators {
            peak_abs_diff: 1.0,
            peak_time_s: 1.0,
            peak_freq_hz: 1.0,
            peak_position_m: 1.0,
            band_peak_abs_diff: 1.0,
            band_peak_time_s: 1.0,
            band_peak_freq_hz: 1.0,
            band_peak_position_m: 1.0,
            band_rms_diff: 1.0,
            onset_time_s: 1.0,
            onset_location_m: 1.0,
            location_m: 1.0,
            location_lo_m: 1.0,
            location_hi_m: 1.0,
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
        // The last rise through half before the peak: a dip to exactly
        // half is not below it (the rise is 0 -> 0.6, at 0.5/0.6); a dip
        // below is (0.4 -> 0.8, at 2 + 0.1/0.4).
        let k = half_max_onset(&[0.0, 0.6, 0.5, 0.8, 1.0], 4);
        assert!((k - 0.5 / 0.6).abs() < 1e-6, "{k}");
        let k = half_max_onset(&[0.0, 0.6, 0.4, 0.8, 1.0], 4);
        assert!((k - 2.25).abs() < 1e-6, "{k}");
        // Never below half before the peak: the record's start.
        assert_eq!(half_max_onset(&[0.7, 0.6, 1.0], 2), 0.0);
        assert_eq!(half_max_onset(&[], 0), 0.0);
    }

    /// A triangle envelope peaking between samples 5 and 6: the parabola
    /// puts the peak at 5.5 and the half-maximum crossings at 3.5 and 7.5.
    #[test]
    fn half_max_interval_brackets_the_peak() {
        let env = [0.0f32, 0.0, 0.0, 0.25, 0.75, 1.0, 1.0, 0.75, 0.25, 0.0, 0.0];
        let (lo, pk, hi) = half_max_interval(&env, 5);
        assert!((pk - 5.5).abs() < 1e-9, "{pk}");
        assert!(
            (lo - 3.5).abs() < 1e-6 && (hi - 7.5).abs() < 1e-6,
            "{lo} {hi}"
        );
        // Clamped to the bridge.
        let scales = [10.0];
        let g = geometry(&scales, env.len(), 1.0, 3.0, 0.0, 0..1, 20.0);
        let ind = compute(&env, &g);
        assert!((ind.location_m - 16.5).abs() < 1e-6, "{ind:?}");
        assert_eq!(ind.location_hi_m, 20.0, "22.5 m clamped to L");
        // The map's envelope runs linearly from sample 0 to the maximum at 5
        // (0.2 per sample): half at 2.5 samples = 7.5 m.
        assert!((ind.location_lo_m - 7.5).abs() < 1e-5, "{ind:?}");
    }

    #[test]
    fn peaks_and_band() {
        let scales = [10.0, 20.0, 40.0];
        let n = 4;
        let mut map = vec![0.0f32; 12];
        map[1] = -3.0; // row 0, sample 1
        map[2 * n + 3] = 2.0; // row 2, sample 3
        let g = geometry(&scales, n, 100.0, 2.0, 0.0, 1..3, 15.0);
        let ind = compute(&map, &g);
        assert_eq!(ind.peak_abs_diff, 3.0);
        assert_eq!(ind.peak_time_s, 0.01);
        assert_eq!(ind.band_peak_abs_diff, 2.0);
        assert!((ind.band_peak_position_m - 0.06).abs() < 1e-12);
        assert!((ind.band_peak_freq_hz - 0.8125 * 100.0 / 40.0).abs() < 1e-12);
    }

    /// Every map indicator against hand values, on a geometry where no
    /// factor is 1 or 0 (fs 50 Hz, 3 m/s, the channel's axle 1.5 m behind
    /// the front one): row 0 holds the global peak (−3 at sample 30), row 1
    /// (the band's) a single spike of 2 at sample 100 of 201, whose upper
    /// envelope is the two lines from the record's ends, half at samples 50
    /// and 150. Times are k/fs; peak positions the front axle's, speed·t;
    /// locations the channel axle's, speed·k/fs − 1.5 m.
    #[test]
    fn every_map_indicator_against_hand_values() {
        let scales = [10.0, 20.0, 40.0];
        let n = 201;
        let mut map = vec![0.0f32; 3 * n];
        map[30] = -3.0;
        map[n + 100] = 2.0;
        let g = geometry(&scales, n, 50.0, 3.0, 1.5, 1..3, 10.0);
        let i = compute(&map, &g);
        let want = [
            (i.peak_abs_diff, 3.0),
            (i.peak_time_s, 0.6),
            (i.peak_freq_hz, 0.8125 * 50.0 / 10.0),
            (i.peak_position_m, 1.8),
            (i.band_peak_abs_diff, 2.0),
            (i.band_peak_time_s, 2.0),
            (i.band_peak_freq_hz, 0.8125 * 50.0 / 20.0),
            (i.band_peak_position_m, 6.0),
            (i.band_rms_diff, 2.0 / 201f64.sqrt()),
            (i.onset_time_s, 1.0),
            (i.onset_location_m, 1.5),
            (i.location_m, 4.5),
            (i.location_lo_m, 1.5),
            (i.location_hi_m, 7.5),
        ];
        for (k, (got, want)) in want.iter().enumerate() {
            assert!(
                (got - want).abs() < 1e-9,
                "field {k}: {got} vs {want} ({i:?})"
            );
        }
    }

    /// The two-wheel location against its closed form: the front row's only
    /// value at the record's end and the rear row's at its start give the
    /// envelopes e₁(t) = t/N and e₂(t) = 1 − t/N (N = n − 1 = 200), so the
    /// joint envelope √(e₁(t)·e₂(t + τ)) peaks at t* = (N − τ)/2 and is half
    /// its peak where t(N − τ − t) = t*²/4. τ = 10.25 samples, so e₂ is
    /// interpolated (swapping the weights moves t* by 0.25). Positions at
    /// 1 m/s and 20 Hz are k/20 m; the peak refined by the parabola within
    /// 0.01 sample, the crossings within 0.1 (linear interpolation of the
    /// discrete envelope); τ = 0 (no delay) peaks at N/2. A delay the
    /// record cannot hold, a negative one, or NaN, is None.
    #[test]
    fn joint_location_against_its_closed_form() {
        let n = 201;
        let (nn, tau) = (200.0f64, 10.25);
        let mut front = vec![0.0f32; n];
        front[n - 1] = 1.0;
        let mut rear = vec![0.0f32; n];
        rear[0] = 1.0;
        let scales = [10.0, 20.0];
        let g = geometry(&scales, n, 20.0, 1.0, 0.0, 0..2, 10.0);
        let (lo, pk, hi) = joint_location((&front, 0), (&rear, 0), tau, &g).unwrap();
        let peak = 0.5 * (nn - tau);
        let d = (peak * peak - peak * peak / 4.0).sqrt();
        let (want_lo, want_hi) = (peak - d, peak + d);
        let m = |k: f64| k / 20.0;
        assert!(
            (pk - m(peak)).abs() < m(0.01),
            "peak {pk} m, want {} m",
            m(peak)
        );
        assert!(
            (lo - m(want_lo)).abs() < m(0.1),
            "lo {lo} m, want {} m",
            m(want_lo)
        );
        assert!(
            (hi - m(want_hi)).abs() < m(0.1),
            "hi {hi} m, want {} m",
            m(want_hi)
        );
        // No delay (both wheels at one place: tau = 0 is allowed): the
        // peak halfway, nn / 2 samples.
        let (_, pk0, _) = joint_location((&front, 0), (&rear, 0), 0.0, &g).unwrap();
        assert!((pk0 - m(0.5 * nn)).abs() < m(0.01), "tau = 0: peak {pk0} m");
        assert!(joint_location((&front, 0), (&rear, 0), 200.0, &g).is_none());
        assert!(joint_location((&front, 0), (&rear, 0), f64::NAN, &g).is_none());
        assert!(joint_location((&front, 0), (&rear, 0), -1.0, &g).is_none());
    }

    /// An empty band (which the map reductions refuse) falls back to the
    /// band's first row, as `compute` documents: zero peak there, the rms of
    /// that row (not of row 0), its frequency.
    #[test]
    fn an_empty_band_reads_the_band_start_row() {
        let scales = [10.0, 20.0, 40.0];
        let n = 4;
        let mut map = vec![0.0f32; 12];
        map[..n].fill(5.0); // row 0
        map[2 * n..].fill(1.0); // row 2
        let g = geometry(&scales, n, 100.0, 2.0, 0.0, 2..2, 15.0);
        let ind = compute(&map, &g);
        assert_eq!(ind.band_peak_abs_diff, 0.0);
        assert_eq!(ind.band_rms_diff, 1.0);
        assert!((ind.band_peak_freq_hz - 0.8125 * 100.0 / 40.0).abs() < 1e-12);
        assert_eq!(ind.peak_abs_diff, 5.0);
    }

    /// `joint_location` looks for its maximum outside the supports' cones
    /// of influence: with no delay and one signal under both wheels the
    /// joint envelope is that signal's upper envelope, here the lines
    /// through spikes of 3 at sample 25, 0.1 at 60, 1 at 100, 0.1 at 140
    /// and 2 at 185 (201 samples, 40 Hz, 2 m/s, a 10 m span of 200
    /// samples: the rear wheel's row has the larger scale, 20 samples, so
    /// the guard is √2·20 = 28.3 samples from either support, and the
    /// search runs over samples 28.3 … 171.7). The two larger maxima lie in
    /// the cones; the location is the interior one, 100 samples = 5 m, its
    /// half-maximum crossings where the lines from 0.1 to 1 pass 0.5:
    /// 100 ∓ 40·0.5/0.9 samples. Without an interior maximum the whole
    /// record's largest is taken (sample 25, 1.25 m).
    #[test]
    fn joint_location_leaves_out_the_supports_cones() {
        let n = 201;
        let signal = |spikes: &[(usize, f32)]| {
            let mut x = vec![0.0f32; n];
            for &(k, v) in spikes {
                x[k] = v;
            }
            x
        };
        let scales = [10.0, 20.0];
        let g = geometry(&scales, n, 40.0, 2.0, 0.0, 0..2, 10.0);
        let x = signal(&[(25, 3.0), (60, 0.1), (100, 1.0), (140, 0.1), (185, 2.0)]);
        let (lo, pk, hi) = joint_location((&x, 0), (&x, 1), 0.0, &g).unwrap();
        let half = 40.0 * 0.5 / 0.9;
        let m = |k: f64| k / 20.0;
        // The neighbours of sample 100 are equal up to f32 rounding.
        assert!((pk - m(100.0)).abs() < m(1e-4), "peak {pk} m, want 5 m");
        assert!(
            (lo - m(100.0 - half)).abs() < m(1e-3) && (hi - m(100.0 + half)).abs() < m(1e-3),
            "interval {lo} … {hi} m, want {} … {} m",
            m(100.0 - half),
            m(100.0 + half)
        );
        // Rows the other way round: the same guard (the larger scale).
        let (_, pk, _) = joint_location((&x, 1), (&x, 0), 0.0, &g).unwrap();
        assert!((pk - m(100.0)).abs() < m(1e-4), "rows swapped: peak {pk} m");
        // No local maximum outside the cones: the largest sample, 25,
        // refined by the parabola through it and its neighbours on the
        // lines to 0 at sample 0 and to 2 at 185.
        let x = signal(&[(25, 3.0), (185, 2.0)]);
        let (_, pk, _) = joint_location((&x, 0), (&x, 1), 0.0, &g).unwrap();
        let (a, b, c) = (3.0 * 24.0 / 25.0, 3.0, 3.0 - 1.0 / 160.0);
        let want = 25.0 + (a - c) / (2.0 * (a - 2.0 * b + c));
        assert!(
            (pk - m(want)).abs() < m(1e-4),
            "fallback: peak {pk} m, want {} m",
            m(want)
        );
    }

    /// The upper envelope against hand values: the lines through the local
    /// maxima of |x| (a zero is never a knot, a plateau's samples all are)
    /// and both end points; records of under three samples are |x|.
    #[test]
    fn upper_envelope_against_hand_values() {
        for (x, want) in [
            (vec![], vec![]),
            (vec![-2.0f32, 1.0], vec![2.0, 1.0]),
            // A dip between the ends is bridged.
            (vec![1.0, 0.0, -1.0], vec![1.0, 1.0, 1.0]),
            // Signs dropped, lines between knots at 1 and 5.
            (
                vec![0.0, -4.0, 0.0, 0.0, 0.0, 2.0, 0.0],
                vec![0.0, 4.0, 3.5, 3.0, 2.5, 2.0, 0.0],
            ),
            (vec![0.0, 2.0, 2.0, 0.0], vec![0.0, 2.0, 2.0, 0.0]),
            (vec![1.0, 0.0, 0.0, 0.0, 1.0], vec![1.0; 5]),
            // A falling slope is not a knot: the line from 4 to the end.
            (
                vec![0.0, 4.0, 3.0, 1.0, 0.0, 0.0],
                vec![0.0, 4.0, 3.0, 2.0, 1.0, 0.0],
            ),
            // The last sample is a knot.
            (vec![0.0, 1.0, 0.0, 3.0], vec![0.0, 1.0, 2.0, 3.0]),
        ] {
            assert_eq!(upper_envelope(&x), want, "{x:?}");
        }
    }

    /// The half-maximum interval where the maximum is at a record's end
    /// (the crossing on that side is the end), and on a flat top of three
    /// samples started at its centre (the parabola is flat there: the peak
    /// is the centre sample).
    #[test]
    fn half_max_interval_at_the_ends_and_on_a_plateau() {
        let rising = [0.0f32, 0.25, 0.5, 0.75, 1.0];
        assert_eq!(half_max_interval(&rising, 1), (2.0, 4.0, 4.0));
        // A start past the record is its last sample.
        assert_eq!(half_max_interval(&rising, 99), (2.0, 4.0, 4.0));
        // From past the end of (0.5, 1, 0.25): the climb down to sample
        // 1, the parabola's vertex 1 + (0.5 − 0.25)/(2·(−1.25)) = 0.9, the
        // left end already at half, the right crossing 2 − 0.25/0.75.
        let (lo, pk, hi) = half_max_interval(&[0.5f32, 1.0, 0.25], 7);
        assert_eq!(lo, 0.0);
        assert!(
            (pk - 0.9).abs() < 1e-12 && (hi - (2.0 - 1.0 / 3.0)).abs() < 1e-12,
            "{pk} {hi}"
        );
        let falling = [1.0f32, 0.75, 0.5, 0.25, 0.0];
        assert_eq!(half_max_interval(&falling, 3), (0.0, 0.0, 2.0));
        let flat = [0.0f32, 1.0, 1.0, 1.0, 0.0];
        assert_eq!(half_max_interval(&flat, 2), (0.5, 2.0, 3.5));
        assert_eq!(half_max_interval(&[], 0), (0.0, 0.0, 0.0));
    }
}
