//! The two-body checks of `hydem verify` run in YADE and LIGGGHTS as well
//! (`hydem verify --codes rust,yade,liggghts`): the same scenes written as elementary
//! decks, the same observables computed from each code's `trajectory.csv` (one row per
//! sphere and step), one table beside the analytical and Rust values.
//!
//! Check (e) runs in the decks with the sphere moving over a plane at rest (their
//! planes cannot move): the same relative motion as the Rust check's moving plane.
//! Check (g), the cohesive bond, runs in YADE only (LIGGGHTS has no breakable bond in
//! its Debian build): its rows show no LIGGGHTS value ("n/a") and are judged on the
//! codes that express them.

use super::{normal_impact_plane_case, normal_impact_spheres_case, oblique_impact_case, Row};
use crate::compile::scene::Scene;
use crate::harness::deck::reference::ReferenceError;
use crate::harness::deck::{self, runner, Code};
use crate::solver::registry::LawName;
use crate::V3;
use std::collections::BTreeMap;
use std::path::Path;

/// One line of the cross-code table.
#[derive(Clone, Debug, serde::Serialize)]
pub struct CrossRow {
    /// Test name (as in `hydem verify`).
    pub test: String,
    /// Quantity compared.
    pub quantity: String,
    /// Analytical value.
    pub analytical: f64,
    /// Value per code, in the order asked for (NaN when the code did not give it; a
    /// code that cannot express the check has no entry).
    pub values: Vec<(String, f64)>,
    /// Allowed relative error (the Rust check's).
    pub tolerance: f64,
}

impl CrossRow {
    /// Largest relative error from the analytical value over the codes.
    pub fn worst(&self) -> f64 {
        self.values
            .iter()
            .map(|(_, v)| ((v - self.analytical) / self.analytical).abs())
            .fold(0.0, |a: f64, b| if b.is_nan() { f64::NAN } else { a.max(b) })
    }

    /// Every code within tolerance.
    pub fn pass(&self) -> bool {
        let w = self.worst();
        w.is_finite() && w <= self.tolerance
    }
}

/// The table as aligned text.
pub fn table(rows: &[CrossRow]) -> String {
    let Some(first) = rows.first() else {
        return String::new();
    };
    let codes: Vec<&String> = first.values.iter().map(|(c, _)| c).collect();
    let mut s = format!("{:<38} {:<26} {:>13}", "test", "quantity", "analytical");
    for c in &codes {
        s += &format!(" {c:>13}");
    }
    s += &format!(" {:>9} {:>5}\n", "worst", "pass");
    for r in rows {
        s += &format!("{:<38} {:<26} {:>13.6e}", r.test, r.quantity, r.analytical);
        for c in &codes {
            match r.values.iter().find(|(name, _)| name == *c) {
                Some((_, v)) => s += &format!(" {v:>13.6e}"),
                None => s += &format!(" {:>13}", "n/a"),
            }
        }
        s += &format!(" {:>9.2e} {:>5}\n", r.worst(), if r.pass() { "yes" } else { "NO" });
    }
    s
}

/// How a case's observables are read from a trajectory.
#[derive(Clone, Copy)]
enum Observe {
    /// Two spheres approaching at +-v.
    Spheres { v: f64 },
    /// One sphere falling on a plane at v.
    Plane { v: f64 },
    /// Oblique impact: rebound angle and spin of a sphere of radius r.
    Oblique { r: f64 },
    /// Sliding: forces on the sphere at step `half` and at the end.
    Sliding { half: u64 },
    /// A bonded pair pulled apart or sheared (check (g)).
    Bond(super::bond::Pull),
}

struct Case {
    test: String,
    scene: Scene,
    steps: u64,
    observe: Observe,
    /// The bond of check (g): (kn A, ks A N/m, normal and shear strength N).
    bond: Option<[f64; 4]>,
}

fn cases() -> Vec<Case> {
    let mut v = Vec::new();
    let (s, name, _) = normal_impact_spheres_case(LawName::Linear);
    // Contact after 0.1 of the duration, lasting 4000 steps: 5000 steps hold it all.
    v.push(Case {
        test: name.into(),
        scene: s,
        steps: 5000,
        observe: Observe::Spheres { v: 0.01 },
        bond: None,
    });
    let (s, _) = normal_impact_plane_case();
    v.push(Case {
        test: "normal impact on a plane".into(),
        scene: s,
        steps: 5000,
        observe: Observe::Plane { v: 0.01 },
        bond: None,
    });
    for (regime, tan_a) in [("sticking", 1.0), ("sliding", 5.0)] {
        v.push(Case {
            test: format!("oblique impact, {regime} (tan a = {tan_a})"),
            scene: oblique_impact_case(tan_a),
            steps: 5000,
            observe: Observe::Oblique { r: 0.36e-3 },
            bond: None,
        });
    }
    let (s, half, _) = super::sliding_under_load_case(true);
    v.push(Case {
        test: "sliding under load".into(),
        scene: s,
        steps: 6 * half,
        observe: Observe::Sliding { half },
        bond: None,
    });
    for pull in [super::bond::Pull::Tension, super::bond::Pull::Shear] {
        let c = super::bond::bond_case(pull);
        v.push(Case {
            test: c.test.into(),
            scene: c.scene,
            steps: c.steps,
            observe: Observe::Bond(pull),
            bond: Some(c.totals),
        });
    }
    v
}

