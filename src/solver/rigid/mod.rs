//! Rigid clumps: groups of particles that move as one rigid body (PFC3D's clump,
//! LIGGGHTS's `fix rigid`, YADE's clump), SI units.
//!
//! A clump has the mass `M = sum m_i` of its members, its centre of mass `X`, and the
//! inertia tensor about `X` of its members as spheres,
//! `I = sum [m_i (|d_i|^2 E - d_i d_i^T) + 2/5 m_i r_i^2 E]`, `d_i = x_i - X`, held in
//! its principal frame (moments `I_1, I_2, I_3`, orientation `R` as a unit quaternion;
//! each member's centre as a fixed offset `b_i` in that frame, `x_i = X + R b_i`).
//!
//! One step, after the members' forces and torques are known (the engine runs it right
//! after the particles' leapfrog, which leaves members alone: their inverse mass and
//! inertia are zero):
//! - `F = sum f_i`, `T = sum (R b_i) x f_i + t_i` (arms at the positions the forces were
//!   computed at);
//! - Cundall local damping on the body, per component: `F_d = -alpha |F| sign(V)`,
//!   `T_d = -alpha |T| sign(omega)`;
//! - leapfrog: `V += (F + F_d) dt / M`, `X += V dt`, angular momentum (world frame)
//!   `L += (T + T_d) dt`;
//! - orientation, second order: `omega_a = R I^-1 R^T L`, `R_h = exp(omega_a dt / 2) R`,
//!   `omega = R_h I^-1 R_h^T L`, `R = exp(omega dt) R`;
//! - members: `x_i = X + R b_i`, their velocity the displacement of the step over `dt`
//!   (so the contacts' shear springs see exactly the body's motion) and their spin
//!   `omega`.
//!
//! Contacts between two members of one clump are not computed (the engine suppresses
//! them: internal forces cancel in `F` and `T`), as `neigh_modify exclude molecule` in
//! LIGGGHTS. A contact's effective mass takes the clump's mass for a member (as
//! LIGGGHTS's `mass_rigid`), so viscous dashpots damp the body, not the sphere.

use crate::solver::world::Particles;
use crate::V3;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion};

/// No clump (the value of [`Clumps::body_of`] for a free particle).
pub const NONE: u32 = u32::MAX;

/// Every clump, one array per quantity (SI units); empty: the clump pass does not run.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Clumps {
    /// Members of clump `c`: `members[start[c]..start[c + 1]]` (`start` has one more entry
    /// than there are clumps, or none).
    pub start: Vec<u32>,
    /// Member particles (slots).
    pub members: Vec<u32>,
    /// Each member's centre in its clump's principal frame, m.
    pub offset: Vec<V3>,
    /// Clump mass, kg.
    pub mass: Vec<f64>,
    /// Principal moments of inertia, kg m^2.
    pub inertia: Vec<V3>,
    /// Centre of mass, m.
    pub pos: Vec<V3>,
    /// Velocity of the centre of mass, m/s (half a step behind the positions).
    pub vel: Vec<V3>,
    /// Angular momentum about the centre of mass, world frame, kg m^2/s (half a step
    /// behind).
    pub angmom: Vec<V3>,
    /// Orientation: principal frame to world.
    pub orient: Vec<UnitQuaternion<f64>>,
    /// Per particle slot: its clump, or [`NONE`].
    pub body_of: Vec<u32>,
}

/// Why a set of clumps cannot be made.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ClumpError {
    /// A member slot outside the particles.
    #[error("clump {clump}: member slot {slot} is not a particle (there are {count})")]
    NoSuchParticle {
        /// Clump index.
        clump: usize,
        /// The slot.
        slot: u32,
        /// Number of particles.
        count: usize,
    },
    /// A particle in two clumps, or twice in one.
    #[error("particle slot {slot} is in more than one clump (or twice in clump {clump})")]
    Shared {
        /// Clump index.
        clump: usize,
        /// The slot.
        slot: u32,
    },
    /// A fixed particle cannot be a member.
    #[error("clump {clump}: member slot {slot} is a fixed particle")]
    Fixed {
        /// Clump index.
        clump: usize,
        /// The slot.
        slot: u32,
    },
}

