//! `summary.json` as every reader sees it: compare, csl, the paper report and the
//! plots read a run's record through [`RunSummary`], never by key strings.
//!
//! The record is written by the types below ([`Summary`] of any run,
//! [`TriaxialSummary`] of a triaxial run, [`ReferenceSummary`] of a reference code's
//! converted run); [`RunSummary`] holds the keys they share, each optional, since a
//! record of another kind or of an older version lacks some. The metrics and the dissociation figures are read by their writers'
//! own types ([`TestMetrics`], [`DissociationSummary`]). JSON has no NaN: serde writes
//! it as `null`, and [`crate::record::json::num`] reads `null` back as NaN.

use crate::record::analysis::TestMetrics;
use crate::record::code::Code;
use serde::{Deserialize, Deserializer};
use std::path::{Path, PathBuf};

/// Why a run's `summary.json` could not be read.
#[derive(Debug, thiserror::Error)]
pub enum SummaryError {
    /// The file could not be read.
    #[error("cannot read {}: {err}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// OS error.
        err: std::io::Error,
    },
    /// The file is not a JSON object of the record's shape.
    #[error("{}: {msg}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// What serde found.
        msg: String,
    },
}

/// The shared keys of a run's `summary.json`.
#[derive(Clone, Debug, Default, Deserialize)]
pub struct RunSummary {
    /// The code that ran it (`yade`, `liggghts`); absent for the Rust solver.
    pub code: Option<String>,
    /// The reference code's version line.
    pub code_version: Option<String>,
    /// hydem's version (Rust runs).
    pub version: Option<String>,
    /// Scene name.
    pub scene: Option<String>,
    /// SHA-256 of the scene (and packing file).
    pub scene_hash: Option<String>,
    /// Number of particles.
    pub particles: Option<usize>,
    /// Time step, s.
    pub dt: Option<f64>,
    /// Steps run.
    pub steps: Option<u64>,
    /// Wall time, s.
    pub wall_time_s: Option<f64>,
    /// Axial strain rate of the shear, 1/s.
    pub strain_rate: Option<f64>,
    /// Inertial number of the shear (Rust runs).
    pub inertial_number: Option<f64>,
    /// Porosity after consolidation (whole specimen).
    pub porosity_consolidated: Option<f64>,
    /// Porosity after consolidation inside the interior region.
    pub porosity_interior_consolidated: Option<f64>,
    /// Critical-state void ratio inside the interior region.
    pub e_cs_interior: Option<f64>,
    /// Largest overlap over the smaller radius at any guard check (triaxial runs).
    pub max_overlap: Option<f64>,
    /// Metrics of the shear curve: `None` when the key is absent (not a triaxial
    /// run), `Some(None)` when it is null (see `metrics_error`).
    #[serde(default, deserialize_with = "present")]
    pub metrics: Option<Option<TestMetrics>>,
    /// Why `metrics` is null.
    pub metrics_error: Option<String>,
    /// The dissociation stage, if the run had one.
    pub dissociation: Option<DissociationSummary>,
    /// The hydrate placed, if any (a hydrate run; a reference run from a hydrated start
    /// point has it too).
    pub hydrate: Option<HydrateSummary>,
}

impl RunSummary {
    /// `dir/summary.json`.
    pub fn read(dir: &Path) -> Result<RunSummary, SummaryError> {
        let path = dir.join("summary.json");
        let text = std::fs::read_to_string(&path).map_err(|err| SummaryError::Read {
            path: path.clone(),
            err,
        })?;
        RunSummary::parse(&text).map_err(|msg| SummaryError::Json { path, msg })
    }

    /// A record from its JSON text.
    pub fn parse(text: &str) -> Result<RunSummary, String> {
        serde_json::from_str(text).map_err(|e| e.to_string())
    }

    /// The code that ran it: `code` parsed, the Rust solver when absent; `Err` with
    /// the unknown name.
    pub fn code(&self) -> Result<Code, String> {
        match &self.code {
            None => Ok(Code::Rust),
            Some(c) => Code::parse(c).ok_or_else(|| c.clone()),
        }
    }

    /// The metrics, when present and not null.
    pub fn metrics(&self) -> Option<&TestMetrics> {
        self.metrics.as_ref()?.as_ref()
    }
}

// ---------------------------------------------------------------- the writers' types

