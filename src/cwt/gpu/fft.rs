//! The GPU planner and the FFT path of `shaders/fft.wgsl`, with its CPU mirror.
//!
//! # Per-scale choice
//! [`DevicePlan::new`] chooses for every scale between the direct kernel
//! (`shaders/cwt.wgsl`) and an FFT group, with the CPU planner's grouping
//! ([`cost::choose_with`]) under the GPU's own stated model
//! [`GPU_MODEL`] and FFT sizes limited to powers of two that fit one
//! workgroup's memory ([`max_fft_size`], from the adapter's
//! `max_compute_workgroup_storage_size`). Signals longer than that block run
//! by overlap-save, exactly as the CPU planner's groups do. The choice
//! depends only on (filter lengths, signal length, the adapter's limit):
//! never on a timing, so results are reproducible on one adapter.
//!
//! # The FFT path
//! Per group of size `M`: one forward FFT per (signal, block), then one
//! inverse FFT per (pair of scales, signal, block) of `X · (Ka + i·Kb)`:
//! both results are real, so the real part is scale a's block and the
//! imaginary part scale b's. `Ka` is the spectrum of scale a's taps placed
//! as in [`crate::cwt::plan`] (rotated by the group's lead; for a single
//! block, taps that never meet a sample dropped), divided by `M`, computed
//! in f64 on the host and cached on the device with the plan.
//!
//! [`DevicePlan::mirror_transform`] is the CPU mirror: the same blocks,
//! pairs and Stockham stages ([`fft_stages::mirror_fft`]) in f64.

use std::sync::Arc;

use realfft::num_complex::Complex;

use crate::cwt::gpu::fft_stages::{self, mirror_fft, twiddles};
use crate::cwt::gpu::kernels::DiffKernels;
use crate::cwt::gpu::types::{FftPair, NO_ROW};
use crate::cwt::plan::cost::{self, Model, Sizes};
use crate::cwt::plan::FftGroup;
use crate::error::{Error, Result};

/// The smallest FFT size of the GPU path.
pub const FFT_MIN: usize = 16;
/// The largest FFT size of the GPU path, whatever the adapter allows: at
/// 8192 points each of 256 invocations holds 32 complex values in registers
/// ([`fft_stages::Schedule`]).
pub const FFT_CAP: usize = 8192;
/// The five constants of the GPU cost model ([`gpu_model_with`]), each a
/// time in one unit common to all five: multiply–adds of the direct
/// kernel for the stated [`STATED_COST`], nanoseconds on the adapter for a
/// calibration ([`crate::cwt::gpu::calibration`]). Only their ratios
/// matter to the choice.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GpuCost {
    /// Direct kernel: per filter tap and output.
    pub direct_per_mac: f64,
    /// Direct kernel: per output (staging the signal segment, the store).
    pub direct_per_output: f64,
    /// FFT: per `M·log2 M` of one forward or inverse FFT.
    pub fft_per_nlogn: f64,
    /// FFT: per block sample (spectrum reads, complex product, store).
    pub fft_per_sample: f64,
    /// FFT: per workgroup (launch, barriers).
    pub fft_per_call: f64,
}

/// The stated GPU constants, in units of one f32 multiply–add of the direct
/// kernel (estimates from operation counts, not timings):
/// * direct: 1 per tap and output, plus 8 per output (staging the signal
///   segment and the store, `cwt.wgsl`);
/// * FFT: 3 per `M·log2 M` (a radix-2 register butterfly of
///   [`fft_stages`] is 10 flops for 2 points and one level, ≈ 2.5
///   multiply–adds per point and level, plus a workgroup-memory write and
///   read per point at each of the one to three stage boundaries), 6 per block
///   sample (reading the signal spectrum and the pair spectrum, the complex
///   product, the store), 500 per workgroup (launch and the barriers
///   between stages).
pub const STATED_COST: GpuCost = GpuCost {
    direct_per_mac: 1.0,
    direct_per_output: 8.0,
    fft_per_nlogn: 3.0,
    fft_per_sample: 6.0,
    fft_per_call: 500.0,
};

