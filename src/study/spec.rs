//! The study file (TOML): schema, defaults, sweep expansion and validation.
//!
//! A study is data. Its sections:
//!
//! * top level: `name`, `description`;
//! * `[base]`: one scenario as flat scalar parameters ([`Params`]);
//! * `[sweep]`: axes, each a base key with a list of values or a range
//!   `{ start, stop, step }` / `{ start, stop, count }`; the Cartesian
//!   product is run (axes in alphabetical order, the last varying fastest);
//! * `[[case]]`: optional named groups of overrides (a `label` plus base
//!   keys), crossed with the sweep (cases vary slowest);
//! * `[reference]`: overrides that turn a scenario into its reference
//!   crossing (default `severity = 0`: the healthy bridge);
//! * `[montecarlo]`: road realisations per scenario ([`MonteCarlo`]);
//! * `[transform]`: wavelet, frequencies or scales, normalisation, band;
//! * `[output]`: channels, maps, pictures, heatmap.
//!
//! Every key is checked; an error names the key, the value and what is
//! allowed (see `docs/studies.md`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::indicators::Indicator;
use crate::cwt::{KernelSpec, Precision, Wavelet};
use crate::error::{Error, Result};
use crate::physics::beam::{BeamSpec, Damage, Preset};
use crate::physics::crossing::CrossingSpec;
use crate::physics::road::{RoadClass, RoadFile, RoadSpec};
use crate::physics::vehicle::{VehicleKind, VehicleSpec};

/// Highest number of scenarios a study may expand to.
pub const MAX_SCENARIOS: usize = 100_000;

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
    /// Largest integration step (s), default 1e-3.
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

/// Road files named by a study, read once each and resolved against the
/// study file's folder.
pub struct RoadFiles {
    base: PathBuf,
    cache: std::cell::RefCell<BTreeMap<PathBuf, Arc<RoadFile>>>,
}

impl RoadFiles {
    /// Resolves relative names against `base`.
    pub fn new(base: &Path) -> Self {
        RoadFiles {
            base: base.to_path_buf(),
            cache: Default::default(),
        }
    }

    /// The EJ(x) table `name`, relative to the study's folder; errors name the study key.
    fn ej_profile(&self, name: &str, key: &str) -> Result<Arc<crate::physics::damage::EjProfile>> {
        crate::physics::damage::EjProfile::load_for(&self.base.join(name), key)
    }

    /// The file `name` (read on first use); errors name the study key.
    fn get(&self, name: &str, key: &str) -> Result<Arc<RoadFile>> {
        if name.trim().is_empty() {
            return Err(Error::invalid(
                key,
                "\"\"",
                "must name a CSV file with columns x_m, r_m",
            ));
        }
        let path = self.base.join(name);
        if let Some(f) = self.cache.borrow().get(&path) {
            return Ok(f.clone());
        }
        let f = Arc::new(RoadFile::load(&path).map_err(|e| match e {
            Error::Io { path, source } => {
                Error::Input(format!("{key}: {}: {source}", path.display()))
            }
            Error::Input(m) => Error::Input(format!("{key}: {m}")),
            other => other,
        })?);
        self.cache.borrow_mut().insert(path, f.clone());
        Ok(f)
    }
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
        }
    }
}

/// The file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
struct StudyFile {
    name: Option<String>,
    #[serde(default)]
    description: String,
    #[serde(default)]
    base: toml::Table,
    #[serde(default)]
    sweep: toml::Table,
    #[serde(default)]
    case: Vec<toml::Table>,
    reference: Option<toml::Table>,
    montecarlo: Option<MonteCarlo>,
    #[serde(default)]
    transform: TransformSpec,
    #[serde(default)]
    output: OutputSpec,
}

/// Signals a study can transform: three measured (the vehicle above each
/// axle, the bridge at midspan) and three derived from the measured axle
/// signals, noise included, with the vehicle's known parameters
/// ([`crate::physics::contact_point`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Channel {
    /// Vehicle acceleration above the front axle.
    Axle1,
    /// Vehicle acceleration above the rear axle.
    Axle2,
    /// Bridge midspan acceleration.
    Midspan,
    /// Contact-point acceleration under the front wheel (reconstructed).
    Contact1,
    /// Contact-point acceleration under the rear wheel (reconstructed).
    Contact2,
    /// Axle residual: rear contact point minus the front one delayed by
    /// wheelbase/speed (the road common to both wheel paths cancels).
    Residual,
}

impl Channel {
    /// Every channel, in the order of [`Channel::name`]'s table.
    pub const ALL: [Channel; 6] = [
        Channel::Axle1,
        Channel::Axle2,
        Channel::Midspan,
        Channel::Contact1,
        Channel::Contact2,
        Channel::Residual,
    ];

    /// Parses a channel name; `key` names it in errors.
    pub fn parse(s: &str, key: &str) -> Result<Self> {
        Channel::ALL
            .into_iter()
            .find(|c| c.name() == s)
            .ok_or_else(|| {
                Error::invalid(
                    key,
                    s,
                    "must be axle1, axle2, midspan, contact1, contact2 or residual",
                )
            })
    }

