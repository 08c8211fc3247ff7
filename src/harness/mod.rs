//! The verification harness: decks for the reference codes and their runner, the
//! cross-code comparator and sweeps, elementary verification, the stability suite and
//! the paper's matrix, calibration and report.

pub mod compare;
pub mod conformance;
pub mod deck;
pub mod paper;
pub mod stability;
pub mod verify;
