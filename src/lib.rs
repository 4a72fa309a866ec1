//! # driveby
//!
//! A sweep engine for *drive-by* bridge monitoring studies (McGetrick & Kim
//! 2012): a vehicle crosses a finite-element bridge (`physics`), the
//! continuous wavelet transform of its axle accelerations (`cwt`, on the CPU
//! or a GPU through wgpu) reveals local stiffness loss or damping change, and
//! `study` turns thousands of crossings into damage-location and severity
//! maps. The model is restated in `MODEL.md` of the project's shared notes.

pub mod cli;
pub mod compare;
pub mod csv;
pub mod cwt;
pub mod dsp;
pub mod error;
pub mod io;
pub mod physics;
pub mod simd;
pub mod study;

pub use error::{Error, Result};
