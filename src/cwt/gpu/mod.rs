//! The GPU backend of the Morlet CWT (MODEL.md §8) on wgpu: WGSL compute
//! shaders (`shaders/cwt.wgsl` direct, `shaders/fft.wgsl` FFT,
//! `shaders/maps.wgsl`) for the transform of batches of signals and for
//! difference maps with their reductions.
//!
//! * [`fft::DevicePlan`]: the per-scale choice between the direct kernel and
//!   FFT groups (the CPU planner's grouping under [`fft::gpu_model`]), the
//!   kernel spectra, and the CPU mirror of the FFT kernels.
//! * [`GpuContext`]: adapter, device, queue and pipelines, made once.
//! * [`GpuBackend`]: kernels uploaded once per set of scales, signals
//!   uploaded per chunk, buffers chunked to the adapter's limits (or a lower
//!   limit set by tests), readback through staging buffers, and timings of
//!   upload, compute and readback kept apart.
//! * A failed submission or readback (device lost, out of memory) turns the
//!   backend to the CPU for the rest of its life, with a warning on stderr;
//!   the chunk that failed is recomputed on the CPU, so no result is lost.
//!
//! The shaders' arithmetic is f32; the CPU mirrors
//! ([`DiffKernels::mirror_row`], [`fft::DevicePlan::mirror_transform`]) do
//! the same sums in f64.

mod backend;
pub mod bench;
pub mod bindings;
pub mod calibration;
pub mod context;
pub mod fft;
pub mod fft_stages;
pub mod kernels;
pub mod timestamps;
pub mod types;

pub use backend::{GpuBackend, GpuTimings};
pub use context::{list_adapters, preferred_adapter, AdapterSummary, GpuContext};
pub use kernels::DiffKernels;