/// One sphere's state at one output step.
#[derive(Clone, Copy, Debug, Default)]
struct State {
    step: u64,
    time: f64,
    pos: V3,
    vel: V3,
    omega: V3,
    force: V3,
}

/// Read `trajectory.csv`: per sphere id, the states in step order.
fn read_trajectory(path: &Path) -> Result<BTreeMap<u64, Vec<State>>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let mut out: BTreeMap<u64, Vec<State>> = BTreeMap::new();
    for (k, line) in text.lines().enumerate().skip(1) {
        if line.trim().is_empty() {
            continue;
        }
        let v: Vec<f64> = line
            .split(',')
            .map(|s| s.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| format!("{} line {}: {e}", path.display(), k + 1))?;
        if v.len() != 15 {
            return Err(format!(
                "{} line {}: {} values, expected 15",
                path.display(),
                k + 1,
                v.len()
            ));
        }
        out.entry(v[2] as u64).or_default().push(State {
            step: v[0] as u64,
            time: v[1],
            pos: V3::new(v[3], v[4], v[5]),
            vel: V3::new(v[6], v[7], v[8]),
            omega: V3::new(v[9], v[10], v[11]),
            force: V3::new(v[12], v[13], v[14]),
        });
    }
    for states in out.values_mut() {
        states.sort_by_key(|s| s.step);
    }
    Ok(out)
}

/// Contact duration interpolated at the zero crossings of the gap, and the index of
/// the first state after separation (as the Rust check: one step after the crossing).
fn impact(gaps: &[(f64, f64)], dt: f64) -> Option<(f64, usize)> {
    let mut t_in = None;
    for k in 1..gaps.len() {
        let (g0, (t, g)) = (gaps[k - 1].1, gaps[k]);
        if t_in.is_none() && g0 > 0.0 && g <= 0.0 {
            t_in = Some(t - dt * g / (g - g0));
        } else if let Some(a) = t_in {
            if g0 <= 0.0 && g > 0.0 {
                let b = t - dt * g / (g - g0);
                return (k + 1 < gaps.len()).then_some((b - a, k + 1));
            }
        }
    }
    None
}

/// The observables of a case: (quantity, value) in the Rust check's order.
fn observables(case: &Case, traj: &BTreeMap<u64, Vec<State>>) -> Result<Vec<(&'static str, f64)>, String> {
    let dt = case.scene.simulation.dt.unwrap_or(f64::NAN);
    let sphere = |id: u64| traj.get(&id).ok_or_else(|| format!("no rows for sphere {id}"));
    let r0 = case.scene.particles[0].radius;
    let missing = || "the contact did not open again within the run".to_string();
    Ok(match case.observe {
        Observe::Spheres { v } => {
            let (a, b) = (sphere(1)?, sphere(2)?);
            let r1 = case.scene.particles[1].radius;
            let gaps: Vec<(f64, f64)> = a
                .iter()
                .zip(b)
                .map(|(p, q)| (p.time, (q.pos - p.pos).norm() - r0 - r1))
                .collect();
            let (duration, k) = impact(&gaps, dt).ok_or_else(missing)?;
            let line = (b[k].pos - a[k].pos).normalize();
            vec![
                ("contact duration (s)", duration),
                ("restitution", (b[k].vel - a[k].vel).dot(&line) / (2.0 * v)),
            ]
        }
        Observe::Plane { v } => {
            let a = sphere(1)?;
            let gaps: Vec<(f64, f64)> = a.iter().map(|p| (p.time, p.pos.z - r0)).collect();
            let (duration, k) = impact(&gaps, dt).ok_or_else(missing)?;
            vec![("contact duration (s)", duration), ("restitution", a[k].vel.z / v)]
        }
        Observe::Oblique { r } => {
            let a = sphere(1)?;
            let gaps: Vec<(f64, f64)> = a.iter().map(|p| (p.time, p.pos.z - r0)).collect();
            let (_, k) = impact(&gaps, dt).ok_or_else(missing)?;
            vec![
                ("tan of rebound angle", a[k].vel.x / a[k].vel.z),
                ("rebound spin |w| r (m/s)", a[k].omega.norm() * r),
            ]
        }
        Observe::Sliding { half } => {
            let a = sphere(1)?;
            let at = a
                .iter()
                .find(|s| s.step == half)
                .ok_or_else(|| format!("no row at step {half}"))?;
            let end = a.last().ok_or("no rows")?;
            vec![
                ("normal force (N)", at.force.z),
                ("Ft at t_sat/2 (N)", at.force.x.abs()),
                ("saturated Ft = mu Fn (N)", end.force.x.abs()),
            ]
        }
        Observe::Bond(pull) => {
            let b = sphere(2)?;
            let history: Vec<(f64, f64)> = b.iter().map(|s| (s.time, s.force.norm())).collect();
            let [k, f] = super::bond::observe(&history);
            match pull {
                super::bond::Pull::Tension => vec![("kn A (N/m)", k), ("tension break force (N)", f)],
                super::bond::Pull::Shear => vec![("ks A (N/m)", k), ("shear break force (N)", f)],
            }
        }
    })
}

