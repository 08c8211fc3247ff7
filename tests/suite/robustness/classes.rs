//! Reliability II (issue 38): one test per class of failure, each on the class, not on
//! one example. Data loss: no writer replaces finished results or writes over an
//! input. Crashes: printing to a closed pipe or a full device. Hangs: sampling and
//! output sizes bounded before they start. Silent wrong results: the final state
//! guarded, strict vectors and ranges, a step no longer than the run, a comparison
//! with nothing to compare, a deck that refuses what its code cannot express.
//! Unclear messages: a file given for a directory, an unreadable summary, a guard
//! that blames a particle for a setting.

use super::checkpoint::derived;
use crate::common::{hydem, one_line_error_problem};
use std::path::Path;

/// `hydem ARGS` (in `cwd` if given) must fail with exit 2 and one line containing
/// every one of `needles`, within `timeout_s`.
pub(super) fn refused_in(cwd: Option<&Path>, timeout_s: u64, args: &[&str], needles: &[&str]) -> String {
    let mut c = hydem(timeout_s);
    c.args(args);
    if let Some(d) = cwd {
        c.current_dir(d);
    }
    let o = c.output().unwrap_or_else(|e| panic!("`hydem {}`: {e}", args.join(" ")));
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "`hydem {}`: {err}", args.join(" "));
    if let Some(p) = one_line_error_problem(&err) {
        panic!("`hydem {}`: {p}", args.join(" "));
    }
    for n in needles {
        assert!(err.contains(n), "`hydem {}`: no `{n}` in: {err}", args.join(" "));
    }
    err
}

/// A preset's scene with `tail` appended (a table after its last one).
fn with_tail(preset: &str, dir: &Path, tail: &str) -> std::path::PathBuf {
    let s = derived(preset, dir, &[]);
    let text = std::fs::read_to_string(&s).unwrap();
    std::fs::write(&s, format!("{text}\n{tail}")).unwrap();
    s
}

fn refused(args: &[&str], needles: &[&str]) -> String {
    refused_in(None, 120, args, needles)
}

/// A run directory with a shear series (as a converted reference run leaves it) and a
/// summary: what side-by-side reads.
fn fake_run(dir: &Path, q_at_second_row: &str) {
    std::fs::create_dir_all(dir).unwrap();
    let series = format!(
        "stage,eps_a,q,eps_v,void_ratio,sigma_r\n2,0,0,0,0.6,1e6\n2,0.01,{q_at_second_row},0.001,0.6,1e6\n2,0.02,2e6,0.002,0.6,1e6\n"
    );
    std::fs::write(dir.join("series.csv"), series).unwrap();
    std::fs::write(dir.join("summary.json"), "{\"scene\": \"fake\"}\n").unwrap();
}

