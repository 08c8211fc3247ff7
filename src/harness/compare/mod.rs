//! The cross-code comparator (`hydem compare`): the same triaxial scenes run in the
//! Rust solver, YADE and LIGGGHTS from the same specimens, the same metrics read from
//! every run, and every metric judged across codes.
//!
//! Replicas: by default replica k is the scene with its seed + k, an independent
//! specimen prepared once by the Rust solver and run by every code from the same file,
//! grains at rest; checks pair two codes' runs of the same specimen. With `--perturbed`
//! the replicas are copies of one specimen instead, replica k >= 1 with every grain
//! centre moved by a deterministic pseudo-random offset of at most `perturbation`
//! (default 1e-12 m) per coordinate: they sample the chaos of the shear only.
//!
//! The decision rule of each check and its power are in [`power`]: the difference of
//! the means (paired per specimen when the replicas are independent specimens), its
//! standard error, the minimum detectable difference at the replica count, and a
//! threshold that catches a difference of the tolerance with the stated power while a
//! negligible one is flagged at most at the stated false-alarm rate. What runs is in
//! `execute` (re-exported here), the plots in [`figures`], the report in [`report`].

mod curves;
mod execute;
pub mod figures;
pub mod planted;
pub mod power;
pub mod report;
pub mod sweep;
pub mod tolerances;
pub use curves::*;
pub use execute::*;

use crate::harness::deck::Code;
use crate::record::analysis::{self, Curve, TestMetrics};
use crate::record::metric::Metric;
use crate::record::summary::RunSummary;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
pub use tolerances::Tolerances;

/// Errors of the comparator that stop it before a report. Each renders as one line.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    /// A run directory cannot be read.
    #[error("run {dir}: {msg}")]
    Run {
        /// Directory.
        dir: String,
        /// Why.
        msg: String,
    },
    /// Bad arguments.
    #[error("{0}")]
    Usage(String),
    /// Output could not be written.
    #[error("cannot write {path}: {msg}")]
    Write {
        /// File.
        path: String,
        /// Why.
        msg: String,
    },
}

/// One finished run as the comparator reads it (`summary.json`, `series.csv`).
#[derive(Clone, Debug, Serialize)]
pub struct RunRecord {
    /// Its directory.
    pub dir: PathBuf,
    /// Which code ran it.
    pub solver: Code,
    /// Scene name.
    pub scene: String,
    /// Scene hash (SHA-256 of the canonical scene).
    pub scene_hash: String,
    /// Replica index (0: the specimen as prepared), when the comparator made it.
    pub replica: Option<usize>,
    /// Which specimen the run started from, when the comparator made it (file
    /// `specimen`): `seed <n>` for an independent specimen (replicas from seeds), or
    /// `perturbed <k> of seed <n>` for a copy of one specimen moved by a perturbation.
    /// Checks pair two codes' runs of the same independent specimen.
    pub specimen: Option<String>,
    /// The code's version line, if known.
    pub code_version: Option<String>,
    /// Grains.
    pub particles: usize,
    /// Time step, s.
    pub dt: f64,
    /// Steps run.
    pub steps: u64,
    /// Wall time, s.
    pub wall_time_s: f64,
    /// Axial strain rate of the shear, 1/s.
    pub strain_rate: f64,
    /// Inertial number of the shear, when the run recorded it.
    pub inertial_number: Option<f64>,
    /// Whether the specimen holds hydrate (such scenes stay out of the CSL of the sand).
    pub hydrate: bool,
    /// The shear curve.
    #[serde(skip)]
    pub curve: Curve,
    /// The dissociation stage, when the run has one.
    #[serde(skip)]
    pub diss_curve: Option<analysis::DissociationCurve>,
    /// Metrics of the smoothed curve, or why they could not be computed.
    pub metrics: Result<TestMetrics, String>,
}

