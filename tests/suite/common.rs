//! Helpers shared by the integration tests (each test file includes this module).
//!
//! The suite has no dev-dependencies: a dev-dependency unifies its features into the
//! crates the binaries use, so `cargo test --release` would build a second copy of them
//! (and of hydem) beside the one `cargo run --release` builds. [`Cmd`] runs a program with
//! a timeout and [`tempdir`] makes a directory removed on drop, which is all the suite
//! needs of assert_cmd and tempfile.

#![allow(dead_code)]

use std::ffi::OsStr;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Output, Stdio};
use std::time::{Duration, Instant};

/// The crate root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `tests/scenes/<sub>`.
pub fn scenes(sub: &str) -> PathBuf {
    root().join("tests").join("scenes").join(sub)
}

/// The `hydem` binary cargo built for this test run.
pub fn hydem_bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_hydem"))
}

/// The `*.toml` files directly in `dir`, sorted by name.
pub fn toml_files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "toml"))
        .collect();
    v.sort();
    v
}

/// The commands of the README's two-command block, comments stripped.
pub fn readme_commands() -> Vec<String> {
    let text = std::fs::read_to_string(root().join("README.md")).expect("README.md");
    let section = text
        .split("## The two commands")
        .nth(1)
        .expect("README.md has a section `## The two commands`");
    let block = section
        .split("```sh")
        .nth(1)
        .and_then(|b| b.split("```").next())
        .expect("a ```sh block in that section");
    block
        .lines()
        .map(|l| l.split(" #").next().unwrap_or("").trim().to_string())
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .collect()
}

/// An empty scratch directory `target/readme-check/<name>` inside the checkout (so that
/// cargo, started there, finds the checkout's Cargo.toml above it).
pub fn readme_scratch(name: &str) -> PathBuf {
    let dir = root().join("target").join("readme-check").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("cannot create {}: {e}", dir.display()));
    dir
}

/// `sh -c COMMAND` in `dir`, as a user would type it there: without the variables cargo
/// sets for a test process (the package's, the binaries', `CARGO`), with this run's
/// target directory, so the command reuses the build under test.
pub fn readme_shell(command: &str, dir: &Path) -> std::process::Command {
    let mut c = std::process::Command::new("sh");
    c.arg("-c").arg(command).current_dir(dir);
    for (k, _) in std::env::vars_os() {
        let k = k.to_string_lossy().to_string();
        let set_by_cargo = k == "CARGO"
            || [
                "CARGO_PKG_",
                "CARGO_MANIFEST_",
                "CARGO_CRATE_",
                "CARGO_BIN_",
                "CARGO_PRIMARY_",
                "CARGO_RUSTC_",
            ]
            .iter()
            .any(|p| k.starts_with(p))
            || k == "CARGO_TARGET_TMPDIR"
            || k.starts_with("RUST_");
        if set_by_cargo {
            c.env_remove(&k);
        }
    }
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("target"));
    c.env("CARGO_TARGET_DIR", target);
    c
}

/// What the README's main command did.
pub struct MainJob {
    /// Whether it exited 0.
    pub success: bool,
    /// Its standard output.
    pub stdout: String,
    /// Its standard error (cargo's and the run's).
    pub stderr: String,
    /// Its output directory (`hydem-run/` of the scratch directory it ran in).
    pub dir: PathBuf,
}

/// The README's main command (`cargo run --release -- run`: the default scene,
/// `dense-1mpa-small`), run once per test binary from `target/readme-check/main`. The
/// README test judges the command; the tests of the default scene read its run.
pub fn main_job() -> &'static MainJob {
    static JOB: std::sync::OnceLock<MainJob> = std::sync::OnceLock::new();
    JOB.get_or_init(|| {
        let command = readme_commands().into_iter().next().expect("the README's main command");
        let dir = readme_scratch("main");
        let t0 = Instant::now();
        let o = readme_shell(&command, &dir).output().expect("sh -c");
        println!(
            "`{command}`: {:.0} s, exit {:?}",
            t0.elapsed().as_secs_f64(),
            o.status.code()
        );
        MainJob {
            success: o.status.success(),
            stdout: String::from_utf8_lossy(&o.stdout).to_string(),
            stderr: String::from_utf8_lossy(&o.stderr).to_string(),
            dir: dir.join("hydem-run"),
        }
    })
}

