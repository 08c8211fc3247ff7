//! The engine: a scene compiled into state plus the stages one step runs.
//!
//! One step, as data flows:
//! `rebuild neighbour list if needed -> pair forces (parallel, one slot per pair) ->
//! gather per particle (parallel, fixed order) -> wall contacts (parallel compute,
//! sequential apply) -> [controllers change wall velocities] -> integrate
//! (leapfrog with local damping) -> move walls`.
//!
//! Parallel loops work on fixed-size chunks and every sum runs in a fixed order, so the
//! results are bitwise identical for any number of threads.

use crate::solver::contact::{geom, Body, ContactGeom, ContactLaw, Material, Stiffness};
use crate::solver::detect::{self, CellGrid};
use crate::solver::integrate;
use crate::solver::world::{Particles, Wall, WallShape};
use crate::V3;
use rayon::prelude::*;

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
/// How an engine sets its time step (from a scene's `[simulation]` and `[damping]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepRule {
    /// A fixed step, s, checked against the critical step; `None`: `dt_factor` of it.
    pub dt: Option<f64>,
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
    dt_crit: f64,
    // particle pairs within the skin, sorted by (i, j)
    pairs: Vec<[u32; 2]>,
    pair_params: Vec<L::Params>,
    pair_hist: Vec<L::History>,
    pair_out: Vec<PairSlot>,
    // per particle: the pair slots it belongs to (high bit set when it is the j side)
    adj_start: Vec<u32>,
    adj: Vec<u32>,
    // particle-wall candidates, sorted by (wall, particle)
    wall_pairs: Vec<(u16, u32)>,
    wall_params: Vec<L::Params>,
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
    // per-particle wall slots (CSR), like `adj` for pairs
    wadj_start: Vec<u32>,
    wadj: Vec<u32>,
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
    damping_beta: f64,
    damping_gamma: f64,
    // energy ledger
    dissipated: f64,
    external_work: f64,
}

const J_FLAG: u32 = 1 << 31;

