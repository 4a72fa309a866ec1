//! Continuous wavelet transform (MODEL.md §8) with PyWavelets' real
//! wavelets (Morlet by default): kernels, planner, CPU and GPU backends.
//!
//! # Layout
//! - [`wavelet`]: the wavelet seam — [`Wavelet`] (ψ, support, centre
//!   frequency; `morl`, `mexh`, `gaus1` … `gaus8`) and [`KernelSpec`]
//!   (wavelet + PyWavelets' `precision`).
//! - [`kernel`]: the exact PyWavelets filters of a [`KernelSpec`], the
//!   differenced taps, and the slow reference [`kernel::naive_cwt_row_for`].
//! - [`plan`]: [`CwtPlanner`] / [`CwtPlan`] — everything that depends only on
//!   (signal length, scales): the §8 kernels, the derived convolution taps, the
//!   per-scale method (direct or FFT) chosen by a cost model, FFT sizes, block
//!   geometry and (lazily, per precision) FFT plans and kernel spectra.
//! - [`cpu`]: [`CpuBackend`], the rayon-parallel CPU implementation of
//!   [`CwtBackend`].
//!
//! # Contract shared by every backend
//! - Input `signals` is row-major `[batch × N]` with `N = plan.len()` samples
//!   per signal; output is row-major `[batch × scales × N]`, caller-owned.
//! - Row `(s, i)` of the output equals `pywt.cwt(x_s, plan.scales(), wavelet,
//!   precision=p)[i]` for the plan's [`KernelSpec`] (MODEL.md §8) where `x_s` is signal `s`, divided by its population
//!   standard deviation (numpy `std`, ddof = 0) when `normalize` is true.
//! - With `normalize`, a constant signal is an [`Error::Input`]; NaN or
//!   infinity anywhere is an [`Error::Input`] naming the signal and sample.
//!
//! # Example
//! ```
//! use driveby::cwt::{select_backend, BackendKind, CwtPlanner};
//! let planner = CwtPlanner::new();
//! let plan = planner.plan(256, &[1.0, 4.0, 16.0]).unwrap();
//! let x: Vec<f32> = (0..2 * 256).map(|i| (i as f32 * 0.1).sin()).collect();
//! let mut out = vec![0.0f32; 2 * 3 * 256];
//! let mut backend = select_backend(BackendKind::Auto).unwrap();
//! backend.transform_f32(&plan, &x, true, &mut out).unwrap();
//! ```

pub mod cpu;
pub mod gpu;
pub mod kernel;
pub mod maps;
pub mod plan;
pub mod wavelet;

pub use cpu::CpuBackend;
pub use plan::{CwtPlan, CwtPlanner, FftGroup, Method};
pub use wavelet::{KernelSpec, Precision, Wavelet};

use std::fmt;
use std::str::FromStr;

use crate::error::{Error, Result};

/// A CWT implementation (CPU, GPU). All backends compute the same §8
/// transform from the same [`CwtPlan`]; see the module docs for the layout.
pub trait CwtBackend: Send {
    /// Short human-readable name, e.g. `"cpu (avx2+fma)"` (thread counts are reported apart).
    fn name(&self) -> String;

    /// Transforms `signals` (`[batch × plan.len()]`, any units) into `out`
    /// (`[batch × plan.num_scales() × plan.len()]`, same units as the input,
    /// or dimensionless when `normalize`). Errors on mismatched lengths,
    /// non-finite samples, or a constant signal with `normalize`.
    fn transform_f32(
        &mut self,
        plan: &CwtPlan,
        signals: &[f32],
        normalize: bool,
        out: &mut [f32],
    ) -> Result<()>;

    /// As [`CwtBackend::transform_f32`], in double precision.
    fn transform_f64(
        &mut self,
        plan: &CwtPlan,
        signals: &[f64],
        normalize: bool,
        out: &mut [f64],
    ) -> Result<()>;