/// The run of the default scene (`dense-1mpa-small`) by the README's main command;
/// panics with its output when that command failed.
pub fn default_scene_run() -> &'static Path {
    let m = main_job();
    assert!(
        m.success,
        "the README's main command failed:\n{}\n{}",
        m.stdout, m.stderr
    );
    &m.dir
}

/// A `hydem` command with a timeout and without `RUST_BACKTRACE` from the
/// environment, so a panic would show its default `note: run with RUST_BACKTRACE`.
pub fn hydem(timeout_s: u64) -> Cmd {
    let mut c = Cmd::new(hydem_bin(), timeout_s);
    c.env_remove("RUST_BACKTRACE").env_remove("RUST_LIB_BACKTRACE");
    c
}

/// A command run to its end or killed at its timeout, its output captured.
pub struct Cmd {
    inner: std::process::Command,
    timeout: Duration,
}

impl Cmd {
    /// `program` with a timeout of `timeout_s` seconds.
    pub fn new(program: impl AsRef<OsStr>, timeout_s: u64) -> Cmd {
        Cmd {
            inner: std::process::Command::new(program),
            timeout: Duration::from_secs(timeout_s),
        }
    }

    /// One argument.
    pub fn arg(&mut self, a: impl AsRef<OsStr>) -> &mut Self {
        self.inner.arg(a);
        self
    }

    /// Several arguments.
    pub fn args<I, S>(&mut self, a: I) -> &mut Self
    where
        I: IntoIterator<Item = S>,
        S: AsRef<OsStr>,
    {
        self.inner.args(a);
        self
    }

    /// An environment variable.
    pub fn env(&mut self, k: impl AsRef<OsStr>, v: impl AsRef<OsStr>) -> &mut Self {
        self.inner.env(k, v);
        self
    }

    /// Remove an environment variable.
    pub fn env_remove(&mut self, k: impl AsRef<OsStr>) -> &mut Self {
        self.inner.env_remove(k);
        self
    }

    /// Working directory.
    pub fn current_dir(&mut self, d: impl AsRef<Path>) -> &mut Self {
        self.inner.current_dir(d);
        self
    }

    /// Run to the end, or kill at the timeout (an error of kind `TimedOut`).
    pub fn output(&mut self) -> std::io::Result<Output> {
        self.inner
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        let mut child = self.inner.spawn()?;
        let drain = |r: Option<Box<dyn Read + Send>>| {
            std::thread::spawn(move || {
                let mut buf = Vec::new();
                if let Some(mut r) = r {
                    let _ = r.read_to_end(&mut buf);
                }
                buf
            })
        };
        let out = drain(child.stdout.take().map(|r| Box::new(r) as Box<dyn Read + Send>));
        let err = drain(child.stderr.take().map(|r| Box::new(r) as Box<dyn Read + Send>));
        let t0 = Instant::now();
        let status = loop {
            if let Some(s) = child.try_wait()? {
                break s;
            }
            if t0.elapsed() > self.timeout {
                let _ = child.kill();
                let _ = child.wait();
                return Err(std::io::Error::new(
                    std::io::ErrorKind::TimedOut,
                    format!("{:?} killed after {} s", self.inner, self.timeout.as_secs()),
                ));
            }
            std::thread::sleep(Duration::from_millis(5));
        };
        Ok(Output {
            status,
            stdout: out.join().expect("stdout reader"),
            stderr: err.join().expect("stderr reader"),
        })
    }

    /// Run it and keep its output for assertions.
    pub fn assert(&mut self) -> Assert {
        let what = format!("{:?}", self.inner);
        let output = self.output().unwrap_or_else(|e| panic!("{what}: {e}"));
        Assert { what, output }
    }
}

