//! The linear law with rolling resistance (`linear_rolling`): PFC's linear contact
//! ([`Linear`], unchanged) plus an elastic-plastic rolling spring, the "type C" model
//! of Ai, Chen, Rotter & Ooi (2011, Powder Technology 206) as LIGGGHTS documents it
//! for `rolling_friction epsd2` (without its rolling dashpot):
//!
//! - relative rolling rate: the part of `omega_a - omega_b` normal to `n`, rad/s;
//! - rolling stiffness `kr = 2.25 kn mu_r^2 R*^2` (N m / rad), kn the pair's normal
//!   stiffness and R* the effective radius;
//! - the stored moment follows the contact plane like the shear spring, is
//!   incremented by `-kr * omega_r * dt` and limited to `mu_r R* F_n` (F_n the elastic
//!   normal force): beyond it the contact rolls plastically, dissipating the excess.
//!
//! A stand-in for the grain shape that spheres lack (Estrada et al. 2011, Phys. Rev.
//! E 84): with `mu_r = 0` it is the linear law. `contact.rolling_friction` sets mu_r.

use super::linear::{Linear, LinearHistory, LinearParams, LinearProps};
use super::{
    rotate_tangential, Body, ContactForce, ContactGeom, ContactLaw, LawConfig, Material, Setting, ShearRotation,
    Stiffness,
};
use crate::V3;

/// The linear law with rolling resistance.
#[derive(Clone, Debug)]
pub struct LinearRolling {
    linear: Linear,
    rotation: ShearRotation,
    mu_r: f64,
}

/// Per-contact parameters: the linear law's and the rolling spring's.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RollingParams {
    /// The linear law's parameters.
    pub linear: LinearParams,
    /// Rolling stiffness, N m / rad.
    pub kr: f64,
    /// Rolling limit per unit normal force, mu_r R*, m.
    pub arm: f64,
}

/// History: the tangential spring and the rolling moment on A, N m.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RollingHistory {
    /// The linear law's history.
    pub linear: LinearHistory,
    /// Rolling moment on A, N m.
    pub mr: V3,
}

/// `contact.rolling_friction`, mu_r: the setting both rolling laws read.
pub(super) const ROLLING_FRICTION: Setting = Setting {
    name: "rolling_friction",
    min: 0.0,
    max: 1.0,
    required: true,
    what: "the rolling friction coefficient",
};

/// Advance the rolling moment `mr` on A (N m) by one step: carried with the contact
/// plane, incremented by `-kr * omega_r * dt` (`omega_r` the part of `omega_a - omega_b`
/// normal to the contact normal, `kr` in N m / rad) and limited to `limit` (N m, the
/// arm times the elastic normal force). Gives the energy the limit dissipated, J. With
/// `kr = 0` the moment stays zero.
#[inline(always)]
pub(super) fn rolling_spring(
    mr: &mut V3,
    kr: f64,
    limit: f64,
    g: &ContactGeom,
    rotation: ShearRotation,
    dt: f64,
) -> f64 {
    if kr <= 0.0 {
        return 0.0;
    }
    let n = g.normal;
    let w = g.omega_a - g.omega_b;
    let w_roll = w - n * w.dot(&n);
    let mut m = rotate_tangential(*mr, g, rotation, dt) - w_roll * (kr * dt);
    let limit = limit.max(0.0);
    let m2 = m.norm_squared();
    let mut dissipated = 0.0;
    if m2 > limit * limit {
        let mag = m2.sqrt();
        m *= limit / mag;
        dissipated = limit * (mag - limit) / kr;
    }
    *mr = m;
    dissipated
}

