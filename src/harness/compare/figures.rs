//! The plots of the comparison report: per scene each code's mean curve and the band
//! its replicas span; the dissociation stage against time (strains, q, intact bonds);
//! the hydrate stage's wall stresses of the Rust preparations; the critical states and
//! each code's CSL. Every figure is checked before it is written ([`degenerate`]): a
//! curve of fewer than ten points, an axis without span or a value that is not finite
//! is a problem of the comparison, not a picture.

use super::{Code, Comparison, RunRecord};
use crate::record::plot::{Chart, Series, Style};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A chart and its file stem.
pub struct Figure {
    /// File name without extension.
    pub stem: String,
    /// Caption (Markdown and HTML).
    pub caption: String,
    /// The chart.
    pub chart: Chart,
}

/// The wall stresses of one Rust preparation through its hydrate stage (stage 3).
#[derive(Clone, Debug, Default, Serialize)]
pub struct HydrateStage {
    /// Scene name.
    pub scene: String,
    /// The preparation directory's name (`prepare`, or `prepare-r<k>` for replica k).
    pub preparation: String,
    /// Time since the stage's first row, s.
    pub time: Vec<f64>,
    /// Axial wall stress, Pa.
    pub sigma_a: Vec<f64>,
    /// Radial wall stress, Pa.
    pub sigma_r: Vec<f64>,
}

/// The hydrate stages of the Rust preparations beside the runs of `runs` (the
/// `prepare*` directories of each scene's folder that hold hydrate-stage rows).
pub fn load_hydrate_stages(runs: &[RunRecord]) -> Vec<HydrateStage> {
    let mut folders: BTreeMap<&str, PathBuf> = BTreeMap::new();
    for r in runs.iter().filter(|r| r.hydrate && r.solver == Code::Rust) {
        if let Some(parent) = r.dir.parent() {
            folders.entry(r.scene.as_str()).or_insert_with(|| parent.to_path_buf());
        }
    }
    let mut out = Vec::new();
    for (scene, folder) in folders {
        let Ok(entries) = std::fs::read_dir(&folder) else {
            continue;
        };
        let mut preps: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                p.file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with("prepare"))
            })
            .collect();
        preps.sort();
        for p in preps {
            if let Some(h) = read_hydrate_stage(&p.join("series.csv")) {
                out.push(HydrateStage {
                    scene: scene.to_string(),
                    preparation: p
                        .file_name()
                        .map(|n| n.to_string_lossy().to_string())
                        .unwrap_or_default(),
                    ..h
                });
            }
        }
    }
    out
}

fn read_hydrate_stage(path: &Path) -> Option<HydrateStage> {
    let cols = crate::record::series::read_columns(path, &["stage", "time", "sigma_a", "sigma_r"]).ok()?;
    let mut h = HydrateStage::default();
    let rows: Vec<usize> = (0..cols[0].len())
        .filter(|&i| crate::record::series::Stage::Hydrate.is(cols[0][i]))
        .collect();
    let t0 = cols[1][*rows.first()?];
    for i in rows {
        h.time.push(cols[1][i] - t0);
        h.sigma_a.push(cols[2][i]);
        h.sigma_r.push(cols[3][i]);
    }
    (!h.sigma_a.is_empty()).then_some(h)
}

/// Linear interpolation of `ys` at `x` along increasing `xs`, held at the ends.
fn interpolate(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let i = xs.partition_point(|&v| v < x);
    if i == 0 {
        return ys.first().copied().unwrap_or(f64::NAN);
    }
    if i >= xs.len() {
        return ys.last().copied().unwrap_or(f64::NAN);
    }
    let t = (x - xs[i - 1]) / (xs[i] - xs[i - 1]);
    ys[i - 1] + t * (ys[i] - ys[i - 1])
}

