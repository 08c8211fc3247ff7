//! Contact laws: the [`ContactLaw`] trait, the narrow-phase geometry it receives
//! (`geom.rs`), the laws (one file each) and the settings they read. The registry of
//! laws is [`crate::solver::registry`]; the conformance suite every law must pass is
//! `harness::conformance` (a layer above).
//!
//! A law is split the way YADE splits it: [`ContactLaw::params`] runs once when a
//! pair enters the neighbour list (material mixing, damping coefficients),
//! [`ContactLaw::force`] runs every step on the current [`ContactGeom`] and the
//! pair's typed history. Adding a law is one file, one line in the registry, one call
//! to `harness::conformance::check` in a test and a page in `docs/` (see
//! `docs/adding-a-contact-law.md`).

pub mod geom;
pub mod hertz;
pub mod hertz_rolling;
pub mod linear;
pub mod rolling;
pub mod settings;

use crate::V3;
use settings::DampingCfg;

/// A material as the scene gives it (SI units): what every law reads (density,
/// friction) and the fields given for the laws (`kn`, `young`, ...), which each law
/// resolves into its own typed properties ([`ContactLaw::props`]).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Material {
    /// Name from the scene.
    pub name: String,
    /// Density, kg/m^3 (unused for walls).
    pub density: f64,
    /// Coulomb friction coefficient (dimensionless).
    pub friction: f64,
    /// The law fields given, (name, value): only those present.
    pub fields: Vec<(String, f64)>,
}

impl Material {
    /// The value of field `name`, if given.
    pub fn field(&self, name: &str) -> Option<f64> {
        self.fields.iter().find(|(n, _)| n == name).map(|(_, v)| *v)
    }
}

/// One side of a contact as the law sees it when computing parameters: the material,
/// the law's own properties of it, the size and mass. A wall has infinite radius and
/// mass; a fixed particle has its own mass (a dashpot then acts as if it were free).
#[derive(Clone, Copy, Debug)]
pub struct Body<'a, P> {
    /// Material of this body.
    pub material: &'a Material,
    /// The law's properties of that material.
    pub props: &'a P,
    /// Radius, m (`f64::INFINITY` for a wall).
    pub radius: f64,
    /// Mass, kg (`f64::INFINITY` for a wall).
    pub mass: f64,
}

impl<P> Body<'_, P> {
    /// Effective mass m_a m_b / (m_a + m_b), kg; a wall counts as infinite.
    pub fn effective_mass(a: &Self, b: &Self) -> f64 {
        1.0 / (inv(a.mass) + inv(b.mass))
    }
    /// Effective radius r_a r_b / (r_a + r_b), m; a wall counts as infinite.
    pub fn effective_radius(a: &Self, b: &Self) -> f64 {
        1.0 / (inv(a.radius) + inv(b.radius))
    }
}

fn inv(x: f64) -> f64 {
    if x.is_infinite() {
        0.0
    } else {
        1.0 / x
    }
}

/// Geometry and kinematics of one contact at the current step.
///
/// `normal` points from body A to body B. `vrel` is the velocity of A's material
/// point at the contact minus B's (translation and rotation), m/s, so
/// `vrel . normal > 0` means the bodies approach.
#[derive(Clone, Copy, Debug)]
pub struct ContactGeom {
    /// Unit normal from A to B.
    pub normal: V3,
    /// Overlap, m (positive when touching).
    pub overlap: f64,
    /// Relative velocity of A with respect to B at the contact point, m/s.
    pub vrel: V3,
    /// Angular velocity of A, rad/s.
    pub omega_a: V3,
    /// Angular velocity of B, rad/s (zero for walls).
    pub omega_b: V3,
}

/// What a law returns for one contact and one step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactForce {
    /// Force on body A, N (B receives the opposite), applied at the contact point.
    pub force: V3,
    /// Pure moment on A, N m, besides the moment of `force` (B receives the opposite).
    pub moment: V3,
    /// Energy dissipated in this step by dashpots and slip, J.
    pub dissipated: f64,
}

