//! Scenes: what to simulate, as TOML (serde, unknown keys rejected), with validation
//! errors that name the field, the value and the allowed range.
//!
//! Every field, its unit, default and range is documented in `docs/scenes.md`.

pub mod hydrate;
pub mod presets;

pub use hydrate::{BondCfg, BondLaw, Boundary, DissociationCfg, Formation, Habit, HydrateCfg, Patches, PoreVolume};

pub use crate::solver::contact::settings::{DampingCfg, StiffnessRule};
pub use crate::solver::engine::short_number;
pub use crate::solver::engine::CriticalStep;
pub use crate::solver::registry::{ContactCfg, LawName};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

mod checks;
pub use checks::*;

/// Errors in reading or validating a scene. Each renders as one line.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("cannot read scene file {path}: {err}")]
    Io {
        /// File path.
        path: String,
        /// OS error.
        err: std::io::Error,
    },
    /// The file is not UTF-8 text.
    #[error("scene file {path} is not UTF-8 text (is it a binary file?)")]
    NotText {
        /// File path.
        path: String,
    },
    /// TOML syntax or type error.
    #[error("scene {path}: {msg}")]
    Parse {
        /// File path.
        path: String,
        /// Message with line and column.
        msg: String,
    },
    /// A field has a value outside its allowed range.
    #[error("scene field `{field}` = {value}: must be {allowed}")]
    Invalid {
        /// Dotted path of the field, e.g. `materials[0].kn`.
        field: String,
        /// The offending value.
        value: String,
        /// The allowed range, with unit.
        allowed: String,
    },
    /// The packing file is missing or malformed.
    #[error("packing file {path}: {msg}")]
    Packing {
        /// File path.
        path: String,
        /// What is wrong, with the line number.
        msg: String,
    },
}

impl From<crate::solver::engine::Invalid> for SceneError {
    fn from(e: crate::solver::engine::Invalid) -> Self {
        SceneError::Invalid {
            field: e.field,
            value: e.value,
            allowed: e.allowed,
        }
    }
}

/// Shorthand for an [`SceneError::Invalid`].
pub fn invalid(field: impl Into<String>, value: impl std::fmt::Display, allowed: impl Into<String>) -> SceneError {
    SceneError::Invalid {
        field: field.into(),
        value: short_number(value.to_string()),
        allowed: allowed.into(),
    }
}

/// An f64 bound in messages.
fn bound(x: f64) -> String {
    if x.is_infinite() {
        if x > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        }
    } else {
        short_number(x.to_string())
    }
}

/// A whole scene.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Short name, shown in logs and reports.
    #[serde(default)]
    pub name: Option<String>,
    /// Free text.
    #[serde(default)]
    pub description: Option<String>,
    /// Time stepping and output.
    pub simulation: SimulationCfg,
    /// Contact law and its options.
    #[serde(default)]
    pub contact: ContactCfg,
    /// Damping (local and viscous).
    #[serde(default)]
    pub damping: DampingCfg,
    /// Materials, referred to by name.
    pub materials: Vec<MaterialCfg>,
    /// Particles given inline.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub particles: Vec<ParticleCfg>,
    /// Particles read from a packing file (CSV `x,y,z,r[,material]`, metres).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub packing: Option<PackingCfg>,
    /// Particles placed at random (seeded), without overlap.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub generate: Option<GenerateCfg>,
    /// Walls.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub walls: Vec<WallCfg>,
    /// A triaxial test: specimen preparation, consolidation and shear. The protocol
    /// creates the grains and the walls; `[[particles]]`, `[packing]`, `[generate]`
    /// and `[[walls]]` must then be absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub triaxial: Option<TriaxialCfg>,
    /// Hydrate placed after the consolidation of a triaxial specimen.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hydrate: Option<HydrateCfg>,
    /// Hydrate dissociation instead of a shear to the end.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dissociation: Option<DissociationCfg>,
    /// Limits of the run guards (see [`crate::solver::guard`]).
    #[serde(default, skip_serializing_if = "crate::solver::guard::GuardCfg::is_default")]
    pub guards: crate::solver::guard::GuardCfg,
}

