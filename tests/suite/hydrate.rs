//! Hydrate-bearing specimens (issue 6), end to end on the `-small` presets, checked
//! against the study's qualitative findings (`../shared/paper/PARAMETERS.md`), never
//! against numbers the code printed before:
//! - distributed hydrate: peak q rises with Sh (0 < 5 < 20%) [15] (Sh = 50%: a 4,318-particle
//!   run of 20 minutes on one core, the largest single cost of the suite, is left to
//!   `hydem paper --scale small`, whose report checks the same claim over 0/5/20/50%);
//! - patchy hydrate: the critical-state friction q/p' (mean over eps_a >= 15%) rises
//!   with Sh (0 < 20 < 50%, 15 clusters) [20];
//! - dissociation [26]: under ZS both stresses fall; under K0 the specimen contracts
//!   vertically without failing; under CS it fails (axial strain runs away) from a
//!   deviatoric stress above the hydrate-free strength and only contracts from one
//!   below it;
//! - every other `-small` hydrate preset passes `hydem check` (compiled, estimated,
//!   validated), and the patchy ones run through placement and the first 1% of shear
//!   (test time; the dissociation presets not run here are the high-q twins of the
//!   ones run above);
//!
//! Open (issue 6), in the ignored test: E50 rises with Sh on the small distributed
//! specimens (measured 42.5 / 44.1 / 38.9 MPa at Sh = 5 / 20 / 50%, docs/hydrate.md);
//! the formation study of issue 36 shows why E50 is the wrong reading of stiffening.
//! - the no-load formation (issue 36) leaves the consolidated skeleton as it was;
//! - a scene without hydrate pays nothing for it; hydrate runs are deterministic across
//!   thread counts; a bond in the engine breaks at its strength and is logged.

use crate::common;

use common::hydem;
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex, OnceLock};

/// A finished run: the series by column name and the summary.
struct Run {
    cols: HashMap<String, Vec<f64>>,
    summary: serde_json::Value,
}

impl Run {
    fn col(&self, name: &str) -> &[f64] {
        self.cols.get(name).unwrap_or_else(|| panic!("no column {name}"))
    }
    /// Values of `name` in the rows of `stage`.
    fn stage(&self, stage: u8, name: &str) -> Vec<f64> {
        let s = self.col("stage");
        self.col(name)
            .iter()
            .zip(s)
            .filter(|(_, &k)| k as u8 == stage)
            .map(|(v, _)| *v)
            .collect()
    }
    fn metric(&self, name: &str) -> f64 {
        self.summary["metrics"][name]
            .as_f64()
            .unwrap_or_else(|| panic!("metric {name} missing: {}", self.summary["metrics_error"]))
    }
}

fn out_dir(name: &str) -> PathBuf {
    let d = common::root().join("target").join("test-hydrate").join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn run_once(preset: &str) -> Run {
    let dir = out_dir(preset);
    let out = hydem(3600)
        // One thread per run: the tests of this file run side by side.
        .args(["run", preset, "-q", "-j", "1", "-o"])
        .arg(&dir)
        .output()
        .expect("hydem runs");
    assert!(
        out.status.success(),
        "{preset}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    read_run(&dir)
}

fn read_run(dir: &std::path::Path) -> Run {
    let text = std::fs::read_to_string(dir.join("series.csv")).expect("series.csv");
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().expect("header").split(',').map(String::from).collect();
    let mut cols: HashMap<String, Vec<f64>> = header.iter().map(|h| (h.clone(), Vec::new())).collect();
    for l in lines {
        for (h, v) in header.iter().zip(l.split(',')) {
            cols.get_mut(h).expect("column").push(v.parse().unwrap_or(f64::NAN));
        }
    }
    let summary = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).expect("summary.json"))
        .expect("summary is JSON");
    Run { cols, summary }
}

/// Per preset, the cell its one run lands in.
type Cache = Mutex<HashMap<String, Arc<OnceLock<Arc<Run>>>>>;

