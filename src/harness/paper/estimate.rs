//! `hydem paper --estimate`: what the matrix will cost before it runs.
//!
//! Each case is compiled the way its run compiles it (the specimen generated, the
//! engine built, nothing stepped) and priced by [`crate::study::run::estimate`]: its
//! particles, time step and steps per stage (a stage that ends on a criterion counted
//! at its limit, so each figure is a range: the stages of fixed length alone, and every
//! stage at its limit). Work is particles x steps, summed over stages; wall time is
//! work over the particle-steps per second measured on this machine on one thread
//! (the matrix runs each case on one thread). The matrix's wall time is that of
//! `jobs` workers taking the cases longest first (the order `hydem paper` hands them
//! out in does not matter for this bound: longest-first is within 4/3 of the best
//! schedule); its core-hours are the sum, what a Slurm array of one-core tasks costs.

use super::{Case, PaperError};
use crate::study::run::estimate;
use serde::Serialize;

/// What one case will cost.
#[derive(Clone, Debug, Serialize)]
pub struct RunCost {
    /// Case id.
    pub id: String,
    /// Grains (or particles) at the start.
    pub particles: usize,
    /// Hydrate particles the placement adds.
    pub hydrate_particles: usize,
    /// Time step before any hydrate and after its placement, s.
    pub dt: [f64; 2],
    /// Steps: of the stages of fixed length, and with every stage at its limit.
    pub steps: [u64; 2],
    /// Particle-steps, the same two ways.
    pub work: [f64; 2],
    /// Memory, bytes.
    pub memory_bytes: u64,
}

/// What the matrix will cost.
#[derive(Clone, Debug, Serialize)]
pub struct MatrixEstimate {
    /// Particle-steps per second on one thread, measured here.
    pub rate: f64,
    /// Runs at once (one thread each).
    pub jobs: usize,
    /// The cases.
    pub runs: Vec<RunCost>,
    /// Wall time of the whole matrix on `jobs` workers, s (fixed stages; all at limits).
    pub wall_s: [f64; 2],
    /// Core-hours of the matrix (the Slurm array), both ways.
    pub core_hours: [f64; 2],
}

/// The cost of one case.
pub fn cost(case: &Case) -> Result<RunCost, PaperError> {
    let loaded = case.loaded()?;
    let err = |e: crate::compile::build::EngineError| PaperError::Invalid(format!("{}: {e}", case.id));
    let mut est = estimate::particles(&loaded);
    let t = loaded
        .scene
        .triaxial
        .as_ref()
        .ok_or_else(|| PaperError::Invalid(format!("{}: not a triaxial scene", case.id)))?;
    let (e, _) = crate::study::protocol::build(&loaded.scene, t).map_err(err)?;
    estimate::steps(&mut est, &loaded.scene, e.as_ref());
    let work = |all: bool| {
        est.stages
            .iter()
            .filter(|s| all || !s.bounded)
            .map(|s| s.steps as f64 * s.particles as f64)
            .sum::<f64>()
    };
    let (fixed, all) = est.steps();
    Ok(RunCost {
        id: case.id.clone(),
        particles: est.particles,
        hydrate_particles: est.hydrate_particles,
        dt: [
            est.dt.unwrap_or(f64::NAN),
            est.dt_hydrate.or(est.dt).unwrap_or(f64::NAN),
        ],
        steps: [fixed, all],
        work: [work(false), work(true)],
        memory_bytes: est.memory_bytes,
    })
}

/// The matrix's cost at `rate` particle-steps/s per run on `jobs` workers.
pub fn matrix(cases: &[Case], rate: f64, jobs: usize) -> Result<MatrixEstimate, PaperError> {
    if !(rate.is_finite() && rate > 0.0) {
        return Err(PaperError::Invalid(format!(
            "the measured rate {rate} particle-steps/s is not a positive number"
        )));
    }
    let jobs = jobs.max(1);
    let runs = cases.iter().map(cost).collect::<Result<Vec<_>, _>>()?;
    let each = |k: usize| runs.iter().map(|r| r.work[k] / rate).collect::<Vec<_>>();
    let (fixed, all) = (each(0), each(1));
    let hours = |v: &[f64]| v.iter().sum::<f64>() / 3600.0;
    Ok(MatrixEstimate {
        rate,
        jobs,
        wall_s: [schedule(&fixed, jobs), schedule(&all, jobs)],
        core_hours: [hours(&fixed), hours(&all)],
        runs,
    })
}

