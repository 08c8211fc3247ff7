//! The solver: particles, walls and bonds as structs of arrays, neighbour detection,
//! contact laws behind one trait, bonds, integration and the step. It reads no file
//! and knows no study; everything above it ([`crate::compile`], [`crate::study`])
//! passes it plain data.

pub mod bond;
pub mod contact;
pub mod detect;
pub mod engine;
pub mod guard;
pub mod integrate;
pub mod registry;
pub mod rigid;
pub mod rng;
pub mod team;
pub mod world;
