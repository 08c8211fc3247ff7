//! The triaxial protocol as a resumable run: preparation, consolidation, [hydrate],
//! shear, [dissociation].
//!
//! The state a checkpoint needs beyond the engine's is [`TriaxialProgress`]: the phase,
//! the servo, the strain reference, the figures of the stages done, and the counters of
//! the loop in progress. Checkpoints are written at the top of the consolidation, shear
//! and dissociation loops (and at the start of each of these stages); preparation and
//! hydrate placement have none inside them: a run killed there resumes from the start
//! of that stage's successor's last checkpoint, or is rerun (both stages are
//! deterministic, so the result is the same).

use super::{
    io_err, scene_hash, triaxial_row, Claim, Outcome, Prepared, Progress, RunError, RunOptions, RunState, Saver,
};
use super::{BondCounts, DissociationSummary, TriaxialSummary, TRIAXIAL_COLUMNS};
use crate::compile::build::EngineError;
use crate::compile::scene::LoadedScene;
use crate::record::series::SeriesWriter;
use crate::solver::engine::Engine;
use crate::solver::guard::GuardCfg;
use crate::study::measure::{Reference, TriaxialState};
use crate::study::protocol::{self as pr, Servo, Stage};
use crate::V3;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

mod dissociation;
mod from_hydrated;
mod hydrate_stage;
mod prepare_stage;
use dissociation::*;
use from_hydrated::*;
use hydrate_stage::*;
use prepare_stage::*;

mod shear_stage;
use shear_stage::*;

/// The stage a checkpoint was written in (in run order).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Phase {
    /// Isotropic consolidation.
    Consolidate,
    /// Shear (the hydrate, if any, placed).
    Shear,
    /// Dissociation.
    Dissociate,
}

/// The triaxial run's own state in a checkpoint.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TriaxialProgress {
    /// Where the run is.
    pub phase: Phase,
    servo: Servo,
    reference: Reference,
    growth_held: u64,
    porosity_prepared: f64,
    prepared_walls: [f64; 2],
    consolidation_limit: u64,
    porosity_consolidated: f64,
    porosity_interior: f64,
    consolidated: [f64; 2],
    stage_steps: [u64; 3],
    /// Wall-clock seconds of each stage (see `TriaxialSummary::stage_wall_s`).
    #[serde(default)]
    stage_wall_s: [f64; 3],
    hydrate: Option<crate::study::protocol::hydrate::HydrateSummary>,
    shear: Option<ShearLoop>,
    dissociation: Option<DissociationLoop>,
    /// Wall-clock seconds spent before this checkpoint.
    pub wall_before: f64,
    breaks_written: usize,
    breaks_bytes: u64,
    /// Warnings so far (see `Summary::warnings`).
    warnings: Vec<String>,
    /// The run started from a hydrated start point: no consolidation, no hydrate stage.
    #[serde(default)]
    from_hydrated: bool,
    /// Largest overlap over the smaller radius at any guard check so far.
    #[serde(default)]
    max_overlap: f64,
}

impl TriaxialProgress {
    /// The progress of a run that has done nothing yet: in consolidation, with this servo
    /// and strain reference.
    fn fresh(servo: Servo, reference: Reference) -> TriaxialProgress {
        TriaxialProgress {
            phase: Phase::Consolidate,
            servo,
            reference,
            growth_held: 0,
            porosity_prepared: f64::NAN,
            prepared_walls: [f64::NAN; 2],
            consolidation_limit: 0,
            porosity_consolidated: f64::NAN,
            porosity_interior: f64::NAN,
            consolidated: [f64::NAN; 2],
            stage_steps: [0; 3],
            stage_wall_s: [0.0; 3],
            hydrate: None,
            shear: None,
            dissociation: None,
            wall_before: 0.0,
            breaks_written: 0,
            breaks_bytes: 0,
            warnings: Vec::new(),
            from_hydrated: false,
            max_overlap: 0.0,
        }
    }