/// Read a finished run directory (Rust or converted reference run) and compute its
/// metrics with `options`.
pub fn load_run(dir: &Path, options: &analysis::Options) -> Result<RunRecord, CompareError> {
    let fail = |msg: String| CompareError::Run {
        dir: dir.display().to_string(),
        msg,
    };
    let s = RunSummary::read(dir).map_err(|e| fail(e.to_string()))?;
    let solver = s
        .code()
        .map_err(|c| fail(format!("unknown code {c:?} in summary.json")))?;
    let scene = s
        .scene
        .clone()
        .ok_or_else(|| fail("summary.json has no scene".into()))?;
    let curve = read_shear_curve(&dir.join("series.csv")).map_err(fail)?;
    let mut metrics = analysis::metrics(&curve, options).map_err(|e| e.to_string());
    let mut diss_curve = None;
    if let Some(d) = s.dissociation.as_ref() {
        // A shear to q0 is too short for the shear's metrics: the stage's own judge it.
        let diss = read_dissociation_curve(&dir.join("series.csv")).map_err(fail)?;
        let mut m = metrics.unwrap_or_default();
        analysis::dissociation_metrics(&diss, d.duration, &mut m);
        metrics = if m.diss_eps_a.is_finite() {
            Ok(m)
        } else {
            Err(format!("dissociation: {} rows, too few to measure", diss.time.len()))
        };
        diss_curve = Some(diss);
    }
    let replica = std::fs::read_to_string(dir.join("replica"))
        .ok()
        .and_then(|t| t.trim().parse().ok());
    let specimen = std::fs::read_to_string(dir.join("specimen"))
        .ok()
        .map(|t| t.trim().to_string())
        .filter(|t| !t.is_empty());
    Ok(RunRecord {
        dir: dir.to_path_buf(),
        solver,
        scene,
        scene_hash: s.scene_hash.unwrap_or_default(),
        replica,
        specimen,
        code_version: s.code_version.or_else(|| s.version.map(|v| format!("hydem {v}"))),
        particles: s.particles.unwrap_or(0),
        dt: s.dt.unwrap_or(f64::NAN),
        steps: s.steps.unwrap_or(0),
        wall_time_s: s.wall_time_s.unwrap_or(f64::NAN),
        strain_rate: s.strain_rate.unwrap_or(f64::NAN),
        inertial_number: s.inertial_number,
        hydrate: s.hydrate.is_some(),
        curve,
        diss_curve,
        metrics,
    })
}

/// Mean, standard deviation and count of one metric over a code's replicas.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Stat {
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (n - 1); 0 for one value.
    pub sd: f64,
    /// Values.
    pub n: usize,
}

impl Stat {
    /// Of a non-empty list of finite values.
    pub fn of(values: &[f64]) -> Option<Stat> {
        let v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            return None;
        }
        let n = v.len();
        let mean = v.iter().sum::<f64>() / n as f64;
        let sd = if n > 1 {
            (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        } else {
            0.0
        };
        Some(Stat { mean, sd, n })
    }
}

/// One metric of one scene (or of the CSL) for a pair of codes.
#[derive(Clone, Debug, Serialize)]
pub struct Check {
    /// Scene name, or `CSL` for the critical-state line over the scenes (`CSL@VALUE`
    /// over the scenes in a code's terms).
    pub scope: String,
    /// The metric.
    pub metric: Metric,
    /// First code (the reference of a relative tolerance).
    pub a: Code,
    /// Second code.
    pub b: Code,
    /// Over a's replicas.
    pub a_stat: Stat,
    /// Over b's replicas.
    pub b_stat: Stat,
    /// The tolerance in the metric's unit.
    pub tolerance: f64,
    /// The verdict: the difference (mean_b - mean_a), its standard error, the
    /// minimum detectable difference, the threshold, pass or fail, underpowered or not.
    #[serde(flatten)]
    pub verdict: power::Verdict,
}

impl Check {
    /// Whether the check holds.
    pub fn pass(&self) -> bool {
        self.verdict.pass
    }
}

/// Something the comparator could not compute or run.
#[derive(Clone, Debug, Serialize)]
pub struct Problem {
    /// Scene, code or CSL it concerns.
    pub what: String,
    /// Why.
    pub why: String,
}

/// The critical-state line of one code over the scenes, per replica index.
#[derive(Clone, Debug, Serialize)]
pub struct CodeCsl {
    /// The code.
    pub solver: Code,
    /// The family of scenes it is fitted over: empty for the scenes as given, else the
    /// setting value of scenes in a code's terms (`project` for `NAME@project`).
    pub family: String,
    /// One fit per replica index present in every scene.
    pub fits: Vec<analysis::CslSlopes>,
    /// The specimens of each fit (its runs' `specimen`, joined by `+` in scene order),
    /// when every run of the fit has one: what pairs two codes' fits.
    pub specimens: Vec<Option<String>>,
    /// Whether lambda and Gamma are judged (p' span at least `csl_min_p_ratio`).
    pub slopes_judged: bool,
}

