//! The `paper` and `calibrate` commands of the binary: options resolved, the library
//! called, the lines printed.

use super::*;

/// A preset name or a path.
/// A path that exists is a file, a name that is no path is a preset, and a name that is
/// both is refused (say `./NAME` for the file).
pub(super) fn resolve(arg: &str) -> Result<LoadedScene> {
    let path = PathBuf::from(arg);
    if let Some(p) = presets::find(arg) {
        if path.exists() {
            bail!(
                "`{arg}` is both a preset and a file here: write ./{arg} (or its full path) for the file, or run from \
                 another directory for the preset"
            );
        }
        let scene = scene::parse(p.toml, p.name)?;
        return Ok(LoadedScene {
            scene,
            base_dir: PathBuf::from("."),
            text: p.toml.to_string(),
            source: None,
        });
    }
    if !path.exists() {
        let names: Vec<_> = presets::PRESETS.iter().map(|p| p.name).collect();
        bail!(
            "no scene file `{arg}` and no preset of that name (presets: {})",
            names.join(", ")
        );
    }
    Ok(scene::load(&path)?)
}

/// `hydem paper ...`: run (or emit, or collect) the matrix, then write the report.
#[allow(clippy::too_many_arguments)]
pub(super) fn paper(
    action: Option<PaperAction>,
    scale: &str,
    jobs: usize,
    only: &str,
    list: bool,
    estimate: bool,
    emit_slurm: Option<PathBuf>,
    hydem_bin: Option<String>,
    reading: Option<&str>,
    out: &std::path::Path,
) -> Result<ExitCode> {
    use hydem::harness::paper;
    let command: Vec<String> = std::env::args().collect();
    let meta = |dir: &std::path::Path| {
        vec![
            format!("hydem {}", env!("CARGO_PKG_VERSION")),
            format!("command: {}", command.join(" ")),
            format!("report written {}", hydem::record::clock::now_utc()),
            format!("directory: {}", dir.display()),
            format!(
                "machine: {} cores available",
                std::thread::available_parallelism().map_or(1, |n| n.get())
            ),
        ]
    };
    let print_report = |rep: &paper::report::PaperReport, dir: &std::path::Path| -> Result<()> {
        use paper::report::Flag;
        let count = |f: Flag| rep.numbers.iter().filter(|n| n.flag == f).count();
        let claims = |f: Flag| rep.claims.iter().filter(|n| n.flag == f).count();
        say!(
            "paper report: {} numbers within tolerance, {} outside, {} not judged; claims {} true, {} false, {} not judged; {} figures; {}",
            count(Flag::Pass),
            count(Flag::Fail),
            count(Flag::NotJudged),
            claims(Flag::Pass),
            claims(Flag::Fail),
            claims(Flag::NotJudged),
            rep.figures.len(),
            dir.join("paper-report.md").display()
        );
        Ok(())
    };
    if let Some(PaperAction::Collect { dir, from }) = action {
        let _lock = claim_for(&dir, Writer::Paper, false, &[])?;
        for (id, src) in paper::gather(&dir, &from)? {
            hydem::note!("hydem: {id}: gathered from {}", src.display());
        }
        let rep = paper::publish::write(&dir, &meta(&dir))?;
        print_report(&rep, &dir)?;
        return Ok(ExitCode::SUCCESS);
    }
    let scale = paper::Scale::parse(scale)?;
    let mut cases = paper::select(paper::matrix(scale)?, only)?;
    let reading = match reading {
        Some(r) => {
            let r = paper::calibrate::Reading::parse(r)?;
            cases = cases
                .iter()
                .map(|c| r.applied(c, c.id.clone(), None))
                .collect::<Result<_, _>>()?;
            (!r.atoms.is_empty()).then_some(r.id)
        }
        None => None,
    };
    let reading = reading.as_deref();
    if list {
        print_lines(cases.iter().map(|c| {
            format!(
                "{:<34} {:<12} {:<5} sigma'o {:>4.2} MPa  Sh {:>3.0}%{}",
                c.id,
                format!("{:?}", c.group).to_lowercase(),
                c.density.name(),
                c.confining / 1e6,
                100.0 * c.saturation,
                c.clusters.map_or(String::new(), |k| format!("  {k} clusters"))
            )
        }))?;
        return Ok(ExitCode::SUCCESS);
    }
    if let Some(dir) = emit_slurm {
        let bin = match hydem_bin {
            Some(b) => b,
            None => std::env::current_exe()?.canonicalize()?.display().to_string(),
        };
        let _lock = claim_for(&dir, Writer::Paper, false, &[])?;
        let files = paper::emit_slurm(scale, reading, &cases, &dir, &bin)?;
        say!(
            "{} runs as a Slurm job array: {} (submit from {}; then hydem paper collect {})",
            cases.len(),
            files
                .iter()
                .map(|f| f.display().to_string())
                .collect::<Vec<_>>()
                .join(", "),
            dir.display(),
            dir.display()
        );
        return Ok(ExitCode::SUCCESS);
    }
    let jobs = if jobs == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        jobs.min(256)
    };
    if estimate {
        // The matrix runs each case on one thread: the rate of one thread.
        let rate = hydem::study::run::with_threads(1, hydem::study::run::estimate::measure_rate)?
            .ok_or_else(|| anyhow::anyhow!("the rate probe did not run"))?;
        let m = paper::estimate::matrix(&cases, rate, jobs)?;
        let md = paper::estimate::markdown(&m);
        std::fs::create_dir_all(out)?;
        hydem::atomic::write(out.join("estimate.md"), &md)?;
        hydem::atomic::write(out.join("estimate.json"), serde_json::to_string_pretty(&m)? + "\n")?;
        say_part!("{md}");
        say!("written: {}", out.join("estimate.md").display());
        return Ok(ExitCode::SUCCESS);
    }
    let t0 = std::time::Instant::now();
    let log = |l: &str| hydem::note!("hydem: {l}");
    // One matrix run per directory at a time.
    let _lock = claim_for(out, Writer::Paper, false, &[])?;
    let outcomes = paper::run(scale, reading, &cases, out, jobs, &log)?;
    let failed: Vec<String> = cases
        .iter()
        .zip(&outcomes)
        .filter_map(|(c, o)| match o {
            paper::Outcome::Failed(why) => Some(format!("{}: {why}", c.id)),
            _ => None,
        })
        .collect();
    let mut m = meta(out);
    m.push(format!(
        "this invocation: {} runs ({} skipped as finished) on {jobs} jobs in {:.0} s wall",
        cases.len(),
        outcomes.iter().filter(|o| **o == paper::Outcome::Skipped).count(),
        t0.elapsed().as_secs_f64()
    ));
    let rep = paper::publish::write(out, &m)?;
    print_report(&rep, out)?;
    if !failed.is_empty() {
        for f in &failed {
            hydem::note!("hydem: run failed: {f}");
        }
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}

