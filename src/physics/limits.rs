//! The ranges and work bounds that inputs are checked against, wherever
//! more than one module reads them: the beam's (read by the beam, its
//! supports and its damage) and those of a record's time grid (read by
//! crossings and traffic events), with the checks built on them. A leaf:
//! it reads nothing of the physics, so each of those modules can read it
//! without reading the others. Re-exported where they were defined before
//! (`beam::SPAN_RANGE`, `crossing::MIN_SAMPLES`, …).

use crate::error::{in_range, positive, Error, Result};

/// Span range (m): a laboratory beam (5.4 m) up to the longest simply
/// supported spans; outside it the FE matrices lose positive definiteness
/// in f64 (a 1e300 m span did).
pub const SPAN_RANGE: (f64, f64) = (0.5, 500.0);
/// Bending stiffness range EJ (N m²): the lab beam's 1.15e5 to beyond a 35 m
/// span's 1.2e11, with margin either side.
pub const EJ_RANGE: (f64, f64) = (1e2, 1e14);
/// Mass per length range µ (kg/m): the lab beam's 52 to beyond the presets' 28 125.
pub const MU_RANGE: (f64, f64) = (1.0, 1e6);
/// Most elements: the dense eigen-solve is O((2n)³) and every step O(modes);
/// 500 elements (1000 modes) keep `modes` to seconds and a crossing to minutes.
pub const MAX_ELEMENTS: usize = 500;

/// Largest point mass on a beam, as a multiple of the beam's own mass
/// µ·L: 1000 × is far beyond any added mass of a test (the lab's 17.8 kg
/// on a 280 kg beam is 0.06 ×); above it the first mode's frequency
/// rounds to 0 Hz in the printed tables (a 1e300 kg mass did).
pub const MAX_POINT_MASS_RATIO: f64 = 1e3;

/// Vehicle speed range (m/s): walking pace to 360 km/h.
pub const SPEED_RANGE: (f64, f64) = (0.01, 100.0);
/// Output rate range (Hz): 1 Hz to 10 kHz (accelerometers of the field).
pub const FS_RANGE: (f64, f64) = (1.0, 1e4);
/// Most integration steps in one crossing, approach included: about a
/// minute of one core at 30 elements (≈ 0.2 µs a step, BENCHMARKS.md).
pub const MAX_STEPS: usize = 200_000_000;
/// Most integration work in one crossing or event, in mode-steps (steps ×
/// bridge modes): the solver's cost per step grows with the modes, so the
/// step bound alone let a fine 500-element beam run for minutes. 1e9 is
/// ≈ 16 s at 30 elements (60 modes, 1e7 steps in 9.5 s) and ≈ 50 s at 500
/// elements (≈ 50 µs a step) on the project's 2-core machine, within the
/// 60-s rule for single commands.
pub const MAX_MODE_STEPS: f64 = 1e9;
/// Fewest output samples a crossing may have.
pub const MIN_SAMPLES: usize = 8;

/// Refuses `steps` integration steps over `modes` bridge modes beyond
/// [`MAX_MODE_STEPS`]; `field`/`value` name the input to change.
pub fn check_work(steps: usize, modes: usize, field: &str, value: f64) -> Result<()> {
    let work = steps as f64 * modes.max(1) as f64;
    if work > MAX_MODE_STEPS {
        return Err(Error::invalid(
            field,
            value,
            format!(
                "{steps} steps over {modes} bridge modes = {work:.2e} mode-steps; at most {MAX_MODE_STEPS:.0e} \
                 (about a minute of one core): raise dt, lower the elements, shorten the approach or raise the speed"
            ),
        ));
    }
    Ok(())
}

/// Checks a step `dt` (s) against an output rate `fs` (Hz); `prefix` names the fields.
pub fn check_sampling(dt: f64, fs: f64, prefix: &str) -> Result<()> {
    in_range(&format!("{prefix}fs"), fs, FS_RANGE.0, FS_RANGE.1, "Hz")?;
    positive(&format!("{prefix}dt"), dt, "s")?;
    if dt > 1.0 / fs {
        return Err(Error::invalid(
            format!("{prefix}dt"),
            dt,
            format!("must be <= 1/fs = {} s", 1.0 / fs),
        ));
    }
    if dt < 1e-6 {
        return Err(Error::invalid(
            format!("{prefix}dt"),
            dt,
            "must be >= 1e-6 s",
        ));
    }
    Ok(())
}

/// Checks a point mass `m` (kg) on a beam of span `span` (m) and mass per
/// length `mu` (kg/m): finite, >= 0 and at most [`MAX_POINT_MASS_RATIO`] ×
/// the beam's mass. `field` names the input. While µ or L is itself bad
/// only the sign is checked: the beam's own checks name µ or L.
pub fn check_point_mass(field: &str, m: f64, span: f64, mu: f64) -> Result<f64> {
    let most = MAX_POINT_MASS_RATIO * mu * span;
    let bounded = !(most.is_finite() && most > 0.0) || m <= most;
    if m.is_finite() && m >= 0.0 && bounded {
        Ok(m)
    } else {
        Err(Error::invalid(
            field,
            crate::error::num(m),
            format!("must be 0 to {MAX_POINT_MASS_RATIO:.0} × the beam's mass µL = {most:e} kg"),
        ))
    }
}
