//! The critical state line (CSL) over several finished triaxial runs: read the critical
//! state of each run's `summary.json`, fit it with [`crate::record::analysis::fit_csl`], write
//! the fit, a Markdown table and two plots.
//!
//! ```text
//!  run dirs --summary.json: metrics.{p_cs, q_cs, e_cs}--> points (+ runs without metrics)
//!     --fit_csl--> CslFit --> out/csl.json, out/csl.md,
//!                             out/csl-pq.{svg,png}    (q against p', kPa, q = M p')
//!                             out/csl-elogp.{svg,png} (e against log10(p' / 1 kPa))
//! ```
//!
//! A run whose summary has no metrics (`"metrics": null`, e.g. the shear curve never
//! reached the critical-state window; the reason is its `metrics_error`) or no
//! `metrics` field at all is listed in [`CslReport::skipped`], in `csl.json` and in
//! `csl.md`, never dropped silently. A summary that cannot be read, is not JSON, or has
//! metrics without a numeric `p_cs`, `q_cs` or `e_cs` is an error naming the file.
//!
//! Units: Pa in `csl.json` (as everywhere inside hydem); kPa in `csl.md` and the plots.

use crate::record::analysis::{fit_csl, AnalysisError, CsPoint, CslFit, P_REF};
use crate::record::plot::{Chart, PlotError, Series};
use crate::record::summary::RunSummary;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Errors of [`csl`]. Each renders as one line naming the file and the problem.
#[derive(Debug, thiserror::Error)]
pub enum CslError {
    /// A file could not be read.
    #[error("cannot read {path}: {err}")]
    Read {
        /// File.
        path: String,
        /// OS error.
        err: std::io::Error,
    },
    /// A summary is not valid JSON or not of a run record's shape.
    #[error("{path}: not a run record: {msg}")]
    Json {
        /// File.
        path: String,
        /// Parser message.
        msg: String,
    },
    /// A summary's metrics lack a number the CSL needs.
    #[error("{path}: `{field}` is {problem}: need a finite number")]
    Field {
        /// File.
        path: String,
        /// Field, e.g. `metrics.p_cs`.
        field: String,
        /// What was found.
        problem: String,
    },
    /// The fit failed (too few points, a degenerate set, a slope without friction angle).
    #[error("CSL fit ({context}): {source}")]
    Fit {
        /// Which points went in, or which file holds the offending point.
        context: String,
        /// The analysis error.
        source: AnalysisError,
    },
    /// An output file could not be written.
    #[error("cannot write {path}: {err}")]
    Write {
        /// File.
        path: String,
        /// OS error.
        err: std::io::Error,
    },
    /// A plot could not be written.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// One critical state that went into the fit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CslPoint {
    /// The run directory, as given.
    pub run_dir: PathBuf,
    /// The run's scene name (`scene` of the summary), if present.
    pub scene: Option<String>,
    /// Mean effective stress at critical state, Pa.
    pub p: f64,
    /// Deviatoric stress at critical state, Pa.
    pub q: f64,
    /// Void ratio at critical state.
    pub e: f64,
    /// Whether the run's steadiness test passed (`metrics.cs_steady`), if present.
    pub cs_steady: Option<bool>,
}

/// A run that gave no critical state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SkippedRun {
    /// The run directory, as given.
    pub run_dir: PathBuf,
    /// Why (the summary's `metrics_error`, or what is missing).
    pub reason: String,
}

/// What [`csl`] found and wrote; `csl.json` holds all of it but `files`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CslReport {
    /// The fit (Pa for stresses; standard errors one sigma, `null` where undefined).
    pub fit: CslFit,
    /// The points of the fit, in the order of the run directories.
    pub points: Vec<CslPoint>,
    /// Runs without a critical state.
    pub skipped: Vec<SkippedRun>,
    /// Files written: csl.json, csl.md, csl-pq.svg/png, csl-elogp.svg/png.
    #[serde(skip)]
    pub files: Vec<PathBuf>,
}

/// Read a run's critical state: `Ok(Ok(point))`, or `Ok(Err(reason))` for a run without
/// metrics.
fn read_run(dir: &Path) -> Result<Result<CslPoint, String>, CslError> {
    let path = dir.join("summary.json");
    let shown = || path.display().to_string();
    let text = std::fs::read_to_string(&path).map_err(|err| CslError::Read { path: shown(), err })?;
    let s = RunSummary::parse(&text).map_err(|msg| CslError::Json { path: shown(), msg })?;
    let metrics = match &s.metrics {
        None => return Ok(Err("summary has no `metrics` field (not a triaxial run?)".to_string())),
        Some(None) => {
            let why = s
                .metrics_error
                .as_deref()
                .unwrap_or("no reason given (metrics_error absent)");
            return Ok(Err(format!("no metrics: {why}")));
        }
        Some(Some(m)) => m,
    };
    let num = |field: &str, x: f64| -> Result<f64, CslError> {
        if x.is_finite() {
            return Ok(x);
        }
        Err(CslError::Field {
            path: shown(),
            field: format!("metrics.{field}"),
            problem: if x.is_nan() {
                "missing or null".into()
            } else {
                format!("`{x}`")
            },
        })
    };
    Ok(Ok(CslPoint {
        run_dir: dir.to_path_buf(),
        scene: s.scene.clone(),
        p: num("p_cs", metrics.p_cs)?,
        q: num("q_cs", metrics.q_cs)?,
        e: num("e_cs", metrics.e_cs)?,
        cs_steady: Some(metrics.cs_steady),
    }))
}