    /// The name as written in files.
    pub fn name(self) -> &'static str {
        match self {
            Channel::Axle1 => "axle1",
            Channel::Axle2 => "axle2",
            Channel::Midspan => "midspan",
            Channel::Contact1 => "contact1",
            Channel::Contact2 => "contact2",
            Channel::Residual => "residual",
        }
    }

    /// Whether the channel needs a two-axle vehicle.
    pub fn needs_two_axles(self) -> bool {
        matches!(self, Channel::Axle2 | Channel::Contact2 | Channel::Residual)
    }

    /// Whether the channel is reconstructed with the vehicle's dynamics.
    pub fn derived(self) -> bool {
        matches!(
            self,
            Channel::Contact1 | Channel::Contact2 | Channel::Residual
        )
    }

    /// Distance behind the front axle (m) of the point whose position the
    /// channel's time axis follows: the rear axle for its channels and the
    /// residual (which is in the rear wheel's time), else the front axle.
    pub fn axle_offset(self, wheelbase: f64) -> f64 {
        if matches!(self, Channel::Axle2 | Channel::Contact2 | Channel::Residual) {
            wheelbase
        } else {
            0.0
        }
    }
}

/// Pairing of Monte-Carlo road profiles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Pairing {
    /// Reference and test crossings of a run share one profile.
    Paired,
    /// Every crossing has its own profile.
    Independent,
}

/// A fully resolved crossing: what the physics needs.
#[derive(Debug, Clone, PartialEq)]
pub struct CrossingSetup {
    /// The bridge.
    pub beam: BeamSpec,
    /// The vehicle.
    pub vehicle: VehicleSpec,
    /// Speed, sampling, road.
    pub crossing: CrossingSpec,
}

/// One scenario of the expanded study.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Index in the expansion (0-based).
    pub index: usize,
    /// Directory name, `s0000` …
    pub id: String,
    /// Case label (empty without `[[case]]`).
    pub case: String,
    /// Swept values, by key, printed as in the file.
    pub swept: Vec<(String, String)>,
    /// Swept values as numbers where they are numeric (for heatmaps).
    pub swept_num: Vec<Option<f64>>,
    /// The merged parameters of the tested crossing.
    pub params: Params,
    /// The tested (damaged / differently damped) crossing.
    pub test: CrossingSetup,
    /// The reference crossing.
    pub reference: CrossingSetup,
}

impl Scenario {
    /// A human-readable label: case and swept values.
    pub fn label(&self) -> String {
        let mut parts: Vec<String> = Vec::new();
        if !self.case.is_empty() {
            parts.push(self.case.clone());
        }
        parts.extend(self.swept.iter().map(|(k, v)| format!("{k}={v}")));
        if parts.is_empty() {
            "base".into()
        } else {
            parts.join(", ")
        }
    }
}

/// A validated, expanded study.
#[derive(Debug, Clone)]
pub struct Study {
    /// Study name (file stem unless given).
    pub name: String,
    /// Free text.
    pub description: String,
    /// SHA-256 of the file's bytes (hex).
    pub hash: String,
    /// The file's text.
    pub source: String,
    /// Swept keys, in expansion order.
    pub axes: Vec<String>,
    /// Whether cases exist.
    pub has_cases: bool,
    /// Scenarios in expansion order.
    pub scenarios: Vec<Scenario>,
    /// Monte-Carlo block, validated.
    pub montecarlo: Option<MonteCarloPlan>,
    /// The wavelet and precision of the transform (`transform.wavelet`,
    /// `transform.precision`).
    pub kernel: KernelSpec,
    /// Transform frequencies (Hz), in row order.
    pub frequencies: Vec<f64>,
    /// Transform scales (samples) at each scenario's fs: stored per fs in the runner.
    pub explicit_scales: Option<Vec<f64>>,
    /// Normalise signals by their standard deviation.
    pub normalize: bool,
    /// Band override (Hz).
    pub band_hz: Option<[f64; 2]>,
    /// Channels.
    pub channels: Vec<Channel>,
    /// Output options.
    pub output: OutputSpec,
}

/// Validated Monte-Carlo block.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MonteCarloPlan {
    /// Realisations per scenario.
    pub runs: usize,
    /// Master seed.
    pub seed: u64,
    /// Pairing.
    pub pairing: Pairing,
    /// SNR (dB) of the added noise, if any.
    pub snr_db: Option<f64>,
    /// Rms (m/s²) of the added noise, if any (exclusive with `snr_db`).
    pub noise_rms: Option<f64>,
    /// False-alarm rate.
    pub false_alarm: f64,
    /// The indicators whose distributions are tested.
    pub indicators: Vec<Indicator>,
    /// Repeat passes per hypothesis, ascending (nested subsets).
    pub passes: Vec<usize>,
    /// Pass-to-pass speed standard deviation (m/s).
    pub speed_jitter: f64,
    /// Bootstrap resamples.
    pub bootstrap: usize,
}

/// Most repeat passes per hypothesis.
pub const MAX_PASSES: usize = 64;

impl MonteCarloPlan {
    /// Whether measurement noise is added.
    pub fn has_noise(&self) -> bool {
        self.snr_db.is_some() || self.noise_rms.is_some()
    }

    /// The largest K.
    pub fn max_passes(&self) -> usize {
        *self.passes.last().expect("validated non-empty")
    }
}

fn input_err(section: &str, e: impl std::fmt::Display) -> Error {
    let msg = e.to_string();
    let msg = msg.trim().replace('\n', " ");
    Error::Input(format!("{section}: {msg}"))
}

