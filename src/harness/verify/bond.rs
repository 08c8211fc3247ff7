//! (g) Two-body checks of the force-only cohesive bond (`hydrate.bond.law =
//! "cohesive"`): two touching spheres joined by an unloaded bond, one at rest, the other
//! moved at a constant velocity along the line of centres (tension) or across it
//! (shear), both kinematic. The bond force grows as `k v t` (k = kn A or ks A) until it
//! reaches the strength as a force (`sigma_c A`, `tau_c A`) and the bond breaks.
//! Observables, from the force on the moving sphere (N) and its displacement (m): the
//! stiffness `|F| / (v t)` at half the time to the break, and the largest `|F|` before
//! the break.

use super::{material, row, scene, sphere, Row};
use crate::compile::scene::Scene;
use crate::solver::bond::{BondLaw, BondSpec};
use std::f64::consts::PI;

/// Direction of the imposed motion.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pull {
    /// Along the line of centres: tension.
    Tension,
    /// Across it: shear.
    Shear,
}

/// The sphere radius, m.
const R: f64 = 0.36e-3;
/// The bond's whole stiffness, N/m (kn A = ks A, as the cross-code presets).
const K: f64 = 5e6;
/// Strengths as forces, N: tension, shear.
const F_BREAK: [f64; 2] = [0.5, 0.3];
/// Speed of the moving sphere, m/s.
const V: f64 = 1e-3;
/// Time step, s: 1e-4 of the time to the tension break.
const DT: f64 = 1e-8;
/// Overlap at the start, m (a bond at a contact).
const OVERLAP: f64 = 1e-8;

/// One case: its test name, scene (sphere 1 at rest, sphere 2 moving, both fixed), the
/// bond (spec for the Rust solver), the steps (1.5 times the time to the break), and the
/// expected [stiffness N/m, break force N].
pub struct BondCase {
    /// Test name.
    pub test: &'static str,
    /// The two spheres.
    pub scene: Scene,
    /// The bond between them.
    pub spec: BondSpec,
    /// The bond's whole stiffness and strengths as forces (normal, shear), N/m and N.
    pub totals: [f64; 4],
    /// Steps to run.
    pub steps: u64,
    /// Expected stiffness (N/m) and break force (N).
    pub expected: [f64; 2],
    /// Direction of the pull.
    pub pull: Pull,
}

/// The case of a pull.
pub fn bond_case(pull: Pull) -> BondCase {
    let area = PI * R * R;
    let vel = match pull {
        Pull::Tension => [V, 0.0, 0.0],
        Pull::Shear => [0.0, V, 0.0],
    };
    let mut a = sphere([0.0, 0.0, 0.0], R, [0.0; 3], "grain");
    let mut b = sphere([2.0 * R - OVERLAP, 0.0, 0.0], R, vel, "grain");
    a.fixed = true;
    b.fixed = true;
    let s = scene(vec![material("grain", 1e7, 1e7, 0.5)], vec![a, b], vec![], DT, 1.0);
    let f = match pull {
        Pull::Tension => F_BREAK[0],
        Pull::Shear => F_BREAK[1],
    };
    BondCase {
        test: match pull {
            Pull::Tension => "cohesive bond, tension",
            Pull::Shear => "cohesive bond, shear",
        },
        scene: s,
        spec: BondSpec {
            law: BondLaw::Cohesive,
            kn: K / area,
            ks: K / area,
            lambda: 1.0,
            sigma_c: F_BREAK[0] / area,
            tau_c: F_BREAK[1] / area,
        },
        totals: [K, K, F_BREAK[0], F_BREAK[1]],
        steps: (1.5 * f / (K * V) / DT).round() as u64,
        expected: [K, f],
        pull,
    }
}

/// The observables of a force history `(time s, |F| N)` on the moving sphere: the
/// stiffness `|F| / (V t)` at half the time to the break, and the largest |F|.
pub fn observe(history: &[(f64, f64)]) -> [f64; 2] {
    let (k_peak, peak) = history
        .iter()
        .enumerate()
        .fold((0, 0.0f64), |(k, m), (i, &(_, f))| if f > m { (i, f) } else { (k, m) });
    let (t, f) = history.get(k_peak / 2).copied().unwrap_or((f64::NAN, f64::NAN));
    [f / (V * t), peak]
}

/// (g) Both pulls in the Rust solver: stiffness and break force within 0.5% (the step's
/// force increment is 1e-4 of the strength).
pub fn cohesive_bond() -> Vec<Row> {
    let mut rows = Vec::new();
    for pull in [Pull::Tension, Pull::Shear] {
        let c = bond_case(pull);
        let mut e = super::build(&c.scene);
        e.world_mut().bonds.push(0, 1, c.spec);
        e.invalidate_neighbours();
        // Slot of the moving sphere (the arrays are in cell order).
        let moving = e.world().particles.id.iter().position(|&i| i == 1).unwrap_or(1);
        let mut history = Vec::with_capacity(c.steps as usize);
        for _ in 0..c.steps {
            e.compute_forces();
            let w = e.world();
            history.push((w.time, w.particles.force[moving].norm()));
            e.advance();
        }
        let [k, f] = observe(&history);
        let (kq, fq) = match pull {
            Pull::Tension => ("kn A (N/m)", "tension break force (N)"),
            Pull::Shear => ("ks A (N/m)", "shear break force (N)"),
        };
        rows.push(row(c.test, kq, c.expected[0], k, 5e-3));
        rows.push(row(c.test, fq, c.expected[1], f, 5e-3));
    }
    rows
}
