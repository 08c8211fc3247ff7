//! What a run will cost, before it runs: steps, memory and wall time.
//!
//! Two phases. [`particles`] reads only the scene (no engine is built, so a scene
//! asking for 1e8 grains is judged before anything is allocated): the particle count
//! and the memory it needs, at [`BYTES_PER_PARTICLE`] plus a fixed base. Once the
//! engine is built, [`steps`] gives the time step and the steps of every stage; stages
//! that end on a criterion (relaxation, consolidation) count at their limit and are
//! marked so. [`measure_rate`] times the step loop on a small packing on this machine
//! and thread count, from which the wall time follows.
//!
//! A run is refused (unless `--force`) when its memory exceeds the memory available on
//! the machine (`MemAvailable` of /proc/meminfo) or its steps exceed [`MAX_STEPS`].

use crate::compile::scene::{Habit, LoadedScene, Scene};
use crate::solver::engine::{CriticalStep, Engine, DENSE_CAP};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Engine memory per particle, bytes: particles, contacts, neighbour lists and
/// histories measured on the dense triaxial specimens (750 B per grain at a mean
/// coordination of 5; `summary.json`'s `bytes_per_particle`), rounded up.
pub const BYTES_PER_PARTICLE: u64 = 1024;
/// A hydrate particle with its bonds, bytes.
pub const BYTES_PER_HYDRATE_PARTICLE: u64 = 1536;
/// Memory of the process besides the engine (binary, buffers, output), bytes.
pub const BASE_BYTES: u64 = 32 << 20;
/// The largest step count a run may take without `--force`: 1e9 steps, about a day
/// for a thousand grains on one core, longer than any run of the study (the full-size
/// hydrate runs take of order 1e7).
pub const MAX_STEPS: u64 = 1_000_000_000;

/// The most output a run may write without `--force`: 20 GB, a hundred times the
/// largest run of the study (a full-size shear with VTK snapshots every 1% strain).
pub const MAX_OUTPUT_BYTES: u64 = 20_000_000_000;
/// One series row, bytes (about 30 columns of full-precision numbers).
pub const BYTES_PER_ROW: u64 = 800;
/// One VTK snapshot per particle, bytes (the particle and its share of the contacts).
pub const VTK_BYTES_PER_PARTICLE: u64 = 400;

/// The output of the run whose steps `est` holds, with VTK snapshots if `vtk_every` is
/// given (every that many steps of a plain run, shear rows of a triaxial one): the
/// series at one row per `output_interval` steps (a plain run) or per 10,000 steps and
/// per `output_strain` of the shear (a triaxial run), and the snapshots.
pub fn output(est: &mut Estimate, scene: &Scene, vtk_every: Option<u64>) {
    let (_, all) = est.steps();
    // A plain run snapshots every `vtk_every` steps, a triaxial run every `vtk_every`
    // shear rows.
    let (rows, snapshots) = match &scene.triaxial {
        None => (
            all / scene.simulation.output_interval.max(1) + 2,
            vtk_every.map_or(0, |k| all / k.max(1) + 1),
        ),
        Some(t) => {
            let shear = (t.axial_strain / t.output_strain).ceil().min(1e12) as u64 + 1;
            (all / 10_000 + shear + 1, vtk_every.map_or(0, |k| shear / k.max(1) + 1))
        }
    };
    let n = (est.particles + est.hydrate_particles) as u64;
    est.output_bytes = rows
        .saturating_mul(BYTES_PER_ROW)
        .saturating_add(snapshots.saturating_mul(n).saturating_mul(VTK_BYTES_PER_PARTICLE));
}

/// One stage's steps.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct StageSteps {
    /// Stage name.
    pub stage: String,
    /// Steps (the limit, when `bounded`).
    pub steps: u64,
    /// The stage ends on a criterion: `steps` is its limit, usually far from reached.
    pub bounded: bool,
    /// Particles during the stage.
    pub particles: usize,
}

