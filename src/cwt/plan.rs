//! The CWT planner: everything that depends only on (signal length, scales).
//!
//! # The transform as one correlation per scale
//! MODEL.md §8 computes `conv = x ∗ h` (full), `coef = −√a·diff(conv)` and
//! keeps the centred `N` samples. Folding the difference and the sign into the
//! filter gives, for a filter `h` of `L` taps,
//!
//! ```text
//! e[k] = −√a · (h[k] − h[k−1]),  k = 0 … L   (h[−1] = h[L] = 0)
//! s    = ⌊L/2⌋
//! out[b] = Σ_k e[k] · x[b + s − k],  b = 0 … N−1   (x = 0 outside [0, N))
//! ```
//!
//! which is what every backend evaluates ([`CwtPlan::taps`],
//! [`CwtPlan::offset`]). Differencing the filter instead of the convolution is
//! also the accurate order in single precision: the taps are as small as the
//! result, where `conv` is not.
//!
//! # Methods
//! Each scale is evaluated either directly (`N·(L+1)` multiply–adds) or by
//! FFT. FFT scales are gathered into [`FftGroup`]s that share one FFT size
//! `M` and block geometry, so one forward real FFT per signal per block serves
//! every scale of the group; each scale then costs a complex multiply and an
//! inverse real FFT per block. A group is either
//! - *single-block*: the whole zero-padded signal in one FFT of size
//!   `M ≥ N + min(N − 1, ⌈L/2⌉)` (the kernel rotated so that output `b` lands
//!   at index `b`; taps that can never meet a sample are dropped), or
//! - *overlap-save*: blocks of `P = M − A − max s` outputs, each from the
//!   input segment `x[b0 − A .. b0 − A + M)`, `A = max ⌈L/2⌉`.
//!
//! The grouping is chosen by a dynamic programme over the scales sorted by
//! filter length, minimising a calibrated cost model ([`cost`]).

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

use realfft::num_complex::Complex;
use realfft::num_traits::{Float, FromPrimitive};
use realfft::{FftNum, RealFftPlanner, RealToComplex};

use super::kernel;
use super::wavelet::KernelSpec;
use crate::error::{Error, Result};

/// How one scale is evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Direct correlation with the taps: `N·(L+1)` multiply–adds.
    Direct,
    /// FFT convolution within [`FftGroup`] number `group` of the plan.
    Fft {
        /// Index into [`CwtPlan::groups`].
        group: usize,
        /// FFT size `M` (real samples).
        size: usize,
        /// Number of blocks per signal (1 = single-block).
        blocks: usize,
    },
}

/// Scales that share one FFT size and block geometry (see the module docs).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FftGroup {
    /// FFT size `M` (real samples, even).
    pub size: usize,
    /// Input lead `A`: block `j` transforms `x[j·P − A .. j·P − A + M)`
    /// (zero outside the signal). 0 for a single-block group.
    pub lead: usize,
    /// Outputs per block `P` (= `N` for a single-block group).
    pub block_outputs: usize,
    /// Blocks per signal, `⌈N / P⌉`.
    pub blocks: usize,
    /// True when the whole signal is one block with the rotated kernel.
    pub single_block: bool,
    /// The plan's scale indices in this group.
    pub members: Vec<usize>,
}

/// Per-scale data.
#[derive(Debug, Clone)]
struct ScaleEntry {
    /// The §8 filter `h` (exactly [`kernel::filter_for`]).
    filter: Vec<f64>,
    /// `e[k] = −√a (h[k] − h[k−1])`, `L + 1` taps.
    taps: Vec<f64>,
    /// `s = ⌊L/2⌋`.
    offset: usize,
    method: Method,
}

