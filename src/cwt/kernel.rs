//! The Morlet kernels of MODEL.md §8, bit-for-bit PyWavelets' `morl`
//! discretisation: a 2^12-point integrated-wavelet table on [−8, 8], sampled
//! per scale at `floor(j / (a·Δ))`.

use std::sync::OnceLock;

use crate::error::{Error, Result};

/// Points in the integrated-wavelet table (PyWavelets' default precision 10 → 2^12).
pub const TABLE_LEN: usize = 1 << 12;
/// Support of the `morl` wavelet in its own time unit: [−8, 8].
pub const LOWER_BOUND: f64 = -8.0;
/// Upper end of the support.
pub const UPPER_BOUND: f64 = 8.0;
/// PyWavelets' centre frequency of `morl` (cycles per unit time): f = 0.8125·fs/a.
pub const CENTER_FREQUENCY: f64 = 0.8125;

/// The real Morlet wavelet ψ(t) = exp(−t²/2)·cos(5t).
pub fn morlet(t: f64) -> f64 {
    (-t * t / 2.0).exp() * (5.0 * t).cos()
}

/// The integrated-wavelet table `cumsum(ψ(x_k))·Δ` and its step Δ, computed
/// exactly as numpy does (linspace `start + k·step`, sequential cumsum).
pub struct IntegratedTable {
    /// `int_psi[k]`, k = 0 … 4095.
    pub values: Vec<f64>,
    /// `x[1] − x[0]`, as numpy computes it.
    pub step: f64,
}

/// The shared table (computed once per process).
pub fn table() -> &'static IntegratedTable {
    static TABLE: OnceLock<IntegratedTable> = OnceLock::new();
    TABLE.get_or_init(|| {
        let div = (TABLE_LEN - 1) as f64;
        let delta = UPPER_BOUND - LOWER_BOUND;
        let lin_step = delta / div;
        let x: Vec<f64> = (0..TABLE_LEN)
            .map(|k| {
                if k == TABLE_LEN - 1 {
                    UPPER_BOUND
                } else {
                    k as f64 * lin_step + LOWER_BOUND
                }
            })
            .collect();
        let step = x[1] - x[0];
        let mut acc = 0.0;
        let values = x
            .iter()
            .map(|&t| {
                acc += morlet(t);
                acc * step
            })
            .collect();
        IntegratedTable { values, step }
    })
}

/// The convolution filter for one scale `a` (in samples): `int_psi[idx]`
/// reversed, as PyWavelets builds it. Its length is ⌈16a + 1⌉ minus the
/// indices that fall off the table.
///
/// Errors when `a` is not finite and positive, or so small that PyWavelets
/// rejects it (a filter shorter than 2 taps: "Selected scale too small").
pub fn filter(scale: f64) -> Result<Vec<f64>> {
    if !(scale.is_finite() && scale > 0.0) {
        return Err(Error::invalid(
            "scale",
            scale,
            "must be a finite number > 0 (samples)",
        ));
    }
    let t = table();
    let width = UPPER_BOUND - LOWER_BOUND;
    // np.arange(scale * width + 1): ceil(stop) integers 0, 1, ...
    let stop = scale * width + 1.0;
    let count = stop.ceil() as usize;
    let denom = scale * t.step;
    let mut h: Vec<f64> = (0..count)
        .map(|j| (j as f64 / denom) as usize)
        .filter(|&idx| idx < TABLE_LEN)
        .map(|idx| t.values[idx])
        .collect();
    h.reverse();
    if h.len() < 2 {
        return Err(Error::Unsupported(format!(
            "scale {scale} is too small: its Morlet filter has {} tap(s), PyWavelets needs at least 2 \
             (smallest allowed scale is 1/16 = 0.0625 samples)",
            h.len()
        )));
    }
    Ok(h)
}

/// Pseudo-frequency (Hz) of scale `a` at sampling rate `fs` (Hz): 0.8125·fs/a.
pub fn scale_to_frequency(scale: f64, fs: f64) -> f64 {
    CENTER_FREQUENCY * fs / scale
}

/// Scale (samples) whose pseudo-frequency is `f` (Hz) at sampling rate `fs` (Hz).
pub fn frequency_to_scale(freq: f64, fs: f64) -> f64 {
    CENTER_FREQUENCY * fs / freq
}

/// The straightforward transform of MODEL.md §8 for one signal and one scale:
/// full linear convolution, `−√a·diff`, centred trim. Slow (O(N·L)); kept as
/// the reference the fast paths are tested against.
pub fn naive_cwt_row(signal: &[f64], scale: f64) -> Result<Vec<f64>> {
    let h = filter(scale)?;
    let n = signal.len();
    let l = h.len();
    if n == 0 {
        return Err(Error::Input("empty signal".into()));
    }
    let conv_len = n + l - 1;
    let mut conv = vec![0.0; conv_len];
    for (i, &x) in signal.iter().enumerate() {
        for (k, &hk) in h.iter().enumerate() {
            conv[i + k] += x * hk;
        }
    }
    let sa = scale.sqrt();
    let coef: Vec<f64> = conv.windows(2).map(|w| -sa * (w[1] - w[0])).collect();
    let d = (coef.len() as f64 - n as f64) / 2.0;
    let lo = d.floor() as usize;
    let hi = coef.len() - d.ceil() as usize;
    Ok(coef[lo..hi].to_vec())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn filter_lengths_follow_arange_rule() {
        assert_eq!(filter(1.0).unwrap().len(), 17);
        assert_eq!(filter(1.5).unwrap().len(), 25);
        assert_eq!(filter(1.03).unwrap().len(), 17); // 18 indices, the last falls off the table
        assert!(filter(0.05).is_err());
        assert!(filter(0.0).is_err());
        assert!(filter(f64::NAN).is_err());
    }

    #[test]
    fn naive_row_has_signal_length() {
        let x: Vec<f64> = (0..37).map(|i| (i as f64 * 0.3).sin()).collect();
        for a in [1.0, 2.5, 10.0, 40.0] {
            assert_eq!(naive_cwt_row(&x, a).unwrap().len(), 37);
        }
    }
}

#[cfg(test)]
mod pywt_spot_check {
    use super::*;

    /// `pywt.cwt(sin(0.3 k), [1, 2.5, 10, 40], 'morl')[:, 5]`, k = 0…36, PyWavelets 1.x.
    #[test]
    fn matches_pywavelets_spot_values() {
        let x: Vec<f64> = (0..37).map(|i| (i as f64 * 0.3).sin()).collect();
        let want = [
            -0.021805940950154576,
            0.004728507949081012,
            0.5823401538100397,
            0.3516334969806981,
        ];
        for (a, w) in [1.0, 2.5, 10.0, 40.0].into_iter().zip(want) {
            let got = naive_cwt_row(&x, a).unwrap()[5];
            assert!(
                (got - w).abs() <= 1e-12 * w.abs().max(1.0),
                "scale {a}: {got} vs {w}"
            );
        }
    }
}
