//! Elementary verification in the spirit of Chung & Ooi (2011): each check runs the
//! engine on a tiny scene and compares with an answer computed here from formulas.
//!
//! Tolerances, with their reasons:
//! - 0.5% where the answer is analytical and the discretisation error is far below it
//!   (time step 1/2000 of the contact duration or finer; overlap below 0.1% of the
//!   radius so the lever arm `r - overlap/2` stays within 0.05% of r);
//! - energy drift of the undamped gas: 1e-4 of the initial energy (the bound),
//!   at 0.1 of the critical step.

pub mod bond;
pub mod cross;

use crate::compile::build::build_engine;
use crate::compile::scene::*;
use crate::solver::contact::ShearRotation;
use crate::solver::engine::Engine;
use crate::solver::registry::LawName;
use crate::V3;
use std::f64::consts::PI;
use std::path::Path;

/// One line of the verification table.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Row {
    /// Test name.
    pub test: String,
    /// Quantity compared.
    pub quantity: String,
    /// Analytical value.
    pub analytical: f64,
    /// Simulated value.
    pub simulated: f64,
    /// Allowed relative error (or absolute, for drift).
    pub tolerance: f64,
    /// Whether the error is relative to `analytical`.
    pub relative: bool,
}

impl Row {
    /// |simulated - analytical| / |analytical| (relative) or |simulated - analytical|.
    pub fn error(&self) -> f64 {
        let d = (self.simulated - self.analytical).abs();
        if self.relative {
            d / self.analytical.abs()
        } else {
            d
        }
    }
    /// Within tolerance (and finite).
    pub fn pass(&self) -> bool {
        self.error().is_finite() && self.error() <= self.tolerance
    }
}

fn row(test: &str, quantity: &str, analytical: f64, simulated: f64, tolerance: f64) -> Row {
    Row {
        test: test.into(),
        quantity: quantity.into(),
        analytical,
        simulated,
        tolerance,
        relative: true,
    }
}

/// The table as aligned text.
pub fn table(rows: &[Row]) -> String {
    let mut s = format!(
        "{:<40} {:<32} {:>14} {:>14} {:>10} {:>9} {:>5}\n",
        "test", "quantity", "analytical", "simulated", "error", "tol", "pass"
    );
    for r in rows {
        s += &format!(
            "{:<40} {:<32} {:>14.6e} {:>14.6e} {:>10.2e} {:>9.1e} {:>5}\n",
            r.test,
            r.quantity,
            r.analytical,
            r.simulated,
            r.error(),
            r.tolerance,
            if r.pass() { "yes" } else { "NO" }
        );
    }
    s
}

/// Every elementary check.
pub fn run_all() -> Vec<Row> {
    let mut rows = Vec::new();
    rows.extend(normal_impact_spheres(LawName::Linear));
    rows.extend(normal_impact_plane());
    rows.extend(viscous_restitution(0.5));
    rows.extend(viscous_restitution(0.9));
    rows.extend(oblique_impact());
    rows.extend(sliding_under_load());
    rows.extend(normal_impact_spheres(LawName::HertzMindlin));
    rows.push(gas_energy_drift(1000, 100_000));
    rows.extend(bond::cohesive_bond());
    rows
}

// ---------------------------------------------------------------- scene helpers

/// Grain-like material: density 2650 kg/m^3, kn = ks = 1e7 N/m, Young 7e10 Pa.
pub fn material(name: &str, kn: f64, ks: f64, friction: f64) -> MaterialCfg {
    MaterialCfg {
        name: name.into(),
        density: 2650.0,
        kn: Some(kn),
        ks: Some(ks),
        friction,
        young: Some(7e10),
        poisson: Some(0.25),
    }
}

/// A sphere of material `mat`.
pub fn sphere(pos: [f64; 3], radius: f64, vel: [f64; 3], mat: &str) -> ParticleCfg {
    ParticleCfg {
        position: pos,
        radius,
        material: mat.into(),
        velocity: vel,
        angular_velocity: [0.0; 3],
        fixed: false,
    }
}

/// A plane wall.
pub fn plane(point: [f64; 3], normal: [f64; 3], vel: [f64; 3], mat: &str) -> WallCfg {
    WallCfg::Plane(PlaneCfg {
        name: None,
        point,
        normal,
        velocity: vel,
        material: mat.into(),
    })
}