/// Finish time of `durations` on `workers` identical workers, longest first, each to
/// the worker free first.
pub fn schedule(durations: &[f64], workers: usize) -> f64 {
    let mut d: Vec<f64> = durations.to_vec();
    d.sort_by(|a, b| b.total_cmp(a));
    let mut free = vec![0.0f64; workers.max(1)];
    for t in d {
        let k = (0..free.len())
            .min_by(|&a, &b| free[a].total_cmp(&free[b]))
            .unwrap_or(0);
        free[k] += t;
    }
    free.into_iter().fold(0.0, f64::max)
}

/// The estimate as markdown: one row per case, then the totals.
pub fn markdown(m: &MatrixEstimate) -> String {
    let mut s = format!(
        "Estimated at {:.3e} particle-steps/s per run (one thread, measured here), {} runs at once.\n\n\
         | case | grains | hydrate | dt (s) | dt with hydrate (s) | steps | wall, one thread | memory (MB) |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|\n",
        m.rate, m.jobs
    );
    for r in &m.runs {
        s += &format!(
            "| {} | {} | {} | {:.2e} | {:.2e} | {:.2e} - {:.2e} | {} - {} | {:.0} |\n",
            r.id,
            r.particles,
            r.hydrate_particles,
            r.dt[0],
            r.dt[1],
            r.steps[0] as f64,
            r.steps[1] as f64,
            estimate::duration(r.work[0] / m.rate),
            estimate::duration(r.work[1] / m.rate),
            r.memory_bytes as f64 / 1e6
        );
    }
    s += &format!(
        "\n{} runs: {} to {} of wall time on {} workers here; {:.1} to {:.1} core-hours (the Slurm array).\n\
         The lower figure counts the stages of fixed length, the upper every stage that ends on a criterion at its \
         limit.\n",
        m.runs.len(),
        estimate::duration(m.wall_s[0]),
        estimate::duration(m.wall_s[1]),
        m.jobs,
        m.core_hours[0],
        m.core_hours[1]
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn longest_first_fills_the_workers() {
        assert_eq!(schedule(&[], 2), 0.0);
        assert_eq!(schedule(&[5.0], 4), 5.0);
        // 7 | 5 + 2 on two workers; 3 + 3 + 2 + 2 on two: 5 each.
        assert_eq!(schedule(&[2.0, 7.0, 5.0], 2), 7.0);
        assert_eq!(schedule(&[3.0, 2.0, 3.0, 2.0], 2), 5.0);
        assert_eq!(schedule(&[3.0, 2.0, 3.0, 2.0], 1), 10.0);
    }

    #[test]
    fn the_small_matrix_is_priced_case_by_case() {
        let cases = super::super::select(
            super::super::matrix(super::super::Scale::Small).unwrap(),
            "dist-loose-1mpa",
        )
        .unwrap();
        assert!(cases.len() >= 2, "{} cases", cases.len());
        let m = matrix(&cases, 1e7, 2).unwrap();
        let free = m
            .runs
            .iter()
            .find(|r| r.hydrate_particles == 0)
            .expect("an Sh = 0 case");
        let hydrated = m.runs.iter().find(|r| r.hydrate_particles > 0).expect("a hydrate case");
        // Hydrate: more particles, a shorter step, more work.
        assert!(hydrated.dt[1] < free.dt[1]);
        assert!(hydrated.work[0] > free.work[0]);
        for r in &m.runs {
            assert!(
                r.steps[0] > 0 && r.steps[1] >= r.steps[0] && r.work[1] >= r.work[0],
                "{r:?}"
            );
        }
        // Totals: core-hours are the sum; two workers finish no later than one.
        let sum: f64 = m.runs.iter().map(|r| r.work[0] / 1e7).sum();
        assert!((m.core_hours[0] * 3600.0 / sum - 1.0).abs() < 1e-12);
        assert!(m.wall_s[0] <= sum && m.wall_s[0] >= sum / 2.0);
        let md = markdown(&m);
        assert!(md.contains(&hydrated.id) && md.contains("core-hours"));
        assert!(matrix(&cases, 0.0, 2).is_err());
    }
}