#[test]
fn no_writer_replaces_finished_results_or_writes_over_an_input() {
    let tmp = crate::common::tempdir().unwrap();
    let run = tmp.path().join("run");
    fake_run(&run, "1e6");
    let before = std::fs::read(run.join("series.csv")).unwrap();
    let (r, series) = (run.to_str().unwrap(), run.join("series.csv"));
    // side-by-side: its own input as output, --force or not.
    for force in [false, true] {
        let mut args = vec!["side-by-side", r, "-o", series.to_str().unwrap()];
        if force {
            args.push("--force");
        }
        refused(&args, &["series.csv", "never writes over its inputs"]);
    }
    // An existing table is replaced only with --force.
    let table = tmp.path().join("table.csv");
    std::fs::write(&table, "mine\n").unwrap();
    let t = table.to_str().unwrap();
    refused(&["side-by-side", r, "-o", t], &["table.csv", "--force"]);
    assert_eq!(std::fs::read_to_string(&table).unwrap(), "mine\n");
    let o = hydem(60)
        .args(["side-by-side", r, "-o", t, "--force"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(std::fs::read_to_string(&table).unwrap().starts_with("eps_a,"));
    // reference run and deck into a directory holding a run's results: refused before
    // anything runs, the results untouched.
    for args in [
        vec!["reference", "run", "liggghts", "dense-1mpa-small-xc", "-o", r],
        vec!["deck", "yade", "dense-1mpa-small-xc", "-o", r],
    ] {
        refused(&args, &["holds", "--force"]);
    }
    // The prepared directory is never the output, --force or not.
    refused(
        &[
            "deck",
            "yade",
            "dense-1mpa-small-xc",
            "--prepared",
            r,
            "-o",
            r,
            "--force",
        ],
        &["--prepared"],
    );
    // A matrix command into a run's directory, or into another command's results.
    refused(&["compare", "--runs", r, "-o", r], &["hydem run"]);
    let csl = tmp.path().join("csl");
    std::fs::create_dir_all(&csl).unwrap();
    std::fs::write(csl.join("csl.json"), "{}").unwrap();
    refused(&["compare", "--runs", r, "-o", csl.to_str().unwrap()], &["hydem csl"]);
    assert_eq!(std::fs::read(&series).unwrap(), before);
    assert!(run.join("summary.json").exists());
}

#[test]
fn printing_to_a_closed_pipe_ends_quietly_and_to_a_full_device_is_an_error() {
    // Closed pipe: the reader is gone before the first line.
    for args in [
        vec!["scene", "show", "dense-1mpa-small"],
        vec!["scene", "list"],
        vec!["check", "settle-small"],
        vec!["compare", "--print-tolerances"],
        vec!["paper", "--list"],
    ] {
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let o = std::process::Command::new(crate::common::hydem_bin())
            .args(&args)
            .env_remove("RUST_BACKTRACE")
            .stdout(writer)
            .stderr(std::process::Stdio::piped())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            o.status.success(),
            "`hydem {}` into a closed pipe: {err}",
            args.join(" ")
        );
        assert!(
            err.trim().is_empty(),
            "`hydem {}` into a closed pipe said: {err}",
            args.join(" ")
        );
    }
    // Full device: a clear error, exit 2.
    if Path::new("/dev/full").exists() {
        for args in [vec!["check", "settle-small"], vec!["scene", "list"]] {
            let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
            let o = std::process::Command::new(crate::common::hydem_bin())
                .args(&args)
                .env_remove("RUST_BACKTRACE")
                .stdout(full)
                .stderr(std::process::Stdio::piped())
                .output()
                .unwrap();
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(
                o.status.code(),
                Some(2),
                "`hydem {}` > /dev/full: {err}",
                args.join(" ")
            );
            assert!(err.contains("cannot write to standard output"), "{err}");
            assert!(one_line_error_problem(&err).is_none(), "{err}");
        }
    }
}

#[test]
fn the_memory_estimate_counts_the_pairs_a_wide_skin_lists() {
    let tmp = crate::common::tempdir().unwrap();
    let scene = derived("dense-1mpa-small", tmp.path(), &[("dt_factor", "0.3\nskin = 0.5")]);
    let o = hydem(120).args(["check", scene.to_str().unwrap()]).output().unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // 1,023 grains with a 0.5 m skin: every pair is listed, at least 100 B each.
    let mb: f64 = out
        .split("memory ")
        .nth(1)
        .and_then(|s| s.split(" MB").next())
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or_else(|| panic!("no memory in MB in: {out}"));
    let pairs = 1023.0 * 1022.0 / 2.0;
    assert!(mb * 1e6 >= 100.0 * pairs, "memory {mb} MB for {pairs} pairs: {out}");
}

#[test]
fn sampling_and_output_sizes_are_bounded_before_they_start() {
    let tmp = crate::common::tempdir().unwrap();
    // A truncated Gaussian far wider than its window, or not a number: refused at once.
    for std in ["1e-1", "nan", "-1e-5"] {
        let scene = derived(
            "settle-small",
            tmp.path(),
            &[("distribution", &format!("\"gaussian\"\ndiameter_std = {std}"))],
        );
        refused_in(
            None,
            30,
            &["check", scene.to_str().unwrap()],
            &["generate.diameter_std"],
        );
    }
    // A table of 1e10 rows: refused before writing, naming --step.
    let run = tmp.path().join("run");
    fake_run(&run, "1e6");
    let out = tmp.path().join("t.csv");
    refused_in(
        None,
        30,
        &[
            "side-by-side",
            run.to_str().unwrap(),
            "--step",
            "1e-12",
            "-o",
            out.to_str().unwrap(),
        ],
        &["--step", "rows"],
    );
    assert!(!out.exists());
}

#[test]
fn input_is_strict_and_no_wrong_result_passes_silently() {
    let tmp = crate::common::tempdir().unwrap();
    let d = tmp.path();
    let check = |scene: &Path, needles: &[&str]| refused(&["check", scene.to_str().unwrap()], needles);
    // A vector of four numbers is not cut to three.
    let s = derived("settle-small", d, &[("gravity", "[0.0, 0.0, 0.0, -9.81]")]);
    check(&s, &["simulation.gravity", "three"]);
    // A step longer than the whole run.
    let s = derived("settle-small", d, &[("duration", "1e-9")]);
    check(&s, &["simulation.duration", "time step"]);
    // A step longer than a triaxial stage (a shear of 1e-9 lasts 7e-11 s here).
    let s = derived(
        "dense-1mpa-small",
        d,
        &[("axial_strain", "1e-9"), ("output_strain", "1e-9")],
    );
    check(
        &s,
        &[
            "triaxial.axial_strain",
            "at least one time step",
            "simulation.dt_factor",
        ],
    );
    // A spin whose energy is not a number.
    let s = with_tail(
        "settle-small",
        d,
        "[[particles]]\nposition = [0.0, 0.0, 0.002]\nradius = 3e-4\nmaterial = \"sand\"\nangular_velocity = [1e300, 0.0, 0.0]\n",
    );
    check(&s, &["particles[0].angular_velocity"]);
    // A name that is both a preset and a file here.
    std::fs::write(d.join("settle-small"), "name = \"x\"\n").unwrap();
    refused_in(
        Some(d),
        30,
        &["check", "settle-small"],
        &["both a preset and a file", "./settle-small"],
    );
    // A deck that its code cannot express is refused when written, by name.
    for (key, value, needle) in [
        ("local", "0.0\nnormal_gamma = 100.0\nno_tension = false", "ViscElPhys"),
        ("stiffness_rule", "\"ball\"\nshear_rotation = \"project\"", "ScGeom"),
    ] {
        let s = derived("dense-1mpa-small", d, &[(key, value)]);
        let out = d.join(format!("deck-{key}"));
        refused(
            &["deck", "yade", s.to_str().unwrap(), "-o", out.to_str().unwrap()],
            &[needle],
        );
        assert!(!out.join("deck.py").exists());
    }
    // Not a number in a run's series is named, never copied into a table.
    let run = d.join("nan-run");
    fake_run(&run, "NaN");
    let out = d.join("nan.csv");
    refused(
        &["side-by-side", run.to_str().unwrap(), "-o", out.to_str().unwrap()],
        &["q is not a finite number"],
    );
    // A comparison with nothing to compare is a failure, not "all checks hold".
    let one = crate::common::default_scene_run();
    let cmp = d.join("cmp");
    let o = hydem(300)
        .args(["compare", "--runs", one.to_str().unwrap(), "-o", cmp.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("nothing to compare"), "{err}");
}

#[test]
fn the_final_state_is_guarded_as_every_row_is() {
    let tmp = crate::common::tempdir().unwrap();
    // A platen driven through the grains at 50 m/s, in a run shorter than one output
    // interval: only its first and its final state are checked.
    let s = derived(
        "settle-small",
        tmp.path(),
        &[("duration", "2e-4"), ("output_interval", "1000000")],
    );
    let text = std::fs::read_to_string(&s).unwrap();
    std::fs::write(
        &s,
        text + "\n[[walls]]\ntype = \"plane\"\nname = \"top\"\npoint = [0.0, 0.0, 8.0e-3]\nnormal = [0.0, 0.0, -1.0]\n\
                velocity = [0.0, 0.0, -50.0]\nmaterial = \"steel\"\n",
    )
    .unwrap();
    let out = tmp.path().join("out");
    let err = refused(
        &["run", s.to_str().unwrap(), "-o", out.to_str().unwrap(), "-q"],
        &["guard at step"],
    );
    assert!(!out.join("summary.json").exists(), "{err}");
}

#[test]
fn a_file_for_a_directory_and_an_unreadable_summary_are_named() {
    let tmp = crate::common::tempdir().unwrap();
    let file = tmp.path().join("afile");
    std::fs::write(&file, "x").unwrap();
    refused(
        &["run", "settle-small", "-o", file.to_str().unwrap()],
        &["is a file, not a directory"],
    );
    let dir = tmp.path().join("cut");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("summary.json"), "").unwrap();
    refused(
        &["run", "settle-small", "-o", dir.to_str().unwrap()],
        &["unreadable summary.json", "--force"],
    );
    // A guard names the setting behind it where one stands out, not only the particle.
    let s = derived(
        "settle-small",
        tmp.path(),
        &[("duration", "0.002"), ("gravity", "[0.0, 0.0, -1.0e9]")],
    );
    let out = tmp.path().join("heavy");
    refused(
        &["run", s.to_str().unwrap(), "-o", out.to_str().unwrap(), "-q"],
        &["guard at step", "likely cause: simulation.gravity"],
    );
}
