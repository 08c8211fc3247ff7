//! PFC's linear contact model: constant normal and shear stiffness, incremental
//! tangential spring with Coulomb slip, optional linear dashpots.
//!
//! - Normal: `fn = kn * overlap + cn * vn` (compression positive; clipped at zero
//!   when `damping.no_tension`, as PFC and YADE do).
//! - Shear: the stored spring force is rotated into the new contact plane, then
//!   `Fs -= ks * vt * dt`; if `|Fs| > mu * kn * overlap` it is scaled back (slip).
//!   A dashpot `-cs * vt` acts only while the contact sticks (PFC convention).
//! - Stiffness reading ([`StiffnessRule`]): `ball` gives the pair the series value
//!   `kA kB / (kA + kB)` of the two bodies' stiffnesses (PFC3D, YADE ViscElMat);
//!   `contact` uses the value as given (LIGGGHTS hooke/stiffness): with two different
//!   materials the smaller of the two, and a wall's own value against a particle.
//! - Friction of a pair: the smaller of the two coefficients.
//! - Dashpots: `c = 2 beta sqrt(m* k)`, beta the damping ratio of the scene, or
//!   `c = gamma m*` (damping per unit effective mass, as LIGGGHTS and YADE ViscElMat).

use super::{
    rotate_tangential, Body, ContactForce, ContactGeom, ContactLaw, LawConfig, Material, ShearRotation, Stiffness,
};
use crate::solver::contact::settings::StiffnessRule;
use crate::V3;

/// The linear law with its scene options.
#[derive(Clone, Debug)]
pub struct Linear {
    rule: StiffnessRule,
    rotation: ShearRotation,
    beta_n: f64,
    beta_s: f64,
    gamma_n: f64,
    gamma_s: f64,
    no_tension: bool,
}

/// Per-contact parameters of the linear law.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LinearParams {
    /// Contact normal stiffness, N/m.
    pub kn: f64,
    /// Contact shear stiffness, N/m.
    pub ks: f64,
    /// Friction coefficient.
    pub mu: f64,
    /// Normal dashpot, N s/m.
    pub cn: f64,
    /// Shear dashpot, N s/m.
    pub cs: f64,
}

/// The linear law's properties of one material: body stiffnesses, N/m (`ks` is `kn`
/// when not given).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LinearProps {
    /// Normal stiffness, N/m.
    pub kn: f64,
    /// Shear stiffness, N/m.
    pub ks: f64,
}

/// History of a linear contact: the tangential spring force on A, N.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LinearHistory {
    /// Tangential spring force on A, N.
    pub fs: V3,
}

/// Combine two stiffnesses by the scene's rule.
pub fn combine(rule: StiffnessRule, ka: f64, kb: f64, a_is_wall: bool, b_is_wall: bool) -> f64 {
    match rule {
        StiffnessRule::Ball => {
            if ka + kb > 0.0 {
                ka * kb / (ka + kb)
            } else {
                0.0
            }
        }
        StiffnessRule::Contact => {
            if b_is_wall {
                kb
            } else if a_is_wall {
                ka
            } else {
                ka.min(kb)
            }
        }
    }
}

