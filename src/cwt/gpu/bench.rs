//! The GPU side of `driveby bench cwt --backend gpu`: random signals of a
//! given shape, transformed (and optionally reduced to map peaks on the
//! device), with upload, compute and readback timed apart.

use std::sync::Arc;
use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::cwt::gpu::fft::MethodGroup;
use crate::cwt::gpu::{AdapterSummary, DiffKernels, GpuBackend};
use crate::error::{Error, Result};

/// What the benchmark does with each batch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GpuBenchMode {
    /// Transform and read every coefficient back.
    Transform,
    /// Transform, difference against signal 0 and reduce on the device; read back only the peaks.
    Maps,
}

/// One GPU benchmark result (the JSON of `driveby bench cwt --backend gpu --json`).
#[derive(Debug, Clone, serde::Serialize)]
pub struct GpuBenchReport {
    /// Always "gpu".
    pub backend: &'static str,
    /// The adapter that ran it (a software adapter's figures say nothing about a real GPU).
    pub adapter: AdapterSummary,
    /// What was timed.
    pub mode: GpuBenchMode,
    /// The wavelet and precision (e.g. `morl (precision 12)`).
    pub kernel: String,
    /// Signals per batch.
    pub signals: usize,
    /// Samples per signal.
    pub samples: usize,
    /// Scales per transform.
    pub scales: usize,
    /// Timed repetitions (the best is reported).
    pub repeats: usize,
    /// Coefficients per batch: signals × scales × samples.
    pub coefficients: u64,
    /// Wall-clock seconds of the best repetition, everything included.
    pub seconds: f64,
    /// `coefficients / seconds`.
    pub coefficients_per_second: f64,
    /// Seconds of that repetition spent uploading signals.
    pub upload_s: f64,
    /// Host-measured seconds from the submissions to the end of their waits
    /// (the dispatches, the transfers queued with them, the copies to staging).
    pub compute_s: f64,
    /// Device-measured seconds in the compute passes alone (timestamp
    /// queries); `None` when the adapter has no timestamp queries or
    /// `--no-timestamps` switched them off.
    pub device_compute_s: Option<f64>,
    /// Whether the adapter offers timestamp queries.
    pub timestamps_supported: bool,
    /// Seconds spent reading results back.
    pub readback_s: f64,
    /// `coefficients / compute_s`: the device's own rate.
    pub compute_coefficients_per_second: f64,
    /// Chunks each batch was cut into.
    pub chunks: usize,
    /// "auto" (the device plan's per-scale choice) or "direct" (the direct
    /// kernel for every scale: the baseline before the FFT path).
    pub method: &'static str,
    /// The largest FFT size of the device plan (0: direct only).
    pub max_fft: usize,
    /// How the scales ran: one line per group (direct scales first).
    pub methods: Vec<MethodGroup>,
    /// With `vs_cpu`: the CPU backend's best rate on the same batch
    /// (transform into host memory, all threads), coefficients/s.
    pub cpu_coefficients_per_second: Option<f64>,
    /// With `vs_cpu`: `coefficients_per_second / cpu_coefficients_per_second`.
    pub gpu_over_cpu: Option<f64>,
    /// With `readback_probe`: the bytes/s of copying a device buffer of the
    /// batch's coefficient bytes (capped at the binding limit) to the host
    /// ([`GpuBackend::measure_readback`]).
    pub readback_bandwidth_bytes_per_second: Option<f64>,
}

/// How the GPU benchmark runs, besides its shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GpuBenchOptions {
    /// What is timed.
    pub mode: GpuBenchMode,
    /// Timed repetitions (the best is reported).
    pub repeats: usize,
    /// Every scale by the direct kernel (`set_max_fft(Some(0))`).
    pub direct_only: bool,
    /// Also time the CPU backend on the same batch (transform mode only).
    pub vs_cpu: bool,
    /// Also measure the read-back bandwidth for the batch's coefficient bytes.
    pub readback_probe: bool,
    /// Time the passes with timestamp queries where the adapter offers them.
    pub timestamps: bool,
}

/// Scales (samples) of `count` log-spaced pseudo-frequencies from `f_hi`
/// down to `f_lo` (Hz) at `fs` (Hz): the benchmark grid of the issues
/// (0.5–20 Hz at 100 Hz).
pub fn log_frequency_scales(f_lo: f64, f_hi: f64, count: usize, fs: f64) -> Vec<f64> {
    // The one log-spaced grid of the crate, high to low.
    match crate::cwt::log_frequencies(f_hi, f_lo, count.max(1)) {
        Ok(f) => crate::cwt::scales_for_frequencies(&f, fs),
        Err(_) => Vec::new(),
    }
}

