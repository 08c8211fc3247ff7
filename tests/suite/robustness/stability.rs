//! `hydem stability` on its baseline case: the presets' time-step factor (0.3) is
//! stable with margin on the presets' grains at 1 MPa, and the table says so.

use crate::common::hydem;

#[test]
fn the_presets_time_step_is_stable_with_margin_on_the_baseline() {
    let tmp = crate::common::tempdir().unwrap();
    let o = hydem(300)
        .args(["stability", "--only", "baseline", "-o", tmp.path().to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(tmp.path().join("stability.json")).unwrap()).unwrap();
    let row = &rows[0];
    let f_star = row["f_star"].as_f64().expect("a stable factor was found");
    // The leapfrog bound of one spring is 2 (in units of sqrt(m / k)); a packing with
    // several contacts per grain is below it; the presets use 0.3.
    assert!(f_star > 0.3 && f_star < 2.0, "f* = {f_star}");
    for k in ["at_half", "at_nine_tenths"] {
        assert_eq!(row[k]["stable"], true, "{k}: {}", row[k]);
    }
    let stress = row["stress_reached"].as_f64().unwrap();
    assert!((stress / 1e6 - 1.0).abs() < 0.05, "confinement reached {stress} Pa");
    let md = std::fs::read_to_string(tmp.path().join("stability.md")).unwrap();
    assert!(md.contains("| baseline |"), "{md}");
}