/// The output of a finished command, and assertions on it that panic with both streams.
pub struct Assert {
    what: String,
    output: Output,
}

impl Assert {
    fn fail(&self, why: &str) -> ! {
        panic!(
            "{}: {why}\n--- stdout\n{}\n--- stderr\n{}",
            self.what,
            String::from_utf8_lossy(&self.output.stdout),
            String::from_utf8_lossy(&self.output.stderr)
        )
    }

    /// Exit status 0.
    pub fn success(self) -> Self {
        if !self.output.status.success() {
            self.fail(&format!("expected success, got {}", self.output.status));
        }
        self
    }

    /// Exit status `code`.
    pub fn code(self, code: i32) -> Self {
        if self.output.status.code() != Some(code) {
            self.fail(&format!("expected exit {code}, got {}", self.output.status));
        }
        self
    }

    /// Standard output contains `s`.
    pub fn stdout_has(self, s: &str) -> Self {
        if !String::from_utf8_lossy(&self.output.stdout).contains(s) {
            self.fail(&format!("stdout lacks `{s}`"));
        }
        self
    }

    /// Standard error contains `s`.
    pub fn stderr_has(self, s: &str) -> Self {
        if !String::from_utf8_lossy(&self.output.stderr).contains(s) {
            self.fail(&format!("stderr lacks `{s}`"));
        }
        self
    }

    /// The output.
    pub fn get_output(&self) -> &Output {
        &self.output
    }
}

/// A directory removed (with its contents) when dropped, and a new one.
pub use hydem::testdir::{tempdir, TempDir};

/// What a failed command must print: one non-empty line on stderr, no panic.
/// Returns a description of what is wrong, or `None`.
pub fn one_line_error_problem(stderr: &str) -> Option<String> {
    let lines: Vec<&str> = stderr.lines().collect();
    if lines.len() != 1 {
        return Some(format!(
            "stderr has {} lines, expected exactly 1:\n{stderr}",
            lines.len()
        ));
    }
    if lines[0].trim().is_empty() {
        return Some("stderr is an empty line".into());
    }
    for bad in ["panicked", "backtrace", "RUST_BACKTRACE"] {
        if stderr.contains(bad) {
            return Some(format!("stderr contains `{bad}`: {stderr}"));
        }
    }
    None
}

/// Parse `series.csv`: its header and rows, every value a finite number, every row
/// as long as the header.
pub fn read_series(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap_or_else(|| panic!("{} is empty", path.display()))
        .split(',')
        .map(str::to_string)
        .collect();
    assert!(
        header.iter().all(|h| !h.is_empty()),
        "{}: empty column name in header {header:?}",
        path.display()
    );
    let mut rows = Vec::new();
    for (k, line) in lines.enumerate() {
        let row: Vec<f64> = line
            .split(',')
            .enumerate()
            .map(|(c, s)| {
                let v: f64 = s.parse().unwrap_or_else(|_| {
                    panic!(
                        "{} line {}: column {} = `{s}` is not a number",
                        path.display(),
                        k + 2,
                        header.get(c).map(String::as_str).unwrap_or("?")
                    )
                });
                assert!(
                    v.is_finite(),
                    "{} line {}: column {} = {s} is not finite",
                    path.display(),
                    k + 2,
                    header.get(c).map(String::as_str).unwrap_or("?")
                );
                v
            })
            .collect();
        assert_eq!(
            row.len(),
            header.len(),
            "{} line {}: {} values for {} columns",
            path.display(),
            k + 2,
            row.len(),
            header.len()
        );
        rows.push(row);
    }
    (header, rows)
}

/// Index of a column of `series.csv`.
pub fn column(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("series.csv has no column `{name}`: {header:?}"))
}

/// Parse `summary.json`.
pub fn read_summary(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{} is not JSON: {e}\n{text}", path.display()))
}
