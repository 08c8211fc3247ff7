//! State: particles as structs of arrays, walls, materials.

pub mod generate;

use crate::contact::Material;
use crate::V3;

/// All particles, one array per quantity (SI units).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Particles {
    /// Centre, m.
    pub pos: Vec<V3>,
    /// Velocity, m/s (leapfrog: half a step behind the positions).
    pub vel: Vec<V3>,
    /// Angular velocity, rad/s (half a step behind).
    pub omega: Vec<V3>,
    /// Force of the current step, N.
    pub force: Vec<V3>,
    /// Torque of the current step, N m.
    pub torque: Vec<V3>,
    /// Radius, m.
    pub radius: Vec<f64>,
    /// Mass, kg.
    pub mass: Vec<f64>,
    /// 1 / mass, 1/kg; zero for a fixed particle.
    pub inv_mass: Vec<f64>,
    /// Moment of inertia 2/5 m r^2, kg m^2.
    pub inertia: Vec<f64>,
    /// 1 / inertia; zero for a fixed particle.
    pub inv_inertia: Vec<f64>,
    /// Index into the material table.
    pub material: Vec<u16>,
}

impl Particles {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.pos.len()
    }
    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Append a sphere of the given density (kg/m^3).
    #[allow(clippy::too_many_arguments)]
    pub fn push(&mut self, pos: V3, radius: f64, density: f64, material: u16, vel: V3, omega: V3, fixed: bool) {
        let mass = density * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
        let inertia = 0.4 * mass * radius * radius;
        self.pos.push(pos);
        self.vel.push(vel);
        self.omega.push(omega);
        self.force.push(V3::zeros());
        self.torque.push(V3::zeros());
        self.radius.push(radius);
        self.mass.push(mass);
        self.inertia.push(inertia);
        self.inv_mass.push(if fixed { 0.0 } else { 1.0 / mass });
        self.inv_inertia.push(if fixed { 0.0 } else { 1.0 / inertia });
        self.material.push(material);
    }

    /// True when particle `i` is fixed (moves at its prescribed velocity).
    pub fn is_fixed(&self, i: usize) -> bool {
        self.inv_mass[i] == 0.0
    }

    /// Bytes held by the arrays (capacity).
    pub fn bytes(&self) -> usize {
        let v3 = std::mem::size_of::<V3>();
        (self.pos.capacity()
            + self.vel.capacity()
            + self.omega.capacity()
            + self.force.capacity()
            + self.torque.capacity())
            * v3
            + (self.radius.capacity()
                + self.mass.capacity()
                + self.inv_mass.capacity()
                + self.inertia.capacity()
                + self.inv_inertia.capacity())
                * 8
            + self.material.capacity() * 2
    }

    /// Total volume of the spheres, m^3.
    pub fn volume(&self) -> f64 {
        self.radius
            .iter()
            .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r * r * r)
            .sum()
    }
}

/// Wall geometry.
#[derive(Clone, Debug, PartialEq)]
pub enum WallShape {
    /// Infinite plane; `normal` (unit) points towards the particles.
    Plane {
        /// A point on the plane, m.
        point: V3,
        /// Unit normal towards the particles.
        normal: V3,
    },
    /// Cylinder with particles inside.
    Cylinder {
        /// A point on the axis, m.
        center: V3,
        /// Unit axis.
        axis: V3,
        /// Radius, m.
        radius: f64,
    },
}

/// A rigid wall of infinite mass, moved kinematically.
#[derive(Clone, Debug, PartialEq)]
pub struct Wall {
    /// Name used in output columns.
    pub name: String,
    /// Geometry.
    pub shape: WallShape,
    /// Translational velocity (planes), m/s.
    pub velocity: V3,
    /// Radial velocity (cylinders), m/s, positive outwards.
    pub radial_velocity: f64,
    /// Index into the material table.
    pub material: u16,
    /// Total force the particles exert on the wall at the last step, N.
    pub force: V3,
    /// Cylinders: sum of the outward radial force components on the wall, N.
    pub radial_force: f64,
    /// Number of particles touching the wall at the last step.
    pub contacts: usize,
}

impl Wall {
    /// Velocity of the wall surface at point `x` with outward contact normal `n`, m/s.
    #[inline(always)]
    pub fn surface_velocity(&self, n: &V3) -> V3 {
        match self.shape {
            WallShape::Plane { .. } => self.velocity,
            WallShape::Cylinder { .. } => n * self.radial_velocity,
        }
    }

    /// Move the wall by its velocity over `dt`.
    pub fn advance(&mut self, dt: f64) {
        match &mut self.shape {
            WallShape::Plane { point, .. } => *point += self.velocity * dt,
            WallShape::Cylinder { radius, center, .. } => {
                *radius += self.radial_velocity * dt;
                *center += self.velocity * dt;
            }
        }
    }

    /// Gap between the wall and a sphere, m (negative when overlapping).
    pub fn gap(&self, x: &V3, r: f64) -> f64 {
        match &self.shape {
            WallShape::Plane { point, normal } => crate::contact::geom::plane_gap(x, r, point, normal),
            WallShape::Cylinder { center, axis, radius } => {
                crate::contact::geom::cylinder_gap(x, r, center, axis, *radius)
            }
        }
    }
}

/// Material table plus the particles' and walls' indices into it.
pub type Materials = Vec<Material>;