impl Params {
    /// Deserialises a table of parameters; `section` names it in errors.
    pub fn from_table(t: &toml::Table, section: &str) -> Result<Self> {
        toml::Value::Table(t.clone())
            .try_into::<Params>()
            .map_err(|e| input_err(section, e))
    }

    /// Resolves the defaults into physics specs. `name_of` maps a key to the
    /// name used in errors (e.g. `base.speed` or `sweep.speed`).
    pub fn resolve(
        &self,
        name_of: &dyn Fn(&str) -> String,
        roads: &RoadFiles,
    ) -> Result<CrossingSetup> {
        let preset_name = self.bridge.clone().unwrap_or_else(|| "15".into());
        let preset = Preset::parse(&preset_name, &name_of("bridge"))?;
        let mut beam = if preset == Preset::Custom {
            let need = |v: Option<f64>, k: &str| {
                v.ok_or_else(|| {
                    Error::invalid(
                        name_of(k),
                        "missing",
                        "bridge = \"custom\" needs span, ej and mu",
                    )
                })
            };
            BeamSpec::custom(
                need(self.span, "span")?,
                need(self.ej, "ej")?,
                need(self.mu, "mu")?,
            )
        } else {
            let mut b = BeamSpec::preset(preset)?;
            if let Some(s) = self.span {
                b.span = s;
            }
            if let Some(v) = self.ej {
                b.ej = v;
            }
            if let Some(v) = self.mu {
                b.mu = v;
            }
            b
        };
        if let Some(sp) = &self.spans {
            let key = name_of("spans");
            if let Some(l) = self.span {
                return Err(Error::invalid(
                    name_of("span"),
                    l,
                    format!("cannot be given with {key} (the spans set the length)"),
                ));
            }
            let list = match sp {
                SpanList::One(x) => vec![*x],
                SpanList::List(v) => v.clone(),
                SpanList::Text(t) => t
                    .split(',')
                    .map(|p| {
                        p.trim().parse::<f64>().map_err(|_| {
                            Error::invalid(&key, t, "must be span lengths (m) separated by commas")
                        })
                    })
                    .collect::<Result<_>>()?,
            };
            crate::physics::supports::check_spans(&list, &key)?;
            beam = beam.with_spans(&list);
        }
        if let Some(e) = self.elements {
            let max = crate::physics::beam::MAX_ELEMENTS as i64;
            if !(2..=max).contains(&e) {
                return Err(Error::invalid(
                    name_of("elements"),
                    e,
                    format!("must be an integer in [2, {max}]"),
                ));
            }
            beam.elements = e as usize;
        }
        if let Some(d) = self.damping {
            beam.damping = d;
        }
        crate::error::positive(&name_of("span"), beam.span, "m")?;
        let severity = self.severity.unwrap_or(0.0);
        if !(severity.is_finite() && (0.0..1.0).contains(&severity)) {
            return Err(Error::invalid(
                name_of("severity"),
                severity,
                "must be in [0, 1)",
            ));
        }
        let at_key = name_of("damage-at");
        let at = self
            .damage_at
            .clone()
            .unwrap_or(Position::Text("L/2".into()))
            .metres(beam.span, &at_key)?;
        if !(at.is_finite() && at >= 0.0 && at <= beam.span) {
            return Err(Error::invalid(
                at_key,
                at,
                format!("must lie on the span, in [0, {}] m", beam.span),
            ));
        }
        if severity > 0.0 {
            beam.damage = Some(Damage {
                position: at,
                severity,
            });
        }
        let pm = self.point_mass.unwrap_or(0.0);
        if !(pm.is_finite() && pm >= 0.0) {
            return Err(Error::invalid(name_of("point-mass"), pm, "must be >= 0 kg"));
        }
        if pm > 0.0 {
            let key = name_of("point-mass-at");
            let x = self
                .point_mass_at
                .clone()
                .unwrap_or(Position::Text("L/2".into()))
                .metres(beam.span, &key)?;
            if !(x.is_finite() && x >= 0.0 && x <= beam.span) {
                return Err(Error::invalid(
                    key,
                    x,
                    format!("must lie on the span, in [0, {}] m", beam.span),
                ));
            }
            beam.point_masses.push((x, pm));
        }
        if let Some(t) = &self.supports {
            let key = name_of("supports");
            let len = beam.span;
            let pos = |p: &str| crate::physics::position::parse_position(p, len, &key);
            beam.supports = t
                .split(';')
                .filter(|p| !p.trim().is_empty())
                .map(|p| crate::physics::supports::Support::parse(p, &key, &pos))
                .collect::<Result<_>>()?;
        }
        if let Some(t) = &self.damage {
            let key = name_of("damage");
            let load = |n: &str| roads.ej_profile(n, &key);
            beam.damages =
                crate::physics::damage::DamageItem::parse_list(t, beam.span, &key, &load)?;
        }
        beam.validate("").map_err(|e| rename(e, name_of))?;

        let kind = match &self.vehicle {
            Some(v) => Some(VehicleKind::parse(v, &name_of("vehicle"))?),
            None => None,
        };
        let vehicle = VehicleSpec {
            kind,
            force: self.force,
            mass: self.mass,
            inertia: self.inertia,
            stiffness: self.stiffness,
            damping: self.suspension_damping,
            axle_distance: self.axle_distance,
            unsprung_mass: self.unsprung_mass,
            tyre_stiffness: self.tyre_stiffness,
            tyre_damping: self.tyre_damping,
        };
        vehicle.build("").map_err(|e| rename(e, name_of))?;

        let shape = match self.road.as_deref() {
            Some(s) => crate::physics::road::RoadShape::parse(s, &name_of("road"))?,
            None => None,
        };
        let class = match self.road.as_deref() {
            None | Some("smooth") => None,
            Some(_) if shape.is_some() => None,
            Some(s) => Some(RoadClass::parse(s, &name_of("road"))?),
        };
        let seed = self.road_seed.unwrap_or(0);
        if seed < 0 {
            return Err(Error::invalid(name_of("road-seed"), seed, "must be >= 0"));
        }
        let mut road = RoadSpec {
            class,
            shape,
            seed: seed as u64,
            ..RoadSpec::default()
        };
        if let Some(v) = self.n_min {
            road.n_min = v;
        }
        if let Some(v) = self.n_max {
            road.n_max = v;
        }
        if let Some(f) = &self.road_file {
            road.file = Some(roads.get(f, &name_of("road-file"))?);
        }
        let crossing = CrossingSpec {
            speed: self.speed.unwrap_or(2.0),
            dt: self.dt.unwrap_or(crate::physics::crossing::DEFAULT_DT),
            fs: self.fs.unwrap_or(crate::physics::crossing::DEFAULT_FS),
            approach: self.approach,
            road,
            contact: match &self.contact {
                Some(c) => crate::physics::crossing::Contact::parse(c, &name_of("contact"))?,
                None => Default::default(),
            },
        };
        crossing.validate("").map_err(|e| rename(e, name_of))?;
        Ok(CrossingSetup {
            beam,
            vehicle,
            crossing,
        })
    }
}

