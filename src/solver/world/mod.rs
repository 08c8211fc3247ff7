//! State: particles as structs of arrays, walls, materials.

use crate::solver::contact::Material;
use crate::V3;

/// All particles, one array per quantity (SI units).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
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
    /// Stable identity: the particle's index in the scene's input order. The arrays
    /// themselves are kept in spatial (cell) order for memory locality.
    pub id: Vec<u32>,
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
        self.id.push(self.id.len() as u32);
    }

    /// Reorder every array by `order` (a permutation: new slot k holds old particle
    /// `order[k]`).
    pub fn permute(&mut self, order: &[usize]) {
        fn apply<T: Copy>(v: &mut Vec<T>, order: &[usize]) {
            let old = std::mem::take(v);
            v.extend(order.iter().map(|&i| old[i]));
        }
        apply(&mut self.pos, order);
        apply(&mut self.vel, order);
        apply(&mut self.omega, order);
        apply(&mut self.force, order);
        apply(&mut self.torque, order);
        apply(&mut self.radius, order);
        apply(&mut self.mass, order);
        apply(&mut self.inv_mass, order);
        apply(&mut self.inertia, order);
        apply(&mut self.inv_inertia, order);
        apply(&mut self.material, order);
        apply(&mut self.id, order);
    }

    /// Sort the particles along a Morton (Z-order) curve of cells of edge `cell` (m),
    /// so that neighbours in space are neighbours in memory. Stable: particles in one
    /// cell keep their relative order, so the result depends only on the input.
    pub fn sort_by_cell(&mut self, cell: f64) {
        if self.len() < 2 || cell.is_nan() || cell <= 0.0 {
            return;
        }
        let mut lo = V3::repeat(f64::INFINITY);
        for x in &self.pos {
            lo = lo.inf(x);
        }
        let spread = |v: u64| -> u64 {
            // Spread the low 21 bits of v to every third bit.
            let mut x = v & 0x1f_ffff;
            x = (x | x << 32) & 0x001f_0000_0000_ffff;
            x = (x | x << 16) & 0x001f_0000_ff00_00ff;
            x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
            x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
            (x | x << 2) & 0x1249_2492_4924_9249
        };
        let keys: Vec<u64> = self
            .pos
            .iter()
            .map(|x| {
                let c = |k: usize| (((x[k] - lo[k]) / cell) as u64).min(0x1f_ffff);
                spread(c(0)) | spread(c(1)) << 1 | spread(c(2)) << 2
            })
            .collect();
        let mut order: Vec<usize> = (0..self.len()).collect();
        order.sort_by_key(|&i| keys[i]);
        self.permute(&order);
    }

    /// Keep the particles with `keep[i]` (missing entries count as kept), in order.
    pub fn retain(&mut self, keep: &[bool]) {
        let order: Vec<usize> = (0..self.len())
            .filter(|&i| keep.get(i).copied().unwrap_or(true))
            .collect();
        self.permute(&order);
    }

    /// Total volume of the spheres whose material passes `filter`, m^3.
    pub fn volume_where(&self, filter: impl Fn(u16) -> bool) -> f64 {
        (0..self.len())
            .filter(|&i| filter(self.material[i]))
            .map(|i| 4.0 / 3.0 * std::f64::consts::PI * self.radius[i].powi(3))
            .sum()
    }

    /// Release spare capacity of every array.
    pub fn shrink_to_fit(&mut self) {
        self.pos.shrink_to_fit();
        self.vel.shrink_to_fit();
        self.omega.shrink_to_fit();
        self.force.shrink_to_fit();
        self.torque.shrink_to_fit();
        self.radius.shrink_to_fit();
        self.mass.shrink_to_fit();
        self.inv_mass.shrink_to_fit();
        self.inertia.shrink_to_fit();
        self.inv_inertia.shrink_to_fit();
        self.material.shrink_to_fit();
        self.id.shrink_to_fit();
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
            + self.id.capacity() * 4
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
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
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
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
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
            WallShape::Plane { point, normal } => crate::solver::contact::geom::plane_gap(x, r, point, normal),
            WallShape::Cylinder { center, axis, radius } => {
                crate::solver::contact::geom::cylinder_gap(x, r, center, axis, *radius)
            }
        }
    }
}

/// Material table plus the particles' and walls' indices into it.
pub type Materials = Vec<Material>;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::rng::Rng;

    #[test]
    fn cell_sort_is_a_permutation_that_keeps_ids_with_their_data() {
        let mut rng = Rng::new(5);
        let mut p = Particles::default();
        for _ in 0..500 {
            let x = V3::new(rng.uniform(), rng.uniform(), rng.uniform()) * 1e-2;
            p.push(x, rng.range(1e-4, 4e-4), 2650.0, 0, V3::zeros(), V3::zeros(), false);
        }
        let before = p.clone();
        p.sort_by_cell(1e-3);
        assert_ne!(p.id, before.id, "500 random points should be reordered");
        for k in 0..p.len() {
            let i = p.id[k] as usize;
            assert_eq!(p.pos[k], before.pos[i]);
            assert_eq!(p.radius[k], before.radius[i]);
            assert_eq!(p.mass[k], before.mass[i]);
        }
        // Neighbours in memory are near in space: mean distance between consecutive
        // particles well below that of the input order.
        let mean_step =
            |q: &Particles| (1..q.len()).map(|k| (q.pos[k] - q.pos[k - 1]).norm()).sum::<f64>() / q.len() as f64;
        assert!(mean_step(&p) < 0.5 * mean_step(&before));
    }
}
