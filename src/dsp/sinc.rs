//! Band-limited resampling with a Kaiser-windowed sinc kernel: one
//! operation that is both the anti-alias low-pass filter and the
//! interpolator, evaluated at arbitrary output times.
//!
//! The value at time τ is the normalised weighted sum
//!
//! ```text
//! y(τ) = Σ_k h_k x_k / Σ_k h_k,   h_k = Δt_k · sinc(2 f_c (τ − t_k)) · w((τ − t_k)/T)
//! ```
//!
//! over the input samples `(t_k, x_k)` within the half-width `T = Z/(2 f_c)`
//! (`Z` = [`ZERO_CROSSINGS`] zero crossings of the sinc on each side), where
//! `f_c` is the cutoff (Hz), `w` the Kaiser window of shape [`KAISER_BETA`]
//! and `Δt_k` the local sample spacing (half the distance between the
//! neighbouring samples: a record with small clock jitter is weighted by
//! the time each sample stands for). Dividing by `Σ h_k` makes a constant
//! come back exactly and keeps the gain right where the window is cut by
//! the record's end.
//!
//! # Accuracy (checked in `tests/compare_dsp.rs`)
//! For uniformly sampled input with `f_c ≤ 0.45·fs_in` (what [`Resampler`]
//! chooses), inside the record (≥ `T` from either end):
//! * passband: a sinusoid of frequency `f ≤ 0.75 f_c` comes back with an
//!   error below 2·10⁻⁴ of its amplitude ([`PASSBAND_ERROR`]; measured ≤ 8.2·10⁻⁵);
//! * stopband: a sinusoid of frequency `f ≥ 1.25 f_c` is attenuated to
//!   below 2·10⁻⁴ of its amplitude (−74 dB, [`STOPBAND_GAIN`]; measured ≤ 6.6·10⁻⁵).
//!
//! Within `T` of an end the window is one-sided and the error grows; the
//! compare pipeline keeps those samples out of its maps (it cuts records
//! with a margin and refuses one that does not cover the bridge).

/// Zero crossings of the sinc on each side of the kernel.
pub const ZERO_CROSSINGS: f64 = 16.0;
/// Shape parameter β of the Kaiser window (≈ 80 dB side lobes).
pub const KAISER_BETA: f64 = 8.0;
/// Cutoff as a fraction of the lower of the two Nyquist frequencies
/// (input and output) chosen by [`Resampler::between`].
pub const CUTOFF_FRACTION: f64 = 0.9;
/// Stated passband error (fraction of the amplitude) for `f ≤ 0.75 f_c`.
pub const PASSBAND_ERROR: f64 = 2e-4;
/// Stated stopband gain for `f ≥ 1.25 f_c`.
pub const STOPBAND_GAIN: f64 = 2e-4;

/// Modified Bessel function of the first kind, order 0 (power series; the
/// terms fall fast for the arguments ≤ β used here: relative error < 1e-15).
fn bessel_i0(x: f64) -> f64 {
    let q = x * x / 4.0;
    let (mut term, mut sum) = (1.0, 1.0);
    for k in 1..200 {
        term *= q / (k as f64 * k as f64);
        sum += term;
        if term < sum * 1e-17 {
            break;
        }
    }
    sum
}

/// A Kaiser-windowed sinc low-pass interpolator with cutoff `cutoff_hz`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resampler {
    /// Cutoff f_c (Hz).
    pub cutoff_hz: f64,
    i0_beta: f64,
}

impl Resampler {
    /// A kernel with cutoff `cutoff_hz` (Hz, finite and > 0).
    pub fn new(cutoff_hz: f64) -> Self {
        Resampler {
            cutoff_hz,
            i0_beta: bessel_i0(KAISER_BETA),
        }
    }

    /// The kernel for taking a record sampled at `fs_in` (Hz) to `fs_out`
    /// (Hz): cutoff [`CUTOFF_FRACTION`] of the lower Nyquist frequency, so
    /// that it is the anti-alias filter when `fs_out < fs_in` and a pure
    /// band-limited interpolator otherwise.
    pub fn between(fs_in: f64, fs_out: f64) -> Self {
        Resampler::new(CUTOFF_FRACTION * 0.5 * fs_in.min(fs_out))
    }

    /// Half-width T of the kernel (s): samples farther from τ do not count.
    pub fn half_width_s(&self) -> f64 {
        ZERO_CROSSINGS / (2.0 * self.cutoff_hz)
    }