/// Renames the field of an [`Error::Invalid`] from a physics name to a study key.
fn rename(e: Error, name_of: &dyn Fn(&str) -> String) -> Error {
    match e {
        Error::Invalid {
            name,
            value,
            allowed,
        } => {
            let key = match name.as_str() {
                "point-mass position" => "point-mass-at",
                n if n.starts_with("support") => "supports",
                n if n.starts_with("damage ") => "damage",
                other => other,
            };
            Error::Invalid {
                name: name_of(key),
                value,
                allowed,
            }
        }
        other => other,
    }
}

/// One sweep axis, expanded.
fn expand_axis(key: &str, v: &toml::Value) -> Result<Vec<toml::Value>> {
    let name = format!("sweep.{key}");
    let vals: Vec<toml::Value> = match v {
        toml::Value::Array(a) => a.clone(),
        toml::Value::Table(t) => {
            for k in t.keys() {
                if !["start", "stop", "step", "count"].contains(&k.as_str()) {
                    return Err(Error::invalid(
                        format!("{name}.{k}"),
                        &t[k],
                        "unknown range key: a range has start, stop and step or count",
                    ));
                }
            }
            let num = |k: &str| -> Result<f64> {
                match t.get(k) {
                    Some(toml::Value::Float(f)) => Ok(*f),
                    Some(toml::Value::Integer(i)) => Ok(*i as f64),
                    Some(other) => Err(Error::invalid(
                        format!("{name}.{k}"),
                        other,
                        "must be a number",
                    )),
                    None => Err(Error::invalid(
                        format!("{name}.{k}"),
                        "missing",
                        "a range needs start, stop and step or count",
                    )),
                }
            };
            let start = num("start")?;
            let stop = num("stop")?;
            let all_int = ["start", "stop", "step"]
                .iter()
                .all(|k| !matches!(t.get(*k), Some(toml::Value::Float(_))));
            let xs: Vec<f64> = match (t.contains_key("step"), t.contains_key("count")) {
                (true, false) => {
                    let step = num("step")?;
                    if !(step.is_finite() && step > 0.0) {
                        return Err(Error::invalid(format!("{name}.step"), step, "must be > 0"));
                    }
                    let n = ((stop - start) / step + 1e-9).floor();
                    if n.is_nan() || n < 0.0 || n > MAX_SCENARIOS as f64 {
                        Vec::new()
                    } else {
                        (0..=n as usize).map(|i| start + i as f64 * step).collect()
                    }
                }
                (false, true) => {
                    let c = num("count")?;
                    if !(c >= 1.0 && c.fract() == 0.0 && c <= MAX_SCENARIOS as f64) {
                        return Err(Error::invalid(
                            format!("{name}.count"),
                            c,
                            "must be an integer >= 1",
                        ));
                    }
                    let c = c as usize;
                    (0..c)
                        .map(|i| {
                            if c == 1 {
                                start
                            } else {
                                start + (stop - start) * i as f64 / (c - 1) as f64
                            }
                        })
                        .collect()
                }
                _ => {
                    return Err(Error::invalid(
                        name,
                        v,
                        "a range needs exactly one of step or count",
                    ))
                }
            };
            xs.into_iter()
                .map(|x| {
                    if all_int && !t.contains_key("count") {
                        toml::Value::Integer(x.round() as i64)
                    } else {
                        toml::Value::Float(x)
                    }
                })
                .collect()
        }
        other => vec![other.clone()],
    };
    if vals.is_empty() {
        return Err(Error::invalid(
            name,
            v,
            "must give at least one value (the sweep is empty)",
        ));
    }
    for x in &vals {
        if matches!(x, toml::Value::Array(_) | toml::Value::Table(_)) {
            return Err(Error::invalid(name, x, "sweep values must be scalars"));
        }
    }
    Ok(vals)
}

