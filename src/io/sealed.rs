//! JSON records that carry a format version and a digest of their content,
//! for the files one invocation leaves for another to build on (a shard's
//! `shard.json` and `part.json`, a run's `partial.json`):
//! `{"format_version": V, "content_sha256": H, "content": {…}}`, where H is
//! the SHA-256 of the content's canonical JSON (keys sorted, compact). The
//! threat is accidental damage — truncation, a bad disk, a hand edit — not
//! a forger, who could recompute H: a damaged record is named as damaged
//! instead of being merged or resumed into different results.

use std::path::Path;

use serde::de::DeserializeOwned;
use serde::Serialize;
use sha2::Digest;

use crate::error::{Error, Result};

/// The canonical text the digest is of: `serde_json`'s compact form of the
/// content as a JSON value (object keys sorted; numbers as written, read
/// back exactly with `float_roundtrip`).
fn canonical(v: &serde_json::Value) -> String {
    v.to_string()
}

/// The digest a sealed record states for `content`: the SHA-256 (hex) of
/// its canonical JSON. Public so that a reader in another language can
/// check a record the same way.
pub fn content_sha256(v: &serde_json::Value) -> String {
    format!("{:x}", sha2::Sha256::digest(canonical(v).as_bytes()))
}

/// Writes `content` sealed with `format_version` into `path`, atomically.
pub fn write<T: Serialize>(
    path: &Path,
    format_version: u32,
    content: &T,
    pretty: bool,
) -> Result<()> {
    let internal = |e: serde_json::Error| Error::Input(format!("internal: {e}"));
    let value = serde_json::to_value(content).map_err(internal)?;
    let doc = serde_json::json!({
        "format_version": format_version,
        "content_sha256": content_sha256(&value),
        "content": value,
    });
    let text = if pretty {
        serde_json::to_string_pretty(&doc)
    } else {
        serde_json::to_string(&doc)
    }
    .map_err(internal)?;
    super::write_atomic(path, |w| {
        use std::io::Write;
        w.write_all(text.as_bytes())
    })
}

/// The sealed record in `path`: `Ok(None)` where there is none, `Err`
/// saying why where one exists but is damaged or of another format
/// (unreadable, not JSON, a digest that does not match, a field missing).
pub fn read<T: DeserializeOwned>(
    path: &Path,
    format_version: u32,
) -> std::result::Result<Option<T>, String> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(format!("cannot read it: {e}")),
    };
    let mut doc: serde_json::Value =
        serde_json::from_slice(&bytes).map_err(|e| format!("not a whole JSON record: {e}"))?;
    let version = doc.get("format_version").and_then(|v| v.as_u64());
    if version != Some(u64::from(format_version)) {
        return Err(format!(
            "format version {}, this program reads {format_version}",
            version.map_or("missing".to_string(), |v| v.to_string())
        ));
    }
    let stated = doc
        .get("content_sha256")
        .and_then(|v| v.as_str())
        .map(str::to_string)
        .ok_or("no content_sha256")?;
    let content = doc
        .get_mut("content")
        .map(serde_json::Value::take)
        .ok_or("no content")?;
    if content_sha256(&content) != stated {
        return Err("its content does not match its content_sha256 (edited or damaged)".into());
    }
    serde_json::from_value(content)
        .map(Some)
        .map_err(|e| format!("its content is incomplete: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
    struct Rec {
        name: String,
        values: Vec<f64>,
        n: u64,
    }

    #[test]
    fn a_sealed_record_reads_back_and_names_its_damage() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("r.json");
        let r = Rec {
            name: "a".into(),
            values: vec![0.1, 1e-300, -2.5, 1.0 / 3.0],
            n: u64::MAX,
        };
        assert_eq!(read::<Rec>(&p, 1), Ok(None));
        for pretty in [false, true] {
            write(&p, 1, &r, pretty).unwrap();
            assert_eq!(read::<Rec>(&p, 1).unwrap(), Some(r.clone()));
        }
        let text = std::fs::read_to_string(&p).unwrap();
        // An edited value, a truncation, another version: each named.
        let edited = text.replace("-2.5", "-2.6");
        std::fs::write(&p, &edited).unwrap();
        assert!(read::<Rec>(&p, 1).unwrap_err().contains("does not match"));
        std::fs::write(&p, &text[..text.len() / 2]).unwrap();
        assert!(read::<Rec>(&p, 1).unwrap_err().contains("not a whole JSON"));
        std::fs::write(&p, &text).unwrap();
        assert!(read::<Rec>(&p, 2).unwrap_err().contains("format version 1"));
    }
}
