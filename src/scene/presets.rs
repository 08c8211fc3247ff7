//! Embedded scenes, addressable by name.

/// An embedded scene: name, one-line description, TOML text.
pub struct Preset {
    /// Name, as given to `hydem run NAME`.
    pub name: &'static str,
    /// One line.
    pub about: &'static str,
    /// The TOML.
    pub toml: &'static str,
}

/// All embedded presets.
pub const PRESETS: &[Preset] = &[
    Preset {
        name: "settle-small",
        about: "500 sand grains settling under gravity in a cylinder with a bottom platen (0.05 s)",
        toml: include_str!("../../scenes/settle-small.toml"),
    },
    Preset {
        name: "dense-100kpa",
        about: "triaxial test, dense (n = 0.402 before consolidation), D 10 x H 20 mm (full size), 100 kPa",
        toml: include_str!("../../scenes/dense-100kpa.toml"),
    },
    Preset {
        name: "dense-100kpa-small",
        about: "triaxial test, dense (n = 0.402 before consolidation), D 4 x H 8 mm (a few hundred grains), 100 kPa",
        toml: include_str!("../../scenes/dense-100kpa-small.toml"),
    },
    Preset {
        name: "dense-500kpa",
        about: "triaxial test, dense (n = 0.402 before consolidation), D 10 x H 20 mm (full size), 500 kPa",
        toml: include_str!("../../scenes/dense-500kpa.toml"),
    },
    Preset {
        name: "dense-500kpa-small",
        about: "triaxial test, dense (n = 0.402 before consolidation), D 4 x H 8 mm (a few hundred grains), 500 kPa",
        toml: include_str!("../../scenes/dense-500kpa-small.toml"),
    },
    Preset {
        name: "dense-1mpa",
        about: "triaxial test, dense (n = 0.402 before consolidation), D 10 x H 20 mm (full size), 1 MPa",
        toml: include_str!("../../scenes/dense-1mpa.toml"),
    },
    Preset {
        name: "dense-1mpa-small",
        about: "triaxial test, dense (n = 0.402 before consolidation), D 4 x H 8 mm (a few hundred grains), 1 MPa",
        toml: include_str!("../../scenes/dense-1mpa-small.toml"),
    },
    Preset {
        name: "loose-100kpa",
        about: "triaxial test, loose (n = 0.532 before consolidation), D 10 x H 20 mm (full size), 100 kPa",
        toml: include_str!("../../scenes/loose-100kpa.toml"),
    },
    Preset {
        name: "loose-100kpa-small",
        about: "triaxial test, loose (n = 0.532 before consolidation), D 4 x H 8 mm (a few hundred grains), 100 kPa",
        toml: include_str!("../../scenes/loose-100kpa-small.toml"),
    },
    Preset {
        name: "loose-500kpa",
        about: "triaxial test, loose (n = 0.532 before consolidation), D 10 x H 20 mm (full size), 500 kPa",
        toml: include_str!("../../scenes/loose-500kpa.toml"),
    },
    Preset {
        name: "loose-500kpa-small",
        about: "triaxial test, loose (n = 0.532 before consolidation), D 4 x H 8 mm (a few hundred grains), 500 kPa",
        toml: include_str!("../../scenes/loose-500kpa-small.toml"),
    },
    Preset {
        name: "loose-1mpa",
        about: "triaxial test, loose (n = 0.532 before consolidation), D 10 x H 20 mm (full size), 1 MPa",
        toml: include_str!("../../scenes/loose-1mpa.toml"),
    },
    Preset {
        name: "loose-1mpa-small",
        about: "triaxial test, loose (n = 0.532 before consolidation), D 4 x H 8 mm (a few hundred grains), 1 MPa",
        toml: include_str!("../../scenes/loose-1mpa-small.toml"),
    },
    Preset {
        name: "dense-1mpa-small-xc",
        about:
            "dense-1mpa-small with viscous damping per unit mass and servo every 2 steps: runs in YADE and LIGGGHTS too",
        toml: include_str!("../../scenes/dense-1mpa-small-xc.toml"),
    },
    Preset {
        name: "loose-1mpa-small-xc",
        about:
            "loose-1mpa-small with viscous damping per unit mass and servo every 2 steps: runs in YADE and LIGGGHTS too",
        toml: include_str!("../../scenes/loose-1mpa-small-xc.toml"),
    },
];

/// The scene `hydem run` uses without an argument.
pub const DEFAULT: &str = "dense-1mpa-small";

/// Find a preset by name.
pub fn find(name: &str) -> Option<&'static Preset> {
    PRESETS.iter().find(|p| p.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_parses_and_compiles() {
        assert!(find(DEFAULT).is_some());
        for p in PRESETS {
            let s = crate::scene::parse(p.toml, p.name).unwrap_or_else(|e| panic!("{}: {e}", p.name));
            assert_eq!(s.name.as_deref(), Some(p.name), "preset name inside the TOML");
            let built = match &s.triaxial {
                Some(t) => crate::protocol::build(&s, t).map(|b| b.0),
                None => crate::contact::registry::build_engine(&s, std::path::Path::new(".")),
            };
            let e = built.unwrap_or_else(|e| panic!("{}: {e}", p.name));
            assert!(!e.world().particles.is_empty());
        }
    }
}
