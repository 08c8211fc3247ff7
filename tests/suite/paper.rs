//! `hydem paper` end to end on a two-run matrix: the runs, the report and its figures,
//! skip-on-rerun (a changed scene is not finished), the Slurm job array and `paper collect`
//! gathering the finished runs into another directory's report.

use crate::common;

use common::hydem;
use hydem::harness::paper::{self, publish, report, Outcome, Scale};

/// The two hydrate-free 1 MPa cases of the small matrix, sheared to 16% (the
/// critical-state window starts at 15%) at twice the rate (test time: the small runs
/// themselves are `hydem paper --scale small`).
fn two_cases() -> Vec<paper::Case> {
    let cases = paper::select(
        paper::matrix(Scale::Small).unwrap(),
        "free-dense-1mpa-small,free-loose-1mpa-small",
    )
    .unwrap();
    assert_eq!(cases.len(), 2);
    cases
        .into_iter()
        .map(|mut c| {
            let mut l = c.loaded().unwrap();
            let t = l.scene.triaxial.as_mut().unwrap();
            t.axial_strain = 0.16;
            t.inertial_number = Some(4e-3);
            c.scene = l.scene.to_toml();
            c
        })
        .collect()
}

fn mtime(p: &std::path::Path) -> std::time::SystemTime {
    std::fs::metadata(p).unwrap().modified().unwrap()
}

#[test]
fn a_two_run_matrix_runs_reports_skips_on_rerun_and_collects() {
    let tmp = common::tempdir().unwrap();
    let dir = tmp.path().join("paper");
    let cases = two_cases();
    let log = |_: &str| {};

    // 1. Run: both run, the report and the figures their runs allow are written.
    let out = paper::run(Scale::Small, None, &cases, &dir, 2, &log).unwrap();
    assert!(out.iter().all(|o| matches!(o, Outcome::Ran(_))), "{out:?}");
    let rep = publish::write(&dir, &["test".into()]).unwrap();
    for f in [
        "paper-report.md",
        "paper-report.html",
        "paper-report.json",
        "manifest.json",
    ] {
        assert!(dir.join(f).is_file(), "{f}");
    }
    let row = |rep: &report::PaperReport, what: &str| {
        rep.numbers
            .iter()
            .find(|n| n.what == what)
            .cloned()
            .unwrap_or_else(|| panic!("no row {what}"))
    };
    let dense = row(&rep, "porosity after 1 MPa, dense (interior)");
    let ours = dense.ours.expect("the dense run gives the interior porosity");
    assert!((0.3..0.45).contains(&ours), "{ours}");
    assert_ne!(dense.flag, report::Flag::NotJudged);
    // Rows whose runs are not in this matrix say so and are not judged.
    let patchy = row(&rep, "patchy phi_cs, Sh = 50%");
    assert!(patchy.ours.is_none() && patchy.flag == report::Flag::NotJudged);
    // Both runs are at 1 MPa: no critical-state line rests on one sigma'o.
    let lambda = row(&rep, "hydrate-free lambda (log10)");
    assert!(
        lambda.ours.is_none() && lambda.flag == report::Flag::NotJudged,
        "{lambda:?}"
    );
    let stems: Vec<&str> = rep.figures.iter().map(|f| f.0.as_str()).collect();
    // The loose run writes Figure 9's snapshots; both give peak states (Figure 8a).
    for s in ["fig9a-free-consolidated", "fig9b-free-q", "fig8a-peak-pq", "fig5-q"] {
        assert!(stems.contains(&s), "{s} in {stems:?}");
        for ext in ["svg", "png"] {
            let f = dir.join("figures").join(format!("{s}.{ext}"));
            assert!(std::fs::metadata(&f).unwrap().len() > 500, "{}", f.display());
        }
    }
    // Figure 9's run snapshots every CHAINS_VTK_EVERY-th shear row, the first included.
    let loose = dir.join("runs/free-loose-1mpa-small");
    let (header, rows) = common::read_series(&loose.join("series.csv"));
    let stage = common::column(&header, "stage");
    let shear_rows = rows.iter().filter(|r| r[stage] == 2.0).count() as u64;
    let snapshots = std::fs::read_dir(loose.join("vtk"))
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .starts_with("contacts_")
        })
        .count() as u64;
    assert!(shear_rows > 30, "{shear_rows}");
    assert_eq!(snapshots, shear_rows.div_ceil(paper::CHAINS_VTK_EVERY));
    let md = std::fs::read_to_string(dir.join("paper-report.md")).unwrap();
    assert!(
        md.contains("| porosity after 1 MPa, dense (interior) | 0.3610 |"),
        "{md}"
    );
    assert!(md.contains("not drawn: fig12-cs-stress"), "missing figures are listed");
    let html = std::fs::read_to_string(dir.join("paper-report.html")).unwrap();
    assert!(html.contains("<svg") && html.contains("Published numbers beside ours"));

    // 2. Rerun: nothing runs again, the run files stay as they were.
    let summary = dir.join("runs/free-dense-1mpa-small/summary.json");
    let before = mtime(&summary);
    let again = paper::run(Scale::Small, None, &cases, &dir, 2, &log).unwrap();
    assert_eq!(again, vec![Outcome::Skipped, Outcome::Skipped]);
    assert_eq!(mtime(&summary), before);
    // A changed scene is not the finished run (a rerun would run it again).
    let mut l = cases[0].loaded().unwrap();
    l.scene.triaxial.as_mut().unwrap().axial_strain = 0.17;
    let changed = hydem::study::run::scene_hash(&l);
    assert!(!paper::finished(&dir.join("runs/free-dense-1mpa-small"), &changed));
    assert!(paper::finished(
        &dir.join("runs/free-dense-1mpa-small"),
        &cases[0].hash().unwrap()
    ));
    let rep = publish::write(&dir, &[]).unwrap();

    // 3. Past one machine: the Slurm array of the same runs in another directory,
    // then `hydem paper collect` gathers the finished runs from the first.
    let far = tmp.path().join("cluster");
    let bin = std::path::PathBuf::from(env!("CARGO_BIN_EXE_hydem"));
    let files = paper::emit_slurm(Scale::Small, None, &cases, &far, &bin.display().to_string()).unwrap();
    assert_eq!(files.len(), 3);
    let sbatch = std::fs::read_to_string(far.join("paper.sbatch")).unwrap();
    assert!(sbatch.contains("#SBATCH --array=0-1"), "{sbatch}");
    assert!(sbatch.contains("\" run \"scenes/$id.toml\""), "{sbatch}");
    let list = std::fs::read_to_string(far.join("cases.txt")).unwrap();
    assert_eq!(list.lines().next(), Some("free-dense-1mpa-small -"), "{list}");
    assert_eq!(list.lines().count(), 2);
    // Array task 0 as Slurm would start it (on "another machine": this directory).
    let task = std::process::Command::new("bash")
        .arg(far.join("paper.sbatch"))
        .env("SLURM_ARRAY_TASK_ID", "0")
        .env("SLURM_SUBMIT_DIR", &far)
        .output()
        .unwrap();
    assert!(task.status.success(), "{}", String::from_utf8_lossy(&task.stderr));
    let dense_hash = cases[0].hash().unwrap();
    assert!(paper::finished(&far.join("runs/free-dense-1mpa-small"), &dense_hash));
    assert!(!far.join("runs/free-loose-1mpa-small").exists());
    let o = hydem(120)
        .args(["paper", "collect"])
        .arg(&far)
        .arg("--from")
        .arg(dir.join("runs"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    // Only the loose run is missing there: it is gathered, the task's own run is kept.
    assert_eq!(stderr.matches("gathered from").count(), 1, "{stderr}");
    assert!(stderr.contains("free-loose-1mpa-small: gathered"), "{stderr}");
    let collected: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(far.join("paper-report.json")).unwrap()).unwrap();
    let mine = serde_json::to_value(&rep.numbers).unwrap();
    assert_eq!(
        collected["numbers"], mine,
        "the collected report (one run made by the Slurm task) has the same numbers"
    );
    // A second collect finds nothing new to gather.
    let o = hydem(120).args(["paper", "collect"]).arg(&far).output().unwrap();
    assert!(o.status.success());
    assert!(!String::from_utf8_lossy(&o.stderr).contains("gathered"));
}