    /// Whether a checkpoint's progress fits its engine state (`particles`, `walls`):
    /// the loops it is in have their counters, the walls are the protocol's three.
    pub(super) fn check(&self, particles: usize, walls: usize) -> Result<(), String> {
        let loops = match self.phase {
            Phase::Consolidate => true,
            Phase::Shear => self.shear.is_some(),
            Phase::Dissociate => {
                self.shear.is_some()
                    && self
                        .dissociation
                        .as_ref()
                        .is_some_and(|d| d.full.iter().all(|&(i, _)| d.removed || i < particles))
            }
        };
        if !loops || walls != 3 {
            return Err(format!(
                "triaxial progress inconsistent with its state (phase {:?}, {walls} walls)",
                self.phase
            ));
        }
        Ok(())
    }
}

/// Counters of the shear loop.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct ShearLoop {
    rate: f64,
    inertial_number: f64,
    v_platen: f64,
    steps_per_output: u64,
    broken_seen: usize,
    shear_start: u64,
    /// The run's wall-clock seconds when the shear started.
    #[serde(default)]
    wall_start: f64,
    curve: crate::record::analysis::Curve,
    /// The interior void ratio of every shear row (see `measure::interior_void_ratio`).
    e_interior: Vec<f64>,
}

/// Counters of the dissociation loop.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct DissociationLoop {
    start: TriaxialState,
    targets: [f64; 2],
    full: Vec<(usize, f64)>,
    t0: f64,
    step0: u64,
    removed: bool,
    last: TriaxialState,
    broken_seen: usize,
}

/// Where a resumed run starts from.
pub(super) struct Resume {
    pub engine: Box<dyn Engine>,
    pub progress: TriaxialProgress,
    pub series_bytes: u64,
    pub vtk_entries: Vec<(f64, String)>,
    pub checkpoint_step: u64,
    pub run_id: String,
}

/// Everything the stages share.
struct Ctx {
    e: Box<dyn Engine>,
    series: SeriesWriter,
    series_path: PathBuf,
    breaks: BreakLog,
    vtk: Option<crate::record::vtk::VtkWriter>,
    vtk_every: u64,
    saver: Saver,
    progress: Progress,
    guards: GuardCfg,
    prog: TriaxialProgress,
    started: Instant,
    /// Stop once the hydrate is bonded and write the start point (`--stop-after hydrate`).
    stop_after_hydrate: bool,
}

/// Check the guards, then write a row of the current state (forces computed).
fn guarded_row(
    series: &mut SeriesWriter,
    series_path: &Path,
    guards: &GuardCfg,
    stage: Stage,
    e: &dyn Engine,
    reference: &Reference,
    max_overlap: &mut f64,
) -> Result<Vec<f64>, RunError> {
    let overlap = crate::solver::guard::check(e, guards).map_err(RunError::Guard)?;
    *max_overlap = max_overlap.max(overlap);
    let row = triaxial_row(stage, e, reference);
    series.row(&row).map_err(io_err(series_path))?;
    Ok(row)
}

impl Ctx {
    /// Wall-clock seconds of the run so far, over its resumes.
    fn wall_now(&self) -> f64 {
        self.prog.wall_before + self.started.elapsed().as_secs_f64()
    }

    fn row(&mut self, stage: Stage) -> Result<Vec<f64>, RunError> {
        guarded_row(
            &mut self.series,
            &self.series_path,
            &self.guards,
            stage,
            self.e.as_ref(),
            &self.prog.reference,
            &mut self.prog.max_overlap,
        )
    }

    /// Write `name` with the state as it is now.
    fn checkpoint(&mut self, name: &str, stopped: Option<String>) -> Result<(), RunError> {
        self.prog.wall_before += self.started.elapsed().as_secs_f64();
        self.started = Instant::now();
        self.prog.breaks_written = self.breaks.written;
        self.prog.breaks_bytes = self.breaks.bytes;
        let run = RunState::Triaxial(Box::new(self.prog.clone()));
        let entries = self.vtk.as_ref().map(|v| v.entries().to_vec()).unwrap_or_default();
        let mut files = vec![("series.csv".to_string(), self.series.bytes())];
        if self.breaks.bytes > 0 {
            files.push(("breaks.csv".to_string(), self.breaks.bytes));
        }
        self.saver.save(self.e.as_ref(), run, files, entries, name, stopped)
    }

    /// A checkpoint at the start of a stage, when the run writes checkpoints at all.
    fn checkpoint_at_stage_start(&mut self) -> Result<(), RunError> {
        if self.saver.schedule.every.is_some() {
            self.checkpoint(crate::study::run::checkpoint::FILE, None)?;
        }
        Ok(())
    }