/// Stiffness a contact can present, N/m, for the critical time step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stiffness {
    /// Normal stiffness, N/m.
    pub normal: f64,
    /// Tangential stiffness, N/m.
    pub tangential: f64,
}

/// How the stored tangential spring follows the contact plane.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ShearRotation {
    /// PFC3D / YADE: rotate with the tilt of the contact plane (projection with the
    /// magnitude kept) and with the mean spin of the two bodies about the normal.
    /// Objective under rigid rotation.
    #[default]
    Rotate,
    /// LIGGGHTS 3.8 (`SurfaceModel<SURFACE_DEFAULT>::surfacesIntersect` in
    /// `surface_model_default.h`): project onto the new plane, magnitude not restored,
    /// no twist about the normal.
    Project,
}

/// Options the laws read, compiled from the scene's `[contact]` and `[damping]`.
#[derive(Clone, Debug, Default)]
pub struct LawConfig {
    /// How material stiffnesses combine into a contact stiffness (linear laws).
    pub stiffness_rule: settings::StiffnessRule,
    /// How the tangential spring follows a rotating contact plane.
    pub shear_rotation: ShearRotation,
    /// Damping section of the scene.
    pub damping: DampingCfg,
    /// The law's own settings as given in `[contact]` (name, value), each one a
    /// [`Setting`] the law declares; checked against their ranges before the law is
    /// made.
    pub settings: Vec<(&'static str, f64)>,
}

impl LawConfig {
    /// The value of the law's setting `name`, if given.
    pub fn setting(&self, name: &str) -> Option<f64> {
        self.settings.iter().find(|(n, _)| *n == name).map(|(_, v)| *v)
    }
}

/// A setting a law declares ([`ContactLaw::SETTINGS`]): a number in `[contact]` of
/// the scene, named as the law's registry line names it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setting {
    /// Key in `[contact]`, e.g. `rolling_friction`.
    pub name: &'static str,
    /// Smallest allowed value (inclusive).
    pub min: f64,
    /// Largest allowed value (inclusive).
    pub max: f64,
    /// Whether a scene of the law must give it.
    pub required: bool,
    /// What it is, for messages: `the rolling friction coefficient`.
    pub what: &'static str,
}

/// A contact law. See the module docs and `docs/adding-a-contact-law.md`.
pub trait ContactLaw: Send + Sync + Sized + 'static {
    /// The law's properties of one material (kn and ks for the linear law, E and nu
    /// for Hertz-Mindlin), resolved once from the material's fields.
    type Props: Copy + Send + Sync + Default + std::fmt::Debug;
    /// Per-contact parameters, computed once when the pair enters the neighbour list
    /// (slots with equal parameters share one stored value: `==` must mean the same
    /// forces).
    type Params: Copy
        + PartialEq
        + Send
        + Sync
        + Default
        + std::fmt::Debug
        + serde::Serialize
        + serde::de::DeserializeOwned;
    /// Per-contact history (tangential spring, ...), typed; `Default` is "no contact".
    type History: Copy
        + Default
        + Send
        + Sync
        + PartialEq
        + std::fmt::Debug
        + serde::Serialize
        + serde::de::DeserializeOwned;

    /// Name used in scene files (`contact.law`).
    const NAME: &'static str;
    /// Whether `force` can return a non-zero `moment` (bonds, rolling resistance);
    /// when false the engine skips adding it.
    const MOMENTS: bool = false;
    /// The settings the law reads from `[contact]` (the registry line names the same
    /// keys, so that the scene schema has them).
    const SETTINGS: &'static [Setting] = &[];

    /// Build the law from the scene's contact and damping options.
    fn new(cfg: &LawConfig) -> Self;

    /// The material fields the law reads (`[[materials]]` keys).
    const MATERIAL_FIELDS: &'static [&'static str];

    /// The law's properties of a material, from the fields it declares. Errors name
    /// the field (relative to the material), its value (NaN: missing) and the allowed
    /// range.
    fn props(&self, m: &Material, is_wall: bool) -> Result<Self::Props, (&'static str, f64, &'static str)>;

    /// Parameters of a contact between `a` and `b`.
    fn params(&self, a: &Body<Self::Props>, b: &Body<Self::Props>) -> Self::Params;

    /// Force on A for the current geometry; updates the history. Called only when
    /// `g.overlap > 0`; the engine resets the history to `Default` on separation.
    fn force(&self, p: &Self::Params, g: &ContactGeom, h: &mut Self::History, dt: f64) -> ContactForce;

    /// Elastic energy stored in the contact, J.
    fn elastic_energy(&self, p: &Self::Params, overlap: f64, h: &Self::History) -> f64;

    /// Largest stiffness the contact can present at overlaps up to `max_overlap` (m).
    fn stiffness_bound(&self, p: &Self::Params, max_overlap: f64) -> Stiffness;
}

