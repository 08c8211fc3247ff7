//! Files: packing CSV, the incremental `series.csv`, `summary.json`.

pub mod packing;
pub mod series;
pub mod vtk;
