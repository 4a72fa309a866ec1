//! Spectra of mirror-extended records: a record of n samples is extended
//! by its reverse to 2n before the FFT, so its ends meet continuously and a
//! filter applied per bin does not see a jump at the wrap. The one
//! implementation used by the contact-point reconstruction, the apparent
//! profiles and the position-locked axles.

use realfft::num_complex::Complex;

use crate::error::{Error, Result};

/// The spectrum (n + 1 bins, bin b at b/(2n) cycles per sample) of `x`
/// extended by its reverse to 2n samples.
pub fn spectrum(x: &[f64]) -> Result<Vec<Complex<f64>>> {
    forward(x.iter().chain(x.iter().rev()).copied().collect())
}

/// The spectrum of a whole periodic frame `x` (even length 2n, n + 1
/// bins), as [`spectrum`] gives for a mirror-extended record: for a frame
/// whose second half is not the first reversed (a record through a filter
/// that is not zero-phase).
pub fn frame_spectrum(x: &[f64]) -> Result<Vec<Complex<f64>>> {
    if !x.len().is_multiple_of(2) || x.is_empty() {
        return Err(Error::invalid(
            "frame length",
            x.len(),
            "must be even and > 0",
        ));
    }
    forward(x.to_vec())
}

/// The real FFT of `buf` (which it overwrites).
fn forward(mut buf: Vec<f64>) -> Result<Vec<Complex<f64>>> {
    let fwd = super::plans::forward(buf.len());
    let mut out = fwd.make_output_vec();
    fwd.process(&mut buf, &mut out)
        .map_err(|e| Error::Input(format!("FFT: {e}")))?;
    Ok(out)
}

/// The first `n` samples (at most 2n, the whole frame) of the inverse of
/// a mirror-extended spectrum (n + 1 bins), normalised so that
/// `inverse(spectrum(x), x.len()) == x`.
pub fn inverse(mut s: Vec<Complex<f64>>, n: usize) -> Result<Vec<f64>> {
    let big = 2 * (s.len() - 1);
    let inv = super::plans::inverse(big);
    // A real signal's DC and Nyquist bins are real.
    let last = s.len() - 1;
    s[0].im = 0.0;
    s[last].im = 0.0;
    let mut out = inv.make_output_vec();
    inv.process(&mut s, &mut out)
        .map_err(|e| Error::Input(format!("inverse FFT: {e}")))?;
    out.truncate(n);
    out.iter_mut().for_each(|x| *x /= big as f64);
    Ok(out)
}
