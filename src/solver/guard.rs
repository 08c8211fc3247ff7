//! Guards: a run that has gone wrong stops loudly, naming the step, the particle and
//! the quantity.
//!
//! Checked at every row a run writes (the check is O(particles + contacts), a small
//! fraction of the steps between two rows):
//! - a non-finite position, velocity, angular velocity, force or radius, or a
//!   non-finite wall;
//! - a non-finite kinetic energy (translation and rotation);
//! - runaway kinetic energy: a particle moving more than `guards.motion` of its radius
//!   in one step ((|v| + |w| r) dt / r, r at least the radius of its inertia; a stable
//!   quasi-static run moves far below 1e-3);
//! - an overlap beyond `guards.overlap` of the smaller radius (linear contacts at
//!   their design stiffness overlap by well under 1%);
//! - a particle whose centre is on the far side of a wall (outside the cylinder, below
//!   a platen).

use crate::solver::engine::Engine;
use serde::{Deserialize, Serialize};

/// `[guards]`: limits of the run guards.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct GuardCfg {
    /// Largest overlap over the smaller radius, (0, 2].
    pub overlap: f64,
    /// Largest distance moved in one step over the radius, (0, 1].
    pub motion: f64,
}

impl Default for GuardCfg {
    fn default() -> Self {
        GuardCfg {
            overlap: 0.25,
            motion: 0.1,
        }
    }
}

impl GuardCfg {
    /// True for the defaults (left out of canonical scene TOML).
    pub fn is_default(&self) -> bool {
        *self == GuardCfg::default()
    }
}

/// A guard that fired.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trip {
    /// Step of the check.
    pub step: u64,
    /// Stable id of the particle, if one is at fault.
    pub particle: Option<u32>,
    /// What: "non-finite velocity", "overlap", ...
    pub quantity: String,
    /// Its value (SI, or a ratio).
    pub value: f64,
    /// The bound it broke, in words.
    pub limit: String,
    /// The setting that likely caused it, where the run can name one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cause: Option<String>,
}

impl std::fmt::Display for Trip {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "guard at step {}: ", self.step)?;
        if let Some(id) = self.particle {
            write!(f, "particle {id}: ")?;
        }
        write!(f, "{} = {:e} ({})", self.quantity, self.value, self.limit)?;
        if let Some(c) = &self.cause {
            write!(f, "; likely cause: {c}")?;
        }
        Ok(())
    }
}

/// Check every guard on the engine's current state (call after `compute_forces`);
/// gives the largest overlap over the smaller radius (0 without contacts).
pub fn check(e: &dyn Engine, cfg: &GuardCfg) -> Result<f64, Trip> {
    let w = e.world();
    let p = &w.particles;
    let trip = |i: Option<usize>, quantity: String, value: f64, limit: String| Trip {
        step: w.step,
        particle: i.map(|i| p.id[i]),
        quantity,
        value,
        limit,
        cause: None,
    };
    for i in 0..p.len() {
        let vectors = [
            ("position", &p.pos[i], "m"),
            ("velocity", &p.vel[i], "m/s"),
            ("angular velocity", &p.omega[i], "rad/s"),
            ("force", &p.force[i], "N"),
        ];
        for (name, v, unit) in vectors {
            if let Some(c) = v.iter().position(|c| !c.is_finite()) {
                return Err(trip(
                    Some(i),
                    format!("non-finite {name} component {} ({unit})", ["x", "y", "z"][c]),
                    v[c],
                    "must be finite".into(),
                ));
            }
        }
        let kinetic = 0.5 * p.mass[i] * p.vel[i].norm_squared() + 0.5 * p.inertia[i] * p.omega[i].norm_squared();
        if !kinetic.is_finite() {
            return Err(trip(
                Some(i),
                "kinetic energy, translation and rotation (J)".into(),
                kinetic,
                "must be finite (a velocity or spin too large for a number)".into(),
            ));
        }
        if !(p.radius[i].is_finite() && p.radius[i] >= 0.0) {
            return Err(trip(
                Some(i),
                "radius (m)".into(),
                p.radius[i],
                "must be finite and >= 0".into(),
            ));
        }
    }
    for wall in &w.walls {
        let finite = match &wall.shape {
            crate::solver::world::WallShape::Plane { point, normal } => {
                point.iter().chain(normal.iter()).all(|c| c.is_finite())
            }
            crate::solver::world::WallShape::Cylinder { center, axis, radius } => {
                center.iter().chain(axis.iter()).all(|c| c.is_finite()) && radius.is_finite() && *radius > 0.0
            }
        } && wall.force.iter().all(|c| c.is_finite());
        if !finite {
            return Err(trip(
                None,
                format!("wall `{}` position, size or force", wall.name),
                f64::NAN,
                "must be finite, a cylinder's radius positive".into(),
            ));
        }
    }
    // Runaway kinetic energy: the fastest particle relative to its size, the larger of
    // its radius and the radius its inertia was set at (I = 2/5 m r^2): a dissolving
    // hydrate particle keeps its mass and inertia while its radius goes to zero, and
    // moves with the grains it is bonded to.
    let dt = w.dt;
    let mut worst = (0.0, usize::MAX);
    for i in 0..p.len() {
        let dynamic = if p.mass[i] > 0.0 && p.inertia[i] > 0.0 {
            (2.5 * p.inertia[i] / p.mass[i]).sqrt()
        } else {
            0.0
        };
        let size = p.radius[i].max(dynamic);
        if size > 0.0 {
            // The fastest point of the particle: its centre, or its surface spinning.
            let m = (p.vel[i].norm() + p.omega[i].norm() * p.radius[i]) * dt / size;
            if m > worst.0 {
                worst = (m, i);
            }
        }
    }
    if worst.0 > cfg.motion {
        let i = worst.1;
        let v = p.vel[i].norm();
        return Err(trip(
            Some(i),
            format!(
                "runaway kinetic energy {:.3e} J: speed {:.3e} m/s, motion per step over radius",
                0.5 * p.mass[i] * v * v,
                v
            ),
            worst.0,
            format!("at most guards.motion = {}", cfg.motion),
        ));
    }
    // A centre on the far side of a wall.
    for wall in &w.walls {
        for i in 0..p.len() {
            let out = match &wall.shape {
                crate::solver::world::WallShape::Plane { point, normal } => -(p.pos[i] - point).dot(normal),
                crate::solver::world::WallShape::Cylinder { center, axis, radius } => {
                    let d = p.pos[i] - center;
                    (d - axis * d.dot(axis)).norm() - radius
                }
            };
            if out > 0.0 {
                return Err(trip(
                    Some(i),
                    format!("distance of its centre outside wall `{}` (m)", wall.name),
                    out,
                    "must be inside every wall".into(),
                ));
            }
        }
    }
    let worst = e.worst_overlap();
    if let Some(o) = worst {
        if o.fraction > cfg.overlap {
            let with = match (o.b, o.wall) {
                (Some(b), _) => format!("particle {}", p.id[b as usize]),
                (_, Some(k)) => format!("wall `{}`", w.walls[k as usize].name),
                _ => "?".into(),
            };
            return Err(trip(
                Some(o.a as usize),
                format!("overlap with {with} over the smaller radius"),
                o.fraction,
                format!("at most guards.overlap = {}", cfg.overlap),
            ));
        }
    }
    Ok(worst.map_or(0.0, |o| o.fraction))
}
