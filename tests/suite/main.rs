//! The integration tests, in one binary: every test binary links the whole crate again,
//! so one binary instead of fifteen saves most of the tests' compile time. Each module
//! is one area; `common` holds the helpers they share.

mod common;

mod bad_scenes;
mod calibrate;
mod cli;
mod compare;
mod decks;
mod determinism;
mod good_scenes;
mod hydrate;
mod layers;
mod paper;
mod plots;
mod readme;
mod reference_codes;
mod regressions;
mod robustness;
mod triaxial;
mod vtk;
