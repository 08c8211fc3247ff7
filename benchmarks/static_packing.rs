//! `hydem-bench`: throughput and memory on a dense, confined, static packing.
//!
//! 5,000 grains (d 0.62-0.82 mm, Gaussian), linear law, kn = ks = 1e7 N/m per body
//! (ball rule), mu = 0.5, in a box of six plane walls; 2,000 steps with 1 and 2
//! threads. Prints particle-steps per second, the speed-up, bytes per particle, the
//! numbers of contacts and of neighbour pairs, and the peak RSS. Targets (issue):
//! >= 8e6 particle-steps/s on one thread, >= 1.8x on two, <= 1 KB per particle.
//!
//! The packing is prepared once with the library's public API and cached under
//! `target/bench-cache/` as a packing CSV plus the scene TOML that reads it
//! (`[packing]`, walls at their final positions); every measured run loads that
//! scene file through the normal scene path, so it is exactly what
//! `hydem run target/bench-cache/static-packing-N5000-v1.toml` would run.
//!
//! Preparation (once; about a minute on two threads): grains are generated without
//! overlap at a reduced size, filling 0.3 of the space their centres may take, in a box
//! sized for a solid fraction of 0.56 at full size; the radii are grown linearly to
//! full size; the six walls are servo-controlled to an isotropic stress of 1 MPa
//! with the friction at zero (dense packing) until the wall stresses are within 1 %
//! and the unbalanced force ratio below 2e-2, then again with mu = 0.5 to 1e-3; the
//! walls are stopped and the packing relaxed to 1e-4 (local damping 0.5 throughout).
//! Result for 5,000 grains: solid fraction 0.603, mean coordination 5.6.
//!
//! On a shared machine the figures are only as good as the machine is idle: each run
//! waits for it to be idle (`--quiet-wait`), reports the CPU time other processes
//! took meanwhile, and runs where they took more than 5 % are marked contended and
//! left out of the best and the median.
//!
//! Usage: `cargo run --release --bin hydem-bench -- [--particles N] [--steps N]
//! [--threads-list 1,2] [--repeats 3] [--rebuild-cache] [--scene FILE]`; see
//! `benchmarks/README.md`.

use anyhow::{bail, Context, Result};
use clap::Parser;
use hydem::compile::build::build_engine;
use hydem::compile::generate::draw_diameter;
use hydem::compile::packing::{self, PackingRow};
use hydem::compile::scene::{self, DampingCfg, GenerateCfg, PackingCfg, RegionCfg, Scene, SizeDistribution, WallCfg};
use hydem::harness::verify::{material, plane};
use hydem::solver::detect::{sphere_pairs, CellGrid};
use hydem::solver::engine::{Engine, World};
use hydem::solver::rng::Rng;
use hydem::solver::world::WallShape;
use hydem::study::run::with_threads;
use hydem::V3;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Bump when the preparation changes, so stale caches are not reused.
const PREP_VERSION: u32 = 1;
const D_MIN: f64 = 0.62e-3;
const D_MAX: f64 = 0.82e-3;
const KN: f64 = 1e7;
const FRICTION: f64 = 0.5;
const DENSITY: f64 = 2650.0;
/// Friction during the first compaction (denser packing), then FRICTION.
const FRICTION_PREP: f64 = 0.0;
const LOCAL_DAMPING: f64 = 0.5;
const SEED: u64 = 1;
/// Solid fraction of the box with the grains at full size before the walls move.
const PHI_BOX: f64 = 0.56;
/// Solid fraction at which the reduced grains are generated.
const PHI_GEN: f64 = 0.3;
/// Radius growth to full size takes this long, s.
const GROW_TIME: f64 = 2e-3;
/// Isotropic confining stress of the prepared packing, Pa.
const SIGMA: f64 = 1e6;
/// Largest wall speed of the servo, m/s.
const WALL_VMAX: f64 = 0.05;
/// Servo gain as a fraction of the stable gain (PFC's alpha).
const SERVO_ALPHA: f64 = 0.2;
/// Step limits of the preparation phases.
const MAX_SERVO_STEPS: u64 = 150_000;
const MAX_RELAX_STEPS: u64 = 60_000;

