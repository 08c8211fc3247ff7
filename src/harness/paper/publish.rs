//! The paper report written (its figures drawn by [`super::figures`] from the report
//! of [`super::report`]): figures, `paper-report.md`, the self-contained `.html` and
//! the `.json`.

use super::figures;
use super::report::*;
use super::PaperError;
use crate::harness::compare::report::{html_escape, html_table, md_table};
use crate::record::csl::num as sig;
use std::fmt::Write as _;
use std::path::Path;

/// Load the runs of `dir`, draw the figures into `dir/figures`, and write
/// `paper-report.{md,html,json}` into `dir`. `meta` lines go into the metadata section.
pub fn write(dir: &Path, meta: &[String]) -> Result<PaperReport, PaperError> {
    let (manifest, runs) = load(dir)?;
    let mut rep = build(manifest.scale, &runs);
    let fig_dir = dir.join("figures");
    std::fs::create_dir_all(&fig_dir).map_err(super::io_err(&fig_dir))?;
    let (figs, fig_problems) = figures::all(&Runs(&runs), &rep, &fig_dir);
    rep.figures = figs.iter().map(|f| (f.stem.clone(), f.caption.clone())).collect();

    let numbers: Vec<[String; 7]> = rep.numbers.iter().map(NumberRow::cells).collect();
    let claims: Vec<[String; 4]> = rep
        .claims
        .iter()
        .map(|c| {
            [
                c.claim.clone(),
                c.criterion.clone(),
                c.evidence.clone(),
                match c.flag {
                    Flag::Pass => "true".into(),
                    Flag::Fail => "FAIL (false)".into(),
                    Flag::NotJudged => "-".into(),
                },
            ]
        })
        .collect();
    let e50: Vec<[String; 7]> = rep
        .e50_fits
        .iter()
        .map(|(k, f)| match f {
            Some(f) => [
                k.clone(),
                sig(f.a / 1e6),
                sig(f.b),
                sig(f.c),
                sig(f.d),
                format!("{:.1}%", 100.0 * f.rms_rel),
                f.n.to_string(),
            ],
            None => [
                k.clone(),
                "-".into(),
                "-".into(),
                "-".into(),
                "-".into(),
                "-".into(),
                "too few runs".into(),
            ],
        })
        .collect();
    let csl: Vec<[String; 6]> = rep
        .csl
        .iter()
        .map(|(k, f)| match f {
            Some(f) => [
                k.clone(),
                f.n.to_string(),
                format!("{:.3} ({:.1} deg)", f.m, f.phi_cs_deg),
                format!("{:.0}", f.coulomb_c / 1e3),
                format!("{:.4}", f.lambda),
                format!("{:.3}", f.gamma),
            ],
            None => [k.clone(), "-".into(), "-".into(), "-".into(), "-".into(), "-".into()],
        })
        .collect();
    let run_rows: Vec<[String; 11]> = rep
        .runs
        .iter()
        .map(|x| {
            let o = |v: Option<f64>, f: &dyn Fn(f64) -> String| v.map_or("-".into(), f);
            [
                x.id.clone(),
                x.status.clone(),
                o(x.particles, &|v| format!("{v:.0}")),
                o(x.steps, &|v| format!("{v:.0}")),
                o(x.wall_s, &|v| format!("{v:.0}")),
                o(x.inertial_number, &|v| format!("{v:.1e}")),
                o(x.peak_q, &|v| format!("{:.3}", v / 1e6)),
                o(x.e50, &|v| format!("{:.1}", v / 1e6)),
                o(x.secant[0], &|v| format!("{:.1}", v / 1e6)),
                o(x.secant[1], &|v| format!("{:.1}", v / 1e6)),
                o(x.cs_dilatancy, &|v| format!("{v:.3}")),
            ]
        })
        .collect();
    let total_wall: f64 = rep.runs.iter().filter_map(|x| x.wall_s).sum();
    let finished = rep.runs.iter().filter(|x| x.wall_s.is_some()).count();
    let verdict = format!(
        "{} published numbers judged: {} within tolerance, {} outside; {} claims judged: {} true, {} false; {} of {} runs finished ({:.0} s of run wall time in all).",
        rep.numbers.iter().filter(|n| n.flag != Flag::NotJudged).count(),
        rep.numbers.iter().filter(|n| n.flag == Flag::Pass).count(),
        rep.numbers.iter().filter(|n| n.flag == Flag::Fail).count(),
        rep.claims.iter().filter(|n| n.flag != Flag::NotJudged).count(),
        rep.claims.iter().filter(|n| n.flag == Flag::Pass).count(),
        rep.claims.iter().filter(|n| n.flag == Flag::Fail).count(),
        finished,
        rep.runs.len(),
        total_wall
    );
    const CLAIM_HEADER: [&str; 4] = ["claim (paper)", "criterion", "ours", "holds"];
    const E50_HEADER: [&str; 7] = ["density", "a (MPa)", "b", "c", "d", "rms rel. residual", "points"];
    const CSL_HEADER: [&str; 6] = ["set", "points", "M (phi_cs)", "c (kPa)", "lambda", "Gamma"];
    const FORMATION_HEADER: [&str; 9] = [
        "run",
        "formation",
        "eps_a over the stage",
        "eps_v over the stage",
        "q0 / sigma'o",
        "hydrate share of p'",
        "Sh asked",
        "Sh reached (placement / initial pores)",
        "grain Z, mean grain force N (before -> after)",
    ];
    let formation_rows: Vec<[String; 9]> = rep
        .runs
        .iter()
        .filter_map(|x| Some((x, x.formation.as_ref()?)))
        .map(|(x, f)| {
            [
                x.id.clone(),
                f.formation.clone(),
                format!("{:.2e}", f.axial_strain),
                format!("{:.2e}", f.volumetric_strain),
                format!("{:.4}", f.q0_over_confining),
                format!("{:.4}", f.after.hydrate_share),
                format!("{:.3}", f.saturation_asked),
                format!(
                    "{:.3} / {:.3}{}",
                    f.saturation_placement,
                    f.saturation_initial,
                    if f.fits { "" } else { " (did not fit)" }
                ),
                format!(
                    "{:.2}, {:.3} -> {:.2}, {:.3}",
                    f.before.grain_coordination,
                    f.before.grain_contact_force,
                    f.after.grain_coordination,
                    f.after.grain_contact_force
                ),
            ]
        })
        .collect();
    const FORMATION_NOTE: &str = "Strains compression positive; the hydrate's share is of the Love-Weber mean stress \
                                  (bonds and contacts with a hydrate particle); grain Z counts grain-grain contacts.";
    const RUN_HEADER: [&str; 11] = [
        "run",
        "status",
        "particles",
        "steps",
        "wall (s)",
        "I",
        "peak q (MPa)",
        "E50 (MPa)",
        "secant 0.1% (MPa)",
        "secant 0.5% (MPa)",
        "dilatancy at eps_a >= 15%",
    ];
    let title = format!(
        "hydem: Jung, Santamarina & Soga (2012) reproduced ({} scale{})",
        manifest.scale.name(),
        manifest
            .reading
            .as_ref()
            .map_or(String::new(), |r| format!(", reading {r} of docs/fidelity.md"))
    );
    let mut md = format!("# {title}\n\n{verdict}\n\n");
    let _ = write!(
        md,
        "## Published numbers beside ours\n\n{}\n",
        md_table(NUMBER_HEADER, &numbers)
    );
    let _ = write!(
        md,
        "## Claims of the paper, checked\n\n{}\n",
        md_table(CLAIM_HEADER, &claims)
    );
    let _ = write!(
        md,
        "## E50 equation (2) fitted to our runs\n\nE50 = a (sigma'o / 1 kPa)^b + c E_hyd Sh^d, E_hyd = 8.4 GPa, least squares on relative residuals over the distributed runs (Sh = 0 included) of each density.\n\n{}\n",
        md_table(E50_HEADER, &e50)
    );
    let _ = write!(md, "## Critical-state lines\n\n{}\n", md_table(CSL_HEADER, &csl));
    md.push_str("## Figures\n\n");
    for f in &figs {
        let _ = writeln!(md, "![{}](figures/{}.svg)\n\n*{}*\n", f.caption, f.stem, f.caption);
    }
    for p in &fig_problems {
        let _ = writeln!(md, "- not drawn: {p}");
    }
    if !formation_rows.is_empty() {
        let _ = write!(
            md,
            "\n## Hydrate formation\n\n{FORMATION_NOTE}\n\n{}\n",
            md_table(FORMATION_HEADER, &formation_rows)
        );
    }
    let _ = write!(md, "\n## Runs\n\n{}\n", md_table(RUN_HEADER, &run_rows));
    md.push_str("## Metadata\n\n");
    for l in meta {
        let _ = writeln!(md, "- {l}");
    }
    let md_path = dir.join("paper-report.md");
    crate::atomic::write(&md_path, md).map_err(super::io_err(&md_path))?;

    let mut h = format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title>\n<style>\n\
         body{{font-family:sans-serif;max-width:1300px;margin:2em auto;padding:0 1em;color:#222}}\n\
         table{{border-collapse:collapse;margin:1em 0;font-size:0.85em}}td,th{{border:1px solid #bbb;padding:3px 6px;text-align:left;vertical-align:top}}\n\
         th{{background:#eee}}tr.fail td{{background:#fdd}}\n\
         figure{{display:inline-block;margin:0.5em;vertical-align:top}}figcaption{{font-size:0.85em;max-width:640px}}\n\
         </style></head><body>\n<h1>{}</h1>\n<p>{}</p>\n",
        html_escape(&title),
        html_escape(&title),
        html_escape(&verdict)
    );
    let _ = write!(
        h,
        "<h2>Published numbers beside ours</h2>\n{}",
        html_table(NUMBER_HEADER, &numbers)
    );
    let _ = write!(
        h,
        "<h2>Claims of the paper, checked</h2>\n{}",
        html_table(CLAIM_HEADER, &claims)
    );
    let _ = write!(
        h,
        "<h2>E50 equation (2) fitted to our runs</h2>\n{}",
        html_table(E50_HEADER, &e50)
    );
    let _ = write!(h, "<h2>Critical-state lines</h2>\n{}", html_table(CSL_HEADER, &csl));
    h.push_str("<h2>Figures</h2>\n");
    for f in &figs {
        let svg = std::fs::read_to_string(fig_dir.join(format!("{}.svg", f.stem))).unwrap_or_default();
        let svg = svg.find("<svg").map_or(svg.as_str(), |i| &svg[i..]);
        let _ = writeln!(
            h,
            "<figure>{svg}<figcaption>{}</figcaption></figure>",
            html_escape(&f.caption)
        );
    }
    if !fig_problems.is_empty() {
        h.push_str("<ul>\n");
        for p in &fig_problems {
            let _ = writeln!(h, "<li>not drawn: {}</li>", html_escape(p));
        }
        h.push_str("</ul>\n");
    }
    if !formation_rows.is_empty() {
        let _ = write!(
            h,
            "<h2>Hydrate formation</h2>\n<p>{}</p>\n{}",
            html_escape(FORMATION_NOTE),
            html_table(FORMATION_HEADER, &formation_rows)
        );
    }
    let _ = write!(h, "<h2>Runs</h2>\n{}", html_table(RUN_HEADER, &run_rows));
    h.push_str("<h2>Metadata</h2>\n<ul>\n");
    for l in meta {
        let _ = writeln!(h, "<li>{}</li>", html_escape(l));
    }
    h.push_str("</ul>\n</body></html>\n");
    let html_path = dir.join("paper-report.html");
    crate::atomic::write(&html_path, h).map_err(super::io_err(&html_path))?;
    let json_path = dir.join("paper-report.json");
    let json = serde_json::to_string_pretty(&rep).unwrap_or_default() + "\n";
    crate::atomic::write(&json_path, json).map_err(super::io_err(&json_path))?;
    Ok(rep)
}