/// `[triaxial]`: the study's triaxial test on a cylindrical specimen.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TriaxialCfg {
    /// Specimen diameter, m.
    pub diameter: f64,
    /// Specimen height, m.
    pub height: f64,
    /// Number of grains. Give this or `porosity`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub count: Option<usize>,
    /// Target porosity of the prepared specimen (whole cylinder): grains are drawn
    /// from the size distribution until their volume reaches (1 - n) V. Give this or
    /// `count`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub porosity: Option<f64>,
    /// Grain material.
    pub material: String,
    /// Platen material (frictionless platens: friction 0).
    pub platen_material: String,
    /// Cylinder material.
    pub wall_material: String,
    /// Random seed of the placement.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Smallest grain diameter, m.
    pub diameter_min: f64,
    /// Largest grain diameter, m.
    pub diameter_max: f64,
    /// `gaussian` (default) or `uniform`, truncated to [min, max].
    #[serde(default)]
    pub distribution: SizeDistribution,
    /// Standard deviation of the Gaussian, m. Default (max - min) / 4.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diameter_std: Option<f64>,
    /// Size at placement as a fraction of the final size, (0, 1].
    #[serde(default = "half")]
    pub initial_scale: f64,
    /// Steps over which the radii grow to full size.
    #[serde(default = "default_growth_steps")]
    pub growth_steps: u64,
    /// Grain friction during growth (lower gives denser packings).
    #[serde(default)]
    pub growth_friction: f64,
    /// Largest wall stress during growth and relaxation, Pa (independent of
    /// `confining`, so one specimen serves every consolidation stress). The walls stay
    /// fixed below it, so the specimen ends at the target porosity; the stresses of
    /// growth are mostly dynamic (grains pushed at the growth speed) and relax while the
    /// growth pauses above half of it. Only when the target is denser than the grains
    /// can pack (narrow specimens jam early) does a wall stress reach this cap; the
    /// walls then give way to hold it and the porosity reached is reported, above the
    /// target.
    #[serde(default = "default_growth_stress")]
    pub growth_stress: f64,
    /// Grain friction during consolidation (default: the material's). Lower gives a
    /// denser specimen; the material's friction is restored for the shear.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub consolidation_friction: Option<f64>,
    /// Isotropic confining stress sigma'o, Pa.
    pub confining: f64,
    /// Servo gain alpha, (0, 1): the gain G = alpha A / (k Nc dt) follows the wall's
    /// contacts (PFC's form).
    #[serde(default = "half")]
    pub servo_gain: f64,
    /// A constant servo gain G, m/s/Pa, (0, 1], as LIGGGHTS and PFC users write it;
    /// when given it replaces the alpha form (`servo_gain`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub servo_velocity_gain: Option<f64>,
    /// Integral gain kappa of the servo, per step, [0, 0.1]: 0 is PFC's proportional
    /// servo; kappa > 0 removes its steady lag (see `protocol::Servo`).
    #[serde(default)]
    pub servo_integral: f64,
    /// Steps between two servo updates, [1, 10000] (1: every step, PFC). The velocity is
    /// held in between; the gain uses the update period (see `protocol::Servo`).
    #[serde(default = "one")]
    pub servo_interval: u64,
    /// Servo velocity cap, m/s.
    #[serde(default = "default_servo_cap")]
    pub servo_max_velocity: f64,
    /// Consolidation ends when both stresses are within this fraction of the target...
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
    /// ... and the unbalanced force ratio is below this.
    #[serde(default = "default_unbalanced")]
    pub unbalanced: f64,
    /// Target inertial number of the shear, I = rate d sqrt(rho / sigma'o).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertial_number: Option<f64>,
    /// Axial strain rate of the shear, 1/s (instead of `inertial_number`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub strain_rate: Option<f64>,
    /// Final axial strain.
    #[serde(default = "default_axial_strain")]
    pub axial_strain: f64,
    /// Axial strain between two rows of the series during shear.
    #[serde(default = "default_output_strain")]
    pub output_strain: f64,
}

fn one() -> u64 {
    1
}
fn half() -> f64 {
    0.5
}
fn default_growth_stress() -> f64 {
    2.0e7
}
fn default_growth_steps() -> u64 {
    20_000
}
fn default_servo_cap() -> f64 {
    1.0
}
fn default_tolerance() -> f64 {
    0.01
}
fn default_unbalanced() -> f64 {
    0.01
}
fn default_axial_strain() -> f64 {
    0.2
}
fn default_output_strain() -> f64 {
    0.002
}