#[derive(Parser, Debug)]
#[command(
    name = "hydem-bench",
    about = "Static packing benchmark: particle-steps/s with 1 and 2 threads, bytes per particle"
)]
struct Args {
    /// Number of grains.
    #[arg(long, default_value_t = 5000)]
    particles: usize,
    /// Steps per measured run.
    #[arg(long, default_value_t = 2000)]
    steps: u64,
    /// Thread counts to measure, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    threads_list: Vec<usize>,
    /// Runs per thread count (alternating between thread counts).
    #[arg(long, default_value_t = 3)]
    repeats: usize,
    /// Threads used for the one-off preparation (0: one per core).
    #[arg(long, default_value_t = 0)]
    prep_threads: usize,
    /// Cache directory (default: <crate>/target/bench-cache).
    #[arg(long)]
    cache_dir: Option<PathBuf>,
    /// Prepare the packing again even if the cache holds one.
    #[arg(long)]
    rebuild_cache: bool,
    /// Before each run, wait up to this many seconds for the machine to be idle (other
    /// processes below 5 % of one CPU over half a second); runs during which other
    /// processes used more than 5 % of the run's wall time are marked contended.
    #[arg(long, default_value_t = 120.0)]
    quiet_wait: f64,
    /// Measure this scene file instead of the cached packing (for experiments: a copy
    /// of the cached scene with another skin, particle order or option).
    #[arg(long)]
    scene: Option<PathBuf>,
}

fn main() -> Result<()> {
    let args = Args::parse();
    if args.particles < 10 {
        bail!("--particles must be at least 10");
    }
    if args.steps == 0 || args.repeats == 0 || args.threads_list.is_empty() {
        bail!("--steps, --repeats and --threads-list must be non-empty / positive");
    }
    let dir = args
        .cache_dir
        .clone()
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("target").join("bench-cache"));
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let stem = format!("static-packing-N{}-v{PREP_VERSION}", args.particles);
    let csv = dir.join(format!("{stem}.csv"));
    let toml = dir.join(format!("{stem}.toml"));

    if let Some(path) = &args.scene {
        eprintln!("measuring the scene {}", path.display());
        let hwm_reset = std::fs::write("/proc/self/clear_refs", "5").is_ok();
        let loaded = scene::load(path).with_context(|| format!("loading {}", path.display()))?;
        return benchmark(&args, path, &loaded, hwm_reset);
    }
    if args.rebuild_cache || !csv.exists() || !toml.exists() {
        eprintln!("preparing the packing ({} grains) ...", args.particles);
        let t0 = Instant::now();
        let prep = with_threads(args.prep_threads, || prepare(args.particles))??;
        write_cache(&prep, &csv, &toml, args.steps)?;
        eprintln!(
            "prepared in {:.1} s ({} steps), cached as {}",
            t0.elapsed().as_secs_f64(),
            prep.steps,
            toml.display()
        );
    } else {
        eprintln!("using cached packing {}", toml.display());
    }
    // Peak RSS from here on only (Linux >= 4.0: "5" resets VmHWM).
    let hwm_reset = std::fs::write("/proc/self/clear_refs", "5").is_ok();

    let loaded = scene::load(&toml).with_context(|| format!("loading {}", toml.display()))?;
    benchmark(&args, &toml, &loaded, hwm_reset)
}

// ---------------------------------------------------------------- scene

/// The scene of the benchmark without particles: material, six walls at the given
/// box `[lo, hi]`, local damping, time step from `dt_factor` 0.5.
fn box_scene(lo: V3, hi: V3) -> Scene {
    let walls = (0..3)
        .flat_map(|k| {
            let mut n = [0.0; 3];
            n[k] = 1.0;
            let mut m = [0.0; 3];
            m[k] = -1.0;
            let axis = ["x", "y", "z"][k];
            [
                named(plane(lo.into(), n, [0.0; 3], "grain"), &format!("{axis}min")),
                named(plane(hi.into(), m, [0.0; 3], "grain"), &format!("{axis}max")),
            ]
        })
        .collect();
    let mut s = hydem::harness::verify::scene(vec![material("grain", KN, KN, FRICTION)], vec![], walls, 1.0, 1.0);
    s.name = Some("static-packing".into());
    s.description =
        Some("hydem-bench: dense confined static packing, d 0.62-0.82 mm, kn = ks = 1e7 N/m, mu = 0.5".into());
    s.simulation.dt = None;
    s.simulation.dt_factor = 0.5;
    s.damping = DampingCfg {
        local: LOCAL_DAMPING,
        ..DampingCfg::default()
    };
    s
}

