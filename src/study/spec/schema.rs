//! The study file as written: serde types only, with their defaults. Every
//! table denies unknown keys, so a misspelt key is an error naming it.
//! Nothing here validates a value; [`super::plan`] builds the validated
//! study from these.

use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::study::indicators::Indicator;

/// One scenario's parameters, as written in `[base]`, `[sweep]`, `[[case]]`
/// and `[reference]`. Every field is optional; [`Params::resolve`] fills the
/// defaults. Units: SI (m, s, Hz, kg, N).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct Params {
    /// Bridge preset: `"15"`, `"25"`, `"35"`, `"lab"` or `"custom"` (default `"15"`).
    pub bridge: Option<String>,
    /// Span L (m); required for `custom`, an override otherwise.
    pub span: Option<f64>,
    /// Bending stiffness EJ (N m²).
    pub ej: Option<f64>,
    /// Mass per unit length µ (kg/m).
    pub mu: Option<f64>,
    /// Number of finite elements (default 30; lab 36).
    pub elements: Option<i64>,
    /// Bridge Rayleigh damping ratio ξ (–), default 0.03 (lab 0.016).
    pub damping: Option<f64>,
    /// Damage position: metres (number) or a fraction of the span as text
    /// (`"L/2"`, `"5L/8"`, `"0.3L"`). Default `"L/2"`.
    pub damage_at: Option<Position>,
    /// Fraction of the damaged element's EJ lost, in [0, 1) (default 0: healthy).
    pub severity: Option<f64>,
    /// Lumped mass added to the bridge (kg), default 0.
    pub point_mass: Option<f64>,
    /// Where the lumped mass sits (same syntax as `damage-at`), default `"L/2"`.
    pub point_mass_at: Option<Position>,
    /// Vehicle model: `halfcar` (default), `moving-force`, `sprung-mass`, `quarter-car`, `lab-v1|2|3`.
    pub vehicle: Option<String>,
    /// Moving force P (N), `moving-force` only.
    pub force: Option<f64>,
    /// Vehicle (sprung) mass (kg).
    pub mass: Option<f64>,
    /// Pitch inertia I_s (kg m²).
    pub inertia: Option<f64>,
    /// Suspension stiffness per axle K (N/m); 1.42e8 gives the 20 Hz half-car.
    pub stiffness: Option<f64>,
    /// Suspension damping per axle C (N s/m).
    pub suspension_damping: Option<f64>,
    /// Half-car axle distance to the centre of gravity D (m).
    pub axle_distance: Option<f64>,
    /// Unsprung (wheel) mass (kg): quarter-car; per axle for halfcar/lab (with a tyre).
    pub unsprung_mass: Option<f64>,
    /// Tyre stiffness (N/m): quarter-car, or halfcar/lab with an unsprung mass.
    pub tyre_stiffness: Option<f64>,
    /// Tyre damping (N s/m): quarter-car, or halfcar/lab with an unsprung mass.
    pub tyre_damping: Option<f64>,
    /// Vehicle speed c (m/s), default 2.
    pub speed: Option<f64>,
    /// Largest integration step (s), default 1e-3 (1/fs above 1 kHz).
    pub dt: Option<f64>,
    /// Output sampling rate (Hz), default 100.
    pub fs: Option<f64>,
    /// Approach length before the bridge (m); default 0 on a smooth road,
    /// max(10 m, 6 s × speed) on a rough one.
    pub approach: Option<f64>,
    /// Road: `"smooth"` (default), an ISO 8608 class `"A"`…`"H"`, or a
    /// shape `"step:X:H"`, `"ramp:X1:X2:H"`, `"sine:WAVELENGTH:AMPLITUDE"` (m).
    pub road: Option<String>,
    /// Seed of the road profile (ignored by Monte-Carlo runs, which derive their own).
    pub road_seed: Option<i64>,
    /// Lowest road spatial frequency (cycle/m), default 0.01.
    pub n_min: Option<f64>,
    /// Highest road spatial frequency (cycle/m), default 10.
    pub n_max: Option<f64>,
    /// Road profile from a CSV file (`x_m, r_m`), relative to the study
    /// file's folder; replaces the class.
    pub road_file: Option<String>,
    /// Continuous bridge: span lengths (m), `"15,15"` or `[15, 15]`; rigid
    /// pins at every span end, 30 elements per span unless `elements` is given.
    pub spans: Option<SpanList>,
    /// Supports replacing the default pins, `;`-separated `X[:V[:R]]`
    /// (see `physics::supports`).
    pub supports: Option<String>,
    /// Damage list, `;`-separated items (see `physics::damage`), on top of
    /// `damage-at`/`severity`; `"none"` clears it (the default reference does).
    pub damage: Option<String>,
    /// Wheel contact: `"linear"` (default, the paper's) or `"unilateral"`.
    pub contact: Option<String>,
}

/// Span lengths (m) as a study file writes them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum SpanList {
    /// One span (m).
    One(f64),
    /// A list (m).
    List(Vec<f64>),
    /// Comma-separated text, sweepable.
    Text(String),
}

