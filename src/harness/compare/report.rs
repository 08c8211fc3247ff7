//! The comparison report: `report.json` (everything), `report.md` (for CI logs and
//! pull requests), `report.html` (one self-contained page, the plots inline as SVG),
//! and the plots as SVG and PNG files.

use super::figures::figures;
use super::{Check, Code, CompareError, Comparison};
use crate::record::metric::Metric;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Metadata of the report.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Meta {
    /// hydem version.
    pub hydem: String,
    /// The command line, as given.
    pub command: String,
    /// UTC date and time of the report (RFC 3339).
    pub date: String,
    /// Replicas per code and scene, and their perturbation (m; 0 when the replicas are
    /// seeds), when the comparator ran them.
    pub replicas: Option<(usize, f64)>,
    /// Scenes run with another number of replicas than `replicas` (name, count).
    pub replicas_for: Vec<(String, usize)>,
    /// Seed of each scene the comparator ran (its specimen's placement).
    pub seeds: BTreeMap<String, u64>,
}

fn verdict(c: &Comparison) -> String {
    let failed = c.checks.iter().filter(|k| !k.pass()).count();
    match c.exit_code() {
        0 => format!("PASS: all {} checks hold", c.checks.len()),
        1 => format!("FAIL: {failed} of {} checks fail", c.checks.len()),
        _ => format!(
            "INCOMPLETE: {} problem(s); {failed} of {} checks fail",
            c.problems.len(),
            c.checks.len()
        ),
    }
}

/// The failed checks as one line each (for the terminal and CI logs).
pub fn failures(c: &Comparison) -> Vec<String> {
    c.checks
        .iter()
        .filter(|k| !k.pass())
        .map(|k| {
            let v = &k.verdict;
            format!(
                "{}: {} differs between {} and {}: {} against {} (difference {}, threshold {} for a tolerance of {}; SE {}, {} design{})",
                k.scope,
                k.metric,
                k.a.name(),
                k.b.name(),
                k.metric.show(k.a_stat.mean),
                k.metric.show(k.b_stat.mean),
                k.metric.show(v.difference),
                k.metric.show(v.threshold),
                k.metric.show(k.tolerance),
                if v.se.is_finite() { k.metric.show(v.se) } else { "none".into() },
                design_name(v.design),
                if v.underpowered { ", underpowered" } else { "" },
            )
        })
        .collect()
}

fn design_name(d: super::power::Design) -> &'static str {
    match d {
        super::power::Design::Paired => "paired",
        super::power::Design::Unpaired => "unpaired",
    }
}

/// The checks whose replicas cannot detect a difference equal to the tolerance.
pub fn underpowered(c: &Comparison) -> Vec<&Check> {
    c.checks.iter().filter(|k| k.verdict.underpowered).collect()
}

fn check_row(k: &Check) -> [String; 10] {
    let stat = |s: &super::Stat| format!("{} ± {} ({})", k.metric.show(s.mean), k.metric.show(s.sd), s.n);
    let v = &k.verdict;
    [
        k.scope.clone(),
        k.metric.label(),
        format!("{} / {}", k.a.name(), k.b.name()),
        stat(&k.a_stat),
        stat(&k.b_stat),
        k.metric.show(v.difference),
        k.metric.show(k.tolerance),
        if v.mdd.is_finite() {
            k.metric.show(v.mdd)
        } else {
            "-".into()
        },
        format!(
            "{} ({}{})",
            k.metric.show(v.threshold),
            design_name(v.design),
            if v.dof.is_finite() {
                format!(", {:.1} dof", v.dof)
            } else {
                String::new()
            }
        ),
        format!(
            "{}{}",
            if v.pass { "pass" } else { "FAIL" },
            if v.underpowered { " (underpowered)" } else { "" }
        ),
    ]
}

const CHECK_HEADER: [&str; 10] = [
    "scope",
    "metric",
    "codes a / b",
    "a: mean ± sd (n)",
    "b: mean ± sd (n)",
    "b - a",
    "tolerance",
    "MDD",
    "threshold (design)",
    "verdict",
];

const RUN_HEADER: [&str; 11] = [
    "scene",
    "code",
    "replica",
    "grains",
    "dt (s)",
    "I",
    "steps",
    "wall (s)",
    "particle-steps/s",
    "peak q (MPa)",
    "peak q vs rust mean",
];