fn named(w: WallCfg, name: &str) -> WallCfg {
    match w {
        WallCfg::Plane(mut p) => {
            p.name = Some(name.into());
            WallCfg::Plane(p)
        }
        other => other,
    }
}

fn gen_cfg(n: usize, scale: f64, side: f64) -> GenerateCfg {
    GenerateCfg {
        count: n,
        material: "grain".into(),
        seed: SEED,
        diameter_min: D_MIN * scale,
        diameter_max: D_MAX * scale,
        distribution: SizeDistribution::Gaussian,
        diameter_std: None,
        speed: 0.0,
        max_attempts: 100_000,
        region: RegionCfg::Box {
            lo: [0.0; 3],
            hi: [side; 3],
        },
    }
}

/// Box `[lo, hi]` from the six plane walls (offset along each wall's normal).
fn wall_box(w: &World) -> (V3, V3) {
    let (mut lo, mut hi) = (V3::zeros(), V3::zeros());
    for wall in &w.walls {
        if let WallShape::Plane { point, normal } = &wall.shape {
            for k in 0..3 {
                if normal[k] > 0.5 {
                    lo[k] = point[k];
                } else if normal[k] < -0.5 {
                    hi[k] = point[k];
                }
            }
        }
    }
    (lo, hi)
}

/// Compressive normal stress on each wall, Pa.
fn wall_stresses(w: &World) -> Vec<f64> {
    let (lo, hi) = wall_box(w);
    let ext = hi - lo;
    w.walls
        .iter()
        .map(|wall| match &wall.shape {
            WallShape::Plane { normal, .. } => {
                let k = normal.iamax();
                let area = ext[(k + 1) % 3] * ext[(k + 2) % 3];
                -wall.force.dot(normal) / area
            }
            WallShape::Cylinder { .. } => 0.0,
        })
        .collect()
}

fn solid_fraction(w: &World) -> f64 {
    let (lo, hi) = wall_box(w);
    let e = hi - lo;
    w.particles.volume() / (e.x * e.y * e.z)
}

/// Mean coordination (particle and wall contacts) over all grains.
fn coordination(e: &dyn Engine) -> f64 {
    let (pp, pw) = e.contact_count();
    (2 * pp + pw) as f64 / e.world().particles.len() as f64
}

// ---------------------------------------------------------------- preparation

struct Prepared {
    rows: Vec<PackingRow>,
    lo: V3,
    hi: V3,
    steps: u64,
}

fn set_radii(w: &mut World, full: &[f64], g: f64) {
    let p = &mut w.particles;
    for (i, &rf) in full.iter().enumerate() {
        let r = if g == 1.0 { rf } else { rf * g };
        let m = DENSITY * 4.0 / 3.0 * PI * r.powi(3);
        let inertia = 0.4 * m * r * r;
        p.radius[i] = r;
        p.mass[i] = m;
        p.inv_mass[i] = 1.0 / m;
        p.inertia[i] = inertia;
        p.inv_inertia[i] = 1.0 / inertia;
    }
}

fn progress(e: &dyn Engine, phase: &str) {
    let w = e.world();
    let st = wall_stresses(w);
    let mean = st.iter().sum::<f64>() / st.len() as f64;
    eprintln!(
        "  {phase:<7} step {:>7}  phi {:.4}  Z {:.2}  wall stress {:>9.3e} Pa  unbalanced {:.2e}  rebuilds {}",
        w.step,
        solid_fraction(w),
        coordination(e),
        mean,
        e.unbalanced_force_ratio(),
        e.rebuilds()
    );
}

