//! The triaxial protocol on the `-small` presets, end to end through the CLI, checked
//! against expectations that do not come from the code's own output:
//! - consolidation ends with both wall stresses within 1% of sigma'o (the protocol's
//!   stated criterion, read back from the series);
//! - during shear the servo holds sigma_r within 2% RMS of sigma_c;
//! - at the end of consolidation (static equilibrium) the Love-Weber mean stress from
//!   the contacts agrees with the wall stresses within 3% (two independent routes to
//!   the same stress: contact forces and branch vectors, against wall forces and areas);
//! - both specimens are prepared at their target porosity within 0.005;
//! - the loose specimen contracts (eps_v > 0 and e falls during shear); the dense one
//!   peaks early, softens (peak above 1.15 times the end-of-test q) and dilates;
//! - critical state is unique: the dense and the loose specimen, whose void ratios
//!   differ by more than 0.1 after consolidation, end within 0.03 of each other at
//!   about the same p' (measured: 0.004 apart, from 0.69 and 0.89).
//!
//! Open (issue 3), in the ignored test at the end: q and e level off by 20% strain by
//! the criterion of `analysis::metrics` (change along the least-squares line over
//! eps_a >= 0.15 below 5% of q and 0.01 of e). Measured on three seeds of each
//! (docs/triaxial.md): the dense specimen levels off on the mean of the seeds (q change
//! -0.014, e change 0.007) but single runs fail on the 10-20% scatter of q; the loose one
//! still hardens at 20% (q change +0.138 +- 0.046 over the seeds, e flat).

use crate::common;

use common::hydem;

struct Row {
    stage: u8,
    eps_v: f64,
    sigma_a: f64,
    sigma_r: f64,
    p: f64,
    e: f64,
    lw_p: f64,
}

type Run = (Vec<Row>, serde_json::Value);

/// One run of each preset, shared by the tests of this file (they run in threads; a
/// second caller waits for the first run to finish). The dense one is the README's main
/// job (the default scene), run once for the whole suite.
fn run(preset: &str) -> &'static Run {
    use std::sync::OnceLock;
    static DENSE: OnceLock<Run> = OnceLock::new();
    static LOOSE: OnceLock<Run> = OnceLock::new();
    match preset {
        "dense-1mpa-small" => DENSE.get_or_init(|| run_once(preset)),
        "loose-1mpa-small" => LOOSE.get_or_init(|| run_once(preset)),
        _ => panic!("no cache for {preset}"),
    }
}

fn run_once(preset: &str) -> Run {
    let dir = common::tempdir().unwrap();
    let out = if preset == "dense-1mpa-small" {
        common::default_scene_run().to_path_buf()
    } else {
        let out = dir.path().join("run");
        hydem(600).args(["run", preset, "-o"]).arg(&out).assert().success();
        out
    };
    let text = std::fs::read_to_string(out.join("series.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (st, ev, sa, sr, p, e, lw) = (
        col("stage"),
        col("eps_v"),
        col("sigma_a"),
        col("sigma_r"),
        col("p"),
        col("void_ratio"),
        col("lw_p"),
    );
    let rows = lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            Row {
                stage: v[st] as u8,
                eps_v: v[ev],
                sigma_a: v[sa],
                sigma_r: v[sr],
                p: v[p],
                e: v[e],
                lw_p: v[lw],
            }
        })
        .collect();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    (rows, summary)
}

fn check_common(preset: &str, rows: &[Row], summary: &serde_json::Value, rms_limit: Option<f64>) {
    let target = 1e6;
    let consolidated = rows.iter().rev().find(|r| r.stage == 1).expect("a consolidation row");
    for (name, s) in [("sigma_a", consolidated.sigma_a), ("sigma_r", consolidated.sigma_r)] {
        assert!(
            (s / target - 1.0).abs() < 0.01,
            "{preset}: {name} = {s} Pa after consolidation"
        );
    }
    let lw = consolidated.lw_p / consolidated.p - 1.0;
    assert!(
        lw.abs() < 0.03,
        "{preset}: Love-Weber p differs from the wall p by {lw:.4}"
    );
    let shear: Vec<&Row> = rows.iter().filter(|r| r.stage == 2).collect();
    assert!(shear.len() > 20, "{preset}: {} shear rows", shear.len());
    let rms = (shear.iter().map(|r| (r.sigma_r / target - 1.0).powi(2)).sum::<f64>() / shear.len() as f64).sqrt();
    if let Some(limit) = rms_limit {
        assert!(rms < limit, "{preset}: sigma_r RMS deviation {rms:.4} during shear");
    }
    let m = &summary["metrics"];
    assert!(m.is_object(), "{preset}: no metrics: {}", summary["metrics_error"]);
}