impl Clumps {
    /// Number of clumps.
    pub fn len(&self) -> usize {
        self.mass.len()
    }
    /// True when there is none.
    pub fn is_empty(&self) -> bool {
        self.mass.is_empty()
    }
    /// Members of clump `c` (slots).
    pub fn members_of(&self, c: usize) -> &[u32] {
        &self.members[self.start[c] as usize..self.start[c + 1] as usize]
    }
    /// The clump of particle slot `i`, if any.
    #[inline(always)]
    pub fn of(&self, i: usize) -> Option<usize> {
        match self.body_of.get(i) {
            Some(&c) if c != NONE => Some(c as usize),
            _ => None,
        }
    }

    /// True when slots `i` and `j` are members of one clump (their contact is not
    /// computed, counted or listed).
    #[inline(always)]
    pub fn same(&self, i: usize, j: usize) -> bool {
        !self.is_empty() && self.of(i).is_some_and(|c| self.of(j) == Some(c))
    }

    /// Make one clump of each group of particle slots (empty groups are skipped), from
    /// the particles' current positions, velocities and spins (momentum and angular
    /// momentum kept); the members' inverse mass and inertia become zero (the clump
    /// moves them) and their velocities the body's.
    pub fn build(p: &mut Particles, groups: &[Vec<u32>]) -> Result<Clumps, ClumpError> {
        let n = p.len();
        let mut c = Clumps {
            body_of: vec![NONE; n],
            ..Default::default()
        };
        c.start.push(0);
        for (g, group) in groups.iter().filter(|g| !g.is_empty()).enumerate() {
            for &s in group {
                if s as usize >= n {
                    return Err(ClumpError::NoSuchParticle {
                        clump: g,
                        slot: s,
                        count: n,
                    });
                }
                if c.body_of[s as usize] != NONE {
                    return Err(ClumpError::Shared { clump: g, slot: s });
                }
                if p.is_fixed(s as usize) {
                    return Err(ClumpError::Fixed { clump: g, slot: s });
                }
                c.body_of[s as usize] = g as u32;
            }
            let idx = || group.iter().map(|&s| s as usize);
            let mass: f64 = idx().map(|i| p.mass[i]).sum();
            let x = idx().map(|i| p.pos[i] * p.mass[i]).sum::<V3>() / mass;
            let v = idx().map(|i| p.vel[i] * p.mass[i]).sum::<V3>() / mass;
            let mut tensor = Matrix3::zeros();
            let mut l = V3::zeros();
            for i in idx() {
                let d = p.pos[i] - x;
                tensor += (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * p.mass[i]
                    + Matrix3::identity() * p.inertia[i];
                l += d.cross(&(p.vel[i] - v)) * p.mass[i] + p.omega[i] * p.inertia[i];
            }
            let eig = nalgebra::SymmetricEigen::new(tensor);
            let mut axes = eig.eigenvectors;
            if axes.determinant() < 0.0 {
                axes.column_mut(2).neg_mut();
            }
            let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(axes));
            for i in idx() {
                c.members.push(i as u32);
                c.offset.push(q.inverse_transform_vector(&(p.pos[i] - x)));
            }
            c.start.push(c.members.len() as u32);
            c.mass.push(mass);
            c.inertia.push(eig.eigenvalues);
            c.pos.push(x);
            c.vel.push(v);
            c.angmom.push(l);
            c.orient.push(q);
        }
        for k in 0..c.len() {
            let omega = c.omega(k, &c.orient[k]);
            for m in c.start[k] as usize..c.start[k + 1] as usize {
                let i = c.members[m] as usize;
                p.inv_mass[i] = 0.0;
                p.inv_inertia[i] = 0.0;
                p.vel[i] = c.vel[k] + omega.cross(&(c.orient[k] * c.offset[m]));
                p.omega[i] = omega;
            }
        }
        Ok(c)
    }

    /// Angular velocity of clump `k` with orientation `q` (rad/s).
    fn omega(&self, k: usize, q: &UnitQuaternion<f64>) -> V3 {
        let lb = q.inverse_transform_vector(&self.angmom[k]);
        q * lb.component_div(&self.inertia[k])
    }

