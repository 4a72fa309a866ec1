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

/// Digest of the sources this program was built from (`src/`, `shaders/`,
/// `Cargo.toml`, `Cargo.lock`; 16 hex digits, from `build.rs`): part of
/// every scenario hash and of the manifests' `program`.
pub const SOURCE_DIGEST: &str = env!("DRIVEBY_SOURCE_DIGEST");

/// "driveby <version> (source <digest>)", as the manifests record it.
pub fn program_name() -> String {
    format!(
        "driveby {} (source {SOURCE_DIGEST})",
        env!("CARGO_PKG_VERSION")
    )
}
