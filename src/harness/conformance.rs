//! The conformance suite every contact law must pass: one call,
//! [`check`], from the law's test.
//!
//! Checks (damping off unless said otherwise):
//! 1. Newton's third law: the mirrored contact (B, A) gives the exact opposite force.
//! 2. Objectivity: rotating the whole loading path rotates the forces; a sheared
//!    contact carried round by a rigid rotation of the pair keeps its force magnitude
//!    and turns with the pair.
//! 3. Coulomb bound: |F_t| <= mu F_n at every step of random loading paths.
//! 4. No force after separation, and the history is cleared (engine-level).
//! 5. Elastic energy: on a normal load-unload cycle and on a tangential cycle below the
//!    slip limit, the work done equals the law's stored elastic energy and returns to
//!    zero.
//! 6. Analytical impact: two equal spheres meeting head on separate after the
//!    law's analytical contact duration with restitution 1; with damping, restitution
//!    below 1.

use crate::compile::scene::{DampingCfg, MaterialCfg};
use crate::solver::contact::{Body, ContactGeom, ContactLaw, LawConfig};
use crate::solver::rng::Rng;
use crate::V3;

/// Result of the suite: one entry per check.
#[derive(Debug, Default)]
pub struct Report {
    /// (check name, error message when it failed)
    pub results: Vec<(&'static str, Option<String>)>,
}

impl Report {
    /// Panic with every failure listed, if any.
    pub fn assert_all(&self) {
        let failed: Vec<String> = self
            .results
            .iter()
            .filter_map(|(n, e)| e.as_ref().map(|e| format!("{n}: {e}")))
            .collect();
        assert!(failed.is_empty(), "conformance failures:\n{}", failed.join("\n"));
    }
    fn push(&mut self, name: &'static str, r: Result<(), String>) {
        self.results.push((name, r.err()));
    }
}

/// What the suite needs to know about a law beyond the trait.
pub struct Spec {
    /// A material with every property the law needs (density 2650 is typical).
    pub material: MaterialCfg,
    /// Analytical duration (s) of a head-on impact: `f(m_star, r_star, v_rel)`.
    pub impact_duration: fn(f64, f64, f64) -> f64,
}

fn law_with<L: ContactLaw>(damping: DampingCfg) -> L {
    L::new(&LawConfig {
        damping,
        ..LawConfig::default()
    })
}

const R: f64 = 0.36e-3;
const DT: f64 = 1e-8;

fn mass() -> f64 {
    2650.0 * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3)
}

/// A random loading path: `steps` geometries with overlap in (0, 1e-3 R).
fn random_path(rng: &mut Rng, steps: usize) -> Vec<ContactGeom> {
    let mut n = rng.unit_vector();
    let mut overlap = 1e-4 * R;
    let mut out = Vec::with_capacity(steps);
    // A slowly turning sliding direction, so that the spring reaches the slip limit
    // and leaves it again, plus noise.
    let mut drift = rng.unit_vector();
    for _ in 0..steps {
        let vn = rng.range(-1.0, 1.0) * 1e-3;
        overlap = (overlap + vn * DT).clamp(1e-7 * R, 1e-3 * R);
        // Tilt the normal a little.
        n = (n + rng.unit_vector() * 1e-3).normalize();
        drift = (drift + rng.unit_vector() * 0.02).normalize();
        let vt = {
            let v = drift * 0.05 + rng.unit_vector() * rng.range(0.0, 5e-3);
            v - n * n.dot(&v)
        };
        out.push(ContactGeom {
            normal: n,
            overlap,
            vrel: vt + n * vn,
            omega_a: rng.unit_vector() * rng.range(0.0, 10.0),
            omega_b: rng.unit_vector() * rng.range(0.0, 10.0),
        });
    }
    out
}

fn rel(a: V3, b: V3) -> f64 {
    (a - b).norm() / a.norm().max(b.norm()).max(1e-300)
}