impl<L: ContactLaw> Simulation<L> {
    /// The engine of `law` around a built `world` (particles sorted, walls named,
    /// materials resolved) with its time-step rule: every material in use is checked
    /// against the law, then the critical step is estimated and the step set.
    pub fn new(law: L, world: World, rule: StepRule) -> Result<Self, Invalid> {
        // Every material in use must have what the law needs.
        for (k, m) in world.materials.iter().enumerate() {
            let used_by_particle = world.particles.material.iter().any(|&pm| pm as usize == k);
            let used_by_wall = world.walls.iter().any(|w| w.material as usize == k);
            if used_by_particle || used_by_wall {
                law.check_material(m, !used_by_particle)
                    .map_err(|(field, value, allowed)| {
                        let value = if value.is_nan() {
                            "missing".to_string()
                        } else {
                            value.to_string()
                        };
                        invalid(format!("materials[{k}].{field}"), value, allowed)
                    })?;
            }
        }
        let mut sim = Simulation::with_world(rule, law, world);
        sim.dt_crit = sim.estimate_critical_dt(rule.damping_beta, rule.damping_gamma);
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

    /// The engine around `world` with the law and the time-step rule; empty neighbour
    /// lists (built at the first step).
    fn with_world(rule: StepRule, law: L, world: World) -> Self {
        Simulation {
            world,
            law,
            dt_crit: 0.0,
            pairs: Vec::new(),
            pair_params: Vec::new(),
            pair_hist: Vec::new(),
            pair_out: Vec::new(),
            adj_start: Vec::new(),
            adj: Vec::new(),
            wall_pairs: Vec::new(),
            wall_params: Vec::new(),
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
            wadj_start: Vec::new(),
            wadj: Vec::new(),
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
            damping_beta: rule.damping_beta,
            damping_gamma: rule.damping_gamma,
            dissipated: 0.0,
            external_work: 0.0,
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
        };
        let mut sim = Simulation::with_world(rule, law, world);
        sim.load_state(bytes)?;
        Ok(sim)
    }

    /// Critical time step, s: the smallest over particles of `sqrt(m / k)` for
    /// translation and `sqrt(I / (ks r^2))` for rotation, k the stiffest single contact
    /// the particle can make (with any material in the scene, walls included), times
    /// `sqrt(1 + beta^2) - beta` for a viscous damping ratio beta.
    fn estimate_critical_dt(&self, beta: f64, gamma: f64) -> f64 {
        let p = &self.world.particles;
        let mats = &self.world.materials;
        // Partner bodies: the smallest and the largest particle of each material (the
        // stiffness may grow with the partner's size, as in Hertz), and each wall.
        let mut partners: Vec<(u16, f64, f64)> = Vec::new();
        for k in 0..mats.len() as u16 {
            let of_k = || (0..p.len()).filter(|&i| p.material[i] == k);
            let smallest = of_k().min_by(|&a, &b| p.radius[a].total_cmp(&p.radius[b]));
            let largest = of_k().max_by(|&a, &b| p.radius[a].total_cmp(&p.radius[b]));
            for i in smallest.into_iter().chain(largest) {
                partners.push((k, p.radius[i], p.mass[i]));
            }
        }
        for w in &self.world.walls {
            partners.push((w.material, f64::INFINITY, f64::INFINITY));
        }
        let rmin = p.radius.iter().cloned().fold(f64::INFINITY, f64::min);
        // Intact bonds add their stiffness to both particles (summed: a grain may carry
        // many bonds, and they are stiffer than its contacts).
        let (mut bond_tran, mut bond_rot) = (vec![0.0; p.len()], vec![0.0; p.len()]);
        let bonds = &self.world.bonds;
        for k in 0..bonds.len() {
            if !bonds.intact[k] {
                continue;
            }
            let (a, b) = (bonds.a[k] as usize, bonds.b[k] as usize);
            let (ra, rb) = (p.radius[a], p.radius[b]);
            for (i, r) in [(a, ra), (b, rb)] {
                let (t, rot) = crate::solver::bond::stiffness(&bonds.spec[k], ra, rb, r);
                bond_tran[i] += t;
                bond_rot[i] += rot;
            }
        }
        let mut dt = f64::INFINITY;
        for i in 0..p.len() {
            if p.is_fixed(i) {
                continue;
            }
            let a = Body {
                material: &mats[p.material[i] as usize],
                radius: p.radius[i],
                mass: p.mass[i],
            };
            let mut k = Stiffness::default();
            for &(m, r, mass) in &partners {
                let b = Body {
                    material: &mats[m as usize],
                    radius: r,
                    mass,
                };
                let s = self.law.stiffness_bound(&self.law.params(&a, &b), 0.01 * rmin);
                k.normal = k.normal.max(s.normal);
                k.tangential = k.tangential.max(s.tangential);
            }
            let kt = k.normal.max(k.tangential) + bond_tran[i];
            // Damping ratio of this particle's stiffest contact: the scene's ratio plus
            // that of a mass-proportional dashpot gamma m (against a wall, m* = m).
            let b = if kt > 0.0 {
                beta + 0.5 * gamma * (p.mass[i] / kt).sqrt()
            } else {
                beta
            };
            let reduce = (1.0 + b * b).sqrt() - b;
            if kt > 0.0 {
                dt = dt.min((p.mass[i] / kt).sqrt() * reduce);
            }
            let k_rot = k.tangential * p.radius[i] * p.radius[i] + bond_rot[i];
            if k_rot > 0.0 {
                dt = dt.min((p.inertia[i] / k_rot).sqrt() * reduce);
            }
        }
        dt
    }

    fn rebuild(&mut self) {
        let w = &self.world;
        let p = &w.particles;
        let mut pairs = std::mem::take(&mut self.pairs);
        let old_pairs = pairs.clone();
        detect::sphere_pairs(&mut self.grid, &p.pos, &p.radius, w.skin, &mut pairs);
        // Carry histories over by a merge of the two sorted lists.
        let mut hist = vec![L::History::default(); pairs.len()];
        let mut k = 0;
        for (slot, pr) in pairs.iter().enumerate() {
            while k < old_pairs.len() && old_pairs[k] < *pr {
                k += 1;
            }
            if k < old_pairs.len() && old_pairs[k] == *pr {
                hist[slot] = self.pair_hist[k];
            }
        }
        let mats = &w.materials;
        let body = |i: usize| Body {
            material: &mats[p.material[i] as usize],
            radius: p.radius[i],
            mass: p.mass[i],
        };
        self.pair_params = pairs
            .par_iter()
            .map(|&[i, j]| self.law.params(&body(i as usize), &body(j as usize)))
            .collect();
        self.pair_hist = hist;
        self.pairs = pairs;
        let n = p.len();

        // Particle-wall candidates.
        let mut wall_pairs = Vec::new();
        for (wi, wall) in w.walls.iter().enumerate() {
            for i in 0..n {
                if wall.gap(&p.pos[i], p.radius[i]) < w.skin {
                    wall_pairs.push((wi as u16, i as u32));
                }
            }
        }
        let mut whist = vec![L::History::default(); wall_pairs.len()];
        let mut k = 0;
        for (slot, pr) in wall_pairs.iter().enumerate() {
            while k < self.wall_pairs.len() && self.wall_pairs[k] < *pr {
                k += 1;
            }
            if k < self.wall_pairs.len() && self.wall_pairs[k] == *pr {
                whist[slot] = self.wall_hist[k];
            }
        }
        self.wall_params = wall_pairs
            .iter()
            .map(|&(wi, i)| {
                let wall_body = Body {
                    material: &mats[w.walls[wi as usize].material as usize],
                    radius: f64::INFINITY,
                    mass: f64::INFINITY,
                };
                self.law.params(&body(i as usize), &wall_body)
            })
            .collect();
        self.wall_hist = whist;
        self.wall_pairs = wall_pairs;

        self.ref_pos.clone_from(&p.pos);
        self.ref_radius.clone_from(&p.radius);
        self.wall_ref.clone_from(&w.walls);
        self.max_disp = 0.0;
        self.needs_rebuild = false;
        self.rebuilds += 1;
        self.index_lists();
    }

    /// Everything derived from the pair and wall lists: per-particle adjacency (CSR,
    /// slot order), output slots, per-chunk sums, the bond index.
    fn index_lists(&mut self) {
        let n = self.world.particles.len();
        self.pair_out.clear();
        self.pair_out.resize(self.pairs.len(), PairSlot::default());
        self.wall_out.clear();
        self.wall_out.resize(self.wall_pairs.len(), WallSlot::default());
        // Adjacency in slot order, so each particle sums its contacts in a fixed order.
        self.adj_start.clear();
        self.adj_start.resize(n + 1, 0);
        for &[i, j] in &self.pairs {
            self.adj_start[i as usize + 1] += 1;
            self.adj_start[j as usize + 1] += 1;
        }
        for i in 0..n {
            self.adj_start[i + 1] += self.adj_start[i];
        }
        self.adj.clear();
        self.adj.resize(2 * self.pairs.len(), 0);
        let mut fill: Vec<u32> = self.adj_start[..n].to_vec();
        for (slot, &[i, j]) in self.pairs.iter().enumerate() {
            self.adj[fill[i as usize] as usize] = slot as u32;
            fill[i as usize] += 1;
            self.adj[fill[j as usize] as usize] = slot as u32 | J_FLAG;
            fill[j as usize] += 1;
        }
        self.wadj_start.clear();
        self.wadj_start.resize(n + 1, 0);
        for &(_, i) in &self.wall_pairs {
            self.wadj_start[i as usize + 1] += 1;
        }
        for i in 0..n {
            self.wadj_start[i + 1] += self.wadj_start[i];
        }
        self.wadj.clear();
        self.wadj.resize(self.wall_pairs.len(), 0);
        let mut fill: Vec<u32> = self.wadj_start[..n].to_vec();
        for (slot, &(_, i)) in self.wall_pairs.iter().enumerate() {
            self.wadj[fill[i as usize] as usize] = slot as u32;
            fill[i as usize] += 1;
        }
        self.pair_sums.resize(self.pairs.len().div_ceil(CHUNK), 0.0);
        self.wall_sums.resize(self.wall_pairs.len().div_ceil(CHUNK), 0.0);
        self.particle_sums.resize(n.div_ceil(integrate::CHUNK), 0.0);
        if !self.world.bonds.is_empty() {
            self.index_bonds();
        }
    }

    /// Largest distance any wall moved since the last rebuild, m.
    fn wall_drift(&self) -> f64 {
        let mut d: f64 = 0.0;
        for (w, r) in self.world.walls.iter().zip(&self.wall_ref) {
            d = d.max(match (&w.shape, &r.shape) {
                (WallShape::Plane { point, .. }, WallShape::Plane { point: p0, .. }) => (point - p0).norm(),
                (
                    WallShape::Cylinder { center, radius, .. },
                    WallShape::Cylinder {
                        center: c0, radius: r0, ..
                    },
                ) => (center - c0).norm() + (radius - r0).abs(),
                _ => f64::INFINITY,
            });
        }
        d
    }

    fn rebuild_if_needed(&mut self) {
        let skin = self.world.skin;
        if self.needs_rebuild
            || self.ref_pos.len() != self.world.particles.len()
            || self.wall_ref.len() != self.world.walls.len()
            || 2.0 * self.max_disp >= skin
            || self.max_disp + self.wall_drift() >= skin
        {
            self.rebuild();
        }
    }

    /// Pair and wall contact forces into their slots (one parallel region), then the
    /// totals on each wall (sequential, in slot order).
    fn contact_forces(&mut self) {
        let w = &mut self.world;
        let (law, dt, p, walls) = (&self.law, w.dt, &w.particles, &w.walls);
        let (pairs, pair_params, pair_hist, pair_out, pair_sums) = (
            &self.pairs,
            &self.pair_params,
            &mut self.pair_hist,
            &mut self.pair_out,
            &mut self.pair_sums,
        );
        let (wall_pairs, wall_params, wall_hist, wall_out, wall_sums) = (
            &self.wall_pairs,
            &self.wall_params,
            &mut self.wall_hist,
            &mut self.wall_out,
            &mut self.wall_sums,
        );
        let suppress = &self.suppress;
        rayon::join(
            || pair_kernel(law, dt, p, pairs, pair_params, pair_hist, pair_out, pair_sums, suppress),
            || {
                wall_kernel(
                    law,
                    dt,
                    p,
                    walls,
                    wall_pairs,
                    wall_params,
                    wall_hist,
                    wall_out,
                    wall_sums,
                )
            },
        );
        self.dissipated += self.pair_sums.iter().sum::<f64>() + self.wall_sums.iter().sum::<f64>();
        self.external_work += wall_totals(&mut w.walls, &self.wall_pairs, &self.wall_out, dt);
        if !self.world.bonds.is_empty() {
            self.bond_pass();
        }
    }

    /// Per-particle bond lists (CSR, in bond order) and the pair slots whose contact
    /// law an intact cohesive bond suspends; run when bonds or particles changed.
    fn index_bonds(&mut self) {
        let n = self.world.particles.len();
        let bonds = &self.world.bonds;
        self.badj_start.clear();
        self.badj.clear();
        self.bond_out.clear();
        self.bond_out
            .resize(bonds.len(), crate::solver::bond::BondOut::default());
        self.bond_sums.resize(bonds.len().div_ceil(CHUNK), 0.0);
        if !bonds.is_empty() {
            self.badj_start.resize(n + 1, 0);
            for k in 0..bonds.len() {
                self.badj_start[bonds.a[k] as usize + 1] += 1;
                self.badj_start[bonds.b[k] as usize + 1] += 1;
            }
            for i in 0..n {
                self.badj_start[i + 1] += self.badj_start[i];
            }
            self.badj.resize(2 * bonds.len(), 0);
            let mut fill: Vec<u32> = self.badj_start[..n].to_vec();
            for k in 0..bonds.len() {
                let (a, b) = (bonds.a[k] as usize, bonds.b[k] as usize);
                self.badj[fill[a] as usize] = k as u32;
                fill[a] += 1;
                self.badj[fill[b] as usize] = k as u32 | J_FLAG;
                fill[b] += 1;
            }
        }
        self.bonds_indexed = bonds.len();
        self.mark_suppressed();
    }

    /// Pair slots with an intact cohesive bond (a merge of two sorted lists).
    fn mark_suppressed(&mut self) {
        let bonds = &self.world.bonds;
        let mut cohesive: Vec<[u32; 2]> = (0..bonds.len())
            .filter(|&k| bonds.intact[k] && bonds.spec[k].law == crate::solver::bond::BondLaw::Cohesive)
            .map(|k| [bonds.a[k], bonds.b[k]])
            .collect();
        self.suppress.clear();
        if cohesive.is_empty() {
            return;
        }
        cohesive.sort_unstable();
        self.suppress.resize(self.pairs.len(), false);
        let mut k = 0;
        for (slot, pr) in self.pairs.iter().enumerate() {
            while k < cohesive.len() && cohesive[k] < *pr {
                k += 1;
            }
            self.suppress[slot] = k < cohesive.len() && cohesive[k] == *pr;
        }
    }

    /// Bond forces into their slots (parallel, one slot per bond), then the breaks in
    /// bond order (sequential: the log and the energy ledger are deterministic).
    fn bond_pass(&mut self) {
        if self.bonds_indexed != self.world.bonds.len() || self.badj_start.len() != self.world.particles.len() + 1 {
            self.index_bonds();
        }
        let w = &mut self.world;
        let (p, dt) = (&w.particles, w.dt);
        let bonds = &mut w.bonds;
        let (a, b, spec, intact) = (&bonds.a, &bonds.b, &bonds.spec, &bonds.intact);
        bonds
            .state
            .par_chunks_mut(CHUNK)
            .zip(self.bond_out.par_chunks_mut(CHUNK))
            .enumerate()
            .for_each(|(c, (state, out))| {
                for k in 0..state.len() {
                    let g = c * CHUNK + k;
                    if !intact[g] {
                        out[k] = crate::solver::bond::BondOut::default();
                        continue;
                    }
                    let (i, j) = (a[g] as usize, b[g] as usize);
                    let pair = crate::solver::bond::Pair {
                        xa: p.pos[i],
                        xb: p.pos[j],
                        ra: p.radius[i],
                        rb: p.radius[j],
                        va: p.vel[i],
                        vb: p.vel[j],
                        wa: p.omega[i],
                        wb: p.omega[j],
                    };
                    let before = state[k];
                    out[k] = crate::solver::bond::advance(&spec[g], &mut state[k], &pair, dt);
                    if out[k].broke.is_some() {
                        // Keep what it held for the energy ledger (below).
                        state[k] = before;
                    }
                }
            });
        let mut any_cohesive_broke = false;
        for k in 0..bonds.len() {
            let Some(mode) = self.bond_out[k].broke else {
                continue;
            };
            let (i, j) = (bonds.a[k] as usize, bonds.b[k] as usize);
            // The energy the bond held is released (counted as dissipated).
            self.dissipated +=
                crate::solver::bond::elastic_energy(&bonds.spec[k], &bonds.state[k], p.radius[i], p.radius[j]);
            bonds.state[k] = crate::solver::bond::BondState::default();
            bonds.intact[k] = false;
            any_cohesive_broke |= bonds.spec[k].law == crate::solver::bond::BondLaw::Cohesive;
            let x = self.bond_out[k].point;
            bonds.breaks.push(crate::solver::bond::BreakEvent {
                step: w.step,
                time: w.time,
                position: [x.x, x.y, x.z],
                ids: [p.id[i], p.id[j]],
                mode,
                stresses: self.bond_out[k].stresses,
            });
        }
        if any_cohesive_broke {
            self.mark_suppressed();
        }
    }

    /// Net force and torque on every particle (parallel, fixed order).
    fn gather(&mut self) {
        let slots = Slots {
            gravity: self.world.gravity,
            badj_start: &self.badj_start,
            badj: &self.badj,
            bond_out: &self.bond_out,
            adj_start: &self.adj_start,
            adj: &self.adj,
            pair_out: &self.pair_out,
            wadj_start: &self.wadj_start,
            wadj: &self.wadj,
            wall_out: &self.wall_out,
        };
        let p = &mut self.world.particles;
        p.force
            .par_chunks_mut(CHUNK)
            .zip(p.torque.par_chunks_mut(CHUNK))
            .zip(p.mass.par_chunks(CHUNK))
            .enumerate()
            .for_each(|(c, ((force, torque), mass))| {
                for k in 0..force.len() {
                    (force[k], torque[k]) = slots.net(c * CHUNK + k, mass[k]);
                }
            });
    }

    /// Integrate (gathering the forces first when `gather`), move walls, advance time.
    fn integrate(&mut self, gather: bool) {
        let slots = Slots {
            gravity: self.world.gravity,
            badj_start: &self.badj_start,
            badj: &self.badj,
            bond_out: &self.bond_out,
            adj_start: &self.adj_start,
            adj: &self.adj,
            pair_out: &self.pair_out,
            wadj_start: &self.wadj_start,
            wadj: &self.wadj,
            wall_out: &self.wall_out,
        };
        let w = &mut self.world;
        let (dt, alpha) = (w.dt, w.local_damping);
        let (disp, diss) = if gather {
            let net = |i: usize, m: f64, f: &mut V3, t: &mut V3| (*f, *t) = slots.net(i, m);
            integrate::leapfrog(
                &mut w.particles,
                dt,
                alpha,
                &self.ref_pos,
                &self.ref_radius,
                &mut self.particle_sums,
                net,
            )
        } else {
            let keep = |_: usize, _: f64, _: &mut V3, _: &mut V3| {};
            integrate::leapfrog(
                &mut w.particles,
                dt,
                alpha,
                &self.ref_pos,
                &self.ref_radius,
                &mut self.particle_sums,
                keep,
            )
        };
        self.max_disp = disp;
        self.dissipated += diss;
        for wall in &mut w.walls {
            wall.advance(dt);
        }
        w.time += dt;
        w.step += 1;
    }
}

/// Read-only view of the contact slots for gathering per particle.
struct Slots<'a> {
    gravity: V3,
    badj_start: &'a [u32],
    badj: &'a [u32],
    bond_out: &'a [crate::solver::bond::BondOut],
    adj_start: &'a [u32],
    adj: &'a [u32],
    pair_out: &'a [PairSlot],
    wadj_start: &'a [u32],
    wadj: &'a [u32],
    wall_out: &'a [WallSlot],
}

