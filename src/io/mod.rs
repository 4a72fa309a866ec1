//! File output shared by every command: atomic writes (temporary file in the
//! target's folder, then rename) so an interrupted run never leaves a partial
//! file behind, and `.npy` arrays readable by `numpy.load`.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use crate::error::{Error, Result};

pub mod commit;
pub mod sealed;

/// Most bytes of a study file.
pub const MAX_STUDY_BYTES: u64 = 16 << 20;

/// Reads an input file whole, after checking that it is a regular file (a
/// FIFO would block forever — already at open —, a device such as
/// `/dev/zero` never ends, a folder is not data) and at most `limit` bytes:
/// on the path before opening, and again on the opened file (so a path
/// swapped for another regular file in between is measured as opened); the
/// read itself stops at `limit` + 1 bytes, so a file that grows meanwhile
/// is refused too. `what`
/// names the input in the one-line error (e.g. "road file"). Missing or
/// unreadable files are I/O errors (exit 1); the rest are the user's input
/// (exit 2).
pub fn read_input(path: &Path, what: &str, limit: u64) -> Result<Vec<u8>> {
    use std::io::Read;
    let regular = |meta: &std::fs::Metadata| -> Result<()> {
        if meta.is_file() {
            return Ok(());
        }
        let kind = if meta.is_dir() {
            "a folder"
        } else {
            "not a regular file (a FIFO, socket or device)"
        };
        Err(Error::Input(format!(
            "{}: the {what} is {kind}: give a regular file",
            path.display()
        )))
    };
    regular(&std::fs::metadata(path).map_err(|e| Error::io(path, e))?)?;
    let file = File::open(path).map_err(|e| Error::io(path, e))?;
    let meta = file.metadata().map_err(|e| Error::io(path, e))?;
    regular(&meta)?;
    let too_big = |n: u64| {
        Error::Input(format!(
            "{}: the {what} has {n} bytes, more than the {limit} bytes it may have",
            path.display()
        ))
    };
    if meta.len() > limit {
        return Err(too_big(meta.len()));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, e))?;
    if bytes.len() as u64 > limit {
        return Err(too_big(bytes.len() as u64));
    }
    Ok(bytes)
}

/// [`read_input`] of a text file: UTF-8, or a one-line error naming the
/// first bad byte.
pub fn read_input_text(path: &Path, what: &str, limit: u64) -> Result<String> {
    String::from_utf8(read_input(path, what, limit)?).map_err(|e| {
        Error::Input(format!(
            "{}: the {what} is not UTF-8 text (invalid byte at offset {})",
            path.display(),
            e.utf8_error().valid_up_to()
        ))
    })
}

/// Writes a file atomically: `fill` writes into a temporary file beside
/// `path`, which is renamed over `path` only when `fill` succeeds.
pub fn write_atomic(
    path: &Path,
    fill: impl FnOnce(&mut BufWriter<&mut File>) -> std::io::Result<()>,
) -> Result<()> {
    let mut set = OutputSet::default();
    set.stage(path, fill)?;
    set.commit()
}

/// Files that appear together or not at all (an `.npy` and its sidecars):
/// each is written to a temporary file beside its target first; only when
/// every one is written are they renamed into place, and a rename that fails
/// removes the files of the set already renamed. Dropped uncommitted, the
/// temporaries are deleted.
#[derive(Default)]
pub struct OutputSet {
    staged: Vec<(tempfile::NamedTempFile, std::path::PathBuf)>,
}

impl OutputSet {
    /// Writes `path`'s content into a temporary file beside it.
    pub fn stage(
        &mut self,
        path: &Path,
        fill: impl FnOnce(&mut BufWriter<&mut File>) -> std::io::Result<()>,
    ) -> Result<()> {
        let dir = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        let mut tmp = tempfile::Builder::new()
            .prefix(".driveby-")
            .suffix(".tmp")
            .tempfile_in(dir)
            .map_err(|e| Error::io(dir, e))?;
        {
            let mut w = BufWriter::with_capacity(1 << 20, tmp.as_file_mut());
            fill(&mut w).map_err(|e| Error::io(path, e))?;
            w.flush().map_err(|e| Error::io(path, e))?;
        }
        tmp.as_file().sync_data().map_err(|e| Error::io(path, e))?;
        make_readable(tmp.as_file(), path)?;
        self.staged.push((tmp, path.to_path_buf()));
        Ok(())
    }

    /// Renames every staged file into place.
    pub fn commit(self) -> Result<()> {
        let mut done: Vec<std::path::PathBuf> = Vec::new();
        for (tmp, path) in self.staged {
            if let Err(e) = tmp.persist(&path) {
                for p in &done {
                    let _ = std::fs::remove_file(p);
                }
                return Err(Error::io(&path, e.error));
            }
            done.push(path);
        }
        Ok(())
    }
}

/// Temporary files are created private (0600); an output is world-readable
/// like any file the user writes (0644), whichever command wrote it. Called
/// on the temporary file before it is renamed to `path` (named in errors).
pub fn make_readable(file: &File, path: &Path) -> Result<()> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        file.set_permissions(std::fs::Permissions::from_mode(0o644))
            .map_err(|e| Error::io(path, e))?;
    }
    #[cfg(not(unix))]
    let _ = (file, path);
    Ok(())
}

/// A file's (device, inode), which names it whatever path, link or hard
/// link reaches it (`None` where it does not exist, or off Unix).
pub fn file_id(p: &Path) -> Option<(u64, u64)> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        std::fs::metadata(p).ok().map(|m| (m.dev(), m.ino()))
    }
    #[cfg(not(unix))]
    {
        let _ = p;
        None
    }
}

