//! Error against run time (`hydem sweep`): one triaxial scene run at settings that trade
//! accuracy for cost (time-step factor, inertial number, damping), in each code, all
//! from the same prepared specimen; each run's wall time beside its metrics' errors
//! against the finest Rust run and against the code's own finest run.

use super::{finished, load_run, parallel, Code, Problem, RunRecord};
use crate::compile::scene::LoadedScene;
use crate::record::analysis::{Options, TestMetrics};
use crate::study::run::RunOptions;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One setting of the sweep: the knobs it changes in the scene.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Setting {
    /// Short name (a directory name).
    pub name: String,
    /// `simulation.dt_factor`.
    pub dt_factor: f64,
    /// `triaxial.inertial_number` of the shear.
    pub inertial_number: f64,
    /// Multiplier of the scene's damping (viscous: `normal_gamma`, `shear_gamma`,
    /// `normal_ratio`, `shear_ratio`; and `local`); 1 = unchanged.
    pub damping_scale: f64,
    /// Run by the Rust solver only (the reference setting, too costly for the others).
    pub rust_only: bool,
}

/// The default settings, finest first: the reference (dt factor 0.1, I = 2.5e-4, Rust
/// only, about 12 times the preset's cost), then four settings from 4 times the cost
/// to a seventh of it, and the preset's damping halved. The preset itself (0.3, 1e-3)
/// is among them.
pub fn default_settings() -> Vec<Setting> {
    let s = |name: &str, dt_factor: f64, inertial_number: f64, damping_scale: f64, rust_only: bool| Setting {
        name: name.into(),
        dt_factor,
        inertial_number,
        damping_scale,
        rust_only,
    };
    vec![
        s("dt0.10-I2.5e-4", 0.10, 2.5e-4, 1.0, true),
        s("dt0.15-I5e-4", 0.15, 5e-4, 1.0, false),
        s("dt0.30-I5e-4", 0.30, 5e-4, 1.0, false),
        s("dt0.30-I1e-3", 0.30, 1e-3, 1.0, false),
        s("dt0.30-I1e-3-damping0.5", 0.30, 1e-3, 0.5, false),
        s("dt0.30-I2e-3", 0.30, 2e-3, 1.0, false),
        s("dt0.45-I4e-3", 0.45, 4e-3, 1.0, false),
    ]
}

/// The scene at a setting. The servo's update period is held in physical time: a
/// time step `f` times the scene's updates the servo every `interval / f` steps
/// (rounded, at least 1). Its law is per update (PFC's), so updating every step of a
/// finer step is a stiffer controller, not a finer solution of the same protocol:
/// on `dense-1mpa-small-xc` at dt factor 0.15 with the scene's interval of 2 the
/// cylinder servo locks into a four-step limit cycle at the velocity cap and the
/// consolidation never ends.
pub fn variant(base: &LoadedScene, s: &Setting) -> LoadedScene {
    let mut v = base.clone();
    let ratio = base.scene.simulation.dt_factor / s.dt_factor;
    v.scene.simulation.dt_factor = s.dt_factor;
    v.scene.simulation.dt = None;
    if let Some(t) = v.scene.triaxial.as_mut() {
        t.inertial_number = Some(s.inertial_number);
        t.strain_rate = None;
        t.servo_interval = ((t.servo_interval as f64 * ratio).round() as u64).max(1);
    }
    if s.damping_scale != 1.0 {
        let d = &mut v.scene.damping;
        d.normal_gamma = d.normal_gamma.map(|g| g * s.damping_scale);
        d.shear_gamma = d.shear_gamma.map(|g| g * s.damping_scale);
        d.normal_ratio = d.normal_ratio.map(|g| g * s.damping_scale);
        d.shear_ratio = d.shear_ratio.map(|g| g * s.damping_scale);
        d.local *= s.damping_scale;
    }
    v
}

/// One run of the sweep with its errors.
#[derive(Clone, Debug, Serialize)]
pub struct Point {
    /// The setting.
    pub setting: String,
    /// The code.
    pub solver: Code,
    /// Wall time, s.
    pub wall_time_s: f64,
    /// Steps.
    pub steps: u64,
    /// Metrics of the run.
    pub metrics: TestMetrics,
    /// Relative error of peak q, E50 and q_cs and the absolute error of e_cs against the
    /// finest Rust run.
    pub error_vs_rust: [f64; 4],
    /// The same against this code's own finest run.
    pub error_vs_own: [f64; 4],
}

