//! What an output folder already holds, and whether a run may build on it:
//! results of another study file, or computed by another backend, are
//! refused unless `--force` (then another study's folder is reused where
//! scenario hashes match, and another backend's results are recomputed).
//! The record read is the one a run writes first and rewrites last — the
//! manifest of a whole run, `shard.json` of a shard — so a run killed at
//! any point still leaves it.

use std::path::Path;

use super::spec::Study;
use crate::error::{Error, Result};

/// The provenance of the results in a folder.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Prior {
    /// Study name.
    pub study: String,
    /// SHA-256 of its study file.
    pub study_sha256: String,
    /// Backend that computed them (e.g. `cpu (avx2+fma)`).
    pub backend: String,
}

impl Prior {
    /// The provenance recorded in `file` (a manifest or a shard record) in `dir`.
    pub fn read(dir: &Path, file: &str) -> Option<Prior> {
        let text = std::fs::read_to_string(dir.join(file)).ok()?;
        let doc: serde_json::Value = serde_json::from_str(&text).ok()?;
        // A sealed record (shard.json) holds its fields under `content`.
        let v = doc.get("content").unwrap_or(&doc);
        let s = |k: &str| v.get(k).and_then(|x| x.as_str()).map(str::to_string);
        Some(Prior {
            study: s("study")?,
            study_sha256: s("study_sha256")?,
            backend: s("backend")?,
        })
    }
}

/// Whether a run of `study` on `backend` may use the results `prior`
/// describes in `dir`: an error naming what differs, unless `force`. Returns
/// true when the earlier results must be recomputed (another backend, forced).
pub fn check(
    prior: Option<&Prior>,
    study: &Study,
    backend: &str,
    force: bool,
    dir: &Path,
) -> Result<bool> {
    let Some(p) = prior else { return Ok(false) };
    let short = |h: &str| h.chars().take(12).collect::<String>();
    if p.study_sha256 != study.hash {
        let what = format!(
            "{} holds results of study {} (study file sha256 {}…); this study file ({}) is sha256 {}…",
            dir.display(),
            p.study,
            short(&p.study_sha256),
            study.name,
            short(&study.hash)
        );
        if !force {
            return Err(Error::Input(format!(
                "{what}: run it into another --out, or add --force to reuse the scenarios whose inputs \
                 are unchanged and compute the rest"
            )));
        }
        eprintln!("driveby: warning: {what}; --force: scenarios with unchanged inputs are reused");
    }
    if p.backend != backend {
        let what = format!(
            "{} holds results computed with backend {}; this run uses {} (the two agree to rounding, \
             not bit for bit)",
            dir.display(),
            p.backend,
            backend
        );
        if !force {
            return Err(Error::Input(format!(
                "{what}: use the same --backend, another --out, or --force to recompute them with {backend}"
            )));
        }
        eprintln!("driveby: warning: {what}; --force: every result is recomputed");
        return Ok(true);
    }
    Ok(false)
}