/// What `summary.json` holds.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Summary {
    /// hydem version.
    pub version: String,
    /// Scene name.
    pub scene: String,
    /// SHA-256 of the canonical scene TOML and of the packing file, if any.
    pub scene_hash: String,
    /// Contact law.
    pub law: String,
    /// Steps run.
    pub steps: u64,
    /// Time step, s.
    pub dt: f64,
    /// Critical time step estimate, s.
    pub dt_critical: f64,
    /// Simulated time, s.
    pub time: f64,
    /// Number of particles.
    pub particles: usize,
    /// Touching particle-particle contacts at the end.
    pub contacts: usize,
    /// Touching particle-wall contacts at the end.
    pub wall_contacts: usize,
    /// Neighbour-list rebuilds.
    pub neighbour_rebuilds: u64,
    /// Worker threads.
    pub threads: usize,
    /// Wall-clock time of the step loop, s.
    pub wall_time_s: f64,
    /// particles x steps / wall time.
    pub particle_steps_per_s: f64,
    /// Bytes held by particles, contacts and neighbour structures at the end.
    pub memory_bytes: usize,
    /// memory_bytes / particles.
    pub bytes_per_particle: f64,
    /// Energies at the end, J.
    pub energies: crate::solver::engine::Energies,
    /// Warnings of the run (also printed on stderr as they arose): settings accepted
    /// but probably not meant, targets missed.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}

/// What a triaxial run adds to `summary.json`.
#[derive(Clone, Debug, serde::Serialize)]
pub struct TriaxialSummary {
    /// The run's general figures (the same keys as a plain run's summary).
    #[serde(flatten)]
    pub run: Summary,
    /// Porosity at the end of preparation (whole specimen).
    pub porosity_prepared: f64,
    /// Steps the growth paused for the grains to rearrange (wall stress above half
    /// the cap); equal to `growth_steps` when the packing jammed.
    pub growth_held_steps: u64,
    /// Height and radius of the prepared specimen (the walls of `prepared.csv`), m.
    pub prepared_walls: [f64; 2],
    /// Porosity after consolidation (whole specimen).
    pub porosity_consolidated: f64,
    /// Porosity after consolidation inside a cylinder two mean diameters clear of the
    /// walls and platens (NaN when the specimen cannot hold one): PFC's measurement
    /// region, the reading of the paper's porosities.
    pub porosity_interior_consolidated: f64,
    /// Axial and radial stress at the end of consolidation, Pa.
    pub consolidated_stresses: [f64; 2],
    /// Steps of each stage: preparation, consolidation, shear.
    pub stage_steps: [u64; 3],
    /// Wall-clock seconds of each stage: preparation, consolidation, shear (0 for a
    /// stage the run did not do; the hydrate stage between consolidation and shear is
    /// in none of them). Over resumes, the time of the runs that did the stage.
    pub stage_wall_s: [f64; 3],
    /// Largest overlap over the smaller radius at any guard check of the run (every
    /// row, and every 200 steps of consolidation): the overlap guard's quantity, whose
    /// limit is `guards.overlap`.
    pub max_overlap: f64,
    /// Axial strain rate of the shear, 1/s.
    pub strain_rate: f64,
    /// Inertial number of the shear, rate d_mean sqrt(rho / sigma'o).
    pub inertial_number: f64,
    /// Critical-state void ratio inside the interior region (mean of the series'
    /// `void_ratio_interior` over the metrics' critical-state window; NaN when the
    /// specimen holds no interior region). `metrics.e_cs` is the whole specimen's.
    pub e_cs_interior: f64,
    /// Metrics of the shear curve.
    pub metrics: Option<TestMetrics>,
    /// Why the metrics could not be computed, if so.
    pub metrics_error: Option<String>,
    /// The hydrate placed after consolidation, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hydrate: Option<HydrateSummary>,
    /// Bond counts at the end, if there were bonds.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bonds: Option<BondCounts>,
    /// The dissociation stage, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dissociation: Option<DissociationSummary>,
}

/// Bonds at the end of a run.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BondCounts {
    /// Bonds made.
    pub made: usize,
    /// Still intact.
    pub intact: usize,
    /// Broken in tension and in shear.
    pub broken: [usize; 2],
    /// Removed with a dissolved hydrate particle.
    pub removed: usize,
}

