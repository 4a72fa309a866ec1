//! Merge: the finished shards of a study (`OUT/shards/K-of-N/`) rebuilt into
//! the study's outputs in `OUT`, byte-identical to a one-machine run of the
//! same study (the manifest's timing and host fields excepted): each
//! scenario's parts are appended in run order, finished by the same
//! [`reduce::finish`], and written by the same sink and output functions;
//! the maps of run 0 are copied from the shard that computed them.

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::lock::DirLock;
use super::output;
use super::reduce::{self, ScenarioAcc};
use super::results::{RunReport, ScenarioResult};
use super::runner::scenario_hash;
use super::shard::{Shard, ShardRecord, SHARDS_DIR};
use super::sink;
use super::spec::Study;
use crate::error::{Error, Result};
use crate::io::commit::{Commit, Staging};

pub use super::output::MERGE_FILE;

/// How to merge.
#[derive(Debug, Clone)]
pub struct MergeOptions {
    /// The study's output folder (holding `shards/`).
    pub out_dir: PathBuf,
    /// Shard count to merge; needed only when `shards/` holds several counts.
    pub count: Option<usize>,
    /// Accept shards computed on different CPU kernel paths or backends.
    pub allow_mixed: bool,
    /// Merge into a folder that holds another study file's results (its
    /// `manifest.json`), as `run --force` does; refused without it.
    pub force: bool,
}

/// What a merge did.
#[derive(Debug, Clone)]
pub struct MergeReport {
    /// Shards merged.
    pub shards: usize,
    /// Scenarios written.
    pub scenarios: usize,
    /// Distinct kernel paths / backends, when more than one was merged.
    pub mixed: Option<String>,
}

/// The shard counts present under `out/shards/`, ascending.
pub fn shard_counts(out: &Path) -> Vec<usize> {
    let mut counts: Vec<usize> = std::fs::read_dir(out.join(SHARDS_DIR))
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .filter_map(|e| Shard::from_dir_name(&e.file_name().to_string_lossy()))
                .map(|s| s.count)
                .collect()
        })
        .unwrap_or_default();
    counts.sort_unstable();
    counts.dedup();
    counts
}

/// Why each of the `count` shards of `study` under `out` cannot be merged
/// yet (missing, unfinished, another study), as (shard, reason); empty when
/// all are finished.
pub fn unfinished(study: &Study, out: &Path, count: usize) -> Result<Vec<(Shard, String)>> {
    let mut bad = Vec::new();
    let total = study.scenarios.len() * study.montecarlo.as_ref().map_or(1, |m| m.runs);
    let expected = |s: &Shard| {
        let j = s.jobs(total);
        [j.start, j.end]
    };
    for k in 0..count {
        let shard = Shard::new(k, count, "shard")?;
        let dir = out.join(SHARDS_DIR).join(shard.dir_name());
        match ShardRecord::read_checked(&dir) {
            Err(why) => bad.push((
                shard,
                format!("shard.json is damaged ({why}): run the shard again"),
            )),
            Ok(None) if dir.exists() => bad.push((
                shard,
                "no committed shard.json: still running, or interrupted or killed (its finished work is kept for a rerun)".into(),
            )),
            Ok(None) => bad.push((shard, "missing: never ran".into())),
            Ok(Some(r)) if r.study_sha256 != study.hash => bad.push((
                shard,
                format!(
                    "computed from another study file (sha256 {}…, this one {}…)",
                    // By characters: an edited record may hold any text.
                    r.study_sha256
                        .chars()
                        .take(12)
                        .collect::<String>()
                        .escape_debug(),
                    &study.hash[..12]
                ),
            )),
            Ok(Some(r)) if !r.finished => bad.push((
                shard,
                "unfinished (still running, interrupted or killed)".into(),
            )),
            Ok(Some(r)) if r.shard != shard || r.jobs != expected(&shard) => bad.push((
                shard,
                format!(
                    "shard.json is damaged: it records shard {} with jobs {}..{}, where shard {shard} of this study has jobs {}..{}: run the shard again",
                    r.shard,
                    r.jobs[0],
                    r.jobs[1],
                    expected(&shard)[0],
                    expected(&shard)[1]
                ),
            )),
            Ok(Some(_)) => {}
        }
    }
    Ok(bad)
}

