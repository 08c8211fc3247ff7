//! The YADE and LIGGGHTS decks without the codes themselves:
//! - golden files: the decks of the tiny scenes in `tests/golden/` (a Rust preparation
//!   of 20 grains, deterministic) are compared byte for byte with the files checked in
//!   beside them; `HYDEM_BLESS=1 cargo test --test decks` rewrites them after an
//!   intended change (review the diff);
//! - a scene a code cannot express is refused with an error naming the feature;
//! - a missing, failing or hanging reference code gives an error naming the code, the
//!   cause and the log, and keeps what was written (the deck, the preparation).

use crate::common;

use common::hydem;
use std::path::{Path, PathBuf};

fn golden_dir(scene: &str, code: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/golden/{scene}-{code}"))
}

fn check_golden(scene: &str, code: &str, files: &[&str]) {
    let tmp = common::tempdir().unwrap();
    let out = tmp.path().join("deck");
    let scene_path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/golden/{scene}.toml"));
    hydem(120)
        .args(["deck", code])
        .arg(&scene_path)
        .arg("-o")
        .arg(&out)
        .assert()
        .success();
    let golden = golden_dir(scene, code);
    let bless = std::env::var("HYDEM_BLESS").is_ok_and(|v| v == "1");
    if bless {
        std::fs::create_dir_all(&golden).unwrap();
    }
    for f in files {
        let got = std::fs::read_to_string(out.join(f)).unwrap_or_else(|e| panic!("{code} {f}: {e}"));
        if bless {
            std::fs::write(golden.join(f), &got).unwrap();
            continue;
        }
        let want = std::fs::read_to_string(golden.join(f))
            .unwrap_or_else(|e| panic!("golden {}: {e} (HYDEM_BLESS=1 writes it)", golden.join(f).display()));
        if got != want {
            let line = got
                .lines()
                .zip(want.lines())
                .position(|(a, b)| a != b)
                .map_or(0, |i| i + 1);
            panic!(
                "{code} deck {f} of {scene} differs from {} (first at line {line}); HYDEM_BLESS=1 rewrites it",
                golden.display()
            );
        }
    }
}

#[test]
fn liggghts_deck_matches_its_golden_file() {
    check_golden("tiny-project", "liggghts", &["in.deck", "packing.data", "context.json"]);
}

#[test]
fn yade_decks_match_their_golden_files() {
    check_golden("tiny-gamma", "yade", &["deck.py", "packing.txt", "context.json"]);
    check_golden("tiny-local", "yade", &["deck.py"]);
}

#[test]
fn a_deck_holds_only_what_its_scene_uses() {
    let read = |scene: &str, code: &str, f: &str| std::fs::read_to_string(golden_dir(scene, code).join(f)).unwrap();
    let (gamma, local) = (
        read("tiny-gamma", "yade", "deck.py"),
        read("tiny-local", "yade", "deck.py"),
    );
    // Local damping only where the scene has it; one material per grain (the exact
    // mass-proportional dashpot) only with viscous damping.
    assert!(local.contains("damping=0.7"), "local damping line missing");
    assert!(!gamma.contains("damping=0.7"), "local damping in a scene without it");
    assert!(gamma.contains("880000"), "gamma_n missing from the viscous deck");
    assert!(!local.contains("880000"), "gamma_n in a scene without it");
}

#[test]
fn liggghts_refuses_local_damping_by_name() {
    let tmp = common::tempdir().unwrap();
    hydem(60)
        .args(["deck", "liggghts", "dense-1mpa-small", "-o"])
        .arg(tmp.path())
        .assert()
        .code(2)
        .stderr_has("liggghts cannot express Cundall local damping (damping.local)");
}

#[test]
fn a_damping_ratio_is_refused_by_both_codes() {
    let tmp = common::tempdir().unwrap();
    let scene = tmp.path().join("ratio.toml");
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/tiny-gamma.toml"))
        .unwrap()
        .replace("normal_gamma = 8.8e5", "normal_ratio = 0.1");
    std::fs::write(&scene, text).unwrap();
    for code in ["yade", "liggghts"] {
        hydem(60)
            .args(["deck", code])
            .arg(&scene)
            .arg("-o")
            .arg(tmp.path().join(code))
            .assert()
            .code(2)
            .stderr_has(&format!("{code} cannot express viscous damping given as a ratio"));
    }
}

/// The tiny golden scene a code expresses: LIGGGHTS projects the tangential spring.
fn tiny(code: &str) -> &'static str {
    if code == "liggghts" {
        "tiny-project"
    } else {
        "tiny-gamma"
    }
}

