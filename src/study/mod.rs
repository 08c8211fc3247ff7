//! The study's protocols and the run loop: specimen preparation, triaxial
//! consolidation and shear, hydrate placement and dissociation, measurements of the
//! specimen, checkpoints and the output directory.

pub mod measure;
pub mod protocol;
pub mod run;
