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
    if crate::study::protocol::hydrate::has_hydrate(&loaded.scene) {
        let start = hydrated_start(loaded, out, prepared_dir, threads)?;
        let deck = super::triaxial_hydrated(code, &loaded.scene, &start)?;
        deck.write(out)?;
        // The start point beside the deck: the record of what it sheared.
        start.write(out).map_err(|e| DeckError::Io {
            path: out.join(crate::record::hydrated::FILE).display().to_string(),
            msg: e.to_string(),
        })?;
        let prepared = super::hydrated_prepared(&loaded.scene, &start);
        let rows = super::start_rows(&start);
        return Ok((deck, prepared, rows));
    }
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
            let opts = RunOptions::harness(dir.clone(), threads, None);
            crate::study::run::prepare_triaxial(loaded, &opts)?;
            read_prepared(&dir)?
        }
    };
    let deck = super::triaxial(code, &loaded.scene, &prepared, &rows)?;
    deck.write(out)?;
    Ok((deck, prepared, rows))
}

/// The hydrated start point of a scene with hydrate: `hydrated.json` of `prepared_dir`
/// if given, else of a Rust run to the end of its hydrate stage now, into
/// `out/prepare`.
fn hydrated_start(
    loaded: &LoadedScene,
    out: &Path,
    prepared_dir: Option<&Path>,
    threads: usize,
) -> Result<crate::record::hydrated::HydratedStart, ReferenceError> {
    use crate::record::hydrated::HydratedStart;
    match prepared_dir {
        Some(dir) => HydratedStart::read(dir).map_err(|msg| ReferenceError::Prepared {
            dir: dir.display().to_string(),
            msg: format!(
                "{msg} (a scene with hydrate starts from a hydrated start point: `hydem run SCENE --stop-after \
                 hydrate -o DIR`, then --prepared DIR)"
            ),
        }),
        None => {
            let opts = RunOptions {
                out_dir: out.join("prepare"),
                threads,
                quiet: true,
                replace: true,
                ..RunOptions::default()
            };
            Ok(crate::study::run::hydrate_triaxial(loaded, &opts)?)
        }
    }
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
    let start_record = crate::record::hydrated::HydratedStart::read(out)
        .ok()
        .map(|h| h.hydrate);
    let finished = runner::run(code, out, threads, timeout_s)?;
    // Hydrate counts as void (the mineral void ratio, as the Rust run's).
    let hydrate = loaded.scene.hydrate.as_ref().and_then(|h| h.material.clone());
    let is_hydrate = |r: &PackingRow| hydrate.is_some() && r.material == hydrate;
    let volume = |r: &PackingRow| 4.0 / 3.0 * PI * r.r.powi(3);
    let solid: f64 = rows.iter().filter(|r| !is_hydrate(r)).map(volume).sum();
    let hydrate_volume: f64 = rows.iter().filter(|r| is_hydrate(r)).map(volume).sum();
    let t = loaded.scene.triaxial.as_ref().expect("checked by the deck writer");
    let radii: Vec<f64> = rows.iter().filter(|r| !is_hydrate(r)).map(|r| r.r).collect();
    let (rate, _) = crate::study::protocol::shear_rate(&loaded.scene, t, &radii);
    convert::triaxial(
        out,
        code.name(),
        finished.version.clone(),
        &prepared,
        convert::Solids {
            mineral: solid,
            hydrate: hydrate_volume,
            record: start_record,
        },
        convert::Protocol {
            strain_rate: rate,
            dissociation: loaded.scene.dissociation.as_ref(),
        },
        finished.wall_time_s,
    )
    .map_err(|source| ReferenceError::Convert {
        code,
        source,
        log: finished.log,
    })
}