/// Size distribution of generated particles.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum SizeDistribution {
    /// Uniform in [min, max].
    Uniform,
    /// Gaussian of mean (min + max) / 2, truncated to [min, max].
    #[default]
    Gaussian,
}

/// `[generate]`: random, seeded, non-overlapping placement.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GenerateCfg {
    /// Number of particles.
    pub count: usize,
    /// Material name.
    pub material: String,
    /// Random seed.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Smallest diameter, m.
    pub diameter_min: f64,
    /// Largest diameter, m.
    pub diameter_max: f64,
    /// `gaussian` (default) or `uniform`.
    #[serde(default)]
    pub distribution: SizeDistribution,
    /// Standard deviation of a Gaussian, m. Default (max - min) / 4.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diameter_std: Option<f64>,
    /// Largest initial speed, m/s (random direction, magnitude uniform in [0, speed]).
    #[serde(default)]
    pub speed: f64,
    /// Placement attempts per particle before giving up.
    #[serde(default = "default_attempts")]
    pub max_attempts: usize,
    /// Where to place them.
    pub region: RegionCfg,
}

fn default_seed() -> u64 {
    1
}
fn default_attempts() -> usize {
    100_000
}

/// A region for placement.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(tag = "shape", rename_all = "snake_case", deny_unknown_fields)]
pub enum RegionCfg {
    /// Axis-aligned box.
    Box {
        /// Lower corner, m.
        #[serde(deserialize_with = "exactly3")]
        lo: [f64; 3],
        /// Upper corner, m.
        #[serde(deserialize_with = "exactly3")]
        hi: [f64; 3],
    },
    /// Cylinder along z.
    Cylinder {
        /// Axis point (x, y used), m.
        #[serde(deserialize_with = "exactly3")]
        center: [f64; 3],
        /// Radius, m.
        radius: f64,
        /// Lower end, m.
        z_min: f64,
        /// Upper end, m.
        z_max: f64,
    },
}

/// `[simulation]`: time stepping and output.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SimulationCfg {
    /// Simulated time, s.
    pub duration: f64,
    /// Time step, s. When absent, `dt_factor` times the critical step.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
    /// Safety factor on the critical time step, (0, 1].
    #[serde(default = "default_dt_factor")]
    pub dt_factor: f64,
    /// Which critical step `dt_factor` multiplies: `"estimate"` (per particle, the
    /// default) or `"measured"` (the highest frequency of the contacts and bonds).
    #[serde(default, skip_serializing_if = "CriticalStep::is_estimate")]
    pub critical_step: CriticalStep,
    /// Steps between two rows of `series.csv`.
    #[serde(default = "default_output_interval")]
    pub output_interval: u64,
    /// Gravity, m/s^2.
    #[serde(default)]
    #[serde(deserialize_with = "exactly3")]
    pub gravity: [f64; 3],
    /// Verlet skin, m. Default: 0.025 of the mean particle radius.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub skin: Option<f64>,
}

fn default_dt_factor() -> f64 {
    0.5
}
fn default_output_interval() -> u64 {
    1000
}

/// `[[materials]]`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MaterialCfg {
    /// Unique name.
    pub name: String,
    /// Density, kg/m^3 (ignored for walls).
    #[serde(default = "default_density")]
    pub density: f64,
    /// Normal stiffness, N/m (linear law).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kn: Option<f64>,
    /// Shear stiffness, N/m (linear law). Default: equal to `kn`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ks: Option<f64>,
    /// Coulomb friction coefficient, [0, 10].
    #[serde(default)]
    pub friction: f64,
    /// Young's modulus, Pa (Hertz-Mindlin).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub young: Option<f64>,
    /// Poisson's ratio (Hertz-Mindlin).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poisson: Option<f64>,
}

fn default_density() -> f64 {
    2650.0
}

