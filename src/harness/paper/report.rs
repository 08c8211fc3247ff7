//! The paper report: every published number of the study beside ours with its
//! difference and a tolerance flag, every qualitative claim checked by a stated
//! criterion, the E50 equation (2) fitted to our runs, the figures and the run table;
//! written as `paper-report.md`, `paper-report.html` (self-contained) and
//! `paper-report.json`.
//!
//! Units: Pa inside; MPa and kPa in the report, as labelled.

use super::{figures, Case, Density, Group, Manifest, PaperError};
use crate::harness::compare::report::{html_escape, html_table, md_table};
use crate::record::analysis::{self, CsPoint, CslFit, TestMetrics};
use crate::record::csl::num as sig;
use serde::Serialize;
use std::fmt::Write as _;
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
    pub summary: Option<serde_json::Value>,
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

    /// A value of `summary.json` by a dotted path (`dissociation.strains.0.1`).
    fn get(&self, path: &str) -> Option<&serde_json::Value> {
        let mut v = self.summary.as_ref()?;
        for k in path.split('.') {
            v = match k.parse::<usize>() {
                Ok(i) => v.get(i)?,
                Err(_) => v.get(k)?,
            };
        }
        Some(v)
    }

    /// A number of `summary.json` by a dotted path.
    pub fn num(&self, path: &str) -> Option<f64> {
        self.get(path)?.as_f64()
    }

    /// A boolean of `summary.json` by a dotted path.
    pub fn flag(&self, path: &str) -> Option<bool> {
        self.get(path)?.as_bool()
    }

    /// Wall time of the run, s.
    pub fn wall(&self) -> Option<f64> {
        self.num("wall_time_s")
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
            std::fs::read_to_string(rd.join("summary.json"))
                .ok()
                .and_then(|t| serde_json::from_str(&t).ok())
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

    fn cells(&self) -> [String; 7] {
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

const NUMBER_HEADER: [&str; 7] = [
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
}

fn mpa(v: Option<f64>) -> Option<f64> {
    v.map(|x| x / 1e6)
}

/// Build the report from the runs (no files).
pub fn build(scale: super::Scale, runs: &[RunData]) -> PaperReport {
    let r = Runs(runs);
    let mut numbers = Vec::new();
    let mut claims = Vec::new();
    let small = scale == super::Scale::Small;
    let size_note = if small {
        " (small specimens: a few hundred grains, wide seed scatter)"
    } else {
        ""
    };

    // Porosities after 1 MPa.
    for (density, published) in [(Density::Dense, 0.361), (Density::Loose, 0.393)] {
        let run = r.free(density, 1e6);
        numbers.push(NumberRow::new(
            &format!("porosity after 1 MPa, {} (interior)", density.name()),
            published,
            run.and_then(|x| x.num("porosity_interior_consolidated")),
            "",
            Some((0.01, false)),
            &format!("inside a cylinder 2 mean diameters clear of walls and platens; ±0.01: seed scatter of the packing and the unstated measurement region{size_note}"),
        ));
        numbers.push(NumberRow::new(
            &format!("porosity after 1 MPa, {} (whole specimen)", density.name()),
            published,
            run.and_then(|x| x.num("porosity_consolidated")),
            "",
            None,
            "shown, not judged: the wall layers raise it (the paper's value is read as interior)",
        ));
    }

    // Hydrate-free CSL.
    let free_runs = r.of(Group::Free, |_| true);
    let free_csl = csl_of(&free_runs);
    let csl_note = format!(
        "CSL through the end states (eps_a >= 15%) of the six hydrate-free runs, e of the whole specimen{size_note}"
    );
    numbers.push(NumberRow::new(
        "hydrate-free lambda (log10)",
        0.103,
        free_csl.as_ref().map(|f| f.lambda),
        "",
        Some((0.3, true)),
        &format!("{csl_note}; ±30%: lambda rests on three stress levels per density"),
    ));
    numbers.push(NumberRow::new(
        "hydrate-free Gamma",
        0.959,
        free_csl.as_ref().map(|f| f.gamma),
        "",
        Some((0.05, false)),
        &format!("{csl_note}; ±0.05 in e: seed scatter of e_cs"),
    ));
    // The same CSL with e of the interior region (summary.json's e_cs_interior).
    let interior_runs: Vec<RunData> = free_runs
        .iter()
        .map(|x| {
            let mut x = (*x).clone();
            match (x.num("e_cs_interior"), x.metrics.as_mut()) {
                (Some(e), Ok(m)) if e.is_finite() => m.e_cs = e,
                _ => x.metrics = Err("no interior void ratio".into()),
            }
            x
        })
        .collect();
    let interior_csl = csl_of(&interior_runs.iter().collect::<Vec<_>>());
    for (what, published, ours) in [
        (
            "hydrate-free lambda (log10), interior region",
            0.103,
            interior_csl.as_ref().map(|f| f.lambda),
        ),
        (
            "hydrate-free Gamma, interior region",
            0.959,
            interior_csl.as_ref().map(|f| f.gamma),
        ),
    ] {
        numbers.push(NumberRow::new(
            what,
            published,
            ours,
            "",
            None,
            "shown, not judged: e inside the region two mean diameters clear of the walls (see docs/fidelity.md for \
             which reading the study chose)",
        ));
    }
    numbers.push(NumberRow::new(
        "hydrate-free phi_cs",
        25.0,
        free_csl.as_ref().map(|f| f.phi_cs_deg),
        "deg",
        Some((3.0, false)),
        &format!("{csl_note}; ±3 deg: end states not all steady at 20%"),
    ));
    numbers.push(NumberRow::new(
        "hydrate-free M",
        0.984,
        free_csl.as_ref().map(|f| f.m),
        "",
        Some((0.12, false)),
        "as phi_cs (±0.12 in M is ±3 deg near 25 deg)",
    ));

    // Patchy CSL by Sh (15 clusters, loose, three stresses).
    let patchy_fit = |sh: f64| -> Option<CslFit> {
        let rs: Vec<&RunData> = super::STRESSES.iter().filter_map(|&s| r.patchy(s, sh, 15)).collect();
        csl_of(&rs)
    };
    let patchy: Vec<(f64, Option<CslFit>)> = super::PATCHY_SH.iter().map(|&sh| (sh, patchy_fit(sh))).collect();
    let p_at = |sh: f64| patchy.iter().find(|p| p.0 == sh).and_then(|p| p.1.clone());
    numbers.push(NumberRow::new(
        "patchy phi_cs, Sh = 0",
        25.0,
        p_at(0.0).map(|f| f.phi_cs_deg),
        "deg",
        Some((3.0, false)),
        "the hydrate-free loose runs at three stresses; ±3 deg as above",
    ));
    numbers.push(NumberRow::new(
        "patchy phi_cs, Sh = 50%",
        41.0,
        p_at(0.5).map(|f| f.phi_cs_deg),
        "deg",
        Some((3.0, false)),
        "patchy Sh = 50%, 15 clusters, three stresses; ±3 deg as above",
    ));
    numbers.push(NumberRow::new(
        "patchy M, Sh = 50%",
        1.679,
        p_at(0.5).map(|f| f.m),
        "",
        Some((0.15, false)),
        "as phi_cs (±0.15 in M is about ±3 deg near 41 deg)",
    ));
    for sh in [0.2, 0.5] {
        numbers.push(NumberRow::new(
            &format!("patchy apparent cohesion, Sh = {:.0}%", 100.0 * sh),
            0.0,
            p_at(sh).map(|f| f.coulomb_c / 1e3),
            "kPa",
            Some((50.0, false)),
            "Coulomb intercept of the CSL; 'about zero' read as within 50 kPa (5% of the largest sigma'o)",
        ));
    }

    // E50: equation (2) fitted per density, and hydrate-free values.
    let mut e50_fits = Vec::new();
    let published = [
        (Density::Dense, [0.41e6, 0.69, 0.004, 0.5]),
        (Density::Loose, [0.72e6, 0.50, 0.02, 1.2]),
    ];
    for (density, [a, b, c, d]) in published {
        let pts: Vec<(f64, f64, f64)> = r
            .of(Group::Distributed, |x| x.density == density)
            .into_iter()
            .filter_map(|x| x.m().map(|m| (x.case.confining, x.case.saturation, m.e50)))
            .collect();
        let fit = fit_e50(&pts);
        let n_label = if density == Density::Dense {
            "n = 0.361"
        } else {
            "n = 0.393"
        };
        for (name, p, ours, unit, scale_to) in [
            ("a", a, fit.map(|f| f.a), "MPa", 1e-6),
            ("b", b, fit.map(|f| f.b), "", 1.0),
            ("c", c, fit.map(|f| f.c), "", 1.0),
            ("d", d, fit.map(|f| f.d), "", 1.0),
        ] {
            numbers.push(NumberRow::new(
                &format!("E50 equation (2), {n_label} ({}): {name}", density.name()),
                p * scale_to,
                ours.map(|o| o * scale_to),
                unit,
                None,
                "fitted to our distributed runs of this porosity (every Sh and stress the matrix has); shown, not judged: the four are correlated, the equation is judged below",
            ));
        }
        // The two equations compared where the matrix has runs.
        let rms = fit.map(|f| {
            let mut s = 0.0;
            let mut k = 0;
            for sigma in super::STRESSES {
                for sh in super::DISTRIBUTED_SH {
                    s += (f.eval(sigma, sh) / eq2(a, b, c, d, sigma, sh) - 1.0).powi(2);
                    k += 1;
                }
            }
            (s / k as f64).sqrt()
        });
        numbers.push(NumberRow::new(
            &format!("E50 equation (2), {n_label}: rms relative difference ours vs paper over the matrix"),
            0.0,
            rms,
            "",
            Some((0.3, false)),
            "both equations at the 12 (sigma'o, Sh) points; ±30%: E50 is read at a fraction of a percent of strain",
        ));
        e50_fits.push((density.name().to_string(), fit));
        let free_pts: &[(f64, f64)] = if density == Density::Dense {
            &[(1e6, 48.0), (1e5, 9.8)]
        } else {
            &[(1e6, 23.0)]
        };
        for &(sigma, value) in free_pts {
            numbers.push(NumberRow::new(
                &format!("E50 hydrate-free, {n_label}, {} MPa", sigma / 1e6),
                value,
                mpa(r.free(density, sigma).and_then(|x| x.m()).map(|m| m.e50)),
                "MPa",
                Some((0.3, true)),
                &format!("free-{} run; ±30% as above", density.name()),
            ));
        }
    }

    // Distributed CSL by Sh (per density).
    let mut csl = Vec::new();
    for density in [Density::Dense, Density::Loose] {
        for sh in super::DISTRIBUTED_SH {
            let rs: Vec<&RunData> = super::STRESSES.iter().filter_map(|&s| r.dist(density, s, sh)).collect();
            csl.push((
                format!("distributed {} Sh = {:.0}%", density.name(), 100.0 * sh),
                csl_of(&rs),
            ));
        }
    }
    for (sh, f) in &patchy {
        csl.push((format!("patchy loose 15 clusters Sh = {:.0}%", 100.0 * sh), f.clone()));
    }
    let dist_csl = |density: Density, sh: f64| {
        let label = format!("distributed {} Sh = {:.0}%", density.name(), 100.0 * sh);
        csl.iter().find(|c| c.0 == label).and_then(|c| c.1.clone())
    };
    for density in [Density::Dense, Density::Loose] {
        // The Sh values with a CSL (three stresses at full scale; Sh = 0 and 20% at small).
        let fits: Vec<(f64, CslFit)> = super::DISTRIBUTED_SH
            .iter()
            .filter_map(|&sh| dist_csl(density, sh).map(|f| (sh, f)))
            .collect();
        let ends = (fits.len() >= 2 && fits[0].0 == 0.0).then(|| (&fits[0], &fits[fits.len() - 1]));
        let hi = ends.map_or("-".into(), |e| format!("{:.0}%", 100.0 * e.1 .0));
        claims.push(Claim {
            claim: format!("distributed: phi_cs almost unchanged by Sh ({})", density.name()),
            criterion: "|phi_cs(largest Sh with a CSL) - phi_cs(Sh = 0)| <= 3 deg".into(),
            evidence: format!(
                "phi_cs {} deg at Sh = 0, {} deg at {hi}",
                ends.map_or("-".into(), |e| sig(e.0 .1.phi_cs_deg)),
                ends.map_or("-".into(), |e| sig(e.1 .1.phi_cs_deg)),
            ),
            flag: Flag::of(ends.map(|(a, b)| (a.1.phi_cs_deg - b.1.phi_cs_deg).abs() <= 3.0)),
        });
        claims.push(Claim {
            claim: format!("distributed: apparent cohesion grows with Sh ({})", density.name()),
            criterion:
                "the Coulomb intercept c rises strictly over the Sh values with a CSL (Sh = 0 and at least one more)"
                    .into(),
            evidence: fits
                .iter()
                .map(|(sh, f)| format!("c = {} kPa at Sh = {:.0}%", sig(f.coulomb_c / 1e3), 100.0 * sh))
                .collect::<Vec<_>>()
                .join(", "),
            flag: Flag::of(ends.map(|_| fits.windows(2).all(|w| w[1].1.coulomb_c > w[0].1.coulomb_c))),
        });
        claims.push(Claim {
            claim: format!(
                "distributed: lambda and Gamma change markedly with Sh ({})",
                density.name()
            ),
            criterion: "largest Sh with a CSL against Sh = 0: lambda changes by 25% (at least 0.0025) or Gamma by 0.05"
                .into(),
            evidence: format!(
                "lambda {} -> {}, Gamma {} -> {} (Sh = 0 -> {hi})",
                ends.map_or("-".into(), |e| sig(e.0 .1.lambda)),
                ends.map_or("-".into(), |e| sig(e.1 .1.lambda)),
                ends.map_or("-".into(), |e| sig(e.0 .1.gamma)),
                ends.map_or("-".into(), |e| sig(e.1 .1.gamma)),
            ),
            flag: Flag::of(ends.map(|(a, b)| {
                (b.1.lambda - a.1.lambda).abs() >= 0.25 * a.1.lambda.abs().max(0.01)
                    || (b.1.gamma - a.1.gamma).abs() >= 0.05
            })),
        });
    }

    // Trends with Sh (distributed, every density and stress).
    let series = |metric: &dyn Fn(&TestMetrics) -> f64| -> Vec<(String, Vec<Option<f64>>)> {
        let mut out = Vec::new();
        for density in [Density::Dense, Density::Loose] {
            for sigma in super::STRESSES {
                let v = super::DISTRIBUTED_SH
                    .iter()
                    .map(|&sh| r.dist(density, sigma, sh).and_then(|x| x.m()).map(metric))
                    .collect();
                out.push((format!("{} {} MPa", density.name(), sigma / 1e6), v));
            }
        }
        out
    };
    for (what, metric, scale_to, unit) in [
        (
            "stiffness E50",
            &(|m: &TestMetrics| m.e50) as &dyn Fn(&TestMetrics) -> f64,
            1e-6,
            "MPa",
        ),
        ("peak strength", &|m: &TestMetrics| m.peak_q, 1e-6, "MPa"),
        (
            "dilation (largest -d eps_v / d eps_a)",
            &|m: &TestMetrics| m.max_dilatancy,
            1.0,
            "",
        ),
    ] {
        let s = series(metric);
        let judged: Vec<bool> = s
            .iter()
            .filter(|(_, v)| v.iter().all(Option::is_some))
            .map(|(_, v)| v.windows(2).all(|w| w[1] > w[0]))
            .collect();
        let ok = (!judged.is_empty()).then(|| judged.iter().all(|&b| b));
        claims.push(Claim {
            claim: format!("{what} rises with Sh (distributed)"),
            criterion: "rises strictly over Sh = 0, 5, 20, 50% in every density and stress with all four runs".into(),
            evidence: s
                .iter()
                .map(|(k, v)| format!("{k}: {} {unit}", list(v, scale_to)))
                .collect::<Vec<_>>()
                .join("; "),
            flag: Flag::of(ok),
        });
    }
    // With density: dense above loose at equal stress and Sh.
    let mut pairs = Vec::new();
    for sigma in super::STRESSES {
        for sh in super::DISTRIBUTED_SH {
            if let (Some(d), Some(l)) = (
                r.dist(Density::Dense, sigma, sh).and_then(|x| x.m()),
                r.dist(Density::Loose, sigma, sh).and_then(|x| x.m()),
            ) {
                pairs.push((d.peak_q > l.peak_q, d.e50 > l.e50, d.max_dilatancy > l.max_dilatancy));
            }
        }
    }
    claims.push(Claim {
        claim: "stiffness, peak strength and dilation rise with density".into(),
        criterion: "dense above loose in E50, peak q and largest dilatancy for every (stress, Sh) pair run".into(),
        evidence: format!(
            "{} pairs: peak q {} / E50 {} / dilatancy {} of them dense > loose",
            pairs.len(),
            pairs.iter().filter(|p| p.0).count(),
            pairs.iter().filter(|p| p.1).count(),
            pairs.iter().filter(|p| p.2).count()
        ),
        flag: Flag::of((!pairs.is_empty()).then(|| pairs.iter().all(|p| p.0 && p.1 && p.2))),
    });
    // Dense softens, loose contracts.
    let dense: Vec<&TestMetrics> = super::STRESSES
        .iter()
        .filter_map(|&s| r.free(Density::Dense, s).and_then(|x| x.m()))
        .collect();
    claims.push(Claim {
        claim: "dense sand softens after the peak".into(),
        criterion: "q at critical state (mean over eps_a >= 15%) below 95% of the peak in every hydrate-free dense run"
            .into(),
        evidence: dense
            .iter()
            .map(|m| format!("q_cs / q_peak = {:.3}", m.q_cs / m.peak_q))
            .collect::<Vec<_>>()
            .join(", "),
        flag: Flag::of((dense.len() == 3).then(|| dense.iter().all(|m| m.q_cs < 0.95 * m.peak_q))),
    });
    let loose: Vec<(f64, f64)> = super::STRESSES
        .iter()
        .filter_map(|&s| r.free(Density::Loose, s))
        .filter_map(|x| x.curve.as_ref())
        .map(|c| {
            let max = c.eps_v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (max, c.eps_v.last().copied().unwrap_or(f64::NAN))
        })
        .collect();
    claims.push(Claim {
        claim: "loose sand contracts monotonically".into(),
        criterion: "in every hydrate-free loose run the volumetric strain never falls more than 0.002 below its running maximum (no dilation phase), judged at the end".into(),
        evidence: loose
            .iter()
            .map(|(m, e)| format!("max eps_v {:.4}, final {:.4}", m, e))
            .collect::<Vec<_>>()
            .join("; "),
        flag: Flag::of((loose.len() == 3).then(|| loose.iter().all(|(m, e)| m - e <= 0.002))),
    });
    // Patchy against distributed (Sh = 20%, loose).
    let mut ratios = Vec::new();
    for sigma in super::STRESSES {
        if let (Some(p), Some(d)) = (
            r.patchy(sigma, 0.2, 15).and_then(|x| x.m()),
            r.dist(Density::Loose, sigma, 0.2).and_then(|x| x.m()),
        ) {
            ratios.push(p.peak_q / d.peak_q);
        }
    }
    claims.push(Claim {
        claim: "patchy strength slightly below distributed for Sh < 50%".into(),
        criterion: format!(
            "peak q patchy / distributed at Sh = 20% (loose, each stress) in [0.75, 1){}",
            if small {
                "; the small scale compares a D 6 mm patchy with a D 4 mm distributed specimen"
            } else {
                ""
            }
        ),
        evidence: format!(
            "ratios {}",
            ratios.iter().map(|x| format!("{x:.3}")).collect::<Vec<_>>().join(", ")
        ),
        flag: Flag::of((!ratios.is_empty()).then(|| ratios.iter().all(|x| (0.75..1.0).contains(x)))),
    });
    // Clusters.
    let cl: Vec<(f64, f64, f64)> = super::CLUSTERS
        .iter()
        .filter_map(|&c| {
            r.patchy(1e6, 0.2, c)
                .and_then(|x| x.m())
                .map(|m| (c as f64, m.peak_q, m.max_dilatancy))
        })
        .collect();
    let rho_q = spearman(&cl.iter().map(|x| (x.0, x.1)).collect::<Vec<_>>());
    let rho_d = spearman(&cl.iter().map(|x| (x.0, x.2)).collect::<Vec<_>>());
    claims.push(Claim {
        claim: "at equal Sh, more and smaller clusters give higher strength and dilation".into(),
        criterion: "Spearman rank correlation of the cluster count (5-25, Sh = 20%, 1 MPa) with peak q and with the largest dilatancy both > 0".into(),
        evidence: format!(
            "{} runs; rho(peak q) = {}, rho(dilatancy) = {}; peak q {} MPa",
            cl.len(),
            rho_q.map_or("-".into(), |x| format!("{x:.2}")),
            rho_d.map_or("-".into(), |x| format!("{x:.2}")),
            cl.iter().map(|x| format!("{:.3}", x.1 / 1e6)).collect::<Vec<_>>().join(", ")
        ),
        flag: Flag::of((cl.len() == super::CLUSTERS.len()).then(|| rho_q.unwrap_or(0.0) > 0.0 && rho_d.unwrap_or(0.0) > 0.0)),
    });
    // Seeds of the patchy base case.
    let seeds: Vec<f64> = r
        .of(Group::Patchy, |c| {
            c.confining == 1e6 && c.saturation == 0.2 && c.clusters == Some(15)
        })
        .into_iter()
        .filter_map(|x| x.m().map(|m| m.peak_q))
        .collect();
    if let Some(s) = crate::harness::compare::Stat::of(&seeds) {
        claims.push(Claim {
            claim: "patch positions matter in small specimens (spread over seeds)".into(),
            criterion: "shown, not judged: peak q over the seeds of the patchy base case".into(),
            evidence: format!("{} seeds: {:.3} ± {:.3} MPa", seeds.len(), s.mean / 1e6, s.sd / 1e6),
            flag: Flag::NotJudged,
        });
    }

    // Dissociation.
    let free_strength = r.dist(Density::Loose, 1e6, 0.0).and_then(|x| x.m()).map(|m| m.peak_q);
    let diss = |b: &str| {
        r.of(Group::Dissociation, |c| {
            c.boundary.is_some_and(|x| format!("{x:?}").eq_ignore_ascii_case(b))
        })
    };
    let cs = diss("cs");
    let cs_ok: Vec<bool> = cs
        .iter()
        .filter_map(|x| {
            let ev = [x.num("dissociation.strains.0.1")?, x.num("dissociation.strains.1.1")?];
            let q0 = x.num("dissociation.deviatoric.1")?;
            let failed = x.flag("dissociation.failed")?;
            let fs = free_strength?;
            Some(ev[1] > ev[0] && failed == (q0 > fs))
        })
        .collect();
    claims.push(Claim {
        claim: "CS: contraction; failure only if q exceeds the hydrate-free strength".into(),
        criterion: "for both levels: eps_v rises during dissociation, and the run fails exactly when q0 is above the peak q of the same specimen without hydrate".into(),
        evidence: dissociation_evidence(&cs, free_strength),
        flag: Flag::of((cs_ok.len() == 2).then(|| cs_ok.iter().all(|&b| b))),
    });
    let zs = diss("zs");
    let zs_ok: Vec<bool> = zs
        .iter()
        .filter_map(|x| {
            let s = [
                x.num("dissociation.stresses.0.0")?,
                x.num("dissociation.stresses.0.1")?,
                x.num("dissociation.stresses.1.0")?,
                x.num("dissociation.stresses.1.1")?,
            ];
            Some(s[2] <= 0.5 * s[0] && s[3] <= 0.5 * s[1])
        })
        .collect();
    claims.push(Claim {
        claim: "ZS: vertical and lateral stresses fall sharply".into(),
        criterion: "for both levels: sigma_a and sigma_r at the end at most half their values at the start".into(),
        evidence: dissociation_evidence(&zs, free_strength),
        flag: Flag::of((zs_ok.len() == 2).then(|| zs_ok.iter().all(|&b| b))),
    });
    let k0 = diss("k0");
    let k0_ok: Vec<bool> = k0
        .iter()
        .filter_map(|x| {
            let ea = [x.num("dissociation.strains.0.0")?, x.num("dissociation.strains.1.0")?];
            Some(ea[1] > ea[0] + 1e-3 && !x.flag("dissociation.failed")?)
        })
        .collect();
    claims.push(Claim {
        claim: "K0: vertical contraction without failure".into(),
        criterion: "for both levels: axial strain grows by more than 0.1% during dissociation and the run does not fail".into(),
        evidence: dissociation_evidence(&k0, free_strength),
        flag: Flag::of((k0_ok.len() == 2).then(|| k0_ok.iter().all(|&b| b))),
    });

    let run_rows = runs
        .iter()
        .map(|x| RunRow {
            id: x.case.id.clone(),
            status: match (&x.summary, &x.metrics) {
                (None, Err(e)) => e.clone(),
                (_, Err(e)) if x.case.group == Group::Dissociation => format!("finished (dissociation; {e})"),
                (_, Err(e)) => format!("finished, no metrics: {e}"),
                _ => "finished".into(),
            },
            particles: x.num("particles"),
            steps: x.num("steps"),
            wall_s: x.wall(),
            inertial_number: x.num("inertial_number"),
            peak_q: x.m().map(|m| m.peak_q),
            e50: x.m().map(|m| m.e50),
        })
        .collect();
    PaperReport {
        scale,
        numbers,
        claims,
        e50_fits,
        csl,
        runs: run_rows,
        figures: Vec::new(),
    }
}

fn dissociation_evidence(runs: &[&RunData], free: Option<f64>) -> String {
    let mut parts: Vec<String> = runs
        .iter()
        .map(|x| {
            let n = |p: &str| x.num(p).map_or("-".into(), |v| format!("{:.3}", v / 1e6));
            let e = |p: &str| x.num(p).map_or("-".into(), |v| format!("{v:.4}"));
            format!(
                "{}: q0 {} MPa, sigma_a {} -> {} MPa, sigma_r {} -> {} MPa, eps_a {} -> {}, eps_v {} -> {}, failed {}",
                x.case.id,
                n("dissociation.deviatoric.1"),
                n("dissociation.stresses.0.0"),
                n("dissociation.stresses.1.0"),
                n("dissociation.stresses.0.1"),
                n("dissociation.stresses.1.1"),
                e("dissociation.strains.0.0"),
                e("dissociation.strains.1.0"),
                e("dissociation.strains.0.1"),
                e("dissociation.strains.1.1"),
                x.flag("dissociation.failed").map_or("-".into(), |b| b.to_string())
            )
        })
        .collect();
    if let Some(f) = free {
        parts.push(format!("hydrate-free strength {:.3} MPa", f / 1e6));
    }
    parts.join("; ")
}

fn list(v: &[Option<f64>], scale: f64) -> String {
    v.iter()
        .map(|x| x.map_or("-".into(), |x| sig(x * scale)))
        .collect::<Vec<_>>()
        .join(", ")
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

/// Load the runs of `dir`, draw the figures into `dir/figures`, and write
/// `paper-report.{md,html,json}` into `dir`. `meta` lines go into the metadata section.
pub fn write(dir: &Path, meta: &[String]) -> Result<PaperReport, PaperError> {
    let (manifest, runs) = load(dir)?;
    let mut rep = build(manifest.scale, &runs);
    let fig_dir = dir.join("figures");
    std::fs::create_dir_all(&fig_dir).map_err(super::io_err(&fig_dir))?;
    let (figs, fig_problems) = figures::all(&Runs(&runs), &rep, &fig_dir);
    rep.figures = figs.iter().map(|f| (f.stem.clone(), f.caption.clone())).collect();

    let numbers: Vec<[String; 7]> = rep.numbers.iter().map(NumberRow::cells).collect();
    let claims: Vec<[String; 4]> = rep
        .claims
        .iter()
        .map(|c| {
            [
                c.claim.clone(),
                c.criterion.clone(),
                c.evidence.clone(),
                match c.flag {
                    Flag::Pass => "true".into(),
                    Flag::Fail => "FAIL (false)".into(),
                    Flag::NotJudged => "-".into(),
                },
            ]
        })
        .collect();
    let e50: Vec<[String; 7]> = rep
        .e50_fits
        .iter()
        .map(|(k, f)| match f {
            Some(f) => [
                k.clone(),
                sig(f.a / 1e6),
                sig(f.b),
                sig(f.c),
                sig(f.d),
                format!("{:.1}%", 100.0 * f.rms_rel),
                f.n.to_string(),
            ],
            None => [
                k.clone(),
                "-".into(),
                "-".into(),
                "-".into(),
                "-".into(),
                "-".into(),
                "too few runs".into(),
            ],
        })
        .collect();
    let csl: Vec<[String; 6]> = rep
        .csl
        .iter()
        .map(|(k, f)| match f {
            Some(f) => [
                k.clone(),
                f.n.to_string(),
                format!("{:.3} ({:.1} deg)", f.m, f.phi_cs_deg),
                format!("{:.0}", f.coulomb_c / 1e3),
                format!("{:.4}", f.lambda),
                format!("{:.3}", f.gamma),
            ],
            None => [k.clone(), "-".into(), "-".into(), "-".into(), "-".into(), "-".into()],
        })
        .collect();
    let run_rows: Vec<[String; 8]> = rep
        .runs
        .iter()
        .map(|x| {
            let o = |v: Option<f64>, f: &dyn Fn(f64) -> String| v.map_or("-".into(), f);
            [
                x.id.clone(),
                x.status.clone(),
                o(x.particles, &|v| format!("{v:.0}")),
                o(x.steps, &|v| format!("{v:.0}")),
                o(x.wall_s, &|v| format!("{v:.0}")),
                o(x.inertial_number, &|v| format!("{v:.1e}")),
                o(x.peak_q, &|v| format!("{:.3}", v / 1e6)),
                o(x.e50, &|v| format!("{:.1}", v / 1e6)),
            ]
        })
        .collect();
    let total_wall: f64 = rep.runs.iter().filter_map(|x| x.wall_s).sum();
    let finished = rep.runs.iter().filter(|x| x.wall_s.is_some()).count();
    let verdict = format!(
        "{} published numbers judged: {} within tolerance, {} outside; {} claims judged: {} true, {} false; {} of {} runs finished ({:.0} s of run wall time in all).",
        rep.numbers.iter().filter(|n| n.flag != Flag::NotJudged).count(),
        rep.numbers.iter().filter(|n| n.flag == Flag::Pass).count(),
        rep.numbers.iter().filter(|n| n.flag == Flag::Fail).count(),
        rep.claims.iter().filter(|n| n.flag != Flag::NotJudged).count(),
        rep.claims.iter().filter(|n| n.flag == Flag::Pass).count(),
        rep.claims.iter().filter(|n| n.flag == Flag::Fail).count(),
        finished,
        rep.runs.len(),
        total_wall
    );
    const CLAIM_HEADER: [&str; 4] = ["claim (paper)", "criterion", "ours", "holds"];
    const E50_HEADER: [&str; 7] = ["density", "a (MPa)", "b", "c", "d", "rms rel. residual", "points"];
    const CSL_HEADER: [&str; 6] = ["set", "points", "M (phi_cs)", "c (kPa)", "lambda", "Gamma"];
    const RUN_HEADER: [&str; 8] = [
        "run",
        "status",
        "particles",
        "steps",
        "wall (s)",
        "I",
        "peak q (MPa)",
        "E50 (MPa)",
    ];
    let title = format!(
        "hydem: Jung, Santamarina & Soga (2012) reproduced ({} scale{})",
        manifest.scale.name(),
        manifest
            .reading
            .as_ref()
            .map_or(String::new(), |r| format!(", reading {r} of docs/fidelity.md"))
    );
    let mut md = format!("# {title}\n\n{verdict}\n\n");
    let _ = write!(
        md,
        "## Published numbers beside ours\n\n{}\n",
        md_table(NUMBER_HEADER, &numbers)
    );
    let _ = write!(
        md,
        "## Claims of the paper, checked\n\n{}\n",
        md_table(CLAIM_HEADER, &claims)
    );
    let _ = write!(
        md,
        "## E50 equation (2) fitted to our runs\n\nE50 = a (sigma'o / 1 kPa)^b + c E_hyd Sh^d, E_hyd = 8.4 GPa, least squares on relative residuals over the distributed runs (Sh = 0 included) of each density.\n\n{}\n",
        md_table(E50_HEADER, &e50)
    );
    let _ = write!(md, "## Critical-state lines\n\n{}\n", md_table(CSL_HEADER, &csl));
    md.push_str("## Figures\n\n");
    for f in &figs {
        let _ = writeln!(md, "![{}](figures/{}.svg)\n\n*{}*\n", f.caption, f.stem, f.caption);
    }
    for p in &fig_problems {
        let _ = writeln!(md, "- not drawn: {p}");
    }
    let _ = write!(md, "\n## Runs\n\n{}\n", md_table(RUN_HEADER, &run_rows));
    md.push_str("## Metadata\n\n");
    for l in meta {
        let _ = writeln!(md, "- {l}");
    }
    let md_path = dir.join("paper-report.md");
    std::fs::write(&md_path, md).map_err(super::io_err(&md_path))?;

    let mut h = format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title>\n<style>\n\
         body{{font-family:sans-serif;max-width:1300px;margin:2em auto;padding:0 1em;color:#222}}\n\
         table{{border-collapse:collapse;margin:1em 0;font-size:0.85em}}td,th{{border:1px solid #bbb;padding:3px 6px;text-align:left;vertical-align:top}}\n\
         th{{background:#eee}}tr.fail td{{background:#fdd}}\n\
         figure{{display:inline-block;margin:0.5em;vertical-align:top}}figcaption{{font-size:0.85em;max-width:640px}}\n\
         </style></head><body>\n<h1>{}</h1>\n<p>{}</p>\n",
        html_escape(&title),
        html_escape(&title),
        html_escape(&verdict)
    );
    let _ = write!(
        h,
        "<h2>Published numbers beside ours</h2>\n{}",
        html_table(NUMBER_HEADER, &numbers)
    );
    let _ = write!(
        h,
        "<h2>Claims of the paper, checked</h2>\n{}",
        html_table(CLAIM_HEADER, &claims)
    );
    let _ = write!(
        h,
        "<h2>E50 equation (2) fitted to our runs</h2>\n{}",
        html_table(E50_HEADER, &e50)
    );
    let _ = write!(h, "<h2>Critical-state lines</h2>\n{}", html_table(CSL_HEADER, &csl));
    h.push_str("<h2>Figures</h2>\n");
    for f in &figs {
        let svg = std::fs::read_to_string(fig_dir.join(format!("{}.svg", f.stem))).unwrap_or_default();
        let svg = svg.find("<svg").map_or(svg.as_str(), |i| &svg[i..]);
        let _ = writeln!(
            h,
            "<figure>{svg}<figcaption>{}</figcaption></figure>",
            html_escape(&f.caption)
        );
    }
    if !fig_problems.is_empty() {
        h.push_str("<ul>\n");
        for p in &fig_problems {
            let _ = writeln!(h, "<li>not drawn: {}</li>", html_escape(p));
        }
        h.push_str("</ul>\n");
    }
    let _ = write!(h, "<h2>Runs</h2>\n{}", html_table(RUN_HEADER, &run_rows));
    h.push_str("<h2>Metadata</h2>\n<ul>\n");
    for l in meta {
        let _ = writeln!(h, "<li>{}</li>", html_escape(l));
    }
    h.push_str("</ul>\n</body></html>\n");
    let html_path = dir.join("paper-report.html");
    std::fs::write(&html_path, h).map_err(super::io_err(&html_path))?;
    let json_path = dir.join("paper-report.json");
    let json = serde_json::to_string_pretty(&rep).unwrap_or_default() + "\n";
    std::fs::write(&json_path, json).map_err(super::io_err(&json_path))?;
    Ok(rep)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_e50_recovers_the_papers_dense_parameters_from_their_own_equation() {
        let (a, b, c, d) = (0.41e6, 0.69, 0.004, 0.5);
        let mut pts = Vec::new();
        for s in super::super::STRESSES {
            for sh in super::super::DISTRIBUTED_SH {
                pts.push((s, sh, eq2(a, b, c, d, s, sh)));
            }
        }
        let f = fit_e50(&pts).unwrap();
        assert!((f.b - b).abs() < 0.006 && (f.d - d).abs() < 0.006, "{f:?}");
        assert!((f.a / a - 1.0).abs() < 0.03 && (f.c / c - 1.0).abs() < 0.03, "{f:?}");
        assert!(f.rms_rel < 0.01, "{f:?}");
        // Without a hydrate-free point the split into the two terms is not identified.
        let hyd: Vec<_> = pts.iter().copied().filter(|p| p.1 > 0.0).collect();
        assert!(fit_e50(&hyd).is_none());
    }

    #[test]
    fn spearman_of_monotone_and_reversed_pairs() {
        let up: Vec<(f64, f64)> = (0..5).map(|i| (i as f64, (i * i) as f64)).collect();
        assert_eq!(spearman(&up), Some(1.0));
        let down: Vec<(f64, f64)> = up.iter().map(|p| (p.0, -p.1)).collect();
        assert_eq!(spearman(&down), Some(-1.0));
        assert_eq!(spearman(&up[..2]), None);
    }

    #[test]
    fn a_number_row_is_flagged_against_its_tolerance() {
        let r = NumberRow::new("x", 0.361, Some(0.365), "", Some((0.01, false)), "");
        assert_eq!(r.flag, Flag::Pass);
        let r = NumberRow::new("x", 48.0, Some(2877.0), "MPa", Some((0.3, true)), "");
        assert_eq!(r.flag, Flag::Fail);
        let r = NumberRow::new("x", 48.0, None, "MPa", Some((0.3, true)), "");
        assert_eq!(r.flag, Flag::NotJudged);
        assert_eq!(r.cells()[2], "not run");
    }
}
