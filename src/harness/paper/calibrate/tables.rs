//! The calibration table from the finished runs, its ranking, Markdown, figures and
//! files.

use super::*;

/// Build the table from the finished runs of `out` (its `calibrate.json`).
pub fn table(out: &Path) -> Result<Calibration, PaperError> {
    let m = CalManifest::read(out)?;
    let cases: Vec<Case> = m.cases.iter().map(|c| c.case.clone()).collect();
    let data = report::run_data(&out.join("runs"), &cases)?;
    let mut numbers: Vec<Published> = Vec::new();
    let mut rows = Vec::new();
    for rid in &m.readings {
        let reading = Reading::parse(rid)?;
        let idx: Vec<usize> = (0..m.cases.len()).filter(|&k| &m.cases[k].reading == rid).collect();
        let finished = idx.iter().filter(|&&k| data[k].summary.is_some()).count();
        let cost = idx.iter().fold([0.0, 0.0], |a, &k| {
            [
                a[0] + data[k].wall().unwrap_or(0.0),
                a[1] + data[k].s().and_then(|s| s.steps).map_or(0.0, |v| v as f64),
            ]
        });
        let max_overlap = idx.iter().filter_map(|&k| data[k].s()?.max_overlap).reduce(f64::max);
        for variant in VARIANTS {
            // Per seed, the paper report's numbers over that seed's runs.
            let mut per_seed: Vec<Vec<NumberRow>> = Vec::new();
            for &seed in &m.seeds {
                let runs: Vec<RunData> = idx
                    .iter()
                    .filter(|&&k| m.cases[k].seed == seed)
                    .map(|&k| data[k].clone())
                    .collect();
                let runs = variant_of(&runs, variant);
                let rep = report::build(m.scale, &runs);
                let mut rows: Vec<NumberRow> = rep.numbers.into_iter().filter(is_free_number).collect();
                if variant.split('/').nth(1) == Some("coulomb") {
                    coulomb_numbers(&mut rows, &runs);
                }
                per_seed.push(rows);
            }
            if numbers.is_empty() {
                if let Some(first) = per_seed.first() {
                    numbers = first
                        .iter()
                        .map(|r| Published {
                            what: r.what.clone(),
                            value: r.published,
                            unit: r.unit.clone(),
                            tolerance: abs_tolerance(r),
                            note: r.note.clone(),
                        })
                        .collect();
                }
            }
            let mut cells = Vec::new();
            for (j, p) in numbers.iter().enumerate() {
                let vals: Vec<f64> = per_seed.iter().filter_map(|rows| rows.get(j)?.ours).collect();
                let (mean, sd) = mean_sd(&vals);
                let err = mean.map(|x| (x - p.value) / p.tolerance);
                cells.push(Cell {
                    mean,
                    sd,
                    n: vals.len(),
                    flag: match err {
                        Some(e) if e.abs() <= 1.0 => Flag::Pass,
                        Some(_) => Flag::Fail,
                        None => Flag::NotJudged,
                    },
                    error_in_tolerances: err,
                });
            }
            let errs: Vec<f64> = cells.iter().filter_map(|c| c.error_in_tolerances).collect();
            let rms = (!errs.is_empty()).then(|| (errs.iter().map(|e| e * e).sum::<f64>() / errs.len() as f64).sqrt());
            rows.push(Row {
                reading: rid.clone(),
                variant: variant.to_string(),
                about: reading.about(),
                stiffness: reading.stiffness(),
                within: cells.iter().filter(|c| c.flag == Flag::Pass).count(),
                cells,
                rms,
                runs: [idx.len(), finished],
                cost,
                max_overlap,
            });
        }
    }
    Ok(Calibration {
        scale: m.scale,
        seeds: m.seeds.clone(),
        numbers,
        rows,
    })
}

