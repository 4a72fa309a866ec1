//! One writer per output folder: a lock file naming the writer's host and
//! pid, made with an exclusive create (which NFS v3+ and Lustre honour, where
//! `flock` is unreliable), removed when the writer ends. A lock left by a dead
//! process on this host is taken over; one from another host, or from a live
//! process, is refused with a message saying whose it is. Once the lock is
//! held, temporary files that killed writers left in the folder are removed.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// The lock file's name inside the folder it guards.
pub const LOCK_FILE: &str = "driveby.lock";

/// Who holds a lock, as written in the lock file.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Holder {
    /// Host name.
    pub host: String,
    /// Process id on that host.
    pub pid: u32,
    /// When the lock was taken (seconds since 1970).
    pub since_unix_s: u64,
    /// The Slurm job of the writer (`SLURM_JOB_ID`), when it ran as one: a
    /// lock from another host can then be judged stale from `squeue`.
    #[serde(default)]
    pub slurm_job: Option<String>,
}

impl Holder {
    fn me() -> Holder {
        Holder {
            host: host_name(),
            pid: std::process::id(),
            since_unix_s: std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs()),
            slurm_job: std::env::var("SLURM_JOB_ID").ok(),
        }
    }

    /// The holder of the lock of `dir`, if it is locked and readable.
    pub fn of(dir: &Path) -> Option<Holder> {
        let text = std::fs::read_to_string(dir.join(LOCK_FILE)).ok()?;
        serde_json::from_str(&text).ok()
    }
}

/// This machine's host name (Linux `/proc`, else `HOSTNAME`, else "unknown").
pub fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "unknown".into())
}

/// Whether process `pid` runs on this host (Linux: `/proc/<pid>` exists;
/// elsewhere every process is assumed alive, so a lock is never broken).
fn alive(pid: u32) -> bool {
    if cfg!(target_os = "linux") {
        Path::new("/proc").join(pid.to_string()).exists()
    } else {
        true
    }
}

/// A held lock; dropping it removes the lock file.
#[derive(Debug)]
pub struct DirLock {
    path: PathBuf,
    /// Stale temporary files removed when the lock was taken.
    pub removed_temporaries: usize,
}

impl DirLock {
    /// Locks `dir` (created if missing) for this process, then removes stale
    /// temporaries (`.driveby-*` files) in `dir` and below, except in the
    /// subfolders named in `skip` (other writers' folders).
    pub fn acquire(dir: &Path, skip: &[&str]) -> Result<DirLock> {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        let path = dir.join(LOCK_FILE);
        let me = Holder::me();
        let text =
            serde_json::to_string(&me).map_err(|e| Error::Input(format!("internal: {e}")))?;
        for attempt in 0..2 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    // A lock that could not be written (a full disk) is no lock.
                    if let Err(e) = f.write_all(text.as_bytes()).and_then(|_| f.sync_all()) {
                        let _ = std::fs::remove_file(&path);
                        return Err(Error::io(&path, e));
                    }
                    let removed_temporaries = remove_temporaries(dir, skip)?;
                    if removed_temporaries > 0 {
                        eprintln!(
                            "driveby: {}: removed {removed_temporaries} temporary file(s) left by a killed run",
                            dir.display()
                        );
                    }
                    return Ok(DirLock {
                        path,
                        removed_temporaries,
                    });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && attempt == 0 => {
                    match Holder::of(dir) {
                        Some(h) if h.host == me.host && !alive(h.pid) => {
                            eprintln!(
                                "driveby: {}: taking over the lock of pid {} on {}, which is no longer running",
                                dir.display(),
                                h.pid,
                                h.host
                            );
                            match std::fs::remove_file(&path) {
                                Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                                    return Err(Error::io(&path, e))
                                }
                                _ => continue,
                            }
                        }
                        Some(h) => {
                            let job = h
                                .slurm_job
                                .as_ref()
                                .map_or(String::new(), |j| format!(", Slurm job {j}"));
                            return Err(Error::Input(format!(
                                "{} is being written by pid {} on host {}{job} (since {} s after 1970; lock file {}); \
                                 wait for it to finish, or, if that process is dead, remove the lock file",
                                dir.display(),
                                h.pid,
                                h.host,
                                h.since_unix_s,
                                path.display()
                            )));
                        }
                        None => {
                            return Err(Error::Input(format!(
                            "{} is locked by {}, which is unreadable (being written, or damaged); \
                                 if no driveby writes to this folder, remove it",
                            dir.display(),
                            path.display()
                        )))
                        }
                    }
                }
                Err(e) => return Err(Error::io(&path, e)),
            }
        }
        Err(Error::Input(format!(
            "{}: another process took the lock while a stale one was removed",
            path.display()
        )))
    }
}

