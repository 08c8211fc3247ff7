//! Cross-code tests with YADE and LIGGGHTS themselves. The codes are installed by
//! `ci/install-references.sh` when absent (called here, so `cargo test --release` sets
//! up a fresh machine). When they cannot be installed: under CI (`CI=true`) the tests
//! fail; elsewhere they say loudly that they were skipped.
//!
//! 1. The two-body checks of `hydem verify` in all three codes, each within the Rust
//!    check's tolerance of the analytical value (0.5%).
//! 2. `dense-1mpa-small-xc` (304 grains) from one Rust preparation, consolidated and
//!    sheared by each code. Tolerances, with their reasons:
//!    - each code's consolidation ends with both stresses within 1% of sigma'o (the
//!      protocol's criterion) and holds sigma_r within 2% RMS during shear (issue 3's
//!      criterion for the Rust servo, the same law here);
//!    - porosity after consolidation within 0.005 of the Rust run (same packing, same
//!      servo law and stopping test; measured: LIGGGHTS 0.0000);
//!    - void ratio within 0.02 of the Rust run at eps_a = 1, 5, 10 and 20% (granular shear
//!      is chaotic and this specimen is small; two codes on a 1,020-grain packing agreed
//!      within 0.01, and here LIGGGHTS is within 0.009);
//!    - mean q over eps_a in [2%, 20%] within 10% of the Rust run (pointwise q differs by
//!      up to 15-20% between codes after the first percent of strain, the mean much less:
//!      see the measured figures in the README).

mod common;

use common::hydem;
use std::path::Path;
use std::sync::OnceLock;

/// Whether both codes are usable; installs them when absent.
fn codes_available() -> bool {
    static READY: OnceLock<Result<(), String>> = OnceLock::new();
    let r = READY.get_or_init(|| {
        let have = |exe: &str| {
            std::process::Command::new("sh")
                .args(["-c", &format!("command -v {exe}")])
                .output()
                .is_ok_and(|o| o.status.success())
        };
        if have("yade") && have("liggghts") {
            return Ok(());
        }
        let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("ci/install-references.sh");
        let st = std::process::Command::new("bash").arg(&script).status();
        match st {
            Ok(s) if s.success() && have("yade") && have("liggghts") => Ok(()),
            Ok(s) => Err(format!("{} exited with {s}", script.display())),
            Err(e) => Err(format!("cannot run {}: {e}", script.display())),
        }
    });
    match r {
        Ok(()) => true,
        Err(why) => {
            if std::env::var("CI").is_ok_and(|v| v == "true") {
                panic!("CI=true and the reference codes are missing: {why}");
            }
            eprintln!("SKIPPED: YADE/LIGGGHTS not available ({why}); run ci/install-references.sh");
            false
        }
    }
}

#[test]
fn two_body_checks_agree_in_all_three_codes() {
    if !codes_available() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let a = hydem(900)
        .args(["verify", "--codes", "rust,yade,liggghts", "-o"])
        .arg(tmp.path())
        .assert()
        .success();
    let out = String::from_utf8_lossy(&a.get_output().stdout).to_string();
    assert!(out.contains("all 11 rows within tolerance in every code"), "{out}");
    let rows: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(tmp.path().join("verify.json")).unwrap()).unwrap();
    assert_eq!(rows.as_array().unwrap().len(), 11);
}

struct Shear {
    eps_a: Vec<f64>,
    q: Vec<f64>,
    e: Vec<f64>,
    sigma_r: Vec<f64>,
}

fn shear_rows(dir: &Path) -> Shear {
    let text = std::fs::read_to_string(dir.join("series.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (st, ea, q, e, sr) = (col("stage"), col("eps_a"), col("q"), col("void_ratio"), col("sigma_r"));
    let mut s = Shear {
        eps_a: vec![],
        q: vec![],
        e: vec![],
        sigma_r: vec![],
    };
    for l in lines {
        let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap_or(f64::NAN)).collect();
        if v[st] == 2.0 {
            s.eps_a.push(v[ea]);
            s.q.push(v[q]);
            s.e.push(v[e]);
            s.sigma_r.push(v[sr]);
        }
    }
    s
}

/// Linear interpolation of `y` at `x0` along increasing `x`.
fn at(x: &[f64], y: &[f64], x0: f64) -> f64 {
    for k in 1..x.len() {
        if x[k - 1] <= x0 && x0 <= x[k] {
            let f = if x[k] > x[k - 1] {
                (x0 - x[k - 1]) / (x[k] - x[k - 1])
            } else {
                0.0
            };
            return y[k - 1] + f * (y[k] - y[k - 1]);
        }
    }
    f64::NAN
}

/// Mean of the piecewise-linear curve over [a, b].
fn mean_over(x: &[f64], y: &[f64], a: f64, b: f64) -> f64 {
    let n = 400;
    (0..n)
        .map(|i| at(x, y, a + (b - a) * (i as f64 + 0.5) / n as f64))
        .sum::<f64>()
        / n as f64
}

#[test]
fn small_dense_triaxial_agrees_across_codes() {
    if !codes_available() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let rust = tmp.path().join("rust");
    hydem(600)
        .args(["run", "dense-1mpa-small-xc", "-q", "-o"])
        .arg(&rust)
        .assert()
        .success();
    // The two reference codes in parallel, from the Rust run's prepared specimen.
    let runs: Vec<_> = ["yade", "liggghts"]
        .into_iter()
        .map(|code| {
            let out = tmp.path().join(code);
            let rust = rust.clone();
            std::thread::spawn(move || {
                hydem(1800)
                    .args(["reference", "run", code, "dense-1mpa-small-xc", "--prepared"])
                    .arg(&rust)
                    .arg("-o")
                    .arg(&out)
                    .assert()
                    .success();
                (code, out)
            })
        })
        .collect();
    let summary = |d: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap()
    };
    let r = shear_rows(&rust);
    let rs = summary(&rust);
    let n_rust = rs["porosity_consolidated"].as_f64().unwrap();
    let q_rust = mean_over(&r.eps_a, &r.q, 0.02, 0.2);
    for h in runs {
        let (code, dir) = h.join().unwrap();
        let s = summary(&dir);
        let c = shear_rows(&dir);
        for (k, name) in [(0, "sigma_a"), (1, "sigma_r")] {
            let v = s["consolidated_stresses"][k].as_f64().unwrap();
            assert!((v / 1e6 - 1.0).abs() < 0.01, "{code}: {name} after consolidation {v}");
        }
        let rms = (c.sigma_r.iter().map(|s| (s / 1e6 - 1.0).powi(2)).sum::<f64>() / c.sigma_r.len() as f64).sqrt();
        assert!(rms < 0.02, "{code}: sigma_r RMS {rms} during shear");
        let n = s["porosity_consolidated"].as_f64().unwrap();
        assert!(
            (n - n_rust).abs() < 0.005,
            "{code}: porosity {n} after consolidation, Rust {n_rust}"
        );
        for eps in [0.01f64, 0.05, 0.1, 0.2] {
            let (ec, er) = (
                at(&c.eps_a, &c.e, eps.min(c.eps_a[c.eps_a.len() - 1])),
                at(&r.eps_a, &r.e, eps),
            );
            assert!((ec - er).abs() < 0.02, "{code}: e {ec} at eps_a {eps}, Rust {er}");
        }
        let q = mean_over(&c.eps_a, &c.q, 0.02, 0.2);
        assert!(
            (q / q_rust - 1.0).abs() < 0.1,
            "{code}: mean q {q} over 2-20%, Rust {q_rust}"
        );
    }
}
