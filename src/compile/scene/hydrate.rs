//! `[hydrate]`, `[hydrate.bond]` and `[dissociation]`: hydrate pore habits of the study
//! (paragraphs [7], [8] and [26] of Jung, Santamarina & Soga 2012) and their bonds.

use super::{invalid, range, SceneError};
pub use crate::solver::bond::BondLaw;
use serde::{Deserialize, Serialize};

/// Pore habit of the hydrate.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum Habit {
    /// Small hydrate particles in the pores, bonded to what they touch [7].
    #[default]
    Distributed,
    /// Clusters of contiguous mineral grains bonded together [8].
    Patchy,
}

/// How a patch of patchy hydrate holds its grains together.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum Patches {
    /// Every neighbouring pair in a patch bonded with `[hydrate.bond]` (breakable).
    #[default]
    Bonded,
    /// Each patch one rigid clump (`crate::solver::rigid`): it never breaks, the paper's
    /// "chosen so that clusters never break" taken literally; no `[hydrate.bond]`.
    Rigid,
}

/// Which pore volume the hydrate saturation Sh = Vh / Vv refers to.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum PoreVolume {
    /// The pore volume of the specimen when the hydrate is placed (after consolidation).
    #[default]
    Placement,
    /// The pore volume of the specimen at its prepared porosity (before consolidation):
    /// the paper's count (74,940 particles of 0.22 mm at Sh = 50% and n = 0.532 in the
    /// full cylinder).
    Initial,
}

/// How distributed hydrate forms in the consolidated skeleton (`hydrate.formation`).
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum Formation {
    /// PFC's growth: particles that find no room at full size are placed small and grow
    /// while the walls hold sigma'o with a proportional servo; they push the grains
    /// apart (the specimen opens).
    #[default]
    Push,
    /// The skeleton left as it was: grains and walls held fixed while only the hydrate
    /// is placed and moved (hard-sphere moves, each particle grown to at most its
    /// clearance); particles that do not reach full size are dropped (Sh reached is
    /// reported); then moved to contact, bonded at zero force, released and settled
    /// under the PI servo.
    NoLoad,
    /// `push` slowed down: the growing surfaces move at most at the shear's local
    /// strain rate (growth steps raised to match), PI servo, bonds made only once both
    /// wall stresses are within 1% of sigma'o.
    SlowPush,
}

fn is_push(f: &Formation) -> bool {
    *f == Formation::Push
}

/// `[hydrate.bond]`: the bond installed between touching particles.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BondCfg {
    /// `parallel` (default) or `cohesive`.
    #[serde(default)]
    pub law: BondLaw,
    /// Bond radius as a multiple of the smaller particle radius, (0, 10].
    #[serde(default = "one")]
    pub radius_multiplier: f64,
    /// Normal stiffness per unit area, Pa/m. Give this or `normal_stiffness_total`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal_stiffness: Option<f64>,
    /// Shear stiffness per unit area, Pa/m (default: the normal one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shear_stiffness: Option<f64>,
    /// Normal stiffness of the whole bond at its creation, N/m (kn A): the per-area value
    /// is then this over the bond's area.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal_stiffness_total: Option<f64>,
    /// Shear stiffness of the whole bond at creation, N/m (default: the normal one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shear_stiffness_total: Option<f64>,
    /// Normal (tensile) strength, Pa; `inf` for a bond that never breaks.
    pub normal_strength: f64,
    /// Shear strength, Pa; `inf` for a bond that never breaks.
    pub shear_strength: f64,
}

/// `[hydrate]`: the hydrate placed after consolidation.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct HydrateCfg {
    /// `distributed` (default) or `patchy`.
    #[serde(default)]
    pub habit: Habit,
    /// Hydrate saturation Sh = Vh / Vv, [0, 0.9]. Patchy: the fraction of the grains
    /// (so of the pore volume, at uniform porosity) inside clusters.
    pub saturation: f64,
    /// Random seed of positions (hydrate particles, cluster seeds) and directions.
    #[serde(default = "one_u64")]
    pub seed: u64,
    /// Distributed: the hydrate particles' material.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<String>,
    /// Distributed: hydrate particle diameter, m.
    #[serde(default = "default_diameter")]
    pub diameter: f64,
    /// Distributed: size at placement as a fraction of `diameter`, (0, 1].
    #[serde(default = "tenth")]
    pub initial_scale: f64,
    /// Distributed: steps of the growth of the particles placed at the small size (the
    /// walls hold sigma'o; the growth pauses while a wall stress is 10% above it).
    #[serde(default = "default_growth_steps")]
    pub growth_steps: u64,
    /// Distributed: at most this many steps of relaxation at sigma'o after the growth
    /// (ends earlier when the unbalanced force ratio is below `triaxial.unbalanced`).
    #[serde(default = "default_relax_steps")]
    pub relax_steps: u64,
    /// Distributed: which pore volume Sh refers to.
    #[serde(default)]
    pub pore_volume: PoreVolume,
    /// Distributed: how the hydrate forms (`push`, `no_load`, `slow_push`).
    #[serde(default, skip_serializing_if = "is_push")]
    pub formation: Formation,
    /// Distributed: hydrate density multiplier (mass scaling), [1, 1e6]: raises the
    /// critical time step of the light hydrate particles.
    #[serde(default = "one")]
    pub density_scale: f64,
    /// Patchy: number of clusters.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clusters: Option<usize>,
    /// Gap within which two particles are bonded, as a fraction of the smaller radius,
    /// [0, 1] (0: touching only). Default 0 for distributed hydrate, 0.05 for patches.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bond_gap: Option<f64>,
    /// Patchy: bonded patches (default) or rigid clumps.
    #[serde(default, skip_serializing_if = "is_bonded")]
    pub patches: Patches,
    /// The bond (not with `patches = "rigid"`).
    #[serde(default = "no_bond")]
    pub bond: BondCfg,
}

