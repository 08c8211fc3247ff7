//! Output directories: one writer at a time, no mixing of two runs' results, inputs
//! never overwritten.
//!
//! - **Lock.** A run (or a resume) holds an exclusive advisory lock (`flock`) on
//!   `DIR/.hydem.lock` for as long as it writes into `DIR`; the file names the holder
//!   (process id, host, command, start time). A second run or resume into the same
//!   directory fails at once with that name. The operating system releases the lock
//!   when the process ends, however it ends (a `kill -9` included), so no stale lock
//!   needs removing by hand; the file itself stays.
//! - **Results.** A directory that holds another run's results (any of [`OUTPUTS`]) is
//!   refused unless the caller asks to replace them (`--force`); the earlier outputs are
//!   then removed, every other file is left alone.
//! - **Inputs.** An output that is the same file as one of the run's inputs (the scene
//!   file, its packing file, a prepared specimen) is refused, `--force` or not.
//! - **Record.** `run.json` identifies the run in the directory: a run id drawn when it
//!   starts, the scene hash and the command. Checkpoints carry the run id, so a
//!   checkpoint copied in from another run is refused by `hydem resume`.

use serde::{Deserialize, Serialize};
use std::fs::File;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// The checkpoint a run resumes from ([`super::checkpoint`]).
pub const CHECKPOINT: &str = "checkpoint.bin";

/// The lock file in a run directory.
pub const LOCK: &str = ".hydem.lock";
/// The run's identity in its directory.
pub const RECORD: &str = "run.json";

/// Every file or folder a run writes into its directory (besides [`LOCK`]).
pub const OUTPUTS: &[&str] = &[
    "series.csv",
    "summary.json",
    "prepared.csv",
    "prepared.json",
    "breaks.csv",
    "clusters.csv",
    crate::record::hydrated::FILE,
    "checkpoint.bin",
    "checkpoint.bin.tmp",
    "checkpoint-final.bin",
    "checkpoint-final.bin.tmp",
    "vtk",
    RECORD,
];

/// Why an output directory cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum OutDirError {
    /// Another process writes into it.
    #[error("output directory {dir} is in use by {holder}: wait for it to finish, or choose another directory")]
    InUse {
        /// Directory.
        dir: String,
        /// Who holds it (from the lock file).
        holder: String,
    },
    /// It holds another run's results.
    #[error("output directory {dir} holds {what}; choose another directory, or pass --force to replace them")]
    HasResults {
        /// Directory.
        dir: String,
        /// What was found.
        what: String,
    },
    /// An output would overwrite an input.
    #[error(
        "output {output} is the input {input}: a run never writes over its inputs; choose another output directory"
    )]
    Input {
        /// The output file.
        output: String,
        /// The input it would overwrite (and what it is).
        input: String,
    },
    /// The output directory named is a file.
    #[error("output directory {dir} is a file, not a directory: -o names a directory for this command")]
    NotADir {
        /// The path.
        dir: String,
    },
    /// An output file would replace a finished result.
    #[error("output file {file} exists; choose another name, or pass --force to replace it")]
    FileExists {
        /// The file.
        file: String,
    },
    /// It holds the results of another command.
    #[error("output directory {dir} holds the results of `{command}` ({files}); choose another directory")]
    Foreign {
        /// Directory.
        dir: String,
        /// The command whose results they are.
        command: String,
        /// The files that show it.
        files: String,
    },
    /// A file-system error.
    #[error("output directory {dir}: {err}")]
    Io {
        /// Directory or file.
        dir: String,
        /// OS error.
        err: std::io::Error,
    },
}

fn io(dir: &Path) -> impl FnOnce(std::io::Error) -> OutDirError + '_ {
    move |err| OutDirError::Io {
        dir: dir.display().to_string(),
        err,
    }
}

/// The lock on a run directory, held until dropped.
#[derive(Debug)]
pub struct DirLock {
    file: File,
    path: PathBuf,
    /// The lock file did not exist before.
    pub created_file: bool,
}

impl DirLock {
    /// Create `dir` if needed and take its lock, or fail at once naming the holder;
    /// then write `what` (this process, e.g. its command line) into the lock file for a
    /// later contender.
    pub fn acquire(dir: &Path, what: &str) -> Result<DirLock, OutDirError> {
        let mut lock = DirLock::acquire_silently(dir)?;
        lock.announce(what)?;
        Ok(lock)
    }

