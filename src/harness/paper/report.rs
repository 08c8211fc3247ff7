//! The paper report: every published number of the study beside ours with its
//! difference and a tolerance flag, every qualitative claim checked by a stated
//! criterion, the E50 equation (2) fitted to our runs, the figures and the run table;
//! written as `paper-report.md`, `paper-report.html` (self-contained) and
//! `paper-report.json`.
//!
//! Units: Pa inside; MPa and kPa in the report, as labelled.

use super::{Case, Density, Group, Manifest, PaperError};
use crate::record::analysis::{self, CsPoint, CslFit, TestMetrics};
use crate::record::csl::num as sig;
use crate::record::summary::{DissociationSummary, RunSummary};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Hydrate Young's modulus of equation (2), Pa (E_hyd = 8.4 GPa).
pub const E_HYD: f64 = 8.4e9;

/// A finished (or missing) run of the matrix.
#[derive(Clone, Debug)]
pub struct RunData {
    /// Its case.
    pub case: Case,
    /// Its directory.
    pub dir: PathBuf,
    /// `summary.json`, when the run finished with its case's scene.
    pub summary: Option<RunSummary>,
    /// The shear curve (stage 2 rows of `series.csv`) of a finished run.
    pub curve: Option<analysis::Curve>,
    /// Metrics of the shear curve (or why there are none).
    pub metrics: Result<TestMetrics, String>,
}

impl RunData {
    /// The metrics, when the run has them.
    pub fn m(&self) -> Option<&TestMetrics> {
        self.metrics.as_ref().ok()
    }

    /// The run's record, when it finished with its case's scene.
    pub fn s(&self) -> Option<&RunSummary> {
        self.summary.as_ref()
    }

    /// The dissociation figures of the record, if any.
    pub fn diss(&self) -> Option<&DissociationSummary> {
        self.s()?.dissociation.as_ref()
    }

    /// Axial strain (`0`) or volumetric strain (`1`) at the start (`k = 0`) or end
    /// (`1`) of dissociation; `None` when absent or not a number.
    pub fn diss_strain(&self, k: usize, which: usize) -> Option<f64> {
        finite(self.diss()?.strains[k][which])
    }

    /// Axial (`0`) or radial (`1`) stress at the start (`k = 0`) or end (`1`) of
    /// dissociation, Pa.
    pub fn diss_stress(&self, k: usize, which: usize) -> Option<f64> {
        finite(self.diss()?.stresses[k][which])
    }

    /// Wall time of the run, s.
    pub fn wall(&self) -> Option<f64> {
        self.s()?.wall_time_s
    }
}

/// Read every case of `dir`'s manifest: finished runs (scene hash checked) with their
/// metrics, the others marked. Metrics use the comparator's default options.
pub fn load(dir: &Path) -> Result<(Manifest, Vec<RunData>), PaperError> {
    let m = Manifest::read(dir)?;
    let out = run_data(&dir.join("runs"), &m.cases)?;
    Ok((m, out))
}

/// The runs of `cases` in `runs_dir/<id>`: finished runs (scene hash checked) with
/// their metrics, the others marked. Metrics use the comparator's default options.
pub fn run_data(runs_dir: &Path, cases: &[Case]) -> Result<Vec<RunData>, PaperError> {
    let opts = analysis::Options::default();
    let mut out = Vec::new();
    for c in cases {
        let rd = runs_dir.join(&c.id);
        let hash = c.hash()?;
        let summary = if super::finished(&rd, &hash) {
            RunSummary::read(&rd).ok()
        } else {
            None
        };
        let curve = match &summary {
            None if rd.join("summary.json").exists() => Err("its summary.json is of another scene".to_string()),
            None => Err("not run (or not finished)".to_string()),
            Some(_) => crate::harness::compare::read_shear_curve(&rd.join("series.csv")),
        };
        let metrics = curve
            .as_ref()
            .map_err(Clone::clone)
            .and_then(|c| analysis::metrics(c, &opts).map_err(|e| e.to_string()));
        out.push(RunData {
            case: c.clone(),
            dir: rd,
            summary,
            curve: curve.ok(),
            metrics,
        });
    }
    Ok(out)
}