#[test]
fn loose_small_consolidates_holds_the_confinement_and_contracts() {
    let (rows, summary) = run("loose-1mpa-small");
    check_common("loose-1mpa-small", rows, summary, Some(0.02));
    // The radius expansion reaches the target porosity within 0.005.
    let n = summary["porosity_prepared"].as_f64().unwrap();
    assert!((n - 0.532).abs() < 0.005, "loose: prepared porosity {n}");
    let shear: Vec<&Row> = rows.iter().filter(|r| r.stage == 2).collect();
    let (first, last) = (shear[0], shear[shear.len() - 1]);
    assert!(
        last.eps_v > 0.01,
        "loose specimen should contract: eps_v = {}",
        last.eps_v
    );
    assert!(last.e < first.e, "loose specimen: e {} -> {}", first.e, last.e);
}

#[test]
fn dense_small_consolidates_peaks_softens_and_dilates() {
    let (rows, summary) = run("dense-1mpa-small");
    check_common("dense-1mpa-small", rows, summary, Some(0.02));
    let n = summary["porosity_prepared"].as_f64().unwrap();
    assert!((n - 0.402).abs() < 0.005, "dense: prepared porosity {n}");
    // Dense: a peak well above the end-of-test strength (softening) and dilation.
    let m = &summary["metrics"];
    let (peak, q_cs) = (m["peak_q"].as_f64().unwrap(), m["q_cs"].as_f64().unwrap());
    assert!(
        peak > 1.15 * q_cs,
        "dense specimen should soften: peak {peak}, end {q_cs}"
    );
    assert!(m["eps_a_at_peak"].as_f64().unwrap() < 0.1, "dense peak late: {m}");
    let shear: Vec<&Row> = rows.iter().filter(|r| r.stage == 2).collect();
    let last = shear[shear.len() - 1];
    assert!(
        last.eps_v < -0.01,
        "dense specimen should dilate: eps_v = {}",
        last.eps_v
    );
    assert!(m["max_dilatancy"].as_f64().unwrap() > 0.1, "dense: max dilatancy {m}");
}

#[test]
fn dense_and_loose_reach_the_same_critical_void_ratio() {
    let void_ratios = |preset: &str| {
        let (rows, summary) = run(preset);
        let consolidated = rows.iter().rev().find(|r| r.stage == 1).unwrap().e;
        let m = &summary["metrics"];
        (consolidated, m["e_cs"].as_f64().unwrap(), m["p_cs"].as_f64().unwrap())
    };
    let (dense0, dense_cs, dense_p) = void_ratios("dense-1mpa-small");
    let (loose0, loose_cs, loose_p) = void_ratios("loose-1mpa-small");
    assert!(
        loose0 - dense0 > 0.1,
        "not a dense and a loose specimen: e {dense0}, {loose0}"
    );
    // Same p' within 10% (so the CSL's slope in e-log p' cannot account for 0.03).
    assert!(
        (dense_p / loose_p - 1.0).abs() < 0.1,
        "p' at the end: {dense_p}, {loose_p}"
    );
    assert!(
        (dense_cs - loose_cs).abs() < 0.03,
        "critical void ratios differ: dense {dense0} -> {dense_cs}, loose {loose0} -> {loose_cs}"
    );
}

/// The acceptance point of issue 3 that does not hold yet; run with `--ignored`.
#[test]
#[ignore = "open in issue 3: the loose specimen still hardens at 20%; single runs fail on the scatter of q"]
fn open_points_of_issue_3() {
    for preset in ["dense-1mpa-small", "loose-1mpa-small"] {
        let (_, summary) = run(preset);
        assert_eq!(
            summary["metrics"]["cs_steady"], true,
            "{preset}: q and e do not level off: {}",
            summary["metrics"]
        );
    }
}
