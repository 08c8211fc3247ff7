//! Running a scene to its end: the step loop, `series.csv` and `summary.json`.

use crate::contact::registry::build_engine;
use crate::engine::{Engine, EngineError};
use crate::io::series::SeriesWriter;
use crate::scene::LoadedScene;
use crate::world::WallShape;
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
    for s in 0..steps {
        if s % every == 0 {
            e.compute_forces();
            series.row(&series_row(e.as_ref())).map_err(io_err(&series_path))?;
            e.advance();
        } else {
            e.step();
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    e.compute_forces();
    series.row(&series_row(e.as_ref())).map_err(io_err(&series_path))?;
    let n = e.world().particles.len();
    let (pp, pw) = e.contact_count();
    let mem = e.memory_bytes();
    let summary = Summary {
        version: env!("CARGO_PKG_VERSION").to_string(),
        scene: scene.name.clone().unwrap_or_else(|| "unnamed".into()),
        scene_hash: scene_hash(loaded),
        law: e.law_name().to_string(),
        steps,
        dt,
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
    };
    let path = opts.out_dir.join("summary.json");
    let text = serde_json::to_string_pretty(&summary).unwrap_or_default();
    std::fs::write(&path, text + "\n").map_err(io_err(&path))?;
    Ok(summary)
}
