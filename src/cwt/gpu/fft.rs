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
//! pairs and Stockham radix-8/4/2 stages ([`mirror_fft`]) in f64.

use std::sync::Arc;

use realfft::num_complex::Complex;

use crate::cwt::gpu::kernels::DiffKernels;
use crate::cwt::gpu::types::{FftPair, NO_ROW};
use crate::cwt::plan::cost::{self, Model, Sizes};
use crate::cwt::plan::FftGroup;
use crate::error::{Error, Result};

/// The smallest FFT size of the GPU path.
pub const FFT_MIN: usize = 16;
/// The largest FFT size of the GPU path, whatever the adapter allows: at
/// 8192 points each of 256 invocations holds 32 complex values in registers.
pub const FFT_CAP: usize = 8192;
/// Invocations per workgroup of `fft.wgsl` at most.
pub const FFT_WORKGROUP: usize = 256;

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
/// * FFT: 3 per `M·log2 M` (a radix-4 butterfly is 34 flops for 4 points
///   and 2 levels, ≈ 2.1 multiply–adds per point and level, plus one
///   workgroup-memory read and write per point and stage), 6 per block
///   sample (reading the signal spectrum and the pair spectrum, the complex
///   product, the store), 500 per workgroup (launch and two barriers per
///   stage).
pub const STATED_COST: GpuCost = GpuCost {
    direct_per_mac: 1.0,
    direct_per_output: 8.0,
    fft_per_nlogn: 3.0,
    fft_per_sample: 6.0,
    fft_per_call: 500.0,
};

/// The GPU cost model of `cost`: two scales per inverse FFT (packed into
/// one complex inverse), powers of two up to `max_fft`, no factor penalty.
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
    }
}

/// The GPU cost model with the stated constants ([`STATED_COST`]).
pub const fn gpu_model(max_fft: usize) -> Model {
    gpu_model_with(&STATED_COST, max_fft)
}

/// [`gpu_model`] with the default largest size (a 16 KiB workgroup: 2048 points).
pub const GPU_MODEL: Model = gpu_model(2048);

/// The largest FFT size one workgroup holds: a power of two `M` with
/// `8·M ≤ storage_bytes` (one complex f32 per point, in place), between
/// [`FFT_MIN`] and [`FFT_CAP`]; 0 when even [`FFT_MIN`] does not fit.
pub fn max_fft_size(storage_bytes: u32, max_invocations: u32) -> usize {
    let by_memory = storage_bytes as usize / 8;
    if by_memory < FFT_MIN || (max_invocations as usize) < FFT_MIN / 4 {
        return 0;
    }
    let m = 1usize << (usize::BITS - 1 - by_memory.leading_zeros());
    m.min(FFT_CAP)
}

/// Invocations per workgroup of `fft.wgsl` at size `m`: min(256, m/8)
/// (every invocation holds at least one radix-8 butterfly).
pub fn workgroup_size(m: usize) -> usize {
    (m / 8).min(FFT_WORKGROUP)
}

/// Radix-8 stages of a size-`m` FFT: ⌊log2 m / 3⌋.
pub fn radix8_stages(m: usize) -> usize {
    m.trailing_zeros() as usize / 3
}

/// Radix-4 stages after the radix-8 ones: 1 when log2 m mod 3 = 2, else 0
/// (one radix-2 stage follows instead when log2 m mod 3 = 1).
pub fn radix4_stages(m: usize) -> usize {
    usize::from(m.trailing_zeros() % 3 == 2)
}

