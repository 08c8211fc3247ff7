//! The figures of the paper report, as SVG and PNG files in `DIR/figures`:
//! Figures 3-8, 11 and 12 as charts ([`crate::record::plot::Chart`]) and Figure 9's contact
//! force chains drawn from the VTK snapshots of three runs. A figure whose runs are
//! missing is not drawn; the report lists it with the reason.

use super::report::{csl_of, E50Fit, PaperReport, RunData, Runs};
use super::{Density, Group};
use crate::record::plot::{Chart, Series};
use crate::record::series::read_columns;
use crate::record::series::Stage;
use std::fmt::Write as _;
use std::path::Path;

/// A figure written.
#[derive(Clone, Debug)]
pub struct Figure {
    /// File stem in `figures/` (`.svg` and `.png`).
    pub stem: String,
    /// Caption.
    pub caption: String,
}

fn pct(v: f64) -> f64 {
    100.0 * v
}

fn sh_label(sh: f64) -> String {
    format!("Sh = {:.0}%", 100.0 * sh)
}

/// Shear curves of `runs` (label, run) as two charts: q and `y` against eps_a.
fn curves(runs: &[(String, &RunData)], title: &str, y: &str) -> Result<(Chart, Chart), String> {
    if runs.is_empty() {
        return Err("no finished run".into());
    }
    let mut cq = Chart::new(format!("{title}: deviatoric stress"), "axial strain (%)", "q (MPa)");
    let y_label = if y == "e" {
        "void ratio e"
    } else {
        "volumetric strain (%, compression +)"
    };
    let mut ce = Chart::new(
        format!("{title}: {}", if y == "e" { "void ratio" } else { "volume change" }),
        "axial strain (%)",
        y_label,
    );
    for (label, r) in runs {
        let c = r
            .curve
            .as_ref()
            .ok_or_else(|| format!("{}: no shear curve", r.case.id))?;
        let q: Vec<(f64, f64)> = c.eps_a.iter().zip(&c.q).map(|(a, q)| (pct(*a), q / 1e6)).collect();
        let other: Vec<(f64, f64)> = if y == "e" {
            c.eps_a.iter().zip(&c.e).map(|(a, e)| (pct(*a), *e)).collect()
        } else {
            c.eps_a.iter().zip(&c.eps_v).map(|(a, v)| (pct(*a), pct(*v))).collect()
        };
        cq = cq.with(Series::line(label.clone(), q));
        ce = ce.with(Series::line(label.clone(), other));
    }
    Ok((cq, ce))
}

/// CSL charts (p'-q and e-log p') of labelled run sets, points and fitted lines.
fn csl_charts(sets: &[(String, Vec<&RunData>)], title: &str) -> Result<(Chart, Chart), String> {
    let mut pq = Chart::new(format!("{title}: CSL in p'-q"), "p' (MPa)", "q (MPa)");
    let mut el = Chart::new(format!("{title}: CSL in e-log p'"), "log10(p' / 1 kPa)", "void ratio e");
    let mut any = false;
    for (k, (label, runs)) in sets.iter().enumerate() {
        let pts: Vec<(f64, f64, f64)> = runs
            .iter()
            .filter_map(|r| r.m())
            .map(|m| (m.p_cs, m.q_cs, m.e_cs))
            .collect();
        if pts.is_empty() {
            continue;
        }
        any = true;
        pq = pq.with(Series::markers(label.clone(), pts.iter().map(|p| (p.0 / 1e6, p.1 / 1e6)).collect()).colored(k));
        el = el
            .with(Series::markers(label.clone(), pts.iter().map(|p| ((p.0 / 1e3).log10(), p.2)).collect()).colored(k));
        if let Some(f) = csl_of(runs) {
            let pmax = pts.iter().map(|p| p.0).fold(0.0, f64::max) * 1.1;
            pq = pq.with(
                Series::dashed(
                    format!("{label}: M = {:.3} ({:.1} deg)", f.m, f.phi_cs_deg),
                    vec![(0.0, 0.0), (pmax / 1e6, f.m * pmax / 1e6)],
                )
                .colored(k),
            );
            let (lo, hi) = pts
                .iter()
                .fold((f64::INFINITY, 0.0f64), |(lo, hi), p| (lo.min(p.0), hi.max(p.0)));
            let x = |p: f64| (p / 1e3).log10();
            el = el.with(
                Series::dashed(
                    format!("{label}: lambda = {:.4}, Gamma = {:.3}", f.lambda, f.gamma),
                    vec![(x(lo), f.gamma - f.lambda * x(lo)), (x(hi), f.gamma - f.lambda * x(hi))],
                )
                .colored(k),
            );
        }
    }
    if !any {
        return Err("no finished run with a critical state".into());
    }
    Ok((pq, el))
}

