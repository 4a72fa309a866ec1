//! The study's view of the CWT: one object that transforms a batch of
//! equal-length signals at given scales on the backend chosen by
//! `--backend` ([`crate::cwt::CwtBackend`]), with plans cached per
//! (length, scales) by a [`CwtPlanner`].
//!
//! `auto` in a study means: a *hardware* GPU adapter when one exists, else
//! the CPU backend. (A software adapter such as llvmpipe is slower than the
//! CPU backend on the same cores, so a study does not pick it by itself;
//! `--backend gpu` still uses whatever adapter wgpu offers.)

use crate::cwt::gpu::GpuBackend;
use crate::cwt::{select_backend, CpuBackend, CwtBackend, CwtPlanner};
use crate::error::Result;

/// Which backend the user asked for (`--backend auto|cpu|gpu`).
pub use crate::cwt::BackendKind as BackendChoice;

/// Batched transform for the study runner.
pub struct Transformer {
    backend: Box<dyn CwtBackend>,
    planner: CwtPlanner,
    adapter: String,
}

impl Transformer {
    /// Selects a backend (see the module docs for `auto`).
    pub fn new(choice: BackendChoice) -> Result<Self> {
        let (backend, adapter): (Box<dyn CwtBackend>, String) = match choice {
            BackendChoice::Cpu => (Box::new(CpuBackend::new()), "cpu".into()),
            BackendChoice::Gpu => {
                let g = GpuBackend::new()?;
                let a = g.adapter().to_string();
                (Box::new(g), a)
            }
            // Only a hardware adapter is opened: probing for it opens no device.
            BackendChoice::Auto => match crate::cwt::gpu::preferred_adapter() {
                Some(a) if !a.software => match GpuBackend::try_new() {
                    Ok(Some(g)) => {
                        let a = g.adapter().to_string();
                        (Box::new(g), a)
                    }
                    _ => (select_backend(BackendChoice::Cpu)?, "cpu".into()),
                },
                _ => (select_backend(BackendChoice::Cpu)?, "cpu".into()),
            },
        };
        Ok(Transformer {
            backend,
            planner: CwtPlanner::new(),
            adapter,
        })
    }

    /// Backend name, e.g. `cpu (2 threads)` or `gpu: <adapter>`.
    pub fn name(&self) -> String {
        self.backend.name()
    }

    /// Adapter description (GPU adapter, or `cpu`).
    pub fn adapter(&self) -> &str {
        &self.adapter
    }

    /// Transforms `signals` (`[batch × n]`) at `scales` (samples) into `out`
    /// (`[batch × scales × n]`), each signal divided by its standard deviation
    /// first when `normalize`.
    pub fn transform(
        &mut self,
        n: usize,
        scales: &[f64],
        signals: &[f32],
        normalize: bool,
        out: &mut [f32],
    ) -> Result<()> {
        let plan = self.planner.plan(n, scales)?;
        self.backend.transform_f32(&plan, signals, normalize, out)
    }
}