/// Each code moves the tangential spring one way only: a deck of the other way is
/// refused by name when it is written, with the setting that it expresses.
#[test]
fn a_tangential_rotation_a_code_cannot_express_is_refused_by_name() {
    let tmp = common::tempdir().unwrap();
    let golden = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden");
    for (code, scene, given, own) in [
        ("liggghts", "tiny-gamma.toml", "rotate", "project"),
        ("yade", "tiny-project.toml", "project", "rotate"),
    ] {
        hydem(60)
            .args(["deck", code])
            .arg(golden.join(scene))
            .arg("-o")
            .arg(tmp.path().join(code))
            .assert()
            .code(2)
            .stderr_has(&format!("{code} cannot express contact.shear_rotation = \"{given}\""))
            .stderr_has(&format!("set \"{own}\""));
        assert!(
            !tmp.path().join(code).join("prepare").exists(),
            "{code}: prepared before refusing"
        );
    }
}

/// A reference run with the code's executable replaced by `exe`.
fn reference_run_with(code: &str, exe: &str, timeout: &str) -> (common::TempDir, PathBuf, String) {
    let tmp = common::tempdir().unwrap();
    let out = tmp.path().join("run");
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/golden/{}.toml", tiny(code)));
    let var = format!("HYDEM_{}", code.to_uppercase());
    let a = hydem(120)
        .env(var, exe)
        .args(["reference", "run", code])
        .arg(&scene)
        .arg("-o")
        .arg(&out)
        .args(["--timeout", timeout])
        .assert()
        .code(2);
    let stderr = String::from_utf8_lossy(&a.get_output().stderr).to_string();
    (tmp, out, stderr)
}

#[test]
fn a_missing_code_is_named_and_the_deck_is_kept() {
    let (_tmp, out, err) = reference_run_with("yade", "/nonexistent/yade", "60");
    assert!(err.contains("yade: executable `/nonexistent/yade` not found"), "{err}");
    assert!(err.contains("ci/install-references.sh"), "{err}");
    assert!(out.join("deck.py").is_file() && out.join("packing.txt").is_file());
    assert!(out.join("prepare/prepared.csv").is_file(), "the preparation is kept");
}

#[test]
fn a_failing_code_is_named_with_its_log() {
    let (_tmp, out, err) = reference_run_with("liggghts", "false", "60");
    let log = out.join("liggghts.log");
    assert!(err.contains("liggghts failed (exit status: 1)"), "{err}");
    assert!(err.contains(&log.display().to_string()), "{err}");
    assert!(log.is_file() && out.join("in.deck").is_file());
}

#[test]
fn a_hanging_code_is_killed_at_the_timeout() {
    let tmp = common::tempdir().unwrap();
    let fake = tmp.path().join("slow-yade");
    std::fs::write(&fake, "#!/bin/sh\necho started\nsleep 30\n").unwrap();
    std::process::Command::new("chmod")
        .arg("+x")
        .arg(&fake)
        .status()
        .unwrap();
    let t0 = std::time::Instant::now();
    let (_t, out, err) = reference_run_with("yade", fake.to_str().unwrap(), "1");
    assert!(t0.elapsed().as_secs() < 20, "not killed at the timeout");
    assert!(err.contains("yade timed out after 1 s and was killed"), "{err}");
    let log = std::fs::read_to_string(out.join("yade.log")).unwrap();
    assert!(log.contains("started"), "the log keeps what the code wrote: {log}");
}

#[test]
fn unreadable_output_is_named() {
    // A "code" that succeeds without writing reference-series.csv.
    let (_tmp, out, err) = reference_run_with("liggghts", "true", "60");
    assert!(err.contains("liggghts: cannot read"), "{err}");
    assert!(err.contains("reference-series.csv"), "{err}");
    assert!(err.contains(&out.join("liggghts.log").display().to_string()), "{err}");
}

#[test]
fn a_constant_servo_gain_reaches_both_decks() {
    let tmp = common::tempdir().unwrap();
    let gain_scene = |code: &str| {
        let golden = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/golden/{}.toml", tiny(code)));
        let text = std::fs::read_to_string(golden).unwrap();
        // A gain whose decimal form is short (the templates print floats as Rust does).
        let text = text.replace("[triaxial]\n", "[triaxial]\nservo_velocity_gain = 0.5\n");
        let scene = tmp.path().join(format!("gain-{code}.toml"));
        std::fs::write(&scene, text).unwrap();
        scene
    };
    for (code, file, lines) in [
        ("yade", "deck.py", &["    g = 0.5  # constant gain G"][..]),
        (
            "liggghts",
            "in.deck",
            &["variable        gtop equal 0.5\n", "variable        gcyl equal 0.5\n"][..],
        ),
    ] {
        let out = tmp.path().join(code);
        hydem(120)
            .args(["deck", code])
            .arg(gain_scene(code))
            .arg("-o")
            .arg(&out)
            .assert()
            .success();
        let deck = std::fs::read_to_string(out.join(file)).unwrap();
        for l in lines {
            assert!(deck.contains(l), "{code}: `{}` not in the deck", l.trim());
        }
        assert!(!deck.contains("servo.gain"), "{code}: template text left in the deck");
    }
}

