//! Hydrate in a consolidated triaxial specimen: distributed particles bonded to what
//! they touch [7], patchy clusters of bonded grains [8], and dissociation [26].
//!
//! Distributed: `count = Sh Vv / (pi d^3 / 6)` particles (Vv the pore volume chosen by
//! `hydrate.pore_volume`), placed one after the other at random points of the cylinder:
//! at full size where the particle fits in a pore (inside the walls, clear of grains and
//! of the hydrate placed so far), else, after 1000 misses in a row, at `initial_scale`
//! of its size where that fits. The small ones grow to full size while the walls hold
//! sigma'o (growing particles push each other and the grains, as in PFC); the specimen
//! relaxes; a particle that still touches nothing is moved along random directions to
//! the first particle in its way (placed exactly touching); velocities are zeroed and
//! every touching pair with a hydrate particle in it is bonded (hydrate-mineral and
//! hydrate-hydrate), the bond unloaded at its creation.
//!
//! Patchy: `clusters` clusters of `round(Sh N / clusters)` grains each, N the grains;
//! each grows from a random seed grain through its neighbours (gap within `bond_gap` of
//! the smaller radius), nearest to the seed first, over grains not yet in a cluster;
//! every neighbouring pair inside a cluster is bonded.
//!
//! Masses: hydrate particles keep the mass of their full size while they grow and
//! shrink (the time step holds), scaled by `density_scale`.

use super::{consolidation_control, grow, wall_stresses, Servo, BOTTOM, CYLINDER, TOP};
use crate::compile::build::EngineError;
use crate::compile::scene::{
    invalid, Boundary, DissociationCfg, Formation, Habit, HydrateCfg, PoreVolume, Scene, TriaxialCfg,
};
use crate::solver::bond::{per_area, BondSpec};
use crate::solver::engine::{Engine, NewParticle, World};
use crate::solver::rng::Rng;
use crate::solver::world::WallShape;
use crate::V3;
use std::collections::HashMap;
use std::f64::consts::PI;

pub use crate::record::summary::HydrateSummary;

/// The bond of the scene between particles of radii `ra`, `rb`.
pub fn bond_spec(h: &HydrateCfg, ra: f64, rb: f64) -> BondSpec {
    let b = &h.bond;
    let lam = b.radius_multiplier;
    let kn = b
        .normal_stiffness
        .unwrap_or_else(|| per_area(b.normal_stiffness_total.unwrap_or(f64::NAN), lam, ra, rb));
    let ks = match (b.shear_stiffness, b.shear_stiffness_total) {
        (Some(k), _) => k,
        (None, Some(k)) => per_area(k, lam, ra, rb),
        (None, None) => kn,
    };
    BondSpec {
        law: b.law,
        kn,
        ks,
        lambda: lam,
        sigma_c: b.normal_strength,
        tau_c: b.shear_strength,
    }
}

/// Uniform grid of particle indices (cell edge `cell`), for neighbour queries.
pub struct Grid {
    cell: f64,
    map: HashMap<(i64, i64, i64), Vec<u32>>,
}

impl Grid {
    pub fn new(cell: f64) -> Grid {
        Grid {
            cell,
            map: HashMap::new(),
        }
    }
    fn key(&self, x: &V3) -> (i64, i64, i64) {
        let c = |v: f64| (v / self.cell).floor() as i64;
        (c(x.x), c(x.y), c(x.z))
    }
    pub fn insert(&mut self, x: &V3, i: u32) {
        self.map.entry(self.key(x)).or_default().push(i);
    }
    pub fn remove(&mut self, x: &V3, i: u32) {
        if let Some(v) = self.map.get_mut(&self.key(x)) {
            v.retain(|&k| k != i);
        }
    }
    /// Indices in the cells within `reach` (m) of `x`, in a fixed order.
    pub fn near(&self, x: &V3, reach: f64, out: &mut Vec<u32>) {
        out.clear();
        let k = self.key(x);
        let s = (reach / self.cell).ceil() as i64;
        for dx in -s..=s {
            for dy in -s..=s {
                for dz in -s..=s {
                    if let Some(v) = self.map.get(&(k.0 + dx, k.1 + dy, k.2 + dz)) {
                        out.extend_from_slice(v);
                    }
                }
            }
        }
    }
}