/// Draw every figure into `dir`; returns the figures written and the reasons of those
/// not drawn.
pub fn all(r: &Runs, rep: &PaperReport, dir: &Path) -> (Vec<Figure>, Vec<String>) {
    let mut figs = Vec::new();
    let mut problems = Vec::new();
    let mut save = |stem: &str, caption: String, chart: Result<Chart, String>| match chart
        .and_then(|c| c.save(&dir.join(stem)).map_err(|e| e.to_string()))
    {
        Ok(_) => figs.push(Figure {
            stem: stem.into(),
            caption,
        }),
        Err(why) => problems.push(format!("{stem}: {why}")),
    };
    let split = |x: Result<(Chart, Chart), String>| match x {
        Ok((a, b)) => (Ok(a), Ok(b)),
        Err(e) => (Err(e.clone()), Err(e)),
    };
    for density in [Density::Dense, Density::Loose] {
        let n = density.name();
        // Figure 3: distributed, 1 MPa.
        let runs: Vec<(String, &RunData)> = super::DISTRIBUTED_SH
            .iter()
            .filter_map(|&sh| {
                r.dist(density, 1e6, sh)
                    .filter(|x| x.summary.is_some())
                    .map(|x| (sh_label(sh), x))
            })
            .collect();
        let (a, b) = split(curves(&runs, &format!("Distributed hydrate, {n}, 1 MPa"), "e"));
        save(
            &format!("fig3-{n}-q"),
            format!("Figure 3 ({n}): q against axial strain by Sh, distributed hydrate, sigma'o = 1 MPa."),
            a,
        );
        save(
            &format!("fig3-{n}-e"),
            format!("Figure 3 ({n}): void ratio against axial strain by Sh, distributed hydrate, sigma'o = 1 MPa."),
            b,
        );
        // Figure 4: distributed CSL by Sh.
        let sets: Vec<(String, Vec<&RunData>)> = super::DISTRIBUTED_SH
            .iter()
            .map(|&sh| {
                (
                    sh_label(sh),
                    super::STRESSES.iter().filter_map(|&s| r.dist(density, s, sh)).collect(),
                )
            })
            .collect();
        let (a, b) = split(csl_charts(&sets, &format!("Distributed hydrate, {n}")));
        save(
            &format!("fig4-{n}-pq"),
            format!("Figure 4a ({n}): critical states in p'-q by Sh, distributed hydrate, with q = M p' fits."),
            a,
        );
        save(
            &format!("fig4-{n}-elogp"),
            format!("Figure 4b ({n}): critical states in e-log p' by Sh, distributed hydrate, with the fitted lines."),
            b,
        );
    }
    // Figure 5: patchy, 15 clusters, 1 MPa.
    let runs: Vec<(String, &RunData)> = super::PATCHY_SH
        .iter()
        .filter_map(|&sh| {
            r.patchy(1e6, sh, 15)
                .filter(|x| x.summary.is_some())
                .map(|x| (sh_label(sh), x))
        })
        .collect();
    let (a, b) = split(curves(&runs, "Patchy hydrate, 15 clusters, 1 MPa", "e"));
    save("fig5-q", "Figure 5: q against axial strain by Sh, patchy hydrate (15 clusters), loose, 1 MPa (Sh = 0: the hydrate-free run).".into(), a);
    save(
        "fig5-e",
        "Figure 5: void ratio against axial strain by Sh, patchy hydrate (15 clusters), loose, 1 MPa.".into(),
        b,
    );
    // Figure 6: patchy CSL.
    let sets: Vec<(String, Vec<&RunData>)> = super::PATCHY_SH
        .iter()
        .map(|&sh| {
            (
                sh_label(sh),
                super::STRESSES.iter().filter_map(|&s| r.patchy(s, sh, 15)).collect(),
            )
        })
        .collect();
    let (a, b) = split(csl_charts(&sets, "Patchy hydrate, 15 clusters"));
    save(
        "fig6-pq",
        "Figure 6a: critical states in p'-q by Sh, patchy hydrate (15 clusters), with q = M p' fits.".into(),
        a,
    );
    save(
        "fig6-elogp",
        "Figure 6b: critical states in e-log p' by Sh, patchy hydrate (15 clusters).".into(),
        b,
    );
    // Figure 7: cluster count.
    let runs: Vec<(String, &RunData)> = super::CLUSTERS
        .iter()
        .filter_map(|&c| {
            r.patchy(1e6, 0.2, c)
                .filter(|x| x.summary.is_some())
                .map(|x| (format!("{c} clusters"), x))
        })
        .collect();
    let (a, b) = split(curves(&runs, "Patchy Sh = 20%, 1 MPa", "eps_v"));
    save(
        "fig7-q",
        "Figure 7a: q against axial strain for 5-25 clusters at Sh = 20%, loose, 1 MPa.".into(),
        a,
    );
    save(
        "fig7-epsv",
        "Figure 7b: volumetric strain against axial strain for 5-25 clusters at Sh = 20%.".into(),
        b,
    );
    // Figure 8: peak strength.
    let (a, b) = fig8(r);
    save(
        "fig8a-peak-pq",
        "Figure 8a: stress states at peak in p'-q, distributed (dense and loose) and patchy hydrate, every run.".into(),
        a,
    );
    save("fig8b-peak-sh", "Figure 8b: peak q against Sh for both porosities and the three stresses (distributed: lines; patchy, loose: dashed).".into(), b);
    // Figure 11: E50.
    for (k, density) in [Density::Dense, Density::Loose].into_iter().enumerate() {
        let fit = rep.e50_fits.get(k).and_then(|f| f.1);
        save(
            &format!("fig11-{}", density.name()),
            format!(
                "Figure 11 ({}): E50 against sigma'o by Sh, distributed hydrate; dashed: equation (2) fitted to these runs.",
                density.name()
            ),
            fig11(r, density, fit),
        );
    }
    // Figure 12: dissociation.
    for b in ["cs", "zs", "k0"] {
        let (a, e) = split(fig12(r, b));
        save(
            &format!("fig12-{b}-stress"),
            format!("Figure 12 ({}): axial and radial stress against axial strain through shear and dissociation, low and high q0; thick: the Sh = 0 and 20% shear curves.", b.to_uppercase()),
            a,
        );
        save(
            &format!("fig12-{b}-e"),
            format!(
                "Figure 12 ({}): void ratio against axial strain through shear and dissociation.",
                b.to_uppercase()
            ),
            e,
        );
    }
    // Figure 9: force chains.
    match fig9(r, dir) {
        Ok(list) => figs.extend(list),
        Err(why) => problems.push(format!("fig9: {why}")),
    }
    (figs, problems)
}

