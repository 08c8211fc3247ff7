//! The dissociation stage's metrics (stage 4 of a run).

use super::TestMetrics;
use serde::{Deserialize, Serialize};

/// The dissociation stage of a run as rows: the state where it starts (the shear's
/// last row) and then one sample per row of the stage.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DissociationCurve {
    /// Time since the start of the stage, s (0 first).
    pub time: Vec<f64>,
    /// Axial strain (fraction, from the shear's reference).
    pub eps_a: Vec<f64>,
    /// Volumetric strain (fraction, compression positive).
    pub eps_v: Vec<f64>,
    /// Deviatoric stress, Pa.
    pub q: Vec<f64>,
    /// Intact bonds.
    pub bonds: Vec<f64>,
}

/// The dissociation metrics of `d` (a stage whose hydrate shrinks over `duration`
/// seconds) set in `m`: strains gained from the first sample to the last, q at the
/// last, and the fraction of the bonds intact at `duration / 2`. `m` is left unchanged
/// when `d` has fewer than two samples or is ragged or not finite.
pub fn dissociation_metrics(d: &DissociationCurve, duration: f64, m: &mut TestMetrics) {
    let n = d.time.len();
    let cols = [&d.eps_a, &d.eps_v, &d.q, &d.bonds];
    if n < 2
        || cols.iter().any(|c| c.len() != n)
        || cols.iter().chain([&&d.time]).any(|c| c.iter().any(|v| !v.is_finite()))
    {
        return;
    }
    m.diss_eps_a = d.eps_a[n - 1] - d.eps_a[0];
    m.diss_eps_v = d.eps_v[n - 1] - d.eps_v[0];
    m.diss_q = d.q[n - 1];
    let half = 0.5 * duration;
    if d.bonds[0] > 0.0 && half.is_finite() && half > 0.0 {
        if let Some(k) = d.time.iter().position(|&t| t >= half).filter(|&k| k > 0) {
            let (t0, t1) = (d.time[k - 1], d.time[k]);
            let w = if t1 > t0 { (half - t0) / (t1 - t0) } else { 1.0 };
            m.diss_bonds_half = (d.bonds[k - 1] + w * (d.bonds[k] - d.bonds[k - 1])) / d.bonds[0];
        }
    }
}
