//! From a scene to a built engine: the scene schema (TOML, validation, presets), the
//! packing files (the only place that reads them), seeded placement, and the build of
//! the solver's world from a scene.

pub mod build;
pub mod generate;
pub mod packing;
pub mod scene;