impl Row {
    /// Whether every run of the reading finished: only such a reading can be chosen
    /// (a run stopped by a guard has no result, and a mean over the seeds that
    /// survived is biased towards them; docs/fidelity.md, amendment).
    pub fn complete(&self) -> bool {
        self.runs[0] > 0 && self.runs[1] == self.runs[0]
    }
}

/// The rows in the order of the decision criterion of docs/fidelity.md: the readings
/// whose runs all finished first, then most numbers within tolerance, then the
/// smallest rms of the errors in tolerances.
pub fn ranked(c: &Calibration) -> Vec<&Row> {
    let mut v: Vec<&Row> = c.rows.iter().collect();
    v.sort_by(|a, b| {
        b.complete().cmp(&a.complete()).then(b.within.cmp(&a.within)).then(
            a.rms
                .unwrap_or(f64::INFINITY)
                .total_cmp(&b.rms.unwrap_or(f64::INFINITY)),
        )
    });
    v
}

fn cell_text(c: &Cell) -> String {
    let Some(m) = c.mean else { return "-".into() };
    let mut s = crate::record::csl::num(m);
    if let Some(sd) = c.sd {
        s += &format!(" ± {}", crate::record::csl::num(sd));
    }
    if c.flag == Flag::Pass {
        s += " ✓";
    }
    s
}

/// The table as Markdown: the published numbers, every reading and variant ranked by
/// the criterion, the cost of each reading.
pub fn markdown(c: &Calibration) -> String {
    let mut s = format!(
        "# Calibration study ({} scale, seeds {:?})\n\nEvery published hydrate-free number for every reading \
         of the paper and measurement variant: the mean ± standard deviation over the seeds; ✓ within the paper \
         report's tolerance. Ranked by the criterion of docs/fidelity.md (the readings whose runs all finished, then \
         the numbers within tolerance, then the rms of the errors in tolerances; a reading with a failed or missing \
         run is marked *incomplete* and cannot be chosen). Shown: the 20 best rows, and for every reading its best variant and the report's \
         own (whole/origin/raw); calibrate-table.json holds every row.\n\n",
        c.scale.name(),
        c.seeds
    );
    s += "| # | published number | paper | tolerance | tolerance reason |\n|---|---|---|---|---|\n";
    for (k, p) in c.numbers.iter().enumerate() {
        s += &format!(
            "| {} | {} | {} {} | ±{} | {} |\n",
            k + 1,
            p.what,
            crate::record::csl::num(p.value),
            p.unit,
            crate::record::csl::num(p.tolerance),
            p.note
        );
    }
    s += "\n| reading | variant | within | rms |";
    for k in 0..c.numbers.len() {
        s += &format!(" {} |", k + 1);
    }
    s += " runs | wall (s) | largest overlap |\n|---|---|---|---|";
    for _ in &c.numbers {
        s += "---|";
    }
    s += "---|---|---|\n";
    let ranked_rows = ranked(c);
    let shown: Vec<&&Row> = ranked_rows
        .iter()
        .enumerate()
        .filter(|(k, r)| {
            // The 20 best, and the best and the plain (whole/origin/raw) variant of every reading.
            *k < 20 || r.variant == VARIANTS[0] || ranked_rows.iter().position(|x| x.reading == r.reading) == Some(*k)
        })
        .map(|(_, r)| r)
        .collect();
    for r in shown {
        s += &format!(
            "| {} | {} | {} / {} | {} |",
            r.reading,
            r.variant,
            r.within,
            c.numbers.len(),
            r.rms.map_or("-".into(), |x| format!("{x:.2}"))
        );
        for cell in &r.cells {
            s += &format!(" {} |", cell_text(cell));
        }
        let incomplete = if r.complete() { "" } else { " incomplete" };
        let overlap = r.max_overlap.map_or("-".into(), |o| format!("{o:.3}"));
        s += &format!(
            " {}/{}{incomplete} | {:.0} | {overlap} |\n",
            r.runs[1], r.runs[0], r.cost[0]
        );
    }
    s += "\nReadings:\n\n";
    let mut seen = Vec::new();
    for r in &c.rows {
        if !seen.contains(&r.reading) {
            s += &format!("- `{}`: {}\n", r.reading, r.about);
            seen.push(r.reading.clone());
        }
    }
    s
}

