//! Checkpoints: the whole state of a run in one file, written atomically.
//!
//! `checkpoint.bin` in the run directory holds the scene (its canonical TOML and the
//! directory its packing path is relative to), the engine's state
//! ([`crate::solver::engine::Engine::save_state`]), the run loop's own state (stage, servo,
//! strain reference, loop counters) and the byte lengths of the output files at that
//! moment. It is written to `checkpoint.bin.tmp`, synced, then renamed over the last
//! one, so a run killed at any moment leaves the previous checkpoint whole.
//! `hydem resume DIR` cuts the outputs back to those lengths and continues: the result
//! is bitwise identical to an uninterrupted run (`tests/suite/robustness/checkpoint.rs`).
//!
//! A run stopped by a guard writes `checkpoint-final.bin` (the same layout, with the
//! reason): the state at the failing step, for inspection; it is not resumed.
//!
//! Trust: the file is `HYDEMCK2`, the body's length (u64, little-endian), the body's
//! SHA-256, then the body, so a damaged or cut file is refused before anything is
//! read from it. A checkpoint is bound to its run: it carries the run id of the
//! directory's `run.json` ([`crate::study::run::outdir`]) and the SHA-256 of every output
//! file's first bytes up to its length at that moment; [`verify`] refuses a checkpoint
//! of another run (copied in from another directory or another scene) or one whose
//! outputs changed since, and it does so before anything in the directory is touched.

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The checkpoint a run resumes from (named with the other files of a run directory).
pub use super::outdir::CHECKPOINT as FILE;
/// The state a guard stopped a run in.
pub const FINAL: &str = "checkpoint-final.bin";
const MAGIC: &[u8; 8] = b"HYDEMCK2";
/// The layout before checksums (refused with a clear message).
const MAGIC_V1: &[u8; 8] = b"HYDEMCK1";

/// An output file as a checkpoint saw it.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct FileMark {
    /// Name in the run directory.
    pub name: String,
    /// Length at the checkpoint, bytes.
    pub bytes: u64,
    /// SHA-256 of those bytes (hex).
    pub sha256: String,
}

impl FileMark {
    /// Mark `dir/name` at its first `bytes` bytes.
    pub fn of(dir: &Path, name: &str, bytes: u64) -> std::io::Result<FileMark> {
        Ok(FileMark {
            name: name.to_string(),
            bytes,
            sha256: prefix_hash(&dir.join(name), bytes)?,
        })
    }
}

/// SHA-256 (hex) of the first `bytes` bytes of `path`; an error if it is shorter.
fn prefix_hash(path: &Path, bytes: u64) -> std::io::Result<String> {
    use sha2::{Digest, Sha256};
    use std::io::Read;
    let f = std::fs::File::open(path)?;
    let mut h = Sha256::new();
    let mut take = f.take(bytes);
    let mut buf = vec![0u8; 1 << 16];
    let mut n = 0u64;
    loop {
        let k = take.read(&mut buf)?;
        if k == 0 {
            break;
        }
        h.update(&buf[..k]);
        n += k as u64;
    }
    if n < bytes {
        return Err(std::io::Error::new(
            std::io::ErrorKind::UnexpectedEof,
            format!("{} has {n} bytes, fewer than {bytes}", path.display()),
        ));
    }
    Ok(hex(&h.finalize()))
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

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
    /// The run id of the directory's `run.json`.
    pub run_id: String,
    /// The run directory when written (absolute), for messages.
    pub dir: PathBuf,
    /// Steps between checkpoints.
    pub every: u64,
    /// ParaView snapshot setting of the run and the snapshots written so far.
    pub vtk_every: Option<u64>,
    /// (simulated time, step label) of each snapshot written.
    pub vtk_entries: Vec<(f64, String)>,
    /// Output files at the checkpoint.
    pub files: Vec<FileMark>,
    /// The run loop's state.
    pub run: crate::study::run::RunState,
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
    use sha2::{Digest, Sha256};
    let body = bincode::serialize(cp).map_err(|e| std::io::Error::other(e.to_string()))?;
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(MAGIC)?;
        f.write_all(&(body.len() as u64).to_le_bytes())?;
        f.write_all(&Sha256::digest(&body))?;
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
    use sha2::{Digest, Sha256};
    if bytes.len() >= 8 && &bytes[..8] == MAGIC_V1 {
        return Err(err(
            "written by an earlier hydem without a checksum: it cannot be verified, so it is not resumed".into(),
        ));
    }
    const HEAD: usize = 8 + 8 + 32;
    if bytes.len() < HEAD || &bytes[..8] != MAGIC {
        return Err(err("not a hydem checkpoint (wrong magic bytes)".into()));
    }
    let len = u64::from_le_bytes(bytes[8..16].try_into().expect("8 bytes"));
    let body = &bytes[HEAD..];
    if body.len() as u64 != len {
        return Err(err(format!(
            "damaged: {} bytes of body, the header says {len} (a cut or extended file); nothing was changed",
            body.len()
        )));
    }
    if Sha256::digest(body).as_slice() != &bytes[16..HEAD] {
        return Err(err(
            "damaged: its SHA-256 checksum does not match its contents; nothing was changed".into(),
        ));
    }
    let cp: Checkpoint = bincode::deserialize(body).map_err(|e| err(format!("unreadable: {e}")))?;
    if cp.version != env!("CARGO_PKG_VERSION") {
        return Err(err(format!(
            "written by hydem {}, this is {}: resume with that version",
            cp.version,
            env!("CARGO_PKG_VERSION")
        )));
    }
    Ok(cp)
}

/// Whether `cp` (read from `dir/name`) belongs to the run in `dir` and its outputs are
/// as it saw them: the run id and scene hash of `dir/run.json`, no `summary.json` (a
/// finished run), every output file at least as long as marked with the same first
/// bytes. Reads only.
pub fn verify(cp: &Checkpoint, dir: &Path, name: &str) -> Result<(), CheckpointError> {
    let err = |msg: String| CheckpointError {
        path: dir.join(name).display().to_string(),
        msg,
    };
    let record = crate::study::run::outdir::read_record(dir).map_err(|e| {
        err(format!(
            "the directory has no readable run record ({e}), so the checkpoint cannot be tied to its run"
        ))
    })?;
    if record.run_id != cp.run_id || record.scene_hash != cp.scene_hash {
        return Err(err(format!(
            "belongs to another run (run {} written in {}), not to the run of this directory (run {}, scene {}); \
             nothing was changed",
            cp.run_id,
            cp.dir.display(),
            record.run_id,
            record.scene
        )));
    }
    if dir.join("summary.json").exists() {
        return Err(err(
            "the run in this directory has finished (summary.json): nothing to resume".into(),
        ));
    }
    for f in &cp.files {
        let path = dir.join(&f.name);
        match prefix_hash(&path, f.bytes) {
            Ok(h) if h == f.sha256 => {}
            Ok(_) => {
                return Err(err(format!(
                    "{} changed since the checkpoint (its first {} bytes differ); nothing was changed",
                    path.display(),
                    f.bytes
                )))
            }
            Err(e) => {
                return Err(err(format!(
                    "{} is not as the checkpoint saw it ({e}); nothing was changed",
                    path.display()
                )))
            }
        }
    }
    Ok(())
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