impl Slots<'_> {
    /// Net force and torque on particle `i` of mass `mass`: gravity, its pair slots
    /// in slot order, then its wall slots in slot order.
    #[inline(always)]
    fn net(&self, i: usize, mass: f64) -> (V3, V3) {
        let mut f = self.gravity * mass;
        let mut t = V3::zeros();
        for &e in &self.adj[self.adj_start[i] as usize..self.adj_start[i + 1] as usize] {
            let s = &self.pair_out[(e & !J_FLAG) as usize];
            if e & J_FLAG == 0 {
                f += s.f;
                t += s.ti;
            } else {
                f -= s.f;
                t += s.tj;
            }
        }
        for &e in &self.wadj[self.wadj_start[i] as usize..self.wadj_start[i + 1] as usize] {
            let s = &self.wall_out[e as usize];
            f += s.f;
            t += s.t;
        }
        if !self.badj_start.is_empty() {
            for &e in &self.badj[self.badj_start[i] as usize..self.badj_start[i + 1] as usize] {
                let s = &self.bond_out[(e & !J_FLAG) as usize];
                if e & J_FLAG == 0 {
                    f += s.f;
                    t += s.ta;
                } else {
                    f -= s.f;
                    t += s.tb;
                }
            }
        }
        (f, t)
    }
}