/// `hydem calibrate ...`: run the readings (unless --collect), then write the table.
#[allow(clippy::too_many_arguments)]
pub(super) fn calibrate(
    scale: &str,
    readings: &[String],
    seeds: u64,
    only: &str,
    jobs: usize,
    list: bool,
    collect: bool,
    out: &std::path::Path,
) -> Result<ExitCode> {
    use hydem::harness::paper::{self, calibrate as cal};
    let t0 = std::time::Instant::now();
    if !collect {
        let scale = paper::Scale::parse(scale)?;
        let ids: Vec<String> = if readings.is_empty() {
            cal::DEFAULT_READINGS.iter().map(|s| s.to_string()).collect()
        } else {
            readings.to_vec()
        };
        let parsed = ids
            .iter()
            .map(|r| cal::Reading::parse(r))
            .collect::<Result<Vec<_>, _>>()?;
        let seed_list: Vec<u64> = (1..=seeds).collect();
        let cases = cal::matrix(scale, &parsed, &seed_list, only)?;
        if list {
            print_lines(cases.iter().map(|c| format!("{:<60} {}", c.case.id, c.reading)))?;
            return Ok(ExitCode::SUCCESS);
        }
        let todo: Vec<String> = cases.iter().map(|c| c.case.id.clone()).collect();
        let _lock = claim_for(out, Writer::Calibrate, false, &[])?;
        // Readings added to an earlier study of OUT join it (the table holds them all).
        let m = cal::CalManifest {
            version: cal::CALIBRATION_VERSION,
            scale,
            readings: ids,
            seeds: seed_list,
            cases,
        }
        .merged_with(out)?;
        let jobs = if jobs == 0 {
            std::thread::available_parallelism().map_or(1, |n| n.get())
        } else {
            jobs.min(256)
        };
        let log = |l: &str| hydem::note!("hydem calibrate: {l}");
        let outcomes = cal::run(&m, &todo, out, jobs, &log)?;
        let failed = outcomes
            .iter()
            .filter(|o| matches!(o, paper::Outcome::Failed(_)))
            .count();
        if failed > 0 {
            hydem::note!("hydem calibrate: {failed} runs failed (named above); the table shows the others");
        }
    }
    let table = cal::table(out)?;
    let files = cal::write(&table, out)?;
    let best = cal::ranked(&table);
    if let Some(b) = best.first() {
        say!(
            "{} readings x {} variants; best by the criterion: {} ({}{}), {} of {} numbers within tolerance, rms {:.2}; {:.0} s; table in {}",
            table.rows.len() / cal::VARIANTS.len(),
            cal::VARIANTS.len(),
            b.reading,
            b.variant,
            if b.complete() { "" } else { "; incomplete: no reading has all its runs finished" },
            b.within,
            table.numbers.len(),
            b.rms.unwrap_or(f64::NAN),
            t0.elapsed().as_secs_f64(),
            files[0].display()
        );
    }
    Ok(ExitCode::SUCCESS)
}