/// Fit the CSL through the critical states of `run_dirs` (each holding a triaxial
/// `summary.json`) and write into `out` (created): `csl.json`, `csl.md`,
/// `csl-pq.svg/png`, `csl-elogp.svg/png`.
///
/// Errors: a summary unreadable, not JSON, or with incomplete metrics; fewer than 2
/// runs with metrics or another [`fit_csl`] error (the message lists the runs skipped);
/// an output that cannot be written.
pub fn csl(run_dirs: &[PathBuf], out: &Path) -> Result<CslReport, CslError> {
    let mut points = Vec::new();
    let mut skipped = Vec::new();
    for dir in run_dirs {
        match read_run(dir)? {
            Ok(p) => points.push(p),
            Err(reason) => skipped.push(SkippedRun {
                run_dir: dir.clone(),
                reason,
            }),
        }
    }
    let cs: Vec<CsPoint> = points.iter().map(|p| CsPoint { p: p.p, q: p.q, e: p.e }).collect();
    let fit = fit_csl(&cs).map_err(|source| {
        let context = match &source {
            AnalysisError::InvalidCsPoint { index, .. } => points
                .get(*index)
                .map(|p| p.run_dir.join("summary.json").display().to_string())
                .unwrap_or_default(),
            _ => {
                let mut c = format!("{} run(s) with metrics of {}", points.len(), run_dirs.len());
                if !skipped.is_empty() {
                    let list: Vec<String> = skipped
                        .iter()
                        .map(|s| format!("{} ({})", s.run_dir.display(), s.reason))
                        .collect();
                    let _ = write!(c, "; without: {}", list.join(", "));
                }
                c
            }
        };
        CslError::Fit { context, source }
    })?;

    std::fs::create_dir_all(out).map_err(|err| CslError::Write {
        path: out.display().to_string(),
        err,
    })?;
    let mut report = CslReport {
        fit,
        points,
        skipped,
        files: Vec::new(),
    };
    let write = |name: &str, text: String| -> Result<PathBuf, CslError> {
        let path = out.join(name);
        crate::atomic::write(&path, text).map_err(|err| CslError::Write {
            path: path.display().to_string(),
            err,
        })?;
        Ok(path)
    };
    let json = serde_json::to_string_pretty(&report).unwrap_or_default() + "\n";
    let mut files = vec![write("csl.json", json)?, write("csl.md", markdown(&report))?];
    files.extend(pq_chart(&report).save(&out.join("csl-pq"))?);
    files.extend(elogp_chart(&report).save(&out.join("csl-elogp"))?);
    report.files = files;
    Ok(report)
}

/// About 4 significant digits: fixed notation for magnitudes in [1e-3, 1e5),
/// scientific outside.
pub(crate) fn num(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".to_string();
    }
    let mag = v.abs().log10().floor();
    if (-3.0..5.0).contains(&mag) {
        let decimals = (3.0 - mag).max(0.0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.3e}")
    }
}

/// A standard error, two significant digits; "n/a" where undefined.
fn err(v: Option<f64>) -> String {
    match v {
        Some(x) if x.is_finite() => {
            if x == 0.0 {
                return "0".to_string();
            }
            let mag = x.abs().log10().floor();
            if (-3.0..5.0).contains(&mag) {
                let decimals = (1.0 - mag).max(0.0) as usize;
                format!("{x:.decimals$}")
            } else {
                format!("{x:.1e}")
            }
        }
        _ => "n/a (needs 3 points)".to_string(),
    }
}

/// Markdown table cell: no pipes, no newlines.
fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace(['\n', '\r'], " ")
}

