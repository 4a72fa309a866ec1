//! The apparent profile under each wheel (OBrien & Keenahan 2015, Struct.
//! Control Health Monit. 22(5)): the contact-point displacement, the road
//! plus the bridge's deflection under the wheel, on the common position
//! grid, high-passed there in cycles per metre.
//!
//! # Why position
//! A pass at another speed sees the same road at the same x, but in time
//! its contact-point acceleration is d²r/dt² = v²·r″ + a·r′: it scales with
//! v², so a 1 % speed difference leaves 2 % of the road in a difference of
//! accelerations. The displacement z(x) = r(x) + w(x) does not depend on
//! the speed: passes at different speeds, or accelerating, cancel their
//! road exactly and keep what changed in the bridge.
//!
//! # Filter
//! [`crate::physics::contact_point::contact_point_displacement`] integrates
//! the reconstructed contact-point accelerations twice in time (Z = −A/ω²,
//! the integration constants left free); the pass's signals are then on
//! the position grid x_n = n·Δx (position-synchronous sampling, or sinc
//! resampling for an accelerating pass). Here the least-squares line is
//! removed (the constants the double integral leaves free: offset and
//! slope), the record is mirror-extended and a high-pass window is applied
//! in one FFT: 0 below `cut/2`, a raised-cosine rise to 1 at `cut` (cycles
//! per metre). A cut fixed in cycles per metre is one wavenumber at every
//! speed; a cut in Hz would be another at each. What it keeps is what the
//! study transforms: scales between `cut` and the grid's Nyquist wavenumber.
//!
//! # Profile residual
//! `profile_residual(x) = z₂(x) − z₁(x)`, both at the same position x (the
//! rear wheel reaches x a wheelbase later): the road common to both wheel
//! paths cancels, and what remains is the bridge's deflection at x under
//! the two wheels' passages. With the rear wheel at x the front one is at
//! x + b, and with the front at x the rear one is at x − b, so the residual
//! is (to first order) the deflection at x caused by the other axle from a
//! wheelbase ahead minus that from a wheelbase behind: antisymmetric about
//! midspan on a healthy span, a change of that shape under damage. Most of
//! a wheel's own quasi-static deflection cancels. On the grid it is the
//! rear record minus the front one delayed by b, applied in the same FFT as
//! a phase e^{−i2πkb} (k in cycles per metre); before the rear wheel has
//! reached x = 0 (the first b/Δx samples) it is 0, as is the axle residual.

use realfft::num_complex::Complex;

use crate::dsp::mirror::{self, inverse as back};
use crate::error::{Error, Result};

/// The default high-pass cut (cycles/m) of the apparent profiles: half the
/// lowest transformed frequency `f_min_hz` (Hz) at the nominal speed
/// `speed` (m/s), so the profile keeps every scale the transform reads.
pub fn default_cut(f_min_hz: f64, speed: f64) -> f64 {
    0.5 * f_min_hz / speed
}

/// The high-pass window of the apparent profile at wavenumber `k`
/// (cycles/m) for a cut `cut` (cycles/m).
pub fn highpass_window(k: f64, cut: f64) -> f64 {
    if k <= 0.5 * cut {
        0.0
    } else if k >= cut {
        1.0
    } else {
        let u = (k - 0.5 * cut) / (0.5 * cut);
        0.5 * (1.0 - (std::f64::consts::PI * u).cos())
    }
}

/// Removes the least-squares line of `z` (sample index as abscissa).
pub fn detrend(z: &mut [f64]) {
    let n = z.len() as f64;
    if z.len() < 2 {
        return;
    }
    let xm = (n - 1.0) / 2.0;
    let ym = z.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (i, &y) in z.iter().enumerate() {
        let dx = i as f64 - xm;
        sxy += dx * (y - ym);
        sxx += dx * dx;
    }
    let b = sxy / sxx;
    for (i, y) in z.iter_mut().enumerate() {
        *y -= ym + b * (i as f64 - xm);
    }
}

/// The detrended, mirror-extended spectrum of `z` (length 2n).
fn spectrum(z: &[f64]) -> Result<Vec<Complex<f64>>> {
    let mut d = z.to_vec();
    detrend(&mut d);
    mirror::spectrum(&d)
}

fn check(z: &[f64], dx: f64, cut: f64) -> Result<()> {
    if z.len() < 4 {
        return Err(Error::invalid(
            "profile samples",
            z.len(),
            "need at least 4",
        ));
    }
    if !(dx.is_finite() && dx > 0.0) {
        return Err(Error::invalid("profile spacing", dx, "must be > 0 m"));
    }
    let nyq = 0.5 / dx;
    if !(cut.is_finite() && cut > 0.0 && cut < nyq) {
        return Err(Error::invalid(
            "output.profile-highpass",
            cut,
            format!("must be in (0, {nyq}) cycles/m (the grid's Nyquist wavenumber)"),
        ));
    }
    Ok(())
}

/// The apparent profile (m) of one wheel from its contact-point
/// displacement `z` on the position grid of spacing `dx` (m), high-passed
/// at `cut` (cycles/m) (module docs).
pub fn apparent_profile(z: &[f64], dx: f64, cut: f64) -> Result<Vec<f64>> {
    check(z, dx, cut)?;
    let n = z.len();
    let mut s = spectrum(z)?;
    let dk = 1.0 / (2 * n) as f64 / dx;
    for (b, x) in s.iter_mut().enumerate() {
        *x *= highpass_window(b as f64 * dk, cut);
    }
    back(s, n)
}

/// The profile residual (m): rear apparent profile minus the front one at
/// the same position, from both wheels' contact-point displacements on the
/// position grid (front-axle positions, spacing `dx` m), wheelbase `b` (m),
/// cut `cut` (cycles/m) (module docs).
pub fn profile_residual(
    front: &[f64],
    rear: &[f64],
    dx: f64,
    cut: f64,
    b: f64,
) -> Result<Vec<f64>> {
    check(front, dx, cut)?;
    if rear.len() != front.len() {
        return Err(Error::invalid(
            "profile samples",
            rear.len(),
            format!(
                "the rear record must have the front's {} samples",
                front.len()
            ),
        ));
    }
    if !(b.is_finite() && b > 0.0) {
        return Err(Error::invalid("wheelbase", b, "must be > 0 m"));
    }
    let n = front.len();
    let sf = spectrum(front)?;
    let sr = spectrum(rear)?;
    let dk = 1.0 / (2 * n) as f64 / dx;
    let res: Vec<Complex<f64>> = sr
        .iter()
        .zip(&sf)
        .enumerate()
        .map(|(bin, (&r, &f))| {
            let k = bin as f64 * dk;
            let phase = -std::f64::consts::TAU * k * b;
            (r - f * Complex::new(phase.cos(), phase.sin())) * highpass_window(k, cut)
        })
        .collect();
    let mut out = back(res, n)?;
    let start = ((b / dx).ceil() as usize).min(n);
    out[..start].iter_mut().for_each(|x| *x = 0.0);
    Ok(out)
}