/// One figure per published number against the swept stiffness (the readings that
/// are a stiffness alone; whole and interior variants), with the paper's value and
/// its tolerance band; written into `dir` as SVG and PNG. Returns the stems.
pub fn figures(c: &Calibration, dir: &Path) -> Result<Vec<PathBuf>, PaperError> {
    use crate::record::plot::{Chart, Series};
    std::fs::create_dir_all(dir).map_err(super::super::io_err(dir))?;
    let mut stems = Vec::new();
    for (j, p) in c.numbers.iter().enumerate() {
        let mut chart = Chart::new(
            format!("{} against the contact stiffness", p.what),
            "log10 kn (N/m, ball value)",
            format!("{} {}", short(&p.what), p.unit).trim().to_string(),
        );
        let mut xs = Vec::new();
        for (k, variant) in ["whole/origin/raw", "interior/origin/raw"].iter().enumerate() {
            let mut pts: Vec<(f64, f64)> = c
                .rows
                .iter()
                .filter(|r| r.variant == *variant)
                .filter_map(|r| Some((r.stiffness?.log10(), r.cells[j].mean?)))
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            xs.extend(pts.iter().map(|p| p.0));
            let bars: Vec<(f64, f64)> = c
                .rows
                .iter()
                .filter(|r| r.variant == *variant)
                .filter_map(|r| {
                    let cell = &r.cells[j];
                    Some((r.stiffness?.log10(), cell.mean?, cell.sd?))
                })
                .flat_map(|(x, m, sd)| [(x, m - sd), (x, m + sd)])
                .collect();
            if pts.is_empty() {
                continue;
            }
            chart = chart.with(Series::line(format!("ours ({variant}), mean of the seeds"), pts).colored(k));
            if !bars.is_empty() {
                chart = chart.with(Series::markers(format!("ours ({variant}), mean ± sd"), bars).colored(k));
            }
        }
        if xs.is_empty() {
            continue;
        }
        let stem = dir.join(format!("number-{:02}", j + 1));
        save_with_paper(chart, p, &xs, &stem)?;
        stems.push(stem);
    }
    for (prefix, axis, what, file) in [
        ("rolling-", "mu_r", "the rolling friction", "mu_r"),
        ("hertz-", "E (GPa)", "the Hertz modulus", "young"),
    ] {
        let fam = families(c, prefix, FIGURE_VARIANT);
        if fam.is_empty() {
            continue;
        }
        let scale = if prefix == "hertz-" { 1e-9 } else { 1.0 };
        for (j, p) in c.numbers.iter().enumerate() {
            let mut chart = Chart::new(
                format!("{} against {what} ({FIGURE_VARIANT})", p.what),
                axis,
                format!("{} {}", short(&p.what), p.unit).trim().to_string(),
            );
            let mut xs = Vec::new();
            for (k, (key, pts)) in fam.iter().enumerate() {
                let pts: Vec<(f64, f64)> = pts
                    .iter()
                    .filter_map(|&(x, row)| Some((x * scale, c.rows[row].cells[j].mean?)))
                    .collect();
                if pts.len() < 2 {
                    continue;
                }
                xs.extend(pts.iter().map(|p| p.0));
                chart = chart.with(Series::line(key.clone(), pts).colored(k % 3));
            }
            if xs.is_empty() {
                continue;
            }
            let stem = dir.join(format!("number-{:02}-{file}", j + 1));
            save_with_paper(chart, p, &xs, &stem)?;
            stems.push(stem);
        }
    }
    Ok(stems)
}

/// The variant the figures against mu_r and E show: the eligible region of Fidelity II
/// (docs/fidelity.md) with the report's M and the smoothed E50.
const FIGURE_VARIANT: &str = "interior/origin/smoothed";