fn fig8(r: &Runs) -> (Result<Chart, String>, Result<Chart, String>) {
    let peak_state = |x: &RunData| -> Option<(f64, f64)> {
        let m = x.m()?;
        let c = x.curve.as_ref()?;
        let i = c.eps_a.iter().position(|&a| a >= m.eps_a_at_peak)?;
        Some((c.p[i] / 1e6, m.peak_q / 1e6))
    };
    let mut a = Chart::new("Peak strength", "p' at peak (MPa)", "q_max (MPa)");
    let mut any = false;
    for (k, (label, runs)) in [
        (
            "distributed, dense",
            r.of(Group::Distributed, |c| {
                c.density == Density::Dense && c.saturation > 0.0
            }),
        ),
        (
            "distributed, loose",
            r.of(Group::Distributed, |c| {
                c.density == Density::Loose && c.saturation > 0.0
            }),
        ),
        ("patchy, loose", r.of(Group::Patchy, |_| true)),
        ("hydrate-free", r.of(Group::Free, |_| true)),
    ]
    .into_iter()
    .enumerate()
    {
        let pts: Vec<(f64, f64)> = runs.iter().filter_map(|x| peak_state(x)).collect();
        any |= !pts.is_empty();
        a = a.with(Series::markers(label, pts).colored(k));
    }
    let mut b = Chart::new("Peak strength against Sh", "Sh (%)", "q_max (MPa)");
    let mut k = 0;
    for density in [Density::Dense, Density::Loose] {
        for s in super::STRESSES {
            let pts: Vec<(f64, f64)> = super::DISTRIBUTED_SH
                .iter()
                .filter_map(|&sh| {
                    r.dist(density, s, sh)
                        .and_then(|x| x.m())
                        .map(|m| (100.0 * sh, m.peak_q / 1e6))
                })
                .collect();
            b = b.with(Series::line(format!("distributed {} {} MPa", density.name(), s / 1e6), pts).colored(k));
            k += 1;
        }
    }
    for s in super::STRESSES {
        let pts: Vec<(f64, f64)> = super::PATCHY_SH
            .iter()
            .filter_map(|&sh| {
                r.patchy(s, sh, 15)
                    .and_then(|x| x.m())
                    .map(|m| (100.0 * sh, m.peak_q / 1e6))
            })
            .collect();
        b = b.with(Series::dashed(format!("patchy loose {} MPa", s / 1e6), pts).colored(k));
        k += 1;
    }
    if !any {
        let e = "no finished run with a peak".to_string();
        return (Err(e.clone()), Err(e));
    }
    (Ok(a), Ok(b))
}

