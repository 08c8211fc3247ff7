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

/// The skin changes the cost, not the results: a scene with four times the default
/// skin lists more pairs and rebuilds less often, and its particles move bit for bit
/// as with the default (the particles are ordered in cells of the default skin).
#[test]
fn the_skin_changes_no_result() {
    let mut s = boxed(300);
    s.simulation.gravity = [3e3, 0.0, -3e4];
    let mut a = crate::compile::build::simulation::<Linear>(&s, Path::new(".")).unwrap();
    s.simulation.skin = Some(4.0 * a.world.skin);
    let mut b = crate::compile::build::simulation::<Linear>(&s, Path::new(".")).unwrap();
    assert_eq!(a.world.particles.id, b.world.particles.id, "the same order");
    for _ in 0..12000 {
        a.step();
        b.step();
    }
    assert!(
        a.contact_count().0 > 100 && a.rebuilds() > b.rebuilds(),
        "{:?}",
        (a.contact_count(), a.rebuilds())
    );
    assert!(b.pairs.len() > a.pairs.len());
    assert_eq!(a.world.particles.pos, b.world.particles.pos);
    assert_eq!(a.world.particles.omega, b.world.particles.omega);
}

/// A state saved by a version that kept the particle-wall candidates by wall, then
/// particle, loads into this version's order and continues bit for bit.
#[test]
fn a_state_with_the_wall_candidates_by_wall_continues_bit_for_bit() {
    use crate::solver::contact::linear::{LinearHistory, LinearParams};
    let mut s = boxed(300);
    // Strong gravity: the grains reach the floor and the side walls within the run.
    s.simulation.gravity = [3e3, 0.0, -3e4];
    let mut a = crate::compile::build::simulation::<Linear>(&s, Path::new(".")).unwrap();
    for _ in 0..3000 {
        a.step();
    }
    let mut old: SavedState<LinearParams, LinearHistory> = bincode::deserialize(&a.save_state()).unwrap();
    let mut order: Vec<usize> = (0..old.wall_pairs.len()).collect();
    order.sort_by_key(|&k| old.wall_pairs[k]);
    old.wall_pairs = order.iter().map(|&k| old.wall_pairs[k]).collect();
    old.wall_params = order.iter().map(|&k| old.wall_params[k]).collect();
    old.wall_hist = order.iter().map(|&k| old.wall_hist[k]).collect();
    assert!(
        !old.wall_pairs.is_sorted_by_key(wall_key),
        "the box's candidates differ in the two orders"
    );
    assert!(
        old.wall_hist.iter().filter(|h| h.fs != V3::zeros()).count() > 3,
        "wall springs to carry"
    );
    let mut b = crate::compile::build::simulation::<Linear>(&s, Path::new(".")).unwrap();
    b.load_state(&bincode::serialize(&old).unwrap()).unwrap();
    assert_eq!(a.wall_pairs, b.wall_pairs);
    for _ in 0..2500 {
        a.step();
        b.step();
    }
    assert!(a.world.walls.iter().any(|w| w.contacts > 0));
    assert_eq!(a.world.particles.pos, b.world.particles.pos);
    assert_eq!(a.world.particles.omega, b.world.particles.omega);
    assert_eq!(a.energies(), b.energies());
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

/// Member slots of the clumps of the clump tests: groups of consecutive slots (near in
/// space after the cell sort).
fn clump_groups() -> Vec<Vec<u32>> {
    vec![(0..6).collect(), (40..52).collect(), (100..103).collect()]
}

fn member_distances(p: &Particles, groups: &[Vec<u32>]) -> Vec<f64> {
    let mut d = Vec::new();
    for g in groups {
        for (k, &a) in g.iter().enumerate() {
            for &b in &g[k + 1..] {
                d.push((p.pos[a as usize] - p.pos[b as usize]).norm());
            }
        }
    }
    d
}

#[test]
fn clumps_in_a_shaken_box_stay_rigid_balance_their_forces_and_resume_bit_for_bit() {
    let s = boxed(300);
    let mut a = crate::compile::build::simulation::<Linear>(&s, Path::new(".")).unwrap();
    for _ in 0..1000 {
        a.step();
    }
    let groups = clump_groups();
    a.world.clumps = crate::solver::rigid::Clumps::build(&mut a.world.particles, &groups).unwrap();
    a.invalidate_neighbours();
    let d0 = member_distances(&a.world.particles, &groups);
    let x0 = a.world.clumps.pos.clone();
    for _ in 0..1500 {
        a.step();
    }
    let saved = a.save_state();
    let mut b = crate::compile::build::simulation::<Linear>(&s, Path::new(".")).unwrap();
    b.load_state(&saved).unwrap();
    let mut checked = 0;
    for step in 0..3000 {
        a.compute_forces();
        if step % 200 == 0 {
            // Net force on the whole system: weight less the walls' reaction (contacts
            // inside a clump are suppressed, the others cancel in pairs).
            let p = &a.world.particles;
            let sum: V3 = p.force.iter().sum();
            let weight: V3 = p.mass.iter().map(|m| a.world.gravity * *m).sum();
            let walls: V3 = a.world.walls.iter().map(|w| w.force).sum();
            let scale: f64 = p.force.iter().map(|f| f.norm()).sum::<f64>() + weight.norm();
            assert!((sum - (weight - walls)).norm() < 1e-12 * scale, "step {step}");
            checked += 1;
        }
        a.advance();
        b.step();
    }
    assert!(checked > 10);
    // The clumps moved (the top wall shakes the box) and stayed rigid.
    let moved = (0..3)
        .map(|k| (a.world.clumps.pos[k] - x0[k]).norm())
        .fold(0.0, f64::max);
    assert!(moved > 1e-5, "the clumps did not move ({moved:e} m)");
    let d1 = member_distances(&a.world.particles, &groups);
    for (x, y) in d0.iter().zip(&d1) {
        assert!((x - y).abs() < 1e-12 * x, "a member distance changed: {x:e} -> {y:e}");
    }
    assert_eq!(a.world.particles.pos, b.world.particles.pos);
    assert_eq!(a.world.clumps, b.world.clumps);
}

#[test]
fn a_clump_striking_a_free_sphere_keeps_momentum_and_energy() {
    use crate::harness::verify::sphere;
    let m = "grain";
    // A dumbbell (two touching spheres) moving along x, spinning, hits a sphere at rest
    // off its axis: no wall, no gravity, no damping, frictionless.
    let s = scene(
        vec![material(m, 1e6, 1e6, 0.0)],
        vec![
            sphere([0.0, 0.0, 0.0], 1e-3, [0.5, 0.0, 0.0], m),
            sphere([0.0, 1.99e-3, 0.0], 1e-3, [0.5, 0.0, 0.0], m),
            sphere([3.0e-3, 1.2e-3, 0.0], 1e-3, [0.0, 0.0, 0.0], m),
        ],
        vec![],
        2e-8,
        1.0,
    );
    let mut e = crate::compile::build::simulation::<Linear>(&s, Path::new(".")).unwrap();
    let w = &mut e.world;
    let slot = |id: u32| w.particles.id.iter().position(|&i| i == id).unwrap() as u32;
    let groups = vec![vec![slot(0), slot(1)]];
    w.clumps = crate::solver::rigid::Clumps::build(&mut w.particles, &groups).unwrap();
    e.invalidate_neighbours();
    let free = (0..3)
        .find(|&i| e.world.clumps.of(i).is_none())
        .expect("one free sphere");
    let momentum = |e: &Simulation<Linear>| {
        let w = &e.world;
        w.clumps.vel[0] * w.clumps.mass[0] + w.particles.vel[free] * w.particles.mass[free]
    };
    let energy = |e: &Simulation<Linear>| {
        let w = &e.world;
        w.clumps.kinetic() + 0.5 * w.particles.mass[free] * w.particles.vel[free].norm_squared()
    };
    let (p0, e0) = (momentum(&e), energy(&e));
    let mut touched = false;
    for _ in 0..400_000 {
        e.step();
        touched |= e.contact_count().0 > 0 && e.world.clumps.of(0).is_some();
    }
    let (p1, e1) = (momentum(&e), energy(&e));
    assert!(touched);
    assert!(e.world.particles.vel[free].norm() > 0.05, "the sphere was not struck");
    assert!((p1 - p0).norm() < 1e-9 * p0.norm(), "momentum {p0:?} -> {p1:?}");
    assert!(((e1 - e0) / e0).abs() < 1e-3, "energy {e0:e} -> {e1:e}");
    // The dumbbell's own contact (its two spheres touch) carried no force.
    assert_eq!(e.contact_count().0, 0, "contacts left after separation");
}

#[test]
fn removing_every_bonded_particle_leaves_no_stale_suppression() {
    // Cohesive bonds suspend the contact law of their pairs (marked per pair slot). When
    // the last bonds go with their particles (a dissociation), the marks must go too:
    // stale marks indexed the new, longer pair list (a panic once) or silenced contacts.
    let s = boxed(300);
    let mut e = crate::compile::build::simulation::<Linear>(&s, Path::new(".")).unwrap();
    for _ in 0..1500 {
        e.step();
    }
    e.compute_forces();
    // Bond every touching pair of the first 150 slots.
    let pairs: Vec<[u32; 2]> = e.pairs.iter().copied().filter(|p| p[1] < 150).collect();
    assert!(pairs.len() >= 10, "{} pairs", pairs.len());
    let spec = crate::solver::bond::BondSpec {
        law: crate::solver::bond::BondLaw::Cohesive,
        kn: 1e13,
        ks: 1e13,
        lambda: 1.0,
        sigma_c: 1e9,
        tau_c: 1e9,
    };
    for p in &pairs {
        e.world.bonds.push(p[0], p[1], spec);
    }
    e.advance();
    e.invalidate_neighbours();
    for _ in 0..200 {
        e.step();
    }
    assert_eq!(e.world.bonds.intact_count(), pairs.len());
    let keep: Vec<bool> = (0..e.world.particles.len()).map(|i| i >= 150).collect();
    e.remove_particles(&keep);
    assert!(e.world.bonds.is_empty());
    for _ in 0..1000 {
        e.step();
    }
    // Every listed pair is an ordinary contact again: none is silenced.
    assert!(e.suppress.iter().all(|&s| !s), "stale suppression marks");
    e.compute_forces();
    let p = &e.world.particles;
    let sum: V3 = p.force.iter().sum();
    let weight: V3 = p.mass.iter().map(|m| e.world.gravity * *m).sum();
    let walls: V3 = e.world.walls.iter().map(|w| w.force).sum();
    let scale: f64 = p.force.iter().map(|f| f.norm()).sum::<f64>() + weight.norm();
    assert!((sum - (weight - walls)).norm() < 1e-12 * scale);
    assert!(!e.pairs.is_empty());
}

/// Step `steps`, then bond every listed pair of the first `below` slots with unbreakable
/// parallel bonds of stiffness `k` per area (Pa/m).
fn settle_and_bond(e: &mut Simulation<Linear>, steps: usize, below: u32, k: f64) {
    for _ in 0..steps {
        e.step();
    }
    e.compute_forces();
    let pairs: Vec<[u32; 2]> = e.pairs.iter().copied().filter(|p| p[1] < below).collect();
    assert!(pairs.len() >= 10, "{} pairs", pairs.len());
    let spec = crate::solver::bond::BondSpec {
        law: crate::solver::bond::BondLaw::Parallel,
        kn: k,
        ks: k,
        lambda: 1.0,
        sigma_c: 1e30,
        tau_c: 1e30,
    };
    for p in &pairs {
        e.world.bonds.push(p[0], p[1], spec);
    }
}

#[test]
fn the_measured_step_follows_the_bonds_and_is_capped_for_a_sparse_state() {
    let mut s = boxed(300);
    s.simulation.critical_step = CriticalStep::Measured;
    let mut e = crate::compile::build::simulation::<Linear>(&s, Path::new(".")).unwrap();
    let cap = |e: &Simulation<Linear>| DENSE_CAP * e.estimate_critical_dt(e.damping_beta, e.damping_gamma, false);
    // Generated apart: at most the cap, the dense network's step.
    assert!(e.dt_crit <= cap(&e) * (1.0 + 1e-12));
    settle_and_bond(&mut e, 1500, 150, 1e15);
    e.advance();
    e.invalidate_neighbours();
    let dt = e.retime().unwrap();
    // The bonds (stiffer than any contact) set the step, below the cap, and the engine
    // takes dt_factor of it.
    let measured = e.measured_critical_dt();
    assert!(measured < 0.5 * cap(&e), "{measured} against the cap {}", cap(&e));
    assert_eq!(e.dt_crit, measured);
    assert_eq!(dt, s.simulation.dt_factor * measured);
    // Within a factor of the per-particle estimate with the bonds summed.
    let estimate = e.estimate_critical_dt(e.damping_beta, e.damping_gamma, true);
    assert!(
        (0.3..3.0).contains(&(measured / estimate)),
        "{measured} against {estimate}"
    );
    // The bonded box runs at that step without a guard tripping.
    for _ in 0..2000 {
        e.step();
    }
    e.compute_forces();
    assert!(crate::solver::guard::check(&e, &crate::solver::guard::GuardCfg::default()).is_ok());
}

#[test]
fn eighty_lanczos_steps_match_four_hundred_on_a_settled_bonded_box() {
    let mut e = crate::compile::build::simulation::<Linear>(&boxed(400), Path::new(".")).unwrap();
    settle_and_bond(&mut e, 2000, 200, 3e14);
    let (a, b) = (e.largest_frequency_squared(80), e.largest_frequency_squared(400));
    assert!(b >= a * (1.0 - 1e-9), "{a} {b}");
    assert!((a / b - 1.0).abs() < 1e-3, "80 steps {a}, 400 steps {b}");
}