/// `[[particles]]`: one sphere.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ParticleCfg {
    /// Centre, m.
    #[serde(deserialize_with = "exactly3")]
    pub position: [f64; 3],
    /// Radius, m.
    pub radius: f64,
    /// Material name.
    pub material: String,
    /// Velocity, m/s.
    #[serde(default)]
    #[serde(deserialize_with = "exactly3")]
    pub velocity: [f64; 3],
    /// Angular velocity, rad/s.
    #[serde(default)]
    #[serde(deserialize_with = "exactly3")]
    pub angular_velocity: [f64; 3],
    /// Fixed: moves at its given velocity whatever the forces.
    #[serde(default)]
    pub fixed: bool,
}

/// `[packing]`: particles from a CSV file.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PackingCfg {
    /// Path to the CSV file, relative to the scene file.
    pub file: PathBuf,
    /// Material of rows without a `material` column.
    pub material: String,
}

/// `[[walls]]`: a plane or an inner cylinder.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum WallCfg {
    /// Infinite plane.
    Plane(PlaneCfg),
    /// Cylinder holding particles inside.
    Cylinder(CylinderCfg),
}

/// An infinite plane wall.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PlaneCfg {
    /// Name used in output columns. Default `wall<index>`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// A point on the plane, m.
    #[serde(deserialize_with = "exactly3")]
    pub point: [f64; 3],
    /// Normal pointing towards the particles (normalised on load).
    #[serde(deserialize_with = "exactly3")]
    pub normal: [f64; 3],
    /// Velocity, m/s.
    #[serde(default)]
    #[serde(deserialize_with = "exactly3")]
    pub velocity: [f64; 3],
    /// Material name.
    pub material: String,
}

/// A cylindrical wall, particles inside.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CylinderCfg {
    /// Name used in output columns. Default `wall<index>`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// A point on the axis, m.
    #[serde(deserialize_with = "exactly3")]
    pub center: [f64; 3],
    /// Axis direction (normalised on load).
    #[serde(default = "z_axis")]
    #[serde(deserialize_with = "exactly3")]
    pub axis: [f64; 3],
    /// Radius, m.
    pub radius: f64,
    /// Radial velocity, m/s (positive outwards).
    #[serde(default)]
    pub radial_velocity: f64,
    /// Material name.
    pub material: String,
}

/// A vector of exactly three numbers: a TOML array of another length is an error (serde
/// alone would cut `[0, 0, 0, -9.81]` to its first three).
fn exactly3<'de, D: serde::Deserializer<'de>>(d: D) -> Result<[f64; 3], D::Error> {
    let v: Vec<f64> = serde::Deserialize::deserialize(d)?;
    <[f64; 3]>::try_from(v.as_slice()).map_err(|_| {
        serde::de::Error::custom(format!(
            "a vector is exactly three numbers [x, y, z]; this one has {}",
            v.len()
        ))
    })
}

fn z_axis() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}

/// A scene read from disk, with the directory its relative paths refer to.
#[derive(Clone, Debug)]
pub struct LoadedScene {
    /// The scene.
    pub scene: Scene,
    /// Directory of the scene file (for the packing path).
    pub base_dir: PathBuf,
    /// The text it was read from.
    pub text: String,
    /// The scene file, when read from one (an input a run must never overwrite).
    pub source: Option<PathBuf>,
}

/// The six plane walls of the cube `[lo, hi]^3` (m), normals inward, as scene TOML:
/// `[[walls]]` tables named `xmin`, `xmax`, ..., `zmax`, of `material`.
pub fn box_walls_toml(lo: f64, hi: f64, material: &str) -> String {
    let mut s = String::new();
    for (k, axis) in ["x", "y", "z"].into_iter().enumerate() {
        for (at, inward, end) in [(lo, 1.0, "min"), (hi, -1.0, "max")] {
            let (mut point, mut normal) = ([0.0; 3], [0.0; 3]);
            point[k] = at;
            normal[k] = inward;
            s += &format!(
                "[[walls]]\ntype = \"plane\"\nname = \"{axis}{end}\"\npoint = [{:e}, {:e}, {:e}]\n\
                 normal = [{}, {}, {}]\nmaterial = \"{material}\"\n",
                point[0], point[1], point[2], normal[0], normal[1], normal[2]
            );
        }
    }
    s
}

