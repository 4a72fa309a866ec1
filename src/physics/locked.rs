//! Position-locked axle signals: each pass's axle accelerations as the
//! vehicle would have measured them at the nominal speed, re-synthesised
//! from the curvature of the surface under each wheel on the common
//! position grid.
//!
//! # Why
//! A pass at another speed sees the same road at the same x, but in time
//! its axle signal scales with v² and shifts in frequency, so a 1 % speed
//! difference leaves 2 % of the road in a difference of axle signals. The
//! apparent profiles ([`super::apparent_profile`]) are locked to position,
//! but their noise, integrated twice, is red, and a CWT row of a red
//! signal weighs the noise at its band's low edge. The axle channel weighs
//! the same wavenumbers through the vehicle's resonance, where the
//! damage's quasi-static signature is amplified and the sensor noise is
//! white. This channel keeps both: it is the surface's curvature z″(x),
//! the same at the same x for every pass, put back through the vehicle at
//! one speed.
//!
//! # Model
//! Under wheel i the contact point moves as z_i(t) = Z_i(x(t)), so
//! ż = v·Z′ and z̈ = v²·Z″ + a·Z′: the curvature on the front-axle
//! position grid is `Z″ = (z̈ − a·ż/v)/v²` with z̈, ż the reconstructed
//! contact-point acceleration and velocity
//! ([`super::contact_point::contact_point_motion`]) and v(t), a the pass's
//! speed and acceleration ([`curvature`]). At the nominal speed c the
//! contact accelerations are `c²·Z″`, and the axle accelerations
//! `A = W·H(2πk·c)·c²·Z″` per wavenumber k (cycles/m) of the mirror-extended
//! record, with the vehicle's joint transfer `H`
//! ([`super::contact_point::Transfer`]) and the reconstruction's low-pass
//! `W` at the nominal pass's corner in cycles per metre, one band for every
//! pass ([`locked_axles`]).
//!
//! # Frame
//! The reconstruction's inverse filter is not zero-phase: its output over
//! the mirror-extended record is not symmetric, and its start effect (a
//! body mode's decay, 1.8 s on the paper half-car on wheels) would stay if
//! the record were cut to n samples and mirrored again. The whole periodic
//! frame (2n samples) is carried instead: the curvature over both halves,
//! each half mapped to the grid ([`frame_to_grid`]), and the forward
//! filter applied to that frame, so at one speed the two filters are
//! exact inverses, start included.
//!
//! # Approach
//! At another speed they are not, and the start effect is the vehicle's:
//! it enters the bridge in the state the approach at its own speed left it
//! in, which the record does not show (a body mode's free decay, the
//! error's larger part: 30 % of the signal over the first metres at 6 %
//! off the speed, without an approach). The record is therefore taken
//! with the approach the vehicle drove ([`crate::physics::crossing::Crossing::approach_axle_acc`],
//! at constant speed, so its samples fall on the grid at −Δx, −2Δx, …):
//! the start effect falls on the approach, and decays before the bridge
//! within its length (the default approach is 6 s of travel, three decay
//! times of the paper half-car). The channel is cut to the bridge
//! afterwards. No integration is left to the signal: the
//! velocity enters only through `a·ż/v`, whose free constant is a constant
//! times a/v³ (below every CWT band). At the nominal speed without
//! variability the channel is the measured axle signal through `W` twice
//! (`tests/variability.rs`).

use realfft::num_complex::Complex;

use super::vehicle::Vehicle;
use crate::dsp::mirror;
use crate::error::{Error, Result};

/// The curvature Z″ (1/m) of the surface under a wheel over the periodic
/// frame of [`super::contact_point::contact_point_motion`] (2n samples, the
/// record then its filtered mirror image), from the contact point's
/// acceleration `acc` (m/s²) and velocity `vel` (m/s), with the vehicle's
/// speed `speed` (m/s) and acceleration `accel` (m/s²) at each of the
/// record's n samples. In the mirror half, sample 2n−1−k stands for sample
/// k and its velocity is the record's reversed, so the a·ż/v term changes
/// sign.
pub fn curvature(acc: &[f64], vel: &[f64], speed: &[f64], accel: &[f64]) -> Vec<f64> {
    let big = acc.len();
    debug_assert!(big == 2 * speed.len() && speed.len() == accel.len());
    acc.iter()
        .zip(vel)
        .enumerate()
        .map(|(k, (&a, &u))| {
            let (m, sign) = if 2 * k < big {
                (k, 1.0)
            } else {
                (big - 1 - k, -1.0)
            };
            let v = speed[m];
            (a - sign * accel[m] * u / v) / (v * v)
        })
        .collect()
}

/// A periodic frame (2n samples in time, the record then its mirror half)
/// carried to the position grid by `map` (a record of n time samples to
/// the grid's samples): the record's half as it is, the mirror half
/// reversed, mapped and reversed back, so the grid frame is periodic the
/// same way (2 × the grid's samples).
pub fn frame_to_grid(frame: &[f64], map: impl Fn(&[f64]) -> Vec<f64>) -> Vec<f64> {
    let n = frame.len() / 2;
    let mut out = map(&frame[..n]);
    let back: Vec<f64> = frame[n..].iter().rev().copied().collect();
    out.extend(map(&back).into_iter().rev());
    out
}

/// The axle accelerations (m/s², n samples each) at the nominal speed
/// `speed` (m/s) from the curvature frames `zpp` (1/m, one per axle, 2n
/// samples on the position grid of spacing `dx` m at front-axle positions,
/// periodic as [`frame_to_grid`] leaves them), low-passed at
/// `lowpass_per_m` cycles/m (module docs).
pub fn locked_axles(
    v: &Vehicle,
    zpp: &[Vec<f64>],
    dx: f64,
    speed: f64,
    lowpass_per_m: f64,
) -> Result<Vec<Vec<f64>>> {
    let na = zpp.len();
    if na == 0 || na != v.axles.len() {
        return Err(Error::invalid(
            "curvatures",
            na,
            format!("need one per axle of vehicle {}", v.name),
        ));
    }
    let big = zpp[0].len();
    if big < 8 || !big.is_multiple_of(2) || zpp.iter().any(|s| s.len() != big) {
        return Err(Error::invalid(
            "curvature frame samples",
            big,
            "need an even count of at least 8, all of one length",
        ));
    }
    let n = big / 2;
    if !(dx.is_finite() && dx > 0.0) {
        return Err(Error::invalid("grid spacing", dx, "must be > 0 m"));
    }
    if !(speed.is_finite() && speed > 0.0) {
        return Err(Error::invalid("speed", speed, "must be > 0 m/s"));
    }
    let transfer = super::contact_point::Transfer::new(v)?;
    let spectra: Vec<Vec<Complex<f64>>> = zpp
        .iter()
        .map(|s| mirror::frame_spectrum(s))
        .collect::<Result<_>>()?;
    let bins = spectra[0].len();
    let dk = 1.0 / big as f64 / dx;
    let c2 = speed * speed;
    let mut out = vec![vec![Complex::new(0.0, 0.0); bins]; na];
    for b in 0..bins {
        let k = b as f64 * dk;
        let w = super::contact_point::window(k, lowpass_per_m, 1.0 / dx);
        if w == 0.0 {
            continue;
        }
        let h = transfer.at(std::f64::consts::TAU * k * speed)?;
        for (i, o) in out.iter_mut().enumerate() {
            let s: Complex<f64> = (0..na).map(|j| h[(i, j)] * spectra[j][b]).sum();
            o[b] = s * (c2 * w);
        }
    }
    out.into_iter().map(|s| mirror::inverse(s, n)).collect()
}
