//! Output sets committed as a whole. A writer (`run`, `run --shard`,
//! `merge`, `compare`) that holds its folder's lock writes every file of its
//! new set into the folder's hidden staging area, [`STAGING_DIR`], in the
//! set's own layout; nothing visible changes while it works. The commit then
//!
//! 1. checks every target: a relative path inside the output folder once
//!    its folders are resolved (a symlinked `scenarios/` pointing elsewhere
//!    is refused), not a folder, and not an input (same device and inode —
//!    hard links included —, or the same canonical path);
//! 2. writes a journal, `.driveby-partial/commit.json`: the files to move
//!    into place, the set's record (`manifest.json`, `shard.json`,
//!    `compare.json`) last, and the earlier set's files to remove;
//! 3. renames each staged file into place, removes the stale files and
//!    the folders they leave empty, then the journal and the staging area.
//!
//! Once the journal is on disk the commit is decided: a writer killed (or
//! failing) in step 3 leaves it, and the next writer of the folder
//! completes it before anything else ([`Staging::open`]). What a reader
//! (the Python `load`, a user's script) may rely on: a folder whose record
//! exists and that holds no journal holds one complete set, exactly the
//! files its record lists under `files`. Stale files are removed only where
//! the earlier set's record lists them, so a file the program did not write
//! — a record, a study file kept in the folder — is never removed.
//!
//! The staging area also keeps, on purpose, the resume state of a run that
//! was interrupted or failed: finished scenarios and partial Monte-Carlo
//! accumulations, which the next run of the same study reuses.

use std::collections::BTreeSet;
use std::path::{Component, Path, PathBuf};

use crate::error::{Error, Result};

/// The hidden staging area inside an output folder.
pub const STAGING_DIR: &str = ".driveby-partial";

/// The commit journal's name inside the staging area.
pub const JOURNAL: &str = "commit.json";

/// The journal's format version.
const JOURNAL_FORMAT: u32 = 1;

/// What one commit does, written before its first rename.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
struct Journal {
    format_version: u32,
    /// Staged files to move into place, relative, the record last.
    moves: Vec<String>,
    /// Files of the earlier set to remove, relative.
    removes: Vec<String>,
}

/// What a commit needs besides the staged files.
#[derive(Debug, Clone, Default)]
pub struct Commit<'a> {
    /// The set's record (relative), moved last: its presence marks the set.
    pub record: &'a str,
    /// Files of the earlier set that stay in the new one in place (relative).
    pub kept: Vec<String>,
    /// The files the earlier set's record lists (relative): those neither
    /// kept nor replaced are removed.
    pub earlier: Vec<String>,
    /// The command's inputs, (what, path): never replaced nor removed.
    pub inputs: Vec<(String, PathBuf)>,
    /// File names that stay hidden: staged resume state (e.g.
    /// `partial.json`), deleted at commit instead of moved.
    pub hidden: &'a [&'a str],
}

/// The staging area of one output folder, whose lock the caller holds.
#[derive(Debug)]
pub struct Staging {
    out: PathBuf,
    root: PathBuf,
}

impl Staging {
    /// The staging area of `out`; a commit that an earlier writer left half
    /// done (its journal present) is completed first.
    pub fn open(out: &Path) -> Result<Staging> {
        let s = Staging {
            out: out.to_path_buf(),
            root: out.join(STAGING_DIR),
        };
        let journal = s.root.join(JOURNAL);
        match std::fs::read_to_string(&journal) {
            Ok(text) => {
                let j: Journal = serde_json::from_str(&text)
                    .ok()
                    .filter(|j: &Journal| j.format_version == JOURNAL_FORMAT)
                    .ok_or_else(|| {
                        Error::Input(format!(
                            "{}: the commit journal of an earlier writer is damaged; the folder may hold \
                             a mix of two result sets: inspect it, then remove {}",
                            out.display(),
                            s.root.display()
                        ))
                    })?;
                eprintln!(
                    "driveby: {}: completing the commit of a writer that stopped during it ({} file(s))",
                    out.display(),
                    j.moves.len() + j.removes.len()
                );
                s.apply(&j)?;
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(Error::io(&journal, e)),
        }
        Ok(s)
    }

    /// The staging area's folder (created on first use).
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The visible folder.
    pub fn out(&self) -> &Path {
        &self.out
    }

    /// Removes everything staged.
    pub fn clear(&self) -> Result<()> {
        match std::fs::remove_dir_all(&self.root) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(Error::io(&self.root, e)),
            _ => Ok(()),
        }
    }