    fn checkpoint_if_due(&mut self) -> Result<(), RunError> {
        if self.saver.schedule.due(self.e.world().step) {
            self.checkpoint(crate::study::run::checkpoint::FILE, None)?;
        }
        Ok(())
    }
}

/// Run (or resume) the triaxial protocol of a scene.
pub(super) fn run(
    loaded: &LoadedScene,
    opts: &RunOptions,
    prepare_only: bool,
    resume: Option<Resume>,
) -> Result<Outcome, RunError> {
    run_stages(loaded, opts, prepare_only, resume).map_err(|e| e.explained(&loaded.scene))
}

fn run_stages(
    loaded: &LoadedScene,
    opts: &RunOptions,
    prepare_only: bool,
    resume: Option<Resume>,
) -> Result<Outcome, RunError> {
    let scene = &loaded.scene;
    let Some(t) = scene.triaxial.clone() else {
        return Err(RunError::Engine(
            crate::compile::scene::invalid("triaxial", "absent", "a [triaxial] section").into(),
        ));
    };
    let servo = Servo {
        alpha: t.servo_gain,
        gain: t.servo_velocity_gain,
        k_contact: pr::wall_contact_stiffness(scene, &t).map_err(EngineError::from)?,
        max_velocity: t.servo_max_velocity,
        integral: t.servo_integral,
        interval: t.servo_interval,
        origin: 0,
        sums: [0.0; 2],
    };
    let series_path = opts.out_dir.join("series.csv");
    let vtk_every = opts.vtk_every.unwrap_or(u64::MAX).max(1);
    // A fresh run holds its directory here; a resumed one holds it in `resume`.
    let mut claim = None;
    let ctx = match resume {
        Some(r) => {
            let mut saver = Saver::new(loaded, opts, &r.run_id);
            saver.schedule.last = r.checkpoint_step;
            let series = SeriesWriter::resume(&series_path, TRIAXIAL_COLUMNS.len(), r.series_bytes)
                .map_err(io_err(&series_path))?;
            let breaks = BreakLog::resume(&opts.out_dir, r.progress.breaks_written, r.progress.breaks_bytes)?;
            let vtk = match opts.vtk_every {
                Some(_) => Some(
                    crate::record::vtk::VtkWriter::resume(&opts.out_dir, r.vtk_entries)
                        .map_err(io_err(&opts.out_dir))?,
                ),
                None => None,
            };
            Ctx {
                e: r.engine,
                series,
                series_path,
                breaks,
                vtk,
                vtk_every,
                saver,
                progress: Progress::new(opts.quiet),
                guards: scene.guards.clone(),
                prog: r.progress,
                started: Instant::now(),
                stop_after_hydrate: false,
            }
        }
        None => {
            let c = claim.insert(Claim::fresh(loaded, opts)?);
            let hydrated = match &opts.prepared {
                Some(dir) if crate::record::hydrated::HydratedStart::present(dir) => Some(
                    crate::record::hydrated::HydratedStart::read(dir).map_err(|msg| RunError::Prepared {
                        dir: dir.display().to_string(),
                        msg,
                    })?,
                ),
                _ => None,
            };
            if opts.stop_after_hydrate && !pr::hydrate::has_hydrate(scene) {
                return Err(RunError::Engine(
                    crate::compile::scene::invalid(
                        "--stop-after",
                        "hydrate",
                        "a scene with hydrate ([hydrate] with saturation > 0, or patchy)",
                    )
                    .into(),
                ));
            }
            if hydrated.is_some() && prepare_only {
                return Err(RunError::Engine(
                    crate::compile::scene::invalid(
                        "--stop-after",
                        "prepare",
                        "not with --prepared of a hydrated start point (it is past its preparation)",
                    )
                    .into(),
                ));
            }
            if hydrated.is_some() && opts.stop_after_hydrate {
                return Err(RunError::Engine(
                    crate::compile::scene::invalid(
                        "--stop-after",
                        "hydrate",
                        "not with --prepared of a hydrated start point (it is past its hydrate stage)",
                    )
                    .into(),
                ));
            }
            if let Some(start) = hydrated {
                return from_hydrated(loaded, opts, &t, servo, start, c);
            }
            let from_file = match &opts.prepared {
                Some(dir) => Some(super::read_prepared(dir)?),
                None => None,
            };
            let mut est = super::first_estimate(loaded, opts)?;
            if let Some((_, rows)) = &from_file {
                est.set_particles(rows.len());
            }
            let (e, full) = match &from_file {
                Some((p, rows)) => (pr::build_prepared(scene, &t, rows, p.height, p.radius)?, Vec::new()),
                None => pr::build(scene, &t)?,
            };
            let run_id = c.start(loaded, opts, est, e.as_ref())?;
            let saver = Saver::new(loaded, opts, &run_id);
            let header: Vec<String> = TRIAXIAL_COLUMNS.iter().map(|s| s.to_string()).collect();
            let series = SeriesWriter::create(&series_path, &header).map_err(io_err(&series_path))?;
            let vtk = match opts.vtk_every {
                Some(_) => Some(crate::record::vtk::VtkWriter::new(&opts.out_dir).map_err(io_err(&opts.out_dir))?),
                None => None,
            };
            let mut ctx = Ctx {
                e,
                series,
                series_path,
                breaks: BreakLog::create(&opts.out_dir),
                vtk,
                vtk_every,
                saver,
                progress: Progress::new(opts.quiet),
                guards: scene.guards.clone(),
                prog: TriaxialProgress::fresh(
                    servo,
                    Reference {
                        height0: t.height,
                        radius0: 0.5 * t.diameter,
                    },
                ),
                started: Instant::now(),
                stop_after_hydrate: opts.stop_after_hydrate,
            };
            for w in crate::compile::scene::lint(scene) {
                super::warn(&mut ctx.prog.warnings, w);
            }
            let done = guard_final(&mut ctx, |ctx| {
                let read = from_file.as_ref().map(|(_, rows)| rows.as_slice());
                prepare_stage(ctx, loaded, opts, &t, &full, read, prepare_only)
            })?;
            if let Some(p) = done {
                return Ok(Outcome::Prepared(p));
            }
            ctx
        }
    };
    finish(ctx, loaded, &t, opts, claim)
}

