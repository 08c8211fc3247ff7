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
        name: "dense-1mpa-small",
        about: "triaxial test, dense (n = 0.402), about 300 grains in D 4 x H 8 mm, 1 MPa",
        toml: include_str!("../../scenes/dense-1mpa-small.toml"),
    },
    Preset {
        name: "loose-1mpa-small",
        about: "triaxial test, loose (n = 0.532), about 240 grains in D 4 x H 8 mm, 1 MPa",
        toml: include_str!("../../scenes/loose-1mpa-small.toml"),
    },
];

/// The scene `hydem run` uses without an argument.
pub const DEFAULT: &str = "dense-1mpa-small";

/// Find a preset by name.
pub fn find(name: &str) -> Option<&'static Preset> {
    PRESETS.iter().find(|p| p.name == name)
}
