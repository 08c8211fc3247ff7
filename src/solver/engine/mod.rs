//! The engine: a scene compiled into state plus the stages one step runs.
//!
//! One step, as data flows:
//! `rebuild neighbour list if needed -> pair forces, then the wall contacts of the same
//! particles (parallel: pair forces straight into the particles private to one thread's
//! run of pairs, into slots for the shared ones; wall forces into slots) -> the walls'
//! totals (sequential, in slot order) -> bonds -> [controllers change wall velocities]
//! -> gather per particle (fixed order) fused with the integration (leapfrog with local
//! damping; parallel) -> move walls`.
//!
//! Parallel loops work on fixed-size chunks and every sum runs in a fixed order, so the
//! results are bitwise identical for any number of threads.

use crate::solver::contact::{geom, Body, ContactGeom, ContactLaw, Material, Stiffness};
use crate::solver::detect::{self, CellGrid};
use crate::solver::integrate;
use crate::solver::team::{Parts, Team};
use crate::solver::world::{Particles, Wall, WallShape};
use crate::V3;
use params::ParamTable;

/// Default Verlet skin as a fraction of the mean radius. Smaller means fewer listed
/// pairs that do not touch (a quarter of them at 0.1 in a dense packing) and more
/// rebuilds; at 0.025 a quasi-static specimen rebuilds every few thousand steps.
pub const DEFAULT_SKIN: f64 = 0.025;

/// Items per parallel task in the contact loops (fixed: determinism).
pub const CHUNK: usize = 256;

/// A setting outside its allowed range, named by the scene field it comes from (the
/// compile layer turns it into a [`crate::compile::scene::SceneError`] of the same
/// words).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("scene field `{field}` = {value}: must be {allowed}")]
pub struct Invalid {
    /// Dotted path of the field, e.g. `materials[0].kn`.
    pub field: String,
    /// The offending value.
    pub value: String,
    /// The allowed range, with unit.
    pub allowed: String,
}

/// Shorthand for an [`Invalid`]; long numbers are written short ([`short_number`]).
pub fn invalid(field: impl Into<String>, value: impl std::fmt::Display, allowed: impl Into<String>) -> Invalid {
    Invalid {
        field: field.into(),
        value: short_number(value.to_string()),
        allowed: allowed.into(),
    }
}

/// A number as written in messages: `1e300`, not 301 digits; other text unchanged.
pub fn short_number(text: String) -> String {
    match text.parse::<f64>() {
        Ok(x) if x.is_finite() && text.len() > 6 => {
            let e = format!("{x:e}");
            if e.len() < text.len() {
                e
            } else {
                text
            }
        }
        _ => text,
    }
}
/// Which critical time step an engine takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CriticalStep {
    /// Per particle, `sqrt(m / k)` and `sqrt(I / k_rot)` with `k` its stiffest single
    /// contact plus the sum of its intact bonds' stiffness; the smallest over particles.
    #[default]
    Estimate,
    /// `1 / omega_max` of the state as it stands (contacts and bonds, [`stiffness`]),
    /// capped at [`DENSE_CAP`] of the single-contact estimate without bonds (what a
    /// dense contact network measures: contacts form between two re-measurements,
    /// bonds do not).
    Measured,
}

impl CriticalStep {
    /// The default (serde's `skip_serializing_if`).
    pub fn is_estimate(&self) -> bool {
        *self == CriticalStep::Estimate
    }
}

/// The measured critical step of a dense contact network over the single-contact
/// estimate: 0.37 to 0.51 over the stability suite's packings from 1 kPa to 50 MPa
/// (any friction, stiffness ratio, size ratio); the cap of [`CriticalStep::Measured`].
pub const DENSE_CAP: f64 = 0.4;

/// How an engine sets its time step (from a scene's `[simulation]` and `[damping]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepRule {
    /// A fixed step, s, checked against the critical step; `None`: `dt_factor` of it.
    pub dt: Option<f64>,
    /// Which critical step.
    pub critical: CriticalStep,
    /// Fraction of the critical step taken when `dt` is `None`.
    pub dt_factor: f64,
    /// Normal viscous damping ratio, for the critical step.
    pub damping_beta: f64,
    /// Normal dashpot per unit effective mass, 1/s, for the critical step.
    pub damping_gamma: f64,
}