/// Forces of every particle pair into its slot; `sums` gets the energy dissipated per
/// chunk.
#[allow(clippy::too_many_arguments)]
fn pair_kernel<L: ContactLaw>(
    law: &L,
    dt: f64,
    p: &Particles,
    pairs: &[[u32; 2]],
    params: &[L::Params],
    hist: &mut [L::History],
    out: &mut [PairSlot],
    sums: &mut [f64],
    suppress: &[bool],
) {
    let (pos, vel, omega, radius) = (&p.pos, &p.vel, &p.omega, &p.radius);
    pairs
        .par_chunks(CHUNK)
        .zip(params.par_chunks(CHUNK))
        .zip(hist.par_chunks_mut(CHUNK))
        .zip(out.par_chunks_mut(CHUNK))
        .zip(sums.par_iter_mut())
        .enumerate()
        .for_each(|(c, ((((pairs, params), hist), out), diss))| {
            let mut d = 0.0;
            for k in 0..pairs.len() {
                if !suppress.is_empty() && suppress[c * CHUNK + k] {
                    // An intact cohesive bond is this pair's interaction.
                    hist[k] = L::History::default();
                    out[k] = PairSlot::default();
                    continue;
                }
                let [i, j] = pairs[k];
                let (i, j) = (i as usize, j as usize);
                let Some(t) = geom::sphere_sphere(&pos[i], radius[i], &pos[j], radius[j]) else {
                    hist[k] = L::History::default();
                    out[k] = PairSlot::default();
                    continue;
                };
                let ca = t.normal * t.arm_a;
                let cb = -t.normal * t.arm_b;
                let g = ContactGeom {
                    normal: t.normal,
                    overlap: t.overlap,
                    vrel: (vel[i] + omega[i].cross(&ca)) - (vel[j] + omega[j].cross(&cb)),
                    omega_a: omega[i],
                    omega_b: omega[j],
                };
                let c = law.force(&params[k], &g, &mut hist[k], dt);
                d += c.dissipated;
                let (mut ti, mut tj) = (ca.cross(&c.force), cb.cross(&(-c.force)));
                if L::MOMENTS {
                    ti += c.moment;
                    tj -= c.moment;
                }
                out[k] = PairSlot { f: c.force, ti, tj };
            }
            *diss = d;
        });
}