    /// As [`CwtBackend::transform_f32`], the output rows in `order`
    /// ([`RowOrder::ScaleMajor`] is `pywt.cwt`'s `[scales × batch × N]`).
    /// The default transforms signal-major and reorders through a copy; the
    /// CPU backend writes each row in place.
    fn transform_ordered_f32(
        &mut self,
        plan: &CwtPlan,
        signals: &[f32],
        normalize: bool,
        order: RowOrder,
        out: &mut [f32],
    ) -> Result<()> {
        match order {
            RowOrder::SignalMajor => self.transform_f32(plan, signals, normalize, out),
            RowOrder::ScaleMajor => {
                let mut tmp = vec![0.0f32; out.len()];
                self.transform_f32(plan, signals, normalize, &mut tmp)?;
                scale_major(&tmp, plan, out);
                Ok(())
            }
        }
    }

    /// As [`CwtBackend::transform_ordered_f32`], in double precision.
    fn transform_ordered_f64(
        &mut self,
        plan: &CwtPlan,
        signals: &[f64],
        normalize: bool,
        order: RowOrder,
        out: &mut [f64],
    ) -> Result<()> {
        match order {
            RowOrder::SignalMajor => self.transform_f64(plan, signals, normalize, out),
            RowOrder::ScaleMajor => {
                let mut tmp = vec![0.0f64; out.len()];
                self.transform_f64(plan, signals, normalize, &mut tmp)?;
                scale_major(&tmp, plan, out);
                Ok(())
            }
        }
    }

    /// Difference maps ΔW = W(other) − W(reference) of a batch of signal
    /// pairs and what a study keeps of them ([`maps::DiffMap`]: peaks, the
    /// band peak's row, and the maps it asks for). The default transforms on
    /// this backend and reduces on the CPU ([`maps::reduce_transforms`]); the
    /// GPU backend reduces on the device and reads back only what is kept.
    fn diff_maps_f32(
        &mut self,
        plan: &CwtPlan,
        req: &maps::DiffRequest,
    ) -> Result<Vec<maps::DiffMap>> {
        let (n, ns) = (plan.len(), plan.num_scales());
        let (r, m) = req.check(n, ns)?;
        let shape = maps::MapShape { n_scales: ns, n };
        if !req.keep.iter().any(|k| k.coefficients) {
            // The transform is linear: ΔW is the transform of the difference
            // of the (normalised) signals — one transform per pair.
            let d = maps::difference_signals(req, n)?;
            let mut w = vec![0.0f32; m * ns * n];
            self.transform_f32(plan, &d, false, &mut w)?;
            return maps::reduce_differences(&w, shape, req);
        }
        let mut wr = vec![0.0f32; r * ns * n];
        self.transform_f32(plan, req.references, req.normalize, &mut wr)?;
        let mut wo = vec![0.0f32; m * ns * n];
        self.transform_f32(plan, req.others, req.normalize, &mut wo)?;
        maps::reduce_transforms(&wr, &wo, shape, req)
    }

    /// Bytes read back from a device since the backend was made (0 on the CPU).
    fn bytes_read_back(&self) -> u64 {
        0
    }

    /// The device it runs on: the GPU adapter, or `cpu`.
    fn adapter(&self) -> String {
        "cpu".into()
    }

    /// Why the backend left its device for the CPU, if it did (device loss).
    fn fell_back(&self) -> Option<String> {
        None
    }

    /// Makes the GPU's per-scale choice use `cal`'s constants
    /// ([`gpu::calibration`]). Refused by backends without a device plan
    /// (the CPU), and by the GPU when `cal` was measured on another adapter.
    fn set_gpu_calibration(&mut self, cal: gpu::calibration::Calibration) -> Result<()> {
        Err(Error::invalid(
            "--gpu-calibration",
            cal.path.display(),
            format!(
                "applies to the GPU backend only; this run uses {} (calibrated on {})",
                self.name(),
                cal.file.adapter
            ),
        ))
    }

