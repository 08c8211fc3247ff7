//! The registry of contact laws: one line per law.
//!
//! `register_laws!` generates [`LawName`] (the values of `contact.law` in a scene) and
//! [`build_engine`], which monomorphises the engine for the chosen law. Dispatch
//! happens once, when the scene is compiled; the step loop has no virtual call per
//! contact.

use crate::compile::scene::Scene;
use crate::solver::engine::{Engine, EngineError, Simulation};
use std::path::Path;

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
                match self { $(LawName::$variant => <$ty as crate::solver::contact::ContactLaw>::NAME),+ }
            }
        }

        /// Compile a scene into an engine monomorphised for its contact law.
        pub fn build_engine(scene: &Scene, base_dir: &Path) -> Result<Box<dyn Engine>, EngineError> {
            match scene.contact.law {
                $(LawName::$variant => Ok(Box::new(Simulation::<$ty>::from_scene(scene, base_dir)?))),+
            }
        }

        /// An engine of the scene's law holding a saved state (`Engine::save_state`).
        pub fn restore_engine(scene: &Scene, state: &[u8]) -> Result<Box<dyn Engine>, String> {
            match scene.contact.law {
                $(LawName::$variant => Ok(Box::new(Simulation::<$ty>::restore(scene, state)?))),+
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
