//! Running a scene to its end: the step loop, `series.csv` and `summary.json`;
//! checkpoints and `resume` ([`crate::study::run::checkpoint`]).

pub use crate::record::summary::Summary;
pub mod checkpoint;
pub mod estimate;
pub mod outdir;
mod triaxial;
pub use triaxial::{Phase, TriaxialProgress};

use crate::compile::build::build_engine;
use crate::compile::build::EngineError;
use crate::compile::scene::LoadedScene;
use crate::record::series::SeriesWriter;
use crate::solver::engine::Engine;
use crate::solver::world::WallShape;

use serde::Serialize;
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use std::time::Instant;

mod checks;
mod records;
pub use checks::*;
pub use records::*;

/// Errors of a run. Each renders as one line.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Building the engine failed.
    #[error(transparent)]
    Engine(#[from] EngineError),
    /// Writing output failed.
    #[error("cannot write {path}: {err}")]
    Io {
        /// File.
        path: String,
        /// OS error.
        err: std::io::Error,
    },
    /// A prepared specimen (`prepared.json` and `prepared.csv`) could not be read.
    #[error("prepared specimen in {dir}: {msg}")]
    Prepared {
        /// Directory.
        dir: String,
        /// Cause.
        msg: String,
    },
    /// A guard stopped the run (see [`crate::solver::guard`]).
    #[error(
        "{0}; the run stopped: the rows written so far are kept, the state at that step is in checkpoint-final.bin"
    )]
    Guard(crate::solver::guard::Trip),
    /// A checkpoint could not be used.
    #[error(transparent)]
    Checkpoint(#[from] crate::study::run::checkpoint::CheckpointError),
    /// The output directory cannot be used.
    #[error(transparent)]
    OutDir(#[from] outdir::OutDirError),
    /// The estimate made before the run refuses it.
    #[error("the run is refused: it {why} (estimate: {estimate}); pass --force to run it anyway")]
    Refused {
        /// Why.
        why: String,
        /// The estimate, one line.
        estimate: String,
    },
    /// The thread pool could not be built.
    #[error("cannot start {threads} threads: {msg}")]
    Threads {
        /// Requested count.
        threads: usize,
        /// Why.
        msg: String,
    },
}

impl RunError {
    /// A guard's trip with the setting that likely caused it, where one can be found
    /// ([`checks::likely_cause`]); any other error as it is.
    pub fn explained(self, scene: &crate::compile::scene::Scene) -> RunError {
        match self {
            RunError::Guard(mut trip) if trip.cause.is_none() => {
                trip.cause = checks::likely_cause(scene, &trip);
                RunError::Guard(trip)
            }
            e => e,
        }
    }
}

impl From<crate::solver::engine::Invalid> for RunError {
    fn from(e: crate::solver::engine::Invalid) -> Self {
        RunError::Engine(e.into())
    }
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> RunError + '_ {
    move |err| RunError::Io {
        path: path.display().to_string(),
        err,
    }
}

/// How to run.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Output directory (created).
    pub out_dir: PathBuf,
    /// Worker threads; 0 = one per core.
    pub threads: usize,
    /// No progress output.
    pub quiet: bool,
    /// Write a ParaView snapshot (particles and contact network) every N steps.
    pub vtk_every: Option<u64>,
    /// Start a triaxial run from this prepared specimen (a directory with `prepared.json`
    /// and `prepared.csv`, as a preparation writes them) instead of preparing one: the
    /// grains at rest, the walls where the preparation left them, as the other codes'
    /// decks start. The scene may differ from the one it was prepared with (another time
    /// step, rate or damping); the grain count and the specimen's material must fit.
    pub prepared: Option<PathBuf>,
    /// Write `checkpoint.bin` every N steps (see [`crate::study::run::checkpoint`]).
    pub checkpoint_every: Option<u64>,
    /// Replace the results of an earlier run in `out_dir` (else such a directory is
    /// refused; see [`outdir`]).
    pub replace: bool,
    /// Run even when the estimate says the run needs more memory than is available or
    /// more than [`estimate::MAX_STEPS`] steps.
    pub force: bool,
    /// Triaxial scenes with hydrate: stop once the hydrate is placed and bonded and write
    /// the hydrated start point (`hydrated.json`, see [`crate::record::hydrated`]).
    pub stop_after_hydrate: bool,
}