/// FFT plans and kernel spectra of one group in one precision.
///
/// The inverse real FFT of size `M` is done as a complex FFT of size
/// `h = M/2` (`z[m] = y[2m] + i·y[2m+1]`), whose input is, with `Y = X·K`
/// the product of signal and kernel spectra and `t_k = i·e^{2πik/M}`,
///
/// ```text
/// S = Y[k] + conj(Y[h−k]),  D = t_k·(Y[k] − conj(Y[h−k]))
/// Z[k] = S + D,             Z[h−k] = conj(S − D)
/// ```
///
/// One fused, vectorised pass per scale and block evaluates both products
/// and this pre-processing for the pair (k, h−k), reading every spectrum
/// in the *paired* split layout of [`paired_len`]: `k = 1 … np`,
/// `np = (h−1)/2`, as `Xl.re | Xl.im | Xr.re | Xr.im` with `Xl[k] = X[k]`,
/// `Xr[k] = X[h−k]`, then `X[0].re, X[h].re, X[h/2].re, X[h/2].im`.
pub(crate) struct GroupTables<T: FftNum> {
    /// Forward real FFT of size `M`.
    pub forward: Arc<dyn RealToComplex<T>>,
    /// Inverse complex FFT of size `h = M/2`.
    pub inverse: Arc<dyn rustfft::Fft<T>>,
    /// Per member scale, [`paired_len`]`(M)` values: the kernel spectrum `K`
    /// (scaled by `1/M`) in the paired layout.
    pub spectra: Vec<T>,
    /// `t_k = i·e^{2πik/M}`, `k = 1 … np`: `np` real parts then `np` imaginary parts.
    pub twiddles: Vec<T>,
    /// Scratch (complex values) both FFTs need.
    pub scratch_len: usize,
}

/// Values in one paired-layout spectrum of an FFT of size `m` (see [`GroupTables`]).
pub(crate) fn paired_len(m: usize) -> usize {
    4 * ((m / 2 - 1) / 2) + 4
}

/// Writes the half spectrum `x` (`h + 1` values) in the paired layout.
pub(crate) fn to_paired<T: Copy>(x: &[Complex<T>], out: &mut [T]) {
    let h = x.len() - 1;
    let np = (h - 1) / 2;
    let (lr, rest) = out.split_at_mut(np);
    let (li, rest) = rest.split_at_mut(np);
    let (rr, rest) = rest.split_at_mut(np);
    let (ri, tail) = rest.split_at_mut(np);
    for k in 1..=np {
        lr[k - 1] = x[k].re;
        li[k - 1] = x[k].im;
        rr[k - 1] = x[h - k].re;
        ri[k - 1] = x[h - k].im;
    }
    tail[0] = x[0].re;
    tail[1] = x[h].re;
    tail[2] = x[h / 2].re;
    tail[3] = x[h / 2].im;
}

/// Everything a CPU transform needs in one precision.
pub(crate) struct Tables<T: FftNum> {
    pub groups: Vec<GroupTables<T>>,
    /// Per scale: the taps reversed (`w[j] = e[L − j]`) for direct scales,
    /// empty for FFT scales.
    pub direct_taps: Vec<Vec<T>>,
}

/// Floating-point types the transform runs in (f32, f64).
pub(crate) trait Real: FftNum + Float + FromPrimitive + Default {
    /// The plan's lazily built tables in this precision.
    fn tables(plan: &CwtPlan) -> &OnceLock<Tables<Self>>;
}
impl Real for f32 {
    fn tables(plan: &CwtPlan) -> &OnceLock<Tables<f32>> {
        &plan.tables_f32
    }
}
impl Real for f64 {
    fn tables(plan: &CwtPlan) -> &OnceLock<Tables<f64>> {
        &plan.tables_f64
    }
}

/// A precomputed transform for one signal length and one list of scales.
/// Immutable after construction (FFT tables are built lazily, thread-safely,
/// on first use per precision); share it as `Arc<CwtPlan>`.
pub struct CwtPlan {
    spec: KernelSpec,
    len: usize,
    scales: Vec<f64>,
    entries: Vec<ScaleEntry>,
    groups: Vec<FftGroup>,
    direct: Vec<usize>,
    tables_f32: OnceLock<Tables<f32>>,
    tables_f64: OnceLock<Tables<f64>>,
}

impl std::fmt::Debug for CwtPlan {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CwtPlan")
            .field("spec", &self.spec)
            .field("len", &self.len)
            .field("scales", &self.scales.len())
            .field("direct", &self.direct.len())
            .field("groups", &self.groups)
            .finish()
    }
}

impl CwtPlan {
    /// Plans the default transform (`morl`, precision 12) of signals of
    /// `len` samples at `scales`; see [`CwtPlan::with_spec`].
    pub fn new(len: usize, scales: &[f64]) -> Result<CwtPlan> {
        Self::with_spec(KernelSpec::default(), len, scales)
    }