    /// Advance every clump by one step from its members' forces and torques (see the
    /// module notes) and place the members. Returns the largest
    /// `|x - ref_pos| + max(0, r - ref_radius)` of a member (m, the Verlet criterion) and
    /// the energy dissipated by local damping (J).
    pub fn advance(
        &mut self,
        p: &mut Particles,
        dt: f64,
        alpha: f64,
        ref_pos: &[V3],
        ref_radius: &[f64],
    ) -> (f64, f64) {
        let (mut moved, mut diss) = (0.0f64, 0.0);
        for k in 0..self.len() {
            let (s, e) = (self.start[k] as usize, self.start[k + 1] as usize);
            let q = self.orient[k];
            let (mut f, mut t) = (V3::zeros(), V3::zeros());
            for m in s..e {
                let i = self.members[m] as usize;
                f += p.force[i];
                t += (q * self.offset[m]).cross(&p.force[i]) + p.torque[i];
            }
            let omega0 = self.omega(k, &q);
            let (v0, x0) = (self.vel[k], self.pos[k]);
            if alpha > 0.0 {
                let fd = damping(&f, &v0, alpha);
                let td = damping(&t, &omega0, alpha);
                self.vel[k] += (f + fd) * (dt / self.mass[k]);
                self.angmom[k] += (t + td) * dt;
                let omega1 = self.omega(k, &q);
                diss -= fd.dot(&(v0 + self.vel[k])) * 0.5 * dt + td.dot(&(omega0 + omega1)) * 0.5 * dt;
            } else {
                self.vel[k] += f * (dt / self.mass[k]);
                self.angmom[k] += t * dt;
            }
            self.pos[k] += self.vel[k] * dt;
            let wa = self.omega(k, &q);
            let half = UnitQuaternion::from_scaled_axis(wa * (0.5 * dt)) * q;
            let omega = self.omega(k, &half);
            let q1 = UnitQuaternion::from_scaled_axis(omega * dt) * q;
            self.orient[k] = q1;
            for m in s..e {
                let i = self.members[m] as usize;
                let before = x0 + q * self.offset[m];
                let after = self.pos[k] + q1 * self.offset[m];
                p.pos[i] = after;
                p.vel[i] = (after - before) / dt;
                p.omega[i] = omega;
                let grow = (p.radius[i] - ref_radius.get(i).copied().unwrap_or(p.radius[i])).max(0.0);
                let r0 = ref_pos.get(i).copied().unwrap_or(before);
                moved = moved.max((after - r0).norm() + grow);
            }
        }
        (moved, diss)
    }

    /// Renumber the member slots after particles were removed or reordered (`map[old]`:
    /// the new slot, `None` when removed); a removed member leaves its clump, whose mass
    /// and inertia are then those of the rest, rebuilt from the members' state.
    pub fn remap(&mut self, p: &mut Particles, map: &[Option<u32>]) -> Result<(), ClumpError> {
        let groups: Vec<Vec<u32>> = (0..self.len())
            .map(|k| {
                self.members_of(k)
                    .iter()
                    .filter_map(|&s| map.get(s as usize).copied().flatten())
                    .collect()
            })
            .collect();
        // The members are held by the clumps: restore their own inverse mass first.
        for &s in groups.iter().flatten() {
            let i = s as usize;
            p.inv_mass[i] = 1.0 / p.mass[i];
            p.inv_inertia[i] = 1.0 / p.inertia[i];
        }
        *self = Clumps::build(p, &groups)?;
        Ok(())
    }

    /// Kinetic energy of the clumps at the velocities they hold, J.
    pub fn kinetic(&self) -> f64 {
        (0..self.len())
            .map(|k| {
                let w = self.omega(k, &self.orient[k]);
                0.5 * self.mass[k] * self.vel[k].norm_squared() + 0.5 * w.dot(&self.angmom[k])
            })
            .sum()
    }

    /// Bytes held by the arrays (capacity).
    pub fn bytes(&self) -> usize {
        let v3 = std::mem::size_of::<V3>();
        (self.start.capacity() + self.members.capacity() + self.body_of.capacity()) * 4
            + (self.offset.capacity()
                + self.inertia.capacity()
                + self.pos.capacity()
                + self.vel.capacity()
                + self.angmom.capacity())
                * v3
            + self.mass.capacity() * 8
            + self.orient.capacity() * std::mem::size_of::<UnitQuaternion<f64>>()
    }
}

/// `-alpha |F| sign(v)` per component.
fn damping(f: &V3, v: &V3, alpha: f64) -> V3 {
    V3::from_fn(|k, _| {
        -alpha
            * f[k].abs()
            * if v[k] > 0.0 {
                1.0
            } else if v[k] < 0.0 {
                -1.0
            } else {
                0.0
            }
    })
}

#[cfg(test)]
mod tests;