impl RunOptions {
    /// A run made by a harness (compare, sweep, the power test, a reference run's
    /// preparation): quiet, on `threads` threads, replacing an earlier run's results in
    /// `out_dir` (the harness decides what is finished), from `prepared` when given.
    pub fn harness(out_dir: PathBuf, threads: usize, prepared: Option<PathBuf>) -> RunOptions {
        RunOptions {
            out_dir,
            threads,
            quiet: true,
            prepared,
            replace: true,
            ..RunOptions::default()
        }
    }
}

/// The run loop's state in a checkpoint.
#[derive(Clone, Debug, Serialize, serde::Deserialize)]
pub enum RunState {
    /// A plain scene: the next step of the loop, wall-clock seconds before.
    Plain {
        /// Next step of the loop.
        next: u64,
        /// Wall-clock seconds spent before this checkpoint.
        wall_before: f64,
    },
    /// A triaxial run.
    Triaxial(Box<TriaxialProgress>),
}

/// Writes a run's checkpoints.
struct Saver {
    dir: PathBuf,
    scene_text: String,
    base_dir: PathBuf,
    scene_hash: String,
    run_id: String,
    vtk_every: Option<u64>,
    schedule: crate::study::run::checkpoint::Schedule,
}

impl Saver {
    fn new(loaded: &LoadedScene, opts: &RunOptions, run_id: &str) -> Saver {
        Saver {
            dir: opts.out_dir.clone(),
            scene_text: loaded.scene.to_toml(),
            base_dir: std::path::absolute(&loaded.base_dir).unwrap_or_else(|_| loaded.base_dir.clone()),
            scene_hash: scene_hash(loaded),
            run_id: run_id.to_string(),
            vtk_every: opts.vtk_every,
            schedule: crate::study::run::checkpoint::Schedule {
                every: opts.checkpoint_every,
                last: 0,
            },
        }
    }

    /// Write checkpoint `name`; `files` are the output files (name, bytes written).
    fn save(
        &mut self,
        e: &dyn Engine,
        run: RunState,
        files: Vec<(String, u64)>,
        vtk_entries: Vec<(f64, String)>,
        name: &str,
        stopped: Option<String>,
    ) -> Result<(), RunError> {
        let marks = files
            .iter()
            .map(|(f, bytes)| crate::study::run::checkpoint::FileMark::of(&self.dir, f, *bytes))
            .collect::<std::io::Result<Vec<_>>>()
            .map_err(io_err(&self.dir))?;
        let cp = crate::study::run::checkpoint::Checkpoint {
            version: env!("CARGO_PKG_VERSION").to_string(),
            scene_text: self.scene_text.clone(),
            base_dir: self.base_dir.clone(),
            scene_hash: self.scene_hash.clone(),
            run_id: self.run_id.clone(),
            dir: std::path::absolute(&self.dir).unwrap_or_else(|_| self.dir.clone()),
            every: self.schedule.every.unwrap_or(0),
            vtk_every: self.vtk_every,
            vtk_entries,
            files: marks,
            run,
            engine: e.save_state(),
            stopped,
        };
        crate::study::run::checkpoint::write(&self.dir, name, &cp).map_err(io_err(&self.dir.join(name)))?;
        if name == crate::study::run::checkpoint::FILE {
            self.schedule.last = e.world().step;
        }
        Ok(())
    }
}

/// An output directory held by a run: locked for as long as this lives. A fresh run's
/// claim is not yet committed: dropped before the run writes its outputs (the scene
/// refused, the estimate over the limits), it removes the directory if the claim
/// created it.
pub(crate) struct Claim {
    lock: Option<outdir::DirLock>,
    dir: PathBuf,
    created: bool,
    committed: bool,
}

