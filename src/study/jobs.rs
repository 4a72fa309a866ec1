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
//! [`channel_noise_seed`]) and speed `c + σ·N(0, 1)` (clamped to ±3σ) drawn
//! from `derive_seed(master, r, 1_000_000 + g + 4p)`. Seeds depend on the
//! run only, never on how the work is split.

use super::spec::{CrossingSetup, Pairing, Study};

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

/// Two independent standard normals from two uniforms of `rng` (Box–Muller):
/// the one normal generator of the project (noise, speed jitter).
pub fn normal_pair(rng: &mut rand_chacha::ChaCha8Rng) -> (f64, f64) {
    use rand::Rng;
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    let r = (-2.0 * u1.ln()).sqrt();
    let th = std::f64::consts::TAU * u2;
    (r * th.cos(), r * th.sin())
}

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
            },
            CrossingJob {
                setup: s.test.clone(),
                road_seed: None,
                noise_seed: None,
                cutoff_hz: study.contact_cutoff_hz(s.test.crossing.fs),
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
                for p in 0..k as u64 {
                    let mut setup = base.clone();
                    let mut cutoff_hz = cutoff0;
                    if mc.speed_jitter > 0.0 {
                        // Position-synchronous sampling: the pass is recorded at
                        // fs·c_k/c, so its samples fall where the nominal pass's
                        // do (the ideal resampling to position).
                        let z = normal(derive_seed(mc.seed, r64, 1_000_000 + g + 4 * p));
                        let c0 = setup.crossing.speed;
                        let ck = c0 + mc.speed_jitter * z.clamp(-3.0, 3.0);
                        setup.crossing.fs *= ck / c0;
                        setup.crossing.speed = ck;
                        cutoff_hz *= ck / c0;
                    }
                    out.push(CrossingJob {
                        setup,
                        road_seed: Some(road),
                        noise_seed: mc
                            .has_noise()
                            .then(|| derive_seed(mc.seed, r64, 10 + g + 4 * p)),
                        cutoff_hz,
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
