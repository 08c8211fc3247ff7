//! The plots of a triaxial run, read from its `series.csv` and `summary.json`.

use super::*;
use crate::record::series::Stage;

/// The shear rows of a triaxial `series.csv`.
#[derive(Clone, Debug, Default, PartialEq)]
struct Shear {
    eps_a: Vec<f64>,
    eps_v: Vec<f64>,
    q: Vec<f64>,
    e: Vec<f64>,
    /// `lw_q`, if the file has the column.
    lw_q: Option<Vec<f64>>,
}

/// Read the stage-2 rows of a triaxial `series.csv` (columns by name, in any order;
/// cells "NaN" and "inf" are accepted and later skipped by the plots).
fn read_shear(path: &Path) -> Result<Shear, PlotError> {
    let shown = || path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|err| PlotError::Read { path: shown(), err })?;
    let mut rd = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let header = rd
        .headers()
        .map_err(|e| PlotError::Csv {
            path: shown(),
            msg: format!("header: {e}"),
        })?
        .clone();
    let col = |name: &'static str| -> Result<usize, PlotError> {
        header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| PlotError::MissingColumn {
                path: shown(),
                column: name,
                header: header.iter().collect::<Vec<_>>().join(","),
            })
    };
    let (i_stage, i_ea, i_ev, i_q, i_e) = (
        col("stage")?,
        col("eps_a")?,
        col("eps_v")?,
        col("q")?,
        col("void_ratio")?,
    );
    let i_lw = header.iter().position(|h| h == "lw_q");
    let mut out = Shear {
        lw_q: i_lw.map(|_| Vec::new()),
        ..Shear::default()
    };
    for (k, rec) in rd.records().enumerate() {
        let line = k + 2;
        let rec = rec.map_err(|e| PlotError::Csv {
            path: shown(),
            msg: format!("line {line}: {e}"),
        })?;
        let cell = |i: usize| -> Result<f64, PlotError> {
            let raw = rec.get(i).unwrap_or("");
            raw.parse::<f64>().map_err(|_| PlotError::Csv {
                path: shown(),
                msg: format!("line {line}, column `{}`: `{raw}` is not a number", &header[i]),
            })
        };
        if !Stage::Shear.is(cell(i_stage)?) {
            continue;
        }
        out.eps_a.push(cell(i_ea)?);
        out.eps_v.push(cell(i_ev)?);
        out.q.push(cell(i_q)?);
        out.e.push(cell(i_e)?);
        if let (Some(i), Some(v)) = (i_lw, out.lw_q.as_mut()) {
            v.push(cell(i)?);
        }
    }
    if out.eps_a.is_empty() {
        return Err(PlotError::NoShearRows { path: shown() });
    }
    Ok(out)
}

/// Scene name and peak (eps_a, q) from a run's `summary.json`, when readable: both are
/// decoration, so a missing or malformed summary is no error here.
fn summary_extras(run_dir: &Path) -> (Option<String>, Option<(f64, f64)>) {
    let Ok(s) = crate::record::summary::RunSummary::read(run_dir) else {
        return (None, None);
    };
    let peak = s
        .metrics()
        .map(|m| (m.eps_a_at_peak, m.peak_q))
        .filter(|(a, q)| a.is_finite() && q.is_finite());
    (s.scene, peak)
}

/// Plots of a triaxial run from its `series.csv` (columns of
/// [`crate::study::run::TRIAXIAL_COLUMNS`], shear = stage 2 rows), written into `run_dir`:
///
/// - `q.svg`, `q.png`: q (MPa) against eps_a (%), from the walls, and from the contacts
///   (Love-Weber, `lw_q`) when the column is there; the peak of `summary.json`'s metrics
///   as a marker when present;
/// - `void_ratio.svg`, `void_ratio.png`: e against eps_a (%);
/// - `eps_v.svg`, `eps_v.png`: eps_v (%, compression positive) against eps_a (%).
///
/// Returns the paths written. Errors: `series.csv` unreadable, malformed, lacking a
/// column, or without shear rows; a file that cannot be written.
pub fn triaxial_plots(run_dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let sh = read_shear(&run_dir.join("series.csv"))?;
    let (scene, peak) = summary_extras(run_dir);
    let name = scene.unwrap_or_else(|| {
        run_dir
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| run_dir.display().to_string())
    });
    let pct = |v: &[f64]| -> Vec<f64> { v.iter().map(|x| 100.0 * x).collect() };
    let ea = pct(&sh.eps_a);
    let zip = |ys: Vec<f64>| -> Vec<(f64, f64)> { ea.iter().copied().zip(ys).collect() };
    let x_label = "axial strain ε_a (%)";

    let mut q = Chart::new(
        format!("Deviatoric stress, {name}"),
        x_label,
        "deviatoric stress q (MPa)",
    )
    .with(Series::line("q (walls)", zip(sh.q.iter().map(|v| v / 1e6).collect())));
    if let Some(lw) = &sh.lw_q {
        if lw.iter().any(|v| v.is_finite()) {
            q = q.with(Series::line(
                "q (contacts, Love-Weber)",
                zip(lw.iter().map(|v| v / 1e6).collect()),
            ));
        }
    }
    if let Some((a, p)) = peak {
        q = q.with(Series::markers("peak q (summary.json)", vec![(100.0 * a, p / 1e6)]));
    }
    let e = Chart::new(format!("Void ratio, {name}"), x_label, "void ratio e (-)")
        .with(Series::line("e", zip(sh.e.clone())));
    let ev = Chart::new(
        format!("Volumetric strain, {name}"),
        x_label,
        "volumetric strain ε_v (%), compression +",
    )
    .with(Series::line("ε_v", zip(pct(&sh.eps_v))));

    let mut out = Vec::new();
    for (stem, chart) in [("q", &q), ("void_ratio", &e), ("eps_v", &ev)] {
        out.extend(chart.save(&run_dir.join(stem))?);
    }
    Ok(out)
}