/// One run per preset, shared by the tests of this file.
fn run(preset: &str) -> Arc<Run> {
    static CACHE: OnceLock<Cache> = OnceLock::new();
    let cell = CACHE
        .get_or_init(Default::default)
        .lock()
        .expect("cache lock")
        .entry(preset.to_string())
        .or_default()
        .clone();
    cell.get_or_init(|| Arc::new(run_once(preset))).clone()
}

/// The runs of several presets, started side by side.
fn in_parallel<const N: usize>(presets: [String; N]) -> Vec<Arc<Run>> {
    std::thread::scope(|s| {
        let handles: Vec<_> = presets.iter().map(|p| s.spawn(move || run(p))).collect();
        handles.into_iter().map(|h| h.join().expect("run thread")).collect()
    })
}

/// Mean of q / p' over the shear rows with eps_a >= 0.15.
fn critical_friction(r: &Run) -> f64 {
    let (ea, q, p) = (r.stage(2, "eps_a"), r.stage(2, "q"), r.stage(2, "p"));
    let v: Vec<f64> = (0..ea.len()).filter(|&k| ea[k] >= 0.15).map(|k| q[k] / p[k]).collect();
    assert!(v.len() >= 5, "too few rows past 15% strain");
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn distributed_hydrate_raises_peak_strength() {
    let runs: Vec<(u32, Arc<Run>)> = in_parallel([5, 20].map(|sh| format!("hydrate-dist-sh{sh:02}-small")))
        .into_iter()
        .zip([5, 20])
        .map(|(r, sh)| (sh, r))
        .collect();
    let peaks: Vec<f64> = runs.iter().map(|(_, r)| r.metric("peak_q")).collect();
    for (sh, r) in &runs {
        let h = &r.summary["hydrate"];
        let target = *sh as f64 / 100.0;
        // The count is Sh of the pore volume at placement, in particles of 0.22 mm.
        let pore = h["pore_volume"].as_f64().unwrap();
        let v1 = std::f64::consts::PI / 6.0 * 0.22e-3f64.powi(3);
        let count = h["particles"].as_u64().unwrap() as f64;
        assert!((count - target * pore / v1).abs() <= 0.5, "Sh {sh}%: {count} particles");
        // At Sh = 20% the growth pushes the grains apart (the specimen expands at
        // sigma'o), so the saturation of the final pore volume is lower (measured 0.19;
        // 0.33 at 50%). At 5% it barely pushes, and the consolidated specimen creeps:
        // the pore volume changed by -0.12% to +0.08% over seeds 1-4 with either step
        // rule (0.3 x the estimate, 0.7 x the measured step; seed 3 of the first is
        // -0.11%), so there the saturation reached only stays within 0.5% of the target.
        let reached = h["saturation_reached"].as_f64().unwrap();
        let bound = if *sh >= 20 { target } else { target * 1.005 };
        assert!(reached > 0.0 && reached <= bound, "Sh {sh}%: reached {reached}");
        // The mineral void ratio counts hydrate as void: e = (Vv + Vh) / Vm above the
        // plain void ratio of the bulk.
        let e = r.stage(2, "void_ratio")[0];
        let n = r.stage(2, "porosity")[0];
        assert!(
            (e - n / (1.0 - n)).abs() < 1e-9 * e,
            "void ratio and porosity from the same Vm"
        );
    }
    eprintln!("distributed: peak q {peaks:?} Pa");
    assert!(peaks[0] < peaks[1], "peak q by Sh 5/20%: {peaks:?}");
    // And the hydrate-free specimen of the same settings is the weakest.
    assert!(run("hydrate-dist-sh00-small").metric("peak_q") < peaks[0]);
}

#[test]
#[ignore = "E50 reads where q first crosses q_max / 2 on the plateau that the first rows (0.04% strain) already reach, so it follows the peak, not the stiffness; the formation study (docs/hydrate.md, issue 36) measures stiffening with the secant moduli at 0.1% and 0.5%, which rise with Sh under the no-load formation where E50 does not"]
fn open_points_of_issue_6() {
    let e50: Vec<f64> = [5, 20, 50]
        .into_iter()
        .map(|sh| run(&format!("hydrate-dist-sh{sh:02}-small")).metric("e50"))
        .collect();
    assert!(e50[0] < e50[1] && e50[1] < e50[2], "E50 by Sh 5/20/50%: {e50:?}");
}

#[test]
fn patchy_hydrate_raises_the_critical_state_friction() {
    let f: Vec<f64> = in_parallel([0, 20, 50].map(|sh| format!("hydrate-patchy-sh{sh:02}-c15-small")))
        .iter()
        .map(|r| critical_friction(r))
        .collect();
    eprintln!("patchy: q/p' at 15-20% by Sh 0/20/50%: {f:?}");
    assert!(
        f[0] < f[1] && f[1] < f[2],
        "q/p' at critical state by Sh 0/20/50%: {f:?}"
    );
    // Fifteen clusters of Sh N / 15 grains each. (The 20 MPa bonds of [8] were chosen
    // so that clusters never break; with the moment terms of the parallel bond a part
    // of them does break here: docs/hydrate.md.)
    let r = run("hydrate-patchy-sh50-c15-small");
    let sizes = r.summary["hydrate"]["cluster_sizes"].as_array().unwrap();
    assert_eq!(sizes.len(), 15);
}

fn dissociation(preset: &str) -> (Arc<Run>, serde_json::Value) {
    let r = run(preset);
    let d = r.summary["dissociation"].clone();
    assert!(d.is_object(), "{preset}: no dissociation in the summary");
    // The hydrate is gone at the end (unless the run stopped on failure).
    if d["failed"] == serde_json::json!(false) {
        let sh = r.stage(4, "hydrate_saturation");
        assert_eq!(*sh.last().unwrap(), 0.0, "{preset}: hydrate left");
    }
    (r, d)
}

#[test]
fn zero_strain_dissociation_lowers_both_stresses() {
    let (_, d) = dissociation("dissociation-zs-low-small");
    let s = &d["stresses"];
    let (a0, r0, a1, r1) = (
        s[0][0].as_f64().unwrap(),
        s[0][1].as_f64().unwrap(),
        s[1][0].as_f64().unwrap(),
        s[1][1].as_f64().unwrap(),
    );
    eprintln!("ZS: sigma_a {a0} -> {a1}, sigma_r {r0} -> {r1}");
    // "Fall sharply": by more than a tenth.
    assert!(a1 < 0.9 * a0 && r1 < 0.9 * r0, "ZS stresses: {s}");
}

#[test]
fn k0_dissociation_contracts_the_specimen_vertically() {
    let (_, d) = dissociation("dissociation-k0-low-small");
    let e = &d["strains"];
    let (ea0, ea1) = (e[0][0].as_f64().unwrap(), e[1][0].as_f64().unwrap());
    eprintln!("K0: eps_a {ea0} -> {ea1}");
    assert_eq!(d["failed"], serde_json::json!(false));
    // Vertical contraction: at least 0.1% more axial strain.
    assert!(ea1 - ea0 > 1e-3, "K0 axial strain {ea0} -> {ea1}");
}

#[test]
fn constant_stress_dissociation_fails_only_above_the_hydrate_free_strength() {
    // The hydrate-free specimen of the same size, rate and preparation.
    let free = run("hydrate-dist-sh00-small");
    let strength = free.metric("peak_q");
    let (_, high) = dissociation("dissociation-cs-high-small");
    let (_, low) = dissociation("dissociation-cs-low-small");
    let q_high = high["deviatoric"][1].as_f64().unwrap();
    let q_low = low["deviatoric"][1].as_f64().unwrap();
    eprintln!("CS: hydrate-free strength {strength}, high {q_high} -> {high}, low {q_low} -> {low}");
    assert!(
        q_high > strength && q_low < strength,
        "levels {q_low} / {q_high} around {strength}"
    );
    assert_eq!(
        high["failed"],
        serde_json::json!(true),
        "CS above the hydrate-free strength: {high}"
    );
    assert_eq!(low["failed"], serde_json::json!(false), "CS below it: {low}");
    let ev = &low["strains"];
    assert!(
        ev[1][1].as_f64().unwrap() > ev[0][1].as_f64().unwrap(),
        "CS below the strength contracts: {ev}"
    );
}

#[test]
fn every_other_small_hydrate_preset_runs() {
    let covered = [
        "hydrate-dist-sh00-small",
        "hydrate-dist-sh05-small",
        "hydrate-dist-sh20-small",
        "hydrate-patchy-sh00-c15-small",
        "hydrate-patchy-sh20-c15-small",
        "hydrate-patchy-sh50-c15-small",
        "dissociation-zs-low-small",
        "dissociation-k0-low-small",
        "dissociation-cs-low-small",
        "dissociation-cs-high-small",
    ];
    for p in hydem::compile::scene::presets::PRESETS {
        let hydrate = p.name.starts_with("hydrate-") || p.name.starts_with("dissociation-");
        if !hydrate || !p.name.ends_with("-small") || covered.contains(&p.name) {
            continue;
        }
        let o = hydem(120).args(["check", p.name]).output().unwrap();
        assert!(o.status.success(), "{}: {}", p.name, String::from_utf8_lossy(&o.stderr));
        if !p.name.starts_with("hydrate-patchy-") {
            continue;
        }
        // Placement and the first 1% of shear.
        let dir = out_dir(p.name);
        std::fs::create_dir_all(&dir).unwrap();
        let scene = dir.join("scene.toml");
        std::fs::write(&scene, p.toml.replace("axial_strain = 0.2", "axial_strain = 0.01")).unwrap();
        let o = hydem(3600)
            .args(["run", "-q", "-o"])
            .arg(dir.join("run"))
            .arg(&scene)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}: {}", p.name, String::from_utf8_lossy(&o.stderr));
        let r = read_run(&dir.join("run"));
        assert!(
            r.stage(2, "eps_a").last().unwrap() >= &0.01,
            "{}: shear did not reach 1%",
            p.name
        );
        assert!(r.summary["hydrate"].is_object(), "{}: no hydrate summary", p.name);
        let ea = r.col("eps_a");
        assert!(ea.iter().all(|x| x.is_finite()), "{}: NaN in the series", p.name);
    }
}

