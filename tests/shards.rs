//! Sharded studies: N shards run one after another, then merged, give the
//! one-machine outputs byte for byte (manifest: timing and host fields
//! excepted), for N = 1, 2, 3, 7 and 64; merges refuse missing, foreign,
//! unfinished and mixed shards, naming them; an interrupted shard resumes
//! without redoing its finished parts; one writer per folder.

#[path = "common/sealed.rs"]
mod sealed;
use sealed::edit_sealed;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use driveby::study::merge::{merge, MergeOptions};
use driveby::study::runner::{run, RunOptions};
use driveby::study::shard::Shard;
use driveby::study::spec::Study;
use driveby::study::transform::BackendChoice;

/// A Monte-Carlo study: 2 scenarios × 5 runs = 10 jobs, kept maps with
/// pictures, histograms, heatmaps of AUC and PD.
const MC: &str = r#"
name = "shard-mc"
[base]
bridge = "15"
speed = 10.0
damage-at = "L/2"
[sweep]
severity = [0.1, 0.4]
road = ["A"]
[reference]
severity = 0.0
[montecarlo]
runs = 5
seed = 11
pairing = "paired"
snr-db = 40.0
[transform]
frequencies = { min = 0.5, max = 10.0, count = 16 }
[output]
channels = ["axle1", "midspan"]
maps = true
pictures = true
[[output.heatmap]]
x = "severity"
y = "road"
indicator = "auc"
"#;

/// A sweep without Monte-Carlo: 3 scenarios (one job each), maps and a heatmap.
const SWEEP: &str = r#"
name = "shard-sweep"
[base]
bridge = "15"
damage-at = "L/2"
[sweep]
speed = [8.0, 12.0, 16.0]
severity = [0.2]
[transform]
frequencies = { min = 0.5, max = 10.0, count = 16 }
[output]
channels = ["axle1"]
maps = true
pictures = true
[[output.heatmap]]
x = "speed"
y = "severity"
indicator = "peak_abs_diff"
"#;

fn opts(dir: &Path, shard: Option<Shard>) -> RunOptions {
    RunOptions {
        jobs: Some(2),
        shard,
        ..RunOptions::new(dir, BackendChoice::Cpu)
    }
}

fn merge_opts(dir: &Path) -> MergeOptions {
    MergeOptions {
        out_dir: dir.to_path_buf(),
        count: None,
        allow_mixed: false,
        force: false,
    }
}

/// Every file under `dir` (relative path → bytes), except the folders and
/// files in `skip` at the top level.
fn files(dir: &Path, skip: &[&str]) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let e = e.unwrap();
            let rel = e.path().strip_prefix(dir).unwrap().to_path_buf();
            if rel.components().count() == 1 && skip.iter().any(|s| rel == Path::new(s)) {
                continue;
            }
            if e.file_type().unwrap().is_dir() {
                stack.push(e.path());
            } else {
                out.insert(rel, std::fs::read(e.path()).unwrap());
            }
        }
    }
    out
}

/// The manifest without the fields that describe the invocation, not the
/// results, and without the merge's own record in its file list.
fn manifest_results(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("manifest.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    for k in driveby::study::output::INVOCATION_FIELDS {
        v.as_object_mut().unwrap().remove(*k);
    }
    v["files"]
        .as_array_mut()
        .unwrap()
        .retain(|f| f != driveby::study::merge::MERGE_FILE);
    v
}

fn assert_same_outputs(single: &Path, merged: &Path) {
    let a = files(single, &["manifest.json"]);
    let b = files(merged, &["manifest.json", "shards", "merge.json"]);
    let names = |m: &BTreeMap<PathBuf, Vec<u8>>| m.keys().cloned().collect::<Vec<_>>();
    assert_eq!(names(&a), names(&b), "the merged folder holds other files");
    for (k, x) in &a {
        assert!(x == &b[k], "{} differs after the merge", k.display());
    }
    assert_eq!(manifest_results(single), manifest_results(merged));
}

