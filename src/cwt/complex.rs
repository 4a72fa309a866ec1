//! Complex-wavelet transforms (`cmorB-C`, `shanB-C`, `fbspM-B-C`) as two
//! real ones: for a real signal, `pywt.cwt`'s convolution with the complex
//! table `conj(int_psi)` is the convolution with its real part plus `i`
//! times the convolution with its imaginary part, so each part runs as a
//! real kernel ([`Part`](super::wavelet::Part)) through the same plan and
//! backend (CPU or GPU) and the two are interleaved here.

use rustfft::num_complex::Complex;

use super::backend::{CwtBackend, RowOrder};
use super::plan::CwtPlanner;
use super::wavelet::KernelSpec;
use crate::error::{Error, Result};

/// The output shape as a check: `out` must hold `signals.len() / len ×
/// scales × len` values.
fn check_out(len: usize, scales: usize, signals: usize, out: usize) -> Result<()> {
    let want = signals / len.max(1) * scales * len;
    if out != want {
        return Err(Error::Input(format!(
            "internal: complex output holds {out} values, the transform writes {want}"
        )));
    }
    Ok(())
}

macro_rules! complex_transform {
    ($name:ident, $t:ty, $method:ident) => {
        /// The transform of `spec`'s wavelet (complex or real: then the
        /// imaginary part is 0) of `signals` (`[batch × len]`) at `scales`
        /// (samples), rows in `order`, as complex coefficients: row `(s, i)`
        /// equals `pywt.cwt(x_s, scales, wavelet, precision=p)[i]` (see the
        /// [`crate::cwt`] contract). `spec.part` is ignored: both parts are
        /// computed.
        #[allow(clippy::too_many_arguments)]
        pub fn $name(
            backend: &mut dyn CwtBackend,
            planner: &CwtPlanner,
            spec: KernelSpec,
            len: usize,
            scales: &[f64],
            signals: &[$t],
            normalize: bool,
            order: RowOrder,
            out: &mut [Complex<$t>],
        ) -> Result<()> {
            check_out(len, scales.len(), signals.len(), out.len())?;
            let mut tmp: Vec<$t> = vec![0.0; out.len()];
            let parts = spec.parts();
            for (i, part) in parts.iter().enumerate() {
                let plan = planner.plan_for(*part, len, scales)?;
                backend.$method(&plan, signals, normalize, order, &mut tmp)?;
                for (c, &v) in out.iter_mut().zip(&tmp) {
                    if i == 0 {
                        *c = Complex::new(v, 0.0);
                    } else {
                        c.im = v;
                    }
                }
            }
            Ok(())
        }
    };
}

complex_transform!(transform_complex_f32, f32, transform_ordered_f32);
complex_transform!(transform_complex_f64, f64, transform_ordered_f64);
