//! Jobs: a study's pending work as (scenario, run) jobs, and the crossings of
//! each job with their seeds. The seed rule lives here and nowhere else:
//! run r of a Monte-Carlo scenario has reference road seed
//! `derive_seed(master, r, 0)`, test road seed the same (paired) or
//! `derive_seed(master, r, 1)` (independent), and the noise of crossing k
//! (0 reference, 1 damaged, 2 healthy test) `derive_seed(master, r, 10 + k)`,
//! and its channel c [`channel_noise_seed`]. Seeds depend on the run only,
//! never on how the work is split.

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

/// Seed of the noise on channel `channel` of a crossing whose noise seed is `noise_seed`.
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
}

/// Crossings per job: reference and test, plus the healthy test crossing
/// of a Monte-Carlo run.
pub fn crossings_per_job(study: &Study) -> usize {
    if study.montecarlo.is_some() {
        3
    } else {
        2
    }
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
            },
            CrossingJob {
                setup: s.test.clone(),
                road_seed: None,
                noise_seed: None,
            },
        ],
        Some(mc) => {
            let r64 = job.run as u64;
            let ref_seed = derive_seed(mc.seed, r64, 0);
            let test_seed = match mc.pairing {
                Pairing::Paired => ref_seed,
                Pairing::Independent => derive_seed(mc.seed, r64, 1),
            };
            let noise = |k: u64| mc.snr_db.map(|_| derive_seed(mc.seed, r64, 10 + k));
            vec![
                CrossingJob {
                    setup: s.reference.clone(),
                    road_seed: Some(ref_seed),
                    noise_seed: noise(0),
                },
                CrossingJob {
                    setup: s.test.clone(),
                    road_seed: Some(test_seed),
                    noise_seed: noise(1),
                },
                CrossingJob {
                    setup: s.reference.clone(),
                    road_seed: Some(test_seed),
                    noise_seed: noise(2),
                },
            ]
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