/// Run the checks in Rust and in each reference code of `codes` (decks and logs under
/// `out/<code>/<case>/`), and put the values side by side. A code that fails gives an
/// error naming it, the cause and its log.
pub fn run(codes: &[Code], out: &Path, timeout_s: f64) -> Result<Vec<CrossRow>, ReferenceError> {
    let mut rust: Vec<Row> = Vec::new();
    rust.extend(super::normal_impact_spheres(LawName::Linear));
    rust.extend(super::normal_impact_plane());
    rust.extend(super::oblique_impact());
    rust.extend(super::sliding_under_load());
    rust.extend(super::bond::cohesive_bond());
    let mut rows: Vec<CrossRow> = rust
        .iter()
        .map(|r| CrossRow {
            test: r.test.clone(),
            quantity: r.quantity.clone(),
            analytical: r.analytical,
            values: vec![("rust".into(), r.simulated)],
            tolerance: r.tolerance,
        })
        .collect();
    for &code in codes {
        for (i, case) in cases().iter().enumerate() {
            if case.bond.is_some() && code != Code::Yade {
                // Not expressible (LIGGGHTS has no breakable bond): no entry in its rows.
                continue;
            }
            let dir = out.join(code.name()).join(format!("case-{}", i + 1));
            // Each code moves its tangential spring its own way (rotated or projected):
            // the case in the code's terms, judged against the same analytical value.
            let scene = deck::in_terms_of(code, &case.scene).map_or_else(|| case.scene.clone(), |(s, _)| s);
            let d = match case.bond {
                Some(b) => deck::elementary_bonded(code, &case.test, &scene, b, case.steps, 1)?,
                None => deck::elementary(code, &case.test, &scene, case.steps, 1)?,
            };
            d.write(&dir)?;
            let finished = runner::run(code, &dir, 1, timeout_s)?;
            let obs = read_trajectory(&dir.join("trajectory.csv"))
                .and_then(|t| observables(case, &t))
                .map_err(|msg| runner::RunnerError::Output {
                    code,
                    msg,
                    log: finished.log.clone(),
                })?;
            for (quantity, value) in obs {
                if let Some(row) = rows.iter_mut().find(|r| r.test == case.test && r.quantity == quantity) {
                    row.values.push((code.name().into(), value));
                }
            }
        }
        // A row the code did not produce shows NaN (and fails), unless the code cannot
        // express it.
        let bonded: Vec<String> = cases()
            .into_iter()
            .filter(|c| c.bond.is_some())
            .map(|c| c.test)
            .collect();
        for row in rows.iter_mut() {
            if code != Code::Yade && bonded.contains(&row.test) {
                continue;
            }
            if !row.values.iter().any(|(c, _)| c == code.name()) {
                row.values.push((code.name().into(), f64::NAN));
            }
        }
    }
    Ok(rows)
}
/// [`run`] on `threads` threads (0: one per core), with the rows also written to
/// `out/verify.json`.
pub fn run_and_write(codes: &[Code], out: &Path, threads: usize) -> Result<Vec<CrossRow>, String> {
    let rows = crate::study::run::with_threads(threads, || run(codes, out, 600.0))
        .map_err(|e| e.to_string())?
        .map_err(|e| e.to_string())?;
    let json = out.join("verify.json");
    let text = serde_json::to_string_pretty(&rows).map_err(|e| e.to_string())? + "\n";
    crate::atomic::write(&json, text).map_err(|e| format!("{}: {e}", json.display()))?;
    Ok(rows)
}
