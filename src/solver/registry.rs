//! The registry of contact laws: one line per law, naming the settings the law
//! declares (`ContactLaw::SETTINGS`) in braces. `settings { .. }` lists every such
//! setting once: the `[contact]` keys, shared by the laws that read them (the two
//! rolling laws read `rolling_friction`).
//!
//! `register_laws!` generates [`LawName`] (the values of `contact.law` in a scene),
//! [`ContactCfg`] (the scene's `[contact]` table, with every law's settings, unknown
//! keys refused), and [`build_engine`], which monomorphises the engine for the chosen
//! law. Dispatch happens once, when the scene is compiled ([`crate::compile::build`]);
//! the step loop has no virtual call per contact.

use crate::solver::contact::settings::StiffnessRule;
use crate::solver::contact::{Body, ContactLaw, LawConfig, Material, Setting, ShearRotation, Stiffness};
use crate::solver::engine::{invalid, Engine, Invalid, Simulation, StepRule, World};

macro_rules! register_laws {
    (settings { $($key:ident),* $(,)? }, $( $variant:ident => $ty:ty $({ $($setting:ident),* })? ),+ $(,)?) => {
        /// Contact laws selectable with `contact.law` in a scene file.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
        #[serde(rename_all = "snake_case")]
        pub enum LawName {
            #[default]
            $($variant),+
        }

        impl LawName {
            /// Every registered law.
            pub const ALL: &'static [LawName] = &[$(LawName::$variant),+];
            /// The law's name as written in scene files.
            pub fn as_str(self) -> &'static str {
                match self { $(LawName::$variant => <$ty as ContactLaw>::NAME),+ }
            }
            /// The settings the law declares.
            pub fn settings(self) -> &'static [Setting] {
                match self { $(LawName::$variant => <$ty as ContactLaw>::SETTINGS),+ }
            }
        }

        /// `[contact]`: the law, how stiffnesses are read, how the tangential spring
        /// rotates, and the settings the laws declare (each given only with its law).
        #[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct ContactCfg {
            /// Contact law: `linear`, `hertz_mindlin` or `linear_rolling`.
            #[serde(default)]
            pub law: LawName,
            /// `ball` (series rule) or `contact` (value used as is).
            #[serde(default)]
            pub stiffness_rule: StiffnessRule,
            /// `rotate` (PFC, YADE) or `project` (LIGGGHTS).
            #[serde(default)]
            pub shear_rotation: ShearRotation,
            $(
                /// A setting declared by a law (its `SETTINGS`: range, meaning).
                #[serde(default, skip_serializing_if = "Option::is_none")]
                pub $key: Option<f64>,
            )*
        }

        impl ContactCfg {
            /// Every law setting given, as (name, value), in the registry's order.
            pub fn settings_given(&self) -> Vec<(&'static str, f64)> {
                let mut out = Vec::new();
                $(
                    if let Some(v) = self.$key {
                        out.push((stringify!($key), v));
                    }
                )*
                out
            }

            /// The names the registry lines give, per law.
            #[cfg(test)]
            fn registered(law: LawName) -> &'static [&'static str] {
                // A name on a law's line that `settings { .. }` lacks does not compile.
                let _names_are_keys = |c: &ContactCfg| { $($($(let _ = c.$setting;)*)?)+ };
                match law { $(LawName::$variant => &[$($(stringify!($setting)),*)?]),+ }
            }
        }

        /// The engine of `law` around `world`, monomorphised for that law.
        pub fn build_engine(law: LawName, cfg: &LawConfig, world: World, rule: StepRule) -> Result<Box<dyn Engine>, Invalid> {
            match law {
                $(LawName::$variant => Ok(Box::new(Simulation::<$ty>::new(<$ty as ContactLaw>::new(cfg), world, rule)?))),+
            }
        }

        /// Check `m` against the needs of `law` (`is_wall`: a wall's material); errors
        /// name the field (relative to the material) and the allowed range.
        pub fn check_material(law: LawName, cfg: &LawConfig, m: &Material, is_wall: bool) -> Result<(), (&'static str, f64, &'static str)> {
            match law {
                $(LawName::$variant => <$ty as ContactLaw>::new(cfg).props(m, is_wall).map(|_| ())),+
            }
        }

        /// The stiffness of a contact between `a` and `b` under `law` at `overlap` (m),
        /// from the law's own parameters and bound: for controllers (the servo) that
        /// need a contact stiffness before an engine exists. Check the materials first
        /// ([`check_material`]): one the law cannot read counts as its default.
        pub fn contact_stiffness(law: LawName, cfg: &LawConfig, a: &Side, b: &Side, overlap: f64) -> Stiffness {
            match law {
                $(LawName::$variant => {
                    let l = <$ty as ContactLaw>::new(cfg);
                    let (pa, pb) = (
                        l.props(a.material, false).unwrap_or_default(),
                        l.props(b.material, b.radius.is_infinite()).unwrap_or_default(),
                    );
                    let ba = Body { material: a.material, props: &pa, radius: a.radius, mass: a.mass };
                    let bb = Body { material: b.material, props: &pb, radius: b.radius, mass: b.mass };
                    l.stiffness_bound(&l.params(&ba, &bb), overlap)
                }),+
            }
        }

        /// An engine of `law` holding a saved state (`Engine::save_state`).
        pub fn restore_engine(law: LawName, cfg: &LawConfig, rule: StepRule, state: &[u8]) -> Result<Box<dyn Engine>, String> {
            match law {
                $(LawName::$variant => Ok(Box::new(Simulation::<$ty>::restore(<$ty as ContactLaw>::new(cfg), rule, state)?))),+
            }
        }
    };
}

