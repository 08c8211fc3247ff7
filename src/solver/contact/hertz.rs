//! Hertz-Mindlin with Coulomb friction: the default law of YADE and LIGGGHTS.
//!
//! - Normal: `Fn = 4/3 E* sqrt(R*) d^1.5 + cn vn`, `cn = 2 sqrt(5/6) beta sqrt(Sn m*)`,
//!   `Sn = 2 E* sqrt(R* d)` (LIGGGHTS `hertz`, Tsuji-type damping).
//! - Tangential: incremental, `dFs = -kt vt dt`, `kt = 8 G* sqrt(R* d)`, rotated with the
//!   contact plane like the linear law, Coulomb limit `mu * Fn_elastic`; a dashpot
//!   `ct = 2 sqrt(5/6) beta_s sqrt(kt m*)` acts while the contact sticks; `damping.normal_gamma`
//!   and `shear_gamma` add `gamma m*` to `cn` and `ct`.
//! - `1/E* = (1 - nu_a^2)/E_a + (1 - nu_b^2)/E_b`,
//!   `1/G* = 2 (2 - nu_a)(1 + nu_a)/E_a + 2 (2 - nu_b)(1 + nu_b)/E_b`,
//!   `R*` and `m*` the effective radius and mass (a wall counts as infinite).
//!
//! Materials need `young` (Pa) and `poisson`; `kn`, `ks` are ignored.

use super::{
    rotate_tangential, Body, ContactForce, ContactGeom, ContactLaw, LawConfig, Material, ShearRotation, Stiffness,
};
use crate::V3;

/// The Hertz-Mindlin law's properties of one material.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HertzProps {
    /// Young's modulus, Pa.
    pub young: f64,
    /// Poisson's ratio.
    pub poisson: f64,
}

/// The Hertz-Mindlin law with its scene options.
#[derive(Clone, Debug)]
pub struct HertzMindlin {
    rotation: ShearRotation,
    beta_n: f64,
    beta_s: f64,
    gamma_n: f64,
    gamma_s: f64,
    no_tension: bool,
}

/// Per-contact parameters.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HertzParams {
    /// Effective Young's modulus, Pa.
    pub e_star: f64,
    /// Effective shear modulus, Pa.
    pub g_star: f64,
    /// Effective radius, m.
    pub r_star: f64,
    /// Effective mass, kg.
    pub m_star: f64,
    /// Friction coefficient.
    pub mu: f64,
}

/// History: tangential spring force on A, N.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HertzHistory {
    /// Tangential spring force on A, N.
    pub fs: V3,
}

const SQRT_5_6: f64 = 0.912_870_929_175_276_8;

