//! What a run leaves: the incremental series, VTK snapshots, the analysis of a
//! triaxial test read from its rows, the critical state line over runs, and plots.

pub mod analysis;
pub mod clock;
pub mod code;
pub mod csl;
pub mod hydrated;
pub mod json;
pub mod metric;
pub mod plot;
pub mod series;
pub mod summary;
pub mod vtk;