fn cylinder(w: &World) -> (f64, f64, f64) {
    let (h, r, _, _) = wall_stresses(w);
    let z0 = match &w.walls[BOTTOM].shape {
        WallShape::Plane { point, .. } => point.z,
        _ => 0.0,
    };
    (z0, h, r)
}

/// Place, grow and bond distributed hydrate in a consolidated specimen held at
/// `target` (Pa) by `servo`, as `h.formation` says. `initial_pore_volume` is the
/// specimen's pore volume at its prepared porosity (m^3). `each` runs every `every`
/// steps (series rows); `report` hears the no-load placement's progress (share, detail).
#[allow(clippy::too_many_arguments)]
pub fn place_distributed(
    e: &mut dyn Engine,
    scene: &Scene,
    t: &TriaxialCfg,
    h: &HydrateCfg,
    servo: &Servo,
    target: f64,
    initial_pore_volume: f64,
    mut each: impl FnMut(&mut dyn Engine),
    report: &mut dyn FnMut(f64, &str),
) -> Result<HydrateSummary, EngineError> {
    let mat_name = h.material.clone().unwrap_or_default();
    let mat = e
        .world()
        .materials
        .iter()
        .position(|m| m.name == mat_name)
        .ok_or_else(|| invalid("hydrate.material", &mat_name, "a material of the scene"))? as u16;
    let density = scene.material(&mat_name).map_or(f64::NAN, |m| m.density) * h.density_scale;
    if !(density > 0.0 && density.is_finite()) {
        return Err(invalid(
            "hydrate.material.density",
            density,
            "positive, for the hydrate particles",
        )
        .into());
    }
    let dt0 = e.world().dt;
    let mut servo = match h.formation {
        // Proportional servo only: the growth pushes the walls for a long time, and an
        // error sum would wind up (the walls would then drift away from sigma'o).
        Formation::Push => Servo {
            integral: 0.0,
            sums: [0.0; 2],
            ..*servo
        },
        // The PI servo of consolidation, its sums carried on.
        Formation::NoLoad | Formation::SlowPush => *servo,
    };
    let (z0, height, radius) = cylinder(e.world());
    let volume = PI * radius * radius * height;
    let vm = e.world().particles.volume();
    let placement_pore = volume - vm;
    let pore = match h.pore_volume {
        PoreVolume::Placement => placement_pore,
        PoreVolume::Initial => initial_pore_volume,
    };
    let rh = 0.5 * h.diameter;
    let v1 = 4.0 / 3.0 * PI * rh.powi(3);
    let count = (h.saturation * pore / v1).round() as usize;
    let mut summary = HydrateSummary {
        habit: "distributed".into(),
        saturation: h.saturation,
        pore_volume: pore,
        pore_volume_reading: format!("{:?}", h.pore_volume).to_lowercase(),
        density_scale: h.density_scale,
        ..Default::default()
    };
    let mut record = crate::record::summary::FormationRecord {
        formation: formation_name(h.formation).into(),
        saturation_asked: h.saturation,
        fits: true,
        settled: true,
        ..Default::default()
    };
    if count == 0 {
        summary.dt = [dt0, dt0];
        summary.formation = Some(record);
        return Ok(summary);
    }
    let r0 = rh * h.initial_scale;
    if radius <= rh || height <= 2.0 * rh {
        return Err(invalid("hydrate.diameter", h.diameter, "smaller than the specimen").into());
    }
    // Grains in a grid; hydrate particles in another as they are placed.
    let w = e.world();
    let n_grains = w.particles.len();
    let rmax = w.particles.radius.iter().cloned().fold(0.0, f64::max);
    let mut grains = Grid::new(2.0 * rmax);
    for i in 0..n_grains {
        grains.insert(&w.particles.pos[i], i as u32);
    }
    let mut rng = Rng::new(h.seed ^ 0x4859_4452_4154_4531);
    let placed: Vec<(V3, f64)> = match h.formation {
        Formation::NoLoad => {
            let skeleton = super::formation::Skeleton {
                pos: &w.particles.pos,
                radius: &w.particles.radius,
                grid: &grains,
                rmax,
                walls: super::formation::Walls { z0, height, radius },
            };
            let p = super::formation::into_fixed_skeleton(&skeleton, count, rh, r0, &mut rng, report);
            record.sweeps = p.sweeps;
            record.fits = p.pos.len() == count;
            p.pos.into_iter().map(|x| (x, rh)).collect()
        }
        Formation::Push | Formation::SlowPush => {
            random_sequential(w, &grains, rmax, (z0, height, radius), count, rh, r0, h, &mut rng)?
        }
    };
    let growing = placed.iter().filter(|p| p.1 < rh).count();
    summary.grown = growing;
    let new: Vec<NewParticle> = placed
        .iter()
        .map(|&(x, r)| NewParticle {
            pos: x,
            radius: r,
            mass_radius: rh,
            density,
            material: mat,
        })
        .collect();
    e.add_particles(&new);
    e.world_mut().hydrate_material = Some(mat);
    e.retime()?;
    summary.particles = placed.len();
    // The small ones grow to full size while the walls hold sigma'o; the growth pauses
    // while a wall stress is 10% above it (the specimen makes room).
    let mut grown = 0;
    if growing > 0 {
        let mut full = e.world().particles.radius.clone();
        for r in &mut full[n_grains..] {
            *r = rh;
        }
        let steps = match h.formation {
            Formation::SlowPush => slow_growth_steps(e.world(), scene, t, n_grains, rh - r0).max(h.growth_steps),
            _ => h.growth_steps,
        };
        summary.growth_steps = steps;
        let every = (steps / 20).max(1);
        let mut control = |w: &mut World| consolidation_control(w, &mut servo, target);
        let peak = std::cell::Cell::new(0.0f64);
        let hold = |w: &World| {
            let (_, _, sa, sr) = wall_stresses(w);
            peak.set(peak.get().max(sa.max(sr)));
            sa.max(sr) > 1.1 * target
        };
        summary.growth_held = grow(e, &full, steps, &mut control, hold, |e, k| {
            if k % every == 0 {
                each(e);
            }
        });
        summary.growth_peak_stress = peak.get();
        grown = steps + summary.growth_held;
    }
    // Relaxation at sigma'o (no-load: after the bonds, below).
    let within = match h.formation {
        Formation::Push => None,
        Formation::NoLoad | Formation::SlowPush => Some(WALLS_WITHIN),
    };
    let mut relax = 0;
    if h.formation != Formation::NoLoad {
        let (steps, settled) = settle(e, &mut servo, t, target, h.relax_steps, within, &mut each);
        relax = steps;
        // Push ends its relaxation at the step limit by design.
        record.settled = settled || h.formation == Formation::Push;
        each(e);
    }
    // Move the particles that touch nothing, then bond.
    let (moved, free) = move_to_contact(e, n_grains, &mut rng);
    summary.moved = moved;
    summary.free = free;
    // Bonds start from rest: velocities are zeroed (the rattling of free hydrate
    // particles, which local damping does not touch, would load them at once).
    {
        let p = &mut e.world_mut().particles;
        p.vel.iter_mut().for_each(|v| *v = V3::zeros());
        p.omega.iter_mut().for_each(|v| *v = V3::zeros());
    }
    summary.bonds = bond_touching(e.world_mut(), h, n_grains, rmax.max(rh));
    e.invalidate_neighbours();
    let dt1 = e.retime()?;
    if h.formation == Formation::NoLoad {
        let (steps, settled) = settle(e, &mut servo, t, target, h.relax_steps, within, &mut each);
        relax = steps;
        record.settled = settled;
        each(e);
    }
    summary.steps = grown + relax;
    let w = e.world();
    let vh = w.particles.volume_where(|m| m == mat);
    let (_, hh, rr) = cylinder(w);
    summary.saturation_reached = vh / (PI * rr * rr * hh - w.particles.volume_where(|m| m != mat));
    record.saturation_placement = vh / placement_pore;
    record.saturation_initial = vh / initial_pore_volume;
    summary.formation = Some(record);
    summary.dt = [dt0, dt1];
    Ok(summary)
}