impl ContactLaw for HertzMindlin {
    type Props = HertzProps;
    type Params = HertzParams;
    type History = HertzHistory;
    const NAME: &'static str = "hertz_mindlin";
    const MATERIAL_FIELDS: &'static [&'static str] = &["young", "poisson"];

    fn new(cfg: &LawConfig) -> Self {
        HertzMindlin {
            rotation: cfg.shear_rotation,
            beta_n: cfg.damping.normal_ratio(),
            beta_s: cfg.damping.shear_ratio.unwrap_or(0.0),
            gamma_n: cfg.damping.normal_gamma.unwrap_or(0.0),
            gamma_s: cfg.damping.shear_gamma.unwrap_or(0.0),
            no_tension: cfg.damping.no_tension,
        }
    }

    fn props(&self, m: &Material, _is_wall: bool) -> Result<HertzProps, (&'static str, f64, &'static str)> {
        let young = m.field("young").unwrap_or(f64::NAN);
        let poisson = m.field("poisson").unwrap_or(f64::NAN);
        if !(young > 0.0 && young.is_finite()) {
            return Err(("young", young, "a finite value > 0 Pa (hertz_mindlin needs it)"));
        }
        if !(poisson > -1.0 && poisson < 0.5) {
            return Err(("poisson", poisson, "in (-1, 0.5) (hertz_mindlin needs it)"));
        }
        Ok(HertzProps { young, poisson })
    }

    fn params(&self, a: &Body<HertzProps>, b: &Body<HertzProps>) -> HertzParams {
        let (ma, mb) = (a.props, b.props);
        let e_star = 1.0 / ((1.0 - ma.poisson.powi(2)) / ma.young + (1.0 - mb.poisson.powi(2)) / mb.young);
        let g_star = 1.0
            / (2.0 * (2.0 - ma.poisson) * (1.0 + ma.poisson) / ma.young
                + 2.0 * (2.0 - mb.poisson) * (1.0 + mb.poisson) / mb.young);
        HertzParams {
            e_star,
            g_star,
            r_star: Body::effective_radius(a, b),
            m_star: Body::effective_mass(a, b),
            mu: a.material.friction.min(b.material.friction),
        }
    }

    #[inline(always)]
    fn force(&self, p: &HertzParams, g: &ContactGeom, h: &mut HertzHistory, dt: f64) -> ContactForce {
        let n = g.normal;
        let d = g.overlap;
        let vn = g.vrel.dot(&n);
        let vt = g.vrel - n * vn;
        let a = (p.r_star * d).sqrt();
        let sn = 2.0 * p.e_star * a;
        let kt = 8.0 * p.g_star * a;
        let f_el = 2.0 / 3.0 * sn * d;
        let cn = 2.0 * SQRT_5_6 * self.beta_n * (sn * p.m_star).sqrt() + self.gamma_n * p.m_star;
        let mut fn_tot = f_el + cn * vn;
        if self.no_tension && fn_tot < 0.0 {
            fn_tot = 0.0;
        }
        let mut dissipated = (fn_tot - f_el) * vn * dt;
        let mut fs = rotate_tangential(h.fs, g, self.rotation, dt) - vt * (kt * dt);
        let limit = p.mu * f_el;
        let fs2 = fs.norm_squared();
        let mut ft = fs;
        if fs2 > limit * limit {
            let mag = fs2.sqrt();
            fs *= limit / mag;
            if kt > 0.0 {
                dissipated += limit * (mag - limit) / kt;
            }
            ft = fs;
        } else if self.beta_s > 0.0 || self.gamma_s > 0.0 {
            let ct = 2.0 * SQRT_5_6 * self.beta_s * (kt * p.m_star).sqrt() + self.gamma_s * p.m_star;
            ft -= vt * ct;
            dissipated += ct * vt.norm_squared() * dt;
        }
        h.fs = fs;
        ContactForce {
            force: ft - n * fn_tot,
            moment: V3::zeros(),
            dissipated,
        }
    }

    fn elastic_energy(&self, p: &HertzParams, overlap: f64, h: &HertzHistory) -> f64 {
        if overlap <= 0.0 {
            return 0.0;
        }
        let a = (p.r_star * overlap).sqrt();
        let kt = 8.0 * p.g_star * a;
        // Normal: integral of 4/3 E* sqrt(R*) d^1.5 = 8/15 E* sqrt(R*) d^2.5.
        let mut e = 8.0 / 15.0 * p.e_star * a * overlap * overlap;
        if kt > 0.0 {
            e += 0.5 * h.fs.norm_squared() / kt;
        }
        e
    }

    fn stiffness_bound(&self, p: &HertzParams, max_overlap: f64) -> Stiffness {
        let a = (p.r_star * max_overlap).sqrt();
        Stiffness {
            normal: 2.0 * p.e_star * a,
            tangential: 8.0 * p.g_star * a,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::conformance::{check, Spec};

    #[test]
    fn hertz_mindlin_passes_conformance() {
        check::<HertzMindlin>(&Spec {
            material: crate::harness::verify::material("grain", 1e7, 1e7, 0.5),
            impact_duration: |m_star, r_star, v| {
                let (e, nu) = (7e10, 0.25);
                let e_star = e / (2.0 * (1.0 - nu * nu));
                let d_max = (15.0 * m_star * v * v / (16.0 * e_star * r_star.sqrt())).powf(0.4);
                let g = crate::harness::verify::gamma;
                2.0 * std::f64::consts::PI.sqrt() * g(1.4) / g(0.9) * d_max / v
            },
        })
        .assert_all();
    }
}
