//! Result files written whole or not at all: the bytes go to a temporary file beside
//! the result (`.NAME.tmp-PID`), are synced, and the temporary file is renamed over
//! the result. A full disk or a kill while writing leaves the earlier file (or none),
//! never an empty or half-written one. Outside the layers: every layer that writes a
//! file uses it.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// The temporary file beside `path`.
fn temporary(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map_or("out".into(), |n| n.to_string_lossy().into_owned());
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// `std::fs::write`, atomically.
pub fn write(path: impl AsRef<Path>, bytes: impl AsRef<[u8]>) -> std::io::Result<()> {
    let mut f = AtomicFile::create(path.as_ref())?;
    f.write_all(bytes.as_ref())?;
    f.commit()
}

/// A file being written: [`Write`] into the temporary file, [`AtomicFile::commit`] to
/// put it in place. Dropped without a commit, the temporary file is removed and the
/// result left as it was.
pub struct AtomicFile {
    out: Option<BufWriter<File>>,
    tmp: PathBuf,
    path: PathBuf,
}

impl AtomicFile {
    /// Start writing `path`.
    pub fn create(path: &Path) -> std::io::Result<AtomicFile> {
        let tmp = temporary(path);
        let out = BufWriter::new(File::create(&tmp)?);
        Ok(AtomicFile {
            out: Some(out),
            tmp,
            path: path.to_path_buf(),
        })
    }

    /// Flush, sync and rename into place.
    pub fn commit(mut self) -> std::io::Result<()> {
        let out = self.out.take().expect("committed once");
        let file = out.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&self.tmp, &self.path)
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.out.as_mut().expect("not committed").write(buf)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.out.as_mut().expect("not committed").flush()
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.out.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_write_that_fails_leaves_the_earlier_file_and_no_temporary() {
        let tmp = crate::testdir::tempdir().unwrap();
        let p = tmp.path().join("summary.json");
        super::write(&p, "first").unwrap();
        {
            use std::io::Write;
            let mut f = super::AtomicFile::create(&p).unwrap();
            f.write_all(b"half").unwrap();
            // dropped without commit: as a failed write would be
        }
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "first");
        let names: Vec<_> = std::fs::read_dir(tmp.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
        super::write(&p, "second").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "second");
    }
}