/// What a deck cannot express about hydrate is refused by name at once, before any
/// preparation: bonded hydrate and dissociation in LIGGGHTS, PFC's parallel bond and
/// rigid patches in YADE.
#[test]
fn hydrate_a_deck_cannot_express_is_refused_by_name() {
    let tmp = common::tempdir().unwrap();
    let cases = [
        ("liggghts", "hydrate-dist-sh20-small-xc", "[hydrate] with bonds"),
        ("liggghts", "hydrate-patchy-sh20-small-xc", "rigid clusters only"),
        (
            "yade",
            "hydrate-patchy-rigid-sh20-small-xc",
            "hydrate.patches = \"rigid\"",
        ),
        ("yade", "hydrate-dist-sh20-small", "hydrate.bond.law = \"parallel\""),
        ("yade", "dissociation-cs-low-small", "hydrate.bond.law = \"parallel\""),
        ("liggghts", "dissociation-cs-low-small-xc", "[dissociation]"),
    ];
    for (code, scene, what) in cases {
        let dir = tmp.path().join(format!("{code}-{scene}"));
        let t0 = std::time::Instant::now();
        let o = hydem(60).args(["deck", code, scene, "-o"]).arg(&dir).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{code} {scene}: accepted");
        assert!(err.contains(what), "{code} {scene}: {err}");
        assert!(
            t0.elapsed().as_secs_f64() < 10.0,
            "{code} {scene}: refused only after a run"
        );
        assert!(
            !dir.join("prepare").exists(),
            "{code} {scene}: prepared before refusing"
        );
    }
}

/// The YADE deck of a dissociation scene, from a hydrated start point, under each
/// boundary: the stage's settings, its blocks of steps (as hydem's: 200 per stage) and
/// the list of the start point's hydrate particles it shrinks.
#[test]
fn the_yade_dissociation_deck_shrinks_the_start_points_hydrate_under_each_boundary() {
    let tmp = common::tempdir().unwrap();
    let start = tmp.path().join("start");
    hydem(600)
        .args([
            "run",
            "dissociation-cs-low-small-xc",
            "--stop-after",
            "hydrate",
            "-q",
            "-o",
        ])
        .arg(&start)
        .assert()
        .success();
    let hydrated: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(start.join("hydrated.json")).unwrap()).unwrap();
    let hydrate = hydrated["hydrate_material"].as_str().unwrap();
    let count = hydrated["particles"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|p| p["material"] == hydrate)
        .count();
    assert!(count > 100, "{count} hydrate particles");
    let text = String::from_utf8(
        hydem(30)
            .args(["scene", "show", "dissociation-cs-low-small-xc"])
            .output()
            .unwrap()
            .stdout,
    )
    .unwrap();
    for b in ["cs", "zs", "k0"] {
        let scene = tmp.path().join(format!("{b}.toml"));
        let t = text.replacen("boundary = \"cs\"", &format!("boundary = \"{b}\""), 1);
        assert!(t.contains(&format!("boundary = \"{b}\"")), "no boundary in:\n{text}");
        std::fs::write(&scene, t).unwrap();
        let dir = tmp.path().join(b);
        hydem(60)
            .args(["deck", "yade"])
            .arg(&scene)
            .arg("--prepared")
            .arg(&start)
            .arg("-o")
            .arg(&dir)
            .assert()
            .success();
        let deck = std::fs::read_to_string(dir.join("deck.py")).unwrap();
        for want in [
            format!("boundary = \"{b}\""),
            "DISS_Q, DISS_DURATION, DISS_SETTLE = 600000.0, 0.0002, 0.0004".to_string(),
            // ceil((2e-4 + 4e-4) / 200 / 2e-8) steps per block.
            "DISS_FAILURE, DISS_BLOCK = 0.15, 150".to_string(),
            "write_row(4,".to_string(),
        ] {
            assert!(deck.contains(&want), "{b}: no `{want}` in the deck");
        }
        let listed = std::fs::read_to_string(dir.join("hydrate.txt")).unwrap();
        let indices: Vec<usize> = listed
            .lines()
            .filter(|l| !l.starts_with('#'))
            .map(|l| l.trim().parse().unwrap())
            .collect();
        assert_eq!(indices.len(), count, "{b}: hydrate.txt");
        let particles = hydrated["particles"].as_array().unwrap();
        assert!(
            indices.iter().all(|&k| particles[k]["material"] == hydrate),
            "{b}: a listed particle is not hydrate"
        );
    }
}