/// The sweep's result.
#[derive(Clone, Debug, Serialize)]
pub struct Sweep {
    /// Scene name.
    pub scene: String,
    /// Settings, finest first.
    pub settings: Vec<Setting>,
    /// Runs with their errors.
    pub points: Vec<Point>,
    /// Per code: the cheapest setting whose peak q is within `within` of the finest Rust
    /// run's, and of the code's own finest run's.
    pub cheapest: Vec<(Code, Option<String>, Option<String>)>,
    /// The bound of `cheapest` (relative).
    pub within: f64,
    /// The chaos floor: peak q of Rust replicas (replica 0 and two with grain centres
    /// moved by up to 1e-12 m) at the scene's own setting, MPa, and their relative
    /// standard deviation. An error below it cannot be told from the chaos of shear.
    pub floor: Option<(Vec<f64>, f64)>,
    /// What failed.
    pub problems: Vec<Problem>,
}

fn errors(m: &TestMetrics, r: &TestMetrics) -> [f64; 4] {
    [
        m.peak_q / r.peak_q - 1.0,
        m.e50 / r.e50 - 1.0,
        m.q_cs / r.q_cs - 1.0,
        m.e_cs - r.e_cs,
    ]
}

/// How the sweep runs.
#[derive(Clone, Copy, Debug)]
pub struct How {
    /// Runs at once, each on one thread.
    pub jobs: usize,
    /// Timeout of one reference run, s.
    pub timeout_s: f64,
    /// Smoothing window of the metrics (axial strain), as in the comparison.
    pub smooth_window: f64,
}

