//! Plots and the CSL on hand-made run directories (series.csv and summary.json written
//! here with known numbers, no simulation): the files exist, the SVGs are well-formed XML
//! naming the series and the axes, the PNGs are PNGs of the requested size, and the CSL
//! of exact synthetic critical states comes back to 1e-9.
//!
//! `HYDEM_KEEP_PLOTS=DIR cargo test --release --test plots` writes the run directories
//! and the plots under DIR instead of a temporary directory, to look at them.

use hydem::record::csl::{csl, CslError};
use hydem::record::plot::{triaxial_plots, Chart, PlotError, Series, DEFAULT_HEIGHT, DEFAULT_WIDTH};
use hydem::study::run::TRIAXIAL_COLUMNS;
use resvg::tiny_skia::Pixmap;
use resvg::usvg::roxmltree;
use std::path::{Path, PathBuf};

/// A temporary directory, or `$HYDEM_KEEP_PLOTS/<name>` (kept) when that is set.
fn workdir(name: &str) -> (Option<crate::common::TempDir>, PathBuf) {
    match std::env::var_os("HYDEM_KEEP_PLOTS") {
        Some(d) => {
            let p = PathBuf::from(d).join(name);
            std::fs::create_dir_all(&p).unwrap();
            (None, p)
        }
        None => {
            let t = crate::common::tempdir().unwrap();
            let p = t.path().to_path_buf();
            (Some(t), p)
        }
    }
}

/// Width and height from a PNG's IHDR chunk, after checking the signature.
fn png_size(path: &Path) -> (u32, u32) {
    let b = std::fs::read(path).unwrap();
    assert!(b.len() > 24, "{}: {} bytes", path.display(), b.len());
    assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "{}: not a PNG", path.display());
    assert_eq!(&b[12..16], b"IHDR");
    let be = |s: &[u8]| u32::from_be_bytes([s[0], s[1], s[2], s[3]]);
    let ihdr = (be(&b[16..20]), be(&b[20..24]));
    // And it decodes (tiny-skia's decoder, which resvg brings) to the same size.
    let pm = Pixmap::decode_png(&b).unwrap();
    assert_eq!((pm.width(), pm.height()), ihdr);
    // Not blank: the frame at least is dark.
    assert!(pm.pixels().iter().any(|p| p.red() < 100), "{}: blank", path.display());
    ihdr
}

/// The SVG parsed as XML, with all its text content joined.
fn svg_text(path: &Path) -> String {
    let s = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&s).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    doc.descendants()
        .filter(|n| n.is_text())
        .filter_map(|n| n.text())
        .collect::<Vec<_>>()
        .join("\n")
}

/// A triaxial series: 3 preparation, 2 consolidation and `n` shear rows with
/// q = 2 MPa eps/(0.01 + eps), eps_v = 0.5 eps - 5 eps^2, e = 0.6 + 0.5 eps, and one
/// shear row of NaN (as `triaxial_row` writes when the state cannot be measured).
fn write_series(dir: &Path, n: usize) {
    let mut s = TRIAXIAL_COLUMNS.join(",") + "\n";
    let col = |name: &str| TRIAXIAL_COLUMNS.iter().position(|c| *c == name).unwrap();
    let mut push = |stage: f64, eps: f64, q: f64, ev: f64, e: f64| {
        let mut row = vec![0.0; TRIAXIAL_COLUMNS.len()];
        row[col("stage")] = stage;
        row[col("eps_a")] = eps;
        row[col("eps_v")] = ev;
        row[col("q")] = q;
        row[col("lw_q")] = 0.98 * q;
        row[col("void_ratio")] = e;
        row[col("p")] = 1.0e6 + q / 3.0;
        let cells: Vec<String> = row.iter().map(|v| format!("{v:e}")).collect();
        s += &(cells.join(",") + "\n");
    };
    for k in 0..3 {
        push(0.0, 0.1 * k as f64, 5.0e6, 0.0, 0.9);
    }
    push(1.0, 0.2, 0.0, 0.0, 0.7);
    push(1.0, 0.25, 0.0, 0.0, 0.65);
    for i in 0..n {
        let eps = 0.2 * i as f64 / (n - 1) as f64;
        if i == n / 2 {
            push(2.0, f64::NAN, f64::NAN, f64::NAN, f64::NAN);
        }
        push(
            2.0,
            eps,
            2.0e6 * eps / (0.01 + eps),
            0.5 * eps - 5.0 * eps * eps,
            0.6 + 0.5 * eps,
        );
    }
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join("series.csv"), s).unwrap();
}