/// Both wall stresses within this fraction of sigma'o before the bonds are made
/// (slow push) or for the no-load settling to end.
pub const WALLS_WITHIN: f64 = 0.01;

/// The scene's name of a formation.
pub fn formation_name(f: Formation) -> &'static str {
    match f {
        Formation::Push => "push",
        Formation::NoLoad => "no_load",
        Formation::SlowPush => "slow_push",
    }
}

/// Growth steps at which the growing surfaces (radii gaining `dr`, m) move no faster
/// than the shear's local rate, `rate x d_mean` (so that their inertial number
/// `v sqrt(rho / p)` is at most the shear's `rate d_mean sqrt(rho / p)`).
fn slow_growth_steps(w: &World, scene: &Scene, t: &TriaxialCfg, grains: usize, dr: f64) -> u64 {
    let radii = &w.particles.radius[..grains];
    let (rate, _) = super::shear_rate(scene, t, radii);
    let d_mean = 2.0 * radii.iter().sum::<f64>() / grains.max(1) as f64;
    let steps = dr / (rate * d_mean * w.dt);
    if steps.is_finite() {
        steps.ceil().clamp(1.0, 1e9) as u64
    } else {
        1
    }
}

/// Steps at sigma'o under `servo` until the unbalanced force ratio is below
/// `t.unbalanced` (and, with `within`, both wall stresses within that fraction of
/// `target`), at most `max` steps. Returns the steps and whether it ended settled.
fn settle(
    e: &mut dyn Engine,
    servo: &mut Servo,
    t: &TriaxialCfg,
    target: f64,
    max: u64,
    within: Option<f64>,
    each: &mut impl FnMut(&mut dyn Engine),
) -> (u64, bool) {
    let mut relax = 0u64;
    while relax < max {
        let block = 200.min(max - relax);
        for _ in 0..block {
            e.step_with(&mut |w| consolidation_control(w, servo, target));
        }
        relax += block;
        e.compute_forces();
        let (_, _, sa, sr) = wall_stresses(e.world());
        let walls = within.is_none_or(|f| (sa / target - 1.0).abs() <= f && (sr / target - 1.0).abs() <= f);
        let ok = walls && e.unbalanced_force_ratio() < t.unbalanced;
        e.advance();
        if relax.is_multiple_of(2000) {
            each(e);
        }
        if ok {
            return (relax, true);
        }
    }
    (relax, max == 0 && within.is_none())
}

