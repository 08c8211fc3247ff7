//! A reference code's raw triaxial output (`reference-series.csv`, columns in
//! `reference-scripts/CONTEXT.md`) turned into the `series.csv` columns of a Rust run
//! ([`crate::study::run::TRIAXIAL_COLUMNS`]) and a `summary.json` with the same metrics.
//!
//! Definitions, the same as the Rust run's: eps_a = 1 - H/H0, eps_v = 1 - R^2 H/(R0^2 H0)
//! from the stage's reference (the prepared specimen for consolidation, the consolidated
//! one for shear); sigma_a = (f_top + f_bottom) / 2 / (pi R^2); sigma_r = f_radial /
//! (2 pi R H); porosity 1 - Vs / (pi R^2 H) with Vs the spheres' volume; coordination
//! 2 C / N. Columns the codes do not report (mechanical coordination, unbalanced force
//! ratio, Love-Weber stresses) are NaN.

use crate::record::analysis::{Curve, Options};
use crate::record::series::SeriesWriter;
use crate::record::series::Stage;
use crate::study::run::{Prepared, TRIAXIAL_COLUMNS};
use std::f64::consts::PI;
use std::path::Path;

/// The raw columns, in order; a deck with bonds adds [`BONDS_COLUMN`] at the end.
pub const RAW_COLUMNS: &[&str] = &[
    "stage", "step", "time", "top_z", "bottom_z", "radius", "f_top", "f_bottom", "f_radial", "contacts", "kinetic",
];
/// The intact bonds, last column of a deck with bonds.
pub const BONDS_COLUMN: &str = "bonds";

/// Volumes of the solids in the specimen, m^3: the mineral grains (the void ratio's
/// solids) and the hydrate (void, filled); and the start point's hydrate record.
#[derive(Clone, Debug)]
pub struct Solids {
    /// Grains.
    pub mineral: f64,
    /// Hydrate particles.
    pub hydrate: f64,
    /// What the hydrate stage of the start point did (a deck from a hydrated start point).
    pub record: Option<crate::record::summary::HydrateSummary>,
}

/// What went wrong reading a reference code's output.
#[derive(Debug, thiserror::Error)]
pub enum ConvertError {
    /// The file is missing or unreadable.
    #[error("cannot read {path}: {msg}")]
    Read {
        /// File.
        path: String,
        /// Cause.
        msg: String,
    },
    /// A line does not parse.
    #[error("{path} line {line}: {msg}")]
    Parse {
        /// File.
        path: String,
        /// Line (1-based, the header is line 1).
        line: usize,
        /// Cause.
        msg: String,
    },
    /// The table asked for is too large.
    #[error("--step = {step}: {rows} rows over eps_a 0 to {end:.4} is more than the {max} allowed; use --step {smallest:.1e} or more")]
    TooManyRows {
        /// The strain step asked.
        step: f64,
        /// Rows it would write.
        rows: f64,
        /// The common end strain.
        end: f64,
        /// The most rows written.
        max: usize,
        /// The smallest step allowed here.
        smallest: f64,
    },
    /// Writing the converted files failed.
    #[error("cannot write {path}: {msg}")]
    Write {
        /// File.
        path: String,
        /// Cause.
        msg: String,
    },
}

pub use crate::record::summary::ReferenceSummary;

/// One raw row.
#[derive(Clone, Copy, Debug)]
struct Raw {
    stage: u8,
    step: u64,
    time: f64,
    top: f64,
    bottom: f64,
    radius: f64,
    f_top: f64,
    f_bottom: f64,
    f_radial: f64,
    contacts: f64,
    kinetic: f64,
    bonds: f64,
}