    /// Removes every staged file or folder but those at the relative paths
    /// in `keep` (and the folders on the way to them).
    pub fn keep_only(&self, keep: &[String]) -> Result<()> {
        let keep: Vec<PathBuf> = keep.iter().map(PathBuf::from).collect();
        prune(&self.root, Path::new(""), &keep)
    }

    /// Whether a file named one of `names` is staged anywhere (e.g. the
    /// resume state a rerun would reuse).
    pub fn holds(&self, names: &[&str]) -> bool {
        self.files()
            .map(|f| {
                f.iter().any(|rel| {
                    Path::new(rel)
                        .file_name()
                        .is_some_and(|n| names.iter().any(|w| n == *w))
                })
            })
            .unwrap_or(false)
    }

    /// The staged files, relative to the staging area, sorted (the journal
    /// and temporaries left out).
    pub fn files(&self) -> Result<Vec<String>> {
        let mut out = Vec::new();
        let mut stack = vec![PathBuf::new()];
        while let Some(rel) = stack.pop() {
            let dir = self.root.join(&rel);
            let entries = match std::fs::read_dir(&dir) {
                Ok(e) => e,
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
                Err(e) => return Err(Error::io(&dir, e)),
            };
            for entry in entries {
                let entry = entry.map_err(|e| Error::io(&dir, e))?;
                let ty = entry.file_type().map_err(|e| Error::io(entry.path(), e))?;
                let r = rel.join(entry.file_name());
                let name = entry.file_name().to_string_lossy().into_owned();
                if ty.is_dir() {
                    stack.push(r);
                } else if rel.as_os_str().is_empty() && name == JOURNAL {
                    continue;
                } else if !is_temporary(&name) {
                    out.push(rel_string(&r)?);
                }
            }
        }
        out.sort();
        Ok(out)
    }

    /// Commits the staged set: `write_record` is given the new set's file
    /// list (sorted, relative; the record included) and writes the record
    /// into the staging area; then the targets are checked, the journal
    /// written and applied (see the module docs). Nothing visible changes
    /// when this fails before the journal is written.
    pub fn commit(
        &self,
        c: Commit<'_>,
        write_record: impl FnOnce(&[String]) -> Result<()>,
    ) -> Result<()> {
        for rel in self.files()? {
            let hidden = Path::new(&rel)
                .file_name()
                .is_some_and(|n| c.hidden.iter().any(|h| n == *h));
            if hidden {
                let p = self.root.join(&rel);
                std::fs::remove_file(&p).map_err(|e| Error::io(&p, e))?;
            }
        }
        let staged: Vec<String> = self
            .files()?
            .into_iter()
            .filter(|r| r != c.record)
            .collect();
        let mut set: BTreeSet<String> = c.kept.iter().cloned().collect();
        set.extend(staged.iter().cloned());
        set.insert(c.record.to_string());
        let list: Vec<String> = set.iter().cloned().collect();
        write_record(&list)?;
        if !self.root.join(c.record).is_file() {
            return Err(Error::Input(format!(
                "internal: the record {} was not staged",
                c.record
            )));
        }
        let inputs = Inputs::of(&c.inputs);
        let mut moves = staged;
        moves.push(c.record.to_string());
        let out_canon = self
            .out
            .canonicalize()
            .map_err(|e| Error::io(&self.out, e))?;
        for rel in &moves {
            check_target(&self.out, &out_canon, rel, &inputs)?;
        }
        let removes: Vec<String> = c
            .earlier
            .iter()
            .filter(|r| !set.contains(*r) && safe_rel(r))
            .filter(|r| {
                let p = self.out.join(r);
                std::fs::symlink_metadata(&p).is_ok_and(|m| m.is_file())
                    && inputs.find(&p).is_none()
                    && inside(&out_canon, &p)
            })
            .cloned()
            .collect();
        let journal = Journal {
            format_version: JOURNAL_FORMAT,
            moves,
            removes,
        };
        let text = serde_json::to_string_pretty(&journal)
            .map_err(|e| Error::Input(format!("internal: {e}")))?;
        super::write_atomic(&self.root.join(JOURNAL), |w| {
            use std::io::Write;
            w.write_all(text.as_bytes())
        })?;
        self.apply(&journal)
    }

