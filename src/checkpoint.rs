//! Checkpoints: the whole state of a run in one file, written atomically.
//!
//! `checkpoint.bin` in the run directory holds the scene (its canonical TOML and the
//! directory its packing path is relative to), the engine's state
//! ([`crate::engine::Engine::save_state`]), the run loop's own state (stage, servo,
//! strain reference, loop counters) and the byte lengths of the output files at that
//! moment. It is written to `checkpoint.bin.tmp`, synced, then renamed over the last
//! one, so a run killed at any moment leaves the previous checkpoint whole.
//! `hydem resume DIR` cuts the outputs back to those lengths and continues: the result
//! is bitwise identical to an uninterrupted run (`tests/checkpoint.rs`).
//!
//! A run stopped by a guard writes `checkpoint-final.bin` (the same layout, with the
//! reason): the state at the failing step, for inspection; it is not resumed.

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The checkpoint a run resumes from.
pub const FILE: &str = "checkpoint.bin";
/// The state a guard stopped a run in.
pub const FINAL: &str = "checkpoint-final.bin";
const MAGIC: &[u8; 8] = b"HYDEMCK1";

/// What a checkpoint holds.
#[derive(Clone, Serialize, Deserialize)]
pub struct Checkpoint {
    /// hydem version that wrote it (a state is resumed only by the same version).
    pub version: String,
    /// The scene, canonical TOML.
    pub scene_text: String,
    /// Directory a packing path in the scene is relative to.
    pub base_dir: PathBuf,
    /// Scene hash (TOML and packing bytes) when the run started.
    pub scene_hash: String,
    /// Steps between checkpoints.
    pub every: u64,
    /// ParaView snapshot setting of the run and the snapshots written so far.
    pub vtk_every: Option<u64>,
    /// (simulated time, step label) of each snapshot written.
    pub vtk_entries: Vec<(f64, String)>,
    /// Output files (name in the run directory, byte length at the checkpoint).
    pub files: Vec<(String, u64)>,
    /// The run loop's state.
    pub run: crate::run::RunState,
    /// The engine's state.
    pub engine: Vec<u8>,
    /// Set in a final checkpoint: why the run stopped.
    pub stopped: Option<String>,
}

/// A checkpoint that cannot be used, with the reason.
#[derive(Debug, thiserror::Error)]
#[error("checkpoint {path}: {msg}")]
pub struct CheckpointError {
    /// File.
    pub path: String,
    /// Why.
    pub msg: String,
}

/// Write `cp` to `dir/name` atomically (temporary file, sync, rename).
pub fn write(dir: &Path, name: &str, cp: &Checkpoint) -> std::io::Result<()> {
    use std::io::Write;
    let path = dir.join(name);
    let tmp = dir.join(format!("{name}.tmp"));
    let body = bincode::serialize(cp).map_err(|e| std::io::Error::other(e.to_string()))?;
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(MAGIC)?;
        f.write_all(&body)?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, &path)
}

/// Read the checkpoint `dir/name`.
pub fn read(dir: &Path, name: &str) -> Result<Checkpoint, CheckpointError> {
    let path = dir.join(name);
    let err = |msg: String| CheckpointError {
        path: path.display().to_string(),
        msg,
    };
    let bytes = std::fs::read(&path).map_err(|e| {
        err(if e.kind() == std::io::ErrorKind::NotFound {
            "not found (a run writes one only with --checkpoint-every N, and removes it when it finishes)".into()
        } else {
            e.to_string()
        })
    })?;
    if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
        return Err(err("not a hydem checkpoint (wrong magic bytes)".into()));
    }
    let cp: Checkpoint = bincode::deserialize(&bytes[MAGIC.len()..]).map_err(|e| err(format!("unreadable: {e}")))?;
    if cp.version != env!("CARGO_PKG_VERSION") {
        return Err(err(format!(
            "written by hydem {}, this is {}: resume with that version",
            cp.version,
            env!("CARGO_PKG_VERSION")
        )));
    }
    Ok(cp)
}

/// When to write checkpoints during a run.
#[derive(Clone, Debug)]
pub struct Schedule {
    /// Steps between two checkpoints (`None`: none).
    pub every: Option<u64>,
    /// Step of the last checkpoint written (or resumed from).
    pub last: u64,
}

impl Schedule {
    /// Whether a checkpoint is due at `step`.
    pub fn due(&self, step: u64) -> bool {
        self.every.is_some_and(|n| step >= self.last.saturating_add(n))
    }
}
