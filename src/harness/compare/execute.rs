//! What `hydem compare` runs: the plan, each replica's scene and specimen, the run
//! directories, and the runs themselves (the Rust preparation first, then every code
//! from the same specimens, `jobs` at a time).

use super::Problem;
use crate::compile::scene::LoadedScene;
use crate::harness::deck::Code;
use crate::record::summary::RunSummary;
use crate::study::run::{Prepared, RunOptions};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// A scene a code cannot express (its deck writer refuses it by name): not run, not
/// judged, listed in the report.
#[derive(Clone, Debug, Serialize)]
pub struct Skipped {
    /// Scene name.
    pub scene: String,
    /// The code.
    pub code: Code,
    /// Its deck writer's refusal.
    pub why: String,
}

/// The scenes of the plan that a reference code cannot express (and, where the plan
/// has it, the scene in the code's terms it is judged on instead).
pub fn skipped(plan: &Plan) -> Vec<Skipped> {
    let mut out = Vec::new();
    for l in &plan.scenes {
        for &c in plan.solvers.iter().filter(|c| **c != Code::Rust) {
            if let Err(e) = crate::harness::deck::check_expressible(c, &l.scene) {
                let mut why = e.to_string();
                // Where the code is judged instead: the scene in its terms, or (for a
                // scene in another code's terms) the scene as given.
                let name = l.scene.name.as_deref().unwrap_or_default();
                let instead = crate::harness::deck::in_terms_of(c, &l.scene)
                    .and_then(|(v, _)| v.name)
                    .filter(|v| plan.scenes.iter().any(|o| o.scene.name.as_deref() == Some(v)))
                    .or_else(|| {
                        let given = super::as_given(name);
                        plan.scenes
                            .iter()
                            .find(|o| given != name && o.scene.name.as_deref() == Some(given))
                            .filter(|o| crate::harness::deck::check_expressible(c, &o.scene).is_ok())
                            .map(|_| given.to_string())
                    });
                if let Some(v) = instead {
                    why += &format!("; judged on {v} instead");
                }
                out.push(Skipped {
                    scene: l.scene.name.clone().unwrap_or_default(),
                    code: c,
                    why,
                });
            }
        }
    }
    out
}

/// `scenes` and, after them, each scene as a reference code of `solvers` expresses it
/// where that differs only in a setting the native solver runs either way
/// ([`crate::harness::deck::in_terms_of`]: LIGGGHTS's projected tangential spring, YADE's
/// rotated one). The code is judged against a Rust run of that scene, on specimens of
/// its own, and listed as not run on the scene as given; a count of replicas given
/// for a scene holds for its variants. A scene that no reference code of `solvers`
/// expresses as given, but one does in its terms, is run in those terms only. Returns
/// the scenes and, per variant (and per scene so left out), a line saying why.
pub fn in_codes_terms(
    scenes: Vec<LoadedScene>,
    solvers: &[Code],
    replicas_for: &mut Vec<(String, usize)>,
) -> (Vec<LoadedScene>, Vec<String>) {
    let mut variants: Vec<LoadedScene> = Vec::new();
    let mut notes = Vec::new();
    for l in &scenes {
        for &c in solvers.iter().filter(|c| **c != Code::Rust) {
            let Some((v, setting)) = crate::harness::deck::in_terms_of(c, &l.scene) else {
                continue;
            };
            let (name, vname) = (
                l.scene.name.clone().unwrap_or_default(),
                v.name.clone().unwrap_or_default(),
            );
            if variants
                .iter()
                .chain(&scenes)
                .any(|o| o.scene.name.as_deref() == Some(&vname))
            {
                continue;
            }
            if let Some(k) = replicas_for.iter().find(|(n, _)| *n == name).map(|(_, k)| *k) {
                replicas_for.push((vname.clone(), k));
            }
            notes.push(format!(
                "{vname}: {name} with {setting}, the only way {} expresses it; {} is judged on it against rust",
                c.name(),
                c.name()
            ));
            variants.push(LoadedScene {
                text: v.to_toml(),
                scene: v,
                base_dir: l.base_dir.clone(),
                source: None,
            });
        }
    }
    // A scene no reference code of the list expresses as given, run in a code's terms
    // instead, is not run as given: its Rust runs would be judged against nothing.
    let (mut all, mut dropped) = (Vec::new(), Vec::new());
    for l in scenes {
        let name = l.scene.name.clone().unwrap_or_default();
        let elsewhere = variants
            .iter()
            .any(|v| v.scene.name.as_deref().is_some_and(|n| super::as_given(n) == name));
        let as_given = solvers
            .iter()
            .any(|&c| c != Code::Rust && crate::harness::deck::check_expressible(c, &l.scene).is_ok());
        if elsewhere && !as_given {
            dropped.push(name);
        } else {
            all.push(l);
        }
    }
    for name in dropped {
        notes.push(format!(
            "{name}: not run as given (no reference code of --codes expresses it); only in a code's terms"
        ));
    }
    all.extend(variants);
    (all, notes)
}

