//! What a study produces, as plain data shared by every stage: the run
//! report, lift-off facts and the finished result of one scenario (stored as
//! `result.json`). A leaf module: it imports no other stage.

use serde::{Deserialize, Serialize};

use super::bound::Bound;
use super::indicators::{Indicator, Indicators};
use super::stats::McStats;

/// What a run did.
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    /// Scenarios computed in this run.
    pub computed: Vec<String>,
    /// Scenarios found finished on disk and reused.
    pub reused: Vec<String>,
    /// Crossings simulated in this run.
    pub crossings: usize,
    /// Wall time (s).
    pub wall_s: f64,
    /// Wall time spent simulating crossings (s).
    pub vbi_s: f64,
    /// Wall time spent in the transform and the map reduction through the backend (s).
    pub transform_s: f64,
    /// Bytes of the coefficient maps the transform produced (f32), on the
    /// host or on the device.
    pub coefficient_bytes: u64,
    /// Bytes read back from the device (0 on the CPU).
    pub bytes_read_back: u64,
    /// Why the backend fell back from its device to the CPU mid-run, if it did.
    pub backend_fallback: Option<String>,
    /// Wall time spent accumulating indicators and writing (s).
    pub reduce_write_s: f64,
    /// Stage time that ran concurrently with another stage: simulate + transform
    /// + reduce/write − the wall time of the pipeline (s).
    pub overlap_s: f64,
    /// Time the reduce stage waited for simulated chunks (s).
    pub wait_s: f64,
    /// Backend name.
    pub backend: String,
    /// Adapter.
    pub adapter: String,
    /// Threads.
    pub threads: usize,
    /// True when the run stopped early (`stop_after`).
    pub interrupted: bool,
    /// The GPU cost model of the per-scale choice: "stated constants", or
    /// the calibration file (path, SHA-256, adapter, constants). `None` on
    /// the CPU backend (and in merged manifests).
    pub gpu_cost_model: Option<serde_json::Value>,
}

impl RunReport {
    /// The report of a run that has just started: nothing computed yet,
    /// `reused` found finished, marked interrupted until it ends.
    pub fn started(
        backend: String,
        adapter: String,
        threads: usize,
        reused: Vec<String>,
    ) -> RunReport {
        RunReport {
            computed: Vec::new(),
            reused,
            crossings: 0,
            wall_s: 0.0,
            vbi_s: 0.0,
            transform_s: 0.0,
            coefficient_bytes: 0,
            bytes_read_back: 0,
            backend_fallback: None,
            reduce_write_s: 0.0,
            overlap_s: 0.0,
            wait_s: 0.0,
            backend,
            adapter,
            threads,
            interrupted: true,
            gpu_cost_model: None,
        }
    }
}

/// Lift-off facts of one crossing.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct LiftInfo {
    /// Smallest wheel load over all axles (N).
    pub min_wheel_load_n: f64,
    /// Axles that lifted off (1-based), with the first time (s).
    pub liftoff: Vec<(usize, f64)>,
}

/// The format version of `result.json`: raised when a field changes meaning
/// or is removed (readers may rely on the fields of their version).
pub const RESULT_FORMAT: u32 = 1;

/// The finished result of one scenario, as stored in `result.json`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct ScenarioResult {
    /// The format of `result.json` ([`RESULT_FORMAT`]); 0 in files written
    /// before it was recorded.
    #[serde(default)]
    pub format_version: u32,
    /// Scenario id (`s0000`).
    pub id: String,
    /// Human label.
    pub label: String,
    /// Scenario hash (inputs + program version).
    pub hash: String,
    /// Case label.
    pub case: String,
    /// Swept values.
    pub swept: Vec<(String, String)>,
    /// Per channel (in study order): the indicators (Monte-Carlo: of run 0).
    pub indicators: Vec<(String, Indicators)>,
    /// Per tested (channel, indicator, passes), in [`McTest`] order:
    /// Monte-Carlo statistics.
    pub montecarlo: Vec<McResult>,
    /// Damaged element of the tested bridge (m), if any.
    pub element_m: Option<(f64, f64)>,
    /// Samples per signal.
    pub samples: usize,
    /// Crossings simulated.
    pub crossings: usize,
    /// Lift-off in the tested crossing (Monte-Carlo: worst over runs).
    pub test_lift: LiftInfo,
    /// Lift-off in the reference crossing (Monte-Carlo: worst over runs).
    pub reference_lift: LiftInfo,
    /// Vehicle rigid-ground frequencies (Hz).
    pub vehicle_hz: Vec<f64>,
    /// Band used (Hz).
    pub band_hz: [f64; 2],
    /// Integration step used (s).
    pub dt_s: f64,
    /// The linear bound per (channel, K) of a Monte-Carlo scenario, stored
    /// beside `result.json` in `bound.json` (so `result.json` keeps its form).
    #[serde(skip)]
    pub bounds: Vec<Bound>,
}