    /// Take the lock without writing this process's name (so a refused resume leaves
    /// the directory as it was); [`DirLock::announce`] writes it.
    pub fn acquire_silently(dir: &Path) -> Result<DirLock, OutDirError> {
        if dir.exists() && !dir.is_dir() {
            return Err(OutDirError::NotADir {
                dir: dir.display().to_string(),
            });
        }
        std::fs::create_dir_all(dir).map_err(io(dir))?;
        let path = dir.join(LOCK);
        let created_file = !path.exists();
        let file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(io(&path))?;
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                let mut holder = String::new();
                let _ = (&file).read_to_string(&mut holder);
                let holder = holder.trim();
                return Err(OutDirError::InUse {
                    dir: dir.display().to_string(),
                    holder: if holder.is_empty() {
                        "another process (it has not written its name yet)".into()
                    } else {
                        holder.to_string()
                    },
                });
            }
            Err(std::fs::TryLockError::Error(err)) => return Err(io(&path)(err)),
        }
        Ok(DirLock {
            file,
            path,
            created_file,
        })
    }

    /// Write this process's name into the lock file.
    pub fn announce(&mut self, what: &str) -> Result<(), OutDirError> {
        let path = self.path.clone();
        let file = &mut self.file;
        let holder = format!(
            "process {} on {} ({what}), since {}",
            std::process::id(),
            hostname(),
            crate::record::clock::now_utc()
        );
        file.set_len(0).map_err(io(&path))?;
        file.write_all(holder.as_bytes()).map_err(io(&path))?;
        file.flush().map_err(io(&path))?;
        Ok(())
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for DirLock {
    fn drop(&mut self) {
        let _ = self.file.unlock();
    }
}

fn hostname() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| std::fs::read_to_string("/etc/hostname"))
        .map(|s| s.trim().to_string())
        .ok()
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "this host".into())
}

/// What of a run's results `dir` holds: `None` when nothing.
pub fn existing_results(dir: &Path) -> Option<String> {
    let found: Vec<&str> = OUTPUTS.iter().copied().filter(|n| dir.join(n).exists()).collect();
    if found.is_empty() {
        return None;
    }
    let record = read_record(dir).ok();
    let scene = record
        .as_ref()
        .map(|r| format!(" of scene {}", r.scene))
        .or_else(|| {
            let s = crate::record::summary::RunSummary::read(dir).ok()?;
            Some(format!(" of scene {}", s.scene?))
        })
        .unwrap_or_default();
    let summary_ok = crate::record::summary::RunSummary::read(dir).is_ok();
    let state = if dir.join("summary.json").exists() && !summary_ok {
        "an unreadable summary.json (empty or cut short: a write that did not finish; `hydem resume` continues \
         from a checkpoint if there is one)"
    } else if dir.join("summary.json").exists() {
        "the results of a finished run"
    } else if dir.join(crate::record::hydrated::FILE).exists() {
        "a hydrated start point (--stop-after hydrate)"
    } else if dir.join(CHECKPOINT).exists() {
        "an unfinished run with a checkpoint (continue it with `hydem resume`)"
    } else {
        "the outputs of an unfinished run"
    };
    Some(format!("{state}{scene} ({})", found.join(", ")))
}

/// Refuse `dir` if it holds a run's results, unless `replace`; with `replace`, remove
/// those outputs (and nothing else). Call with the lock held.
pub fn claim(dir: &Path, replace: bool) -> Result<(), OutDirError> {
    let Some(what) = existing_results(dir) else {
        return Ok(());
    };
    if !replace {
        return Err(OutDirError::HasResults {
            dir: dir.display().to_string(),
            what,
        });
    }
    clear_outputs(dir)
}

/// What a reference run or a deck writes into its directory besides [`OUTPUTS`]: the
/// deck's files, the reference code's raw series, the Rust preparation it started from.
pub const DECK_OUTPUTS: &[&str] = &[
    "deck.py",
    "in.deck",
    "context.json",
    "packing.txt",
    "particles.txt",
    "bonds.txt",
    "hydrate.txt",
    "reference-series.csv",
    "prepare",
];

