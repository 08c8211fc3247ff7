//! Hertz-Mindlin with rolling resistance (`hertz_rolling`): the Hertz-Mindlin law
//! ([`HertzMindlin`], unchanged) plus the elastic-plastic rolling spring of
//! `linear_rolling` (the "type C" model of Ai, Chen, Rotter & Ooi 2011, Powder
//! Technology 206, without its rolling dashpot), with the Hertzian normal stiffness:
//!
//! - rolling stiffness `kr = 2.25 Sn mu_r^2 R*^2` (N m / rad), `Sn = 2 E* sqrt(R* d)`
//!   the tangent normal stiffness at the overlap `d` (Ai et al. write `kr` with the
//!   normal stiffness; for Hertz it is the tangent one, so `kr` grows with the load);
//! - the stored moment follows the contact plane like the shear spring, is
//!   incremented by `-kr * omega_r * dt` (`omega_r` the part of `omega_a - omega_b`
//!   normal to `n`) and limited to `mu_r R* F_n` (`F_n` the elastic normal force,
//!   `4/3 E* sqrt(R*) d^1.5`): beyond it the contact rolls plastically, dissipating
//!   the excess.
//!
//! With `mu_r = 0` it is `hertz_mindlin`. `contact.rolling_friction` sets mu_r;
//! materials need `young` (Pa) and `poisson`. The rolling spring does not enter the
//! time step: its rotational frequency `sqrt(kr / I)`, `I = 2/5 m R^2`, is
//! `mu_r sqrt(5.6)` times the normal one, below it for mu_r < 0.42.

use super::hertz::{HertzHistory, HertzMindlin, HertzParams, HertzProps};
use super::rolling::{rolling_spring, ROLLING_FRICTION};
use super::{Body, ContactForce, ContactGeom, ContactLaw, LawConfig, Material, Setting, ShearRotation, Stiffness};
use crate::V3;

/// Hertz-Mindlin with rolling resistance.
#[derive(Clone, Debug)]
pub struct HertzRolling {
    hertz: HertzMindlin,
    rotation: ShearRotation,
    mu_r: f64,
}

/// Per-contact parameters: the Hertz-Mindlin law's and the rolling spring's.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HertzRollingParams {
    /// The Hertz-Mindlin law's parameters.
    pub hertz: HertzParams,
    /// Rolling stiffness per unit tangent normal stiffness, 2.25 mu_r^2 R*^2, m^2 / rad.
    pub kr_per_sn: f64,
    /// Rolling limit per unit normal force, mu_r R*, m.
    pub arm: f64,
}

/// History: the tangential spring and the rolling moment on A, N m.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HertzRollingHistory {
    /// The Hertz-Mindlin law's history.
    pub hertz: HertzHistory,
    /// Rolling moment on A, N m.
    pub mr: V3,
}

impl HertzRollingParams {
    /// Tangent normal stiffness `2 E* sqrt(R* d)` (N/m) and elastic normal force (N) at
    /// the overlap `d` (m).
    fn normal(&self, d: f64) -> (f64, f64) {
        let sn = 2.0 * self.hertz.e_star * (self.hertz.r_star * d.max(0.0)).sqrt();
        (sn, 2.0 / 3.0 * sn * d.max(0.0))
    }
}

