//! `driveby slurm` writes shell scripts with paths and values in them
//! (issue 27, item 4): every script it writes must pass `bash -n`, and no
//! path or value may run as a command — neither in the `#SBATCH` lines
//! (read by sbatch, not a shell: a newline there starts a shell line) nor
//! in the command lines (where `$(…)`, backquotes and quotes would). Each
//! case either is refused with exit 2 and one line naming the option, or
//! writes scripts that, run by bash with a stub `driveby` and a stub
//! `sbatch`, hand the stub exactly the paths given and create no marker.
//!
//! The scripts call the driveby executable by its absolute path, so the
//! test runs a hard link of the binary from a folder whose own name is an
//! injection attempt, and replaces the link by a stub script before the
//! generated scripts run.

use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::Command;

const STUDY: &str = r#"
name = "inj"
[base]
bridge = "15"
[sweep]
speed = [8.0, 12.0]
[transform]
frequencies = { min = 0.5, max = 10.0, count = 8 }
[output]
channels = ["axle1"]
"#;

/// A stub that writes its arguments, one per line, to `$STUB_LOG`.
const STUB: &str = "#!/bin/sh\nprintf '%s\\n' \"$@\" >> \"$STUB_LOG\"\n";

/// A stub `sbatch`: logs its arguments and prints a job id (`--parsable`).
const SBATCH: &str = "#!/bin/sh\nprintf '%s\\n' \"$@\" >> \"$STUB_LOG\"\necho 4242\n";

fn write_exe(path: &Path, text: &str) {
    std::fs::write(path, text).unwrap();
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755)).unwrap();
}

/// A marker any injection in these cases would create (`touch PWNED`).
fn pwned(dirs: &[&Path]) -> Option<PathBuf> {
    dirs.iter().map(|d| d.join("PWNED")).find(|p| p.exists())
}

/// One working folder: the driveby binary reachable under a hostile
/// folder name, a stub `sbatch` on PATH, and the marker's places.
struct Bench {
    _tmp: tempfile::TempDir,
    root: PathBuf,
    exe: PathBuf,
    bin: PathBuf,
    log: PathBuf,
}

impl Bench {
    fn new() -> Bench {
        let tmp = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
        let root = tmp.path().to_path_buf();
        // The executable's own folder is an injection attempt too.
        let exe_dir = root.join("bin $(touch PWNED) `touch PWNED` 'q' \"d\"");
        std::fs::create_dir_all(&exe_dir).unwrap();
        let exe = exe_dir.join("driveby");
        let real = Path::new(env!("CARGO_BIN_EXE_driveby"));
        if std::fs::hard_link(real, &exe).is_err() {
            std::fs::copy(real, &exe).unwrap();
        }
        let bin = root.join("stubs");
        std::fs::create_dir_all(&bin).unwrap();
        write_exe(&bin.join("sbatch"), SBATCH);
        let log = root.join("stub.log");
        Bench {
            _tmp: tmp,
            root,
            exe,
            bin,
            log,
        }
    }

    /// Runs the (real) driveby with `args` in the root folder, a stub
    /// `sbatch` first on PATH; returns (exit code, stderr).
    fn driveby(&self, args: &[&std::ffi::OsStr]) -> (i32, String) {
        let path = format!(
            "{}:{}",
            self.bin.display(),
            std::env::var("PATH").unwrap_or_default()
        );
        let o = Command::new(&self.exe)
            .args(args)
            .current_dir(&self.root)
            .env("PATH", path)
            .env("STUB_LOG", &self.log)
            .env_remove("SLURM_ARRAY_TASK_ID")
            .output()
            .unwrap();
        (
            o.status.code().unwrap_or(-1),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    }

    /// Replaces the driveby executable by the stub (after the scripts are written).
    fn stub_driveby(&self) {
        std::fs::remove_file(&self.exe).unwrap();
        write_exe(&self.exe, STUB);
    }

    /// Runs `script` with bash as Slurm would (task 0, one CPU); returns
    /// the lines the stub driveby logged.
    fn run_script(&self, script: &Path) -> Vec<String> {
        let _ = std::fs::remove_file(&self.log);
        let o = Command::new("bash")
            .arg(script)
            .current_dir(&self.root)
            .env("STUB_LOG", &self.log)
            .env("SLURM_ARRAY_TASK_ID", "0")
            .env("SLURM_CPUS_PER_TASK", "1")
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "bash {}: {}",
            script.display(),
            String::from_utf8_lossy(&o.stderr)
        );
        std::fs::read_to_string(&self.log)
            .unwrap_or_default()
            .lines()
            .map(String::from)
            .collect()
    }
}