/// The source of `shaders/fft.wgsl` for FFT size `m` (a power of two,
/// [`FFT_MIN`] … [`FFT_CAP`]): the four TEMPLATE constants replaced.
pub fn shader_source(m: usize) -> Result<String> {
    if !m.is_power_of_two() || !(FFT_MIN..=FFT_CAP).contains(&m) {
        return Err(Error::invalid(
            "FFT size",
            m,
            format!("must be a power of two in {FFT_MIN} … {FFT_CAP}"),
        ));
    }
    let src = include_str!("../../../shaders/fft.wgsl");
    let mut out = String::with_capacity(src.len());
    let mut replaced = 0;
    for line in src.lines() {
        let new = if line.starts_with("const M: u32 =") {
            format!("const M: u32 = {m}u;")
        } else if line.starts_with("const WG: u32 =") {
            format!("const WG: u32 = {}u;", workgroup_size(m))
        } else if line.starts_with("const R8_STAGES: u32 =") {
            format!("const R8_STAGES: u32 = {}u;", radix8_stages(m))
        } else if line.starts_with("const R4_STAGES: u32 =") {
            format!("const R4_STAGES: u32 = {}u;", radix4_stages(m))
        } else {
            out.push_str(line);
            out.push('\n');
            continue;
        };
        replaced += 1;
        out.push_str(&new);
        out.push('\n');
    }
    if replaced != 4 {
        return Err(Error::Backend(format!(
            "shaders/fft.wgsl: found {replaced} of its 4 TEMPLATE constants"
        )));
    }
    Ok(out)
}

/// `e^(−2πi t/m)`, `t = 0 … m − 1`, in f64 (the shader gets it rounded to f32).
pub fn twiddles(m: usize) -> Vec<Complex<f64>> {
    (0..m)
        .map(|t| {
            let a = -2.0 * std::f64::consts::PI * t as f64 / m as f64;
            Complex::new(a.cos(), a.sin())
        })
        .collect()
}

