//! Analytical tests of the bonds and the properties every bond law must have (the
//! bond counterpart of `contact::conformance`: Newton's third law, objectivity under a
//! rigid rotation, energy conservation, nothing carried after a break).

use super::*;

const R: f64 = 1e-4;

fn spec(law: BondLaw) -> BondSpec {
    BondSpec {
        law,
        kn: 4e15,
        ks: 2e15,
        lambda: 1.0,
        sigma_c: 2e5,
        tau_c: 3e5,
    }
}

fn pair() -> Pair {
    Pair {
        xa: V3::zeros(),
        xb: V3::new(2.0 * R, 0.0, 0.0),
        ra: R,
        rb: R,
        va: V3::zeros(),
        vb: V3::zeros(),
        wa: V3::zeros(),
        wb: V3::zeros(),
    }
}

/// Drive B (and its spin) kinematically until the bond breaks; returns the state just
/// before the break, the step of the break and its mode.
fn drive(s: &BondSpec, mut p: Pair, dt: f64, max: usize) -> (BondState, BondOut, usize, Option<BreakMode>) {
    let mut st = BondState::default();
    let mut last = BondOut::default();
    for k in 0..max {
        let before = st;
        let out = advance(s, &mut st, &p, dt);
        if out.broke.is_some() {
            return (before, last, k, out.broke);
        }
        last = out;
        p.xb += p.vb * dt;
        p.xa += p.va * dt;
    }
    (st, last, max, None)
}

#[test]
fn pure_tension_breaks_at_sigma_c_times_area() {
    for law in [BondLaw::Parallel, BondLaw::Cohesive] {
        let s = spec(law);
        let (_, area, _, _) = section(&s, R, R);
        let mut p = pair();
        let (v, dt) = (1e-3, 1e-8);
        p.vb = V3::new(v, 0.0, 0.0);
        let (before, out, k, mode) = drive(&s, p, dt, 1_000_000);
        assert_eq!(mode, Some(BreakMode::Tension), "{law:?}");
        // Tension = kn A u, u = v dt k: the last intact step carried at most one
        // increment less than sigma_c A.
        let tension = -before.fn_;
        let inc = s.kn * area * v * dt;
        assert!(
            (tension - s.sigma_c * area).abs() <= inc * 1.000001,
            "{law:?}: {tension} vs {}",
            s.sigma_c * area
        );
        assert!((tension - s.kn * area * v * dt * k as f64).abs() < 1e-9 * tension);
        // The force on A points to B (tension pulls A towards B).
        assert!(out.f.x > 0.0 && out.f.y == 0.0);
        assert_eq!(out.ta, V3::zeros());
    }
}

#[test]
fn pure_shear_breaks_at_tau_c_times_area() {
    for law in [BondLaw::Parallel, BondLaw::Cohesive] {
        let s = spec(law);
        let (_, area, _, _) = section(&s, R, R);
        let mut p = pair();
        let (v, dt) = (1e-3, 1e-8);
        // B slides along y with a spin that keeps it from rolling relative to A? A pure
        // shear displacement of B: translation only; the bond also sees the arm terms
        // (none: no spin). The moment of the shear force is balanced by the torques.
        p.vb = V3::new(0.0, v, 0.0);
        // Keep the line of centres fixed by moving A too in the opposite direction
        // would change nothing; the normal turns by u / (2R), small.
        let (before, out, _, mode) = drive(&s, p, dt, 1_000_000);
        assert_eq!(mode, Some(BreakMode::Shear), "{law:?}");
        let shear = before.fs.norm();
        let tol = s.ks * area * v * dt * 1.01 + 1e-6 * shear;
        assert!(
            (shear - s.tau_c * area).abs() <= tol,
            "{law:?}: {shear} vs {}",
            s.tau_c * area
        );
        // The force on A follows B (spring pulls A along +y).
        assert!(out.f.y > 0.0);
    }
}