fn fig11(r: &Runs, density: Density, fit: Option<E50Fit>) -> Result<Chart, String> {
    let mut c = Chart::new(
        format!("E50, distributed hydrate, {}", density.name()),
        "sigma'o (MPa)",
        "E50 (MPa)",
    );
    let mut any = false;
    for (k, &sh) in super::DISTRIBUTED_SH.iter().enumerate() {
        let pts: Vec<(f64, f64)> = super::STRESSES
            .iter()
            .filter_map(|&s| {
                r.dist(density, s, sh)
                    .and_then(|x| x.m())
                    .map(|m| (s / 1e6, m.e50 / 1e6))
            })
            .collect();
        any |= !pts.is_empty();
        c = c.with(Series::markers(sh_label(sh), pts).colored(k));
        if let Some(f) = fit {
            let line: Vec<(f64, f64)> = (0..=20)
                .map(|i| 1e5 + 9e5 * f64::from(i) / 20.0)
                .map(|s| (s / 1e6, f.eval(s, sh) / 1e6))
                .collect();
            c = c.with(Series::dashed(format!("eq. (2), {}", sh_label(sh)), line).colored(k));
        }
    }
    if !any {
        return Err("no finished distributed run".into());
    }
    Ok(c)
}

fn fig12(r: &Runs, boundary: &str) -> Result<(Chart, Chart), String> {
    let runs = r.of(Group::Dissociation, |c| {
        c.boundary
            .is_some_and(|b| format!("{b:?}").eq_ignore_ascii_case(boundary))
    });
    let runs: Vec<&RunData> = runs.into_iter().filter(|x| x.summary.is_some()).collect();
    if runs.is_empty() {
        return Err("no finished dissociation run".into());
    }
    let up = boundary.to_uppercase();
    let mut cs = Chart::new(
        format!("Dissociation under {up}: stresses"),
        "axial strain (%)",
        "stress (MPa)",
    );
    let mut ce = Chart::new(
        format!("Dissociation under {up}: void ratio"),
        "axial strain (%)",
        "void ratio e",
    );
    let mut k = 0;
    for (label, sh) in [("Sh = 0 shear", 0.0), ("Sh = 20% shear", 0.2)] {
        if let Some(x) = r.dist(Density::Loose, 1e6, sh).filter(|x| x.summary.is_some()) {
            let cols = read_columns(&x.dir.join("series.csv"), &["stage", "eps_a", "sigma_a", "void_ratio"])?;
            let rows = (0..cols[0].len()).filter(|&i| Stage::Shear.is(cols[0][i]));
            let (sa, e): (Vec<_>, Vec<_>) = rows
                .map(|i| ((pct(cols[1][i]), cols[2][i] / 1e6), (pct(cols[1][i]), cols[3][i])))
                .unzip();
            cs = cs.with(Series::line(format!("{label}: sigma_a"), sa).colored(k));
            ce = ce.with(Series::line(label, e).colored(k));
            k += 1;
        }
    }
    for x in runs {
        let cols = read_columns(
            &x.dir.join("series.csv"),
            &["stage", "eps_a", "sigma_a", "sigma_r", "void_ratio"],
        )?;
        let rows: Vec<usize> = (0..cols[0].len())
            .filter(|&i| Stage::Shear.is(cols[0][i]) || Stage::Dissociate.is(cols[0][i]))
            .collect();
        let level = if x.case.id.contains("high") {
            "high q0"
        } else {
            "low q0"
        };
        let pts = |j: usize, s: f64| {
            rows.iter()
                .map(|&i| (pct(cols[1][i]), cols[j][i] * s))
                .collect::<Vec<_>>()
        };
        cs = cs
            .with(Series::line(format!("{level}: sigma_a"), pts(2, 1e-6)).colored(k))
            .with(Series::dashed(format!("{level}: sigma_r"), pts(3, 1e-6)).colored(k));
        ce = ce.with(Series::line(level, pts(4, 1.0)).colored(k));
        k += 1;
    }
    Ok((cs, ce))
}