/// Mean, lowest and highest of several curves (`(x, y)` columns) on `steps + 1` points
/// from 0 to the shortest curve's end: `(x, mean, min, max)`.
fn envelope(curves: &[(&[f64], &[f64])], steps: usize) -> Vec<(f64, f64, f64, f64)> {
    let end = curves
        .iter()
        .filter_map(|(x, _)| x.last().copied())
        .fold(f64::INFINITY, f64::min);
    if !end.is_finite() || curves.is_empty() || end <= 0.0 {
        return Vec::new();
    }
    (0..=steps)
        .map(|i| {
            let x = end * i as f64 / steps as f64;
            let ys: Vec<f64> = curves.iter().map(|(xs, ys)| interpolate(xs, ys, x)).collect();
            let mean = ys.iter().sum::<f64>() / ys.len() as f64;
            let lo = ys.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (x, mean, lo, hi)
        })
        .collect()
}

/// Add a code's mean line and, with two or more replicas, the band they span.
fn with_code(chart: Chart, code: Code, what: &str, n: usize, env: &[(f64, f64, f64, f64)], sx: f64, sy: f64) -> Chart {
    let color = code as usize;
    let mean = env.iter().map(|p| (sx * p.0, sy * p.1)).collect();
    let mut chart = chart.with(Series::line(format!("{} {what}(mean of {n})", code.name()), mean).colored(color));
    if n >= 2 {
        let lo: Vec<(f64, f64)> = env.iter().map(|p| (sx * p.0, sy * p.2)).collect();
        let hi: Vec<(f64, f64)> = env.iter().map(|p| (sx * p.0, sy * p.3)).collect();
        chart = chart.with(Series::band(format!("{} {what}(range of {n})", code.name()), &lo, &hi).colored(color));
    }
    chart
}

/// Every figure of the report.
pub fn figures(c: &Comparison) -> Vec<Figure> {
    let by_scene = super::by_scene(&c.runs);
    let mut out = Vec::new();
    for (scene, codes) in &by_scene {
        let dissociation = codes.values().flatten().any(|r| r.diss_curve.is_some());
        if dissociation {
            out.extend(dissociation_figures(scene, codes));
        } else {
            let mut q = Chart::new(format!("{scene}: q against axial strain"), "eps_a (%)", "q (MPa)");
            let mut e = Chart::new(format!("{scene}: void ratio against axial strain"), "eps_a (%)", "e");
            for (&s, runs) in codes {
                let qc: Vec<(&[f64], &[f64])> = runs.iter().map(|r| (&r.curve.eps_a[..], &r.curve.q[..])).collect();
                let ec: Vec<(&[f64], &[f64])> = runs.iter().map(|r| (&r.curve.eps_a[..], &r.curve.e[..])).collect();
                q = with_code(q, s, "", runs.len(), &envelope(&qc, 200), 100.0, 1e-6);
                e = with_code(e, s, "", runs.len(), &envelope(&ec, 200), 100.0, 1.0);
            }
            out.push(Figure {
                stem: format!("{scene}-q"),
                caption: format!(
                    "{scene}: q against eps_a, each code's mean curve over its replicas and the band they span"
                ),
                chart: q,
            });
            out.push(Figure {
                stem: format!("{scene}-e"),
                caption: format!(
                    "{scene}: void ratio against eps_a, each code's mean curve over its replicas and the band they span"
                ),
                chart: e,
            });
        }
        // A stage of one row (patches bonded at once) has nothing to plot.
        let stages: Vec<&HydrateStage> = c
            .hydrate_stages
            .iter()
            .filter(|h| h.scene == *scene && h.time.len() > 1)
            .collect();
        if !stages.is_empty() {
            let mut ch = Chart::new(
                format!("{scene}: hydrate stage, wall stresses (hydem)"),
                "time in the stage (ms)",
                "stress (MPa)",
            );
            for (k, h) in stages.iter().enumerate() {
                let pts = |y: &[f64]| h.time.iter().zip(y).map(|(t, s)| (1e3 * t, 1e-6 * s)).collect();
                ch = ch
                    .with(Series::line(format!("sigma_a, {}", h.preparation), pts(&h.sigma_a)).colored(2 * k))
                    .with(Series::dashed(format!("sigma_r, {}", h.preparation), pts(&h.sigma_r)).colored(2 * k + 1));
            }
            out.push(Figure {
                stem: format!("{scene}-hydrate-stress"),
                caption: format!(
                    "{scene}: axial (solid) and radial (dashed) wall stress of each hydem preparation through its \
                     hydrate stage (the reference codes start from its end)"
                ),
                chart: ch,
            });
        }
    }
    if !c.csl.is_empty() {
        out.extend(csl_figures(c));
    }
    out
}

