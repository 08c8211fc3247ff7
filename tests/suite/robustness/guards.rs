//! Run guards: each fires on a scene built to trigger it (`tests/scenes/guards/`, the
//! expected message in `# expect:` lines), stops the run with a one-line error naming
//! the step, the particle and the quantity, leaves the rows already written whole, and
//! writes `checkpoint-final.bin`. A non-finite state cannot come from a valid scene
//! (validation refuses non-finite input), so that guard is fired by resuming a state
//! with a NaN velocity planted in it.

use crate::common::{hydem, one_line_error_problem, scenes, toml_files};
use std::path::Path;

fn expectations(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .take_while(|l| l.starts_with("# expect: "))
        .map(|l| l["# expect: ".len()..].trim().to_string())
        .collect()
}

/// What is wrong with a run stopped by a guard, if anything.
fn stopped_problems(what: &str, out: &Path, stderr: &str, ok: bool, expect: &[String]) -> Vec<String> {
    let mut problems = Vec::new();
    if ok {
        problems.push(format!("{what}: exit code 0, expected a guard to stop it"));
    }
    if let Some(p) = one_line_error_problem(stderr) {
        problems.push(format!("{what}: {p}"));
    }
    for e in expect
        .iter()
        .chain(&["guard at step ".to_string(), "particle ".to_string()])
    {
        if !stderr.contains(e.as_str()) {
            problems.push(format!("{what}: stderr lacks `{e}`: {}", stderr.trim_end()));
        }
    }
    if !out.join("checkpoint-final.bin").exists() {
        problems.push(format!("{what}: no checkpoint-final.bin"));
    }
    if out.join("summary.json").exists() {
        problems.push(format!("{what}: summary.json written for a stopped run"));
    }
    match std::fs::read_to_string(out.join("series.csv")) {
        Ok(s) => {
            let columns = s.lines().next().map_or(0, |h| h.split(',').count());
            let whole = s.ends_with('\n')
                && s.lines().skip(1).all(|l| {
                    l.split(',').count() == columns && l.split(',').all(|c| c.parse::<f64>().is_ok_and(f64::is_finite))
                });
            if columns == 0 || !whole {
                problems.push(format!("{what}: series.csv is not whole rows of finite numbers"));
            }
        }
        Err(e) => problems.push(format!("{what}: series.csv: {e}")),
    }
    // The final checkpoint is for inspection: resume refuses it, even put in place of
    // checkpoint.bin.
    let _ = std::fs::copy(out.join("checkpoint-final.bin"), out.join("checkpoint.bin"));
    let o = hydem(30).args(["resume", out.to_str().unwrap()]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    if o.status.success() || !err.contains("not resumable") {
        problems.push(format!(
            "{what}: resume of a stopped run did not refuse it: {}",
            err.trim_end()
        ));
    }
    problems
}

#[test]
fn each_guard_stops_the_scene_built_to_trigger_it() {
    let files = toml_files(&scenes("guards"));
    assert!(files.len() >= 3, "guard scenes missing");
    let tmp = crate::common::tempdir().unwrap();
    let mut problems = Vec::new();
    for f in &files {
        let expect = expectations(f);
        assert!(!expect.is_empty(), "{}: no `# expect:` line", f.display());
        let out = tmp.path().join(f.file_stem().unwrap());
        let o = hydem(120)
            .args(["run", f.to_str().unwrap(), "-o", out.to_str().unwrap(), "-q"])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        let name = f.file_name().unwrap().to_string_lossy();
        problems.extend(stopped_problems(&name, &out, &stderr, o.status.success(), &expect));
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn a_nan_in_the_state_stops_the_run_at_the_next_row() {
    let tmp = crate::common::tempdir().unwrap();
    let dir = tmp.path();
    let path = crate::common::root().join("scenes").join("settle-small.toml");
    let mut loaded = hydem::compile::scene::load(&path).unwrap();
    loaded.scene.simulation.output_interval = 50;
    let mut e = hydem::compile::build::build_engine(&loaded.scene, &loaded.base_dir).unwrap();
    for _ in 0..100 {
        e.step();
    }
    let victim = 17;
    e.world_mut().particles.vel[victim].y = f64::NAN;
    let id = e.world().particles.id[victim];
    let header = hydem::study::run::series_header(e.as_ref());
    let series = hydem::record::series::SeriesWriter::create(&dir.join("series.csv"), &header).unwrap();
    // The run record the checkpoint is bound to.
    let record =
        hydem::study::run::outdir::RunRecord::new("settle-small", &hydem::study::run::scene_hash(&loaded), None);
    record.write(dir).unwrap();
    let cp = hydem::study::run::checkpoint::Checkpoint {
        version: env!("CARGO_PKG_VERSION").to_string(),
        scene_text: loaded.scene.to_toml(),
        base_dir: loaded.base_dir.clone(),
        scene_hash: hydem::study::run::scene_hash(&loaded),
        run_id: record.run_id.clone(),
        dir: dir.to_path_buf(),
        every: 0,
        vtk_every: None,
        vtk_entries: Vec::new(),
        files: vec![hydem::study::run::checkpoint::FileMark::of(dir, "series.csv", series.bytes()).unwrap()],
        run: hydem::study::run::RunState::Plain {
            next: 100,
            wall_before: 0.0,
        },
        engine: e.save_state(),
        stopped: None,
    };
    hydem::study::run::checkpoint::write(dir, hydem::study::run::checkpoint::FILE, &cp).unwrap();
    let o = hydem(60)
        .args(["resume", dir.to_str().unwrap(), "-q"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    let expect = [format!(
        "guard at step 100: particle {id}: non-finite velocity component y"
    )];
    let problems = stopped_problems("nan", dir, &stderr, o.status.success(), &expect);
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}