fn read_raw(path: &Path) -> Result<Vec<Raw>, ConvertError> {
    let p = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| ConvertError::Read {
        path: p.clone(),
        msg: e.to_string(),
    })?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').map(str::trim).collect();
    let with_bonds = header.len() == RAW_COLUMNS.len() + 1 && header.last() == Some(&BONDS_COLUMN);
    if header[..header.len().min(RAW_COLUMNS.len())] != *RAW_COLUMNS
        || !(header.len() == RAW_COLUMNS.len() || with_bonds)
    {
        return Err(ConvertError::Parse {
            path: p,
            line: 1,
            msg: format!(
                "header `{}`, expected `{}` (and `,{BONDS_COLUMN}` with bonds)",
                header.join(","),
                RAW_COLUMNS.join(",")
            ),
        });
    }
    let width = header.len();
    let mut out = Vec::new();
    for (k, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let parse = |msg: String| ConvertError::Parse {
            path: p.clone(),
            line: k + 2,
            msg,
        };
        let v: Vec<f64> = line
            .split(',')
            .map(|s| {
                s.trim()
                    .parse::<f64>()
                    .map_err(|e| parse(format!("`{}`: {e}", s.trim())))
            })
            .collect::<Result<_, _>>()?;
        if v.len() != width {
            return Err(parse(format!("{} values, expected {width}", v.len())));
        }
        if v.iter().any(|x| !x.is_finite()) {
            return Err(parse("a value is not finite (the run diverged?)".into()));
        }
        out.push(Raw {
            stage: v[0] as u8,
            step: v[1] as u64,
            time: v[2],
            top: v[3],
            bottom: v[4],
            radius: v[5],
            f_top: v[6],
            f_bottom: v[7],
            f_radial: v[8],
            contacts: v[9],
            kinetic: v[10],
            bonds: if with_bonds { v[11] } else { 0.0 },
        });
    }
    Ok(out)
}

/// What the deck did after the start point: the shear's rate and the dissociation, if any.
#[derive(Clone, Copy, Debug)]
pub struct Protocol<'a> {
    /// Axial strain rate of the shear, 1/s.
    pub strain_rate: f64,
    /// The scene's `[dissociation]`: stage 4 rows are then summarised.
    pub dissociation: Option<&'a crate::compile::scene::DissociationCfg>,
}