/// `count` sand grains of material `grain` (d 0.62-0.82 mm, Gaussian) placed at random
/// in the cube [0, side]^3 (m) with speeds up to `speed` (m/s).
pub fn grains_in_box(count: usize, seed: u64, side: f64, speed: f64) -> GenerateCfg {
    GenerateCfg {
        count,
        material: "grain".into(),
        seed,
        diameter_min: 0.62e-3,
        diameter_max: 0.82e-3,
        distribution: SizeDistribution::Gaussian,
        diameter_std: None,
        speed,
        max_attempts: 100_000,
        region: RegionCfg::Box {
            lo: [0.0; 3],
            hi: [side; 3],
        },
    }
}

/// A scene with the given parts and explicit dt (s) and duration (s).
pub fn scene(
    materials: Vec<MaterialCfg>,
    particles: Vec<ParticleCfg>,
    walls: Vec<WallCfg>,
    dt: f64,
    duration: f64,
) -> Scene {
    Scene {
        name: Some("verify".into()),
        description: None,
        simulation: SimulationCfg {
            duration,
            dt: Some(dt),
            dt_factor: 0.5,
            critical_step: Default::default(),
            output_interval: 1000,
            gravity: [0.0; 3],
            skin: None,
        },
        contact: ContactCfg::default(),
        damping: DampingCfg::default(),
        materials,
        particles,
        packing: None,
        generate: None,
        walls,
        triaxial: None,
        hydrate: None,
        dissociation: None,
        guards: Default::default(),
    }
}

fn build(s: &Scene) -> Box<dyn Engine> {
    // Scenes built here are valid by construction; a failure is a bug worth a panic.
    validate(s).expect("verification scene is valid");
    build_engine(s, Path::new(".")).expect("verification scene builds")
}

/// Observed contact of one test: duration (s, interpolated at zero gap) and the
/// velocities (m/s) and angular velocity (rad/s) of particle 0 after separation.
struct Impact {
    duration: f64,
    vel: Vec<V3>,
    omega: Vec<V3>,
}

/// Step until the single contact opens again, interpolating the gap's zero crossings.
fn observe_impact(e: &mut dyn Engine, gap: impl Fn(&dyn Engine) -> f64, max_steps: u64) -> Impact {
    let dt = e.world().dt;
    let mut g_prev = gap(e);
    let (mut t_in, mut t_out) = (None, None);
    for _ in 0..max_steps {
        e.step();
        let g = gap(e);
        let t = e.world().time;
        if t_in.is_none() && g_prev > 0.0 && g <= 0.0 {
            t_in = Some(t - dt * g / (g - g_prev));
        } else if t_in.is_some() && g_prev <= 0.0 && g > 0.0 {
            t_out = Some(t - dt * g / (g - g_prev));
            // One more step so the half-step velocities hold no contact force.
            e.step();
            break;
        }
        g_prev = g;
    }
    let duration = match (t_in, t_out) {
        (Some(a), Some(b)) => b - a,
        _ => f64::NAN,
    };
    Impact {
        duration,
        vel: e.world().particles.vel.clone(),
        omega: e.world().particles.omega.clone(),
    }
}

fn mass(r: f64) -> f64 {
    2650.0 * 4.0 / 3.0 * PI * r.powi(3)
}

/// The gamma function for x > 0 (through [`crate::harness::compare::power::ln_gamma`]).
pub fn gamma(x: f64) -> f64 {
    crate::harness::compare::power::ln_gamma(x).exp()
}

// ---------------------------------------------------------------- the checks