impl ContactLaw for Linear {
    type Props = LinearProps;
    type Params = LinearParams;
    type History = LinearHistory;
    const NAME: &'static str = "linear";
    const MATERIAL_FIELDS: &'static [&'static str] = &["kn", "ks"];

    fn new(cfg: &LawConfig) -> Self {
        Linear {
            rule: cfg.stiffness_rule,
            rotation: cfg.shear_rotation,
            beta_n: cfg.damping.normal_ratio(),
            beta_s: cfg.damping.shear_ratio.unwrap_or(0.0),
            gamma_n: cfg.damping.normal_gamma.unwrap_or(0.0),
            gamma_s: cfg.damping.shear_gamma.unwrap_or(0.0),
            no_tension: cfg.damping.no_tension,
        }
    }

    fn props(&self, m: &Material, _is_wall: bool) -> Result<LinearProps, (&'static str, f64, &'static str)> {
        let kn = m.field("kn").unwrap_or(f64::NAN);
        let ks = m.field("ks").unwrap_or(kn);
        if !(kn > 0.0 && kn.is_finite()) {
            return Err(("kn", kn, "a finite value > 0 N/m (the linear law needs it)"));
        }
        if !(ks >= 0.0 && ks.is_finite()) {
            return Err(("ks", ks, "a finite value >= 0 N/m (the linear law needs it)"));
        }
        Ok(LinearProps { kn, ks })
    }

    fn params(&self, a: &Body<LinearProps>, b: &Body<LinearProps>) -> LinearParams {
        let aw = a.radius.is_infinite();
        let bw = b.radius.is_infinite();
        let kn = combine(self.rule, a.props.kn, b.props.kn, aw, bw);
        let ks = combine(self.rule, a.props.ks, b.props.ks, aw, bw);
        let m = Body::effective_mass(a, b);
        LinearParams {
            kn,
            ks,
            mu: a.material.friction.min(b.material.friction),
            cn: 2.0 * self.beta_n * (m * kn).sqrt() + self.gamma_n * m,
            cs: 2.0 * self.beta_s * (m * ks).sqrt() + self.gamma_s * m,
        }
    }

    #[inline(always)]
    fn force(&self, p: &LinearParams, g: &ContactGeom, h: &mut LinearHistory, dt: f64) -> ContactForce {
        let n = g.normal;
        let vn = g.vrel.dot(&n);
        let vt = g.vrel - n * vn;
        let f_el = p.kn * g.overlap;
        let mut fn_tot = f_el + p.cn * vn;
        if self.no_tension && fn_tot < 0.0 {
            fn_tot = 0.0;
        }
        // Power of the non-elastic part of the normal force (dashpot, clipping).
        let mut dissipated = (fn_tot - f_el) * vn * dt;

        let mut fs = rotate_tangential(h.fs, g, self.rotation, dt) - vt * (p.ks * dt);
        let limit = p.mu * f_el;
        let fs2 = fs.norm_squared();
        let mut ft = fs;
        if fs2 > limit * limit {
            let mag = fs2.sqrt();
            fs *= limit / mag;
            if p.ks > 0.0 {
                dissipated += limit * (mag - limit) / p.ks;
            }
            ft = fs;
        } else if p.cs > 0.0 {
            ft -= vt * p.cs;
            dissipated += p.cs * vt.norm_squared() * dt;
        }
        h.fs = fs;
        ContactForce {
            force: ft - n * fn_tot,
            moment: V3::zeros(),
            dissipated,
        }
    }

    fn elastic_energy(&self, p: &LinearParams, overlap: f64, h: &LinearHistory) -> f64 {
        let mut e = 0.5 * p.kn * overlap * overlap;
        if p.ks > 0.0 {
            e += 0.5 * h.fs.norm_squared() / p.ks;
        }
        e
    }

    fn stiffness_bound(&self, p: &LinearParams, _max_overlap: f64) -> Stiffness {
        Stiffness {
            normal: p.kn,
            tangential: p.ks,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::conformance::{check, Spec};

    #[test]
    fn linear_passes_conformance() {
        check::<Linear>(&Spec {
            material: crate::harness::verify::material("grain", 1e7, 1e7, 0.5),
            // k = kn / 2 by the ball (series) rule.
            impact_duration: |m_star, _r_star, _v| std::f64::consts::PI * (m_star / 5e6).sqrt(),
        })
        .assert_all();
    }

    #[test]
    fn mass_proportional_dashpots_are_gamma_times_the_effective_mass() {
        let mut cfg = LawConfig::default();
        cfg.damping.normal_gamma = Some(2000.0);
        cfg.damping.shear_gamma = Some(500.0);
        let law = Linear::new(&cfg);
        let m = crate::compile::build::material_of(&crate::harness::verify::material("grain", 1e7, 1e7, 0.5));
        let props = law.props(&m, false).unwrap();
        let (a, b) = (
            Body {
                material: &m,
                props: &props,
                radius: 1e-3,
                mass: 2e-6,
            },
            Body {
                material: &m,
                props: &props,
                radius: 1e-3,
                mass: 6e-6,
            },
        );
        let p = law.params(&a, &b);
        let m_star = 2e-6 * 6e-6 / 8e-6;
        assert!((p.cn - 2000.0 * m_star).abs() < 1e-15, "cn {}", p.cn);
        assert!((p.cs - 500.0 * m_star).abs() < 1e-15, "cs {}", p.cs);
        let wall = Body {
            material: &m,
            props: &props,
            radius: f64::INFINITY,
            mass: f64::INFINITY,
        };
        assert!(
            (law.params(&a, &wall).cn - 2000.0 * 2e-6).abs() < 1e-15,
            "against a wall m* = m"
        );
    }
}
