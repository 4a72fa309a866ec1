//! `driveby compare`: measured crossings in, the same ΔW maps and
//! indicators as a simulated study out.
//!
//! Pipeline (docs/compare.md has the worked example):
//! 1. [`record`]: read each record (CSV or `.npy`), check it (time strictly
//!    increasing, no gaps, rate ≥ 2·f_max, units, forward motion) and
//!    convert it to m/s².
//! 2. [`align`]: remove the offset (mean or 1 g), anti-alias filter and
//!    resample **in time** to the common rate, cut to the bridge window with
//!    its margins.
//! 3. Transform in time, normalised as the studies do (each signal divided
//!    by its standard deviation over the bridge, [`window_std`]), through
//!    [`crate::study::transform`].
//! 4. Carry each map onto the common front-axle position grid
//!    ([`align::map_to_grid`]) covering the bridge, `[0, span + vehicle
//!    length]`, one grid point per common sample at the mean speed.
//! 5. [`maps`]: the baseline's mean map and crossing-to-crossing spread;
//!    ΔW of each current crossing and of the current mean against the
//!    baseline mean; z-scores against the spread; indicators by
//!    [`crate::study::indicators::compute`].
//!
//! Nothing here writes files except [`output::write`], which stages every
//! output and commits them together.

pub mod align;
pub mod maps;
pub mod output;
pub mod record;
pub mod synth;

use std::ops::Range;

use crate::cwt::maps::scale_band;
use crate::cwt::KernelSpec;
use crate::error::{Error, Result};
use crate::study::indicators::{self, Indicators, MapGeometry};
use crate::study::transform::{BackendChoice, Transformer};
use align::{Aligned, Offset, Window};
use record::{Layout, RecordFile, MAX_RECORDS};

/// Largest position grid (points).
pub const MAX_GRID: usize = 1_000_000;
/// Largest total of map values held at once (f32): 2 GiB.
pub const MAX_MAP_VALUES: usize = 1 << 29;

/// Everything `driveby compare` needs, validated by [`CompareSpec::check`].
#[derive(Debug, Clone)]
pub struct CompareSpec {
    /// What the records' columns are.
    pub layout: Layout,
    /// Healthy crossings.
    pub baseline: Vec<RecordFile>,
    /// Crossings to judge.
    pub current: Vec<RecordFile>,
    /// Span L (m).
    pub span_m: f64,
    /// Front-to-rear axle distance (m): the window ends when the rear axle leaves.
    pub vehicle_length_m: f64,
    /// Margin before entry (m).
    pub margin_before_m: f64,
    /// Margin after the rear axle leaves (m).
    pub margin_after_m: f64,
    /// Common sampling rate (Hz).
    pub rate_hz: f64,
    /// Wavelet and precision.
    pub kernel: KernelSpec,
    /// Pseudo-frequencies of the rows (Hz).
    pub frequencies_hz: Vec<f64>,
    /// Band (Hz) of the band indicators; `None`: every row.
    pub band_hz: Option<[f64; 2]>,
    /// Offset removed from every channel.
    pub offset: Offset,
    /// Floor of the spread, as a fraction of the RMS of the baseline mean map.
    pub spread_floor: f64,
    /// Transform backend.
    pub backend: BackendChoice,
}