impl Claim {
    /// Lock `opts.out_dir` for a fresh run: refuse it when it holds an input of the run
    /// or (unless `opts.replace`) another run's results.
    fn fresh(loaded: &LoadedScene, opts: &RunOptions) -> Result<Claim, RunError> {
        let dir = &opts.out_dir;
        let created = !dir.exists();
        // The lock first (a contender is refused at once), this process's name in it
        // only once the directory is accepted (a refused run changes nothing).
        let lock = outdir::DirLock::acquire_silently(dir)?;
        let mut claim = Claim {
            lock: Some(lock),
            dir: dir.clone(),
            created,
            committed: false,
        };
        let mut inputs = Vec::new();
        if let Some(src) = &loaded.source {
            inputs.push((src.clone(), "the scene file".to_string()));
        }
        if let Some(p) = &loaded.scene.packing {
            inputs.push((loaded.base_dir.join(&p.file), "the scene's packing file".to_string()));
        }
        if let Some(prep) = &opts.prepared {
            for f in ["prepared.csv", "prepared.json", crate::record::hydrated::FILE] {
                inputs.push((prep.join(f), "the prepared specimen (--prepared)".to_string()));
            }
        }
        outdir::check_inputs(dir, &inputs)?;
        outdir::claim(dir, opts.replace)?;
        if let Some(l) = claim.lock.as_mut() {
            l.announce(&command_line())?;
        }
        Ok(claim)
    }

    /// Lock the directory of a run to resume (without writing into it yet: see
    /// [`Claim::announce`]).
    fn existing(dir: &Path) -> Result<Claim, RunError> {
        if !dir.is_dir() {
            return Err(RunError::Io {
                path: dir.display().to_string(),
                err: std::io::Error::new(std::io::ErrorKind::NotFound, "no such run directory"),
            });
        }
        let lock = outdir::DirLock::acquire_silently(dir)?;
        // A lock file this claim made goes again if the resume is refused.
        let created = lock.created_file;
        Ok(Claim {
            lock: Some(lock),
            dir: dir.to_path_buf(),
            created: false,
            committed: !created,
        })
    }

    /// Name this process in the lock file (the resume goes ahead).
    fn announce(&mut self) -> Result<(), RunError> {
        if let Some(l) = self.lock.as_mut() {
            l.announce(&command_line())?;
        }
        self.committed = true;
        Ok(())
    }

    /// The estimate of a fresh run, with the engine built: refuse it over the limits
    /// (unless `opts.force`), print it (unless quiet), then write `run.json` and commit
    /// the claim. Returns the run id.
    fn start(
        &mut self,
        loaded: &LoadedScene,
        opts: &RunOptions,
        mut est: estimate::Estimate,
        e: &dyn Engine,
    ) -> Result<String, RunError> {
        estimate::steps(&mut est, &loaded.scene, e);
        estimate::output(&mut est, &loaded.scene, opts.vtk_every);
        engine_checks(&loaded.scene, &est)?;
        if !opts.quiet {
            est.particle_steps_per_s = estimate::measure_rate();
        }
        if let (Some(why), false) = (est.refusal(), opts.force) {
            return Err(RunError::Refused {
                why,
                estimate: est.line(),
            });
        }
        if !opts.quiet {
            crate::note!("hydem: estimate: {}", est.line());
        }
        let name = loaded.scene.name.clone().unwrap_or_else(|| "unnamed".into());
        let record = outdir::RunRecord::new(&name, &scene_hash(loaded), Some(est));
        record.write(&self.dir)?;
        self.committed = true;
        Ok(record.run_id)
    }
}

impl Drop for Claim {
    fn drop(&mut self) {
        let lock = self.lock.take();
        if !self.committed {
            if let Some(l) = lock.as_ref().filter(|l| l.created_file) {
                let _ = std::fs::remove_file(l.path());
            }
            drop(lock);
            if self.created {
                let _ = std::fs::remove_dir(&self.dir);
            }
        }
    }
}

