//! The CPU backend: rayon across (signal, FFT group) and (signal, direct
//! scale) work items, per-thread scratch reused across calls, results written
//! straight into the caller's output rows.
//!
//! Per signal and FFT group: one forward real FFT per block (shared by every
//! scale of the group); per scale and block: a complex multiply by the
//! precomputed kernel spectrum and one inverse real FFT, whose first `P`
//! samples are the output. Direct scales run a register-blocked correlation.
//! The hot loops are compiled twice, plain and with AVX2 + FMA, and the
//! variant is chosen once by a runtime check (a plain `cargo build --release`
//! targets baseline x86-64).

use std::ops::Range;
use std::sync::Mutex;

use rayon::prelude::*;
use realfft::num_complex::Complex;

use super::plan::{CwtPlan, Real, Tables};
use super::CwtBackend;
use crate::error::{Error, Result};

/// Reused buffers of one thread in one precision.
struct Buffers<T> {
    /// One FFT block (real, `M`), also the inverse FFT's output.
    block: Vec<T>,
    /// Forward spectra of every block of the current signal (`blocks × (M/2+1)`).
    spectra: Vec<Complex<T>>,
    /// Spectrum × kernel spectrum (`M/2+1`).
    product: Vec<Complex<T>>,
    /// FFT scratch.
    fft: Vec<Complex<T>>,
    /// Zero-padded signal for direct scales (`N + L`).
    padded: Vec<T>,
}

impl<T> Default for Buffers<T> {
    fn default() -> Self {
        Buffers {
            block: Vec::new(),
            spectra: Vec::new(),
            product: Vec::new(),
            fft: Vec::new(),
            padded: Vec::new(),
        }
    }
}

#[derive(Default)]
struct Scratch {
    f32: Buffers<f32>,
    f64: Buffers<f64>,
}

/// Precisions the CPU backend runs in.
trait CpuReal: Real {
    fn buffers(s: &mut Scratch) -> &mut Buffers<Self>;
}
impl CpuReal for f32 {
    fn buffers(s: &mut Scratch) -> &mut Buffers<f32> {
        &mut s.f32
    }
}
impl CpuReal for f64 {
    fn buffers(s: &mut Scratch) -> &mut Buffers<f64> {
        &mut s.f64
    }
}

/// Instruction-set variant of the hot loops.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Simd {
    Plain,
    #[cfg(target_arch = "x86_64")]
    Avx2Fma,
}

impl Simd {
    fn detect() -> Simd {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            return Simd::Avx2Fma;
        }
        Simd::Plain
    }
}

/// The CPU implementation of [`CwtBackend`]: rayon's global pool, per-thread
/// scratch kept between calls (so repeated transforms allocate only the small
/// work list).
pub struct CpuBackend {
    slots: Vec<Mutex<Scratch>>,
    simd: Simd,
}

impl Default for CpuBackend {
    fn default() -> Self {
        Self::new()
    }
}

impl CpuBackend {
    /// A backend on rayon's global thread pool.
    pub fn new() -> Self {
        let threads = rayon::current_num_threads().max(1);
        CpuBackend {
            slots: (0..threads)
                .map(|_| Mutex::new(Scratch::default()))
                .collect(),
            simd: Simd::detect(),
        }
    }