/// One side of a contact for [`contact_stiffness`]: a material, a radius (m) and a
/// mass (kg); a wall has both infinite.
#[derive(Clone, Copy, Debug)]
pub struct Side<'a> {
    /// The material.
    pub material: &'a Material,
    /// Radius, m.
    pub radius: f64,
    /// Mass, kg.
    pub mass: f64,
}

/// Check the law settings of `c`: each setting of its law in range (and given, when
/// required), no setting of another law given. Errors name the field as
/// `contact.<name>`.
pub fn check_settings(c: &ContactCfg) -> Result<(), Invalid> {
    let own = c.law.settings();
    let given_all = c.settings_given();
    for s in own {
        let given = given_all.iter().find(|(n, _)| *n == s.name).map(|&(_, v)| v);
        match given {
            None if s.required => {
                return Err(invalid(
                    format!("contact.{}", s.name),
                    "absent",
                    format!(
                        "a number in [{}, {}] with law = \"{}\" ({})",
                        s.min,
                        s.max,
                        c.law.as_str(),
                        s.what
                    ),
                ))
            }
            Some(v) if !(s.min..=s.max).contains(&v) => {
                return Err(invalid(
                    format!("contact.{}", s.name),
                    v,
                    format!("in [{}, {}]", s.min, s.max),
                ))
            }
            _ => {}
        }
    }
    for (name, v) in given_all {
        if !own.iter().any(|s| s.name == name) {
            let owners: Vec<&str> = LawName::ALL
                .iter()
                .filter(|l| l.settings().iter().any(|s| s.name == name))
                .map(|l| l.as_str())
                .collect();
            return Err(invalid(
                format!("contact.{name}"),
                v,
                format!(
                    "absent with law = \"{}\" (a setting of {})",
                    c.law.as_str(),
                    owners.join(", ")
                ),
            ));
        }
    }
    Ok(())
}

register_laws! {
    settings { rolling_friction },
    Linear => crate::solver::contact::linear::Linear,
    HertzMindlin => crate::solver::contact::hertz::HertzMindlin,
    LinearRolling => crate::solver::contact::rolling::LinearRolling { rolling_friction },
    HertzRolling => crate::solver::contact::hertz_rolling::HertzRolling { rolling_friction },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn registry_lines_name_the_settings_their_laws_declare() {
        for &law in LawName::ALL {
            let declared: Vec<&str> = law.settings().iter().map(|s| s.name).collect();
            assert_eq!(ContactCfg::registered(law), &declared[..], "{}", law.as_str());
        }
    }

    #[test]
    fn law_names_match_serde() {
        for law in LawName::ALL {
            let toml = toml::to_string(&std::collections::BTreeMap::from([("law", law)])).unwrap();
            assert_eq!(toml.trim(), format!("law = \"{}\"", law.as_str()));
        }
    }
}