/// Run the whole suite for law `L`.
pub fn check<L: ContactLaw>(spec: &Spec) -> Report {
    let mut report = Report::default();
    let mat = crate::compile::build::material_of(&spec.material);
    let law: L = law_with(DampingCfg::default());
    let props = law.props(&mat, false);
    report.push(
        "material accepted",
        props.map(|_| ()).map_err(|(f, v, a)| format!("{f} = {v}: {a}")),
    );
    let props = props.unwrap_or_default();
    let body = Body {
        material: &mat,
        props: &props,
        radius: R,
        mass: mass(),
    };
    let params = law.params(&body, &body);
    let mut rng = Rng::new(2024);

    // 1. Newton's third law.
    report.push("newton third law", {
        let path = random_path(&mut rng, 2000);
        let (mut ha, mut hb) = (L::History::default(), L::History::default());
        let mut worst: f64 = 0.0;
        for g in &path {
            let mirrored = ContactGeom {
                normal: -g.normal,
                overlap: g.overlap,
                vrel: -g.vrel,
                omega_a: g.omega_b,
                omega_b: g.omega_a,
            };
            let fa = law.force(&params, g, &mut ha, DT).force;
            let fb = law.force(&params, &mirrored, &mut hb, DT).force;
            worst = worst.max(rel(fa, -fb));
        }
        if worst < 1e-12 {
            Ok(())
        } else {
            Err(format!("F(B,A) differs from -F(A,B) by {worst:e} (relative)"))
        }
    });

    // 2a. Objectivity: the rotated path gives rotated forces.
    report.push("objectivity (rotated path)", {
        let path = random_path(&mut rng, 2000);
        let rot = nalgebra::Rotation3::from_scaled_axis(V3::new(0.3, -1.1, 0.7));
        let (mut h1, mut h2) = (L::History::default(), L::History::default());
        let mut worst: f64 = 0.0;
        for g in &path {
            let gr = ContactGeom {
                normal: rot * g.normal,
                overlap: g.overlap,
                vrel: rot * g.vrel,
                omega_a: rot * g.omega_a,
                omega_b: rot * g.omega_b,
            };
            let f1 = law.force(&params, g, &mut h1, DT).force;
            let f2 = law.force(&params, &gr, &mut h2, DT).force;
            worst = worst.max(rel(rot * f1, f2));
        }
        if worst < 1e-10 {
            Ok(())
        } else {
            Err(format!("rotated path: forces differ by {worst:e} (relative)"))
        }
    });

    // 2b. A sheared contact carried round one radian by a rigid rotation of the pair.
    report.push("objectivity (rigid rotation)", {
        let mut h = L::History::default();
        let n0 = V3::new(0.0, 0.0, 1.0);
        let overlap = 1e-4 * R;
        // Shear it first (below the slip limit).
        let mut f = V3::zeros();
        for _ in 0..100 {
            let g = ContactGeom {
                normal: n0,
                overlap,
                vrel: V3::new(1e-4, 0.0, 0.0),
                omega_a: V3::zeros(),
                omega_b: V3::zeros(),
            };
            f = law.force(&params, &g, &mut h, DT).force;
        }
        let ft0 = f - n0 * n0.dot(&f);
        // Then rotate rigidly about an axis oblique to the normal: 1 rad in 2000 steps.
        let axis = V3::new(1.0, 1.0, 1.0).normalize();
        let steps = 2000;
        let omega = axis * (1.0 / (steps as f64 * DT));
        for k in 1..=steps {
            let rot = nalgebra::Rotation3::from_scaled_axis(axis * (k as f64 / steps as f64));
            let g = ContactGeom {
                normal: rot * n0,
                overlap,
                vrel: V3::zeros(),
                omega_a: omega,
                omega_b: omega,
            };
            f = law.force(&params, &g, &mut h, DT).force;
        }
        let rot = nalgebra::Rotation3::from_scaled_axis(axis);
        let n1 = rot * n0;
        let ft1 = f - n1 * n1.dot(&f);
        let want = rot * ft0;
        let mag = (ft1.norm() - ft0.norm()).abs() / ft0.norm();
        let dir = ft1.normalize().dot(&want.normalize()).clamp(-1.0, 1.0).acos();
        if ft0.norm() == 0.0 {
            Err("no tangential force was built up".into())
        } else if mag < 1e-9 && dir < 1e-2 {
            Ok(())
        } else {
            Err(format!(
                "after a rigid rotation of 1 rad: |Ft| changed by {mag:e}, direction off by {dir:e} rad"
            ))
        }
    });

    // 3. Coulomb bound.
    report.push("coulomb bound", {
        let mu = mat.friction;
        let mut worst: f64 = 0.0;
        let (mut at_limit, mut total) = (0usize, 0usize);
        for _ in 0..5 {
            let path = random_path(&mut rng, 3000);
            let mut h = L::History::default();
            for g in &path {
                let f = law.force(&params, g, &mut h, DT).force;
                let fnrm = -f.dot(&g.normal);
                let ft = (f + g.normal * fnrm).norm();
                worst = worst.max(ft - mu * fnrm.max(0.0) * (1.0 + 1e-12));
                at_limit += usize::from(ft >= mu * fnrm * (1.0 - 1e-9));
                total += 1;
            }
        }
        if worst > 0.0 {
            Err(format!("|Ft| exceeded mu Fn by {worst:e} N"))
        } else if at_limit < total / 10 {
            Err(format!(
                "the paths reached the slip limit in only {at_limit} of {total} steps: the check proves nothing"
            ))
        } else {
            Ok(())
        }
    });

    // 5a. Normal load-unload: work equals stored energy and returns to zero.
    report.push("elastic energy (normal cycle)", {
        let mut h = L::History::default();
        let n = V3::new(0.0, 0.0, 1.0);
        let steps = 20_000;
        let dmax = 1e-3 * R;
        let (mut work, mut prev_f, mut prev_d) = (0.0, 0.0, 0.0);
        let mut worst: f64 = 0.0;
        for k in 1..=2 * steps {
            let d = if k <= steps {
                dmax * k as f64 / steps as f64
            } else {
                dmax * (2 * steps - k) as f64 / steps as f64
            };
            let vn = (d - prev_d) / DT;
            if d <= 0.0 {
                break;
            }
            let g = ContactGeom {
                normal: n,
                overlap: d,
                vrel: n * vn,
                omega_a: V3::zeros(),
                omega_b: V3::zeros(),
            };
            let f = -law.force(&params, &g, &mut h, DT).force.dot(&n);
            work += 0.5 * (f + prev_f) * (d - prev_d);
            prev_f = f;
            prev_d = d;
            let e = law.elastic_energy(&params, d, &h);
            worst = worst.max((work - e).abs() / law.elastic_energy(&params, dmax, &L::History::default()));
        }
        if worst < 1e-3 {
            Ok(())
        } else {
            Err(format!(
                "work and elastic energy differ by {worst:e} of the peak energy"
            ))
        }
    });

    // 5b. Tangential cycle below the slip limit.
    report.push("elastic energy (tangential cycle)", {
        let mut h = L::History::default();
        let n = V3::new(0.0, 0.0, 1.0);
        let overlap = 1e-3 * R;
        let steps = 200;
        let mut e_peak: f64 = 0.0;
        let mut slip = false;
        for k in 0..2 * steps {
            let v = if k < steps { 1e-5 } else { -1e-5 };
            let g = ContactGeom {
                normal: n,
                overlap,
                vrel: V3::new(v, 0.0, 0.0),
                omega_a: V3::zeros(),
                omega_b: V3::zeros(),
            };
            let c = law.force(&params, &g, &mut h, DT);
            slip |= c.dissipated > 0.0;
            e_peak = e_peak.max(
                law.elastic_energy(&params, overlap, &h) - law.elastic_energy(&params, overlap, &L::History::default()),
            );
        }
        let e_end =
            law.elastic_energy(&params, overlap, &h) - law.elastic_energy(&params, overlap, &L::History::default());
        if slip {
            Err("the cycle slipped; it should stay below the limit".into())
        } else if e_peak <= 0.0 {
            Err("no tangential energy was stored".into())
        } else if e_end.abs() > 1e-9 * e_peak {
            Err(format!(
                "tangential energy left after the cycle: {e_end:e} J (peak {e_peak:e} J)"
            ))
        } else {
            Ok(())
        }
    });

    // 4 and 6 use the engine: two spheres through a whole impact.
    for (name, damping, expect_elastic) in [
        ("impact (undamped)", DampingCfg::default(), true),
        (
            "impact (damped)",
            DampingCfg {
                normal_ratio: Some(0.3),
                ..DampingCfg::default()
            },
            false,
        ),
    ] {
        report.push(name, impact::<L>(spec, damping, expect_elastic));
    }
    report
}