    fn transform<T: CpuReal>(
        &mut self,
        plan: &CwtPlan,
        signals: &[T],
        normalize: bool,
        out: &mut [T],
    ) -> Result<()> {
        let n = plan.len();
        let ns = plan.num_scales();
        if signals.len() % n != 0 {
            return Err(Error::Input(format!(
                "{} input samples is not a whole number of signals of {n} samples",
                signals.len()
            )));
        }
        let batch = signals.len() / n;
        if out.len() != batch * ns * n {
            return Err(Error::Input(format!(
                "output buffer holds {} values, the transform needs {batch} signals × {ns} scales × {n} samples = {}",
                out.len(),
                batch * ns * n
            )));
        }
        if batch == 0 {
            return Ok(());
        }
        let gains: Vec<T> = signals
            .par_chunks(n)
            .enumerate()
            .map(|(i, x)| gain(i, x, normalize))
            .collect::<Result<_>>()?;
        let tables = plan.tables::<T>();

        // Work list: each item owns the output rows it writes.
        let mut rows: Vec<Option<&mut [T]>> = out.chunks_mut(n).map(Some).collect();
        let mut take = |sig: usize, i: usize| rows[sig * ns + i].take().expect("row used once");
        let threads = rayon::current_num_threads().max(1);
        let groups = plan.groups();
        let items = batch * (groups.len() + plan.direct_scales().len());
        // Split groups by scale when there are too few items to keep every thread busy.
        let split = if items < 4 * threads {
            (4 * threads).div_ceil(items.max(1))
        } else {
            1
        };
        let mut work: Vec<Work<'_, T>> = Vec::with_capacity(items * split);
        for sig in 0..batch {
            for (gi, g) in groups.iter().enumerate() {
                let m = g.members.len();
                let per = m.div_ceil(split.min(m));
                for start in (0..m).step_by(per) {
                    let members = start..(start + per).min(m);
                    let rows = g.members[members.clone()]
                        .iter()
                        .map(|&i| take(sig, i))
                        .collect();
                    work.push(Work::Fft {
                        signal: sig,
                        group: gi,
                        members,
                        rows,
                    });
                }
            }
            for &i in plan.direct_scales() {
                work.push(Work::Direct {
                    signal: sig,
                    scale: i,
                    row: take(sig, i),
                });
            }
        }

        let slots = &self.slots;
        let simd = self.simd;
        work.into_par_iter().try_for_each(|w| {
            let slot = rayon::current_thread_index().unwrap_or(0) % slots.len();
            let mut guard = slots[slot].lock().unwrap_or_else(|p| p.into_inner());
            let bufs = T::buffers(&mut guard);
            match w {
                Work::Fft {
                    signal,
                    group,
                    members,
                    mut rows,
                } => fft_item(
                    plan,
                    tables,
                    simd,
                    bufs,
                    &signals[signal * n..(signal + 1) * n],
                    gains[signal],
                    group,
                    members,
                    &mut rows,
                ),
                Work::Direct { signal, scale, row } => {
                    direct_item(
                        plan,
                        tables,
                        simd,
                        bufs,
                        &signals[signal * n..(signal + 1) * n],
                        gains[signal],
                        scale,
                        row,
                    );
                    Ok(())
                }
            }
        })
    }
}

impl CwtBackend for CpuBackend {
    fn name(&self) -> String {
        format!(
            "cpu ({} threads, {})",
            rayon::current_num_threads(),
            match self.simd {
                Simd::Plain => "scalar",
                #[cfg(target_arch = "x86_64")]
                Simd::Avx2Fma => "avx2+fma",
            }
        )
    }

    fn transform_f32(
        &mut self,
        plan: &CwtPlan,
        signals: &[f32],
        normalize: bool,
        out: &mut [f32],
    ) -> Result<()> {
        self.transform(plan, signals, normalize, out)
    }

    fn transform_f64(
        &mut self,
        plan: &CwtPlan,
        signals: &[f64],
        normalize: bool,
        out: &mut [f64],
    ) -> Result<()> {
        self.transform(plan, signals, normalize, out)
    }
}

/// One unit of parallel work.
enum Work<'a, T> {
    /// Scales `members` (positions in the group's member list) of one FFT group for one signal.
    Fft {
        signal: usize,
        group: usize,
        members: Range<usize>,
        rows: Vec<&'a mut [T]>,
    },
    /// One directly evaluated scale of one signal.
    Direct {
        signal: usize,
        scale: usize,
        row: &'a mut [T],
    },
}

/// Checks a signal and returns the factor it is multiplied by: `1/std`
/// (population standard deviation) with `normalize`, else 1.
fn gain<T: Real>(i: usize, x: &[T], normalize: bool) -> Result<T> {
    if let Some(k) = x.iter().position(|v| !v.is_finite()) {
        return Err(Error::Input(format!(
            "signal {i}, sample {k}: {:?} is not a finite number",
            x[k]
        )));
    }
    if !normalize {
        return Ok(T::one());
    }
    let first = x[0];
    if x.iter().all(|&v| v == first) {
        return Err(Error::Input(format!(
            "signal {i} is constant ({:?} throughout): it cannot be normalised by its standard \
             deviation (turn normalisation off)",
            first
        )));
    }
    let n = x.len() as f64;
    let to = |v: T| v.to_f64().unwrap_or(f64::NAN);
    let mean = x.iter().map(|&v| to(v)).sum::<f64>() / n;
    let var = x.iter().map(|&v| (to(v) - mean).powi(2)).sum::<f64>() / n;
    Ok(T::from_f64(1.0 / var.sqrt()).unwrap_or_else(T::one))
}

/// Fills `block[j] = gain·x[start + j]` (zero outside the signal).
fn load_block<T: Real>(block: &mut [T], x: &[T], start: isize, gain: T) {
    let m = block.len() as isize;
    let n = x.len() as isize;
    let lo = (-start).clamp(0, m) as usize; // first j inside the signal
    let hi = (n - start).clamp(0, m) as usize; // one past the last
    block[..lo].fill(T::zero());
    if hi > lo {
        let src = &x[(start + lo as isize) as usize..(start + hi as isize) as usize];
        for (d, &s) in block[lo..hi].iter_mut().zip(src) {
            *d = s * gain;
        }
        block[hi..].fill(T::zero());
    } else {
        block[lo.max(hi)..].fill(T::zero());
    }
}

