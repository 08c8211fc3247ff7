//! `series.csv`: one row per output, flushed as it is written, so a killed run keeps
//! every finished row.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

/// An open series file with a fixed header.
pub struct SeriesWriter {
    out: BufWriter<File>,
    columns: usize,
}

impl SeriesWriter {
    /// Create (truncate) the file and write the header.
    pub fn create(path: &Path, header: &[String]) -> std::io::Result<Self> {
        let mut out = BufWriter::new(File::create(path)?);
        writeln!(out, "{}", header.join(","))?;
        out.flush()?;
        Ok(SeriesWriter {
            out,
            columns: header.len(),
        })
    }

    /// Append a row (values in full precision) and flush it to the OS.
    pub fn row(&mut self, values: &[f64]) -> std::io::Result<()> {
        debug_assert_eq!(values.len(), self.columns);
        let mut first = true;
        for v in values {
            if !first {
                self.out.write_all(b",")?;
            }
            first = false;
            if v.fract() == 0.0 && v.abs() < 1e15 {
                write!(self.out, "{}", *v as i64)?;
            } else {
                write!(self.out, "{v:e}")?;
            }
        }
        self.out.write_all(b"\n")?;
        self.out.flush()
    }
}