/// Parse a scene from TOML text; `origin` names the source in errors.
pub fn parse(text: &str, origin: &str) -> Result<Scene, SceneError> {
    let table = toml::from_str::<toml::Table>(text).ok();
    if let Some(t) = &table {
        shape(t, origin)?;
    }
    let scene: Scene = toml::from_str(text).map_err(|e| SceneError::Parse {
        path: origin.to_string(),
        msg: toml_message(text, &e),
    })?;
    validate(&scene)?;
    meaningless(&scene)?;
    Ok(scene)
}

/// The tables of a scene written as arrays of tables or the other way round: serde's
/// own message ("invalid type: map, expected f64") would name neither.
fn shape(t: &toml::Table, origin: &str) -> Result<(), SceneError> {
    const SINGLE: &[&str] = &[
        "simulation",
        "contact",
        "damping",
        "packing",
        "generate",
        "triaxial",
        "hydrate",
        "dissociation",
        "guards",
    ];
    const ARRAYS: &[&str] = &["materials", "particles", "walls"];
    let err = |msg: String| SceneError::Parse {
        path: origin.to_string(),
        msg,
    };
    for (k, v) in t {
        let single = SINGLE.contains(&k.as_str());
        let array = ARRAYS.contains(&k.as_str());
        match v {
            toml::Value::Array(_) if single => {
                return Err(err(format!(
                    "`{k}` is written as an array of tables ([[{k}]]); it is one table: write [{k}]"
                )))
            }
            toml::Value::Table(_) if array => {
                return Err(err(format!(
                    "`{k}` is written as one table ([{k}]); it is a list: write each entry as [[{k}]]"
                )))
            }
            v if single && !v.is_table() => {
                return Err(err(format!("`{k}` = {v}: must be a table, written [{k}]")));
            }
            v if array && !v.as_array().is_some_and(|a| a.iter().all(|x| x.is_table())) => {
                return Err(err(format!("`{k}`: must be a list of tables, each written [[{k}]]")));
            }
            _ => {}
        }
    }
    if let Some(h) = t.get("hydrate").and_then(|h| h.as_table()) {
        if let Some(b) = h.get("bond") {
            if !b.is_table() {
                return Err(err("`hydrate.bond`: must be one table, written [hydrate.bond]".into()));
            }
        }
    }
    Ok(())
}

/// Settings that the rest of the scene makes meaningless, set to other than their
/// defaults (a default left in place is what a canonical TOML writes, so it passes).
fn meaningless(s: &Scene) -> Result<(), SceneError> {
    if let Some(h) = &s.hydrate {
        if h.habit == Habit::Patchy {
            let d = hydrate::distributed_defaults();
            for (k, given, default) in [
                ("diameter", h.diameter, d.diameter),
                ("initial_scale", h.initial_scale, d.initial_scale),
                ("growth_steps", h.growth_steps as f64, d.growth_steps as f64),
                ("relax_steps", h.relax_steps as f64, d.relax_steps as f64),
                ("density_scale", h.density_scale, d.density_scale),
            ] {
                if given != default {
                    return Err(invalid(
                        format!("hydrate.{k}"),
                        given,
                        "absent for patchy hydrate (it places no hydrate particles: its clusters are grains)",
                    ));
                }
            }
            if h.pore_volume != PoreVolume::default() {
                return Err(invalid(
                    "hydrate.pore_volume",
                    format!("{:?}", h.pore_volume).to_lowercase(),
                    "absent for patchy hydrate (its saturation is the fraction of the grains in clusters)",
                ));
            }
        }
    }
    let uniform_std = |name: &str, dist: SizeDistribution, std: Option<f64>| match (dist, std) {
        (SizeDistribution::Uniform, Some(sd)) => Err(invalid(
            format!("{name}.diameter_std"),
            sd,
            "absent for distribution = \"uniform\" (a standard deviation is of the gaussian)",
        )),
        _ => Ok(()),
    };
    if let Some(g) = &s.generate {
        uniform_std("generate", g.distribution, g.diameter_std)?;
    }
    if let Some(t) = &s.triaxial {
        uniform_std("triaxial", t.distribution, t.diameter_std)?;
    }
    crate::solver::registry::check_settings(&s.contact)?;
    let hertz = matches!(s.contact.law, LawName::HertzMindlin | LawName::HertzRolling);
    if hertz && s.contact.stiffness_rule != StiffnessRule::default() {
        return Err(invalid(
            "contact.stiffness_rule",
            format!("{:?}", s.contact.stiffness_rule).to_lowercase(),
            format!(
                "absent with law = \"{}\" (its stiffness follows from young and poisson)",
                s.contact.law.as_str()
            ),
        ));
    }
    Ok(())
}