fn run_sharded(study: &Study, dir: &Path, n: usize) {
    for k in 0..n {
        run(study, &opts(dir, Some(Shard::new(k, n, "t").unwrap()))).unwrap();
    }
    merge(study, &merge_opts(dir)).unwrap();
}

#[test]
fn merged_shards_equal_the_one_machine_run_byte_for_byte() {
    for (text, name) in [(MC, "shard-mc"), (SWEEP, "shard-sweep")] {
        let study = Study::parse(text, name).unwrap();
        let tmp = tempfile::tempdir().unwrap();
        let single = tmp.path().join("single");
        run(&study, &opts(&single, None)).unwrap();
        assert!(single.join("summary.csv").exists());
        for n in [1usize, 2, 3, 7, 64] {
            let dir = tmp.path().join(format!("n{n}"));
            run_sharded(&study, &dir, n);
            assert_same_outputs(&single, &dir);
        }
    }
}

#[test]
fn an_interrupted_shard_resumes_and_keeps_its_finished_parts() {
    // One scenario of 40 runs; with one thread a chunk is 8 runs, so shard
    // 0 of 2 (runs 0..20) stops inside its scenario after 8 runs.
    let text = MC
        .replace("severity = [0.1, 0.4]", "severity = [0.4]")
        .replace("runs = 5", "runs = 40");
    let study = Study::parse(&text, "shard-mc").unwrap();
    let one = |dir: &Path, shard: Option<Shard>| {
        let mut o = opts(dir, shard);
        o.jobs = Some(1);
        o
    };
    let tmp = tempfile::tempdir().unwrap();
    let single = tmp.path().join("single");
    run(&study, &one(&single, None)).unwrap();
    let dir = tmp.path().join("sharded");
    let s0 = Shard::new(0, 2, "t").unwrap();
    let mut o = one(&dir, Some(s0));
    o.stop_after_runs = Some(8);
    let r = run(&study, &o).unwrap();
    assert!(
        r.interrupted && r.crossings == 8 * 4,
        "{} crossings",
        r.crossings
    );
    // Nothing is committed: the record and the resume state are staged.
    let staged = dir.join("shards/0-of-2/.driveby-partial");
    assert!(!dir.join("shards/0-of-2/shard.json").exists());
    let rec: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(staged.join("shard.json")).unwrap()).unwrap();
    assert_eq!(rec["content"]["finished"], false);
    assert!(staged.join("scenarios/s0000/partial.json").exists());
    assert!(!dir.join("shards/0-of-2/scenarios").exists());
    // A merge now names the uncommitted and the missing shard.
    let e = merge(&study, &merge_opts(&dir)).unwrap_err().to_string();
    assert!(
        e.contains("0/2 (no committed shard.json") && e.contains("1/2 (missing"),
        "{e}"
    );
    // Resumed, shard 0 computes only runs 8..20.
    let r = run(&study, &one(&dir, Some(s0))).unwrap();
    assert!(!r.interrupted && r.computed == vec!["s0000".to_string()]);
    assert_eq!(r.crossings, 12 * 4, "the resumed shard redid finished runs");
    assert!(!dir
        .join("shards/0-of-2/scenarios/s0000/partial.json")
        .exists());
    assert!(!staged.exists(), "the commit empties the staging area");
    let rec: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("shards/0-of-2/shard.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(rec["content"]["invocations"], 2);
    let s1 = Shard::new(1, 2, "t").unwrap();
    run(&study, &one(&dir, Some(s1))).unwrap();
    // A finished shard run again computes nothing.
    let again = run(&study, &one(&dir, Some(s1))).unwrap();
    assert_eq!(again.crossings, 0, "a finished shard recomputed work");
    assert_eq!(again.reused, vec!["s0000".to_string()]);
    merge(&study, &merge_opts(&dir)).unwrap();
    assert_same_outputs(&single, &dir);
}

