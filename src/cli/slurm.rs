//! `driveby slurm STUDY.toml --shards N [--out DIR] [--time T] [--cpus-per-task C]
//! [--partition P] [--account A] [--throttle M] [--sbatch-arg ARG]… [--submit]
//! [--resubmit-missing]`: an sbatch job array (one task per shard, rayon on
//! all the task's CPUs) and a merge job that starts after it (`afterok`),
//! written to DIR/slurm/, printed, and with `--submit` handed to `sbatch`.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::error::{Error, Result};
use crate::study::lock::{Holder, LOCK_FILE};
use crate::study::merge;
use crate::study::shard::{Shard, MAX_SHARDS, SHARDS_DIR};
use crate::study::spec::Study;
use crate::study::transform::BackendChoice;

/// Options of `driveby slurm`.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// The study file.
    pub study: PathBuf,
    /// Shards (array tasks). A task should run minutes, not seconds.
    #[arg(long, value_name = "N")]
    pub shards: usize,
    /// Output folder on a filesystem every node sees (default `out/<study name>/`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Time limit per task, in Slurm's format (e.g. `30`, `2:00:00`, `1-00:00:00`).
    #[arg(long)]
    pub time: Option<String>,
    /// CPUs per task; the task runs its crossings and transforms on all of them.
    #[arg(long, default_value_t = 1)]
    pub cpus_per_task: usize,
    /// Partition.
    #[arg(long)]
    pub partition: Option<String>,
    /// Account to charge.
    #[arg(long)]
    pub account: Option<String>,
    /// At most this many tasks at once (sbatch's `%` throttle).
    #[arg(long, value_name = "M")]
    pub throttle: Option<usize>,
    /// Extra `#SBATCH` option for both jobs, e.g. `--sbatch-arg=--qos=short`; repeatable.
    #[arg(long = "sbatch-arg", value_name = "ARG", allow_hyphen_values = true)]
    pub sbatch_args: Vec<String>,
    /// Transform backend of the tasks.
    #[arg(long, value_enum, default_value_t = BackendChoice::Cpu)]
    pub backend: BackendChoice,
    /// Replace the study's `montecarlo.runs` in every task and the merge
    /// (as `driveby run --runs`).
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    pub runs: Option<i64>,
    /// Submit with sbatch (default: write and print the scripts only).
    #[arg(long)]
    pub submit: bool,
    /// Only the shards that have not finished (killed, failed, never ran),
    /// plus a new merge job; with --submit, also cancels the earlier merge
    /// job and removes the locks of shards whose Slurm job has ended.
    #[arg(long)]
    pub resubmit_missing: bool,
}

/// One Slurm option value: a word without spaces, quotes or shell specials.
fn slurm_word(name: &str, v: &str) -> Result<()> {
    let ok = !v.is_empty()
        && v.len() <= 200
        && v.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.,:=@+/%".contains(c));
    if ok {
        Ok(())
    } else {
        Err(Error::invalid(
            name,
            v.escape_debug(),
            "must be 1 to 200 characters of letters, digits and - _ . , : = @ + / %",
        ))
    }
}

/// Quotes a string for a POSIX shell.
fn sh_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// Refuses a value that a generated script cannot hold on one line: a
/// newline, carriage return or NUL would end the `#SBATCH` directive or the
/// command line it is in (and start a new shell line), however it is quoted.
fn one_line(name: &str, v: &str) -> Result<()> {
    if v.contains(['\n', '\r', '\0']) {
        return Err(Error::invalid(
            name,
            v.escape_debug(),
            "must not contain a newline, carriage return or NUL (it would start a new line of the generated script)",
        ));
    }
    Ok(())
}

/// A path as a script's text: UTF-8 (a lossy rendering would name another
/// file) and on one line ([`one_line`]); `name` names it in errors.
fn script_path(name: &str, p: &Path) -> Result<String> {
    let s = p.to_str().ok_or_else(|| {
        Error::invalid(
            name,
            p.display(),
            "must be valid UTF-8 (it is written into the generated scripts)",
        )
    })?;
    one_line(name, s)?;
    Ok(s.to_string())
}

/// Refuses a path that an `#SBATCH` directive cannot hold as written. sbatch,
/// not a shell, reads those lines: it splits them at whitespace and treats
/// quotes and backslashes by its own rules, which differ between Slurm
/// versions, and expands `%` patterns (`%a`, `%j`) in `--output`/`--error`
/// file names. So the log paths are written bare, and a path with
/// whitespace, a quote, a backslash, `%` or a control character is refused
/// rather than quoted.
fn sbatch_path(name: &str, p: &Path) -> Result<String> {
    let s = script_path(name, p)?;
    if let Some(c) = s
        .chars()
        .find(|c| c.is_whitespace() || c.is_control() || "'\"\\%".contains(*c))
    {
        return Err(Error::invalid(
            name,
            s.escape_debug(),
            format!(
                "holds {c:?}: the Slurm logs go to this folder through `#SBATCH --output=`/`--error=` lines, \
                 which sbatch reads without a shell and cannot quote portably; choose a folder without \
                 whitespace, quotes, backslashes or '%'"
            ),
        ));
    }
    Ok(s)
}

