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

use super::plan::{paired_len, to_paired, CwtPlan, Real, Tables};
use super::{CwtBackend, RowOrder};
use crate::error::{Error, Result};

/// Reused buffers of one thread in one precision.
struct Buffers<T> {
    /// One FFT block (real, `M`), also the inverse FFT's output.
    block: Vec<T>,
    /// Forward spectrum of one block (`M/2 + 1`).
    spectra: Vec<Complex<T>>,
    /// Every block's spectrum in split form (`blocks × 4·M/2`).
    split: Vec<T>,
    /// Input of the inverse complex FFT (`M/2`).
    product: Vec<Complex<T>>,
    /// Output of the inverse complex FFT (`M/2` complex = `M` real).
    output: Vec<Complex<T>>,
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
            split: Vec::new(),
            product: Vec::new(),
            output: Vec::new(),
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
    /// A backend on the current rayon pool (the global one, or the pool
    /// whose `install` it is made in); its name gives that pool's size.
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
        order: RowOrder,
        out: &mut [T],
    ) -> Result<()> {
        let n = plan.len();
        let ns = plan.num_scales();
        if !signals.len().is_multiple_of(n) {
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
        let mut take = |sig: usize, i: usize| {
            rows[order.row(sig, i, batch, ns)]
                .take()
                .expect("row used once")
        };
        let threads = rayon::current_num_threads().max(1);
        let groups = plan.groups();
        let items = batch * (groups.len() + plan.direct_scales().len());
        // Split groups by scale when there are too few items to keep every thread busy.
        let split = if items < 4 * threads {
            (4 * threads).div_ceil(items.max(1))
        } else {
            1
        };
        // Tile signals so that each kernel spectrum, once loaded, serves
        // several signals while it is in L1 — as long as enough items remain.
        let tile = tile_size(batch, groups.len(), threads);
        let mut work: Vec<Work<'_, T>> = Vec::with_capacity(items * split);
        for sig0 in (0..batch).step_by(tile) {
            let signals = sig0..(sig0 + tile).min(batch);
            for (gi, g) in groups.iter().enumerate() {
                let m = g.members.len();
                let per = m.div_ceil(split.min(m));
                for start in (0..m).step_by(per) {
                    let members = start..(start + per).min(m);
                    // Rows in [member][signal] order.
                    let mut rows = Vec::with_capacity(members.len() * signals.len());
                    for &i in &g.members[members.clone()] {
                        for sig in signals.clone() {
                            rows.push(take(sig, i));
                        }
                    }
                    work.push(Work::Fft {
                        signals: signals.clone(),
                        group: gi,
                        members,
                        rows,
                    });
                }
            }
        }
        for sig in 0..batch {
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
                    signals: sigs,
                    group,
                    members,
                    mut rows,
                } => fft_item(
                    plan,
                    tables,
                    simd,
                    bufs,
                    &signals[sigs.start * n..sigs.end * n],
                    &gains[sigs],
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
        // The thread count is the host's, not the result's: manifests give
        // it apart (`threads`), so that runs on different hosts compare.
        format!(
            "cpu ({})",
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
        self.transform(plan, signals, normalize, RowOrder::SignalMajor, out)
    }

    fn transform_f64(
        &mut self,
        plan: &CwtPlan,
        signals: &[f64],
        normalize: bool,
        out: &mut [f64],
    ) -> Result<()> {
        self.transform(plan, signals, normalize, RowOrder::SignalMajor, out)
    }

    /// Writes each row in place in either order (no reordering copy).
    fn transform_ordered_f32(
        &mut self,
        plan: &CwtPlan,
        signals: &[f32],
        normalize: bool,
        order: RowOrder,
        out: &mut [f32],
    ) -> Result<()> {
        self.transform(plan, signals, normalize, order, out)
    }

    fn transform_ordered_f64(
        &mut self,
        plan: &CwtPlan,
        signals: &[f64],
        normalize: bool,
        order: RowOrder,
        out: &mut [f64],
    ) -> Result<()> {
        self.transform(plan, signals, normalize, order, out)
    }
}

/// One unit of parallel work.
enum Work<'a, T> {
    /// Scales `members` (positions in the group's member list) of one FFT
    /// group for a tile of signals; `rows` in [member][signal] order.
    Fft {
        signals: Range<usize>,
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

/// Signals per FFT work item: 4 when that still leaves at least 8 items per
/// thread, else 1.
fn tile_size(batch: usize, groups: usize, threads: usize) -> usize {
    const TILE: usize = 4;
    if batch.div_ceil(TILE) * groups >= 8 * threads {
        TILE
    } else {
        1
    }
}

/// One FFT work item: `x` holds the tile's signals (`gains.len()` of them,
/// `N` samples each).
#[allow(clippy::too_many_arguments)]
fn fft_item<T: Real>(
    plan: &CwtPlan,
    tables: &Tables<T>,
    simd: Simd,
    bufs: &mut Buffers<T>,
    x: &[T],
    gains: &[T],
    gi: usize,
    members: Range<usize>,
    rows: &mut [&mut [T]],
) -> Result<()> {
    let g = &plan.groups()[gi];
    let gt = &tables.groups[gi];
    let n = plan.len();
    let m = g.size;
    let h = m / 2;
    let nsig = gains.len();
    let zero = Complex::new(T::zero(), T::zero());
    let plen = paired_len(m);
    bufs.block.resize(m, T::zero());
    bufs.spectra.resize(h + 1, zero);
    bufs.split.resize(nsig * g.blocks * plen, T::zero());
    bufs.product.resize(h, zero);
    bufs.output.resize(h, zero);
    bufs.fft.resize(gt.scratch_len, zero);
    // Forward transforms, stored in the paired layout, [signal][block].
    for (sb, split) in bufs.split.chunks_exact_mut(plen).enumerate() {
        let (s, blk) = (sb / g.blocks, sb % g.blocks);
        let start = (blk * g.block_outputs) as isize - g.lead as isize;
        load_block(&mut bufs.block, &x[s * n..(s + 1) * n], start, gains[s]);
        gt.forward
            .process_with_scratch(&mut bufs.block, &mut bufs.spectra, &mut bufs.fft)
            .map_err(|e| Error::Backend(format!("FFT of size {m}: {e}")))?;
        to_paired(&bufs.spectra, split);
    }
    for (pos, member_rows) in members.zip(rows.chunks_mut(nsig)) {
        let kspec = &gt.spectra[pos * plen..(pos + 1) * plen];
        for (row, sig_split) in member_rows
            .iter_mut()
            .zip(bufs.split.chunks_exact(g.blocks * plen))
        {
            for (blk, split) in sig_split.chunks_exact(plen).enumerate() {
                spectrum_product(simd, split, kspec, &gt.twiddles, &mut bufs.product);
                gt.inverse.process_outofplace_with_scratch(
                    &mut bufs.product,
                    &mut bufs.output,
                    &mut bufs.fft,
                );
                // SAFETY: `Complex<T>` is `#[repr(C)] { re, im }`, so `h` complex
                // values are `2h = M` reals `y[2m] = z[m].re, y[2m+1] = z[m].im`.
                let y: &[T] =
                    unsafe { std::slice::from_raw_parts(bufs.output.as_ptr() as *const T, m) };
                let b0 = blk * g.block_outputs;
                let count = g.block_outputs.min(n - b0);
                row[b0..b0 + count].copy_from_slice(&y[..count]);
            }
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

/// The inverse FFT's input `Z` (see [`super::plan`]'s `GroupTables`) from
/// the signal spectrum `x` and kernel spectrum `k`, both in the paired layout,
/// and the twiddles `t` (`2·np` values).
fn spectrum_product<T: Real>(simd: Simd, x: &[T], k: &[T], t: &[T], z: &mut [Complex<T>]) {
    match simd {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the CPU supports AVX2 and FMA (checked by `Simd::detect`).
        Simd::Avx2Fma => unsafe { spectrum_product_avx2(x, k, t, z) },
        Simd::Plain => spectrum_product_impl::<T, false>(x, k, t, z, 0),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn spectrum_product_avx2<T: Real>(x: &[T], k: &[T], t: &[T], z: &mut [Complex<T>]) {
    use std::any::TypeId;
    if TypeId::of::<T>() == TypeId::of::<f32>() {
        // SAFETY: T is f32 (checked above), so these are the same slices.
        let cast = |v: &[T]| std::slice::from_raw_parts(v.as_ptr() as *const f32, v.len());
        let zf = std::slice::from_raw_parts_mut(z.as_mut_ptr() as *mut Complex<f32>, z.len());
        let done = pairs_avx2_f32(cast(x), cast(k), cast(t), zf);
        spectrum_product_impl::<T, true>(x, k, t, z, done);
    } else if TypeId::of::<T>() == TypeId::of::<f64>() {
        // SAFETY: T is f64 (checked above), so these are the same slices.
        let cast = |v: &[T]| std::slice::from_raw_parts(v.as_ptr() as *const f64, v.len());
        let zf = std::slice::from_raw_parts_mut(z.as_mut_ptr() as *mut Complex<f64>, z.len());
        let done = pairs_avx2_f64(cast(x), cast(k), cast(t), zf);
        spectrum_product_impl::<T, true>(x, k, t, z, done);
    } else {
        spectrum_product_impl::<T, true>(x, k, t, z, 0);
    }
}

/// As [`pairs_avx2_f32`] for f64, four bins at a time.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn pairs_avx2_f64(x: &[f64], k: &[f64], t: &[f64], z: &mut [Complex<f64>]) -> usize {
    use std::arch::x86_64::*;
    let h = z.len();
    let np = (h - 1) / 2;
    let [xlr, xli, xrr, xri, _] = split_paired(x, np);
    let [klr, kli, krr, kri, _] = split_paired(k, np);
    let (tr, ti) = t.split_at(np);
    let zp = z.as_mut_ptr() as *mut f64;
    let mut j = 0;
    while j + 4 <= np {
        let ld = |v: &[f64]| _mm256_loadu_pd(v.as_ptr().add(j));
        let (xlr, xli, xrr, xri) = (ld(xlr), ld(xli), ld(xrr), ld(xri));
        let (klr, kli, krr, kri) = (ld(klr), ld(kli), ld(krr), ld(kri));
        let (tr, ti) = (ld(tr), ld(ti));
        let ar = _mm256_fmsub_pd(xlr, klr, _mm256_mul_pd(xli, kli));
        let ai = _mm256_fmadd_pd(xlr, kli, _mm256_mul_pd(xli, klr));
        let br = _mm256_fmsub_pd(xrr, krr, _mm256_mul_pd(xri, kri));
        let bi = _mm256_fmadd_pd(xrr, kri, _mm256_mul_pd(xri, krr));
        let sr = _mm256_add_pd(ar, br);
        let si = _mm256_sub_pd(ai, bi);
        let er = _mm256_sub_pd(ar, br);
        let ei = _mm256_add_pd(ai, bi);
        let dr = _mm256_fmsub_pd(tr, er, _mm256_mul_pd(ti, ei));
        let di = _mm256_fmadd_pd(tr, ei, _mm256_mul_pd(ti, er));
        let (re, im) = (_mm256_add_pd(sr, dr), _mm256_add_pd(si, di));
        let lo = _mm256_unpacklo_pd(re, im); // r0 i0 | r2 i2
        let hi = _mm256_unpackhi_pd(re, im); // r1 i1 | r3 i3
        let dst = zp.add(2 * (j + 1));
        _mm256_storeu_pd(dst, _mm256_permute2f128_pd(lo, hi, 0x20));
        _mm256_storeu_pd(dst.add(4), _mm256_permute2f128_pd(lo, hi, 0x31));
        let re = _mm256_permute4x64_pd(_mm256_sub_pd(sr, dr), 0x1B);
        let im = _mm256_permute4x64_pd(_mm256_sub_pd(di, si), 0x1B);
        let lo = _mm256_unpacklo_pd(re, im);
        let hi = _mm256_unpackhi_pd(re, im);
        let dst = zp.add(2 * (h - (j + 4)));
        _mm256_storeu_pd(dst, _mm256_permute2f128_pd(lo, hi, 0x20));
        _mm256_storeu_pd(dst.add(4), _mm256_permute2f128_pd(lo, hi, 0x31));
        j += 4;
    }
    j
}

/// The pair loop of [`spectrum_product_impl`] for f32, eight bins at a time
/// with AVX2 intrinsics; returns how many pairs it did (a multiple of 8).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn pairs_avx2_f32(x: &[f32], k: &[f32], t: &[f32], z: &mut [Complex<f32>]) -> usize {
    use std::arch::x86_64::*;
    let h = z.len();
    let np = (h - 1) / 2;
    let [xlr, xli, xrr, xri, _] = split_paired(x, np);
    let [klr, kli, krr, kri, _] = split_paired(k, np);
    let (tr, ti) = t.split_at(np);
    let zp = z.as_mut_ptr() as *mut f32;
    let rev = _mm256_setr_epi32(7, 6, 5, 4, 3, 2, 1, 0);
    let mut j = 0;
    while j + 8 <= np {
        let ld = |v: &[f32]| _mm256_loadu_ps(v.as_ptr().add(j));
        let (xlr, xli, xrr, xri) = (ld(xlr), ld(xli), ld(xrr), ld(xri));
        let (klr, kli, krr, kri) = (ld(klr), ld(kli), ld(krr), ld(kri));
        let (tr, ti) = (ld(tr), ld(ti));
        let ar = _mm256_fmsub_ps(xlr, klr, _mm256_mul_ps(xli, kli));
        let ai = _mm256_fmadd_ps(xlr, kli, _mm256_mul_ps(xli, klr));
        let br = _mm256_fmsub_ps(xrr, krr, _mm256_mul_ps(xri, kri));
        let bi = _mm256_fmadd_ps(xrr, kri, _mm256_mul_ps(xri, krr));
        let sr = _mm256_add_ps(ar, br);
        let si = _mm256_sub_ps(ai, bi);
        let er = _mm256_sub_ps(ar, br);
        let ei = _mm256_add_ps(ai, bi);
        let dr = _mm256_fmsub_ps(tr, er, _mm256_mul_ps(ti, ei));
        let di = _mm256_fmadd_ps(tr, ei, _mm256_mul_ps(ti, er));
        // Z[k] = S + D at k = j+1 …, interleaved re/im.
        let (re, im) = (_mm256_add_ps(sr, dr), _mm256_add_ps(si, di));
        let lo = _mm256_unpacklo_ps(re, im);
        let hi = _mm256_unpackhi_ps(re, im);
        let dst = zp.add(2 * (j + 1));
        _mm256_storeu_ps(dst, _mm256_permute2f128_ps(lo, hi, 0x20));
        _mm256_storeu_ps(dst.add(8), _mm256_permute2f128_ps(lo, hi, 0x31));
        // Z[h−k] = conj(S − D), stored in reverse bin order.
        let re = _mm256_permutevar8x32_ps(_mm256_sub_ps(sr, dr), rev);
        let im = _mm256_permutevar8x32_ps(_mm256_sub_ps(di, si), rev);
        let lo = _mm256_unpacklo_ps(re, im);
        let hi = _mm256_unpackhi_ps(re, im);
        let dst = zp.add(2 * (h - (j + 8)));
        _mm256_storeu_ps(dst, _mm256_permute2f128_ps(lo, hi, 0x20));
        _mm256_storeu_ps(dst.add(8), _mm256_permute2f128_ps(lo, hi, 0x31));
        j += 8;
    }
    j
}

/// The five parts of a paired-layout spectrum.
#[inline(always)]
fn split_paired<T>(v: &[T], np: usize) -> [&[T]; 5] {
    let (a, r) = v.split_at(np);
    let (b, r) = r.split_at(np);
    let (c, r) = r.split_at(np);
    let (d, r) = r.split_at(np);
    [a, b, c, d, &r[..4]]
}

/// `a·b + c`, fused when `FMA`.
#[inline(always)]
fn fma<T: Real, const FMA: bool>(a: T, b: T, c: T) -> T {
    if FMA {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

#[inline(always)]
fn spectrum_product_impl<T: Real, const FMA: bool>(
    x: &[T],
    k: &[T],
    t: &[T],
    z: &mut [Complex<T>],
    first: usize,
) {
    let h = z.len();
    let np = (h - 1) / 2;
    let [xlr, xli, xrr, xri, xs] = split_paired(x, np);
    let [klr, kli, krr, kri, ks] = split_paired(k, np);
    let (tr, ti) = t.split_at(np);
    let (zl, zr) = z.split_at_mut(h - np);
    let zl = &mut zl[1..=np];
    let zr = &mut zr[..np];
    let (xlr, xli, xrr, xri) = (&xlr[..np], &xli[..np], &xrr[..np], &xri[..np]);
    let (klr, kli, krr, kri) = (&klr[..np], &kli[..np], &krr[..np], &kri[..np]);
    let (tr, ti) = (&tr[..np], &ti[..np]);
    for j in first..np {
        // A = X[k]·K[k], B = X[h−k]·K[h−k]
        let ar = fma::<T, FMA>(xlr[j], klr[j], -(xli[j] * kli[j]));
        let ai = fma::<T, FMA>(xlr[j], kli[j], xli[j] * klr[j]);
        let br = fma::<T, FMA>(xrr[j], krr[j], -(xri[j] * kri[j]));
        let bi = fma::<T, FMA>(xrr[j], kri[j], xri[j] * krr[j]);
        // S = A + conj(B), E = A − conj(B), D = t·E
        let (sr, si) = (ar + br, ai - bi);
        let (er, ei) = (ar - br, ai + bi);
        let dr = fma::<T, FMA>(tr[j], er, -(ti[j] * ei));
        let di = fma::<T, FMA>(tr[j], ei, ti[j] * er);
        zl[j] = Complex::new(sr + dr, si + di);
        zr[np - 1 - j] = Complex::new(sr - dr, di - si);
    }
    // k = 0: Y[0], Y[h] real; Z[0] = (Y0 + Yh) + i(Y0 − Yh).
    let y0 = xs[0] * ks[0];
    let yh = xs[1] * ks[1];
    z[0] = Complex::new(y0 + yh, y0 - yh);
    if h.is_multiple_of(2) {
        // k = h/2: Z = 2·conj(Y[h/2]).
        let two = T::one() + T::one();
        let yr = xs[2] * ks[2] - xs[3] * ks[3];
        let yi = xs[2] * ks[3] + xs[3] * ks[2];
        z[h / 2] = Complex::new(two * yr, -two * yi);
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
        let x32: Vec<f32> = x.iter().map(|&v| v as f32).collect();
        let mut out32 = vec![0.0f32; scales.len() * n];
        CpuBackend::new()
            .transform_f32(&plan, &x32, false, &mut out32)
            .unwrap();
        for (i, &a) in scales.iter().enumerate() {
            let want = naive_cwt_row(&x, a).unwrap();
            let got = &out[i * n..(i + 1) * n];
            let got32 = &out32[i * n..(i + 1) * n];
            let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
            let err32 = want
                .iter()
                .zip(got32)
                .fold(0.0f64, |m, (w, &g)| m.max((w - g as f64).abs()));
            assert!(
                err32 <= 2e-6 * scale,
                "f32: n {n} scale {a} ({:?}): err {err32} vs max {scale}",
                plan.method(i)
            );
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

    /// Scale-major output (pywt's layout) written in place holds exactly the
    /// signal-major rows, moved: `out_sm[i][s] == out[s][i]`, bit for bit.
    #[test]
    fn scale_major_rows_are_the_signal_major_rows() {
        let (n, batch) = (300, 3);
        let scales = [0.5, 3.0, 40.0, 150.0];
        let plan = CwtPlan::new(n, &scales).unwrap();
        let x: Vec<f64> = (0..batch * n).map(|i| (i as f64 * 0.21).sin()).collect();
        let mut be = CpuBackend::new();
        let mut sig = vec![0.0; batch * scales.len() * n];
        be.transform_f64(&plan, &x, false, &mut sig).unwrap();
        let mut sm = vec![0.0; sig.len()];
        be.transform_ordered_f64(&plan, &x, false, RowOrder::ScaleMajor, &mut sm)
            .unwrap();
        for s in 0..batch {
            for i in 0..scales.len() {
                let a = &sig[(s * scales.len() + i) * n..][..n];
                let b = &sm[(i * batch + s) * n..][..n];
                assert_eq!(a, b, "signal {s} scale {i}");
            }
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
    fn tiled_batch_equals_single_signals() {
        let (batch, n) = (64, 1024);
        let scales = crate::cwt::bench_scales(12).unwrap();
        let plan = CwtPlan::new(n, &scales).unwrap();
        assert!(tile_size(batch, plan.groups().len(), rayon::current_num_threads()) > 1);
        let x: Vec<f32> = (0..batch * n)
            .map(|i| ((i * 7919) % 1013) as f32 / 1013.0 - 0.5)
            .collect();
        let mut be = CpuBackend::new();
        let mut all = vec![0.0f32; batch * scales.len() * n];
        be.transform_f32(&plan, &x, true, &mut all).unwrap();
        let mut one = vec![0.0f32; scales.len() * n];
        for s in 0..batch {
            be.transform_f32(&plan, &x[s * n..(s + 1) * n], true, &mut one)
                .unwrap();
            assert_eq!(
                &all[s * one.len()..(s + 1) * one.len()],
                &one[..],
                "signal {s}"
            );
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

#[cfg(test)]
mod micro {
    use super::*;
    #[test]
    #[ignore]
    fn time_spectrum_product() {
        for h in [576usize, 768, 1000, 1024] {
            let m = 2 * h;
            let pl = paired_len(m);
            let np = (h - 1) / 2;
            let x: Vec<f32> = (0..pl)
                .map(|i| ((i * 7919 % 1000) as f32) * 1e-3 - 0.5)
                .collect();
            let pq: Vec<f32> = (0..pl)
                .map(|i| ((i * 104729 % 1000) as f32) * 1e-3 - 0.5)
                .collect();
            let t: Vec<f32> = (0..2 * np)
                .map(|i| ((i * 13 % 1000) as f32) * 1e-3 - 0.5)
                .collect();
            let mut z = vec![Complex::new(0.0f32, 0.0); h];
            let reps = 200_000;
            for simd in [Simd::Plain, Simd::detect()] {
                let t0 = std::time::Instant::now();
                for _ in 0..reps {
                    spectrum_product(simd, std::hint::black_box(&x), &pq, &t, &mut z);
                }
                let dt = t0.elapsed().as_secs_f64() / reps as f64 * 1e9;
                println!("h {h} {simd:?}: {dt:.1} ns ({:.2} ns/bin)", dt / h as f64);
            }
        }
    }
}