#[test]
fn merges_refuse_foreign_mixed_and_ambiguous_shards() {
    let study = Study::parse(SWEEP, "shard-sweep").unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("d");
    for k in 0..2 {
        run(&study, &opts(&dir, Some(Shard::new(k, 2, "t").unwrap()))).unwrap();
    }
    // Another study file (one more speed) does not merge with these shards.
    let other = Study::parse(&SWEEP.replace("16.0]", "16.0, 20.0]"), "shard-sweep").unwrap();
    let e = merge(&other, &merge_opts(&dir)).unwrap_err().to_string();
    assert!(
        e.contains("0/2 (computed from another study file") && e.contains("1/2"),
        "{e}"
    );
    // Shards recorded on different kernel paths merge only with allow_mixed.
    let rec = dir.join("shards/1-of-2/shard.json");
    let text = edit_sealed(&rec, |v| {
        let path = v["simd"].as_str().unwrap().to_string();
        v["simd"] = serde_json::Value::String(format!("not-{path}"));
    });
    let e = merge(&study, &merge_opts(&dir)).unwrap_err().to_string();
    assert!(
        e.contains("--allow-mixed") && e.contains("1/2: not-"),
        "{e}"
    );
    let mut mo = merge_opts(&dir);
    mo.allow_mixed = true;
    let r = merge(&study, &mo).unwrap();
    assert!(r.mixed.is_some());
    std::fs::write(&rec, text).unwrap();
    // A second shard count in the same folder needs --shards.
    run(&study, &opts(&dir, Some(Shard::new(0, 1, "t").unwrap()))).unwrap();
    let e = merge(&study, &merge_opts(&dir)).unwrap_err().to_string();
    assert!(
        e.contains("several counts (1, 2)") && e.contains("--shards"),
        "{e}"
    );
    let mut mo = merge_opts(&dir);
    mo.count = Some(1);
    merge(&study, &mo).unwrap();
    // A shard folder whose part of a scenario went missing is named.
    std::fs::remove_file(dir.join("shards/0-of-2/scenarios/s0000/part.json")).unwrap();
    let mut mo = merge_opts(&dir);
    mo.count = Some(2);
    let e = merge(&study, &mo).unwrap_err().to_string();
    assert!(e.contains("shard 0/2") && e.contains("s0000"), "{e}");
}

#[test]
fn one_writer_per_folder() {
    let study = Study::parse(SWEEP, "shard-sweep").unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("d");
    std::fs::create_dir_all(dir.join("shards/0-of-2")).unwrap();
    let busy = serde_json::json!({"host": "node-7", "pid": 1, "since_unix_s": 0});
    std::fs::write(dir.join("shards/0-of-2/driveby.lock"), busy.to_string()).unwrap();
    let e = run(&study, &opts(&dir, Some(Shard::new(0, 2, "t").unwrap())))
        .unwrap_err()
        .to_string();
    assert!(e.contains("node-7") && e.contains("pid 1"), "{e}");
    // The other shard and a whole run are not blocked by it; their stale
    // temporaries are cleaned, the locked shard's are not touched.
    std::fs::write(dir.join("shards/0-of-2/.driveby-a.tmp"), "x").unwrap();
    std::fs::create_dir_all(dir.join("scenarios")).unwrap();
    std::fs::write(dir.join("scenarios/.driveby-b.tmp"), "x").unwrap();
    run(&study, &opts(&dir, Some(Shard::new(1, 2, "t").unwrap()))).unwrap();
    run(&study, &opts(&dir, None)).unwrap();
    assert!(!dir.join("scenarios/.driveby-b.tmp").exists());
    assert!(dir.join("shards/0-of-2/.driveby-a.tmp").exists());
    assert!(
        !dir.join("driveby.lock").exists(),
        "the lock outlived the run"
    );
}

