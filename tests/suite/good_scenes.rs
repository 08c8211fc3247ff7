//! Every scene in `tests/scenes/good/` passes `hydem check` and a short `hydem run`
//! that writes a well-formed `series.csv` and `summary.json`.

use crate::common;

use common::{column, hydem, read_series, read_summary, scenes, toml_files};
use serde_json::Value;
use std::path::Path;

/// The particle count `hydem check` reports (`ok: N particles, ...`).
fn checked_particles(scene: &Path) -> u64 {
    let o = hydem(60).args(["check", scene.to_str().unwrap()]).output().unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{}: hydem check failed: {stderr}", scene.display());
    assert!(
        stdout.starts_with("ok: "),
        "{}: hydem check printed {stdout}",
        scene.display()
    );
    stdout["ok: ".len()..]
        .split_whitespace()
        .next()
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{}: no particle count in `{stdout}`", scene.display()))
}

fn num(summary: &Value, key: &str, scene: &Path) -> f64 {
    let v = summary
        .get(key)
        .unwrap_or_else(|| panic!("{}: summary.json has no `{key}`", scene.display()));
    let x = v
        .as_f64()
        .unwrap_or_else(|| panic!("{}: summary.json `{key}` = {v} is not a number", scene.display()));
    assert!(x.is_finite(), "{}: summary.json `{key}` = {x}", scene.display());
    x
}

fn uint(summary: &Value, key: &str, scene: &Path) -> u64 {
    let v = summary
        .get(key)
        .unwrap_or_else(|| panic!("{}: summary.json has no `{key}`", scene.display()));
    v.as_u64().unwrap_or_else(|| {
        panic!(
            "{}: summary.json `{key}` = {v} is not a non-negative integer",
            scene.display()
        )
    })
}

/// Run a scene into `out` and check both output files; returns the summary.
fn run_and_check(scene: &Path, out: &Path) -> Value {
    let expected_particles = checked_particles(scene);
    let o = hydem(120)
        .args(["run", scene.to_str().unwrap(), "-o", out.to_str().unwrap(), "-j", "2"])
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{}: hydem run failed: {}",
        scene.display(),
        String::from_utf8_lossy(&o.stderr)
    );

    let s = read_summary(&out.join("summary.json"));
    let steps = uint(&s, "steps", scene);
    let dt = num(&s, "dt", scene);
    let particles = uint(&s, "particles", scene);
    let _contacts = uint(&s, "contacts", scene);
    let wall_time = num(&s, "wall_time_s", scene);
    let rate = num(&s, "particle_steps_per_s", scene);
    assert!(steps > 0, "{}: steps = {steps}", scene.display());
    assert!(dt > 0.0, "{}: dt = {dt}", scene.display());
    let dt_crit = num(&s, "dt_critical", scene);
    assert!(
        dt <= dt_crit,
        "{}: dt {dt} above the critical {dt_crit}",
        scene.display()
    );
    let time = num(&s, "time", scene);
    assert!(
        (time - steps as f64 * dt).abs() <= 1e-9 * time.abs() + 1e-3 * dt,
        "{}: time {time} != steps {steps} x dt {dt}",
        scene.display()
    );
    assert_eq!(
        particles,
        expected_particles,
        "{}: summary particles vs hydem check",
        scene.display()
    );
    assert!(wall_time >= 0.0, "{}: wall_time_s = {wall_time}", scene.display());
    assert!(rate > 0.0, "{}: particle_steps_per_s = {rate}", scene.display());
    assert_eq!(
        s.get("version").and_then(Value::as_str),
        Some(env!("CARGO_PKG_VERSION")),
        "{}: version",
        scene.display()
    );
    let hash = s
        .get("scene_hash")
        .and_then(Value::as_str)
        .unwrap_or_else(|| panic!("{}: no string scene_hash", scene.display()));
    assert!(
        hash.len() == 64 && hash.chars().all(|c| c.is_ascii_hexdigit()),
        "{}: scene_hash `{hash}` is not a SHA-256 hex digest",
        scene.display()
    );

    let (header, rows) = read_series(&out.join("series.csv"));
    assert!(
        rows.len() >= 2,
        "{}: series.csv has {} rows",
        scene.display(),
        rows.len()
    );
    let (istep, itime) = (column(&header, "step"), column(&header, "time"));
    for c in ["kinetic", "elastic", "potential", "dissipated", "contacts"] {
        column(&header, c);
    }
    assert_eq!(rows[0][istep], 0.0, "{}: first row step", scene.display());
    assert_eq!(
        rows.last().unwrap()[istep],
        steps as f64,
        "{}: last row step vs summary steps",
        scene.display()
    );
    for w in rows.windows(2) {
        assert!(
            w[1][istep] > w[0][istep] && w[1][itime] > w[0][itime],
            "{}: step/time not increasing: {:?} then {:?}",
            scene.display(),
            &w[0][..2],
            &w[1][..2]
        );
    }
    s
}

#[test]
fn good_scenes_check_and_run() {
    let files = toml_files(&scenes("good"));
    assert!(files.len() >= 3, "only {} good scenes", files.len());
    let tmp = common::tempdir().unwrap();
    for f in &files {
        let stem = f.file_stem().unwrap().to_string_lossy().to_string();
        let s = run_and_check(f, &tmp.path().join(&stem));
        assert_eq!(
            s.get("scene").and_then(Value::as_str),
            Some(stem.as_str()),
            "{}: scene name in summary.json",
            f.display()
        );
    }
}

/// The same scene gives the same hash; changing the packing file's bytes changes it.
#[test]
fn scene_hash_covers_the_packing_file() {
    let tmp = common::tempdir().unwrap();
    let dir = tmp.path().join("scene");
    std::fs::create_dir_all(dir.join("data")).unwrap();
    let good = scenes("good");
    let scene = dir.join("packing-cylinder.toml");
    std::fs::copy(good.join("packing-cylinder.toml"), &scene).unwrap();
    let csv = dir.join("data").join("eight.csv");
    std::fs::copy(good.join("data").join("eight.csv"), &csv).unwrap();

    let hash = |out: &str| -> String {
        let s = run_and_check(&scene, &tmp.path().join(out));
        s["scene_hash"].as_str().unwrap().to_string()
    };
    let h1 = hash("a");
    assert_eq!(h1, hash("b"), "same scene, same hash");
    let mut text = std::fs::read_to_string(&csv).unwrap();
    text = text.replace("0.8e-3", "0.85e-3");
    std::fs::write(&csv, text).unwrap();
    assert_ne!(h1, hash("c"), "the packing file changed but the hash did not");
}