/// The comparison: the runs, the checks and what could not be done.
#[derive(Clone, Debug, Serialize)]
pub struct Comparison {
    /// The runs, in scene, code, replica order.
    pub runs: Vec<RunRecord>,
    /// The checks, in scene, metric, pair order.
    pub checks: Vec<Check>,
    /// CSL per code.
    pub csl: Vec<CodeCsl>,
    /// Runs or metrics that failed.
    pub problems: Vec<Problem>,
    /// Scenes a code cannot express (not run).
    pub skipped: Vec<Skipped>,
    /// Tolerances used.
    pub tolerances: Tolerances,
    /// The hydrate stages of the Rust preparations of the hydrate scenes (plotted).
    #[serde(skip)]
    pub hydrate_stages: Vec<figures::HydrateStage>,
}

impl Comparison {
    /// Whether every check passed.
    pub fn all_pass(&self) -> bool {
        self.checks.iter().all(|c| c.pass())
    }

    /// 0 when every check passes and nothing failed to run, 1 when a check fails,
    /// 2 when something could not run or be computed.
    pub fn exit_code(&self) -> i32 {
        if !self.problems.is_empty() {
            2
        } else if !self.all_pass() {
            1
        } else {
            0
        }
    }
}

/// One metric's value in one run, with the specimen the run started from.
#[derive(Clone, Debug)]
struct Value {
    specimen: Option<String>,
    x: f64,
}

/// Judge `metric` between codes a and b. The values are paired by specimen when every
/// value of both codes comes from an independent specimen (`seed ...`) and at least two
/// specimens are common to both; otherwise the means are compared unpaired.
fn judge(scope: &str, metric: Metric, a: Code, b: Code, va: &[Value], vb: &[Value], t: &Tolerances) -> Option<Check> {
    let xs = |v: &[Value]| v.iter().map(|v| v.x).collect::<Vec<f64>>();
    let (sa, sb) = (Stat::of(&xs(va))?, Stat::of(&xs(vb))?);
    let tol = t.metrics.get(metric.name())?.absolute(sa.mean);
    let independent = |v: &[Value]| {
        v.iter()
            .all(|v| v.specimen.as_deref().is_some_and(|s| s.starts_with("seed ")))
    };
    let pairs: Vec<(f64, f64)> = if independent(va) && independent(vb) {
        va.iter()
            .filter_map(|x| vb.iter().find(|y| y.specimen == x.specimen).map(|y| (x.x, y.x)))
            .collect()
    } else {
        Vec::new()
    };
    let verdict = power::judge(&xs(va), &xs(vb), Some(&pairs), tol, &t.rule)?;
    Some(Check {
        scope: scope.into(),
        metric,
        a,
        b,
        a_stat: sa,
        b_stat: sb,
        tolerance: tol,
        verdict,
    })
}

/// The family of a scene name: what follows `@` in a scene in a code's terms
/// (`dense-1mpa-small-xc@project`: `project`), empty for a scene as given.
pub fn family(scene: &str) -> &str {
    scene.split_once('@').map_or("", |(_, v)| v)
}

/// The scene as given of a scene name (`dense-1mpa-small-xc@project`:
/// `dense-1mpa-small-xc`); the name itself for a scene as given.
pub fn as_given(scene: &str) -> &str {
    scene.split_once('@').map_or(scene, |(b, _)| b)
}

/// Runs grouped by scene, then by code (each code's replicas in their order).
pub(crate) fn by_scene(runs: &[RunRecord]) -> BTreeMap<&str, BTreeMap<Code, Vec<&RunRecord>>> {
    let mut out: BTreeMap<&str, BTreeMap<Code, Vec<&RunRecord>>> = BTreeMap::new();
    for r in runs {
        out.entry(r.scene.as_str())
            .or_default()
            .entry(r.solver)
            .or_default()
            .push(r);
    }
    out
}