/// Runs the benchmark: `repeats` batches of `signals` × `samples` random
/// samples at `scales` scales (0.5–20 Hz at 100 Hz), after one warm-up.
pub fn run_gpu_bench(
    backend: &mut GpuBackend,
    spec: crate::cwt::KernelSpec,
    signals: usize,
    samples: usize,
    scales: usize,
    opts: GpuBenchOptions,
) -> Result<GpuBenchReport> {
    let GpuBenchOptions {
        mode,
        repeats,
        direct_only,
        vs_cpu,
        readback_probe,
        timestamps,
    } = opts;
    if signals == 0 || samples == 0 || scales == 0 || repeats == 0 {
        return Err(Error::invalid(
            "bench shape",
            format!("{signals} x {samples} x {scales}, {repeats} repeats"),
            "signals, samples, scales and repeats must be > 0",
        ));
    }
    let grid = log_frequency_scales(0.5, 20.0, scales, 100.0);
    backend.set_max_fft(direct_only.then_some(0));
    let timestamps_supported = backend.timestamps_supported();
    backend.set_timestamps(timestamps);
    let kernels: Arc<DiffKernels> = backend.kernels_for(spec, &grid)?;
    let methods = backend.device_plan(&kernels, samples)?.methods(&kernels);
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let x: Vec<f32> = (0..signals * samples)
        .map(|_| rng.random_range(-1.0f32..1.0))
        .collect();
    let coefficients = (signals * samples * scales) as u64;
    let mut out = match mode {
        GpuBenchMode::Transform => vec![0.0f32; signals * samples * scales],
        GpuBenchMode::Maps => Vec::new(),
    };
    let mut best: Option<(f64, crate::cwt::gpu::GpuTimings)> = None;
    for rep in 0..=repeats {
        backend.reset_timings();
        let t = Instant::now();
        match mode {
            GpuBenchMode::Transform => {
                backend.transform_kernels_f32(&kernels, samples, &x, true, &mut out)?
            }
            GpuBenchMode::Maps => {
                let band = 0..scales;
                backend.diff_reduce_signals(
                    &kernels,
                    samples,
                    &x[..samples],
                    &x,
                    true,
                    band,
                    None,
                )?;
            }
        }
        let secs = t.elapsed().as_secs_f64();
        if let Some(reason) = backend.fallback_reason() {
            return Err(Error::Backend(format!(
                "the GPU failed during the benchmark: {reason}"
            )));
        }
        // Repetition 0 warms up (pipeline compilation, first-touch allocations).
        if rep > 0 && best.is_none_or(|(b, _)| secs < b) {
            best = Some((secs, backend.timings()));
        }
    }
    let (seconds, t) = best.unwrap_or_default();
    let rate = coefficients as f64 / seconds;
    let cpu_rate = if vs_cpu && mode == GpuBenchMode::Transform {
        Some(coefficients as f64 / cpu_best_seconds(spec, &grid, samples, &x, &mut out, repeats)?)
    } else {
        None
    };
    let bandwidth = if readback_probe {
        Some(backend.measure_readback(coefficients * 4, repeats)?)
    } else {
        None
    };
    Ok(GpuBenchReport {
        backend: "gpu",
        adapter: backend.adapter().clone(),
        mode,
        kernel: spec.to_string(),
        signals,
        samples,
        scales,
        repeats,
        coefficients,
        seconds,
        coefficients_per_second: rate,
        upload_s: t.upload_s,
        compute_s: t.compute_s,
        device_compute_s: t.device_compute_s,
        timestamps_supported,
        readback_s: t.readback_s,
        compute_coefficients_per_second: coefficients as f64 / t.compute_s,
        chunks: t.chunks,
        method: if direct_only { "direct" } else { "auto" },
        max_fft: backend.max_fft(),
        methods,
        cpu_coefficients_per_second: cpu_rate,
        gpu_over_cpu: cpu_rate.map(|c| rate / c),
        readback_bandwidth_bytes_per_second: bandwidth,
    })
}

/// The CPU backend's best time (s) of `repeats` transforms of `x` (after
/// one warm-up that builds the plan's tables), into `out`.
fn cpu_best_seconds(
    spec: crate::cwt::KernelSpec,
    grid: &[f64],
    samples: usize,
    x: &[f32],
    out: &mut [f32],
    repeats: usize,
) -> Result<f64> {
    use crate::cwt::CwtBackend;
    let plan = crate::cwt::CwtPlanner::new().plan_for(spec, samples, grid)?;
    let mut cpu = crate::cwt::CpuBackend::new();
    let mut best = f64::INFINITY;
    for rep in 0..=repeats {
        let t = Instant::now();
        cpu.transform_f32(&plan, x, true, out)?;
        if rep > 0 {
            best = best.min(t.elapsed().as_secs_f64());
        }
    }
    Ok(best)
}