/// A snapshot of mineral-mineral contacts projected on the x-z plane.
struct Chains {
    /// (x, z, radius) of the grains in the slab, m.
    grains: Vec<(f64, f64, f64)>,
    /// (x1, z1, x2, z2, normal force N) of the contacts in the slab.
    lines: Vec<(f64, f64, f64, f64, f64)>,
    /// Step of the snapshot.
    step: u64,
}

/// The ascii numbers of the `<DataArray ... Name="name" ...>` of `text` (the first one;
/// `name` = "" picks the `<Points>` array).
fn data_array(text: &str, name: &str) -> Option<Vec<f64>> {
    let start = if name.is_empty() {
        let p = text.find("<Points>")?;
        p + text[p..].find("<DataArray")?
    } else {
        text.find(&format!("Name=\"{name}\""))?
    };
    let body = start + text[start..].find('>')? + 1;
    let end = body + text[body..].find("</DataArray>")?;
    text[body..end].split_whitespace().map(|t| t.parse().ok()).collect()
}

fn read_chains(run: &RunData, step: u64, mineral: f64) -> Result<Chains, String> {
    let vtk = run.dir.join("vtk");
    let read = |f: String| std::fs::read_to_string(vtk.join(&f)).map_err(|e| format!("{}: {e}", vtk.join(f).display()));
    let vtu = read(format!("particles_{step:06}.vtu"))?;
    let vtp = read(format!("contacts_{step:06}.vtp"))?;
    let bad = |w: &str| format!("{}: snapshot {step}: no {w}", run.dir.display());
    let pos = data_array(&vtu, "").ok_or_else(|| bad("points"))?;
    let radius = data_array(&vtu, "radius").ok_or_else(|| bad("radius"))?;
    let material = data_array(&vtu, "material").ok_or_else(|| bad("material"))?;
    let conn = data_array(&vtp, "connectivity").ok_or_else(|| bad("connectivity"))?;
    let fnorm = data_array(&vtp, "normal_force").ok_or_else(|| bad("normal_force"))?;
    let n = radius.len();
    if pos.len() != 3 * n || material.len() != n || conn.len() != 2 * fnorm.len() {
        return Err(format!(
            "{}: snapshot {step}: array lengths disagree",
            run.dir.display()
        ));
    }
    let mineral_r: Vec<f64> = (0..n).filter(|&i| material[i] == mineral).map(|i| radius[i]).collect();
    let d = 2.0 * mineral_r.iter().sum::<f64>() / mineral_r.len().max(1) as f64;
    // The slab |y| < d / 2 about the axis (the specimen is centred on x = y = 0).
    let in_slab = |i: usize| pos[3 * i + 1].abs() < 0.5 * d;
    let grains = (0..n)
        .filter(|&i| material[i] == mineral && in_slab(i))
        .map(|i| (pos[3 * i], pos[3 * i + 2], radius[i]))
        .collect();
    let mut lines = Vec::new();
    for (k, f) in fnorm.iter().enumerate() {
        let (a, b) = (conn[2 * k] as usize, conn[2 * k + 1] as usize);
        if a < n && b < n && material[a] == mineral && material[b] == mineral && in_slab(a) && in_slab(b) && *f > 0.0 {
            lines.push((pos[3 * a], pos[3 * a + 2], pos[3 * b], pos[3 * b + 2], *f));
        }
    }
    Ok(Chains { grains, lines, step })
}