/// Run the stages left, then let go of the directory.
fn finish(
    mut ctx: Ctx,
    loaded: &LoadedScene,
    t: &crate::compile::scene::TriaxialCfg,
    opts: &RunOptions,
    claim: Option<Claim>,
) -> Result<Outcome, RunError> {
    let summary = guard_final(&mut ctx, |ctx| stages(ctx, loaded, t))?;
    // The run is complete (or stopped where it was asked to): its checkpoint is of no
    // further use.
    let _ = std::fs::remove_file(opts.out_dir.join(crate::study::run::checkpoint::FILE));
    drop(claim);
    Ok(match summary {
        Some(s) => Outcome::Done(Box::new(s)),
        None => Outcome::Hydrated,
    })
}

/// Run `f`; when a guard stops it, write the final checkpoint before passing the error
/// on.
fn guard_final<T>(ctx: &mut Ctx, f: impl FnOnce(&mut Ctx) -> Result<T, RunError>) -> Result<T, RunError> {
    let r = f(ctx);
    if let Err(RunError::Guard(trip)) = &r {
        let msg = trip.to_string();
        ctx.checkpoint(crate::study::run::checkpoint::FINAL, Some(msg))?;
    }
    r
}

/// Porosity inside a cylinder two mean grain diameters away from the cylindrical wall
/// and from each platen (the PFC practice of a measurement region clear of the wall
/// layers), of the specimen as it is; NaN when the specimen is too small to hold such a
/// region (radius or height left below one mean diameter).
fn interior_porosity(w: &crate::solver::engine::World) -> f64 {
    use crate::solver::world::WallShape;
    let p = &w.particles;
    let d = 2.0 * p.radius.iter().sum::<f64>() / p.len().max(1) as f64;
    let z = |k: usize| match &w.walls[k].shape {
        WallShape::Plane { point, .. } => point.z,
        WallShape::Cylinder { .. } => f64::NAN,
    };
    let (z0, z1) = (z(pr::BOTTOM) + 2.0 * d, z(pr::TOP) - 2.0 * d);
    let WallShape::Cylinder { center, radius, .. } = &w.walls[pr::CYLINDER].shape else {
        return f64::NAN;
    };
    let r = radius - 2.0 * d;
    if !(r >= d && z1 - z0 >= d) {
        return f64::NAN;
    }
    crate::study::measure::interior_porosity(p, *center, r, z0, z1)
}

