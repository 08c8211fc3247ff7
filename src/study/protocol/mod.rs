//! The triaxial protocol of the study: specimen preparation by radius expansion inside
//! the cylinder, isotropic consolidation by servo-controlled walls, and strain-controlled
//! shear with the cylinder held at the confining stress.
//!
//! Walls (indices in `World::walls`): 0 bottom platen (z = 0, normal +z), 1 top platen
//! (normal -z), 2 the cylinder about the z axis. Platens are frictionless when their
//! material's friction is 0 (the presets' `platen` material).
//!
//! Servo law (PFC, with an optional integral term, see [`Servo`]): wall velocity
//! `u = G (sigma_measured - sigma_target)`, `G = alpha A / (k Nc dt)` with A the wall
//! area, k the stiffness of one wall contact, Nc the wall's contacts (at least 1) and
//! alpha the gain; |u| is capped.
//! Positive u moves the top platen up and the cylinder outwards.

pub mod formation;
pub mod hydrate;

use crate::compile::build::build_engine;
use crate::compile::build::EngineError;
use crate::compile::generate;
use crate::compile::scene::{invalid, CylinderCfg, ParticleCfg, PlaneCfg, Scene, SceneError, TriaxialCfg, WallCfg};
use crate::solver::engine::{Engine, World};
use crate::solver::registry;
use crate::study::measure::{self, Reference, TriaxialState};
use crate::V3;
use std::f64::consts::PI;

/// Steps between two consolidation checks (the Rust run and the decks alike).
pub const CHECK_EVERY: u64 = 200;

pub use crate::record::series::Stage;

/// Index of the bottom platen, top platen and cylinder in `World::walls`.
pub const BOTTOM: usize = 0;
/// Top platen.
pub const TOP: usize = 1;
/// Cylinder.
pub const CYLINDER: usize = 2;

/// The placement of a triaxial specimen's grains at `initial_scale` of their size in
/// its cylinder, with the grain count (given, or drawn for the target porosity).
pub fn grain_generator(t: &TriaxialCfg) -> crate::compile::scene::GenerateCfg {
    let radius = 0.5 * t.diameter;
    let mut g = crate::compile::scene::GenerateCfg {
        count: t.count.unwrap_or(0),
        material: t.material.clone(),
        seed: t.seed,
        diameter_min: t.diameter_min * t.initial_scale,
        diameter_max: t.diameter_max * t.initial_scale,
        distribution: t.distribution,
        diameter_std: t.diameter_std.map(|s| s * t.initial_scale),
        speed: 0.0,
        max_attempts: 100_000,
        region: crate::compile::scene::RegionCfg::Cylinder {
            center: [0.0; 3],
            radius,
            z_min: 0.0,
            z_max: t.height,
        },
    };
    if let Some(n) = t.porosity {
        g.count = count_for_porosity(&g, n, PI * radius * radius * t.height, t.initial_scale);
    }
    g
}

/// Compile a triaxial scene: the specimen's grains placed at random at
/// `initial_scale` of their size in the cylinder (masses and inertias of the full size,
/// so the time step holds throughout the growth), platens and cylinder.
pub fn build(scene: &Scene, t: &TriaxialCfg) -> Result<(Box<dyn Engine>, Vec<f64>), EngineError> {
    let radius = 0.5 * t.diameter;
    let g = grain_generator(t);
    let placed = generate::place(&g, "triaxial", &[])?;
    let particles = placed
        .iter()
        .map(|(x, r, _)| (*x, r / t.initial_scale))
        .collect::<Vec<_>>();
    let mut e = assemble(scene, t, &particles, t.height, radius)?;
    let full: Vec<f64> = e.world().particles.radius.clone();
    for r in e.world_mut().particles.radius.iter_mut() {
        *r *= t.initial_scale;
    }
    e.invalidate_neighbours();
    Ok((e, full))
}

/// Start a triaxial specimen from a prepared packing (`prepared.csv` rows: full-size
/// grains at rest) between platens `height` apart (m) in a cylinder of `radius` (m):
/// the point where the other codes' decks start too.
pub fn build_prepared(
    scene: &Scene,
    t: &TriaxialCfg,
    rows: &[crate::compile::packing::PackingRow],
    height: f64,
    radius: f64,
) -> Result<Box<dyn Engine>, EngineError> {
    let particles: Vec<(V3, f64)> = rows.iter().map(|r| (r.pos, r.r)).collect();
    assemble(scene, t, &particles, height, radius)
}

