//! The differenced kernels the GPU convolves with, and their CPU mirror.
//!
//! MODEL.md §8 takes `coef = −√a · diff(x ∗ h)` and trims it to the centre.
//! Folding the difference and the factor into the kernel once per plan,
//! `g[j] = −√a · (h[j] − h[j−1])` for j = 0 … L (with h[−1] = h[L] = 0),
//! leaves one convolution per row:
//! `out[k] = Σ_j x[k + shift − j] · g[j]`, `shift = ⌊(L − 2)/2⌋ + 1`,
//! x = 0 outside the signal. It is also more accurate in f32 than
//! differencing two large convolution values.

use crate::cwt::gpu::types::ScaleInfo;
use crate::cwt::kernel;
use crate::cwt::{CwtPlan, KernelSpec};
use crate::error::{Error, Result};

/// The differenced kernels of a set of scales, in f64 (for the CPU mirror)
/// and packed for upload (f32 taps plus a [`ScaleInfo`] table). The taps are
/// [`kernel::diff_taps`] of the spec's filters: the same real taps as the
/// CPU plan's [`CwtPlan::taps`], so any real wavelet runs on the GPU
/// unchanged (`shaders/cwt.wgsl` only reads taps).
#[derive(Debug, Clone)]
pub struct DiffKernels {
    /// The wavelet and precision the taps come from.
    pub spec: KernelSpec,
    /// The scales (samples), in the plan's order.
    pub scales: Vec<f64>,
    /// Per scale: its taps g[0 … L] (f64) and its shift.
    pub rows: Vec<(Vec<f64>, usize)>,
    /// Per scale: offset, tap count and shift for the shader.
    pub infos: Vec<ScaleInfo>,
    /// All scales' taps, concatenated, rounded to f32.
    pub packed: Vec<f32>,
}

/// What identifies a set of kernels: the spec and the scales' bit patterns.
pub type KernelKey = (KernelSpec, Vec<u64>);

impl DiffKernels {
    /// Packs per-scale taps `g[0 … L]` (`taps[i]` belongs to `scales[i]`);
    /// the shift of a filter of `L` taps is `⌊L/2⌋`.
    fn from_taps(spec: KernelSpec, scales: &[f64], taps: Vec<Vec<f64>>) -> Result<Self> {
        if scales.is_empty() || scales.len() != taps.len() {
            return Err(Error::invalid(
                "scales",
                scales.len(),
                format!(
                    "need at least one scale and one filter per scale ({} filters)",
                    taps.len()
                ),
            ));
        }
        let mut rows = Vec::with_capacity(scales.len());
        let mut infos = Vec::with_capacity(scales.len());
        let mut packed = Vec::new();
        for (row, (&a, g)) in scales.iter().zip(taps).enumerate() {
            let l = g.len().saturating_sub(1);
            if l < 2 {
                return Err(Error::Unsupported(format!(
                    "scale {a} has a filter of {l} tap(s); at least 2 are needed"
                )));
            }
            let shift = l / 2;
            let offset = u32::try_from(packed.len())
                .map_err(|_| Error::Unsupported("kernel table exceeds 2^32 taps".into()))?;
            infos.push(ScaleInfo {
                offset,
                taps: g.len() as u32,
                shift: shift as u32,
                row: row as u32,
            });
            packed.extend(g.iter().map(|&v| v as f32));
            rows.push((g, shift));
        }
        Ok(DiffKernels {
            spec,
            scales: scales.to_vec(),
            rows,
            infos,
            packed,
        })
    }

    /// The kernels of a plan: its taps ([`CwtPlan::taps`]) and spec.
    pub fn from_plan(plan: &CwtPlan) -> Result<Self> {
        let taps = (0..plan.num_scales())
            .map(|i| plan.taps(i).to_vec())
            .collect();
        Self::from_taps(plan.spec(), plan.scales(), taps)
    }

    /// The kernels of `spec` at `scales`, from [`kernel::filter_for`].
    pub fn from_spec(spec: KernelSpec, scales: &[f64]) -> Result<Self> {
        let taps = scales
            .iter()
            .map(|&a| Ok(kernel::diff_taps(&kernel::filter_for(&spec, a)?, a)))
            .collect::<Result<Vec<_>>>()?;
        Self::from_taps(spec, scales, taps)
    }

    /// [`DiffKernels::from_spec`] of the default spec (morl, precision 12).
    pub fn from_scales(scales: &[f64]) -> Result<Self> {
        Self::from_spec(KernelSpec::default(), scales)
    }

    /// The cache key of these kernels.
    pub fn key(&self) -> KernelKey {
        key_of(self.spec, &self.scales)
    }

    /// Number of scales.
    pub fn len(&self) -> usize {
        self.scales.len()
    }

    /// True when there is no scale.
    pub fn is_empty(&self) -> bool {
        self.scales.is_empty()
    }

    /// CPU mirror of `shaders/cwt.wgsl` for one row, in f64: the §8
    /// coefficients of `x` at scale index `i`, written to `out` (`x.len()` values).
    pub fn mirror_row(&self, i: usize, x: &[f64], out: &mut [f32]) {
        let (g, shift) = &self.rows[i];
        let n = x.len() as isize;
        let shift = *shift as isize;
        for (k, o) in out.iter_mut().enumerate() {
            let base = k as isize + shift;
            // 0 ≤ base − j < n  ⇔  base − n < j ≤ base.
            let j_lo = (base - n + 1).max(0) as usize;
            let j_hi = (base + 1).min(g.len() as isize);
            let mut acc = 0.0;
            if j_hi > j_lo as isize {
                for (j, &gj) in g.iter().enumerate().take(j_hi as usize).skip(j_lo) {
                    acc += x[(base - j as isize) as usize] * gj;
                }
            }
            *o = acc as f32;
        }
    }
}

/// The [`KernelKey`] of `spec` at `scales`.
pub fn key_of(spec: KernelSpec, scales: &[f64]) -> KernelKey {
    (spec, scales.iter().map(|a| a.to_bits()).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mirror_matches_the_naive_transform() {
        let x: Vec<f64> = (0..37)
            .map(|i| (i as f64 * 0.3).sin() + 0.1 * i as f64)
            .collect();
        let scales = [1.0, 1.5, 2.5, 10.0, 40.0];
        let k = DiffKernels::from_scales(&scales).unwrap();
        for (i, &a) in scales.iter().enumerate() {
            let want = kernel::naive_cwt_row(&x, a).unwrap();
            let mut got = vec![0.0; x.len()];
            k.mirror_row(i, &x, &mut got);
            for (g, w) in got.iter().zip(&want) {
                assert!(
                    (*g as f64 - w).abs() <= 1e-6 * w.abs().max(1.0),
                    "scale {a}: {g} vs {w}"
                );
            }
        }
    }
}