/// Merges the finished shards of `study`; see the module docs.
pub fn merge(study: &Study, opts: &MergeOptions) -> Result<MergeReport> {
    // `run`'s provenance rule: another study file's results need --force.
    if let Some(p) = super::prior::Prior::read(&opts.out_dir, output::MANIFEST_FILE) {
        if p.study_sha256 != study.hash && !opts.force {
            let short = |h: &str| h.chars().take(12).collect::<String>();
            return Err(Error::Input(format!(
                "{} holds results of study {} (study file sha256 {}…); this study file ({}) is sha256 {}…: \
                 merge into another folder, or add --force to replace them",
                opts.out_dir.display(),
                p.study,
                short(&p.study_sha256),
                study.name,
                short(&study.hash)
            )));
        }
    }
    let t0 = Instant::now();
    let out = &opts.out_dir;
    let counts = shard_counts(out);
    let count = match (opts.count, counts.as_slice()) {
        (Some(n), _) => n,
        (None, [n]) => *n,
        (None, []) => {
            return Err(Error::Input(format!(
                "{}: no shards to merge (no {}/K-of-N folders); run `driveby run STUDY --shard K/N --out {}` first",
                out.display(),
                SHARDS_DIR,
                out.display()
            )))
        }
        (None, many) => {
            return Err(Error::Input(format!(
                "{}: shards of several counts ({}) are present; say which with --shards N",
                out.display(),
                many.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(", ")
            )))
        }
    };
    Shard::new(0, count, "--shards")?;
    let bad = unfinished(study, out, count)?;
    if !bad.is_empty() {
        let list: Vec<String> = bad.iter().map(|(s, why)| format!("{s} ({why})")).collect();
        return Err(Error::Input(format!(
            "cannot merge {} of {} shards of study {}: {}",
            bad.len(),
            count,
            study.name,
            list.join("; ")
        )));
    }
    let shards: Vec<(Shard, PathBuf, ShardRecord)> = (0..count)
        .map(|k| {
            let s = Shard { index: k, count };
            let dir = out.join(SHARDS_DIR).join(s.dir_name());
            let rec = ShardRecord::read(&dir).expect("checked by unfinished()");
            (s, dir, rec)
        })
        .collect();
    // Shards that computed something must share kernels and backend.
    let working: Vec<&(Shard, PathBuf, ShardRecord)> = shards
        .iter()
        .filter(|(_, _, r)| r.jobs[1] > r.jobs[0])
        .collect();
    let mut paths: Vec<String> = working
        .iter()
        .map(|(_, _, r)| format!("{} kernels, {} backend", r.simd, r.backend))
        .collect();
    paths.sort();
    paths.dedup();
    let mixed = (paths.len() > 1).then(|| {
        working
            .iter()
            .map(|(s, _, r)| {
                format!(
                    "{s}: {} kernels, {} backend on {}",
                    r.simd, r.backend, r.host
                )
            })
            .collect::<Vec<_>>()
            .join("; ")
    });
    if let Some(m) = &mixed {
        if !opts.allow_mixed {
            return Err(Error::Input(format!(
                "the shards ran on different kernel paths or backends, whose results agree to rounding, \
                 not bit for bit ({m}); merge anyway with --allow-mixed"
            )));
        }
        eprintln!(
            "driveby merge: warning: mixed kernel paths or backends ({m}): merged results agree with a \
             one-machine run to rounding, not bit for bit"
        );
    }

    let lock = DirLock::acquire(out, &[SHARDS_DIR])?;
    // A merge stages its whole set and commits it: a refused or failed
    // merge leaves the folder as it was.
    let staging = Staging::open(out)?;
    staging.clear()?;
    let r = merge_staged(study, out, &staging, &shards, &working, count, mixed, t0);
    if r.is_err() {
        let _ = staging.clear();
    }
    drop(lock);
    r
}

