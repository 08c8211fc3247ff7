use super::*;
use crate::record::metric::Metric;

fn record(solver: Code, scene: &str, k: usize, q_scale: f64) -> RunRecord {
    let n = 200;
    let mut c = Curve::default();
    for i in 0..n {
        let x = 0.2 * (i + 1) as f64 / n as f64;
        c.eps_a.push(x);
        let q = q_scale * 1e6 * (1.0 - (-x / 0.01).exp());
        c.q.push(q);
        c.p.push(1e6 + q / 3.0);
        c.eps_v.push(0.1 * x);
        c.e.push(0.8 - 0.1 * x);
    }
    let metrics = analysis::metrics(&c, &analysis::Options::default()).map_err(|e| e.to_string());
    RunRecord {
        dir: PathBuf::from(format!("{scene}/{}-r{k}", solver.name())),
        solver,
        scene: scene.into(),
        scene_hash: String::new(),
        replica: Some(k),
        specimen: None,
        code_version: None,
        particles: 1,
        dt: 1.0,
        steps: 1,
        wall_time_s: 1.0,
        strain_rate: 1.0,
        inertial_number: None,
        hydrate: false,
        curve: c,
        diss_curve: None,
        metrics,
    }
}

fn values(xs: &[f64], specimen: impl Fn(usize) -> Option<String>) -> Vec<Value> {
    xs.iter()
        .enumerate()
        .map(|(k, &x)| Value {
            specimen: specimen(k),
            x,
        })
        .collect()
}

#[test]
fn checks_pair_independent_specimens_and_state_their_power() {
    let t = Tolerances::default();
    let peak = |a: &[f64], b: &[f64], ids: &dyn Fn(usize) -> Option<String>| {
        judge(
            "s",
            Metric::PeakQ,
            Code::Rust,
            Code::Yade,
            &values(a, ids),
            &values(b, ids),
            &t,
        )
        .unwrap()
    };
    let seeds = |k: usize| Some(format!("seed {}", k + 1));
    // Three specimens whose peak q varies by 10% from one to the next, both codes
    // following them 2% apart: unpaired the spread hides the 2%; paired it does not.
    let a = [0.9, 1.0, 1.1];
    let b = [0.918, 1.02, 1.122];
    let c = peak(&a, &b, &seeds);
    assert_eq!(c.verdict.design, power::Design::Paired);
    assert!(c.verdict.se < 0.002 && c.pass() && !c.verdict.underpowered, "{c:?}");
    let c = peak(&a, &b, &|_| None);
    assert_eq!(c.verdict.design, power::Design::Unpaired);
    assert!(c.pass() && c.verdict.underpowered, "{c:?}");
    // Perturbed copies of one specimen are not independent: unpaired.
    let copies = |k: usize| Some(format!("perturbed {k} of seed 1 by 1e-12 m"));
    let c = peak(&a, &b, &copies);
    assert_eq!(c.verdict.design, power::Design::Unpaired);
    // 10% apart on the same specimens: caught.
    let far = [0.99, 1.1, 1.21];
    let c = peak(&a, &far, &seeds);
    assert!(!c.pass(), "{c:?}");
}

#[test]
fn a_weaker_code_fails_on_peak_q_and_is_named() {
    let runs = vec![
        record(Code::Rust, "a", 0, 1.0),
        record(Code::Rust, "a", 1, 1.01),
        record(Code::Liggghts, "a", 0, 0.8),
        record(Code::Liggghts, "a", 1, 0.81),
    ];
    let cmp = judge_runs(runs, Tolerances::default(), Vec::new(), Vec::new());
    assert_eq!(cmp.exit_code(), 1);
    let failed: Vec<&Check> = cmp.checks.iter().filter(|c| !c.pass()).collect();
    assert!(failed
        .iter()
        .any(|c| c.metric == Metric::PeakQ && c.a == Code::Rust && c.b == Code::Liggghts));
    // e, p' and the strain at the peak are the same: they pass.
    assert!(cmp.checks.iter().any(|c| c.metric == Metric::ECs && c.pass()));
}

#[test]
fn parallel_keeps_task_order() {
    let out = parallel((0..50).collect(), 3, |i: usize| i * i);
    assert_eq!(out, (0..50).map(|i| i * i).collect::<Vec<_>>());
}

#[test]
fn a_comparison_left_with_nothing_to_judge_is_a_problem() {
    let runs = vec![record(Code::Rust, "a", 0, 1.0), record(Code::Rust, "a", 1, 1.01)];
    let skipped = vec![Skipped {
        scene: "a".into(),
        code: Code::Liggghts,
        why: "liggghts cannot express [hydrate]".into(),
    }];
    let cmp = judge_runs(runs.clone(), Tolerances::default(), Vec::new(), skipped);
    assert!(cmp.checks.is_empty());
    assert_eq!(cmp.exit_code(), 2, "{:?}", cmp.problems);
    // Rust alone, nothing skipped: nothing to judge is a failure too (issue 38), never
    // the exit code of "all checks hold".
    let cmp = judge_runs(runs, Tolerances::default(), Vec::new(), Vec::new());
    assert_eq!(cmp.exit_code(), 2);
    assert!(
        cmp.problems.iter().any(|p| p.why.contains("nothing to compare")),
        "{:?}",
        cmp.problems
    );
}

fn preset(name: &str) -> crate::compile::scene::LoadedScene {
    let p = crate::compile::scene::presets::find(name).expect("a preset");
    crate::compile::scene::LoadedScene {
        scene: crate::compile::scene::parse(p.toml, p.name).expect("parses"),
        base_dir: PathBuf::from("."),
        text: p.toml.into(),
        source: None,
    }
}

