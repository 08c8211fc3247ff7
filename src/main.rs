//! `hydem`: the command-line front end. It parses, calls the library and prints; the
//! physics lives in the library.

use anyhow::{bail, Result};
use clap::{Parser, Subcommand};
use hydem::compile::scene::{self, presets, LoadedScene};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "hydem",
    version,
    about = "Discrete element solver for granular soils and hydrate-bearing sands, with cross-code verification against YADE and LIGGGHTS"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum PaperAction {
    /// Build the report from the finished runs of DIR (its manifest.json), after copying
    /// in the finished runs of other directories (each holding <case id>/ run
    /// directories or a runs/ of them), e.g. from other machines.
    Collect {
        /// The matrix directory (with manifest.json).
        dir: PathBuf,
        /// Directories to gather finished runs from.
        #[arg(long, num_args = 1..)]
        from: Vec<PathBuf>,
    },
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene (a preset name or a TOML file); the embedded default without one.
    Run {
        /// Preset name or path to a scene file.
        scene: Option<String>,
        /// Output directory.
        #[arg(short, long, default_value = "hydem-run")]
        out: PathBuf,
        /// Worker threads (0: one per core; at most 256).
        #[arg(short = 'j', long, default_value_t = 0, value_parser = clap::value_parser!(u16).range(0..=256))]
        threads: u16,
        /// No progress output on stderr.
        #[arg(short, long)]
        quiet: bool,
        /// ParaView snapshots (vtk/*.vtu, *.vtp and .pvd collections): every N steps
        /// for plain scenes, every N series rows during a triaxial shear.
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
        vtk_every: Option<u64>,
        /// Triaxial scenes: start from the specimen of this run directory (prepared.json,
        /// prepared.csv) instead of preparing one, as the reference decks do.
        #[arg(long, value_name = "RUN_DIR")]
        prepared: Option<PathBuf>,
        /// Write the whole state to OUT/checkpoint.bin every N steps (atomically);
        /// `hydem resume OUT` continues a killed run from it, bit for bit.
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
        checkpoint_every: Option<u64>,
        /// Replace the results of an earlier run in OUT (refused otherwise), and run even
        /// when the estimate says the run needs more memory than is available or more
        /// than 1e9 steps.
        #[arg(long)]
        force: bool,
    },
    /// Continue a run from the checkpoint.bin of its output directory (written with
    /// --checkpoint-every); the result is the one an uninterrupted run gives.
    Resume {
        /// The run's output directory.
        dir: PathBuf,
        /// Worker threads (0: one per core; at most 256). Any count gives the same numbers.
        #[arg(short = 'j', long, default_value_t = 0, value_parser = clap::value_parser!(u16).range(0..=256))]
        threads: u16,
        /// No progress output on stderr.
        #[arg(short, long)]
        quiet: bool,
    },
    /// The stability suite: the largest stable time-step factor on stiff and extreme
    /// cases, by bisection, and the behaviour at 0.5 and 0.9 of it; prints the table.
    Stability {
        /// Output directory (stability.md, stability.json).
        #[arg(short, long, default_value = "hydem-stability")]
        out: PathBuf,
        /// Worker threads (0: one per core); the cases run side by side.
        #[arg(short = 'j', long, default_value_t = 0, value_parser = clap::value_parser!(u16).range(0..=256))]
        threads: u16,
        /// Only the cases whose name contains this text.
        #[arg(long)]
        only: Option<String>,
    },
    /// Run the elementary verification tests and print the table.
    Verify {
        /// Worker threads (0: one per core; at most 256).
        #[arg(short = 'j', long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(0..=256))]
        threads: u16,
        /// Codes to run the two-body checks in, comma-separated (rust, yade, liggghts);
        /// with a reference code, one table of all of them.
        #[arg(long, value_delimiter = ',', default_value = "rust")]
        codes: Vec<String>,
        /// Folder for the reference codes' decks, outputs and logs.
        #[arg(short, long, default_value = "hydem-verify")]
        out: PathBuf,
    },
    /// Fit the critical-state line (p'-q and e-log p') over finished triaxial runs.
    Csl {
        /// Run directories (each with summary.json).
        #[arg(required = true)]
        runs: Vec<PathBuf>,
        /// Output directory for csl.json, csl.md and the plots.
        #[arg(short, long, default_value = "hydem-csl")]
        out: PathBuf,
    },
    /// Reproduce the study: run its matrix of triaxial tests (hydrate-free, distributed,
    /// patchy, dissociation; finished runs are skipped, killed ones resumed), then write
    /// paper-report.{md,html,json} and the figures. `hydem paper collect DIR` rebuilds the
    /// report from finished runs (also gathered from other machines).
    #[command(args_conflicts_with_subcommands = true)]
    Paper {
        #[command(subcommand)]
        action: Option<PaperAction>,
        /// Specimen scale: small (minutes per run) or full (the paper's D 10 x H 20 mm).
        #[arg(long, default_value = "small")]
        scale: String,
        /// Runs at once, each on one thread (0: one per core).
        #[arg(short, long, default_value_t = 0)]
        jobs: usize,
        /// Only the cases whose id contains one of these comma-separated patterns.
        #[arg(long, default_value = "")]
        only: String,
        /// List the cases and exit.
        #[arg(long)]
        list: bool,
        /// Instead of running: write a Slurm job array of the cases (manifest.json,
        /// scenes/, cases.txt, paper.sbatch) into this directory.
        #[arg(long)]
        emit_slurm: Option<PathBuf>,
        /// The hydem binary the Slurm tasks call (default: this one's absolute path).
        #[arg(long)]
        hydem: Option<String>,
        /// Run the matrix under a reading of the fidelity study (docs/fidelity.md; the
        /// atoms of `hydem calibrate --readings`, e.g. kn-3e6): the sand, platens and
        /// membrane take it, hydrate keeps Table 1. Default: the literal reading.
        #[arg(long)]
        reading: Option<String>,
        /// Output directory (manifest, runs/, figures/, the report).
        #[arg(short, long, default_value = "hydem-paper")]
        out: PathBuf,
    },
    /// The fidelity study (docs/fidelity.md): named readings of the paper (contact
    /// stiffness, stiffness rule, loading, damping, loose preparation; `--readings`)
    /// run over its hydrate-free matrix with several seeds; writes calibrate.md with
    /// every published number per reading and measurement variant, ranked by the
    /// decision criterion, and one figure per number against the stiffness.
    Calibrate {
        /// Specimen scale: small or full.
        #[arg(long, default_value = "small")]
        scale: String,
        /// Readings, comma-separated, each atoms joined by + (kn-X, kappa-X, contact-rule,
        /// fixed-rate, viscous-B, loose-cfX, loose-gfX, dense-cfX, rolling-X; literal for none). Default: the
        /// study's list.
        #[arg(long, value_delimiter = ',')]
        readings: Vec<String>,
        /// Seeds 1 to N of each run.
        #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u64).range(1..=20))]
        seeds: u64,
        /// Only the hydrate-free cases whose id contains one of these comma-separated
        /// patterns (e.g. loose-1mpa).
        #[arg(long, default_value = "")]
        only: String,
        /// Runs at once, each on one thread (0: one per core).
        #[arg(short, long, default_value_t = 0)]
        jobs: usize,
        /// List the runs and exit.
        #[arg(long)]
        list: bool,
        /// Build the table from the finished runs of OUT without running anything.
        #[arg(long)]
        collect: bool,
        /// Output directory (calibrate.json, runs/, calibrate.md, figures/).
        #[arg(short, long, default_value = "hydem-calibrate")]
        out: PathBuf,
    },
    /// Embedded scenes.
    Scene {
        #[command(subcommand)]
        action: SceneAction,
    },
    /// Write the YADE or LIGGGHTS deck of a triaxial scene (after a Rust preparation,
    /// or from a finished one) with its packing file.
    Deck {
        /// yade or liggghts.
        code: CodeArg,
        /// Preset name or path to a scene file.
        scene: String,
        /// Output directory.
        #[arg(short, long, default_value = "hydem-deck")]
        out: PathBuf,
        /// Start from the specimen of this run directory (prepared.json, prepared.csv).
        #[arg(long, value_name = "RUN_DIR")]
        prepared: Option<PathBuf>,
        /// Worker threads of the Rust preparation (0: one per core).
        #[arg(short = 'j', long, default_value_t = 0, value_parser = clap::value_parser!(u16).range(0..=256))]
        threads: u16,
    },
    /// Run a reference code on a scene.
    Reference {
        #[command(subcommand)]
        action: ReferenceAction,
    },
    /// Write the shear stage of several runs side by side (q, eps_v, e, sigma_r at
    /// common axial strains), e.g. a Rust run and the YADE and LIGGGHTS runs of the
    /// same scene.
    SideBySide {
        /// Run directories (with series.csv), each as LABEL=DIR or DIR (label: the
        /// directory's name).
        #[arg(required = true)]
        runs: Vec<String>,
        /// Axial strain between two rows.
        #[arg(long, default_value_t = 0.002)]
        step: f64,
        /// Output CSV file.
        #[arg(short, long, default_value = "side-by-side.csv")]
        out: PathBuf,
    },
    /// Run triaxial scenes in several codes from the same specimens (with replicas),
    /// judge every metric across codes against tolerances and the replicas' spread, and
    /// write the report (report.md, report.html, report.json, plots). Exit 0 when all
    /// checks hold, 1 when one fails, 2 when something could not run.
    Compare {
        /// Presets or scene files (triaxial); may be empty with --runs.
        scenes: Vec<String>,
        /// Codes, comma-separated: rust, yade, liggghts.
        #[arg(long, value_delimiter = ',', default_value = "rust,yade,liggghts")]
        codes: Vec<String>,
        /// Finished run directories to include (Rust or reference runs), or directories
        /// of an earlier compare (their runs/ are read).
        #[arg(long, num_args = 1.., value_name = "DIR")]
        runs: Vec<PathBuf>,
        /// Tolerance file (TOML; default: the shipped one, see `hydem compare --print-tolerances`).
        #[arg(long, value_name = "FILE")]
        tolerances: Option<PathBuf>,
        /// Print the default tolerance file and exit.
        #[arg(long)]
        print_tolerances: bool,
        /// Replicas per code and scene (replica 0 as prepared, others perturbed).
        #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u16).range(1..=100))]
        replicas: u16,
        /// Largest move of a grain centre per coordinate in a replica, m (0, 1e-6].
        #[arg(long, default_value_t = 1e-12)]
        perturbation: f64,
        /// Replicas from seeds: replica k is the scene with seed + k (a specimen of its
        /// own, shared by all codes) instead of the perturbed specimen.
        #[arg(long)]
        replica_seeds: bool,
        /// Runs at once, each on one thread.
        #[arg(short = 'j', long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..=256))]
        jobs: u16,
        /// Timeout of one reference run, s.
        #[arg(long, default_value_t = 7200.0)]
        timeout: f64,
        /// Report directory (runs go under its runs/; finished ones are reused).
        #[arg(short, long, default_value = "hydem-compare")]
        out: PathBuf,
    },
    /// Error against run time: run a triaxial scene at settings that trade accuracy for
    /// cost (time-step factor, inertial number, damping) in each code from the same
    /// specimen; write sweep.md, sweep.json and the plot of error against wall time.
    Sweep {
        /// Preset or scene file (triaxial).
        scene: String,
        /// Codes, comma-separated: rust, yade, liggghts (rust is always run: it is the
        /// reference and the others start from its runs).
        #[arg(long, value_delimiter = ',', default_value = "rust,yade,liggghts")]
        codes: Vec<String>,
        /// Runs at once, each on one thread.
        #[arg(short = 'j', long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..=256))]
        jobs: u16,
        /// Timeout of one reference run, s.
        #[arg(long, default_value_t = 7200.0)]
        timeout: f64,
        /// Output directory (finished runs in it are reused).
        #[arg(short, long, default_value = "hydem-sweep")]
        out: PathBuf,
    },
    /// Check a scene without running it: compile it and print the estimate of its run
    /// (steps, memory, wall time at a particle-steps/s measured here) and its warnings.
    Check {
        /// Preset name or path to a scene file.
        scene: String,
        /// Worker threads the wall-time estimate is for (0: one per core).
        #[arg(short = 'j', long, default_value_t = 0, value_parser = clap::value_parser!(u16).range(0..=256))]
        threads: u16,
    },
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum CodeArg {
    Yade,
    Liggghts,
}

impl From<CodeArg> for hydem::harness::deck::Code {
    fn from(c: CodeArg) -> Self {
        match c {
            CodeArg::Yade => hydem::harness::deck::Code::Yade,
            CodeArg::Liggghts => hydem::harness::deck::Code::Liggghts,
        }
    }
}

#[derive(Subcommand)]
enum ReferenceAction {
    /// Write the deck, run the code with a timeout, and convert its output into
    /// series.csv and summary.json (the columns of a Rust run).
    Run {
        /// yade or liggghts.
        code: CodeArg,
        /// Preset name or path to a scene file.
        scene: String,
        /// Output directory.
        #[arg(short, long, default_value = "hydem-reference")]
        out: PathBuf,
        /// Start from the specimen of this run directory (prepared.json, prepared.csv).
        #[arg(long, value_name = "RUN_DIR")]
        prepared: Option<PathBuf>,
        /// Threads (the Rust preparation; YADE -jN; LIGGGHTS runs serial).
        #[arg(short = 'j', long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..=256))]
        threads: u16,
        /// Kill the code after this many seconds.
        #[arg(long, default_value_t = 3600.0)]
        timeout: f64,
    },
}

#[derive(Subcommand)]
enum SceneAction {
    /// List the embedded scenes.
    List,
    /// Print an embedded scene's TOML.
    Show {
        /// Preset name.
        name: String,
    },
}

/// A preset name or a path.
fn resolve(arg: &str) -> Result<LoadedScene> {
    if let Some(p) = presets::find(arg) {
        let scene = scene::parse(p.toml, p.name)?;
        return Ok(LoadedScene {
            scene,
            base_dir: PathBuf::from("."),
            text: p.toml.to_string(),
            source: None,
        });
    }
    let path = PathBuf::from(arg);
    if !path.exists() {
        let names: Vec<_> = presets::PRESETS.iter().map(|p| p.name).collect();
        bail!(
            "no scene file `{arg}` and no preset of that name (presets: {})",
            names.join(", ")
        );
    }
    Ok(scene::load(&path)?)
}

/// `hydem paper ...`: run (or emit, or collect) the matrix, then write the report.
#[allow(clippy::too_many_arguments)]
fn paper(
    action: Option<PaperAction>,
    scale: &str,
    jobs: usize,
    only: &str,
    list: bool,
    emit_slurm: Option<PathBuf>,
    hydem_bin: Option<String>,
    reading: Option<&str>,
    out: &std::path::Path,
) -> Result<ExitCode> {
    use hydem::harness::paper;
    let command: Vec<String> = std::env::args().collect();
    let meta = |dir: &std::path::Path| {
        vec![
            format!("hydem {}", env!("CARGO_PKG_VERSION")),
            format!("command: {}", command.join(" ")),
            format!("report written {}", hydem::record::clock::now_utc()),
            format!("directory: {}", dir.display()),
            format!(
                "machine: {} cores available",
                std::thread::available_parallelism().map_or(1, |n| n.get())
            ),
        ]
    };
    let print_report = |rep: &paper::report::PaperReport, dir: &std::path::Path| {
        use paper::report::Flag;
        let count = |f: Flag| rep.numbers.iter().filter(|n| n.flag == f).count();
        let claims = |f: Flag| rep.claims.iter().filter(|n| n.flag == f).count();
        println!(
            "paper report: {} numbers within tolerance, {} outside, {} not judged; claims {} true, {} false, {} not judged; {} figures; {}",
            count(Flag::Pass),
            count(Flag::Fail),
            count(Flag::NotJudged),
            claims(Flag::Pass),
            claims(Flag::Fail),
            claims(Flag::NotJudged),
            rep.figures.len(),
            dir.join("paper-report.md").display()
        );
    };
    if let Some(PaperAction::Collect { dir, from }) = action {
        for (id, src) in paper::gather(&dir, &from)? {
            eprintln!("hydem: {id}: gathered from {}", src.display());
        }
        let rep = paper::report::write(&dir, &meta(&dir))?;
        print_report(&rep, &dir);
        return Ok(ExitCode::SUCCESS);
    }
    let scale = paper::Scale::parse(scale)?;
    let mut cases = paper::select(paper::matrix(scale)?, only)?;
    let reading = match reading {
        Some(r) => {
            let r = paper::calibrate::Reading::parse(r)?;
            cases = cases
                .iter()
                .map(|c| r.applied(c, c.id.clone(), None))
                .collect::<Result<_, _>>()?;
            (!r.atoms.is_empty()).then_some(r.id)
        }
        None => None,
    };
    let reading = reading.as_deref();
    if list {
        print_lines(cases.iter().map(|c| {
            format!(
                "{:<34} {:<12} {:<5} sigma'o {:>4.2} MPa  Sh {:>3.0}%{}",
                c.id,
                format!("{:?}", c.group).to_lowercase(),
                c.density.name(),
                c.confining / 1e6,
                100.0 * c.saturation,
                c.clusters.map_or(String::new(), |k| format!("  {k} clusters"))
            )
        }));
        return Ok(ExitCode::SUCCESS);
    }
    if let Some(dir) = emit_slurm {
        let bin = match hydem_bin {
            Some(b) => b,
            None => std::env::current_exe()?.canonicalize()?.display().to_string(),
        };
        let files = paper::emit_slurm(scale, reading, &cases, &dir, &bin)?;
        println!(
            "{} runs as a Slurm job array: {} (submit from {}; then hydem paper collect {})",
            cases.len(),
            files
                .iter()
                .map(|f| f.display().to_string())
                .collect::<Vec<_>>()
                .join(", "),
            dir.display(),
            dir.display()
        );
        return Ok(ExitCode::SUCCESS);
    }
    let jobs = if jobs == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        jobs.min(256)
    };
    let t0 = std::time::Instant::now();
    let log = |l: &str| eprintln!("hydem: {l}");
    // One matrix run per directory at a time.
    let _lock = hydem::study::run::outdir::DirLock::acquire(out, &command.join(" "))?;
    let outcomes = paper::run(scale, reading, &cases, out, jobs, &log)?;
    let failed: Vec<String> = cases
        .iter()
        .zip(&outcomes)
        .filter_map(|(c, o)| match o {
            paper::Outcome::Failed(why) => Some(format!("{}: {why}", c.id)),
            _ => None,
        })
        .collect();
    let mut m = meta(out);
    m.push(format!(
        "this invocation: {} runs ({} skipped as finished) on {jobs} jobs in {:.0} s wall",
        cases.len(),
        outcomes.iter().filter(|o| **o == paper::Outcome::Skipped).count(),
        t0.elapsed().as_secs_f64()
    ));
    let rep = paper::report::write(out, &m)?;
    print_report(&rep, out);
    if !failed.is_empty() {
        for f in &failed {
            eprintln!("hydem: run failed: {f}");
        }
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}

/// `hydem calibrate ...`: run the readings (unless --collect), then write the table.
#[allow(clippy::too_many_arguments)]
fn calibrate(
    scale: &str,
    readings: &[String],
    seeds: u64,
    only: &str,
    jobs: usize,
    list: bool,
    collect: bool,
    out: &std::path::Path,
) -> Result<ExitCode> {
    use hydem::harness::paper::{self, calibrate as cal};
    let t0 = std::time::Instant::now();
    if !collect {
        let scale = paper::Scale::parse(scale)?;
        let ids: Vec<String> = if readings.is_empty() {
            cal::DEFAULT_READINGS.iter().map(|s| s.to_string()).collect()
        } else {
            readings.to_vec()
        };
        let parsed = ids
            .iter()
            .map(|r| cal::Reading::parse(r))
            .collect::<Result<Vec<_>, _>>()?;
        let seed_list: Vec<u64> = (1..=seeds).collect();
        let cases = cal::matrix(scale, &parsed, &seed_list, only)?;
        if list {
            print_lines(cases.iter().map(|c| format!("{:<60} {}", c.case.id, c.reading)));
            return Ok(ExitCode::SUCCESS);
        }
        let todo: Vec<String> = cases.iter().map(|c| c.case.id.clone()).collect();
        let _lock = hydem::study::run::outdir::DirLock::acquire(out, &std::env::args().collect::<Vec<_>>().join(" "))?;
        // Readings added to an earlier study of OUT join it (the table holds them all).
        let m = cal::CalManifest {
            version: cal::CALIBRATION_VERSION,
            scale,
            readings: ids,
            seeds: seed_list,
            cases,
        }
        .merged_with(out)?;
        let jobs = if jobs == 0 {
            std::thread::available_parallelism().map_or(1, |n| n.get())
        } else {
            jobs.min(256)
        };
        let log = |l: &str| eprintln!("hydem calibrate: {l}");
        let outcomes = cal::run(&m, &todo, out, jobs, &log)?;
        let failed = outcomes
            .iter()
            .filter(|o| matches!(o, paper::Outcome::Failed(_)))
            .count();
        if failed > 0 {
            eprintln!("hydem calibrate: {failed} runs failed (named above); the table shows the others");
        }
    }
    let table = cal::table(out)?;
    let files = cal::write(&table, out)?;
    let best = cal::ranked(&table);
    if let Some(b) = best.first() {
        println!(
            "{} readings x {} variants; best by the criterion: {} ({}{}), {} of {} numbers within tolerance, rms {:.2}; {:.0} s; table in {}",
            table.rows.len() / cal::VARIANTS.len(),
            cal::VARIANTS.len(),
            b.reading,
            b.variant,
            if b.complete() { "" } else { "; incomplete: no reading has all its runs finished" },
            b.within,
            table.numbers.len(),
            b.rms.unwrap_or(f64::NAN),
            t0.elapsed().as_secs_f64(),
            files[0].display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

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
            let opts = hydem::study::run::RunOptions {
                out_dir: out.clone(),
                threads: threads as usize,
                quiet,
                vtk_every,
                prepared,
                checkpoint_every,
                replace: force,
                force,
            };
            if loaded.scene.triaxial.is_some() {
                print_triaxial(&hydem::study::run::run_triaxial(&loaded, &opts)?, &out);
            } else {
                print_plain(&hydem::study::run::run_scene(&loaded, &opts)?, &out);
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Resume { dir, threads, quiet } => {
            match hydem::study::run::resume(&dir, threads as usize, quiet)? {
                hydem::study::run::Resumed::Plain(s) => print_plain(&s, &dir),
                hydem::study::run::Resumed::Triaxial(t) => print_triaxial(&t, &dir),
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Stability { out, threads, only } => {
            use rayon::prelude::*;
            let cases: Vec<_> = hydem::harness::stability::cases()
                .into_iter()
                .filter(|c| only.as_ref().is_none_or(|o| c.name.contains(o.as_str())))
                .collect();
            if cases.is_empty() {
                bail!("--only: no case name contains the text given");
            }
            let t0 = std::time::Instant::now();
            let rows = hydem::study::run::with_threads(threads as usize, || {
                cases
                    .par_iter()
                    .map(hydem::harness::stability::run_case)
                    .collect::<Result<Vec<_>, String>>()
            })?
            .map_err(|e| anyhow::anyhow!("stability: {e}"))?;
            let table = hydem::harness::stability::table(&rows);
            print!("{table}");
            std::fs::create_dir_all(&out)?;
            let md = format!(
                "# Stability suite\n\n`hydem stability` (hydem {}), {} cases in {:.0} s wall.\n\n{table}",
                env!("CARGO_PKG_VERSION"),
                rows.len(),
                t0.elapsed().as_secs_f64()
            );
            std::fs::write(out.join("stability.md"), md)?;
            std::fs::write(out.join("stability.json"), serde_json::to_string_pretty(&rows)? + "\n")?;
            println!(
                "{} cases in {:.0} s; table in {}",
                rows.len(),
                t0.elapsed().as_secs_f64(),
                out.join("stability.md").display()
            );
            Ok(ExitCode::SUCCESS)
        }
        Command::Verify { threads, codes, out } => {
            let mut refs = Vec::new();
            for c in &codes {
                match (c.as_str(), hydem::harness::deck::Code::parse(c)) {
                    ("rust", _) => {}
                    (_, Some(code)) => refs.push(code),
                    _ => bail!("--codes: unknown code `{c}` (allowed: rust, yade, liggghts)"),
                }
            }
            if !refs.is_empty() {
                let rows = hydem::study::run::with_threads(threads as usize, || {
                    hydem::harness::verify::cross::run(&refs, &out, 600.0)
                })??;
                print!("{}", hydem::harness::verify::cross::table(&rows));
                let json = out.join("verify.json");
                std::fs::write(&json, serde_json::to_string_pretty(&rows)? + "\n")?;
                let failed = rows.iter().filter(|r| !r.pass()).count();
                if failed > 0 {
                    eprintln!("{failed} of {} rows outside tolerance in some code", rows.len());
                    return Ok(ExitCode::from(1));
                }
                println!(
                    "all {} rows within tolerance in every code; decks and logs in {}",
                    rows.len(),
                    out.display()
                );
                return Ok(ExitCode::SUCCESS);
            }
            let rows = hydem::study::run::with_threads(threads as usize, hydem::harness::verify::run_all)?;
            print!("{}", hydem::harness::verify::table(&rows));
            let failed = rows.iter().filter(|r| !r.pass()).count();
            if failed > 0 {
                eprintln!("{failed} of {} checks failed", rows.len());
                return Ok(ExitCode::from(1));
            }
            println!("all {} checks within tolerance", rows.len());
            Ok(ExitCode::SUCCESS)
        }
        Command::Csl { runs, out } => {
            let report = hydem::record::csl::csl(&runs, &out)?;
            let f = &report.fit;
            println!(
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
                         {} that the fidelity study's criterion chose (docs/fidelity.md), beside them.",
                        presets::PAPER_READING
                    );
                    print_lines(
                        std::iter::once(head)
                            .chain(presets::PRESETS.iter().map(|p| format!("{:<24} {}", p.name, p.about))),
                    );
                }
                SceneAction::Show { name } => match presets::find(&name) {
                    Some(p) => print!("{}", p.toml),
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
        } => {
            let loaded = resolve(&scene)?;
            let (deck, p, _) = hydem::harness::deck::reference::write_deck(
                code.into(),
                &loaded,
                &out,
                prepared.as_deref(),
                threads as usize,
            )?;
            println!(
                "{} deck of {} ({} grains, porosity {:.4}) written to {}: {}",
                deck.code,
                p.scene,
                p.count,
                p.porosity,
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
                },
        } => {
            if !(timeout.is_finite() && timeout > 0.0) {
                bail!("--timeout = {timeout}: must be a number of seconds > 0");
            }
            let loaded = resolve(&scene)?;
            let s = hydem::harness::deck::reference::run(
                code.into(),
                &loaded,
                &out,
                prepared.as_deref(),
                threads as usize,
                timeout,
            )?;
            let m = s.metrics.as_ref();
            println!(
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
        Command::SideBySide { runs, step, out } => {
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
            let n = hydem::harness::deck::convert::side_by_side(&runs, step, &out)?;
            println!("{n} rows of {} runs written to {}", runs.len(), out.display());
            Ok(ExitCode::SUCCESS)
        }
        Command::Compare {
            scenes,
            codes,
            runs,
            tolerances,
            print_tolerances,
            replicas,
            perturbation,
            replica_seeds,
            jobs,
            timeout,
            out,
        } => {
            use hydem::harness::compare::{self, Solver};
            if print_tolerances {
                print!("{}", compare::tolerances::DEFAULT_TEXT);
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
            for c in &codes {
                let s = Solver::parse(c)
                    .ok_or_else(|| anyhow::anyhow!("--codes: unknown code {c:?} (allowed: rust, yade, liggghts)"))?;
                if !solvers.contains(&s) {
                    solvers.push(s);
                }
            }
            if !scenes.is_empty() && !solvers.contains(&Solver::Rust) {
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
                loaded.push(l);
            }
            let log = |m: &str| eprintln!("hydem compare: {m}");
            let _lock =
                hydem::study::run::outdir::DirLock::acquire(&out, &std::env::args().collect::<Vec<_>>().join(" "))?;
            let plan = compare::Plan {
                scenes: loaded,
                solvers,
                replicas: replicas as usize,
                perturbation,
                seeds: replica_seeds,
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
            let cmp = compare::judge_runs(records, tol, problems);
            let meta = compare::report::Meta {
                hydem: env!("CARGO_PKG_VERSION").into(),
                command: std::env::args().collect::<Vec<_>>().join(" "),
                date: hydem::record::clock::now_utc(),
                replicas: (!plan.scenes.is_empty())
                    .then_some((plan.replicas, if replica_seeds { 0.0 } else { perturbation })),
                seeds: plan
                    .scenes
                    .iter()
                    .filter_map(|l| Some((l.scene.name.clone()?, l.scene.triaxial.as_ref()?.seed)))
                    .collect(),
            };
            let files = compare::report::write(&cmp, &meta, &out)?;
            for f in compare::report::failures(&cmp) {
                eprintln!("hydem compare: FAIL {f}");
            }
            for p in &cmp.problems {
                eprintln!("hydem compare: could not run or compute {}: {}", p.what, p.why);
            }
            println!(
                "{} checks, {} failed, {} problems; report: {}",
                cmp.checks.len(),
                cmp.checks.iter().filter(|c| !c.pass).count(),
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
            use hydem::harness::compare::{self, Solver};
            if !(timeout.is_finite() && timeout > 0.0) {
                bail!("--timeout = {timeout}: must be a positive number of seconds");
            }
            let mut solvers = vec![Solver::Rust];
            for c in &codes {
                let s = Solver::parse(c)
                    .ok_or_else(|| anyhow::anyhow!("--codes: unknown code {c:?} (allowed: rust, yade, liggghts)"))?;
                if !solvers.contains(&s) {
                    solvers.push(s);
                }
            }
            let loaded = resolve(&scene)?;
            if loaded.scene.triaxial.is_none() {
                bail!("{scene}: not a triaxial scene (no [triaxial] section)");
            }
            let log = |m: &str| eprintln!("hydem sweep: {m}");
            let _lock =
                hydem::study::run::outdir::DirLock::acquire(&out, &std::env::args().collect::<Vec<_>>().join(" "))?;
            let settings = compare::sweep::default_settings();
            let smooth = compare::Tolerances::default().smooth_window;
            let how = compare::sweep::How {
                jobs: jobs as usize,
                timeout_s: timeout,
                smooth_window: smooth,
            };
            let sw = compare::sweep::run(&loaded, &settings, &solvers, &out, &how, &log);
            compare::sweep::write(&sw, &out)?;
            print!("{}", compare::sweep::markdown(&sw));
            Ok(ExitCode::from(if sw.problems.is_empty() { 0 } else { 2 }))
        }
        Command::Check { scene, threads } => {
            let loaded = resolve(&scene)?;
            let c = hydem::study::run::check(&loaded, threads as usize)?;
            if c.walls > 0 || c.refusal.is_none() {
                println!(
                    "ok: {} particles, {} walls, law {}, dt {:.3e} s (critical {:.3e} s)",
                    c.particles, c.walls, c.law, c.dt[0], c.dt[1]
                );
            }
            println!("estimate: {}", c.estimate.line());
            for w in &c.warnings {
                println!("warning: {w}");
            }
            if let Some(why) = &c.refusal {
                println!("a run would be refused: it {why}; `hydem run --force` runs it anyway");
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// Print `lines` to stdout, stopping quietly when the reader has gone (`| head`).
fn print_lines(lines: impl Iterator<Item = String>) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    for l in lines {
        if writeln!(out, "{l}").is_err() {
            return;
        }
    }
}

fn main() -> ExitCode {
    match real_main() {
        Ok(code) => code,
        Err(e) => {
            // One line, no backtrace.
            let msg = format!("{e:#}").replace('\n', " ");
            eprintln!("hydem: error: {msg}");
            ExitCode::from(2)
        }
    }
}

/// The one-line result of a triaxial run.
fn print_triaxial(t: &hydem::study::run::TriaxialSummary, out: &std::path::Path) {
    let m = t.metrics.as_ref();
    println!(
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
}

/// The one-line result of a plain run.
fn print_plain(s: &hydem::study::run::Summary, out: &std::path::Path) {
    println!(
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
}