fn is_bonded(p: &Patches) -> bool {
    *p == Patches::Bonded
}

/// The bond of a `[hydrate]` without `[hydrate.bond]`: no stiffness (refused unless the
/// patches are rigid), unbreakable.
fn no_bond() -> BondCfg {
    BondCfg {
        law: BondLaw::default(),
        radius_multiplier: one(),
        normal_stiffness: None,
        shear_stiffness: None,
        normal_stiffness_total: None,
        shear_stiffness_total: None,
        normal_strength: f64::INFINITY,
        shear_strength: f64::INFINITY,
    }
}

impl HydrateCfg {
    /// The bond gap fraction in effect.
    pub fn gap(&self) -> f64 {
        self.bond_gap.unwrap_or(match self.habit {
            Habit::Distributed => 0.0,
            Habit::Patchy => 0.05,
        })
    }
}

/// Boundary during dissociation.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Boundary {
    /// Constant stresses: the platen and the cylinder servo-held at their stresses at
    /// the start of dissociation.
    Cs,
    /// Zero strain: every wall fixed.
    Zs,
    /// Constant vertical stress (platen servo), zero lateral strain (cylinder fixed).
    K0,
}

/// `[dissociation]`: shear to a deviatoric stress, then shrink the hydrate particles.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DissociationCfg {
    /// `cs`, `zs` or `k0`.
    pub boundary: Boundary,
    /// Deviatoric stress q at which the shear stops and dissociation starts, Pa.
    pub deviatoric: f64,
    /// Simulated time over which the hydrate radii shrink linearly to zero (then the
    /// particles are removed), s.
    #[serde(default = "default_shrink_time")]
    pub duration: f64,
    /// Simulated time after the last hydrate particle is gone, s.
    #[serde(default = "default_settle_time")]
    pub settle: f64,
    /// Deviatoric strain `eps_a - eps_v / 3` accumulated during dissociation that counts
    /// as failure (a runaway); the run then stops, (0, 0.9].
    #[serde(default = "default_failure_strain")]
    pub failure_strain: f64,
}

fn one() -> f64 {
    1.0
}
fn one_u64() -> u64 {
    1
}
fn tenth() -> f64 {
    0.1
}
fn default_diameter() -> f64 {
    0.22e-3
}
fn default_growth_steps() -> u64 {
    100_000
}
fn default_relax_steps() -> u64 {
    20_000
}
fn default_shrink_time() -> f64 {
    1e-3
}
fn default_settle_time() -> f64 {
    3e-3
}
fn default_failure_strain() -> f64 {
    0.15
}

/// The defaults of the distributed-only fields of `[hydrate]`.
pub fn distributed_defaults() -> HydrateCfg {
    HydrateCfg {
        habit: Habit::Distributed,
        saturation: 0.0,
        seed: 1,
        material: None,
        diameter: default_diameter(),
        initial_scale: tenth(),
        growth_steps: default_growth_steps(),
        relax_steps: default_relax_steps(),
        pore_volume: PoreVolume::default(),
        formation: Formation::Push,
        density_scale: one(),
        clusters: None,
        bond_gap: None,
        patches: Patches::Bonded,
        bond: no_bond(),
    }
}