/// Loud warnings about a valid scene: settings that are accepted but probably not
/// meant (printed on stderr, kept in `summary.json`).
pub fn lint(s: &Scene) -> Vec<String> {
    let mut w = Vec::new();
    let linear = matches!(s.contact.law, LawName::Linear | LawName::LinearRolling);
    for (i, m) in s.materials.iter().enumerate() {
        if linear && (m.young.is_some() || m.poisson.is_some()) {
            w.push(format!(
                "materials[{i}] ({}): young and poisson are ignored by the linear law (it uses kn and ks)",
                m.name
            ));
        }
    }
    if let Some(t) = &s.triaxial {
        if let Some(i) = t.inertial_number.filter(|&i| i > 1e-2) {
            w.push(format!(
                "triaxial.inertial_number = {i}: above 1e-2 the shear is not quasi-static (the study asks for well \
                 below 1e-3)"
            ));
        }
    }
    w
}

/// Read and validate a scene file.
pub fn load(path: &Path) -> Result<LoadedScene, SceneError> {
    let bytes = std::fs::read(path).map_err(|err| SceneError::Io {
        path: path.display().to_string(),
        err,
    })?;
    let text = String::from_utf8(bytes).map_err(|_| SceneError::NotText {
        path: path.display().to_string(),
    })?;
    if text.contains('\0') {
        return Err(SceneError::NotText {
            path: path.display().to_string(),
        });
    }
    let scene = parse(&text, &path.display().to_string())?;
    let base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    Ok(LoadedScene {
        scene,
        base_dir,
        text,
        source: Some(path.to_path_buf()),
    })
}

/// One-line TOML error: message plus line and column.
fn toml_message(text: &str, e: &toml::de::Error) -> String {
    let msg = e.message().replace('\n', " ");
    match e.span() {
        Some(span) => {
            let upto = &text[..span.start.min(text.len())];
            let line = upto.matches('\n').count() + 1;
            let col = upto.len() - upto.rfind('\n').map(|i| i + 1).unwrap_or(0) + 1;
            match field_at(text, line) {
                Some(field) => format!("`{field}`: {msg} (line {line}, column {col})"),
                None => format!("{msg} (line {line}, column {col})"),
            }
        }
        None => msg,
    }
}

/// The field a `key = value` line sets, with its table (`materials[1].kn`), from the
/// table headers above it; `None` when the line is not such a line.
fn field_at(text: &str, line: usize) -> Option<String> {
    let lines: Vec<&str> = text.lines().collect();
    let here = lines.get(line.checked_sub(1)?)?;
    let key = here.split('=').next().filter(|_| here.contains('='))?.trim();
    if key.is_empty() || key.starts_with('[') || key.starts_with('#') {
        return None;
    }
    let mut table = String::new();
    for (k, l) in lines[..line - 1].iter().enumerate().rev() {
        let l = l.trim();
        if let Some(name) = l.strip_prefix("[[").and_then(|s| s.split("]]").next()) {
            let name = name.trim();
            let index = lines[..k]
                .iter()
                .filter(|o| {
                    o.trim()
                        .strip_prefix("[[")
                        .and_then(|s| s.split("]]").next())
                        .map(str::trim)
                        == Some(name)
                })
                .count();
            table = format!("{name}[{index}].");
            break;
        }
        if let Some(name) = l.strip_prefix('[').and_then(|s| s.split(']').next()) {
            table = format!("{}.", name.trim());
            break;
        }
    }
    Some(format!("{table}{key}"))
}

impl Scene {
    /// The `[[materials]]` entry of this name.
    pub fn material(&self, name: &str) -> Option<&MaterialCfg> {
        self.materials.iter().find(|m| m.name == name)
    }

    /// Canonical TOML of the scene (used for hashing and `scene show`).
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_default()
    }
}