fn run_rows(c: &Comparison) -> Vec<[String; 11]> {
    let rust_mean = |scene: &str| {
        super::Stat::of(
            &c.runs
                .iter()
                .filter(|r| r.scene == scene && r.solver == Code::Rust)
                .filter_map(|r| r.metrics.as_ref().ok().map(|m| m.peak_q))
                .collect::<Vec<_>>(),
        )
        .map(|s| s.mean)
    };
    let inertial = |scene: &str| {
        c.runs
            .iter()
            .filter(|r| r.scene == scene)
            .find_map(|r| r.inertial_number)
    };
    c.runs
        .iter()
        .map(|r| {
            let peak = r.metrics.as_ref().ok().map(|m| m.peak_q);
            [
                r.scene.clone(),
                r.solver.name().into(),
                r.replica.map_or("-".into(), |k| k.to_string()),
                r.particles.to_string(),
                format!("{:.3e}", r.dt),
                inertial(&r.scene).map_or("-".into(), |i| format!("{i:.1e}")),
                r.steps.to_string(),
                format!("{:.1}", r.wall_time_s),
                format!("{:.3e}", r.particles as f64 * r.steps as f64 / r.wall_time_s),
                peak.map_or("-".into(), |p| format!("{:.4}", p / 1e6)),
                match (peak, rust_mean(&r.scene)) {
                    (Some(p), Some(m)) => format!("{:+.2}%", 100.0 * (p / m - 1.0)),
                    _ => "-".into(),
                },
            ]
        })
        .collect()
}

pub(crate) fn md_table<const N: usize>(header: [&str; N], rows: &[[String; N]]) -> String {
    let mut s = format!("| {} |\n|{}\n", header.join(" | "), "---|".repeat(N));
    for r in rows {
        let _ = writeln!(s, "| {} |", r.join(" | "));
    }
    s
}

pub(crate) fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

pub(crate) fn html_table<const N: usize>(header: [&str; N], rows: &[[String; N]]) -> String {
    let mut s = String::from("<table>\n<tr>");
    for h in header {
        let _ = write!(s, "<th>{}</th>", html_escape(h));
    }
    s.push_str("</tr>\n");
    for r in rows {
        let fail = r.iter().any(|c| c.starts_with("FAIL"));
        s.push_str(if fail { "<tr class=\"fail\">" } else { "<tr>" });
        for c in r {
            let _ = write!(s, "<td>{}</td>", html_escape(c));
        }
        s.push_str("</tr>\n");
    }
    s.push_str("</table>\n");
    s
}

/// A code's CSL as the report names it: the code, and `@VALUE` for a family of scenes
/// in a code's terms.
pub(crate) fn csl_name(k: &super::CodeCsl) -> String {
    if k.family.is_empty() {
        k.solver.name().into()
    } else {
        format!("{}@{}", k.solver.name(), k.family)
    }
}

fn csl_rows(c: &Comparison) -> Vec<[String; 6]> {
    c.csl
        .iter()
        .map(|k| {
            let stat = |f: &dyn Fn(&crate::record::analysis::CslSlopes) -> f64, metric: Metric| {
                super::Stat::of(&k.fits.iter().map(f).collect::<Vec<_>>()).map_or("-".into(), |s| {
                    format!("{} ± {}", metric.show(s.mean), metric.show(s.sd))
                })
            };
            [
                csl_name(k),
                k.fits.len().to_string(),
                stat(&|f| f.m, Metric::CslM),
                stat(&|f| f.phi_cs_deg, Metric::PhiCsDeg),
                stat(&|f| f.lambda, Metric::Lambda) + if k.slopes_judged { "" } else { " (not judged)" },
                stat(&|f| f.gamma, Metric::Gamma) + if k.slopes_judged { "" } else { " (not judged)" },
            ]
        })
        .collect()
}

const CSL_HEADER: [&str; 6] = ["code", "fits (replicas)", "M", "phi_cs (deg)", "lambda", "Gamma"];

fn tolerance_rows(c: &Comparison) -> Vec<[String; 3]> {
    Metric::ALL
        .into_iter()
        .filter_map(|m| c.tolerances.metrics.get(m.name()).map(|t| (m, t)))
        .map(|(m, t)| {
            let v = match t.kind {
                super::tolerances::Kind::Rel if t.floor > 0.0 => {
                    format!("{}% + {} {}", 100.0 * t.value, t.floor, m.display().1)
                        .trim()
                        .to_string()
                }
                super::tolerances::Kind::Rel => format!("{}%", 100.0 * t.value),
                super::tolerances::Kind::Abs => format!("{} {}", t.value, m.display().1).trim().to_string(),
            };
            [m.to_string(), v, t.reason.clone()]
        })
        .collect()
}