/// Forces of every particle-wall candidate into its slot.
#[allow(clippy::too_many_arguments)]
fn wall_kernel<L: ContactLaw>(
    law: &L,
    dt: f64,
    p: &Particles,
    walls: &[Wall],
    wall_pairs: &[(u16, u32)],
    params: &[L::Params],
    hist: &mut [L::History],
    out: &mut [WallSlot],
    sums: &mut [f64],
) {
    wall_pairs
        .par_chunks(CHUNK)
        .zip(params.par_chunks(CHUNK))
        .zip(hist.par_chunks_mut(CHUNK))
        .zip(out.par_chunks_mut(CHUNK))
        .zip(sums.par_iter_mut())
        .for_each(|((((pairs, params), hist), out), diss)| {
            let mut d = 0.0;
            for k in 0..pairs.len() {
                let (wi, i) = (pairs[k].0 as usize, pairs[k].1 as usize);
                let wall = &walls[wi];
                let touch = match &wall.shape {
                    WallShape::Plane { point, normal } => geom::sphere_plane(&p.pos[i], p.radius[i], point, normal),
                    WallShape::Cylinder { center, axis, radius } => {
                        geom::sphere_in_cylinder(&p.pos[i], p.radius[i], center, axis, *radius)
                    }
                };
                let Some(t) = touch else {
                    hist[k] = L::History::default();
                    out[k] = WallSlot::default();
                    continue;
                };
                let ca = t.normal * t.arm_a;
                let vw = wall.surface_velocity(&t.normal);
                let g = ContactGeom {
                    normal: t.normal,
                    overlap: t.overlap,
                    vrel: p.vel[i] + p.omega[i].cross(&ca) - vw,
                    omega_a: p.omega[i],
                    omega_b: V3::zeros(),
                };
                let c = law.force(&params[k], &g, &mut hist[k], dt);
                d += c.dissipated;
                let mut torque = ca.cross(&c.force);
                if L::MOMENTS {
                    torque += c.moment;
                }
                out[k] = WallSlot {
                    f: c.force,
                    t: torque,
                    vw,
                    n: t.normal,
                    touching: true,
                };
            }
            *diss = d;
        });
}

/// Force, radial force and contact count of each wall from the slots, in slot order;
/// returns the work the walls did on the particles during the step (J).
fn wall_totals(walls: &mut [Wall], wall_pairs: &[(u16, u32)], out: &[WallSlot], dt: f64) -> f64 {
    for wall in walls.iter_mut() {
        wall.force = V3::zeros();
        wall.radial_force = 0.0;
        wall.contacts = 0;
    }
    let mut work = 0.0;
    for (s, &(wi, _)) in out.iter().zip(wall_pairs) {
        if !s.touching {
            continue;
        }
        let wall = &mut walls[wi as usize];
        wall.force -= s.f;
        wall.radial_force -= s.f.dot(&s.n);
        wall.contacts += 1;
        work += s.f.dot(&s.vw) * dt;
    }
    work
}

impl<L: ContactLaw> Engine for Simulation<L> {
    fn world(&self) -> &World {
        &self.world
    }
    fn world_mut(&mut self) -> &mut World {
        &mut self.world
    }
    fn invalidate_neighbours(&mut self) {
        self.needs_rebuild = true;
    }

    fn compute_forces(&mut self) {
        self.rebuild_if_needed();
        self.contact_forces();
        self.gather();
        self.forces_gathered = true;
    }

    fn advance(&mut self) {
        let gather = !self.forces_gathered;
        self.integrate(gather);
        self.forces_gathered = false;
    }

    fn step_with(&mut self, control: &mut dyn FnMut(&mut World)) {
        self.rebuild_if_needed();
        self.contact_forces();
        control(&mut self.world);
        // Gathering and integrating in one parallel pass saves a synchronisation.
        self.integrate(true);
        self.forces_gathered = false;
    }