/// Steps of the contact snapshots of a run, sorted.
fn snapshot_steps(run: &RunData) -> Vec<u64> {
    let mut steps: Vec<u64> = std::fs::read_dir(run.dir.join("vtk"))
        .map(|d| {
            d.filter_map(|e| e.ok())
                .filter_map(|e| {
                    let n = e.file_name().to_string_lossy().to_string();
                    n.strip_prefix("contacts_")?.strip_suffix(".vtp")?.parse().ok()
                })
                .collect()
        })
        .unwrap_or_default();
    steps.sort_unstable();
    steps
}

/// The snapshot step of `run` during shear whose q is nearest `q` (Pa), with that q.
fn snapshot_near_q(run: &RunData, q: f64) -> Result<(u64, f64), String> {
    let steps = snapshot_steps(run);
    let cols = read_columns(&run.dir.join("series.csv"), &["stage", "step", "q"])?;
    let mut best: Option<(u64, f64)> = None;
    for ((&stage, &step), &qi) in cols[0].iter().zip(&cols[1]).zip(&cols[2]) {
        let s = step as u64;
        let nearer = best.is_none_or(|(_, b)| (qi - q).abs() < (b - q).abs());
        if Stage::Shear.is(stage) && steps.binary_search(&s).is_ok() && nearer {
            best = Some((s, qi));
        }
    }
    best.ok_or_else(|| {
        format!(
            "{}: no snapshot at a shear row (run with --vtk-every)",
            run.dir.display()
        )
    })
}

fn mineral_index(run: &RunData) -> f64 {
    run.case
        .loaded()
        .ok()
        .and_then(|l| {
            let t = l.scene.triaxial.as_ref()?;
            l.scene.materials.iter().position(|m| m.name == t.material)
        })
        .unwrap_or(0) as f64
}

