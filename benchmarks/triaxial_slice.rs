//! The triaxial slice of `hydem-crosscode`: the shear stage of a drained triaxial test
//! on the full-size dense specimen (D 10 x H 20 mm, 4,734 grains), the same specimen
//! and protocol in hydem and in LIGGGHTS (the deck of `hydem deck liggghts`).
//!
//! The scene is the preset `dense-1mpa-small-xc` (linear contacts, viscous normal
//! damping, which LIGGGHTS can express; no Cundall damping) at full size, with the
//! full-size presets' inertial number 1e-3 and 1% of axial strain. The servo is the
//! preset's, updated every 2 steps: every 50 steps (the protocol of the first
//! slice measurement) cannot hold sigma_r during this shear in either code (it reached
//! 3 MPa at 0.5% strain in both: this servo's gain per step falls with its interval).
//! Its consolidation ends loosely (stresses within 5% of 1 MPa, unbalanced ratio below
//! 0.1): it is not timed, only the shear is, so it is kept short.
//!
//! What is timed, per step of the shear:
//! - hydem: the shear stage's wall time (`summary.json`'s `stage_wall_s[2]` over
//!   `stage_steps[2]`), which includes its servo, output rows and measurements;
//! - LIGGGHTS: the sum of the `Loop time` of the deck's shear blocks (after its
//!   `consolidated:` line) over their steps. That leaves out the set-up of each block
//!   (the deck re-creates the cylinder between blocks, and each set-up builds the
//!   neighbour list), so it favours LIGGGHTS. The deck's whole shear stage, set-ups
//!   included (from the moment its `progress.txt` shows `consolidated:` to the end of
//!   the process, polled every 20 ms), is printed beside it.

use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};

/// Version of the slice's scene in its cache name: bump it when the scene changes.
const VERSION: u32 = 2;

/// The slice's scene, written as TOML into `cache` (rewritten when it differs), and
/// its prepared specimen and LIGGGHTS deck (made once with `hydem deck liggghts`, which
/// runs the Rust preparation). Returns the scene file and the deck's folder (the
/// specimen is in its `prepare/`).
pub fn prepare(cache: &Path, strain: f64, hydem: &Path) -> Result<(PathBuf, PathBuf)> {
    let preset = hydem::compile::scene::presets::find("dense-1mpa-small-xc").context("preset dense-1mpa-small-xc")?;
    let mut scene = hydem::compile::scene::parse(preset.toml, preset.name)?;
    let stem = format!("triaxial-slice-v{VERSION}-eps{strain}");
    scene.name = Some(stem.clone());
    // LIGGGHTS's tangential model in both codes (its deck refuses the rotated spring).
    scene.contact.shear_rotation = hydem::solver::contact::ShearRotation::Project;
    let t = scene.triaxial.as_mut().context("the preset is a triaxial scene")?;
    t.diameter = 10.0e-3;
    t.height = 20.0e-3;
    t.inertial_number = Some(1e-3);
    t.axial_strain = strain;
    t.tolerance = 0.05;
    t.unbalanced = 0.1;
    let text = scene.to_toml();
    let toml = cache.join(format!("{stem}.toml"));
    let deck = cache.join(format!("{stem}-deck"));
    if std::fs::read_to_string(&toml).ok().as_deref() != Some(text.as_str()) || !deck.join("in.deck").exists() {
        std::fs::create_dir_all(cache)?;
        std::fs::write(&toml, &text)?;
        if deck.exists() {
            std::fs::remove_dir_all(&deck)?;
        }
        eprintln!("preparing the triaxial slice's specimen (hydem deck liggghts) ...");
        let st = std::process::Command::new(hydem)
            .args(["deck", "liggghts"])
            .arg(&toml)
            .arg("-o")
            .arg(&deck)
            .args(["-j", "2"])
            .status()?;
        if !st.success() {
            bail!("hydem deck liggghts could not prepare the triaxial slice");
        }
    }
    Ok((toml, deck))
}

/// Grains and (seconds, steps) of the shear of a hydem run from its `summary.json`.
pub fn rust_shear(dir: &Path) -> Result<(usize, f64, u64)> {
    let path = dir.join("summary.json");
    let sum: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path)?)?;
    let particles = sum["particles"].as_u64().context("summary.json: particles")? as usize;
    let steps = sum["stage_steps"][2].as_u64().context("summary.json: stage_steps")?;
    let secs = sum["stage_wall_s"][2].as_f64().context("summary.json: stage_wall_s")?;
    if steps == 0 || secs <= 0.0 {
        bail!("{}: no shear stage timed", path.display());
    }
    Ok((particles, secs, steps))
}

/// (seconds, steps) of LIGGGHTS's shear: the `Loop time` lines after the deck's
/// `consolidated:` line, checked against the steps of its `sheared ... in N steps`.
pub fn liggghts_shear(log: &Path) -> Result<(f64, u64)> {
    let text = std::fs::read_to_string(log)?;
    let start = text
        .find("\nconsolidated:")
        .with_context(|| format!("{}: the deck never finished its consolidation", log.display()))?;
    let (mut secs, mut steps) = (0.0, 0u64);
    let mut sheared = None;
    for l in text[start..].lines() {
        if let Some(rest) = l.strip_prefix("Loop time of ") {
            // "Loop time of T on P procs for N steps with A atoms ..."
            let w: Vec<&str> = rest.split_whitespace().collect();
            let t: f64 = w.first().and_then(|x| x.parse().ok()).context("Loop time")?;
            let n: u64 = w.get(5).and_then(|x| x.parse().ok()).context("Loop time steps")?;
            secs += t;
            steps += n;
        } else if let Some(rest) = l.strip_prefix("sheared to axial strain ") {
            sheared = rest.split_whitespace().nth(2).and_then(|x| x.parse::<u64>().ok());
        }
    }
    match sheared {
        Some(n) if n == steps && n > 0 => Ok((secs, steps)),
        Some(n) => bail!(
            "{}: the shear blocks add up to {steps} steps, the deck says {n}",
            log.display()
        ),
        None => bail!("{}: the deck did not finish its shear", log.display()),
    }
}