/// Move each wall along its normal at `v = alpha A (SIGMA - sigma) / (k Nc dt)`
/// (PFC's servo; at most WALL_VMAX) until every wall stress is within 1 % of SIGMA
/// and the unbalanced force ratio is below `unbalanced`.
fn servo(e: &mut dyn Engine, phase: &str, unbalanced: f64, max_steps: u64) {
    let k_contact = 0.5 * KN; // ball rule: kn kn / (kn + kn)
    let dt = e.world().dt;
    for k in 1..=max_steps {
        e.compute_forces();
        let w = e.world_mut();
        let st = wall_stresses(w);
        let (lo, hi) = wall_box(w);
        let ext = hi - lo;
        for (wall, &sigma) in w.walls.iter_mut().zip(&st) {
            if let WallShape::Plane { normal, .. } = &wall.shape {
                let a = normal.iamax();
                let area = ext[(a + 1) % 3] * ext[(a + 2) % 3];
                let nc = wall.contacts.max(1) as f64;
                let gain = SERVO_ALPHA * area / (k_contact * nc * dt);
                let v = (gain * (SIGMA - sigma)).clamp(-WALL_VMAX, WALL_VMAX);
                wall.velocity = normal * v;
            }
        }
        let converged = k % 100 == 0
            && st.iter().all(|s| (s - SIGMA).abs() < 0.01 * SIGMA)
            && e.unbalanced_force_ratio() < unbalanced;
        if k % 10_000 == 0 || converged {
            progress(e, phase);
        }
        e.advance();
        if converged {
            return;
        }
    }
    eprintln!("  warning: {phase} did not converge in {max_steps} steps");
}

fn prepare(n: usize) -> Result<Prepared> {
    // Solid volume at full size, from the same draws as [generate] makes.
    let full_cfg = gen_cfg(n, 1.0, 1.0);
    let mut rng = Rng::new(SEED);
    let vs: f64 = (0..n)
        .map(|_| PI / 6.0 * draw_diameter(&full_cfg, &mut rng).powi(3))
        .sum();
    let side = (vs / PHI_BOX).cbrt();
    // Reduced size such that the grains fill PHI_GEN of the region their centres may
    // occupy (the box less a margin of one radius at each wall).
    let d_mean = 0.5 * (D_MIN + D_MAX);
    let mut scale = (PHI_GEN / PHI_BOX).cbrt();
    for _ in 0..50 {
        scale = (PHI_GEN / PHI_BOX).cbrt() * (side - scale * d_mean) / side;
    }
    let mut s = box_scene(V3::zeros(), V3::repeat(side));
    if let Some(m) = s.materials.first_mut() {
        m.friction = FRICTION_PREP;
    }
    s.generate = Some(gen_cfg(n, scale, side));
    scene::validate(&s)?;
    let mut e = build_engine(&s, Path::new("."))?;
    let full: Vec<f64> = e
        .world()
        .particles
        .radius
        .iter()
        .map(|r| (r / scale).clamp(0.5 * D_MIN, 0.5 * D_MAX))
        .collect();
    let dt0 = e.world().dt;

    // 1. Grow the radii to full size in the fixed box. The Verlet test counts growth.
    let grow_steps = (GROW_TIME / dt0).ceil() as u64;
    for k in 1..=grow_steps {
        let g = if k == grow_steps {
            1.0
        } else {
            scale + (1.0 - scale) * k as f64 / grow_steps as f64
        };
        set_radii(e.world_mut(), &full, g);
        e.compute_forces();
        if k % 5000 == 0 || k == grow_steps {
            progress(e.as_ref(), "grow");
        }
        e.advance();
    }
    e.invalidate_neighbours();
    // Every radius grew by 1/scale: the critical step grows by (1/scale)^1.5.
    e.world_mut().dt = dt0 * scale.powf(-1.5);

    // 2. Compact with the reduced friction, then 3. with the scene's friction.
    // A frictionless packing creeps under the servo for long: a looser criterion.
    servo(e.as_mut(), "servo", 2e-2, MAX_SERVO_STEPS);
    e.world_mut().materials[0].friction = FRICTION;
    e.invalidate_neighbours(); // pair parameters (mu) are made at a rebuild
    servo(e.as_mut(), "servo-mu", 1e-3, MAX_SERVO_STEPS);

    // 4. Stop the walls and relax.
    for wall in &mut e.world_mut().walls {
        wall.velocity = V3::zeros();
    }
    for k in 1..=MAX_RELAX_STEPS {
        e.compute_forces();
        let done = k % 100 == 0 && e.unbalanced_force_ratio() < 1e-4;
        if k % 10_000 == 0 || done {
            progress(e.as_ref(), "relax");
        }
        e.advance();
        if done {
            break;
        }
    }
    e.compute_forces();
    progress(e.as_ref(), "final");

    let w = e.world();
    let p = &w.particles;
    let rows = (0..p.len())
        .map(|i| PackingRow {
            pos: p.pos[i],
            r: p.radius[i],
            material: None,
            line: 0,
        })
        .collect();
    let (lo, hi) = wall_box(w);
    Ok(Prepared {
        rows,
        lo,
        hi,
        steps: w.step,
    })
}

