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

use std::path::{Path, PathBuf};

use sha2::Digest;

use crate::cwt::gpu::bench::log_frequency_scales;
use crate::cwt::gpu::fft::{GpuCost, STATED_COST};
use crate::cwt::gpu::{AdapterSummary, GpuBackend};
use crate::error::{Error, Result};

/// The `format` of a calibration file.
pub const FORMAT: &str = "driveby-gpu-calibration/1";
/// Largest constant allowed (ns per unit): one millisecond per tap and
/// output, or per `M·log2 M`, is beyond any adapter; a larger value is a
/// broken measurement or a typo.
pub const MAX_CONSTANT_NS: f64 = 1e6;
/// Timed repetitions per measurement (the best counts), after one warm-up.
pub const REPEATS: usize = 3;
/// Signals, samples and scales of the calibration batches.
pub const SHAPE: (usize, usize, usize) = (16, 1024, 32);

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
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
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

/// The wgpu version this program was built with (from `Cargo.lock`).
pub fn wgpu_version() -> String {
    let lock = include_str!("../../../Cargo.lock");
    let mut lines = lock.lines();
    while let Some(l) = lines.next() {
        if l == "name = \"wgpu\"" {
            if let Some(v) = lines.next().and_then(|v| v.strip_prefix("version = ")) {
                return v.trim_matches('"').to_string();
            }
        }
    }
    "unknown".into()
}

/// `YYYY-MM-DD` (UTC) of Unix time `secs` (the civil-from-days algorithm).
pub fn utc_date(secs: u64) -> String {
    let z = (secs / 86_400) as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1_460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}")
}

/// Best time (s) of [`REPEATS`] transforms of `x` after a warm-up, on the
/// device clock where there is one; and whether it was.
fn best_time(
    backend: &mut GpuBackend,
    kernels: &std::sync::Arc<crate::cwt::gpu::DiffKernels>,
    n: usize,
    x: &[f32],
    out: &mut [f32],
) -> Result<(f64, bool)> {
    let mut best = f64::INFINITY;
    let mut device = true;
    for rep in 0..=REPEATS {
        backend.reset_timings();
        backend.transform_kernels_f32(kernels, n, x, true, out)?;
        if let Some(reason) = backend.fallback_reason() {
            return Err(Error::Backend(format!(
                "the GPU failed during calibration: {reason}"
            )));
        }
        let t = backend.timings();
        device &= t.device_compute_s.is_some();
        if rep > 0 {
            best = best.min(t.device_compute_s.unwrap_or(t.compute_s));
        }
    }
    Ok((best, device))
}

/// Measures the calibration of `backend`'s adapter (see the module docs);
/// `command` is recorded as given. The backend's FFT cap and cost
/// constants are restored afterwards.
pub fn calibrate(
    backend: &mut GpuBackend,
    spec: crate::cwt::KernelSpec,
    command: &str,
) -> Result<CalibrationFile> {
    let (signals, n, scales) = SHAPE;
    let grid = log_frequency_scales(0.5, 20.0, scales, 100.0);
    let kernels = backend.kernels_for(spec, &grid)?;
    let x: Vec<f32> = (0..signals * n)
        .map(|i| ((i as f32) * 0.37).sin() + 0.5 * ((i as f32) * 0.011).cos())
        .collect();
    let mut out = vec![0.0f32; signals * n * scales];
    let saved = backend.cost();
    // Direct: every scale by the direct kernel.
    backend.set_max_fft(Some(0));
    let plan = backend.device_plan(&kernels, n)?;
    let (direct_units, _) = plan.modelled_time(&kernels, &STATED_COST);
    let (t_direct, dev_a) = best_time(backend, &kernels, n, &x, &mut out)?;
    // FFT: direct made as dear as allowed, so every scale joins an FFT group.
    backend.set_max_fft(None);
    let dear = GpuCost {
        direct_per_mac: MAX_CONSTANT_NS,
        direct_per_output: MAX_CONSTANT_NS,
        ..STATED_COST
    };
    backend.set_cost(dear)?;
    let plan = backend.device_plan(&kernels, n)?;
    let result = (|| {
        if !plan.direct.is_empty() {
            return Err(Error::Unsupported(format!(
                "calibration: {} of {scales} scales cannot run by the FFT path on this adapter (largest FFT {})",
                plan.direct.len(),
                backend.max_fft()
            )));
        }
        let (_, fft_units) = plan.modelled_time(&kernels, &STATED_COST);
        let (t_fft, dev_b) = best_time(backend, &kernels, n, &x, &mut out)?;
        Ok((fft_units, t_fft, dev_b))
    })();
    backend.set_cost(saved)?;
    let (fft_units, t_fft, dev_b) = result?;
    let a = t_direct * 1e9 / (direct_units * signals as f64);
    let b = t_fft * 1e9 / (fft_units * signals as f64);
    let constants = GpuCost {
        direct_per_mac: STATED_COST.direct_per_mac * a,
        direct_per_output: STATED_COST.direct_per_output * a,
        fft_per_nlogn: STATED_COST.fft_per_nlogn * b,
        fft_per_sample: STATED_COST.fft_per_sample * b,
        fft_per_call: STATED_COST.fft_per_call * b,
    };
    check_constants(&constants)?;
    let unix_s = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    Ok(CalibrationFile {
        format: FORMAT.into(),
        adapter: CalibratedAdapter::of(backend.adapter()),
        wgpu_version: wgpu_version(),
        constants,
        measured: Measured {
            direct_ns_per_unit: a,
            fft_ns_per_unit: b,
            clock: if dev_a && dev_b {
                "device (timestamp queries)".into()
            } else {
                "host (submission to wait)".into()
            },
            shape: SHAPE,
        },
        date_utc: utc_date(unix_s),
        unix_s,
        command: command.into(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_dates() {
        assert_eq!(utc_date(0), "1970-01-01");
        assert_eq!(utc_date(951_782_400), "2000-02-29");
        assert_eq!(utc_date(1_767_225_600), "2026-01-01");
    }

    #[test]
    fn wgpu_version_is_found() {
        assert!(wgpu_version().starts_with("30."), "{}", wgpu_version());
    }
}
