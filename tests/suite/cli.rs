//! The command line: help, the default run, `verify`, the preset commands and their
//! errors.

use crate::common;

use common::{hydem, one_line_error_problem, read_series, read_summary};

const SUBCOMMANDS: &[&[&str]] = &[
    &["run"],
    &["verify"],
    &["scene"],
    &["scene", "list"],
    &["scene", "show"],
    &["check"],
];

#[test]
fn help_exits_zero() {
    hydem(30).arg("--help").assert().success().stdout_has("Usage");
    for cmd in SUBCOMMANDS {
        let out = hydem(30).args(*cmd).arg("--help").assert().success();
        let stdout = String::from_utf8_lossy(&out.get_output().stdout).to_string();
        assert!(
            stdout.contains("Usage"),
            "`hydem {} --help` printed: {stdout}",
            cmd.join(" ")
        );
    }
    hydem(30)
        .arg("--version")
        .assert()
        .success()
        .stdout_has(env!("CARGO_PKG_VERSION"));
}

/// `hydem run` with no scene runs the default preset: the README's main command is
/// that run (`cargo run --release -- run`), made once for the suite.
#[test]
fn run_without_a_scene_runs_the_default_preset() {
    let out = common::default_scene_run();
    let s = read_summary(&out.join("summary.json"));
    // The main job is a triaxial test on the small dense specimen.
    assert_eq!(s["scene"], "dense-1mpa-small");
    assert!(s["particles"].as_u64().unwrap() > 200);
    assert!(s["metrics"]["peak_q"].as_f64().unwrap() > 0.0);
    assert!(s["steps"].as_u64().unwrap() > 0);
    let (header, rows) = read_series(&out.join("series.csv"));
    assert!(header.len() > 10 && rows.len() >= 2, "{header:?}");
}

#[test]
fn verify_passes() {
    let a = hydem(120).arg("verify").assert().success();
    let out = String::from_utf8_lossy(&a.get_output().stdout).to_string();
    // "all N checks within tolerance", N a number.
    assert!(
        out.lines().any(|l| l
            .strip_prefix("all ")
            .and_then(|r| r.strip_suffix(" checks within tolerance"))
            .is_some_and(|n| n.parse::<usize>().is_ok())),
        "{out}"
    );
}

#[test]
fn scene_list_and_show() {
    hydem(30)
        .args(["scene", "list"])
        .assert()
        .success()
        .stdout_has("settle-small");
    let out = hydem(30).args(["scene", "show", "settle-small"]).assert().success();
    let text = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    let value: toml::Value = toml::from_str(&text).expect("`scene show` prints TOML");
    assert_eq!(value["name"].as_str(), Some("settle-small"));
    hydem::compile::scene::parse(&text, "scene show settle-small").expect("a valid scene");
}

/// A failure that must be a one-line message containing `needle`.
fn assert_one_line_error(args: &[&str], needle: &str) {
    let o = hydem(30).args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "`hydem {}` succeeded", args.join(" "));
    if let Some(p) = one_line_error_problem(&stderr) {
        panic!("`hydem {}`: {p}", args.join(" "));
    }
    assert!(
        stderr.contains(needle),
        "`hydem {}`: stderr lacks `{needle}`: {stderr}",
        args.join(" ")
    );
}

#[test]
fn unknown_preset_is_a_one_line_error() {
    assert_one_line_error(&["scene", "show", "no-such-preset"], "no-such-preset");
    assert_one_line_error(&["check", "no-such-preset"], "no-such-preset");
    let tmp = common::tempdir().unwrap();
    let out = tmp.path().join("o");
    assert_one_line_error(
        &["run", "no-such-preset", "-o", out.to_str().unwrap()],
        "no-such-preset",
    );
}

#[test]
fn unwritable_output_directory_is_a_one_line_error() {
    let tmp = common::tempdir().unwrap();
    let file = tmp.path().join("a-file");
    std::fs::write(&file, b"not a directory").unwrap();
    let scene = common::scenes("good").join("two-spheres.toml");
    assert_one_line_error(
        &["run", scene.to_str().unwrap(), "-o", file.to_str().unwrap()],
        "a-file",
    );
}

/// `hydem calibrate --list | head -1` (about 80 KB of lines, more than a pipe holds):
/// the reader leaves after one line; hydem stops quietly (no "Broken pipe" panic).
#[test]
fn a_list_into_a_closed_pipe_stops_quietly() {
    use std::io::{BufRead, BufReader};
    use std::process::Stdio;
    let tmp = common::tempdir().unwrap();
    let mut child = std::process::Command::new(common::hydem_bin())
        .args([
            "calibrate",
            "--readings",
            "kn-1e5,kn-2e5,kn-3e5,kn-4e5,kn-5e5,kn-6e5,kn-7e5,kn-8e5,kn-9e5,kn-1e6",
            "--seeds",
            "20",
            "--list",
            "-o",
        ])
        .arg(tmp.path().join("cal"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    assert!(first.contains("kn-1e5--free-"), "{first}");
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success() && !stderr.contains("panicked"), "{stderr}");
}