#[allow(clippy::too_many_arguments)]
fn fft_item<T: Real>(
    plan: &CwtPlan,
    tables: &Tables<T>,
    simd: Simd,
    bufs: &mut Buffers<T>,
    x: &[T],
    gain: T,
    gi: usize,
    members: Range<usize>,
    rows: &mut [&mut [T]],
) -> Result<()> {
    let g = &plan.groups()[gi];
    let gt = &tables.groups[gi];
    let n = plan.len();
    let m = g.size;
    let h = m / 2 + 1;
    let zero = Complex::new(T::zero(), T::zero());
    bufs.block.resize(m, T::zero());
    bufs.spectra.resize(g.blocks * h, zero);
    bufs.product.resize(h, zero);
    bufs.fft.resize(gt.scratch_len, zero);
    let fft_err = |e: realfft::FftError| Error::Backend(format!("FFT of size {m}: {e}"));
    for (blk, spec) in bufs.spectra.chunks_exact_mut(h).enumerate() {
        let start = (blk * g.block_outputs) as isize - g.lead as isize;
        load_block(&mut bufs.block, x, start, gain);
        gt.forward
            .process_with_scratch(&mut bufs.block, spec, &mut bufs.fft)
            .map_err(fft_err)?;
    }
    for (pos, row) in members.zip(rows.iter_mut()) {
        let kspec = &gt.spectra[pos * h..(pos + 1) * h];
        for (blk, spec) in bufs.spectra.chunks_exact(h).enumerate() {
            complex_mul(simd, spec, kspec, &mut bufs.product);
            // DC and Nyquist are real up to rounding; realfft insists on exact zeros.
            bufs.product[0].im = T::zero();
            bufs.product[h - 1].im = T::zero();
            gt.inverse
                .process_with_scratch(&mut bufs.product, &mut bufs.block, &mut bufs.fft)
                .map_err(fft_err)?;
            let b0 = blk * g.block_outputs;
            let count = g.block_outputs.min(n - b0);
            row[b0..b0 + count].copy_from_slice(&bufs.block[..count]);
        }
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn direct_item<T: Real>(
    plan: &CwtPlan,
    tables: &Tables<T>,
    simd: Simd,
    bufs: &mut Buffers<T>,
    x: &[T],
    gain: T,
    scale: usize,
    row: &mut [T],
) {
    let w = &tables.direct_taps[scale];
    let l = w.len() - 1; // filter length L
    let lead = l - plan.offset(scale); // ⌈L/2⌉ zeros before the signal
    let n = x.len();
    bufs.padded.resize(n + l, T::zero());
    load_block(&mut bufs.padded, x, -(lead as isize), gain);
    correlate(simd, &bufs.padded, w, row);
}

/// `out[b] = Σ_j w[j]·xp[b + j]` (needs `xp.len() ≥ out.len() + w.len() − 1`).
fn correlate<T: Real>(simd: Simd, xp: &[T], w: &[T], out: &mut [T]) {
    assert!(xp.len() + 1 >= out.len() + w.len());
    let wide = std::mem::size_of::<T>() == 4;
    match simd {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the CPU supports AVX2 and FMA (checked by `Simd::detect`).
        Simd::Avx2Fma => unsafe {
            if wide {
                correlate_avx2::<T, 64>(xp, w, out)
            } else {
                correlate_avx2::<T, 32>(xp, w, out)
            }
        },
        Simd::Plain => {
            if wide {
                correlate_impl::<T, false, 32>(xp, w, out)
            } else {
                correlate_impl::<T, false, 16>(xp, w, out)
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn correlate_avx2<T: Real, const B: usize>(xp: &[T], w: &[T], out: &mut [T]) {
    correlate_impl::<T, true, B>(xp, w, out)
}

/// Register-blocked correlation: `B` outputs accumulate in registers while
/// the taps stream past.
#[inline(always)]
fn correlate_impl<T: Real, const FMA: bool, const B: usize>(xp: &[T], w: &[T], out: &mut [T]) {
    let n = out.len();
    let mut b = 0;
    while b + B <= n {
        let mut acc = [T::zero(); B];
        for (j, &wj) in w.iter().enumerate() {
            let xs: &[T; B] = xp[b + j..b + j + B].try_into().expect("block of B");
            for t in 0..B {
                acc[t] = if FMA {
                    wj.mul_add(xs[t], acc[t])
                } else {
                    acc[t] + wj * xs[t]
                };
            }
        }
        out[b..b + B].copy_from_slice(&acc);
        b += B;
    }
    for (bb, o) in out.iter_mut().enumerate().skip(b) {
        let mut acc = T::zero();
        for (j, &wj) in w.iter().enumerate() {
            acc = acc + wj * xp[bb + j];
        }
        *o = acc;
    }
}

/// `out[k] = a[k]·b[k]` (complex).
fn complex_mul<T: Real>(simd: Simd, a: &[Complex<T>], b: &[Complex<T>], out: &mut [Complex<T>]) {
    match simd {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the CPU supports AVX2 and FMA (checked by `Simd::detect`).
        Simd::Avx2Fma => unsafe { complex_mul_avx2(a, b, out) },
        Simd::Plain => complex_mul_impl(a, b, out),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn complex_mul_avx2<T: Real>(a: &[Complex<T>], b: &[Complex<T>], out: &mut [Complex<T>]) {
    complex_mul_impl(a, b, out)
}

#[inline(always)]
fn complex_mul_impl<T: Real>(a: &[Complex<T>], b: &[Complex<T>], out: &mut [Complex<T>]) {
    for ((o, x), y) in out.iter_mut().zip(a).zip(b) {
        *o = Complex::new(x.re * y.re - x.im * y.im, x.re * y.im + x.im * y.re);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cwt::kernel::naive_cwt_row;

    fn check(n: usize, scales: &[f64]) {
        let x: Vec<f64> = (0..n)
            .map(|i| (i as f64 * 0.37).sin() + 0.3 * (i as f64 * 1.9).cos())
            .collect();
        let plan = CwtPlan::new(n, scales).unwrap();
        let mut out = vec![0.0; scales.len() * n];
        CpuBackend::new()
            .transform_f64(&plan, &x, false, &mut out)
            .unwrap();
        for (i, &a) in scales.iter().enumerate() {
            let want = naive_cwt_row(&x, a).unwrap();
            let got = &out[i * n..(i + 1) * n];
            let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
            let err = want
                .iter()
                .zip(got)
                .fold(0.0f64, |m, (w, g)| m.max((w - g).abs()));
            assert!(
                err <= 1e-11 * scale,
                "n {n} scale {a} ({:?}): err {err} vs max {scale}",
                plan.method(i)
            );
        }
    }

    #[test]
    fn matches_naive_small() {
        check(37, &[1.0, 2.5, 10.0, 40.0]);
        check(1, &[1.0, 3.0]);
        check(2, &[0.0625, 1.0, 100.0]);
        check(1000, &[1.0, 1.5, 7.3, 30.0, 90.0]);
    }

    #[test]
    fn matches_naive_bench_scales() {
        let scales = crate::cwt::bench_scales(16).unwrap();
        check(1024, &scales);
        check(3001, &scales);
    }

    #[test]
    fn direct_path_matches_naive() {
        let n = 300;
        let x: Vec<f64> = (0..n).map(|i| ((i * 7919) % 101) as f64 - 50.0).collect();
        let plan = CwtPlan::new(n, &[2.0]).unwrap();
        let mut bufs = Buffers::<f64>::default();
        let mut row = vec![0.0; n];
        // Force the direct path regardless of the plan's choice.
        let w: Vec<f64> = plan.taps(0).iter().rev().copied().collect();
        let lead = plan.kernel(0).len() - plan.offset(0);
        bufs.padded.resize(n + plan.kernel(0).len(), 0.0);
        load_block(&mut bufs.padded, &x, -(lead as isize), 1.0);
        for simd in [Simd::Plain, Simd::detect()] {
            correlate(simd, &bufs.padded, &w, &mut row);
            let want = naive_cwt_row(&x, 2.0).unwrap();
            for (a, b) in row.iter().zip(&want) {
                assert!((a - b).abs() < 1e-10 * 50.0);
            }
        }
    }

    #[test]
    fn errors_name_the_signal() {
        let plan = CwtPlan::new(4, &[1.0]).unwrap();
        let mut out = vec![0.0f32; 8];
        let mut be = CpuBackend::new();
        let e = be
            .transform_f32(
                &plan,
                &[1.0, 2.0, 3.0, 4.0, 1.0, f32::NAN, 0.0, 0.0],
                true,
                &mut out,
            )
            .unwrap_err();
        assert!(e.to_string().contains("signal 1, sample 1"), "{e}");
        let e = be
            .transform_f32(
                &plan,
                &[1.0, 2.0, 3.0, 4.0, 5.0, 5.0, 5.0, 5.0],
                true,
                &mut out,
            )
            .unwrap_err();
        assert!(e.to_string().contains("signal 1 is constant"), "{e}");
        assert!(be
            .transform_f32(&plan, &[5.0, 5.0, 5.0, 5.0], false, &mut out[..4])
            .is_ok());
        assert!(be.transform_f32(&plan, &[1.0; 5], false, &mut out).is_err());
        assert!(be.transform_f32(&plan, &[1.0; 4], false, &mut out).is_err());
    }
}
