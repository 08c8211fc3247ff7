//! The compile step: a validated scene becomes the solver's [`World`] (materials
//! resolved, particles placed or read from the packing file, walls named), the law's
//! settings and the time-step rule, and then an engine monomorphised for its law.
//! This is the only place where a scene meets the solver.

use crate::compile::scene::{invalid, MaterialCfg, Scene, SceneError, WallCfg};
use crate::compile::{generate, packing};
use crate::solver::bond::Bonds;
use crate::solver::contact::{ContactLaw, LawConfig, Material};
use crate::solver::engine::{Engine, Invalid, Simulation, StepRule, World, DEFAULT_SKIN};
use crate::solver::registry;
use crate::solver::world::{Particles, Wall, WallShape};
use crate::V3;
use std::path::Path;

/// Errors from building an engine or from a protocol that changes it.
#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    /// The scene is invalid.
    #[error(transparent)]
    Scene(#[from] SceneError),
}

impl From<Invalid> for EngineError {
    fn from(e: Invalid) -> Self {
        EngineError::Scene(e.into())
    }
}

/// The law's settings of a scene (`[contact]` and `[damping]`).
pub fn law_config(scene: &Scene) -> LawConfig {
    LawConfig {
        stiffness_rule: scene.contact.stiffness_rule,
        shear_rotation: scene.contact.shear_rotation,
        damping: scene.damping.clone(),
        settings: scene.contact.settings_given(),
    }
}

/// A scene material for the solver: density, friction and the law fields given
/// (each law reads and checks those it declares; the linear law's `ks` defaults to
/// its `kn` there).
pub fn material_of(m: &MaterialCfg) -> Material {
    let given = [("kn", m.kn), ("ks", m.ks), ("young", m.young), ("poisson", m.poisson)];
    Material {
        name: m.name.clone(),
        density: m.density,
        friction: m.friction,
        fields: given
            .into_iter()
            .filter_map(|(k, v)| v.map(|v| (k.to_string(), v)))
            .collect(),
    }
}

/// The time-step rule of a scene.
pub fn step_rule(scene: &Scene) -> StepRule {
    StepRule {
        dt: scene.simulation.dt,
        critical: scene.simulation.critical_step,
        dt_factor: scene.simulation.dt_factor,
        damping_beta: scene.damping.normal_ratio(),
        damping_gamma: scene.damping.normal_gamma.unwrap_or(0.0),
    }
}

/// Compile a scene into an engine monomorphised for its contact law.
pub fn build_engine(scene: &Scene, base_dir: &Path) -> Result<Box<dyn Engine>, EngineError> {
    let world = world_of(scene, base_dir)?;
    let e = registry::build_engine(scene.contact.law, &law_config(scene), world, step_rule(scene))?;
    // A plain run lasts `simulation.duration`: a step longer than that is no run.
    let (dt, duration) = (e.world().dt, scene.simulation.duration);
    if scene.triaxial.is_none() && dt > duration {
        return Err(crate::compile::scene::invalid(
            "simulation.duration",
            duration,
            format!("at least one time step: {dt:.3e} s here, set by {}", step_cause(scene)),
        )
        .into());
    }
    Ok(e)
}

/// What set a scene's time step, for a message: `simulation.dt`, or the factor of the
/// critical step.
pub fn step_cause(scene: &Scene) -> String {
    if scene.simulation.dt.is_some() {
        "simulation.dt".to_string()
    } else {
        format!(
            "simulation.dt_factor = {} of the critical step of the contact stiffness (kn, or the Hertz modulus)",
            scene.simulation.dt_factor
        )
    }
}

/// An engine of the scene's law holding a saved state (`Engine::save_state`).
pub fn restore_engine(scene: &Scene, state: &[u8]) -> Result<Box<dyn Engine>, String> {
    registry::restore_engine(scene.contact.law, &law_config(scene), step_rule(scene), state)
}

/// Compile a scene into the engine of law `L` (the concrete type, for tests and
/// benchmarks that reach inside it).
pub fn simulation<L: ContactLaw>(scene: &Scene, base_dir: &Path) -> Result<Simulation<L>, EngineError> {
    let world = world_of(scene, base_dir)?;
    Ok(Simulation::new(L::new(&law_config(scene)), world, step_rule(scene))?)
}