/// Pass, fail, or not judged (missing runs, or a number shown without a tolerance).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Flag {
    /// Within the tolerance / the claim holds.
    Pass,
    /// Outside / the claim does not hold.
    Fail,
    /// Not judged (reason in the row).
    NotJudged,
}

impl Flag {
    fn of(ok: Option<bool>) -> Flag {
        match ok {
            Some(true) => Flag::Pass,
            Some(false) => Flag::Fail,
            None => Flag::NotJudged,
        }
    }

    fn text(self) -> &'static str {
        match self {
            Flag::Pass => "pass",
            Flag::Fail => "FAIL",
            Flag::NotJudged => "-",
        }
    }
}

/// One published number beside ours.
#[derive(Clone, Debug, Serialize)]
pub struct NumberRow {
    /// What is compared.
    pub what: String,
    /// The published value (in the unit of `unit`).
    pub published: f64,
    /// Ours, when the runs exist.
    pub ours: Option<f64>,
    /// Unit of both.
    pub unit: String,
    /// The tolerance (absolute in `unit`, or relative when `relative`).
    pub tolerance: Option<f64>,
    /// Whether the tolerance is relative (fraction of the published value).
    pub relative: bool,
    /// Where ours comes from, and the reason for the tolerance.
    pub note: String,
    /// The verdict.
    pub flag: Flag,
}

impl NumberRow {
    fn new(what: &str, published: f64, ours: Option<f64>, unit: &str, tol: Option<(f64, bool)>, note: &str) -> Self {
        let ok = match (ours, tol) {
            (Some(o), Some((t, rel))) if o.is_finite() => {
                let lim = if rel { t * published.abs() } else { t };
                Some((o - published).abs() <= lim)
            }
            _ => None,
        };
        NumberRow {
            what: what.into(),
            published,
            ours: ours.filter(|o| o.is_finite()),
            unit: unit.into(),
            tolerance: tol.map(|t| t.0),
            relative: tol.is_some_and(|t| t.1),
            note: note.into(),
            flag: Flag::of(ok),
        }
    }

    pub(super) fn cells(&self) -> [String; 7] {
        let diff = self.ours.map_or("-".into(), |o| {
            if self.published != 0.0 {
                format!(
                    "{:+.4} ({:+.0}%)",
                    o - self.published,
                    100.0 * (o / self.published - 1.0)
                )
            } else {
                format!("{:+.4}", o - self.published)
            }
        });
        let tol = match self.tolerance {
            None => "-".into(),
            Some(t) if self.relative => format!("±{:.0}%", 100.0 * t),
            Some(t) => format!("±{}", sig(t)),
        };
        [
            self.what.clone(),
            format!("{} {}", sig(self.published), self.unit).trim().into(),
            self.ours
                .map_or("not run".into(), |o| format!("{} {}", sig(o), self.unit).trim().into()),
            diff,
            tol,
            self.flag.text().into(),
            self.note.clone(),
        ]
    }
}

pub(super) const NUMBER_HEADER: [&str; 7] = [
    "quantity",
    "paper",
    "ours",
    "difference",
    "tolerance",
    "flag",
    "ours from; tolerance reason",
];

/// One qualitative claim of the paper with the criterion that checks it.
#[derive(Clone, Debug, Serialize)]
pub struct Claim {
    /// The claim, as the paper states it.
    pub claim: String,
    /// The criterion applied to our runs.
    pub criterion: String,
    /// The figures the criterion saw.
    pub evidence: String,
    /// True, false, or not judged (runs missing).
    pub flag: Flag,
}

/// The fitted equation (2): E50 = a (sigma'o / 1 kPa)^b + c E_hyd Sh^d.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct E50Fit {
    /// a, Pa.
    pub a: f64,
    /// b.
    pub b: f64,
    /// c.
    pub c: f64,
    /// d.
    pub d: f64,
    /// Root mean square relative residual of the fit.
    pub rms_rel: f64,
    /// Points fitted.
    pub n: usize,
}

impl E50Fit {
    /// E50 of the equation at `sigma` (Pa) and `sh` (fraction), Pa.
    pub fn eval(&self, sigma: f64, sh: f64) -> f64 {
        eq2(self.a, self.b, self.c, self.d, sigma, sh)
    }
}