/// This process's command line, for the lock and the run record.
fn command_line() -> String {
    std::env::args().collect::<Vec<_>>().join(" ")
}

/// The memory check of a fresh run, before anything is built.
fn first_estimate(loaded: &LoadedScene, opts: &RunOptions) -> Result<estimate::Estimate, RunError> {
    let est = estimate::particles(loaded);
    count_checks(&loaded.scene, &est)?;
    if let (Some(why), false) = (est.refusal(), opts.force) {
        return Err(RunError::Refused {
            why,
            estimate: est.line(),
        });
    }
    Ok(est)
}

/// What `resume` finished.
#[derive(Debug)]
pub enum Resumed {
    /// A plain scene.
    Plain(Box<Summary>),
    /// A triaxial run.
    Triaxial(Box<TriaxialSummary>),
}

/// Continue the run in `dir` from its `checkpoint.bin` on `threads` threads (0: one per
/// core): the outputs are cut back to their lengths at the checkpoint and the run goes
/// on as if never interrupted.
pub fn resume(dir: &Path, threads: usize, quiet: bool) -> Result<Resumed, RunError> {
    let mut claim = Claim::existing(dir)?;
    let cp = crate::study::run::checkpoint::read(dir, crate::study::run::checkpoint::FILE)?;
    let bad = |msg: String| crate::study::run::checkpoint::CheckpointError {
        path: dir.join(crate::study::run::checkpoint::FILE).display().to_string(),
        msg,
    };
    if let Some(why) = &cp.stopped {
        return Err(bad(format!("a final checkpoint (the run stopped: {why}); not resumable")).into());
    }
    crate::study::run::checkpoint::verify(&cp, dir, crate::study::run::checkpoint::FILE)?;
    let scene = crate::compile::scene::parse(&cp.scene_text, "the checkpoint's scene").map_err(EngineError::from)?;
    crate::compile::scene::validate(&scene).map_err(EngineError::from)?;
    let loaded = LoadedScene {
        scene,
        base_dir: cp.base_dir.clone(),
        text: cp.scene_text.clone(),
        source: None,
    };
    if scene_hash(&loaded) != cp.scene_hash {
        return Err(bad("the scene's packing file changed since the run started".into()).into());
    }
    let opts = RunOptions {
        out_dir: dir.to_path_buf(),
        threads,
        quiet,
        vtk_every: cp.vtk_every,
        prepared: None,
        checkpoint_every: (cp.every > 0).then_some(cp.every),
        replace: false,
        force: true,
        stop_after_hydrate: false,
    };
    let series_bytes = cp
        .files
        .iter()
        .find(|f| f.name == "series.csv")
        .map(|f| f.bytes)
        .ok_or_else(|| bad("no series.csv length recorded".into()))?;
    let run_id = cp.run_id.clone();
    claim.announce()?;
    let out = with_threads(threads, || {
        let engine = crate::compile::build::restore_engine(&loaded.scene, &cp.engine).map_err(&bad)?;
        let checkpoint_step = engine.world().step;
        match cp.run {
            RunState::Plain { next, wall_before } => {
                let r = PlainResume {
                    engine,
                    next,
                    wall_before,
                    series_bytes,
                    vtk_entries: cp.vtk_entries,
                    checkpoint_step,
                    run_id,
                };
                run_inner(&loaded, &opts, Some(r)).map(|s| Resumed::Plain(Box::new(s)))
            }
            RunState::Triaxial(progress) => {
                let w = engine.world();
                progress.check(w.particles.len(), w.walls.len()).map_err(&bad)?;
                let r = triaxial::Resume {
                    engine,
                    progress: *progress,
                    series_bytes,
                    vtk_entries: cp.vtk_entries,
                    checkpoint_step,
                    run_id,
                };
                match triaxial::run(&loaded, &opts, false, Some(r))? {
                    Outcome::Done(s) => Ok(Resumed::Triaxial(s)),
                    Outcome::Prepared(_) | Outcome::Hydrated => {
                        unreachable!("a resumed run is past its preparation and runs to its end")
                    }
                }
            }
        }
    })?;
    drop(claim);
    out
}

