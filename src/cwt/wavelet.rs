//! The wavelet seam: which mother wavelet ψ the transform uses and how finely
//! PyWavelets discretises it.
//!
//! A [`Wavelet`] is a function ψ(t), a support [lower, upper] (in its own time
//! unit) and a centre frequency; everything else (the integrated-wavelet
//! table, the per-scale filters, the planner, the CPU and GPU backends) is
//! generic over it, because `pywt.cwt` treats every real wavelet alike: it
//! integrates ψ on `2^precision` points, samples that table per scale,
//! convolves, differences and multiplies by `−√a` (MODEL.md §8). A
//! [`KernelSpec`] pairs a wavelet with the `precision`.
//!
//! The real wavelets of PyWavelets are here: `morl`, `mexh` and `gaus1` …
//! `gaus8`, each ψ written exactly as PyWavelets 1.9.0's C source
//! (`pywt/_extensions/c/cwt.template.c`), signs included. PyWavelets' signs
//! are its own, not `(−1)^N dᴺ/dtᴺ e^{−t²}` throughout: gaus1, gaus4, gaus5
//! and gaus8 are `+dᴺ/dtᴺ e^{−t²}` (normalised), gaus2, gaus3, gaus6 and
//! gaus7 its negative; so gaus1 is negative for t > 0 and gaus2 positive at
//! 0 (a Mexican-hat shape). Odd orders are antisymmetric, and `pywt.cwt`
//! applies no extra flip for them (it reverses the sampled table and
//! multiplies by `−√a` for every wavelet alike, as [`super::kernel`] does).
//!
//! # Complex wavelets
//! `cmorB-C`, `shanB-C` and `fbspM-B-C` have complex ψ; `pywt.cwt` then
//! conjugates the integrated table and returns complex coefficients. For a
//! real signal the convolution with a complex table is two real ones, so a
//! complex wavelet runs as two real kernels — [`Part::Re`] and [`Part::Im`]
//! of `conj(int_psi)` — through the same real plan and backends (CPU and
//! GPU alike), and the caller interleaves them
//! ([`crate::cwt::transform_complex_f32`]). [`Wavelet::is_complex`] is the
//! one question a caller asks before choosing an output type. `cgauN` is
//! not implemented.

use std::collections::HashMap;
use std::fmt;
use std::str::FromStr;
use std::sync::{Arc, Mutex, OnceLock};

use crate::error::{Error, Result};

/// A mother wavelet of PyWavelets: the real `morl`, `mexh`, `gausN` and the
/// complex `cmorB-C`, `shanB-C`, `fbspM-B-C`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Wavelet {
    /// `morl`: ψ(t) = cos(5t)·exp(−t²/2) on [−8, 8].
    #[default]
    Morl,
    /// `mexh`: the Mexican hat, ψ(t) = 2/(√3·π^{1/4})·(1 − t²)·exp(−t²/2) on [−8, 8].
    Mexh,
    /// `gausN`, N = 1 … 8: the N-th derivative of a Gaussian, normalised as
    /// PyWavelets does, on [−5, 5].
    Gaus(u8),
    /// `cmorB-C`, the complex Morlet: ψ(t) = exp(2πiCt)·exp(−t²/B)/√(πB)
    /// on [−8, 8]; B the bandwidth, C the centre frequency (cycles per unit time).
    Cmor {
        /// B.
        bandwidth: Param,
        /// C.
        center: Param,
    },
    /// `shanB-C`, the complex Shannon: ψ(t) = √B·sinc(Bt)·exp(2πiCt) on
    /// [−20, 20], sinc(u) = sin(πu)/(πu).
    Shan {
        /// B.
        bandwidth: Param,
        /// C.
        center: Param,
    },
    /// `fbspM-B-C`, the frequency B-spline: ψ(t) = √B·sinc(Bt/M)^M·exp(2πiCt)
    /// on [−20, 20], M = 1 … [`MAX_FBSP_ORDER`].
    Fbsp {
        /// M.
        order: u8,
        /// B.
        bandwidth: Param,
        /// C.
        center: Param,
    },
}

/// A complex wavelet's bandwidth or centre frequency B, C (cycles per the
/// wavelet's unit time) as given: finite, in (0, [`MAX_PARAM`]], compared
/// and hashed by its bits (so a [`Wavelet`] can key the table caches).
#[derive(Debug, Clone, Copy)]
pub struct Param(f64);

impl Param {
    /// The value as given (and as [`Wavelet::name`] writes it).
    pub fn get(self) -> f64 {
        self.0
    }

    /// The value ψ is computed with: rounded to float32, because PyWavelets
    /// keeps B and C in C `float`s (`wavelets.h`), so that `cmor0.7-2.5`
    /// is computed there with B = 0.699999988079071 (its
    /// `bandwidth_frequency` says so). Without the rounding the tables
    /// differ from PyWavelets' by ~1e-8 relative.
    pub fn as_pywt(self) -> f64 {
        f64::from(self.0 as f32)
    }
}

impl PartialEq for Param {
    fn eq(&self, other: &Self) -> bool {
        self.0.to_bits() == other.0.to_bits()
    }
}

impl Eq for Param {}

impl std::hash::Hash for Param {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.0.to_bits().hash(state)
    }
}

