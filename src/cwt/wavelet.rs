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
//! # Complex wavelets (not implemented)
//! `cmor`, `cgau`, `shan`, `fbsp` have complex ψ; `pywt.cwt` then conjugates
//! the integrated table and returns complex coefficients. The seam is ready
//! for them: [`Wavelet::is_complex`] is the one question a caller asks before
//! choosing an output type, and a complex wavelet would be two real kernel
//! tables (real and imaginary part of `conj(int_psi)`) run through the same
//! real plan and backends, the output interleaved as complex. Every wavelet
//! here is real, so [`Wavelet::is_complex`] is `false` throughout.

use std::collections::HashMap;
use std::fmt;
use std::str::FromStr;
use std::sync::{Arc, Mutex, OnceLock};

use crate::error::{Error, Result};

/// A real mother wavelet of PyWavelets.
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
}

/// Every wavelet, in the order their names are listed in messages.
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

/// The names accepted by [`Wavelet::from_str`], for error messages.
pub const NAMES: &str = "morl, mexh, gaus1, gaus2, gaus3, gaus4, gaus5, gaus6, gaus7, gaus8";

impl Wavelet {
    /// PyWavelets' name of the wavelet (`morl`, `mexh`, `gaus3`, …).
    pub fn name(self) -> String {
        match self {
            Wavelet::Morl => "morl".into(),
            Wavelet::Mexh => "mexh".into(),
            Wavelet::Gaus(n) => format!("gaus{n}"),
        }
    }

    /// ψ(t), `t` in the wavelet's own time unit: the expression of
    /// PyWavelets 1.9.0's C source (`cwt.template.c`), operation for
    /// operation, powers through libm's `pow` as there, so that the tables
    /// agree to the last bit with the same libm.
    ///
    /// `pow(t, 2.0)` is not always `t·t` (glibc's `pow` is within 1 ulp, not
    /// correctly rounded: at t = −3.433040078201368 it returns 1 ulp above
    /// `t·t`), and a single ulp of ψ anywhere moves the end of the
    /// integrated table (a sum that cancels to ~1e-8 for gausN) by ~1e-16,
    /// i.e. ~1e-9 of the smallest scales' rows. The exponent goes through
    /// [`std::hint::black_box`] so that the compiler cannot rewrite
    /// `powf(2.0)` as a multiplication.
    pub fn psi(self, t: f64) -> f64 {
        use std::f64::consts::PI;
        let p = |k: f64| t.powf(std::hint::black_box(k));
        match self {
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
        }
    }

    /// The support [lower, upper] PyWavelets integrates ψ over.
    pub fn support(self) -> (f64, f64) {
        match self {
            Wavelet::Morl | Wavelet::Mexh => (-8.0, 8.0),
            Wavelet::Gaus(_) => (-5.0, 5.0),
        }
    }

    /// Whether ψ is complex (then `pywt.cwt` returns complex coefficients).
    /// No wavelet implemented here is; see the module docs.
    pub fn is_complex(self) -> bool {
        false
    }

    /// Half-width of the cone of influence, in units of the scale: the
    /// time from a spike (or a record's end) at which the wavelet power it
    /// leaves has fallen by e⁻² (Torrence & Compo 1998): √2 for the
    /// envelope exp(−t²/2) of `morl` and `mexh`, 1 for the exp(−t²) of `gausN`.
    pub fn coi_scales(self) -> f64 {
        match self {
            Wavelet::Morl | Wavelet::Mexh => std::f64::consts::SQRT_2,
            Wavelet::Gaus(_) => 1.0,
        }
    }

    /// PyWavelets' centre frequency (cycles per unit time) at `precision`:
    /// `pywt.central_frequency(wavelet, precision)`, which `pywt.cwt` uses
    /// for its frequencies (`f = cf / (a · sampling_period)`). PyWavelets
    /// finds the largest bin of `|fft(ψ)|` on the `2^precision`-point grid,
    /// so the value is `k/(upper − lower)` for an integer `k` (morl 0.8125,
    /// mexh 0.25, gaus1 0.2 at precision ≥ 4); computed once per
    /// (wavelet, precision) and cached.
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
        let mut psi: Vec<f64> = x.iter().map(|&t| self.psi(t)).collect();
        let len = psi.len();
        let fft = realfft::RealFftPlanner::<f64>::new().plan_fft_forward(len);
        let mut spec = fft.make_output_vec();
        fft.process(&mut psi, &mut spec)
            .expect("FFT buffer sizes are consistent");
        // PyWavelets: index = argmax(|fft(ψ)[1:]|) + 2, folded to
        // len − index + 2 above len/2; i.e. the bin k ∈ [1, len) of the
        // largest magnitude, as min(k, len − k). |X[k]| = |X[len − k]| for
        // real ψ, so the half spectrum 1 … len/2 holds every candidate; the
        // first maximum wins, as numpy's argmax.
        let mut best = (1usize, f64::NEG_INFINITY);
        for (k, c) in spec.iter().enumerate().skip(1) {
            let m = c.norm();
            if m > best.1 {
                best = (k, m);
            }
        }
        let (lo, hi) = self.support();
        let domain = hi - lo;
        // The same expression as PyWavelets, for the same rounding.
        1.0 / (domain / best.0 as f64)
    }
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
        let w = match s {
            "morl" => Wavelet::Morl,
            "mexh" => Wavelet::Mexh,
            _ => match s.strip_prefix("gaus").and_then(|d| d.parse::<u8>().ok()) {
                Some(n @ 1..=8) if s.len() == 5 => Wavelet::Gaus(n),
                _ => {
                    return Err(Error::invalid(
                        "wavelet",
                        s,
                        format!(
                            "must be one of {NAMES} (PyWavelets' real wavelets; complex ones such as cmor are not supported)"
                        ),
                    ))
                }
            },
        };
        Ok(w)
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

/// What fixes the §8 kernels besides the scale: the wavelet and the
/// precision of its integrated table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct KernelSpec {
    /// The mother wavelet.
    pub wavelet: Wavelet,
    /// Table length exponent.
    pub precision: Precision,
}

impl KernelSpec {
    /// A spec from its parts.
    pub fn new(wavelet: Wavelet, precision: Precision) -> Self {
        KernelSpec { wavelet, precision }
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
        write!(f, "{} (precision {})", self.wavelet, self.precision)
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
/// (linspace `start + k·step`, sequential cumsum, then times the step).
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
                acc += spec.wavelet.psi(t);
                acc * step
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
        for bad in [
            "gaus0",
            "gaus9",
            "gaus10",
            "gaus01",
            "cmor1.5-1.0",
            "",
            "Morl",
        ] {
            let e = bad.parse::<Wavelet>().unwrap_err().to_string();
            assert!(e.contains("wavelet") && e.contains("mexh"), "{bad}: {e}");
        }
    }

    #[test]
    fn precision_bounds() {
        assert!(Precision::new("p", 0).is_err());
        assert!(Precision::new("p", 21).is_err());
        assert_eq!(Precision::new("p", 10).unwrap(), Precision::LEGACY);
        assert_eq!(Precision::new("p", 1).unwrap().table_len(), 2);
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
            let w: Wavelet = name.parse().unwrap();
            for (&p, &f) in ps.iter().zip(&row) {
                let got = w.center_frequency(Precision::new("p", p).unwrap());
                assert_eq!(got, f, "{name} precision {p}");
            }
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