/// What the placement did, for `summary.json`.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct HydrateSummary {
    /// `distributed` or `patchy`.
    pub habit: String,
    /// Target saturation Sh.
    pub saturation: f64,
    /// Pore volume Sh refers to, m^3.
    pub pore_volume: f64,
    /// Which one (`placement` or `initial`).
    pub pore_volume_reading: String,
    /// Hydrate particles placed (distributed).
    pub particles: usize,
    /// Hydrate particles moved to touch something after the growth.
    pub moved: usize,
    /// Hydrate particles that found nothing to touch (left free).
    pub free: usize,
    /// Bonds made: hydrate-mineral, hydrate-hydrate, mineral-mineral (patches).
    pub bonds: [usize; 3],
    /// Cluster sizes (patchy).
    pub cluster_sizes: Vec<usize>,
    /// Fraction of the grains in clusters (patchy Sh reached).
    pub cluster_fraction: f64,
    /// Hydrate saturation reached (Vh over the pore volume at the end of the stage),
    /// distributed.
    pub saturation_reached: f64,
    /// Hydrate density multiplier.
    pub density_scale: f64,
    /// Time step before and after the hydrate, s.
    pub dt: [f64; 2],
    /// Steps of relaxation at sigma'o after the growth.
    pub steps: u64,
    /// Hydrate particles that found no room at full size and grew from the small size.
    pub grown: usize,
    /// Steps the growth held while a wall stress was over 1.1 sigma'o (the walls making
    /// room); at most `hydrate.growth_steps`, after which the growth goes on regardless.
    #[serde(default)]
    pub growth_held: u64,
    /// Growth steps of the particles placed small (`hydrate.growth_steps`, raised by
    /// the slow push to its rate limit); 0 in records older than it.
    #[serde(default)]
    pub growth_steps: u64,
    /// Largest wall stress (axial or radial) during the growth, Pa.
    #[serde(default)]
    pub growth_peak_stress: f64,
    /// What the formation did to the specimen (absent in records older than it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub formation: Option<FormationRecord>,
}

/// The specimen at one end of the hydrate stage.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FormationState {
    /// Specimen height and radius (between the walls), m.
    pub height: f64,
    pub radius: f64,
    /// Axial and radial wall stresses, Pa.
    pub sigma_a: f64,
    pub sigma_r: f64,
    /// Grain-grain contacts per grain (hydrate contacts and bonds not counted).
    pub grain_coordination: f64,
    /// Mean magnitude of the grain-grain contact forces, N.
    pub grain_contact_force: f64,
    /// Share of the mean stress (Love-Weber) carried by bonds and by contacts with a
    /// hydrate particle.
    pub hydrate_share: f64,
}

/// What a hydrate formation did, between the consolidated specimen and the specimen the
/// shear starts from.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FormationRecord {
    /// `push`, `no_load`, `slow_push` (distributed) or `in_place` (patchy).
    pub formation: String,
    pub before: FormationState,
    pub after: FormationState,
    /// Axial strain over the stage, compression positive: 1 - H_after / H_before.
    pub axial_strain: f64,
    /// Volumetric strain over the stage, compression positive: 1 - V_after / V_before.
    pub volumetric_strain: f64,
    /// Deviatoric stress the shear starts from over sigma'o: (sigma_a - sigma_r) / sigma'o.
    pub q0_over_confining: f64,
    /// Saturation asked for (`hydrate.saturation`, against `hydrate.pore_volume`).
    pub saturation_asked: f64,
    /// Hydrate volume over the pore volume when it was placed (after consolidation).
    pub saturation_placement: f64,
    /// Hydrate volume over the pore volume of the prepared specimen (before
    /// consolidation).
    pub saturation_initial: f64,
    /// Every particle asked for was placed.
    pub fits: bool,
    /// Hard-sphere sweeps of the no-load placement (0 for the others).
    pub sweeps: u32,
    /// Bonds were made only once both wall stresses were within 1% of sigma'o (slow
    /// push and no-load: whether that was reached within `hydrate.relax_steps`).
    pub settled: bool,
}

