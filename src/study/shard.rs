//! Shards: a study's (scenario, run) jobs cut into N contiguous, balanced
//! parts so that N processes (a Slurm job array, a Kubernetes Indexed Job)
//! can compute one study together, each into its own subdirectory, and a
//! merge can rebuild the one-machine outputs from them. The assignment
//! depends on the study and N only; the seeds follow the run, never the shard.

use std::ops::Range;
use std::path::Path;

use super::results::RunReport;
use super::spec::Study;
use crate::error::{Error, Result};

/// The folder under a study's output folder that holds one folder per shard.
pub const SHARDS_DIR: &str = "shards";

/// The record a shard writes last, in its folder: what it computed, with
/// what, where. The merge reads it to check that every shard finished the
/// same study on the same kernels.
pub const RECORD_FILE: &str = "shard.json";

/// Most shards a study can be cut into: far more than any array a site allows,
/// small enough that a directory of shard folders stays listable.
pub const MAX_SHARDS: usize = 100_000;

/// Shard `index` of `count` (0-based, as Slurm's `--array=0-(N-1)` and
/// Kubernetes' `JOB_COMPLETION_INDEX` number them).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Shard {
    /// This shard, 0 ≤ index < count.
    pub index: usize,
    /// Shards in all.
    pub count: usize,
}

impl Shard {
    /// A checked shard: `count` in 1..=[`MAX_SHARDS`], `index < count`.
    pub fn new(index: usize, count: usize, name: &str) -> Result<Shard> {
        if count == 0 || count > MAX_SHARDS {
            return Err(Error::invalid(
                name,
                format!("{index}/{count}"),
                format!("the shard count must be 1 to {MAX_SHARDS}"),
            ));
        }
        if index >= count {
            return Err(Error::invalid(
                name,
                format!("{index}/{count}"),
                format!("the shard index is 0-based: 0 to {}", count - 1),
            ));
        }
        Ok(Shard { index, count })
    }

    /// Parses `K/N` (0 ≤ K < N).
    pub fn parse(text: &str, name: &str) -> Result<Shard> {
        let bad = || {
            Error::invalid(
                name,
                text,
                "must be K/N with 0 <= K < N (0-based, e.g. 0/4 ... 3/4), or auto",
            )
        };
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let k = k.trim().parse::<usize>().map_err(|_| bad())?;
        let n = n.trim().parse::<usize>().map_err(|_| bad())?;
        Shard::new(k, n, name)
    }

    /// The shard of this process from its scheduler's environment: Slurm's
    /// `SLURM_ARRAY_TASK_ID` − `SLURM_ARRAY_TASK_MIN` (0 when unset) of
    /// `SLURM_ARRAY_TASK_COUNT` (the array must be contiguous:
    /// MAX − MIN + 1 = COUNT), or Kubernetes' `JOB_COMPLETION_INDEX` of
    /// `count` (from `--shard-count` or `DRIVEBY_SHARD_COUNT`).
    pub fn from_env(count: Option<usize>, env: &dyn Fn(&str) -> Option<String>) -> Result<Shard> {
        let num = |key: &str| -> Result<Option<usize>> {
            match env(key) {
                None => Ok(None),
                Some(v) => v
                    .trim()
                    .parse::<usize>()
                    .map(Some)
                    .map_err(|_| Error::invalid(key, &v, "must be a whole number >= 0")),
            }
        };
        let count = match count {
            Some(c) => Some(c),
            None => num("DRIVEBY_SHARD_COUNT")?,
        };
        if let Some(id) = num("SLURM_ARRAY_TASK_ID")? {
            let min = num("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let n = match (count, num("SLURM_ARRAY_TASK_COUNT")?) {
                (Some(c), _) => c,
                (None, Some(c)) => {
                    if let Some(max) = num("SLURM_ARRAY_TASK_MAX")? {
                        if max < min || max - min + 1 != c {
                            return Err(Error::invalid(
                                "--shard auto",
                                format!("array {min}-{max} with {c} tasks"),
                                "needs a contiguous Slurm array (e.g. --array=0-7, throttled with %); \
                                 for another array give --shard K/N",
                            ));
                        }
                    }
                    c
                }
                (None, None) => return Err(Error::Input(
                    "--shard auto: SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not; \
                         give --shard-count N"
                        .into(),
                )),
            };
            let index = id.checked_sub(min).ok_or_else(|| {
                Error::invalid(
                    "SLURM_ARRAY_TASK_ID",
                    id,
                    format!("must be >= SLURM_ARRAY_TASK_MIN = {min}"),
                )
            })?;
            return Shard::new(index, n, "--shard auto (Slurm)");
        }
        if let Some(index) = num("JOB_COMPLETION_INDEX")? {
            let n = count.ok_or_else(|| {
                Error::Input(
                    "--shard auto: JOB_COMPLETION_INDEX is set (Kubernetes Indexed Job) but the \
                     shard count is not: give --shard-count N or set DRIVEBY_SHARD_COUNT"
                        .into(),
                )
            })?;
            return Shard::new(index, n, "--shard auto (Kubernetes)");
        }
        Err(Error::Input(
            "--shard auto: no scheduler environment found: neither SLURM_ARRAY_TASK_ID (a Slurm job \
             array task) nor JOB_COMPLETION_INDEX (a Kubernetes Indexed Job) is set; give --shard K/N"
                .into(),
        ))
    }