/// Judge finished runs: metrics per scene and code, the CSL per code over the
/// hydrate-free scenes, every pair of codes present. `problems` carries what already
/// failed to run; `skipped` the scenes a code cannot express (not judged, not a
/// problem: its deck writer refuses them by name).
pub fn judge_runs(
    mut runs: Vec<RunRecord>,
    tolerances: Tolerances,
    mut problems: Vec<Problem>,
    skipped: Vec<Skipped>,
) -> Comparison {
    runs.sort_by(|x, y| (&x.scene, x.solver, x.replica, &x.dir).cmp(&(&y.scene, y.solver, y.replica, &y.dir)));
    for r in &runs {
        if let Err(why) = &r.metrics {
            problems.push(Problem {
                what: format!("{} {} ({})", r.scene, r.solver.name(), r.dir.display()),
                why: why.clone(),
            });
        }
    }
    let by_scene = by_scene(&runs);
    let solvers: Vec<Code> = {
        let mut s: Vec<Code> = runs.iter().map(|r| r.solver).collect();
        s.sort();
        s.dedup();
        s
    };
    let pairs: Vec<(Code, Code)> = solvers
        .iter()
        .enumerate()
        .flat_map(|(i, &a)| solvers[i + 1..].iter().map(move |&b| (a, b)))
        .collect();
    let mut checks = Vec::new();
    for (scene, codes) in &by_scene {
        let values = |s: Code, metric: Metric| -> Vec<Value> {
            codes.get(&s).map_or(Vec::new(), |rs| {
                rs.iter()
                    .filter_map(|r| {
                        let x = r.metrics.as_ref().ok().and_then(|m| metric.of_test(m))?;
                        Some(Value {
                            specimen: r.specimen.clone(),
                            x,
                        })
                    })
                    .collect()
            })
        };
        for metric in Metric::ALL.into_iter().filter(|m| !m.of_csl()) {
            for &(a, b) in &pairs {
                if let Some(c) = judge(scene, metric, a, b, &values(a, metric), &values(b, metric), &tolerances) {
                    checks.push(c);
                }
            }
        }
        // A code missing from a scene is a problem, unless it cannot express it (skipped)
        // or is judged on the same scene in another code's terms (`NAME` and `NAME@VALUE`).
        let judged_beside = |s: Code| {
            by_scene
                .iter()
                .any(|(other, c)| other != scene && as_given(other) == as_given(scene) && c.contains_key(&s))
        };
        for &s in &solvers {
            if !codes.contains_key(&s) && !skipped.iter().any(|k| k.scene == *scene && k.code == s) && !judged_beside(s)
            {
                problems.push(Problem {
                    what: format!("{scene} {}", s.name()),
                    why: "no run of this scene".into(),
                });
            }
        }
    }
    // CSL per code and replica index: one fit per index present in every scene of the
    // sand (a hydrate-bearing specimen has a critical state of its own), per family of
    // scenes (the scenes as given, and those in a code's terms, `NAME@VALUE`: one
    // tangential model per line).
    let mut csl = Vec::new();
    let mut by_scene = by_scene;
    by_scene.retain(|_, codes| !codes.values().flatten().any(|r| r.hydrate));
    let families: std::collections::BTreeSet<&str> = by_scene.keys().map(|n| family(n)).collect();
    for fam in families {
        let group: Vec<&BTreeMap<Code, Vec<&RunRecord>>> = by_scene
            .iter()
            .filter(|(n, _)| family(n) == fam)
            .map(|(_, codes)| codes)
            .collect();
        if group.len() < 2 {
            continue;
        }
        let scope = if fam.is_empty() {
            "CSL".to_string()
        } else {
            format!("CSL@{fam}")
        };
        let mut lines: Vec<CodeCsl> = Vec::new();
        for &s in solvers
            .iter()
            .filter(|s| group.iter().any(|codes| codes.contains_key(s)))
        {
            let mut fits = Vec::new();
            let mut specimens = Vec::new();
            let mut p_range = (f64::INFINITY, 0.0f64);
            for k in 0.. {
                let mut points = Vec::new();
                let mut ids = Vec::new();
                for codes in &group {
                    let run = codes
                        .get(&s)
                        .and_then(|rs| rs.iter().find(|r| r.replica.unwrap_or(0) == k));
                    if let Some(r) = run.filter(|r| r.metrics.is_ok()) {
                        points.push(analysis::CsPoint::from(r.metrics.as_ref().expect("filtered")));
                        ids.push(r.specimen.clone());
                    }
                }
                if points.len() < group.len() {
                    break;
                }
                for p in &points {
                    p_range = (p_range.0.min(p.p), p_range.1.max(p.p));
                }
                match analysis::fit_csl_slopes(&points) {
                    Ok(f) => {
                        fits.push(f);
                        // Independent only if every specimen of the fit is.
                        let id = ids.iter().cloned().collect::<Option<Vec<String>>>().map(|v| {
                            if v.iter().all(|s| s.starts_with("seed ")) {
                                let seeds: Vec<&str> = v.iter().map(|s| &s["seed ".len()..]).collect();
                                format!("seed {}", seeds.join("+"))
                            } else {
                                v.join("+")
                            }
                        });
                        specimens.push(id);
                    }
                    Err(e) => {
                        problems.push(Problem {
                            what: format!("{scope} {} replica {k}", s.name()),
                            why: e.to_string(),
                        });
                        break;
                    }
                }
            }
            let slopes_judged = p_range.1 >= tolerances.csl_min_p_ratio * p_range.0;
            lines.push(CodeCsl {
                solver: s,
                family: fam.to_string(),
                fits,
                specimens,
                slopes_judged,
            });
        }
        for &(a, b) in &pairs {
            let (Some(ca), Some(cb)) = (
                lines.iter().find(|c| c.solver == a),
                lines.iter().find(|c| c.solver == b),
            ) else {
                continue;
            };
            for metric in Metric::ALL.into_iter().filter(|m| m.of_csl()) {
                let slope = matches!(metric, Metric::Lambda | Metric::Gamma);
                if slope && !(ca.slopes_judged && cb.slopes_judged) {
                    continue;
                }
                let v = |c: &CodeCsl| {
                    c.fits
                        .iter()
                        .zip(&c.specimens)
                        .filter_map(|(f, id)| {
                            Some(Value {
                                specimen: id.clone(),
                                x: metric.of_slopes(f)?,
                            })
                        })
                        .collect::<Vec<_>>()
                };
                if let Some(c) = judge(&scope, metric, a, b, &v(ca), &v(cb), &tolerances) {
                    checks.push(c);
                }
            }
        }
        csl.extend(lines);
    }
    if checks.is_empty() {
        // A comparison with nothing to compare is a failure, never "all checks hold".
        let why = if !skipped.is_empty() {
            "no pair of codes is left to judge: every scene a reference code was asked for is one it cannot \
             express (listed as not run)"
                .to_string()
        } else {
            format!(
                "nothing to compare: {} runs of {} code(s) ({}) loaded; a check needs runs of the same scene in at \
                 least two codes",
                runs.len(),
                solvers.len(),
                solvers.iter().map(|s| s.name()).collect::<Vec<_>>().join(", ")
            )
        };
        problems.push(Problem {
            what: "comparison".into(),
            why,
        });
    }
    let hydrate_stages = figures::load_hydrate_stages(&runs);
    let mut c = Comparison {
        runs,
        checks,
        csl,
        problems,
        skipped,
        tolerances,
        hydrate_stages,
    };
    // A plot that would mislead is a problem of the comparison, not a picture.
    let degenerate: Vec<Problem> = figures::figures(&c)
        .iter()
        .filter_map(|f| {
            figures::degenerate(&f.chart).map(|why| Problem {
                what: format!("figure {}", f.stem),
                why,
            })
        })
        .collect();
    c.problems.extend(degenerate);
    c
}

