use super::*;
use crate::compile::scene::Scene;
use crate::harness::verify::{material, plane, scene};
use crate::solver::contact::linear::Linear;
use std::path::Path;

/// A box of 6 walls holding `count` grains with gravity, friction and damping.
fn boxed(count: usize) -> Scene {
    let side = 0.9e-3 * (count as f64).cbrt();
    let w = "wall";
    let mut s = scene(
        vec![material("grain", 1e7, 1e7, 0.5), material(w, 2e7, 2e7, 0.3)],
        vec![],
        vec![
            plane([0.0; 3], [1.0, 0.0, 0.0], [0.0; 3], w),
            plane([side, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0; 3], w),
            plane([0.0; 3], [0.0, 1.0, 0.0], [0.0; 3], w),
            plane([0.0, side, 0.0], [0.0, -1.0, 0.0], [0.0; 3], w),
            plane([0.0; 3], [0.0, 0.0, 1.0], [0.0; 3], w),
            plane([0.0, 0.0, side], [0.0, 0.0, -1.0], [-1e-3, 0.0, -0.05], w),
        ],
        1.0,
        1.0,
    );
    s.simulation.dt = None;
    s.simulation.gravity = [0.0, 0.0, -9.81];
    s.damping.local = 0.2;
    s.damping.normal_ratio = Some(0.1);
    s.generate = Some(crate::harness::verify::grains_in_box(count, 3, side, 2.0));
    s
}

#[test]
fn forces_on_particles_and_walls_balance() {
    let mut e = crate::compile::build::simulation::<Linear>(&boxed(400), Path::new(".")).unwrap();
    let mut checked = 0;
    for step in 0..3000 {
        e.compute_forces();
        if step % 100 == 0 && e.contact_count().0 > 0 {
            let p = &e.world.particles;
            let sum: V3 = p.force.iter().sum();
            let weight: V3 = p.mass.iter().map(|m| e.world.gravity * *m).sum();
            let walls: V3 = e.world.walls.iter().map(|w| w.force).sum();
            let scale: f64 = p.force.iter().map(|f| f.norm()).sum::<f64>() + weight.norm();
            assert!((sum - (weight - walls)).norm() < 1e-12 * scale, "step {step}");
            checked += 1;
        }
        e.advance();
    }
    assert!(checked > 10);
}

#[test]
fn a_saved_state_continues_bit_for_bit() {
    let s = boxed(300);
    let mut a = crate::compile::build::simulation::<Linear>(&s, Path::new(".")).unwrap();
    for _ in 0..1500 {
        a.step();
    }
    let saved = a.save_state();
    let mut b = crate::compile::build::simulation::<Linear>(&s, Path::new(".")).unwrap();
    b.load_state(&saved).unwrap();
    for _ in 0..2500 {
        a.step();
        b.step();
    }
    assert!(a.contact_count().0 > 0);
    assert_eq!(a.world.particles.pos, b.world.particles.pos);
    assert_eq!(a.world.particles.omega, b.world.particles.omega);
    assert_eq!(a.rebuilds(), b.rebuilds());
    assert_eq!(a.energies(), b.energies());
    // A state of another law, or garbage, is refused with a message.
    let mut hs = s.clone();
    for m in hs.materials.iter_mut() {
        m.young = Some(1e8);
        m.poisson = Some(0.3);
    }
    let mut h =
        crate::compile::build::simulation::<crate::solver::contact::hertz::HertzMindlin>(&hs, Path::new(".")).unwrap();
    assert!(h.load_state(&saved).unwrap_err().contains("law"));
    assert!(b.load_state(&saved[..saved.len() / 2]).is_err());
}

#[test]
fn rebuilding_every_step_changes_nothing() {
    // Histories are carried across rebuilds: forcing a rebuild at every step must
    // give exactly the same trajectory as the skin criterion.
    let s = boxed(300);
    let mut a = crate::compile::build::simulation::<Linear>(&s, Path::new(".")).unwrap();
    let mut b = crate::compile::build::simulation::<Linear>(&s, Path::new(".")).unwrap();
    for _ in 0..4000 {
        a.step();
        b.invalidate_neighbours();
        b.step();
    }
    assert!(b.rebuilds() > 10 * a.rebuilds());
    assert!(a.contact_count().0 > 0);
    assert_eq!(a.world.particles.pos, b.world.particles.pos);
    assert_eq!(a.world.particles.omega, b.world.particles.omega);
}