fn bash_n(script: &Path) {
    let o = Command::new("bash").arg("-n").arg(script).output().unwrap();
    assert!(
        o.status.success(),
        "bash -n {}: {}",
        script.display(),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Study file names that are fine: they appear only in (quoted) command
/// lines. Each is written into `root` and given to `slurm` by absolute path.
const GOOD_STUDIES: &[&str] = &[
    "study.toml",
    "my study.toml",
    "s$(touch PWNED).toml",
    "s`touch PWNED`.toml",
    "s'q'.toml",
    "s\"d\".toml",
    "s;touch PWNED;#.toml",
];

/// Output folders (under `root`) that are fine: no whitespace, quotes,
/// backslashes, `%` or control characters, which the `#SBATCH` lines
/// cannot hold.
const GOOD_OUTS: &[&str] = &[
    "out",
    "o$(touch${IFS}PWNED)",
    "o`touch${IFS}PWNED`",
    "o;touch${IFS}PWNED;#",
    "o&&touch${IFS}PWNED",
];

#[test]
fn generated_scripts_quote_every_path_and_run_no_injection() {
    let b = Bench::new();
    // Every study name with "out", every out with "study.toml".
    let mut cases: Vec<(&str, &str)> = GOOD_STUDIES.iter().map(|s| (*s, "out")).collect();
    cases.extend(GOOD_OUTS[1..].iter().map(|o| ("study.toml", *o)));
    cases.push(("s$(touch PWNED) 'q'.toml", "o`touch${IFS}PWNED`"));
    let mut written = Vec::new();
    for (k, (study_name, out_name)) in cases.iter().enumerate() {
        let case = b.root.join(format!("case{k}"));
        std::fs::create_dir_all(&case).unwrap();
        let study = case.join(study_name);
        std::fs::write(&study, STUDY).unwrap();
        let out = case.join(out_name);
        let (code, err) = b.driveby(&[
            "slurm".as_ref(),
            study.as_os_str(),
            "--shards".as_ref(),
            "2".as_ref(),
            "--out".as_ref(),
            out.as_os_str(),
            "--partition".as_ref(),
            "debug".as_ref(),
            "--sbatch-arg=--qos=short".as_ref(),
        ]);
        assert_eq!(code, 0, "{study_name:?} → {out_name:?}: {err}");
        let (arr, mer) = (out.join("slurm/array.sh"), out.join("slurm/merge.sh"));
        bash_n(&arr);
        bash_n(&mer);
        // The #SBATCH lines hold the log folder as given, one per line.
        let text = std::fs::read_to_string(&arr).unwrap();
        let logs = format!("#SBATCH --output={}/slurm/shard-%a.out", out.display());
        assert!(text.lines().any(|l| l == logs), "{text}");
        written.push((case, study, out));
    }
    // --submit hands the scripts to (the stub) sbatch by their paths.
    let case = b.root.join("submit");
    std::fs::create_dir_all(&case).unwrap();
    let study = case.join("s$(touch PWNED) 'q'.toml");
    std::fs::write(&study, STUDY).unwrap();
    let out = case.join("o$(touch${IFS}PWNED)");
    let _ = std::fs::remove_file(&b.log);
    let (code, err) = b.driveby(&[
        "slurm".as_ref(),
        study.as_os_str(),
        "--shards".as_ref(),
        "2".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
        "--submit".as_ref(),
    ]);
    assert_eq!(code, 0, "{err}");
    let log = std::fs::read_to_string(&b.log).unwrap();
    let arr = out.join("slurm/array.sh").display().to_string();
    let mer = out.join("slurm/merge.sh").display().to_string();
    let want = format!("--parsable\n{arr}\n--parsable\n--dependency=afterok:4242\n{mer}\n");
    assert_eq!(log, want);
    assert_eq!(pwned(&[&b.root, &case, &out]), None);
    // Run by bash, the scripts hand the stub driveby exactly these paths.
    b.stub_driveby();
    for (case, study, out) in &written {
        let s = study.display().to_string();
        let o = out.display().to_string();
        let got = b.run_script(&out.join("slurm/array.sh"));
        let want: Vec<&str> = vec![
            "run",
            &s,
            "--out",
            &o,
            "--shard",
            "0/2",
            "--jobs",
            "1",
            "--backend",
            "cpu",
        ];
        assert_eq!(got, want, "array.sh of {s:?} → {o:?}");
        let got = b.run_script(&out.join("slurm/merge.sh"));
        let want: Vec<&str> = vec!["run", &s, "--out", &o, "--merge", "--shards", "2"];
        assert_eq!(got, want, "merge.sh of {s:?} → {o:?}");
        assert_eq!(pwned(&[&b.root, case, out]), None, "{s:?} → {o:?}");
    }
}

#[test]
fn values_a_script_cannot_hold_are_refused_in_one_line() {
    let b = Bench::new();
    let study = b.root.join("study.toml");
    std::fs::write(&study, STUDY).unwrap();
    let nl_study = b.root.join("s\ntouch PWNED #.toml");
    std::fs::write(&nl_study, STUDY).unwrap();
    let o = |name: &str| b.root.join(name).display().to_string();
    let st = study.display().to_string();
    let nl = nl_study.display().to_string();
    // (arguments after `slurm STUDY --shards 2`, or a full list; what the error names).
    let cases: Vec<(Vec<String>, Vec<&str>)> = vec![
        (
            vec!["--out".into(), o("o\ntouch PWNED #")],
            vec!["--out", "newline"],
        ),
        (
            vec!["--out".into(), o("o\rtouch PWNED")],
            vec!["--out", "carriage return"],
        ),
        (
            vec!["--out".into(), o("my out")],
            vec!["--out", "whitespace"],
        ),
        (vec!["--out".into(), o("o'q")], vec!["--out", "quotes"]),
        (vec!["--out".into(), o("o\"q")], vec!["--out", "quotes"]),
        (vec!["--out".into(), o("o\\q")], vec!["--out", "backslash"]),
        (vec!["--out".into(), o("o%j")], vec!["--out", "'%'"]),
        (
            vec!["--out".into(), o("o\ttab")],
            vec!["--out", "whitespace"],
        ),
        (
            vec!["--partition".into(), "p\ntouch PWNED".into()],
            vec!["--partition"],
        ),
        (
            vec!["--account".into(), "a$(touch PWNED)".into()],
            vec!["--account"],
        ),
        (
            vec!["--time".into(), "1:00 `touch PWNED`".into()],
            vec!["--time"],
        ),
        (
            vec!["--sbatch-arg=--qos=x\ntouch PWNED".into()],
            vec!["--sbatch-arg"],
        ),
        (vec!["--sbatch-arg=--qos='x'".into()], vec!["--sbatch-arg"]),
    ];
    for (extra, needles) in cases {
        let mut args: Vec<String> = vec!["slurm".into(), st.clone(), "--shards".into(), "2".into()];
        args.extend(extra.iter().cloned());
        check_refused(&b, &args, &needles);
    }
    // A newline in the study file's path (it is in the command lines).
    let args: Vec<String> = vec![
        "slurm".into(),
        nl,
        "--shards".into(),
        "2".into(),
        "--out".into(),
        o("out-nl"),
    ];
    check_refused(&b, &args, &["STUDY", "newline"]);
    assert!(!b.root.join("out-nl").exists());
    // A path that is not UTF-8 would be written lossily, naming another folder.
    use std::os::unix::ffi::OsStrExt;
    let mut bad = b.root.as_os_str().as_bytes().to_vec();
    bad.extend_from_slice(b"/o\xff");
    let before = listing(&b.root);
    let (code, err) = b.driveby(&[
        "slurm".as_ref(),
        study.as_os_str(),
        "--shards".as_ref(),
        "2".as_ref(),
        "--out".as_ref(),
        std::ffi::OsStr::from_bytes(&bad),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--out") && err.contains("UTF-8"), "{err}");
    assert_eq!(listing(&b.root), before);
}

fn check_refused(b: &Bench, args: &[String], needles: &[&str]) {
    let os: Vec<&std::ffi::OsStr> = args.iter().map(|a| a.as_ref()).collect();
    let before = listing(&b.root);
    let (code, err) = b.driveby(&os);
    assert_eq!(code, 2, "{args:?}: {err}");
    assert_eq!(err.trim().lines().count(), 1, "{args:?}: one line: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: `{err}` does not mention `{n}`");
    }
    assert_eq!(listing(&b.root), before, "{args:?} left files behind");
    assert_eq!(pwned(&[&b.root]), None);
}

fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}