#[test]
fn a_scene_without_hydrate_pays_nothing_for_it() {
    use hydem::compile::scene::presets::find;
    let base = hydem::compile::scene::parse(find("dense-1mpa-small").unwrap().toml, "x").unwrap();
    let with_hydrate_material = {
        let text = find("dense-1mpa-small").unwrap().toml.replace(
            "[triaxial]",
            "[[materials]]\nname = \"hydrate\"\ndensity = 2650.0\nkn = 1.54e8\nfriction = 0.5\n\n[triaxial]",
        );
        hydem::compile::scene::parse(&text, "y").unwrap()
    };
    let t = base.triaxial.clone().unwrap();
    let (a, _) = hydem::study::protocol::build(&base, &t).unwrap();
    let (b, _) = hydem::study::protocol::build(&with_hydrate_material, &t).unwrap();
    // No hydrate particle: the hydrate species is not in the time-step bound, and there
    // are no bonds (the bond pass never runs).
    assert_eq!(a.critical_dt(), b.critical_dt());
    assert_eq!(a.world().dt, b.world().dt);
    assert!(a.world().bonds.is_empty() && b.world().bonds.is_empty());
    assert_eq!(a.memory_bytes(), b.memory_bytes());
}

#[test]
fn hydrate_runs_are_deterministic_across_thread_counts() {
    let text = hydem::compile::scene::presets::find("hydrate-dist-sh05-small")
        .unwrap()
        .toml
        .replace("axial_strain = 0.2", "axial_strain = 0.01");
    let dir = out_dir("determinism");
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, text).unwrap();
    let mut series = Vec::new();
    for threads in ["1", "2"] {
        let out = dir.join(format!("j{threads}"));
        let o = hydem(1800)
            .args(["run", "-q", "-j", threads, "-o"])
            .arg(&out)
            .arg(&scene)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        series.push(std::fs::read(out.join("series.csv")).unwrap());
        assert!(out.join("breaks.csv").exists(), "bonds break in the first 1% of shear");
    }
    assert!(series[0] == series[1], "series.csv differs between 1 and 2 threads");
}