fn driveby(args: &[&str], env: &[(&str, &str)]) -> (i32, String, String) {
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_driveby"));
    c.args(args);
    for k in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_MIN",
        "SLURM_ARRAY_TASK_MAX",
        "SLURM_ARRAY_TASK_COUNT",
        "JOB_COMPLETION_INDEX",
        "DRIVEBY_SHARD_COUNT",
    ] {
        c.env_remove(k);
    }
    for (k, v) in env {
        c.env(k, v);
    }
    let o = c.output().unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn shard_options_at_the_command_line() {
    let tmp = tempfile::tempdir().unwrap();
    let study = tmp.path().join("sweep.toml");
    std::fs::write(&study, SWEEP).unwrap();
    let st = study.to_str().unwrap();
    let out = tmp.path().join("out");
    let o = out.to_str().unwrap();
    type Case<'a> = (&'a [&'a str], &'a [(&'a str, &'a str)], &'a [&'a str]);
    let cases: &[Case] = &[
        (
            &["run", st, "--out", o, "--shard", "4/4"],
            &[],
            &["--shard", "4/4", "0 to 3"],
        ),
        (
            &["run", st, "--out", o, "--shard", "-1/4"],
            &[],
            &["--shard", "-1/4"],
        ),
        (
            &["run", st, "--out", o, "--shard", "auto"],
            &[],
            &["SLURM_ARRAY_TASK_ID", "JOB_COMPLETION_INDEX"],
        ),
        (
            &["run", st, "--out", o, "--shard", "auto"],
            &[("JOB_COMPLETION_INDEX", "2")],
            &["--shard-count"],
        ),
        (
            &["run", st, "--out", o, "--shard", "auto"],
            &[("SLURM_ARRAY_TASK_ID", "x")],
            &["SLURM_ARRAY_TASK_ID", "x"],
        ),
        (
            &[
                "run",
                st,
                "--out",
                o,
                "--shard",
                "1/2",
                "--shard-count",
                "2",
            ],
            &[],
            &["--shard-count", "auto"],
        ),
        (&["merge", o], &[], &["no shards/K-of-N"]),
        (&["slurm", st, "--shards", "0"], &[], &["--shards", "0"]),
        (
            &["slurm", st, "--shards", "4", "--throttle", "5"],
            &[],
            &["--throttle", "5"],
        ),
        (
            &["slurm", st, "--shards", "4", "--partition", "a b"],
            &[],
            &["--partition", "a b"],
        ),
        (
            &["slurm", st, "--shards", "4", "--sbatch-arg", "qos=x"],
            &[],
            &["--sbatch-arg", "qos=x"],
        ),
    ];
    for (args, env, needles) in cases {
        let (code, _, err) = driveby(args, env);
        assert_eq!(code, 2, "{args:?}: {err}");
        for n in *needles {
            assert!(err.contains(n), "{args:?}: `{err}` does not mention `{n}`");
        }
        assert!(!out.join("summary.csv").exists());
    }
    // A run that fails after it took its folder (no GPU adapter: Vulkan
    // pointed at a missing driver) leaves no folder it created.
    let nested = tmp.path().join("new/deeper");
    let (code, _, err) = driveby(
        &[
            "run",
            st,
            "--out",
            nested.to_str().unwrap(),
            "--backend",
            "gpu",
        ],
        &[
            ("VK_ICD_FILENAMES", "/nonexistent-icd.json"),
            ("WGPU_BACKEND", "vulkan"),
        ],
    );
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("no GPU adapter"), "{err}");
    assert!(
        !tmp.path().join("new").exists(),
        "a failed run left its folders"
    );
    // The environment of a Slurm array task picks the shard.
    let env = [
        ("SLURM_ARRAY_TASK_ID", "1"),
        ("SLURM_ARRAY_TASK_COUNT", "2"),
        ("SLURM_ARRAY_TASK_MIN", "0"),
    ];
    let (code, _, err) = driveby(
        &["run", st, "--out", o, "--shard", "auto", "--backend", "cpu"],
        &env,
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.join("shards/1-of-2/shard.json").exists() && !out.join("summary.csv").exists());
    // The scripts: printed, written, one task per shard, the merge after them.
    let (code, text, err) = driveby(
        &[
            "slurm",
            st,
            "--shards",
            "4",
            "--out",
            o,
            "--throttle",
            "2",
            "--cpus-per-task",
            "8",
            "--time",
            "1:00:00",
            "--sbatch-arg=--qos=short",
        ],
        &[],
    );
    assert_eq!(code, 0, "{err}");
    for n in [
        "#SBATCH --array=0-3%2",
        "#SBATCH --cpus-per-task=8",
        "#SBATCH --time=1:00:00",
        "#SBATCH --qos=short",
        "#SBATCH --no-requeue",
        "--shard \"${SLURM_ARRAY_TASK_ID}/4\" --jobs \"${SLURM_CPUS_PER_TASK:-1}\"",
        "--merge --shards 4",
        "sbatch --dependency=afterok:$jid",
    ] {
        assert!(text.contains(n), "the scripts lack `{n}`:\n{text}");
    }
    assert!(out.join("slurm/array.sh").exists() && out.join("slurm/merge.sh").exists());
    // Only the unfinished shards are listed again (shard 1 of 2 finished above).
    let (code, text, err) = driveby(
        &[
            "slurm",
            st,
            "--shards",
            "2",
            "--out",
            o,
            "--resubmit-missing",
        ],
        &[],
    );
    assert_eq!(code, 0, "{err}");
    assert!(text.contains("#SBATCH --array=0\n"), "{text}");
    assert!(err.contains("shard 0/2: missing"), "{err}");
}