/// One Monte-Carlo test: a channel's indicator compared over K passes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct McTest {
    /// Channel name (`axle1`, `contact1`, …).
    pub channel: &'static str,
    /// Channel index in the study.
    pub channel_index: usize,
    /// Tested indicator.
    pub indicator: Indicator,
    /// Index of K in `montecarlo.passes`.
    pub passes_index: usize,
    /// Passes K per hypothesis.
    pub passes: usize,
}

/// The statistics of one [`McTest`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct McResult {
    /// Channel name.
    pub channel: String,
    /// Tested indicator (its column name).
    pub indicator: String,
    /// Passes K per hypothesis.
    pub passes: usize,
    /// The statistics.
    pub stats: McStats,
}

impl LiftInfo {
    /// Folds `b` into `self`, keeping the smaller wheel load (or `b`'s when
    /// `first`) and every axle that lifted off, with its first time.
    pub fn merge_worst(&mut self, b: &LiftInfo, first: bool) {
        if first || b.min_wheel_load_n < self.min_wheel_load_n {
            self.min_wheel_load_n = b.min_wheel_load_n;
        }
        for l in &b.liftoff {
            if !self.liftoff.iter().any(|x| x.0 == l.0) {
                self.liftoff.push(*l);
            }
        }
    }
}

impl ScenarioResult {
    /// The channel's headline Monte-Carlo test (what `summary.csv` and the
    /// heatmaps of `auc`/`pd` show): its first indicator at the largest K.
    pub fn primary_mc(&self, channel: usize) -> Option<&McStats> {
        let name = &self.indicators.get(channel)?.0;
        let first = self.montecarlo.iter().find(|m| &m.channel == name)?;
        self.montecarlo
            .iter()
            .filter(|m| &m.channel == name && m.indicator == first.indicator)
            .max_by_key(|m| m.passes)
            .map(|m| &m.stats)
    }

    /// The linear bound of `channel` at `passes` K, if computed.
    pub fn bound_of(&self, channel: &str, passes: usize) -> Option<&Bound> {
        self.bounds
            .iter()
            .find(|b| b.channel == channel && b.passes == passes)
    }

    /// Centre of the damaged element (m), if any.
    pub fn element_centre(&self) -> Option<f64> {
        self.element_m.map(|(a, b)| 0.5 * (a + b))
    }

    /// The value of `ind` on channel `channel` (study order): run 0's map
    /// for map indicators, the errors against the damaged element's centre,
    /// the Monte-Carlo statistics; `None` where it does not apply.
    pub fn value(&self, ind: Indicator, channel: usize) -> Option<f64> {
        let map = &self.indicators.get(channel)?.1;
        if let Some(v) = ind.of_map(map) {
            return Some(v);
        }
        let mc = || self.primary_mc(channel);
        match ind {
            Indicator::LocationError => self.element_centre().map(|c| map.location_m - c),
            Indicator::PeakPositionError => self.element_centre().map(|c| map.peak_position_m - c),
            Indicator::Pd => mc().map(|m| m.pd),
            Indicator::Auc => mc().map(|m| m.auc),
            Indicator::H1Mean => mc().map(|m| m.h1_mean),
            _ => None,
        }
    }
}