/// Random sequential placement of `count` particles of radius `rh` (m): at full size
/// where a particle fits in a pore (clear of grains, walls and the hydrate placed so
/// far), else, after `FIT_TRIES` misses, at the small size `r0` where that fits.
#[allow(clippy::too_many_arguments)]
fn random_sequential(
    w: &World,
    grains: &Grid,
    rmax: f64,
    (z0, height, radius): (f64, f64, f64),
    count: usize,
    rh: f64,
    r0: f64,
    h: &HydrateCfg,
    rng: &mut Rng,
) -> Result<Vec<(V3, f64)>, EngineError> {
    const FIT_TRIES: u32 = 1000;
    let mut placed: Vec<(V3, f64)> = Vec::with_capacity(count);
    let mut hyd = Grid::new(2.0 * rh);
    let mut near = Vec::new();
    let max_attempts = 1000 * count as u64 + 100_000;
    let (mut attempts, mut misses) = (0u64, 0u32);
    while placed.len() < count {
        attempts += 1;
        if attempts > max_attempts {
            return Err(invalid(
                "hydrate.saturation",
                h.saturation,
                format!(
                    "reachable: only {} of {count} hydrate particles of d = {} m found room in the pores after {} \
                     attempts",
                    placed.len(),
                    h.diameter,
                    max_attempts
                ),
            )
            .into());
        }
        let size = if misses < FIT_TRIES { rh } else { r0 };
        let rr = (radius - rh) * rng.uniform().sqrt();
        let th = 2.0 * PI * rng.uniform();
        let x = V3::new(rr * th.cos(), rr * th.sin(), z0 + rng.range(rh, height - rh));
        grains.near(&x, size + rmax, &mut near);
        let pos = &w.particles.pos;
        let rad = &w.particles.radius;
        let clear_of_grains = !near.iter().any(|&j| {
            let s = rad[j as usize] + size;
            (pos[j as usize] - x).norm_squared() < s * s
        });
        let clear = clear_of_grains && {
            hyd.near(&x, size + rh, &mut near);
            !near.iter().any(|&j| {
                let (y, r) = placed[j as usize];
                (y - x).norm_squared() < (r + size) * (r + size)
            })
        };
        if !clear {
            misses += 1;
            continue;
        }
        misses = 0;
        hyd.insert(&x, placed.len() as u32);
        placed.push((x, size));
    }
    Ok(placed)
}

