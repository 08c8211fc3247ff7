use super::*;

#[test]
fn readings_parse_and_refuse_unknown_atoms() {
    let r = Reading::parse("kn-1e5+fixed-rate+loose-cf0.2").unwrap();
    assert_eq!(
        r.atoms,
        vec![
            Atom::Stiffness(1e5),
            Atom::FixedRate,
            Atom::LooseConsolidationFriction(0.2)
        ]
    );
    assert_eq!(Reading::parse("literal").unwrap().stiffness(), Some(1e7));
    assert!(Reading::parse("kn-1e5+fixed-rate").unwrap().stiffness().is_none());
    let e = Reading::parse("kn-1e5+softer").unwrap_err().to_string();
    assert!(e.contains("unknown atom `softer`"), "{e}");
    assert!(Reading::parse("kn-0").is_err());
    for id in DEFAULT_READINGS {
        Reading::parse(id).unwrap();
    }
}

#[test]
fn a_reading_changes_what_it_says_and_nothing_else() {
    let cases = matrix(
        Scale::Small,
        &[Reading::parse("kn-1e5+loose-cf0.2+viscous-0.1").unwrap()],
        &[2],
        "",
    )
    .unwrap();
    assert_eq!(cases.len(), 6);
    let base: Vec<Case> = super::super::matrix(Scale::Small)
        .unwrap()
        .into_iter()
        .filter(|c| c.group == Group::Free)
        .collect();
    for (c, b) in cases.iter().zip(&base) {
        let s = crate::compile::scene::parse(&c.case.scene, "x").unwrap();
        let sb = crate::compile::scene::parse(&b.scene, "y").unwrap();
        assert!(s.materials.iter().all(|m| m.kn == Some(1e5) && m.ks == Some(1e5)));
        let (t, tb) = (s.triaxial.unwrap(), sb.triaxial.unwrap());
        assert_eq!(t.seed, 2);
        assert_eq!(s.damping.local, 0.0);
        assert_eq!(s.damping.normal_ratio, Some(0.1));
        match c.case.density {
            Density::Loose => assert_eq!(t.consolidation_friction, Some(0.2)),
            Density::Dense => assert_eq!(t.consolidation_friction, tb.consolidation_friction),
        }
        assert_eq!(t.confining, tb.confining);
        assert_eq!(t.inertial_number, tb.inertial_number);
        assert!(c.case.id.starts_with("kn-1e5+loose-cf0.2+viscous-0.1--free-") && c.case.id.ends_with("-s2"));
    }
}

#[test]
fn hertz_readings_set_the_law_the_modulus_and_the_guard() {
    use crate::solver::registry::LawName;
    for (id, law, nu) in [
        ("hertz-1.2e9", LawName::HertzMindlin, HERTZ_POISSON),
        ("hertz-1.2e9+nu-0.3+rolling-0.05", LawName::HertzRolling, 0.3),
        ("rolling-0.05+hertz-1.2e9", LawName::HertzRolling, HERTZ_POISSON),
    ] {
        let cases = matrix(Scale::Small, &[Reading::parse(id).unwrap()], &[1], "dense-1mpa").unwrap();
        assert_eq!(cases.len(), 1, "{id}");
        let s = crate::compile::scene::parse(&cases[0].case.scene, "x").unwrap();
        assert_eq!(s.contact.law, law, "{id}");
        assert!(
            s.materials
                .iter()
                .all(|m| m.young == Some(1.2e9) && m.poisson == Some(nu)),
            "{id}"
        );
        assert_eq!(s.guards.overlap, READING_OVERLAP_GUARD, "{id}");
    }
    let e = Reading::parse("nu-0.3").unwrap_err().to_string();
    assert!(e.contains("nu-X needs hertz-E"), "{e}");
    let e = Reading::parse("hertz-1e9+kn-1e5").unwrap_err().to_string();
    assert!(e.contains("for the linear law"), "{e}");
    assert!(Reading::parse("hertz-1e9+nu-0.5").is_err());
}

#[test]
fn kappa_scales_the_stiffness_with_the_stress_and_fixed_rate_holds_one_rate() {
    let cases = matrix(
        Scale::Small,
        &[Reading::parse("kappa-100+fixed-rate").unwrap()],
        &[1],
        "dense",
    )
    .unwrap();
    let mut rates = Vec::new();
    for c in &cases {
        let s = crate::compile::scene::parse(&c.case.scene, "x").unwrap();
        let t = s.triaxial.unwrap();
        let d = 0.5 * (t.diameter_min + t.diameter_max);
        let kn = s.materials[0].kn.unwrap();
        // Ball rule: the contact value is half the ball value.
        assert!((0.5 * kn / (t.confining * d) / 100.0 - 1.0).abs() < 1e-12);
        rates.push(t.strain_rate.unwrap());
        assert!(t.inertial_number.is_none());
    }
    assert!(rates.iter().all(|&r| r == rates[0]) && rates.len() == 3);
}

#[test]
fn the_first_row_and_smoothed_e50_read_a_linear_rise_exactly() {
    // q = 1 MPa + 100 MPa eps up to the peak at 2%: from the first row E50 is the
    // slope; from the origin it is q_half / eps_50.
    let mut c = analysis::Curve::default();
    for k in 0..=100 {
        let e = 0.0004 * k as f64;
        c.eps_a.push(e);
        c.q.push(1e6 + 1e8 * e.min(0.02));
        c.p.push(1e6);
        c.eps_v.push(0.0);
        c.e.push(0.6);
    }
    let peak = 3e6;
    assert!((e50_first_row(&c, peak).unwrap() / 1e8 - 1.0).abs() < 1e-9);
    let origin = 1.5e6 / 0.005;
    assert!((e50_smoothed(&c, peak).unwrap() / origin - 1.0).abs() < 0.05);
}