fn dissociation_figures(scene: &str, codes: &BTreeMap<Code, Vec<&RunRecord>>) -> Vec<Figure> {
    let mut strain = Chart::new(
        format!("{scene}: strains through the dissociation stage"),
        "time in the stage (ms)",
        "strain (%)",
    );
    let mut q = Chart::new(
        format!("{scene}: q through the dissociation stage"),
        "time in the stage (ms)",
        "q (MPa)",
    );
    let mut bonds = Chart::new(
        format!("{scene}: intact bonds through the dissociation stage"),
        "time in the stage (ms)",
        "intact bonds (fraction of the stage's start)",
    );
    for (&s, runs) in codes {
        let d: Vec<_> = runs.iter().filter_map(|r| r.diss_curve.as_ref()).collect();
        if d.is_empty() {
            continue;
        }
        let n = d.len();
        let curves = |f: &dyn Fn(&crate::record::analysis::DissociationCurve) -> Vec<f64>| {
            let ys: Vec<Vec<f64>> = d.iter().map(|c| f(c)).collect();
            let pairs: Vec<(&[f64], &[f64])> = d.iter().zip(&ys).map(|(c, y)| (&c.time[..], &y[..])).collect();
            envelope(&pairs, 200)
        };
        let ea = curves(&|c| c.eps_a.iter().map(|v| v - c.eps_a[0]).collect());
        let ev = curves(&|c| c.eps_v.iter().map(|v| v - c.eps_v[0]).collect());
        strain = with_code(strain, s, "eps_a ", n, &ea, 1e3, 100.0);
        strain = with_code(strain, s, "eps_v ", n, &ev, 1e3, 100.0);
        let qq = curves(&|c| c.q.clone());
        q = with_code(q, s, "", n, &qq, 1e3, 1e-6);
        let bb = curves(&|c| c.bonds.iter().map(|b| b / c.bonds[0].max(1.0)).collect());
        bonds = with_code(bonds, s, "", n, &bb, 1e3, 1.0);
    }
    // The eps_v lines of a code share its colour with its eps_a lines: dash them.
    for se in strain
        .series
        .iter_mut()
        .filter(|s| s.name.contains("eps_v") && s.style == Style::Line)
    {
        se.style = Style::Dashed;
    }
    let what =
        "each code's mean over its replicas and the band they span, from the stage's start (the shear's last row)";
    vec![
        Figure {
            stem: format!("{scene}-diss-strain"),
            caption: format!(
                "{scene}: axial (solid) and volumetric (dashed) strain gained through the dissociation stage, {what}"
            ),
            chart: strain,
        },
        Figure {
            stem: format!("{scene}-diss-q"),
            caption: format!("{scene}: q through the dissociation stage, {what}"),
            chart: q,
        },
        Figure {
            stem: format!("{scene}-diss-bonds"),
            caption: format!("{scene}: intact bonds through the dissociation stage, {what}"),
            chart: bonds,
        },
    ]
}