/// Everything that is not specific to the contact law.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct World {
    /// Particles.
    pub particles: Particles,
    /// Walls.
    pub walls: Vec<Wall>,
    /// Material table.
    pub materials: Vec<Material>,
    /// Time step, s.
    pub dt: f64,
    /// Simulated time, s.
    pub time: f64,
    /// Steps done.
    pub step: u64,
    /// Gravity, m/s^2.
    pub gravity: V3,
    /// Cundall local damping coefficient.
    pub local_damping: f64,
    /// Verlet skin, m.
    pub skin: f64,
    /// Bonds between particles (empty: the bond pass does not run).
    pub bonds: crate::solver::bond::Bonds,
    /// Material of the hydrate particles, if any: they count as void in the mineral
    /// void ratio e = (Vv + Vh) / Vm.
    pub hydrate_material: Option<u16>,
    /// Rigid clumps (empty: the clump pass does not run).
    #[serde(default)]
    pub clumps: crate::solver::rigid::Clumps,
}

/// Energy bookkeeping, J.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Energies {
    /// Kinetic energy (translation and rotation), at synchronised velocities.
    pub kinetic: f64,
    /// Elastic energy stored in contacts.
    pub elastic: f64,
    /// Gravitational potential, `-sum m g . x`.
    pub potential: f64,
    /// Energy dissipated so far by contacts (dashpots, slip) and local damping.
    pub dissipated: f64,
    /// Work done on the particles by moving walls so far.
    pub external_work: f64,
}

impl Energies {
    /// `kinetic + elastic + potential + dissipated - external_work`: constant in an
    /// exact integration.
    pub fn balance(&self) -> f64 {
        self.kinetic + self.elastic + self.potential + self.dissipated - self.external_work
    }
}

/// One contact, for measurement (stress, force chains).
#[derive(Clone, Copy, Debug)]
pub struct ContactRecord {
    /// Particle A (index into the particle arrays; its id is `particles.id[a]`).
    pub a: u32,
    /// Particle B, or `None` for a wall contact.
    pub b: Option<u32>,
    /// Wall index for wall contacts.
    pub wall: Option<u16>,
    /// Contact point, m.
    pub point: V3,
    /// Unit normal from A to B.
    pub normal: V3,
    /// Force on A, N.
    pub force: V3,
    /// True for a bond (not a contact: coordination numbers skip it).
    pub bond: bool,
}

/// The law-independent interface of an engine, used by protocols and the CLI. Calls
/// through it happen per step or per run, never per contact.
pub trait Engine: Send {
    /// Shared state.
    fn world(&self) -> &World;
    /// Shared state, mutable. After moving or resizing particles or walls by hand,
    /// call [`Engine::invalidate_neighbours`].
    fn world_mut(&mut self) -> &mut World;
    /// Force the neighbour list to be rebuilt at the next step.
    fn invalidate_neighbours(&mut self);
    /// Compute contact forces and the net force on every particle for the current
    /// positions (first half of a step; measurements may follow).
    fn compute_forces(&mut self);
    /// Integrate, move walls and advance time (second half of a step).
    fn advance(&mut self);
    /// One whole step; `control` runs after the contact forces (wall forces are
    /// known) and before integration, and may change wall velocities. Faster than
    /// `compute_forces` + `advance`: the per-particle gather is fused with integration.
    fn step_with(&mut self, control: &mut dyn FnMut(&mut World));
    /// One whole step without control.
    fn step(&mut self) {
        self.step_with(&mut |_| {});
    }
    /// Energies; call between `compute_forces` and `advance`.
    fn energies(&self) -> Energies;
    /// Touching contacts: (particle-particle, particle-wall).
    fn contact_count(&self) -> (usize, usize);
    /// Mean |net force| on free particles over mean |contact force|; call between
    /// `compute_forces` and `advance`.
    fn unbalanced_force_ratio(&self) -> f64;
    /// The critical time step estimate, s.
    fn critical_dt(&self) -> f64;
    /// The critical time step measured on the state as it stands, s: `1 / omega_max`
    /// of the linearised contacts and bonds ([`stiffness`]); infinite when nothing
    /// touches.
    fn measured_critical_dt(&self) -> f64;
    /// The contact law's name.
    fn law_name(&self) -> &'static str;
    /// Neighbour-list rebuilds so far.
    fn rebuilds(&self) -> u64;
    /// Bytes held by particles, contacts and the neighbour structures.
    fn memory_bytes(&self) -> usize;
    /// Every touching contact with its force (after `compute_forces`), then every
    /// intact bond (`bond: true`).
    fn contacts(&self) -> Vec<ContactRecord>;
    /// Re-estimate the critical time step (after adding particles or bonds) and, when
    /// the scene sets the step by `dt_factor`, take that fraction of it. Errors when a
    /// scene's fixed `dt` is above the new critical step.
    fn retime(&mut self) -> Result<f64, Invalid>;
    /// Append particles (ids continue the numbering); the neighbour list is rebuilt at
    /// the next step. Call [`Engine::retime`] afterwards.
    fn add_particles(&mut self, new: &[NewParticle]);
    /// Remove the particles with `keep[i] == false` (their contacts and bonds go too;
    /// the survivors keep their contact histories and order).
    fn remove_particles(&mut self, keep: &[bool]);
    /// The whole dynamic state (world, neighbour lists with their parameters and
    /// histories, Verlet references, energy ledger), for a checkpoint; call between
    /// steps (after `advance`, not between `compute_forces` and `advance`).
    fn save_state(&self) -> Vec<u8>;
    /// The largest overlap of a listed pair or wall contact over the smaller radius
    /// (wall: the particle's), for the guards; `None` without any overlap.
    fn worst_overlap(&self) -> Option<Overlap>;
    /// Replace the state by one from [`Engine::save_state`] of an engine of the same
    /// law; the run then continues bit for bit as the saved one would have.
    fn load_state(&mut self, bytes: &[u8]) -> Result<(), String>;
}