/// Bond every touching pair with a hydrate particle (index >= `grains`) in it, each
/// hydrate-hydrate pair once; `reach` is the largest radius (m). Returns the bonds made
/// (hydrate-mineral, hydrate-hydrate, 0).
fn bond_touching(w: &mut World, h: &HydrateCfg, grains: usize, reach: f64) -> [usize; 3] {
    let p = &w.particles;
    let mut grid = Grid::new(2.0 * reach);
    for i in 0..p.len() {
        grid.insert(&p.pos[i], i as u32);
    }
    let gap = h.gap();
    let mut near = Vec::new();
    let mut new_bonds = Vec::new();
    for i in grains..p.len() {
        grid.near(&p.pos[i], 2.0 * reach, &mut near);
        near.sort_unstable();
        for &j in &near {
            let j = j as usize;
            // Each hydrate-hydrate pair once (from its smaller index).
            if j == i || (j >= grains && j < i) {
                continue;
            }
            let tol = gap * p.radius[i].min(p.radius[j]) + 1e-9 * p.radius[i];
            if (p.pos[i] - p.pos[j]).norm() - p.radius[i] - p.radius[j] <= tol {
                new_bonds.push((i, j));
            }
        }
    }
    let mut made = [0; 3];
    for (i, j) in new_bonds {
        let spec = bond_spec(h, w.particles.radius[i], w.particles.radius[j]);
        w.bonds.push(i as u32, j as u32, spec);
        made[if j < grains { 0 } else { 1 }] += 1;
    }
    made
}

/// Move every hydrate particle (index >= `first`) that touches nothing along a random
/// direction to the first particle in its way, exactly touching it (up to 20 directions;
/// a direction that leaves the specimen is dropped). Returns (moved, left free).
fn move_to_contact(e: &mut dyn Engine, first: usize, rng: &mut Rng) -> (usize, usize) {
    let (z0, height, radius) = cylinder(e.world());
    let p = &e.world().particles;
    let rmax = p.radius.iter().cloned().fold(0.0, f64::max);
    let mut grid = Grid::new(2.0 * rmax);
    for i in 0..p.len() {
        grid.insert(&p.pos[i], i as u32);
    }
    let mut near = Vec::new();
    let mut moved = 0;
    let mut free = 0;
    // A pore is about a grain across: look that far along each direction.
    let reach = 2.0 * rmax;
    // Moves apply at once (the grid follows), so a later particle sees the earlier
    // ones where they went.
    let mut pos = p.pos.clone();
    let rad = &p.radius;
    for i in first..p.len() {
        let x = pos[i];
        grid.near(&x, 2.0 * rmax, &mut near);
        let touching = near.iter().any(|&j| {
            let j = j as usize;
            j != i && (pos[j] - x).norm() <= rad[i] + rad[j] + 1e-9 * rad[i]
        });
        if touching {
            continue;
        }
        grid.near(&x, reach + 2.0 * rmax, &mut near);
        near.sort_unstable();
        let mut done = false;
        for _ in 0..20 {
            let u = rng.unit_vector();
            // First sphere hit by the ray x + s u, s in (0, reach]: |x + s u - c| = r + rj.
            let mut best = f64::INFINITY;
            for &j in &near {
                let j = j as usize;
                if j == i {
                    continue;
                }
                let d = x - pos[j];
                let rs = rad[i] + rad[j];
                let b = d.dot(&u);
                let c = d.norm_squared() - rs * rs;
                let disc = b * b - c;
                if disc < 0.0 {
                    continue;
                }
                let s = -b - disc.sqrt();
                if s > 0.0 && s < best {
                    best = s;
                }
            }
            if best > reach {
                continue;
            }
            let y = x + u * best;
            let r = rad[i];
            let inside = (y.x * y.x + y.y * y.y).sqrt() <= radius - r && y.z >= z0 + r && y.z <= z0 + height - r;
            if inside {
                grid.remove(&x, i as u32);
                grid.insert(&y, i as u32);
                pos[i] = y;
                moved += 1;
                done = true;
                break;
            }
        }
        if !done {
            free += 1;
        }
    }
    e.world_mut().particles.pos = pos;
    e.invalidate_neighbours();
    (moved, free)
}