/// Convert `dir/reference-series.csv` into `dir/series.csv` and `dir/summary.json`.
/// `solids` are the grains' and hydrate's volumes, `prepared` the specimen the deck
/// started from.
pub fn triaxial(
    dir: &Path,
    code: &str,
    code_version: Option<String>,
    prepared: &Prepared,
    solids: Solids,
    protocol: Protocol<'_>,
    wall_time_s: f64,
) -> Result<ReferenceSummary, ConvertError> {
    let Protocol {
        strain_rate,
        dissociation,
    } = protocol;
    let solid = solids.mineral;
    let raw = read_raw(&dir.join("reference-series.csv"))?;
    let series_path = dir.join("series.csv");
    let werr = |e: std::io::Error| ConvertError::Write {
        path: series_path.display().to_string(),
        msg: e.to_string(),
    };
    let header: Vec<String> = TRIAXIAL_COLUMNS.iter().map(|s| s.to_string()).collect();
    let mut series = SeriesWriter::create(&series_path, &header).map_err(werr)?;
    let n = prepared.count as f64;
    let (mut h0, mut r0) = (prepared.height, prepared.radius);
    let mut curve = Curve::default();
    let mut consolidated = None;
    let mut stage_steps = [0u64; 3];
    let mut shear_reference_set = false;
    // (step, eps_a, eps_v, sigma_a, sigma_r, q, void ratio) of the last shear row, of
    // the last dissociation row, and whether a dissociation row ran away.
    let mut last_shear = None;
    let mut last_diss: Option<[f64; 7]> = None;
    let mut runaway = false;
    for (k, r) in raw.iter().enumerate() {
        if r.stage == Stage::Shear as u8 && !shear_reference_set {
            // The first shear row is the consolidated state: the shear's reference.
            let prev = if k > 0 { raw[k - 1] } else { *r };
            h0 = prev.top - prev.bottom;
            r0 = prev.radius;
            consolidated = Some(prev);
            shear_reference_set = true;
        }
        let h = r.top - r.bottom;
        let area = PI * r.radius * r.radius;
        let sa = 0.5 * (r.f_top + r.f_bottom) / area;
        let sr = r.f_radial / (2.0 * PI * r.radius * h);
        let (p, q) = ((sa + 2.0 * sr) / 3.0, sa - sr);
        let eps_a = 1.0 - h / h0;
        let eps_v = 1.0 - r.radius * r.radius * h / (r0 * r0 * h0);
        let volume = area * h;
        let porosity = 1.0 - solid / volume;
        let void_ratio = (volume - solid) / solid;
        let row = [
            r.stage as f64,
            r.step as f64,
            r.time,
            eps_a,
            eps_v,
            sa,
            sr,
            p,
            q,
            porosity,
            void_ratio,
            2.0 * r.contacts / n,
            f64::NAN,
            f64::NAN,
            f64::NAN,
            f64::NAN,
            h,
            r.radius,
            r.kinetic,
            if solids.hydrate > 0.0 {
                solids.hydrate / (volume - solid)
            } else {
                0.0
            },
            r.bonds,
            // The decks write no particle positions per row: no interior region.
            f64::NAN,
        ];
        series.row(&row).map_err(werr)?;
        let state = [r.step as f64, eps_a, eps_v, sa, sr, q, void_ratio];
        if r.stage == Stage::Shear as u8 {
            last_shear = Some(state);
        } else if r.stage == Stage::Dissociate as u8 {
            if let (Some(d), Some(s0)) = (dissociation, last_shear) {
                runaway |= (eps_a - eps_v / 3.0) - (s0[1] - s0[2] / 3.0) > d.failure_strain;
            }
            last_diss = Some(state);
        }
        let s = (r.stage as usize).min(2);
        stage_steps[s] = stage_steps[s].max(r.step);
        if r.stage == Stage::Shear as u8 && curve.eps_a.last().is_none_or(|&last| eps_a > last) {
            curve.eps_a.push(eps_a);
            curve.eps_v.push(eps_v);
            curve.p.push(p);
            curve.q.push(q);
            curve.e.push(void_ratio);
            curve.bonds.push(r.bonds);
        }
    }
    stage_steps[2] = stage_steps[2].saturating_sub(stage_steps[1]);
    let last_step = raw.last().map_or(0, |r| r.step);
    let (porosity_consolidated, consolidated_stresses) = match consolidated {
        Some(c) => {
            let h = c.top - c.bottom;
            let area = PI * c.radius * c.radius;
            (
                1.0 - solid / (area * h),
                [
                    0.5 * (c.f_top + c.f_bottom) / area,
                    c.f_radial / (2.0 * PI * c.radius * h),
                ],
            )
        }
        None => (f64::NAN, [f64::NAN; 2]),
    };
    let (metrics, metrics_error) = match crate::record::analysis::metrics(&curve, &Options::default()) {
        Ok(m) => (Some(m), None),
        Err(e) => (None, Some(e.to_string())),
    };
    let summary = ReferenceSummary {
        code: code.into(),
        code_version,
        scene: prepared.scene.clone(),
        scene_hash: prepared.scene_hash.clone(),
        particles: prepared.count,
        dt: prepared.dt,
        steps: last_step,
        wall_time_s,
        particle_steps_per_s: if wall_time_s > 0.0 {
            n * last_step as f64 / wall_time_s
        } else {
            f64::NAN
        },
        porosity_prepared: prepared.porosity,
        porosity_consolidated,
        consolidated_stresses,
        stage_steps,
        strain_rate,
        metrics,
        metrics_error,
        hydrate: solids.record.clone(),
        dissociation: match (dissociation, last_shear, last_diss) {
            (Some(d), Some(a), Some(b)) => Some(crate::record::summary::DissociationSummary {
                boundary: d.boundary,
                deviatoric: [d.deviatoric, a[5]],
                duration: d.duration,
                stresses: [[a[3], a[4]], [b[3], b[4]]],
                strains: [[a[1], a[2]], [b[1], b[2]]],
                void_ratio: [a[6], b[6]],
                failed: runaway,
                steps: (b[0] - a[0]) as u64,
            }),
            _ => None,
        },
    };
    let path = dir.join("summary.json");
    let json = serde_json::to_string_pretty(&summary).expect("plain data serialises");
    crate::atomic::write(&path, json + "\n").map_err(|e| ConvertError::Write {
        path: path.display().to_string(),
        msg: e.to_string(),
    })?;
    Ok(summary)
}

