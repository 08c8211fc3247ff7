//! Central-difference (leapfrog) integration with Cundall local damping.
//!
//! Velocities live at half steps: `v(t + dt/2) = v(t - dt/2) + dt * F_d / m`,
//! `x(t + dt) = x(t) + dt * v(t + dt/2)`, and likewise for angular velocity (spheres:
//! isotropic inertia, no orientation needed). Local damping (PFC):
//! `F_d = F - alpha |F| sign(v)` per component, for forces and torques.

use crate::solver::team::{Parts, Team};
use crate::solver::world::Particles;
use crate::V3;

/// Particles per parallel task (fixed: determinism).
pub const CHUNK: usize = 256;

/// The damping force `-alpha |F| sign(v)` per component.
#[inline(always)]
fn damping_force(f: V3, v: V3, alpha: f64) -> V3 {
    let mut out = V3::zeros();
    for k in 0..3 {
        let s = if v[k] > 0.0 {
            1.0
        } else if v[k] < 0.0 {
            -1.0
        } else {
            0.0
        };
        out[k] = -alpha * f[k].abs() * s;
    }
    out
}

/// Advance velocities and positions by one step. Returns the largest
/// `|x - ref_pos| + max(0, r - ref_radius)` (m, for the Verlet criterion) and the energy
/// dissipated by local damping (J). `scratch` holds one value per chunk.
///
/// The work is shared by `team` in fixed chunks of [`CHUNK`] particles (the results do
/// not depend on its size).
///
/// `net(i, mass, &mut force, &mut torque)` runs first for each particle: it may fill in the
/// force and torque (the engine gathers them from the contact slots there, saving a
/// pass) or leave them as they are.
#[allow(clippy::too_many_arguments)]
pub fn leapfrog<F>(
    team: &mut Team,
    p: &mut Particles,
    dt: f64,
    alpha: f64,
    ref_pos: &[V3],
    ref_radius: &[f64],
    scratch: &mut [f64],
    net: F,
) -> (f64, f64)
where
    F: Fn(usize, f64, &mut V3, &mut V3) + Sync,
{
    let Particles {
        pos,
        vel,
        omega,
        force,
        torque,
        radius,
        mass,
        inv_mass,
        inv_inertia,
        ..
    } = p;
    let (radius, mass, inv_mass, inv_inertia) = (&*radius, &*mass, &*inv_mass, &*inv_inertia);
    let mut maxes = vec![0.0; pos.len().div_ceil(CHUNK)];
    let mut chunks: Vec<_> = pos
        .chunks_mut(CHUNK)
        .zip(vel.chunks_mut(CHUNK))
        .zip(omega.chunks_mut(CHUNK))
        .zip(force.chunks_mut(CHUNK))
        .zip(torque.chunks_mut(CHUNK))
        .zip(scratch.iter_mut().zip(maxes.iter_mut()))
        .enumerate()
        .collect();
    let parts = Parts::new(chunks.iter_mut());
    team.run(&|t| {
        while let Some((c, (((((pos, vel), omega), force), torque), (diss, max)))) = parts.claim(t) {
            let base = *c * CHUNK;
            let mut d = 0.0;
            let mut m2: f64 = 0.0;
            for k in 0..pos.len() {
                let i = base + k;
                net(i, mass[i], &mut force[k], &mut torque[k]);
                let (force, torque) = (&force[k], &torque[k]);
                if alpha == 0.0 || inv_mass[i] == 0.0 {
                    vel[k] += force * (inv_mass[i] * dt);
                    omega[k] += torque * (inv_inertia[i] * dt);
                } else {
                    // Work of the damping force over the step, at the mean velocity.
                    let fd = damping_force(*force, vel[k], alpha);
                    let v0 = vel[k];
                    vel[k] += (force + fd) * (inv_mass[i] * dt);
                    d -= fd.dot(&(v0 + vel[k])) * 0.5 * dt;
                    let td = damping_force(*torque, omega[k], alpha);
                    let w0 = omega[k];
                    omega[k] += (torque + td) * (inv_inertia[i] * dt);
                    d -= td.dot(&(w0 + omega[k])) * 0.5 * dt;
                }
                pos[k] += vel[k] * dt;
                let grow = (radius[i] - ref_radius[i]).max(0.0);
                let moved = (pos[k] - ref_pos[i]).norm() + grow;
                m2 = m2.max(moved);
            }
            **diss = d;
            **max = m2;
        }
    });
    drop(chunks);
    let max_disp = maxes.iter().fold(0.0, |a: f64, &b| a.max(b));
    let diss = scratch.iter().sum();
    (max_disp, diss)
}
