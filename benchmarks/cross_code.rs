//! `hydem-crosscode`: the same work in hydem (1 and 2 threads), LIGGGHTS (serial and
//! `mpirun -np 2`) and YADE (`-j1`, `-j2`), alternating: a static confined packing at
//! several sizes, and the triaxial slice (the shear of a drained triaxial test on the
//! full-size dense specimen, `triaxial_slice`; hydem and LIGGGHTS). It prints
//! particle-steps per second, the ratios to LIGGGHTS serial and the peak resident
//! memory of each process.
//!
//! The packings are those of `hydem-bench` (cached under `target/bench-cache/`; made by
//! running `hydem-bench --particles N` when absent: the 80,000-grain one, the size of
//! the full hydrate specimens, takes several minutes the first time). Every code runs them undamped
//! (LIGGGHTS has no Cundall local damping; the same work everywhere) with linear
//! constant-stiffness contacts (ball rule, 5e6 N/m between grains), mu = 0.5 and the
//! six walls at their final positions. hydem runs as `hydem run SCENE` (its
//! summary's loop time, which includes the first neighbour-list build); LIGGGHTS and
//! YADE run the decks of `hydem::harness::deck::static_packing` (their loop time after 100
//! warm-up steps). Peak memory: VmHWM of the process, polled (for mpirun, summed over
//! its children).
//!
//! Usage: `cargo run --release --bin hydem-crosscode -- [--particles-list 1000,5000,20000,80000]
//! [--steps 2000] [--repeats 2] [--codes rust,liggghts,yade] [--workloads static,triaxial]
//! [--slice-strain 0.01] [-o DIR]`. It prints the date, the CPU and the core count above
//! the table (the README's table carries them) and writes both into
//! `DIR/<UTC time>/results.json`.

use anyhow::{bail, Context, Result};
use clap::Parser;
use hydem::harness::deck::{static_packing::static_packing, Code};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod triaxial_slice;

#[derive(Parser)]
struct Args {
    /// Packing sizes (grains).
    #[arg(long, value_delimiter = ',', default_value = "1000,5000,20000,80000")]
    particles_list: Vec<usize>,
    /// Steps per measured run.
    #[arg(long, default_value_t = 2000)]
    steps: u64,
    /// Runs of each code and thread count (alternating).
    #[arg(long, default_value_t = 2)]
    repeats: usize,
    /// Codes: rust, liggghts, yade.
    #[arg(long, value_delimiter = ',', default_value = "rust,liggghts,yade")]
    codes: Vec<String>,
    /// Workloads: static (the packings), triaxial (the slice).
    #[arg(long, value_delimiter = ',', default_value = "static,triaxial")]
    workloads: Vec<String>,
    /// Axial strain of the triaxial slice's timed shear.
    #[arg(long, default_value_t = 0.01)]
    slice_strain: f64,
    /// Work directory: each invocation writes into a new `<UTC time>/` below it (decks,
    /// outputs, results.json).
    #[arg(short, long, default_value = "target/crosscode")]
    out: PathBuf,
}

#[derive(Clone, Debug, serde::Serialize)]
struct Sample {
    /// `static` (the packing) or `triaxial` (the slice's shear).
    workload: String,
    particles: usize,
    code: String,
    procs: usize,
    rate: f64,
    /// Triaxial slice: particle-steps/s over the whole shear stage (LIGGGHTS: the
    /// deck's block set-ups included; hydem: the same as `rate`).
    whole_stage_rate: Option<f64>,
    peak_rss_kb: u64,
}

fn bin_dir() -> PathBuf {
    std::env::current_exe()
        .ok()
        .and_then(|p| p.parent().map(Path::to_path_buf))
        .unwrap_or_default()
}

/// Run `cmd` to the end, polling the peak resident memory of it and its children (kB).
fn run_polled(cmd: Command, log: &Path, timeout_s: f64) -> Result<u64> {
    Ok(run_watched(cmd, log, timeout_s, None)?.0)
}