/// An overlap, for the guards.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Overlap {
    /// Overlap over the smaller radius.
    pub fraction: f64,
    /// Particle A (slot).
    pub a: u32,
    /// Particle B (slot), for a pair.
    pub b: Option<u32>,
    /// Wall index, for a wall contact.
    pub wall: Option<u16>,
}

/// What [`Engine::save_state`] writes: with the law's settings (from the scene) this
/// is everything the next step reads.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(bound = "P: serde::Serialize + serde::de::DeserializeOwned, H: serde::Serialize + serde::de::DeserializeOwned")]
struct SavedState<P, H> {
    law: String,
    world: World,
    dt_crit: f64,
    pairs: Vec<[u32; 2]>,
    pair_params: Vec<P>,
    pair_hist: Vec<H>,
    wall_pairs: Vec<(u16, u32)>,
    wall_params: Vec<P>,
    wall_hist: Vec<H>,
    ref_pos: Vec<V3>,
    ref_radius: Vec<f64>,
    wall_ref: Vec<Wall>,
    max_disp: f64,
    needs_rebuild: bool,
    rebuilds: u64,
    dissipated: f64,
    external_work: f64,
}

/// A particle to add to a running engine.
#[derive(Clone, Copy, Debug)]
pub struct NewParticle {
    /// Centre, m.
    pub pos: V3,
    /// Radius, m.
    pub radius: f64,
    /// Radius whose mass and inertia the particle gets, m (growth and shrinking keep
    /// the full-size mass, so the time step holds).
    pub mass_radius: f64,
    /// Density, kg/m^3 (scaled, if density scaling applies).
    pub density: f64,
    /// Material index.
    pub material: u16,
}

/// Output of one particle pair for the current step.
#[derive(Clone, Copy, Debug, Default)]
struct PairSlot {
    /// Force on i.
    f: V3,
    /// Torque on i.
    ti: V3,
    /// Torque on j.
    tj: V3,
}

/// Output of one particle-wall candidate.
#[derive(Clone, Copy, Debug, Default)]
struct WallSlot {
    f: V3,
    t: V3,
    /// Velocity of the wall surface at the contact, for the external work.
    vw: V3,
    /// Outward normal (particle to wall), for the radial force of cylinders.
    n: V3,
    touching: bool,
}

