//! What a study will cost before it starts: jobs, crossings, integration
//! steps, the largest signal, the peak memory of the run (from the chunked
//! pipeline's shape, not a measurement) and an ETA from one timed crossing.
//! A run whose estimate exceeds its memory budget (default: half the
//! available memory) is refused before anything is written.

use super::jobs;
use super::spec::Study;
use crate::error::{Error, Result};
use crate::physics::crossing;

/// Most (scenario, run) jobs one study may hold: 3·10⁸ crossings, about
/// 250 core-hours of the 15 m reference; the job list alone is 16 B a job.
pub const MAX_JOBS: u64 = 100_000_000;

/// Most worker threads a run may ask for.
pub const MAX_THREADS: usize = 1024;

/// Fixed memory of a run besides its data: program, thread stacks, plans (bytes).
const BASE_BYTES: u64 = 64 << 20;

/// A study's size and its estimated peak memory.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Estimate {
    /// Scenarios.
    pub scenarios: usize,
    /// Jobs: scenarios × Monte-Carlo runs.
    pub jobs: u64,
    /// Crossings to simulate.
    pub crossings: u64,
    /// Integration steps of all crossings, approaches included.
    pub steps: u64,
    /// Samples of the longest recorded signal.
    pub max_samples: usize,
    /// Transform scales (rows of every map).
    pub scales: usize,
    /// Estimated peak memory (bytes).
    pub memory_bytes: u64,
}

/// Parses a byte count: a number with an optional K, M, G or T suffix (powers of 1024).
pub fn parse_bytes(text: &str, name: &str) -> Result<u64> {
    let t = text.trim();
    let (num, mult) = match t.chars().last().map(|c| c.to_ascii_uppercase()) {
        Some('K') => (&t[..t.len() - 1], 1u64 << 10),
        Some('M') => (&t[..t.len() - 1], 1 << 20),
        Some('G') => (&t[..t.len() - 1], 1 << 30),
        Some('T') => (&t[..t.len() - 1], 1 << 40),
        _ => (t, 1),
    };
    let v: f64 = num.trim().parse().map_err(|_| {
        Error::invalid(
            name,
            text,
            "must be a size in bytes, e.g. 512M, 4G or 2000000000",
        )
    })?;
    let bytes = v * mult as f64;
    if !(bytes.is_finite() && (1048576.0..=1.0e18).contains(&bytes)) {
        return Err(Error::invalid(name, text, "must be 1M to 1e18 bytes"));
    }
    Ok(bytes as u64)
}

/// Half the memory available now (Linux `MemAvailable`), the default budget;
/// 4 GiB where it cannot be read.
pub fn default_budget() -> u64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("MemAvailable:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|kb| kb.parse::<u64>().ok())
        })
        .map_or(4 << 30, |kb| kb * 1024 / 2)
}

/// Checks the study's size against [`MAX_JOBS`] (the runner's preflight
/// does, before [`estimate`]).
pub fn check_size(study: &Study) -> Result<()> {
    let runs = study.montecarlo.as_ref().map_or(1, |m| m.runs) as u64;
    let jobs = study.scenarios.len() as u64 * runs;
    if jobs > MAX_JOBS {
        return Err(Error::invalid(
            "study size",
            format!("{} scenarios × {runs} runs = {jobs} jobs", study.scenarios.len()),
            format!("at most {MAX_JOBS} jobs (scenarios × montecarlo.runs) per study file: split the sweep into several studies"),
        ));
    }
    // Each crossing's work (steps × modes, bounded by 2·(elements + 1)
    // DOFs) within the one-crossing limit, before any work.
    for s in &study.scenarios {
        for setup in [&s.reference, &s.test] {
            let v = setup.vehicle.build("")?;
            let (_, steps) = crossing::size(setup.beam.span, &v, &setup.crossing);
            crossing::check_work(
                steps,
                2 * (setup.beam.elements + 1),
                &format!("scenario {} dt", s.id),
                setup.crossing.dt,
            )?;
        }
    }
    Ok(())
}

