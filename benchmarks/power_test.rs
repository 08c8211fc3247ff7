//! `hydem-power`: the power test of the cross-code comparison (docs/compare.md, "The
//! power test"). A bias is planted in one "code" (hydem with the grains' stiffness or
//! friction multiplied by a factor) and judged against hydem as it is by the
//! comparator's own rule, on independent replica sets of independent specimens. Prints
//! how often the bias that moves the metric by its tolerance is caught (at least 9 of 10
//! sets) and how often one of a tenth of it is flagged (at most the false-alarm rate),
//! with the shift each bias actually caused; writes power-test.md and power-test.json.
//! Finished runs in the output directory are reused.
//!
//! Usage: `cargo run --release --bin hydem-power -- SCENE --metric e50 --knob stiffness
//! --full 1.33 --tenth 1.031 [--sets 10] [--specimens 5] [-j 2] [-o DIR]`.

use anyhow::{bail, Context, Result};
use clap::Parser;
use hydem::compile::scene::{self, presets, LoadedScene};
use hydem::harness::compare::planted::{self, Knob, Plan};
use hydem::record::metric::Metric;
use std::path::PathBuf;

#[derive(Parser)]
#[command(about = "Power test of the cross-code comparison: a planted bias, caught or not")]
struct Args {
    /// Preset or scene file (triaxial).
    scene: String,
    /// The metric judged (a name of `hydem compare --print-tolerances`).
    #[arg(long, default_value = "e50")]
    metric: String,
    /// What the bias changes on the grains: stiffness (kn and ks) or friction.
    #[arg(long, default_value = "stiffness")]
    knob: String,
    /// Factor that moves the metric by its tolerance.
    #[arg(long)]
    full: f64,
    /// Factor that moves it by a tenth of that.
    #[arg(long)]
    tenth: f64,
    /// Independent replica sets.
    #[arg(long, default_value_t = 10)]
    sets: usize,
    /// Specimens per set (>= 2).
    #[arg(long, default_value_t = 5)]
    specimens: usize,
    /// Runs at once.
    #[arg(short = 'j', long, default_value_t = 2)]
    jobs: usize,
    /// Output directory.
    #[arg(short, long, default_value = "hydem-power")]
    out: PathBuf,
}

fn resolve(arg: &str) -> Result<LoadedScene> {
    if let Some(p) = presets::find(arg) {
        return Ok(LoadedScene {
            scene: scene::parse(p.toml, p.name)?,
            base_dir: PathBuf::from("."),
            text: p.toml.to_string(),
            source: None,
        });
    }
    scene::load(std::path::Path::new(arg)).with_context(|| format!("loading {arg}"))
}

fn main() -> Result<()> {
    let a = Args::parse();
    let Some(metric) = Metric::parse(&a.metric) else {
        bail!("--metric {}: not a metric of the comparison", a.metric);
    };
    let Some(knob) = Knob::parse(&a.knob) else {
        bail!("--knob {}: stiffness or friction", a.knob);
    };
    for (name, f) in [("--full", a.full), ("--tenth", a.tenth)] {
        if !(f.is_finite() && f > 0.0 && f < 10.0) {
            bail!("{name} = {f}: a factor in (0, 10)");
        }
    }
    if a.sets == 0 || a.specimens < 2 || a.jobs == 0 {
        bail!("--sets >= 1, --specimens >= 2 and -j >= 1 are needed");
    }
    let loaded = resolve(&a.scene)?;
    if loaded.scene.triaxial.is_none() {
        bail!("{}: not a triaxial scene", a.scene);
    }
    let plan = Plan {
        scene: loaded,
        metric,
        knob,
        full: a.full,
        tenth: a.tenth,
        sets: a.sets,
        specimens: a.specimens,
        jobs: a.jobs,
        out: a.out.clone(),
    };
    let t0 = std::time::Instant::now();
    let o = planted::run(&plan, &|m| eprintln!("hydem-power: {m}")).map_err(anyhow::Error::msg)?;
    let md = planted::markdown(&o);
    std::fs::create_dir_all(&a.out)?;
    std::fs::write(a.out.join("power-test.md"), &md)?;
    std::fs::write(a.out.join("power-test.json"), serde_json::to_string_pretty(&o)? + "\n")?;
    println!("{md}\n\n{:.0} s", t0.elapsed().as_secs_f64());
    Ok(())
}