/// Start a triaxial shear from a hydrated start point (`hydrated.json`): its particles
/// with their materials and masses at rest, the platens and the cylinder where it left
/// them, and bonds on its pairs with the parameters of this scene's `[hydrate.bond]`
/// (the rule that made them; so a variant scene starts from the same specimen).
pub fn build_hydrated(
    scene: &Scene,
    t: &TriaxialCfg,
    start: &crate::record::hydrated::HydratedStart,
) -> Result<Box<dyn Engine>, EngineError> {
    let z0 = start.walls.bottom;
    let particles: Vec<(V3, f64)> = start
        .particles
        .iter()
        .map(|p| (V3::new(p.pos[0], p.pos[1], p.pos[2] - z0), p.radius))
        .collect();
    let materials: Vec<&str> = start.particles.iter().map(|p| p.material.as_str()).collect();
    for (k, m) in materials.iter().enumerate() {
        if scene.material(m).is_none() {
            return Err(invalid(
                format!("hydrated start particles[{k}].material"),
                m,
                "a material of the scene's [[materials]]",
            )
            .into());
        }
    }
    let mut e = assemble_with(
        scene,
        t,
        &particles,
        &materials,
        start.walls.top - z0,
        start.walls.radius,
    )?;
    let h = scene.hydrate.as_ref();
    if !start.bonds.is_empty() && h.is_none() {
        return Err(invalid(
            "hydrate",
            "absent",
            "a [hydrate] section with its [hydrate.bond]: the hydrated start point has bonds",
        )
        .into());
    }
    let w = e.world_mut();
    let mut slot_of = vec![0usize; start.particles.len()];
    for s in 0..w.particles.len() {
        slot_of[w.particles.id[s] as usize] = s;
    }
    for (k, sp) in start.particles.iter().enumerate() {
        let (s, p) = (slot_of[k], &mut w.particles);
        p.mass[s] = sp.mass;
        p.inv_mass[s] = 1.0 / sp.mass;
        p.inertia[s] = 0.4 * sp.mass * sp.radius * sp.radius;
        p.inv_inertia[s] = 1.0 / p.inertia[s];
    }
    w.hydrate_material = start
        .hydrate_material
        .as_ref()
        .and_then(|name| w.materials.iter().position(|m| &m.name == name))
        .map(|m| m as u16);
    let rigid = h.is_some_and(|h| h.patches == crate::compile::scene::Patches::Rigid);
    if h.is_some_and(|h| h.habit == crate::compile::scene::Habit::Patchy)
        && !rigid
        && start.bonds.is_empty()
        && !start.clusters.is_empty()
    {
        return Err(invalid(
            "hydrate.patches",
            "\"bonded\"",
            "\"rigid\" for this hydrated start point: it has clusters and no bonds (it was made with rigid patches)",
        )
        .into());
    }
    if rigid {
        if !start.bonds.is_empty() {
            return Err(invalid(
                "hydrate.patches",
                "\"rigid\"",
                "\"bonded\" for this hydrated start point: it has bonds (rigid patches are made from its clusters)",
            )
            .into());
        }
        let groups: Vec<Vec<u32>> = start
            .clusters
            .iter()
            .map(|c| c.iter().map(|&k| slot_of[k] as u32).collect())
            .collect();
        hydrate::rigid_patches(w, &groups)?;
    } else if let Some(h) = h {
        for b in &start.bonds {
            let (sa, sb) = (slot_of[b.a], slot_of[b.b]);
            let spec = hydrate::bond_spec(h, w.particles.radius[sa], w.particles.radius[sb]);
            w.bonds.push(sa as u32, sb as u32, spec);
        }
    }
    e.invalidate_neighbours();
    e.retime()?;
    Ok(e)
}