/// CPU mirror of `fft()` in `shaders/fft.wgsl`: the unnormalised FFT of
/// `buf` (a power of two ≥ 8 long) by the same Stockham stages (radix 8,
/// then one radix-4 or radix-2 stage), forward (`e^−`) or inverse (`e^+`),
/// with the table `tw` of [`twiddles`].
pub fn mirror_fft(buf: &mut [Complex<f64>], inverse: bool, tw: &[Complex<f64>]) {
    let m = buf.len();
    debug_assert!(m.is_power_of_two() && m >= 8 && tw.len() == m);
    let w = |t: usize| if inverse { tw[t].conj() } else { tw[t] };
    // v · (∓i) and v · e^(∓2πi/8).
    let rot = |v: Complex<f64>| {
        if inverse {
            Complex::new(-v.im, v.re)
        } else {
            Complex::new(v.im, -v.re)
        }
    };
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let w8 = |v: Complex<f64>| {
        if inverse {
            Complex::new(v.re - v.im, v.re + v.im) * s
        } else {
            Complex::new(v.re + v.im, v.im - v.re) * s
        }
    };
    let dft4 = |b: [Complex<f64>; 4]| {
        let (s02, d02, s13, r13) = (b[0] + b[2], b[0] - b[2], b[1] + b[3], rot(b[1] - b[3]));
        [s02 + s13, d02 + r13, s02 - s13, d02 - r13]
    };
    let mut u = vec![Complex::new(0.0, 0.0); m];
    let mut p = 1;
    let e8 = m / 8;
    for _ in 0..radix8_stages(m) {
        u.copy_from_slice(buf);
        let ts = m / (8 * p);
        for i in 0..e8 {
            let k = i & (p - 1);
            let a: [Complex<f64>; 8] =
                std::array::from_fn(|r| u[i + r * e8] * if r == 0 { tw[0] } else { w(r * k * ts) });
            let e = dft4([a[0], a[2], a[4], a[6]]);
            let o = dft4([a[1], a[3], a[5], a[7]]);
            let om = [o[0], w8(o[1]), rot(o[2]), rot(w8(o[3]))];
            let j = ((i - k) << 3) + k;
            for r in 0..4 {
                buf[j + r * p] = e[r] + om[r];
                buf[j + (r + 4) * p] = e[r] - om[r];
            }
        }
        p *= 8;
    }
    let q = m / 4;
    for _ in 0..radix4_stages(m) {
        u.copy_from_slice(buf);
        let ts = m / (4 * p);
        for i in 0..q {
            let k = i & (p - 1);
            let a0 = u[i];
            let a1 = u[i + q] * w(k * ts);
            let a2 = u[i + 2 * q] * w(2 * k * ts);
            let a3 = u[i + 3 * q] * w(3 * k * ts);
            let (s02, d02, s13, d13) = (a0 + a2, a0 - a2, a1 + a3, a1 - a3);
            let rot = if inverse {
                Complex::new(-d13.im, d13.re)
            } else {
                Complex::new(d13.im, -d13.re)
            };
            let j = ((i - k) << 2) + k;
            buf[j] = s02 + s13;
            buf[j + p] = d02 + rot;
            buf[j + 2 * p] = s02 - s13;
            buf[j + 3 * p] = d02 - rot;
        }
        p *= 4;
    }
    if p != m {
        debug_assert_eq!(2 * p, m);
        u.copy_from_slice(buf);
        for i in 0..m / 2 {
            let a0 = u[i];
            let a1 = u[i + m / 2] * w(i);
            buf[i] = a0 + a1;
            buf[i + m / 2] = a0 - a1;
        }
    }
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

    fn naive_dft(x: &[Complex<f64>], inverse: bool) -> Vec<Complex<f64>> {
        let m = x.len();
        let sign = if inverse { 1.0 } else { -1.0 };
        (0..m)
            .map(|k| {
                x.iter()
                    .enumerate()
                    .fold(Complex::new(0.0, 0.0), |acc, (t, &v)| {
                        let a = sign * 2.0 * std::f64::consts::PI * ((k * t) % m) as f64 / m as f64;
                        acc + v * Complex::new(a.cos(), a.sin())
                    })
            })
            .collect()
    }

    #[test]
    fn mirror_fft_is_the_dft_for_even_and_odd_log2() {
        for m in [8usize, 16, 32, 64, 128, 256, 512, 1024] {
            let x: Vec<Complex<f64>> = (0..m)
                .map(|t| Complex::new((t as f64 * 0.37).sin() + 0.1, (t as f64 * 1.3).cos()))
                .collect();
            let tw = twiddles(m);
            for inverse in [false, true] {
                let want = naive_dft(&x, inverse);
                let mut got = x.clone();
                mirror_fft(&mut got, inverse, &tw);
                let err = got
                    .iter()
                    .zip(&want)
                    .map(|(g, w)| (g - w).norm())
                    .fold(0.0, f64::max);
                assert!(err < 1e-10 * m as f64, "m {m} inverse {inverse}: {err}");
            }
        }
    }

    #[test]
    fn sizes_follow_the_workgroup_memory() {
        assert_eq!(max_fft_size(16384, 256), 2048);
        assert_eq!(max_fft_size(32768, 256), 4096);
        assert_eq!(max_fft_size(20000, 256), 2048);
        assert_eq!(max_fft_size(1 << 20, 1024), FFT_CAP);
        assert_eq!(max_fft_size(64, 256), 0);
        assert_eq!(workgroup_size(16), 2);
        assert_eq!(workgroup_size(4096), 256);
        assert_eq!((radix8_stages(2048), radix4_stages(2048)), (3, 1));
        assert_eq!((radix8_stages(4096), radix4_stages(4096)), (4, 0));
        assert_eq!((radix8_stages(1024), radix4_stages(1024)), (3, 0)); // then radix 2
        for m in [16, 32, 2048, 8192] {
            let s = shader_source(m).unwrap();
            assert!(s.contains(&format!("const M: u32 = {m}u;")));
        }
        assert!(shader_source(24).is_err());
        assert!(shader_source(1 << 14).is_err());
    }

    #[test]
    fn mirror_transform_matches_the_naive_transform() {
        use crate::cwt::kernel;
        // Short scales go direct, long ones by FFT; n = 997 (prime) with
        // 256-point blocks forces overlap-save.
        let scales = [1.0, 2.5, 8.0, 30.0, 31.0, 32.0, 60.0];
        let k = DiffKernels::from_scales(&scales).unwrap();
        for (n, max_fft) in [(997usize, 256usize), (997, 2048), (64, 2048), (5, 16)] {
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
