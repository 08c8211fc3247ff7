//! Clumps: rigid to round-off, momentum and energy of torque-free motion, response to a
//! force and a torque, renumbering.

use super::*;

/// Three unequal spheres in an L (an asymmetric top), spinning about an oblique axis.
fn top() -> (Particles, Vec<Vec<u32>>) {
    let mut p = Particles::default();
    let w = V3::new(300.0, -120.0, 200.0);
    for (x, r) in [
        (V3::new(0.0, 0.0, 0.0), 1.0e-3),
        (V3::new(1.8e-3, 0.0, 0.2e-3), 0.8e-3),
        (V3::new(0.1e-3, 1.5e-3, -0.3e-3), 0.6e-3),
    ] {
        p.push(x, r, 2650.0, 0, V3::zeros(), V3::zeros(), false);
    }
    p.push(
        V3::new(5e-3, 5e-3, 5e-3),
        1e-3,
        2650.0,
        0,
        V3::zeros(),
        V3::zeros(),
        false,
    );
    // A rigid velocity field: translation plus spin w about the origin.
    for i in 0..3 {
        p.vel[i] = V3::new(0.01, 0.0, -0.02) + w.cross(&p.pos[i]);
        p.omega[i] = w;
    }
    (p, vec![vec![0, 1, 2]])
}

fn step(c: &mut Clumps, p: &mut Particles, dt: f64, alpha: f64) -> (f64, f64) {
    let (rp, rr) = (p.pos.clone(), p.radius.clone());
    c.advance(p, dt, alpha, &rp, &rr)
}

#[test]
fn a_free_asymmetric_top_stays_rigid_and_keeps_its_momenta_and_energy() {
    let (mut p, groups) = top();
    let mut c = Clumps::build(&mut p, &groups).unwrap();
    assert_eq!(c.len(), 1);
    assert_eq!(c.body_of, vec![0, 0, 0, NONE]);
    assert!(p.is_fixed(0) && p.is_fixed(2) && !p.is_fixed(3));
    let d01 = (p.pos[1] - p.pos[0]).norm();
    let d12 = (p.pos[2] - p.pos[1]).norm();
    let (m0, l0, e0) = (c.vel[0] * c.mass[0], c.angmom[0], c.kinetic());
    // The members' own kinetic energy (half-step velocities) is the body's.
    let ek_members: f64 = (0..3)
        .map(|i| 0.5 * p.mass[i] * p.vel[i].norm_squared() + 0.5 * p.inertia[i] * p.omega[i].norm_squared())
        .sum();
    assert!((ek_members - e0).abs() < 1e-12 * e0, "{ek_members} against {e0}");
    let dt = 1e-6;
    for _ in 0..20_000 {
        for i in 0..p.len() {
            p.force[i] = V3::zeros();
            p.torque[i] = V3::zeros();
        }
        step(&mut c, &mut p, dt, 0.0);
    }
    // 20 ms at up to 380 rad/s: about 1.2 turns, tumbling (asymmetric top).
    assert!(
        ((p.pos[1] - p.pos[0]).norm() - d01).abs() < 1e-15,
        "distance 0-1 drifted"
    );
    assert!(
        ((p.pos[2] - p.pos[1]).norm() - d12).abs() < 1e-15,
        "distance 1-2 drifted"
    );
    assert_eq!(c.vel[0] * c.mass[0], m0, "momentum changed without a force");
    assert_eq!(c.angmom[0], l0, "angular momentum changed without a torque");
    let e1 = c.kinetic();
    assert!(
        ((e1 - e0) / e0).abs() < 1e-6,
        "torque-free energy drift {:e}",
        (e1 - e0) / e0
    );
    // Members move with the body: velocity = displacement over the step.
    let x0 = p.pos.clone();
    step(&mut c, &mut p, dt, 0.0);
    for (i, x) in x0.iter().enumerate().take(3) {
        assert!(((p.pos[i] - x) / dt - p.vel[i]).norm() < 1e-9);
    }
    // The free particle is not touched.
    assert_eq!(p.pos[3], V3::new(5e-3, 5e-3, 5e-3));
}

#[test]
fn a_force_on_one_member_accelerates_the_centre_and_spins_the_body() {
    let (mut p, groups) = top();
    for i in 0..3 {
        p.vel[i] = V3::zeros();
        p.omega[i] = V3::zeros();
    }
    let mut c = Clumps::build(&mut p, &groups).unwrap();
    let f = V3::new(0.0, 0.0, 1e-3);
    let arm = p.pos[1] - c.pos[0];
    let dt = 1e-7;
    for i in 0..p.len() {
        p.force[i] = V3::zeros();
        p.torque[i] = V3::zeros();
    }
    p.force[1] = f;
    p.torque[2] = V3::new(2e-7, 0.0, 0.0);
    step(&mut c, &mut p, dt, 0.0);
    let a = c.vel[0] / dt;
    assert!((a - f / c.mass[0]).norm() < 1e-12 * (f / c.mass[0]).norm());
    let l = arm.cross(&f) + V3::new(2e-7, 0.0, 0.0);
    assert!((c.angmom[0] / dt - l).norm() < 1e-12 * l.norm());
    // Local damping takes alpha |F| off per component against the motion: from rest
    // (sign 0) the first step is undamped, the second is damped.
    let v1 = c.vel[0];
    step(&mut c, &mut p, dt, 0.7);
    let dv = c.vel[0] - v1;
    assert!((dv.z - 0.3 * f.z / c.mass[0] * dt).abs() < 1e-9 * dv.z.abs());
}

#[test]
fn members_that_are_fixed_shared_or_absent_are_refused() {
    let (mut p, _) = top();
    assert!(matches!(
        Clumps::build(&mut p.clone(), &[vec![0, 9]]),
        Err(ClumpError::NoSuchParticle { slot: 9, .. })
    ));
    assert!(matches!(
        Clumps::build(&mut p.clone(), &[vec![0, 1], vec![1, 2]]),
        Err(ClumpError::Shared { slot: 1, .. })
    ));
    p.inv_mass[3] = 0.0;
    assert!(matches!(
        Clumps::build(&mut p, &[vec![3]]),
        Err(ClumpError::Fixed { slot: 3, .. })
    ));
}

#[test]
fn a_removal_renumbers_the_members_and_rebuilds_the_rest() {
    let (mut p, groups) = top();
    let mut c = Clumps::build(&mut p, &groups).unwrap();
    // Remove member 0: slots 1, 2, 3 become 0, 1, 2.
    let keep = [false, true, true, true];
    let map = [None, Some(0), Some(1), Some(2)];
    p.retain(&keep);
    c.remap(&mut p, &map).unwrap();
    assert_eq!(c.members_of(0), &[0, 1]);
    assert_eq!(c.body_of, vec![0, 0, NONE]);
    assert!((c.mass[0] - (p.mass[0] + p.mass[1])).abs() < 1e-18);
    assert!(p.is_fixed(0) && p.is_fixed(1) && !p.is_fixed(2));
}