/// Figure 9: four panels (hydrate-free after consolidation and at q = 1.2 MPa,
/// distributed Sh = 20% and patchy Sh = 20% at q = 1.2 MPa), each the mineral-mineral
/// normal contact forces in a slab one mean diameter thick through the axis, projected
/// on the x-z plane; line width proportional to the force on one scale for all four.
fn fig9(r: &Runs, dir: &Path) -> Result<Vec<Figure>, String> {
    let pick = |g: Group| {
        r.0.iter()
            .find(|x| x.case.group == g && x.case.chains && x.summary.is_some())
    };
    // (stem, title, where from, chains)
    let mut panels: Vec<(String, String, String, Chains)> = Vec::new();
    let target = 1.2e6;
    if let Some(free) = pick(Group::Free) {
        let m = mineral_index(free);
        let first = *snapshot_steps(free)
            .first()
            .ok_or("the hydrate-free run has no snapshot")?;
        panels.push((
            "fig9a-free-consolidated".into(),
            "(a) hydrate-free, after consolidation to 1 MPa".into(),
            free.case.id.clone(),
            read_chains(free, first, m)?,
        ));
    }
    for (g, stem, what) in [
        (Group::Free, "fig9b-free-q", "(b) hydrate-free"),
        (Group::Distributed, "fig9c-distributed-q", "(c) distributed Sh = 20%"),
        (Group::Patchy, "fig9d-patchy-q", "(d) patchy Sh = 20%"),
    ] {
        if let Some(run) = pick(g) {
            let (step, q) = snapshot_near_q(run, target)?;
            panels.push((
                stem.into(),
                format!("{what}, at q = {:.2} MPa", q / 1e6),
                format!("{}; the snapshot nearest q = 1.2 MPa", run.case.id),
                read_chains(run, step, mineral_index(run))?,
            ));
        }
    }
    if panels.is_empty() {
        return Err("none of its three runs has finished".into());
    }
    // One force scale: the largest 99th percentile of the panels.
    let f_ref = panels
        .iter()
        .map(|p| {
            let mut f: Vec<f64> = p.3.lines.iter().map(|l| l.4).collect();
            f.sort_by(f64::total_cmp);
            f.get(f.len().saturating_sub(1) * 99 / 100).copied().unwrap_or(0.0)
        })
        .fold(0.0, f64::max)
        .max(1e-30);
    let mut out = Vec::new();
    for (stem, title, from, ch) in panels {
        let svg = chains_svg(&ch, &title, f_ref);
        let svg_path = dir.join(format!("{stem}.svg"));
        crate::atomic::write(&svg_path, &svg).map_err(|e| format!("{}: {e}", svg_path.display()))?;
        crate::record::plot::to_png(&svg, &dir.join(format!("{stem}.png"))).map_err(|e| e.to_string())?;
        out.push(Figure {
            stem,
            caption: format!(
                "Figure 9 {title} ({from}, step {}): normal forces between mineral grains in a slab one mean diameter thick through the axis (x-z plane), line width proportional to the force, {:.2} N = 4 px.",
                ch.step, f_ref
            ),
        });
    }
    Ok(out)
}

fn chains_svg(ch: &Chains, title: &str, f_ref: f64) -> String {
    let (w, h) = (520.0, 900.0);
    let (mut x0, mut x1, mut z0, mut z1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for &(x, z, r) in &ch.grains {
        x0 = x0.min(x - r);
        x1 = x1.max(x + r);
        z0 = z0.min(z - r);
        z1 = z1.max(z + r);
    }
    if !x0.is_finite() {
        (x0, x1, z0, z1) = (-1.0, 1.0, -1.0, 1.0);
    }
    let top = 40.0;
    let scale = ((w - 20.0) / (x1 - x0)).min((h - top - 10.0) / (z1 - z0));
    let px = |x: f64| 10.0 + (x - x0) * scale;
    let pz = |z: f64| h - 10.0 - (z - z0) * scale;
    let mut s = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<text x=\"10\" y=\"24\" font-size=\"13\" font-family=\"sans-serif\">{}</text>\n<g fill=\"none\" stroke=\"#ccc\" stroke-width=\"0.6\">\n",
        crate::harness::compare::report::html_escape(title)
    );
    for &(x, z, r) in &ch.grains {
        let _ = writeln!(
            s,
            "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"{:.1}\"/>",
            px(x),
            pz(z),
            r * scale
        );
    }
    s.push_str("</g>\n<g stroke=\"#b2182b\" stroke-linecap=\"round\">\n");
    for &(xa, za, xb, zb, f) in &ch.lines {
        let width = (4.0 * f / f_ref).clamp(0.2, 8.0);
        let _ = writeln!(
            s,
            "<line x1=\"{:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke-width=\"{width:.2}\"/>",
            px(xa),
            pz(za),
            px(xb),
            pz(zb)
        );
    }
    s.push_str("</g>\n</svg>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn data_array_reads_named_arrays_and_the_points() {
        let t = "<PointData><DataArray type=\"Float64\" Name=\"radius\" format=\"ascii\">\n1e-3 2e-3\n</DataArray></PointData>\n\
                 <Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n0 1 2\n3 4 5\n</DataArray>\n</Points>";
        assert_eq!(data_array(t, "radius"), Some(vec![1e-3, 2e-3]));
        assert_eq!(data_array(t, ""), Some(vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0]));
        assert_eq!(data_array(t, "force"), None);
    }
}