fn markdown(r: &CslReport) -> String {
    let f = &r.fit;
    let kpa = |v: f64| v / 1e3;
    let mut s = String::new();
    let _ = writeln!(s, "# Critical state line\n");
    let _ = writeln!(
        s,
        "{} critical state(s) from `summary.json` (`metrics.p_cs`, `q_cs`, `e_cs`); \
         fits of `hydem::record::analysis::fit_csl`, standard errors one sigma.\n",
        f.n
    );
    let _ = writeln!(s, "| quantity | value | std. error | unit |");
    let _ = writeln!(s, "|---|---|---|---|");
    let rows: [(&str, f64, Option<f64>, &str); 6] = [
        ("M (q = M p', through the origin)", f.m, Some(f.m_err), "-"),
        (
            "phi_cs (sin phi = 3M / (6 + M))",
            f.phi_cs_deg,
            Some(f.phi_cs_err_deg),
            "deg",
        ),
        (
            "c (Coulomb line q = M' p' + q0)",
            kpa(f.coulomb_c),
            f.coulomb_c_err.map(kpa),
            "kPa",
        ),
        ("phi (Coulomb line)", f.coulomb_phi_deg, f.coulomb_phi_err_deg, "deg"),
        (
            "lambda (e = Gamma - lambda log10(p' / 1 kPa))",
            f.lambda,
            f.lambda_err,
            "-",
        ),
        ("Gamma (e at p' = 1 kPa)", f.gamma, f.gamma_err, "-"),
    ];
    for (name, v, e, unit) in rows {
        let _ = writeln!(s, "| {name} | {} | {} | {unit} |", num(v), err(e));
    }
    let _ = writeln!(s, "\n## Points\n");
    let _ = writeln!(
        s,
        "| run | scene | p' (kPa) | q (kPa) | e | log10(p' / 1 kPa) | q / p' | steady |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    for p in &r.points {
        let steady = match p.cs_steady {
            Some(true) => "yes",
            Some(false) => "no",
            None => "-",
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {steady} |",
            cell(&p.run_dir.display().to_string()),
            cell(p.scene.as_deref().unwrap_or("-")),
            num(kpa(p.p)),
            num(kpa(p.q)),
            num(p.e),
            num((p.p / P_REF).log10()),
            num(p.q / p.p),
        );
    }
    let _ = writeln!(s, "\n## Runs without a critical state\n");
    if r.skipped.is_empty() {
        let _ = writeln!(s, "None.");
    }
    for k in &r.skipped {
        let _ = writeln!(s, "- `{}`: {}", k.run_dir.display(), cell(&k.reason));
    }
    s
}

fn pq_chart(r: &CslReport) -> Chart {
    let f = &r.fit;
    let p_max = r.points.iter().map(|p| p.p / 1e3).fold(0.0, f64::max);
    let x1 = 1.1 * p_max;
    let sin = f.coulomb_phi_deg.to_radians().sin();
    let cos = f.coulomb_phi_deg.to_radians().cos();
    let mc = 6.0 * sin / (3.0 - sin);
    let q0 = 6.0 * (f.coulomb_c / 1e3) * cos / (3.0 - sin);
    Chart::new(
        "Critical state line, q-p'",
        "mean effective stress p' (kPa)",
        "deviatoric stress q (kPa)",
    )
    .with(Series::markers(
        format!("critical states ({} runs)", r.points.len()),
        r.points.iter().map(|p| (p.p / 1e3, p.q / 1e3)).collect(),
    ))
    .with(Series::line(
        format!("q = M p', M = {} ± {}", num(f.m), err(Some(f.m_err))),
        vec![(0.0, 0.0), (x1, f.m * x1)],
    ))
    .with(Series::dashed(
        format!(
            "Coulomb q = M' p' + q0, c = {} kPa, phi = {} deg",
            num(f.coulomb_c / 1e3),
            num(f.coulomb_phi_deg)
        ),
        vec![(0.0, q0), (x1, q0 + mc * x1)],
    ))
}

fn elogp_chart(r: &CslReport) -> Chart {
    let f = &r.fit;
    let xs: Vec<f64> = r.points.iter().map(|p| (p.p / P_REF).log10()).collect();
    let lo = xs.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let pad = (0.1 * (hi - lo)).max(0.05);
    let (x0, x1) = (lo - pad, hi + pad);
    Chart::new("Critical state line, e-log p'", "log10(p' / 1 kPa)", "void ratio e (-)")
        .with(Series::markers(
            format!("critical states ({} runs)", r.points.len()),
            xs.iter().zip(&r.points).map(|(&x, p)| (x, p.e)).collect(),
        ))
        .with(Series::line(
            format!(
                "e = Gamma - lambda log10(p'/kPa), Gamma = {}, lambda = {}",
                num(f.gamma),
                num(f.lambda)
            ),
            vec![(x0, f.gamma - f.lambda * x0), (x1, f.gamma - f.lambda * x1)],
        ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn number_formats() {
        assert_eq!(num(0.98412), "0.9841");
        assert_eq!(num(1234.4), "1234");
        assert_eq!(num(-12.3456), "-12.35");
        assert_eq!(num(1.5e6), "1.500e6");
        assert_eq!(num(0.0), "0");
        assert_eq!(err(Some(0.0123)), "0.012");
        assert_eq!(err(None), "n/a (needs 3 points)");
        assert_eq!(cell("a|b\nc"), "a\\|b c");
    }
}