/// The world of a validated scene: materials, particles (given, read, generated),
/// walls, the Verlet skin; particles sorted by cell for locality (ids keep the input
/// order).
pub fn world_of(scene: &Scene, base_dir: &Path) -> Result<World, EngineError> {
    let materials: Vec<Material> = scene.materials.iter().map(material_of).collect();
    let mat_index = |name: &str| materials.iter().position(|m| m.name == name).unwrap_or(0) as u16;

    let mut particles = Particles::default();
    for p in &scene.particles {
        let m = mat_index(&p.material);
        particles.push(
            V3::from(p.position),
            p.radius,
            materials[m as usize].density,
            m,
            V3::from(p.velocity),
            V3::from(p.angular_velocity),
            p.fixed,
        );
    }
    if let Some(pk) = &scene.packing {
        let path = base_dir.join(&pk.file);
        let rows = packing::read(&path)?;
        for row in &rows {
            let name = row.material.as_deref().unwrap_or(&pk.material);
            let Some(m) = materials.iter().position(|m| m.name == name) else {
                return Err(SceneError::Packing {
                    path: path.display().to_string(),
                    msg: format!("line {}: material `{name}` is not in [[materials]]", row.line),
                }
                .into());
            };
            particles.push(
                row.pos,
                row.r,
                materials[m].density,
                m as u16,
                V3::zeros(),
                V3::zeros(),
                false,
            );
        }
    }
    if let Some(g) = &scene.generate {
        let m = mat_index(&g.material);
        let existing: Vec<(V3, f64)> = particles
            .pos
            .iter()
            .cloned()
            .zip(particles.radius.iter().cloned())
            .collect();
        for (x, r, v) in generate::place(g, "generate", &existing)? {
            particles.push(x, r, materials[m as usize].density, m, v, V3::zeros(), false);
        }
    }

    let mut walls = Vec::new();
    for (i, w) in scene.walls.iter().enumerate() {
        walls.push(match w {
            WallCfg::Plane(p) => Wall {
                name: p.name.clone().unwrap_or_else(|| format!("wall{i}")),
                shape: WallShape::Plane {
                    point: V3::from(p.point),
                    normal: V3::from(p.normal).normalize(),
                },
                velocity: V3::from(p.velocity),
                radial_velocity: 0.0,
                material: mat_index(&p.material),
                force: V3::zeros(),
                radial_force: 0.0,
                contacts: 0,
            },
            WallCfg::Cylinder(c) => Wall {
                name: c.name.clone().unwrap_or_else(|| format!("wall{i}")),
                shape: WallShape::Cylinder {
                    center: V3::from(c.center),
                    axis: V3::from(c.axis).normalize(),
                    radius: c.radius,
                },
                velocity: V3::zeros(),
                radial_velocity: c.radial_velocity,
                material: mat_index(&c.material),
                force: V3::zeros(),
                radial_force: 0.0,
                contacts: 0,
            },
        });
    }
    for (i, w) in walls.iter().enumerate() {
        if walls[..i].iter().any(|o| o.name == w.name) {
            return Err(invalid(format!("walls[{i}].name"), &w.name, "unique among walls").into());
        }
    }

    let n = particles.len();
    let mean_r = particles.radius.iter().sum::<f64>() / n.max(1) as f64;
    let skin = scene.simulation.skin.unwrap_or(DEFAULT_SKIN * mean_r);
    // Spatial order for locality (ids keep the input order), in cells of the default
    // skin whatever the scene's: the order sets the order of every sum, so a skin of
    // its own would change the results in their last digits, where it should change
    // only the cost.
    let rmax = particles.radius.iter().cloned().fold(0.0, f64::max);
    particles.sort_by_cell(2.0 * rmax + DEFAULT_SKIN * mean_r);
    particles.shrink_to_fit();
    let world = World {
        particles,
        walls,
        materials,
        dt: 0.0,
        time: 0.0,
        step: 0,
        gravity: V3::from(scene.simulation.gravity),
        local_damping: scene.damping.local,
        skin,
        bonds: Bonds::default(),
        hydrate_material: None,
        clumps: Default::default(),
    };
    Ok(world)
}