impl CompareSpec {
    /// Checks counts and ranges (names the option in errors).
    pub fn check(&self) -> Result<()> {
        for (key, files) in [("--baseline", &self.baseline), ("--current", &self.current)] {
            if files.is_empty() || files.len() > MAX_RECORDS {
                return Err(Error::invalid(
                    key,
                    format!("{} records", files.len()),
                    format!("must be 1 to {MAX_RECORDS} records"),
                ));
            }
        }
        crate::error::positive("--span", self.span_m, "m")?;
        crate::error::non_negative("--vehicle-length", self.vehicle_length_m, "m")?;
        crate::error::non_negative("--margin", self.margin_before_m, "m")?;
        crate::error::non_negative("--margin-after", self.margin_after_m, "m")?;
        crate::error::in_range("--rate", self.rate_hz, 1.0, 1e4, "Hz")?;
        crate::error::in_range_open("--spread-floor", self.spread_floor, 1e-12, 1.0)?;
        if self.layout.channels.is_empty() {
            return Err(Error::invalid(
                "--channel",
                "none",
                "give at least one channel",
            ));
        }
        for c in &self.layout.channels {
            crate::error::non_negative("--channel (axle offset)", c.axle_offset_m, "m")?;
        }
        let f_max = self.f_max();
        crate::cwt::check_nyquist("--rate", &self.rate_hz.to_string(), f_max, self.rate_hz)?;
        Ok(())
    }

    /// Highest frequency asked for (Hz).
    pub fn f_max(&self) -> f64 {
        self.frequencies_hz.iter().cloned().fold(0.0, f64::max)
    }

    /// The window every record is cut to.
    pub fn window(&self) -> Window {
        Window {
            before_m: self.margin_before_m,
            length_m: self.span_m + self.vehicle_length_m,
            after_m: self.margin_after_m,
        }
    }
}

/// A record after reading and alignment, with its map on the grid.
#[derive(Debug, Clone)]
pub struct Crossing {
    /// The file.
    pub name: String,
    /// Input sampling rate (Hz).
    pub fs_in: f64,
    /// The aligned record.
    pub aligned: Aligned,
    /// Per channel: the map on the position grid, `[rows × grid]`.
    pub maps: Vec<Vec<f32>>,
}

/// The common axes of the maps.
#[derive(Debug, Clone)]
pub struct Axes {
    /// Front-axle position of grid point 0 (m): always 0, the entry.
    pub x0_m: f64,
    /// Grid step (m): mean speed / common rate.
    pub dx_m: f64,
    /// Grid points.
    pub n: usize,
    /// Scales (samples at the common rate), one per row.
    pub scales: Vec<f64>,
    /// The rows' pseudo-frequencies (Hz).
    pub frequencies_hz: Vec<f64>,
    /// Rows of the band.
    pub band: Range<usize>,
    /// Common rate (Hz).
    pub fs: f64,
    /// Bridge span (m): locations are clamped to [0, span].
    pub span_m: f64,
}

impl Axes {
    /// The grid's front-axle positions (m).
    pub fn grid(&self) -> Vec<f64> {
        (0..self.n)
            .map(|j| self.x0_m + j as f64 * self.dx_m)
            .collect()
    }

    /// Geometry for [`indicators::compute`] on a grid map of the channel
    /// whose axle is `axle_offset_m` behind the front axle: grid sample `j`
    /// stands for time `j / fs` at the nominal speed `dx·fs`, so positions
    /// come out as `j·dx` (front axle) and `j·dx − offset` (the channel's
    /// axle), and the rows' frequencies stay those of the temporal scales.
    pub fn geometry(&self, kernel: KernelSpec, axle_offset_m: f64) -> MapGeometry<'_> {
        MapGeometry {
            kernel,
            scales: &self.scales,
            n: self.n,
            fs: self.fs,
            speed: self.dx_m * self.fs,
            axle_offset: axle_offset_m - self.x0_m,
            band: self.band.clone(),
            span: self.span_m,
        }
    }
}

/// One comparison: a ΔW map against the baseline mean, its z-scores and indicators.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// `current_1` …, or `current_mean`.
    pub name: String,
    /// The records it is made of.
    pub records: Vec<String>,
    /// Channel index in the layout.
    pub channel: usize,
    /// ΔW `[rows × grid]`.
    pub delta: Vec<f32>,
    /// z-scores `[rows × grid]` (≥ 2 baseline records).
    pub z: Option<Vec<f32>>,
    /// Indicators of ΔW.
    pub indicators: Indicators,
    /// max |z| (NaN without z).
    pub max_abs_z: f64,
    /// Indicators of the z-score map (the same rules on |z| instead of |ΔW|).
    pub z_indicators: Option<Indicators>,
}