/// The engine of a triaxial specimen: grains (centre, full radius; all of the
/// specimen's material, at rest), the bottom platen at z = 0, the top one at `height`,
/// the cylinder of `radius` about the z axis.
fn assemble(
    scene: &Scene,
    t: &TriaxialCfg,
    particles: &[(V3, f64)],
    height: f64,
    radius: f64,
) -> Result<Box<dyn Engine>, EngineError> {
    let materials = vec![t.material.as_str(); particles.len()];
    assemble_with(scene, t, particles, &materials, height, radius)
}

/// [`assemble`] with a material per particle.
fn assemble_with(
    scene: &Scene,
    t: &TriaxialCfg,
    particles: &[(V3, f64)],
    materials: &[&str],
    height: f64,
    radius: f64,
) -> Result<Box<dyn Engine>, EngineError> {
    let mut s = scene.clone();
    s.triaxial = None;
    s.generate = None;
    s.packing = None;
    s.particles = particles
        .iter()
        .zip(materials)
        .map(|((x, r), m)| ParticleCfg {
            position: [x.x, x.y, x.z],
            radius: *r,
            material: m.to_string(),
            velocity: [0.0; 3],
            angular_velocity: [0.0; 3],
            fixed: false,
        })
        .collect();
    s.walls = vec![
        WallCfg::Plane(PlaneCfg {
            name: Some("bottom".into()),
            point: [0.0; 3],
            normal: [0.0, 0.0, 1.0],
            velocity: [0.0; 3],
            material: t.platen_material.clone(),
        }),
        WallCfg::Plane(PlaneCfg {
            name: Some("top".into()),
            point: [0.0, 0.0, height],
            normal: [0.0, 0.0, -1.0],
            velocity: [0.0; 3],
            material: t.platen_material.clone(),
        }),
        WallCfg::Cylinder(CylinderCfg {
            name: Some("cylinder".into()),
            center: [0.0; 3],
            axis: [0.0, 0.0, 1.0],
            radius,
            radial_velocity: 0.0,
            material: t.wall_material.clone(),
        }),
    ];
    build_engine(&s, std::path::Path::new("."))
}

/// Grains needed for porosity `n` in volume `v` (m^3): diameters are drawn from the
/// placement's own random sequence (scaled by `scale`) until the full-size solid volume
/// reaches (1 - n) v, so the placement draws exactly these grains.
pub fn count_for_porosity(g: &crate::compile::scene::GenerateCfg, n: f64, v: f64, scale: f64) -> usize {
    let mut rng = crate::solver::rng::Rng::new(g.seed);
    let target = (1.0 - n) * v;
    let (mut solid, mut count) = (0.0, 0usize);
    while solid < target && count < 100_000_000 {
        let d = generate::draw_diameter(g, &mut rng) / scale;
        let next = solid + PI / 6.0 * d * d * d;
        // Stop at whichever count is nearer the target.
        if next - target > target - solid {
            break;
        }
        solid = next;
        count += 1;
    }
    count.max(1)
}

/// Overlap, as a fraction of the grain radius, from which the servo's overlap is
/// solved for a law whose stiffness grows with overlap (Hertz-Mindlin): about the
/// overlap of a 0.2 mm quartz grain pressed on a wall at 1 MPa. Linear laws do not
/// depend on it.
pub const SERVO_OVERLAP: f64 = 1e-3;