/// What a run will cost.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Estimate {
    /// Particles at the start (grains, or the scene's particles).
    pub particles: usize,
    /// Hydrate particles the placement adds (distributed hydrate; from Sh and the pore
    /// volume at the target porosity).
    pub hydrate_particles: usize,
    /// Memory the run needs, bytes.
    pub memory_bytes: u64,
    /// Memory available on this machine when estimated, bytes (None: unknown).
    pub available_memory_bytes: Option<u64>,
    /// Time step, s (before any hydrate), once the engine is built.
    pub dt: Option<f64>,
    /// Time step after the hydrate placement (estimated), s.
    pub dt_hydrate: Option<f64>,
    /// Steps by stage.
    pub stages: Vec<StageSteps>,
    /// Measured particle-steps per second on this machine and thread count.
    pub particle_steps_per_s: Option<f64>,
    /// Of `memory_bytes`: the neighbour pairs of a Verlet skin wider than the default.
    #[serde(default)]
    pub pair_bytes: u64,
    /// What the run writes: its series rows and its VTK snapshots (at their limits),
    /// bytes, once the steps are known.
    #[serde(default)]
    pub output_bytes: u64,
}

impl Estimate {
    /// Set the particle count (a specimen read from a file) and the memory it needs.
    pub fn set_particles(&mut self, n: usize) {
        self.particles = n;
        self.memory_bytes = BASE_BYTES
            + n as u64 * BYTES_PER_PARTICLE
            + self.hydrate_particles as u64 * BYTES_PER_HYDRATE_PARTICLE
            + self.pair_bytes;
    }

    /// Steps of the stages of fixed length, and of all stages at their limits.
    pub fn steps(&self) -> (u64, u64) {
        let fixed = self.stages.iter().filter(|s| !s.bounded).map(|s| s.steps).sum();
        let all = self.stages.iter().fold(0u64, |a, s| a.saturating_add(s.steps));
        (fixed, all)
    }

    /// Wall time, s: of the stages of fixed length, and with the bounded stages at their
    /// limits (None without a measured rate).
    pub fn wall_time_s(&self) -> Option<[f64; 2]> {
        let rate = self.particle_steps_per_s?;
        let work = |all: bool| {
            self.stages
                .iter()
                .filter(|s| all || !s.bounded)
                .map(|s| s.steps as f64 * s.particles as f64)
                .sum::<f64>()
        };
        Some([work(false) / rate, work(true) / rate])
    }

    /// Why the run must not start without `--force`, if so.
    pub fn refusal(&self) -> Option<String> {
        if let Some(avail) = self.available_memory_bytes {
            if self.memory_bytes > avail {
                return Some(format!(
                    "needs about {} of memory, {} is available",
                    bytes(self.memory_bytes),
                    bytes(avail)
                ));
            }
        }
        let (_, all) = self.steps();
        if all > MAX_STEPS {
            return Some(format!(
                "takes up to {} steps, beyond the limit of {} (check simulation.dt, simulation.duration and the \
                 rates)",
                count(all as f64),
                count(MAX_STEPS as f64)
            ));
        }
        if self.output_bytes > MAX_OUTPUT_BYTES {
            return Some(format!(
                "writes up to {} of output, beyond the limit of {} (check simulation.output_interval and --vtk-every)",
                bytes(self.output_bytes),
                bytes(MAX_OUTPUT_BYTES)
            ));
        }
        None
    }

    /// One line: particles, steps, memory and wall time.
    pub fn line(&self) -> String {
        let (fixed, all) = self.steps();
        let mut s = format!("{} particles", count(self.particles as f64));
        if self.hydrate_particles > 0 {
            s += &format!(" + about {} hydrate", count(self.hydrate_particles as f64));
        }
        if let Some(dt) = self.dt {
            s += &format!(", dt {dt:.2e} s");
        }
        if let Some(dt) = self.dt_hydrate {
            s += &format!(" ({dt:.1e} s with hydrate)");
        }
        if !self.stages.is_empty() {
            if fixed == all {
                s += &format!(", {} steps", count(all as f64));
            } else {
                s += &format!(
                    ", {} steps + up to {} more in stages that end on a criterion",
                    count(fixed as f64),
                    count((all - fixed) as f64)
                );
            }
        }
        s += &format!(", memory {}", bytes(self.memory_bytes));
        if let (Some(w), Some(r)) = (self.wall_time_s(), self.particle_steps_per_s) {
            if w[0] < w[1] {
                s += &format!(", wall time {} (at most {})", duration(w[0]), duration(w[1]));
            } else {
                s += &format!(", wall time {}", duration(w[0]));
            }
            s += &format!(" at {r:.2e} particle-steps/s measured here");
        }
        s
    }
}