    /// Carries out a journal; each step is idempotent (a moved file is no
    /// longer staged), so a journal can be applied again after a kill.
    fn apply(&self, j: &Journal) -> Result<()> {
        for rel in &j.moves {
            let from = self.root.join(rel);
            if std::fs::symlink_metadata(&from).is_err() {
                continue;
            }
            let to = self.out.join(rel);
            if let Some(p) = to.parent() {
                std::fs::create_dir_all(p).map_err(|e| Error::io(p, e))?;
            }
            std::fs::rename(&from, &to).map_err(|e| Error::io(&to, e))?;
        }
        for rel in &j.removes {
            let p = self.out.join(rel);
            match std::fs::remove_file(&p) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(Error::io(&p, e)),
                _ => {}
            }
            // Folders the removal left empty go too (never the output folder).
            let mut d = p.parent();
            while let Some(dir) = d {
                if dir == self.out || std::fs::remove_dir(dir).is_err() {
                    break;
                }
                d = dir.parent();
            }
        }
        self.clear()
    }
}

/// The files the record `record` in `dir` lists (`files`, or `content.files`
/// in a sealed record): the earlier set. Empty where there is no readable
/// record or it lists none (written before records listed their files).
pub fn listed(dir: &Path, record: &str) -> Vec<String> {
    let Ok(text) = std::fs::read_to_string(dir.join(record)) else {
        return Vec::new();
    };
    let Ok(v) = serde_json::from_str::<serde_json::Value>(&text) else {
        return Vec::new();
    };
    let files = v
        .get("files")
        .or_else(|| v.get("content").and_then(|c| c.get("files")));
    files
        .and_then(|f| f.as_array())
        .map(|a| {
            a.iter()
                .filter_map(|x| x.as_str())
                .filter(|r| safe_rel(r))
                .map(str::to_string)
                .collect()
        })
        .unwrap_or_default()
}

/// Refuses, before any work, an input that sits inside the output folder
/// `out` at a name the command writes (`writes`, given the path relative
/// to `out`): e.g. `driveby run out/summary.csv --out out`. The commit
/// checks every target again, by inode too ([`Staging::commit`]).
pub fn refuse_inputs_at(
    out: &Path,
    inputs: &[(String, PathBuf)],
    writes: &dyn Fn(&Path) -> bool,
) -> Result<()> {
    let Some(out_canon) = existing_canonical(out) else {
        return Ok(());
    };
    for (what, p) in inputs {
        let Ok(c) = p.canonicalize() else { continue };
        if let Ok(rel) = c.strip_prefix(&out_canon) {
            if writes(rel) {
                return Err(Error::Input(format!(
                    "{}: {what} is inside the output folder {} at a name driveby writes ({}): \
                     an output never overwrites an input; give another output folder or move the input",
                    p.display(),
                    out.display(),
                    rel.display()
                )));
            }
        }
    }
    Ok(())
}