/// Stiffness of one particle-wall contact for the servo gain, N/m: the law's normal
/// stiffness ([`registry::contact_stiffness`]) between a grain of the mean radius
/// and the wall, at the overlap `d` where `k(d) d` is the mean wall-contact force at
/// sigma'o, `sigma'o d_mean^2` (one grain per d_mean^2 of wall), solved by fixed-point
/// iteration from [`SERVO_OVERLAP`] of the radius. A linear law's stiffness does not
/// depend on `d`; for Hertz, `k = Sn` and the tangent stiffness found is 0.87 of the one
/// at the overlap of that force (`F = 2/3 Sn d`), where a fixed `SERVO_OVERLAP` would
/// be 10 times too soft at E = 1 GPa and 1 MPa and the servo, its gain inverse to `k`,
/// would overshoot.
pub fn wall_contact_stiffness(scene: &Scene, t: &TriaxialCfg) -> Result<f64, SceneError> {
    let (grain, wall) = (t.material.as_str(), t.wall_material.as_str());
    let cfg = crate::compile::build::law_config(scene);
    let law = scene.contact.law;
    let mut mats = Vec::new();
    for (name, is_wall) in [(grain, false), (wall, true)] {
        let m = scene
            .material(name)
            .map(crate::compile::build::material_of)
            .ok_or_else(|| {
                invalid(
                    format!("material `{name}`"),
                    "missing",
                    "in [[materials]] (the triaxial servo reads it)",
                )
            })?;
        registry::check_material(law, &cfg, &m, is_wall).map_err(|(field, value, allowed)| {
            let value = if value.is_nan() {
                "missing".to_string()
            } else {
                value.to_string()
            };
            invalid(
                format!("material `{name}`.{field}"),
                value,
                format!("{allowed}, for the triaxial servo"),
            )
        })?;
        mats.push(m);
    }
    let r = 0.25 * (t.diameter_min + t.diameter_max);
    let a = registry::Side {
        material: &mats[0],
        radius: r,
        mass: mats[0].density * 4.0 / 3.0 * PI * r * r * r,
    };
    let b = registry::Side {
        material: &mats[1],
        radius: f64::INFINITY,
        mass: f64::INFINITY,
    };
    let force = t.confining * 4.0 * r * r;
    let mut d = SERVO_OVERLAP * r;
    for _ in 0..60 {
        let k = registry::contact_stiffness(law, &cfg, &a, &b, d).normal;
        if !(k > 0.0 && k.is_finite() && force > 0.0) {
            break;
        }
        d = (force / k).clamp(1e-9 * r, 0.5 * r);
    }
    Ok(registry::contact_stiffness(law, &cfg, &a, &b, d).normal)
}

/// The servo of the top platen and the cylinder: PFC's proportional law with an
/// optional integral term,
/// `u_k = G (e_k + kappa S_k)`, `e_k = sigma_measured - sigma_target`, `S_k = S_(k-1) + e_k`,
/// one sum per wall, frozen while |u| is at the cap (no wind-up). With `integral`
/// (kappa) 0 this is PFC's servo, which needs a steady error to move a wall at a steady
/// speed (sigma_r lags during a dilating shear); kappa removes that lag over about
/// 1 / (alpha kappa) steps.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
pub struct Servo {
    /// Gain alpha (dimensionless, < 1) of the form that follows the contacts.
    pub alpha: f64,
    /// A constant gain G, m/s/Pa, replacing the alpha form when given.
    pub gain: Option<f64>,
    /// Stiffness of one wall contact, N/m.
    pub k_contact: f64,
    /// Velocity cap, m/s.
    pub max_velocity: f64,
    /// Integral gain kappa, per update (0: proportional only).
    pub integral: f64,
    /// Steps between two updates (1: every step). The velocity is held in between, and
    /// G uses the update period `interval dt`, so one update makes one PFC correction.
    pub interval: u64,
    /// Step the update count starts from (the start of consolidation).
    pub origin: u64,
    /// Error sums of the top platen and the cylinder, Pa.
    pub sums: [f64; 2],
}

impl Servo {
    /// Wall velocity (m/s) driving `measured` (Pa) to `target` on wall `which`
    /// (0 top platen, 1 cylinder) of `area` (m^2) with `contacts` contacts.
    pub fn velocity(&mut self, which: usize, measured: f64, target: f64, area: f64, contacts: usize, dt: f64) -> f64 {
        let g = match self.gain {
            Some(g) => g,
            None => self.alpha * area / (self.k_contact * contacts.max(1) as f64 * dt * self.interval.max(1) as f64),
        };
        let err = measured - target;
        let sum = self.sums[which] + err;
        let u = g * (err + self.integral * sum);
        if u.abs() < self.max_velocity {
            self.sums[which] = sum;
        }
        u.clamp(-self.max_velocity, self.max_velocity)
    }

    /// Whether the servo updates at `step`.
    pub fn due(&self, step: u64) -> bool {
        step.saturating_sub(self.origin).is_multiple_of(self.interval.max(1))
    }
}

