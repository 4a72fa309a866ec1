//! Build script: a digest of the sources that determine results
//! (`src/`, `shaders/`, `Cargo.toml`, `Cargo.lock`), exported as
//! `DRIVEBY_SOURCE_DIGEST` (16 hex digits of a SHA-256). Scenario hashes
//! include it, so a study folder's results are reused only by a program
//! built from the same sources: a rebuilt binary with changed numerics
//! recomputes instead of resuming stale results (the version number alone
//! did not change between such builds).

use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            files(&p, out);
        } else {
            out.push(p);
        }
    }
}

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let mut all = Vec::new();
    for d in ["src", "shaders"] {
        files(&root.join(d), &mut all);
        println!("cargo:rerun-if-changed={d}");
    }
    for f in ["Cargo.toml", "Cargo.lock"] {
        all.push(root.join(f));
        println!("cargo:rerun-if-changed={f}");
    }
    all.sort();
    let mut h = Sha256::new();
    for p in &all {
        let rel = p.strip_prefix(&root).unwrap_or(p);
        h.update(rel.to_string_lossy().replace('\\', "/").as_bytes());
        h.update([0u8]);
        // A file that cannot be read (absent Cargo.lock) hashes as empty.
        h.update(std::fs::read(p).unwrap_or_default());
        h.update([0u8]);
    }
    let hex: String = h
        .finalize()
        .iter()
        .take(8)
        .map(|b| format!("{b:02x}"))
        .collect();
    println!("cargo:rustc-env=DRIVEBY_SOURCE_DIGEST={hex}");
}