    fn energies(&self) -> Energies {
        let w = &self.world;
        let p = &w.particles;
        let h = 0.5 * w.dt;
        let mut kinetic = 0.0;
        let mut potential = 0.0;
        for i in 0..p.len() {
            let v = p.vel[i] + p.force[i] * (p.inv_mass[i] * h);
            let om = p.omega[i] + p.torque[i] * (p.inv_inertia[i] * h);
            kinetic += 0.5 * p.mass[i] * v.norm_squared() + 0.5 * p.inertia[i] * om.norm_squared();
            potential -= p.mass[i] * w.gravity.dot(&p.pos[i]);
        }
        let mut elastic = 0.0;
        for (k, &[i, j]) in self.pairs.iter().enumerate() {
            let (i, j) = (i as usize, j as usize);
            if let Some(t) = geom::sphere_sphere(&p.pos[i], p.radius[i], &p.pos[j], p.radius[j]) {
                elastic += self
                    .law
                    .elastic_energy(&self.pair_params[k], t.overlap, &self.pair_hist[k]);
            }
        }
        for (k, &(wi, i)) in self.wall_pairs.iter().enumerate() {
            let i = i as usize;
            let gap = w.walls[wi as usize].gap(&p.pos[i], p.radius[i]);
            if gap < 0.0 {
                elastic += self.law.elastic_energy(&self.wall_params[k], -gap, &self.wall_hist[k]);
            }
        }
        let b = &w.bonds;
        for k in 0..b.len() {
            if b.intact[k] {
                let (i, j) = (b.a[k] as usize, b.b[k] as usize);
                elastic += crate::solver::bond::elastic_energy(&b.spec[k], &b.state[k], p.radius[i], p.radius[j]);
            }
        }
        Energies {
            kinetic,
            elastic,
            potential,
            dissipated: self.dissipated,
            external_work: self.external_work,
        }
    }

    fn contact_count(&self) -> (usize, usize) {
        let p = &self.world.particles;
        let pp = self
            .pairs
            .iter()
            .filter(|&&[i, j]| {
                let (i, j) = (i as usize, j as usize);
                let r = p.radius[i] + p.radius[j];
                (p.pos[i] - p.pos[j]).norm_squared() < r * r
            })
            .count();
        let pw = self.wall_out.iter().filter(|s| s.touching).count();
        (pp, pw)
    }

    fn unbalanced_force_ratio(&self) -> f64 {
        let p = &self.world.particles;
        let (mut net, mut nfree) = (0.0, 0usize);
        for i in 0..p.len() {
            if !p.is_fixed(i) {
                net += p.force[i].norm();
                nfree += 1;
            }
        }
        let (mut cf, mut nc) = (0.0, 0usize);
        for s in &self.pair_out {
            let m = s.f.norm();
            if m > 0.0 {
                cf += m;
                nc += 1;
            }
        }
        for s in self.wall_out.iter().filter(|s| s.touching) {
            cf += s.f.norm();
            nc += 1;
        }
        if nc == 0 || cf == 0.0 || nfree == 0 {
            return 0.0;
        }
        (net / nfree as f64) / (cf / nc as f64)
    }

