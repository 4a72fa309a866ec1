//! Jobs: a study's pending work as (scenario, run) jobs, and the crossings of
//! each job with their seeds. The seed rule lives here and nowhere else.
//! Run r of a Monte-Carlo scenario simulates four groups g of K passes p
//! (K the largest of `montecarlo.passes`): g = 0 the healthy reference of
//! h1, 1 the damaged test, 2 the healthy reference of h0 (independent of
//! g = 0), 3 the healthy test. One road per run: seed
//! `derive_seed(master, r, 0)` for every crossing (paired), or that for the
//! references and `derive_seed(master, r, 1)` for the tests (independent);
//! the road never changes between passes. Crossing (g, p) has noise seed
//! `derive_seed(master, r, 10 + g + 4p)` (its sensor s
//! [`channel_noise_seed`]) and, per variability source i (0 speed, 1 speed
//! change, 2 body mass, 3 pitch inertia, 4 temperature, 5 wheel-path
//! wander, 6 other traffic's presence, 7 its gap), one standard
//! draw from `derive_seed(master, r, (i + 1)·1_000_000 + g + 4p)`: a normal
//! clamped to ±3 (speed, speed change, mass, inertia, wander) or, for the
//! temperature and the traffic, a uniform on [−1, 1] (2Φ(z) − 1 of that
//! normal; another vehicle is present where (u + 1)/2 < its probability). The campaign
//! offset of source i is one such draw per run, `derive_seed(master, r,
//! 9_000_000 + i)`, added to the monitoring groups' passes (g = 1, 3) only.
//! Seeds depend on the run only, never on how the work is split.

use super::dist;
use super::spec::variability::VariabilityPlan;
use super::spec::{CrossingSetup, MonteCarloPlan, Pairing, Study};

/// Derives a 64-bit seed from a master seed and indices (SplitMix64 mixing).
pub fn derive_seed(master: u64, a: u64, b: u64) -> u64 {
    fn mix(mut z: u64) -> u64 {
        z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    // Road seeds stay below 2^53 so that they print exactly in JSON/CSV readers.
    mix(mix(mix(master) ^ a) ^ b.wrapping_mul(0x9E37_79B9)) >> 11
}

/// Seed of the noise on sensor `channel` (0 axle 1, 1 axle 2, 2 midspan) of
/// a crossing whose noise seed is `noise_seed`.
pub fn channel_noise_seed(noise_seed: u64, channel: usize) -> u64 {
    derive_seed(noise_seed, channel as u64, 7)
}

/// Seed of the sensor-model noise ([`crate::study::sensor`]) on sensor
/// `channel` of a crossing whose noise seed is `noise_seed`: a stream
/// apart from [`channel_noise_seed`]'s white noise.
pub fn sensor_noise_seed(noise_seed: u64, channel: usize) -> u64 {
    derive_seed(noise_seed, channel as u64, 8)
}

/// Seeds of the white and the sensor-model noise on sensor `channel`'s
/// approach record (what the position-locked channels add before the
/// bridge, [`crate::physics::locked`]): streams apart from
/// [`channel_noise_seed`]'s and [`sensor_noise_seed`]'s, so the bridge
/// part of every channel keeps its noise.
pub fn approach_noise_seeds(noise_seed: u64, channel: usize) -> (u64, u64) {
    (
        derive_seed(noise_seed, channel as u64, 17),
        derive_seed(noise_seed, channel as u64, 18),
    )
}

/// One unit of work: run `run` of scenario `scenario` (index into the study).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Job {
    /// Scenario index.
    pub scenario: usize,
    /// Monte-Carlo run (0 without a `[montecarlo]` block).
    pub run: usize,
}