fn print_value(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Float(f) => format!("{f}"),
        toml::Value::Integer(i) => format!("{i}"),
        other => other.to_string(),
    }
}

impl Study {
    /// Reads and validates a study file.
    pub fn load(path: &Path) -> Result<Study> {
        Study::load_with_runs(path, None)
    }

    /// As [`Study::load`], with `montecarlo.runs` replaced by `runs` when
    /// given (the CLI's `--runs`, e.g. to run a shipped study small): the
    /// file's text is rewritten, so the study hash, the scenario hashes and
    /// the manifest record the override.
    pub fn load_with_runs(path: &Path, runs: Option<i64>) -> Result<Study> {
        let mut text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        if let Some(runs) = runs {
            check_runs("--runs", runs)?;
            let mut table: toml::Table =
                toml::from_str(&text).map_err(|e| input_err("study file", e))?;
            match table.get_mut("montecarlo") {
                Some(toml::Value::Table(mc)) => {
                    mc.insert("runs".into(), toml::Value::Integer(runs));
                }
                _ => {
                    return Err(Error::invalid(
                        "--runs",
                        runs,
                        "needs a study with a [montecarlo] block",
                    ))
                }
            }
            text = toml::to_string(&table).map_err(|e| Error::Input(format!("internal: {e}")))?;
        }
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "study".into());
        let dir = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        Study::parse_in(&text, &stem, dir)
    }

    /// Parses and validates study text; `default_name` is used when the file
    /// has no `name`; road files are relative to the current folder.
    pub fn parse(text: &str, default_name: &str) -> Result<Study> {
        Study::parse_in(text, default_name, Path::new("."))
    }

    /// As [`Study::parse`], with road files relative to `dir`.
    pub fn parse_in(text: &str, default_name: &str, dir: &Path) -> Result<Study> {
        let roads = RoadFiles::new(dir);
        use sha2::Digest;
        let file: StudyFile = toml::from_str(text).map_err(|e| input_err("study file", e))?;
        let hash = format!("{:x}", sha2::Sha256::digest(text.as_bytes()));
        let name = file.name.clone().unwrap_or_else(|| default_name.into());
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
        {
            return Err(Error::invalid(
                "name",
                &name,
                "must be non-empty ASCII letters, digits, '-', '_' or '.'",
            ));
        }
        Params::from_table(&file.base, "base")?;
        let reference_table = file.reference.clone().unwrap_or_else(|| {
            let mut t = toml::Table::new();
            t.insert("severity".into(), toml::Value::Float(0.0));
            t.insert("damage".into(), toml::Value::String("none".into()));
            t
        });
        Params::from_table(&reference_table, "reference")?;

        // Sweep axes.
        let mut axes: Vec<(String, Vec<toml::Value>)> = Vec::new();
        for (k, v) in &file.sweep {
            let vals = expand_axis(k, v)?;
            let mut probe = toml::Table::new();
            for x in &vals {
                probe.insert(k.clone(), x.clone());
                Params::from_table(&probe, &format!("sweep.{k}"))?;
            }
            axes.push((k.clone(), vals));
        }
        // Cases.
        let mut cases: Vec<(String, toml::Table)> = Vec::new();
        for (i, c) in file.case.iter().enumerate() {
            let mut c = c.clone();
            let label = match c.remove("label") {
                Some(toml::Value::String(s)) => s,
                Some(other) => {
                    return Err(Error::invalid(
                        format!("case[{i}].label"),
                        other,
                        "must be a string",
                    ))
                }
                None => format!("case{i}"),
            };
            Params::from_table(&c, &format!("case[{i}] ({label})"))?;
            for k in c.keys() {
                if file.sweep.contains_key(k) {
                    return Err(Error::invalid(
                        format!("case[{i}].{k}"),
                        &c[k],
                        "is also swept in [sweep]; set it in one place",
                    ));
                }
            }
            cases.push((label, c));
        }
        if cases.is_empty() {
            cases.push((String::new(), toml::Table::new()));
        }
        let total = axes
            .iter()
            .map(|(_, v)| v.len())
            .try_fold(cases.len(), |a, n| a.checked_mul(n))
            .unwrap_or(usize::MAX);
        if total > MAX_SCENARIOS {
            return Err(Error::invalid(
                "sweep",
                total,
                format!("expands to too many scenarios (at most {MAX_SCENARIOS})"),
            ));
        }

        let montecarlo = match &file.montecarlo {
            None => None,
            Some(mc) => Some(validate_mc(mc)?),
        };
        let output = file.output.clone();
        let mut channels = Vec::new();
        for (i, c) in output.channels.iter().enumerate() {
            let ch = Channel::parse(c, &format!("output.channels[{i}]"))?;
            if channels.contains(&ch) {
                return Err(Error::invalid(
                    format!("output.channels[{i}]"),
                    c,
                    "is listed twice",
                ));
            }
            channels.push(ch);
        }
        if channels.is_empty() {
            return Err(Error::invalid(
                "output.channels",
                "[]",
                "must name at least one of axle1, axle2, midspan",
            ));
        }
        if !["time", "position"].contains(&output.x_axis.as_str()) {
            return Err(Error::invalid(
                "output.x-axis",
                &output.x_axis,
                "must be time or position",
            ));
        }
        for h in &output.heatmap {
            for (k, v) in [("x", &h.x), ("y", &h.y)] {
                if !file.sweep.contains_key(v) {
                    let swept: Vec<&String> = file.sweep.keys().collect();
                    return Err(Error::invalid(
                        format!("output.heatmap.{k}"),
                        v,
                        format!("must be a swept key, one of {swept:?}"),
                    ));
                }
            }
            if h.x == h.y {
                return Err(Error::invalid(
                    "output.heatmap.y",
                    &h.y,
                    "must differ from output.heatmap.x",
                ));
            }
            if let Some(c) = &h.channel {
                let ch = Channel::parse(c, "output.heatmap.channel")?;
                if !channels.contains(&ch) {
                    return Err(Error::invalid(
                        "output.heatmap.channel",
                        c,
                        "must be one of output.channels",
                    ));
                }
            }
        }

        // Transform.
        let t = &file.transform;
        let kernel = KernelSpec::new(
            t.wavelet.parse::<Wavelet>().map_err(|e| match e {
                Error::Invalid { value, allowed, .. } => Error::Invalid {
                    name: "transform.wavelet".into(),
                    value,
                    allowed,
                },
                other => other,
            })?,
            Precision::new(
                "transform.precision",
                t.precision.unwrap_or(Precision::DEFAULT.get() as i64),
            )?,
        );
        let (frequencies, explicit_scales) = match (&t.frequencies, &t.scales) {
            (Some(_), Some(_)) => {
                return Err(Error::invalid(
                    "transform.scales",
                    "given",
                    "give either transform.frequencies or transform.scales, not both",
                ))
            }
            (None, Some(s)) => {
                if s.is_empty() {
                    return Err(Error::invalid(
                        "transform.scales",
                        "[]",
                        "must hold at least one scale",
                    ));
                }
                for (i, &a) in s.iter().enumerate() {
                    if !(a.is_finite() && a >= 0.0625) {
                        return Err(Error::invalid(
                            format!("transform.scales[{i}]"),
                            a,
                            "must be a finite number >= 0.0625 samples",
                        ));
                    }
                }
                (Vec::new(), Some(s.clone()))
            }
            (f, None) => {
                let freqs = match f {
                    None => crate::cwt::log_frequencies(0.5, 10.0, 64)?,
                    Some(FrequencySpec::List(l)) => l.clone(),
                    Some(FrequencySpec::Range { min, max, count }) => {
                        if !(*count >= 1 && *count <= 4096) {
                            return Err(Error::invalid(
                                "transform.frequencies.count",
                                count,
                                "must be an integer in [1, 4096]",
                            ));
                        }
                        if !(min.is_finite() && *min > 0.0 && max >= min && max.is_finite()) {
                            return Err(Error::invalid(
                                "transform.frequencies",
                                format!("{min}..{max}"),
                                "must have 0 < min <= max (Hz)",
                            ));
                        }
                        crate::cwt::log_frequencies(*min, *max, *count as usize)?
                    }
                };
                if freqs.is_empty() {
                    return Err(Error::invalid(
                        "transform.frequencies",
                        "[]",
                        "must hold at least one frequency",
                    ));
                }
                for (i, &f) in freqs.iter().enumerate() {
                    if !(f.is_finite() && f > 0.0) {
                        return Err(Error::invalid(
                            format!("transform.frequencies[{i}]"),
                            f,
                            "must be > 0 Hz",
                        ));
                    }
                }
                (freqs, None)
            }
        };
        if let Some([lo, hi]) = t.band_hz {
            if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi) {
                return Err(Error::invalid(
                    "transform.band-hz",
                    format!("[{lo}, {hi}]"),
                    "must be [low, high] with 0 < low <= high (Hz)",
                ));
            }
        }

        // Expansion.
        let axis_names: Vec<String> = axes.iter().map(|(k, _)| k.clone()).collect();
        let mut scenarios = Vec::with_capacity(total);
        // Index tuples of the Cartesian product, the last axis varying fastest.
        let mut tuples: Vec<Vec<usize>> = vec![Vec::new()];
        for (_, vals) in &axes {
            tuples = tuples
                .into_iter()
                .flat_map(|t| {
                    (0..vals.len()).map(move |i| {
                        let mut t = t.clone();
                        t.push(i);
                        t
                    })
                })
                .collect();
        }
        for (label, case) in &cases {
            for idx in &tuples {
                let mut table = file.base.clone();
                for (k, v) in case {
                    table.insert(k.clone(), v.clone());
                }
                let mut swept = Vec::new();
                let mut swept_num = Vec::new();
                for (a, (k, vals)) in axes.iter().enumerate() {
                    let v = &vals[idx[a]];
                    table.insert(k.clone(), v.clone());
                    swept.push((k.clone(), print_value(v)));
                    swept_num.push(match v {
                        toml::Value::Float(f) => Some(*f),
                        toml::Value::Integer(i) => Some(*i as f64),
                        toml::Value::String(s) => s.parse::<f64>().ok(),
                        _ => None,
                    });
                }
                let n = scenarios.len();
                let name_of = |k: &str| -> String {
                    if file.sweep.contains_key(k) {
                        format!("sweep.{k} (scenario s{n:04})")
                    } else if case.contains_key(k) {
                        format!("case {label:?}.{k}")
                    } else {
                        format!("base.{k}")
                    }
                };
                let params = Params::from_table(&table, "scenario")?;
                let test = params.resolve(&name_of, &roads)?;
                let mut rtable = table.clone();
                for (k, v) in &reference_table {
                    rtable.insert(k.clone(), v.clone());
                }
                let rparams = Params::from_table(&rtable, "reference")?;
                let ref_name_of = |k: &str| -> String {
                    if reference_table.contains_key(k) {
                        format!("reference.{k}")
                    } else {
                        name_of(k)
                    }
                };
                let reference = rparams.resolve(&ref_name_of, &roads)?;
                let varies = montecarlo
                    .as_ref()
                    .is_some_and(|m| m.has_noise() || m.speed_jitter > 0.0);
                if montecarlo.is_some() && !varies && test.crossing.road.class.is_none() {
                    let (key, value) = match &params.road_file {
                        Some(f) => ("road-file", f.clone()),
                        None => (
                            "road",
                            params.road.clone().unwrap_or_else(|| "smooth".into()),
                        ),
                    };
                    return Err(Error::invalid(
                        name_of(key),
                        value,
                        "a [montecarlo] block needs a road class A..H, measurement noise or speed jitter (realisations of a smooth road, or of a road from file, are otherwise all the same)",
                    ));
                }
                scenarios.push(Scenario {
                    index: n,
                    id: format!("s{n:04}"),
                    case: label.clone(),
                    swept,
                    swept_num,
                    params,
                    test,
                    reference,
                });
            }
        }
        Ok(Study {
            name,
            description: file.description,
            hash,
            source: text.to_string(),
            axes: axis_names,
            has_cases: !file.case.is_empty(),
            scenarios,
            montecarlo,
            kernel,
            frequencies,
            explicit_scales,
            normalize: t.normalize,
            band_hz: t.band_hz,
            channels,
            output,
        })
    }

    /// Scales (samples) at sampling rate `fs` (Hz), in row order.
    pub fn scales(&self, fs: f64) -> Vec<f64> {
        match &self.explicit_scales {
            Some(s) => s.clone(),
            None => self
                .frequencies
                .iter()
                .map(|&f| self.kernel.frequency_to_scale(f, fs))
                .collect(),
        }
    }

    /// Highest transform frequency (Hz) at sampling rate `fs` (Hz).
    pub fn max_frequency(&self, fs: f64) -> f64 {
        self.scales(fs)
            .iter()
            .map(|&s| self.kernel.scale_to_frequency(s, fs))
            .fold(0.0, f64::max)
    }

    /// The contact-point reconstruction's low-pass corner (Hz) at `fs`:
    /// [`crate::physics::contact_point::CUTOFF_OVER_FMAX`] × the highest
    /// transform frequency, at most 0.45·fs.
    pub fn contact_cutoff_hz(&self, fs: f64) -> f64 {
        crate::physics::contact_point::cutoff_hz(self.max_frequency(fs), fs)
    }

    /// The Monte-Carlo tests, passes-major, then channel, then indicator:
    /// test `t = (k·channels + c)·indicators + i`.
    pub fn mc_tests(&self) -> Vec<super::results::McTest> {
        let Some(m) = &self.montecarlo else {
            return Vec::new();
        };
        let mut v = Vec::new();
        for (ki, &k) in m.passes.iter().enumerate() {
            for (c, ch) in self.channels.iter().enumerate() {
                for &ind in &m.indicators {
                    v.push(super::results::McTest {
                        channel: ch.name(),
                        channel_index: c,
                        indicator: ind,
                        passes_index: ki,
                        passes: k,
                    });
                }
            }
        }
        v
    }

    /// What the simulate stage delivers for this study.
    pub fn signal_plan(&self) -> super::simulate::SignalPlan {
        super::simulate::SignalPlan {
            channels: self.channels.clone(),
            noise: self.montecarlo.as_ref().and_then(|m| {
                m.snr_db
                    .map(super::simulate::Noise::SnrDb)
                    .or(m.noise_rms.map(super::simulate::Noise::Rms))
            }),
        }
    }

    /// Number of crossings the study simulates.
    pub fn crossings(&self) -> usize {
        self.scenarios.len() * self.crossings_per_scenario()
    }

    /// Crossings per scenario: 2, or 4 × K per Monte-Carlo run (two
    /// independent healthy references, the damaged and the healthy test,
    /// each K passes).
    pub fn crossings_per_scenario(&self) -> usize {
        match &self.montecarlo {
            None => 2,
            Some(mc) => 4 * mc.max_passes() * mc.runs,
        }
    }
}

