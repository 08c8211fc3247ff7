//! Output directories and run inputs (issue 17): a directory in use is refused at once
//! naming its holder, another run's results are never mixed with or replaced without
//! `--force`, an input is never overwritten by an output, a damaged or foreign
//! checkpoint is refused with the directory left as it was, and the estimate refuses
//! runs beyond the machine (memory) or beyond the step limit before anything starts.

use super::checkpoint::{derived, run_and_kill, run_to_end};
use crate::common::{hydem, read_series};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

/// Every file under `dir` (relative path -> bytes).
fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().display().to_string();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    out
}

/// `hydem ARGS` must fail with one line containing every one of `needles`.
fn refused(args: &[&str], needles: &[&str]) -> String {
    super::classes::refused_in(None, 120, args, needles)
}

#[test]
fn a_directory_in_use_or_holding_results_is_refused_and_loses_nothing() {
    let tmp = crate::common::tempdir().unwrap();
    let scene = derived("settle-small", tmp.path(), &[("duration", "0.02")]);
    let out = tmp.path().join("out");
    let (s, o) = (scene.to_str().unwrap(), out.to_str().unwrap());
    let bin = crate::common::hydem_bin();
    let mut first = std::process::Command::new(bin)
        .args(["run", s, "-o", o, "-q", "-j", "1"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while !out.join("series.csv").exists() {
        assert!(
            first.try_wait().unwrap().is_none(),
            "the first run ended before the second started"
        );
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the first run wrote nothing in 60 s"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    // A second run and a resume, while the first writes: refused at once, naming it.
    let pid = first.id().to_string();
    let t1 = Instant::now();
    refused(&["run", s, "-o", o, "-q"], &["is in use by process", &pid, "hydem run"]);
    refused(&["resume", o, "-q"], &["is in use by process", &pid]);
    assert!(t1.elapsed() < Duration::from_secs(10), "the refusals waited");
    let status = first.wait().unwrap();
    assert!(status.success(), "the first run failed");
    // Its series is whole: one header, every row as long.
    let (header, rows) = read_series(&out.join("series.csv"));
    assert!(!rows.is_empty() && header[0] == "step");
    // A rerun is refused and changes nothing; --force replaces the results.
    let before = snapshot(&out);
    refused(
        &["run", s, "-o", o, "-q"],
        &["holds the results of a finished run", "--force"],
    );
    assert!(snapshot(&out) == before, "a refused rerun changed the directory");
    let o2 = hydem(120).args(["run", s, "-o", o, "-q", "--force"]).output().unwrap();
    assert!(o2.status.success(), "{}", String::from_utf8_lossy(&o2.stderr));
    let (h2, r2) = read_series(&out.join("series.csv"));
    assert_eq!(
        (h2, r2.len()),
        (header, rows.len()),
        "the forced rerun is a whole run of its own"
    );
}

#[test]
fn an_input_is_never_overwritten_by_an_output() {
    let tmp = crate::common::tempdir().unwrap();
    let out = tmp.path().join("out");
    std::fs::create_dir_all(&out).unwrap();
    // A packing file called series.csv, in the output directory.
    let packing = out.join("series.csv");
    std::fs::write(&packing, "x,y,z,r\n0,0,0,0.001\n0.0025,0,0,0.001\n").unwrap();
    let scene = out.join("scene.toml");
    std::fs::write(
        &scene,
        "[simulation]\nduration = 1e-4\n[[materials]]\nname = \"a\"\nkn = 1e6\n[packing]\nfile = \"series.csv\"\nmaterial = \"a\"\n",
    )
    .unwrap();
    let before = snapshot(&out);
    for force in [false, true] {
        let mut args = vec!["run", scene.to_str().unwrap(), "-o", out.to_str().unwrap(), "-q"];
        if force {
            args.push("--force");
        }
        refused(
            &args,
            &["series.csv", "the scene's packing file", "never writes over its inputs"],
        );
        assert!(snapshot(&out) == before, "an input was touched (force {force})");
    }
    // Elsewhere the same scene runs.
    let o = hydem(60)
        .args(["run", scene.to_str().unwrap(), "-q", "-o"])
        .arg(tmp.path().join("elsewhere"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn a_damaged_or_foreign_checkpoint_is_refused_and_nothing_changes() {
    let tmp = crate::common::tempdir().unwrap();
    let scene = derived("settle-small", tmp.path(), &[("output_interval", "500")]);
    let dir = tmp.path().join("killed");
    run_and_kill(&scene, &dir, 2000, |s| s.lines().count() > 12);
    let good = std::fs::read(dir.join("checkpoint.bin")).unwrap();
    let d = dir.to_str().unwrap();
    // Eight bytes flipped in the middle.
    let mut bad = good.clone();
    let m = bad.len() / 2;
    for b in &mut bad[m..m + 8] {
        *b ^= 0xff;
    }
    std::fs::write(dir.join("checkpoint.bin"), &bad).unwrap();
    let before = snapshot(&dir);
    refused(&["resume", d, "-q"], &["damaged", "checksum", "nothing was changed"]);
    assert!(snapshot(&dir) == before, "a damaged checkpoint changed the directory");
    // Cut short.
    std::fs::write(dir.join("checkpoint.bin"), &good[..good.len() - 100]).unwrap();
    let before = snapshot(&dir);
    refused(&["resume", d, "-q"], &["damaged"]);
    assert!(snapshot(&dir) == before);
    // From another run of another scene, copied in.
    std::fs::create_dir_all(tmp.path().join("o")).unwrap();
    let other_scene = derived("settle-small", &tmp.path().join("o"), &[("output_interval", "700")]);
    let other = tmp.path().join("other");
    run_and_kill(&other_scene, &other, 2000, |s| s.lines().count() > 5);
    std::fs::copy(other.join("checkpoint.bin"), dir.join("checkpoint.bin")).unwrap();
    let before = snapshot(&dir);
    refused(&["resume", d, "-q"], &["belongs to another run", "nothing was changed"]);
    assert!(snapshot(&dir) == before, "a foreign checkpoint changed the directory");
    // A series changed behind the checkpoint's back.
    std::fs::write(dir.join("checkpoint.bin"), &good).unwrap();
    let series = std::fs::read(dir.join("series.csv")).unwrap();
    let mut edited = series.clone();
    let k = edited.len() / 3;
    edited[k] = if edited[k] == b'1' { b'2' } else { b'1' };
    std::fs::write(dir.join("series.csv"), &edited).unwrap();
    refused(&["resume", d, "-q"], &["series.csv changed since the checkpoint"]);
    // Put back, the checkpoint resumes to the result of an uninterrupted run.
    std::fs::write(dir.join("series.csv"), &series).unwrap();
    let o = hydem(600).args(["resume", d, "-q"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let whole = tmp.path().join("whole");
    run_to_end(&scene, &whole, "1");
    assert!(
        std::fs::read(whole.join("series.csv")).unwrap() == std::fs::read(dir.join("series.csv")).unwrap(),
        "the resumed series differs from the uninterrupted one"
    );
}

#[test]
fn runs_beyond_the_machine_or_the_step_limit_are_refused_before_they_start() {
    let tmp = crate::common::tempdir().unwrap();
    // 1e8 grains: refused on memory before anything is allocated.
    let big = derived(
        "dense-1mpa-small",
        tmp.path(),
        &[("porosity", "0.402\ncount = 100000000")],
    );
    let text = std::fs::read_to_string(&big).unwrap().replace("porosity = 0.402\n", "");
    std::fs::write(&big, text).unwrap();
    let out = tmp.path().join("big");
    let t0 = Instant::now();
    refused(
        &["run", big.to_str().unwrap(), "-o", out.to_str().unwrap()],
        &["the run is refused", "of memory", "1.00e8 particles", "--force"],
    );
    assert!(
        t0.elapsed() < Duration::from_secs(20),
        "the refusal took {:?}",
        t0.elapsed()
    );
    assert!(!out.exists(), "a refused run left its output directory behind");
    // dt = 1e-12 s for 1e6 s: 1e18 steps.
    let endless = tmp.path().join("endless.toml");
    std::fs::write(
        &endless,
        "[simulation]\nduration = 1e6\ndt = 1e-12\n[[materials]]\nname = \"a\"\nkn = 1e6\n\
         [[particles]]\nposition = [0, 0, 0]\nradius = 0.001\nmaterial = \"a\"\n",
    )
    .unwrap();
    refused(
        &[
            "run",
            endless.to_str().unwrap(),
            "-o",
            tmp.path().join("e").to_str().unwrap(),
        ],
        &["1.00e18 steps", "beyond the limit of 1.00e9", "--force"],
    );
    // `check` shows the estimate and says that a run would be refused.
    for (scene, needle) in [(&big, "memory"), (&endless, "1.00e18 steps")] {
        let o = hydem(60).args(["check", scene.to_str().unwrap()]).output().unwrap();
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(stdout.contains("estimate:") && stdout.contains(needle), "{stdout}");
        assert!(stdout.contains("a run would be refused"), "{stdout}");
    }
    // A preset: steps, memory and a wall time from a rate measured here.
    let o = hydem(60).args(["check", "dense-1mpa-small"]).output().unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("estimate: ") && stdout.contains("steps") && stdout.contains("wall time"),
        "{stdout}"
    );
    assert!(
        stdout.contains("particle-steps/s measured here") && !stdout.contains("refused"),
        "{stdout}"
    );
}

#[test]
fn accepted_but_meaningless_settings_warn_on_stderr_and_in_the_summary() {
    let tmp = crate::common::tempdir().unwrap();
    let scene = tmp.path().join("young.toml");
    std::fs::write(
        &scene,
        "[simulation]\nduration = 1e-5\n[[materials]]\nname = \"a\"\nkn = 1e6\nyoung = 7e10\n\
         [[particles]]\nposition = [0, 0, 0]\nradius = 0.001\nmaterial = \"a\"\n",
    )
    .unwrap();
    let out = tmp.path().join("o");
    let o = hydem(60)
        .args(["run", scene.to_str().unwrap(), "-q", "-o", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("warning: materials[0] (a): young and poisson are ignored by the linear law"),
        "{err}"
    );
    let s = crate::common::read_summary(&out.join("summary.json"));
    let w = s["warnings"].as_array().expect("warnings in summary.json");
    assert!(
        w.iter()
            .any(|x| x.as_str().unwrap().contains("ignored by the linear law")),
        "{w:?}"
    );
    // `check` lists the same warning.
    let c = hydem(60).args(["check", scene.to_str().unwrap()]).output().unwrap();
    assert!(String::from_utf8_lossy(&c.stdout).contains("warning: materials[0] (a): young"));
}