/// Add the paper's value and its tolerance band over the span of `xs` to `chart`, and
/// save it as `stem`.svg and .png.
fn save_with_paper(
    chart: crate::record::plot::Chart,
    p: &Published,
    xs: &[f64],
    stem: &Path,
) -> Result<(), PaperError> {
    use crate::record::plot::Series;
    let (lo, hi) = xs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |a, &x| (a.0.min(x), a.1.max(x)));
    let chart = chart
        .with(Series::dashed("paper", vec![(lo, p.value), (hi, p.value)]).colored(3))
        .with(
            Series::dashed(
                "tolerance",
                vec![
                    (lo, p.value + p.tolerance),
                    (hi, p.value + p.tolerance),
                    (f64::NAN, f64::NAN),
                    (hi, p.value - p.tolerance),
                    (lo, p.value - p.tolerance),
                ],
            )
            .colored(4),
        );
    chart.save(stem).map_err(|e| PaperError::Io {
        path: stem.display().to_string(),
        msg: e.to_string(),
    })?;
    Ok(())
}

/// The readings of `c` (rows of `variant`) that differ only in the atom starting with
/// `prefix` (`rolling-`, `hertz-`): per family (the reading's id without that atom),
/// the points (the atom's value, row index), sorted by value. A reading without a
/// rolling atom counts as mu_r = 0 of its family; families need two points and one
/// with the atom.
fn families(c: &Calibration, prefix: &str, variant: &str) -> Vec<(String, Vec<(f64, usize)>)> {
    let mut fam: Vec<(String, Vec<(f64, usize)>)> = Vec::new();
    for (k, r) in c.rows.iter().enumerate().filter(|(_, r)| r.variant == variant) {
        let parts: Vec<&str> = r.reading.split('+').collect();
        let value = parts.iter().find_map(|p| p.strip_prefix(prefix)?.parse::<f64>().ok());
        let x = match value {
            Some(x) => x,
            None if prefix == "rolling-" => 0.0,
            None => continue,
        };
        let rest: Vec<&str> = parts.iter().copied().filter(|p| !p.starts_with(prefix)).collect();
        let key = if rest.is_empty() {
            "literal".to_string()
        } else {
            rest.join("+")
        };
        match fam.iter_mut().find(|f| f.0 == key) {
            Some(f) => f.1.push((x, k)),
            None => fam.push((key, vec![(x, k)])),
        }
    }
    fam.retain(|f| f.1.len() >= 2 && f.1.iter().any(|p| p.0 > 0.0));
    for f in &mut fam {
        f.1.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    fam
}

fn short(what: &str) -> String {
    what.split(',').next().unwrap_or(what).to_string()
}

/// Write `calibrate.md`, `calibrate-table.json` and the figures into `out`.
pub fn write(c: &Calibration, out: &Path) -> Result<Vec<PathBuf>, PaperError> {
    let md = out.join("calibrate.md");
    let mut text = markdown(c);
    let stems = figures(c, &out.join("figures"))?;
    if !stems.is_empty() {
        text += "\nFigures (against the swept stiffness, and `-mu_r` / `-young` against the rolling friction and the \
                 Hertz modulus of the readings that differ only there; the paper's value dashed, its tolerance band \
                 dotted): ";
        text += &stems
            .iter()
            .map(|s| {
                format!("[{}]({}.svg)", s.file_name().unwrap_or_default().to_string_lossy(), {
                    let rel = s.strip_prefix(out).unwrap_or(s);
                    rel.display().to_string()
                })
            })
            .collect::<Vec<_>>()
            .join(", ");
        text += "\n";
    }
    crate::atomic::write(&md, text).map_err(super::super::io_err(&md))?;
    let js = out.join("calibrate-table.json");
    crate::atomic::write(&js, serde_json::to_string_pretty(c).unwrap_or_default() + "\n")
        .map_err(super::super::io_err(&js))?;
    Ok(vec![md, js])
}