/// Remove from `dir` what a run (hydem's, or a reference code's through its deck)
/// wrote there, and nothing else: a file the tool does not write stays. The
/// preparation folder of a reference run is cleared the same way and removed only
/// when nothing else is left in it.
pub fn clear_outputs(dir: &Path) -> Result<(), OutDirError> {
    for name in OUTPUTS.iter().chain(DECK_OUTPUTS) {
        let p = dir.join(name);
        let r = if *name == "prepare" && p.is_dir() {
            clear_outputs(&p)?;
            let _ = std::fs::remove_file(p.join(LOCK));
            match std::fs::remove_dir(&p) {
                // Something not ours is in it: kept, with the folder.
                Err(e) if e.kind() == std::io::ErrorKind::DirectoryNotEmpty => Ok(()),
                r => r,
            }
        } else if p.is_dir() {
            std::fs::remove_dir_all(&p)
        } else if p.exists() {
            std::fs::remove_file(&p)
        } else {
            Ok(())
        };
        r.map_err(io(&p))?;
    }
    Ok(())
}

/// A command that writes results into a directory of its own (`-o DIR`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Writer {
    /// `hydem deck`.
    Deck,
    /// `hydem reference run`.
    Reference,
    /// `hydem compare`.
    Compare,
    /// `hydem sweep`.
    Sweep,
    /// `hydem paper` (and `paper collect`).
    Paper,
    /// `hydem calibrate`.
    Calibrate,
    /// `hydem stability`.
    Stability,
    /// `hydem verify`.
    Verify,
    /// `hydem csl`.
    Csl,
}

impl Writer {
    const ALL: [Writer; 9] = [
        Writer::Deck,
        Writer::Reference,
        Writer::Compare,
        Writer::Sweep,
        Writer::Paper,
        Writer::Calibrate,
        Writer::Stability,
        Writer::Verify,
        Writer::Csl,
    ];

    /// The command.
    pub fn command(self) -> &'static str {
        match self {
            Writer::Deck => "hydem deck",
            Writer::Reference => "hydem reference run",
            Writer::Compare => "hydem compare",
            Writer::Sweep => "hydem sweep",
            Writer::Paper => "hydem paper",
            Writer::Calibrate => "hydem calibrate",
            Writer::Stability => "hydem stability",
            Writer::Verify => "hydem verify",
            Writer::Csl => "hydem csl",
        }
    }

    /// The files that tell its results from another command's.
    fn markers(self) -> &'static [&'static str] {
        match self {
            Writer::Deck | Writer::Reference => &["deck.py", "in.deck", "context.json"],
            Writer::Compare => &["report.md", "report.json"],
            Writer::Sweep => &["sweep.md", "sweep.json"],
            Writer::Paper => &["manifest.json", "paper-report.md"],
            Writer::Calibrate => &["calibrate.json", "calibrate.md"],
            Writer::Stability => &["stability.md", "stability.json"],
            Writer::Verify => &["verify.json"],
            Writer::Csl => &["csl.json", "csl.md"],
        }
    }

    /// A matrix: a second invocation into the same directory continues the same study
    /// (its finished runs kept and reused, its report rebuilt from them), so it
    /// replaces nothing.
    fn continues(self) -> bool {
        matches!(
            self,
            Writer::Compare | Writer::Sweep | Writer::Paper | Writer::Calibrate
        )
    }

    /// It writes a run's files (`series.csv`, `summary.json`, ...) into the directory.
    fn writes_a_run(self) -> bool {
        matches!(self, Writer::Deck | Writer::Reference)
    }
}

/// Take `dir` for `writer`: refuse a path that is a file, a directory another process
/// writes into, one that holds another command's results, and (unless `force`) one
/// that holds this command's finished results when a second invocation would replace
/// them, or a run's results; with `force` the run's outputs are removed (nothing else).
/// `inputs` (path, description) are never outputs: a directory among them, or holding
/// one of them where this command writes, is refused, `force` or not. The lock is held
/// until the returned guard is dropped.
pub fn claim_for(
    dir: &Path,
    writer: Writer,
    force: bool,
    inputs: &[(PathBuf, String)],
) -> Result<DirLock, OutDirError> {
    for (input, what) in inputs {
        let same = std::fs::canonicalize(input)
            .ok()
            .zip(std::fs::canonicalize(dir).ok())
            .is_some_and(|(i, d)| i == d);
        if same && writer.writes_a_run() {
            return Err(OutDirError::Input {
                output: dir.display().to_string(),
                input: format!("{} ({what})", input.display()),
            });
        }
    }
    let lock = DirLock::acquire(dir, &std::env::args().collect::<Vec<_>>().join(" "))?;
    if writer.writes_a_run() {
        check_inputs(dir, inputs)?;
    }
    let present = |w: Writer| -> Vec<&str> { w.markers().iter().copied().filter(|m| dir.join(m).exists()).collect() };
    for other in Writer::ALL {
        let found = present(other);
        if found.is_empty() {
            continue;
        }
        let same = other == writer || (other.writes_a_run() && writer.writes_a_run());
        if !same {
            return Err(OutDirError::Foreign {
                dir: dir.display().to_string(),
                command: other.command().into(),
                files: found.join(", "),
            });
        }
        if !writer.continues() && !force {
            return Err(OutDirError::HasResults {
                dir: dir.display().to_string(),
                what: format!("the results of an earlier `{}` ({})", other.command(), found.join(", ")),
            });
        }
    }
    if writer.writes_a_run() {
        claim(dir, force)?;
        if force {
            clear_outputs(dir)?;
        }
    } else if let Some(what) = existing_results(dir) {
        return Err(OutDirError::Foreign {
            dir: dir.display().to_string(),
            command: "hydem run".into(),
            files: what,
        });
    }
    Ok(lock)
}

