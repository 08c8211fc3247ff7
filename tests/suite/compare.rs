//! `hydem compare` and `hydem sweep` without the reference codes: bad input, and the
//! error-against-run-time sweep in the Rust solver (the three-code comparison is in
//! `reference_codes.rs`).

use crate::common;

use common::hydem;

#[test]
fn compare_refuses_bad_arguments_with_the_field_named() {
    let tmp = common::tempdir().unwrap();
    let out = tmp.path().join("r");
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec![], "nothing to compare"),
        (
            vec!["dense-1mpa-small-xc".into(), "--perturbation".into(), "1".into()],
            "--perturbation",
        ),
        (
            vec!["dense-1mpa-small-xc".into(), "--codes".into(), "rust,abaqus".into()],
            "abaqus",
        ),
        (
            vec![
                "dense-1mpa-small-xc".into(),
                "--codes".into(),
                "yade".into(),
                "--codes".into(),
                "liggghts".into(),
            ],
            "rust",
        ),
        (
            vec!["dense-1mpa-small-xc".into(), "--codes".into(), "yade".into()],
            "needs rust",
        ),
        (vec!["settle-small".into()], "not a triaxial scene"),
    ];
    for (args, expect) in cases {
        let o = hydem(60)
            .arg("compare")
            .args(&args)
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(expect) && !err.contains("panicked"), "{args:?}: {err}");
    }
    // A tolerance file with a negative tolerance names the field and the range.
    let text = String::from_utf8(
        hydem(10)
            .args(["compare", "--print-tolerances"])
            .output()
            .unwrap()
            .stdout,
    )
    .unwrap();
    let bad = tmp.path().join("t.toml");
    std::fs::write(&bad, text.replacen("rel = 0.05", "rel = -0.05", 1)).unwrap();
    let o = hydem(60)
        .args(["compare", "dense-1mpa-small-xc", "--tolerances"])
        .arg(&bad)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("`peak_q.rel` = -0.05") && err.contains(">= 0"), "{err}");
}

#[test]
fn the_rust_sweep_reports_every_setting_with_errors_and_a_floor() {
    let tmp = common::tempdir().unwrap();
    let out = tmp.path().join("sweep");
    let o = hydem(1200)
        .args(["sweep", "dense-1mpa-small-xc", "--codes", "rust", "-j", "2", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    let points = json["points"].as_array().unwrap();
    assert_eq!(points.len(), 7, "{stdout}");
    // The reference is the finest Rust run: its own error is zero, the others' are not.
    assert_eq!(points[0]["setting"], "dt0.10-I2.5e-4");
    assert_eq!(points[0]["error_vs_rust"][0].as_f64(), Some(0.0));
    assert!(points[1..]
        .iter()
        .all(|p| p["error_vs_rust"][0].as_f64().unwrap() != 0.0));
    // Coarser settings cost less: the coarsest runs in under half the finest's steps.
    let steps = |i: usize| points[i]["steps"].as_u64().unwrap();
    assert!(steps(6) * 2 < steps(0), "steps {} and {}", steps(6), steps(0));
    assert!(json["floor"][0].as_array().unwrap().len() == 3, "{}", json["floor"]);
    for f in ["sweep.md", "sweep-error-time.svg", "sweep-error-time.png"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    assert!(
        stdout.contains("Chaos floor") && stdout.contains("Cheapest setting"),
        "{stdout}"
    );
}

#[test]
fn replicas_from_seeds_are_specimens_of_their_own() {
    let tmp = common::tempdir().unwrap();
    let out = tmp.path().join("seeds");
    let o = hydem(600)
        .args(["compare", "dense-1mpa-small-xc", "--codes", "rust", "--replicas", "2"])
        .args(["-j", "2", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    // One code: the runs and the report are made, but with no second code there is no
    // check, and nothing to compare is a failure (exit 2), never "all checks hold".
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("nothing to compare"), "{err}");
    let runs = out.join("runs").join("dense-1mpa-small-xc");
    let specimen = |k: usize| std::fs::read_to_string(runs.join(format!("specimen-r{k}/prepared.csv"))).unwrap();
    assert_ne!(specimen(0), specimen(1), "the two seeds gave the same specimen");
    // Each Rust run starts from its own specimen, and says so in its prepared.csv.
    for k in 0..2 {
        let passed_on = std::fs::read_to_string(runs.join(format!("rust-r{k}/prepared.csv"))).unwrap();
        assert_eq!(passed_on, specimen(k), "replica {k}");
    }
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("from seeds (replica k: the scene's seed + k"), "{md}");
}

/// The power test's small form (the benchmark, `hydem-power` with 10 sets of 8
/// specimens, is in docs/compare.md, "The power test"): one set of four specimens of
/// `dense-1mpa-small-xc` (seeds 1-4), hydem against hydem with the grains' friction
/// times 0.62 and times 0.94. Measured over the benchmark's 80 specimens, these move E50
/// by -0.88 and -0.10 tolerances (on these four: -0.81 and -0.10). Judged by the
/// comparator's rule, paired: the full bias must be flagged and the tenth must not.
/// The full bias must be between half a tolerance and a little over one: a larger one
/// would be caught by any rule. Fixed seeds, so the outcome is deterministic; a rule
/// that lost its power (or flagged negligible differences) fails here.
#[test]
fn a_planted_bias_near_one_tolerance_is_caught_and_one_of_a_tenth_is_not() {
    let tmp = common::tempdir().unwrap();
    let out = tmp.path().join("power");
    let o = common::Cmd::new(env!("CARGO_BIN_EXE_hydem-power"), 900)
        .args(["dense-1mpa-small-xc", "--metric", "e50", "--knob", "friction"])
        .args(["--full", "0.62", "--tenth", "0.94", "--sets", "1", "--specimens", "4"])
        .args(["-j", "2", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("power-test.json")).unwrap()).unwrap();
    assert_eq!(json["problems"].as_array().map(Vec::len), Some(0), "{stdout}");
    let sets = json["sets"].as_array().unwrap();
    assert_eq!(sets.len(), 1, "{stdout}");
    let shift = json["full_shift"].as_f64().unwrap() / json["tolerance"].as_f64().unwrap();
    assert!(
        (-1.15..=-0.5).contains(&shift),
        "the full bias moved E50 by {shift} tolerances: {stdout}"
    );
    assert_eq!(
        sets[0]["full"]["pass"], false,
        "the full bias was not flagged: {stdout}"
    );
    assert_eq!(sets[0]["tenth"]["pass"], true, "the tenth was flagged: {stdout}");
}