/// One crossing to simulate.
#[derive(Debug, Clone)]
pub struct CrossingJob {
    /// Bridge, vehicle and crossing.
    pub setup: CrossingSetup,
    /// Road seed replacing the setup's (Monte-Carlo runs).
    pub road_seed: Option<u64>,
    /// Seed of the measurement noise, if any.
    pub noise_seed: Option<u64>,
    /// Low-pass corner (Hz) of the contact-point reconstruction: the
    /// study's at the nominal fs, scaled with a jittered pass's fs so that
    /// it stays at one position frequency.
    pub cutoff_hz: f64,
    /// How this pass differs from the nominal one.
    pub draw: PassDraw,
    /// Nominal speed (m/s) and sampling rate (Hz) of the scenario's pass:
    /// they define the common position grid, spacing speed/fs (m).
    pub nominal: (f64, f64),
    /// High-pass cut (cycles/m) of the apparent profiles.
    pub profile_cut: f64,
    /// The sensor the pass is recorded with, if any.
    pub sensor: Option<crate::study::sensor::SensorModel>,
    /// Another vehicle on the bridge during the pass, if one is.
    pub other: Option<OtherVehicle>,
}

/// Another vehicle on the bridge during a pass ([`PassDraw::traffic`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OtherVehicle {
    /// Its model (default parameters).
    pub kind: crate::physics::vehicle::VehicleKind,
    /// Its constant speed (m/s).
    pub speed: f64,
    /// Its front axle's position (m) when the pass's front axle enters.
    pub start: f64,
}

/// The drawn values of one pass (nominal: [`PassDraw::default`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PassDraw {
    /// Monte-Carlo group (0..4; 0 and 1 outside Monte-Carlo).
    pub group: usize,
    /// Pass within the group.
    pub pass: usize,
    /// Entry speed (m/s).
    pub speed: f64,
    /// Relative speed change over the bridge, (exit − entry)/entry (–).
    pub speed_change: f64,
    /// Acceleration from the entry on (m/s²) that gives `speed_change`
    /// over the travel of span + wheelbase.
    pub accel: f64,
    /// Body-mass factor (–).
    pub mass_factor: f64,
    /// Pitch-inertia factor (–).
    pub inertia_factor: f64,
    /// Bridge temperature (°C), if varied.
    pub temperature: Option<f64>,
    /// EJ factor from the temperature (–).
    pub ej_factor: f64,
    /// Lateral offset (m) of the wheel path on the run's road surface.
    pub wander: f64,
    /// Where another vehicle on the bridge is, if one is: its front axle's
    /// position (m, positive ahead of the entry) when this pass's enters.
    pub traffic: Option<f64>,
}

impl Default for PassDraw {
    fn default() -> Self {
        PassDraw {
            group: 0,
            pass: 0,
            speed: 0.0,
            speed_change: 0.0,
            accel: 0.0,
            mass_factor: 1.0,
            inertia_factor: 1.0,
            temperature: None,
            ej_factor: 1.0,
            wander: 0.0,
            traffic: None,
        }
    }
}

impl PassDraw {
    /// Whether the pass differs from the nominal one in anything but its
    /// constant speed (which position-synchronous sampling absorbs).
    pub fn accelerates(&self) -> bool {
        self.accel != 0.0
    }
}

/// Source indices of the seed rule (module docs).
const SRC_SPEED: u64 = 0;
const SRC_SPEED_CHANGE: u64 = 1;
const SRC_MASS: u64 = 2;
const SRC_INERTIA: u64 = 3;
const SRC_TEMPERATURE: u64 = 4;
const SRC_WANDER: u64 = 5;
const SRC_TRAFFIC: u64 = 6;
const SRC_TRAFFIC_GAP: u64 = 7;

/// The standard normal draw of source `src` for crossing (g, p) of run r, clamped to ±3.
fn pass_normal(master: u64, r: u64, src: u64, g: u64, p: u64) -> f64 {
    normal(derive_seed(master, r, (src + 1) * 1_000_000 + g + 4 * p)).clamp(-3.0, 3.0)
}

/// The campaign draw of source `src` for run r, clamped to ±3.
fn campaign_normal(master: u64, r: u64, src: u64) -> f64 {
    normal(derive_seed(master, r, 9_000_000 + src)).clamp(-3.0, 3.0)
}

/// The uniform on [−1, 1] of source `src` for crossing (g, p) of run r.
fn pass_uniform(master: u64, r: u64, src: u64, g: u64, p: u64) -> f64 {
    to_uniform(normal(derive_seed(
        master,
        r,
        (src + 1) * 1_000_000 + g + 4 * p,
    )))
}

/// A uniform on [−1, 1] from a standard normal.
fn to_uniform(z: f64) -> f64 {
    2.0 * dist::cdf(z) - 1.0
}