#[test]
fn bending_stiffness_and_moment_term_of_the_tensile_criterion() {
    let s = spec(BondLaw::Parallel);
    let (r, _, inertia, _) = section(&s, R, R);
    let mut p = pair();
    let (w, dt) = (0.01, 1e-8);
    // Opposite spins about z (in the bond plane) bend the bond; no translation at the
    // bond point (the arms cancel: A's point moves +w r y... so compensate with
    // velocities that keep the bond point of each particle still).
    p.wa = V3::new(0.0, 0.0, 0.5 * w);
    p.wb = V3::new(0.0, 0.0, -0.5 * w);
    p.va = -p.wa.cross(&V3::new(R, 0.0, 0.0));
    p.vb = -p.wb.cross(&V3::new(-R, 0.0, 0.0));
    let mut st = BondState::default();
    let steps = 1000;
    for _ in 0..steps {
        let out = advance(&s, &mut st, &p, dt);
        assert!(out.broke.is_none());
    }
    let theta = w * dt * steps as f64;
    // Bending moment on A: -kn I theta about z; no force.
    assert!(
        (st.ms.z + s.kn * inertia * theta).abs() < 1e-9 * s.kn * inertia * theta,
        "{:?}",
        st.ms
    );
    assert!(st.fn_.abs() < 1e-12 && st.fs.norm() < 1e-12 * s.kn * inertia, "{st:?}");
    // Break when |Ms| R / I reaches sigma_c: theta_c = sigma_c / (kn R).
    let (_, _, k, mode) = drive(&s, p, dt, 10_000_000);
    assert_eq!(mode, Some(BreakMode::Tension));
    let theta_c = s.sigma_c / (s.kn * r);
    let at = w * dt * k as f64;
    assert!((at - theta_c).abs() <= w * dt * 1.01, "{at} vs {theta_c}");
}

#[test]
fn twisting_stiffness_and_moment_term_of_the_shear_criterion() {
    let s = spec(BondLaw::Parallel);
    let (r, _, _, polar) = section(&s, R, R);
    let mut p = pair();
    let (w, dt) = (0.01, 1e-8);
    p.wa = V3::new(w, 0.0, 0.0);
    let mut st = BondState::default();
    for _ in 0..1000 {
        advance(&s, &mut st, &p, dt);
    }
    let theta = w * dt * 1000.0;
    assert!(
        (st.mt + s.ks * polar * theta).abs() < 1e-9 * s.ks * polar * theta,
        "{}",
        st.mt
    );
    let (_, _, k, mode) = drive(&s, p, dt, 10_000_000);
    assert_eq!(mode, Some(BreakMode::Shear));
    let theta_c = s.tau_c / (s.ks * r);
    assert!((w * dt * k as f64 - theta_c).abs() <= w * dt * 1.01);
    // The cohesive bond carries no moment.
    let c = spec(BondLaw::Cohesive);
    let mut st = BondState::default();
    let out = advance(&c, &mut st, &p, dt);
    assert_eq!((st.mt, st.ms), (0.0, V3::zeros()));
    assert_eq!(out.ta, V3::zeros());
}

/// Random-ish loaded state and motion.
fn messy() -> (Pair, BondState) {
    let p = Pair {
        xa: V3::new(1e-5, -2e-5, 3e-5),
        xb: V3::new(2.1e-4, 3e-5, -1e-5),
        ra: R,
        rb: 0.8 * R,
        va: V3::new(1e-3, -2e-3, 5e-4),
        vb: V3::new(-3e-4, 1e-3, 2e-3),
        wa: V3::new(3.0, -1.0, 2.0),
        wb: V3::new(-2.0, 4.0, 1.0),
    };
    (p, BondState::default())
}

#[test]
fn newtons_third_law_for_forces_and_moments() {
    for law in [BondLaw::Parallel, BondLaw::Cohesive] {
        let s = BondSpec {
            sigma_c: f64::INFINITY,
            tau_c: f64::INFINITY,
            ..spec(law)
        };
        let (mut p, mut st) = messy();
        for _ in 0..200 {
            let out = advance(&s, &mut st, &p, 1e-7);
            // Forces cancel; the total moment about the origin cancels.
            let total = p.xa.cross(&out.f) + p.xb.cross(&(-out.f)) + out.ta + out.tb;
            let scale = out.f.norm() * 1e-4 + out.ta.norm() + 1e-30;
            assert!(total.norm() < 1e-9 * scale, "{law:?}: {total:?}");
            p.xa += p.va * 1e-7;
            p.xb += p.vb * 1e-7;
        }
    }
}