    fn critical_dt(&self) -> f64 {
        self.dt_crit
    }
    fn law_name(&self) -> &'static str {
        L::NAME
    }
    fn rebuilds(&self) -> u64 {
        self.rebuilds
    }

    fn memory_bytes(&self) -> usize {
        use std::mem::size_of;
        self.world.particles.bytes()
            + self.pairs.capacity() * size_of::<[u32; 2]>()
            + self.pair_params.capacity() * size_of::<L::Params>()
            + self.pair_hist.capacity() * size_of::<L::History>()
            + self.pair_out.capacity() * size_of::<PairSlot>()
            + (self.adj.capacity() + self.adj_start.capacity()) * 4
            + self.wall_pairs.capacity() * size_of::<(u16, u32)>()
            + self.wall_params.capacity() * size_of::<L::Params>()
            + self.wall_hist.capacity() * size_of::<L::History>()
            + self.wall_out.capacity() * size_of::<WallSlot>()
            + self.ref_pos.capacity() * size_of::<V3>()
            + self.ref_radius.capacity() * 8
            + self.grid.bytes()
            + self.world.bonds.bytes()
            + self.bond_out.capacity() * size_of::<crate::solver::bond::BondOut>()
            + (self.badj.capacity() + self.badj_start.capacity()) * 4
            + self.suppress.capacity()
    }

    fn contacts(&self) -> Vec<ContactRecord> {
        let p = &self.world.particles;
        let mut out = Vec::new();
        for (k, &[i, j]) in self.pairs.iter().enumerate() {
            let (iu, ju) = (i as usize, j as usize);
            if let Some(t) = geom::sphere_sphere(&p.pos[iu], p.radius[iu], &p.pos[ju], p.radius[ju]) {
                out.push(ContactRecord {
                    a: i,
                    b: Some(j),
                    wall: None,
                    point: p.pos[iu] + t.normal * t.arm_a,
                    normal: t.normal,
                    force: self.pair_out[k].f,
                    bond: false,
                });
            }
        }
        for (k, &(wi, i)) in self.wall_pairs.iter().enumerate() {
            let s = &self.wall_out[k];
            if s.touching {
                let iu = i as usize;
                out.push(ContactRecord {
                    a: i,
                    b: None,
                    wall: Some(wi),
                    point: p.pos[iu] + s.n * p.radius[iu],
                    normal: s.n,
                    force: s.f,
                    bond: false,
                });
            }
        }
        let b = &self.world.bonds;
        if self.bond_out.len() == b.len() {
            for k in 0..b.len() {
                if b.intact[k] {
                    let o = &self.bond_out[k];
                    out.push(ContactRecord {
                        a: b.a[k],
                        b: Some(b.b[k]),
                        wall: None,
                        point: o.point,
                        normal: o.normal,
                        force: o.f,
                        bond: true,
                    });
                }
            }
        }
        out
    }

    fn retime(&mut self) -> Result<f64, Invalid> {
        self.dt_crit = self.estimate_critical_dt(self.damping_beta, self.damping_gamma);
        let dt = match (self.dt_factor, self.dt_fixed) {
            (Some(f), _) => f * self.dt_crit,
            (None, Some(dt)) if dt <= self.dt_crit => dt,
            (None, dt) => {
                return Err(invalid(
                    "simulation.dt",
                    format!("{:e} s", dt.unwrap_or(f64::NAN)),
                    format!(
                        "at most the critical time step {:e} s with the particles and bonds added (or leave dt out and \
                         set dt_factor)",
                        self.dt_crit
                    ),
                ))
            }
        };
        if !(dt.is_finite() && dt > 0.0) {
            return Err(invalid("simulation.dt", dt, "a positive critical time step"));
        }
        self.world.dt = dt;
        Ok(dt)
    }

    fn add_particles(&mut self, new: &[NewParticle]) {
        let p = &mut self.world.particles;
        for q in new {
            let before = p.len();
            p.push(
                q.pos,
                q.mass_radius,
                q.density,
                q.material,
                V3::zeros(),
                V3::zeros(),
                false,
            );
            p.radius[before] = q.radius;
        }
        self.needs_rebuild = true;
    }

    fn save_state(&self) -> Vec<u8> {
        let s = SavedState {
            law: L::NAME.to_string(),
            world: self.world.clone(),
            dt_crit: self.dt_crit,
            pairs: self.pairs.clone(),
            pair_params: self.pair_params.clone(),
            pair_hist: self.pair_hist.clone(),
            wall_pairs: self.wall_pairs.clone(),
            wall_params: self.wall_params.clone(),
            wall_hist: self.wall_hist.clone(),
            ref_pos: self.ref_pos.clone(),
            ref_radius: self.ref_radius.clone(),
            wall_ref: self.wall_ref.clone(),
            max_disp: self.max_disp,
            needs_rebuild: self.needs_rebuild,
            rebuilds: self.rebuilds,
            dissipated: self.dissipated,
            external_work: self.external_work,
        };
        bincode::serialize(&s).unwrap_or_default()
    }

    fn worst_overlap(&self) -> Option<Overlap> {
        let p = &self.world.particles;
        let mut worst: Option<Overlap> = None;
        let mut keep = |o: Overlap| {
            if o.fraction > 0.0 && !worst.is_some_and(|w| o.fraction <= w.fraction) {
                worst = Some(o);
            }
        };
        for &[i, j] in &self.pairs {
            let (a, b) = (i as usize, j as usize);
            let d = (p.pos[b] - p.pos[a]).norm();
            let rmin = p.radius[a].min(p.radius[b]);
            if rmin > 0.0 {
                keep(Overlap {
                    fraction: (p.radius[a] + p.radius[b] - d) / rmin,
                    a: i,
                    b: Some(j),
                    wall: None,
                });
            }
        }
        for &(k, i) in &self.wall_pairs {
            let r = p.radius[i as usize];
            if let (Some(w), true) = (self.world.walls.get(k as usize), r > 0.0) {
                keep(Overlap {
                    fraction: -w.gap(&p.pos[i as usize], r) / r,
                    a: i,
                    b: None,
                    wall: Some(k),
                });
            }
        }
        worst
    }

    fn load_state(&mut self, bytes: &[u8]) -> Result<(), String> {
        let s: SavedState<L::Params, L::History> =
            bincode::deserialize(bytes).map_err(|e| format!("engine state unreadable: {e}"))?;
        if s.law != L::NAME {
            return Err(format!("the state is of law `{}`, the scene's is `{}`", s.law, L::NAME));
        }
        let n = s.world.particles.len();
        let lists_fit = s.pair_params.len() == s.pairs.len()
            && s.pair_hist.len() == s.pairs.len()
            && s.wall_params.len() == s.wall_pairs.len()
            && s.wall_hist.len() == s.wall_pairs.len()
            && s.pairs.iter().all(|&[i, j]| i < j && (j as usize) < n)
            && s.wall_pairs
                .iter()
                .all(|&(w, i)| (w as usize) < s.world.walls.len() && (i as usize) < n)
            && s.world
                .bonds
                .a
                .iter()
                .chain(&s.world.bonds.b)
                .all(|&i| (i as usize) < n)
            && [
                s.world.bonds.b.len(),
                s.world.bonds.spec.len(),
                s.world.bonds.state.len(),
                s.world.bonds.intact.len(),
            ]
            .iter()
            .all(|&k| k == s.world.bonds.a.len())
            && {
                let p = &s.world.particles;
                [
                    p.vel.len(),
                    p.omega.len(),
                    p.force.len(),
                    p.torque.len(),
                    p.radius.len(),
                    p.mass.len(),
                ]
                .iter()
                .chain(&[
                    p.inv_mass.len(),
                    p.inertia.len(),
                    p.inv_inertia.len(),
                    p.material.len(),
                    p.id.len(),
                ])
                .all(|&k| k == n)
                    && p.material.iter().all(|&m| (m as usize) < s.world.materials.len())
            }
            && s.world
                .walls
                .iter()
                .all(|w| (w.material as usize) < s.world.materials.len());
        if !lists_fit {
            return Err("engine state inconsistent (list lengths or indices)".into());
        }
        self.world = s.world;
        self.dt_crit = s.dt_crit;
        self.pairs = s.pairs;
        self.pair_params = s.pair_params;
        self.pair_hist = s.pair_hist;
        self.wall_pairs = s.wall_pairs;
        self.wall_params = s.wall_params;
        self.wall_hist = s.wall_hist;
        self.ref_pos = s.ref_pos;
        self.ref_radius = s.ref_radius;
        self.wall_ref = s.wall_ref;
        self.max_disp = s.max_disp;
        self.needs_rebuild = s.needs_rebuild;
        self.rebuilds = s.rebuilds;
        self.dissipated = s.dissipated;
        self.external_work = s.external_work;
        self.forces_gathered = false;
        self.bonds_indexed = usize::MAX;
        self.index_lists();
        Ok(())
    }

    fn remove_particles(&mut self, keep: &[bool]) {
        let n = self.world.particles.len();
        let mut map = vec![None; n];
        let mut next = 0u32;
        for (i, m) in map.iter_mut().enumerate() {
            if keep.get(i).copied().unwrap_or(true) {
                *m = Some(next);
                next += 1;
            }
        }
        if next as usize == n {
            return;
        }
        self.world.particles.retain(keep);
        self.world.bonds.remap(&map);
        // Contact lists renumbered (the map is monotone: the lists stay sorted), so the
        // rebuild carries the survivors' histories over.
        let (mut pairs, mut params, mut hist) = (Vec::new(), Vec::new(), Vec::new());
        for (k, &[i, j]) in self.pairs.iter().enumerate() {
            if let (Some(a), Some(b)) = (map[i as usize], map[j as usize]) {
                pairs.push([a, b]);
                params.push(self.pair_params[k]);
                hist.push(self.pair_hist[k]);
            }
        }
        (self.pairs, self.pair_params, self.pair_hist) = (pairs, params, hist);
        let (mut wp, mut wpar, mut wh) = (Vec::new(), Vec::new(), Vec::new());
        for (k, &(w, i)) in self.wall_pairs.iter().enumerate() {
            if let Some(a) = map[i as usize] {
                wp.push((w, a));
                wpar.push(self.wall_params[k]);
                wh.push(self.wall_hist[k]);
            }
        }
        (self.wall_pairs, self.wall_params, self.wall_hist) = (wp, wpar, wh);
        self.bonds_indexed = usize::MAX;
        self.needs_rebuild = true;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compile::scene::Scene;
    use crate::harness::verify::{material, plane, scene};
    use crate::solver::contact::linear::Linear;
    use std::path::Path;

    /// A box of 6 walls holding `count` grains with gravity, friction and damping.
    fn boxed(count: usize) -> Scene {
        let side = 0.9e-3 * (count as f64).cbrt();
        let w = "wall";
        let mut s = scene(
            vec![material("grain", 1e7, 1e7, 0.5), material(w, 2e7, 2e7, 0.3)],
            vec![],
            vec![
                plane([0.0; 3], [1.0, 0.0, 0.0], [0.0; 3], w),
                plane([side, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0; 3], w),
                plane([0.0; 3], [0.0, 1.0, 0.0], [0.0; 3], w),
                plane([0.0, side, 0.0], [0.0, -1.0, 0.0], [0.0; 3], w),
                plane([0.0; 3], [0.0, 0.0, 1.0], [0.0; 3], w),
                plane([0.0, 0.0, side], [0.0, 0.0, -1.0], [-1e-3, 0.0, -0.05], w),
            ],
            1.0,
            1.0,
        );
        s.simulation.dt = None;
        s.simulation.gravity = [0.0, 0.0, -9.81];
        s.damping.local = 0.2;
        s.damping.normal_ratio = Some(0.1);
        s.generate = Some(crate::harness::verify::grains_in_box(count, 3, side, 2.0));
        s
    }

    #[test]
    fn forces_on_particles_and_walls_balance() {
        let mut e = crate::compile::build::simulation::<Linear>(&boxed(400), Path::new(".")).unwrap();
        let mut checked = 0;
        for step in 0..3000 {
            e.compute_forces();
            if step % 100 == 0 && e.contact_count().0 > 0 {
                let p = &e.world.particles;
                let sum: V3 = p.force.iter().sum();
                let weight: V3 = p.mass.iter().map(|m| e.world.gravity * *m).sum();
                let walls: V3 = e.world.walls.iter().map(|w| w.force).sum();
                let scale: f64 = p.force.iter().map(|f| f.norm()).sum::<f64>() + weight.norm();
                assert!((sum - (weight - walls)).norm() < 1e-12 * scale, "step {step}");
                checked += 1;
            }
            e.advance();
        }
        assert!(checked > 10);
    }

    #[test]
    fn a_saved_state_continues_bit_for_bit() {
        let s = boxed(300);
        let mut a = crate::compile::build::simulation::<Linear>(&s, Path::new(".")).unwrap();
        for _ in 0..1500 {
            a.step();
        }
        let saved = a.save_state();
        let mut b = crate::compile::build::simulation::<Linear>(&s, Path::new(".")).unwrap();
        b.load_state(&saved).unwrap();
        for _ in 0..2500 {
            a.step();
            b.step();
        }
        assert!(a.contact_count().0 > 0);
        assert_eq!(a.world.particles.pos, b.world.particles.pos);
        assert_eq!(a.world.particles.omega, b.world.particles.omega);
        assert_eq!(a.rebuilds(), b.rebuilds());
        assert_eq!(a.energies(), b.energies());
        // A state of another law, or garbage, is refused with a message.
        let mut hs = s.clone();
        for m in hs.materials.iter_mut() {
            m.young = Some(1e8);
            m.poisson = Some(0.3);
        }
        let mut h =
            crate::compile::build::simulation::<crate::solver::contact::hertz::HertzMindlin>(&hs, Path::new("."))
                .unwrap();
        assert!(h.load_state(&saved).unwrap_err().contains("law"));
        assert!(b.load_state(&saved[..saved.len() / 2]).is_err());
    }

    #[test]
    fn rebuilding_every_step_changes_nothing() {
        // Histories are carried across rebuilds: forcing a rebuild at every step must
        // give exactly the same trajectory as the skin criterion.
        let s = boxed(300);
        let mut a = crate::compile::build::simulation::<Linear>(&s, Path::new(".")).unwrap();
        let mut b = crate::compile::build::simulation::<Linear>(&s, Path::new(".")).unwrap();
        for _ in 0..4000 {
            a.step();
            b.invalidate_neighbours();
            b.step();
        }
        assert!(b.rebuilds() > 10 * a.rebuilds());
        assert!(a.contact_count().0 > 0);
        assert_eq!(a.world.particles.pos, b.world.particles.pos);
        assert_eq!(a.world.particles.omega, b.world.particles.omega);
    }
}