    /// The kernel at time difference `d` (s), without the Δt weight.
    fn kernel(&self, d: f64) -> f64 {
        let hw = self.half_width_s();
        let r = d / hw;
        if r.abs() >= 1.0 {
            return 0.0;
        }
        let u = 2.0 * self.cutoff_hz * d;
        let sinc = if u.abs() < 1e-12 {
            1.0
        } else {
            let a = std::f64::consts::PI * u;
            a.sin() / a
        };
        let w = bessel_i0(KAISER_BETA * (1.0 - r * r).sqrt()) / self.i0_beta;
        sinc * w
    }

    /// The band-limited signal through the samples `(t, x)` (`t` strictly
    /// increasing, s) evaluated at each time of `at` (s). A time with no
    /// input sample within the half-width gets NaN (callers cut first, so
    /// that never happens inside the bridge window).
    pub fn resample(&self, t: &[f64], x: &[f64], at: &[f64]) -> Vec<f64> {
        self.plan(t, at).apply(x)
    }

    /// The weights of [`Resampler::resample`] from sample times `t` to the
    /// times `at`, computed once and applied to any number of signals on
    /// the same times (the rows of a map, the channels of a record).
    pub fn plan(&self, t: &[f64], at: &[f64]) -> ResamplePlan {
        let n = t.len();
        let hw = self.half_width_s();
        let spacing = |k: usize| -> f64 {
            match (k, n) {
                (_, 0 | 1) => 1.0,
                (0, _) => t[1] - t[0],
                (k, n) if k == n - 1 => t[n - 1] - t[n - 2],
                (k, _) => 0.5 * (t[k + 1] - t[k - 1]),
            }
        };
        let taps = at
            .iter()
            .map(|&tau| {
                let lo = t.partition_point(|&v| v <= tau - hw);
                let hi = t.partition_point(|&v| v < tau + hw);
                let mut w: Vec<f64> = (lo..hi)
                    .map(|k| spacing(k) * self.kernel(tau - t[k]))
                    .collect();
                let den: f64 = w.iter().sum();
                if w.is_empty() || den == 0.0 {
                    return (lo, Vec::new());
                }
                w.iter_mut().for_each(|v| *v /= den);
                (lo, w)
            })
            .collect();
        ResamplePlan { taps, len: n }
    }
}

/// Resampling weights from one set of sample times to another: per output
/// time, the first input sample and the normalised weights that follow it.
#[derive(Debug, Clone, PartialEq)]
pub struct ResamplePlan {
    taps: Vec<(usize, Vec<f64>)>,
    len: usize,
}

impl ResamplePlan {
    /// Number of output times.
    pub fn outputs(&self) -> usize {
        self.taps.len()
    }

    /// The resampled signal (f64); NaN where no input sample was near.
    pub fn apply(&self, x: &[f64]) -> Vec<f64> {
        debug_assert_eq!(x.len(), self.len);
        self.taps
            .iter()
            .map(|(lo, w)| {
                if w.is_empty() {
                    return f64::NAN;
                }
                w.iter().zip(&x[*lo..]).map(|(w, v)| w * v).sum()
            })
            .collect()
    }

    /// [`ResamplePlan::apply`] to an f32 signal, summed in f64, into `out`.
    pub fn apply_f32(&self, x: &[f32], out: &mut [f32]) {
        debug_assert_eq!(x.len(), self.len);
        for (o, (lo, w)) in out.iter_mut().zip(&self.taps) {
            *o = if w.is_empty() {
                f32::NAN
            } else {
                w.iter()
                    .zip(&x[*lo..])
                    .map(|(w, &v)| w * v as f64)
                    .sum::<f64>() as f32
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bessel_i0_matches_known_values() {
        // I0(0) = 1, I0(1) = 1.2660658777520082, I0(8) = 427.56411572180474 (A&S table 9.8).
        assert_eq!(bessel_i0(0.0), 1.0);
        assert!((bessel_i0(1.0) - 1.266_065_877_752_008_2).abs() < 1e-14);
        assert!((bessel_i0(8.0) / 427.564_115_721_804_74 - 1.0).abs() < 1e-13);
    }

    #[test]
    fn constants_come_back_exactly_and_samples_are_kept() {
        let t: Vec<f64> = (0..200).map(|k| k as f64 / 100.0).collect();
        let x = vec![3.25; 200];
        let r = Resampler::between(100.0, 100.0);
        let y = r.resample(&t, &x, &[0.0, 0.505, 1.99]);
        for v in y {
            assert!((v - 3.25).abs() < 1e-14, "{v}");
        }
        assert!(r.resample(&t, &x, &[10.0])[0].is_nan());
    }
}