/// The GPU cost model of `cost`: two scales per inverse FFT (packed into
/// one complex inverse), powers of two up to `max_fft`, no factor penalty,
/// overlap-save blocks down to one point longer than the filter (the
/// model weighs the blocks; the workgroup caps M).
pub const fn gpu_model_with(cost: &GpuCost, max_fft: usize) -> Model {
    Model {
        direct_per_mac: cost.direct_per_mac,
        direct_per_output: cost.direct_per_output,
        fft_per_nlogn: cost.fft_per_nlogn,
        fft_per_sample: cost.fft_per_sample,
        fft_per_call: cost.fft_per_call,
        scales_per_inverse: 2,
        factor_penalty: false,
        sizes: Sizes::PowersOfTwoUpTo(max_fft),
        block_factor: 1,
    }
}

/// The GPU cost model with the stated constants ([`STATED_COST`]).
pub const fn gpu_model(max_fft: usize) -> Model {
    gpu_model_with(&STATED_COST, max_fft)
}

/// [`gpu_model`] with the default largest size (a 16 KiB workgroup: 2048 points).
pub const GPU_MODEL: Model = gpu_model(2048);

/// The largest FFT size one workgroup holds: a power of two `M` with
/// `8·M ≤ storage_bytes` (one complex f32 per point, in place) whose
/// workgroup ([`fft_stages::Schedule::workgroup`]) is at most
/// `max_invocations`, between [`FFT_MIN`] and [`FFT_CAP`]; 0 when even
/// [`FFT_MIN`] does not fit.
pub fn max_fft_size(storage_bytes: u32, max_invocations: u32) -> usize {
    let mut m = FFT_CAP;
    while m >= FFT_MIN {
        if 8 * m <= storage_bytes as usize
            && fft_stages::Schedule::new(m).workgroup() <= max_invocations as usize
        {
            return m;
        }
        m /= 2;
    }
    0
}

/// The size of the committed instance in `shaders/fft.wgsl` (the one naga
/// and readers see in the file).
pub const FILE_INSTANCE: usize = 64;

/// The source of `shaders/fft.wgsl` for FFT size `m` (a power of two,
/// [`FFT_MIN`] … [`FFT_CAP`]): its generated part replaced by
/// [`fft_stages::generated_wgsl`]`(m)` and its loops over registers
/// unrolled ([`fft_stages::unroll_register_loops`]).
pub fn shader_source(m: usize) -> Result<String> {
    if !m.is_power_of_two() || !(FFT_MIN..=FFT_CAP).contains(&m) {
        return Err(Error::invalid(
            "FFT size",
            m,
            format!("must be a power of two in {FFT_MIN} … {FFT_CAP}"),
        ));
    }
    let src = with_generated(include_str!("../../../shaders/fft.wgsl"), m)?;
    fft_stages::unroll_register_loops(&src, fft_stages::Schedule::new(m).per_invocation())
}

/// `src` with its generated part replaced by the one of size `m`.
fn with_generated(src: &str, m: usize) -> Result<String> {
    let missing = || {
        Error::Backend(format!(
            "shaders/fft.wgsl: no `{}` … `{}` part",
            fft_stages::GENERATED_BEGIN,
            fft_stages::GENERATED_END
        ))
    };
    let begin = src.find(fft_stages::GENERATED_BEGIN).ok_or_else(missing)?;
    let end = src[begin..]
        .find(fft_stages::GENERATED_END)
        .map(|e| begin + e + fft_stages::GENERATED_END.len() + 1)
        .ok_or_else(missing)?;
    Ok(format!(
        "{}{}{}",
        &src[..begin],
        fft_stages::generated_wgsl(m),
        &src[end.min(src.len())..]
    ))
}

/// One FFT group on the device: its geometry, its pairs and their packed spectra.
#[derive(Debug, Clone)]
pub struct DeviceGroup {
    /// Size, lead, outputs per block, blocks and members (sorted by filter
    /// length), as the CPU planner's groups.
    pub group: FftGroup,
    /// Pairs of plan rows (a, b) sharing one inverse FFT; b is `None` for
    /// the last one of an odd group.
    pub pairs: Vec<(usize, Option<usize>)>,
    /// Per pair, `M` values `(Ka[k] + i·Kb[k])` in f64 (Kb = 0 without b).
    pub spectra: Vec<Complex<f64>>,
    /// The twiddle table of size `M` ([`twiddles`]).
    pub twiddles: Vec<Complex<f64>>,
}