/// Absolute form of `p` (for scripts that run elsewhere).
fn absolute(p: &Path) -> Result<PathBuf> {
    std::path::absolute(p).map_err(|e| Error::io(p, e))
}

/// The array script and the merge script, as text.
fn scripts(
    args: &Args,
    study: &Study,
    study_path: &Path,
    out: &Path,
    array: &str,
) -> Result<(String, String)> {
    let exe = std::env::current_exe().map_err(|e| Error::io("driveby executable", e))?;
    let exe = script_path("driveby executable", &exe)?;
    let study_text = script_path("STUDY", study_path)?;
    let out_key = match args.out {
        Some(_) => "--out",
        None => "--out (default: out/<study name> in the current folder)",
    };
    let out_text = script_path(out_key, out)?;
    let logs = sbatch_path(out_key, &out.join("slurm"))?;
    // The study name is file-name safe (Study::parse_in); it is checked
    // again here because it is written into a comment and `--job-name`.
    slurm_word("name", &study.name)?;
    let head = |job: &str| {
        let mut s = String::from("#!/bin/bash\n");
        s += &format!(
            "# Written by `driveby slurm`: study {} (sha256 {}), {} shards.\n",
            study.name, study.hash, args.shards
        );
        s += &format!("#SBATCH --job-name={job}\n");
        if let Some(p) = &args.partition {
            s += &format!("#SBATCH --partition={p}\n");
        }
        if let Some(a) = &args.account {
            s += &format!("#SBATCH --account={a}\n");
        }
        if let Some(t) = &args.time {
            s += &format!("#SBATCH --time={t}\n");
        }
        s += "#SBATCH --ntasks=1\n#SBATCH --no-requeue\n";
        for a in &args.sbatch_args {
            s += &format!("#SBATCH {a}\n");
        }
        s
    };
    let runs = args.runs.map_or(String::new(), |r| format!(" --runs {r}"));
    let name = format!("driveby-{}", study.name);
    let mut arr = head(&name);
    arr += &format!("#SBATCH --array={array}\n");
    arr += &format!("#SBATCH --cpus-per-task={}\n", args.cpus_per_task);
    arr += &format!("#SBATCH --output={logs}/shard-%a.out\n");
    arr += &format!("#SBATCH --error={logs}/shard-%a.err\n");
    arr += "set -eu\n";
    arr += &format!(
        "exec {} run {} --out {} --shard \"${{SLURM_ARRAY_TASK_ID}}/{}\" --jobs \"${{SLURM_CPUS_PER_TASK:-1}}\" --backend {}{runs}\n",
        sh_quote(&exe),
        sh_quote(&study_text),
        sh_quote(&out_text),
        args.shards,
        args.backend
    );
    let mut mer = head(&format!("{name}-merge"));
    mer += "#SBATCH --cpus-per-task=1\n";
    mer += &format!("#SBATCH --output={logs}/merge.out\n");
    mer += &format!("#SBATCH --error={logs}/merge.err\n");
    mer += "set -eu\n";
    mer += &format!(
        "exec {} run {} --out {} --merge --shards {}{runs}\n",
        sh_quote(&exe),
        sh_quote(&study_text),
        sh_quote(&out_text),
        args.shards
    );
    Ok((arr, mer))
}

/// Runs `sbatch` with `args`; returns the job id it printed (`--parsable`).
fn sbatch(args: &[&str]) -> Result<String> {
    let o = Command::new("sbatch")
        .arg("--parsable")
        .args(args)
        .output()
        .map_err(|e| {
            Error::Backend(format!(
                "sbatch could not be started ({e}); is Slurm installed here?"
            ))
        })?;
    if !o.status.success() {
        return Err(Error::Backend(format!(
            "sbatch {}: {}",
            args.join(" "),
            String::from_utf8_lossy(&o.stderr).trim()
        )));
    }
    let text = String::from_utf8_lossy(&o.stdout);
    let id = text.trim().split(';').next().unwrap_or("").to_string();
    if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
        return Err(Error::Backend(format!(
            "sbatch printed no job id: {text:?}"
        )));
    }
    Ok(id)
}

/// Whether Slurm still knows job `id` as pending or running.
fn job_alive(id: &str) -> bool {
    Command::new("squeue")
        .args(["-h", "-j", id, "-o", "%T"])
        .output()
        .map(|o| o.status.success() && !String::from_utf8_lossy(&o.stdout).trim().is_empty())
        .unwrap_or(true)
}

/// What `submitted.json` holds: the last submission.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
struct Submitted {
    shards: usize,
    array: String,
    array_job: String,
    merge_job: String,
}