/// Run the sweep of `base` over `settings` in `solvers` into `out` (finished runs are
/// reused) and compute the errors.
pub fn run(
    base: &LoadedScene,
    settings: &[Setting],
    solvers: &[Code],
    out: &Path,
    how: &How,
    log: &(dyn Fn(&str) + Sync),
) -> Sweep {
    let How {
        jobs,
        timeout_s,
        smooth_window,
    } = *how;
    let name = base.scene.name.clone().unwrap_or_default();
    let mut problems = Vec::new();
    let prep = out.join("prepare");
    let hash = crate::study::run::scene_hash(base);
    let ready = crate::study::run::read_prepared(&prep).is_ok_and(|(p, _)| p.scene_hash == hash);
    if !ready {
        log(&format!("{name}: preparing the specimen"));
        let opts = RunOptions::harness(prep.clone(), jobs.max(1), None);
        if let Err(e) = crate::study::run::prepare_triaxial(base, &opts) {
            problems.push(Problem {
                what: format!("{name} preparation"),
                why: e.to_string(),
            });
            return Sweep {
                scene: name,
                settings: settings.to_vec(),
                points: Vec::new(),
                cheapest: Vec::new(),
                within: 0.02,
                floor: None,
                problems,
            };
        }
    }
    let dir = |s: &Setting, solver: Code| out.join("runs").join(&s.name).join(solver.name());
    let one = |(s, solver): (&Setting, Code)| -> Result<PathBuf, String> {
        let v = variant(base, s);
        let d = dir(s, solver);
        if finished(&d, &crate::study::run::scene_hash(&v)) {
            return Ok(d);
        }
        // Only what a run wrote goes; a file of the user's stays.
        crate::study::run::outdir::clear_outputs(&d).map_err(|e| e.to_string())?;
        let t0 = std::time::Instant::now();
        let r = match solver.reference() {
            None => {
                let opts = RunOptions::harness(d.clone(), 1, Some(prep.clone()));
                crate::study::run::run_triaxial(&v, &opts)
                    .map(|_| ())
                    .map_err(|e| e.to_string())
            }
            Some(code) => crate::harness::deck::reference::run(code, &v, &d, Some(&dir(s, Code::Rust)), 1, timeout_s)
                .map(|_| ())
                .map_err(|e| e.to_string()),
        };
        log(&format!(
            "{name} {} {}: {} ({:.0} s)",
            s.name,
            solver.name(),
            if r.is_ok() { "done" } else { "failed" },
            t0.elapsed().as_secs_f64()
        ));
        r.map(|_| d)
    };
    let mut dirs: Vec<(String, Code, PathBuf)> = Vec::new();
    for phase_rust in [true, false] {
        let tasks: Vec<(&Setting, Code)> = settings
            .iter()
            .flat_map(|s| solvers.iter().map(move |&c| (s, c)))
            .filter(|(s, c)| (*c == Code::Rust) == phase_rust && !(s.rust_only && *c != Code::Rust))
            .filter(|(s, c)| *c == Code::Rust || dirs.iter().any(|(n, k, _)| *n == s.name && *k == Code::Rust))
            .collect();
        let results = parallel(tasks.clone(), jobs, one);
        for ((s, c), r) in tasks.into_iter().zip(results) {
            match r {
                Ok(d) => dirs.push((s.name.clone(), c, d)),
                Err(why) => problems.push(Problem {
                    what: format!("{name} {} {}", s.name, c.name()),
                    why,
                }),
            }
        }
    }
    let options = Options {
        smooth_window,
        ..Options::default()
    };
    let mut records: Vec<(String, RunRecord)> = Vec::new();
    for (s, _, d) in &dirs {
        match load_run(d, &options) {
            Ok(r) => match &r.metrics {
                Ok(_) => records.push((s.clone(), r)),
                Err(why) => problems.push(Problem {
                    what: d.display().to_string(),
                    why: why.clone(),
                }),
            },
            Err(e) => problems.push(Problem {
                what: d.display().to_string(),
                why: e.to_string(),
            }),
        }
    }
    let order = |n: &str| settings.iter().position(|s| s.name == n).unwrap_or(usize::MAX);
    records.sort_by_key(|(s, r)| (r.solver, order(s)));
    let finest = |solver: Code| {
        records
            .iter()
            .filter(|(_, r)| r.solver == solver)
            .min_by_key(|(s, _)| order(s))
            .and_then(|(_, r)| r.metrics.as_ref().ok().cloned())
    };
    let rust_ref = finest(Code::Rust);
    let mut points = Vec::new();
    for (s, r) in &records {
        let (Ok(m), Some(rr), Some(own)) = (&r.metrics, &rust_ref, finest(r.solver)) else {
            continue;
        };
        points.push(Point {
            setting: s.clone(),
            solver: r.solver,
            wall_time_s: r.wall_time_s,
            steps: r.steps,
            metrics: m.clone(),
            error_vs_rust: errors(m, rr),
            error_vs_own: errors(m, &own),
        });
    }
    if rust_ref.is_none() && !records.is_empty() {
        problems.push(Problem {
            what: format!("{name} reference"),
            why: "no finished Rust run: the errors need the finest Rust run".into(),
        });
    }
    // The chaos floor at the scene's own setting.
    let own = settings.iter().find(|x| {
        let t = base.scene.triaxial.as_ref();
        x.damping_scale == 1.0
            && x.dt_factor == base.scene.simulation.dt_factor
            && t.and_then(|t| t.inertial_number) == Some(x.inertial_number)
    });
    let floor = own.and_then(|own_setting| {
        let v = variant(base, own_setting);
        let runs: Vec<Result<f64, String>> = parallel(vec![1usize, 2], jobs, |k| {
            let spec = out.join(format!("specimen-r{k}"));
            super::write_replica(&prep, &spec, k, 1e-12)?;
            let d = out.join("runs").join(&own_setting.name).join(format!("rust-r{k}"));
            if !finished(&d, &crate::study::run::scene_hash(&v)) {
                let opts = RunOptions::harness(d.clone(), 1, Some(spec));
                crate::study::run::run_triaxial(&v, &opts).map_err(|e| e.to_string())?;
            }
            let r = load_run(&d, &options).map_err(|e| e.to_string())?;
            r.metrics.map(|m| m.peak_q)
        });
        let r0 = points
            .iter()
            .find(|p| p.solver == Code::Rust && p.setting == own_setting.name)?
            .metrics
            .peak_q;
        let mut peaks = vec![r0];
        for r in runs {
            match r {
                Ok(p) => peaks.push(p),
                Err(why) => problems.push(Problem {
                    what: format!("{name} floor replica"),
                    why,
                }),
            }
        }
        let st = super::Stat::of(&peaks)?;
        Some((peaks.iter().map(|p| p / 1e6).collect(), st.sd / st.mean))
    });
    let within = 0.02;
    let cheapest = solvers
        .iter()
        .map(|&c| {
            let pick = |k: usize| {
                points
                    .iter()
                    .filter(|p| p.solver == c)
                    .filter(|p| {
                        if k == 0 {
                            p.error_vs_rust[0].abs() <= within
                        } else {
                            p.error_vs_own[0].abs() <= within
                        }
                    })
                    .min_by(|a, b| a.wall_time_s.total_cmp(&b.wall_time_s))
                    .map(|p| p.setting.clone())
            };
            (c, pick(0), pick(1))
        })
        .collect();
    Sweep {
        scene: name,
        settings: settings.to_vec(),
        points,
        cheapest,
        within,
        floor,
        problems,
    }
}