impl DeviceGroup {
    /// The pair table for the shader (spectrum offsets in complex values).
    pub fn pair_table(&self) -> Vec<FftPair> {
        let m = self.group.size;
        self.pairs
            .iter()
            .enumerate()
            .map(|(p, &(a, b))| FftPair {
                spectrum: (p * m) as u32,
                row_a: a as u32,
                row_b: b.map_or(NO_ROW, |b| b as u32),
                _pad: 0,
            })
            .collect()
    }

    /// Bytes of one signal's block spectra (`blocks · M` complex f32).
    pub fn spectrum_bytes_per_signal(&self) -> u64 {
        (self.group.blocks * self.group.size * 8) as u64
    }
}

/// How the device evaluates one set of kernels on signals of one length.
#[derive(Debug, Clone)]
pub struct DevicePlan {
    /// Samples per signal.
    pub n: usize,
    /// The largest FFT size the adapter allowed (0: no FFT path).
    pub max_fft: usize,
    /// Plan rows evaluated by the direct kernel, ascending.
    pub direct: Vec<usize>,
    /// The FFT groups.
    pub groups: Vec<DeviceGroup>,
}

/// One line of `driveby bench cwt --backend gpu`'s method report.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MethodGroup {
    /// "direct" or "fft".
    pub method: &'static str,
    /// Scales in the group.
    pub scales: usize,
    /// Shortest and longest filter (taps L) in the group.
    pub filter_taps: (usize, usize),
    /// FFT size M (0 for direct).
    pub fft_size: usize,
    /// Blocks per signal (1: single block; 0 for direct).
    pub blocks: usize,
}

impl DevicePlan {
    /// The device plan of `kernels` on signals of `n` samples with FFT
    /// sizes up to `max_fft` (0 or below [`FFT_MIN`]: everything direct),
    /// chosen with the stated constants.
    pub fn new(kernels: &DiffKernels, n: usize, max_fft: usize) -> Result<Self> {
        Self::with_cost(kernels, n, max_fft, &STATED_COST)
    }

    /// [`new`](Self::new), chosen with the constants `cost` (a calibration's).
    pub fn with_cost(
        kernels: &DiffKernels,
        n: usize,
        max_fft: usize,
        constants: &GpuCost,
    ) -> Result<Self> {
        if n == 0 {
            return Err(Error::Input("empty signal".into()));
        }
        // Filter length L = taps − 1.
        let lens: Vec<usize> = kernels.rows.iter().map(|(g, _)| g.len() - 1).collect();
        if max_fft < FFT_MIN {
            return Ok(DevicePlan {
                n,
                max_fft: 0,
                direct: (0..lens.len()).collect(),
                groups: Vec::new(),
            });
        }
        let (groups, direct) = cost::choose_with(&gpu_model_with(constants, max_fft), n, &lens);
        let mut planner = rustfft::FftPlanner::<f64>::new();
        let groups = groups
            .into_iter()
            .map(|g| {
                let m = g.size;
                let fft = planner.plan_fft_forward(m);
                let spectrum = |i: usize| -> Vec<Complex<f64>> {
                    let (taps, s) = &kernels.rows[i];
                    let mut buf = vec![Complex::new(0.0, 0.0); m];
                    let (n, s, a) = (n as isize, *s as isize, g.lead as isize);
                    for (k, &ek) in taps.iter().enumerate() {
                        let d = k as isize - s;
                        if g.single_block && (d <= -n || d >= n) {
                            continue; // never meets a sample
                        }
                        buf[(d - a).rem_euclid(m as isize) as usize].re = ek / m as f64;
                    }
                    fft.process(&mut buf);
                    buf
                };
                let pairs: Vec<(usize, Option<usize>)> = g
                    .members
                    .chunks(2)
                    .map(|c| (c[0], c.get(1).copied()))
                    .collect();
                let mut spectra = Vec::with_capacity(pairs.len() * m);
                for &(a, b) in &pairs {
                    let ka = spectrum(a);
                    match b {
                        Some(b) => {
                            let kb = spectrum(b);
                            let i = Complex::new(0.0, 1.0);
                            spectra.extend(ka.iter().zip(&kb).map(|(x, y)| x + i * y));
                        }
                        None => spectra.extend(ka),
                    }
                }
                DeviceGroup {
                    twiddles: twiddles(m),
                    group: g,
                    pairs,
                    spectra,
                }
            })
            .collect();
        Ok(DevicePlan {
            n,
            max_fft,
            direct,
            groups,
        })
    }