/// Equation (2), Pa.
pub fn eq2(a: f64, b: f64, c: f64, d: f64, sigma: f64, sh: f64) -> f64 {
    let hyd = if sh > 0.0 { c * E_HYD * sh.powf(d) } else { 0.0 };
    a * (sigma / 1e3).powf(b) + hyd
}

/// Fit equation (2) to `(sigma'o Pa, Sh, E50 Pa)` points by least squares on relative
/// residuals (E50 spans two decades): for each (b, d) on a grid (b in [0, 1.5], d in
/// [0.1, 3], steps of 0.005), a and c >= 0 solve the linear problem exactly (or the
/// better one-term fit on the boundary); the best (b, d) wins. `None` with fewer than 4
/// points, without two stresses, or without a point with and one without hydrate.
pub fn fit_e50(points: &[(f64, f64, f64)]) -> Option<E50Fit> {
    let pts: Vec<_> = points
        .iter()
        .copied()
        .filter(|p| p.0 > 0.0 && p.1 >= 0.0 && p.2 > 0.0 && p.2.is_finite())
        .collect();
    let stresses = {
        let mut s: Vec<u64> = pts.iter().map(|p| p.0.to_bits()).collect();
        s.sort_unstable();
        s.dedup();
        s.len()
    };
    if pts.len() < 4 || stresses < 2 || !pts.iter().any(|p| p.1 > 0.0) || !pts.iter().any(|p| p.1 == 0.0) {
        return None;
    }
    let mut best: Option<(f64, [f64; 4])> = None;
    let mut try_bd = |b: f64, d: f64| {
        // Residual r_i = (a u_i + c v_i) / E_i - 1: least squares in (a, c).
        let (mut suu, mut suv, mut svv, mut su, mut sv) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for &(s, sh, e) in &pts {
            let u = (s / 1e3).powf(b) / e;
            let v = if sh > 0.0 { E_HYD * sh.powf(d) / e } else { 0.0 };
            suu += u * u;
            suv += u * v;
            svv += v * v;
            su += u;
            sv += v;
        }
        let det = suu * svv - suv * suv;
        let mut cands = vec![(su / suu, 0.0), (0.0, if svv > 0.0 { sv / svv } else { 0.0 })];
        if det.abs() > 1e-300 {
            let a = (su * svv - sv * suv) / det;
            let c = (suu * sv - suv * su) / det;
            if a >= 0.0 && c >= 0.0 {
                cands.push((a, c));
            }
        }
        for (a, c) in cands {
            let cost: f64 = pts
                .iter()
                .map(|&(s, sh, e)| (eq2(a, b, c, d, s, sh) / e - 1.0).powi(2))
                .sum();
            if cost.is_finite() && best.is_none_or(|(c, _)| cost < c) {
                best = Some((cost, [a, b, c, d]));
            }
        }
    };
    for i in 0..=300 {
        for j in 0..=580 {
            try_bd(0.005 * i as f64, 0.1 + 0.005 * j as f64);
        }
    }
    let (cost, [a, b, c, d]) = best?;
    Some(E50Fit {
        a,
        b,
        c,
        d,
        rms_rel: (cost / pts.len() as f64).sqrt(),
        n: pts.len(),
    })
}

/// Finders over the runs.
pub struct Runs<'a>(pub &'a [RunData]);

impl<'a> Runs<'a> {
    /// The runs of `group` for which `pick` holds.
    pub fn of(&self, group: Group, pick: impl Fn(&Case) -> bool) -> Vec<&'a RunData> {
        self.0
            .iter()
            .filter(|r| r.case.group == group && pick(&r.case))
            .collect()
    }

    /// The one run of `group` with `pick` (the first).
    pub fn one(&self, group: Group, pick: impl Fn(&Case) -> bool) -> Option<&'a RunData> {
        self.of(group, pick).into_iter().next()
    }

    /// Hydrate-free run of `density` at `sigma`.
    pub fn free(&self, density: Density, sigma: f64) -> Option<&'a RunData> {
        self.one(Group::Free, |c| c.density == density && c.confining == sigma)
    }

    /// Distributed run (Sh = 0: the same specimen without hydrate).
    pub fn dist(&self, density: Density, sigma: f64, sh: f64) -> Option<&'a RunData> {
        self.one(Group::Distributed, |c| {
            c.density == density && c.confining == sigma && c.saturation == sh
        })
    }

    /// Patchy run (seed 1); Sh = 0 is the hydrate-free loose run.
    pub fn patchy(&self, sigma: f64, sh: f64, clusters: usize) -> Option<&'a RunData> {
        if sh == 0.0 {
            return self.free(Density::Loose, sigma);
        }
        self.one(Group::Patchy, |c| {
            c.confining == sigma && c.saturation == sh && c.clusters == Some(clusters) && c.seed == 1
        })
    }
}