    /// What the manifest records of the GPU cost model (`None` on the CPU).
    fn gpu_cost_model(&self) -> Option<serde_json::Value> {
        None
    }
}

/// The order of a transform's output rows (each row is one signal at one
/// scale, `N` samples).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RowOrder {
    /// `[batch × scales × N]`: the CLI's `.npy` layout and the studies'.
    #[default]
    SignalMajor,
    /// `[scales × batch × N]`: `pywt.cwt`'s layout (scales first).
    ScaleMajor,
}

impl RowOrder {
    /// Index of the row of signal `sig` at scale `i` among `batch` signals
    /// and `scales` scales.
    pub fn row(self, sig: usize, i: usize, batch: usize, scales: usize) -> usize {
        match self {
            RowOrder::SignalMajor => sig * scales + i,
            RowOrder::ScaleMajor => i * batch + sig,
        }
    }
}

/// Copies signal-major rows `src` into scale-major `dst` (same length).
fn scale_major<T: Copy>(src: &[T], plan: &CwtPlan, dst: &mut [T]) {
    let (n, ns) = (plan.len(), plan.num_scales());
    let batch = src.len() / (n * ns).max(1);
    for (r, row) in src.chunks_exact(n).enumerate() {
        let (sig, i) = (r / ns, r % ns);
        let d = RowOrder::ScaleMajor.row(sig, i, batch, ns) * n;
        dst[d..d + n].copy_from_slice(row);
    }
}

/// Which backend to run: parsed from `--backend cpu|gpu|auto`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum BackendKind {
    /// The rayon CPU backend.
    Cpu,
    /// The wgpu GPU backend, on whatever adapter wgpu offers (hardware or software).
    Gpu,
    /// A *hardware* GPU adapter when one exists, else the CPU (see [`select_backend`]).
    #[default]
    Auto,
}

impl fmt::Display for BackendKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            BackendKind::Cpu => "cpu",
            BackendKind::Gpu => "gpu",
            BackendKind::Auto => "auto",
        })
    }
}

impl FromStr for BackendKind {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "cpu" => Ok(BackendKind::Cpu),
            "gpu" => Ok(BackendKind::Gpu),
            "auto" => Ok(BackendKind::Auto),
            _ => Err(Error::invalid("--backend", s, "must be cpu, gpu or auto")),
        }
    }
}

/// The one place that turns a [`BackendKind`] into a backend, for every
/// command and for studies.
///
/// `Gpu` needs an adapter (an error names the problem otherwise) and takes
/// any, software ones included. `Auto` takes a GPU only when wgpu's preferred
/// adapter is *hardware*; with a software adapter (llvmpipe, lavapipe,
/// WARP) or none it takes the CPU: a software adapter runs the shaders on
/// the same cores as the CPU backend and is 100–1000× slower than it.
/// Probing the adapter opens no device.
pub fn select_backend(kind: BackendKind) -> Result<Box<dyn CwtBackend>> {
    match kind {
        BackendKind::Cpu => Ok(Box::new(CpuBackend::new())),
        BackendKind::Gpu => Ok(Box::new(gpu::GpuBackend::new()?)),
        BackendKind::Auto => match gpu::preferred_adapter() {
            Some(a) if !a.software => match gpu::GpuBackend::try_new() {
                Ok(Some(g)) => Ok(Box::new(g)),
                Ok(None) => Ok(Box::new(CpuBackend::new())),
                Err(e) => {
                    eprintln!("driveby: warning: GPU adapter unusable ({e}); using the CPU");
                    Ok(Box::new(CpuBackend::new()))
                }
            },
            _ => Ok(Box::new(CpuBackend::new())),
        },
    }
}