    /// The model's time for one signal through this plan under `constants`:
    /// (its direct scales, its FFT groups), in the constants' unit.
    pub fn modelled_time(&self, kernels: &DiffKernels, constants: &GpuCost) -> (f64, f64) {
        let model = gpu_model_with(constants, self.max_fft);
        let direct = self
            .direct
            .iter()
            .map(|&i| model.direct(self.n, kernels.rows[i].0.len() - 1))
            .sum();
        let fft = self
            .groups
            .iter()
            .map(|g| model.group(g.group.size, g.group.blocks, g.group.members.len()))
            .sum();
        (direct, fft)
    }

    /// The method report, one line per group (direct scales first).
    pub fn methods(&self, kernels: &DiffKernels) -> Vec<MethodGroup> {
        let taps = |rows: &mut dyn Iterator<Item = usize>| {
            rows.map(|i| kernels.rows[i].0.len() - 1)
                .fold((usize::MAX, 0), |(lo, hi), l| (lo.min(l), hi.max(l)))
        };
        let mut out = Vec::new();
        if !self.direct.is_empty() {
            out.push(MethodGroup {
                method: "direct",
                scales: self.direct.len(),
                filter_taps: taps(&mut self.direct.iter().copied()),
                fft_size: 0,
                blocks: 0,
            });
        }
        for g in &self.groups {
            out.push(MethodGroup {
                method: "fft",
                scales: g.group.members.len(),
                filter_taps: taps(&mut g.group.members.iter().copied()),
                fft_size: g.group.size,
                blocks: g.group.blocks,
            });
        }
        out
    }

    /// CPU mirror of the device transform of one (prepared) signal `x`
    /// (`n` samples): every row of `kernels`, `[scale][n]`, into `out`. Direct
    /// rows by [`DiffKernels::mirror_row`]; FFT rows block by block, pair by
    /// pair, with [`mirror_fft`] in f64, as `fft.wgsl` does in f32.
    pub fn mirror_transform(&self, kernels: &DiffKernels, x: &[f64], out: &mut [f32]) {
        let n = self.n;
        debug_assert_eq!(x.len(), n);
        for &i in &self.direct {
            kernels.mirror_row(i, x, &mut out[i * n..(i + 1) * n]);
        }
        for g in &self.groups {
            let (m, p, lead) = (g.group.size, g.group.block_outputs, g.group.lead);
            let mut xb = vec![Complex::new(0.0, 0.0); m];
            let mut z = vec![Complex::new(0.0, 0.0); m];
            for block in 0..g.group.blocks {
                let start = (block * p) as isize - lead as isize;
                for (t, v) in xb.iter_mut().enumerate() {
                    let xi = start + t as isize;
                    *v = if xi >= 0 && (xi as usize) < n {
                        Complex::new(x[xi as usize], 0.0)
                    } else {
                        Complex::new(0.0, 0.0)
                    };
                }
                mirror_fft(&mut xb, false, &g.twiddles);
                for (pi, &(a, b)) in g.pairs.iter().enumerate() {
                    let c = &g.spectra[pi * m..(pi + 1) * m];
                    z.iter_mut()
                        .zip(xb.iter().zip(c))
                        .for_each(|(z, (x, c))| *z = x * c);
                    mirror_fft(&mut z, true, &g.twiddles);
                    for (t, zt) in z.iter().enumerate().take(p) {
                        let s = block * p + t;
                        if s >= n {
                            break;
                        }
                        out[a * n + s] = zt.re as f32;
                        if let Some(b) = b {
                            out[b * n + s] = zt.im as f32;
                        }
                    }
                }
            }
        }
    }
}

/// A device plan shared between the backend and its callers.
pub type SharedPlan = Arc<DevicePlan>;

#[cfg(test)]
mod tests {
    use super::*;