impl Drop for DirLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Removes temporary files ([`crate::io::commit::is_temporary`]: left by
/// [`crate::io::write_atomic`] or the picture writer in a killed writer) in `dir` and its subfolders, except the subfolders of `dir`
/// named in `skip`. Returns how many were removed.
fn remove_temporaries(dir: &Path, skip: &[&str]) -> Result<usize> {
    let mut removed = 0;
    let mut stack = vec![(dir.to_path_buf(), true)];
    while let Some((d, top)) = stack.pop() {
        let entries = match std::fs::read_dir(&d) {
            Ok(e) => e,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(e) => return Err(Error::io(&d, e)),
        };
        for entry in entries {
            let entry = entry.map_err(|e| Error::io(&d, e))?;
            let name = entry.file_name();
            let name = name.to_string_lossy();
            let ty = entry.file_type().map_err(|e| Error::io(entry.path(), e))?;
            if ty.is_dir() {
                if !(top && skip.contains(&name.as_ref())) {
                    stack.push((entry.path(), false));
                }
            } else if ty.is_file() && crate::io::commit::is_temporary(&name) {
                std::fs::remove_file(entry.path()).map_err(|e| Error::io(entry.path(), e))?;
                removed += 1;
            }
        }
    }
    Ok(removed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_writer_stale_locks_and_temporaries() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::create_dir_all(d.join("a")).unwrap();
        std::fs::create_dir_all(d.join("shards/0-of-2")).unwrap();
        std::fs::write(d.join("a/.driveby-x.tmp"), "x").unwrap();
        std::fs::write(d.join("a/keep.tmp"), "x").unwrap();
        std::fs::write(d.join("a/.driveby-p.png"), "x").unwrap();
        std::fs::write(d.join("shards/0-of-2/.driveby-y.tmp"), "y").unwrap();
        let lock = DirLock::acquire(d, &["shards"]).unwrap();
        assert_eq!(lock.removed_temporaries, 2);
        assert!(d.join("a/keep.tmp").exists());
        assert!(
            d.join("shards/0-of-2/.driveby-y.tmp").exists(),
            "another writer's folder"
        );
        // A second writer is refused, naming the holder.
        let e = DirLock::acquire(d, &[]).unwrap_err().to_string();
        assert!(e.contains(&format!("pid {}", std::process::id())), "{e}");
        drop(lock);
        assert!(!d.join(LOCK_FILE).exists());
        // A dead process's lock on this host is taken over; a remote one is not.
        let dead = Holder {
            host: host_name(),
            pid: u32::MAX - 1,
            since_unix_s: 0,
            slurm_job: None,
        };
        std::fs::write(d.join(LOCK_FILE), serde_json::to_string(&dead).unwrap()).unwrap();
        drop(DirLock::acquire(d, &[]).unwrap());
        let remote = Holder {
            host: "elsewhere-node-17".into(),
            pid: 1,
            since_unix_s: 0,
            slurm_job: Some("4242_3".into()),
        };
        std::fs::write(d.join(LOCK_FILE), serde_json::to_string(&remote).unwrap()).unwrap();
        let e = DirLock::acquire(d, &[]).unwrap_err().to_string();
        assert!(
            e.contains("elsewhere-node-17") && e.contains("Slurm job 4242_3"),
            "{e}"
        );
    }
}