/// Runs `driveby slurm`.
pub fn run(args: Args) -> Result<()> {
    if args.shards == 0 || args.shards > MAX_SHARDS {
        return Err(Error::invalid(
            "--shards",
            args.shards,
            format!("must be 1 to {MAX_SHARDS}"),
        ));
    }
    if args.cpus_per_task == 0 || args.cpus_per_task > 4096 {
        return Err(Error::invalid(
            "--cpus-per-task",
            args.cpus_per_task,
            "must be 1 to 4096",
        ));
    }
    if let Some(t) = args.throttle {
        if t == 0 || t > args.shards {
            return Err(Error::invalid(
                "--throttle",
                t,
                format!("must be 1 to --shards = {}", args.shards),
            ));
        }
    }
    for (name, v) in [
        ("--time", &args.time),
        ("--partition", &args.partition),
        ("--account", &args.account),
    ] {
        if let Some(v) = v {
            slurm_word(name, v)?;
        }
    }
    for a in &args.sbatch_args {
        if !a.starts_with("--") {
            return Err(Error::invalid(
                "--sbatch-arg",
                a,
                "must be an sbatch long option, e.g. --qos=short",
            ));
        }
        slurm_word("--sbatch-arg", a)?;
    }
    let study = Study::load_with_runs(&args.study, args.runs)?;
    let study_path = absolute(&args.study)?;
    let out = absolute(
        &args
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from("out").join(&study.name)),
    )?;
    let logs = out.join("slurm");

    // Which shards: all, or those that have not finished.
    let todo: Vec<usize> = if args.resubmit_missing {
        merge::unfinished(&study, &out, args.shards)?
            .into_iter()
            .map(|(s, why)| {
                eprintln!("driveby slurm: shard {s}: {why}");
                s.index
            })
            .collect()
    } else {
        (0..args.shards).collect()
    };
    let array = if todo.len() == args.shards {
        format!("0-{}", args.shards - 1)
    } else {
        todo.iter()
            .map(|k| k.to_string())
            .collect::<Vec<_>>()
            .join(",")
    };
    let array = match args.throttle {
        Some(t) => format!("{array}%{t}"),
        None => array,
    };
    let (arr, mer) = scripts(&args, &study, &study_path, &out, &array)?;
    std::fs::create_dir_all(&logs).map_err(|e| Error::io(&logs, e))?;
    let write = |name: &str, text: &str| -> Result<PathBuf> {
        let p = logs.join(name);
        crate::io::write_atomic(&p, |w| {
            use std::io::Write;
            w.write_all(text.as_bytes())
        })?;
        Ok(p)
    };
    let arr_path = write("array.sh", &arr)?;
    let mer_path = write("merge.sh", &mer)?;
    if !args.submit {
        println!("{arr}");
        println!("{mer}");
        println!(
            "# Written to {} and {}. Submit with:",
            arr_path.display(),
            mer_path.display()
        );
        if todo.is_empty() {
            println!("sbatch {}", sh_quote(&mer_path.display().to_string()));
        } else {
            println!(
                "jid=$(sbatch --parsable {})",
                sh_quote(&arr_path.display().to_string())
            );
            println!(
                "sbatch --dependency=afterok:$jid {}",
                sh_quote(&mer_path.display().to_string())
            );
        }
        println!("# or run `driveby slurm ... --submit`.");
        return Ok(());
    }
    if args.resubmit_missing {
        let before: Option<Submitted> = std::fs::read_to_string(logs.join("submitted.json"))
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok());
        // A merge that waits on a killed array never starts: cancel it.
        if let Some(b) = &before {
            if job_alive(&b.merge_job) {
                let _ = Command::new("scancel").arg(&b.merge_job).status();
                eprintln!(
                    "driveby slurm: cancelled the earlier merge job {}",
                    b.merge_job
                );
            }
        }
        // Locks of tasks Slurm no longer runs are stale, whichever node took them.
        for &k in &todo {
            let dir = out.join(SHARDS_DIR).join(
                Shard {
                    index: k,
                    count: args.shards,
                }
                .dir_name(),
            );
            if let Some(h) = Holder::of(&dir) {
                if let Some(job) = &h.slurm_job {
                    if !job_alive(job) {
                        std::fs::remove_file(dir.join(LOCK_FILE))
                            .map_err(|e| Error::io(dir.join(LOCK_FILE), e))?;
                        eprintln!(
                            "driveby slurm: shard {k}/{}: removed the lock of ended Slurm job {job} (pid {} on {})",
                            args.shards, h.pid, h.host
                        );
                    }
                }
            }
        }
    }
    let (array_job, merge_job) = if todo.is_empty() {
        eprintln!("driveby slurm: every shard has finished; submitting the merge only");
        (String::new(), sbatch(&[&mer_path.display().to_string()])?)
    } else {
        let a = sbatch(&[&arr_path.display().to_string()])?;
        let m = sbatch(&[
            &format!("--dependency=afterok:{a}"),
            &mer_path.display().to_string(),
        ])?;
        (a, m)
    };
    let rec = Submitted {
        shards: args.shards,
        array: array.clone(),
        array_job: array_job.clone(),
        merge_job: merge_job.clone(),
    };
    let text =
        serde_json::to_string_pretty(&rec).map_err(|e| Error::Input(format!("internal: {e}")))?;
    write("submitted.json", &text)?;
    println!("array job {array_job} (tasks {array}), merge job {merge_job} (afterok)");
    eprintln!(
        "driveby slurm: logs in {}; results in {} once job {merge_job} ends",
        logs.display(),
        out.display()
    );
    Ok(())
}