impl fmt::Display for Param {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// Largest B or C accepted (PyWavelets has no bound; beyond a few dozen the
/// wavelet is aliased on any table this crate builds).
pub const MAX_PARAM: f64 = 1000.0;

/// Largest spline order M of `fbspM-B-C` accepted (PyWavelets: any integer ≥ 1).
pub const MAX_FBSP_ORDER: u8 = 20;

/// Every real wavelet, in the order their names are listed in messages.
pub const ALL: [Wavelet; 10] = [
    Wavelet::Morl,
    Wavelet::Mexh,
    Wavelet::Gaus(1),
    Wavelet::Gaus(2),
    Wavelet::Gaus(3),
    Wavelet::Gaus(4),
    Wavelet::Gaus(5),
    Wavelet::Gaus(6),
    Wavelet::Gaus(7),
    Wavelet::Gaus(8),
];

/// The complex families, as PyWavelets names them (`pywt.wavelist(kind='continuous')`).
pub const COMPLEX_FAMILIES: [&str; 3] = ["cmor", "shan", "fbsp"];

/// The names accepted by [`Wavelet::from_str`], for error messages.
pub const NAMES: &str =
    "morl, mexh, gaus1 … gaus8, cmorB-C, shanB-C, fbspM-B-C (e.g. cmor1.5-1.0, fbsp2-1.0-0.5)";

impl Wavelet {
    /// PyWavelets' name of the wavelet (`morl`, `gaus3`, `cmor1.5-1`, …;
    /// the parameters as Rust writes the numbers, which read back exactly).
    pub fn name(self) -> String {
        match self {
            Wavelet::Morl => "morl".into(),
            Wavelet::Mexh => "mexh".into(),
            Wavelet::Gaus(n) => format!("gaus{n}"),
            Wavelet::Cmor { bandwidth, center } => format!("cmor{bandwidth}-{center}"),
            Wavelet::Shan { bandwidth, center } => format!("shan{bandwidth}-{center}"),
            Wavelet::Fbsp {
                order,
                bandwidth,
                center,
            } => format!("fbsp{order}-{bandwidth}-{center}"),
        }
    }

    /// ψ(t) of a real wavelet, `t` in the wavelet's own time unit: the
    /// expression of PyWavelets 1.9.0's C source (`cwt.template.c`),
    /// operation for operation, powers through libm's `pow` as there, so
    /// that the tables agree to the last bit with the same libm. For a
    /// complex wavelet, its real part (see [`Wavelet::psi_parts`]).
    ///
    /// `pow(t, 2.0)` is not always `t·t` (glibc's `pow` is within 1 ulp, not
    /// correctly rounded: at t = −3.433040078201368 it returns 1 ulp above
    /// `t·t`), and a single ulp of ψ anywhere moves the end of the
    /// integrated table (a sum that cancels to ~1e-8 for gausN) by ~1e-16,
    /// i.e. ~1e-9 of the smallest scales' rows. The exponent goes through
    /// [`std::hint::black_box`] so that the compiler cannot rewrite
    /// `powf(2.0)` as a multiplication.
    pub fn psi(self, t: f64) -> f64 {
        self.psi_parts(t).0
    }

    /// (Re ψ(t), Im ψ(t)): for the complex wavelets the expressions of
    /// PyWavelets 1.9.0's `cmor`, `shan` and `fbsp` (`cwt.template.c`),
    /// operation for operation; Im = 0 for the real ones.
    pub fn psi_parts(self, t: f64) -> (f64, f64) {
        use std::f64::consts::PI;
        let p = |k: f64| t.powf(std::hint::black_box(k));
        let real = match self {
            Wavelet::Morl => (5.0 * t).cos() * (-p(2.0) / 2.0).exp(),
            Wavelet::Mexh => {
                (1.0 - p(2.0)) * (-p(2.0) / 2.0).exp() * 2.0 / (3f64.sqrt() * PI.sqrt().sqrt())
            }
            Wavelet::Gaus(n) => {
                let g = (-p(2.0)).exp();
                let c = (PI / 2.0).sqrt();
                match n {
                    1 => -2.0 * t * g / c.sqrt(),
                    2 => -2.0 * (2.0 * p(2.0) - 1.0) * g / (3.0 * c).sqrt(),
                    3 => -4.0 * (-2.0 * p(3.0) + 3.0 * t) * g / (15.0 * c).sqrt(),
                    4 => 4.0 * (-12.0 * p(2.0) + 4.0 * p(4.0) + 3.0) * g / (105.0 * c).sqrt(),
                    5 => {
                        8.0 * (-4.0 * p(5.0) + 20.0 * p(3.0) - 15.0 * t) * g
                            / (105.0 * 9.0 * c).sqrt()
                    }
                    6 => {
                        -8.0 * (8.0 * p(6.0) - 60.0 * p(4.0) + 90.0 * p(2.0) - 15.0) * g
                            / (105.0 * 9.0 * 11.0 * c).sqrt()
                    }
                    7 => {
                        -16.0 * (-8.0 * p(7.0) + 84.0 * p(5.0) - 210.0 * p(3.0) + 105.0 * t) * g
                            / (105.0 * 9.0 * 11.0 * 13.0 * c).sqrt()
                    }
                    8 => {
                        16.0 * (16.0 * p(8.0) - 224.0 * p(6.0) + 840.0 * p(4.0) - 840.0 * p(2.0)
                            + 105.0)
                            * g
                            / (105.0 * 9.0 * 11.0 * 13.0 * 15.0 * c).sqrt()
                    }
                    _ => unreachable!("gaus order checked when parsed"),
                }
            }
            Wavelet::Cmor { bandwidth, center } => {
                let (fb, fc) = (bandwidth.as_pywt(), center.as_pywt());
                let env = (-p(2.0) / fb).exp();
                let norm = (PI * fb).sqrt();
                let arg = 2.0 * PI * fc * t;
                return (arg.cos() * env / norm, arg.sin() * env / norm);
            }
            Wavelet::Shan { bandwidth, center } => {
                let (fb, fc) = (bandwidth.as_pywt(), center.as_pywt());
                let arg = 2.0 * PI * fc * t;
                let (mut re, mut im) = (arg.cos() * fb.sqrt(), arg.sin() * fb.sqrt());
                if t != 0.0 {
                    let u = t * fb * PI;
                    re *= u.sin() / u;
                    im *= u.sin() / u;
                }
                return (re, im);
            }
            Wavelet::Fbsp {
                order,
                bandwidth,
                center,
            } => {
                let (m, fb, fc) = (f64::from(order), bandwidth.as_pywt(), center.as_pywt());
                let arg = 2.0 * PI * fc * t;
                if t == 0.0 {
                    return (arg.cos() * fb.sqrt(), arg.sin() * fb.sqrt());
                }
                let u = PI * t * fb / m;
                let s = (u.sin() / u).powf(m);
                return (arg.cos() * fb.sqrt() * s, arg.sin() * fb.sqrt() * s);
            }
        };
        (real, 0.0)
    }