/// Bond clusters of grains (patchy hydrate) in a consolidated specimen.
pub fn place_patchy(e: &mut dyn Engine, h: &HydrateCfg) -> Result<(HydrateSummary, Vec<Vec<u32>>), EngineError> {
    let dt0 = e.world().dt;
    let w = e.world();
    let p = &w.particles;
    let n = p.len();
    let clusters = h.clusters.unwrap_or(1).min(n);
    let size = ((h.saturation * n as f64 / clusters as f64).round() as usize).max(usize::from(h.saturation > 0.0));
    let mut summary = HydrateSummary {
        habit: "patchy".into(),
        saturation: h.saturation,
        pore_volume_reading: "grains".into(),
        density_scale: 1.0,
        ..Default::default()
    };
    let rmax = p.radius.iter().cloned().fold(0.0, f64::max);
    let mut grid = Grid::new(2.0 * rmax);
    for i in 0..n {
        grid.insert(&p.pos[i], i as u32);
    }
    let gap = h.gap();
    // Neighbours within the bond gap, each list sorted by index.
    let mut nbr: Vec<Vec<u32>> = vec![Vec::new(); n];
    let mut near = Vec::new();
    for (i, list) in nbr.iter_mut().enumerate() {
        grid.near(&p.pos[i], 2.0 * rmax, &mut near);
        near.sort_unstable();
        for &j in &near {
            let j = j as usize;
            if j == i {
                continue;
            }
            let tol = gap * p.radius[i].min(p.radius[j]);
            if (p.pos[i] - p.pos[j]).norm() - p.radius[i] - p.radius[j] <= tol {
                list.push(j as u32);
            }
        }
    }
    let mut owner: Vec<Option<u32>> = vec![None; n];
    let mut rng = Rng::new(h.seed ^ 0x5041_5443_4859_0001);
    let mut members: Vec<Vec<u32>> = Vec::new();
    let mut tries = 0;
    while members.len() < clusters && size > 0 && tries < 100 * clusters + 1000 {
        tries += 1;
        let seed = (rng.next_u64() % n as u64) as usize;
        if owner[seed].is_some() {
            continue;
        }
        // Grow by nearest-to-seed first over free neighbours.
        let c = members.len() as u32;
        let mut cl = vec![seed as u32];
        owner[seed] = Some(c);
        let mut frontier: Vec<u32> = Vec::new();
        let mut k = 0;
        while cl.len() < size {
            while k < cl.len() {
                for &j in &nbr[cl[k] as usize] {
                    if owner[j as usize].is_none() && !frontier.contains(&j) {
                        frontier.push(j);
                    }
                }
                k += 1;
            }
            if frontier.is_empty() {
                break;
            }
            let x0 = p.pos[seed];
            let (best, _) = frontier
                .iter()
                .enumerate()
                .min_by(|a, b| {
                    let da = (p.pos[*a.1 as usize] - x0).norm_squared();
                    let db = (p.pos[*b.1 as usize] - x0).norm_squared();
                    da.total_cmp(&db).then(a.1.cmp(b.1))
                })
                .expect("frontier is not empty");
            let j = frontier.swap_remove(best);
            owner[j as usize] = Some(c);
            cl.push(j);
        }
        members.push(cl);
    }
    let mut bonds = Vec::new();
    for i in 0..n {
        let Some(c) = owner[i] else { continue };
        if h.patches == crate::compile::scene::Patches::Rigid {
            break;
        }
        for &j in &nbr[i] {
            if (j as usize) > i && owner[j as usize] == Some(c) {
                bonds.push((i, j as usize));
            }
        }
    }
    let w = e.world_mut();
    for &(i, j) in &bonds {
        let spec = bond_spec(h, w.particles.radius[i], w.particles.radius[j]);
        w.bonds.push(i as u32, j as u32, spec);
    }
    if h.patches == crate::compile::scene::Patches::Rigid {
        rigid_patches(w, &members)?;
    }
    summary.bonds[2] = bonds.len();
    summary.cluster_sizes = members.iter().map(|m| m.len()).collect();
    summary.cluster_fraction = members.iter().map(|m| m.len()).sum::<usize>() as f64 / n.max(1) as f64;
    let ids: Vec<Vec<u32>> = members
        .iter()
        .map(|m| m.iter().map(|&i| w.particles.id[i as usize]).collect())
        .collect();
    e.invalidate_neighbours();
    let dt1 = e.retime()?;
    summary.dt = [dt0, dt1];
    Ok((summary, ids))
}