#[test]
fn a_bond_in_the_engine_breaks_at_its_strength_and_is_logged() {
    use hydem::compile::scene::BondLaw;
    use hydem::solver::bond::{section, BondSpec, BreakMode};
    // Two touching spheres, B fixed and pulled away along x at 1 mm/s.
    let text = r#"
[simulation]
duration = 1.0
dt = 1e-8

[[materials]]
name = "m"
density = 2650.0
kn = 1e7
friction = 0.5

[[particles]]
position = [0.0, 0.0, 0.0]
radius = 1e-4
material = "m"

[[particles]]
position = [2e-4, 0.0, 0.0]
radius = 1e-4
material = "m"
fixed = true
velocity = [1e-3, 0.0, 0.0]
"#;
    let scene = hydem::compile::scene::parse(text, "pair").unwrap();
    let mut e = hydem::compile::build::build_engine(&scene, std::path::Path::new(".")).unwrap();
    let spec = BondSpec {
        law: BondLaw::Parallel,
        kn: 1e14,
        ks: 1e14,
        lambda: 1.0,
        sigma_c: 1e5,
        tau_c: 1e9,
    };
    let (_, area, _, _) = section(&spec, 1e-4, 1e-4);
    // Particle A is free: hold it with a large mass? Fix it too, so the pull is pure.
    {
        let w = e.world_mut();
        let (ia, ib) = (
            w.particles.id.iter().position(|&i| i == 0).unwrap(),
            w.particles.id.iter().position(|&i| i == 1).unwrap(),
        );
        w.particles.inv_mass[ia] = 0.0;
        w.particles.inv_inertia[ia] = 0.0;
        w.bonds.push(ia as u32, ib as u32, spec);
    }
    let mut peak: f64 = 0.0;
    for _ in 0..100_000 {
        e.compute_forces();
        let f = e
            .contacts()
            .iter()
            .filter(|c| c.bond)
            .map(|c| c.force.norm())
            .fold(0.0, f64::max);
        peak = peak.max(f);
        e.advance();
        if !e.world().bonds.breaks.is_empty() {
            break;
        }
    }
    let b = &e.world().bonds;
    assert_eq!(b.breaks.len(), 1, "one break");
    assert_eq!(b.breaks[0].mode, BreakMode::Tension);
    assert_eq!(b.breaks[0].ids, [0, 1]);
    assert!(!b.intact[0]);
    // The largest tension carried is one step's increment below sigma_c A.
    let inc = 1e14 * area * 1e-3 * 1e-8;
    assert!(
        peak <= 1e5 * area && peak > 1e5 * area - 1.001 * inc,
        "peak {peak} vs {}",
        1e5 * area
    );
    // The time step of the bonded pair includes the bond (re-estimated on demand).
    assert!(e.retime().is_ok());
}

