//! The report built from the runs: every published number beside ours, the
//! qualitative claims judged, equation (2) fitted, the CSL by habit and Sh, the run table.

use super::*;

/// Build the report from the runs (no files).
pub fn build(scale: super::super::Scale, runs: &[RunData]) -> PaperReport {
    let r = Runs(runs);
    let mut numbers = Vec::new();
    let mut claims = Vec::new();
    let small = scale == super::super::Scale::Small;
    let size_note = if small {
        " (small specimens: a few hundred grains, wide seed scatter)"
    } else {
        ""
    };

    // Porosities after 1 MPa.
    for (density, published) in [(Density::Dense, 0.361), (Density::Loose, 0.393)] {
        let run = r.free(density, 1e6);
        numbers.push(NumberRow::new(
            &format!("porosity after 1 MPa, {} (interior)", density.name()),
            published,
            run.and_then(|x| x.s().and_then(|s| s.porosity_interior_consolidated)),
            "",
            Some((0.01, false)),
            &format!("inside a cylinder 2 mean diameters clear of walls and platens; ±0.01: seed scatter of the packing and the unstated measurement region{size_note}"),
        ));
        numbers.push(NumberRow::new(
            &format!("porosity after 1 MPa, {} (whole specimen)", density.name()),
            published,
            run.and_then(|x| x.s().and_then(|s| s.porosity_consolidated)),
            "",
            None,
            "shown, not judged: the wall layers raise it (the paper's value is read as interior)",
        ));
    }

    // Hydrate-free CSL.
    let free_runs = r.of(Group::Free, |_| true);
    let free_csl = csl_of(&free_runs);
    let csl_note = format!(
        "CSL through the end states (eps_a >= 15%) of the six hydrate-free runs, e of the whole specimen{size_note}"
    );
    numbers.push(NumberRow::new(
        "hydrate-free lambda (log10)",
        0.103,
        free_csl.as_ref().map(|f| f.lambda),
        "",
        Some((0.3, true)),
        &format!("{csl_note}; ±30%: lambda rests on three stress levels per density"),
    ));
    numbers.push(NumberRow::new(
        "hydrate-free Gamma",
        0.959,
        free_csl.as_ref().map(|f| f.gamma),
        "",
        Some((0.05, false)),
        &format!("{csl_note}; ±0.05 in e: seed scatter of e_cs"),
    ));
    // The same CSL with e of the interior region (summary.json's e_cs_interior).
    let interior_runs: Vec<RunData> = free_runs
        .iter()
        .map(|x| {
            let mut x = (*x).clone();
            match (x.s().and_then(|s| s.e_cs_interior), x.metrics.as_mut()) {
                (Some(e), Ok(m)) if e.is_finite() => m.e_cs = e,
                _ => x.metrics = Err("no interior void ratio".into()),
            }
            x
        })
        .collect();
    let interior_csl = csl_of(&interior_runs.iter().collect::<Vec<_>>());
    for (what, published, ours) in [
        (
            "hydrate-free lambda (log10), interior region",
            0.103,
            interior_csl.as_ref().map(|f| f.lambda),
        ),
        (
            "hydrate-free Gamma, interior region",
            0.959,
            interior_csl.as_ref().map(|f| f.gamma),
        ),
    ] {
        numbers.push(NumberRow::new(
            what,
            published,
            ours,
            "",
            None,
            "shown, not judged: e inside the region two mean diameters clear of the walls (see docs/fidelity.md for \
             which reading the study chose)",
        ));
    }
    numbers.push(NumberRow::new(
        "hydrate-free phi_cs",
        25.0,
        free_csl.as_ref().map(|f| f.phi_cs_deg),
        "deg",
        Some((3.0, false)),
        &format!("{csl_note}; ±3 deg: end states not all steady at 20%"),
    ));
    numbers.push(NumberRow::new(
        "hydrate-free M",
        0.984,
        free_csl.as_ref().map(|f| f.m),
        "",
        Some((0.12, false)),
        "as phi_cs (±0.12 in M is ±3 deg near 25 deg)",
    ));

    // Patchy CSL by Sh (15 clusters, loose, three stresses).
    let patchy_fit = |sh: f64| -> Option<CslFit> {
        let rs: Vec<&RunData> = super::super::STRESSES
            .iter()
            .filter_map(|&s| r.patchy(s, sh, 15))
            .collect();
        csl_of(&rs)
    };
    let patchy: Vec<(f64, Option<CslFit>)> = super::super::PATCHY_SH.iter().map(|&sh| (sh, patchy_fit(sh))).collect();
    let p_at = |sh: f64| patchy.iter().find(|p| p.0 == sh).and_then(|p| p.1.clone());
    numbers.push(NumberRow::new(
        "patchy phi_cs, Sh = 0",
        25.0,
        p_at(0.0).map(|f| f.phi_cs_deg),
        "deg",
        Some((3.0, false)),
        "the hydrate-free loose runs at three stresses; ±3 deg as above",
    ));
    numbers.push(NumberRow::new(
        "patchy phi_cs, Sh = 50%",
        41.0,
        p_at(0.5).map(|f| f.phi_cs_deg),
        "deg",
        Some((3.0, false)),
        "patchy Sh = 50%, 15 clusters, three stresses; ±3 deg as above",
    ));
    numbers.push(NumberRow::new(
        "patchy M, Sh = 50%",
        1.679,
        p_at(0.5).map(|f| f.m),
        "",
        Some((0.15, false)),
        "as phi_cs (±0.15 in M is about ±3 deg near 41 deg)",
    ));
    for sh in [0.2, 0.5] {
        numbers.push(NumberRow::new(
            &format!("patchy apparent cohesion, Sh = {:.0}%", 100.0 * sh),
            0.0,
            p_at(sh).map(|f| f.coulomb_c / 1e3),
            "kPa",
            Some((50.0, false)),
            "Coulomb intercept of the CSL; 'about zero' read as within 50 kPa (5% of the largest sigma'o)",
        ));
    }

    // E50: equation (2) fitted per density, and hydrate-free values.
    let mut e50_fits = Vec::new();
    let published = [
        (Density::Dense, [0.41e6, 0.69, 0.004, 0.5]),
        (Density::Loose, [0.72e6, 0.50, 0.02, 1.2]),
    ];
    for (density, [a, b, c, d]) in published {
        let pts: Vec<(f64, f64, f64)> = r
            .of(Group::Distributed, |x| x.density == density)
            .into_iter()
            .filter_map(|x| x.m().map(|m| (x.case.confining, x.case.saturation, m.e50)))
            .collect();
        let fit = fit_e50(&pts);
        let n_label = if density == Density::Dense {
            "n = 0.361"
        } else {
            "n = 0.393"
        };
        for (name, p, ours, unit, scale_to) in [
            ("a", a, fit.map(|f| f.a), "MPa", 1e-6),
            ("b", b, fit.map(|f| f.b), "", 1.0),
            ("c", c, fit.map(|f| f.c), "", 1.0),
            ("d", d, fit.map(|f| f.d), "", 1.0),
        ] {
            numbers.push(NumberRow::new(
                &format!("E50 equation (2), {n_label} ({}): {name}", density.name()),
                p * scale_to,
                ours.map(|o| o * scale_to),
                unit,
                None,
                "fitted to our distributed runs of this porosity (every Sh and stress the matrix has); shown, not judged: the four are correlated, the equation is judged below",
            ));
        }
        // The two equations compared where the matrix has runs.
        let rms = fit.map(|f| {
            let mut s = 0.0;
            let mut k = 0;
            for sigma in super::super::STRESSES {
                for sh in super::super::DISTRIBUTED_SH {
                    s += (f.eval(sigma, sh) / eq2(a, b, c, d, sigma, sh) - 1.0).powi(2);
                    k += 1;
                }
            }
            (s / k as f64).sqrt()
        });
        numbers.push(NumberRow::new(
            &format!("E50 equation (2), {n_label}: rms relative difference ours vs paper over the matrix"),
            0.0,
            rms,
            "",
            Some((0.3, false)),
            "both equations at the 12 (sigma'o, Sh) points; ±30%: E50 is read at a fraction of a percent of strain",
        ));
        e50_fits.push((density.name().to_string(), fit));
        let free_pts: &[(f64, f64)] = if density == Density::Dense {
            &[(1e6, 48.0), (1e5, 9.8)]
        } else {
            &[(1e6, 23.0)]
        };
        for &(sigma, value) in free_pts {
            numbers.push(NumberRow::new(
                &format!("E50 hydrate-free, {n_label}, {} MPa", sigma / 1e6),
                value,
                mpa(r.free(density, sigma).and_then(|x| x.m()).map(|m| m.e50)),
                "MPa",
                Some((0.3, true)),
                &format!("free-{} run; ±30% as above", density.name()),
            ));
        }
    }

    // Distributed CSL by Sh (per density).
    let mut csl = Vec::new();
    for density in [Density::Dense, Density::Loose] {
        for sh in super::super::DISTRIBUTED_SH {
            let rs: Vec<&RunData> = super::super::STRESSES
                .iter()
                .filter_map(|&s| r.dist(density, s, sh))
                .collect();
            csl.push((
                format!("distributed {} Sh = {:.0}%", density.name(), 100.0 * sh),
                csl_of(&rs),
            ));
        }
    }
    for (sh, f) in &patchy {
        csl.push((format!("patchy loose 15 clusters Sh = {:.0}%", 100.0 * sh), f.clone()));
    }
    let dist_csl = |density: Density, sh: f64| {
        let label = format!("distributed {} Sh = {:.0}%", density.name(), 100.0 * sh);
        csl.iter().find(|c| c.0 == label).and_then(|c| c.1.clone())
    };
    for density in [Density::Dense, Density::Loose] {
        // The Sh values with a CSL (three stresses at full scale; Sh = 0 and 20% at small).
        let fits: Vec<(f64, CslFit)> = super::super::DISTRIBUTED_SH
            .iter()
            .filter_map(|&sh| dist_csl(density, sh).map(|f| (sh, f)))
            .collect();
        let ends = (fits.len() >= 2 && fits[0].0 == 0.0).then(|| (&fits[0], &fits[fits.len() - 1]));
        let hi = ends.map_or("-".into(), |e| format!("{:.0}%", 100.0 * e.1 .0));
        claims.push(Claim {
            claim: format!("distributed: phi_cs almost unchanged by Sh ({})", density.name()),
            criterion: "|phi_cs(largest Sh with a CSL) - phi_cs(Sh = 0)| <= 3 deg".into(),
            evidence: format!(
                "phi_cs {} deg at Sh = 0, {} deg at {hi}",
                ends.map_or("-".into(), |e| sig(e.0 .1.phi_cs_deg)),
                ends.map_or("-".into(), |e| sig(e.1 .1.phi_cs_deg)),
            ),
            flag: Flag::of(ends.map(|(a, b)| (a.1.phi_cs_deg - b.1.phi_cs_deg).abs() <= 3.0)),
        });
        claims.push(Claim {
            claim: format!("distributed: apparent cohesion grows with Sh ({})", density.name()),
            criterion:
                "the Coulomb intercept c rises strictly over the Sh values with a CSL (Sh = 0 and at least one more)"
                    .into(),
            evidence: fits
                .iter()
                .map(|(sh, f)| format!("c = {} kPa at Sh = {:.0}%", sig(f.coulomb_c / 1e3), 100.0 * sh))
                .collect::<Vec<_>>()
                .join(", "),
            flag: Flag::of(ends.map(|_| fits.windows(2).all(|w| w[1].1.coulomb_c > w[0].1.coulomb_c))),
        });
        claims.push(Claim {
            claim: format!(
                "distributed: lambda and Gamma change markedly with Sh ({})",
                density.name()
            ),
            criterion: "largest Sh with a CSL against Sh = 0: lambda changes by 25% (at least 0.0025) or Gamma by 0.05"
                .into(),
            evidence: format!(
                "lambda {} -> {}, Gamma {} -> {} (Sh = 0 -> {hi})",
                ends.map_or("-".into(), |e| sig(e.0 .1.lambda)),
                ends.map_or("-".into(), |e| sig(e.1 .1.lambda)),
                ends.map_or("-".into(), |e| sig(e.0 .1.gamma)),
                ends.map_or("-".into(), |e| sig(e.1 .1.gamma)),
            ),
            flag: Flag::of(ends.map(|(a, b)| {
                (b.1.lambda - a.1.lambda).abs() >= 0.25 * a.1.lambda.abs().max(0.01)
                    || (b.1.gamma - a.1.gamma).abs() >= 0.05
            })),
        });
    }

    // Distributed runs whose hydrate did not fit (the Sh asked was not formed).
    let unfit: Vec<String> = runs
        .iter()
        .filter(|x| x.case.group == Group::Distributed)
        .filter_map(|x| {
            let f = x.s()?.hydrate.as_ref()?.formation.as_ref()?;
            (!f.fits).then(|| format!("{} reached {:.3}", x.case.id, f.saturation_placement))
        })
        .collect();
    // Trends with Sh (distributed, every density and stress).
    let series = |metric: &dyn Fn(&TestMetrics) -> f64| -> Vec<(String, Vec<Option<f64>>)> {
        let mut out = Vec::new();
        for density in [Density::Dense, Density::Loose] {
            for sigma in super::super::STRESSES {
                let v = super::super::DISTRIBUTED_SH
                    .iter()
                    .map(|&sh| r.dist(density, sigma, sh).and_then(|x| x.m()).map(metric))
                    .collect();
                out.push((format!("{} {} MPa", density.name(), sigma / 1e6), v));
            }
        }
        out
    };
    for (what, metric, scale_to, unit) in [
        (
            "stiffness E50",
            &(|m: &TestMetrics| m.e50) as &dyn Fn(&TestMetrics) -> f64,
            1e-6,
            "MPa",
        ),
        ("peak strength", &|m: &TestMetrics| m.peak_q, 1e-6, "MPa"),
        (
            "dilation (largest -d eps_v / d eps_a)",
            &|m: &TestMetrics| m.max_dilatancy,
            1.0,
            "",
        ),
    ] {
        let s = series(metric);
        let judged: Vec<bool> = s
            .iter()
            .filter(|(_, v)| v.iter().all(Option::is_some))
            .map(|(_, v)| v.windows(2).all(|w| w[1] > w[0]))
            .collect();
        let ok = (!judged.is_empty()).then(|| judged.iter().all(|&b| b));
        // A rise over an Sh that was not formed is not the paper's rise.
        let ok = ok.map(|b| b && unfit.is_empty());
        let mut evidence = s
            .iter()
            .map(|(k, v)| format!("{k}: {} {unit}", list(v, scale_to)))
            .collect::<Vec<_>>()
            .join("; ");
        if !unfit.is_empty() {
            evidence += &format!("; Sh not formed (so not judged true): {}", unfit.join(", "));
        }
        claims.push(Claim {
            claim: format!("{what} rises with Sh (distributed)"),
            criterion: "rises strictly over Sh = 0, 5, 20, 50% in every density and stress with all four runs, every \
                        Sh formed"
                .into(),
            evidence,
            flag: Flag::of(ok),
        });
    }
    // With density: dense above loose at equal stress and Sh.
    let mut pairs = Vec::new();
    for sigma in super::super::STRESSES {
        for sh in super::super::DISTRIBUTED_SH {
            if let (Some(d), Some(l)) = (
                r.dist(Density::Dense, sigma, sh).and_then(|x| x.m()),
                r.dist(Density::Loose, sigma, sh).and_then(|x| x.m()),
            ) {
                pairs.push((d.peak_q > l.peak_q, d.e50 > l.e50, d.max_dilatancy > l.max_dilatancy));
            }
        }
    }
    claims.push(Claim {
        claim: "stiffness, peak strength and dilation rise with density".into(),
        criterion: "dense above loose in E50, peak q and largest dilatancy for every (stress, Sh) pair run".into(),
        evidence: format!(
            "{} pairs: peak q {} / E50 {} / dilatancy {} of them dense > loose",
            pairs.len(),
            pairs.iter().filter(|p| p.0).count(),
            pairs.iter().filter(|p| p.1).count(),
            pairs.iter().filter(|p| p.2).count()
        ),
        flag: Flag::of((!pairs.is_empty()).then(|| pairs.iter().all(|p| p.0 && p.1 && p.2))),
    });
    // Dense softens, loose contracts.
    let dense: Vec<&TestMetrics> = super::super::STRESSES
        .iter()
        .filter_map(|&s| r.free(Density::Dense, s).and_then(|x| x.m()))
        .collect();
    claims.push(Claim {
        claim: "dense sand softens after the peak".into(),
        criterion: "q at critical state (mean over eps_a >= 15%) below 95% of the peak in every hydrate-free dense run"
            .into(),
        evidence: dense
            .iter()
            .map(|m| format!("q_cs / q_peak = {:.3}", m.q_cs / m.peak_q))
            .collect::<Vec<_>>()
            .join(", "),
        flag: Flag::of((dense.len() == 3).then(|| dense.iter().all(|m| m.q_cs < 0.95 * m.peak_q))),
    });
    let loose: Vec<(f64, f64)> = super::super::STRESSES
        .iter()
        .filter_map(|&s| r.free(Density::Loose, s))
        .filter_map(|x| x.curve.as_ref())
        .map(|c| {
            let max = c.eps_v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (max, c.eps_v.last().copied().unwrap_or(f64::NAN))
        })
        .collect();
    claims.push(Claim {
        claim: "loose sand contracts monotonically".into(),
        criterion: "in every hydrate-free loose run the volumetric strain never falls more than 0.002 below its running maximum (no dilation phase), judged at the end".into(),
        evidence: loose
            .iter()
            .map(|(m, e)| format!("max eps_v {:.4}, final {:.4}", m, e))
            .collect::<Vec<_>>()
            .join("; "),
        flag: Flag::of((loose.len() == 3).then(|| loose.iter().all(|(m, e)| m - e <= 0.002))),
    });
    // Patchy against distributed (Sh = 20%, loose).
    let mut ratios = Vec::new();
    for sigma in super::super::STRESSES {
        if let (Some(p), Some(d)) = (
            r.patchy(sigma, 0.2, 15).and_then(|x| x.m()),
            r.dist(Density::Loose, sigma, 0.2).and_then(|x| x.m()),
        ) {
            ratios.push(p.peak_q / d.peak_q);
        }
    }
    claims.push(Claim {
        claim: "patchy strength slightly below distributed for Sh < 50%".into(),
        criterion: format!(
            "peak q patchy / distributed at Sh = 20% (loose, each stress) in [0.75, 1){}",
            if small {
                "; the small scale compares a D 6 mm patchy with a D 4 mm distributed specimen"
            } else {
                ""
            }
        ),
        evidence: format!(
            "ratios {}",
            ratios.iter().map(|x| format!("{x:.3}")).collect::<Vec<_>>().join(", ")
        ),
        flag: Flag::of((!ratios.is_empty()).then(|| ratios.iter().all(|x| (0.75..1.0).contains(x)))),
    });
    // Clusters.
    let cl: Vec<(f64, f64, f64)> = super::super::CLUSTERS
        .iter()
        .filter_map(|&c| {
            r.patchy(1e6, 0.2, c)
                .and_then(|x| x.m())
                .map(|m| (c as f64, m.peak_q, m.max_dilatancy))
        })
        .collect();
    let rho_q = spearman(&cl.iter().map(|x| (x.0, x.1)).collect::<Vec<_>>());
    let rho_d = spearman(&cl.iter().map(|x| (x.0, x.2)).collect::<Vec<_>>());
    claims.push(Claim {
        claim: "at equal Sh, more and smaller clusters give higher strength and dilation".into(),
        criterion: "Spearman rank correlation of the cluster count (5-25, Sh = 20%, 1 MPa) with peak q and with the largest dilatancy both > 0".into(),
        evidence: format!(
            "{} runs; rho(peak q) = {}, rho(dilatancy) = {}; peak q {} MPa",
            cl.len(),
            rho_q.map_or("-".into(), |x| format!("{x:.2}")),
            rho_d.map_or("-".into(), |x| format!("{x:.2}")),
            cl.iter().map(|x| format!("{:.3}", x.1 / 1e6)).collect::<Vec<_>>().join(", ")
        ),
        flag: Flag::of((cl.len() == super::super::CLUSTERS.len()).then(|| rho_q.unwrap_or(0.0) > 0.0 && rho_d.unwrap_or(0.0) > 0.0)),
    });
    // Seeds of the patchy base case.
    let seeds: Vec<f64> = r
        .of(Group::Patchy, |c| {
            c.confining == 1e6 && c.saturation == 0.2 && c.clusters == Some(15)
        })
        .into_iter()
        .filter_map(|x| x.m().map(|m| m.peak_q))
        .collect();
    if let Some(s) = crate::harness::compare::Stat::of(&seeds) {
        claims.push(Claim {
            claim: "patch positions matter in small specimens (spread over seeds)".into(),
            criterion: "shown, not judged: peak q over the seeds of the patchy base case".into(),
            evidence: format!("{} seeds: {:.3} ± {:.3} MPa", seeds.len(), s.mean / 1e6, s.sd / 1e6),
            flag: Flag::NotJudged,
        });
    }

    // Dissociation.
    let free_strength = r.dist(Density::Loose, 1e6, 0.0).and_then(|x| x.m()).map(|m| m.peak_q);
    let diss = |b: &str| {
        r.of(Group::Dissociation, |c| {
            c.boundary.is_some_and(|x| format!("{x:?}").eq_ignore_ascii_case(b))
        })
    };
    let cs = diss("cs");
    let cs_ok: Vec<bool> = cs
        .iter()
        .filter_map(|x| {
            let ev = [x.diss_strain(0, 1)?, x.diss_strain(1, 1)?];
            let q0 = x.diss().and_then(|d| finite(d.deviatoric[1]))?;
            let failed = x.diss().map(|d| d.failed)?;
            let fs = free_strength?;
            Some(ev[1] > ev[0] && failed == (q0 > fs))
        })
        .collect();
    claims.push(Claim {
        claim: "CS: contraction; failure only if q exceeds the hydrate-free strength".into(),
        criterion: "for both levels: eps_v rises during dissociation, and the run fails exactly when q0 is above the peak q of the same specimen without hydrate".into(),
        evidence: dissociation_evidence(&cs, free_strength),
        flag: Flag::of((cs_ok.len() == 2).then(|| cs_ok.iter().all(|&b| b))),
    });
    let zs = diss("zs");
    let zs_ok: Vec<bool> = zs
        .iter()
        .filter_map(|x| {
            let s = [
                x.diss_stress(0, 0)?,
                x.diss_stress(0, 1)?,
                x.diss_stress(1, 0)?,
                x.diss_stress(1, 1)?,
            ];
            Some(s[2] <= 0.5 * s[0] && s[3] <= 0.5 * s[1])
        })
        .collect();
    claims.push(Claim {
        claim: "ZS: vertical and lateral stresses fall sharply".into(),
        criterion: "for both levels: sigma_a and sigma_r at the end at most half their values at the start".into(),
        evidence: dissociation_evidence(&zs, free_strength),
        flag: Flag::of((zs_ok.len() == 2).then(|| zs_ok.iter().all(|&b| b))),
    });
    let k0 = diss("k0");
    let k0_ok: Vec<bool> = k0
        .iter()
        .filter_map(|x| {
            let ea = [x.diss_strain(0, 0)?, x.diss_strain(1, 0)?];
            Some(ea[1] > ea[0] + 1e-3 && !x.diss().map(|d| d.failed)?)
        })
        .collect();
    claims.push(Claim {
        claim: "K0: vertical contraction without failure".into(),
        criterion: "for both levels: axial strain grows by more than 0.1% during dissociation and the run does not fail".into(),
        evidence: dissociation_evidence(&k0, free_strength),
        flag: Flag::of((k0_ok.len() == 2).then(|| k0_ok.iter().all(|&b| b))),
    });

    let run_rows = runs
        .iter()
        .map(|x| RunRow {
            id: x.case.id.clone(),
            status: match (&x.summary, &x.metrics) {
                (None, Err(e)) => e.clone(),
                (_, Err(e)) if x.case.group == Group::Dissociation => format!("finished (dissociation; {e})"),
                (_, Err(e)) => format!("finished, no metrics: {e}"),
                _ => "finished".into(),
            },
            particles: x.s().and_then(|s| s.particles).map(|v| v as f64),
            steps: x.s().and_then(|s| s.steps).map(|v| v as f64),
            wall_s: x.wall(),
            inertial_number: x.s().and_then(|s| s.inertial_number),
            peak_q: x.m().map(|m| m.peak_q),
            e50: x.m().map(|m| m.e50),
            secant: [
                x.m().and_then(|m| finite(m.secant_01)),
                x.m().and_then(|m| finite(m.secant_05)),
            ],
            cs_dilatancy: x.m().and_then(|m| finite(m.cs_dilatancy)),
            formation: x.s().and_then(|s| s.hydrate.as_ref()?.formation.clone()),
        })
        .collect();
    PaperReport {
        scale,
        numbers,
        claims,
        e50_fits,
        csl,
        runs: run_rows,
        figures: Vec::new(),
    }
}

