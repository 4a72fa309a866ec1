//! The Python extension (`python/`) builds the crate against its own
//! `python/Cargo.lock`, while the source digest of scenario hashes
//! (`build.rs`, `driveby::SOURCE_DIGEST`) covers the root `Cargo.lock`. The
//! digest names the extension's build correctly only while both lockfiles
//! resolve the crate's dependencies alike: every package the two lockfiles
//! share must have the root's versions in the extension's (which may add
//! versions of its own, for pyo3 and numpy; the root's dev-dependencies,
//! criterion and naga, appear only there).

use std::collections::{BTreeMap, BTreeSet};

/// Package name → versions in the lockfile at `path` (repository-relative).
fn packages(path: &str) -> BTreeMap<String, BTreeSet<String>> {
    let full = format!("{}/{path}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&full).unwrap_or_else(|e| panic!("{full}: {e}"));
    let lock: toml::Value = toml::from_str(&text).unwrap_or_else(|e| panic!("{full}: {e}"));
    let mut out: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for p in lock["package"].as_array().expect("[[package]] entries") {
        let name = p["name"].as_str().expect("package name").to_string();
        let version = p["version"].as_str().expect("package version").to_string();
        out.entry(name).or_default().insert(version);
    }
    out
}

#[test]
fn the_python_lockfile_resolves_the_crate_like_the_root_one() {
    let root = packages("Cargo.lock");
    let python = packages("python/Cargo.lock");
    let mismatched: Vec<String> = root
        .iter()
        .filter(|(name, _)| name.as_str() != "driveby")
        .filter_map(|(name, versions)| {
            let theirs = python.get(name)?;
            (!versions.is_subset(theirs))
                .then(|| format!("{name}: root {versions:?}, python/ {theirs:?}"))
        })
        .collect();
    assert!(
        mismatched.is_empty(),
        "python/Cargo.lock resolves these packages otherwise than Cargo.lock \
         (copy the root's versions with `cargo update --manifest-path python/Cargo.toml -p NAME --precise VERSION`):\n{}",
        mismatched.join("\n")
    );
    let shared = root.keys().filter(|n| python.contains_key(*n)).count();
    assert!(shared > 100, "the lockfiles share only {shared} packages");
}
