//! Studies: study files, runner, indicators, outputs and pictures.
//!
//! Data flow: [`spec::Study`] (a validated, expanded study file) →
//! [`runner::run`] (crossings in parallel, signals batched through a CWT
//! backend by [`transform`]) → [`indicators`] (peaks, band peaks, location)
//! → [`output`] (npy, CSV, JSON manifest, resume) and [`plot`] (PNG maps,
//! heatmaps, histograms), with [`stats`] for the Monte-Carlo statistics.

pub mod indicators;
pub mod output;
pub mod plot;
pub mod runner;
pub mod spec;
pub mod stats;
pub mod transform;