/// The sweep's table in Markdown.
pub fn markdown(s: &Sweep) -> String {
    let mut md = format!(
        "## Error against run time: {}\n\nEvery run from the same prepared specimen. Errors of peak q, E50, q_cs (relative) and e_cs (absolute) against the finest Rust run (`{}`) and against the code's own finest run.\n\n",
        s.scene,
        s.settings.first().map_or("", |x| x.name.as_str())
    );
    md.push_str("| code | setting | dt factor | I | damping x | wall (s) | steps | peak q (MPa) | peak q err vs rust | vs own | E50 err vs rust | q_cs err vs rust | e_cs err vs rust |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for p in &s.points {
        let set = s.settings.iter().find(|x| x.name == p.setting);
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {:.1} | {} | {:.4} | {:+.2}% | {:+.2}% | {:+.1}% | {:+.1}% | {:+.4} |",
            p.solver.name(),
            p.setting,
            set.map_or(String::new(), |x| x.dt_factor.to_string()),
            set.map_or(String::new(), |x| format!("{:.1e}", x.inertial_number)),
            set.map_or(String::new(), |x| x.damping_scale.to_string()),
            p.wall_time_s,
            p.steps,
            p.metrics.peak_q / 1e6,
            100.0 * p.error_vs_rust[0],
            100.0 * p.error_vs_own[0],
            100.0 * p.error_vs_rust[1],
            100.0 * p.error_vs_rust[2],
            p.error_vs_rust[3],
        );
    }
    let _ = writeln!(
        md,
        "\nCheapest setting with peak q within {}% (against the finest Rust run; against the code's own finest):\n",
        100.0 * s.within
    );
    for (c, a, b) in &s.cheapest {
        let _ = writeln!(
            md,
            "- {}: {}; {}",
            c.name(),
            a.as_deref().unwrap_or("none"),
            b.as_deref().unwrap_or("none")
        );
    }
    if let Some((peaks, rel)) = &s.floor {
        let _ = writeln!(
            md,
            "\nChaos floor: peak q of three Rust replicas at the scene's own setting (replica 0, and grain centres moved by up to 1e-12 m): {} MPa, relative standard deviation {:.1}%. Errors below about twice that are not resolved by one run per setting.",
            peaks.iter().map(|p| format!("{p:.4}")).collect::<Vec<_>>().join(", "),
            100.0 * rel
        );
    }
    for p in &s.problems {
        let _ = writeln!(md, "- could not run or compute {}: {}", p.what, p.why);
    }
    md
}

/// The plot of |peak q error| against wall time, per code.
pub fn chart(s: &Sweep) -> crate::record::plot::Chart {
    let mut c = crate::record::plot::Chart::new(
        format!("{}: peak q error against wall time", s.scene),
        "log10(wall time / 1 s)",
        "|peak q - finest Rust| / finest Rust (%)",
    );
    let mut solvers: Vec<Code> = s.points.iter().map(|p| p.solver).collect();
    solvers.dedup();
    for solver in solvers {
        let mut pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .filter(|p| p.solver == solver && p.wall_time_s > 0.0)
            .map(|p| (p.wall_time_s.log10(), 100.0 * p.error_vs_rust[0].abs()))
            .collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        c = c.with(crate::record::plot::Series::markers(solver.name(), pts).colored(solver as usize));
    }
    c
}

/// Write `sweep.md`, `sweep.json` and the plot into `out`.
pub fn write(s: &Sweep, out: &Path) -> Result<Vec<PathBuf>, super::CompareError> {
    let werr = |p: &Path, e: String| super::CompareError::Write {
        path: p.display().to_string(),
        msg: e,
    };
    std::fs::create_dir_all(out).map_err(|e| werr(out, e.to_string()))?;
    let mut files = Vec::new();
    let md = out.join("sweep.md");
    crate::atomic::write(&md, format!("# hydem sweep\n\n{}", markdown(s))).map_err(|e| werr(&md, e.to_string()))?;
    files.push(md);
    let json = out.join("sweep.json");
    crate::atomic::write(&json, serde_json::to_string_pretty(s).unwrap_or_default() + "\n")
        .map_err(|e| werr(&json, e.to_string()))?;
    files.push(json);
    match chart(s).save(&out.join("sweep-error-time")) {
        Ok(p) => files.extend(p),
        Err(e) => crate::note!("hydem: warning: sweep plot not written: {e}"),
    }
    Ok(files)
}