/// What `hydem compare` runs.
#[derive(Clone, Debug)]
pub struct Plan {
    /// Scenes to run (triaxial).
    pub scenes: Vec<LoadedScene>,
    /// Codes, each runs every scene and replica.
    pub solvers: Vec<Code>,
    /// Replicas per scene and code (>= 1), unless `replicas_for` names the scene.
    pub replicas: usize,
    /// Replicas of particular scenes (scene name, count >= 1), overriding `replicas`.
    pub replicas_for: Vec<(String, usize)>,
    /// Largest displacement of a grain centre per coordinate in a replica, m.
    pub perturbation: f64,
    /// Replicas from seeds instead: replica k is the scene with `seed + k`, a specimen
    /// of its own prepared by the Rust solver (all codes still share each specimen).
    /// Samples the variability of the specimen, which 1e-12 m moves do not reach in the
    /// Rust consolidation (its replicas end in nearly the same contact network).
    pub seeds: bool,
    /// Runs at once (each on one thread).
    pub jobs: usize,
    /// Timeout of one reference run, s.
    pub timeout_s: f64,
    /// Output directory (runs under `runs/`).
    pub out: PathBuf,
}

impl Plan {
    /// Replicas of a scene of the plan.
    pub fn replicas_of(&self, loaded: &LoadedScene) -> usize {
        let name = loaded.scene.name.as_deref().unwrap_or_default();
        self.replicas_for
            .iter()
            .find(|(n, _)| n == name)
            .map_or(self.replicas, |(_, k)| *k)
    }
}

/// The scene of replica `k`: the scene itself, or with `seed + k` when replicas are seeds.
pub fn replica_scene(plan: &Plan, loaded: &LoadedScene, k: usize) -> LoadedScene {
    let mut l = loaded.clone();
    if plan.seeds {
        if let Some(t) = l.scene.triaxial.as_mut() {
            t.seed = t.seed.wrapping_add(k as u64);
        }
    }
    l
}

/// The specimen of replica `k` (the run's file `specimen`): `seed <n>` when replicas are
/// seeds (`loaded` is already the replica's scene), else `perturbed <k> of seed <n>`.
pub fn specimen_id(plan: &Plan, loaded: &LoadedScene, k: usize) -> String {
    let seed = loaded.scene.triaxial.as_ref().map_or(0, |t| t.seed);
    if plan.seeds {
        format!("seed {seed}")
    } else {
        format!("perturbed {k} of seed {seed} by {:e} m", plan.perturbation)
    }
}

/// Directory of a run of the plan.
pub fn run_dir(out: &Path, scene: &str, solver: Code, replica: usize) -> PathBuf {
    out.join("runs")
        .join(scene)
        .join(format!("{}-r{replica}", solver.name()))
}

/// Write replica `k` of a prepared specimen into `dir`: grain centres moved by
/// deterministic offsets in [-delta, delta] per coordinate (none for k = 0).
pub fn write_replica(prepared_dir: &Path, dir: &Path, k: usize, delta: f64) -> Result<(), String> {
    let (p, mut rows) = crate::study::run::read_prepared(prepared_dir).map_err(|e| e.to_string())?;
    if k > 0 {
        let mut rng = crate::solver::rng::Rng::new(0x5eed_0000 + k as u64);
        for r in rows.iter_mut() {
            for c in 0..3 {
                r.pos[c] += delta * rng.range(-1.0, 1.0);
            }
        }
    }
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    crate::compile::packing::write(&dir.join("prepared.csv"), &rows).map_err(|e| format!("{}: {e}", dir.display()))?;
    let json = serde_json::to_string_pretty(&p).expect("plain data serialises");
    crate::atomic::write(dir.join("prepared.json"), json + "\n").map_err(|e| format!("{}: {e}", dir.display()))
}