/// Check `[hydrate]` (with the names of the scene's materials) and `[dissociation]`.
pub fn validate(
    h: Option<&HydrateCfg>,
    d: Option<&DissociationCfg>,
    materials: &[&str],
    has_triaxial: bool,
) -> Result<(), SceneError> {
    if let Some(h) = h {
        if !has_triaxial {
            return Err(invalid("hydrate", "present", "only with a [triaxial] section"));
        }
        range("hydrate.saturation", h.saturation, 0.0, 0.9, false, false, "")?;
        match h.habit {
            Habit::Distributed => {
                if h.saturation > 0.6 {
                    return Err(invalid(
                        "hydrate.saturation",
                        h.saturation,
                        "in [0, 0.6] for distributed hydrate: spheres of one size fill at most about 0.64 of a \
                         volume (random close packing), less in pores between grains, so more cannot be placed",
                    ));
                }
                let Some(m) = &h.material else {
                    return Err(invalid(
                        "hydrate.material",
                        "missing",
                        "the hydrate particles' material, for distributed hydrate",
                    ));
                };
                if !materials.contains(&m.as_str()) {
                    return Err(invalid(
                        "hydrate.material",
                        m,
                        format!("one of: {}", materials.join(", ")),
                    ));
                }
                range("hydrate.diameter", h.diameter, 0.0, 1.0, true, false, "m")?;
                range("hydrate.initial_scale", h.initial_scale, 0.0, 1.0, true, false, "")?;
                range("hydrate.density_scale", h.density_scale, 1.0, 1e6, false, false, "")?;
                if h.growth_steps == 0 || h.growth_steps > 100_000_000 {
                    return Err(invalid("hydrate.growth_steps", h.growth_steps, "in [1, 100000000]"));
                }
                if h.relax_steps > 100_000_000 {
                    return Err(invalid("hydrate.relax_steps", h.relax_steps, "in [0, 100000000]"));
                }
                if h.clusters.is_some() {
                    return Err(invalid("hydrate.clusters", "present", "only for habit = \"patchy\""));
                }
                if h.patches != Patches::Bonded {
                    return Err(invalid("hydrate.patches", "\"rigid\"", "only for habit = \"patchy\""));
                }
            }
            Habit::Patchy => {
                match h.clusters {
                    Some(c) if (1..=100_000).contains(&c) => {}
                    Some(c) => return Err(invalid("hydrate.clusters", c, "in [1, 100000]")),
                    None => {
                        return Err(invalid(
                            "hydrate.clusters",
                            "missing",
                            "the number of clusters, for patchy hydrate",
                        ))
                    }
                }
                if h.material.is_some() {
                    return Err(invalid(
                        "hydrate.material",
                        "present",
                        "absent for patchy hydrate (the clusters are mineral grains)",
                    ));
                }
                if h.formation != Formation::Push {
                    return Err(invalid(
                        "hydrate.formation",
                        format!("{:?}", h.formation),
                        "absent for patchy hydrate (its clusters are bonded where the grains lie)",
                    ));
                }
            }
        }
        if let Some(g) = h.bond_gap {
            range("hydrate.bond_gap", g, 0.0, 1.0, false, false, "")?;
        }
        let b = &h.bond;
        if h.patches == Patches::Rigid {
            if *b != no_bond() {
                return Err(invalid(
                    "hydrate.bond",
                    "present",
                    "absent with hydrate.patches = \"rigid\" (a rigid patch has no bonds)",
                ));
            }
            return validate_dissociation(Some(h), d);
        }
        range(
            "hydrate.bond.radius_multiplier",
            b.radius_multiplier,
            0.0,
            10.0,
            true,
            false,
            "",
        )?;
        for (dir, per_area, total) in [
            ("normal", b.normal_stiffness, b.normal_stiffness_total),
            ("shear", b.shear_stiffness, b.shear_stiffness_total),
        ] {
            match (per_area, total) {
                (Some(k), None) => range(
                    &format!("hydrate.bond.{dir}_stiffness"),
                    k,
                    0.0,
                    1e30,
                    true,
                    false,
                    "Pa/m",
                )?,
                (None, Some(k)) => range(
                    &format!("hydrate.bond.{dir}_stiffness_total"),
                    k,
                    0.0,
                    1e15,
                    true,
                    false,
                    "N/m",
                )?,
                (Some(_), Some(_)) => {
                    return Err(invalid(
                        format!("hydrate.bond.{dir}_stiffness_total"),
                        "present",
                        format!("absent when hydrate.bond.{dir}_stiffness is given (one of the two)"),
                    ))
                }
                (None, None) if dir == "shear" => {}
                (None, None) => {
                    return Err(invalid(
                        "hydrate.bond.normal_stiffness",
                        "missing",
                        "given (Pa/m), or normal_stiffness_total (N/m)",
                    ))
                }
            }
        }
        for (field, s) in [
            ("hydrate.bond.normal_strength", b.normal_strength),
            ("hydrate.bond.shear_strength", b.shear_strength),
        ] {
            if s.is_nan() || s <= 0.0 {
                return Err(invalid(field, s, "in (0, inf] Pa"));
            }
        }
    }
    validate_dissociation(h, d)
}

fn validate_dissociation(h: Option<&HydrateCfg>, d: Option<&DissociationCfg>) -> Result<(), SceneError> {
    if let Some(d) = d {
        match h {
            Some(h) if h.habit == Habit::Distributed => {}
            _ => {
                return Err(invalid(
                    "dissociation",
                    "present",
                    "only with distributed hydrate ([hydrate] habit = \"distributed\")",
                ))
            }
        }
        range("dissociation.deviatoric", d.deviatoric, 0.0, 1e10, false, false, "Pa")?;
        range("dissociation.duration", d.duration, 0.0, 10.0, true, false, "s")?;
        range("dissociation.settle", d.settle, 0.0, 10.0, false, false, "s")?;
        range(
            "dissociation.failure_strain",
            d.failure_strain,
            0.0,
            0.9,
            true,
            false,
            "",
        )?;
    }
    Ok(())
}
