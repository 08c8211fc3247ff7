//! `hydem deck` and `hydem reference run` for triaxial scenes: the Rust preparation (or
//! a finished one), the deck written from it, and optionally the reference code run on
//! it with its output converted to a Rust run's `series.csv` and `summary.json`.

use super::convert::{self, ConvertError, ReferenceSummary};
use super::runner::{self, RunnerError};
use super::{Code, Deck, DeckError};
use crate::compile::packing::PackingRow;
use crate::compile::scene::{LoadedScene, SceneError};
use crate::study::run::{Prepared, RunError, RunOptions};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

/// Anything that stops a reference run, with the code and the file concerned.
#[derive(Debug, thiserror::Error)]
pub enum ReferenceError {
    /// The deck could not be written.
    #[error(transparent)]
    Deck(#[from] DeckError),
    /// The Rust preparation failed.
    #[error(transparent)]
    Run(#[from] RunError),
    /// The reference code failed.
    #[error(transparent)]
    Runner(#[from] RunnerError),
    /// Its output could not be converted.
    #[error("{code}: {source}; its log is {log}")]
    Convert {
        /// The code.
        code: Code,
        /// What failed.
        source: ConvertError,
        /// Log file.
        log: PathBuf,
    },
    /// A finished preparation could not be read.
    #[error("prepared specimen in {dir}: {msg}")]
    Prepared {
        /// Run directory.
        dir: String,
        /// Cause.
        msg: String,
    },
    /// The packing file is wrong.
    #[error(transparent)]
    Scene(#[from] SceneError),
}

/// Read `prepared.json` and `prepared.csv` of a finished Rust run (or preparation).
pub fn read_prepared(dir: &Path) -> Result<(Prepared, Vec<PackingRow>), ReferenceError> {
    Ok(crate::study::run::read_prepared(dir)?)
}

/// Write the triaxial deck of `code` for `loaded` into `out`: from the preparation in
/// `prepared_dir` if given (its scene hash must match), else from a Rust preparation
/// run now into `out/prepare`.
pub fn write_deck(
    code: Code,
    loaded: &LoadedScene,
    out: &Path,
    prepared_dir: Option<&Path>,
    threads: usize,
) -> Result<(Deck, Prepared, Vec<PackingRow>), ReferenceError> {
    // Refuse what the code cannot express before spending time on a preparation.
    super::check_common(code, &loaded.scene)?;
    let (prepared, rows) = match prepared_dir {
        Some(dir) => {
            let (p, rows) = read_prepared(dir)?;
            let hash = crate::study::run::scene_hash(loaded);
            if p.scene_hash != hash {
                return Err(ReferenceError::Prepared {
                    dir: dir.display().to_string(),
                    msg: format!("prepared from another scene (hash {} here {hash})", p.scene_hash),
                });
            }
            (p, rows)
        }
        None => {
            let dir = out.join("prepare");
            let opts = RunOptions {
                out_dir: dir.clone(),
                threads,
                quiet: true,
                vtk_every: None,
                prepared: None,
                checkpoint_every: None,
                replace: true,
                force: false,
            };
            crate::study::run::prepare_triaxial(loaded, &opts)?;
            read_prepared(&dir)?
        }
    };
    let deck = super::triaxial(code, &loaded.scene, &prepared, &rows)?;
    deck.write(out)?;
    Ok((deck, prepared, rows))
}

/// Write the deck, run the code (timeout in seconds) and convert its output.
pub fn run(
    code: Code,
    loaded: &LoadedScene,
    out: &Path,
    prepared_dir: Option<&Path>,
    threads: usize,
    timeout_s: f64,
) -> Result<ReferenceSummary, ReferenceError> {
    let (_, prepared, rows) = write_deck(code, loaded, out, prepared_dir, threads)?;
    let finished = runner::run(code, out, threads, timeout_s)?;
    let solid: f64 = rows.iter().map(|r| 4.0 / 3.0 * PI * r.r.powi(3)).sum();
    let t = loaded.scene.triaxial.as_ref().expect("checked by the deck writer");
    let radii: Vec<f64> = rows.iter().map(|r| r.r).collect();
    let (rate, _) = crate::study::protocol::shear_rate(&loaded.scene, t, &radii);
    convert::triaxial(
        out,
        code.name(),
        finished.version.clone(),
        &prepared,
        solid,
        rate,
        finished.wall_time_s,
    )
    .map_err(|source| ReferenceError::Convert {
        code,
        source,
        log: finished.log,
    })
}