/// Normalises (optionally) one signal by its standard deviation, in f64.
/// The population standard deviation (divide by N), as numpy's `std`.
pub fn prepare_signal(index: usize, x: &[f32], normalize: bool) -> Result<Vec<f64>> {
    if let Some(k) = x.iter().position(|v| !v.is_finite()) {
        return Err(Error::Input(format!(
            "signal {index}: sample {k} is {} (not finite)",
            x[k]
        )));
    }
    let v: Vec<f64> = x.iter().map(|&s| s as f64).collect();
    if !normalize {
        return Ok(v);
    }
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|s| (s - mean) * (s - mean)).sum::<f64>() / n;
    let std = var.sqrt();
    if std <= 0.0 || !std.is_finite() {
        return Err(Error::Input(format!(
            "signal {index} is constant: cannot normalise by its standard deviation (use --no-normalize)"
        )));
    }
    Ok(v.into_iter().map(|s| s / std).collect())
}

/// Most scales in one transform (rows of a map).
pub const MAX_SCALES: usize = 4096;
/// Most coefficients one command computes at once (f32: 1 GiB).
pub const MAX_COEFFICIENTS: usize = 1 << 28;

/// The one rule for frequencies above Nyquist: a transform frequency `f`
/// (Hz) must not exceed fs/2 at the sampling rate `fs` (Hz) it is applied
/// to; `name` and `value` name the option or key in the error.
pub fn check_nyquist(name: &str, value: &str, f: f64, fs: f64) -> Result<()> {
    if f > fs / 2.0 {
        return Err(Error::invalid(
            name,
            value,
            format!(
                "{f} Hz is above the Nyquist frequency fs/2 = {} Hz",
                fs / 2.0
            ),
        ));
    }
    Ok(())
}

/// `count` log-spaced frequencies from `fmin` to `fmax` inclusive (Hz), in
/// that order (numpy `geomspace(fmin, fmax, count)`).
pub fn log_frequencies(fmin: f64, fmax: f64, count: usize) -> Result<Vec<f64>> {
    crate::error::positive("fmin", fmin, "Hz")?;
    crate::error::positive("fmax", fmax, "Hz")?;
    if count == 0 {
        return Err(Error::invalid("count", 0, "must be at least 1"));
    }
    if count == 1 {
        return Ok(vec![fmin]);
    }
    let (l0, l1) = (fmin.ln(), fmax.ln());
    let mut f: Vec<f64> = (0..count)
        .map(|i| (l0 + (l1 - l0) * i as f64 / (count - 1) as f64).exp())
        .collect();
    // Exact end points, as numpy's geomspace guarantees.
    f[0] = fmin;
    f[count - 1] = fmax;
    Ok(f)
}

/// Scales (samples) of pseudo-frequencies `freqs` (Hz) at sampling rate
/// `fs` (Hz): `a = 0.8125·fs/f` ([`kernel::frequency_to_scale`]).
pub fn scales_for_frequencies(freqs: &[f64], fs: f64) -> Vec<f64> {
    freqs
        .iter()
        .map(|&f| kernel::frequency_to_scale(f, fs))
        .collect()
}

/// The scales of the benchmark cases of issue 3: `count` log-spaced
/// frequencies 0.5–20 Hz at fs = 100 Hz (scales 4.06 … 162.5 samples).
pub fn bench_scales(count: usize) -> Result<Vec<f64>> {
    Ok(scales_for_frequencies(
        &log_frequencies(0.5, 20.0, count)?,
        100.0,
    ))
}

/// Convenience: the f64 transform of one batch with a fresh plan and the CPU
/// backend; returns `[batch × scales × N]`.
pub fn cwt_f64(signals: &[f64], len: usize, scales: &[f64], normalize: bool) -> Result<Vec<f64>> {
    let plan = CwtPlan::new(len, scales)?;
    if !signals.len().is_multiple_of(len) {
        return Err(Error::Input(format!(
            "{} samples is not a whole number of signals of length {len}",
            signals.len()
        )));
    }
    let mut out = vec![0.0; signals.len() / len * scales.len() * len];
    CpuBackend::new().transform_f64(&plan, signals, normalize, &mut out)?;
    Ok(out)
}