/// Write the packing CSV and the scene that reads it; the scene's duration is
/// `steps` time steps, so `hydem run` on it runs the benchmark's default length.
fn write_cache(prep: &Prepared, csv: &Path, toml: &Path, steps: u64) -> Result<()> {
    packing::write(csv, &prep.rows).with_context(|| format!("writing {}", csv.display()))?;
    let mut s = box_scene(prep.lo, prep.hi);
    s.packing = Some(PackingCfg {
        file: PathBuf::from(csv.file_name().context("packing file name")?),
        material: "grain".into(),
    });
    scene::validate(&s)?;
    let dt = build_engine(&s, toml.parent().unwrap_or(Path::new(".")))?.world().dt;
    s.simulation.duration = steps as f64 * dt;
    s.simulation.output_interval = 1000;
    let text = format!(
        "# Written by hydem-bench (preparation v{PREP_VERSION}): {} grains, walls at the\n\
         # final positions of the preparation (isotropic stress {SIGMA:e} Pa).\n{}",
        prep.rows.len(),
        s.to_toml()
    );
    std::fs::write(toml, text).with_context(|| format!("writing {}", toml.display()))?;
    Ok(())
}

// ---------------------------------------------------------------- measurement

struct Sample {
    /// Requested thread count (0: one per core).
    requested: usize,
    threads: usize,
    secs: f64,
    /// CPU time of the whole process during the run, s.
    cpu: f64,
    /// CPU time of every other process during the run, s.
    others: f64,
    rate: f64,
    bytes: usize,
    contacts: usize,
    wall_contacts: usize,
    rebuilds: u64,
    unbalanced: [f64; 2],
    max_move: f64,
}

impl Sample {
    /// Other processes took more than 5 % of the run's wall time of CPU.
    fn contended(&self) -> bool {
        self.others > 0.05 * self.secs
    }
}

fn measure(loaded: &scene::LoadedScene, threads: usize, steps: u64) -> Result<Sample> {
    with_threads(threads, || -> Result<Sample> {
        let mut e = build_engine(&loaded.scene, &loaded.base_dir)?;
        let x0 = e.world().particles.pos.clone();
        // Timed as `hydem run` times its loop: from the first step, whose neighbour
        // list build is part of it.
        let c0 = cpu_seconds();
        let m0 = machine_busy_seconds();
        let t0 = Instant::now();
        e.compute_forces();
        let u0 = e.unbalanced_force_ratio();
        e.advance();
        for _ in 1..steps {
            e.step();
        }
        let secs = t0.elapsed().as_secs_f64();
        let cpu = cpu_seconds() - c0;
        let others = machine_busy_seconds() - m0 - cpu;
        e.compute_forces();
        let n = e.world().particles.len();
        let (pp, pw) = e.contact_count();
        let max_move = e
            .world()
            .particles
            .pos
            .iter()
            .zip(&x0)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        Ok(Sample {
            requested: threads,
            threads: rayon::current_num_threads(),
            secs,
            cpu,
            others,
            rate: n as f64 * steps as f64 / secs,
            bytes: e.memory_bytes(),
            contacts: pp,
            wall_contacts: pw,
            rebuilds: e.rebuilds(),
            unbalanced: [u0, e.unbalanced_force_ratio()],
            max_move,
        })
    })?
}