    /// Plans the transform with the wavelet and precision of `spec` of
    /// signals of `len` samples at `scales` (samples, in output row order).
    /// Errors on an empty signal, no scales, or a scale that is not finite
    /// and positive or that PyWavelets rejects as too small (< 1/16 sample
    /// for morl and mexh, < 1/10 for gausN; see [`kernel::filter_for`]).
    pub fn with_spec(spec: KernelSpec, len: usize, scales: &[f64]) -> Result<CwtPlan> {
        if len == 0 {
            return Err(Error::Input(
                "empty signal: the transform needs at least 1 sample".into(),
            ));
        }
        if scales.is_empty() {
            return Err(Error::Input("no scales given".into()));
        }
        let mut entries = Vec::with_capacity(scales.len());
        for &a in scales {
            let filter = kernel::filter_for(&spec, a)?;
            let l = filter.len();
            let taps = kernel::diff_taps(&filter, a);
            entries.push(ScaleEntry {
                filter,
                taps,
                offset: l / 2,
                method: Method::Direct,
            });
        }
        let lens: Vec<usize> = entries.iter().map(|e| e.filter.len()).collect();
        let (groups, direct) = cost::choose(len, &lens);
        for &i in &direct {
            entries[i].method = Method::Direct;
        }
        for (gi, g) in groups.iter().enumerate() {
            for &i in &g.members {
                entries[i].method = Method::Fft {
                    group: gi,
                    size: g.size,
                    blocks: g.blocks,
                };
            }
        }
        Ok(CwtPlan {
            spec,
            len,
            scales: scales.to_vec(),
            entries,
            groups,
            direct,
            tables_f32: OnceLock::new(),
            tables_f64: OnceLock::new(),
        })
    }

    /// The wavelet and precision of the kernels.
    pub fn spec(&self) -> KernelSpec {
        self.spec
    }

    /// Samples per signal `N`.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Never true: a plan has at least one sample (kept for clippy's sake).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The scales (samples), in output row order.
    pub fn scales(&self) -> &[f64] {
        &self.scales
    }

    /// Number of scales (rows per signal).
    pub fn num_scales(&self) -> usize {
        self.scales.len()
    }

    /// Coefficients per signal: `num_scales() × len()`.
    pub fn coefficients_per_signal(&self) -> usize {
        self.scales.len() * self.len
    }

    /// The §8 filter `h` of scale `i`, exactly [`kernel::filter_for`]`(spec, scales()[i])`
    /// (`L` taps, dimensionless).
    pub fn kernel(&self, i: usize) -> &[f64] {
        &self.entries[i].filter
    }

    /// The correlation taps of scale `i`: `e[k] = −√a (h[k] − h[k−1])`,
    /// `k = 0 … L` (see the module docs); `out[b] = Σ_k e[k] x[b + s − k]`.
    pub fn taps(&self, i: usize) -> &[f64] {
        &self.entries[i].taps
    }

    /// The offset `s = ⌊L/2⌋` (samples) of scale `i` in the formula of [`CwtPlan::taps`].
    pub fn offset(&self, i: usize) -> usize {
        self.entries[i].offset
    }

    /// How scale `i` is evaluated on the CPU.
    pub fn method(&self, i: usize) -> Method {
        self.entries[i].method
    }

    /// The FFT groups (see the module docs).
    pub fn groups(&self) -> &[FftGroup] {
        &self.groups
    }

    /// The scale indices evaluated directly.
    pub fn direct_scales(&self) -> &[usize] {
        &self.direct
    }

    /// The FFT plans, kernel spectra and direct taps in precision `T`,
    /// built on first use.
    pub(crate) fn tables<T: Real>(&self) -> &Tables<T> {
        T::tables(self).get_or_init(|| self.build_tables::<T>())
    }

