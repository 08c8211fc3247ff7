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

/// The columns `names` of a `series.csv` (every row, every stage), in that order.
/// Errors name the file: unreadable, a column missing, or a row whose field count is
/// not the header's (line number given). Unparsable fields read as NaN.
pub fn read_columns(path: &Path, names: &[&str]) -> Result<Vec<Vec<f64>>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let idx: Vec<usize> = names
        .iter()
        .map(|n| {
            header
                .iter()
                .position(|h| h == n)
                .ok_or_else(|| format!("{}: no column {n}", path.display()))
        })
        .collect::<Result<_, _>>()?;
    let mut cols = vec![Vec::new(); names.len()];
    for (k, line) in lines.enumerate() {
        let v: Vec<&str> = line.split(',').collect();
        if v.len() != header.len() {
            return Err(format!(
                "{}: line {} has {} fields, the header {}",
                path.display(),
                k + 2,
                v.len(),
                header.len()
            ));
        }
        for (c, &i) in cols.iter_mut().zip(&idx) {
            c.push(v[i].trim().parse().unwrap_or(f64::NAN));
        }
    }
    Ok(cols)
}

/// Stage of the protocol, as written in the `stage` column.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// Radius expansion and relaxation.
    Prepare = 0,
    /// Isotropic consolidation.
    Consolidate = 1,
    /// Strain-controlled shear.
    Shear = 2,
    /// Hydrate placement: growth, relaxation, bonding.
    Hydrate = 3,
    /// Hydrate dissociation.
    Dissociate = 4,
}

impl Stage {
    /// The stage of a `stage` column value (`None` for a value no stage writes).
    pub fn of(column: f64) -> Option<Stage> {
        [
            Stage::Prepare,
            Stage::Consolidate,
            Stage::Shear,
            Stage::Hydrate,
            Stage::Dissociate,
        ]
        .into_iter()
        .find(|s| *s as u8 as f64 == column)
    }

    /// Whether a `stage` column value is this stage.
    pub fn is(self, column: f64) -> bool {
        Stage::of(column) == Some(self)
    }
}