    /// The support [lower, upper] PyWavelets integrates ψ over.
    pub fn support(self) -> (f64, f64) {
        match self {
            Wavelet::Morl | Wavelet::Mexh | Wavelet::Cmor { .. } => (-8.0, 8.0),
            Wavelet::Gaus(_) => (-5.0, 5.0),
            Wavelet::Shan { .. } | Wavelet::Fbsp { .. } => (-20.0, 20.0),
        }
    }

    /// Whether ψ is complex (then `pywt.cwt` returns complex coefficients,
    /// and the transform is the two real [`Part`]s).
    pub fn is_complex(self) -> bool {
        matches!(
            self,
            Wavelet::Cmor { .. } | Wavelet::Shan { .. } | Wavelet::Fbsp { .. }
        )
    }

    /// Half-width of the cone of influence, in units of the scale: the
    /// time from a spike (or a record's end) at which the wavelet power it
    /// leaves has fallen by e⁻² (Torrence & Compo 1998), i.e. where |ψ|'s
    /// envelope has fallen by e⁻¹: √2 for the exp(−t²/2) of `morl` and
    /// `mexh`, 1 for the exp(−t²) of `gausN`, √B for the exp(−t²/B) of
    /// `cmorB-C`; for `shan` and `fbsp` the first t where |sinc(Bt/M)|^M =
    /// e⁻¹ (M = 1 for `shan`).
    pub fn coi_scales(self) -> f64 {
        match self {
            Wavelet::Morl | Wavelet::Mexh => std::f64::consts::SQRT_2,
            Wavelet::Gaus(_) => 1.0,
            Wavelet::Cmor { bandwidth, .. } => bandwidth.as_pywt().sqrt(),
            Wavelet::Shan { bandwidth, .. } => sinc_level((-1.0f64).exp()) / bandwidth.as_pywt(),
            Wavelet::Fbsp {
                order, bandwidth, ..
            } => {
                let m = f64::from(order);
                sinc_level((-1.0 / m).exp()) * m / bandwidth.as_pywt()
            }
        }
    }

    /// PyWavelets' centre frequency (cycles per unit time) at `precision`:
    /// `pywt.central_frequency(wavelet, precision)`, which `pywt.cwt` uses
    /// for its frequencies (`f = cf / (a · sampling_period)`). PyWavelets
    /// finds the largest bin of `|fft(ψ)|` on the `2^precision`-point grid,
    /// so the value is `k/(upper − lower)` for an integer `k` (morl 0.8125,
    /// mexh 0.25, gaus1 0.2 at precision ≥ 4; C for `cmorB-C` where C·16 is
    /// an integer); computed once per (wavelet, precision) and cached.
    pub fn center_frequency(self, precision: Precision) -> f64 {
        type Key = (Wavelet, u32);
        static CACHE: OnceLock<Mutex<HashMap<Key, f64>>> = OnceLock::new();
        let key = (self, precision.get());
        let cache = CACHE.get_or_init(Default::default);
        if let Some(&f) = cache.lock().expect("centre-frequency cache").get(&key) {
            return f;
        }
        let f = self.compute_center_frequency(precision);
        cache.lock().expect("centre-frequency cache").insert(key, f);
        f
    }