/// Consolidation (from its start or a checkpoint in it), hydrate, shear, dissociation
/// and the summary.
fn stages(
    ctx: &mut Ctx,
    loaded: &LoadedScene,
    t: &crate::compile::scene::TriaxialCfg,
) -> Result<Option<TriaxialSummary>, RunError> {
    let scene = &loaded.scene;
    let mut dissociation = None;
    for stage in plan(scene) {
        if stage.phase() < ctx.prog.phase {
            continue; // done before the checkpoint this run resumed from
        }
        if ctx.prog.from_hydrated && matches!(stage, StageKind::Consolidate | StageKind::Hydrate) {
            continue; // the start point is past them
        }
        if stage.phase() > ctx.prog.phase {
            // A new phase: its entry, then a checkpoint a resumed run starts from.
            stage.enter(ctx, scene, t)?;
            ctx.prog.phase = stage.phase();
            ctx.checkpoint_at_stage_start()?;
        }
        if let Some(d) = stage.run(ctx, scene, t)? {
            dissociation = Some(d);
        }
        if stage == StageKind::Hydrate && ctx.stop_after_hydrate {
            return Ok(None); // the start point is written (hydrate_stage)
        }
    }

    let sh = ctx.prog.shear.clone().expect("the shear ran");
    let wall = ctx.wall_now();
    let (metrics, metrics_error) = match (
        &scene.dissociation,
        crate::record::analysis::metrics(&sh.curve, &Default::default()),
    ) {
        (Some(d), _) => (
            None,
            Some(format!(
                "a dissociation run: the shear stops at q = {} Pa (see dissociation)",
                d.deviatoric
            )),
        ),
        (None, Ok(m)) => (Some(m), None),
        (None, Err(err)) => (None, Some(err.to_string())),
    };
    let e = ctx.e.as_mut();
    ctx.breaks.flush(&e.world().bonds)?;
    e.compute_forces();
    let steps = e.world().step;
    let p = &ctx.prog;
    let mut run = super::Summary::of(e, loaded, steps, wall);
    run.warnings = p.warnings.clone();
    if let Some(w) = undefined_interior(&ctx.series_path) {
        crate::note!("hydem: warning: {w}");
        run.warnings.push(w);
    }
    let summary = TriaxialSummary {
        run,
        porosity_prepared: p.porosity_prepared,
        growth_held_steps: p.growth_held,
        prepared_walls: p.prepared_walls,
        porosity_consolidated: p.porosity_consolidated,
        porosity_interior_consolidated: p.porosity_interior,
        consolidated_stresses: p.consolidated,
        stage_steps: p.stage_steps,
        stage_wall_s: p.stage_wall_s,
        max_overlap: p.max_overlap,
        strain_rate: sh.rate,
        inertial_number: sh.inertial_number,
        e_cs_interior: mean_from(
            &sh.curve.eps_a,
            &sh.e_interior,
            crate::record::analysis::Options::default().cs_from,
        ),
        metrics,
        metrics_error,
        hydrate: p.hydrate.clone(),
        bonds: (!e.world().bonds.is_empty()).then(|| BondCounts::of(&e.world().bonds)),
        dissociation,
    };
    let out_dir = ctx.saver.dir.clone();
    let path = out_dir.join("summary.json");
    let text = serde_json::to_string_pretty(&summary).unwrap_or_default();
    crate::atomic::write(&path, text + "\n").map_err(io_err(&path))?;
    // Plots of the shear (q, e, eps_v against eps_a); a plotting failure does not lose
    // the run, it is reported.
    if let Err(err) = crate::record::plot::triaxial_plots(&out_dir) {
        crate::note!("hydem: warning: plots not written: {err}");
    }
    Ok(Some(summary))
}

