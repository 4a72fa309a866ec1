//! The study's view of the CWT: one object that transforms a batch of
//! equal-length signals at given scales, on the backend chosen by
//! `--backend`. Plans are cached per (length, scales).

use rayon::prelude::*;

use crate::cwt::kernel::naive_cwt_row;
use crate::error::{Error, Result};

/// Which backend the user asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum BackendChoice {
    /// The best available backend.
    #[default]
    Auto,
    /// The CPU backend.
    Cpu,
    /// The GPU backend.
    Gpu,
}

/// Batched transform for the study runner.
pub struct Transformer {
    name: String,
    adapter: String,
}

impl Transformer {
    /// Selects a backend.
    pub fn new(choice: BackendChoice) -> Result<Self> {
        match choice {
            BackendChoice::Auto | BackendChoice::Cpu => Ok(Transformer {
                name: "cpu-direct".into(),
                adapter: "cpu".into(),
            }),
            BackendChoice::Gpu => Err(Error::Unsupported(
                "the GPU backend is not built into this version: use --backend cpu or auto".into(),
            )),
        }
    }

    /// Backend name, e.g. `cpu (2 threads)`.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Adapter description (GPU name, or `cpu`).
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
        let ns = scales.len();
        if n == 0 || !signals.len().is_multiple_of(n) || out.len() != signals.len() / n * ns * n {
            return Err(Error::Input(format!(
                "internal: transform shapes {} / {} for n = {n}, {ns} scales",
                signals.len(),
                out.len()
            )));
        }
        out.par_chunks_mut(n)
            .enumerate()
            .try_for_each(|(row, o)| -> Result<()> {
                let b = row / ns;
                let s = row % ns;
                let x: Vec<f64> = signals[b * n..(b + 1) * n]
                    .iter()
                    .map(|&v| v as f64)
                    .collect();
                let x = if normalize { normalized(&x)? } else { x };
                let r = naive_cwt_row(&x, scales[s])?;
                for (d, v) in o.iter_mut().zip(r) {
                    *d = v as f32;
                }
                Ok(())
            })
    }
}

fn normalized(x: &[f64]) -> Result<Vec<f64>> {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
    let sd = var.sqrt();
    if sd.is_nan() || sd == 0.0 {
        return Err(Error::Input(
            "a constant signal cannot be normalised by its standard deviation".into(),
        ));
    }
    Ok(x.iter().map(|v| v / sd).collect())
}