/// `run_polled`, and also the seconds from the moment `watch`'s file first holds its
/// text (checked at every poll) to the end of the process.
fn run_watched(
    mut cmd: Command,
    log: &Path,
    timeout_s: f64,
    watch: Option<(&Path, &str)>,
) -> Result<(u64, Option<f64>)> {
    let out = std::fs::File::create(log)?;
    let err = out.try_clone()?;
    let mut child = cmd.stdin(Stdio::null()).stdout(out).stderr(err).spawn()?;
    let pid = child.id();
    let t0 = Instant::now();
    let mut peak = 0u64;
    let mut seen: Option<Instant> = None;
    loop {
        peak = peak.max(tree_hwm_kb(pid));
        if let (None, Some((file, text))) = (seen, watch) {
            if std::fs::read_to_string(file).is_ok_and(|t| t.contains(text)) {
                seen = Some(Instant::now());
            }
        }
        if let Some(status) = child.try_wait()? {
            if !status.success() {
                bail!("{:?} failed ({status}); see {}", cmd.get_program(), log.display());
            }
            return Ok((peak, seen.map(|s| s.elapsed().as_secs_f64())));
        }
        if t0.elapsed().as_secs_f64() > timeout_s {
            let _ = child.kill();
            bail!("{:?} timed out; see {}", cmd.get_program(), log.display());
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// VmHWM of a process plus that of its children (recursively), kB.
fn tree_hwm_kb(pid: u32) -> u64 {
    let own = std::fs::read_to_string(format!("/proc/{pid}/status"))
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1).and_then(|v| v.parse().ok()))
        })
        .unwrap_or(0);
    let children: Vec<u32> = std::fs::read_dir(format!("/proc/{pid}/task"))
        .map(|d| {
            d.flatten()
                .filter_map(|t| std::fs::read_to_string(t.path().join("children")).ok())
                .flat_map(|s| {
                    s.split_whitespace()
                        .filter_map(|x| x.parse().ok())
                        .collect::<Vec<u32>>()
                })
                .collect()
        })
        .unwrap_or_default();
    // mpirun itself is small; its ranks are what counts.
    own + children.iter().map(|&c| tree_hwm_kb(c)).sum::<u64>()
}

/// The command that runs the deck of `c` in its folder on `procs` processes (LIGGGHTS:
/// `mpirun -np` beyond one) or threads (YADE `-j`).
fn reference_cmd(c: Code, procs: usize) -> Result<Command> {
    let (exe, _) = hydem::harness::deck::runner::executable(c);
    let deck = hydem::harness::deck::deck_file(c);
    Ok(match (c, procs) {
        (Code::Rust, _) => bail!("--codes: rust is measured in-process, not as a deck"),
        (Code::Liggghts, 1) => {
            let mut k = Command::new(&exe);
            k.args(["-in", deck]);
            k
        }
        (Code::Liggghts, p) => {
            let mut k = Command::new("mpirun");
            k.args(["--allow-run-as-root", "--oversubscribe", "-np", &p.to_string(), &exe]);
            k.args(["-in", deck]);
            k
        }
        (Code::Yade, p) => {
            let mut k = Command::new(&exe);
            k.args(["-n", "-x", &format!("-j{p}"), deck]);
            k
        }
    })
}

/// Every (code, processes) pair of `codes` on one and two.
fn runs_of(codes: &[String]) -> Vec<(String, usize)> {
    codes.iter().flat_map(|c| [1, 2].map(|p| (c.clone(), p))).collect()
}

/// The triaxial slice (see `triaxial_slice`): each run of `runs` (YADE left out: its
/// deck's loop is not timed by block) `--repeats` times, alternating.
fn slice(args: &Args, out: &Path, cache: &Path, runs: &[(String, usize)], samples: &mut Vec<Sample>) -> Result<()> {
    let (toml, deck) = triaxial_slice::prepare(cache, args.slice_strain, &bin_dir().join("hydem"))?;
    for rep in 0..args.repeats {
        for (code, procs) in runs.iter().filter(|(c, _)| c != "yade") {
            let dir = out.join(format!("slice-{code}-{procs}-r{rep}"));
            let log = dir.join("run.log");
            let (name, particles, secs, steps, whole, peak) = if code == "rust" {
                std::fs::create_dir_all(out)?;
                let mut cmd = Command::new(bin_dir().join("hydem"));
                cmd.arg("run").arg(&toml).arg("--prepared").arg(deck.join("prepare"));
                cmd.args(["-q", "-j", &procs.to_string(), "-o"]).arg(&dir);
                // The log goes beside the run's folder: `hydem run` wants that folder new.
                let peak = run_polled(cmd, &out.join(format!("slice-{code}-{procs}-r{rep}.log")), 3600.0)?;
                let (n, secs, steps) = triaxial_slice::rust_shear(&dir)?;
                ("hydem".to_string(), n, secs, steps, Some(secs), peak)
            } else {
                let Some(c) = Code::parse(code) else {
                    bail!("--codes: unknown code `{code}`");
                };
                std::fs::create_dir_all(&dir)?;
                for f in [hydem::harness::deck::deck_file(c), "packing.data"] {
                    std::fs::copy(deck.join(f), dir.join(f))?;
                }
                let mut cmd = reference_cmd(c, *procs)?;
                cmd.current_dir(&dir);
                let progress = dir.join("progress.txt");
                let (peak, stage) = run_watched(cmd, &log, 3600.0, Some((&progress, "\nconsolidated:")))?;
                let (secs, steps) = triaxial_slice::liggghts_shear(&log)?;

                let n = hydem::compile::packing::read(&deck.join("prepare").join("prepared.csv"))?.len();
                (c.name().to_string(), n, secs, steps, stage, peak)
            };
            let rate = particles as f64 * steps as f64 / secs;
            eprintln!(
                "triaxial slice {name} x{procs} (repeat {}): {steps} shear steps, {:.3} ms/step, {rate:.3e} particle-steps/s \
                 (whole stage: {})",
                rep + 1,
                1e3 * secs / steps as f64,
                whole.map_or("not seen".into(), |w| format!("{:.3} ms/step", 1e3 * w / steps as f64))
            );
            samples.push(Sample {
                workload: "triaxial".into(),
                particles,
                code: name,
                procs: *procs,
                rate,
                whole_stage_rate: whole.map(|w| particles as f64 * steps as f64 / w),
                peak_rss_kb: peak,
            });
        }
    }
    Ok(())
}

