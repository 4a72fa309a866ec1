//! Opt-in calibration of the GPU cost model on one adapter.
//!
//! By default the per-scale choice between the direct kernel and the FFT
//! path uses the stated constants ([`STATED_COST`], operation counts): the
//! results never depend on a timing. `driveby bench cwt --backend gpu
//! --calibrate FILE` measures instead, on the current adapter, two fixed
//! batches (16 signals × 1024 samples × 32 scales of the bench grid):
//!
//! * every scale by the direct kernel: `direct_ns_per_unit`, the measured
//!   time divided by the stated model's time of that batch;
//! * every scale by the FFT path: `fft_ns_per_unit`, likewise.
//!
//! The calibrated constants are the stated ones scaled by those two factors
//! (direct fields by the first, FFT fields by the second), in nanoseconds:
//! `direct_per_mac` is then the direct kernel's cost per tap and output,
//! `fft_per_nlogn` the FFT path's cost per `M·log2 M`. The time is the
//! device clock (timestamp queries) where the adapter has it, else the
//! host's compute time, best of [`REPEATS`] after a warm-up.
//!
//! The file (JSON, [`CalibrationFile`]) names the adapter, the wgpu version,
//! the date and the command. `driveby run --gpu-calibration FILE` uses its
//! constants for the choice and records the file (path, SHA-256, adapter,
//! constants) in the manifest; a file made on another adapter is refused,
//! naming both, and every constant is checked ([`check_constants`]).
//!
//! This file holds the data: the file's format and checks, and what a run
//! records of it (the GPU backend and the [`CwtBackend`](crate::cwt::CwtBackend)
//! trait use them). The measuring procedure, which drives a
//! [`GpuBackend`](crate::cwt::gpu::GpuBackend), is the child module
//! `measure.rs` (re-exported here): it imports this data and the backend,
//! the backend imports only the data, so there is no import circle.

mod measure;

pub use measure::{calibrate, utc_date, wgpu_version, REPEATS, SHAPE};

use std::path::{Path, PathBuf};

use sha2::Digest;

use crate::cwt::gpu::fft::{GpuCost, STATED_COST};
use crate::cwt::gpu::AdapterSummary;
use crate::error::{Error, Result};

/// The `format` of a calibration file.
pub const FORMAT: &str = "driveby-gpu-calibration/1";
/// Largest constant allowed (ns per unit): one millisecond per tap and
/// output, or per `M·log2 M`, is beyond any adapter; a larger value is a
/// broken measurement or a typo.
pub const MAX_CONSTANT_NS: f64 = 1e6;

/// The adapter a calibration was measured on (what must match to use it).
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibratedAdapter {
    /// Adapter name as the driver reports it.
    pub name: String,
    /// Driver name and version.
    pub driver: String,
    /// Graphics API ("vulkan", "metal", …).
    pub backend: String,
}

impl CalibratedAdapter {
    fn of(a: &AdapterSummary) -> Self {
        CalibratedAdapter {
            name: a.name.clone(),
            driver: a.driver.clone(),
            backend: a.backend.clone(),
        }
    }
}

impl std::fmt::Display for CalibratedAdapter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} ({}, driver {:?})",
            self.name, self.backend, self.driver
        )
    }
}

/// What was measured, before scaling the stated constants.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Measured {
    /// Nanoseconds per unit of the stated model, direct kernel.
    pub direct_ns_per_unit: f64,
    /// Nanoseconds per unit of the stated model, FFT path.
    pub fft_ns_per_unit: f64,
    /// "device (timestamp queries)" or "host (submission to wait)".
    pub clock: String,
    /// Signals × samples × scales of each timed batch.
    pub shape: (usize, usize, usize),
}

/// A calibration file (JSON).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationFile {
    /// Always [`FORMAT`].
    pub format: String,
    /// The adapter it was measured on.
    pub adapter: CalibratedAdapter,
    /// The wgpu version of the program that measured it.
    pub wgpu_version: String,
    /// The cost model's constants (ns).
    pub constants: GpuCost,
    /// The two measured factors.
    pub measured: Measured,
    /// When (UTC, `YYYY-MM-DD`), and as Unix seconds.
    pub date_utc: String,
    /// Unix time of the measurement (s).
    pub unix_s: u64,
    /// The command that made it.
    pub command: String,
}

/// A calibration file read and checked, with where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// The file as given.
    pub path: PathBuf,
    /// SHA-256 of its bytes (hex).
    pub sha256: String,
    /// Its contents.
    pub file: CalibrationFile,
}

/// Checks every constant: finite and in (0, [`MAX_CONSTANT_NS`]]; the
/// error names the field (`constants.<name>`), the value and the range.
pub fn check_constants(c: &GpuCost) -> Result<()> {
    for (name, v) in [
        ("direct_per_mac", c.direct_per_mac),
        ("direct_per_output", c.direct_per_output),
        ("fft_per_nlogn", c.fft_per_nlogn),
        ("fft_per_sample", c.fft_per_sample),
        ("fft_per_call", c.fft_per_call),
    ] {
        if !(v.is_finite() && v > 0.0 && v <= MAX_CONSTANT_NS) {
            return Err(Error::invalid(
                format!("calibration constants.{name}"),
                v,
                format!("must be finite and in (0, {MAX_CONSTANT_NS:e}] ns"),
            ));
        }
    }
    Ok(())
}

impl Calibration {
    /// Reads and checks `path` (format, constants); the adapter is checked
    /// when it is used ([`check_adapter`](Self::check_adapter)).
    pub fn load(path: &Path) -> Result<Self> {
        let bytes = crate::io::read_input(path, "calibration file", 1 << 20)?;
        let file: CalibrationFile = serde_json::from_slice(&bytes).map_err(|e| {
            Error::Input(format!(
                "{}: not a driveby GPU calibration file: {e}",
                path.display()
            ))
        })?;
        if file.format != FORMAT {
            return Err(Error::invalid(
                "calibration format",
                &file.format,
                format!("must be {FORMAT:?}"),
            ));
        }
        check_constants(&file.constants)?;
        Ok(Calibration {
            path: path.to_path_buf(),
            sha256: format!("{:x}", sha2::Sha256::digest(&bytes)),
            file,
        })
    }

    /// Refuses a calibration measured on another adapter, naming both.
    pub fn check_adapter(&self, current: &AdapterSummary) -> Result<()> {
        let now = CalibratedAdapter::of(current);
        if now != self.file.adapter {
            return Err(Error::Unsupported(format!(
                "GPU calibration {} was measured on {}, but this run uses {}; \
                 recalibrate with `driveby bench cwt --backend gpu --calibrate FILE` on this adapter",
                self.path.display(),
                self.file.adapter,
                now
            )));
        }
        Ok(())
    }

    /// What the manifest records of it.
    pub fn record(&self) -> serde_json::Value {
        serde_json::json!({
            "source": "calibration",
            "file": self.path.display().to_string(),
            "sha256": self.sha256,
            "adapter": self.file.adapter,
            "date_utc": self.file.date_utc,
            "constants_ns": self.file.constants,
        })
    }
}

/// What the manifest records of the stated constants (no calibration).
pub fn stated_record() -> serde_json::Value {
    serde_json::json!({
        "source": "stated constants",
        "constants_multiply_adds": STATED_COST,
    })
}