#[test]
fn paper_refuses_bad_options_with_one_line() {
    let tmp = common::tempdir().unwrap();
    for (args, needle) in [
        (vec!["paper", "--scale", "huge", "--list"], "--scale"),
        (vec!["paper", "--only", "no-such-case", "--list"], "--only"),
    ] {
        let o = hydem(60)
            .args(&args)
            .arg("-o")
            .arg(tmp.path().join("x"))
            .output()
            .unwrap();
        assert!(!o.status.success(), "{args:?}");
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(stderr.contains(needle), "{stderr}");
        assert_eq!(common::one_line_error_problem(&stderr), None, "{stderr}");
    }
    // collect without a manifest names the file.
    let o = hydem(60).args(["paper", "collect"]).arg(tmp.path()).output().unwrap();
    assert!(!o.status.success());
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("manifest.json"), "{stderr}");
    // A directory of another scale's matrix is refused.
    let cases = two_cases();
    let dir = tmp.path().join("m");
    paper::emit_slurm(Scale::Small, None, &cases, &dir, "hydem").unwrap();
    let e = paper::run(Scale::Full, None, &[], &dir, 1, &|_| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("--scale small") && e.contains("--scale full"), "{e}");
    // ... and so is a directory of another reading, before anything runs.
    let e = paper::run(Scale::Small, Some("kn-3e6"), &[], &dir, 1, &|_| {})
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("the literal reading") && e.contains("--reading kn-3e6"),
        "{e}"
    );
    // An unknown reading atom is named.
    let o = hydem(60)
        .args(["paper", "--reading", "kn-3e6+stiffer", "--list"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && stderr.contains("`stiffer`"), "{stderr}");
}