/// Write replica `k` of a hydrated start point (`hydrated.json` of `start_dir`) into
/// `dir`: every particle centre moved as [`write_replica`] moves the grains (the bonds
/// are made unloaded where the replica puts them, in every code).
pub fn write_hydrated_replica(start_dir: &Path, dir: &Path, k: usize, delta: f64) -> Result<(), String> {
    let mut h = crate::record::hydrated::HydratedStart::read(start_dir)?;
    if k > 0 {
        let mut rng = crate::solver::rng::Rng::new(0x5eed_0000 + k as u64);
        for p in h.particles.iter_mut() {
            for c in 0..3 {
                p.pos[c] += delta * rng.range(-1.0, 1.0);
            }
        }
    }
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    h.write(dir).map_err(|e| format!("{}: {e}", dir.display()))
}

/// Whether `dir` holds a finished run of the scene with this hash.
pub(crate) fn finished(dir: &Path, hash: &str) -> bool {
    RunSummary::read(dir).is_ok_and(|s| s.scene_hash.as_deref() == Some(hash))
}

/// Run `tasks` on `jobs` threads; results in task order.
pub fn parallel<T: Send, R: Send>(tasks: Vec<T>, jobs: usize, f: impl Fn(T) -> R + Sync) -> Vec<R> {
    use std::sync::Mutex;
    let n = tasks.len();
    let queue = Mutex::new(tasks.into_iter().enumerate().collect::<Vec<_>>().into_iter());
    let results = Mutex::new((0..n).map(|_| None).collect::<Vec<Option<R>>>());
    std::thread::scope(|s| {
        for _ in 0..jobs.clamp(1, n.max(1)) {
            s.spawn(|| loop {
                let next = queue.lock().expect("no panics while held").next();
                let Some((i, task)) = next else { break };
                let r = f(task);
                results.lock().expect("no panics while held")[i] = Some(r);
            });
        }
    });
    results
        .into_inner()
        .expect("no panics while held")
        .into_iter()
        .map(|r| r.expect("every task ran"))
        .collect()
}

/// Run one replica of one scene in one code (Rust from the replica's specimen, a
/// reference code from the Rust run's directory), unless already finished.
fn run_one(plan: &Plan, loaded: &LoadedScene, solver: Code, k: usize) -> Result<PathBuf, String> {
    let replica = replica_scene(plan, loaded, k);
    let loaded = &replica;
    let name = loaded.scene.name.clone().unwrap_or_default();
    let hash = crate::study::run::scene_hash(loaded);
    let dir = run_dir(&plan.out, &name, solver, k);
    let label = |dir: &Path| -> Result<(), String> {
        crate::atomic::write(dir.join("replica"), format!("{k}\n")).map_err(|e| e.to_string())?;
        crate::atomic::write(dir.join("specimen"), format!("{}\n", specimen_id(plan, loaded, k)))
            .map_err(|e| e.to_string())
    };
    if finished(&dir, &hash) {
        // A run of an earlier compare: its labels follow this plan (replica 0 is the
        // same specimen whether the replicas are seeds or perturbations).
        label(&dir)?;
        return Ok(dir);
    }
    // Only what a run wrote goes; a file of the user's stays.
    crate::study::run::outdir::clear_outputs(&dir).map_err(|e| e.to_string())?;
    match solver.reference() {
        None => {
            let specimen = plan.out.join("runs").join(&name).join(format!("specimen-r{k}"));
            let opts = RunOptions::harness(dir.clone(), 1, Some(specimen));
            crate::study::run::run_triaxial(loaded, &opts).map_err(|e| e.to_string())?;
        }
        Some(code) => {
            let rust = run_dir(&plan.out, &name, Code::Rust, k);
            crate::harness::deck::reference::run(code, loaded, &dir, Some(&rust), 1, plan.timeout_s)
                .map_err(|e| e.to_string())?;
        }
    }
    label(&dir)?;
    Ok(dir)
}

