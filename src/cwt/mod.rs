//! Morlet continuous wavelet transform (MODEL.md §8): kernels, planner, CPU and GPU backends.

pub mod gpu;
pub mod kernel;
pub mod maps;