/// A warning when `void_ratio_interior` is not a number in some rows of the series
/// (a specimen too small for the interior region: a radius and a height of at least
/// 1 + 2 x 2 mean diameters), by stage; `None` when every row has one.
fn undefined_interior(series: &Path) -> Option<String> {
    let text = std::fs::read_to_string(series).ok()?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next()?.split(',').collect();
    let col = header.iter().position(|h| *h == "void_ratio_interior")?;
    let stage = header.iter().position(|h| *h == "stage")?;
    let (mut rows, mut nan) = (0usize, std::collections::BTreeMap::<String, usize>::new());
    for l in lines {
        let v: Vec<&str> = l.split(',').collect();
        rows += 1;
        if v.get(col)
            .and_then(|x| x.parse::<f64>().ok())
            .is_none_or(|x| !x.is_finite())
        {
            let k = v
                .get(stage)
                .and_then(|x| Stage::of(x.parse::<f64>().ok()?))
                .map_or("?".into(), |s| format!("{s:?}").to_lowercase());
            *nan.entry(k).or_default() += 1;
        }
    }
    let total: usize = nan.values().sum();
    (total > 0).then(|| {
        let by: Vec<String> = nan.iter().map(|(k, n)| format!("{n} {k}")).collect();
        format!(
            "void_ratio_interior is not defined (NaN) in {total} of {rows} rows ({}): the specimen leaves no interior \
             region {MARGIN} mean diameters clear of the walls with a radius and height of one diameter; the \
             whole-specimen void_ratio is defined in every row",
            by.join(", "),
            MARGIN = crate::study::measure::MARGIN_DIAMETERS
        )
    })
}

/// What a cycle of a stage says: go on, done, or done by failure (dissociation).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Flow {
    /// Another cycle.
    Continue,
    /// The stage reached its end.
    Done,
    /// The stage ended by failure (the dissociation's runaway strain).
    Failed,
}

/// A stage of the triaxial protocol after the preparation; a scene compiles into the
/// list of those it needs ([`plan`]), which [`stages`] runs in order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum StageKind {
    /// Isotropic consolidation by the servo.
    Consolidate,
    /// Hydrate placed in the consolidated specimen (scenes with hydrate only).
    Hydrate,
    /// Strain-controlled shear.
    Shear,
    /// Hydrate dissociation (scenes with `[dissociation]` only).
    Dissociate,
}

/// The stages of `scene`, in order: only what it needs.
fn plan(scene: &crate::compile::scene::Scene) -> Vec<StageKind> {
    let mut out = vec![StageKind::Consolidate];
    if scene.hydrate.is_some() && pr::hydrate::has_hydrate(scene) {
        out.push(StageKind::Hydrate);
    }
    out.push(StageKind::Shear);
    if scene.dissociation.is_some() {
        out.push(StageKind::Dissociate);
    }
    out
}

impl StageKind {
    /// The phase a checkpoint taken in this stage records (the hydrate's is the
    /// consolidation's: no checkpoint falls within it).
    fn phase(self) -> Phase {
        match self {
            StageKind::Consolidate | StageKind::Hydrate => Phase::Consolidate,
            StageKind::Shear => Phase::Shear,
            StageKind::Dissociate => Phase::Dissociate,
        }
    }

    /// What starts a new phase, before its first checkpoint.
    fn enter(
        self,
        ctx: &mut Ctx,
        scene: &crate::compile::scene::Scene,
        t: &crate::compile::scene::TriaxialCfg,
    ) -> Result<(), RunError> {
        match self {
            StageKind::Shear => start_shear(ctx, scene, t),
            StageKind::Dissociate => start_dissociation(ctx)?,
            StageKind::Consolidate | StageKind::Hydrate => {}
        }
        Ok(())
    }

    /// The stage itself, to its end (from a checkpoint in it, on a resumed run): its
    /// cycles one after the other, the periodic checkpoint between two (the one place
    /// every stage's checkpoint is taken); the dissociation returns its figures.
    fn run(
        self,
        ctx: &mut Ctx,
        scene: &crate::compile::scene::Scene,
        t: &crate::compile::scene::TriaxialCfg,
    ) -> Result<Option<DissociationSummary>, RunError> {
        if self == StageKind::Hydrate {
            // One placement, no cycles: a checkpoint never falls inside it.
            let h = scene.hydrate.as_ref().expect("planned with hydrate");
            hydrate(ctx, scene, t, h)?;
            return Ok(None);
        }
        let max_steps = shear_step_limit(ctx, scene);
        let diss = scene.dissociation.as_ref();
        let flow = loop {
            ctx.checkpoint_if_due()?;
            let flow = match (self, diss) {
                (StageKind::Consolidate, _) => consolidate_cycle(ctx, t)?,
                (StageKind::Shear, _) => shear_cycle(ctx, scene, t, t.confining, max_steps)?,
                (StageKind::Dissociate, Some(d)) => dissociate_cycle(ctx, d)?,
                (StageKind::Dissociate, None) | (StageKind::Hydrate, _) => Flow::Done,
            };
            if flow != Flow::Continue {
                break flow;
            }
        };
        Ok(match (self, diss) {
            (StageKind::Consolidate, _) => {
                consolidated(ctx, scene, t);
                None
            }
            (StageKind::Dissociate, Some(d)) => Some(dissociation_summary(ctx, d, flow == Flow::Failed)),
            _ => None,
        })
    }
}