/// Rotate a stored tangential vector into the plane of the new `normal`.
///
/// [`ShearRotation::Rotate`]: projects onto the plane and restores the magnitude (the
/// tilt part of PFC's rotation), then turns it about the normal by the mean spin of the
/// two bodies over `dt`. [`ShearRotation::Project`]: the projection alone.
#[inline(always)]
pub fn rotate_tangential(v: V3, g: &ContactGeom, mode: ShearRotation, dt: f64) -> V3 {
    let n = g.normal;
    let mag2 = v.norm_squared();
    if mag2 == 0.0 {
        return v;
    }
    let out_of_plane = n.dot(&v);
    let mut t = v - n * out_of_plane;
    if mode == ShearRotation::Project {
        return t;
    }
    // The twist below keeps |t|; restoring |v| after the projection means scaling by
    // 1 / sqrt(1 - eps), eps = (n.v)^2 / |v|^2. Per step the plane tilts by ~1e-6 rad,
    // so eps ~ 1e-12: a two-term series is exact to rounding and avoids a division and
    // a square root on the critical path of the contact loop.
    let p2 = out_of_plane * out_of_plane;
    let scale = if p2 < f64::EPSILON * mag2 {
        // 1 + eps/2 rounds to exactly 1.0 here: skip the division.
        1.0
    } else if p2 < 1e-4 * mag2 {
        let eps = p2 / mag2;
        1.0 + eps * (0.5 + 0.375 * eps)
    } else {
        (mag2 / (mag2 - p2).max(f64::MIN_POSITIVE)).sqrt()
    };
    {
        let angle = 0.5 * (g.omega_a + g.omega_b).dot(&n) * dt;
        if angle != 0.0 {
            // Per-step angles are tiny (omega dt ~ 1e-6): Taylor series exact to
            // rounding, far cheaper than sin_cos.
            let (s, c) = if angle.abs() < 1e-5 {
                // Second order: direction error angle^3/6 < 2e-16, magnitude error
                // angle^4/8 < 2e-21, both below rounding.
                (angle, 1.0 - 0.5 * angle * angle)
            } else if angle.abs() < 1e-3 {
                let a2 = angle * angle;
                // Multiplications by constant reciprocals: no division in the loop.
                (
                    angle * (1.0 - a2 * (1.0 / 6.0) * (1.0 - a2 * (1.0 / 20.0))),
                    1.0 - a2 * 0.5 * (1.0 - a2 * (1.0 / 12.0)),
                )
            } else {
                angle.sin_cos()
            };
            t = t * c + n.cross(&t) * s;
        }
    }
    if p2 >= mag2 {
        // The stored force was along the new normal: nothing of it lies in the plane.
        return V3::zeros();
    }
    t * scale
}

/// Damping ratio from a coefficient of restitution for a linear spring-dashpot
/// contact: beta = -ln e / sqrt(pi^2 + ln^2 e).
pub fn damping_ratio_from_restitution(e: f64) -> f64 {
    if e >= 1.0 {
        return 0.0;
    }
    let l = e.ln();
    -l / (std::f64::consts::PI.powi(2) + l * l).sqrt()
}