/// Where a resumed plain run starts from.
struct PlainResume {
    engine: Box<dyn Engine>,
    next: u64,
    wall_before: f64,
    series_bytes: u64,
    vtk_entries: Vec<(f64, String)>,
    checkpoint_step: u64,
    run_id: String,
}

impl Summary {
    /// The figures of a finished run of `steps` steps that took `wall` seconds; call
    /// after `compute_forces` so the contact counts are current.
    pub fn of(e: &dyn Engine, loaded: &LoadedScene, steps: u64, wall: f64) -> Summary {
        let n = e.world().particles.len();
        let (pp, pw) = e.contact_count();
        let mem = e.memory_bytes();
        Summary {
            version: env!("CARGO_PKG_VERSION").to_string(),
            scene: loaded.scene.name.clone().unwrap_or_else(|| "unnamed".into()),
            scene_hash: scene_hash(loaded),
            law: e.law_name().to_string(),
            steps,
            dt: e.world().dt,
            dt_critical: e.critical_dt(),
            time: e.world().time,
            particles: n,
            contacts: pp,
            wall_contacts: pw,
            neighbour_rebuilds: e.rebuilds(),
            threads: rayon::current_num_threads(),
            wall_time_s: wall,
            particle_steps_per_s: (n as f64 * steps as f64) / wall.max(1e-9),
            memory_bytes: mem,
            bytes_per_particle: mem as f64 / n.max(1) as f64,
            energies: e.energies(),
            warnings: Vec::new(),
        }
    }
}

/// Column names of `series.csv` for an engine's walls.
pub fn series_header(e: &dyn Engine) -> Vec<String> {
    let mut h: Vec<String> = [
        "step",
        "time",
        "kinetic",
        "elastic",
        "potential",
        "dissipated",
        "external_work",
        "unbalanced",
        "contacts",
        "wall_contacts",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for w in &e.world().walls {
        for c in ["fx", "fy", "fz"] {
            h.push(format!("{}_{c}", w.name));
        }
        match w.shape {
            WallShape::Plane { .. } => h.push(format!("{}_pos", w.name)),
            WallShape::Cylinder { .. } => {
                h.push(format!("{}_fr", w.name));
                h.push(format!("{}_radius", w.name));
            }
        }
        h.push(format!("{}_n", w.name));
    }
    h
}

/// One row of `series.csv`; call between `compute_forces` and `advance`.
pub fn series_row(e: &dyn Engine) -> Vec<f64> {
    let w = e.world();
    let en = e.energies();
    let (pp, pw) = e.contact_count();
    let mut r = vec![
        w.step as f64,
        w.time,
        en.kinetic,
        en.elastic,
        en.potential,
        en.dissipated,
        en.external_work,
        e.unbalanced_force_ratio(),
        pp as f64,
        pw as f64,
    ];
    for wall in &w.walls {
        r.extend_from_slice(&[wall.force.x, wall.force.y, wall.force.z]);
        match &wall.shape {
            WallShape::Plane { point, normal } => r.push(point.dot(normal)),
            WallShape::Cylinder { radius, .. } => {
                r.push(wall.radial_force);
                r.push(*radius);
            }
        }
        r.push(wall.contacts as f64);
    }
    r
}

/// Run a pool of `threads` workers (0: one per core) and call `f` inside it.
pub fn with_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> Result<T, RunError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| RunError::Threads {
            threads,
            msg: e.to_string(),
        })?;
    Ok(pool.install(f))
}

/// Run a scene for its duration, writing `series.csv` as it goes and `summary.json`
/// at the end.
pub fn run_scene(loaded: &LoadedScene, opts: &RunOptions) -> Result<Summary, RunError> {
    with_threads(opts.threads, || run_inner(loaded, opts, None))?
}

