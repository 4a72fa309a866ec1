//! The study's view of the CWT: one object that transforms a batch of
//! equal-length signals at given scales on the backend chosen by
//! `--backend` ([`crate::cwt::CwtBackend`]), with plans cached per
//! (length, scales) by a [`CwtPlanner`].
//!
//! `auto` follows the one rule of [`crate::cwt::select_backend`]: a hardware
//! GPU adapter when one exists, else the CPU backend; `--backend gpu` uses
//! whatever adapter wgpu offers.

use crate::cwt::maps::{DiffMap, DiffRequest};
use crate::cwt::{select_backend, CwtBackend, CwtPlanner, KernelSpec};
use crate::error::Result;

/// Which backend the user asked for (`--backend auto|cpu|gpu`).
pub use crate::cwt::BackendKind as BackendChoice;

/// Batched transform for the study runner.
pub struct Transformer {
    backend: Box<dyn CwtBackend>,
    planner: CwtPlanner,
}

impl Transformer {
    /// Selects a backend by the one rule of [`select_backend`].
    pub fn new(choice: BackendChoice) -> Result<Self> {
        Ok(Transformer {
            backend: select_backend(choice)?,
            planner: CwtPlanner::new(),
        })
    }

    /// [`new`](Self::new), with the GPU's per-scale choice from a
    /// calibration file when `calibration` names one (refused on the CPU
    /// backend and on another adapter than the file's).
    pub fn with_gpu_calibration(
        choice: BackendChoice,
        calibration: Option<&std::path::Path>,
    ) -> Result<Self> {
        let mut t = Self::new(choice)?;
        if let Some(path) = calibration {
            let cal = crate::cwt::gpu::calibration::Calibration::load(path)?;
            t.backend.set_gpu_calibration(cal)?;
        }
        Ok(t)
    }

    /// What the manifest records of the GPU cost model (`None` on the CPU).
    pub fn gpu_cost_model(&self) -> Option<serde_json::Value> {
        self.backend.gpu_cost_model()
    }

    /// Backend name, e.g. `cpu (2 threads)` or `gpu: <adapter>`.
    pub fn name(&self) -> String {
        self.backend.name()
    }

    /// Adapter description (GPU adapter, or `cpu`).
    pub fn adapter(&self) -> String {
        self.backend.adapter()
    }

    /// Transforms `signals` (`[batch × n]`) at `scales` (samples) with the
    /// wavelet and precision of `kernel` into `out` (`[batch × scales × n]`),
    /// each signal divided by its standard deviation first when `normalize`.
    pub fn transform(
        &mut self,
        kernel: KernelSpec,
        n: usize,
        scales: &[f64],
        signals: &[f32],
        normalize: bool,
        out: &mut [f32],
    ) -> Result<()> {
        let plan = self.planner.plan_for(kernel, n, scales)?;
        self.backend.transform_f32(&plan, signals, normalize, out)
    }

    /// Difference maps of signal pairs of `n` samples at `scales` (wavelet
    /// and precision of `kernel`) and what is kept of them, through the
    /// backend ([`CwtBackend::diff_maps_f32`]).
    pub fn diff_maps(
        &mut self,
        kernel: KernelSpec,
        n: usize,
        scales: &[f64],
        req: &DiffRequest,
    ) -> Result<Vec<DiffMap>> {
        let plan = self.planner.plan_for(kernel, n, scales)?;
        self.backend.diff_maps_f32(&plan, req)
    }

    /// Why the backend left the device for the CPU mid-run, if it did.
    pub fn fell_back(&self) -> Option<String> {
        self.backend.fell_back()
    }

    /// Bytes read back from the device so far (0 on the CPU).
    pub fn bytes_read_back(&self) -> u64 {
        self.backend.bytes_read_back()
    }
}