/// User plus system CPU time of the process so far, s (from /proc/self/stat).
fn cpu_seconds() -> f64 {
    let Ok(s) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    // Fields after the parenthesised command name; utime and stime are 14 and 15.
    let rest = s.rsplit_once(')').map(|x| x.1).unwrap_or("");
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |k: usize| f.get(k).and_then(|v| v.parse::<f64>().ok()).unwrap_or(f64::NAN);
    // Field 14 is the 12th after the name (state is field 3).
    (ticks(11) + ticks(12)) / 100.0
}

/// Busy CPU time of the whole machine so far, s (from /proc/stat), to tell how much
/// other processes ran during a measurement.
fn machine_busy_seconds() -> f64 {
    let Ok(s) = std::fs::read_to_string("/proc/stat") else {
        return f64::NAN;
    };
    let v: Vec<f64> = s
        .lines()
        .next()
        .unwrap_or("")
        .split_whitespace()
        .skip(1)
        .filter_map(|x| x.parse().ok())
        .collect();
    if v.len() < 5 {
        return f64::NAN;
    }
    // user nice system idle iowait irq softirq steal ...
    (v.iter().sum::<f64>() - v[3] - v[4]) / 100.0
}

/// Wait until other processes use under 5 % of one CPU for half a second, at most
/// `max_s` seconds; true when the machine became quiet.
fn wait_quiet(max_s: f64) -> bool {
    let t0 = Instant::now();
    loop {
        let b0 = machine_busy_seconds();
        std::thread::sleep(std::time::Duration::from_millis(500));
        let busy = machine_busy_seconds() - b0;
        if busy.is_nan() || busy < 0.025 {
            return true;
        }
        if t0.elapsed().as_secs_f64() >= max_s {
            return false;
        }
    }
}

fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(4).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "?".into())
}

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

fn status_kb(key: &str) -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with(key))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

