//! Continuous wavelet transform (MODEL.md §8) with PyWavelets' wavelets
//! (Morlet by default; the complex `cmor`, `shan`, `fbsp` as two real
//! parts): kernels, planner, CPU and GPU backends.
//!
//! # Layout
//! - [`wavelet`]: the wavelet seam — [`Wavelet`] (ψ, support, centre
//!   frequency; `morl`, `mexh`, `gaus1` … `gaus8`, `cmorB-C`, `shanB-C`,
//!   `fbspM-B-C`) and [`KernelSpec`] (wavelet + PyWavelets' `precision` +
//!   the [`Part`] of a complex wavelet's table).
//! - [`kernel`]: the exact PyWavelets filters of a [`KernelSpec`], the
//!   differenced taps, and the slow reference [`kernel::naive_cwt_row_for`].
//! - [`plan`]: [`CwtPlanner`] / [`CwtPlan`] — everything that depends only on
//!   (signal length, scales): the §8 kernels, the derived convolution taps, the
//!   per-scale method (direct or FFT) chosen by a cost model, FFT sizes, block
//!   geometry and (lazily, per precision) FFT plans and kernel spectra.
//! - [`cpu`]: [`CpuBackend`], the rayon-parallel CPU implementation of
//!   [`CwtBackend`].
//! - [`gpu`]: the wgpu backend ([`gpu::GpuBackend`]) and its shaders.
//! - [`maps`]: difference maps ΔW and their reductions (peaks, band peaks).
//!
//! The items shared by both backends live in leaf modules below them,
//! re-exported here; this file only declares and re-exports, so an import
//! through `crate::cwt` lands on the file that defines the item and makes
//! no import circle:
//! - `backend.rs`: the [`CwtBackend`] trait and [`RowOrder`].
//! - `signal.rs`: [`prepare_signal`], the finite check and normalisation.
//! - `complex.rs`: [`transform_complex_f32`] / [`transform_complex_f64`],
//!   a complex wavelet's transform from its two real parts.
//! - `grid.rs`: [`log_frequencies`], [`scales_for_frequencies`],
//!   [`bench_scales`], [`check_nyquist`], [`MAX_SCALES`], [`MAX_COEFFICIENTS`].
//! - `select.rs`: [`BackendKind`] and [`select_backend`], which name both
//!   backends and so sit above them.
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

mod backend;
mod complex;
mod grid;
mod select;
mod signal;

pub use backend::{CwtBackend, RowOrder};
pub use complex::{transform_complex_f32, transform_complex_f64};
pub use cpu::{cwt_f64, CpuBackend};
pub use grid::{
    bench_scales, check_nyquist, log_frequencies, scales_for_frequencies, MAX_COEFFICIENTS,
    MAX_SCALES,
};
pub use plan::{CwtPlan, CwtPlanner, FftGroup, Method};
pub use select::{select_backend, BackendKind};
pub use signal::prepare_signal;
pub use wavelet::{KernelSpec, Part, Precision, Wavelet};