fn impact<L: ContactLaw>(spec: &Spec, damping: DampingCfg, expect_elastic: bool) -> Result<(), String> {
    use crate::harness::verify::{scene, sphere};
    use crate::solver::engine::{Engine, Simulation};
    let v = 0.01;
    let m_star = mass() / 2.0;
    let t_exp = (spec.impact_duration)(m_star, R / 2.0, 2.0 * v);
    let mut mat = spec.material.clone();
    mat.density = 2650.0;
    let mut s = scene(
        vec![mat.clone()],
        vec![
            sphere([0.0, 0.0, 0.0], R, [v, 0.0, 0.0], &mat.name),
            sphere([2.0 * R + 0.2 * v * t_exp, 0.0, 0.0], R, [-v, 0.0, 0.0], &mat.name),
        ],
        vec![],
        t_exp / 4000.0,
        1.0,
    );
    s.damping = damping;
    let mut e = crate::compile::build::simulation::<L>(&s, std::path::Path::new(".")).map_err(|e| e.to_string())?;
    let gap = |e: &Simulation<L>| {
        let p = &e.world.particles;
        (p.pos[1] - p.pos[0]).norm() - 2.0 * R
    };
    let (mut t_in, mut t_out) = (None, None);
    let mut g_prev = gap(&e);
    for _ in 0..40_000 {
        e.step();
        let g = gap(&e);
        let t = e.world.time;
        if t_in.is_none() && g_prev > 0.0 && g <= 0.0 {
            t_in = Some(t - e.world.dt * g / (g - g_prev));
        }
        if t_in.is_some() && g_prev <= 0.0 && g > 0.0 {
            t_out = Some(t - e.world.dt * g / (g - g_prev));
            break;
        }
        g_prev = g;
    }
    let (Some(a), Some(b)) = (t_in, t_out) else {
        return Err("the spheres did not meet and separate".into());
    };
    // After separation: no force and a cleared history.
    e.step();
    e.compute_forces();
    let f = e.world.particles.force[0].norm();
    if f != 0.0 {
        return Err(format!("force {f:e} N after separation"));
    }
    if e.contacts().iter().any(|c| c.b.is_some()) {
        return Err("a contact is still reported after separation".into());
    }
    let p = &e.world.particles;
    let line = (p.pos[1] - p.pos[0]).normalize();
    let restitution = (p.vel[1] - p.vel[0]).dot(&line) / (2.0 * v);
    if expect_elastic {
        let err_t = ((b - a) - t_exp).abs() / t_exp;
        if err_t > 5e-3 {
            return Err(format!(
                "contact duration {:e} s, analytical {t_exp:e} s (error {err_t:e})",
                b - a
            ));
        }
        if (restitution - 1.0).abs() > 5e-3 {
            return Err(format!("restitution {restitution} without damping"));
        }
    } else if !(restitution < 0.99 && restitution > 0.0) {
        return Err(format!("restitution {restitution} with damping ratio 0.3"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    //! The suite must catch broken laws: two deliberately wrong variants of the linear
    //! law fail exactly the checks they should.
    use super::*;
    use crate::solver::contact::linear::{Linear, LinearHistory, LinearParams, LinearProps};
    use crate::solver::contact::{ContactForce, Material, ShearRotation, Stiffness};

    /// Linear law whose friction limit is ten times too high.
    struct NoCoulomb(Linear);
    /// Linear law that only projects the spring (no twist about the normal).
    struct ProjectOnly(Linear);

    macro_rules! delegate {
        ($t:ident, $cfg:ident => $make:expr, $p:ident => $params:expr) => {
            impl ContactLaw for $t {
                type Props = LinearProps;
                type Params = LinearParams;
                type History = LinearHistory;
                const NAME: &'static str = "broken";
                const MATERIAL_FIELDS: &'static [&'static str] = Linear::MATERIAL_FIELDS;
                fn new($cfg: &LawConfig) -> Self {
                    $t($make)
                }
                fn props(&self, m: &Material, w: bool) -> Result<LinearProps, (&'static str, f64, &'static str)> {
                    self.0.props(m, w)
                }
                fn params(&self, a: &Body<LinearProps>, b: &Body<LinearProps>) -> LinearParams {
                    let $p = self.0.params(a, b);
                    $params
                }
                fn force(&self, p: &LinearParams, g: &ContactGeom, h: &mut LinearHistory, dt: f64) -> ContactForce {
                    self.0.force(p, g, h, dt)
                }
                fn elastic_energy(&self, p: &LinearParams, d: f64, h: &LinearHistory) -> f64 {
                    self.0.elastic_energy(p, d, h)
                }
                fn stiffness_bound(&self, p: &LinearParams, d: f64) -> Stiffness {
                    self.0.stiffness_bound(p, d)
                }
            }
        };
    }
    delegate!(NoCoulomb, cfg => Linear::new(cfg), p => LinearParams { mu: p.mu * 10.0, ..p });
    delegate!(ProjectOnly, cfg => {
        let mut c = cfg.clone();
        c.shear_rotation = ShearRotation::Project;
        Linear::new(&c)
    }, p => p);

    fn failed(r: &Report) -> Vec<&'static str> {
        r.results.iter().filter(|(_, e)| e.is_some()).map(|(n, _)| *n).collect()
    }

    fn spec() -> Spec {
        Spec {
            material: crate::harness::verify::material("grain", 1e7, 1e7, 0.5),
            impact_duration: |m, _, _| std::f64::consts::PI * (m / 5e6).sqrt(),
        }
    }

    #[test]
    fn suite_catches_a_broken_friction_limit() {
        assert_eq!(failed(&check::<NoCoulomb>(&spec())), vec!["coulomb bound"]);
    }

    #[test]
    fn suite_catches_a_spring_that_does_not_follow_the_pair() {
        assert_eq!(
            failed(&check::<ProjectOnly>(&spec())),
            vec!["objectivity (rigid rotation)"]
        );
    }
}