fn csl_figures(c: &Comparison) -> Vec<Figure> {
    let mut pq = Chart::new("Critical states: q against p'", "p' (MPa)", "q (MPa)");
    let mut ep = Chart::new("Critical states: e against log10(p' / 1 kPa)", "log10(p' / 1 kPa)", "e");
    for csl in &c.csl {
        let pts: Vec<(f64, f64, f64)> = c
            .runs
            .iter()
            .filter(|r| r.solver == csl.solver && !r.hydrate && super::family(&r.scene) == csl.family)
            .filter_map(|r| r.metrics.as_ref().ok())
            .map(|m| (m.p_cs, m.q_cs, m.e_cs))
            .collect();
        let color = csl.solver as usize;
        let name = super::report::csl_name(csl);
        let points = pts.iter().map(|p| (p.0 / 1e6, p.1 / 1e6)).collect();
        pq = pq.with(Series::markers(name.clone(), points).colored(color));
        let points = pts.iter().map(|p| ((p.0 / 1e3).log10(), p.2)).collect();
        ep = ep.with(Series::markers(name.clone(), points).colored(color));
        if let Some(m) = super::Stat::of(&csl.fits.iter().map(|f| f.m).collect::<Vec<_>>()) {
            let top = pts.iter().map(|p| p.0).fold(0.0, f64::max) * 1.1 / 1e6;
            pq = pq.with(
                Series::dashed(
                    format!("{name} M = {:.3}", m.mean),
                    vec![(0.0, 0.0), (top, m.mean * top)],
                )
                .colored(color),
            );
        }
    }
    vec![
        Figure {
            stem: "csl-pq".into(),
            caption: "Critical states of every run (mean over 15-20% strain) and each code's CSL q = M p'".into(),
            chart: pq,
        },
        Figure {
            stem: "csl-elogp".into(),
            caption: "Critical states of every run in the e - log p' plane".into(),
            chart: ep,
        },
    ]
}

/// Why a figure would mislead, or `None`: a curve (line or band) of fewer than ten
/// finite points, a value that is not finite, or an axis whose data have no span.
pub fn degenerate(chart: &Chart) -> Option<String> {
    if chart.series.is_empty() {
        return Some("no series".into());
    }
    for s in &chart.series {
        if let Some(p) = s.points.iter().find(|(x, y)| !(x.is_finite() && y.is_finite())) {
            return Some(format!(
                "series `{}` has a value that is not finite: ({}, {})",
                s.name, p.0, p.1
            ));
        }
        let min = match s.style {
            Style::Markers => 1,
            Style::Dashed if s.points.len() == 2 => 2, // a fitted line through two points
            _ => 10,
        };
        if s.points.len() < min {
            return Some(format!(
                "series `{}` has {} point(s), fewer than {min}",
                s.name,
                s.points.len()
            ));
        }
    }
    let span = |f: &dyn Fn(&(f64, f64)) -> f64| {
        let v: Vec<f64> = chart.series.iter().flat_map(|s| s.points.iter().map(f)).collect();
        let (lo, hi) = v
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
        hi - lo > 1e-12 * hi.abs().max(lo.abs())
    };
    if !span(&|p| p.0) {
        return Some(format!("the x axis ({}) has no span", chart.x_label));
    }
    if !span(&|p| p.1) {
        return Some(format!("the y axis ({}) has no span", chart.y_label));
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(n: usize) -> Series {
        Series::line("a", (0..n).map(|i| (i as f64, (i * i) as f64)).collect())
    }

    #[test]
    fn a_degenerate_figure_is_named_and_a_good_one_passes() {
        let good = Chart::new("t", "x", "y").with(line(12));
        assert_eq!(degenerate(&good), None);
        let short = Chart::new("t", "x", "y").with(line(1));
        assert!(
            degenerate(&short).unwrap().contains("fewer than 10"),
            "{:?}",
            degenerate(&short)
        );
        let flat = Chart::new("t", "x", "y").with(Series::line("f", (0..20).map(|i| (i as f64, 2.0)).collect()));
        assert!(degenerate(&flat).unwrap().contains("y axis"));
        let nan = Chart::new("t", "x", "y").with(Series::line("n", vec![(0.0, f64::NAN); 20]));
        assert!(degenerate(&nan).unwrap().contains("not finite"));
        assert!(degenerate(&Chart::new("t", "x", "y")).is_some());
    }

    #[test]
    fn the_envelope_spans_the_replicas_and_its_mean_lies_inside() {
        let x = [0.0, 0.5, 1.0];
        let (a, b) = ([0.0, 1.0, 2.0], [0.0, 3.0, 4.0]);
        let env = envelope(&[(&x, &a), (&x, &b)], 4);
        assert_eq!(env.len(), 5);
        let (xm, mean, lo, hi) = env[2];
        assert!((xm - 0.5).abs() < 1e-12 && (mean - 2.0).abs() < 1e-12 && lo == 1.0 && hi == 3.0);
    }
}