impl ContactLaw for HertzRolling {
    type Props = HertzProps;
    type Params = HertzRollingParams;
    type History = HertzRollingHistory;
    const NAME: &'static str = "hertz_rolling";
    const MOMENTS: bool = true;
    const MATERIAL_FIELDS: &'static [&'static str] = HertzMindlin::MATERIAL_FIELDS;
    const SETTINGS: &'static [Setting] = &[ROLLING_FRICTION];

    fn new(cfg: &LawConfig) -> Self {
        HertzRolling {
            hertz: HertzMindlin::new(cfg),
            rotation: cfg.shear_rotation,
            mu_r: cfg.setting("rolling_friction").unwrap_or(0.0),
        }
    }

    fn props(&self, m: &Material, is_wall: bool) -> Result<HertzProps, (&'static str, f64, &'static str)> {
        self.hertz.props(m, is_wall)
    }

    fn params(&self, a: &Body<HertzProps>, b: &Body<HertzProps>) -> HertzRollingParams {
        let hertz = self.hertz.params(a, b);
        let r = hertz.r_star;
        HertzRollingParams {
            kr_per_sn: 2.25 * self.mu_r * self.mu_r * r * r,
            arm: self.mu_r * r,
            hertz,
        }
    }

    #[inline(always)]
    fn force(&self, p: &HertzRollingParams, g: &ContactGeom, h: &mut HertzRollingHistory, dt: f64) -> ContactForce {
        let mut out = self.hertz.force(&p.hertz, g, &mut h.hertz, dt);
        let (sn, f_el) = p.normal(g.overlap);
        out.dissipated += rolling_spring(&mut h.mr, p.kr_per_sn * sn, p.arm * f_el, g, self.rotation, dt);
        out.moment += h.mr;
        out
    }

    fn elastic_energy(&self, p: &HertzRollingParams, overlap: f64, h: &HertzRollingHistory) -> f64 {
        let kr = p.kr_per_sn * p.normal(overlap).0;
        let rolling = if kr > 0.0 { 0.5 * h.mr.norm_squared() / kr } else { 0.0 };
        self.hertz.elastic_energy(&p.hertz, overlap, &h.hertz) + rolling
    }

    fn stiffness_bound(&self, p: &HertzRollingParams, max_overlap: f64) -> Stiffness {
        self.hertz.stiffness_bound(&p.hertz, max_overlap)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::conformance::{check, Spec};

    fn law(mu_r: f64) -> HertzRolling {
        HertzRolling::new(&LawConfig {
            settings: vec![("rolling_friction", mu_r)],
            ..LawConfig::default()
        })
    }

    #[test]
    fn hertz_rolling_passes_conformance() {
        check::<HertzRolling>(&Spec {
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

    /// A grain rolling on a wall at a constant rate under a fixed overlap: the moment
    /// grows as kr theta with kr = 2.25 Sn mu_r^2 R^2, then holds at mu_r R F_n (Hertz
    /// F_n); spin about the normal gives none; mu_r = 0 is Hertz-Mindlin, bit for bit.
    #[test]
    fn the_rolling_moment_is_elastic_then_limited_at_mu_r_r_fn() {
        let m = crate::compile::build::material_of(&crate::harness::verify::material("grain", 1e7, 1e7, 0.5));
        let (r, mass) = (0.36e-3, 1e-6);
        let rolling = law(0.1);
        let props = rolling.props(&m, false).unwrap();
        let grain = Body {
            material: &m,
            props: &props,
            radius: r,
            mass,
        };
        let wall = Body {
            material: &m,
            props: &props,
            radius: f64::INFINITY,
            mass: f64::INFINITY,
        };
        let p = rolling.params(&grain, &wall);
        let overlap = 1e-6;
        let e_star = p.hertz.e_star;
        let sn = 2.0 * e_star * (r * overlap).sqrt();
        let f_n = 4.0 / 3.0 * e_star * r.sqrt() * overlap.powf(1.5);
        let kr = 2.25 * sn * 0.01 * r * r;
        let limit = 0.1 * r * f_n;
        let w = 2.0; // rad/s about y, the normal along z
        let g = ContactGeom {
            normal: V3::new(0.0, 0.0, 1.0),
            overlap,
            vrel: V3::zeros(),
            omega_a: V3::new(0.0, w, 0.0),
            omega_b: V3::zeros(),
        };
        let dt = 1e-7;
        let steps_to_limit = (limit / (kr * w * dt)) as usize;
        assert!(steps_to_limit > 10, "{steps_to_limit}");
        let mut h = HertzRollingHistory::default();
        for k in 1..=2 * steps_to_limit {
            let f = rolling.force(&p, &g, &mut h, dt);
            let want = (kr * w * dt * k as f64).min(limit);
            assert!(
                (f.moment.y + want).abs() <= 1e-9 * limit,
                "step {k}: {} against -{want}",
                f.moment.y
            );
            assert!(f.moment.x.abs() < 1e-18 && f.moment.z.abs() < 1e-18);
        }
        let stored =
            rolling.elastic_energy(&p, overlap, &h) - rolling.hertz.elastic_energy(&p.hertz, overlap, &h.hertz);
        assert!((stored - 0.5 * limit * limit / kr).abs() <= 1e-9 * stored, "{stored}");
        let mut h = HertzRollingHistory::default();
        let spin = ContactGeom {
            omega_a: V3::new(0.0, 0.0, w),
            ..g
        };
        assert_eq!(rolling.force(&p, &spin, &mut h, dt).moment, V3::zeros());
        let plain = HertzMindlin::new(&LawConfig::default());
        let p0 = law(0.0).params(&grain, &wall);
        let (mut h0, mut h1) = (HertzRollingHistory::default(), HertzHistory::default());
        let a = law(0.0).force(&p0, &g, &mut h0, dt);
        let b = plain.force(&p0.hertz, &g, &mut h1, dt);
        assert_eq!(a, b);
    }
}
