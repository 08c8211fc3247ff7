//! The power test of the comparison: a bias planted in one "code" (hydem with one
//! contact parameter changed) against hydem as it is, judged by the comparator's own
//! rule ([`super::power`]) on independent replica sets. A bias that moves the metric by
//! its tolerance must be flagged in at least 9 of 10 sets; one of a tenth of it no more
//! often than the rule's false-alarm rate.
//!
//! Set j holds `specimens` independent specimens (the scene with seeds
//! `seed + j * specimens + i`), each prepared once by hydem as it is (radius expansion)
//! and then consolidated and sheared as it is (code a), with the full bias and with the
//! tenth (two codes b), as `hydem compare` has every code start from the same prepared
//! specimens; the checks are paired, as `hydem compare`'s are. The shift the bias actually causes is measured
//! over all sets and reported beside the tolerance.

use super::power::{self, Verdict};
use super::Tolerances;
use crate::compile::scene::LoadedScene;
use crate::record::metric::Metric;
use crate::study::run::RunOptions;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The contact parameter a bias changes (on the grains' material, the first one).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Knob {
    /// Normal and shear stiffness, both multiplied by the factor.
    Stiffness,
    /// Friction coefficient, multiplied by the factor.
    Friction,
}

impl Knob {
    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Knob::Stiffness => "stiffness",
            Knob::Friction => "friction",
        }
    }

    /// From its name.
    pub fn parse(s: &str) -> Option<Knob> {
        [Knob::Stiffness, Knob::Friction].into_iter().find(|k| k.name() == s)
    }
}

/// What the power test runs.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The scene (triaxial).
    pub scene: LoadedScene,
    /// The metric judged.
    pub metric: Metric,
    /// The parameter the bias changes.
    pub knob: Knob,
    /// The factor on it that moves the metric by its tolerance (the full bias).
    pub full: f64,
    /// The factor that moves it by a tenth of that (the tenth bias).
    pub tenth: f64,
    /// Independent replica sets (>= 1).
    pub sets: usize,
    /// Specimens per set (>= 2).
    pub specimens: usize,
    /// Runs at once.
    pub jobs: usize,
    /// Output directory (runs under it; finished runs are reused).
    pub out: PathBuf,
}

/// The verdicts of one set.
#[derive(Clone, Debug, Serialize)]
pub struct SetResult {
    /// Set index.
    pub set: usize,
    /// Seeds of its specimens.
    pub seeds: Vec<u64>,
    /// The metric of each specimen as it is, with the full and with the tenth bias.
    pub values: [Vec<f64>; 3],
    /// The full bias against no bias.
    pub full: Verdict,
    /// The tenth against no bias.
    pub tenth: Verdict,
}

/// The outcome of the power test.
#[derive(Clone, Debug, Serialize)]
pub struct Outcome {
    /// Scene name.
    pub scene: String,
    /// The metric.
    pub metric: Metric,
    /// The knob and its two factors.
    pub knob: Knob,
    /// Full factor.
    pub full_factor: f64,
    /// Tenth factor.
    pub tenth_factor: f64,
    /// The metric's tolerance, in its unit, at the unbiased mean over every set.
    pub tolerance: f64,
    /// Mean shift of the metric by the full bias over every set, in its unit (paired).
    pub full_shift: f64,
    /// The same for the tenth bias.
    pub tenth_shift: f64,
    /// Sets in which the full bias was flagged.
    pub full_caught: usize,
    /// Sets in which the tenth was flagged.
    pub tenth_flagged: usize,
    /// The rule's settings.
    pub rule: power::Rule,
    /// Per set.
    pub sets: Vec<SetResult>,
    /// Runs that failed, with why.
    pub problems: Vec<String>,
}

/// The scene of one run: seed and the knob's factor applied.
fn variant(base: &LoadedScene, seed: u64, knob: Knob, factor: f64) -> LoadedScene {
    let mut l = base.clone();
    if let Some(t) = l.scene.triaxial.as_mut() {
        t.seed = seed;
    }
    if let Some(m) = l.scene.materials.first_mut() {
        match knob {
            Knob::Stiffness => {
                m.kn = m.kn.map(|k| k * factor);
                m.ks = m.ks.map(|k| k * factor);
                m.young = m.young.map(|e| e * factor);
            }
            Knob::Friction => m.friction *= factor,
        }
    }
    l
}