/// Take the output file `file` (a table, a plot): refuse a directory, a file that is
/// one of `inputs` (`force` or not), and an existing file unless `force`.
pub fn claim_file(file: &Path, force: bool, inputs: &[(PathBuf, String)]) -> Result<(), OutDirError> {
    if file.is_dir() {
        return Err(OutDirError::Io {
            dir: file.display().to_string(),
            err: std::io::Error::other("is a directory; -o names the output file here"),
        });
    }
    let canon = std::fs::canonicalize(file).ok();
    for (input, what) in inputs {
        if canon.is_some() && std::fs::canonicalize(input).ok() == canon {
            return Err(OutDirError::Input {
                output: file.display().to_string(),
                input: format!("{} ({what})", input.display()),
            });
        }
    }
    if file.exists() && !force {
        return Err(OutDirError::FileExists {
            file: file.display().to_string(),
        });
    }
    Ok(())
}

/// Refuse when one of the outputs of `dir` is the same file as one of `inputs`
/// (path, description).
pub fn check_inputs(dir: &Path, inputs: &[(PathBuf, String)]) -> Result<(), OutDirError> {
    let canon = |p: &Path| std::fs::canonicalize(p).ok();
    let Some(dir_c) = canon(dir).or_else(|| std::path::absolute(dir).ok()) else {
        return Ok(());
    };
    for (input, what) in inputs {
        let Some(ic) = canon(input) else { continue };
        for name in OUTPUTS.iter().chain(std::iter::once(&LOCK)) {
            let out = dir_c.join(name);
            let hit = ic == out || ic.starts_with(&out);
            if hit {
                return Err(OutDirError::Input {
                    output: dir.join(name).display().to_string(),
                    input: format!("{} ({what})", input.display()),
                });
            }
        }
    }
    Ok(())
}

/// `run.json`: who wrote the directory's outputs.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RunRecord {
    /// Drawn when the run starts; checkpoints carry it.
    pub run_id: String,
    /// Scene name.
    pub scene: String,
    /// Scene hash (as in `summary.json`).
    pub scene_hash: String,
    /// hydem version.
    pub hydem: String,
    /// The command line.
    pub command: String,
    /// Start time (UTC).
    pub started: String,
    /// The estimate made before the run (steps, memory, wall time), if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimate: Option<crate::study::run::estimate::Estimate>,
}

impl RunRecord {
    /// A record for a run starting now.
    pub fn new(scene: &str, scene_hash: &str, estimate: Option<crate::study::run::estimate::Estimate>) -> RunRecord {
        use sha2::{Digest, Sha256};
        let started = crate::record::clock::now_utc();
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        let mut h = Sha256::new();
        h.update(format!("{nanos} {} {} {scene_hash}", std::process::id(), hostname()).as_bytes());
        let run_id: String = h.finalize().iter().take(8).map(|b| format!("{b:02x}")).collect();
        RunRecord {
            run_id,
            scene: scene.to_string(),
            scene_hash: scene_hash.to_string(),
            hydem: env!("CARGO_PKG_VERSION").to_string(),
            command: std::env::args().collect::<Vec<_>>().join(" "),
            started,
            estimate,
        }
    }

    /// Write `dir/run.json`.
    pub fn write(&self, dir: &Path) -> Result<(), OutDirError> {
        let path = dir.join(RECORD);
        let text = serde_json::to_string_pretty(self).expect("plain data serialises") + "\n";
        crate::atomic::write(&path, text).map_err(io(&path))
    }
}