fn benchmark(args: &Args, toml: &Path, loaded: &scene::LoadedScene, hwm_reset: bool) -> Result<()> {
    let rss_before = status_kb("VmRSS:").unwrap_or(0);
    // Packing figures, from the scene exactly as loaded.
    let t_build = Instant::now();
    let probe = build_engine(&loaded.scene, &loaded.base_dir)?;
    let build_secs = t_build.elapsed().as_secs_f64();
    let w = probe.world();
    let n = w.particles.len();
    let mut pairs = Vec::new();
    sphere_pairs(
        &mut CellGrid::default(),
        &w.particles.pos,
        &w.particles.radius,
        w.skin,
        &mut pairs,
    );
    let (lo, hi) = wall_box(w);
    let mean_r = w.particles.radius.iter().sum::<f64>() / n as f64;
    let skin = w.skin;
    println!(
        "hydem-bench: static packing, {n} grains, {} steps, law {}, dt {:.3e} s ({:.2} of critical), skin {:.3e} m ({:.2} mean r)",
        args.steps,
        probe.law_name(),
        w.dt,
        w.dt / probe.critical_dt(),
        w.skin,
        w.skin / mean_r
    );
    println!(
        "scene: {} (packing read and engine built in {:.3} s, not timed below)\n\
         box {:.3} x {:.3} x {:.3} mm  solid fraction {:.4}",
        toml.display(),
        build_secs,
        (hi.x - lo.x) * 1e3,
        (hi.y - lo.y) * 1e3,
        (hi.z - lo.z) * 1e3,
        solid_fraction(w)
    );
    drop(probe);

    let mut samples: Vec<Sample> = Vec::new();
    for rep in 0..args.repeats {
        for &t in &args.threads_list {
            if args.quiet_wait > 0.0 && !wait_quiet(args.quiet_wait) {
                eprintln!(
                    "  (the machine did not become idle in {} s; measuring anyway)",
                    args.quiet_wait
                );
            }
            let s = measure(loaded, t, args.steps)?;
            eprintln!(
                "  run {}  threads {}  {:.3} s  {:.3e} particle-steps/s  cpu {:.2} s ({:.0} % of threads x wall), \
                 other processes {:.2} cpu-s{}, load {}",
                rep + 1,
                s.threads,
                s.secs,
                s.rate,
                s.cpu,
                100.0 * s.cpu / (s.secs * s.threads as f64),
                s.others.max(0.0),
                if s.contended() { " CONTENDED" } else { "" },
                loadavg()
            );
            samples.push(s);
        }
    }

    let first = &samples[0];
    let (pp, pw) = (first.contacts, first.wall_contacts);
    println!(
        "contacts: {pp} particle-particle ({:.2} per grain), {pw} particle-wall; mean coordination {:.2}",
        pp as f64 / n as f64,
        (2 * pp + pw) as f64 / n as f64
    );
    println!(
        "neighbour pairs: {} ({:.2} per grain, {:.0} % touching); rebuilds in a run: {}",
        pairs.len(),
        pairs.len() as f64 / n as f64,
        100.0 * pp as f64 / pairs.len().max(1) as f64,
        first.rebuilds
    );
    println!(
        "static: unbalanced force ratio {:.2e} at step 0, {:.2e} at the end; largest displacement {:.2e} m ({:.3} of the skin)",
        first.unbalanced[0],
        first.unbalanced[1],
        first.max_move,
        first.max_move / skin
    );
    println!();
    println!(
        "{:>7} {:>14} {:>14} {:>10} {:>9} {:>9} {:>10} {:>5} {:>10}",
        "threads", "best p-st/s", "median p-st/s", "best s", "speedup", "(median)", "bytes/p", "runs", "contended"
    );
    let base = args.threads_list[0];
    // Best and median over the uncontended runs when there are any, else over all.
    let stats = |t: usize| {
        let all: Vec<&Sample> = samples.iter().filter(|s| s.requested == t).collect();
        let clean: Vec<&Sample> = all.iter().copied().filter(|s| !s.contended()).collect();
        let used = if clean.is_empty() { &all } else { &clean };
        let mut r: Vec<f64> = used.iter().map(|s| s.rate).collect();
        let best = r.iter().cloned().fold(0.0, f64::max);
        (best, median(&mut r), all.len(), all.len() - clean.len())
    };
    let (b0, m0, _, _) = stats(base);
    for &t in &args.threads_list {
        let (best, med, runs, contended) = stats(t);
        let bytes = samples
            .iter()
            .filter(|s| s.requested == t)
            .map(|s| s.bytes)
            .max()
            .unwrap_or(0);
        println!(
            "{:>7} {:>14.4e} {:>14.4e} {:>10.3} {:>8.2}x {:>8.2}x {:>10.0} {:>5} {:>10}",
            t,
            best,
            med,
            n as f64 * args.steps as f64 / best,
            best / b0,
            med / m0,
            bytes as f64 / n as f64,
            runs,
            contended
        );
    }
    println!();
    let hwm = status_kb("VmHWM:").unwrap_or(0);
    let rss = status_kb("VmRSS:").unwrap_or(0);
    println!(
        "peak RSS (VmHWM) {:.1} MiB{} = {:.0} bytes per grain; {:.1} MiB before the packing was read \
         (binary, libraries), so {:.0} bytes per grain above that; RSS now {:.1} MiB",
        hwm as f64 / 1024.0,
        if hwm_reset {
            " since just before the scene was loaded"
        } else {
            " of the whole process"
        },
        hwm as f64 * 1024.0 / n as f64,
        rss_before as f64 / 1024.0,
        hwm.saturating_sub(rss_before) as f64 * 1024.0 / n as f64,
        rss as f64 / 1024.0
    );
    let one = stats(1).0;
    let two = stats(2).0;
    let bytes = samples.iter().map(|s| s.bytes).max().unwrap_or(0) as f64 / n as f64;
    println!(
        "targets: 1 thread >= 8e6 p-st/s: {:.3e} ({}); 2 threads >= 1.8x: {}; <= 1024 bytes/grain: {:.0} ({})",
        one,
        verdict(one >= 8e6, one > 0.0),
        if one > 0.0 && two > 0.0 {
            format!("{:.2}x ({})", two / one, verdict(two / one >= 1.8, true))
        } else {
            "not measured".into()
        },
        bytes,
        verdict(bytes <= 1024.0, true)
    );
    Ok(())
}

fn verdict(ok: bool, measured: bool) -> &'static str {
    match (measured, ok) {
        (false, _) => "not measured",
        (true, true) => "met",
        (true, false) => "NOT met",
    }
}