    /// The jobs (indices into the study's job list) this shard computes:
    /// `[⌊index·J/N⌋, ⌊(index+1)·J/N⌋)`, so shard sizes differ by at most one
    /// job and a shard may be empty when N > J.
    pub fn jobs(&self, total: usize) -> Range<usize> {
        let at = |k: usize| ((k as u128 * total as u128) / self.count as u128) as usize;
        at(self.index)..at(self.index + 1)
    }

    /// The runs of scenario `scenario` (of `scenarios`, each with `runs`
    /// runs) that fall in this shard's jobs; empty when none do.
    pub fn scenario_runs(&self, scenarios: usize, runs: usize, scenario: usize) -> Range<usize> {
        let jobs = self.jobs(scenarios * runs);
        let (a, b) = (scenario * runs, (scenario + 1) * runs);
        jobs.start.clamp(a, b) - a..jobs.end.clamp(a, b) - a
    }

    /// The shard's folder name under `shards/`: `K-of-N`.
    pub fn dir_name(&self) -> String {
        format!("{}-of-{}", self.index, self.count)
    }

    /// Parses a folder name written by [`Shard::dir_name`].
    pub fn from_dir_name(name: &str) -> Option<Shard> {
        let (k, n) = name.split_once("-of-")?;
        Shard::new(k.parse().ok()?, n.parse().ok()?, "shard folder").ok()
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// What `shard.json` holds.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ShardRecord {
    /// Study name.
    pub study: String,
    /// SHA-256 of the study file's text.
    pub study_sha256: String,
    /// Absolute path of the study file, when known (the merge's default).
    pub study_path: Option<String>,
    /// The shard.
    pub shard: Shard,
    /// Its jobs: indices into the study's (scenario, run) list, scenario by scenario.
    pub jobs: [usize; 2],
    /// True when every scenario part of this shard is written.
    pub finished: bool,
    /// Program and version.
    pub program: String,
    /// Transform backend and adapter.
    pub backend: String,
    /// Adapter description.
    pub adapter: String,
    /// Instruction-set path of the CPU kernels ([`crate::simd::kernel_path`]).
    pub simd: String,
    /// Host and pid of the last invocation.
    pub host: String,
    /// Process id of the last invocation.
    pub pid: u32,
    /// Threads of the last invocation.
    pub threads: usize,
    /// Invocations that wrote this record (a resumed shard counts each).
    pub invocations: usize,
    /// Crossings simulated, summed over invocations that wrote this record.
    pub crossings: usize,
    /// Coefficient bytes computed, summed likewise.
    pub coefficient_bytes: u64,
    /// Bytes read back from the device, summed likewise.
    pub bytes_read_back: u64,
    /// Why the backend fell back to the CPU, if it did.
    pub backend_fallback: Option<String>,
    /// The GPU's cost model (stated constants or a calibration), as the
    /// manifest records it; `None` on the CPU (and in older records).
    #[serde(default)]
    pub gpu_cost_model: Option<serde_json::Value>,
    /// Wall time of the last invocation (s).
    pub wall_s: f64,
    /// Scenarios whose part the last invocation finished.
    pub computed: Vec<String>,
    /// Scenarios whose part was found finished and kept.
    pub reused: Vec<String>,
    /// The files of the shard's committed set, relative to its folder
    /// ([`crate::io::commit`]); empty in the record a shard stages when it
    /// starts.
    #[serde(default)]
    pub files: Vec<String>,
}

/// The format version of `shard.json` (a sealed record, [`crate::io::sealed`]).
pub const RECORD_FORMAT: u32 = 1;

impl ShardRecord {
    /// The record of an invocation of `shard` that did `report`; counters
    /// continue those of an earlier record of the same study in the first
    /// of `dirs` that holds one (the staging area, then the shard's folder).
    /// An invocation stages one when it starts (`starting`: counted as an
    /// invocation, unfinished) and commits one when it ends.
    pub fn new(
        study: &Study,
        shard: Shard,
        report: &RunReport,
        finished: bool,
        starting: bool,
        study_path: Option<&Path>,
        dirs: &[&Path],
    ) -> ShardRecord {
        let runs = study.montecarlo.as_ref().map_or(1, |m| m.runs);
        let jobs = shard.jobs(study.scenarios.len() * runs);
        let before = dirs
            .iter()
            .find_map(|d| ShardRecord::read(d))
            .filter(|r| r.study_sha256 == study.hash && r.shard == shard);
        let (inv, cr, cb, rb) = before.map_or((0, 0, 0, 0), |r| {
            (
                r.invocations,
                r.crossings,
                r.coefficient_bytes,
                r.bytes_read_back,
            )
        });
        ShardRecord {
            study: study.name.clone(),
            study_sha256: study.hash.clone(),
            study_path: study_path.map(|p| {
                std::path::absolute(p)
                    .unwrap_or_else(|_| p.to_path_buf())
                    .display()
                    .to_string()
            }),
            shard,
            jobs: [jobs.start, jobs.end],
            finished: finished && !report.interrupted && !starting,
            program: crate::program_name(),
            backend: report.backend.clone(),
            adapter: report.adapter.clone(),
            simd: crate::simd::kernel_path().to_string(),
            host: super::lock::host_name(),
            pid: std::process::id(),
            threads: report.threads,
            invocations: inv + usize::from(starting || inv == 0),
            crossings: cr + report.crossings,
            coefficient_bytes: cb + report.coefficient_bytes,
            bytes_read_back: rb + report.bytes_read_back,
            backend_fallback: report.backend_fallback.clone(),
            gpu_cost_model: report.gpu_cost_model.clone(),
            wall_s: report.wall_s,
            computed: report.computed.clone(),
            reused: report.reused.clone(),
            files: Vec::new(),
        }
    }

