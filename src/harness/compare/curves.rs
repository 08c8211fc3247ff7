//! The curves `hydem compare` reads from a run's `series.csv`: the shear and the
//! dissociation stage.

use crate::record::analysis::{self, Curve};
use crate::record::series::Stage;
use std::path::Path;

/// The shear rows (stage 2) of a `series.csv`, with eps_a strictly increasing.
pub fn read_shear_curve(path: &Path) -> Result<Curve, String> {
    let cols =
        crate::record::series::read_columns(path, &["stage", "eps_a", "eps_v", "p", "q", "void_ratio", "bonds"])?;
    let mut c = Curve::default();
    let rows = (0..cols[0].len()).map(|i| [0, 1, 2, 3, 4, 5, 6].map(|k| cols[k][i]));
    for [stage, ea, ev, p, q, e, bonds] in rows {
        if !Stage::Shear.is(stage) || c.eps_a.last().is_some_and(|&last| ea <= last) {
            continue;
        }
        c.eps_a.push(ea);
        c.eps_v.push(ev);
        c.p.push(p);
        c.q.push(q);
        c.e.push(e);
        c.bonds.push(bonds);
    }
    Ok(c)
}

/// The dissociation stage (stage 4) of a `series.csv`, from the last shear row before
/// it (time 0).
pub fn read_dissociation_curve(path: &Path) -> Result<analysis::DissociationCurve, String> {
    let cols = crate::record::series::read_columns(path, &["stage", "time", "eps_a", "eps_v", "q", "bonds"])?;
    let mut c = analysis::DissociationCurve::default();
    let mut start: Option<[f64; 6]> = None;
    for row in (0..cols[0].len()).map(|i| [0, 1, 2, 3, 4, 5].map(|k| cols[k][i])) {
        if Stage::Shear.is(row[0]) && c.time.is_empty() {
            start = Some(row);
        } else if Stage::Dissociate.is(row[0]) {
            if c.time.is_empty() {
                let Some(s) = start else { continue };
                c.time.push(0.0);
                c.eps_a.push(s[2]);
                c.eps_v.push(s[3]);
                c.q.push(s[4]);
                c.bonds.push(s[5]);
            }
            let t0 = start.map_or(row[1], |s| s[1]);
            c.time.push(row[1] - t0);
            c.eps_a.push(row[2]);
            c.eps_v.push(row[3]);
            c.q.push(row[4]);
            c.bonds.push(row[5]);
        }
    }
    Ok(c)
}
