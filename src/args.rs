//! The command line, as clap reads it: every command, its options and their ranges.

use super::*;
use hydem::record::code::Code;

#[derive(Parser)]
#[command(
    name = "hydem",
    version,
    about = "Discrete element solver for granular soils and hydrate-bearing sands, with cross-code verification against YADE and LIGGGHTS"
)]
pub(super) struct Cli {
    #[command(subcommand)]
    pub(super) command: Command,
}

#[derive(Subcommand)]
pub(super) enum PaperAction {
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

/// A stage a triaxial run can stop after (`hydem run --stop-after`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub(super) enum StopAfter {
    /// The preparation (radius expansion).
    Prepare,
    /// The hydrate stage (placed and bonded).
    Hydrate,
}

#[derive(Subcommand)]
pub(super) enum Command {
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
        /// prepared.csv) instead of preparing one, as the reference decks do; from a
        /// hydrated start point (hydrated.json, of `--stop-after hydrate`) the run
        /// shears it at once.
        #[arg(long, value_name = "RUN_DIR")]
        prepared: Option<PathBuf>,
        /// Triaxial scenes: stop after this stage and write its start point for the next
        /// (prepare: prepared.csv and prepared.json; hydrate: hydrated.json, the bonded
        /// specimen at rest that the YADE deck and `--prepared` start from).
        #[arg(long, value_name = "STAGE")]
        stop_after: Option<StopAfter>,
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
        /// Replace the results of an earlier invocation in OUT (refused otherwise).
        #[arg(long)]
        force: bool,
    },
    /// Run the elementary verification tests and print the table.
    Verify {
        /// Worker threads (0: one per core; at most 256).
        #[arg(short = 'j', long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(0..=256))]
        threads: u16,
        /// Codes to run the two-body checks in, comma-separated (rust, yade, liggghts);
        /// with a reference code, one table of all of them.
        #[arg(long, value_delimiter = ',', default_value = "rust")]
        codes: Vec<Code>,
        /// Folder for the reference codes' decks, outputs and logs.
        #[arg(short, long, default_value = "hydem-verify")]
        out: PathBuf,
        /// Replace the results of an earlier invocation in OUT (refused otherwise).
        #[arg(long)]
        force: bool,
    },
    /// Fit the critical-state line (p'-q and e-log p') over finished triaxial runs.
    Csl {
        /// Run directories (each with summary.json).
        #[arg(required = true)]
        runs: Vec<PathBuf>,
        /// Output directory for csl.json, csl.md and the plots.
        #[arg(short, long, default_value = "hydem-csl")]
        out: PathBuf,
        /// Replace the results of an earlier invocation in OUT (refused otherwise).
        #[arg(long)]
        force: bool,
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
        /// Estimate, before running, each case's steps and wall time and the whole
        /// matrix's on `--jobs` workers here and in core-hours (the Slurm array); writes
        /// estimate.md and estimate.json into the output directory, runs nothing.
        #[arg(long, conflicts_with_all = ["list", "emit_slurm"])]
        estimate: bool,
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
        /// fixed-rate, viscous-B, loose-cfX, loose-gfX, dense-cfX, rolling-X, hertz-E, nu-X; literal for
        /// none). Default: the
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
        #[arg(value_parser = reference_code)]
        code: Code,
        /// Preset name or path to a scene file.
        scene: String,
        /// Output directory.
        #[arg(short, long, default_value = "hydem-deck")]
        out: PathBuf,
        /// Replace the results of an earlier invocation in OUT (refused otherwise).
        #[arg(long)]
        force: bool,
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
        /// Replace an existing output file (never one of the runs' own files).
        #[arg(long)]
        force: bool,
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
        codes: Vec<Code>,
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
        /// Replicas per code and scene: replica k is the scene with its seed + k, a
        /// specimen of its own prepared by the Rust solver and run by every code (the
        /// checks pair the codes' runs of each specimen).
        #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u16).range(1..=100))]
        replicas: u16,
        /// Replicas of one scene, overriding --replicas for it: NAME=COUNT (repeatable),
        /// e.g. where a run costs more or its checks need more.
        #[arg(long, value_name = "SCENE=COUNT")]
        replicas_for: Vec<String>,
        /// Replicas as copies of one specimen instead, replica k >= 1 with every grain
        /// centre moved by up to --perturbation: they sample the chaos of one specimen's
        /// trajectory, not the specimen's variability (checks unpaired).
        #[arg(long)]
        perturbed: bool,
        /// Largest move of a grain centre per coordinate in a perturbed replica, m (0, 1e-6].
        #[arg(long, default_value_t = 1e-12)]
        perturbation: f64,
        /// Replicas from seeds (the default; kept for old command lines).
        #[arg(long, hide = true, conflicts_with = "perturbed")]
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
        codes: Vec<Code>,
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

/// A reference code on the command line (`yade` or `liggghts`): the native solver
/// runs no deck.
fn reference_code(s: &str) -> Result<Code, String> {
    match Code::parse(s) {
        Some(c) if c.reference().is_some() => Ok(c),
        Some(_) => Err(format!("`{s}` runs no deck; a reference code: yade or liggghts")),
        None => Err(format!("unknown code `{s}` (allowed: yade, liggghts)")),
    }
}

#[derive(Subcommand)]
pub(super) enum ReferenceAction {
    /// Write the deck, run the code with a timeout, and convert its output into
    /// series.csv and summary.json (the columns of a Rust run).
    Run {
        /// yade or liggghts.
        #[arg(value_parser = reference_code)]
        code: Code,
        /// Preset name or path to a scene file.
        scene: String,
        /// Output directory.
        #[arg(short, long, default_value = "hydem-reference")]
        out: PathBuf,
        /// Replace the results of an earlier invocation in OUT (refused otherwise).
        #[arg(long)]
        force: bool,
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
pub(super) enum SceneAction {
    /// List the embedded scenes.
    List,
    /// Print an embedded scene's TOML.
    Show {
        /// Preset name.
        name: String,
    },
}