    /// The generated part committed in `shaders/fft.wgsl` is what
    /// `generated_wgsl` writes for [`FILE_INSTANCE`]. With
    /// `DRIVEBY_REGENERATE_SHADERS=1` the test rewrites it instead.
    #[test]
    fn the_committed_instance_is_generated() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/shaders/fft.wgsl");
        let file = std::fs::read_to_string(path).unwrap();
        let want = with_generated(&file, FILE_INSTANCE).unwrap();
        if file != want && std::env::var_os("DRIVEBY_REGENERATE_SHADERS").is_some() {
            std::fs::write(path, &want).unwrap();
            return;
        }
        assert!(
            file == want,
            "shaders/fft.wgsl's generated part is stale: run \
             DRIVEBY_REGENERATE_SHADERS=1 cargo test --lib the_committed_instance_is_generated"
        );
    }

    #[test]
    fn sizes_follow_the_workgroup_memory() {
        assert_eq!(max_fft_size(16384, 256), 2048);
        assert_eq!(max_fft_size(32768, 256), 4096);
        assert_eq!(max_fft_size(20000, 256), 2048);
        assert_eq!(max_fft_size(1 << 20, 1024), FFT_CAP);
        assert_eq!(max_fft_size(64, 256), 0);
        // 8192 and 4096 points need 256 invocations, 2048 only 128.
        assert_eq!(max_fft_size(1 << 20, 128), 2048);
        assert_eq!(max_fft_size(1 << 20, 3), 0);
        for m in [16, 32, 2048, 8192] {
            let s = shader_source(m).unwrap();
            assert!(s.contains(&format!("const M: u32 = {m}u;")));
            assert_eq!(s.matches("const M: u32").count(), 1);
            // Every loop over registers unrolled, one block per register.
            assert!(!s.contains(fft_stages::REGISTER_LOOP));
            let rv = fft_stages::Schedule::new(m).per_invocation();
            assert_eq!(s.matches(&format!("let v = {}u;", rv - 1)).count(), 4);
            assert_eq!(s.matches(&format!("let v = {rv}u;")).count(), 0);
        }
        assert!(shader_source(24).is_err());
        assert!(shader_source(1 << 14).is_err());
    }

    /// A filter longer than half the largest block still runs by FFT, in
    /// blocks of fewer outputs than taps (`block_factor` 1), where the
    /// model finds that cheaper than direct: a filter of length L = 2601
    /// in 4096-point blocks (P = 1495) on a long signal.
    #[test]
    fn long_filters_use_short_blocks_on_the_gpu() {
        let k = DiffKernels::from_scales(&[162.5]).unwrap();
        let l = k.rows[0].0.len() - 1;
        assert!(l > 2048 && l < 4096, "{l}");
        let plan = DevicePlan::new(&k, 16384, 4096).unwrap();
        assert!(plan.direct.is_empty(), "{:?}", plan.methods(&k));
        let g = &plan.groups[0].group;
        assert_eq!((g.size, g.block_outputs), (4096, 4096 - l));
        assert!(g.blocks > 1 && g.block_outputs < l);
        // The CPU planner keeps blocks of at least twice the filter.
        let (groups, _) = cost::choose(16384, &[l]);
        assert!(groups
            .iter()
            .all(|g| g.single_block || g.size >= 2 * (l + 1)));
    }

    #[test]
    fn mirror_transform_matches_the_naive_transform() {
        use crate::cwt::kernel;
        // Short scales go direct, long ones by FFT; n = 997 (prime) with
        // 256-point blocks forces overlap-save.
        let scales = [1.0, 2.5, 8.0, 30.0, 31.0, 32.0, 60.0];
        let k = DiffKernels::from_scales(&scales).unwrap();
        for (n, max_fft) in [
            (997usize, 256usize),
            (997, 2048),
            (64, 2048),
            (5, 16),
            (997, 128),
        ] {
            let x: Vec<f64> = (0..n)
                .map(|i| (i as f64 * 0.21).sin() + ((i * 7919) % 13) as f64 * 0.05)
                .collect();
            let plan = DevicePlan::new(&k, n, max_fft).unwrap();
            let mut got = vec![0.0f32; scales.len() * n];
            plan.mirror_transform(&k, &x, &mut got);
            for (i, &a) in scales.iter().enumerate() {
                let want = kernel::naive_cwt_row(&x, a).unwrap();
                let peak = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                for (g, w) in got[i * n..(i + 1) * n].iter().zip(&want) {
                    // f32 output rounding only: the mirror computes in f64.
                    assert!(
                        (*g as f64 - w).abs() <= 1e-6 * peak.max(1e-3),
                        "n {n} max_fft {max_fft} scale {a}: {g} vs {w}"
                    );
                }
            }
        }
    }
}