/// A summary.json with a critical state (p, q, e), or without metrics.
fn write_summary(dir: &Path, scene: &str, cs: Option<(f64, f64, f64)>) {
    let metrics = match cs {
        Some((p, q, e)) => serde_json::json!({
            "peak_q": 1.9e6, "eps_a_at_peak": 0.19, "q_cs": q, "p_cs": p, "e_cs": e,
            "cs_steady": true, "cs_q_change": 0.01, "cs_e_change": 0.001, "cs_samples": 20,
            "e50": 1.0e8, "eps_a_50": 0.01, "max_dilatancy": 0.3, "eps_a_at_max_dilatancy": 0.05,
            "dilation_angle_deg": 8.6
        }),
        None => serde_json::Value::Null,
    };
    let error = match cs {
        Some(_) => serde_json::Value::Null,
        None => "2 sample(s) at eps_a >= cs_from = 0.15 (curve ends at eps_a = 0.151)".into(),
    };
    let v = serde_json::json!({
        // As `TriaxialSummary` writes it: the run's keys flattened into the top level.
        "scene": scene,
        "steps": 1000,
        "porosity_prepared": 0.45,
        "metrics": metrics,
        "metrics_error": error,
    });
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join("summary.json"), serde_json::to_string_pretty(&v).unwrap()).unwrap();
}

#[test]
fn triaxial_plots_of_a_run() {
    let (_tmp, root) = workdir("triaxial");
    let dir = root.join("dense-1mpa-small");
    write_series(&dir, 41);
    write_summary(&dir, "dense-1mpa-small", Some((1.2e6, 1.1e6, 0.7)));
    let files = triaxial_plots(&dir).unwrap();
    let names: Vec<String> = files
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        [
            "q.svg",
            "q.png",
            "void_ratio.svg",
            "void_ratio.png",
            "eps_v.svg",
            "eps_v.png"
        ]
    );
    for f in &files {
        assert!(f.starts_with(&dir) && f.is_file(), "{}", f.display());
    }
    let q = svg_text(&dir.join("q.svg"));
    for t in [
        "q (walls)",
        "q (contacts, Love-Weber)",
        "peak q (summary.json)",
        "deviatoric stress q (MPa)",
        "axial strain ε_a (%)",
        "dense-1mpa-small",
    ] {
        assert!(q.contains(t), "q.svg lacks `{t}`:\n{q}");
    }
    // Ticks in the plotted units: eps_a up to 20 %, q up to 1.9 MPa (not 1.9e6 Pa).
    assert!(q.lines().any(|l| l == "20"), "{q}");
    assert!(q.lines().any(|l| l == "2.0"), "{q}");
    let e = svg_text(&dir.join("void_ratio.svg"));
    assert!(e.contains("void ratio e (-)") && e.lines().any(|l| l == "e"), "{e}");
    let ev = svg_text(&dir.join("eps_v.svg"));
    assert!(
        ev.contains("volumetric strain ε_v (%), compression +") && ev.contains("ε_v"),
        "{ev}"
    );
    // Only the shear rows are drawn: 41 points plus the NaN row, which breaks the line.
    let svg = std::fs::read_to_string(dir.join("void_ratio.svg")).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let lines: Vec<usize> = doc
        .descendants()
        .filter(|n| n.has_tag_name("polyline"))
        .map(|n| n.attribute("points").unwrap().split_whitespace().count())
        .collect();
    assert_eq!(lines, [20, 21]);
    for stem in ["q", "void_ratio", "eps_v"] {
        assert_eq!(
            png_size(&dir.join(format!("{stem}.png"))),
            (DEFAULT_WIDTH, DEFAULT_HEIGHT)
        );
    }
    eprintln!("PNG text font: {:?}", hydem::record::plot::font_family());
}