/// A count in a short form: 1,234 or 1.2e9.
fn count(x: f64) -> String {
    if x < 1e6 {
        let n = x.round() as u64;
        let s = n.to_string();
        let mut out = String::new();
        for (k, c) in s.chars().enumerate() {
            if k > 0 && (s.len() - k).is_multiple_of(3) {
                out.push(',');
            }
            out.push(c);
        }
        out
    } else {
        format!("{x:.2e}")
    }
}

fn bytes(b: u64) -> String {
    let b = b as f64;
    if b >= 1e9 {
        format!("{:.1} GB", b / 1e9)
    } else {
        format!("{:.0} MB", (b / 1e6).max(1.0))
    }
}

/// A duration in s, min or h, for people.
pub fn duration(s: f64) -> String {
    if s < 120.0 {
        format!("{s:.1} s")
    } else if s < 7200.0 {
        format!("{:.0} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

/// `MemAvailable` of /proc/meminfo, bytes.
pub fn available_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Memory of one neighbour pair beyond those [`BYTES_PER_PARTICLE`] counts, bytes: its
/// entry in the pair list and in its sorted copy, and a contact-history slot; 110 B
/// measured (900 grains with a 5 cm skin, 405,000 pairs: 45 MB more resident memory
/// than with the default skin), rounded up.
pub const BYTES_PER_PAIR: u64 = 128;

/// The pairs a Verlet skin wider than the default adds, in bytes: a sphere of radius
/// `2 r + skin` around a grain of the smallest radius `r` holds at most
/// `0.64 ((2 r + skin) / r)^3` centres (0.64: the densest random packing), capped at
/// every other particle; the default skin's share is already in
/// [`BYTES_PER_PARTICLE`].
fn skin_bytes(s: &Scene, n: usize) -> u64 {
    let Some(skin) = s.simulation.skin else { return 0 };
    let radii = s
        .triaxial
        .as_ref()
        .map(|t| 0.5 * t.diameter_min)
        .into_iter()
        .chain(s.generate.as_ref().map(|g| 0.5 * g.diameter_min))
        .chain(s.particles.iter().map(|p| p.radius));
    let r = radii.filter(|r| *r > 0.0).fold(f64::INFINITY, f64::min);
    if !r.is_finite() || skin.is_nan() || skin <= 0.0 {
        return 0;
    }
    let within = |skin: f64| (0.64 * ((2.0 * r + skin) / r).powi(3)).min(n.saturating_sub(1) as f64);
    let extra = (within(skin) - within(crate::solver::engine::DEFAULT_SKIN * r)).max(0.0);
    (0.5 * n as f64 * extra * BYTES_PER_PAIR as f64).min(u64::MAX as f64 / 2.0) as u64
}

/// Phase 1, from the scene alone: particles and memory.
pub fn particles(loaded: &LoadedScene) -> Estimate {
    let s = &loaded.scene;
    let (n, hydrate) = match &s.triaxial {
        Some(t) => {
            let n = crate::study::protocol::grain_generator(t).count;
            (n, hydrate_count(s, n))
        }
        None => {
            let packing = s.packing.as_ref().map_or(0, |p| {
                std::fs::read(loaded.base_dir.join(&p.file))
                    .map(|b| b.iter().filter(|&&c| c == b'\n').count().saturating_sub(1))
                    .unwrap_or(0)
            });
            (
                s.particles.len() + packing + s.generate.as_ref().map_or(0, |g| g.count),
                0,
            )
        }
    };
    Estimate {
        particles: n,
        hydrate_particles: hydrate,
        memory_bytes: BASE_BYTES
            + n as u64 * BYTES_PER_PARTICLE
            + hydrate as u64 * BYTES_PER_HYDRATE_PARTICLE
            + skin_bytes(s, n + hydrate),
        pair_bytes: skin_bytes(s, n + hydrate),
        output_bytes: 0,
        available_memory_bytes: available_memory(),
        dt: None,
        dt_hydrate: None,
        stages: Vec::new(),
        particle_steps_per_s: None,
    }
}

/// Hydrate particles of a distributed-hydrate scene with `grains` grains: Sh of the
/// pore volume at the target (or count-implied) porosity over one particle's volume.
fn hydrate_count(s: &Scene, grains: usize) -> usize {
    let (Some(t), Some(h)) = (&s.triaxial, &s.hydrate) else {
        return 0;
    };
    if h.habit != Habit::Distributed {
        return 0;
    }
    let v = PI * 0.25 * t.diameter * t.diameter * t.height;
    let d = 0.5 * (t.diameter_min + t.diameter_max);
    let solid = grains as f64 * PI / 6.0 * d * d * d;
    let pore = (v - solid).max(0.0);
    (h.saturation * pore / (PI / 6.0 * h.diameter.powi(3))).round() as usize
}

/// Phase 2, with the engine built from the scene: the time step and the steps of
/// every stage.
pub fn steps(est: &mut Estimate, scene: &Scene, e: &dyn Engine) {
    let dt = e.world().dt;
    est.dt = Some(dt);
    let limit = |dt: f64| (scene.simulation.duration / dt).ceil().min(u64::MAX as f64) as u64;
    let n = e.world().particles.len();
    est.particles = n;
    let stage = |name: &str, steps: u64, bounded: bool, particles: usize| StageSteps {
        stage: name.into(),
        steps,
        bounded,
        particles,
    };
    let Some(t) = &scene.triaxial else {
        est.stages = vec![stage(
            "run",
            (scene.simulation.duration / dt).round().max(1.0) as u64,
            false,
            n,
        )];
        return;
    };
    let mut stages = vec![
        stage("prepare: growth", t.growth_steps, false, n),
        stage("prepare: relaxation", limit(dt) / 10, true, n),
        stage("consolidate", limit(dt), true, n),
    ];
    let mut dt_shear = dt;
    let mut n_shear = n;
    if let Some(h) = &scene.hydrate {
        if h.habit == Habit::Distributed && est.hydrate_particles > 0 {
            let dth = hydrate_dt(scene, h, e);
            est.dt_hydrate = Some(dth);
            dt_shear = dth;
            n_shear = n + est.hydrate_particles;
            let growth = match h.formation {
                // No growth: placement among fixed grains, then the settling.
                crate::compile::scene::Formation::NoLoad => 0,
                crate::compile::scene::Formation::Push => h.growth_steps,
                // At most the shear's local rate (hydrate::slow_growth_steps).
                crate::compile::scene::Formation::SlowPush => {
                    let d_mean = 0.5 * (t.diameter_min + t.diameter_max);
                    let (rate, _) = crate::study::protocol::shear_rate(scene, t, &[0.5 * d_mean]);
                    let dr = 0.5 * h.diameter * (1.0 - h.initial_scale);
                    ((dr / (rate * d_mean * dth)).ceil().min(1e9) as u64).max(h.growth_steps)
                }
            };
            if growth > 0 {
                stages.push(stage("hydrate: growth", growth, false, n_shear));
            }
            stages.push(stage("hydrate: relaxation", h.relax_steps, true, n_shear));
        } else if h.habit == Habit::Patchy && h.saturation > 0.0 && h.patches == crate::compile::scene::Patches::Bonded
        {
            let dth = patchy_dt(scene, h, e);
            est.dt_hydrate = Some(dth);
            dt_shear = dth;
        }
    }
    // The grains' mean diameter from the size range (the run uses the drawn sizes).
    let d_mean = 0.5 * (t.diameter_min + t.diameter_max);
    let (rate, _) = crate::study::protocol::shear_rate(scene, t, &[0.5 * d_mean]);
    let shear = (t.axial_strain / rate / dt_shear).ceil().min(limit(dt_shear) as f64) as u64;
    stages.push(stage("shear", shear, scene.dissociation.is_some(), n_shear));
    if let Some(d) = &scene.dissociation {
        stages.push(stage(
            "dissociate",
            ((d.duration + d.settle) / dt_shear).ceil().min(u64::MAX as f64) as u64,
            false,
            n_shear,
        ));
    }
    est.stages = stages;
}

/// The time step once the hydrate is in (an estimate; the run computes it from the
/// placed particles): the grains' step scaled by sqrt(m k) of the lightest hydrate
/// particle against the lightest grain, with its stiffest contact and two bonds (with
/// [`CriticalStep::Measured`], each against its cap).
fn hydrate_dt(scene: &Scene, h: &crate::compile::scene::HydrateCfg, e: &dyn Engine) -> f64 {
    let dt = e.world().dt;
    let p = &e.world().particles;
    let Some(t) = &scene.triaxial else { return dt };
    let kn = |name: &str| {
        scene
            .material(name)
            .and_then(|m| m.kn.map(|k| k.max(m.ks.unwrap_or(k))))
            .unwrap_or(f64::NAN)
    };
    let series = |a: f64, b: f64| match scene.contact.stiffness_rule {
        crate::compile::scene::StiffnessRule::Ball => a * b / (a + b),
        crate::compile::scene::StiffnessRule::Contact => a.max(b),
    };
    let (kg, kh) = (kn(&t.material), kn(h.material.as_deref().unwrap_or("")));
    let m_grain = p.mass.iter().cloned().fold(f64::INFINITY, f64::min);
    let rh = 0.5 * h.diameter;
    let rho_h = h
        .material
        .as_deref()
        .and_then(|m| scene.material(m))
        .map_or(2650.0, |m| m.density)
        * h.density_scale;
    let m_h = rho_h * 4.0 / 3.0 * PI * rh.powi(3);
    let spec = crate::study::protocol::hydrate::bond_spec(h, rh, rh);
    let (k_bond, _) = crate::solver::bond::stiffness(&spec, rh, rh, rh);
    let k_contact = series(kh, kh).max(series(kh, kg));
    let k_g = series(kg, kg);
    let of = |k: f64| ((m_h / k) / (m_grain / k_g)).sqrt();
    let ratio = match scene.simulation.critical_step {
        CriticalStep::Estimate => of(k_contact + 2.0 * k_bond),
        // The grains' step is the cap (a dense network); the hydrate's the bonded
        // estimate (what the stability suite measures on bonded hydrate) or its own cap.
        CriticalStep::Measured => (of(k_contact + 2.0 * k_bond) / DENSE_CAP).min(of(k_contact)),
    };
    if ratio.is_finite() && ratio > 0.0 {
        dt * ratio.min(1.0)
    } else {
        dt
    }
}

/// Bonds of a grain inside a patch, for [`patchy_dt`]: the clusters grow through
/// neighbours in contact (coordination 4-5 in the loose specimens).
const PATCH_BONDS: f64 = 4.0;

/// The time step once the patches are bonded (an estimate): the grains' step scaled by
/// sqrt(k) of the lightest grain's contact against the same with [`PATCH_BONDS`]
/// bonds (with [`CriticalStep::Measured`], the bonded step against the cap).
fn patchy_dt(scene: &Scene, h: &crate::compile::scene::HydrateCfg, e: &dyn Engine) -> f64 {
    let dt = e.world().dt;
    let p = &e.world().particles;
    let Some(t) = &scene.triaxial else { return dt };
    let Some(kg) = scene
        .material(&t.material)
        .and_then(|m| m.kn.map(|k| k.max(m.ks.unwrap_or(k))))
    else {
        return dt;
    };
    let k_contact = match scene.contact.stiffness_rule {
        crate::compile::scene::StiffnessRule::Ball => 0.5 * kg,
        crate::compile::scene::StiffnessRule::Contact => kg,
    };
    let r = p.radius.iter().cloned().fold(f64::INFINITY, f64::min);
    let spec = crate::study::protocol::hydrate::bond_spec(h, r, r);
    let (k_bond, _) = crate::solver::bond::stiffness(&spec, r, r, r);
    let mut ratio = (k_contact / (k_contact + PATCH_BONDS * k_bond)).sqrt();
    if scene.simulation.critical_step == CriticalStep::Measured {
        ratio /= DENSE_CAP;
    }
    if ratio.is_finite() && ratio > 0.0 {
        dt * ratio.min(1.0)
    } else {
        dt
    }
}

/// Particle-steps per second of the step loop on this machine, in the current thread
/// pool: a simple cubic lattice of 1,000 grains overlapping by 1e-3 of their diameter,
/// held by six walls that overlap the outer layer as much (2.7 contacts per grain and
/// 0.6 wall contacts, as a dense packing's 2.5 and 0.4), linear law, stepped for about
/// 0.15 s of wall time. Without the walls the lattice flies apart within the probe and
/// measures a gas of free particles, 2.5-4x faster than a packing (the first version
/// did); confined, it is within 5% of `hydem-bench`'s 1,000-grain packing, run by run.
pub fn measure_rate() -> Option<f64> {
    let mut e = rate_probe()?;
    for _ in 0..10 {
        e.step();
    }
    let n = e.world().particles.len() as f64;
    let t0 = std::time::Instant::now();
    let mut steps = 0u64;
    let mut batch = 10u64;
    while t0.elapsed().as_secs_f64() < 0.15 {
        for _ in 0..batch {
            e.step();
        }
        steps += batch;
        batch = (batch * 2).min(200);
    }
    Some(n * steps as f64 / t0.elapsed().as_secs_f64())
}

/// The engine of [`measure_rate`].
fn rate_probe() -> Option<Box<dyn Engine>> {
    let side = 10usize;
    let r = 0.36e-3;
    let a = 2.0 * r * (1.0 - 1e-3);
    let mut text = String::from(
        "[simulation]\nduration = 1.0\ndt_factor = 0.3\noutput_interval = 1000000\n[damping]\nlocal = 0.7\n\
         [[materials]]\nname = \"g\"\nkn = 1e7\nfriction = 0.5\n",
    );
    text += &crate::compile::scene::box_walls_toml(-0.5 * a, (side as f64 - 0.5) * a, "g");
    for i in 0..side {
        for j in 0..side {
            for k in 0..side {
                text += &format!(
                    "[[particles]]\nposition = [{:e}, {:e}, {:e}]\nradius = {r:e}\nmaterial = \"g\"\n",
                    i as f64 * a,
                    j as f64 * a,
                    k as f64 * a
                );
            }
        }
    }
    let scene = crate::compile::scene::parse(&text, "rate probe").ok()?;
    crate::compile::build::build_engine(&scene, std::path::Path::new(".")).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn loaded(name: &str) -> LoadedScene {
        let p = crate::compile::scene::presets::find(name).expect("preset");
        LoadedScene {
            scene: crate::compile::scene::parse(p.toml, p.name).unwrap(),
            base_dir: ".".into(),
            text: p.toml.into(),
            source: None,
        }
    }

    #[test]
    fn the_grain_count_and_memory_come_from_the_scene_alone() {
        let mut l = loaded("dense-1mpa-small");
        let e = particles(&l);
        assert!((900..1200).contains(&e.particles), "{}", e.particles);
        assert_eq!(e.memory_bytes, BASE_BYTES + e.particles as u64 * BYTES_PER_PARTICLE);
        // 1e8 grains: judged without building anything.
        let t = l.scene.triaxial.as_mut().unwrap();
        t.porosity = None;
        t.count = Some(100_000_000);
        let big = particles(&l);
        assert_eq!(big.particles, 100_000_000);
        assert!(big.memory_bytes > 100_000_000 * 1000);
    }

    #[test]
    fn distributed_hydrate_adds_its_particles_and_a_shorter_step() {
        let l = loaded("hydrate-dist-sh20-small");
        let mut est = particles(&l);
        assert!(est.hydrate_particles > 1000, "{}", est.hydrate_particles);
        let (e, _) = crate::study::protocol::build(&l.scene, l.scene.triaxial.as_ref().unwrap()).unwrap();
        steps(&mut est, &l.scene, e.as_ref());
        let (dt, dth) = (est.dt.unwrap(), est.dt_hydrate.unwrap());
        assert!(dth < 0.5 * dt, "{dt} {dth}");
        assert!(est.stages.iter().any(|s| s.stage == "hydrate: growth"));
        let (fixed, all) = est.steps();
        assert!(fixed > 0 && all > fixed);
    }

    #[test]
    fn the_rate_probe_stays_a_dense_packing() {
        // Every lattice contact and wall contact holds over far more steps than a probe
        // takes (a free lattice flew apart and measured a gas).
        let mut e = rate_probe().unwrap();
        for _ in 0..3000 {
            e.step();
        }
        e.compute_forces();
        assert_eq!(e.contact_count(), (2700, 600));
    }

    #[test]
    fn a_runaway_step_count_is_refused() {
        let mut est = particles(&loaded("dense-1mpa-small"));
        est.available_memory_bytes = Some(u64::MAX);
        est.stages = vec![StageSteps {
            stage: "run".into(),
            steps: MAX_STEPS + 1,
            bounded: false,
            particles: 10,
        }];
        assert!(est.refusal().unwrap().contains("beyond the limit"));
        est.stages[0].steps = 10;
        assert!(est.refusal().is_none());
        est.available_memory_bytes = Some(1);
        assert!(est.refusal().unwrap().contains("memory"));
    }
}