/// `summary.json` of a reference run: the keys a Rust run's summary shares.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ReferenceSummary {
    /// `yade` or `liggghts`.
    pub code: String,
    /// The code's version line, if found.
    pub code_version: Option<String>,
    /// Scene name and hash (of the Rust scene the deck came from).
    pub scene: String,
    /// SHA-256 of the scene.
    pub scene_hash: String,
    /// Grains.
    pub particles: usize,
    /// Time step, s.
    pub dt: f64,
    /// Steps run (consolidation and shear).
    pub steps: u64,
    /// Wall time of the subprocess, s.
    pub wall_time_s: f64,
    /// Particle-steps per second of wall time.
    pub particle_steps_per_s: f64,
    /// Porosity of the prepared specimen (from the Rust preparation).
    pub porosity_prepared: f64,
    /// Porosity after consolidation.
    pub porosity_consolidated: f64,
    /// Axial and radial stress at the end of consolidation, Pa.
    pub consolidated_stresses: [f64; 2],
    /// Steps of each stage: preparation (0: done by the Rust solver), consolidation, shear.
    pub stage_steps: [u64; 3],
    /// Axial strain rate of the shear, 1/s.
    pub strain_rate: f64,
    /// Metrics of the shear curve (`analysis::metrics`), or null with the reason.
    pub metrics: Option<TestMetrics>,
    /// Why `metrics` is null.
    pub metrics_error: Option<String>,
    /// The hydrate of the start point, for a deck from a hydrated start point.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hydrate: Option<HydrateSummary>,
    /// The dissociation stage, for a deck with one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dissociation: Option<DissociationSummary>,
}

/// What happened during dissociation (`summary.json`'s `dissociation`), written and
/// read by this type.
#[derive(Clone, Debug, PartialEq, serde::Serialize, Deserialize)]
pub struct DissociationSummary {
    /// `cs`, `zs` or `k0`.
    pub boundary: crate::compile::scene::Boundary,
    /// Deviatoric stress asked for and reached at the start, Pa.
    #[serde(deserialize_with = "crate::record::json::nums")]
    pub deviatoric: [f64; 2],
    /// Time over which the hydrate shrinks, s (`dissociation.duration`; NaN in older
    /// records).
    #[serde(default = "crate::record::json::nan", deserialize_with = "crate::record::json::num")]
    pub duration: f64,
    /// Axial and radial stress at the start and at the end, Pa.
    #[serde(deserialize_with = "crate::record::json::nums2")]
    pub stresses: [[f64; 2]; 2],
    /// Axial and volumetric strain (from the start of the shear) at the start and end.
    #[serde(deserialize_with = "crate::record::json::nums2")]
    pub strains: [[f64; 2]; 2],
    /// Mineral void ratio at the start and at the end.
    #[serde(deserialize_with = "crate::record::json::nums")]
    pub void_ratio: [f64; 2],
    /// Whether the deviatoric strain ran away (more than `failure_strain`): failure.
    pub failed: bool,
    /// Steps of the stage.
    pub steps: u64,
}

/// A key that is present: `Some(value)`, the value itself possibly `None` (null).
fn present<'de, D: Deserializer<'de>, T: Deserialize<'de>>(d: D) -> Result<Option<Option<T>>, D::Error> {
    Ok(Some(Option::<T>::deserialize(d)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nan_goes_out_as_null_and_comes_back_as_nan() {
        let m = TestMetrics {
            peak_q: 1.5e6,
            e50: f64::NAN,
            ..TestMetrics::default()
        };
        let text = serde_json::to_string(&m).unwrap();
        assert!(text.contains("\"e50\":null"), "{text}");
        let back: TestMetrics = serde_json::from_str(&text).unwrap();
        assert!(back.e50.is_nan() && back.peak_q == m.peak_q);
    }

    #[test]
    fn absent_null_and_present_metrics_are_told_apart() {
        let none = RunSummary::parse(r#"{"scene": "a"}"#).unwrap();
        assert!(none.metrics.is_none() && none.scene.as_deref() == Some("a"));
        let null = RunSummary::parse(r#"{"metrics": null, "metrics_error": "why"}"#).unwrap();
        assert_eq!(null.metrics, Some(None));
        let some = RunSummary::parse(r#"{"metrics": {"p_cs": 1e6, "q_cs": 2e6}}"#).unwrap();
        let m = some.metrics().unwrap();
        assert_eq!((m.p_cs, m.q_cs), (1e6, 2e6));
        assert!(m.e_cs.is_nan(), "an absent number reads as NaN");
        assert_eq!(some.code(), Ok(Code::Rust));
        let yade = RunSummary::parse(r#"{"code": "yade"}"#).unwrap();
        assert_eq!(yade.code(), Ok(Code::Yade));
        assert_eq!(
            RunSummary::parse(r#"{"code": "abaqus"}"#).unwrap().code(),
            Err("abaqus".into())
        );
    }
}
