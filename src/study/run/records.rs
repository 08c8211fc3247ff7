//! The triaxial columns and summaries, and the prepared specimen a preparation
//! leaves.

use super::*;

/// Columns of a triaxial `series.csv`.
pub const TRIAXIAL_COLUMNS: &[&str] = &[
    "stage",
    "step",
    "time",
    "eps_a",
    "eps_v",
    "sigma_a",
    "sigma_r",
    "p",
    "q",
    "porosity",
    "void_ratio",
    "coordination",
    "mechanical_coordination",
    "unbalanced",
    "lw_p",
    "lw_q",
    "height",
    "radius",
    "kinetic",
    "hydrate_saturation",
    "bonds",
    "void_ratio_interior",
];

impl BondCounts {
    pub(super) fn of(b: &crate::solver::bond::Bonds) -> BondCounts {
        let tension = b
            .breaks
            .iter()
            .filter(|x| x.mode == crate::solver::bond::BreakMode::Tension)
            .count();
        BondCounts {
            made: b.len() + b.removed,
            intact: b.intact_count(),
            broken: [tension, b.breaks.len() - tension],
            removed: b.removed,
        }
    }
}

pub use crate::record::summary::{BondCounts, DissociationSummary, TriaxialSummary};

pub(super) fn triaxial_row(
    stage: crate::study::protocol::Stage,
    e: &dyn Engine,
    reference: &crate::study::measure::Reference,
) -> Vec<f64> {
    let w = e.world();
    let contacts = e.contacts();
    let st = crate::study::measure::triaxial_state(
        w,
        &contacts,
        crate::study::protocol::TOP,
        crate::study::protocol::BOTTOM,
        crate::study::protocol::CYLINDER,
        reference,
    );
    let Ok(st) = st else {
        return vec![f64::NAN; TRIAXIAL_COLUMNS.len()];
    };
    let lw = crate::study::measure::love_weber(&contacts, &w.particles, st.volume);
    let lw_p = (lw[0][0] + lw[1][1] + lw[2][2]) / 3.0;
    let lw_q = lw[2][2] - 0.5 * (lw[0][0] + lw[1][1]);
    vec![
        stage as u8 as f64,
        w.step as f64,
        w.time,
        st.eps_a,
        st.eps_v,
        st.sigma_a,
        st.sigma_r,
        st.p,
        st.q,
        st.porosity,
        st.void_ratio,
        st.coordination,
        st.mechanical_coordination,
        e.unbalanced_force_ratio(),
        lw_p,
        lw_q,
        st.height,
        st.radius,
        e.energies().kinetic,
        match w.hydrate_material {
            Some(m) => {
                let vh = w.particles.volume_where(|k| k == m);
                vh / (st.volume * st.porosity)
            }
            None => 0.0,
        },
        w.bonds.intact_count() as f64,
        crate::study::measure::interior_void_ratio(
            w,
            crate::study::protocol::BOTTOM,
            crate::study::protocol::TOP,
            crate::study::protocol::CYLINDER,
        ),
    ]
}

/// Run the triaxial protocol of a scene: prepare, consolidate, shear; `series.csv`
/// grows as the run goes.
pub fn run_triaxial(loaded: &LoadedScene, opts: &RunOptions) -> Result<TriaxialSummary, RunError> {
    let opts = &RunOptions {
        stop_after_hydrate: false,
        ..opts.clone()
    };
    match with_threads(opts.threads, || triaxial::run(loaded, opts, false, None))?? {
        Outcome::Done(s) => Ok(*s),
        Outcome::Prepared(_) | Outcome::Hydrated => unreachable!("the whole protocol was asked for"),
    }
}

/// The triaxial protocol of a scene with hydrate to the end of its hydrate stage:
/// writes the hydrated start point (`hydrated.json`) beside the rows so far, and
/// returns it. `hydem run --prepared DIR` and the YADE deck shear from it.
pub fn hydrate_triaxial(
    loaded: &LoadedScene,
    opts: &RunOptions,
) -> Result<crate::record::hydrated::HydratedStart, RunError> {
    let opts = &RunOptions {
        stop_after_hydrate: true,
        ..opts.clone()
    };
    match with_threads(opts.threads, || triaxial::run(loaded, opts, false, None))?? {
        Outcome::Hydrated => {
            crate::record::hydrated::HydratedStart::read(&opts.out_dir).map_err(|msg| RunError::Prepared {
                dir: opts.out_dir.display().to_string(),
                msg,
            })
        }
        Outcome::Prepared(_) | Outcome::Done(_) => unreachable!("the run stops after its hydrate stage"),
    }
}

/// Only the preparation stage of a triaxial scene: writes `series.csv` (stage 0),
/// `prepared.csv` and `prepared.json` in `opts.out_dir`. The decks of the other codes
/// start from this specimen.
pub fn prepare_triaxial(loaded: &LoadedScene, opts: &RunOptions) -> Result<Prepared, RunError> {
    match with_threads(opts.threads, || triaxial::run(loaded, opts, true, None))?? {
        Outcome::Prepared(p) => Ok(p),
        Outcome::Done(_) | Outcome::Hydrated => unreachable!("only the preparation was asked for"),
    }
}

/// The prepared specimen of a triaxial scene (`prepared.json`, beside `prepared.csv`).
#[derive(Clone, Debug, Serialize, serde::Deserialize, PartialEq)]
pub struct Prepared {
    /// Scene name and hash (as in `summary.json`).
    pub scene: String,
    /// SHA-256 of the scene.
    pub scene_hash: String,
    /// Grains.
    pub count: usize,
    /// Height (top platen; the bottom one is at z = 0) and cylinder radius, m.
    pub height: f64,
    /// Cylinder radius, m.
    pub radius: f64,
    /// Time step of the run, s.
    pub dt: f64,
    /// Porosity reached.
    pub porosity: f64,
    /// Steps the growth paused (see `TriaxialSummary::growth_held_steps`).
    pub growth_held_steps: u64,
}

/// Read `prepared.json` and `prepared.csv` of a finished preparation in `dir`.
pub fn read_prepared(dir: &Path) -> Result<(Prepared, Vec<crate::compile::packing::PackingRow>), RunError> {
    let err = |msg: String| RunError::Prepared {
        dir: dir.display().to_string(),
        msg,
    };
    let info = dir.join("prepared.json");
    let text = std::fs::read_to_string(&info).map_err(|e| err(format!("cannot read {}: {e}", info.display())))?;
    let p: Prepared = serde_json::from_str(&text).map_err(|e| err(format!("{}: {e}", info.display())))?;
    let rows = crate::compile::packing::read(&dir.join("prepared.csv")).map_err(|e| err(e.to_string()))?;
    if rows.len() != p.count {
        return Err(err(format!(
            "prepared.csv has {} grains, prepared.json says {}",
            rows.len(),
            p.count
        )));
    }
    if !(p.height > 0.0 && p.radius > 0.0 && p.height.is_finite() && p.radius.is_finite()) {
        return Err(err(format!(
            "height {} m and radius {} m must be positive and finite",
            p.height, p.radius
        )));
    }
    Ok((p, rows))
}