/// Read `dir/run.json`.
pub fn read_record(dir: &Path) -> Result<RunRecord, String> {
    let path = dir.join(RECORD);
    let text = std::fs::read_to_string(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_fails_naming_the_first_holder_and_the_lock_is_released_on_drop() {
        let tmp = crate::testdir::tempdir().unwrap();
        let a = DirLock::acquire(tmp.path(), "first").unwrap();
        let e = DirLock::acquire(tmp.path(), "second").unwrap_err().to_string();
        assert!(e.contains("in use by process") && e.contains("first"), "{e}");
        drop(a);
        DirLock::acquire(tmp.path(), "third").unwrap();
    }

    #[test]
    fn results_are_refused_then_replaced_on_request_and_other_files_kept() {
        let tmp = crate::testdir::tempdir().unwrap();
        let d = tmp.path();
        claim(d, false).unwrap();
        std::fs::write(d.join("series.csv"), "a\n").unwrap();
        std::fs::write(d.join("summary.json"), "{\"scene\": \"x\"}").unwrap();
        std::fs::write(d.join("notes.txt"), "mine").unwrap();
        let e = claim(d, false).unwrap_err().to_string();
        assert!(e.contains("finished run of scene x") && e.contains("--force"), "{e}");
        claim(d, true).unwrap();
        assert!(!d.join("series.csv").exists() && !d.join("summary.json").exists());
        assert_eq!(std::fs::read_to_string(d.join("notes.txt")).unwrap(), "mine");
    }

    #[test]
    fn clearing_a_run_directory_removes_what_a_run_wrote_and_nothing_else() {
        let tmp = crate::testdir::tempdir().unwrap();
        let d = tmp.path();
        for f in [
            "series.csv",
            "summary.json",
            "deck.py",
            "reference-series.csv",
            "notes.txt",
        ] {
            std::fs::write(d.join(f), "x").unwrap();
        }
        std::fs::create_dir_all(d.join("prepare")).unwrap();
        std::fs::write(d.join("prepare/prepared.csv"), "x").unwrap();
        std::fs::write(d.join("prepare/mine.txt"), "x").unwrap();
        clear_outputs(d).unwrap();
        let mut left: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(left, ["notes.txt", "prepare"]);
        assert!(d.join("prepare/mine.txt").exists() && !d.join("prepare/prepared.csv").exists());
        // With nothing of the user's in it, the preparation folder goes too.
        std::fs::remove_file(d.join("prepare/mine.txt")).unwrap();
        clear_outputs(d).unwrap();
        assert!(!d.join("prepare").exists());
    }

    #[test]
    fn a_writer_refuses_another_commands_results_and_a_file_for_a_directory() {
        let tmp = crate::testdir::tempdir().unwrap();
        let d = tmp.path().join("out");
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("manifest.json"), "{}").unwrap();
        let e = claim_for(&d, Writer::Compare, true, &[]).unwrap_err().to_string();
        assert!(e.contains("hydem paper") && e.contains("manifest.json"), "{e}");
        // The same matrix command continues its own directory.
        drop(claim_for(&d, Writer::Paper, false, &[]).unwrap());
        // A one-shot writer needs --force over its own results.
        let s = tmp.path().join("stab");
        std::fs::create_dir_all(&s).unwrap();
        std::fs::write(s.join("stability.md"), "x").unwrap();
        let e = claim_for(&s, Writer::Stability, false, &[]).unwrap_err().to_string();
        assert!(e.contains("--force"), "{e}");
        drop(claim_for(&s, Writer::Stability, true, &[]).unwrap());
        let f = tmp.path().join("file");
        std::fs::write(&f, "x").unwrap();
        let e = claim_for(&f, Writer::Csl, true, &[]).unwrap_err().to_string();
        assert!(e.contains("is a file, not a directory"), "{e}");
    }

    #[test]
    fn an_input_among_the_outputs_is_refused() {
        let tmp = crate::testdir::tempdir().unwrap();
        let d = tmp.path();
        let packing = d.join("series.csv");
        std::fs::write(&packing, "x,y,z,r\n").unwrap();
        let e = check_inputs(d, &[(packing.clone(), "the packing file".into())])
            .unwrap_err()
            .to_string();
        assert!(e.contains("packing file") && e.contains("series.csv"), "{e}");
        check_inputs(&d.join("elsewhere"), &[(packing, "the packing file".into())]).unwrap();
    }
}