/// The hydrated start point (`--stop-after hydrate`): what it holds, that a run from it
/// shears the same bonded specimen at once, that it is an output like any other (a
/// rerun into its directory is refused), and that a scene without hydrate is refused
/// before any step.
#[test]
fn a_run_stops_after_the_hydrate_stage_and_shears_from_its_start_point() {
    let tmp = common::tempdir().unwrap();
    let start = tmp.path().join("start");
    let a = hydem(600)
        .args([
            "run",
            "hydrate-dist-sh20-small-xc",
            "--stop-after",
            "hydrate",
            "-q",
            "-j",
            "1",
            "-o",
        ])
        .arg(&start)
        .assert()
        .success();
    let out = String::from_utf8_lossy(&a.get_output().stdout).to_string();
    assert!(out.contains("hydrated start point with"), "{out}");
    assert!(!start.join("summary.json").exists(), "a stopped run writes no summary");
    let h: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(start.join("hydrated.json")).unwrap()).unwrap();
    assert_eq!(h["format"], "hydem-hydrated-1");
    let particles = h["particles"].as_array().unwrap();
    let bonds = h["bonds"].as_array().unwrap();
    let made = h["hydrate"]["bonds"].as_array().unwrap();
    let made: u64 = made.iter().map(|v| v.as_u64().unwrap()).sum();
    assert_eq!(bonds.len() as u64, made, "every bond made is in the start point");
    let hydrate = particles.iter().filter(|p| p["material"] == "hydrate").count();
    assert_eq!(hydrate as u64, h["hydrate"]["particles"].as_u64().unwrap());
    // The hydrate's mass carries its density_scale (20): 20 x 2650 kg/m^3.
    let p = particles.iter().find(|p| p["material"] == "hydrate").unwrap();
    let r = p["radius"].as_f64().unwrap();
    let rho = p["mass"].as_f64().unwrap() / (4.0 / 3.0 * std::f64::consts::PI * r.powi(3));
    assert!((rho / (20.0 * 2650.0) - 1.0).abs() < 1e-9, "hydrate density {rho}");
    for b in bonds {
        let (i, j) = (b["a"].as_u64().unwrap(), b["b"].as_u64().unwrap());
        assert!(i < j && (j as usize) < particles.len(), "bond {i}-{j}");
        assert_eq!(b["spec"]["law"], "cohesive");
        assert!((b["stiffness"][0].as_f64().unwrap() / 5e6 - 1.0).abs() < 1e-9);
    }
    // A rerun into the start point's directory is refused: it holds results.
    let o = hydem(60)
        .args([
            "run",
            "hydrate-dist-sh20-small-xc",
            "--stop-after",
            "hydrate",
            "-q",
            "-o",
        ])
        .arg(&start)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("hydrated start point"), "{err}");
    // The shear from it: the first row is the start point, with all its bonds.
    let run = tmp.path().join("shear");
    hydem(600)
        .args(["run", "hydrate-dist-sh20-small-xc", "-q", "-j", "1", "--prepared"])
        .arg(&start)
        .arg("-o")
        .arg(&run)
        .assert()
        .success();
    let text = std::fs::read_to_string(run.join("series.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let first: Vec<f64> = text
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    assert_eq!(first[col("stage")], 2.0, "the run starts with the shear");
    assert_eq!(first[col("bonds")] as usize, bonds.len());
    assert!(first[col("eps_a")].abs() < 1e-12);
    assert!(
        run.join("hydrated.json").is_file(),
        "the start point is kept beside the run"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["bonds"]["made"].as_u64().unwrap() as usize, bonds.len());
    assert!(summary["metrics"]["bond_breaks"].as_f64().unwrap() > 0.0, "{summary}");
    // Same start, same numbers.
    let again = tmp.path().join("shear-again");
    hydem(600)
        .args(["run", "hydrate-dist-sh20-small-xc", "-q", "-j", "2", "--prepared"])
        .arg(&start)
        .arg("-o")
        .arg(&again)
        .assert()
        .success();
    assert_eq!(text, std::fs::read_to_string(again.join("series.csv")).unwrap());
    // No hydrate, nothing to stop after: refused at once, no directory of results.
    let o = hydem(20)
        .args(["run", "loose-1mpa-small-xc", "--stop-after", "hydrate", "-q", "-o"])
        .arg(tmp.path().join("none"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--stop-after") && err.contains("hydrate"), "{err}");
    assert!(!tmp.path().join("none").join("series.csv").exists());
}

/// Issue 36: the no-load formation leaves the skeleton as it was. One consolidated
/// loose specimen (1 MPa), then the hydrate stage at Sh = 5% (fits), 20% (about what
/// fits) and 50% (does not fit): over the stage |eps_a| and |eps_v| <= 1e-4, |q0| <=
/// 0.01 sigma'o, the hydrate carries at most 1% of the mean stress, and no jam warning;
/// Sh = 5% is reached, and where Sh did not fit the run says so with the Sh reached.
#[test]
fn the_no_load_formation_leaves_the_skeleton_as_it_was() {
    let tmp = common::tempdir().unwrap();
    let prep = tmp.path().join("prep");
    hydem(600)
        .args([
            "run",
            "hydrate-dist-sh20-small",
            "--stop-after",
            "prepare",
            "-q",
            "-j",
            "1",
            "-o",
        ])
        .arg(&prep)
        .assert()
        .success();
    let base = std::fs::read_to_string(common::root().join("scenes/hydrate-dist-sh20-small.toml")).unwrap();
    assert!(base.contains("\nsaturation = 0.2\n") && base.contains("\npore_volume = \"placement\"\n"));
    for sh in [0.05, 0.2, 0.5] {
        let scene = base
            .replace("\nsaturation = 0.2\n", &format!("\nsaturation = {sh}\n"))
            .replace(
                "\npore_volume = \"placement\"\n",
                "\npore_volume = \"placement\"\nformation = \"no_load\"\n",
            );
        let file = tmp.path().join(format!("no-load-{sh}.toml"));
        std::fs::write(&file, scene).unwrap();
        let dir = tmp.path().join(format!("sh{sh}"));
        let out = hydem(600)
            .arg("run")
            .arg(&file)
            .args(["--stop-after", "hydrate", "-q", "-j", "1", "--prepared"])
            .arg(&prep)
            .arg("-o")
            .arg(&dir)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr).to_string();
        assert!(out.status.success(), "Sh = {sh}: {err}");
        let h: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("hydrated.json")).unwrap()).unwrap();
        let f = &h["hydrate"]["formation"];
        let num = |k: &str| {
            f[k].as_f64()
                .unwrap_or_else(|| panic!("Sh = {sh}: formation.{k} missing: {f}"))
        };
        assert_eq!(f["formation"], "no_load");
        assert!(h["hydrate"]["particles"].as_u64().unwrap() > 0, "Sh = {sh}: no hydrate");
        assert!(num("axial_strain").abs() <= 1e-4, "Sh = {sh}: {f}");
        assert!(num("volumetric_strain").abs() <= 1e-4, "Sh = {sh}: {f}");
        assert!(num("q0_over_confining").abs() <= 0.01, "Sh = {sh}: {f}");
        assert!(f["after"]["hydrate_share"].as_f64().unwrap() <= 0.01, "Sh = {sh}: {f}");
        assert!(
            f["after"]["hydrate_share"].as_f64().unwrap() > 0.0,
            "Sh = {sh}: the hydrate carries nothing: {f}"
        );
        assert!(!err.contains("jammed"), "Sh = {sh}: {err}");
        assert_eq!(f["settled"], true, "Sh = {sh}: {f}");
        let reached = num("saturation_placement");
        if f["fits"] == true {
            assert!((reached / sh - 1.0).abs() < 0.01, "Sh = {sh}: reached {reached}");
        } else {
            assert!(reached < sh && err.contains("did not fit"), "Sh = {sh}: {err}");
        }
        if sh == 0.05 {
            assert_eq!(f["fits"], true, "Sh = 5% fits the pores: {f}");
        }
        if sh == 0.5 {
            assert_eq!(
                f["fits"], false,
                "Sh = 50% cannot fit without opening the skeleton: {f}"
            );
        }
    }
}
