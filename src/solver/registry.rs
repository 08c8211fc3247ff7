//! The registry of contact laws: one line per law.
//!
//! `register_laws!` generates [`LawName`] (the values of `contact.law` in a scene) and
//! [`build_engine`], which monomorphises the engine for the chosen law. Dispatch
//! happens once, when the scene is compiled ([`crate::compile::build`]); the step loop
//! has no virtual call per contact.

use crate::solver::contact::{Body, ContactLaw, LawConfig, Material, Stiffness};
use crate::solver::engine::{Engine, Invalid, Simulation, StepRule, World};

macro_rules! register_laws {
    ($( $variant:ident => $ty:ty ),+ $(,)?) => {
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
                $(LawName::$variant => <$ty as ContactLaw>::new(cfg).check_material(m, is_wall)),+
            }
        }

        /// The stiffness of a contact between `a` and `b` under `law` at `overlap` (m),
        /// from the law's own parameters and bound: for controllers (the servo) that
        /// need a contact stiffness before an engine exists.
        pub fn contact_stiffness(law: LawName, cfg: &LawConfig, a: &Body, b: &Body, overlap: f64) -> Stiffness {
            match law {
                $(LawName::$variant => {
                    let l = <$ty as ContactLaw>::new(cfg);
                    l.stiffness_bound(&l.params(a, b), overlap)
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

register_laws! {
    Linear => crate::solver::contact::linear::Linear,
    HertzMindlin => crate::solver::contact::hertz::HertzMindlin,
    LinearRolling => crate::solver::contact::rolling::LinearRolling,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn law_names_match_serde() {
        for law in LawName::ALL {
            let toml = toml::to_string(&std::collections::BTreeMap::from([("law", law)])).unwrap();
            assert_eq!(toml.trim(), format!("law = \"{}\"", law.as_str()));
        }
    }
}