    /// Writes the record into `dir/shard.json`, sealed, atomically.
    pub fn write(&self, dir: &Path) -> Result<()> {
        crate::io::sealed::write(&dir.join(RECORD_FILE), RECORD_FORMAT, self, true)
    }

    /// The record in `dir`: `Ok(None)` where there is none, `Err` naming
    /// why where one exists but is damaged (truncated, edited, a field
    /// missing, another format; [`crate::io::sealed::read`]), so that it is
    /// not taken for a shard still running.
    pub fn read_checked(dir: &Path) -> std::result::Result<Option<ShardRecord>, String> {
        crate::io::sealed::read(&dir.join(RECORD_FILE), RECORD_FORMAT)
    }

    /// The record in `dir`, if there is a sound one.
    pub fn read(dir: &Path) -> Option<ShardRecord> {
        Self::read_checked(dir).ok().flatten()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_cover_every_job_once_and_differ_by_at_most_one() {
        for total in [0usize, 1, 5, 17, 100] {
            for count in [1usize, 2, 3, 7, 64] {
                let ranges: Vec<_> = (0..count)
                    .map(|k| Shard::new(k, count, "t").unwrap().jobs(total))
                    .collect();
                assert_eq!(ranges[0].start, 0);
                assert_eq!(ranges[count - 1].end, total);
                for w in ranges.windows(2) {
                    assert_eq!(w[0].end, w[1].start);
                }
                let (lo, hi) = ranges.iter().fold((usize::MAX, 0), |(a, b), r| {
                    (a.min(r.len()), b.max(r.len()))
                });
                assert!(hi - lo <= 1, "{total} jobs in {count}: {lo}..{hi}");
            }
        }
    }

    #[test]
    fn parse_and_environment() {
        assert_eq!(
            Shard::parse("2/4", "--shard").unwrap(),
            Shard { index: 2, count: 4 }
        );
        for bad in ["4/4", "1/0", "-1/4", "a/b", "3", "1/100001"] {
            let e = Shard::parse(bad, "--shard").unwrap_err().to_string();
            assert!(e.contains("--shard"), "{bad}: {e}");
        }
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            move |k: &str| pairs.iter().find(|p| p.0 == k).map(|p| p.1.to_string())
        };
        let slurm = env(&[
            ("SLURM_ARRAY_TASK_ID", "5"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "8"),
            ("SLURM_ARRAY_TASK_COUNT", "8"),
        ]);
        assert_eq!(
            Shard::from_env(None, &slurm).unwrap(),
            Shard { index: 4, count: 8 }
        );
        let gaps = env(&[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "2"),
        ]);
        assert!(Shard::from_env(None, &gaps)
            .unwrap_err()
            .to_string()
            .contains("contiguous"));
        assert_eq!(
            Shard::from_env(Some(4), &gaps).unwrap(),
            Shard { index: 2, count: 4 }
        );
        let k8s = env(&[("JOB_COMPLETION_INDEX", "3")]);
        assert!(Shard::from_env(None, &k8s)
            .unwrap_err()
            .to_string()
            .contains("--shard-count"));
        assert_eq!(
            Shard::from_env(Some(4), &k8s).unwrap(),
            Shard { index: 3, count: 4 }
        );
        let k8s_env = env(&[("JOB_COMPLETION_INDEX", "3"), ("DRIVEBY_SHARD_COUNT", "3")]);
        assert!(Shard::from_env(None, &k8s_env)
            .unwrap_err()
            .to_string()
            .contains("0-based"));
        let none = env(&[]);
        let e = Shard::from_env(None, &none).unwrap_err().to_string();
        assert!(
            e.contains("SLURM_ARRAY_TASK_ID") && e.contains("JOB_COMPLETION_INDEX"),
            "{e}"
        );
        assert_eq!(
            Shard::from_dir_name("3-of-7"),
            Some(Shard { index: 3, count: 7 })
        );
        assert_eq!(Shard::from_dir_name("7-of-7"), None);
    }
}