fn loop_seconds(code: Code, log: &Path) -> Result<f64> {
    let text = std::fs::read_to_string(log)?;
    let secs = match code {
        Code::Rust => None,
        Code::Liggghts => text
            .lines()
            .rfind(|l| l.starts_with("Loop time of "))
            .and_then(|l| l["Loop time of ".len()..].split_whitespace().next()?.parse().ok()),
        Code::Yade => text
            .lines()
            .find(|l| l.starts_with("HYDEM_LOOP "))
            .and_then(|l| l.split_whitespace().nth(1)?.parse().ok()),
    };
    secs.with_context(|| format!("no loop time in {}", log.display()))
}

fn main() -> Result<()> {
    let args = Args::parse();
    // Each invocation in a directory of its own (UTC time), each run in its own below it:
    // a finished run is never overwritten, this invocation's or an earlier one's.
    let out = args.out.join(hydem::record::clock::now_utc().replace(':', ""));
    if out.exists() {
        bail!("{} exists: another benchmark started this second", out.display());
    }
    std::fs::create_dir_all(&out)?;
    let cache = Path::new(env!("CARGO_MANIFEST_DIR")).join("target").join("bench-cache");
    let mut samples: Vec<Sample> = Vec::new();
    for w in &args.workloads {
        if w != "static" && w != "triaxial" {
            bail!("--workloads: unknown workload `{w}` (static, triaxial)");
        }
    }
    if !(args.slice_strain > 0.0 && args.slice_strain <= 0.2) {
        bail!("--slice-strain = {}: must be in (0, 0.2]", args.slice_strain);
    }
    let statics: &[usize] = if args.workloads.iter().any(|w| w == "static") {
        &args.particles_list
    } else {
        &[]
    };
    for &n in statics {
        let stem = format!("static-packing-N{n}-v1");
        let toml = cache.join(format!("{stem}.toml"));
        if !toml.exists() {
            eprintln!("preparing the {n}-grain packing with hydem-bench ...");
            let st = Command::new(bin_dir().join("hydem-bench"))
                .args([
                    "--particles",
                    &n.to_string(),
                    "--steps",
                    "10",
                    "--repeats",
                    "1",
                    "--threads-list",
                    "2",
                ])
                .args(["--quiet-wait", "0"])
                .status()?;
            if !st.success() {
                bail!("hydem-bench could not prepare the {n}-grain packing");
            }
        }
        let mut loaded = hydem::compile::scene::load(&toml)?;
        let s = &mut loaded.scene;
        s.damping.local = 0.0;
        s.name = Some(format!("crosscode-N{n}"));
        let e = hydem::compile::build::build_engine(s, &loaded.base_dir)?;
        let dt = e.world().dt;
        let skin = e.world().skin;
        drop(e);
        s.simulation.duration = args.steps as f64 * dt;
        s.simulation.output_interval = args.steps;
        let undamped = cache.join(format!("{stem}-undamped.toml"));
        std::fs::write(&undamped, s.to_toml())?;
        let rows = hydem::compile::packing::read(&cache.join(format!("{stem}.csv")))?;
        let runs = runs_of(&args.codes);
        for rep in 0..args.repeats {
            for (code, procs) in &runs {
                let dir = out.join(format!("N{n}-{code}-{procs}-r{rep}"));
                std::fs::create_dir_all(&dir)?;
                let log = dir.join("run.log");
                let rate = match code.as_str() {
                    "rust" => {
                        let mut cmd = Command::new(bin_dir().join("hydem"));
                        cmd.args(["run", undamped.to_str().unwrap_or_default(), "-q", "-o"])
                            .arg(&dir)
                            .args(["-j", &procs.to_string()]);
                        let peak = run_polled(cmd, &log, 3600.0)?;
                        let sum: serde_json::Value =
                            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json"))?)?;
                        let rate = sum["particle_steps_per_s"].as_f64().unwrap_or(f64::NAN);
                        samples.push(Sample {
                            workload: "static".into(),
                            particles: n,
                            code: "hydem".into(),
                            procs: *procs,
                            rate,
                            whole_stage_rate: None,
                            peak_rss_kb: peak,
                        });
                        rate
                    }
                    other => {
                        let Some(c) = Code::parse(other) else {
                            bail!("--codes: unknown code `{other}`");
                        };
                        // The scene in the code's terms (LIGGGHTS projects the tangential
                        // spring; hydem's run rotates it, a few more operations per contact).
                        let scene = hydem::harness::deck::in_terms_of(c, &loaded.scene)
                            .map_or_else(|| loaded.scene.clone(), |(s, _)| s);
                        let deck = static_packing(c, &scene, &rows, dt, skin, args.steps, 100)?;
                        deck.write(&dir)?;
                        let mut cmd = reference_cmd(c, *procs)?;
                        cmd.current_dir(&dir);
                        let peak = run_polled(cmd, &log, 3600.0)?;
                        let secs = loop_seconds(c, &log)?;
                        let rate = n as f64 * args.steps as f64 / secs;
                        samples.push(Sample {
                            workload: "static".into(),
                            particles: n,
                            code: c.name().into(),
                            procs: *procs,
                            rate,
                            whole_stage_rate: None,
                            peak_rss_kb: peak,
                        });
                        rate
                    }
                };
                eprintln!(
                    "N {n} {code} x{procs} (repeat {}): {rate:.3e} particle-steps/s",
                    rep + 1
                );
            }
        }
    }
    if args.workloads.iter().any(|w| w == "triaxial") {
        slice(&args, &out, &cache, &runs_of(&args.codes), &mut samples)?;
    }
    // Best of the repeats per (workload, N, code, procs).
    let same = |a: &Sample, b: &Sample| {
        a.workload == b.workload && a.particles == b.particles && a.code == b.code && a.procs == b.procs
    };
    let mut best: Vec<Sample> = Vec::new();
    for s in &samples {
        match best.iter_mut().find(|b| same(b, s)) {
            Some(b) if b.rate >= s.rate => {}
            Some(b) => *b = s.clone(),
            None => best.push(s.clone()),
        }
    }
    // What the README's table needs beside the figures: when, where, what ran.
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let meta = format!(
        "{}; {cpu}, {cores} cores available; hydem {}; {} steps per run, best of {} alternating runs",
        hydem::record::clock::now_utc(),
        env!("CARGO_PKG_VERSION"),
        args.steps,
        args.repeats
    );
    println!("{meta}\n");
    println!(
        "| workload | grains | code | threads / procs | particle-steps/s (best of {}) | / LIGGGHTS serial | / own 1 | \
         whole stage | peak RSS (MB) |",
        args.repeats
    );
    println!("|---|---:|---|---:|---:|---:|---:|---:|---:|");
    for b in &best {
        let of = |code: &str, p: usize| {
            best.iter()
                .find(|x| x.workload == b.workload && x.particles == b.particles && x.code == code && x.procs == p)
                .map(|x| x.rate)
        };
        let vs_lig = of("liggghts", 1).map_or("-".into(), |l| format!("{:.2}", b.rate / l));
        let vs_own = of(&b.code, 1).map_or("-".into(), |l| format!("{:.2}", b.rate / l));
        println!(
            "| {} | {} | {} | {} | {:.3e} | {} | {} | {} | {:.0} |",
            b.workload,
            b.particles,
            b.code,
            b.procs,
            b.rate,
            vs_lig,
            vs_own,
            b.whole_stage_rate.map_or("-".into(), |w| format!("{w:.3e}")),
            b.peak_rss_kb as f64 / 1024.0
        );
    }
    let results = serde_json::json!({ "meta": meta, "samples": samples });
    std::fs::write(out.join("results.json"), serde_json::to_string_pretty(&results)? + "\n")?;
    Ok(())
}