/// Whether two paths name the same file: the same (device, inode) — hard
/// links included —, or equal after resolving links and `..` (a path that
/// does not exist yet is resolved through its folder).
pub fn same_file(a: &Path, b: &Path) -> bool {
    if let (Some(x), Some(y)) = (file_id(a), file_id(b)) {
        return x == y;
    }
    fn resolve(p: &Path) -> Option<std::path::PathBuf> {
        if let Ok(c) = p.canonicalize() {
            return Some(c);
        }
        let dir = match p.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        Some(dir.canonicalize().ok()?.join(p.file_name()?))
    }
    match (resolve(a), resolve(b)) {
        (Some(x), Some(y)) => x == y,
        _ => a == b,
    }
}

/// Refuses an output set that would overwrite an input: `inputs` are
/// (option, path) pairs, `outputs` the files a command would write.
pub fn check_outputs_spare_inputs(inputs: &[(&str, &Path)], outputs: &[&Path]) -> Result<()> {
    for (name, input) in inputs {
        if let Some(o) = outputs.iter().find(|o| same_file(input, o)) {
            return Err(Error::invalid(
                *name,
                input.display(),
                format!(
                    "is also an output ({}): an output never overwrites an input",
                    o.display()
                ),
            ));
        }
    }
    Ok(())
}

/// Element types that can be stored in an `.npy` file.
pub trait NpyElement: npyz::Serialize + npyz::AutoSerialize + Copy {}
impl NpyElement for f32 {}
impl NpyElement for f64 {}
impl NpyElement for rustfft::num_complex::Complex<f32> {}
impl NpyElement for rustfft::num_complex::Complex<f64> {}

/// Writes a C-ordered array of the given shape as `.npy`, atomically.
pub fn write_npy<T: NpyElement>(path: &Path, shape: &[usize], data: &[T]) -> Result<()> {
    let mut set = OutputSet::default();
    stage_npy(&mut set, path, shape, data)?;
    set.commit()
}

/// Stages a C-ordered array of the given shape as `.npy` in `set`.
pub fn stage_npy<T: NpyElement>(
    set: &mut OutputSet,
    path: &Path,
    shape: &[usize],
    data: &[T],
) -> Result<()> {
    let n: usize = shape.iter().product();
    if n != data.len() {
        return Err(Error::Input(format!(
            "internal: npy shape {shape:?} holds {n} values but {} were given",
            data.len()
        )));
    }
    let shape64: Vec<u64> = shape.iter().map(|&s| s as u64).collect();
    set.stage(path, |w| {
        use npyz::WriterBuilder;
        let mut npy = npyz::WriteOptions::<T>::new()
            .default_dtype()
            .shape(&shape64)
            .writer(w)
            .begin_nd()?;
        npy.extend(data.iter().copied())?;
        npy.finish()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_output_set_appears_whole_or_not_at_all() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        // The third target is a folder: nothing of the set remains.
        std::fs::create_dir(d.join("o.json")).unwrap();
        let mut set = OutputSet::default();
        for name in ["o.npy", "o.scales.csv", "o.json"] {
            set.stage(&d.join(name), |w| w.write_all(b"x")).unwrap();
        }
        assert!(set.commit().is_err());
        let left: Vec<_> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(left, vec![std::ffi::OsString::from("o.json")], "{left:?}");
        // Dropped uncommitted: no temporaries.
        let mut set = OutputSet::default();
        set.stage(&d.join("p.npy"), |w| w.write_all(b"x")).unwrap();
        drop(set);
        assert_eq!(std::fs::read_dir(d).unwrap().count(), 1);
    }

    #[test]
    fn npy_roundtrip_shape_and_values() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.npy");
        let data: Vec<f32> = (0..24).map(|i| i as f32 * 0.5).collect();
        write_npy(&p, &[2, 3, 4], &data).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        let npy = npyz::NpyFile::new(&bytes[..]).unwrap();
        assert_eq!(npy.shape(), &[2, 3, 4]);
        let back: Vec<f32> = npy.into_vec().unwrap();
        assert_eq!(back, data);
    }

    #[test]
    fn outputs_never_name_an_input() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("in.csv");
        std::fs::write(&input, "a\n1\n").unwrap();
        let via_dots = dir.path().join("sub/../in.csv");
        std::fs::create_dir(dir.path().join("sub")).unwrap();
        assert!(same_file(&input, &via_dots));
        assert!(!same_file(&input, &dir.path().join("out.npy")));
        let e = check_outputs_spare_inputs(&[("--input", &input)], &[&via_dots]).unwrap_err();
        assert!(e.to_string().contains("--input"), "{e}");
        assert!(
            check_outputs_spare_inputs(&[("--input", &input)], &[&dir.path().join("o.npy")])
                .is_ok()
        );
    }

    #[test]
    fn outputs_are_world_readable() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.txt");
        write_atomic(&p, |w| w.write_all(b"x")).unwrap();
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            assert_eq!(
                std::fs::metadata(&p).unwrap().permissions().mode() & 0o777,
                0o644
            );
        }
    }

    #[test]
    fn failed_write_leaves_no_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("b.csv");
        let r = write_atomic(&p, |w| {
            writeln!(w, "partial")?;
            Err(std::io::Error::other("boom"))
        });
        assert!(r.is_err());
        assert!(!p.exists());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }
}