    fn compute_center_frequency(self, precision: Precision) -> f64 {
        let x = grid(self.support(), precision.table_len());
        let len = x.len();
        // PyWavelets: index = argmax(|fft(ψ)[1:]|) + 2, folded to
        // len − index + 2 above len/2; i.e. the first bin k ∈ [1, len) of
        // the largest magnitude (numpy's argmax), then min(k, len − k).
        let k = if self.is_complex() {
            let mut buf: Vec<rustfft::num_complex::Complex<f64>> = x
                .iter()
                .map(|&t| {
                    let (re, im) = self.psi_parts(t);
                    rustfft::num_complex::Complex::new(re, im)
                })
                .collect();
            rustfft::FftPlanner::<f64>::new()
                .plan_fft_forward(len)
                .process(&mut buf);
            let mut best = (1usize, f64::NEG_INFINITY);
            for (k, c) in buf.iter().enumerate().skip(1) {
                let m = c.norm();
                if m > best.1 {
                    best = (k, m);
                }
            }
            best.0.min(len - best.0)
        } else {
            let mut psi: Vec<f64> = x.iter().map(|&t| self.psi(t)).collect();
            let fft = realfft::RealFftPlanner::<f64>::new().plan_fft_forward(len);
            let mut spec = fft.make_output_vec();
            fft.process(&mut psi, &mut spec)
                .expect("FFT buffer sizes are consistent");
            // |X[k]| = |X[len − k]| for real ψ, so the half spectrum
            // 1 … len/2 holds every candidate.
            let mut best = (1usize, f64::NEG_INFINITY);
            for (k, c) in spec.iter().enumerate().skip(1) {
                let m = c.norm();
                if m > best.1 {
                    best = (k, m);
                }
            }
            best.0
        };
        let (lo, hi) = self.support();
        let domain = hi - lo;
        // The same expression as PyWavelets, for the same rounding.
        1.0 / (domain / k as f64)
    }
}

/// The first u > 0 where sin(πu)/(πu) falls to `level` ∈ (0, 1), by
/// bisection on (0, 1) (sinc decreases there from 1 to 0).
fn sinc_level(level: f64) -> f64 {
    let sinc = |u: f64| (std::f64::consts::PI * u).sin() / (std::f64::consts::PI * u);
    let (mut lo, mut hi) = (1e-9, 1.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if sinc(mid) > level {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

impl fmt::Display for Wavelet {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name())
    }
}

impl FromStr for Wavelet {
    type Err = Error;
    /// Parses PyWavelets' name; the error names `wavelet` and the choices.
    fn from_str(s: &str) -> Result<Self> {
        let bad = |why: String| Error::invalid("wavelet", s, why);
        let w = match s {
            "morl" => Wavelet::Morl,
            "mexh" => Wavelet::Mexh,
            _ if s.len() >= 4 && COMPLEX_FAMILIES.contains(&&s[..4]) => {
                return parse_complex(&s[..4], &s[4..]).map_err(bad)
            }
            _ => match s.strip_prefix("gaus").and_then(|d| d.parse::<u8>().ok()) {
                Some(n @ 1..=8) if s.len() == 5 => Wavelet::Gaus(n),
                _ => {
                    return Err(bad(format!(
                        "must be one of {NAMES} (PyWavelets' names; cgauN is not supported)"
                    )))
                }
            },
        };
        Ok(w)
    }
}

/// `cmor`/`shan`/`fbsp` and the text after the family: B-C (M-B-C for
/// `fbsp`), each a decimal number as PyWavelets reads it (digits with an
/// optional fraction). The error says what is wrong and what is allowed.
fn parse_complex(family: &str, rest: &str) -> std::result::Result<Wavelet, String> {
    let (form, example, legacy) = match family {
        "fbsp" => ("fbspM-B-C", "fbsp2-1.0-0.5", "fbsp2-1.0-0.5"),
        "shan" => ("shanB-C", "shan1.5-1.0", "shan0.5-1.0"),
        _ => ("cmorB-C", "cmor1.5-1.0", "cmor1.0-0.5"),
    };
    let usage = format!(
        "must be {form}, with B the bandwidth and C the centre frequency{} (e.g. {example}; \
         PyWavelets' deprecated bare '{family}' is {legacy})",
        if family == "fbsp" {
            " and M the spline order"
        } else {
            ""
        }
    );
    if rest.is_empty() {
        return Err(usage);
    }
    let mut nums = Vec::new();
    for part in rest.split('-') {
        let (int, frac) = part.split_once('.').unwrap_or((part, ""));
        let digits = |d: &str| d.bytes().all(|b| b.is_ascii_digit());
        if int.is_empty() || !digits(int) || !digits(frac) {
            return Err(usage);
        }
        nums.push(part.parse::<f64>().map_err(|_| usage.clone())?);
    }
    let param = |what: &str, v: f64| {
        if v.is_finite() && v > 0.0 && v <= MAX_PARAM {
            Ok(Param(v))
        } else {
            Err(format!(
                "{what} = {v} must be > 0 and at most {MAX_PARAM} ({form})"
            ))
        }
    };
    match (family, nums.as_slice()) {
        ("fbsp", &[m, b, c]) => {
            if !(m.fract() == 0.0 && (1.0..=f64::from(MAX_FBSP_ORDER)).contains(&m)) {
                return Err(format!(
                    "the spline order M = {m} must be an integer 1 … {MAX_FBSP_ORDER} ({form})"
                ));
            }
            Ok(Wavelet::Fbsp {
                order: m as u8,
                bandwidth: param("the bandwidth B", b)?,
                center: param("the centre frequency C", c)?,
            })
        }
        ("shan", &[b, c]) => Ok(Wavelet::Shan {
            bandwidth: param("the bandwidth B", b)?,
            center: param("the centre frequency C", c)?,
        }),
        ("cmor", &[b, c]) => Ok(Wavelet::Cmor {
            bandwidth: param("the bandwidth B", b)?,
            center: param("the centre frequency C", c)?,
        }),
        _ => Err(usage),
    }
}

/// PyWavelets' `precision`: the integrated-wavelet table has `2^precision`
/// points. 12 is PyWavelets ≥ 1.9's default; 10 reproduces PyWavelets ≤ 1.8
/// (which hard-codes it) and MATLAB's legacy `cwt`/`intwave`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Precision(u32);

impl Precision {
    /// Smallest precision accepted (a 2-point table).
    pub const MIN: u32 = 1;
    /// Largest precision accepted (a 2^20-point table, 8 MiB of f64).
    pub const MAX: u32 = 20;
    /// PyWavelets ≥ 1.9's default.
    pub const DEFAULT: Precision = Precision(12);
    /// PyWavelets ≤ 1.8 and MATLAB's legacy `cwt`.
    pub const LEGACY: Precision = Precision(10);

    /// Checks `p` against [`Precision::MIN`] … [`Precision::MAX`]; `name`
    /// is the option or key the user spelt (`--precision`, `transform.precision`).
    pub fn new(name: &str, p: i64) -> Result<Precision> {
        if (Self::MIN as i64..=Self::MAX as i64).contains(&p) {
            Ok(Precision(p as u32))
        } else {
            Err(Error::invalid(
                name,
                p,
                format!(
                    "must be an integer {} … {} (table of 2^precision points; 12 = PyWavelets >= 1.9, 10 = PyWavelets <= 1.8 and MATLAB's legacy cwt)",
                    Self::MIN,
                    Self::MAX
                ),
            ))
        }
    }

    /// The exponent.
    pub fn get(self) -> u32 {
        self.0
    }

    /// Points of the integrated-wavelet table, `2^precision`.
    pub fn table_len(self) -> usize {
        1usize << self.0
    }
}

impl Default for Precision {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl fmt::Display for Precision {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// Which real part of `conj(int_psi)` a kernel carries. A real wavelet has
/// only [`Part::Re`]; a complex wavelet's transform of a real signal is
/// `W_Re + i·W_Im`, each a real transform with one part of the conjugated
/// table (`pywt.cwt` conjugates the table of a complex wavelet).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Part {
    /// Re conj(int_psi) = Re int_psi: the whole kernel of a real wavelet.
    #[default]
    Re,
    /// Im conj(int_psi) = −Im int_psi.
    Im,
}

/// What fixes the §8 kernels besides the scale: the wavelet, the
/// precision of its integrated table, and (complex wavelets) the part.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct KernelSpec {
    /// The mother wavelet.
    pub wavelet: Wavelet,
    /// Table length exponent.
    pub precision: Precision,
    /// The part of the conjugated table; [`Part::Re`] for a real wavelet.
    pub part: Part,
}

impl KernelSpec {
    /// The spec of `wavelet` at `precision`, its real part ([`Part::Re`]:
    /// the whole kernel of a real wavelet).
    pub fn new(wavelet: Wavelet, precision: Precision) -> Self {
        KernelSpec {
            wavelet,
            precision,
            part: Part::Re,
        }
    }

    /// The real kernels whose transforms make this wavelet's: `[Re]` for a
    /// real wavelet, `[Re, Im]` for a complex one.
    pub fn parts(&self) -> Vec<KernelSpec> {
        let re = KernelSpec {
            part: Part::Re,
            ..*self
        };
        if self.wavelet.is_complex() {
            vec![
                re,
                KernelSpec {
                    part: Part::Im,
                    ..re
                },
            ]
        } else {
            vec![re]
        }
    }

    /// The wavelet's centre frequency at this precision (cycles per unit time).
    pub fn center_frequency(&self) -> f64 {
        self.wavelet.center_frequency(self.precision)
    }

    /// Pseudo-frequency (Hz) of scale `a` (samples) at sampling rate `fs`
    /// (Hz): `cf·fs/a` (within an ulp or two of `pywt.cwt`'s
    /// `cf / a / sampling_period`; the Python package computes it pywt's way).
    pub fn scale_to_frequency(&self, scale: f64, fs: f64) -> f64 {
        self.center_frequency() * fs / scale
    }

    /// Scale (samples) whose pseudo-frequency is `f` (Hz) at sampling rate `fs` (Hz).
    pub fn frequency_to_scale(&self, freq: f64, fs: f64) -> f64 {
        self.center_frequency() * fs / freq
    }

    /// The integrated-wavelet table of this spec (built once per process).
    pub fn table(&self) -> Arc<IntegratedTable> {
        static CACHE: OnceLock<Mutex<HashMap<KernelSpec, Arc<IntegratedTable>>>> = OnceLock::new();
        let cache = CACHE.get_or_init(Default::default);
        if let Some(t) = cache.lock().expect("table cache").get(self) {
            return t.clone();
        }
        let t = Arc::new(IntegratedTable::new(*self));
        cache
            .lock()
            .expect("table cache")
            .entry(*self)
            .or_insert(t)
            .clone()
    }
}

impl fmt::Display for KernelSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} (precision {})", self.wavelet, self.precision)?;
        match (self.wavelet.is_complex(), self.part) {
            (true, Part::Re) => f.write_str(", real part"),
            (true, Part::Im) => f.write_str(", imaginary part"),
            _ => Ok(()),
        }
    }
}