/// Make each patch (particle slots) one rigid clump of the world.
pub fn rigid_patches(w: &mut World, members: &[Vec<u32>]) -> Result<(), crate::solver::engine::Invalid> {
    w.clumps = crate::solver::rigid::Clumps::build(&mut w.particles, members).map_err(|e| {
        crate::solver::engine::invalid("hydrate.clusters", "these patches", format!("rigid clumps: {e}"))
    })?;
    Ok(())
}

/// Wall control during dissociation: the platen and the cylinder held at the stresses
/// `targets` (axial, radial; Pa) or fixed, as the boundary says. A servo-held wall keeps
/// its velocity between the servo's updates (as in consolidation); a fixed one is at rest.
pub fn dissociation_control(w: &mut World, servo: &mut Servo, boundary: Boundary, targets: [f64; 2]) {
    if boundary == Boundary::Zs {
        w.walls[TOP].velocity = V3::zeros();
        w.walls[CYLINDER].radial_velocity = 0.0;
        return;
    }
    if boundary == Boundary::K0 {
        w.walls[CYLINDER].radial_velocity = 0.0;
    }
    if !servo.due(w.step) {
        return;
    }
    let (h, r, sa, sr) = wall_stresses(w);
    let dt = w.dt;
    // Positive velocity moves the platen up (unloading): the servo's sign convention.
    let vz = servo.velocity(0, sa, targets[0], PI * r * r, w.walls[TOP].contacts, dt);
    w.walls[TOP].velocity = V3::new(0.0, 0.0, vz);
    w.walls[CYLINDER].radial_velocity = match boundary {
        Boundary::Cs => servo.velocity(1, sr, targets[1], 2.0 * PI * r * h, w.walls[CYLINDER].contacts, dt),
        _ => 0.0,
    };
}

/// Radius of a hydrate particle of full radius `full` a time `elapsed` (s) into a
/// dissociation: linear from `full` to zero over `d.duration`.
pub fn shrunk_radius(full: f64, elapsed: f64, d: &DissociationCfg) -> f64 {
    full * (1.0 - elapsed / d.duration).max(0.0)
}

/// Steps per block of the dissociation stage at step `dt`: the radii are set at the
/// start of each block and a row written at its end, 200 blocks per stage.
pub fn dissociation_block(d: &DissociationCfg, dt: f64) -> u64 {
    (((d.duration + d.settle) / 200.0) / dt).ceil().max(1.0) as u64
}

/// True when the scene's hydrate needs the hydrate stage.
pub fn has_hydrate(scene: &Scene) -> bool {
    scene
        .hydrate
        .as_ref()
        .is_some_and(|h| h.saturation > 0.0 || h.habit == Habit::Patchy)
}