/// The merge proper, into `staging`, committed at its end.
#[allow(clippy::too_many_arguments)]
fn merge_staged(
    study: &Study,
    out: &Path,
    staging: &Staging,
    shards: &[(Shard, PathBuf, ShardRecord)],
    working: &[&(Shard, PathBuf, ShardRecord)],
    count: usize,
    mixed: Option<String>,
    t0: Instant,
) -> Result<MergeReport> {
    let root = staging.root();
    let sdir = root.join("scenarios");
    let runs = study.montecarlo.as_ref().map_or(1, |m| m.runs);
    let n = study.scenarios.len();
    let hashes: Vec<String> = study
        .scenarios
        .iter()
        .map(|s| scenario_hash(study, s))
        .collect();
    let mut results: Vec<ScenarioResult> = Vec::with_capacity(n);
    for (i, s) in study.scenarios.iter().enumerate() {
        let mut acc: Option<ScenarioAcc> = None;
        for (shard, dir, _) in shards {
            let want = shard.scenario_runs(n, runs, i);
            if want.is_empty() {
                continue;
            }
            let sd = dir.join("scenarios").join(&s.id);
            let pfile = sd.join(sink::PART);
            let part = sink::read_acc(&sd, sink::PART, &hashes[i])
                .map_err(|why| {
                    Error::Input(format!(
                        "shard {shard}: scenario {}: {} is damaged ({why}): run the shard again",
                        s.id,
                        pfile.display()
                    ))
                })?
                .filter(|p| p.runs() == want)
                .ok_or_else(|| {
                    Error::Input(format!(
                        "shard {shard}: scenario {} has no finished part for runs {}..{} ({} missing or stale)",
                        s.id,
                        want.start,
                        want.end,
                        pfile.display()
                    ))
                })?;
            part.fits(study)
                .and_then(|()| part.check_lengths())
                .map_err(|e| {
                    Error::Input(format!(
                        "shard {shard}, scenario {}: {}: {e}",
                        s.id,
                        pfile.display()
                    ))
                })?;
            if want.start == 0 {
                sink::copy_maps(&sd, &sdir.join(&s.id))?;
            }
            match &mut acc {
                None => acc = Some(part),
                Some(a) => a
                    .append(part)
                    .map_err(|e| Error::Input(format!("shard {shard}, scenario {}: {e}", s.id)))?,
            }
        }
        let acc = acc.filter(|a| a.runs() == (0..runs)).ok_or_else(|| {
            Error::Input(format!(
                "scenario {}: the shards do not cover runs 0..{runs}",
                s.id
            ))
        })?;
        let res = reduce::finish(study, s, &hashes[i], &acc);
        sink::write_scenario(study, s, &sdir.join(&s.id), &acc, &res)?;
        results.push(res);
    }
    let finished: Vec<&ScenarioResult> = results.iter().collect();
    output::write_summary(study, &finished, root)?;
    output::write_study_outputs(study, &finished, root, &[root])?;
    let first = &working.first().map_or(&shards[0], |w| *w).2;
    let report = RunReport {
        computed: study.scenarios.iter().map(|s| s.id.clone()).collect(),
        reused: Vec::new(),
        crossings: study.crossings(),
        wall_s: t0.elapsed().as_secs_f64(),
        vbi_s: 0.0,
        transform_s: 0.0,
        coefficient_bytes: shards.iter().map(|s| s.2.coefficient_bytes).sum(),
        bytes_read_back: shards.iter().map(|s| s.2.bytes_read_back).sum(),
        backend_fallback: shards.iter().find_map(|s| s.2.backend_fallback.clone()),
        reduce_write_s: 0.0,
        overlap_s: 0.0,
        wait_s: 0.0,
        backend: first.backend.clone(),
        adapter: first.adapter.clone(),
        threads: shards.iter().map(|s| s.2.threads).max().unwrap_or(1),
        interrupted: false,
        gpu_cost_model: first.gpu_cost_model.clone(),
    };
    let record = serde_json::json!({
        "study": study.name,
        "study_sha256": study.hash,
        "shards": count,
        "mixed": mixed,
        "merged_by": format!("{} pid {}", super::lock::host_name(), std::process::id()),
        "merge_wall_s": t0.elapsed().as_secs_f64(),
        "records": shards.iter().map(|s| &s.2).collect::<Vec<_>>(),
    });
    let text = serde_json::to_string_pretty(&record)
        .map_err(|e| Error::Input(format!("internal: {e}")))?;
    crate::io::write_atomic(&root.join(MERGE_FILE), |w| {
        use std::io::Write;
        w.write_all(text.as_bytes())
    })?;
    let commit = Commit {
        record: output::MANIFEST_FILE,
        kept: Vec::new(),
        earlier: crate::io::commit::listed(out, output::MANIFEST_FILE),
        inputs: study.inputs.clone(),
        hidden: &[],
    };
    staging.commit(commit, |files| {
        output::write_manifest(study, &report, &hashes, files, root)
    })?;
    Ok(MergeReport {
        shards: count,
        scenarios: n,
        mixed,
    })
}
