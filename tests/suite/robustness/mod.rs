//! Robustness: checkpoints and resume, run guards, the parser fuzzer, the stability
//! suite's baseline, the protection of output directories, and one test per class of
//! failure (Reliability II).

mod checkpoint;
mod classes;
mod fuzz_parsers;
mod guards;
mod outdirs;
mod stability;
