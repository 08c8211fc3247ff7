//! Robustness tests in one binary (one link instead of four): checkpoints and resume,
//! run guards, the parser fuzzer, and the stability suite's baseline.

#[path = "../common/mod.rs"]
mod common;

mod checkpoint;
mod fuzz_parsers;
mod guards;
mod stability;