/// The size and peak memory of running `jobs_here` of the study's jobs on
/// `threads` threads. Memory: the job list; three chunks of signals alive
/// (being simulated, queued, being reduced; a chunk is 8 jobs per thread);
/// every thread's crossing in flight (≈ 16 series of f64 per sample) and
/// transform scratch (two f32 maps); the maps kept of run 0; the Monte-Carlo
/// accumulators of the scenarios a chunk spans; one result per scenario.
pub fn estimate(study: &Study, threads: usize, jobs_here: u64) -> Result<Estimate> {
    let runs = study.montecarlo.as_ref().map_or(1, |m| m.runs) as u64;
    let per_job = jobs::crossings_per_job(study) as u64;
    let channels = study.channels.len() as u64;
    let mut steps = 0u64;
    let mut max_samples = 0usize;
    let mut scales = 0usize;
    for s in &study.scenarios {
        for (setup, k) in [(&s.reference, 1 + per_job / 3), (&s.test, 1)] {
            let v = setup.vehicle.build("")?;
            let (n, st) = crossing::size(setup.beam.span, &v, &setup.crossing);
            max_samples = max_samples.max(n);
            steps += st as u64 * k * runs;
        }
        scales = scales.max(study.scales(s.test.crossing.fs).len());
    }
    let share = jobs_here as f64 / (study.scenarios.len() as u64 * runs).max(1) as f64;
    let steps = (steps as f64 * share) as u64;
    let (n, ns, t) = (max_samples as u64, scales as u64, threads as u64);
    let chunk = (8 * t).max(8).min(jobs_here.max(1));
    let signals = 3 * chunk * per_job * channels * n * 4;
    let in_flight = t * (16 * n * 8 + 2 * ns * n * 4);
    let kept_per_map = ns * n * 4 * if study.output.coefficient_maps { 3 } else { 1 };
    let kept = if study.output.maps {
        chunk.min(study.scenarios.len() as u64) * channels * kept_per_map
    } else {
        0
    };
    let accs = match &study.montecarlo {
        Some(m) => {
            // Per run: h0, h1 and a location per slot, seeds; with the bound,
            // up to MAX_FEATURES f32 per slot and hypothesis.
            let slots = channels * m.passes.len() as u64;
            let features = if m.bound {
                slots * 2 * super::bound::MAX_FEATURES as u64 * 4
            } else {
                0
            };
            (chunk + 1).min(study.scenarios.len() as u64) * runs * (channels * 24 + 16 + features)
        }
        None => 0,
    };
    let results = study.scenarios.len() as u64 * 4096;
    let memory_bytes = BASE_BYTES + 16 * jobs_here + signals + in_flight + kept + accs + results;
    Ok(Estimate {
        scenarios: study.scenarios.len(),
        jobs: jobs_here,
        crossings: jobs_here * per_job,
        steps,
        max_samples,
        scales,
        memory_bytes,
    })
}

/// Refuses an estimate above `budget` bytes, saying how much it needs.
pub fn check_memory(e: &Estimate, budget: u64) -> Result<()> {
    if e.memory_bytes > budget {
        return Err(Error::invalid(
            "--memory-budget",
            format!("{:.0} MiB", budget as f64 / 1048576.0),
            format!(
                "this run needs about {:.0} MiB ({} jobs, signals of {} samples × {} scales); \
                 raise --memory-budget, use fewer --jobs, or shard the study (a Monte-Carlo study: \
                 montecarlo.bound = false keeps no bound features)",
                e.memory_bytes as f64 / 1048576.0,
                e.jobs,
                e.max_samples,
                e.scales
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn byte_counts() {
        assert_eq!(parse_bytes("4G", "m").unwrap(), 4 << 30);
        assert_eq!(parse_bytes("512m", "m").unwrap(), 512 << 20);
        assert_eq!(parse_bytes("2000000000", "m").unwrap(), 2_000_000_000);
        for bad in ["", "x", "-1G", "1k", "1e30", "nanG"] {
            assert!(
                parse_bytes(bad, "--memory-budget")
                    .unwrap_err()
                    .to_string()
                    .contains("--memory-budget"),
                "{bad}"
            );
        }
    }
}
