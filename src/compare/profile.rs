//! Apparent-profile channels of a measured record (`profile1`, `profile2`,
//! `profile_residual`, with `--vehicle`; [`crate::physics::apparent_profile`]):
//! each wheel's contact-point displacement, reconstructed in time from the
//! record's axle channels, its free line removed in time (where the double
//! integral leaves it), carried to the common position grid by the
//! record's own x(t) with the project's windowed sinc, and high-passed
//! there at a wavenumber — so records at other speeds, or whose speed
//! varies within the crossing, see the same road at the same x. The
//! studies' channels of the same names, on a measured record.

use super::align::Aligned;
use crate::dsp::interp;
use crate::dsp::sinc::Resampler;
use crate::error::{Error, Result};
use crate::physics::apparent_profile::{apparent_profile, detrend, profile_residual};
use crate::physics::contact_point::contact_point_displacement;
use crate::physics::vehicle::Vehicle;

/// The apparent profiles (m) of the record `a` (one channel per axle,
/// front first) on the grid x_j = j·`dx`, j = 0 … n−1 (m, front-axle
/// positions): one per axle, then with two axles the residual (rear minus
/// front at the same road position), high-passed at `cut` cycles/m; the
/// contact points low-passed at `cutoff_hz` in time.
pub fn profiles_on_grid(
    v: &Vehicle,
    a: &Aligned,
    cutoff_hz: f64,
    dx: f64,
    n: usize,
    cut: f64,
) -> Result<Vec<Vec<f64>>> {
    let slices: Vec<&[f64]> = a.signals.iter().map(|x| x.as_slice()).collect();
    let mut z = contact_point_displacement(v, &slices, a.fs, cutoff_hz)?;
    z.iter_mut().for_each(|z| detrend(z));
    let grid: Vec<f64> = (0..n).map(|j| j as f64 * dx).collect();
    let times = a.times();
    let at = interp::linear_many(&a.x_front, &times, &grid);
    let plan = Resampler::between(a.fs, a.fs).plan(&times, &at);
    let on_grid: Vec<Vec<f64>> = z.iter().map(|z| plan.apply(z)).collect();
    if on_grid.iter().flatten().any(|x| !x.is_finite()) {
        return Err(Error::Input(
            "the apparent profiles: the record's contact-point displacement is not finite on the grid".into(),
        ));
    }
    let mut out = on_grid
        .iter()
        .map(|z| apparent_profile(z, dx, cut))
        .collect::<Result<Vec<_>>>()?;
    if let [front, rear] = &on_grid[..] {
        out.push(profile_residual(front, rear, dx, cut, v.wheelbase())?);
    }
    Ok(out)
}