/// `--runs` reaches every command that loads the study: shards run with
/// `--runs 3` merge with `driveby merge --runs 3` (without it the study hash
/// differs and the merge is refused), `driveby slurm --runs 3` writes it into
/// the task and merge commands, and a run count out of range is refused
/// naming `--runs`, not the study field.
#[test]
fn runs_override_reaches_merge_and_slurm() {
    let tmp = tempfile::tempdir().unwrap();
    let study = tmp.path().join("mc.toml");
    std::fs::write(&study, MC).unwrap();
    let st = study.to_str().unwrap();
    let out = tmp.path().join("out");
    let o = out.to_str().unwrap();
    for k in ["0/2", "1/2"] {
        let (code, _, err) = driveby(
            &[
                "run",
                st,
                "--out",
                o,
                "--shard",
                k,
                "--runs",
                "3",
                "--backend",
                "cpu",
            ],
            &[],
        );
        assert_eq!(code, 0, "{err}");
    }
    let (code, _, err) = driveby(&["merge", o, "--study", st], &[]);
    assert_ne!(code, 0, "merged without --runs: {err}");
    assert!(!out.join("summary.csv").exists());
    let (code, _, err) = driveby(&["merge", o, "--study", st, "--runs", "3"], &[]);
    assert_eq!(code, 0, "{err}");
    let mc = std::fs::read_to_string(out.join("montecarlo.csv")).unwrap();
    let head: Vec<&str> = mc.lines().next().unwrap().split(',').collect();
    let runs = head.iter().position(|&h| h == "runs").unwrap();
    let row: Vec<&str> = mc.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(row[runs], "3", "{mc}");
    let slurm_out = tmp.path().join("slurm-out");
    let (code, text, err) = driveby(
        &[
            "slurm",
            st,
            "--shards",
            "2",
            "--runs",
            "3",
            "--out",
            slurm_out.to_str().unwrap(),
        ],
        &[],
    );
    assert_eq!(code, 0, "{err}");
    assert_eq!(text.matches(" --runs 3\n").count(), 2, "{text}");
    for args in [
        vec!["run", st, "--runs", "1", "--check"],
        vec!["slurm", st, "--shards", "2", "--runs", "1"],
        vec!["merge", o, "--study", st, "--runs", "0"],
    ] {
        let (code, _, err) = driveby(&args, &[]);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(
            err.contains("--runs") && !err.contains("montecarlo.runs"),
            "{args:?}: {err}"
        );
    }
}