/// CSL fit over runs with metrics: at least two, sheared from at least two confining
/// stresses sigma'o (end states of one sigma'o differ in p' only by the shear, so a
/// line in e-log p' through them alone is no critical-state line).
pub fn csl_of(runs: &[&RunData]) -> Option<CslFit> {
    let with: Vec<&&RunData> = runs.iter().filter(|r| r.m().is_some()).collect();
    let first = with.first()?.case.confining;
    if with.len() < 2 || with.iter().all(|r| (r.case.confining - first).abs() <= 1e-6 * first) {
        return None;
    }
    let pts: Vec<CsPoint> = with.iter().filter_map(|r| r.m()).map(CsPoint::from).collect();
    analysis::fit_csl(&pts).ok()
}

/// Everything the report holds.
#[derive(Clone, Debug, Serialize)]
pub struct PaperReport {
    /// Specimen scale.
    pub scale: super::Scale,
    /// Published numbers beside ours.
    pub numbers: Vec<NumberRow>,
    /// Qualitative claims.
    pub claims: Vec<Claim>,
    /// Equation (2) fitted per density (dense, loose).
    pub e50_fits: Vec<(String, Option<E50Fit>)>,
    /// CSL fits by habit and Sh: (label, fit).
    pub csl: Vec<(String, Option<CslFit>)>,
    /// Runs: id, wall time s, steps, particles, peak q Pa, E50 Pa, status.
    pub runs: Vec<RunRow>,
    /// Figures written (stem, caption).
    pub figures: Vec<(String, String)>,
}

/// One line of the run table.
#[derive(Clone, Debug, Serialize)]
pub struct RunRow {
    /// Case id.
    pub id: String,
    /// Finished, missing, or the reason metrics are absent.
    pub status: String,
    /// Particles at the end.
    pub particles: Option<f64>,
    /// Steps.
    pub steps: Option<f64>,
    /// Wall time, s.
    pub wall_s: Option<f64>,
    /// Inertial number of the shear.
    pub inertial_number: Option<f64>,
    /// Peak q, Pa.
    pub peak_q: Option<f64>,
    /// E50, Pa.
    pub e50: Option<f64>,
    /// Secant moduli from the origin at 0.1% and 0.5% axial strain, Pa.
    pub secant: [Option<f64>; 2],
    /// Dilatancy over the critical-state window (-d eps_v / d eps_a).
    pub cs_dilatancy: Option<f64>,
    /// What the hydrate formation did (hydrate runs).
    pub formation: Option<crate::record::summary::FormationRecord>,
}

fn mpa(v: Option<f64>) -> Option<f64> {
    v.map(|x| x / 1e6)
}

/// Spearman rank correlation of (x, y) pairs (no ties expected); `None` below 3 pairs.
pub fn spearman(pairs: &[(f64, f64)]) -> Option<f64> {
    let n = pairs.len();
    if n < 3 {
        return None;
    }
    let rank = |v: Vec<f64>| -> Vec<f64> {
        let mut idx: Vec<usize> = (0..n).collect();
        idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
        let mut r = vec![0.0; n];
        for (k, &i) in idx.iter().enumerate() {
            r[i] = k as f64;
        }
        r
    };
    let rx = rank(pairs.iter().map(|p| p.0).collect());
    let ry = rank(pairs.iter().map(|p| p.1).collect());
    let d2: f64 = rx.iter().zip(&ry).map(|(a, b)| (a - b).powi(2)).sum();
    let n = n as f64;
    Some(1.0 - 6.0 * d2 / (n * (n * n - 1.0)))
}

/// A number, `None` for NaN (a `null` of the record).
pub fn finite(x: f64) -> Option<f64> {
    (!x.is_nan()).then_some(x)
}

#[cfg(test)]
mod tests;

mod build;
pub use build::*;
