//! Signal processing for measured records: the project's one implementation
//! of anti-alias filtering, resampling and interpolation.
//!
//! * [`sinc`]: a Kaiser-windowed sinc kernel that low-passes and
//!   interpolates in one step: a record sampled at any rate (uniform or
//!   with small jitter) evaluated at arbitrary times, band-limited to a
//!   stated cutoff. Used to resample records to a common rate (the
//!   anti-alias filter when the common rate is lower) and to carry the rows
//!   of a wavelet map from time onto a position grid.
//! * [`interp`]: piecewise-linear interpolation of monotone tables, used
//!   for a record's position–time relation (and its inverse), which is
//!   smooth and slowly varying.
//! * [`mirror`]: spectra of mirror-extended records and their inverse,
//!   for filters applied per FFT bin.
//!
//! Each function's doc comment states its accuracy; `tests/compare_dsp.rs`
//! checks them against analytic signals.

pub mod interp;
pub mod mirror;
pub mod plans;
pub mod sinc;