/// The engine for one contact law.
pub struct Simulation<L: ContactLaw> {
    /// Shared state.
    pub world: World,
    law: L,
    // the law's properties of each material of the world (same order)
    props: Vec<L::Props>,
    dt_crit: f64,
    // particle pairs within the skin, sorted by (i, j)
    pairs: Vec<[u32; 2]>,
    pair_params: ParamTable<L::Params>,
    pair_hist: Vec<L::History>,
    pair_out: Vec<PairSlot>,
    // every pair slot written at the last force pass (else only those of shared
    // particles)
    slots_complete: bool,
    // the pair slots in runs of whole chunks, one per team member, and the first
    // particle of each run's range (`index_groups`); per particle, whether its forces
    // are gathered from the slots
    group_chunks: Vec<usize>,
    group_wchunks: Vec<usize>,
    group_lo: Vec<usize>,
    shared: Vec<bool>,
    // where the runs are cut (fractions of the slots), the time each took since the
    // cuts last moved (ns) and the passes since then
    group_frac: Vec<f64>,
    group_ns: Vec<u64>,
    group_passes: u32,
    // per particle: its pair slots as the first (a range) and as the second (CSR)
    first_start: Vec<u32>,
    second_start: Vec<u32>,
    second: Vec<u32>,
    // particle-wall candidates (wall, particle), sorted by particle then wall
    // ([`wall_key`]): a particle's wall slots are a range, and each run of pair slots
    // takes the wall chunks of its particles (`group_wchunks`)
    wall_pairs: Vec<(u16, u32)>,
    wall_params: ParamTable<L::Params>,
    wall_hist: Vec<L::History>,
    wall_out: Vec<WallSlot>,
    // Verlet bookkeeping
    grid: CellGrid,
    ref_pos: Vec<V3>,
    ref_radius: Vec<f64>,
    wall_ref: Vec<Wall>,
    max_disp: f64,
    needs_rebuild: bool,
    forces_gathered: bool,
    rebuilds: u64,
    // per particle: its wall slots (a range)
    wall_start: Vec<u32>,
    // one value per parallel chunk, summed in order (determinism)
    pair_sums: Vec<f64>,
    wall_sums: Vec<f64>,
    particle_sums: Vec<f64>,
    // bonds: output slots, per-particle CSR (high bit: the B side), the bond count the
    // CSR was built for, and per pair slot whether an intact cohesive bond suspends the
    // contact law (empty when there is no cohesive bond)
    bond_out: Vec<crate::solver::bond::BondOut>,
    badj_start: Vec<u32>,
    badj: Vec<u32>,
    bonds_indexed: usize,
    suppress: Vec<bool>,
    bond_sums: Vec<f64>,
    // time-step settings of the scene, for `retime`
    dt_factor: Option<f64>,
    dt_fixed: Option<f64>,
    critical: CriticalStep,
    damping_beta: f64,
    damping_gamma: f64,
    // energy ledger
    dissipated: f64,
    external_work: f64,
    // the threads of the per-step regions (made at the first step, remade when the
    // thread count changes)
    team: Option<Team>,
}

