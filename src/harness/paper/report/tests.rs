use super::*;

#[test]
fn fit_e50_recovers_the_papers_dense_parameters_from_their_own_equation() {
    let (a, b, c, d) = (0.41e6, 0.69, 0.004, 0.5);
    let mut pts = Vec::new();
    for s in super::super::STRESSES {
        for sh in super::super::DISTRIBUTED_SH {
            pts.push((s, sh, eq2(a, b, c, d, s, sh)));
        }
    }
    let f = fit_e50(&pts).unwrap();
    assert!((f.b - b).abs() < 0.006 && (f.d - d).abs() < 0.006, "{f:?}");
    assert!((f.a / a - 1.0).abs() < 0.03 && (f.c / c - 1.0).abs() < 0.03, "{f:?}");
    assert!(f.rms_rel < 0.01, "{f:?}");
    // Without a hydrate-free point the split into the two terms is not identified.
    let hyd: Vec<_> = pts.iter().copied().filter(|p| p.1 > 0.0).collect();
    assert!(fit_e50(&hyd).is_none());
}

#[test]
fn spearman_of_monotone_and_reversed_pairs() {
    let up: Vec<(f64, f64)> = (0..5).map(|i| (i as f64, (i * i) as f64)).collect();
    assert_eq!(spearman(&up), Some(1.0));
    let down: Vec<(f64, f64)> = up.iter().map(|p| (p.0, -p.1)).collect();
    assert_eq!(spearman(&down), Some(-1.0));
    assert_eq!(spearman(&up[..2]), None);
}

#[test]
fn a_number_row_is_flagged_against_its_tolerance() {
    let r = NumberRow::new("x", 0.361, Some(0.365), "", Some((0.01, false)), "");
    assert_eq!(r.flag, Flag::Pass);
    let r = NumberRow::new("x", 48.0, Some(2877.0), "MPa", Some((0.3, true)), "");
    assert_eq!(r.flag, Flag::Fail);
    let r = NumberRow::new("x", 48.0, None, "MPa", Some((0.3, true)), "");
    assert_eq!(r.flag, Flag::NotJudged);
    assert_eq!(r.cells()[2], "not run");
}