/// A position on the span: metres, or a fraction of the span written `"aL/b"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Position {
    /// Metres from the left support.
    Metres(f64),
    /// Text such as `"L/2"`, `"5L/8"`, `"0.625L"`, or a number in quotes (m).
    Text(String),
}

impl Position {
    /// The position in metres on a span of `span` m; `key` names it in errors.
    pub fn metres(&self, span: f64, key: &str) -> Result<f64> {
        match self {
            Position::Metres(x) => Ok(*x),
            Position::Text(s) => crate::physics::position::parse_position(s, span, key),
        }
    }
}

/// How the CWT is taken (`[transform]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct TransformSpec {
    /// Wavelet name (PyWavelets'): `morl` (default, MODEL.md §8), `mexh`,
    /// `gaus1` … `gaus8`; frequencies follow its centre frequency.
    #[serde(default = "default_wavelet")]
    pub wavelet: String,
    /// PyWavelets' `precision` (integrated table of 2^precision points):
    /// 12 = PyWavelets >= 1.9 (default), 10 = PyWavelets <= 1.8 and
    /// MATLAB's legacy cwt.
    pub precision: Option<i64>,
    /// Pseudo-frequencies (Hz): a list, or `{ min, max, count }` log-spaced.
    pub frequencies: Option<FrequencySpec>,
    /// Scales (samples) instead of frequencies.
    pub scales: Option<Vec<f64>>,
    /// Divide each signal by its standard deviation first (the paper does).
    #[serde(default = "yes")]
    pub normalize: bool,
    /// Band `[low, high]` (Hz) for the band indicators and the location
    /// estimate; default 0.75·f_min … 1.25·f_max of the vehicle's rigid-ground
    /// frequencies (for the paper half-car 1.49–2.50 Hz).
    pub band_hz: Option<[f64; 2]>,
}

fn default_wavelet() -> String {
    "morl".into()
}
fn yes() -> bool {
    true
}

impl Default for TransformSpec {
    fn default() -> Self {
        TransformSpec {
            wavelet: default_wavelet(),
            precision: None,
            frequencies: None,
            scales: None,
            normalize: true,
            band_hz: None,
        }
    }
}

/// Frequencies of the transform.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum FrequencySpec {
    /// Explicit list (Hz).
    List(Vec<f64>),
    /// `count` log-spaced frequencies from `min` to `max` (Hz).
    Range {
        /// Lowest frequency (Hz).
        min: f64,
        /// Highest frequency (Hz).
        max: f64,
        /// Number of frequencies.
        count: i64,
    },
}

/// Monte-Carlo block (`[montecarlo]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct MonteCarlo {
    /// Road realisations per scenario (≥ 2).
    pub runs: i64,
    /// Master seed; run r's seeds are derived from (seed, r) and recorded.
    pub seed: i64,
    /// `paired`: every crossing of a run shares one road profile;
    /// `independent`: the reference crossings get one profile, the tested
    /// crossings another.
    #[serde(default = "default_pairing")]
    pub pairing: String,
    /// Measurement noise: white Gaussian noise added to every measured
    /// signal at this signal-to-noise ratio (dB, by standard deviation).
    pub snr_db: Option<f64>,
    /// Measurement noise in absolute terms: white Gaussian noise of this rms
    /// (m/s²) on every measured signal (instead of `snr-db`).
    pub noise_rms: Option<f64>,
    /// False-alarm rate at which the probability of detection is stated.
    #[serde(default = "default_pfa")]
    pub false_alarm: f64,
    /// Indicator(s) whose distributions are tested: `band_peak_abs_diff`
    /// (default) and/or `peak_abs_diff`; one name or a list.
    #[serde(default = "default_indicators")]
    pub indicator: OneOrMany<String>,
    /// Repeat passes K per hypothesis on one road: an integer or a list
    /// (nested: the first K passes of the largest K); default 1.
    pub passes: Option<OneOrMany<i64>>,
    /// Standard deviation (m/s) of each pass's speed about the nominal one.
    #[serde(default)]
    pub speed_jitter: f64,
    /// Bootstrap resamples for the intervals of AUC, PD (default 1000).
    pub bootstrap: Option<i64>,
    /// Whether the linear (matched-filter) bound is computed beside the
    /// indicators (default true; it keeps up to 48 features per run, slot
    /// and hypothesis).
    pub bound: Option<bool>,
    /// How passes differ (`[montecarlo.variability]`): every source off by default.
    pub variability: Option<super::variability::VariabilitySpec>,
}

/// One value or a list of them, as a study file may write either.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum OneOrMany<T> {
    /// One.
    One(T),
    /// Several.
    Many(Vec<T>),
}

impl<T: Clone> OneOrMany<T> {
    /// The values, in order.
    pub fn to_vec(&self) -> Vec<T> {
        match self {
            OneOrMany::One(x) => vec![x.clone()],
            OneOrMany::Many(v) => v.clone(),
        }
    }
}