/// The team of `slot`, made (or remade) with as many threads as rayon's pool the
/// caller runs in (`-j`), at most one per core: a team thread without a core of its
/// own only spins (the results are the same for any team size).
fn team_of(slot: &mut Option<Team>) -> &mut Team {
    static CORES: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    let cores = *CORES.get_or_init(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let want = rayon::current_num_threads().min(cores);
    if slot.as_ref().is_none_or(|t| t.size() != want) {
        *slot = None; // the old team's threads end first
        *slot = Some(Team::new(want));
    }
    slot.as_mut().expect("just made")
}

const J_FLAG: u32 = 1 << 31;

/// The order of the particle-wall candidates `(wall, particle)`: by particle, then
/// wall. Each wall still meets its particles in increasing order, so its totals sum
/// in the same order as with candidates sorted by wall; a particle's wall slots are
/// in wall order, as the gather always added them.
#[inline]
fn wall_key(&(w, i): &(u16, u32)) -> (u32, u16) {
    (i, w)
}

impl<L: ContactLaw> Simulation<L> {
    /// The engine of `law` around a built `world` (particles sorted, walls named,
    /// materials resolved) with its time-step rule: every material in use is checked
    /// against the law, then the critical step is estimated and the step set.
    pub fn new(law: L, world: World, rule: StepRule) -> Result<Self, Invalid> {
        let mut sim = Simulation::with_world(rule, law, world);
        sim.resolve_props()?;
        sim.dt_crit = sim.critical_step();
        if !sim.dt_crit.is_finite() && rule.dt.is_none() {
            return Err(invalid(
                "simulation.dt",
                "absent",
                "given when no free particle has a stiff contact (the critical time step is then unbounded)",
            ));
        }
        let dt = match rule.dt {
            Some(dt) => {
                if dt > sim.dt_crit {
                    return Err(invalid(
                        "simulation.dt",
                        format!("{dt:e} s"),
                        format!(
                            "at most the critical time step {:e} s (or leave dt out and set dt_factor)",
                            sim.dt_crit
                        ),
                    ));
                }
                dt
            }
            None => rule.dt_factor * sim.dt_crit,
        };
        sim.world.dt = dt;
        Ok(sim)
    }

    /// The law's properties of every material (`props`): a material in use must have
    /// what the law needs (the error names `materials[k].<field>`); one not in use
    /// yet gets them if it can (or the default, and is checked once it is used).
    pub(super) fn resolve_props(&mut self) -> Result<(), Invalid> {
        let w = &self.world;
        let mut props = Vec::with_capacity(w.materials.len());
        for (k, m) in w.materials.iter().enumerate() {
            let used_by_particle = w.particles.material.iter().any(|&pm| pm as usize == k);
            let used_by_wall = w.walls.iter().any(|wall| wall.material as usize == k);
            props.push(match self.law.props(m, !used_by_particle) {
                Ok(p) => p,
                Err(_) if !(used_by_particle || used_by_wall) => L::Props::default(),
                Err((field, value, allowed)) => {
                    let value = if value.is_nan() {
                        "missing".to_string()
                    } else {
                        value.to_string()
                    };
                    return Err(invalid(format!("materials[{k}].{field}"), value, allowed));
                }
            });
        }
        self.props = props;
        Ok(())
    }

    /// The engine around `world` with the law and the time-step rule; empty neighbour
    /// lists (built at the first step).
    fn with_world(rule: StepRule, law: L, world: World) -> Self {
        Simulation {
            world,
            law,
            props: Vec::new(),
            dt_crit: 0.0,
            pairs: Vec::new(),
            pair_params: ParamTable::default(),
            pair_hist: Vec::new(),
            pair_out: Vec::new(),
            slots_complete: false,
            group_chunks: Vec::new(),
            group_wchunks: Vec::new(),
            group_lo: Vec::new(),
            shared: Vec::new(),
            group_frac: Vec::new(),
            group_ns: Vec::new(),
            group_passes: 0,
            first_start: Vec::new(),
            second_start: Vec::new(),
            second: Vec::new(),
            wall_pairs: Vec::new(),
            wall_params: ParamTable::default(),
            wall_hist: Vec::new(),
            wall_out: Vec::new(),
            grid: CellGrid::default(),
            ref_pos: Vec::new(),
            ref_radius: Vec::new(),
            wall_ref: Vec::new(),
            max_disp: 0.0,
            needs_rebuild: true,
            forces_gathered: false,
            rebuilds: 0,
            wall_start: Vec::new(),
            pair_sums: Vec::new(),
            wall_sums: Vec::new(),
            particle_sums: Vec::new(),
            bond_out: Vec::new(),
            badj_start: Vec::new(),
            badj: Vec::new(),
            bonds_indexed: 0,
            suppress: Vec::new(),
            bond_sums: Vec::new(),
            dt_factor: rule.dt.is_none().then_some(rule.dt_factor),
            dt_fixed: rule.dt,
            critical: rule.critical,
            damping_beta: rule.damping_beta,
            damping_gamma: rule.damping_gamma,
            dissipated: 0.0,
            external_work: 0.0,
            team: None,
        }
    }

    /// An engine of `law` and `rule` holding a state from [`Engine::save_state`]
    /// (`hydem resume`): no particle is generated or read.
    pub fn restore(law: L, rule: StepRule, bytes: &[u8]) -> Result<Self, String> {
        let world = World {
            particles: Particles::default(),
            walls: Vec::new(),
            materials: Vec::new(),
            dt: 0.0,
            time: 0.0,
            step: 0,
            gravity: V3::zeros(),
            local_damping: 0.0,
            skin: 0.0,
            bonds: crate::solver::bond::Bonds::default(),
            hydrate_material: None,
            clumps: Default::default(),
        };
        let mut sim = Simulation::with_world(rule, law, world);
        sim.load_state(bytes)?;
        Ok(sim)
    }
}

#[cfg(test)]
mod tests;

mod api;
mod kernels;
mod params;
mod pipeline;
pub mod stiffness;