#[test]
fn triaxial_plots_errors_name_the_file() {
    let tmp = crate::common::tempdir().unwrap();
    // No series.csv.
    let err = triaxial_plots(tmp.path()).unwrap_err();
    assert!(
        matches!(err, PlotError::Read { .. }) && err.to_string().contains("series.csv"),
        "{err}"
    );
    // Killed before shear: no stage-2 rows.
    let dir = tmp.path().join("killed");
    write_series(&dir, 2);
    let text = std::fs::read_to_string(dir.join("series.csv")).unwrap();
    let kept: Vec<&str> = text.lines().filter(|l| !l.starts_with("2e0")).collect();
    std::fs::write(dir.join("series.csv"), kept.join("\n") + "\n").unwrap();
    let err = triaxial_plots(&dir).unwrap_err();
    assert!(matches!(err, PlotError::NoShearRows { .. }), "{err}");
    assert!(
        err.to_string().contains("killed") && err.to_string().contains("stage 2"),
        "{err}"
    );
    // A column missing.
    std::fs::write(dir.join("series.csv"), "stage,eps_a,q\n2,0.1,5\n").unwrap();
    let err = triaxial_plots(&dir).unwrap_err();
    assert!(err.to_string().contains("`eps_v`"), "{err}");
    // A cell that is not a number.
    let mut s = TRIAXIAL_COLUMNS.join(",") + "\n";
    let mut row = vec!["0"; TRIAXIAL_COLUMNS.len()];
    row[0] = "2";
    s += &(row.join(",") + "\n");
    row[TRIAXIAL_COLUMNS.iter().position(|c| *c == "q").unwrap()] = "oops";
    s += &(row.join(",") + "\n");
    std::fs::write(dir.join("series.csv"), s).unwrap();
    let err = triaxial_plots(&dir).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("line 3") && msg.contains("`q`") && msg.contains("oops"),
        "{msg}"
    );
}

/// Exact points on q = M p and e = Gamma - lambda log10(p / 1 kPa).
const M: f64 = 0.984;
const GAMMA: f64 = 0.959;
const LAMBDA: f64 = 0.103;

fn exact_runs(root: &Path, ps: &[f64]) -> Vec<PathBuf> {
    ps.iter()
        .enumerate()
        .map(|(k, &p)| {
            let dir = root.join(format!("run-{k}"));
            write_summary(
                &dir,
                &format!("scene-{k}"),
                Some((p, M * p, GAMMA - LAMBDA * (p / 1e3).log10())),
            );
            dir
        })
        .collect()
}