/// `p` canonicalised through its deepest existing ancestor (the rest
/// appended), or `None` where nothing of it exists.
fn existing_canonical(p: &Path) -> Option<PathBuf> {
    let mut tail = Vec::new();
    let mut cur = p.to_path_buf();
    loop {
        if let Ok(c) = cur.canonicalize() {
            let mut c = c;
            for t in tail.iter().rev() {
                c.push(t);
            }
            return Some(c);
        }
        tail.push(cur.file_name()?.to_os_string());
        cur = match cur.parent() {
            Some(q) if !q.as_os_str().is_empty() => q.to_path_buf(),
            _ => PathBuf::from("."),
        };
    }
}

/// Whether a file named `name` is a writer's temporary: the one temporary
/// naming rule of every writer is a file name starting `.driveby-`
/// (`.driveby-*.tmp` from [`super::OutputSet`], `.driveby-*.png` from the
/// picture writer); the only other such name is the staging folder.
pub fn is_temporary(name: &str) -> bool {
    name.starts_with(".driveby-")
}

/// A relative path as the `/`-separated UTF-8 string the records hold.
fn rel_string(p: &Path) -> Result<String> {
    let parts: Option<Vec<&str>> = p.components().map(|c| c.as_os_str().to_str()).collect();
    parts.map(|v| v.join("/")).ok_or_else(|| {
        Error::Input(format!(
            "{}: a staged file name is not UTF-8",
            p.to_string_lossy()
        ))
    })
}

/// A relative path of plain names only (no `..`, no root): what a record
/// may list.
fn safe_rel(rel: &str) -> bool {
    !rel.is_empty()
        && Path::new(rel)
            .components()
            .all(|c| matches!(c, Component::Normal(_)))
        && !rel.starts_with(STAGING_DIR)
}

/// Whether `p`'s deepest existing folder resolves inside `out_canon`.
fn inside(out_canon: &Path, p: &Path) -> bool {
    let mut dir = p.parent();
    while let Some(d) = dir {
        if let Ok(c) = d.canonicalize() {
            return c.starts_with(out_canon);
        }
        dir = d.parent();
    }
    false
}

/// Refuses a target that would leave the output folder, replace a folder
/// or replace an input.
fn check_target(out: &Path, out_canon: &Path, rel: &str, inputs: &Inputs) -> Result<()> {
    let p = out.join(rel);
    if !safe_rel(rel) || !inside(out_canon, &p) {
        return Err(Error::Input(format!(
            "{}: resolves outside the output folder {} (a symlinked folder inside it?): \
             driveby writes only inside its output folder",
            p.display(),
            out.display()
        )));
    }
    // Every existing folder on the way must be a folder.
    let mut a = PathBuf::new();
    let parts: Vec<Component> = Path::new(rel).components().collect();
    for c in &parts[..parts.len().saturating_sub(1)] {
        a.push(c);
        let d = out.join(&a);
        if let Ok(m) = std::fs::metadata(&d) {
            if !m.is_dir() {
                return Err(Error::Input(format!(
                    "{}: is a file where driveby needs a folder (for {}): move it away",
                    d.display(),
                    p.display()
                )));
            }
        }
    }
    if let Ok(m) = std::fs::symlink_metadata(&p) {
        if m.is_dir() {
            return Err(Error::Input(format!(
                "{}: is a folder where driveby writes a file: move it away",
                p.display()
            )));
        }
    }
    if let Some(what) = inputs.find(&p) {
        return Err(Error::Input(format!(
            "{}: {what} is there: an output never overwrites an input; give another output folder \
             or move the input",
            p.display()
        )));
    }
    Ok(())
}

/// One input: what it is, its canonical path and its (device, inode).
type Input<'a> = (&'a str, Option<PathBuf>, Option<(u64, u64)>);

/// A command's inputs by canonical path and (device, inode).
struct Inputs<'a> {
    list: Vec<Input<'a>>,
}

