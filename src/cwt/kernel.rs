//! The §8 kernels of MODEL.md, bit-for-bit PyWavelets' discretisation of a
//! real wavelet ([`KernelSpec`]: the wavelet and `precision`): a
//! `2^precision`-point integrated-wavelet table on the wavelet's support,
//! sampled per scale at `floor(j / (a·Δ))`, reversed; and the differenced
//! correlation taps every backend evaluates.

use super::wavelet::KernelSpec;
use crate::error::{Error, Result};

/// Points in the integrated-wavelet table at the default precision: 12 →
/// 2^12 = 4096 (PyWavelets ≥ 1.9's default `precision=12`; PyWavelets ≤ 1.8
/// hard-codes precision 10 → 2^10; see [`super::wavelet::Precision`]).
pub const TABLE_LEN: usize = 1 << 12;

/// Most taps one filter may have (2^24, 128 MiB of f64 per scale with its
/// taps): scale ≤ 2^24/16 ≈ 1.05e6 samples for morl and mexh, ≈ 1.68e6 for
/// gausN. PyWavelets has no bound (it runs out of memory instead).
pub const MAX_FILTER_TAPS: usize = 1 << 24;

/// The convolution filter of `spec` for one scale `a` (in samples):
/// `int_psi[idx]` reversed, as PyWavelets builds it. Its length is
/// ⌈a·w + 1⌉ (w the support's width: 16 for morl and mexh, 10 for gausN)
/// minus the indices that fall off the table.
///
/// Errors when `a` is not finite and positive, or so small that PyWavelets
/// rejects it (a filter shorter than 2 taps: "Selected scale too small").
pub fn filter_for(spec: &KernelSpec, scale: f64) -> Result<Vec<f64>> {
    if !(scale.is_finite() && scale > 0.0) {
        return Err(Error::invalid(
            "scale",
            scale,
            "must be a finite number > 0 (samples)",
        ));
    }
    let t = spec.table();
    let len = t.values.len();
    // np.arange(scale * width + 1): ceil(stop) integers 0, 1, ...
    let stop = scale * t.width + 1.0;
    if stop > MAX_FILTER_TAPS as f64 {
        return Err(Error::invalid(
            "scale",
            scale,
            format!(
                "must be at most {} samples for {} (a filter of at most 2^24 taps)",
                (MAX_FILTER_TAPS - 1) as f64 / t.width,
                spec.wavelet
            ),
        ));
    }
    let count = stop.ceil() as usize;
    let denom = scale * t.step;
    let mut h: Vec<f64> = (0..count)
        .map(|j| (j as f64 / denom) as usize)
        .filter(|&idx| idx < len)
        .map(|idx| t.values[idx])
        .collect();
    h.reverse();
    if h.len() < 2 {
        return Err(Error::Unsupported(format!(
            "scale {scale} is too small: its {} filter has {} tap(s), PyWavelets needs at least 2 \
             (smallest allowed scale is about 1/{} = {} samples)",
            spec.wavelet,
            h.len(),
            t.width,
            1.0 / t.width
        )));
    }
    Ok(h)
}

/// [`filter_for`] of the default spec: `morl` at precision 12.
pub fn filter(scale: f64) -> Result<Vec<f64>> {
    filter_for(&KernelSpec::default(), scale)
}

/// The correlation taps of filter `h` (`L` taps) at scale `a` (samples):
/// `e[k] = −√a · (h[k] − h[k−1])`, `k = 0 … L` (`h[−1] = h[L] = 0`); with
/// `s = ⌊L/2⌋`, `out[b] = Σ_k e[k]·x[b + s − k]` is the §8 transform
/// (see [`super::plan`]). The one place the difference and the `−√a` are
/// folded into the kernel, for the CPU plan and the GPU kernel table alike.
pub fn diff_taps(h: &[f64], scale: f64) -> Vec<f64> {
    let l = h.len();
    let sa = scale.sqrt();
    (0..=l)
        .map(|k| {
            let hk = if k < l { h[k] } else { 0.0 };
            let hk1 = if k > 0 { h[k - 1] } else { 0.0 };
            -sa * (hk - hk1)
        })
        .collect()
}

/// Pseudo-frequency (Hz) of scale `a` at sampling rate `fs` (Hz) for the
/// default spec (morl: 0.8125·fs/a); see [`KernelSpec::scale_to_frequency`].
pub fn scale_to_frequency(scale: f64, fs: f64) -> f64 {
    KernelSpec::default().scale_to_frequency(scale, fs)
}

/// Scale (samples) whose pseudo-frequency is `f` (Hz) at sampling rate `fs`
/// (Hz), default spec (morl); see [`KernelSpec::frequency_to_scale`].
pub fn frequency_to_scale(freq: f64, fs: f64) -> f64 {
    KernelSpec::default().frequency_to_scale(freq, fs)
}

/// The straightforward transform of MODEL.md §8 for one signal and one
/// scale: full linear convolution with [`filter_for`], `−√a·diff`, centred
/// trim. Slow (O(N·L)); kept as the reference the fast paths are tested against.
pub fn naive_cwt_row_for(spec: &KernelSpec, signal: &[f64], scale: f64) -> Result<Vec<f64>> {
    let h = filter_for(spec, scale)?;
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

/// [`naive_cwt_row_for`] of the default spec (morl, precision 12).
pub fn naive_cwt_row(signal: &[f64], scale: f64) -> Result<Vec<f64>> {
    naive_cwt_row_for(&KernelSpec::default(), signal, scale)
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
        assert!(filter(1e12).unwrap_err().to_string().contains("at most"));
        assert!(filter(2.0e5).is_ok());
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
