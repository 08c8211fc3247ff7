//! # hydem: discrete elements for granular soils and hydrate-bearing sands
//!
//! A native DEM solver (spheres, linear and Hertz-Mindlin contacts with Coulomb
//! friction, rigid walls) and a cross-code verification harness.
//!
//! ```text
//!  scene (TOML) --validate--> Scene --compile--> Engine (monomorphised per law)
//!                                                   |
//!    step: rebuild? -> pair forces -> gather -> walls -> [control] -> integrate
//!                                                   |
//!                               run: series.csv (incremental), summary.json
//! ```
//!
//! Units: SI everywhere inside (m, kg, s, N, Pa, J); conversions happen only at the
//! edges (reports).
//!
//! Modules:
//! - [`scene`]: serde structs, validation naming field and range, presets;
//! - [`world`]: particles as structs of arrays, walls, seeded placement;
//! - [`detect`]: cell grid with a Verlet skin;
//! - [`contact`]: geometry, the [`contact::ContactLaw`] trait, laws, conformance suite;
//! - [`integrate`]: leapfrog with Cundall local damping;
//! - [`engine`]: the step pipeline and its state;
//! - [`run`]: the run loop and output files; [`io`]: file formats;
//! - [`verify`]: elementary tests against analytical answers.

pub mod compile;
pub mod harness;
pub mod record;
pub mod solver;
pub mod study;

/// 3-vector of f64 used throughout.
pub type V3 = nalgebra::Vector3<f64>;