/// `hydem paper --reading`: the sand, platens and membrane take the reading's
/// stiffness, the hydrate material keeps Table 1's; the ids stay the matrix's.
#[test]
fn a_reading_sets_the_sand_stiffness_and_leaves_the_hydrate_alone() {
    let o = hydem(60)
        .args([
            "paper",
            "--reading",
            "kn-3e6",
            "--only",
            "dist-loose-1mpa-sh20-small",
            "--list",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("dist-loose-1mpa-sh20-small"));
    let case = paper::select(paper::matrix(Scale::Small).unwrap(), "dist-loose-1mpa-sh20-small")
        .unwrap()
        .remove(0);
    let r = paper::calibrate::Reading::parse("kn-3e6").unwrap();
    let read = r.applied(&case, case.id.clone(), None).unwrap();
    assert_eq!(read.id, case.id);
    let scene = read.loaded().unwrap().scene;
    let hydrate = scene.hydrate.as_ref().unwrap().material.clone().unwrap();
    for m in &scene.materials {
        let want = if m.name == hydrate { 1.54e8 } else { 3e6 };
        assert_eq!((m.kn, m.ks), (Some(want), Some(want)), "{}", m.name);
    }
}

/// The `paper-` presets are their literal presets under the chosen reading, and the
/// `ext-` presets under the extended model's, exactly: the same scene as `hydem paper
/// --reading` builds from the literal one, so the two cannot drift apart; `hydem scene
/// list` says which is which.
#[test]
fn the_paper_presets_are_the_literal_presets_under_the_chosen_reading() {
    use hydem::compile::scene::presets::{find, EXT_READING, PAPER_READING, PRESETS};
    for (prefix, id) in [("paper-", PAPER_READING), ("ext-", EXT_READING)] {
        let reading = paper::calibrate::Reading::parse(id).unwrap();
        let mut n = 0;
        for p in PRESETS.iter().filter(|p| p.name.starts_with(prefix)) {
            let literal = find(&p.name[prefix.len()..]).unwrap_or_else(|| panic!("{}: no literal twin", p.name));
            let mut want = hydem::compile::scene::parse(literal.toml, literal.name).unwrap();
            let t = want.triaxial.as_ref().expect("a triaxial preset");
            let density = if t.porosity.unwrap_or(0.0) > 0.45 {
                paper::Density::Loose
            } else {
                paper::Density::Dense
            };
            let sigma = t.confining;
            reading.apply(&mut want, density, sigma).unwrap();
            want.name = Some(p.name.to_string());
            let got = hydem::compile::scene::parse(p.toml, p.name).unwrap();
            assert_eq!(got, want, "{} is not {} under {id}", p.name, literal.name);
            assert!(p.about.contains(id), "{}: {}", p.name, p.about);
            n += 1;
        }
        assert!(
            n >= 12,
            "the six hydrate-free cases at both scales have {prefix} presets ({n})"
        );
    }
    let o = hydem(30).args(["scene", "list"]).output().unwrap();
    let list = String::from_utf8_lossy(&o.stdout);
    assert!(
        list.contains("paper-dense-1mpa ") && list.contains(PAPER_READING) && list.contains("ext-dense-1mpa "),
        "{list}"
    );
}

#[test]
fn the_estimate_prices_the_cases_and_runs_nothing() {
    let tmp = common::tempdir().unwrap();
    let dir = tmp.path().join("est");
    let o = hydem(120)
        .args([
            "paper",
            "--estimate",
            "--scale",
            "small",
            "--only",
            "dist-loose-1mpa",
            "-j",
            "2",
            "-o",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(dir.join("estimate.md")).unwrap();
    for id in ["dist-loose-1mpa-sh00-small", "dist-loose-1mpa-sh20-small", "core-hours"] {
        assert!(md.contains(id), "{id} missing from:\n{md}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("estimate.json")).unwrap()).unwrap();
    let runs = json["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 4, "{json}");
    let work = |id: &str| {
        runs.iter().find(|r| r["id"] == id).unwrap()["work"][0]
            .as_f64()
            .unwrap()
    };
    // More hydrate, more work.
    assert!(work("dist-loose-1mpa-sh00-small") < work("dist-loose-1mpa-sh05-small"));
    assert!(work("dist-loose-1mpa-sh05-small") < work("dist-loose-1mpa-sh50-small"));
    assert!(json["core_hours"][0].as_f64().unwrap() > 0.0);
    // Nothing ran: no manifest, no runs.
    assert!(!dir.join("manifest.json").exists() && !dir.join("runs").exists());
}