fn run_inner(loaded: &LoadedScene, opts: &RunOptions, resume: Option<PlainResume>) -> Result<Summary, RunError> {
    run_plain(loaded, opts, resume).map_err(|e| e.explained(&loaded.scene))
}

fn run_plain(loaded: &LoadedScene, opts: &RunOptions, resume: Option<PlainResume>) -> Result<Summary, RunError> {
    let scene = &loaded.scene;
    let series_path = opts.out_dir.join("series.csv");
    // A fresh run holds its directory here; a resumed one holds it in `resume`.
    let mut claim = None;
    let (mut e, mut series, mut vtk, first, wall_before, mut saver) = match resume {
        Some(r) => {
            let mut saver = Saver::new(loaded, opts, &r.run_id);
            saver.schedule.last = r.checkpoint_step;
            let columns = series_header(r.engine.as_ref()).len();
            let series = SeriesWriter::resume(&series_path, columns, r.series_bytes).map_err(io_err(&series_path))?;
            let vtk = match opts.vtk_every {
                Some(_) => Some(
                    crate::record::vtk::VtkWriter::resume(&opts.out_dir, r.vtk_entries)
                        .map_err(io_err(&opts.out_dir))?,
                ),
                None => None,
            };
            (r.engine, series, vtk, r.next, r.wall_before, saver)
        }
        None => {
            let c = claim.insert(Claim::fresh(loaded, opts)?);
            let est = first_estimate(loaded, opts)?;
            // Compile before writing, so that a refused scene leaves no output behind.
            let e = build_engine(scene, &loaded.base_dir)?;
            let run_id = c.start(loaded, opts, est, e.as_ref())?;
            let series =
                SeriesWriter::create(&series_path, &series_header(e.as_ref())).map_err(io_err(&series_path))?;
            let vtk = match opts.vtk_every {
                Some(_) => Some(crate::record::vtk::VtkWriter::new(&opts.out_dir).map_err(io_err(&opts.out_dir))?),
                None => None,
            };
            (e, series, vtk, 0, 0.0, Saver::new(loaded, opts, &run_id))
        }
    };
    let dt = e.world().dt;
    let steps = (scene.simulation.duration / dt).round().max(1.0) as u64;
    let every = scene.simulation.output_interval;
    let t0 = Instant::now();
    let vtk_every = opts.vtk_every.unwrap_or(u64::MAX).max(1);
    for s in first..steps {
        if s > first && saver.schedule.due(e.world().step) {
            let run = RunState::Plain {
                next: s,
                wall_before: wall_before + t0.elapsed().as_secs_f64(),
            };
            let entries = vtk.as_ref().map(|v| v.entries().to_vec()).unwrap_or_default();
            let files = vec![("series.csv".to_string(), series.bytes())];
            saver.save(
                e.as_ref(),
                run,
                files,
                entries,
                crate::study::run::checkpoint::FILE,
                None,
            )?;
        }
        let output = s % every == 0;
        let snapshot = vtk.is_some() && s % vtk_every == 0;
        if output || snapshot {
            e.compute_forces();
            // The guards at every row and snapshot, before anything is written.
            guard_plain(
                e.as_ref(),
                scene,
                &mut saver,
                s,
                wall_before + t0.elapsed().as_secs_f64(),
                &series,
            )?;
            if output {
                series.row(&series_row(e.as_ref())).map_err(io_err(&series_path))?;
            }
            if let (true, Some(w)) = (snapshot, vtk.as_mut()) {
                w.snapshot(e.as_ref()).map_err(io_err(&opts.out_dir))?;
            }
            e.advance();
        } else {
            e.step();
        }
    }
    let wall = wall_before + t0.elapsed().as_secs_f64();
    e.compute_forces();
    // The final state is guarded as every row is: a run never ends on a state it
    // would have stopped at one row earlier.
    guard_plain(e.as_ref(), scene, &mut saver, steps, wall, &series)?;
    series.row(&series_row(e.as_ref())).map_err(io_err(&series_path))?;
    let mut summary = Summary::of(e.as_ref(), loaded, steps, wall);
    summary.warnings = crate::compile::scene::lint(scene);
    for w in &summary.warnings {
        crate::note!("hydem: warning: {w}");
    }
    let path = opts.out_dir.join("summary.json");
    let text = serde_json::to_string_pretty(&summary).unwrap_or_default();
    crate::atomic::write(&path, text + "\n").map_err(io_err(&path))?;
    // The run is complete: its checkpoint is of no further use.
    let _ = std::fs::remove_file(opts.out_dir.join(crate::study::run::checkpoint::FILE));
    Ok(summary)
}

