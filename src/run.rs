//! Running a scene to its end: the step loop, `series.csv` and `summary.json`.

use crate::contact::registry::build_engine;
use crate::engine::{Engine, EngineError};
use crate::io::series::SeriesWriter;
use crate::scene::LoadedScene;
use crate::world::WallShape;
use crate::V3;
use serde::Serialize;
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use std::time::Instant;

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
    /// The thread pool could not be built.
    #[error("cannot start {threads} threads: {msg}")]
    Threads {
        /// Requested count.
        threads: usize,
        /// Why.
        msg: String,
    },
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
}

/// What `summary.json` holds.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// hydem version.
    pub version: String,
    /// Scene name.
    pub scene: String,
    /// SHA-256 of the canonical scene TOML and of the packing file, if any.
    pub scene_hash: String,
    /// Contact law.
    pub law: String,
    /// Steps run.
    pub steps: u64,
    /// Time step, s.
    pub dt: f64,
    /// Critical time step estimate, s.
    pub dt_critical: f64,
    /// Simulated time, s.
    pub time: f64,
    /// Number of particles.
    pub particles: usize,
    /// Touching particle-particle contacts at the end.
    pub contacts: usize,
    /// Touching particle-wall contacts at the end.
    pub wall_contacts: usize,
    /// Neighbour-list rebuilds.
    pub neighbour_rebuilds: u64,
    /// Worker threads.
    pub threads: usize,
    /// Wall-clock time of the step loop, s.
    pub wall_time_s: f64,
    /// particles x steps / wall time.
    pub particle_steps_per_s: f64,
    /// Bytes held by particles, contacts and neighbour structures at the end.
    pub memory_bytes: usize,
    /// memory_bytes / particles.
    pub bytes_per_particle: f64,
    /// Energies at the end, J.
    pub energies: crate::engine::Energies,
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
        }
    }
}

