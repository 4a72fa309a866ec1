//! Issue 27 item 7: a full disk loses nothing. On a small tmpfs (mounted by
//! `.ci/run` as root and named by `DRIVEBY_FULL_DISK`), a run and a
//! compare that run out of space fail with the I/O error naming the file
//! (exit 1), leave the earlier complete set byte for byte and no visible
//! temporaries, and once space is freed the rerun commits.
//!
//! Without `DRIVEBY_FULL_DISK` (no tmpfs could be mounted: not root, or in
//! a container that forbids it) the test says so on stderr and skips;
//! `.ci/run` says so too.

#[path = "common/cli.rs"]
mod cli;
use cli::{driveby, tree};

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The visible files under `dir` (the staging area left out: hidden resume state).
fn visible(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut files = tree(dir);
    files.retain(|k, _| !k.starts_with(".driveby-partial") && !k.to_string_lossy().ends_with('/'));
    files
}

/// Fills the file system of `dir` with `filler`, then frees `spare` bytes.
fn fill(filler: &Path, spare: u64) {
    let mut f = std::fs::File::create(filler).unwrap();
    let block = vec![0u8; 64 << 10];
    let mut n = 0u64;
    loop {
        match f.write(&block) {
            Ok(0) | Err(_) => break,
            Ok(k) => n += k as u64,
        }
    }
    let _ = f.sync_all();
    f.set_len(n.saturating_sub(spare)).unwrap();
}

const STUDY: &str = "name = \"full\"\n[base]\nbridge = \"15\"\nspeed = 10.0\nseverity = 0.2\n[sweep]\ndamage-at = [\"L/2\", \"L/4\"]\n[transform]\nfrequencies = { min = 0.5, max = 10.0, count = 8 }\n[output]\nchannels = [\"axle1\"]\npictures = false\n";

#[test]
fn a_full_disk_loses_nothing() {
    let Some(root) = std::env::var_os("DRIVEBY_FULL_DISK") else {
        eprintln!(
            "SKIPPED a_full_disk_loses_nothing: DRIVEBY_FULL_DISK names no small tmpfs \
             (.ci/run mounts one as root; not permitted here)"
        );
        return;
    };
    let root = PathBuf::from(root);
    let d = tempfile::tempdir_in(&root).unwrap();
    let d = d.path();
    std::fs::write(d.join("s.toml"), STUDY).unwrap();
    let (code, err) = driveby(&["run", "s.toml", "--out", "o"], d);
    assert_eq!(code, 0, "{err}");
    let before = visible(&d.join("o"));
    // The next study keeps every map as a picture and a coefficient map:
    // more than the few KiB left.
    let bigger = STUDY
        .replace(
            "pictures = false",
            "pictures = true\ncoefficient-maps = true",
        )
        .replace("count = 8", "count = 64");
    std::fs::write(d.join("s.toml"), &bigger).unwrap();
    let filler = d.join("filler");
    for spare in [0u64, 16 << 10, 96 << 10] {
        fill(&filler, spare);
        let (code, err) = driveby(&["run", "s.toml", "--out", "o", "--force"], d);
        assert_eq!(code, 1, "spare {spare}: {err}");
        assert!(err.contains("No space left on device"), "{err}");
        assert_eq!(
            visible(&d.join("o")),
            before,
            "spare {spare}: the earlier set changed"
        );
        std::fs::remove_file(&filler).unwrap();
    }
    let (code, err) = driveby(&["run", "s.toml", "--out", "o", "--force"], d);
    assert_eq!(code, 0, "{err}");
    assert!(d.join("o/scenarios/s0000/dw-axle1.png").exists());
    assert!(!d.join("o/.driveby-partial").exists());
    // compare: the earlier comparison survives a full disk.
    let mut rec = String::from("t,x,a\n");
    for k in 0..1000 {
        let t = k as f64 * 0.01;
        rec += &format!("{t},{},{}\n", -2.0 + 2.0 * t, (12.0 * t).sin());
    }
    for f in ["b1.csv", "b2.csv", "c1.csv"] {
        std::fs::write(d.join(f), &rec).unwrap();
    }
    let compare = |freqs: &str| cli::compare(d, "c", &["c1.csv"], freqs);
    let (code, err) = compare("0.5:10:8");
    assert_eq!(code, 0, "{err}");
    let before = visible(&d.join("c"));
    fill(&filler, 16 << 10);
    let (code, err) = compare("0.5:10:64");
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("No space left on device"), "{err}");
    assert_eq!(visible(&d.join("c")), before);
    assert!(
        !d.join("c/.driveby-partial").exists(),
        "compare keeps no staging"
    );
    std::fs::remove_file(&filler).unwrap();
}