/// The run directories in `dir`: itself if it holds a `summary.json`, else the run
/// directories of an earlier compare under `dir/runs/<scene>/<code>-r<k>`.
pub fn run_dirs_in(dir: &Path) -> Vec<PathBuf> {
    if dir.join("summary.json").is_file() {
        return vec![dir.to_path_buf()];
    }
    let mut out = Vec::new();
    let Ok(scenes) = std::fs::read_dir(dir.join("runs")) else {
        // Not a run: load_run reports it.
        return vec![dir.to_path_buf()];
    };
    let mut scenes: Vec<PathBuf> = scenes.filter_map(|e| e.ok().map(|e| e.path())).collect();
    scenes.sort();
    for s in scenes {
        let Ok(entries) = std::fs::read_dir(&s) else { continue };
        let mut runs: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.join("summary.json").is_file() && p.join("replica").is_file())
            .collect();
        runs.sort();
        out.extend(runs);
    }
    out
}

/// Read run directories into records; unreadable ones become problems.
pub fn load_runs(dirs: &[PathBuf], tolerances: &Tolerances) -> (Vec<RunRecord>, Vec<Problem>) {
    let options = analysis::Options {
        smooth_window: tolerances.smooth_window,
        ..analysis::Options::default()
    };
    let mut runs = Vec::new();
    let mut problems = Vec::new();
    for d in dirs {
        match load_run(d, &options) {
            Ok(r) => runs.push(r),
            Err(e) => problems.push(Problem {
                what: d.display().to_string(),
                why: e.to_string(),
            }),
        }
    }
    (runs, problems)
}

#[cfg(test)]
mod tests;