/// The guards of a plain run at step `next`: on a trip, the state is saved to
/// `checkpoint-final.bin` and the run stops with the trip.
fn guard_plain(
    e: &dyn Engine,
    scene: &crate::compile::scene::Scene,
    saver: &mut Saver,
    next: u64,
    wall_before: f64,
    series: &SeriesWriter,
) -> Result<(), RunError> {
    let Err(trip) = crate::solver::guard::check(e, &scene.guards) else {
        return Ok(());
    };
    let run = RunState::Plain { next, wall_before };
    let files = vec![("series.csv".to_string(), series.bytes())];
    let msg = trip.to_string();
    saver.save(
        e,
        run,
        files,
        Vec::new(),
        crate::study::run::checkpoint::FINAL,
        Some(msg),
    )?;
    Err(RunError::Guard(trip))
}

/// Progress on stderr: a line rewritten in place on a terminal, plain log lines at
/// every tenth of a stage otherwise (CI logs, pipes).
pub struct Progress {
    tty: bool,
    quiet: bool,
    start: Instant,
    stage_start: Instant,
    last: Instant,
    last_tenth: i64,
}

impl Progress {
    /// A reporter; `quiet` prints nothing.
    pub fn new(quiet: bool) -> Self {
        use std::io::IsTerminal;
        let now = Instant::now();
        Progress {
            tty: std::io::stderr().is_terminal(),
            quiet,
            start: now,
            stage_start: now,
            last: now,
            last_tenth: -1,
        }
    }

    /// Report `stage` at `fraction` (0 to 1) of it, with a short `detail`.
    pub fn update(&mut self, stage: &str, fraction: f64, detail: &str) {
        if self.quiet {
            return;
        }
        let now = Instant::now();
        let f = fraction.clamp(0.0, 1.0);
        let elapsed = now.duration_since(self.start).as_secs_f64();
        let in_stage = now.duration_since(self.stage_start).as_secs_f64();
        let eta = if f > 0.0 && f < 1.0 {
            format!("ETA {:.0} s", in_stage * (1.0 - f) / f)
        } else {
            String::new()
        };
        if self.tty {
            if now.duration_since(self.last).as_secs_f64() < 0.2 && f < 1.0 {
                return;
            }
            self.last = now;
            let width = 30;
            let filled = (f * width as f64).round() as usize;
            crate::note_part!(
                "\r{stage:<12} [{}{}] {:>5.1}% {detail}  elapsed {elapsed:.0} s {eta}   ",
                "#".repeat(filled),
                "-".repeat(width - filled),
                100.0 * f
            );
            if f >= 1.0 {
                crate::note!();
            }
        } else {
            let tenth = (f * 10.0).floor() as i64;
            if tenth > self.last_tenth {
                self.last_tenth = tenth;
                crate::note!(
                    "hydem: {stage} {:.0}% {detail} (elapsed {elapsed:.1} s {eta})",
                    100.0 * f
                );
            }
        }
    }

    /// Start a new stage (plain mode: its tenths count from zero again).
    pub fn stage_done(&mut self) {
        self.last_tenth = -1;
        self.stage_start = Instant::now();
    }
}

enum Outcome {
    Prepared(Prepared),
    Done(Box<TriaxialSummary>),
    /// Stopped after the hydrate stage (`hydrated.json` written).
    Hydrated,
}