fn default_indicators() -> OneOrMany<String> {
    OneOrMany::One("band_peak_abs_diff".into())
}

fn default_pairing() -> String {
    "paired".into()
}
fn default_pfa() -> f64 {
    0.05
}

/// Heatmap of an indicator over two swept axes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct HeatmapSpec {
    /// Swept key on the x axis.
    pub x: String,
    /// Swept key on the y axis.
    pub y: String,
    /// Indicator (a summary.csv column, [`Indicator`]), default `peak_abs_diff`.
    #[serde(
        default = "default_heat_indicator",
        deserialize_with = "heat_indicator"
    )]
    pub indicator: Indicator,
    /// Channel, default the first of `output.channels`.
    pub channel: Option<String>,
}

fn default_heat_indicator() -> Indicator {
    Indicator::PeakAbsDiff
}

fn heat_indicator<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> std::result::Result<Indicator, D::Error> {
    let s = String::deserialize(d)?;
    Indicator::parse(&s, "output.heatmap.indicator").map_err(serde::de::Error::custom)
}

/// Output options (`[output]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct OutputSpec {
    /// Channels to transform: `axle1`, `axle2`, `midspan` (default `["axle1"]`).
    #[serde(default = "default_channels")]
    pub channels: Vec<String>,
    /// Write each scenario's ΔW map as `.npy` (Monte-Carlo: run 0's).
    #[serde(default = "yes")]
    pub maps: bool,
    /// Also write the reference's and the scenario's own |W| maps (`.npy`, and PNG with `pictures`).
    #[serde(default)]
    pub coefficient_maps: bool,
    /// Draw PNG pictures of the maps (and histograms, heatmaps).
    #[serde(default = "yes")]
    pub pictures: bool,
    /// Horizontal axis of the map pictures: `time` (s) or `position` (m, of the channel's axle).
    #[serde(default = "default_x_axis")]
    pub x_axis: String,
    /// Sensitivity heatmaps (`[[output.heatmap]]`), any number.
    #[serde(default)]
    pub heatmap: Vec<HeatmapSpec>,
    /// High-pass cut (cycles/m) of the apparent-profile channels; default
    /// half the lowest transform frequency at each scenario's nominal speed.
    #[serde(default)]
    pub profile_highpass: Option<f64>,
}

fn default_channels() -> Vec<String> {
    vec!["axle1".into()]
}
fn default_x_axis() -> String {
    "time".into()
}

impl Default for OutputSpec {
    fn default() -> Self {
        OutputSpec {
            channels: default_channels(),
            maps: true,
            coefficient_maps: false,
            pictures: true,
            x_axis: default_x_axis(),
            heatmap: Vec::new(),
            profile_highpass: None,
        }
    }
}

/// The file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub(super) struct StudyFile {
    pub(super) name: Option<String>,
    #[serde(default)]
    pub(super) description: String,
    #[serde(default)]
    pub(super) base: toml::Table,
    #[serde(default)]
    pub(super) sweep: toml::Table,
    #[serde(default)]
    pub(super) case: Vec<toml::Table>,
    pub(super) reference: Option<toml::Table>,
    pub(super) montecarlo: Option<MonteCarlo>,
    #[serde(default)]
    pub(super) transform: TransformSpec,
    #[serde(default)]
    pub(super) output: OutputSpec,
}

/// Keys of [`Params`], for documentation and checks.
pub fn param_keys() -> std::collections::BTreeMap<&'static str, &'static str> {
    [
        ("bridge", "preset 15|25|35|lab|custom"),
        ("span", "m"),
        ("ej", "N m^2"),
        ("mu", "kg/m"),
        ("elements", "count"),
        ("damping", "bridge damping ratio"),
        ("damage-at", "m or \"aL/b\""),
        ("severity", "fraction of EJ lost"),
        ("point-mass", "kg"),
        ("point-mass-at", "m or \"aL/b\""),
        ("vehicle", "model"),
        ("force", "N"),
        ("mass", "kg"),
        ("inertia", "kg m^2"),
        ("stiffness", "N/m"),
        ("suspension-damping", "N s/m"),
        ("axle-distance", "m"),
        ("unsprung-mass", "kg"),
        ("tyre-stiffness", "N/m"),
        ("tyre-damping", "N s/m"),
        ("speed", "m/s"),
        ("dt", "s"),
        ("fs", "Hz"),
        ("approach", "m"),
        ("road", "smooth|A..H|step:X:H|ramp:X1:X2:H|sine:L:A"),
        ("road-seed", "integer"),
        ("n-min", "cycle/m"),
        ("n-max", "cycle/m"),
        ("road-file", "CSV x_m,r_m"),
        ("spans", "m, comma-separated"),
        ("supports", "X[:V[:R]];..."),
        (
            "damage",
            "element:X:S;interval:A:B:S;support:X:V[:R];ej:FILE",
        ),
        ("contact", "linear|unilateral"),
    ]
    .into_iter()
    .collect()
}