#[test]
fn csl_recovers_an_exact_line() {
    let (_tmp, root) = workdir("csl");
    let mut runs = exact_runs(&root, &[1.0e5, 5.0e5, 1.0e6, 2.0e6]);
    let failed = root.join("run-too-short");
    write_summary(&failed, "too short", None);
    runs.insert(2, failed.clone());
    let out = root.join("csl");
    let report = csl(&runs, &out).unwrap();

    // csl.json: the fit, the points with their run dirs, the run without metrics.
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("csl.json")).unwrap()).unwrap();
    let f = |k: &str| v["fit"][k].as_f64().unwrap_or_else(|| panic!("fit.{k}: {}", v["fit"]));
    assert!((f("m") - M).abs() < 1e-9, "M {}", f("m"));
    assert!((f("lambda") - LAMBDA).abs() < 1e-9, "lambda {}", f("lambda"));
    assert!((f("gamma") - GAMMA).abs() < 1e-9, "Gamma {}", f("gamma"));
    assert!(f("m_err") < 1e-9 && f("lambda_err") < 1e-9 && f("gamma_err") < 1e-9);
    let phi = (3.0 * M / (6.0 + M)).asin().to_degrees();
    assert!((f("phi_cs_deg") - phi).abs() < 1e-9 && (f("coulomb_phi_deg") - phi).abs() < 1e-9);
    assert!(f("coulomb_c").abs() < 1e-9 * 2.0e6, "c {} Pa", f("coulomb_c"));
    assert_eq!(v["fit"]["n"], 4);
    let points = v["points"].as_array().unwrap();
    assert_eq!(points.len(), 4);
    for (pt, dir) in points.iter().zip(runs.iter().filter(|d| **d != failed)) {
        assert_eq!(pt["run_dir"].as_str().unwrap(), dir.to_str().unwrap());
        assert_eq!(pt["cs_steady"], true);
    }
    assert_eq!(points[0]["p"], 1.0e5);
    assert_eq!(points[0]["scene"], "scene-0");
    let skipped = v["skipped"].as_array().unwrap();
    assert_eq!(skipped.len(), 1);
    assert_eq!(skipped[0]["run_dir"].as_str().unwrap(), failed.to_str().unwrap());
    assert!(
        skipped[0]["reason"].as_str().unwrap().contains("cs_from"),
        "{}",
        skipped[0]
    );
    // The report returned is what the file holds.
    assert_eq!(report.points.len(), 4);
    assert_eq!(report.skipped.len(), 1);
    // (serde_json parses floats to within an ulp, not always exactly: compare to 1e-14.)
    let back: hydem::record::csl::CslReport = serde_json::from_value(v.clone()).unwrap();
    assert_eq!(back.skipped, report.skipped);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-14 * a.abs().max(b.abs());
    for (a, b) in back.points.iter().zip(&report.points) {
        assert_eq!((&a.run_dir, &a.scene, a.cs_steady), (&b.run_dir, &b.scene, b.cs_steady));
        assert!(close(a.p, b.p) && close(a.q, b.q) && close(a.e, b.e));
    }
    assert!(close(back.fit.m, report.fit.m) && close(back.fit.lambda, report.fit.lambda));
    assert!(close(back.fit.gamma, report.fit.gamma) && back.fit.n == report.fit.n);

    // csl.md: the table with uncertainties, the points in kPa, the skipped run.
    let md = std::fs::read_to_string(out.join("csl.md")).unwrap();
    for t in [
        "| M (q = M p', through the origin) | 0.9840 |",
        "phi_cs",
        "| c (Coulomb line q = M' p' + q0) |",
        "phi (Coulomb line)",
        "| lambda (e = Gamma - lambda log10(p' / 1 kPa)) | 0.1030 |",
        "| Gamma (e at p' = 1 kPa) | 0.9590 |",
        "| std. error |",
        "| 100.0 | 98.40 |", // p' = 1e5 Pa = 100 kPa, q = 98.4 kPa
        "run-too-short",
        "cs_from",
    ] {
        assert!(md.contains(t), "csl.md lacks `{t}`:\n{md}");
    }

    // Plots.
    let names: Vec<String> = report
        .files
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        [
            "csl.json",
            "csl.md",
            "csl-pq.svg",
            "csl-pq.png",
            "csl-elogp.svg",
            "csl-elogp.png"
        ]
    );
    let pq = svg_text(&out.join("csl-pq.svg"));
    for t in [
        "critical states (4 runs)",
        "q = M p', M = 0.9840",
        "mean effective stress p' (kPa)",
        "deviatoric stress q (kPa)",
    ] {
        assert!(pq.contains(t), "csl-pq.svg lacks `{t}`:\n{pq}");
    }
    // Axes in kPa: p' up to 2000 kPa plus the fitted line's 10% beyond.
    assert!(pq.lines().any(|l| l == "2000"), "{pq}");
    let el = svg_text(&out.join("csl-elogp.svg"));
    for t in [
        "log10(p' / 1 kPa)",
        "void ratio e (-)",
        "Gamma = 0.9590, lambda = 0.1030",
    ] {
        assert!(el.contains(t), "csl-elogp.svg lacks `{t}`:\n{el}");
    }
    let svg = std::fs::read_to_string(out.join("csl-elogp.svg")).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let markers = doc
        .descendants()
        .filter(|n| n.attribute("class") == Some("series-0"))
        .flat_map(|g| g.children().filter(|n| n.has_tag_name("circle")))
        .count();
    assert_eq!(markers, 4);
    for stem in ["csl-pq", "csl-elogp"] {
        assert_eq!(
            png_size(&out.join(format!("{stem}.png"))),
            (DEFAULT_WIDTH, DEFAULT_HEIGHT)
        );
    }
}

#[test]
fn two_runs_give_a_fit_without_intercept_errors() {
    let tmp = crate::common::tempdir().unwrap();
    let runs = exact_runs(tmp.path(), &[2.0e5, 8.0e5]);
    let out = tmp.path().join("out");
    let r = csl(&runs, &out).unwrap();
    assert!((r.fit.m - M).abs() < 1e-9 && (r.fit.lambda - LAMBDA).abs() < 1e-9);
    assert_eq!(r.fit.lambda_err, None);
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("csl.json")).unwrap()).unwrap();
    assert!(v["fit"]["lambda_err"].is_null());
    let md = std::fs::read_to_string(out.join("csl.md")).unwrap();
    assert!(md.contains("n/a (needs 3 points)"), "{md}");
}

