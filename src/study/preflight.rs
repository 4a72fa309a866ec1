//! The preflight: every check a run makes before its first crossing, in
//! one place and once — the work bound, the Nyquist rule per scenario, the
//! band against the scales, road files against each axle's travel, speed
//! jitter against the speed, channels against the vehicle, and the
//! estimated peak memory against the budget. It reads the validated plan
//! ([`Study`]) and the physics; the stages never call back into it.

use super::budget::{self, Estimate};
use super::reduce;
use super::spec::Study;
use crate::cwt::maps::scale_band;
use crate::error::{Error, Result};
use crate::physics::road::RoadProfile;

/// What a passed preflight knows of the run.
#[derive(Debug, Clone)]
pub struct Cleared {
    /// Size and memory of the share this invocation computes.
    pub estimate: Estimate,
    /// The memory budget applied (bytes).
    pub budget: u64,
}

/// Runs every check for a run of `study` on `threads` threads computing
/// `jobs_here` jobs under `memory_budget` bytes (None: half the available
/// memory, [`budget::default_budget`]).
pub fn check(
    study: &Study,
    threads: usize,
    jobs_here: u64,
    memory_budget: Option<u64>,
) -> Result<Cleared> {
    check_study(study)?;
    let estimate = budget::estimate(study, threads, jobs_here)?;
    let limit = memory_budget.unwrap_or_else(budget::default_budget);
    budget::check_memory(&estimate, limit)?;
    Ok(Cleared {
        estimate,
        budget: limit,
    })
}

/// Checks, before any crossing runs, that every scenario's band holds at
/// least one of the transform's frequencies and that its vehicle builds.
fn check_study(study: &Study) -> Result<()> {
    budget::check_size(study)?;
    for s in &study.scenarios {
        // The one Nyquist rule, as on the command line.
        if study.explicit_scales.is_none() {
            let fs = s.test.crossing.fs;
            for &f in &study.frequencies {
                let what = format!("{f} Hz (scenario {}: {}, fs = {fs} Hz)", s.id, s.label());
                crate::cwt::check_nyquist("transform.frequencies", &what, f, fs)?;
            }
        }
        let v = s.test.vehicle.build("")?;
        let band = reduce::band_for(study, &v.frequencies_hz());
        let scales = study.scales(s.test.crossing.fs);
        scale_band(
            &study.kernel,
            &scales,
            s.test.crossing.fs,
            band[0],
            band[1],
            "transform.band-hz",
        )
        .map_err(|e| match e {
            // Without transform.band-hz the band is the vehicle's default:
            // the key to change is the transform's scales or frequencies.
            Error::Invalid { value, allowed, .. } if study.band_hz.is_none() => {
                let key = match study.explicit_scales {
                    Some(_) => "transform.scales",
                    None => "transform.frequencies",
                };
                let list: Vec<String> = match &study.explicit_scales {
                    Some(a) => a.iter().map(|v| v.to_string()).collect(),
                    None => study.frequencies.iter().map(|v| v.to_string()).collect(),
                };
                let shown = if list.len() > 4 {
                    format!("[{}, … {}]", list[..3].join(", "), list[list.len() - 1])
                } else {
                    format!("[{}]", list.join(", "))
                };
                Error::Invalid {
                    name: format!("{key} (scenario {}: {})", s.id, s.label()),
                    value: shown,
                    allowed: format!(
                        "the default band {value} (0.75 × the lowest to 1.25 × the highest vehicle frequency) {allowed}"
                    ),
                }
            }
            Error::Invalid {
                name,
                value,
                allowed,
            } => Error::Invalid {
                name: format!("{name} (scenario {}: {})", s.id, s.label()),
                value,
                allowed,
            },
            other => other,
        })?;
        // A road from file must cover every axle's travel, reference included.
        for setup in [&s.test, &s.reference] {
            let cs = &setup.crossing;
            if cs.road.file.is_some() {
                let v = setup.vehicle.build("")?;
                let (lo, hi) = crate::physics::crossing::travel(setup.beam.span, &v, cs);
                RoadProfile::new(&cs.road)
                    .require(lo, hi)
                    .map_err(|e| Error::Input(format!("scenario {} ({}): {e}", s.id, s.label())))?;
            }
        }
        if study.montecarlo.is_some() {
            let c = s.test.crossing.speed.min(s.reference.crossing.speed);
            let v = &s.variability;
            let sigma = v.speed_jitter + v.speed_campaign;
            if 3.0 * sigma >= c {
                return Err(Error::invalid(
                    "montecarlo.speed-jitter",
                    v.speed_jitter,
                    format!(
                        "3 sigma (with speed-campaign: {sigma} m/s) must stay below scenario {}'s speed {c} m/s (draws are clamped to 3 sigma)",
                        s.id
                    ),
                ));
            }
            if v.speed_change.on() {
                for setup in [&s.test, &s.reference] {
                    if setup.crossing.contact != crate::physics::contact::Contact::Linear {
                        return Err(Error::invalid(
                            "montecarlo.variability.speed-change",
                            v.speed_change.pass.max(v.speed_change.campaign),
                            format!(
                                "needs linear contact: scenario {} has unilateral contact (a pass whose speed changes runs on the modal solver)",
                                s.id
                            ),
                        ));
                    }
                }
            }
            if v.temperature.on() {
                for setup in [&s.test, &s.reference] {
                    if !crate::physics::bridge::stiffness_linear_in_ej(&setup.beam) {
                        return Err(crate::physics::bridge::not_linear());
                    }
                }
            }
        }
        for ch in &study.channels {
            if ch.needs_two_axles() && v.axles.len() < 2 {
                return Err(Error::invalid(
                    "output.channels",
                    ch.name(),
                    format!("vehicle {} of scenario {} has one axle", v.name, s.id),
                ));
            }
            if ch.derived() && v.n_dof == 0 {
                return Err(Error::invalid(
                    "output.channels",
                    ch.name(),
                    format!(
                        "vehicle {} of scenario {} is a moving force: no dynamics to reconstruct the contact points from",
                        v.name, s.id
                    ),
                ));
            }
        }
    }
    Ok(())
}