#[test]
fn a_rigid_rotation_loads_nothing_and_carries_the_load_along() {
    for law in [BondLaw::Parallel, BondLaw::Cohesive] {
        let s = BondSpec {
            sigma_c: f64::INFINITY,
            tau_c: f64::INFINITY,
            ..spec(law)
        };
        // Load the bond in tension and shear first.
        let (p0, mut st) = messy();
        for _ in 0..50 {
            advance(&s, &mut st, &p0, 1e-7);
        }
        let fn0 = st.fn_;
        let fs0 = st.fs.norm();
        let ms0 = st.ms.norm();
        // Rigid rotation of the pair about z through the midpoint at omega.
        let omega = V3::new(0.3, -0.2, 1.0) * 200.0;
        let mid = 0.5 * (p0.xa + p0.xb);
        let mut p = p0;
        let dt = 1e-6;
        let mut n = V3::zeros();
        for _ in 0..2000 {
            n = (p.xb - p.xa).normalize();
            p.wa = omega;
            p.wb = omega;
            p.va = omega.cross(&(p.xa - mid));
            p.vb = omega.cross(&(p.xb - mid));
            advance(&s, &mut st, &p, dt);
            // Exact rigid motion: rotate the positions about the midpoint.
            let angle = omega.norm() * dt;
            let rot = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(omega), angle);
            p.xa = mid + rot * (p.xa - mid);
            p.xb = mid + rot * (p.xb - mid);
        }
        // Magnitudes kept (the rotation turns them with the plane); the normal force
        // changes only by the second-order drift of the update, < 1e-3 relative.
        assert!((st.fn_ - fn0).abs() < 1e-3 * fn0.abs(), "{law:?}: {} vs {fn0}", st.fn_);
        assert!((st.fs.norm() - fs0).abs() < 1e-3 * fs0, "{law:?}");
        assert!((st.ms.norm() - ms0).abs() <= 1e-3 * ms0, "{law:?}");
        assert!(st.fs.dot(&n).abs() < 1e-9 * fs0, "shear force stays in the plane");
    }
}

#[test]
fn a_bonded_pair_oscillates_without_losing_energy() {
    // Two free particles joined by a parallel bond, B given a normal and a tangential
    // velocity and a spin; leapfrog without damping. Energy (kinetic + bond) is
    // conserved to the integrator's bounded oscillation.
    let s = BondSpec {
        sigma_c: f64::INFINITY,
        tau_c: f64::INFINITY,
        ..spec(BondLaw::Parallel)
    };
    let m = 2650.0 * 4.0 / 3.0 * PI * R.powi(3);
    let inertia = 0.4 * m * R * R;
    let mut p = pair();
    p.vb = V3::new(1e-3, 5e-4, -2e-4);
    p.wb = V3::new(1.0, -2.0, 3.0);
    let (_, area, _, _) = section(&s, R, R);
    let dt = 0.05 * (m / (s.kn * area)).sqrt();
    let mut st = BondState::default();
    let energy = |p: &Pair, st: &BondState| {
        0.5 * m * (p.va.norm_squared() + p.vb.norm_squared())
            + 0.5 * inertia * (p.wa.norm_squared() + p.wb.norm_squared())
            + elastic_energy(&s, st, R, R)
    };
    let e0 = energy(&p, &st);
    let mut worst: f64 = 0.0;
    for _ in 0..20_000 {
        let out = advance(&s, &mut st, &p, dt);
        p.va += out.f / m * dt;
        p.vb -= out.f / m * dt;
        p.wa += out.ta / inertia * dt;
        p.wb += out.tb / inertia * dt;
        p.xa += p.va * dt;
        p.xb += p.vb * dt;
        worst = worst.max((energy(&p, &st) - e0).abs() / e0);
    }
    // Leapfrog with velocities half a step off the forces: a bounded error of order
    // (omega dt)^2 = 0.05^2 x (stiffness ratios) ~ 1%; no drift.
    assert!(worst < 0.03, "energy error {worst}");
}

#[test]
fn nothing_is_carried_after_a_break() {
    let s = spec(BondLaw::Parallel);
    let mut p = pair();
    p.vb = V3::new(1e-2, 0.0, 0.0);
    let mut st = BondState::default();
    let mut broke = false;
    for _ in 0..100_000 {
        let out = advance(&s, &mut st, &p, 1e-8);
        p.xb += p.vb * 1e-8;
        if out.broke.is_some() {
            assert_eq!(out.f, V3::zeros());
            assert_eq!(st, BondState::default());
            broke = true;
            break;
        }
    }
    assert!(broke);
}

#[test]
fn per_area_stiffness_gives_the_total() {
    let kn = per_area(1.54e8, 1.0, 1.1e-4, 4e-4);
    let s = BondSpec {
        kn,
        ..spec(BondLaw::Parallel)
    };
    let (_, area, _, _) = section(&s, 1.1e-4, 4e-4);
    assert!((kn * area - 1.54e8).abs() < 1e-6);
    let (tran, _) = stiffness(&s, 1.1e-4, 4e-4, 4e-4);
    assert!((tran - 1.54e8).abs() < 1e-6, "{tran}");
}
