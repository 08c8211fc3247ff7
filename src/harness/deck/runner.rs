//! Run a reference code on a written deck, as a subprocess with a timeout; its
//! standard output and error go to `<code>.log` in the deck's folder, which is kept
//! whatever happens.
//!
//! The executables are `yade` and `liggghts` on PATH, or the paths in the environment
//! variables `HYDEM_YADE` and `HYDEM_LIGGGHTS`.

use super::Code;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Why a reference run failed. Every variant names the code, the cause and the log.
#[derive(Debug, thiserror::Error)]
pub enum RunnerError {
    /// The native solver was asked to run a deck.
    #[error("{code} runs its scenes itself, not through a deck")]
    NotAReference {
        /// The code.
        code: Code,
    },
    /// The executable is not there.
    #[error("{code}: executable `{exe}` not found ({msg}); install it with ci/install-references.sh or set {var}")]
    Missing {
        /// The code.
        code: Code,
        /// What was looked for.
        exe: String,
        /// The variable that overrides it.
        var: &'static str,
        /// The operating system's message.
        msg: String,
    },
    /// The code exited with an error.
    #[error("{code} failed ({status}); its log is {log}")]
    Failed {
        /// The code.
        code: Code,
        /// Exit status.
        status: String,
        /// Log file.
        log: PathBuf,
    },
    /// The code ran past the timeout and was killed.
    #[error("{code} timed out after {secs} s and was killed; its log is {log}")]
    Timeout {
        /// The code.
        code: Code,
        /// Timeout, s.
        secs: f64,
        /// Log file.
        log: PathBuf,
    },
    /// The code ran but its output cannot be read.
    #[error("{code} output unreadable: {msg}; its log is {log}")]
    Output {
        /// The code.
        code: Code,
        /// What is wrong.
        msg: String,
        /// Log file.
        log: PathBuf,
    },
    /// The log could not be created.
    #[error("{code}: cannot create the log {log}: {msg}")]
    Log {
        /// The code.
        code: Code,
        /// Log file.
        log: PathBuf,
        /// Cause.
        msg: String,
    },
}

/// A finished run.
#[derive(Clone, Debug)]
pub struct Finished {
    /// Wall time, s.
    pub wall_time_s: f64,
    /// The code's version line from its log, if found.
    pub version: Option<String>,
    /// Log file.
    pub log: PathBuf,
}

/// The executable of `code` and the variable that overrides it.
pub fn executable(code: Code) -> (String, &'static str) {
    let var = match code {
        Code::Rust => "HYDEM_BIN",
        Code::Yade => "HYDEM_YADE",
        Code::Liggghts => "HYDEM_LIGGGHTS",
    };
    let default = match code {
        Code::Rust => "hydem",
        _ => code.name(),
    };
    (std::env::var(var).unwrap_or_else(|_| default.to_string()), var)
}

/// Run the deck `dir/<deck_file(code)>` with `threads` threads (YADE `-jN`; LIGGGHTS
/// runs serial) and a timeout in seconds.
pub fn run(code: Code, dir: &Path, threads: usize, timeout_s: f64) -> Result<Finished, RunnerError> {
    if code.reference().is_none() {
        return Err(RunnerError::NotAReference { code });
    }
    let (exe, var) = executable(code);
    let log = dir.join(format!("{}.log", code.name()));
    let log_err = |e: std::io::Error| RunnerError::Log {
        code,
        log: log.clone(),
        msg: e.to_string(),
    };
    let out = std::fs::File::create(&log).map_err(log_err)?;
    let err = out.try_clone().map_err(log_err)?;
    let mut cmd = Command::new(&exe);
    match code {
        Code::Rust => return Err(RunnerError::NotAReference { code }),
        Code::Yade => cmd
            .args(["-n", "-x"])
            .arg(format!("-j{}", threads.max(1)))
            .arg(crate::harness::deck::deck_file(code)),
        Code::Liggghts => cmd.args(["-in", crate::harness::deck::deck_file(code)]),
    };
    cmd.current_dir(dir).stdin(Stdio::null()).stdout(out).stderr(err);
    let t0 = Instant::now();
    let mut child = cmd.spawn().map_err(|e| RunnerError::Missing {
        code,
        exe: exe.clone(),
        var,
        msg: e.to_string(),
    })?;
    let status = loop {
        if let Some(s) = child.try_wait().map_err(log_err)? {
            break s;
        }
        if t0.elapsed().as_secs_f64() > timeout_s {
            let _ = child.kill();
            let _ = child.wait();
            return Err(RunnerError::Timeout {
                code,
                secs: timeout_s,
                log,
            });
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let wall_time_s = t0.elapsed().as_secs_f64();
    if !status.success() {
        return Err(RunnerError::Failed {
            code,
            status: status.to_string(),
            log,
        });
    }
    let version = version_line(code, &log);
    Ok(Finished {
        wall_time_s,
        version,
        log,
    })
}

fn version_line(code: Code, log: &Path) -> Option<String> {
    let text = std::fs::read_to_string(log).ok()?;
    let key = match code {
        Code::Rust => return None,
        Code::Yade => "Yade ",
        Code::Liggghts => "LIGGGHTS (",
    };
    text.lines().find(|l| l.contains(key)).map(|l| l.trim().to_string())
}
