//! `hydem calibrate` on a small version of the study (two readings, the loose
//! specimens at 0.1 and 1 MPa, one seed; about a minute): the table's shape, the
//! ranking, the figures, a rerun that skips the finished runs, and one physical trend
//! that the study rests on: softer contacts give a steeper critical state line in
//! e-log p' (lambda grows as kn falls).

use crate::common::hydem;

#[test]
fn a_small_calibration_tabulates_every_number_and_lambda_grows_as_kn_falls() {
    let tmp = crate::common::tempdir().unwrap();
    let out = tmp.path().join("cal");
    let args = [
        "calibrate",
        "--readings",
        "kn-1e5,literal",
        "--seeds",
        "1",
        "--only",
        "loose-100kpa,loose-1mpa",
        "-j",
        "2",
        "-o",
        out.to_str().unwrap(),
    ];
    let o = hydem(1800).args(args).output().unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains("best by the criterion"), "{stdout}");
    let table: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("calibrate-table.json")).unwrap()).unwrap();
    let numbers = table["numbers"].as_array().unwrap();
    assert_eq!(numbers.len(), 10, "the ten published hydrate-free numbers");
    let rows = table["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2 * 12, "two readings in twelve variants");
    for r in rows {
        assert_eq!(r["cells"].as_array().unwrap().len(), 10);
        assert_eq!(r["runs"], serde_json::json!([2, 2]), "{r}");
    }
    let lambda = |reading: &str| {
        let r = rows
            .iter()
            .find(|r| r["reading"] == reading && r["variant"] == "whole/origin/raw")
            .unwrap();
        assert_eq!(numbers[2]["what"], "hydrate-free lambda (log10)");
        r["cells"][2]["mean"].as_f64().unwrap()
    };
    let (soft, stiff) = (lambda("kn-1e5"), lambda("literal"));
    println!("lambda: kn 1e5 {soft}, kn 1e7 {stiff}");
    assert!(
        soft > stiff + 0.02,
        "lambda at kn 1e5 ({soft}) not above kn 1e7 ({stiff})"
    );
    let md = std::fs::read_to_string(out.join("calibrate.md")).unwrap();
    assert!(md.contains("| kn-1e5 |") && md.contains("| literal |"), "{md}");
    assert!(out.join("figures").join("number-03.svg").is_file());
    // A rerun skips every finished run.
    let o = hydem(120).args(args).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success() && err.matches("finished before, skipped").count() == 4,
        "{err}"
    );
}