/// `np.linspace(lo, hi, len)` as numpy computes it: `k·step + lo`, the
/// last point exactly `hi`.
fn grid((lo, hi): (f64, f64), len: usize) -> Vec<f64> {
    let step = (hi - lo) / (len - 1) as f64;
    (0..len)
        .map(|k| {
            if k == len - 1 {
                hi
            } else {
                k as f64 * step + lo
            }
        })
        .collect()
}

/// The integrated-wavelet table `cumsum(ψ(x_k))·Δ` on `2^precision`
/// points of the support, computed exactly as PyWavelets' numpy code
/// (linspace `start + k·step`, sequential cumsum, then times the step);
/// for a complex wavelet the spec's part of its conjugate (numpy's complex
/// cumsum adds the real and imaginary parts apart, and the product with
/// the real step is exact part by part).
pub struct IntegratedTable {
    /// `int_psi[k]`, k = 0 … 2^precision − 1.
    pub values: Vec<f64>,
    /// `x[1] − x[0]`, as numpy computes it.
    pub step: f64,
    /// `x[−1] − x[0]`: the support's width.
    pub width: f64,
}

impl IntegratedTable {
    fn new(spec: KernelSpec) -> Self {
        let x = grid(spec.wavelet.support(), spec.precision.table_len());
        let step = x[1] - x[0];
        let mut acc = 0.0;
        let values = x
            .iter()
            .map(|&t| {
                let (re, im) = spec.wavelet.psi_parts(t);
                match spec.part {
                    Part::Re => {
                        acc += re;
                        acc * step
                    }
                    Part::Im => {
                        acc += im;
                        -(acc * step)
                    }
                }
            })
            .collect();
        IntegratedTable {
            values,
            step,
            width: x[x.len() - 1] - x[0],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cone of influence against its definition: the wavelet power a
    /// spike leaves at `coi_scales() × a` from it is e⁻² of the power at the
    /// spike (for `morl`, of its Gaussian envelope: the cos(5t) carrier
    /// divided out; `mexh` has (1 − t²)² = 1 there). Measured on the CWT
    /// of a unit spike at scale 40 samples; tolerance 3 % (the discretised
    /// integrated wavelet at this scale).
    #[test]
    fn cone_of_influence_is_where_a_spike_s_power_falls_by_e_squared() {
        let a = 40.0;
        let mut x = vec![0.0; 801];
        x[400] = 1.0;
        for w in [Wavelet::Morl, Wavelet::Mexh] {
            // Precision 16: PyWavelets' default (10) samples the integrated
            // wavelet coarser than 1/a here, ±10 % sample to sample.
            let spec = KernelSpec::new(w, Precision::new("precision", 16).unwrap());
            let row = crate::cwt::kernel::naive_cwt_row_for(&spec, &x, a).unwrap();
            let t = w.coi_scales() * a;
            let at = |t: f64| {
                let k = 400.0 + t;
                let (i, f) = (k.floor() as usize, k - k.floor());
                row[i] * (1.0 - f) + row[i + 1] * f
            };
            let carrier = match w {
                Wavelet::Morl => (5.0 * t / a).cos(),
                _ => 1.0,
            };
            // at(t)·at(−t): a sub-sample offset of the response's centre
            // cancels to first order.
            let ratio = at(t) * at(-t) / (at(0.0) * carrier).powi(2);
            let want = (-2.0f64).exp();
            assert!(
                (ratio / want - 1.0).abs() < 0.03,
                "{}: power ratio {ratio} at {t} samples, want e^-2 = {want}",
                w.name()
            );
        }
    }

    #[test]
    fn names_round_trip_and_bad_names_error() {
        for w in ALL {
            assert_eq!(w.name().parse::<Wavelet>().unwrap(), w);
        }
        for bad in ["gaus0", "gaus9", "gaus10", "gaus01", "cgau1", "", "Morl"] {
            let e = bad.parse::<Wavelet>().unwrap_err().to_string();
            assert!(e.contains("wavelet") && e.contains("mexh"), "{bad}: {e}");
        }
    }

    /// The complex names round-trip (B, C as Rust writes them), and every
    /// malformed or out-of-range one is refused with the form it needs.
    #[test]
    fn complex_names_parse_and_bad_ones_say_the_form() {
        let w: Wavelet = "cmor1.5-1.0".parse().unwrap();
        assert!(w.is_complex());
        assert_eq!(w.name(), "cmor1.5-1");
        assert_eq!(w.name().parse::<Wavelet>().unwrap(), w);
        for name in [
            "shan0.5-1.0",
            "fbsp2-1.0-0.5",
            "fbsp20-3-0.25",
            "cmor1000-0.001",
        ] {
            let w: Wavelet = name.parse().unwrap();
            assert!(w.is_complex(), "{name}");
            assert_eq!(w.name().parse::<Wavelet>().unwrap(), w, "{name}");
        }
        match "fbsp3-0.4-1.25".parse::<Wavelet>().unwrap() {
            Wavelet::Fbsp {
                order,
                bandwidth,
                center,
            } => assert_eq!((order, bandwidth.get(), center.get()), (3, 0.4, 1.25)),
            other => panic!("{other:?}"),
        }
        for (bad, says) in [
            ("cmor", "cmor1.0-0.5"),
            ("shan", "shan0.5-1.0"),
            ("fbsp", "fbsp2-1.0-0.5"),
            ("cmor1.5", "cmorB-C"),
            ("cmor1.5-1.0-2", "cmorB-C"),
            ("cmor-1-1", "cmorB-C"),
            ("cmor1.5-", "cmorB-C"),
            ("cmor.5-1", "cmorB-C"),
            ("cmor1e3-1", "cmorB-C"),
            ("cmor0-1", "> 0"),
            ("cmor1-0.0", "> 0"),
            ("cmor1001-1", "at most 1000"),
            ("fbsp2-1", "fbspM-B-C"),
            ("fbsp0-1-1", "integer 1 … 20"),
            ("fbsp2.5-1-1", "integer 1 … 20"),
            ("fbsp21-1-1", "integer 1 … 20"),
        ] {
            let e = bad.parse::<Wavelet>().unwrap_err().to_string();
            assert!(e.contains("wavelet") && e.contains(says), "{bad}: {e}");
        }
        // PyWavelets spells "2.0" as an order too.
        assert!(matches!(
            "fbsp2.0-1-1".parse::<Wavelet>().unwrap(),
            Wavelet::Fbsp { order: 2, .. }
        ));
    }

    /// ψ of the complex wavelets against their closed forms, written here
    /// with B and C rounded to float32 as PyWavelets keeps them:
    /// cmor exp(2πiCt)·exp(−t²/B)/√(πB), shan √B·sinc(Bt)·exp(2πiCt),
    /// fbsp √B·sinc(Bt/M)^M·exp(2πiCt). 1e-14 relative to |ψ(0)|: the
    /// operation order differs from PyWavelets' C expression.
    #[test]
    fn complex_psi_is_the_closed_form_with_float32_parameters() {
        use std::f64::consts::PI;
        let f = |v: f64| f64::from(v as f32);
        let sinc = |u: f64| {
            if u == 0.0 {
                1.0
            } else {
                (PI * u).sin() / (PI * u)
            }
        };
        let (b, c) = (f(0.7), f(2.3));
        type Psi = Box<dyn Fn(f64) -> (f64, f64)>;
        let cases: [(&str, Psi); 3] = [
            (
                "cmor0.7-2.3",
                Box::new(move |t: f64| {
                    let a = (-t * t / b).exp() / (PI * b).sqrt();
                    (a * (2.0 * PI * c * t).cos(), a * (2.0 * PI * c * t).sin())
                }),
            ),
            (
                "shan0.7-2.3",
                Box::new(move |t: f64| {
                    let a = b.sqrt() * sinc(b * t);
                    (a * (2.0 * PI * c * t).cos(), a * (2.0 * PI * c * t).sin())
                }),
            ),
            (
                "fbsp3-0.7-2.3",
                Box::new(move |t: f64| {
                    let a = b.sqrt() * sinc(b * t / 3.0).powi(3);
                    (a * (2.0 * PI * c * t).cos(), a * (2.0 * PI * c * t).sin())
                }),
            ),
        ];
        for (name, want) in cases {
            let w: Wavelet = name.parse().unwrap();
            let scale = want(0.0).0;
            for t in [-7.3, -1.1, -0.2, 0.0, 0.05, 0.9, 2.6, 6.0] {
                let (re, im) = w.psi_parts(t);
                let (wr, wi) = want(t);
                assert!(
                    (re - wr).abs() <= 1e-14 * scale && (im - wi).abs() <= 1e-14 * scale,
                    "{name} at {t}: ({re}, {im}) vs ({wr}, {wi})"
                );
            }
            // Unrounded parameters would move ψ by ~1e-8: the rounding is there.
            let (re, _) = w.psi_parts(0.9);
            let exact = match w {
                Wavelet::Cmor { .. } => {
                    (-0.81f64 / 0.7).exp() / (PI * 0.7).sqrt() * (2.0 * PI * 2.3 * 0.9).cos()
                }
                _ => continue,
            };
            assert!(
                (re - exact).abs() > 1e-10,
                "{name}: B, C not rounded to float32"
            );
        }
    }

    /// The conjugate: the [`Part::Im`] table is minus the cumulative sum of
    /// Im ψ, the [`Part::Re`] table that of Re ψ; a real wavelet has one part.
    #[test]
    fn complex_tables_are_the_parts_of_the_conjugate() {
        let w: Wavelet = "cmor1.5-1.0".parse().unwrap();
        let p = Precision::new("p", 8).unwrap();
        let spec = KernelSpec::new(w, p);
        let parts = spec.parts();
        assert_eq!(parts.len(), 2);
        let (re, im) = (parts[0].table(), parts[1].table());
        let x = grid(w.support(), p.table_len());
        let (mut sr, mut si) = (0.0, 0.0);
        for (k, &t) in x.iter().enumerate() {
            let (a, b) = w.psi_parts(t);
            sr += a;
            si += b;
            assert_eq!(re.values[k], sr * re.step, "re {k}");
            assert_eq!(im.values[k], -(si * im.step), "im {k}");
        }
        assert!(im.values.iter().any(|&v| v != 0.0));
        assert_eq!(KernelSpec::new(Wavelet::Morl, p).parts().len(), 1);
    }

    /// `pywt.central_frequency(name, p)`, PyWavelets 1.9.0, complex
    /// wavelets at p = 1, 2, 3, 4, 8, 10, 12, 14 (the full complex spectrum's
    /// argmax; shan's is the largest ripple of its flat band, not C).
    #[test]
    fn complex_center_frequencies_follow_pywavelets() {
        let ps = [1, 2, 3, 4, 8, 10, 12, 14];
        let want: [(&str, [f64; 8]); 6] = [
            (
                "cmor1.5-1.0",
                [0.0625, 0.0625, 0.125, 0.0625, 1.0, 1.0, 1.0, 1.0],
            ),
            (
                "cmor0.7-2.5",
                [0.0625, 0.0625, 0.125, 0.3125, 2.5, 2.5, 2.5, 2.5],
            ),
            (
                "shan1.5-1.0",
                [0.025, 0.025, 0.025, 0.075, 0.275, 0.275, 0.275, 0.275],
            ),
            (
                "shan0.3-0.7",
                [
                    0.025,
                    0.025,
                    0.025,
                    0.075,
                    0.5750000000000001,
                    0.5750000000000001,
                    0.5750000000000001,
                    0.5750000000000001,
                ],
            ),
            (
                "fbsp2-1.0-0.5",
                [0.025, 0.025, 0.025, 0.125, 0.5, 0.5, 0.5, 0.5],
            ),
            (
                "fbsp3-0.4-1.25",
                [0.025, 0.025, 0.025, 0.125, 1.25, 1.25, 1.25, 1.25],
            ),
        ];
        for (name, row) in want {
            assert_center_frequencies(name, &ps, &row);
        }
    }

    /// The cone of influence of the complex wavelets against its
    /// definition: |ψ|'s envelope at `coi_scales()` is e⁻¹ of its value at 0
    /// (cmor exp(−t²/B); shan and fbsp |sinc(Bt/M)|^M), 1e-12.
    #[test]
    fn complex_cones_of_influence_are_where_the_envelope_falls_by_e() {
        for name in [
            "cmor1.5-1.0",
            "cmor0.7-2.5",
            "shan1.5-1.0",
            "fbsp2-1.0-0.5",
            "fbsp3-0.4-1.25",
        ] {
            let w: Wavelet = name.parse().unwrap();
            let t = w.coi_scales();
            let (re, im) = w.psi_parts(t);
            let (r0, i0) = w.psi_parts(0.0);
            let ratio = re.hypot(im) / r0.hypot(i0);
            assert!(
                (ratio - (-1.0f64).exp()).abs() < 1e-12,
                "{name}: envelope ratio {ratio} at {t}"
            );
        }
    }

    #[test]
    fn precision_bounds() {
        assert!(Precision::new("p", 0).is_err());
        assert!(Precision::new("p", 21).is_err());
        assert_eq!(Precision::new("p", 10).unwrap(), Precision::LEGACY);
        assert_eq!(Precision::new("p", 1).unwrap().table_len(), 2);
    }

    /// `name`'s centre frequency at each precision of `ps` is exactly `want`'s.
    fn assert_center_frequencies(name: &str, ps: &[i64], want: &[f64]) {
        let w: Wavelet = name.parse().unwrap();
        for (&p, &f) in ps.iter().zip(want) {
            let got = w.center_frequency(Precision::new("p", p).unwrap());
            assert_eq!(got, f, "{name} precision {p}");
        }
    }

    /// `pywt.central_frequency(name, p)`, PyWavelets 1.9.0, for
    /// p = 1, 2, 3, 4, 8, 10, 12, 14, 16: an independent table from the
    /// reference (the low precisions alias, which the argmax rule must
    /// reproduce, e.g. gaus7 0.8 at p = 4).
    #[test]
    fn center_frequencies_follow_pywavelets() {
        let ps = [1, 2, 3, 4, 8, 10, 12, 14, 16];
        let want: [(&str, [f64; 9]); 10] = [
            (
                "morl",
                [
                    0.0625, 0.0625, 0.0625, 0.0625, 0.8125, 0.8125, 0.8125, 0.8125, 0.8125,
                ],
            ),
            (
                "mexh",
                [0.0625, 0.0625, 0.0625, 0.25, 0.25, 0.25, 0.25, 0.25, 0.25],
            ),
            ("gaus1", [0.1, 0.2, 0.4, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2]),
            ("gaus2", [0.1, 0.1, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3]),
            ("gaus3", [0.1, 0.2, 0.4, 0.4, 0.4, 0.4, 0.4, 0.4, 0.4]),
            ("gaus4", [0.1, 0.1, 0.2, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5]),
            ("gaus5", [0.1, 0.2, 0.4, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5]),
            ("gaus6", [0.1, 0.1, 0.1, 0.6, 0.6, 0.6, 0.6, 0.6, 0.6]),
            ("gaus7", [0.1, 0.2, 0.2, 0.8, 0.6, 0.6, 0.6, 0.6, 0.6]),
            ("gaus8", [0.1, 0.1, 0.1, 0.6, 0.6, 0.6, 0.6, 0.6, 0.6]),
        ];
        for (name, row) in want {
            assert_center_frequencies(name, &ps, &row);
        }
    }

    #[test]
    fn odd_gaussians_are_antisymmetric_and_negative_right_of_zero() {
        for n in [1, 3, 5, 7] {
            let w = Wavelet::Gaus(n);
            for t in [0.3, 1.1, 2.0] {
                assert_eq!(w.psi(t), -w.psi(-t), "gaus{n} at {t}");
            }
            assert_eq!(w.psi(0.0), 0.0);
        }
        // PyWavelets 1.9.0's signs (`wavefun` values): gaus1 < 0 right of
        // zero, gaus2 > 0 at zero, gaus3 < 0 just right of zero, gaus4 > 0
        // at zero.
        assert!(Wavelet::Gaus(1).psi(0.5) < 0.0);
        assert!(Wavelet::Gaus(2).psi(0.0) > 0.0);
        assert!(Wavelet::Gaus(3).psi(0.1) < 0.0);
        assert!(Wavelet::Gaus(4).psi(0.0) > 0.0);
        for n in [2, 4, 6, 8] {
            let w = Wavelet::Gaus(n);
            assert_eq!(w.psi(1.3), w.psi(-1.3));
        }
    }
}