    fn build_tables<T: Real>(&self) -> Tables<T> {
        let mut planner64 = RealFftPlanner::<f64>::new();
        let mut planner = RealFftPlanner::<T>::new();
        let mut cplanner = rustfft::FftPlanner::<T>::new();
        let n = self.len as isize;
        let cast = |v: f64| T::from_f64(v).expect("f64 converts");
        let groups = self
            .groups
            .iter()
            .map(|g| {
                let m = g.size;
                let h = m / 2;
                let fwd64 = planner64.plan_fft_forward(m);
                let mut buf = vec![0.0f64; m];
                let mut spec = vec![Complex::new(0.0f64, 0.0); h + 1];
                let plen = paired_len(m);
                let np = (h - 1) / 2;
                let mut spectra = Vec::with_capacity(g.members.len() * plen);
                let inv_m = 1.0 / m as f64;
                let mut twiddles = vec![T::zero(); 2 * np];
                for k in 1..=np {
                    let t = 2.0 * std::f64::consts::PI * k as f64 / m as f64;
                    twiddles[k - 1] = cast(-t.sin()); // i·e^{it} = −sin t + i cos t
                    twiddles[np + k - 1] = cast(t.cos());
                }
                let mut cspec = vec![Complex::new(T::zero(), T::zero()); h + 1];
                for &i in &g.members {
                    let e = &self.entries[i];
                    buf.iter_mut().for_each(|v| *v = 0.0);
                    let s = e.offset as isize;
                    let a = g.lead as isize;
                    for (k, &ek) in e.taps.iter().enumerate() {
                        let d = k as isize - s;
                        if g.single_block && (d <= -n || d >= n) {
                            continue; // never meets a sample
                        }
                        let pos = (d - a).rem_euclid(m as isize) as usize;
                        buf[pos] = ek * inv_m;
                    }
                    fwd64
                        .process(&mut buf, &mut spec)
                        .expect("FFT buffer sizes are consistent");
                    spec[0].im = 0.0;
                    spec[h].im = 0.0;
                    for (c, v) in cspec.iter_mut().zip(&spec) {
                        *c = Complex::new(cast(v.re), cast(v.im));
                    }
                    let base = spectra.len();
                    spectra.resize(base + plen, T::zero());
                    to_paired(&cspec, &mut spectra[base..]);
                }
                let forward = planner.plan_fft_forward(m);
                let inverse = cplanner.plan_fft_inverse(h);
                let scratch_len = forward
                    .get_scratch_len()
                    .max(inverse.get_outofplace_scratch_len());
                GroupTables {
                    forward,
                    inverse,
                    spectra,
                    twiddles,
                    scratch_len,
                }
            })
            .collect();
        let direct_taps = self
            .entries
            .iter()
            .map(|e| match e.method {
                Method::Direct => e
                    .taps
                    .iter()
                    .rev()
                    .map(|&v| T::from_f64(v).unwrap())
                    .collect(),
                Method::Fft { .. } => Vec::new(),
            })
            .collect();
        Tables {
            groups,
            direct_taps,
        }
    }
}

/// Cache key of a plan: kernel spec, signal length and the scales' bit patterns.
type PlanKey = (KernelSpec, usize, Vec<u64>);

/// Caches [`CwtPlan`]s by (kernel spec, signal length, exact scale bit
/// patterns); asking twice for the same transform returns the same `Arc`.
#[derive(Default)]
pub struct CwtPlanner {
    cache: Mutex<HashMap<PlanKey, Arc<CwtPlan>>>,
}

impl CwtPlanner {
    /// An empty planner.
    pub fn new() -> Self {
        Self::default()
    }

    /// The default plan (`morl`, precision 12) for signals of `len` samples
    /// at `scales` (samples); see [`CwtPlanner::plan_for`].
    pub fn plan(&self, len: usize, scales: &[f64]) -> Result<Arc<CwtPlan>> {
        self.plan_for(KernelSpec::default(), len, scales)
    }

    /// The plan of `spec` for signals of `len` samples at `scales`
    /// (samples), built on first request (see [`CwtPlan::with_spec`] for
    /// the errors).
    pub fn plan_for(&self, spec: KernelSpec, len: usize, scales: &[f64]) -> Result<Arc<CwtPlan>> {
        let key = (
            spec,
            len,
            scales.iter().map(|a| a.to_bits()).collect::<Vec<_>>(),
        );
        if let Some(p) = self.cache.lock().expect("planner lock").get(&key) {
            return Ok(p.clone());
        }
        let plan = Arc::new(CwtPlan::with_spec(spec, len, scales)?);
        Ok(self
            .cache
            .lock()
            .expect("planner lock")
            .entry(key)
            .or_insert(plan)
            .clone())
    }