/// The scene of check (a), its name and the expected contact duration (s); the spheres
/// approach at +-0.01 m/s. Linear: duration pi sqrt(m*/k), k = kn/2 (series rule),
/// restitution 1. Hertz: duration 2 I d_max / v with
/// d_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5), I = sqrt(pi) G(7/5) / G(9/10).
pub fn normal_impact_spheres_case(law: LawName) -> (Scene, &'static str, f64) {
    let r = 0.36e-3;
    let v = 0.01;
    let m_star = mass(r) / 2.0;
    let (name, t_expected) = match law {
        LawName::Linear => ("normal impact, two spheres", PI * (m_star / 5e6).sqrt()),
        LawName::LinearRolling => ("normal impact, linear with rolling", PI * (m_star / 5e6).sqrt()),
        LawName::HertzMindlin | LawName::HertzRolling => {
            let (e, nu) = (7e10, 0.25);
            let e_star = e / (2.0 * (1.0 - nu * nu));
            let r_star = r / 2.0;
            let vrel = 2.0 * v;
            let d_max = (15.0 * m_star * vrel * vrel / (16.0 * e_star * r_star.sqrt())).powf(0.4);
            let integral = PI.sqrt() * gamma(1.4) / gamma(0.9);
            ("normal impact, Hertz", 2.0 * integral * d_max / vrel)
        }
    };
    let mut s = scene(
        vec![material("grain", 1e7, 1e7, 0.5)],
        vec![
            sphere([0.0, 0.0, 0.0], r, [v, 0.0, 0.0], "grain"),
            sphere([2.0 * r + 0.2 * v * t_expected, 0.0, 0.0], r, [-v, 0.0, 0.0], "grain"),
        ],
        vec![],
        t_expected / 4000.0,
        1.0,
    );
    s.contact.law = law;
    (s, name, t_expected)
}

/// (a) Two equal spheres, head on (see [`normal_impact_spheres_case`]).
pub fn normal_impact_spheres(law: LawName) -> Vec<Row> {
    let (s, name, t_expected) = normal_impact_spheres_case(law);
    let v = 0.01;
    let mut e = build(&s);
    let gap = |e: &dyn Engine| {
        let p = &e.world().particles;
        (p.pos[1] - p.pos[0]).norm() - p.radius[0] - p.radius[1]
    };
    let imp = observe_impact(e.as_mut(), gap, 100_000);
    // Separation speed along the line of centres (independent of storage order).
    let p = &e.world().particles;
    let line = (p.pos[1] - p.pos[0]).normalize();
    let restitution = (imp.vel[1] - imp.vel[0]).dot(&line) / (2.0 * v);
    vec![
        row(name, "contact duration (s)", t_expected, imp.duration, 5e-3),
        row(name, "restitution", 1.0, restitution, 5e-3),
    ]
}

/// The scene of check (b) and the expected contact duration (s): a sphere dropped on a
/// plane at 0.01 m/s; duration pi sqrt(m/k), k = kn_p kn_w/(kn_p + kn_w).
pub fn normal_impact_plane_case() -> (Scene, f64) {
    let r = 0.36e-3;
    let v = 0.01;
    let k = 1e7 * 2e7 / 3e7;
    let t_expected = PI * (mass(r) / k).sqrt();
    let s = scene(
        vec![material("grain", 1e7, 1e7, 0.5), material("wall", 2e7, 2e7, 0.0)],
        vec![sphere([0.0, 0.0, r + 0.1 * v * t_expected], r, [0.0, 0.0, -v], "grain")],
        vec![plane([0.0; 3], [0.0, 0.0, 1.0], [0.0; 3], "wall")],
        t_expected / 4000.0,
        1.0,
    );
    (s, t_expected)
}

/// (b) A sphere dropped on a plane (see [`normal_impact_plane_case`]).
pub fn normal_impact_plane() -> Vec<Row> {
    let v = 0.01;
    let (s, t_expected) = normal_impact_plane_case();
    let mut e = build(&s);
    let gap = |e: &dyn Engine| e.world().particles.pos[0].z - e.world().particles.radius[0];
    let imp = observe_impact(e.as_mut(), gap, 100_000);
    vec![
        row(
            "normal impact on a plane",
            "contact duration (s)",
            t_expected,
            imp.duration,
            5e-3,
        ),
        row("normal impact on a plane", "restitution", 1.0, imp.vel[0].z / v, 5e-3),
    ]
}

