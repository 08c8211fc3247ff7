//! A run from a hydrated start point (`hydrated.json`): the shear only.

use super::*;

/// A run from a hydrated start point: the specimen as the file has it, at rest; the
/// shear (and dissociation) only. The start point is copied into the run directory
/// (the decks of the other codes read it there).
pub(super) fn from_hydrated(
    loaded: &LoadedScene,
    opts: &RunOptions,
    t: &crate::compile::scene::TriaxialCfg,
    mut servo: Servo,
    start: crate::record::hydrated::HydratedStart,
    claim: &mut Claim,
) -> Result<Outcome, RunError> {
    let scene = &loaded.scene;
    let mut est = super::super::first_estimate(loaded, opts)?;
    est.set_particles(start.particles.len());
    let e = pr::build_hydrated(scene, t, &start)?;
    let run_id = claim.start(loaded, opts, est, e.as_ref())?;
    start.write(&opts.out_dir).map_err(io_err(&opts.out_dir))?;
    let series_path = opts.out_dir.join("series.csv");
    let header: Vec<String> = TRIAXIAL_COLUMNS.iter().map(|s| s.to_string()).collect();
    let series = SeriesWriter::create(&series_path, &header).map_err(io_err(&series_path))?;
    let vtk = match opts.vtk_every {
        Some(_) => Some(crate::record::vtk::VtkWriter::new(&opts.out_dir).map_err(io_err(&opts.out_dir))?),
        None => None,
    };
    servo.sums = start.servo_sums;
    let w = start.walls;
    let mut ctx = Ctx {
        e,
        series,
        series_path,
        breaks: BreakLog::create(&opts.out_dir),
        vtk,
        vtk_every: opts.vtk_every.unwrap_or(u64::MAX).max(1),
        saver: Saver::new(loaded, opts, &run_id),
        progress: Progress::new(opts.quiet),
        guards: scene.guards.clone(),
        prog: TriaxialProgress {
            hydrate: Some(start.hydrate.clone()),
            from_hydrated: true,
            ..TriaxialProgress::fresh(
                servo,
                Reference {
                    height0: w.top - w.bottom,
                    radius0: w.radius,
                },
            )
        },
        started: Instant::now(),
        stop_after_hydrate: false,
    };
    for warning in crate::compile::scene::lint(scene) {
        super::super::warn(&mut ctx.prog.warnings, warning);
    }
    if !start.bonds.is_empty() && !pr::hydrate::has_hydrate(scene) {
        super::super::warn(
            &mut ctx.prog.warnings,
            "the hydrated start point has bonds but the scene no hydrate: they are made with its [hydrate.bond]"
                .to_string(),
        );
    }
    // Servo updates count from the start, as in the decks (the shear's first row is
    // the start point itself).
    ctx.prog.servo.origin = ctx.e.world().step;
    finish(ctx, loaded, t, opts, None)
}