    /// Number of cached plans.
    pub fn cached(&self) -> usize {
        self.cache.lock().expect("planner lock").len()
    }
}

/// The cost model (in nanoseconds of one core of the reference machine, f32)
/// and the grouping it drives. The grouping ([`cost::choose_with`]) takes
/// its constants and FFT sizes from a [`cost::Model`], so the GPU planner
/// (`crate::cwt::gpu::fft`) shares it with its own stated constants;
/// [`cost::choose`] is the CPU's model ([`cost::Model::CPU`]).
pub mod cost {
    use super::FftGroup;

    /// Direct correlation: time per multiply–add.
    pub const DIRECT_PER_MAC: f64 = 0.03;
    /// Direct correlation: time per output (padding, stores).
    pub const DIRECT_PER_OUTPUT: f64 = 0.2;
    /// Real FFT: time per `M·log2 M`.
    pub const FFT_PER_NLOGN: f64 = 0.11;
    /// Per real sample of a block: complex multiply, copy in or out.
    pub const FFT_PER_SAMPLE: f64 = 0.25;
    /// Fixed cost of one FFT call.
    pub const FFT_PER_CALL: f64 = 60.0;

    /// Which FFT sizes a model may use.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum Sizes {
        /// The CPU's: single blocks of any even `2^a·3^b·5^c·7^d`, blocks of
        /// overlap-save `2^k` or `3·2^k` ([`fast_sizes`]).
        Fast,
        /// Powers of two from 16 up to the given largest size (the GPU's
        /// workgroup FFT), for single blocks and overlap-save alike.
        PowersOfTwoUpTo(usize),
    }

    /// The constants of a cost model: time (any unit, the same for all
    /// fields) of each part of a direct or FFT evaluation, and the sizes
    /// allowed. A group of `c` scales on `B` blocks of size `M` costs
    /// `B·(fft(M) + per_sample·M)·(1 + ⌈c / scales_per_inverse⌉)`.
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct Model {
        /// Direct correlation: time per multiply–add.
        pub direct_per_mac: f64,
        /// Direct correlation: time per output.
        pub direct_per_output: f64,
        /// FFT: time per `M·log2 M`.
        pub fft_per_nlogn: f64,
        /// Per real sample of a block: complex multiply, copy in or out.
        pub fft_per_sample: f64,
        /// Fixed cost of one FFT (call or workgroup).
        pub fft_per_call: f64,
        /// Scales one inverse transform serves (1 on the CPU; 2 on the GPU,
        /// which packs two real results into one complex inverse).
        pub scales_per_inverse: usize,
        /// Whether sizes with factors 3, 5, 7 cost more (rustfft).
        pub factor_penalty: bool,
        /// The FFT sizes allowed.
        pub sizes: Sizes,
        /// Overlap-save blocks hold at least `block_factor · (L + 1)` points
        /// (L the group's longest filter): 2 on the CPU, whose sizes are
        /// unbounded (a block then yields at least as many outputs as the
        /// filter has taps); 1 on the GPU, whose sizes the workgroup memory
        /// caps, so that a filter longer than half the largest block still
        /// runs by FFT with fewer outputs per block where the model finds
        /// that cheaper than direct.
        pub block_factor: usize,
    }

    impl Model {
        /// The CPU planner's model (the constants above).
        pub const CPU: Model = Model {
            direct_per_mac: DIRECT_PER_MAC,
            direct_per_output: DIRECT_PER_OUTPUT,
            fft_per_nlogn: FFT_PER_NLOGN,
            fft_per_sample: FFT_PER_SAMPLE,
            fft_per_call: FFT_PER_CALL,
            scales_per_inverse: 1,
            factor_penalty: true,
            sizes: Sizes::Fast,
            block_factor: 2,
        };

        /// Time of one FFT of size `m`, forward or inverse.
        pub fn fft(&self, m: usize) -> f64 {
            let mf = m as f64;
            let p = if self.factor_penalty { penalty(m) } else { 1.0 };
            self.fft_per_call + self.fft_per_nlogn * mf * mf.log2() * p
        }

        /// Time of the direct evaluation of one scale with `l` filter taps.
        pub fn direct(&self, n: usize, l: usize) -> f64 {
            n as f64 * (self.direct_per_output + self.direct_per_mac * (l + 1) as f64)
        }

        /// Time of one FFT group of `count` scales on `blocks` blocks of
        /// size `m`: per block one forward and `⌈count / scales_per_inverse⌉`
        /// inverse transforms, each with its per-sample work.
        pub fn group(&self, m: usize, blocks: usize, count: usize) -> f64 {
            let inverses = count.div_ceil(self.scales_per_inverse) as f64;
            blocks as f64 * (self.fft(m) + self.fft_per_sample * m as f64) * (1.0 + inverses)
        }
    }

    /// Relative speed penalty of an FFT size by its prime factors (rustfft is
    /// fastest on 2^a·3^b).
    fn penalty(m: usize) -> f64 {
        let mut r = m;
        let mut p = 1.0;
        for (f, cost) in [(2, 0.0), (3, 0.08), (5, 0.2), (7, 0.3)] {
            while r.is_multiple_of(f) {
                r /= f;
                p += cost;
            }
        }
        debug_assert_eq!(r, 1);
        p
    }

    /// Time (ns) of one real FFT of size `m`, forward or inverse (CPU model).
    pub fn fft(m: usize) -> f64 {
        Model::CPU.fft(m)
    }

    /// Time (ns) of the direct evaluation of one scale with `l` filter taps (CPU model).
    pub fn direct(n: usize, l: usize) -> f64 {
        Model::CPU.direct(n, l)
    }

    /// Even FFT sizes `2^a·3^b·5^c·7^d` from 8 up to `max`, sorted.
    pub fn fast_sizes(max: usize) -> Vec<usize> {
        let mut v = Vec::new();
        let mut p2 = 8usize;
        while p2 <= max {
            let mut p3 = p2;
            while p3 <= max {
                let mut p5 = p3;
                while p5 <= max {
                    let mut p7 = p5;
                    while p7 <= max {
                        v.push(p7);
                        p7 *= 7;
                    }
                    p5 *= 5;
                }
                p3 *= 3;
            }
            p2 *= 2;
        }
        v.sort_unstable();
        v
    }

    /// Smallest single-block FFT size for `n` samples and a filter of `l` taps.
    pub fn single_bound(n: usize, l: usize) -> usize {
        n + (n - 1).min(l.div_ceil(2))
    }

    /// Best way (cost, size, lead, outputs per block, single block) to run
    /// filter lengths `lens` (sorted, longest last) as one FFT group on `n`
    /// samples; cost infinite when no allowed size fits.
    fn best_group(
        model: &Model,
        n: usize,
        lens: &[usize],
        sizes: &[usize],
        block_sizes: &[usize],
    ) -> (f64, usize, usize, usize, bool) {
        let count = lens.len();
        let lmax = *lens.last().expect("non-empty group");
        let bound = single_bound(n, lmax);
        let pos = sizes.partition_point(|&m| m < bound);
        // Single block: one forward and the inverse transforms.
        let mut best = match sizes.get(pos) {
            Some(&m1) => (model.group(m1, 1, count), m1, 0, n, true),
            None => (f64::INFINITY, 0, 0, n, true),
        };
        // Overlap-save: A = ⌈L/2⌉, P = M − A − ⌊L/2⌋ = M − L (longest filter);
        // block sizes at least `block_factor` times the filter.
        for &m in block_sizes.iter().take_while(|&&m| m < bound) {
            if m < model.block_factor * (lmax + 1) {
                continue;
            }
            let p = m - lmax;
            let blocks = n.div_ceil(p);
            if blocks < 2 {
                continue;
            }
            let c = model.group(m, blocks, count);
            if c < best.0 {
                best = (c, m, lmax.div_ceil(2), p, false);
            }
        }
        best
    }

    /// Chooses the method of every scale with the CPU model: returns the
    /// FFT groups and the scale indices evaluated directly. `lens[i]` is
    /// the filter length of scale `i`.
    pub fn choose(n: usize, lens: &[usize]) -> (Vec<FftGroup>, Vec<usize>) {
        choose_with(&Model::CPU, n, lens)
    }

    /// [`choose`] under `model`: a dynamic programme over the scales sorted
    /// by filter length, each run of consecutive scales either direct or one
    /// FFT group, minimising the model's total.
    pub fn choose_with(model: &Model, n: usize, lens: &[usize]) -> (Vec<FftGroup>, Vec<usize>) {
        let mut order: Vec<usize> = (0..lens.len()).collect();
        order.sort_by_key(|&i| (lens[i], i));
        let sorted: Vec<usize> = order.iter().map(|&i| lens[i]).collect();
        let lmax = *sorted.last().expect("at least one scale");
        let (sizes, block_sizes) = match model.sizes {
            Sizes::Fast => {
                let sizes = fast_sizes(2 * single_bound(n, lmax) + 16);
                let block_sizes: Vec<usize> = sizes
                    .iter()
                    .copied()
                    .filter(|&m| m.is_power_of_two() || (m % 3 == 0 && (m / 3).is_power_of_two()))
                    .collect();
                (sizes, block_sizes)
            }
            Sizes::PowersOfTwoUpTo(max) => {
                let sizes: Vec<usize> = (4..usize::BITS)
                    .map(|k| 1usize << k)
                    .take_while(|&m| m <= max)
                    .collect();
                (sizes.clone(), sizes)
            }
        };
        let s = sorted.len();
        // best[j] = cheapest way to run sorted[..j]; choice[j] = (start, kind).
        let mut best = vec![f64::INFINITY; s + 1];
        let mut choice = vec![(0usize, None); s + 1];
        best[0] = 0.0;
        for j in 1..=s {
            let mut direct_sum = 0.0;
            for i in (0..j).rev() {
                direct_sum += model.direct(n, sorted[i]);
                let base = best[i];
                if base + direct_sum < best[j] {
                    best[j] = base + direct_sum;
                    choice[j] = (i, None);
                }
                let g = best_group(model, n, &sorted[i..j], &sizes, &block_sizes);
                if base + g.0 < best[j] {
                    best[j] = base + g.0;
                    choice[j] = (i, Some((g.1, g.2, g.3, g.4)));
                }
            }
        }
        let mut groups = Vec::new();
        let mut direct_scales = Vec::new();
        let mut j = s;
        while j > 0 {
            let (i, kind) = choice[j];
            let members: Vec<usize> = order[i..j].to_vec();
            match kind {
                None => direct_scales.extend(members),
                Some((size, lead, p, single)) => groups.push(FftGroup {
                    size,
                    lead,
                    block_outputs: p,
                    blocks: n.div_ceil(p),
                    single_block: single,
                    members,
                }),
            }
            j = i;
        }
        groups.reverse();
        direct_scales.sort_unstable();
        (groups, direct_scales)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn planner_caches_by_bits() {
        let p = CwtPlanner::new();
        let a = p.plan(100, &[1.0, 2.0]).unwrap();
        let b = p.plan(100, &[1.0, 2.0]).unwrap();
        assert!(Arc::ptr_eq(&a, &b));
        let _c = p.plan(101, &[1.0, 2.0]).unwrap();
        assert_eq!(p.cached(), 2);
    }

    #[test]
    fn every_scale_has_exactly_one_method() {
        let scales = crate::cwt::bench_scales(64).unwrap();
        for n in [1, 7, 100, 1024, 8192] {
            let plan = CwtPlan::new(n, &scales).unwrap();
            let mut seen = vec![0; scales.len()];
            for &i in plan.direct_scales() {
                seen[i] += 1;
            }
            for g in plan.groups() {
                assert!(g.size % 2 == 0);
                for &i in &g.members {
                    seen[i] += 1;
                }
            }
            assert!(seen.iter().all(|&c| c == 1), "n = {n}");
        }
    }

    #[test]
    fn kernel_is_exactly_the_filter() {
        let plan = CwtPlan::new(50, &[1.0, 3.7]).unwrap();
        assert_eq!(plan.kernel(1), kernel::filter(3.7).unwrap().as_slice());
        assert_eq!(plan.taps(1).len(), plan.kernel(1).len() + 1);
        assert_eq!(plan.offset(0), 17 / 2);
    }

    #[test]
    fn bad_plans_error() {
        assert!(CwtPlan::new(0, &[1.0]).is_err());
        assert!(CwtPlan::new(10, &[]).is_err());
        assert!(CwtPlan::new(10, &[0.05]).is_err());
        assert!(CwtPlan::new(10, &[-1.0]).is_err());
    }
}