/// Monte-Carlo runs per scenario allowed (`montecarlo.runs`, `--runs`).
pub const RUNS_RANGE: std::ops::RangeInclusive<i64> = 2..=1_000_000;

/// Checks a Monte-Carlo run count; `key` names the field or option.
fn check_runs(key: &str, runs: i64) -> Result<()> {
    if RUNS_RANGE.contains(&runs) {
        Ok(())
    } else {
        Err(Error::invalid(
            key,
            runs,
            format!(
                "must be an integer in [{}, {}]",
                RUNS_RANGE.start(),
                RUNS_RANGE.end()
            ),
        ))
    }
}

fn validate_mc(mc: &MonteCarlo) -> Result<MonteCarloPlan> {
    check_runs("montecarlo.runs", mc.runs)?;
    if mc.seed < 0 {
        return Err(Error::invalid(
            "montecarlo.seed",
            mc.seed,
            "must be an integer >= 0",
        ));
    }
    let pairing = match mc.pairing.as_str() {
        "paired" => Pairing::Paired,
        "independent" => Pairing::Independent,
        other => {
            return Err(Error::invalid(
                "montecarlo.pairing",
                other,
                "must be paired or independent",
            ))
        }
    };
    if let Some(s) = mc.snr_db {
        if !(s.is_finite() && (-20.0..=200.0).contains(&s)) {
            return Err(Error::invalid(
                "montecarlo.snr-db",
                s,
                "must be in [-20, 200] dB",
            ));
        }
    }
    if let Some(r) = mc.noise_rms {
        if !(r.is_finite() && r > 0.0 && r <= 100.0) {
            return Err(Error::invalid(
                "montecarlo.noise-rms",
                r,
                "must be in (0, 100] m/s²",
            ));
        }
        if mc.snr_db.is_some() {
            return Err(Error::invalid(
                "montecarlo.noise-rms",
                r,
                "give snr-db or noise-rms, not both",
            ));
        }
    }
    if !(mc.speed_jitter.is_finite() && (0.0..=5.0).contains(&mc.speed_jitter)) {
        return Err(Error::invalid(
            "montecarlo.speed-jitter",
            mc.speed_jitter,
            "must be in [0, 5] m/s",
        ));
    }
    if mc.snr_db.is_none()
        && mc.noise_rms.is_none()
        && pairing == Pairing::Paired
        && mc.speed_jitter == 0.0
    {
        return Err(Error::invalid(
            "montecarlo.snr-db",
            "missing",
            "a paired study needs noise (snr-db or noise-rms) or speed-jitter: without either the healthy-vs-healthy reference distribution is identically zero",
        ));
    }
    let passes: Vec<i64> = mc.passes.as_ref().map_or(vec![1], OneOrMany::to_vec);
    if passes.is_empty()
        || passes
            .iter()
            .any(|&k| !(1..=MAX_PASSES as i64).contains(&k))
    {
        return Err(Error::invalid(
            "montecarlo.passes",
            format!("{passes:?}"),
            format!("must be integers in [1, {MAX_PASSES}] (at least one)"),
        ));
    }
    let mut passes: Vec<usize> = passes.into_iter().map(|k| k as usize).collect();
    passes.sort_unstable();
    passes.dedup();
    let bootstrap = mc.bootstrap.unwrap_or(1000);
    if !(100..=100_000).contains(&bootstrap) {
        return Err(Error::invalid(
            "montecarlo.bootstrap",
            bootstrap,
            "must be an integer in [100, 100000]",
        ));
    }
    if !(mc.false_alarm > 0.0 && mc.false_alarm < 1.0) {
        return Err(Error::invalid(
            "montecarlo.false-alarm",
            mc.false_alarm,
            "must be in (0, 1)",
        ));
    }
    let names: Vec<String> = mc.indicator.to_vec();
    let mut indicators = Vec::new();
    for n in &names {
        let i = Indicator::parse(n, "montecarlo.indicator")?;
        if !i.testable() {
            return Err(Error::invalid(
                "montecarlo.indicator",
                n,
                "must be peak_abs_diff, band_peak_abs_diff or band_rms_diff",
            ));
        }
        if !indicators.contains(&i) {
            indicators.push(i);
        }
    }
    if indicators.is_empty() {
        return Err(Error::invalid(
            "montecarlo.indicator",
            "[]",
            "must name at least one indicator",
        ));
    }
    Ok(MonteCarloPlan {
        runs: mc.runs as usize,
        seed: mc.seed as u64,
        pairing,
        snr_db: mc.snr_db,
        noise_rms: mc.noise_rms,
        false_alarm: mc.false_alarm,
        indicators,
        passes,
        speed_jitter: mc.speed_jitter,
        bootstrap: bootstrap as usize,
    })
}

/// Keys of [`Params`], for documentation and checks.
pub fn param_keys() -> BTreeMap<&'static str, &'static str> {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions_parse() {
        let p = |s: &str| Position::Text(s.into()).metres(16.0, "k");
        assert_eq!(p("L/2").unwrap(), 8.0);
        assert_eq!(p("5L/8").unwrap(), 10.0);
        assert_eq!(p("0.25L").unwrap(), 4.0);
        assert_eq!(p("3.5").unwrap(), 3.5);
        assert!(p("half").is_err());
    }

    #[test]
    fn sweep_expands_cartesian() {
        let s = Study::parse(
            "[base]\nspeed = 2\n[sweep]\nbridge = [\"15\", \"25\"]\nseverity = { start = 0.1, stop = 0.3, step = 0.1 }\n",
            "t",
        )
        .unwrap();
        assert_eq!(s.scenarios.len(), 6);
        assert_eq!(s.scenarios[1].swept[1].1, "0.2");
        assert_eq!(s.scenarios[3].test.beam.span, 25.0);
    }
}