/// A scene whose tangential rotation a code does not have is run for that code in its
/// terms (`NAME@VALUE`), once, with the replica count given for the scene; the code is
/// listed as not run on the scene as given, naming the one it is judged on.
#[test]
fn a_code_is_judged_on_the_scene_in_its_own_terms() {
    let scenes = vec![
        preset("dense-1mpa-small-xc"),
        preset("hydrate-patchy-rigid-sh20-small-xc"),
    ];
    let solvers = [Code::Rust, Code::Yade, Code::Liggghts];
    let mut per_scene = vec![("dense-1mpa-small-xc".to_string(), 3)];
    let (all, notes) = in_codes_terms(scenes, &solvers, &mut per_scene);
    let names: Vec<&str> = all.iter().filter_map(|l| l.scene.name.as_deref()).collect();
    // The rigid patches are LIGGGHTS's only (they project already); YADE's refusal of
    // them is not about rotation: no variant of it.
    assert_eq!(
        names,
        [
            "dense-1mpa-small-xc",
            "hydrate-patchy-rigid-sh20-small-xc",
            "dense-1mpa-small-xc@project"
        ]
    );
    assert_eq!(notes.len(), 1, "{notes:?}");
    assert!(notes[0].contains("contact.shear_rotation = \"project\""), "{notes:?}");
    let v = &all[2].scene;
    assert_eq!(v.contact.shear_rotation, crate::solver::contact::ShearRotation::Project);
    let mut same = v.clone();
    same.contact.shear_rotation = all[0].scene.contact.shear_rotation;
    same.name = all[0].scene.name.clone();
    assert_eq!(
        same.to_toml(),
        all[0].scene.to_toml(),
        "the variant differs in more than its rotation"
    );
    let plan = Plan {
        scenes: all,
        solvers: solvers.to_vec(),
        replicas: 2,
        replicas_for: per_scene,
        perturbation: 1e-12,
        seeds: true,
        jobs: 1,
        timeout_s: 1.0,
        out: PathBuf::from("unused"),
    };
    assert_eq!(plan.replicas_of(&plan.scenes[2]), 3);
    let skipped = skipped(&plan);
    let on = |scene: &str, code: Code| skipped.iter().find(|k| k.scene == scene && k.code == code);
    let k = on("dense-1mpa-small-xc", Code::Liggghts).expect("liggghts listed on the scene as given");
    assert!(
        k.why.contains("judged on dense-1mpa-small-xc@project instead"),
        "{}",
        k.why
    );
    let k = on("dense-1mpa-small-xc@project", Code::Yade).expect("yade listed on the scene in liggghts's terms");
    assert!(k.why.contains("judged on dense-1mpa-small-xc instead"), "{}", k.why);
    assert!(on("dense-1mpa-small-xc", Code::Yade).is_none(), "{skipped:?}");
    // With LIGGGHTS alone, the scene as given would be Rust's only: not run.
    let (only, notes) = in_codes_terms(
        vec![preset("dense-1mpa-small-xc")],
        &[Code::Rust, Code::Liggghts],
        &mut Vec::new(),
    );
    let names: Vec<&str> = only.iter().filter_map(|l| l.scene.name.as_deref()).collect();
    assert_eq!(names, ["dense-1mpa-small-xc@project"]);
    assert!(notes.iter().any(|n| n.contains("not run as given")), "{notes:?}");
    // Rust alone: the scene as given, nothing added.
    let (alone, _) = in_codes_terms(vec![preset("dense-1mpa-small-xc")], &[Code::Rust], &mut Vec::new());
    assert_eq!(alone.len(), 1);
}

/// The CSL is fitted per family of scenes (one tangential model per line): the scenes
/// as given and those in a code's terms are never mixed in one fit.
#[test]
fn the_csl_is_fitted_per_family_of_scenes() {
    let mut runs = Vec::new();
    for (scene, q) in [("a", 1.0), ("b", 2.0)] {
        for k in 0..2 {
            runs.push(record(Code::Rust, scene, k, q));
            runs.push(record(Code::Yade, scene, k, q));
            runs.push(record(Code::Rust, &format!("{scene}@project"), k, q));
            runs.push(record(Code::Liggghts, &format!("{scene}@project"), k, q));
        }
    }
    let cmp = judge_runs(runs, Tolerances::default(), Vec::new(), Vec::new());
    // YADE missing from `a@project` and LIGGGHTS from `a` is no problem: each is judged
    // on its own one.
    assert!(
        !cmp.problems.iter().any(|p| p.why.contains("no run")),
        "{:?}",
        cmp.problems
    );
    let lines: Vec<(Code, &str, usize)> = cmp
        .csl
        .iter()
        .map(|c| (c.solver, c.family.as_str(), c.fits.len()))
        .collect();
    assert_eq!(
        lines,
        [
            (Code::Rust, "", 2),
            (Code::Yade, "", 2),
            (Code::Rust, "project", 2),
            (Code::Liggghts, "project", 2)
        ]
    );
    let csl: Vec<(&str, Code, Code)> = cmp
        .checks
        .iter()
        .filter(|c| c.scope.starts_with("CSL"))
        .map(|c| (c.scope.as_str(), c.a, c.b))
        .collect();
    assert!(csl.contains(&("CSL", Code::Rust, Code::Yade)), "{csl:?}");
    assert!(csl.contains(&("CSL@project", Code::Rust, Code::Liggghts)), "{csl:?}");
    assert!(
        !csl.iter().any(|c| c.1 == Code::Yade && c.2 == Code::Liggghts),
        "{csl:?}"
    );
}