/// Current height (m), radius (m), axial and radial stress (Pa) from the walls.
pub fn wall_stresses(w: &World) -> (f64, f64, f64, f64) {
    let z = |k: usize| match &w.walls[k].shape {
        crate::solver::world::WallShape::Plane { point, .. } => point.z,
        _ => f64::NAN,
    };
    let h = z(TOP) - z(BOTTOM);
    let r = match &w.walls[CYLINDER].shape {
        crate::solver::world::WallShape::Cylinder { radius, .. } => *radius,
        _ => f64::NAN,
    };
    let sa = 0.5 * (w.walls[TOP].force.z.abs() + w.walls[BOTTOM].force.z.abs()) / (PI * r * r);
    let sr = w.walls[CYLINDER].radial_force / (2.0 * PI * r * h);
    (h, r, sa, sr)
}

/// Set the friction of material `name` and make existing contacts take it.
pub fn set_friction(e: &mut dyn Engine, name: &str, mu: f64) {
    if let Some(m) = e.world_mut().materials.iter_mut().find(|m| m.name == name) {
        m.friction = mu;
    }
    e.invalidate_neighbours();
}

/// Growth control: walls fixed while both stresses are below `cap` (Pa); above it
/// the platen and the cylinder give way (outwards only) to hold `cap`, with the
/// proportional servo.
pub fn growth_control(w: &mut World, servo: &Servo, cap: f64) {
    // Proportional only: the walls are meant to rest below the cap, where an error sum
    // would only wind up.
    let mut p = Servo {
        integral: 0.0,
        ..*servo
    };
    consolidation_control(w, &mut p, cap);
    let v = w.walls[TOP].velocity.z.max(0.0);
    w.walls[TOP].velocity = V3::new(0.0, 0.0, v);
    w.walls[CYLINDER].radial_velocity = w.walls[CYLINDER].radial_velocity.max(0.0);
}

/// Grow radii linearly from their current values to `full` over `steps` growth steps,
/// with `control` run at every step between the contact forces and the integration.
/// While `hold` is true (the walls feel the grains pushed at the growth speed) the radii
/// stay put and the grains rearrange; at most `steps` such extra steps in all, after
/// which the growth goes on regardless (a packing that truly jams). `each` runs after
/// each growth step with its number k in 1..=steps. Returns the steps spent holding.
pub fn grow(
    e: &mut dyn Engine,
    full: &[f64],
    steps: u64,
    control: &mut dyn FnMut(&mut World),
    hold: impl Fn(&World) -> bool,
    mut each: impl FnMut(&mut dyn Engine, u64),
) -> u64 {
    let start: Vec<f64> = e.world().particles.radius.clone();
    let n = steps.max(1);
    let (mut k, mut held) = (0u64, 0u64);
    while k < n {
        let holding = hold(e.world());
        let grows = held >= n || !holding;
        if grows {
            k += 1;
            let f = k as f64 / n as f64;
            let p = &mut e.world_mut().particles;
            for i in 0..p.len() {
                p.radius[i] = start[i] + (full[i] - start[i]) * f;
            }
        } else {
            held += 1;
        }
        e.step_with(control);
        if grows {
            each(e, k);
        }
    }
    held
}

/// Measure the triaxial state (forces must be current: call after `compute_forces`).
pub fn state(e: &dyn Engine, reference: &Reference) -> Result<TriaxialState, measure::MeasureError> {
    let contacts = e.contacts();
    measure::triaxial_state(e.world(), &contacts, TOP, BOTTOM, CYLINDER, reference)
}

/// Axial strain rate (1/s) for a target inertial number `i`:
/// `I = rate d sqrt(rho / p)`.
pub fn strain_rate_for_inertial_number(i: f64, d_mean: f64, density: f64, p: f64) -> f64 {
    i / (d_mean * (density / p).sqrt())
}

/// Axial strain rate of the shear (1/s) and its inertial number, for grains of `radii`
/// (m): `strain_rate` if given, else from `inertial_number` with the mean diameter and
/// the grain density.
pub fn shear_rate(scene: &Scene, t: &TriaxialCfg, radii: &[f64]) -> (f64, f64) {
    let d_mean = 2.0 * radii.iter().sum::<f64>() / radii.len().max(1) as f64;
    let density = scene.material(&t.material).map_or(2650.0, |m| m.density);
    let rate = match (t.strain_rate, t.inertial_number) {
        (Some(r), _) => r,
        (None, Some(i)) => strain_rate_for_inertial_number(i, d_mean, density, t.confining),
        (None, None) => 1.0,
    };
    (rate, rate * d_mean * (density / t.confining).sqrt())
}