impl<'a> Inputs<'a> {
    fn of(inputs: &'a [(String, PathBuf)]) -> Self {
        Inputs {
            list: inputs
                .iter()
                .map(|(w, p)| (w.as_str(), p.canonicalize().ok(), super::file_id(p)))
                .collect(),
        }
    }

    /// The input that `p` is (same inode, or same canonical path), if any.
    fn find(&self, p: &Path) -> Option<&'a str> {
        let id = super::file_id(p);
        let canon = p.canonicalize().ok();
        self.list
            .iter()
            .find(|(_, c, i)| (id.is_some() && *i == id) || (canon.is_some() && *c == canon))
            .map(|(w, _, _)| *w)
    }
}

/// Removes everything under `dir` (at `rel` below the staging root) but
/// the paths in `keep` and the folders leading to them.
fn prune(dir: &Path, rel: &Path, keep: &[PathBuf]) -> Result<()> {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(Error::io(dir, e)),
    };
    for entry in entries {
        let entry = entry.map_err(|e| Error::io(dir, e))?;
        let r = rel.join(entry.file_name());
        if keep.contains(&r) {
            continue;
        }
        let p = entry.path();
        let ty = entry.file_type().map_err(|e| Error::io(&p, e))?;
        if ty.is_dir() && keep.iter().any(|k| k.starts_with(&r)) {
            prune(&p, &r, keep)?;
        } else if ty.is_dir() {
            std::fs::remove_dir_all(&p).map_err(|e| Error::io(&p, e))?;
        } else {
            std::fs::remove_file(&p).map_err(|e| Error::io(&p, e))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn put(p: &Path, text: &str) {
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, text).unwrap();
    }

    fn record(s: &Staging, name: &str) -> impl FnOnce(&[String]) -> Result<()> + use<> {
        let p = s.root().join(name);
        move |files: &[String]| {
            put(&p, &files.join("\n"));
            Ok(())
        }
    }

    #[test]
    fn a_set_replaces_the_earlier_one_and_removes_only_what_it_listed() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path();
        put(&out.join("summary.csv"), "old");
        put(&out.join("scenarios/s0/dw.npy"), "old map");
        put(&out.join("scenarios/s1/dw.npy"), "old map 1");
        put(&out.join("mine.txt"), "the user's");
        let s = Staging::open(out).unwrap();
        put(&s.root().join("summary.csv"), "new");
        put(&s.root().join("scenarios/s0/result.json"), "r");
        put(&s.root().join("scenarios/s0/partial.json"), "resume");
        let c = Commit {
            record: "manifest.json",
            earlier: vec![
                "summary.csv".into(),
                "scenarios/s1/dw.npy".into(),
                "scenarios/s0/dw.npy".into(),
                "../escape".into(),
            ],
            kept: vec!["scenarios/s0/dw.npy".into()],
            hidden: &["partial.json"],
            ..Default::default()
        };
        let rec = record(&s, "manifest.json");
        s.commit(c, rec).unwrap();
        assert_eq!(
            std::fs::read_to_string(out.join("summary.csv")).unwrap(),
            "new"
        );
        assert!(out.join("scenarios/s0/dw.npy").exists(), "kept");
        assert!(!out.join("scenarios/s1").exists(), "stale, and its folder");
        assert!(out.join("mine.txt").exists(), "never listed");
        assert!(!out.join("scenarios/s0/partial.json").exists(), "hidden");
        assert!(!out.join(STAGING_DIR).exists());
        assert_eq!(
            std::fs::read_to_string(out.join("manifest.json")).unwrap(),
            "manifest.json\nscenarios/s0/dw.npy\nscenarios/s0/result.json\nsummary.csv"
        );
    }

    #[test]
    fn a_refused_commit_changes_nothing_visible() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path();
        put(&out.join("summary.csv"), "old");
        std::fs::create_dir_all(out.join("compare.json")).unwrap();
        let s = Staging::open(out).unwrap();
        put(&s.root().join("summary.csv"), "new");
        let rec = record(&s, "compare.json");
        let e = s
            .commit(
                Commit {
                    record: "compare.json",
                    ..Default::default()
                },
                rec,
            )
            .unwrap_err()
            .to_string();
        assert!(e.contains("is a folder"), "{e}");
        assert_eq!(
            std::fs::read_to_string(out.join("summary.csv")).unwrap(),
            "old"
        );
        // An input at a target (a hard link to it too) is refused.
        let s = Staging::open(out).unwrap();
        s.clear().unwrap();
        std::fs::remove_dir(out.join("compare.json")).unwrap();
        put(&d.path().join("in/record.csv"), "data");
        std::fs::create_dir_all(out.join("maps")).unwrap();
        std::fs::hard_link(d.path().join("in/record.csv"), out.join("maps/a.npy")).unwrap();
        put(&s.root().join("maps/a.npy"), "map");
        let rec = record(&s, "compare.json");
        let c = Commit {
            record: "compare.json",
            inputs: vec![("--current".into(), d.path().join("in/record.csv"))],
            ..Default::default()
        };
        let e = s.commit(c, rec).unwrap_err().to_string();
        assert!(e.contains("--current is there"), "{e}");
        assert_eq!(
            std::fs::read_to_string(d.path().join("in/record.csv")).unwrap(),
            "data"
        );
        assert!(!out.join("compare.json").exists());
    }

    #[test]
    fn a_symlinked_folder_leading_outside_is_refused() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("out");
        let elsewhere = d.path().join("elsewhere");
        std::fs::create_dir_all(&out).unwrap();
        std::fs::create_dir_all(&elsewhere).unwrap();
        std::os::unix::fs::symlink(&elsewhere, out.join("scenarios")).unwrap();
        let s = Staging::open(&out).unwrap();
        put(&s.root().join("scenarios/s0/result.json"), "r");
        let rec = record(&s, "manifest.json");
        let e = s
            .commit(
                Commit {
                    record: "manifest.json",
                    ..Default::default()
                },
                rec,
            )
            .unwrap_err()
            .to_string();
        assert!(e.contains("outside the output folder"), "{e}");
        assert_eq!(std::fs::read_dir(&elsewhere).unwrap().count(), 0);
    }

    #[test]
    fn a_journal_left_by_a_killed_writer_is_completed() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path();
        put(&out.join("old.csv"), "old");
        put(&out.join("a.csv"), "a moved already");
        let root = out.join(STAGING_DIR);
        put(&root.join("b.csv"), "b");
        put(&root.join("manifest.json"), "m");
        let j = Journal {
            format_version: JOURNAL_FORMAT,
            moves: vec!["a.csv".into(), "b.csv".into(), "manifest.json".into()],
            removes: vec!["old.csv".into()],
        };
        put(&root.join(JOURNAL), &serde_json::to_string(&j).unwrap());
        Staging::open(out).unwrap();
        assert_eq!(std::fs::read_to_string(out.join("b.csv")).unwrap(), "b");
        assert!(out.join("manifest.json").exists() && !out.join("old.csv").exists());
        assert!(!root.exists());
        // A damaged journal is named, not guessed at.
        put(&root.join(JOURNAL), "{");
        let e = Staging::open(out).unwrap_err().to_string();
        assert!(e.contains("journal") && e.contains("damaged"), "{e}");
    }

    #[test]
    fn keep_only_prunes_all_but_the_resume_state() {
        let d = tempfile::tempdir().unwrap();
        let s = Staging::open(d.path()).unwrap();
        put(&s.root().join("summary.csv"), "x");
        put(&s.root().join("scenarios/s0/result.json"), "x");
        put(&s.root().join("scenarios/s1/partial.json"), "x");
        s.keep_only(&["scenarios/s1".into()]).unwrap();
        assert_eq!(s.files().unwrap(), vec!["scenarios/s1/partial.json"]);
        assert!(s.holds(&["partial.json"]) && !s.holds(&["result.json"]));
    }
}