/// The shear stage of several runs side by side (`hydem side-by-side`): for each run
/// (a Rust or a converted reference run directory with `series.csv`), q, eps_v, e and
/// sigma_r interpolated linearly at eps_a = 0, step, 2 step, ... up to the shortest run's
/// end; columns `eps_a,<label>_q,<label>_eps_v,<label>_e,<label>_sigma_r,...`.
pub fn side_by_side(runs: &[(String, std::path::PathBuf)], step: f64, out: &Path) -> Result<usize, ConvertError> {
    let mut curves = Vec::new();
    for (label, dir) in runs {
        let path = dir.join("series.csv");
        let p = path.display().to_string();
        let text = std::fs::read_to_string(&path).map_err(|e| ConvertError::Read {
            path: p.clone(),
            msg: e.to_string(),
        })?;
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
        let col = |name: &str| {
            header
                .iter()
                .position(|h| *h == name)
                .ok_or_else(|| ConvertError::Parse {
                    path: p.clone(),
                    line: 1,
                    msg: format!("no column `{name}`"),
                })
        };
        let cols = [
            col("stage")?,
            col("eps_a")?,
            col("q")?,
            col("eps_v")?,
            col("void_ratio")?,
            col("sigma_r")?,
        ];
        let mut rows: Vec<[f64; 5]> = Vec::new();
        for (k, l) in lines.enumerate() {
            let v: Vec<&str> = l.split(',').collect();
            let get = |c: usize| v.get(c).and_then(|s| s.parse::<f64>().ok()).unwrap_or(f64::NAN);
            if !Stage::Shear.is(get(cols[0])) {
                continue;
            }
            let r = [get(cols[1]), get(cols[2]), get(cols[3]), get(cols[4]), get(cols[5])];
            // A table of numbers only: a value that is not one is named, never copied.
            let names = ["eps_a", "q", "eps_v", "void_ratio", "sigma_r"];
            if let Some(c) = r.iter().position(|v| !v.is_finite()) {
                return Err(ConvertError::Parse {
                    path: p.clone(),
                    line: k + 2,
                    msg: format!("{} is not a finite number", names[c]),
                });
            }
            if rows.last().is_none_or(|last| r[0] > last[0]) {
                rows.push(r);
            }
        }
        if rows.len() < 2 {
            return Err(ConvertError::Parse {
                path: p,
                line: 1,
                msg: "fewer than two shear rows".into(),
            });
        }
        curves.push((label.clone(), rows));
    }
    let end = curves
        .iter()
        .map(|(_, r)| r[r.len() - 1][0])
        .fold(f64::INFINITY, f64::min);
    let mut header = vec!["eps_a".to_string()];
    for (label, _) in &curves {
        for q in ["q", "eps_v", "e", "sigma_r"] {
            header.push(format!("{label}_{q}"));
        }
    }
    let werr = |e: std::io::Error| ConvertError::Write {
        path: out.display().to_string(),
        msg: e.to_string(),
    };
    let rows = (end / step).floor() + 1.0;
    if rows.is_nan() || rows > SIDE_BY_SIDE_MAX_ROWS as f64 {
        return Err(ConvertError::TooManyRows {
            step,
            rows,
            end,
            max: SIDE_BY_SIDE_MAX_ROWS,
            smallest: end / (SIDE_BY_SIDE_MAX_ROWS - 1) as f64,
        });
    }
    let n = rows as usize - 1;
    let tmp = out.with_file_name(format!(
        ".{}.tmp-{}",
        out.file_name().map_or("side-by-side".into(), |f| f.to_string_lossy()),
        std::process::id()
    ));
    let mut w = SeriesWriter::create(&tmp, &header).map_err(werr)?;
    for i in 0..=n {
        let x = i as f64 * step;
        let mut row = vec![x];
        for (_, r) in &curves {
            let k = r.partition_point(|p| p[0] <= x).clamp(1, r.len() - 1);
            let (a, b) = (r[k - 1], r[k]);
            let f = if b[0] > a[0] {
                ((x - a[0]) / (b[0] - a[0])).clamp(0.0, 1.0)
            } else {
                0.0
            };
            for c in 1..5 {
                row.push(a[c] + f * (b[c] - a[c]));
            }
        }
        if let Err(e) = w.row(&row) {
            let _ = std::fs::remove_file(&tmp);
            return Err(werr(e));
        }
    }
    drop(w);
    std::fs::rename(&tmp, out).map_err(werr)?;
    Ok(n + 1)
}

/// The most rows `side_by_side` writes (a million rows of a few runs is some 100 MB).
pub const SIDE_BY_SIDE_MAX_ROWS: usize = 1_000_000;