fn dissociation_evidence(runs: &[&RunData], free: Option<f64>) -> String {
    let mut parts: Vec<String> = runs
        .iter()
        .map(|x| {
            let n = |v: Option<f64>| v.map_or("-".into(), |v| format!("{:.3}", v / 1e6));
            let e = |v: Option<f64>| v.map_or("-".into(), |v| format!("{v:.4}"));
            format!(
                "{}: q0 {} MPa, sigma_a {} -> {} MPa, sigma_r {} -> {} MPa, eps_a {} -> {}, eps_v {} -> {}, failed {}",
                x.case.id,
                n(x.diss().and_then(|d| finite(d.deviatoric[1]))),
                n(x.diss_stress(0, 0)),
                n(x.diss_stress(1, 0)),
                n(x.diss_stress(0, 1)),
                n(x.diss_stress(1, 1)),
                e(x.diss_strain(0, 0)),
                e(x.diss_strain(1, 0)),
                e(x.diss_strain(0, 1)),
                e(x.diss_strain(1, 1)),
                x.diss().map(|d| d.failed).map_or("-".into(), |b| b.to_string())
            )
        })
        .collect();
    if let Some(f) = free {
        parts.push(format!("hydrate-free strength {:.3} MPa", f / 1e6));
    }
    parts.join("; ")
}

fn list(v: &[Option<f64>], scale: f64) -> String {
    v.iter()
        .map(|x| x.map_or("-".into(), |x| sig(x * scale)))
        .collect::<Vec<_>>()
        .join(", ")
}