#[test]
fn csl_errors_name_the_file_and_the_problem() {
    let tmp = crate::common::tempdir().unwrap();
    let out = tmp.path().join("out");
    // One run with metrics, one without: too few points, and the message says which run
    // was left out and why.
    let mut runs = exact_runs(tmp.path(), &[1.0e6]);
    let failed = tmp.path().join("no-metrics");
    write_summary(&failed, "x", None);
    runs.push(failed);
    let err = csl(&runs, &out).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, CslError::Fit { .. }), "{msg}");
    assert!(
        msg.contains("no-metrics") && msg.contains("cs_from") && msg.contains("at least 2"),
        "{msg}"
    );
    assert!(!out.exists(), "nothing written on failure");

    // No summary.json.
    let missing = tmp.path().join("missing");
    std::fs::create_dir_all(&missing).unwrap();
    let err = csl(std::slice::from_ref(&missing), &out).unwrap_err();
    assert!(
        matches!(err, CslError::Read { .. }) && err.to_string().contains("missing/summary.json"),
        "{err}"
    );
    // Not JSON.
    std::fs::write(missing.join("summary.json"), "{ nope").unwrap();
    let err = csl(std::slice::from_ref(&missing), &out).unwrap_err();
    assert!(
        matches!(err, CslError::Json { .. }) && err.to_string().contains("summary.json"),
        "{err}"
    );
    // Metrics without e_cs.
    std::fs::write(
        missing.join("summary.json"),
        r#"{"metrics": {"p_cs": 1e6, "q_cs": 1e6}}"#,
    )
    .unwrap();
    let err = csl(std::slice::from_ref(&missing), &out).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("summary.json") && msg.contains("metrics.e_cs") && msg.contains("missing"),
        "{msg}"
    );
    // A non-positive p names the run's file.
    let mut runs = exact_runs(tmp.path(), &[1.0e6, 2.0e6]);
    let bad = tmp.path().join("bad-p");
    std::fs::create_dir_all(&bad).unwrap();
    std::fs::write(
        bad.join("summary.json"),
        r#"{"metrics": {"p_cs": -1.0, "q_cs": 1e6, "e_cs": 0.7}}"#,
    )
    .unwrap();
    runs.push(bad);
    let msg = csl(&runs, &out).unwrap_err().to_string();
    assert!(msg.contains("bad-p/summary.json") && msg.contains("p"), "{msg}");
    // A summary without a `metrics` field is skipped and reported.
    let mut runs = exact_runs(tmp.path(), &[1.0e6, 2.0e6]);
    let plain = tmp.path().join("plain-run");
    std::fs::create_dir_all(&plain).unwrap();
    std::fs::write(plain.join("summary.json"), r#"{"version": "0.1.0", "steps": 10}"#).unwrap();
    runs.push(plain);
    let r = csl(&runs, &out).unwrap();
    assert_eq!(r.skipped.len(), 1);
    assert!(r.skipped[0].reason.contains("no `metrics` field"));
}

#[test]
fn chart_api_renders_requested_sizes() {
    let tmp = crate::common::tempdir().unwrap();
    let c = Chart::new("scatter and fit", "x (m)", "y (N)")
        .with(Series::markers(
            "data",
            vec![(1.0, 2.1), (2.0, 3.9), (3.0, 6.2), (f64::NAN, 1.0)],
        ))
        .with(Series::line("fit y = 2x", vec![(0.0, 0.0), (3.5, 7.0)]));
    let files = c.save_sized(&tmp.path().join("fit"), 640, 400).unwrap();
    assert_eq!(png_size(&files[1]), (640, 400));
    let t = svg_text(&files[0]);
    assert!(t.contains("data") && t.contains("fit y = 2x") && t.contains("x (m)") && t.contains("y (N)"));
    // An empty chart still renders, with its note.
    let files = Chart::new("nothing", "x", "y").save(&tmp.path().join("empty")).unwrap();
    assert!(svg_text(&files[0]).contains("no data"));
    assert_eq!(png_size(&files[1]), (DEFAULT_WIDTH, DEFAULT_HEIGHT));
}
