//! `series.csv`: one row per output, flushed as it is written, so a killed run keeps
//! every finished row.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

/// An open series file with a fixed header.
pub struct SeriesWriter {
    out: BufWriter<File>,
    columns: usize,
    bytes: u64,
}

impl SeriesWriter {
    /// Create (truncate) the file and write the header.
    pub fn create(path: &Path, header: &[String]) -> std::io::Result<Self> {
        let mut out = BufWriter::new(File::create(path)?);
        let line = format!("{}\n", header.join(","));
        out.write_all(line.as_bytes())?;
        out.flush()?;
        Ok(SeriesWriter {
            out,
            columns: header.len(),
            bytes: line.len() as u64,
        })
    }

    /// Reopen a file this writer wrote, cut back to its first `bytes` bytes (the length
    /// at a checkpoint: rows written after it are written again by the resumed run).
    pub fn resume(path: &Path, columns: usize, bytes: u64) -> std::io::Result<Self> {
        let f = truncate_to(path, bytes)?;
        Ok(SeriesWriter {
            out: BufWriter::new(f),
            columns,
            bytes,
        })
    }

    /// Bytes written so far (header included), all of them flushed.
    pub fn bytes(&self) -> u64 {
        self.bytes
    }

    /// Append a row (values in full precision) and flush it to the OS.
    pub fn row(&mut self, values: &[f64]) -> std::io::Result<()> {
        debug_assert_eq!(values.len(), self.columns);
        use std::fmt::Write as _;
        let mut line = String::with_capacity(24 * values.len());
        for (k, v) in values.iter().enumerate() {
            if k > 0 {
                line.push(',');
            }
            if v.fract() == 0.0 && v.abs() < 1e15 {
                let _ = write!(line, "{}", *v as i64);
            } else {
                let _ = write!(line, "{v:e}");
            }
        }
        line.push('\n');
        // One write per row: a killed run leaves whole rows.
        self.out.write_all(line.as_bytes())?;
        self.out.flush()?;
        self.bytes += line.len() as u64;
        Ok(())
    }
}

/// Open `path` for appending after cutting it to `bytes` bytes; an error if it is
/// shorter (the file is not the one the checkpoint saw).
pub fn truncate_to(path: &Path, bytes: u64) -> std::io::Result<File> {
    let f = std::fs::OpenOptions::new().read(true).write(true).open(path)?;
    let len = f.metadata()?.len();
    if len < bytes {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("{} has {len} bytes, the checkpoint saw {bytes}", path.display()),
        ));
    }
    f.set_len(bytes)?;
    drop(f);
    std::fs::OpenOptions::new().append(true).open(path)
}