impl ContactLaw for LinearRolling {
    type Props = LinearProps;
    type Params = RollingParams;
    type History = RollingHistory;
    const NAME: &'static str = "linear_rolling";
    const MOMENTS: bool = true;
    const MATERIAL_FIELDS: &'static [&'static str] = Linear::MATERIAL_FIELDS;
    const SETTINGS: &'static [Setting] = &[ROLLING_FRICTION];

    fn new(cfg: &LawConfig) -> Self {
        LinearRolling {
            linear: Linear::new(cfg),
            rotation: cfg.shear_rotation,
            mu_r: cfg.setting("rolling_friction").unwrap_or(0.0),
        }
    }

    fn props(&self, m: &Material, is_wall: bool) -> Result<LinearProps, (&'static str, f64, &'static str)> {
        self.linear.props(m, is_wall)
    }

    fn params(&self, a: &Body<LinearProps>, b: &Body<LinearProps>) -> RollingParams {
        let linear = self.linear.params(a, b);
        let r = Body::effective_radius(a, b);
        RollingParams {
            kr: 2.25 * linear.kn * self.mu_r * self.mu_r * r * r,
            arm: self.mu_r * r,
            linear,
        }
    }

    #[inline(always)]
    fn force(&self, p: &RollingParams, g: &ContactGeom, h: &mut RollingHistory, dt: f64) -> ContactForce {
        let mut out = self.linear.force(&p.linear, g, &mut h.linear, dt);
        let fn_elastic = p.linear.kn * g.overlap;
        out.dissipated += rolling_spring(&mut h.mr, p.kr, p.arm * fn_elastic, g, self.rotation, dt);
        out.moment += h.mr;
        out
    }

    fn elastic_energy(&self, p: &RollingParams, overlap: f64, h: &RollingHistory) -> f64 {
        let rolling = if p.kr > 0.0 {
            0.5 * h.mr.norm_squared() / p.kr
        } else {
            0.0
        };
        self.linear.elastic_energy(&p.linear, overlap, &h.linear) + rolling
    }

    fn stiffness_bound(&self, p: &RollingParams, max_overlap: f64) -> Stiffness {
        self.linear.stiffness_bound(&p.linear, max_overlap)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::conformance::{check, Spec};

    fn law(mu_r: f64) -> LinearRolling {
        LinearRolling::new(&LawConfig {
            settings: vec![("rolling_friction", mu_r)],
            ..LawConfig::default()
        })
    }

    #[test]
    fn linear_rolling_passes_conformance() {
        check::<LinearRolling>(&Spec {
            material: crate::harness::verify::material("grain", 1e7, 1e7, 0.5),
            impact_duration: |m_star, _r_star, _v| std::f64::consts::PI * (m_star / 5e6).sqrt(),
        })
        .assert_all();
    }

    /// A grain rolling on a wall at a constant rate: the moment grows as kr theta
    /// against the rolling, then holds at mu_r R F_n; no moment without rolling.
    #[test]
    fn the_rolling_moment_is_elastic_then_limited_at_mu_r_r_fn() {
        let m = crate::compile::build::material_of(&crate::harness::verify::material("grain", 1e7, 1e7, 0.5));
        let (r, mass) = (0.36e-3, 1e-6);
        let props = law(0.1).props(&m, false).unwrap();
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
        let rolling = law(0.1);
        let p = rolling.params(&grain, &wall);
        assert!((p.kr - 2.25 * 5e6 * 0.01 * r * r).abs() < 1e-12 * p.kr, "{p:?}");
        let overlap = 1e-6;
        let w = 2.0; // rad/s about y, the normal along z
        let g = ContactGeom {
            normal: V3::new(0.0, 0.0, 1.0),
            overlap,
            vrel: V3::zeros(),
            omega_a: V3::new(0.0, w, 0.0),
            omega_b: V3::zeros(),
        };
        let dt = 1e-6;
        let mut h = RollingHistory::default();
        let limit = 0.1 * r * 5e6 * overlap;
        let steps_to_limit = (limit / (p.kr * w * dt)) as usize;
        assert!(steps_to_limit > 10, "{steps_to_limit}");
        for k in 1..=2 * steps_to_limit {
            let f = rolling.force(&p, &g, &mut h, dt);
            let elastic = p.kr * w * dt * k as f64;
            let want = elastic.min(limit);
            assert!(
                (f.moment.y + want).abs() <= 1e-9 * limit,
                "step {k}: {} against -{want}",
                f.moment.y
            );
            assert!(f.moment.x.abs() < 1e-18 && f.moment.z.abs() < 1e-18);
        }
        // Spin about the normal is not rolling.
        let mut h = RollingHistory::default();
        let spin = ContactGeom {
            omega_a: V3::new(0.0, 0.0, w),
            ..g
        };
        assert_eq!(rolling.force(&p, &spin, &mut h, dt).moment, V3::zeros());
        // mu_r = 0 is the linear law.
        let plain = Linear::new(&LawConfig::default());
        let (p0, mut h0, mut h1) = (
            law_zero_params(&grain, &wall),
            RollingHistory::default(),
            LinearHistory::default(),
        );
        let a = law(0.0).force(&p0, &g, &mut h0, dt);
        let b = plain.force(&p0.linear, &g, &mut h1, dt);
        assert_eq!(a, b);
    }

    fn law_zero_params(a: &Body<LinearProps>, b: &Body<LinearProps>) -> RollingParams {
        law(0.0).params(a, b)
    }
}
