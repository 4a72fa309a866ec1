//! The `[transform]` table validated: the wavelet and its precision, the
//! frequencies (Hz) or scales (samples), the normalisation and the band.
//! The Nyquist rule needs each scenario's fs and is checked in the
//! preflight ([`crate::study::preflight`]).

use super::schema::{FrequencySpec, TransformSpec};
use crate::cwt::{KernelSpec, Precision, Wavelet};
use crate::error::{Error, Result};

/// A validated `[transform]`.
pub(super) struct Transform {
    /// Wavelet and precision.
    pub kernel: KernelSpec,
    /// Frequencies (Hz), in row order; empty when scales are given.
    pub frequencies: Vec<f64>,
    /// Scales (samples), when given instead of frequencies.
    pub explicit_scales: Option<Vec<f64>>,
}

/// Validates `t`; errors name `transform.KEY`.
pub(super) fn validate(t: &TransformSpec) -> Result<Transform> {
    let kernel = KernelSpec::new(
        t.wavelet.parse::<Wavelet>().map_err(|e| match e {
            Error::Invalid { value, allowed, .. } => Error::Invalid {
                name: "transform.wavelet".into(),
                value,
                allowed,
            },
            other => other,
        })?,
        Precision::new(
            "transform.precision",
            t.precision.unwrap_or(Precision::DEFAULT.get() as i64),
        )?,
    );
    if kernel.wavelet.is_complex() {
        return Err(Error::invalid(
            "transform.wavelet",
            &t.wavelet,
            "must be a real wavelet (morl, mexh, gaus1 … gaus8): a study's ΔW maps are real; \
             complex wavelets run in `driveby cwt` and `driveby.cwt`",
        ));
    }
    let (frequencies, explicit_scales) = match (&t.frequencies, &t.scales) {
        (Some(_), Some(_)) => {
            return Err(Error::invalid(
                "transform.scales",
                "given",
                "give either transform.frequencies or transform.scales, not both",
            ))
        }
        (None, Some(s)) => {
            if s.is_empty() {
                return Err(Error::invalid(
                    "transform.scales",
                    "[]",
                    "must hold at least one scale",
                ));
            }
            for (i, &a) in s.iter().enumerate() {
                if !(a.is_finite() && a >= 0.0625) {
                    return Err(Error::invalid(
                        format!("transform.scales[{i}]"),
                        a,
                        "must be a finite number >= 0.0625 samples",
                    ));
                }
            }
            (Vec::new(), Some(s.clone()))
        }
        (f, None) => {
            let freqs = match f {
                None => crate::cwt::log_frequencies(0.5, 10.0, 64)?,
                Some(FrequencySpec::List(l)) => l.clone(),
                Some(FrequencySpec::Range { min, max, count }) => {
                    if !(*count >= 1 && *count <= 4096) {
                        return Err(Error::invalid(
                            "transform.frequencies.count",
                            count,
                            "must be an integer in [1, 4096]",
                        ));
                    }
                    if !(min.is_finite() && *min > 0.0 && max >= min && max.is_finite()) {
                        return Err(Error::invalid(
                            "transform.frequencies",
                            format!("{min}..{max}"),
                            "must have 0 < min <= max (Hz)",
                        ));
                    }
                    crate::cwt::log_frequencies(*min, *max, *count as usize)?
                }
            };
            if freqs.is_empty() {
                return Err(Error::invalid(
                    "transform.frequencies",
                    "[]",
                    "must hold at least one frequency",
                ));
            }
            for (i, &f) in freqs.iter().enumerate() {
                if !(f.is_finite() && f > 0.0) {
                    return Err(Error::invalid(
                        format!("transform.frequencies[{i}]"),
                        f,
                        "must be > 0 Hz",
                    ));
                }
            }
            (freqs, None)
        }
    };
    if let Some([lo, hi]) = t.band_hz {
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi) {
            return Err(Error::invalid(
                "transform.band-hz",
                format!("[{lo}, {hi}]"),
                "must be [low, high] with 0 < low <= high (Hz)",
            ));
        }
    }
    Ok(Transform {
        kernel,
        frequencies,
        explicit_scales,
    })
}