/// Prepare (or reuse) the specimen of one seed.
fn prepare(l: &LoadedScene, dir: &Path) -> Result<(), String> {
    let hash = crate::study::run::scene_hash(l);
    let ready = crate::study::run::read_prepared(dir).is_ok_and(|(p, _)| p.scene_hash == hash);
    if !ready {
        let _ = std::fs::remove_dir_all(dir);
        crate::study::run::prepare_triaxial(l, &RunOptions::harness(dir.to_path_buf(), 1, None))
            .map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    Ok(())
}

/// Run (or reuse) one run from a prepared specimen and read the metric.
fn run_one(l: &LoadedScene, specimen: &Path, dir: &Path, metric: Metric, t: &Tolerances) -> Result<f64, String> {
    let hash = crate::study::run::scene_hash(l);
    if !super::finished(dir, &hash) {
        let _ = std::fs::remove_dir_all(dir);
        crate::study::run::run_triaxial(
            l,
            &RunOptions::harness(dir.to_path_buf(), 1, Some(specimen.to_path_buf())),
        )
        .map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    let options = crate::record::analysis::Options {
        smooth_window: t.smooth_window,
        ..Default::default()
    };
    let r = super::load_run(dir, &options).map_err(|e| e.to_string())?;
    let m = r.metrics.map_err(|e| format!("{}: {e}", dir.display()))?;
    metric
        .of_test(&m)
        .filter(|v| v.is_finite())
        .ok_or_else(|| format!("{}: no {}", dir.display(), metric.name()))
}

/// Run the plan and judge every set.
pub fn run(plan: &Plan, log: &(dyn Fn(&str) + Sync)) -> Result<Outcome, String> {
    if plan.sets == 0 || plan.specimens < 2 {
        return Err(format!(
            "the power test needs at least 1 set of 2 specimens (got {} sets of {})",
            plan.sets, plan.specimens
        ));
    }
    let t = Tolerances::default();
    let tol_of = t
        .metrics
        .get(plan.metric.name())
        .ok_or_else(|| format!("no tolerance for {}", plan.metric.name()))?
        .clone();
    let base_seed = plan.scene.scene.triaxial.as_ref().map_or(1, |t| t.seed);
    let name = plan.scene.scene.name.clone().unwrap_or_else(|| "scene".into());
    let mut tasks = Vec::new();
    for j in 0..plan.sets {
        for i in 0..plan.specimens {
            let seed = base_seed + (j * plan.specimens + i) as u64;
            for (v, f) in [(0usize, 1.0), (1, plan.full), (2, plan.tenth)] {
                tasks.push((j, seed, v, f));
            }
        }
    }
    let labels = ["as-is", "full", "tenth"];
    let specimen = |j: usize, seed: u64| plan.out.join(format!("set-{j}")).join(format!("specimen-seed{seed}"));
    let seeds: Vec<(usize, u64)> = tasks.iter().filter(|t| t.2 == 0).map(|t| (t.0, t.1)).collect();
    let prepared = super::parallel(seeds.clone(), plan.jobs, |(j, seed)| {
        prepare(&variant(&plan.scene, seed, plan.knob, 1.0), &specimen(j, seed))
    });
    let mut problems = Vec::new();
    let mut ready = std::collections::BTreeSet::new();
    for ((j, seed), r) in seeds.into_iter().zip(prepared) {
        match r {
            Ok(()) => {
                ready.insert((j, seed));
            }
            Err(e) => problems.push(e),
        }
    }
    tasks.retain(|t| ready.contains(&(t.0, t.1)));
    let results = super::parallel(tasks.clone(), plan.jobs, |(j, seed, v, f)| {
        let dir = plan
            .out
            .join(format!("set-{j}"))
            .join(format!("{}-seed{seed}", labels[v]));
        let r = run_one(
            &variant(&plan.scene, seed, plan.knob, f),
            &specimen(j, seed),
            &dir,
            plan.metric,
            &t,
        );
        log(&format!(
            "{name} set {j} seed {seed} {}: {}",
            labels[v],
            r.as_ref()
                .map_or_else(|e| format!("failed: {e}"), |x| plan.metric.show(*x))
        ));
        r
    });
    let mut per_set: Vec<(Vec<u64>, [Vec<f64>; 3])> = vec![(Vec::new(), [vec![], vec![], vec![]]); plan.sets];
    // Keep a specimen only when all three of its runs finished (the pairs need them).
    let mut by_specimen: std::collections::BTreeMap<(usize, u64), [Option<f64>; 3]> = Default::default();
    for ((j, seed, v, _), r) in tasks.into_iter().zip(results) {
        match r {
            Ok(x) => by_specimen.entry((j, seed)).or_default()[v] = Some(x),
            Err(e) => problems.push(e),
        }
    }
    for ((j, seed), v) in by_specimen {
        if let [Some(a), Some(b), Some(c)] = v {
            per_set[j].0.push(seed);
            per_set[j].1[0].push(a);
            per_set[j].1[1].push(b);
            per_set[j].1[2].push(c);
        }
    }
    let all_base: Vec<f64> = per_set.iter().flat_map(|s| s.1[0].iter().copied()).collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let tolerance = tol_of.absolute(mean(&all_base));
    let shift = |k: usize| {
        let d: Vec<f64> = per_set
            .iter()
            .flat_map(|s| s.1[0].iter().zip(&s.1[k]).map(|(a, b)| b - a))
            .collect();
        mean(&d)
    };
    let (full_shift, tenth_shift) = (shift(1), shift(2));
    let mut sets = Vec::new();
    for (j, (seeds, values)) in per_set.into_iter().enumerate() {
        let judge = |k: usize| {
            let pairs: Vec<(f64, f64)> = values[0].iter().copied().zip(values[k].iter().copied()).collect();
            // The set's own tolerance, as a comparison of that set would use it.
            let tol = tol_of.absolute(mean(&values[0]));
            power::judge(&values[0], &values[k], Some(&pairs), tol, &t.rule)
        };
        match (judge(1), judge(2)) {
            (Some(full), Some(tenth)) => sets.push(SetResult {
                set: j,
                seeds,
                values,
                full,
                tenth,
            }),
            _ => problems.push(format!("set {j}: too few finished specimens to judge")),
        }
    }
    Ok(Outcome {
        scene: name,
        metric: plan.metric,
        knob: plan.knob,
        full_factor: plan.full,
        tenth_factor: plan.tenth,
        tolerance,
        full_shift,
        tenth_shift,
        full_caught: sets.iter().filter(|s| !s.full.pass).count(),
        tenth_flagged: sets.iter().filter(|s| !s.tenth.pass).count(),
        rule: t.rule,
        sets,
        problems,
    })
}

/// The outcome as Markdown: the summary and a row per set.
pub fn markdown(o: &Outcome) -> String {
    let m = o.metric;
    let mut s = format!(
        "# Power test: {} on {}\n\n{} x {} (full bias) and x {} (a tenth of it) on the grains; {} sets.\n\n\
         - tolerance of {}: {}; measured shift over every set: full {} ({:.2} tolerances), tenth {} ({:.2})\n\
         - full bias caught in {} of {} sets (needed: at least 9 of 10)\n\
         - tenth flagged in {} of {} sets (false-alarm rate {})\n\n\
         | set | specimens | full: difference | SE | MDD | threshold | flagged | tenth: difference | SE | flagged |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
        m.name(),
        o.scene,
        o.knob.name(),
        o.full_factor,
        o.tenth_factor,
        o.sets.len(),
        m.name(),
        m.show(o.tolerance),
        m.show(o.full_shift),
        o.full_shift / o.tolerance,
        m.show(o.tenth_shift),
        o.tenth_shift / o.tolerance,
        o.full_caught,
        o.sets.len(),
        o.tenth_flagged,
        o.sets.len(),
        o.rule.false_alarm,
    );
    for r in &o.sets {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            r.set,
            r.seeds.len(),
            m.show(r.full.difference),
            m.show(r.full.se),
            m.show(r.full.mdd),
            m.show(r.full.threshold),
            if r.full.pass { "no" } else { "yes" },
            m.show(r.tenth.difference),
            m.show(r.tenth.se),
            if r.tenth.pass { "no" } else { "yes" },
        ));
    }
    for p in &o.problems {
        s.push_str(&format!("\n- could not run: {p}"));
    }
    s
}
