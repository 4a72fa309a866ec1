//! Running the `driveby` binary and reading output folders in tests, shared
//! by `output_sets.rs` and `disk_full.rs` (each includes this file with
//! `#[path]`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Runs `driveby args` in `cwd`: (exit code, stderr); a panic fails the test.
pub fn driveby(args: &[&str], cwd: &Path) -> (i32, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_driveby"))
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    (o.status.code().unwrap_or(-1), err)
}

/// Every entry under `dir` (relative path → bytes; folders as `name/` with
/// no bytes), hidden ones included; empty where `dir` does not exist.
pub fn tree(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in rd {
            let e = e.unwrap();
            let rel = e.path().strip_prefix(dir).unwrap().to_path_buf();
            if e.file_type().unwrap().is_dir() {
                out.insert(rel.join(""), Vec::new());
                stack.push(e.path());
            } else {
                out.insert(rel, std::fs::read(e.path()).unwrap_or_default());
            }
        }
    }
    out
}

/// `driveby compare` in `d` of the baseline records `b1.csv`, `b2.csv` and
/// `current` (columns `t`, `x`, `a`; 10 m span) into `out` at `freqs`.
pub fn compare(d: &Path, out: &str, current: &[&str], freqs: &str) -> (i32, String) {
    let mut args = vec!["compare", "--baseline", "b1.csv", "b2.csv", "--current"];
    args.extend_from_slice(current);
    args.extend_from_slice(&[
        "--out",
        out,
        "--time-column",
        "t",
        "--position-column",
        "x",
        "--channel",
        "a",
        "--span",
        "10",
        "--freqs",
        freqs,
        "--backend",
        "cpu",
    ]);
    driveby(&args, d)
}