/// The draws of crossing (g, p) of run `r` on a setup of nominal speed
/// `c0` (m/s), span + wheelbase `travel` (m).
pub fn pass_draw(
    mc: &MonteCarloPlan,
    v: &VariabilityPlan,
    r: u64,
    g: u64,
    p: u64,
    c0: f64,
    travel: f64,
) -> PassDraw {
    let monitoring = g == 1 || g == 3;
    let camp = |src: u64, sigma: f64| -> f64 {
        if monitoring && sigma > 0.0 {
            sigma * campaign_normal(mc.seed, r, src)
        } else {
            0.0
        }
    };
    let per = |src: u64, sigma: f64| -> f64 {
        if sigma > 0.0 {
            sigma * pass_normal(mc.seed, r, src, g, p)
        } else {
            0.0
        }
    };
    let speed = c0 + per(SRC_SPEED, v.speed_jitter) + camp(SRC_SPEED, v.speed_campaign);
    let speed_change = per(SRC_SPEED_CHANGE, v.speed_change.pass)
        + camp(SRC_SPEED_CHANGE, v.speed_change.campaign);
    // v_exit² = v² + 2·a·travel with v_exit = v·(1 + δ).
    let accel = if speed_change == 0.0 {
        0.0
    } else {
        speed * speed * ((1.0 + speed_change).powi(2) - 1.0) / (2.0 * travel)
    };
    let mass_factor = 1.0 + per(SRC_MASS, v.mass.pass) + camp(SRC_MASS, v.mass.campaign);
    let inertia_factor =
        1.0 + per(SRC_INERTIA, v.inertia.pass) + camp(SRC_INERTIA, v.inertia.campaign);
    let temperature = v.temperature.on().then(|| {
        let pass = if v.temperature.pass > 0.0 {
            v.temperature.pass * pass_uniform(mc.seed, r, SRC_TEMPERATURE, g, p)
        } else {
            0.0
        };
        let campaign = if monitoring && v.temperature.campaign > 0.0 {
            v.temperature.campaign
                * to_uniform(normal(derive_seed(mc.seed, r, 9_000_000 + SRC_TEMPERATURE)))
        } else {
            0.0
        };
        v.temperature_ref + pass + campaign
    });
    PassDraw {
        group: g as usize,
        pass: p as usize,
        speed,
        speed_change,
        accel,
        mass_factor,
        inertia_factor,
        temperature,
        ej_factor: temperature.map_or(1.0, |t| v.ej_factor(t)),
        wander: per(SRC_WANDER, v.wander.pass) + camp(SRC_WANDER, v.wander.campaign),
        traffic: v.traffic.as_ref().and_then(|t| {
            let present = 0.5 * (pass_uniform(mc.seed, r, SRC_TRAFFIC, g, p) + 1.0) < t.probability;
            present.then(|| {
                let u = 0.5 * (pass_uniform(mc.seed, r, SRC_TRAFFIC_GAP, g, p) + 1.0);
                t.gap.0 + (t.gap.1 - t.gap.0) * u
            })
        }),
    }
}

/// The other vehicle of a pass whose draw put one on the bridge; `c0` the
/// scenario's nominal speed (m/s), the other's unless the study sets one.
fn other_vehicle(v: &VariabilityPlan, draw: &PassDraw, c0: f64) -> Option<OtherVehicle> {
    let (t, start) = (v.traffic.as_ref()?, draw.traffic?);
    Some(OtherVehicle {
        kind: t.vehicle,
        speed: t.speed.unwrap_or(c0),
        start,
    })
}

/// Crossings per job: reference and test, or 4 groups × K passes of a
/// Monte-Carlo run (group-major: crossing `g·K + p`).
pub fn crossings_per_job(study: &Study) -> usize {
    match &study.montecarlo {
        Some(m) => 4 * m.max_passes(),
        None => 2,
    }
}

/// Groups of a Monte-Carlo run, in crossing order.
pub const GROUPS: usize = 4;

pub use super::dist::normal_pair;

/// A standard normal draw from `seed` (the first of [`normal_pair`]).
pub fn normal(seed: u64) -> f64 {
    use rand::SeedableRng;
    normal_pair(&mut rand_chacha::ChaCha8Rng::seed_from_u64(seed)).0
}