fn rule(c: &Comparison) -> String {
    let r = &c.tolerances.rule;
    format!(
        "Each check compares a metric of two codes: d = mean_b - mean_a over their replicas (paired per specimen when \
         the replicas are independent specimens run by both codes, else unpaired) and its standard error SE. With \
         t_a = t({:.3}) and t_b = t({:.3}) the Student quantiles at SE's degrees of freedom, a check fails when \
         |d| > threshold = max({:.3} tol, {} tol + t_a SE), so a difference of {} tolerance fails at most with \
         probability {}; its minimum detectable difference MDD = threshold + t_b SE fails with probability {}. A check \
         whose MDD exceeds its tolerance is marked underpowered: its replicas could not reliably detect a difference of \
         that size. Metrics are read from curves smoothed over {} of axial strain; critical state over eps_a >= 0.15, e \
         of the whole specimen (the decks record no interior region); lambda and Gamma are judged only when the \
         critical-state p' span a ratio of {} or more.",
        1.0 - r.false_alarm,
        r.power,
        0.5 * (1.0 + r.negligible),
        r.negligible,
        r.negligible,
        r.false_alarm,
        r.power,
        c.tolerances.smooth_window,
        c.tolerances.csl_min_p_ratio
    )
}

/// Write the report files into `dir`; returns the paths written.
pub fn write(c: &Comparison, meta: &Meta, dir: &Path) -> Result<Vec<PathBuf>, CompareError> {
    let werr = |p: &Path, e: String| CompareError::Write {
        path: p.display().to_string(),
        msg: e,
    };
    std::fs::create_dir_all(dir).map_err(|e| werr(dir, e.to_string()))?;
    let mut written = Vec::new();
    let figs = figures(c);
    for f in &figs {
        match f.chart.save(&dir.join(&f.stem)) {
            Ok(p) => written.extend(p),
            Err(e) => crate::note!("hydem: warning: plot {} not written: {e}", f.stem),
        }
    }
    // JSON.
    let json_path = dir.join("report.json");
    let json = serde_json::json!({
        "meta": meta,
        "verdict": verdict(c),
        "exit_code": c.exit_code(),
        "rule": rule(c),
        "comparison": c,
    });
    crate::atomic::write(
        &json_path,
        serde_json::to_string_pretty(&json).unwrap_or_default() + "\n",
    )
    .map_err(|e| werr(&json_path, e.to_string()))?;
    written.push(json_path);

    let checks: Vec<[String; 10]> = c.checks.iter().map(check_row).collect();
    let runs = run_rows(c);
    let versions: BTreeMap<&str, String> = c
        .runs
        .iter()
        .map(|r| {
            (
                r.solver.name(),
                r.code_version.clone().unwrap_or_else(|| "unknown".into()),
            )
        })
        .collect();
    let hashes: BTreeMap<&str, &str> = c
        .runs
        .iter()
        .map(|r| (r.scene.as_str(), r.scene_hash.as_str()))
        .collect();
    let mut meta_lines = vec![format!("hydem {}", meta.hydem), format!("command: `{}`", meta.command)];
    meta_lines.push(format!("date: {}", meta.date));
    match meta.replicas {
        Some((n, d)) if d > 0.0 => meta_lines.push(format!(
            "replicas: {n} per code and scene (replica 0 as prepared, k >= 1 with grain centres moved by up to {d:e} m, offsets from the generator seeded 0x5eed0000 + k)"
        )),
        Some((n, _)) => meta_lines.push(format!(
            "replicas: {n} per code and scene, from seeds (replica k: the scene's seed + k, its own specimen, shared by all codes)"
        )),
        None => {}
    }
    for (scene, n) in &meta.replicas_for {
        meta_lines.push(format!("replicas of {scene}: {n}"));
    }
    for (code, v) in &versions {
        meta_lines.push(format!("{code}: {v}"));
    }
    for (scene, h) in &hashes {
        let seed = meta.seeds.get(*scene).map_or(String::new(), |s| format!("seed {s}, "));
        meta_lines.push(format!("scene {scene}: {seed}sha256 {h}"));
    }

    // Markdown.
    let mut md = format!("# hydem cross-code comparison\n\n**{}**\n\n{}\n\n", verdict(c), rule(c));
    let fails = failures(c);
    if !fails.is_empty() {
        md.push_str("## Failed checks\n\n");
        for f in &fails {
            let _ = writeln!(md, "- {f}");
        }
        md.push('\n');
    }
    if !c.problems.is_empty() {
        md.push_str("## Could not run or compute\n\n");
        for p in &c.problems {
            let _ = writeln!(md, "- {}: {}", p.what, p.why);
        }
        md.push('\n');
    }
    if !c.skipped.is_empty() {
        md.push_str("## Not expressible (not run)\n\n");
        for k in &c.skipped {
            let _ = writeln!(md, "- {} in {}: {}", k.scene, k.code.name(), k.why);
        }
        md.push('\n');
    }
    let _ = write!(md, "## Checks\n\n{}\n", md_table(CHECK_HEADER, &checks));
    if !c.csl.is_empty() {
        let _ = write!(
            md,
            "## Critical-state line per code\n\n{}\n",
            md_table(CSL_HEADER, &csl_rows(c))
        );
    }
    let _ = write!(
        md,
        "## Runs: cost and error against run time\n\nWall time of each run beside its peak q and that value's difference from the Rust solver's mean over its replicas.\n\n{}\n",
        md_table(RUN_HEADER, &runs)
    );
    md.push_str("## Curves\n\n");
    for f in &figs {
        let _ = writeln!(md, "![{}]({}.svg)\n", f.caption, f.stem);
    }
    let _ = write!(
        md,
        "## Tolerances\n\n{}\n",
        md_table(["metric", "tolerance", "reason"], &tolerance_rows(c))
    );
    md.push_str("## Metadata\n\n");
    for l in &meta_lines {
        let _ = writeln!(md, "- {l}");
    }
    let md_path = dir.join("report.md");
    crate::atomic::write(&md_path, md).map_err(|e| werr(&md_path, e.to_string()))?;
    written.push(md_path);

    // HTML, self-contained.
    let mut h = String::from(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>hydem cross-code comparison</title>\n<style>\n\
         body{font-family:sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}\n\
         table{border-collapse:collapse;margin:1em 0;font-size:0.9em}td,th{border:1px solid #bbb;padding:3px 6px;text-align:left}\n\
         th{background:#eee}tr.fail td{background:#fdd}.pass{color:#060}.fail{color:#a00}\n\
         figure{display:inline-block;margin:0.5em}figcaption{font-size:0.85em;max-width:640px}\n\
         </style></head><body>\n<h1>hydem cross-code comparison</h1>\n",
    );
    let cls = if c.exit_code() == 0 { "pass" } else { "fail" };
    let _ = writeln!(
        h,
        "<p class=\"{cls}\"><strong>{}</strong></p>",
        html_escape(&verdict(c))
    );
    let _ = writeln!(h, "<p>{}</p>", html_escape(&rule(c)));
    if !fails.is_empty() {
        h.push_str("<h2>Failed checks</h2><ul>\n");
        for f in &fails {
            let _ = writeln!(h, "<li>{}</li>", html_escape(f));
        }
        h.push_str("</ul>\n");
    }
    if !c.problems.is_empty() {
        h.push_str("<h2>Could not run or compute</h2><ul>\n");
        for p in &c.problems {
            let _ = writeln!(h, "<li>{}: {}</li>", html_escape(&p.what), html_escape(&p.why));
        }
        h.push_str("</ul>\n");
    }
    if !c.skipped.is_empty() {
        h.push_str("<h2>Not expressible (not run)</h2><ul>\n");
        for k in &c.skipped {
            let _ = writeln!(
                h,
                "<li>{} in {}: {}</li>",
                html_escape(&k.scene),
                k.code.name(),
                html_escape(&k.why)
            );
        }
        h.push_str("</ul>\n");
    }
    h.push_str("<h2>Curves</h2>\n");
    for f in &figs {
        let svg = f
            .chart
            .to_svg(crate::record::plot::DEFAULT_WIDTH, crate::record::plot::DEFAULT_HEIGHT);
        let svg = svg.trim_start_matches(|ch| ch != '<');
        let svg = svg
            .strip_prefix("<?xml")
            .map_or(svg, |rest| rest.split_once("?>").map_or(rest, |(_, s)| s));
        let _ = writeln!(
            h,
            "<figure>{svg}<figcaption>{}</figcaption></figure>",
            html_escape(&f.caption)
        );
    }
    let _ = write!(h, "<h2>Checks</h2>\n{}", html_table(CHECK_HEADER, &checks));
    if !c.csl.is_empty() {
        let _ = write!(
            h,
            "<h2>Critical-state line per code</h2>\n{}",
            html_table(CSL_HEADER, &csl_rows(c))
        );
    }
    let _ = write!(
        h,
        "<h2>Runs: cost and error against run time</h2>\n{}",
        html_table(RUN_HEADER, &runs)
    );
    let _ = write!(
        h,
        "<h2>Tolerances</h2>\n{}",
        html_table(["metric", "tolerance", "reason"], &tolerance_rows(c))
    );
    h.push_str("<h2>Metadata</h2><ul>\n");
    for l in &meta_lines {
        let _ = writeln!(h, "<li>{}</li>", html_escape(&l.replace('`', "")));
    }
    h.push_str("</ul>\n</body></html>\n");
    let html_path = dir.join("report.html");
    crate::atomic::write(&html_path, h).map_err(|e| werr(&html_path, e.to_string()))?;
    written.push(html_path);
    Ok(written)
}

#[cfg(test)]
mod tests {
    #[test]
    fn now_is_a_plausible_rfc3339_time() {
        let t = crate::record::clock::now_utc();
        assert_eq!(t.len(), 20, "{t}");
        let year: i32 = t[..4].parse().unwrap();
        assert!((2024..2200).contains(&year), "{t}");
        assert!(t.ends_with('Z') && &t[4..5] == "-" && &t[10..11] == "T", "{t}");
    }
}