/// (c) Linear spring-dashpot with the damping ratio from the requested restitution
/// `e`: the rebound restitution is `e` and the duration pi / (w sqrt(1 - beta^2)) when
/// the dashpot may pull (`no_tension = false`), which the formula assumes.
pub fn viscous_restitution(e_req: f64) -> Vec<Row> {
    let r = 0.36e-3;
    let v = 0.01;
    let k = 5e6;
    let m = mass(r);
    let beta = crate::solver::contact::damping_ratio_from_restitution(e_req);
    let t_expected = PI / ((k / m).sqrt() * (1.0 - beta * beta).sqrt());
    let mut s = scene(
        vec![material("grain", 1e7, 1e7, 0.5)],
        vec![sphere([0.0, 0.0, r + 0.1 * v * t_expected], r, [0.0, 0.0, -v], "grain")],
        vec![plane([0.0; 3], [0.0, 0.0, 1.0], [0.0; 3], "grain")],
        t_expected / 4000.0,
        1.0,
    );
    s.damping.restitution = Some(e_req);
    s.damping.no_tension = false;
    let mut e = build(&s);
    let gap = |e: &dyn Engine| e.world().particles.pos[0].z - e.world().particles.radius[0];
    let imp = observe_impact(e.as_mut(), gap, 100_000);
    let name = format!("viscous restitution e = {e_req}");
    vec![
        row(&name, "restitution", e_req, imp.vel[0].z / v, 5e-3),
        row(&name, "contact duration (s)", t_expected, imp.duration, 5e-3),
    ]
}

/// (d) Oblique impact on a plane with ks/kn = 2/7, where the tangential and normal
/// contact vibrations have the same period, so the analytical answer is exact:
/// sticking (tan a <= 3.5 mu): the contact-point tangential velocity reverses, giving
/// vt' = 3/7 vt and w' r = 10/7 vt; gross sliding (tan a >= 7 mu): vt' = vt - 2 mu vn
/// and w' r = 5 mu vn (e = 1).
pub fn oblique_impact() -> Vec<Row> {
    let r = 0.36e-3;
    let vn = 0.001;
    let mu = 0.5;
    let mut rows = Vec::new();
    for (regime, tan_a) in [("sticking", 1.0), ("sliding", 5.0)] {
        let s = oblique_impact_case(tan_a);
        let vt = vn * tan_a;
        let mut e = build(&s);
        let gap = |e: &dyn Engine| e.world().particles.pos[0].z - e.world().particles.radius[0];
        let imp = observe_impact(e.as_mut(), gap, 100_000);
        let (vt_exp, wr_exp) = if regime == "sticking" {
            (3.0 / 7.0 * vt, 10.0 / 7.0 * vt)
        } else {
            (vt - 2.0 * mu * vn, 5.0 * mu * vn)
        };
        let name = format!("oblique impact, {regime} (tan a = {tan_a})");
        let vz = imp.vel[0].z;
        rows.push(row(&name, "tan of rebound angle", vt_exp / vn, imp.vel[0].x / vz, 5e-3));
        rows.push(row(
            &name,
            "rebound spin |w| r (m/s)",
            wr_exp,
            imp.omega[0].norm() * r,
            5e-3,
        ));
    }
    rows
}

/// The scene of check (d) for tan a = vt / vn (vn = 0.001 m/s, r = 0.36 mm, mu 0.5,
/// ks/kn = 2/7).
pub fn oblique_impact_case(tan_a: f64) -> Scene {
    let r = 0.36e-3;
    let vn = 0.001;
    let mu = 0.5;
    let kn = 1e7;
    let t = PI * (mass(r) / (kn / 2.0)).sqrt();
    let vt = vn * tan_a;
    scene(
        vec![
            material("grain", kn, kn * 2.0 / 7.0, mu),
            material("wall", kn, kn * 2.0 / 7.0, mu),
        ],
        vec![sphere([0.0, 0.0, r + 0.1 * vn * t], r, [vt, 0.0, -vn], "grain")],
        vec![plane([0.0; 3], [0.0, 0.0, 1.0], [0.0; 3], "wall")],
        t / 4000.0,
        1.0,
    )
}