/// Velocities of the top platen (z) and cylinder (radial) for the consolidation servo.
pub fn consolidation_control(w: &mut World, servo: &mut Servo, target: f64) {
    if !servo.due(w.step) {
        return;
    }
    let (h, r, sa, sr) = wall_stresses(w);
    let dt = w.dt;
    let vz = servo.velocity(0, sa, target, PI * r * r, w.walls[TOP].contacts, dt);
    let vr = servo.velocity(1, sr, target, 2.0 * PI * r * h, w.walls[CYLINDER].contacts, dt);
    w.walls[TOP].velocity = V3::new(0.0, 0.0, vz);
    w.walls[CYLINDER].radial_velocity = vr;
}

/// Shear control: the top platen at `-rate * h0` (m/s), the cylinder servo on the
/// radial stress.
pub fn shear_control(w: &mut World, servo: &mut Servo, target: f64, platen_velocity: f64) {
    w.walls[TOP].velocity = V3::new(0.0, 0.0, -platen_velocity);
    if !servo.due(w.step) {
        return;
    }
    let (h, r, _, sr) = wall_stresses(w);
    let dt = w.dt;
    w.walls[CYLINDER].radial_velocity = servo.velocity(1, sr, target, 2.0 * PI * r * h, w.walls[CYLINDER].contacts, dt);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn servo(integral: f64, cap: f64) -> Servo {
        Servo {
            alpha: 0.5,
            gain: None,
            k_contact: 1e6,
            max_velocity: cap,
            integral,
            interval: 1,
            origin: 0,
            sums: [0.0; 2],
        }
    }

    #[test]
    fn proportional_servo_is_pfcs_law() {
        let mut s = servo(0.0, 10.0);
        // G = alpha A / (k Nc dt) = 0.5 * 1e-4 / (1e6 * 4 * 1e-8) = 1.25e-3 m/s/Pa.
        let u = s.velocity(1, 1.001e6, 1e6, 1e-4, 4, 1e-8);
        assert!((u - 1.25e-3 * 1e3).abs() < 1e-12, "{u}");
        assert_eq!(s.velocity(1, 1.001e6, 1e6, 1e-4, 4, 1e-8), u, "no memory without kappa");
    }

    #[test]
    fn integral_term_accumulates_and_does_not_wind_up_at_the_cap() {
        let mut s = servo(0.01, 10.0);
        let g = 1.25e-3;
        for k in 1..=5 {
            let u = s.velocity(0, 1.001e6, 1e6, 1e-4, 4, 1e-8);
            let expected = g * (1e3 + 0.01 * k as f64 * 1e3);
            assert!((u - expected).abs() < 1e-9 * expected, "step {k}: {u} vs {expected}");
        }
        assert_eq!(s.sums, [5e3, 0.0], "one sum per wall");
        // At the cap the sum is frozen.
        let mut c = servo(0.01, 1e-3);
        for _ in 0..100 {
            assert_eq!(c.velocity(1, 2e6, 1e6, 1e-4, 4, 1e-8), 1e-3);
        }
        assert_eq!(c.sums, [0.0, 0.0]);
    }

    #[test]
    fn constant_gain_servo_ignores_contacts_and_area() {
        let mut s = Servo {
            gain: Some(2e-9),
            ..servo(0.0, 10.0)
        };
        for (area, contacts) in [(1e-4, 4), (3e-4, 40)] {
            let u = s.velocity(1, 1.001e6, 1e6, area, contacts, 1e-8);
            assert!((u - 2e-9 * 1e3).abs() < 1e-18, "{u}");
        }
    }

    fn triaxial_scene(law: &str, material: &str) -> Scene {
        let text = crate::compile::scene::presets::find("dense-1mpa-small").unwrap().toml;
        let mut s = crate::compile::scene::parse(text, "test").unwrap();
        s.contact.law = toml::from_str::<toml::Table>(&format!("law = \"{law}\""))
            .unwrap()
            .get("law")
            .map(|v| v.clone().try_into().unwrap())
            .unwrap();
        for m in &mut s.materials {
            *m = toml::from_str(&format!("name = \"{}\"\n{material}", m.name)).unwrap();
        }
        s
    }

    #[test]
    fn servo_stiffness_comes_from_the_law() {
        // Linear: the series rule, bit for bit as the law's params give it.
        let s = triaxial_scene("linear", "kn = 3e6\nks = 1e6\nfriction = 0.5");
        let t = s.triaxial.clone().unwrap();
        assert_eq!(wall_contact_stiffness(&s, &t).unwrap(), 3e6 * 3e6 / (3e6 + 3e6));
        // Hertz-Mindlin: no kn needed; Sn = 2 E* sqrt(R d) at the d where Sn d is the
        // wall-contact force sigma'o d^2 (E* of the pair: the wall rigid only through its
        // own modulus), for a stiff and a soft modulus.
        let r = 0.25 * (t.diameter_min + t.diameter_max);
        for young in [7e10, 1e9] {
            let h = triaxial_scene(
                "hertz_mindlin",
                &format!("young = {young}\npoisson = 0.25\nfriction = 0.5"),
            );
            let k = wall_contact_stiffness(&h, &t).unwrap();
            let e_star = 1.0 / (2.0 * (1.0 - 0.25f64 * 0.25) / young);
            let force = t.confining * 4.0 * r * r;
            let d = (force / (2.0 * e_star * r.sqrt())).powf(2.0 / 3.0);
            let expected = 2.0 * e_star * (r * d).sqrt();
            assert!((k / expected - 1.0).abs() < 1e-6, "E = {young}: {k} vs {expected}");
        }
        // A missing property is named with the material.
        let bad = triaxial_scene("linear", "friction = 0.5");
        let err = wall_contact_stiffness(&bad, &t).unwrap_err().to_string();
        assert!(err.contains(".kn` = missing"), "{err}");
    }

    #[test]
    fn dissociation_walls_hold_their_servo_velocity_between_updates_or_stay_fixed() {
        use crate::compile::scene::Boundary;
        use crate::solver::world::WallShape;
        use crate::study::measure::tests::wall;
        let plane = |z: f64, nz: f64, f: f64| {
            wall(
                "p",
                WallShape::Plane {
                    point: V3::new(0.0, 0.0, z),
                    normal: V3::new(0.0, 0.0, nz),
                },
                V3::new(0.0, 0.0, f),
                0.0,
            )
        };
        // sigma_a 2 MPa on a 2 mm radius, sigma_r 1 MPa on 8 mm of height; the targets
        // 1.5 and 0.8 MPa: both walls must move outwards (positive velocities).
        let (r, h) = (2e-3, 8e-3);
        let fa = 2e6 * PI * r * r;
        let cylinder = wall(
            "c",
            WallShape::Cylinder {
                center: V3::zeros(),
                axis: V3::z(),
                radius: r,
            },
            V3::zeros(),
            1e6 * 2.0 * PI * r * h,
        );
        let mut w = crate::study::measure::tests::world_with(
            vec![plane(0.0, 1.0, fa), plane(h, -1.0, -fa), cylinder],
            Default::default(),
        );
        for (boundary, moves) in [
            (Boundary::Cs, [true, true]),
            (Boundary::K0, [true, false]),
            (Boundary::Zs, [false, false]),
        ] {
            let mut sv = servo(0.0, 10.0);
            sv.interval = 2;
            w.walls[TOP].velocity = V3::zeros();
            w.walls[CYLINDER].radial_velocity = 0.3;
            let mut seen = Vec::new();
            for step in 0..4 {
                w.step = step;
                hydrate::dissociation_control(&mut w, &mut sv, boundary, [1.5e6, 0.8e6]);
                seen.push([w.walls[TOP].velocity.z, w.walls[CYLINDER].radial_velocity]);
            }
            for (k, &m) in moves.iter().enumerate() {
                for (step, v) in seen.iter().enumerate() {
                    if m {
                        // Set at the due steps (0, 2) and held at the others.
                        assert!(v[k] > 0.0, "{boundary:?} wall {k} step {step}: {v:?}");
                        assert_eq!(v[k], seen[step - step % 2][k], "{boundary:?} wall {k} step {step}");
                    } else {
                        assert_eq!(v[k], 0.0, "{boundary:?} wall {k} step {step}: not fixed");
                    }
                }
            }
        }
    }
}
