//! # hydem: discrete elements for granular soils and hydrate-bearing sands
//!
//! A native DEM solver (spheres, linear and Hertz-Mindlin contacts with Coulomb
//! friction, rigid walls) and a cross-code verification harness.
//!
//! ```text
//!  scene (TOML) --compile::scene--> Scene --compile::build--> World + law settings
//!        |                                                        |
//!        |                      solver::registry (one match) --> Simulation<L>
//!        |                                                        |
//!  study::run: stages (prepare, consolidate, [hydrate], shear, [dissociate]),
//!              each step (solver::engine): rebuild? -> pair and wall forces -> wall
//!              totals -> bonds -> [servo] -> gather + integrate -> move walls
//!        |
//!  record: series.csv, summary.json, VTK, plots  <-- harness: decks, compare, paper
//! ```
//!
//! Units: SI everywhere inside (m, kg, s, N, Pa, J); conversions happen only at the
//! edges (reports).
//!
//! Layers, lowest first; each imports only those below it (`tests/suite/layers.rs`
//! checks it; `docs/architecture.md` has the picture and the path of one parameter):
//! - [`solver`]: particles and walls as structs of arrays, neighbour detection, the
//!   [`solver::contact::ContactLaw`] trait and its laws, bonds, integration, the
//!   step; reads no file and knows no study;
//! - [`compile`]: scenes (serde, validation naming field and range, presets), packing
//!   files, seeded placement, and the build of an engine from a scene;
//! - [`record`]: the series and its stages, the [`record::code::Code`] of a run, the
//!   analysis of a triaxial test, the CSL, plots, VTK;
//! - [`study`]: the triaxial and hydrate protocols, measurements, the run loop,
//!   checkpoints and the output directory;
//! - [`harness`]: decks for YADE and LIGGGHTS, the comparator, elementary
//!   verification, the conformance and stability suites, the paper's matrix.

pub mod atomic;
pub mod compile;
pub mod harness;
pub mod record;
pub mod solver;
pub mod study;
/// Temporary directories for the unit and integration tests (not part of the API).
#[doc(hidden)]
pub mod testdir;

/// `eprintln!` that never panics: when stderr is closed or full, the line is dropped (a
/// diagnostic has nowhere else to go, and a run must not die of it).
#[macro_export]
macro_rules! note {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($t)*);
    }};
}

/// `eprint!` that never panics (see [`note!`]).
#[macro_export]
macro_rules! note_part {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let mut e = std::io::stderr();
        let _ = write!(e, $($t)*);
        let _ = e.flush();
    }};
}

/// 3-vector of f64 used throughout.
pub type V3 = nalgebra::Vector3<f64>;