/// The scene of check (e): a fixed sphere pressed into a plane by a constant overlap
/// (normal load kn d0) with a relative sliding speed v, either the plane moving at +v
/// (`sphere_moves` false, the Rust check) or the sphere at -v over a plane at rest (the
/// reference decks, whose planes cannot move). Returns the scene, the step of t_sat/2
/// and the expected normal force, Ft at t_sat/2 and saturated Ft (N).
pub fn sliding_under_load_case(sphere_moves: bool) -> (Scene, u64, [f64; 3]) {
    let r = 0.36e-3;
    let (kn, ks, mu) = (1e7, 1e7, 0.5);
    let k = kn / 2.0;
    let d0 = 1e-6;
    let v = 1e-3;
    let fmax = mu * k * d0;
    let t_sat = fmax / (ks / 2.0 * v);
    let dt = t_sat / 4000.0;
    let (v_sphere, v_plane) = if sphere_moves { (-v, 0.0) } else { (0.0, v) };
    let mut p = sphere([0.0, 0.0, r - d0], r, [v_sphere, 0.0, 0.0], "grain");
    p.fixed = true;
    let s = scene(
        vec![material("grain", kn, ks, mu)],
        vec![p],
        vec![plane([0.0; 3], [0.0, 0.0, 1.0], [v_plane, 0.0, 0.0], "grain")],
        dt,
        1.0,
    );
    let half = (0.5 * t_sat / dt).round() as u64;
    (s, half, [k * d0, ks / 2.0 * v * half as f64 * dt, fmax])
}

/// (e) Sliding under load (see [`sliding_under_load_case`]): the tangential force grows
/// as ks v t, then saturates at mu kn d0.
pub fn sliding_under_load() -> Vec<Row> {
    let (s, half, [normal_exp, half_exp, fmax]) = sliding_under_load_case(false);
    let mut e = build(&s);
    let mut f_half = 0.0;
    let mut normal = 0.0;
    for step in 0..6 * half {
        e.compute_forces();
        if step == half {
            // The particle drags the wall back: the force on the wall is along -x.
            f_half = -e.world().walls[0].force.x;
            normal = -e.world().walls[0].force.z;
        }
        e.advance();
    }
    e.compute_forces();
    let f_end = -e.world().walls[0].force.x;
    vec![
        row("sliding under load", "normal force (N)", normal_exp, normal, 5e-3),
        row("sliding under load", "Ft at t_sat/2 (N)", half_exp, f_half, 5e-3),
        row("sliding under load", "saturated Ft = mu Fn (N)", fmax, f_end, 5e-3),
    ]
}

/// (f) An undamped, frictionless gas of spheres in a box: the total energy drifts by
/// less than 1e-4 of its initial value over `steps` steps at 0.1 of the critical step.
pub fn gas_energy_drift(count: usize, steps: u64) -> Row {
    let side = 1.0e-3 * (count as f64).cbrt();
    let mut s = scene(
        vec![material("grain", 1e7, 1e7, 0.0)],
        vec![],
        vec![
            plane([0.0; 3], [1.0, 0.0, 0.0], [0.0; 3], "grain"),
            plane([side, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0; 3], "grain"),
            plane([0.0; 3], [0.0, 1.0, 0.0], [0.0; 3], "grain"),
            plane([0.0, side, 0.0], [0.0, -1.0, 0.0], [0.0; 3], "grain"),
            plane([0.0; 3], [0.0, 0.0, 1.0], [0.0; 3], "grain"),
            plane([0.0, 0.0, side], [0.0, 0.0, -1.0], [0.0; 3], "grain"),
        ],
        1.0,
        1.0,
    );
    s.simulation.dt = None;
    s.simulation.dt_factor = 0.1;
    s.generate = Some(grains_in_box(count, 7, side, 2.0));
    s.particles.clear();
    s.contact.shear_rotation = ShearRotation::Rotate;
    let mut e = build(&s);
    e.compute_forces();
    let e0 = e.energies().balance();
    e.advance();
    let mut collisions = 0;
    for _ in 1..steps {
        e.compute_forces();
        collisions += e.contact_count().0;
        e.advance();
    }
    e.compute_forces();
    let e1 = e.energies().balance();
    // The check means something only if the spheres collided often.
    assert!(collisions > 20 * count, "gas too dilute: {collisions} contact-steps");
    Row {
        test: format!("undamped gas, {count} spheres"),
        quantity: format!("energy drift over {steps} steps"),
        analytical: 0.0,
        simulated: (e1 - e0) / e0,
        tolerance: 1e-4,
        relative: false,
    }
}