/// The end of the consolidation: its figures, the reference state of the shear, and
/// the material's friction back for what follows.
fn consolidated(ctx: &mut Ctx, scene: &crate::compile::scene::Scene, t: &crate::compile::scene::TriaxialCfg) {
    let wall = ctx.wall_now();
    let e = ctx.e.as_mut();
    ctx.prog.stage_steps[1] = e.world().step - ctx.prog.stage_steps[0];
    ctx.prog.stage_wall_s[1] = wall - ctx.prog.stage_wall_s[0];
    e.compute_forces();
    let st = pr::state(e, &ctx.prog.reference).ok();
    ctx.prog.porosity_consolidated = st.as_ref().map(|s| s.porosity).unwrap_or(f64::NAN);
    ctx.prog.porosity_interior = interior_porosity(e.world());
    if let Some(s) = &st {
        ctx.prog.reference = Reference::at(s);
    }
    e.advance();
    ctx.progress.update("consolidate", 1.0, "done");
    ctx.progress.stage_done();
    if t.consolidation_friction.is_some() {
        let friction = scene.material(&t.material).map_or(0.0, |m| m.friction);
        pr::set_friction(ctx.e.as_mut(), &t.material, friction);
    }
}

/// One cycle of stage 2 (CHECK_EVERY steps): the servo drives both walls to
/// sigma'o; done when the tolerance and the unbalanced force ratio hold, or at the
/// step limit.
fn consolidate_cycle(ctx: &mut Ctx, t: &crate::compile::scene::TriaxialCfg) -> Result<Flow, RunError> {
    let target = t.confining;
    let limit = ctx.prog.consolidation_limit;
    {
        let servo = &mut ctx.prog.servo;
        let e = ctx.e.as_mut();
        for _ in 1..crate::study::protocol::CHECK_EVERY {
            e.step_with(&mut |w| pr::consolidation_control(w, servo, target));
        }
        e.compute_forces();
        let (_, _, sa, sr) = pr::wall_stresses(e.world());
        let worst = ((sa / target - 1.0).abs()).max((sr / target - 1.0).abs());
        ctx.progress.update(
            "consolidate",
            (1.0 - worst).max(0.0),
            &format!("sigma_a {:.3} MPa, sigma_r {:.3} MPa", sa / 1e6, sr / 1e6),
        );
        let ok = (sa / target - 1.0).abs() < t.tolerance
            && (sr / target - 1.0).abs() < t.tolerance
            && e.unbalanced_force_ratio() < t.unbalanced;
        let step = e.world().step;
        if ok || step % 10_000 < 200 || step >= limit {
            ctx.row(Stage::Consolidate)?;
        } else {
            let overlap = crate::solver::guard::check(ctx.e.as_ref(), &ctx.guards).map_err(RunError::Guard)?;
            ctx.prog.max_overlap = ctx.prog.max_overlap.max(overlap);
        }
        let e = ctx.e.as_mut();
        pr::consolidation_control(e.world_mut(), &mut ctx.prog.servo, target);
        e.advance();
        if ok || e.world().step >= limit {
            if !ok {
                super::warn(
                    &mut ctx.prog.warnings,
                    format!(
                        "the consolidation stopped at its step limit (simulation.duration) before its tolerance: \
                         sigma_a {:.4} MPa, sigma_r {:.4} MPa for {:.4} MPa, unbalanced force ratio {:.2e}",
                        sa / 1e6,
                        sr / 1e6,
                        target / 1e6,
                        e.unbalanced_force_ratio()
                    ),
                );
            }
            ctx.prog.consolidated = [sa, sr];
            return Ok(Flow::Done);
        }
    }
    Ok(Flow::Continue)
}