/// Every run of every pending scenario, scenario by scenario.
pub fn pending_jobs(study: &Study, pending: &[usize]) -> Vec<Job> {
    let runs = study.montecarlo.as_ref().map_or(1, |m| m.runs);
    pending
        .iter()
        .flat_map(|&s| {
            (0..runs).map(move |r| Job {
                scenario: s,
                run: r,
            })
        })
        .collect()
}

/// The crossings of one job, in order: reference, test[, healthy test].
pub fn crossing_jobs(study: &Study, job: Job) -> Vec<CrossingJob> {
    let s = &study.scenarios[job.scenario];
    match &study.montecarlo {
        None => vec![
            CrossingJob {
                setup: s.reference.clone(),
                road_seed: None,
                noise_seed: None,
                cutoff_hz: study.contact_cutoff_hz(s.reference.crossing.fs),
                draw: PassDraw {
                    speed: s.reference.crossing.speed,
                    ..PassDraw::default()
                },
                nominal: (s.reference.crossing.speed, s.reference.crossing.fs),
                profile_cut: study.profile_cut(s.reference.crossing.speed, s.reference.crossing.fs),
                sensor: None,
                other: None,
            },
            CrossingJob {
                setup: s.test.clone(),
                road_seed: None,
                noise_seed: None,
                cutoff_hz: study.contact_cutoff_hz(s.test.crossing.fs),
                draw: PassDraw {
                    group: 1,
                    speed: s.test.crossing.speed,
                    ..PassDraw::default()
                },
                nominal: (s.test.crossing.speed, s.test.crossing.fs),
                profile_cut: study.profile_cut(s.test.crossing.speed, s.test.crossing.fs),
                sensor: None,
                other: None,
            },
        ],
        Some(mc) => {
            let r64 = job.run as u64;
            let ref_seed = derive_seed(mc.seed, r64, 0);
            let test_seed = match mc.pairing {
                Pairing::Paired => ref_seed,
                Pairing::Independent => derive_seed(mc.seed, r64, 1),
            };
            let k = mc.max_passes();
            let mut out = Vec::with_capacity(GROUPS * k);
            for g in 0..GROUPS as u64 {
                let (base, road) = match g {
                    1 => (&s.test, test_seed),
                    3 => (&s.reference, test_seed),
                    _ => (&s.reference, ref_seed),
                };
                let cutoff0 = study.contact_cutoff_hz(base.crossing.fs);
                let nominal = (base.crossing.speed, base.crossing.fs);
                let profile_cut = study.profile_cut(nominal.0, nominal.1);
                let travel = base.beam.span + base.vehicle.build("").map_or(0.0, |v| v.wheelbase());
                for p in 0..k as u64 {
                    let mut setup = base.clone();
                    let mut cutoff_hz = cutoff0;
                    let c0 = setup.crossing.speed;
                    let draw = pass_draw(mc, &s.variability, r64, g, p, c0, travel);
                    if draw.speed != c0 {
                        // Position-synchronous sampling: the pass is recorded at
                        // fs·c_k/c (c_k its entry speed), so its samples fall
                        // where the nominal pass's do (the ideal resampling to
                        // position); an accelerating pass is resampled to the
                        // same positions after it is recorded.
                        let ck = draw.speed;
                        setup.crossing.fs *= ck / c0;
                        setup.crossing.speed = ck;
                        cutoff_hz *= ck / c0;
                    }
                    out.push(CrossingJob {
                        setup,
                        road_seed: Some(road),
                        noise_seed: (mc.has_noise() || s.variability.sensor.is_some())
                            .then(|| derive_seed(mc.seed, r64, 10 + g + 4 * p)),
                        sensor: s.variability.sensor,
                        other: other_vehicle(&s.variability, &draw, nominal.0),
                        cutoff_hz,
                        draw,
                        nominal,
                        profile_cut,
                    });
                }
            }
            out
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_are_distinct_and_stable() {
        assert_ne!(derive_seed(1, 0, 0), derive_seed(1, 1, 0));
        assert_ne!(derive_seed(1, 0, 0), derive_seed(1, 0, 1));
        assert_eq!(derive_seed(7, 3, 2), derive_seed(7, 3, 2));
    }
}