/// Hash of a scene: canonical TOML plus the packing file's bytes.
pub fn scene_hash(loaded: &LoadedScene) -> String {
    let mut h = Sha256::new();
    h.update(loaded.scene.to_toml().as_bytes());
    if let Some(p) = &loaded.scene.packing {
        if let Ok(bytes) = std::fs::read(loaded.base_dir.join(&p.file)) {
            h.update(&bytes);
        }
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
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
    with_threads(opts.threads, || run_inner(loaded, opts))?
}

fn run_inner(loaded: &LoadedScene, opts: &RunOptions) -> Result<Summary, RunError> {
    let scene = &loaded.scene;
    // Compile first, so that a refused scene leaves no output directory behind.
    let mut e = build_engine(scene, &loaded.base_dir)?;
    std::fs::create_dir_all(&opts.out_dir).map_err(io_err(&opts.out_dir))?;
    let series_path = opts.out_dir.join("series.csv");
    let mut series = SeriesWriter::create(&series_path, &series_header(e.as_ref())).map_err(io_err(&series_path))?;
    let dt = e.world().dt;
    let steps = (scene.simulation.duration / dt).round().max(1.0) as u64;
    let every = scene.simulation.output_interval;
    let t0 = Instant::now();
    let mut vtk = match opts.vtk_every {
        Some(_) => Some(crate::io::vtk::VtkWriter::new(&opts.out_dir).map_err(io_err(&opts.out_dir))?),
        None => None,
    };
    let vtk_every = opts.vtk_every.unwrap_or(u64::MAX).max(1);
    for s in 0..steps {
        let output = s % every == 0;
        let snapshot = vtk.is_some() && s % vtk_every == 0;
        if output || snapshot {
            e.compute_forces();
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
    let wall = t0.elapsed().as_secs_f64();
    e.compute_forces();
    series.row(&series_row(e.as_ref())).map_err(io_err(&series_path))?;
    let summary = Summary::of(e.as_ref(), loaded, steps, wall);
    let path = opts.out_dir.join("summary.json");
    let text = serde_json::to_string_pretty(&summary).unwrap_or_default();
    std::fs::write(&path, text + "\n").map_err(io_err(&path))?;
    Ok(summary)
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
            eprint!(
                "\r{stage:<12} [{}{}] {:>5.1}% {detail}  elapsed {elapsed:.0} s {eta}   ",
                "#".repeat(filled),
                "-".repeat(width - filled),
                100.0 * f
            );
            if f >= 1.0 {
                eprintln!();
            }
        } else {
            let tenth = (f * 10.0).floor() as i64;
            if tenth > self.last_tenth {
                self.last_tenth = tenth;
                eprintln!(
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

/// Columns of a triaxial `series.csv`.
pub const TRIAXIAL_COLUMNS: &[&str] = &[
    "stage",
    "step",
    "time",
    "eps_a",
    "eps_v",
    "sigma_a",
    "sigma_r",
    "p",
    "q",
    "porosity",
    "void_ratio",
    "coordination",
    "mechanical_coordination",
    "unbalanced",
    "lw_p",
    "lw_q",
    "height",
    "radius",
    "kinetic",
    "hydrate_saturation",
    "bonds",
];

/// What a triaxial run adds to `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct TriaxialSummary {
    /// The run's general figures (the same keys as a plain run's summary).
    #[serde(flatten)]
    pub run: Summary,
    /// Porosity at the end of preparation (whole specimen).
    pub porosity_prepared: f64,
    /// Steps the growth paused for the grains to rearrange (wall stress above half
    /// the cap); equal to `growth_steps` when the packing jammed.
    pub growth_held_steps: u64,
    /// Height and radius of the prepared specimen (the walls of `prepared.csv`), m.
    pub prepared_walls: [f64; 2],
    /// Porosity after consolidation (whole specimen).
    pub porosity_consolidated: f64,
    /// Axial and radial stress at the end of consolidation, Pa.
    pub consolidated_stresses: [f64; 2],
    /// Steps of each stage: preparation, consolidation, shear.
    pub stage_steps: [u64; 3],
    /// Axial strain rate of the shear, 1/s.
    pub strain_rate: f64,
    /// Inertial number of the shear, rate d_mean sqrt(rho / sigma'o).
    pub inertial_number: f64,
    /// Metrics of the shear curve.
    pub metrics: Option<crate::analysis::TestMetrics>,
    /// Why the metrics could not be computed, if so.
    pub metrics_error: Option<String>,
    /// The hydrate placed after consolidation, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hydrate: Option<crate::protocol::hydrate::HydrateSummary>,
    /// Bond counts at the end, if there were bonds.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bonds: Option<BondCounts>,
    /// The dissociation stage, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dissociation: Option<DissociationSummary>,
}

/// Bonds at the end of a run.
#[derive(Clone, Debug, Serialize)]
pub struct BondCounts {
    /// Bonds made.
    pub made: usize,
    /// Still intact.
    pub intact: usize,
    /// Broken in tension and in shear.
    pub broken: [usize; 2],
    /// Removed with a dissolved hydrate particle.
    pub removed: usize,
}

impl BondCounts {
    fn of(b: &crate::bond::Bonds) -> BondCounts {
        let tension = b
            .breaks
            .iter()
            .filter(|x| x.mode == crate::bond::BreakMode::Tension)
            .count();
        BondCounts {
            made: b.len() + b.removed,
            intact: b.intact_count(),
            broken: [tension, b.breaks.len() - tension],
            removed: b.removed,
        }
    }
}

/// What happened during dissociation.
#[derive(Clone, Debug, Serialize)]
pub struct DissociationSummary {
    /// `cs`, `zs` or `k0`.
    pub boundary: crate::scene::Boundary,
    /// Deviatoric stress asked for and reached at the start, Pa.
    pub deviatoric: [f64; 2],
    /// Axial and radial stress at the start and at the end, Pa.
    pub stresses: [[f64; 2]; 2],
    /// Axial and volumetric strain (from the start of the shear) at the start and end.
    pub strains: [[f64; 2]; 2],
    /// Mineral void ratio at the start and at the end.
    pub void_ratio: [f64; 2],
    /// Whether the deviatoric strain ran away (more than `failure_strain`): failure.
    pub failed: bool,
    /// Steps of the stage.
    pub steps: u64,
}

fn triaxial_row(stage: crate::protocol::Stage, e: &dyn Engine, reference: &crate::measure::Reference) -> Vec<f64> {
    let w = e.world();
    let contacts = e.contacts();
    let st = crate::measure::triaxial_state(
        w,
        &contacts,
        crate::protocol::TOP,
        crate::protocol::BOTTOM,
        crate::protocol::CYLINDER,
        reference,
    );
    let Ok(st) = st else {
        return vec![f64::NAN; TRIAXIAL_COLUMNS.len()];
    };
    let lw = crate::measure::love_weber(&contacts, &w.particles, st.volume);
    let lw_p = (lw[0][0] + lw[1][1] + lw[2][2]) / 3.0;
    let lw_q = lw[2][2] - 0.5 * (lw[0][0] + lw[1][1]);
    vec![
        stage as u8 as f64,
        w.step as f64,
        w.time,
        st.eps_a,
        st.eps_v,
        st.sigma_a,
        st.sigma_r,
        st.p,
        st.q,
        st.porosity,
        st.void_ratio,
        st.coordination,
        st.mechanical_coordination,
        e.unbalanced_force_ratio(),
        lw_p,
        lw_q,
        st.height,
        st.radius,
        e.energies().kinetic,
        match w.hydrate_material {
            Some(m) => {
                let vh = w.particles.volume_where(|k| k == m);
                vh / (st.volume * st.porosity)
            }
            None => 0.0,
        },
        w.bonds.intact_count() as f64,
    ]
}

/// Run the triaxial protocol of a scene: prepare, consolidate, shear; `series.csv`
/// grows as the run goes.
pub fn run_triaxial(loaded: &LoadedScene, opts: &RunOptions) -> Result<TriaxialSummary, RunError> {
    match with_threads(opts.threads, || run_triaxial_inner(loaded, opts, false))?? {
        Outcome::Done(s) => Ok(*s),
        Outcome::Prepared(_) => unreachable!("the whole protocol was asked for"),
    }
}

/// Only the preparation stage of a triaxial scene: writes `series.csv` (stage 0),
/// `prepared.csv` and `prepared.json` in `opts.out_dir`. The decks of the other codes
/// start from this specimen.
pub fn prepare_triaxial(loaded: &LoadedScene, opts: &RunOptions) -> Result<Prepared, RunError> {
    match with_threads(opts.threads, || run_triaxial_inner(loaded, opts, true))?? {
        Outcome::Prepared(p) => Ok(p),
        Outcome::Done(_) => unreachable!("only the preparation was asked for"),
    }
}

/// The prepared specimen of a triaxial scene (`prepared.json`, beside `prepared.csv`).
#[derive(Clone, Debug, Serialize, serde::Deserialize, PartialEq)]
pub struct Prepared {
    /// Scene name and hash (as in `summary.json`).
    pub scene: String,
    /// SHA-256 of the scene.
    pub scene_hash: String,
    /// Grains.
    pub count: usize,
    /// Height (top platen; the bottom one is at z = 0) and cylinder radius, m.
    pub height: f64,
    /// Cylinder radius, m.
    pub radius: f64,
    /// Time step of the run, s.
    pub dt: f64,
    /// Porosity reached.
    pub porosity: f64,
    /// Steps the growth paused (see `TriaxialSummary::growth_held_steps`).
    pub growth_held_steps: u64,
}

/// Stage 1 of the protocol: radius expansion to the full radii `full` with the growth
/// friction, then relaxation with the walls fixed; rows go to `series`. Returns the
/// steps the growth paused.
#[allow(clippy::too_many_arguments)]
fn prepare(
    e: &mut dyn Engine,
    full: &[f64],
    t: &crate::scene::TriaxialCfg,
    servo: &mut crate::protocol::Servo,
    series: &mut SeriesWriter,
    series_path: &Path,
    reference: &crate::measure::Reference,
    progress: &mut Progress,
    max_steps: u64,
) -> Result<u64, RunError> {
    use crate::protocol::{self as pr, Stage};
    let servo = &*servo;
    pr::set_friction(e, &t.material, t.growth_friction);
    let every = (t.growth_steps / 20).max(1);
    let cap = t.growth_stress;
    let mut control = |w: &mut crate::engine::World| pr::growth_control(w, servo, cap);
    let growth_steps = t.growth_steps;
    let mut write_error = None;
    // Growth pauses while a wall stress is above half the cap, so the stresses of
    // growth relax instead of pushing the walls out.
    let hold = |w: &crate::engine::World| {
        let (_, _, sa, sr) = pr::wall_stresses(w);
        sa.max(sr) > 0.5 * cap
    };
    let growth_held = pr::grow(e, full, t.growth_steps, &mut control, hold, |e, k| {
        if k % 500 == 0 || k == growth_steps {
            progress.update("prepare", k as f64 / growth_steps as f64, "radius expansion");
        }
        if k % every == 0 && write_error.is_none() {
            e.compute_forces();
            write_error = series.row(&triaxial_row(Stage::Prepare, e, reference)).err();
            e.advance();
        }
    });
    if let Some(err) = write_error {
        return Err(io_err(series_path)(err));
    }
    // Relax with the walls fixed (below the cap) until the unbalanced force ratio is
    // below the threshold, or the specimen is stress-free (both wall stresses under 1%
    // of sigma'o: grains not yet at rest but nothing left to relax; the consolidation
    // servo settles them), or the step limit.
    let relax_limit = e.world().step + max_steps / 10;
    for block in 0u64.. {
        e.compute_forces();
        let (_, _, sa, sr) = pr::wall_stresses(e.world());
        let stress_free = sa.max(sr) < 0.01 * t.confining;
        let done = e.unbalanced_force_ratio() < t.unbalanced || stress_free || e.world().step >= relax_limit;
        if done || block % 25 == 0 {
            series
                .row(&triaxial_row(Stage::Prepare, &*e, reference))
                .map_err(io_err(series_path))?;
        }
        e.advance();
        if done {
            break;
        }
        for _ in 0..199 {
            e.step_with(&mut control);
        }
    }
    Ok(growth_held)
}

/// Read `prepared.json` and `prepared.csv` of a finished preparation in `dir`.
pub fn read_prepared(dir: &Path) -> Result<(Prepared, Vec<crate::io::packing::PackingRow>), RunError> {
    let err = |msg: String| RunError::Prepared {
        dir: dir.display().to_string(),
        msg,
    };
    let info = dir.join("prepared.json");
    let text = std::fs::read_to_string(&info).map_err(|e| err(format!("cannot read {}: {e}", info.display())))?;
    let p: Prepared = serde_json::from_str(&text).map_err(|e| err(format!("{}: {e}", info.display())))?;
    let rows = crate::io::packing::read(&dir.join("prepared.csv")).map_err(|e| err(e.to_string()))?;
    if rows.len() != p.count {
        return Err(err(format!(
            "prepared.csv has {} grains, prepared.json says {}",
            rows.len(),
            p.count
        )));
    }
    if !(p.height > 0.0 && p.radius > 0.0 && p.height.is_finite() && p.radius.is_finite()) {
        return Err(err(format!(
            "height {} m and radius {} m must be positive and finite",
            p.height, p.radius
        )));
    }
    Ok((p, rows))
}

enum Outcome {
    Prepared(Prepared),
    Done(Box<TriaxialSummary>),
}

fn run_triaxial_inner(loaded: &LoadedScene, opts: &RunOptions, prepare_only: bool) -> Result<Outcome, RunError> {
    use crate::protocol::{self as pr, Stage};
    let scene = &loaded.scene;
    let Some(t) = scene.triaxial.clone() else {
        return Err(RunError::Engine(
            crate::scene::invalid("triaxial", "absent", "a [triaxial] section").into(),
        ));
    };
    let from_file = match &opts.prepared {
        Some(dir) => Some(read_prepared(dir)?),
        None => None,
    };
    let (mut e, full) = match &from_file {
        Some((p, rows)) => (pr::build_prepared(scene, &t, rows, p.height, p.radius)?, Vec::new()),
        None => pr::build(scene, &t)?,
    };
    let mut servo = pr::Servo {
        alpha: t.servo_gain,
        k_contact: pr::wall_contact_stiffness(scene, &t.material, &t.wall_material).map_err(EngineError::from)?,
        max_velocity: t.servo_max_velocity,
        integral: t.servo_integral,
        interval: t.servo_interval,
        origin: 0,
        sums: [0.0; 2],
    };
    std::fs::create_dir_all(&opts.out_dir).map_err(io_err(&opts.out_dir))?;
    let series_path = opts.out_dir.join("series.csv");
    let header: Vec<String> = TRIAXIAL_COLUMNS.iter().map(|s| s.to_string()).collect();
    let mut series = SeriesWriter::create(&series_path, &header).map_err(io_err(&series_path))?;
    let dt = e.world().dt;
    let max_steps = (scene.simulation.duration / dt).ceil() as u64;
    let t0 = Instant::now();
    let friction = scene.material(&t.material).map_or(0.0, |m| m.friction);
    let mut reference = crate::measure::Reference {
        height0: t.height,
        radius0: 0.5 * t.diameter,
    };
    let mut stage_steps = [0u64; 3];

    // 1. Radius expansion with the growth friction, then relaxation (or the prepared
    // specimen as read).
    let mut progress = Progress::new(opts.quiet);
    let mut vtk = match opts.vtk_every {
        Some(_) => Some(crate::io::vtk::VtkWriter::new(&opts.out_dir).map_err(io_err(&opts.out_dir))?),
        None => None,
    };
    let vtk_every = opts.vtk_every.unwrap_or(u64::MAX).max(1);
    let growth_held = match &from_file {
        Some(_) => 0,
        None => prepare(
            e.as_mut(),
            &full,
            &t,
            &mut servo,
            &mut series,
            &series_path,
            &reference,
            &mut progress,
            max_steps,
        )?,
    };
    e.world_mut().walls[pr::TOP].velocity = V3::zeros();
    e.world_mut().walls[pr::CYLINDER].radial_velocity = 0.0;
    stage_steps[0] = e.world().step;
    e.compute_forces();
    let porosity_prepared = pr::state(e.as_ref(), &reference)
        .map(|s| s.porosity)
        .unwrap_or(f64::NAN);
    e.advance();
    // The prepared specimen, for this run's record and for the other codes' decks.
    let prepared = opts.out_dir.join("prepared.csv");
    // A run from a prepared specimen passes it on as read (the other codes then start
    // from the very same positions, not from those one step later).
    let rows = match &from_file {
        Some((_, rows)) => rows.clone(),
        None => crate::io::packing::rows_of(&e.world().particles),
    };
    crate::io::packing::write(&prepared, &rows).map_err(io_err(&prepared))?;
    let (prepared_height, prepared_radius, _, _) = pr::wall_stresses(e.world());
    let prepared_info = Prepared {
        scene: scene.name.clone().unwrap_or_default(),
        scene_hash: scene_hash(loaded),
        count: e.world().particles.len(),
        height: prepared_height,
        radius: prepared_radius,
        dt: e.world().dt,
        porosity: porosity_prepared,
        growth_held_steps: growth_held,
    };
    let info_path = opts.out_dir.join("prepared.json");
    let json = serde_json::to_string_pretty(&prepared_info).expect("plain data serialises");
    std::fs::write(&info_path, json + "\n").map_err(io_err(&info_path))?;
    if prepare_only {
        return Ok(Outcome::Prepared(prepared_info));
    }

    progress.stage_done();
    // 2. Isotropic consolidation (with the consolidation friction, if given).
    pr::set_friction(e.as_mut(), &t.material, t.consolidation_friction.unwrap_or(friction));
    let target = t.confining;
    let limit = e.world().step + max_steps;
    // Servo updates count from here, as in the decks of the other codes.
    servo.origin = e.world().step;
    let consolidated = loop {
        for _ in 1..crate::deck::CHECK_EVERY {
            e.step_with(&mut |w| pr::consolidation_control(w, &mut servo, target));
        }
        e.compute_forces();
        let (_, _, sa, sr) = pr::wall_stresses(e.world());
        let worst = ((sa / target - 1.0).abs()).max((sr / target - 1.0).abs());
        progress.update(
            "consolidate",
            (1.0 - worst).max(0.0),
            &format!("sigma_a {:.3} MPa, sigma_r {:.3} MPa", sa / 1e6, sr / 1e6),
        );
        let ok = (sa / target - 1.0).abs() < t.tolerance
            && (sr / target - 1.0).abs() < t.tolerance
            && e.unbalanced_force_ratio() < t.unbalanced;
        if ok || e.world().step % 10_000 < 200 || e.world().step >= limit {
            series
                .row(&triaxial_row(Stage::Consolidate, e.as_ref(), &reference))
                .map_err(io_err(&series_path))?;
        }
        pr::consolidation_control(e.world_mut(), &mut servo, target);
        e.advance();
        if ok || e.world().step >= limit {
            break [sa, sr];
        }
    };
    stage_steps[1] = e.world().step - stage_steps[0];
    e.compute_forces();
    let st = pr::state(e.as_ref(), &reference).ok();
    let porosity_consolidated = st.as_ref().map(|s| s.porosity).unwrap_or(f64::NAN);
    if let Some(s) = &st {
        reference = crate::measure::Reference::at(s);
    }
    e.advance();

    progress.update("consolidate", 1.0, "done");
    progress.stage_done();
    // 3. Shear at constant axial strain rate with the material's friction, the
    // cylinder held at the confining stress.
    if t.consolidation_friction.is_some() {
        pr::set_friction(e.as_mut(), &t.material, friction);
    }
    // 2b. Hydrate, placed in the consolidated specimen (the walls hold sigma'o).
    let mut hydrate = None;
    if let Some(h) = scene.hydrate.as_ref().filter(|_| pr::hydrate::has_hydrate(scene)) {
        use crate::scene::Habit;
        progress.update("hydrate", 0.0, "placing");
        let initial_pore =
            porosity_prepared * std::f64::consts::PI * prepared_radius * prepared_radius * prepared_height;
        let summary = match h.habit {
            Habit::Distributed => {
                let mut write_error = None;
                let s = pr::hydrate::place_distributed(e.as_mut(), scene, &t, h, &servo, target, initial_pore, |e| {
                    e.compute_forces();
                    if write_error.is_none() {
                        write_error = series.row(&triaxial_row(Stage::Hydrate, e, &reference)).err();
                    }
                    e.advance();
                })?;
                if let Some(err) = write_error {
                    return Err(io_err(&series_path)(err));
                }
                s
            }
            Habit::Patchy => {
                let (s, clusters) = pr::hydrate::place_patchy(e.as_mut(), h)?;
                let path = opts.out_dir.join("clusters.csv");
                let mut text = String::from("cluster,id\n");
                for (c, ids) in clusters.iter().enumerate() {
                    for id in ids {
                        text += &format!("{c},{id}\n");
                    }
                }
                std::fs::write(&path, text).map_err(io_err(&path))?;
                s
            }
        };
        e.compute_forces();
        series
            .row(&triaxial_row(Stage::Hydrate, e.as_ref(), &reference))
            .map_err(io_err(&series_path))?;
        // The shear's strains count from the specimen with its hydrate.
        if let Ok(s) = pr::state(e.as_ref(), &reference) {
            reference = crate::measure::Reference::at(&s);
        }
        e.advance();
        progress.update("hydrate", 1.0, "done");
        progress.stage_done();
        hydrate = Some(summary);
    }
    let mut dt = e.world().dt;
    let mut breaks = BreakLog::create(&opts.out_dir)?;
    let grain_radii: Vec<f64> = {
        let p = &e.world().particles;
        let hm = e.world().hydrate_material;
        (0..p.len())
            .filter(|&i| Some(p.material[i]) != hm)
            .map(|i| p.radius[i])
            .collect()
    };
    let (rate, inertial_number) = pr::shear_rate(scene, &t, &grain_radii);
    let v_platen = rate * reference.height0;
    let mut steps_per_output = ((t.output_strain / rate) / dt).round().max(1.0) as u64;
    let mut broken_seen = e.world().bonds.breaks.len();
    let shear_start = e.world().step;
    let mut curve = crate::analysis::Curve::default();
    let stop_at_q = scene.dissociation.as_ref().map(|d| d.deviatoric);
    loop {
        e.compute_forces();
        e.world_mut().walls[pr::TOP].velocity = V3::new(0.0, 0.0, -v_platen);
        let row = triaxial_row(Stage::Shear, e.as_ref(), &reference);
        if let Some(w) = vtk.as_mut() {
            // Snapshots at series rows: every `vtk_every` rows of the shear.
            if (e.world().step - shear_start) % (steps_per_output * vtk_every) < steps_per_output / 10 + 1 {
                w.snapshot(e.as_ref()).map_err(io_err(&opts.out_dir))?;
            }
        }
        series.row(&row).map_err(io_err(&series_path))?;
        breaks.flush(&e.world().bonds)?;
        if e.world().bonds.breaks.len() != broken_seen {
            // Broken bonds no longer stiffen their particles: a longer step may do.
            broken_seen = e.world().bonds.breaks.len();
            dt = e.retime()?;
            steps_per_output = ((t.output_strain / rate) / dt).round().max(1.0) as u64;
        }
        curve.eps_a.push(row[3]);
        curve.eps_v.push(row[4]);
        curve.p.push(row[7]);
        curve.q.push(row[8]);
        curve.e.push(row[10]);
        pr::shear_control(e.world_mut(), &mut servo, target, v_platen);
        e.advance();
        let f = row[3] / t.axial_strain;
        progress.update(
            "shear",
            f,
            &format!(
                "eps_a {:.1}%, q {:.3} MPa, I {inertial_number:.1e}",
                100.0 * row[3],
                row[8] / 1e6
            ),
        );
        if row[3] >= t.axial_strain
            || e.world().step - shear_start >= max_steps
            || stop_at_q.is_some_and(|q| row[8] >= q)
        {
            break;
        }
        // Ten times finer rows over the first 1% of strain, where E50 is read: the
        // secant at q_max/2 would otherwise be set by the spacing of the rows.
        let steps = if row[3] < 0.01 {
            (steps_per_output / 10).max(1)
        } else {
            steps_per_output
        };
        for _ in 1..steps {
            e.step_with(&mut |w| pr::shear_control(w, &mut servo, target, v_platen));
        }
    }
    stage_steps[2] = e.world().step - shear_start;
    // 4. Dissociation, if asked for, from the deviatoric stress reached.
    let dissociation = match &scene.dissociation {
        Some(d) => Some(dissociate(
            e.as_mut(),
            d,
            &mut servo,
            &reference,
            &mut series,
            &series_path,
            &mut breaks,
            &mut progress,
        )?),
        None => None,
    };
    let wall = t0.elapsed().as_secs_f64();
    let (metrics, metrics_error) = match (
        &scene.dissociation,
        crate::analysis::metrics(&curve, &Default::default()),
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
    breaks.flush(&e.world().bonds)?;
    e.compute_forces();
    let steps = e.world().step;
    let summary = TriaxialSummary {
        run: Summary::of(e.as_ref(), loaded, steps, wall),
        porosity_prepared,
        growth_held_steps: growth_held,
        prepared_walls: [prepared_height, prepared_radius],
        porosity_consolidated,
        consolidated_stresses: consolidated,
        stage_steps,
        strain_rate: rate,
        inertial_number,
        metrics,
        metrics_error,
        hydrate,
        bonds: (!e.world().bonds.is_empty()).then(|| BondCounts::of(&e.world().bonds)),
        dissociation,
    };
    let path = opts.out_dir.join("summary.json");
    let text = serde_json::to_string_pretty(&summary).unwrap_or_default();
    std::fs::write(&path, text + "\n").map_err(io_err(&path))?;
    // Plots of the shear (q, e, eps_v against eps_a); a plotting failure does not lose
    // the run, it is reported.
    if let Err(err) = crate::plot::triaxial_plots(&opts.out_dir) {
        eprintln!("hydem: warning: plots not written: {err}");
    }
    Ok(Outcome::Done(Box::new(summary)))
}

/// `breaks.csv`: one row per bond break, appended as the run goes.
struct BreakLog {
    path: PathBuf,
    file: Option<std::io::BufWriter<std::fs::File>>,
    written: usize,
}

impl BreakLog {
    fn create(dir: &Path) -> Result<BreakLog, RunError> {
        Ok(BreakLog {
            path: dir.join("breaks.csv"),
            file: None,
            written: 0,
        })
    }

    /// Append the breaks not yet written (the file appears with the first break).
    fn flush(&mut self, bonds: &crate::bond::Bonds) -> Result<(), RunError> {
        use std::io::Write;
        if bonds.breaks.len() == self.written {
            return Ok(());
        }
        let path = self.path.clone();
        if self.file.is_none() {
            let f = std::fs::File::create(&path).map_err(io_err(&path))?;
            let mut w = std::io::BufWriter::new(f);
            writeln!(w, "step,time,x,y,z,id_a,id_b,mode,sigma,tau").map_err(io_err(&path))?;
            self.file = Some(w);
        }
        let w = self.file.as_mut().expect("created above");
        for b in &bonds.breaks[self.written..] {
            writeln!(
                w,
                "{},{:e},{:e},{:e},{:e},{},{},{},{:e},{:e}",
                b.step,
                b.time,
                b.position[0],
                b.position[1],
                b.position[2],
                b.ids[0],
                b.ids[1],
                match b.mode {
                    crate::bond::BreakMode::Tension => "tension",
                    crate::bond::BreakMode::Shear => "shear",
                },
                b.stresses[0],
                b.stresses[1]
            )
            .map_err(io_err(&path))?;
        }
        w.flush().map_err(io_err(&path))?;
        self.written = bonds.breaks.len();
        Ok(())
    }
}

/// Stage 4: shrink the hydrate particles to nothing under the boundary of `d`, from
/// the stresses reached by the shear; rows go to `series`.
#[allow(clippy::too_many_arguments)]
fn dissociate(
    e: &mut dyn Engine,
    d: &crate::scene::DissociationCfg,
    servo: &mut crate::protocol::Servo,
    reference: &crate::measure::Reference,
    series: &mut SeriesWriter,
    series_path: &Path,
    breaks: &mut BreakLog,
    progress: &mut Progress,
) -> Result<DissociationSummary, RunError> {
    use crate::protocol::{self as pr, Stage};
    e.compute_forces();
    let start = pr::state(e, reference).map_err(|err| RunError::Prepared {
        dir: series_path.display().to_string(),
        msg: format!("dissociation: {err}"),
    })?;
    e.advance();
    let targets = [start.sigma_a, start.sigma_r];
    servo.sums[0] = 0.0;
    let hm = e.world().hydrate_material;
    let full: Vec<(usize, f64)> = {
        let p = &e.world().particles;
        (0..p.len())
            .filter(|&i| hm.is_some() && Some(p.material[i]) == hm)
            .map(|i| (i, p.radius[i]))
            .collect()
    };
    let total = d.duration + d.settle;
    let t0 = e.world().time;
    let step0 = e.world().step;
    let mut failed = false;
    let mut removed = full.is_empty();
    let mut last = start;
    let mut broken_seen = e.world().bonds.breaks.len();
    e.retime()?;
    loop {
        let elapsed = e.world().time - t0;
        if elapsed >= total {
            break;
        }
        if !removed {
            if elapsed >= d.duration {
                let hm = hm.expect("hydrate present");
                let keep: Vec<bool> = e.world().particles.material.iter().map(|&m| m != hm).collect();
                e.remove_particles(&keep);
                removed = true;
                e.retime()?;
            } else {
                let p = &mut e.world_mut().particles;
                for &(i, r) in &full {
                    p.radius[i] = pr::hydrate::shrunk_radius(r, elapsed, d);
                }
            }
        }
        // A row every 1/200 of the stage (and the radii updated as often).
        let block = ((total / 200.0) / e.world().dt).ceil().max(1.0) as u64;
        for _ in 0..block {
            e.step_with(&mut |w| pr::hydrate::dissociation_control(w, servo, d.boundary, targets));
        }
        e.compute_forces();
        let row = triaxial_row(Stage::Dissociate, e, reference);
        series.row(&row).map_err(io_err(series_path))?;
        breaks.flush(&e.world().bonds)?;
        if let Ok(s) = pr::state(e, reference) {
            last = s;
        }
        e.advance();
        if e.world().bonds.breaks.len() != broken_seen {
            broken_seen = e.world().bonds.breaks.len();
            e.retime()?;
        }
        progress.update(
            "dissociate",
            (e.world().time - t0) / total,
            &format!(
                "sigma_a {:.3} MPa, sigma_r {:.3} MPa, eps_a {:.2}%",
                last.sigma_a / 1e6,
                last.sigma_r / 1e6,
                100.0 * last.eps_a
            ),
        );
        // Deviatoric strain since the start: a runaway is failure.
        if (last.eps_a - last.eps_v / 3.0) - (start.eps_a - start.eps_v / 3.0) > d.failure_strain {
            failed = true;
            break;
        }
    }
    progress.stage_done();
    Ok(DissociationSummary {
        boundary: d.boundary,
        deviatoric: [d.deviatoric, start.q],
        stresses: [[start.sigma_a, start.sigma_r], [last.sigma_a, last.sigma_r]],
        strains: [[start.eps_a, start.eps_v], [last.eps_a, last.eps_v]],
        void_ratio: [start.void_ratio, last.void_ratio],
        failed,
        steps: e.world().step - step0,
    })
}
