//! `hydem`: the command-line front end. It parses, calls the library and prints; the
//! physics lives in the library.

use anyhow::{bail, Result};
use clap::{Parser, Subcommand};
use hydem::compile::scene::{self, presets, LoadedScene};
use hydem::record::code::Code;
use hydem::study::run::outdir::{claim_for, Writer};
use std::path::PathBuf;
use std::process::ExitCode;

#[macro_use]
mod say;

mod cli;
use cli::*;

mod args;
use args::*;

fn real_main() -> Result<ExitCode> {
    let cli = Cli::parse();
    match cli.command {
        Command::Run {
            scene,
            out,
            threads,
            quiet,
            vtk_every,
            prepared,
            stop_after,
            checkpoint_every,
            force,
        } => {
            let name = scene.unwrap_or_else(|| presets::DEFAULT.to_string());
            let loaded = resolve(&name)?;
            if prepared.is_some() && loaded.scene.triaxial.is_none() {
                anyhow::bail!(
                    "--prepared: the scene {name} has no [triaxial] section to start from a prepared specimen"
                );
            }
            if stop_after.is_some() && loaded.scene.triaxial.is_none() {
                anyhow::bail!("--stop-after: the scene {name} has no [triaxial] section (no stages to stop after)");
            }
            let opts = hydem::study::run::RunOptions {
                out_dir: out.clone(),
                threads: threads as usize,
                quiet,
                vtk_every,
                prepared,
                checkpoint_every,
                replace: force,
                force,
                stop_after_hydrate: false,
            };
            if stop_after == Some(StopAfter::Prepare) {
                let p = hydem::study::run::prepare_triaxial(&loaded, &opts)?;
                say!(
                    "{}: prepared {} grains at porosity {:.4}; prepared.csv and prepared.json in {}",
                    p.scene,
                    p.count,
                    p.porosity,
                    out.display()
                );
            } else if stop_after == Some(StopAfter::Hydrate) {
                let h = hydem::study::run::hydrate_triaxial(&loaded, &opts)?;
                say!(
                    "{}: hydrated start point with {} particles and {} bonds ({} hydrate, dt {:.3e} s) in {}",
                    h.scene,
                    h.particles.len(),
                    h.bonds.len(),
                    h.hydrate.habit,
                    h.dt,
                    out.join(hydem::record::hydrated::FILE).display()
                );
            } else if loaded.scene.triaxial.is_some() {
                print_triaxial(&hydem::study::run::run_triaxial(&loaded, &opts)?, &out)?;
            } else {
                print_plain(&hydem::study::run::run_scene(&loaded, &opts)?, &out)?;
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Resume { dir, threads, quiet } => {
            match hydem::study::run::resume(&dir, threads as usize, quiet)? {
                hydem::study::run::Resumed::Plain(s) => print_plain(&s, &dir)?,
                hydem::study::run::Resumed::Triaxial(t) => print_triaxial(&t, &dir)?,
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Stability {
            out,
            threads,
            only,
            force,
        } => {
            let _lock = claim_for(&out, Writer::Stability, force, &[])?;
            let suite = hydem::harness::stability::run_suite(only.as_deref(), threads as usize, &out)
                .map_err(anyhow::Error::msg)?;
            say_part!("{}", suite.table);
            say!(
                "{} cases in {:.0} s; table in {}",
                suite.rows.len(),
                suite.wall_s,
                out.join("stability.md").display()
            );
            Ok(ExitCode::SUCCESS)
        }
        Command::Verify {
            threads,
            codes,
            out,
            force,
        } => {
            let mut refs: Vec<Code> = Vec::new();
            for c in codes.iter().filter_map(|c| c.reference()) {
                if !refs.contains(&c) {
                    refs.push(c);
                }
            }
            if !refs.is_empty() {
                let _lock = claim_for(&out, Writer::Verify, force, &[])?;
                let rows = hydem::harness::verify::cross::run_and_write(&refs, &out, threads as usize)
                    .map_err(anyhow::Error::msg)?;
                say_part!("{}", hydem::harness::verify::cross::table(&rows));
                let failed = rows.iter().filter(|r| !r.pass()).count();
                if failed > 0 {
                    hydem::note!("{failed} of {} rows outside tolerance in some code", rows.len());
                    return Ok(ExitCode::from(1));
                }
                say!(
                    "all {} rows within tolerance in every code; decks and logs in {}",
                    rows.len(),
                    out.display()
                );
                return Ok(ExitCode::SUCCESS);
            }
            let rows = hydem::study::run::with_threads(threads as usize, hydem::harness::verify::run_all)?;
            say_part!("{}", hydem::harness::verify::table(&rows));
            let failed = rows.iter().filter(|r| !r.pass()).count();
            if failed > 0 {
                hydem::note!("{failed} of {} checks failed", rows.len());
                return Ok(ExitCode::from(1));
            }
            say!("all {} checks within tolerance", rows.len());
            Ok(ExitCode::SUCCESS)
        }
        Command::Csl { runs, out, force } => {
            let _lock = claim_for(&out, Writer::Csl, force, &[])?;
            let report = hydem::record::csl::csl(&runs, &out)?;
            let f = &report.fit;
            say!(
                "CSL over {} runs: M = {:.3} (phi_cs = {:.1} deg), lambda = {:.4}, Gamma = {:.3}; {} skipped; written to {}",
                report.points.len(),
                f.m,
                f.phi_cs_deg,
                f.lambda,
                f.gamma,
                report.skipped.len(),
                out.display()
            );
            Ok(ExitCode::SUCCESS)
        }
        Command::Paper {
            action,
            scale,
            jobs,
            only,
            list,
            estimate,
            emit_slurm,
            hydem,
            reading,
            out,
        } => paper(
            action,
            &scale,
            jobs,
            &only,
            list,
            estimate,
            emit_slurm,
            hydem,
            reading.as_deref(),
            &out,
        ),
        Command::Calibrate {
            scale,
            readings,
            seeds,
            only,
            jobs,
            list,
            collect,
            out,
        } => calibrate(&scale, &readings, seeds, &only, jobs, list, collect, &out),
        Command::Scene { action } => {
            match action {
                SceneAction::List => {
                    let head = format!(
                        "# Plain names: the paper read literally (Table 1 as written). `paper-` names: the reading \
                         {} that the fidelity study's criterion chose (docs/fidelity.md), beside them. `ext-` names: the \
                         extended model {} (rolling resistance, beyond the paper's model; docs/fidelity.md, Fidelity II).",
                        presets::PAPER_READING,
                        presets::EXT_READING
                    );
                    print_lines(
                        std::iter::once(head)
                            .chain(presets::PRESETS.iter().map(|p| format!("{:<24} {}", p.name, p.about))),
                    )?;
                }
                SceneAction::Show { name } => match presets::find(&name) {
                    Some(p) => say_part!("{}", p.toml),
                    None => bail!("no preset `{name}` (see `hydem scene list`)"),
                },
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Deck {
            code,
            scene,
            out,
            prepared,
            threads,
            force,
        } => {
            let loaded = resolve(&scene)?;
            let _lock = claim_for(&out, Writer::Deck, force, &prepared_input(prepared.as_deref()))?;
            let (deck, p, _) = hydem::harness::deck::reference::write_deck(
                code,
                &loaded,
                &out,
                prepared.as_deref(),
                threads as usize,
            )?;
            let specimen = if p.porosity.is_nan() {
                format!("{} particles of a hydrated start point", p.count)
            } else {
                format!("{} grains, porosity {:.4}", p.count, p.porosity)
            };
            say!(
                "{} deck of {} ({specimen}) written to {}: {}",
                deck.code,
                p.scene,
                out.display(),
                deck.files.iter().map(|f| f.0.as_str()).collect::<Vec<_>>().join(", ")
            );
            Ok(ExitCode::SUCCESS)
        }
        Command::Reference {
            action:
                ReferenceAction::Run {
                    code,
                    scene,
                    out,
                    prepared,
                    threads,
                    timeout,
                    force,
                },
        } => {
            if !(timeout.is_finite() && timeout > 0.0) {
                bail!("--timeout = {timeout}: must be a number of seconds > 0");
            }
            let loaded = resolve(&scene)?;
            let _lock = claim_for(&out, Writer::Reference, force, &prepared_input(prepared.as_deref()))?;
            let s = hydem::harness::deck::reference::run(
                code,
                &loaded,
                &out,
                prepared.as_deref(),
                threads as usize,
                timeout,
            )?;
            let m = s.metrics.as_ref();
            say!(
                "{}: {} ({} grains), porosity {:.4} consolidated; peak q {:.3} MPa at eps_a {:.3}; {} steps in {:.1} s wall; output in {}",
                s.code,
                s.scene,
                s.particles,
                s.porosity_consolidated,
                m.map_or(f64::NAN, |m| m.peak_q / 1e6),
                m.map_or(f64::NAN, |m| m.eps_a_at_peak),
                s.steps,
                s.wall_time_s,
                out.display()
            );
            Ok(ExitCode::SUCCESS)
        }
        Command::SideBySide { runs, step, out, force } => {
            if !(step.is_finite() && step > 0.0 && step <= 1.0) {
                bail!("--step = {step}: must be in (0, 1]");
            }
            let runs: Vec<(String, PathBuf)> = runs
                .iter()
                .map(|r| match r.split_once('=') {
                    Some((l, d)) => (l.to_string(), PathBuf::from(d)),
                    None => {
                        let d = PathBuf::from(r);
                        let l = d.file_name().map_or(r.clone(), |f| f.to_string_lossy().to_string());
                        (l, d)
                    }
                })
                .collect();
            let inputs: Vec<(PathBuf, String)> = runs
                .iter()
                .flat_map(|(l, d)| {
                    hydem::study::run::outdir::OUTPUTS
                        .iter()
                        .map(move |f| (d.join(f), format!("a file of the run {l}")))
                })
                .collect();
            hydem::study::run::outdir::claim_file(&out, force, &inputs)?;
            let n = hydem::harness::deck::convert::side_by_side(&runs, step, &out)?;
            say!("{n} rows of {} runs written to {}", runs.len(), out.display());
            Ok(ExitCode::SUCCESS)
        }
        Command::Compare {
            scenes,
            codes,
            runs,
            tolerances,
            print_tolerances,
            replicas,
            replicas_for,
            perturbed,
            perturbation,
            replica_seeds: _,
            jobs,
            timeout,
            out,
        } => {
            use hydem::harness::compare;
            if print_tolerances {
                say_part!("{}", compare::tolerances::DEFAULT_TEXT);
                return Ok(ExitCode::SUCCESS);
            }
            if scenes.is_empty() && runs.is_empty() {
                bail!("nothing to compare: give scenes to run, or --runs DIR...");
            }
            if !(perturbation.is_finite() && perturbation > 0.0 && perturbation <= 1e-6) {
                bail!("--perturbation = {perturbation}: must be in (0, 1e-6] m");
            }
            if !(timeout.is_finite() && timeout > 0.0) {
                bail!("--timeout = {timeout}: must be a positive number of seconds");
            }
            let mut solvers = Vec::new();
            for &s in &codes {
                if !solvers.contains(&s) {
                    solvers.push(s);
                }
            }
            if !scenes.is_empty() && !solvers.contains(&Code::Rust) {
                bail!(
                    "--codes: running scenes needs rust in the list (the other codes start from its runs' specimens)"
                );
            }
            let tol = match &tolerances {
                Some(p) => compare::Tolerances::read(p)?,
                None => compare::Tolerances::default(),
            };
            let mut loaded = Vec::new();
            for name in &scenes {
                let l = resolve(name)?;
                if l.scene.triaxial.is_none() {
                    bail!("{name}: not a triaxial scene (no [triaxial] section): compare needs the triaxial protocol");
                }
                if let Some(n) = l.scene.name.as_deref().filter(|n| n.contains('@')) {
                    bail!("{name}: name = \"{n}\": `@` is kept for a scene in a code's terms (NAME@VALUE); rename it");
                }
                loaded.push(l);
            }
            let mut per_scene = Vec::new();
            for spec in &replicas_for {
                let parsed = spec
                    .split_once('=')
                    .and_then(|(n, k)| Some((n.to_string(), k.parse::<usize>().ok()?)));
                match parsed {
                    Some((name, k)) if (1..=100).contains(&k) && loaded.iter().any(|l| l.scene.name.as_deref() == Some(&name)) => {
                        per_scene.push((name, k))
                    }
                    _ => bail!(
                        "--replicas-for {spec}: must be SCENE=COUNT with SCENE one of the scenes given and COUNT in 1..=100"
                    ),
                }
            }
            let log = |m: &str| hydem::note!("hydem compare: {m}");
            let _lock = claim_for(&out, Writer::Compare, false, &[])?;
            let (loaded, variants) = compare::in_codes_terms(loaded, &solvers, &mut per_scene);
            for v in &variants {
                log(v);
            }
            let plan = compare::Plan {
                scenes: loaded,
                solvers,
                replicas: replicas as usize,
                replicas_for: per_scene,
                perturbation,
                seeds: !perturbed,
                jobs: jobs as usize,
                timeout_s: timeout,
                out: out.clone(),
            };
            let (mut dirs, mut problems) = if plan.scenes.is_empty() {
                (Vec::new(), Vec::new())
            } else {
                compare::execute(&plan, &log)
            };
            for d in &runs {
                dirs.extend(compare::run_dirs_in(d));
            }
            dirs.sort();
            dirs.dedup();
            let (records, load_problems) = compare::load_runs(&dirs, &tol);
            problems.extend(load_problems);
            let skipped = compare::skipped(&plan);
            for k in &skipped {
                log(&format!("{} {}: not run ({})", k.scene, k.code.name(), k.why));
            }
            let cmp = compare::judge_runs(records, tol, problems, skipped);
            let meta = compare::report::Meta {
                hydem: env!("CARGO_PKG_VERSION").into(),
                command: std::env::args().collect::<Vec<_>>().join(" "),
                date: hydem::record::clock::now_utc(),
                replicas: (!plan.scenes.is_empty())
                    .then_some((plan.replicas, if perturbed { perturbation } else { 0.0 })),
                replicas_for: plan.replicas_for.clone(),
                seeds: plan
                    .scenes
                    .iter()
                    .filter_map(|l| Some((l.scene.name.clone()?, l.scene.triaxial.as_ref()?.seed)))
                    .collect(),
            };
            let files = compare::report::write(&cmp, &meta, &out)?;
            for f in compare::report::failures(&cmp) {
                hydem::note!("hydem compare: FAIL {f}");
            }
            for p in &cmp.problems {
                hydem::note!("hydem compare: could not run or compute {}: {}", p.what, p.why);
            }
            say!(
                "{} checks, {} failed, {} underpowered, {} problems; report: {}",
                cmp.checks.len(),
                cmp.checks.iter().filter(|c| !c.pass()).count(),
                compare::report::underpowered(&cmp).len(),
                cmp.problems.len(),
                files
                    .iter()
                    .find(|f| f.extension().is_some_and(|e| e == "md"))
                    .map_or(out.display().to_string(), |f| f.display().to_string())
            );
            Ok(ExitCode::from(cmp.exit_code() as u8))
        }
        Command::Sweep {
            scene,
            codes,
            jobs,
            timeout,
            out,
        } => {
            use hydem::harness::compare;
            if !(timeout.is_finite() && timeout > 0.0) {
                bail!("--timeout = {timeout}: must be a positive number of seconds");
            }
            let mut solvers = vec![Code::Rust];
            for &s in &codes {
                if !solvers.contains(&s) {
                    solvers.push(s);
                }
            }
            let loaded = resolve(&scene)?;
            if loaded.scene.triaxial.is_none() {
                bail!("{scene}: not a triaxial scene (no [triaxial] section)");
            }
            let log = |m: &str| hydem::note!("hydem sweep: {m}");
            let _lock = claim_for(&out, Writer::Sweep, false, &[])?;
            let settings = compare::sweep::default_settings();
            let smooth = compare::Tolerances::default().smooth_window;
            let how = compare::sweep::How {
                jobs: jobs as usize,
                timeout_s: timeout,
                smooth_window: smooth,
            };
            let sw = compare::sweep::run(&loaded, &settings, &solvers, &out, &how, &log);
            compare::sweep::write(&sw, &out)?;
            say_part!("{}", compare::sweep::markdown(&sw));
            Ok(ExitCode::from(if sw.problems.is_empty() { 0 } else { 2 }))
        }
        Command::Check { scene, threads } => {
            let loaded = resolve(&scene)?;
            let c = hydem::study::run::check(&loaded, threads as usize)?;
            if c.walls > 0 || c.refusal.is_none() {
                say!(
                    "ok: {} particles, {} walls, law {}, dt {:.3e} s (critical {:.3e} s)",
                    c.particles,
                    c.walls,
                    c.law,
                    c.dt[0],
                    c.dt[1]
                );
            }
            say!("estimate: {}", c.estimate.line());
            for w in &c.warnings {
                say!("warning: {w}");
            }
            if let Some(why) = &c.refusal {
                say!("a run would be refused: it {why}; `hydem run --force` runs it anyway");
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// The `--prepared` run directory as an input that is never an output.
fn prepared_input(prepared: Option<&std::path::Path>) -> Vec<(PathBuf, String)> {
    prepared
        .map(|d| {
            ["prepared.csv", "prepared.json", hydem::record::hydrated::FILE]
                .iter()
                .map(|f| (d.join(f), "the prepared specimen (--prepared)".to_string()))
                .chain(std::iter::once((
                    d.to_path_buf(),
                    "the --prepared run directory".to_string(),
                )))
                .collect()
        })
        .unwrap_or_default()
}

/// Print `lines` to stdout (a reader that has gone ends it quietly, [`say`]).
fn print_lines(lines: impl Iterator<Item = String>) -> Result<()> {
    for l in lines {
        say!("{l}");
    }
    Ok(())
}

fn main() -> ExitCode {
    match real_main() {
        Ok(code) => code,
        Err(e) => {
            // One line, no backtrace.
            let msg = format!("{e:#}").replace('\n', " ");
            hydem::note!("hydem: error: {msg}");
            ExitCode::from(2)
        }
    }
}

/// The one-line result of a triaxial run.
fn print_triaxial(t: &hydem::study::run::TriaxialSummary, out: &std::path::Path) -> Result<()> {
    let m = t.metrics.as_ref();
    say!(
        "{}: {} grains, porosity {:.4} prepared, {:.4} consolidated; shear at I = {:.1e}; peak q {:.3} MPa at eps_a {:.3}, E50 {:.1} MPa; {} steps in {:.1} s wall; output in {}",
        t.run.scene,
        t.run.particles,
        t.porosity_prepared,
        t.porosity_consolidated,
        t.inertial_number,
        m.map(|m| m.peak_q / 1e6).unwrap_or(f64::NAN),
        m.map(|m| m.eps_a_at_peak).unwrap_or(f64::NAN),
        m.map(|m| m.e50 / 1e6).unwrap_or(f64::NAN),
        t.run.steps,
        t.run.wall_time_s,
        out.display()
    );
    Ok(())
}

/// The one-line result of a plain run.
fn print_plain(s: &hydem::study::run::Summary, out: &std::path::Path) -> Result<()> {
    say!(
        "{}: {} particles, {} steps of {:.3e} s (critical {:.3e} s) in {:.2} s wall, {:.3e} particle-steps/s on {} threads; output in {}",
        s.scene,
        s.particles,
        s.steps,
        s.dt,
        s.dt_critical,
        s.wall_time_s,
        s.particle_steps_per_s,
        s.threads,
        out.display()
    );
    Ok(())
}
