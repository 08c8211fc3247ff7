//! Central-difference (leapfrog) integration with Cundall local damping.
//!
//! Velocities live at half steps: `v(t + dt/2) = v(t - dt/2) + dt * F_d / m`,
//! `x(t + dt) = x(t) + dt * v(t + dt/2)`, and likewise for angular velocity (spheres:
//! isotropic inertia, no orientation needed). Local damping (PFC):
//! `F_d = F - alpha |F| sign(v)` per component, for forces and torques.

use crate::world::Particles;
use crate::V3;
use rayon::prelude::*;

/// Particles per parallel task (fixed: determinism).
pub const CHUNK: usize = 1024;

#[inline(always)]
fn damped(f: V3, v: V3, alpha: f64, dissipated: &mut f64, dt: f64) -> V3 {
    if alpha == 0.0 {
        return f;
    }
    let mut out = f;
    for k in 0..3 {
        let d = alpha * f[k].abs();
        let s = if v[k] > 0.0 {
            1.0
        } else if v[k] < 0.0 {
            -1.0
        } else {
            0.0
        };
        out[k] -= d * s;
        *dissipated += d * v[k].abs() * dt;
    }
    out
}

/// Advance velocities and positions by one step. Returns the largest
/// `|x - ref_pos| + max(0, r - ref_radius)` (m, for the Verlet criterion) and the energy
/// dissipated by local damping (J). `scratch` holds one value per chunk.
pub fn leapfrog(
    p: &mut Particles,
    dt: f64,
    alpha: f64,
    ref_pos: &[V3],
    ref_radius: &[f64],
    scratch: &mut [f64],
) -> (f64, f64) {
    let Particles {
        pos,
        vel,
        omega,
        force,
        torque,
        radius,
        inv_mass,
        inv_inertia,
        ..
    } = p;
    let (force, torque, radius, inv_mass, inv_inertia) =
        (&*force, &*torque, &*radius, &*inv_mass, &*inv_inertia);
    let max_disp = pos
        .par_chunks_mut(CHUNK)
        .zip(vel.par_chunks_mut(CHUNK))
        .zip(omega.par_chunks_mut(CHUNK))
        .zip(scratch.par_iter_mut())
        .enumerate()
        .map(|(c, (((pos, vel), omega), diss))| {
            let base = c * CHUNK;
            let mut d = 0.0;
            let mut m2: f64 = 0.0;
            for k in 0..pos.len() {
                let i = base + k;
                let a = if inv_mass[i] == 0.0 { 0.0 } else { alpha };
                let f = damped(force[i], vel[k], a, &mut d, dt);
                vel[k] += f * (inv_mass[i] * dt);
                pos[k] += vel[k] * dt;
                let t = damped(torque[i], omega[k], a, &mut d, dt);
                omega[k] += t * (inv_inertia[i] * dt);
                let grow = (radius[i] - ref_radius[i]).max(0.0);
                let moved = (pos[k] - ref_pos[i]).norm() + grow;
                m2 = m2.max(moved);
            }
            *diss = d;
            m2
        })
        .reduce(|| 0.0, f64::max);
    let diss = scratch.iter().sum();
    (max_disp, diss)
}
