//! Checkpoints: a run killed with SIGKILL in the middle of a stage keeps every finished
//! row and its last checkpoint, and `hydem resume` then gives, byte for byte, the
//! `series.csv` of a run never interrupted (and the same summary, but for wall time,
//! threads and allocation figures). Resumed on one thread after running on two: the
//! result does not depend on the thread count either.

use crate::common::{hydem, read_summary};
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

/// A scene derived from a preset with some `key = value` lines replaced.
pub(super) fn derived(preset: &str, dir: &Path, replace: &[(&str, &str)]) -> PathBuf {
    let o = hydem(30).args(["scene", "show", preset]).output().expect("scene show");
    assert!(o.status.success(), "scene show {preset}");
    let mut text = String::from_utf8(o.stdout).expect("utf-8");
    for (key, value) in replace {
        let start = text
            .find(&format!("\n{key} = "))
            .unwrap_or_else(|| panic!("{preset} has no `{key}`"));
        let end = start + 1 + text[start + 1..].find('\n').expect("line end");
        text.replace_range(start + 1..end, &format!("{key} = {value}"));
    }
    let path = dir.join(format!("{preset}.toml"));
    std::fs::write(&path, text).expect("write scene");
    path
}

pub(super) fn run_to_end(scene: &Path, out: &Path, threads: &str) {
    let o = hydem(600)
        .args([
            "run",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "-q",
            "-j",
            threads,
        ])
        .output()
        .expect("run");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Start a checkpointed run, kill it (SIGKILL) once `ready` holds for its output
/// directory and a checkpoint exists; returns the series rows at the kill.
pub(super) fn run_and_kill(scene: &Path, out: &Path, every: u64, ready: impl Fn(&str) -> bool) -> String {
    let bin = crate::common::hydem_bin();
    let mut child = std::process::Command::new(bin)
        .args([
            "run",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "-q",
            "-j",
            "2",
        ])
        .args(["--checkpoint-every", &every.to_string()])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn");
    let t0 = Instant::now();
    loop {
        std::thread::sleep(Duration::from_millis(20));
        let series = std::fs::read_to_string(out.join("series.csv")).unwrap_or_default();
        if out.join("checkpoint.bin").exists() && ready(&series) {
            break;
        }
        assert!(
            child.try_wait().expect("poll").is_none(),
            "the run ended before the kill"
        );
        assert!(t0.elapsed() < Duration::from_secs(300), "no checkpoint within 300 s");
    }
    child.kill().expect("kill");
    child.wait().expect("reap");
    std::fs::read_to_string(out.join("series.csv")).expect("series.csv after the kill")
}

/// Every line of a series has the header's column count and numbers only.
fn assert_readable(series: &str) {
    let mut lines = series.lines();
    let columns = lines.next().expect("header").split(',').count();
    for (k, line) in lines.enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells.len(), columns, "row {k} of the killed run: {line}");
        for c in cells {
            c.parse::<f64>()
                .unwrap_or_else(|_| panic!("row {k}: `{c}` is not a number"));
        }
    }
    assert!(series.ends_with('\n'), "the last row is whole");
}

fn assert_same_summary(a: &Path, b: &Path) {
    let (mut x, mut y) = (
        read_summary(&a.join("summary.json")),
        read_summary(&b.join("summary.json")),
    );
    for v in [&mut x, &mut y] {
        let m = v.as_object_mut().expect("object");
        for k in [
            "wall_time_s",
            "stage_wall_s",
            "particle_steps_per_s",
            "threads",
            "memory_bytes",
            "bytes_per_particle",
        ] {
            m.remove(k);
        }
    }
    assert_eq!(x, y, "summaries differ beyond wall times, threads and allocations");
}

/// The files `names` and the summaries of runs `a` (uninterrupted) and `b` (resumed)
/// are the same.
fn assert_same_outputs(a: &Path, b: &Path, names: &[&str]) {
    for f in names {
        let (x, y) = (std::fs::read(a.join(f)).unwrap(), std::fs::read(b.join(f)).unwrap());
        assert!(x == y, "{f} differs after resume");
    }
    assert_same_summary(a, b);
}

fn resume(dir: &Path) {
    let o = hydem(600)
        .args(["resume", dir.to_str().unwrap(), "-q", "-j", "1"])
        .output()
        .expect("resume");
    assert!(o.status.success(), "resume: {}", String::from_utf8_lossy(&o.stderr));
    assert!(
        !dir.join("checkpoint.bin").exists(),
        "a finished run removes its checkpoint"
    );
}

#[test]
fn a_triaxial_run_killed_in_the_shear_resumes_bit_for_bit() {
    let tmp = crate::common::tempdir().unwrap();
    let scene = derived("dense-1mpa-small", tmp.path(), &[("axial_strain", "0.05")]);
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    run_to_end(&scene, &a, "2");
    // Killed once the shear (stage 2) has written rows past a checkpoint in it.
    let killed = run_and_kill(&scene, &b, 4000, |s| {
        s.lines().filter(|l| l.starts_with("2,")).count() >= 8
    });
    assert_readable(&killed);
    let uninterrupted = std::fs::read_to_string(a.join("series.csv")).unwrap();
    assert!(
        uninterrupted.starts_with(&killed),
        "the rows of the killed run are those of the uninterrupted one"
    );
    resume(&b);
    assert_same_outputs(&a, &b, &["series.csv"]);
}

#[test]
fn a_hydrate_run_killed_after_breaks_resumes_bit_for_bit() {
    // Bonds, their breaks (breaks.csv is cut back and continued too) and the retimed
    // step after breaks.
    let tmp = crate::common::tempdir().unwrap();
    let scene = derived("hydrate-dist-sh05-small", tmp.path(), &[("axial_strain", "0.02")]);
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    run_to_end(&scene, &a, "2");
    let breaks = std::fs::read_to_string(a.join("breaks.csv")).expect("bonds break in the shear");
    assert!(
        breaks.lines().count() > 10,
        "too few breaks to test: {}",
        breaks.lines().count()
    );
    let b2 = b.clone();
    let killed = run_and_kill(&scene, &b, 3000, move |s| {
        s.lines().filter(|l| l.starts_with("2,")).count() >= 6 && b2.join("breaks.csv").exists()
    });
    assert_readable(&killed);
    resume(&b);
    assert_same_outputs(&a, &b, &["series.csv", "breaks.csv"]);
}

#[test]
fn a_plain_run_killed_resumes_bit_for_bit() {
    let tmp = crate::common::tempdir().unwrap();
    let scene = derived("settle-small", tmp.path(), &[("output_interval", "500")]);
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    run_to_end(&scene, &a, "2");
    let killed = run_and_kill(&scene, &b, 2000, |s| s.lines().count() > 12);
    assert_readable(&killed);
    resume(&b);
    assert_same_outputs(&a, &b, &["series.csv"]);
}

#[test]
fn resume_without_a_checkpoint_says_why() {
    let tmp = crate::common::tempdir().unwrap();
    let o = hydem(30)
        .args(["resume", tmp.path().to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(crate::common::one_line_error_problem(&err).is_none(), "{err}");
    assert!(
        err.contains("checkpoint.bin") && err.contains("--checkpoint-every"),
        "{err}"
    );
    std::fs::write(tmp.path().join("checkpoint.bin"), b"not a checkpoint").unwrap();
    let o = hydem(30)
        .args(["resume", tmp.path().to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("not a hydem checkpoint"), "{err}");
}