/// Run the plan (skipping finished runs), then read every run. Returns the run
/// directories that finished and the problems of those that did not.
pub fn execute(plan: &Plan, log: &(dyn Fn(&str) + Sync)) -> (Vec<PathBuf>, Vec<Problem>) {
    let mut problems = Vec::new();
    // 1. One Rust preparation per scene, and its replicas' specimens.
    let prepared: Vec<Result<(), String>> = parallel(plan.scenes.iter().collect(), plan.jobs, |loaded| {
        let name = loaded.scene.name.clone().unwrap_or_default();
        let base = plan.out.join("runs").join(&name);
        // One preparation, or one per replica when the replicas are seeds.
        let replicas = plan.replicas_of(loaded);
        let preparations = if plan.seeds { replicas } else { 1 };
        for j in 0..preparations {
            let l = replica_scene(plan, loaded, j);
            let prep = base.join(if plan.seeds {
                format!("prepare-r{j}")
            } else {
                "prepare".into()
            });
            let hash = crate::study::run::scene_hash(&l);
            let hydrate = crate::study::protocol::hydrate::has_hydrate(&l.scene);
            let ready = if hydrate {
                crate::record::hydrated::HydratedStart::read(&prep).is_ok_and(|h| h.scene_hash == hash)
            } else {
                crate::study::run::read_prepared(&prep).is_ok_and(|(p, _): (Prepared, _)| p.scene_hash == hash)
            };
            if !ready {
                log(&format!(
                    "{name}: preparing the specimen{}",
                    if plan.seeds {
                        format!(" of replica {j}")
                    } else {
                        String::new()
                    }
                ));
                let opts = RunOptions::harness(prep.clone(), 1, None);
                if hydrate {
                    // The specimen of a hydrate scene: consolidated, hydrate placed and bonded.
                    crate::study::run::hydrate_triaxial(&l, &opts).map_err(|e| e.to_string())?;
                } else {
                    crate::study::run::prepare_triaxial(&l, &opts).map_err(|e| e.to_string())?;
                }
            }
        }
        let hydrate = crate::study::protocol::hydrate::has_hydrate(&loaded.scene);
        for k in 0..replicas {
            let specimen = base.join(format!("specimen-r{k}"));
            let (from, j, delta) = if plan.seeds {
                (base.join(format!("prepare-r{k}")), 0, 0.0)
            } else {
                (base.join("prepare"), k, plan.perturbation)
            };
            if hydrate {
                write_hydrated_replica(&from, &specimen, j, delta)?;
            } else {
                write_replica(&from, &specimen, j, delta)?;
            }
        }
        Ok(())
    });
    let mut ok_scenes = Vec::new();
    for (loaded, r) in plan.scenes.iter().zip(prepared) {
        let name = loaded.scene.name.clone().unwrap_or_default();
        match r {
            Ok(()) => ok_scenes.push(loaded),
            Err(why) => problems.push(Problem {
                what: format!("{name} preparation"),
                why,
            }),
        }
    }
    // 2. The Rust runs (the reference decks start from their directories), then the
    // reference runs.
    let mut dirs = Vec::new();
    let mut rust_ok = std::collections::HashSet::new();
    for phase in [true, false] {
        let tasks: Vec<(&LoadedScene, Code, usize)> = ok_scenes
            .iter()
            .flat_map(|&l| {
                plan.solvers
                    .iter()
                    .filter(move |s| (**s == Code::Rust) == phase)
                    .filter(move |s| {
                        **s == Code::Rust || crate::harness::deck::check_expressible(**s, &l.scene).is_ok()
                    })
                    .flat_map(move |&s| (0..plan.replicas_of(l)).map(move |k| (l, s, k)))
            })
            .filter(|(l, s, k)| phase || *s == Code::Rust || rust_ok.contains(&(l.scene.name.clone(), *k)))
            .collect();
        let results = parallel(tasks.clone(), plan.jobs, |(l, s, k)| {
            let name = l.scene.name.clone().unwrap_or_default();
            let t0 = std::time::Instant::now();
            let r = run_one(plan, l, s, k);
            log(&format!(
                "{name} {} replica {k}: {} ({:.0} s)",
                s.name(),
                if r.is_ok() { "done" } else { "failed" },
                t0.elapsed().as_secs_f64()
            ));
            r
        });
        for ((l, s, k), r) in tasks.into_iter().zip(results) {
            let name = l.scene.name.clone().unwrap_or_default();
            match r {
                Ok(d) => {
                    if s == Code::Rust {
                        rust_ok.insert((l.scene.name.clone(), k));
                    }
                    dirs.push(d)
                }
                Err(why) => problems.push(Problem {
                    what: format!("{name} {} replica {k}", s.name()),
                    why,
                }),
            }
        }
        if !phase {
            // Reference runs whose Rust run failed never started: say so.
            for &l in &ok_scenes {
                for &s in plan.solvers.iter().filter(|s| **s != Code::Rust) {
                    if crate::harness::deck::check_expressible(s, &l.scene).is_err() {
                        continue;
                    }
                    for k in 0..plan.replicas_of(l) {
                        if !rust_ok.contains(&(l.scene.name.clone(), k)) {
                            problems.push(Problem {
                                what: format!("{} {} replica {k}", l.scene.name.clone().unwrap_or_default(), s.name()),
                                why: "not run: the Rust run of this replica (its starting point) failed".into(),
                            });
                        }
                    }
                }
            }
        }
    }
    (dirs, problems)
}
