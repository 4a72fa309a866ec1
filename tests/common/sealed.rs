//! Editing sealed records (`driveby::io::sealed`) in tests, shared by
//! `edges.rs` and `shards.rs` (each includes this file with `#[path]`).

use std::path::Path;

/// Edits the content of a sealed record and seals it again (as a careful
/// hand edit that recomputes the digest would): what the cross-checks
/// behind the digest must catch. Returns the original text.
pub fn edit_sealed(path: &Path, f: impl FnOnce(&mut serde_json::Value)) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    f(&mut v["content"]);
    v["content_sha256"] = driveby::io::sealed::content_sha256(&v["content"]).into();
    std::fs::write(path, serde_json::to_string(&v).unwrap()).unwrap();
    text
}