/// What `driveby compare` computed.
#[derive(Debug, Clone)]
pub struct CompareResult {
    /// The axes.
    pub axes: Axes,
    /// Baseline crossings.
    pub baseline: Vec<Crossing>,
    /// Current crossings.
    pub current: Vec<Crossing>,
    /// Per channel: baseline mean map and its spread (floored).
    pub baseline_stats: Vec<maps::MeanSpread>,
    /// The comparisons, per current crossing then the current mean, each per channel.
    pub comparisons: Vec<Comparison>,
}

/// Population standard deviation (numpy `std`, ddof = 0) of the samples of
/// `s` whose front-axle position lies on the bridge, `[0, length_m]`: the
/// studies normalise the signal of the crossing itself, so the margins do
/// not change the scale.
pub fn window_std(s: &[f64], x_front: &[f64], length_m: f64) -> f64 {
    let on: Vec<f64> = s
        .iter()
        .zip(x_front)
        .filter(|(_, &x)| (0.0..=length_m).contains(&x))
        .map(|(&v, _)| v)
        .collect();
    let n = on.len() as f64;
    let mean = on.iter().sum::<f64>() / n;
    (on.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n).sqrt()
}

/// Reads, aligns, transforms and compares (no files written).
pub fn compare(spec: &CompareSpec) -> Result<CompareResult> {
    spec.check()?;
    let f_max = spec.f_max();
    let window = spec.window();
    let read_all = |files: &[RecordFile]| -> Result<Vec<(String, f64, Aligned)>> {
        files
            .iter()
            .map(|f| {
                let rec = record::read(f, &spec.layout, f_max, spec.span_m)?;
                let a = align::align(&rec, spec.rate_hz, &window, spec.offset)?;
                Ok((rec.name, rec.fs, a))
            })
            .collect()
    };
    let base = read_all(&spec.baseline)?;
    let cur = read_all(&spec.current)?;
    let all = base.len() + cur.len();
    let mean_speed = base
        .iter()
        .chain(&cur)
        .map(|(_, _, a)| a.mean_speed)
        .sum::<f64>()
        / all as f64;
    let dx = mean_speed / spec.rate_hz;
    let n = (window.length_m / dx).round() as usize + 1;
    let rows = spec.frequencies_hz.len();
    if !(crate::physics::crossing::MIN_SAMPLES..=MAX_GRID).contains(&n) {
        return Err(Error::Unsupported(format!(
            "the position grid would have {n} points (span + vehicle length {} m at {dx} m): \
             it must have {} to {MAX_GRID}",
            window.length_m,
            crate::physics::crossing::MIN_SAMPLES
        )));
    }
    let nch = spec.layout.channels.len();
    let values = (all + 2 * cur.len() + 4) * nch * rows * n;
    if values > MAX_MAP_VALUES {
        return Err(Error::Unsupported(format!(
            "{all} records × {nch} channels × {rows} rows × {n} grid points is more than \
             the {MAX_MAP_VALUES} map values driveby compare holds: use fewer records or frequencies"
        )));
    }
    let scales: Vec<f64> = spec
        .frequencies_hz
        .iter()
        .map(|&f| spec.kernel.frequency_to_scale(f, spec.rate_hz))
        .collect();
    let band = match spec.band_hz {
        Some([lo, hi]) => scale_band(&spec.kernel, &scales, spec.rate_hz, lo, hi, "--band-hz")?,
        None => 0..rows,
    };
    let axes = Axes {
        x0_m: 0.0,
        dx_m: dx,
        n,
        frequencies_hz: spec.frequencies_hz.clone(),
        scales,
        band,
        fs: spec.rate_hz,
        span_m: spec.span_m,
    };
    let grid = axes.grid();
    let mut transformer = Transformer::new(spec.backend)?;
    let mut to_maps = |v: Vec<(String, f64, Aligned)>| -> Result<Vec<Crossing>> {
        v.into_iter()
            .map(|(name, fs_in, aligned)| {
                let len = aligned.x_front.len();
                let mut maps = Vec::with_capacity(nch);
                for (c, s) in aligned.signals.iter().enumerate() {
                    let sd = window_std(s, &aligned.x_front, window.length_m);
                    if sd.is_nan() || sd <= 0.0 {
                        return Err(Error::Input(format!(
                            "{name}: channel '{}' is constant over the bridge: it cannot be normalised",
                            spec.layout.channels[c].name
                        )));
                    }
                    let x: Vec<f32> = s.iter().map(|&v| (v / sd) as f32).collect();
                    let mut w = vec![0.0f32; rows * len];
                    transformer
                        .transform(spec.kernel, len, &axes.scales, &x, false, &mut w)
                        .map_err(|e| {
                            Error::Input(format!(
                                "{name}: channel '{}': {e}",
                                spec.layout.channels[c].name
                            ))
                        })?;
                    maps.push(align::map_to_grid(&w, rows, &aligned, &grid));
                }
                Ok(Crossing {
                    name,
                    fs_in,
                    aligned,
                    maps,
                })
            })
            .collect()
    };
    let baseline = to_maps(base)?;
    let current = to_maps(cur)?;
    let mut baseline_stats = Vec::with_capacity(nch);
    let mut comparisons = Vec::new();
    let mut per_channel = Vec::with_capacity(nch);
    for c in 0..nch {
        let b: Vec<&[f32]> = baseline.iter().map(|x| x.maps[c].as_slice()).collect();
        let k: Vec<&[f32]> = current.iter().map(|x| x.maps[c].as_slice()).collect();
        let stats = maps::mean_spread(&b, spec.spread_floor);
        let cm = maps::mean_spread(&k, spec.spread_floor).mean;
        per_channel.push((stats, cm));
    }
    let nb = baseline.len() as f64;
    let nc = current.len() as f64;
    let compare_one = |name: String, records: Vec<String>, c: usize, map: &[f64], n_avg: f64| {
        let (stats, _) = &per_channel[c];
        let delta = maps::difference(map, &stats.mean);
        // z against the spread of the difference: a mean of n_avg crossings
        // minus the mean of nb, each crossing with the baseline's spread.
        let z = (baseline.len() >= 2)
            .then(|| maps::z_scores(&delta, &stats.spread, (1.0 / n_avg + 1.0 / nb).sqrt()));
        let max_abs_z = z.as_ref().map_or(f64::NAN, |z| {
            z.iter().fold(0.0f32, |m, v| m.max(v.abs())) as f64
        });
        let geo = axes.geometry(spec.kernel, spec.layout.channels[c].axle_offset_m);
        let indicators = indicators::compute(&delta, &geo);
        let z_indicators = z.as_ref().map(|z| indicators::compute(z, &geo));
        Comparison {
            z_indicators,
            name,
            records,
            channel: c,
            delta,
            z,
            indicators,
            max_abs_z,
        }
    };
    for (i, cr) in current.iter().enumerate() {
        for c in 0..nch {
            comparisons.push(compare_one(
                format!("current_{}", i + 1),
                vec![cr.name.clone()],
                c,
                &cr.maps[c].iter().map(|&v| v as f64).collect::<Vec<f64>>(),
                1.0,
            ));
        }
    }
    for (c, (_, cm)) in per_channel.iter().enumerate() {
        let names = current.iter().map(|x| x.name.clone()).collect();
        comparisons.push(compare_one("current_mean".into(), names, c, cm, nc));
    }
    for (stats, _) in per_channel {
        baseline_stats.push(stats);
    }
    Ok(CompareResult {
        axes,
        baseline,
        current,
        baseline_stats,
        comparisons,
    })
}
