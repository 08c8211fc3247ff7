//! Stage 1: the radius expansion (or the prepared specimen as read) and the set-up of the
//! consolidation.

use super::*;

/// Stage 1 (or the prepared specimen as read), `prepared.csv` / `prepared.json`, and
/// the set-up of the consolidation. `Some` when only the preparation was asked for.
pub(super) fn prepare_stage(
    ctx: &mut Ctx,
    loaded: &LoadedScene,
    opts: &RunOptions,
    t: &crate::compile::scene::TriaxialCfg,
    full: &[f64],
    from_file: Option<&[crate::compile::packing::PackingRow]>,
    prepare_only: bool,
) -> Result<Option<Prepared>, RunError> {
    let scene = &loaded.scene;
    let max_steps = (scene.simulation.duration / ctx.e.world().dt).ceil() as u64;
    if from_file.is_none() {
        ctx.prog.growth_held = prepare(ctx, full, t, max_steps)?;
        if let Some(target) = t.porosity {
            ctx.e.compute_forces();
            let n = pr::state(ctx.e.as_ref(), &ctx.prog.reference).map_or(f64::NAN, |s| s.porosity);
            if (n - target).abs() > 0.01 {
                super::super::warn(
                    &mut ctx.prog.warnings,
                    format!(
                        "the prepared specimen reached porosity {n:.4}, not the target triaxial.porosity = {target} \
                         (the grains jammed: a narrow cylinder's wall layers, or growth friction)"
                    ),
                );
            }
        }
    }
    ctx.prog.stage_wall_s[0] = ctx.wall_now();
    let e = ctx.e.as_mut();
    e.world_mut().walls[pr::TOP].velocity = V3::zeros();
    e.world_mut().walls[pr::CYLINDER].radial_velocity = 0.0;
    ctx.prog.stage_steps[0] = e.world().step;
    e.compute_forces();
    ctx.prog.porosity_prepared = pr::state(e, &ctx.prog.reference)
        .map(|s| s.porosity)
        .unwrap_or(f64::NAN);
    e.advance();
    // The prepared specimen, for this run's record and for the other codes' decks.
    let prepared = opts.out_dir.join("prepared.csv");
    // A run from a prepared specimen passes it on as read (the other codes then start
    // from the very same positions, not from those one step later).
    let rows = match from_file {
        Some(rows) => rows.to_vec(),
        None => crate::compile::packing::rows_of(&e.world().particles),
    };
    crate::compile::packing::write(&prepared, &rows).map_err(io_err(&prepared))?;
    let (prepared_height, prepared_radius, _, _) = pr::wall_stresses(e.world());
    ctx.prog.prepared_walls = [prepared_height, prepared_radius];
    let prepared_info = Prepared {
        scene: scene.name.clone().unwrap_or_default(),
        scene_hash: scene_hash(loaded),
        count: e.world().particles.len(),
        height: prepared_height,
        radius: prepared_radius,
        dt: e.world().dt,
        porosity: ctx.prog.porosity_prepared,
        growth_held_steps: ctx.prog.growth_held,
    };
    let info_path = opts.out_dir.join("prepared.json");
    let json = serde_json::to_string_pretty(&prepared_info).expect("plain data serialises");
    crate::atomic::write(&info_path, json + "\n").map_err(io_err(&info_path))?;
    if prepare_only {
        return Ok(Some(prepared_info));
    }
    ctx.progress.stage_done();
    // 2. Isotropic consolidation (with the consolidation friction, if given).
    let friction = scene.material(&t.material).map_or(0.0, |m| m.friction);
    pr::set_friction(
        ctx.e.as_mut(),
        &t.material,
        t.consolidation_friction.unwrap_or(friction),
    );
    ctx.prog.consolidation_limit = ctx.e.world().step + max_steps;
    // Servo updates count from here, as in the decks of the other codes.
    ctx.prog.servo.origin = ctx.e.world().step;
    ctx.prog.phase = Phase::Consolidate;
    ctx.checkpoint_at_stage_start()?;
    Ok(None)
}

/// Stage 1 of the protocol: radius expansion to the full radii `full` with the growth
/// friction, then relaxation with the walls fixed; rows go to the series. Returns the
/// steps the growth paused.
pub(super) fn prepare(
    ctx: &mut Ctx,
    full: &[f64],
    t: &crate::compile::scene::TriaxialCfg,
    max_steps: u64,
) -> Result<u64, RunError> {
    let Ctx {
        e,
        series,
        series_path,
        progress,
        guards,
        prog,
        ..
    } = ctx;
    let servo = prog.servo;
    let reference = prog.reference;
    let max_overlap = &mut prog.max_overlap;
    pr::set_friction(e.as_mut(), &t.material, t.growth_friction);
    let every = (t.growth_steps / 20).max(1);
    let cap = t.growth_stress;
    let mut control = |w: &mut crate::solver::engine::World| pr::growth_control(w, &servo, cap);
    let growth_steps = t.growth_steps;
    let mut row_error = None;
    // Growth pauses while a wall stress is above half the cap, so the stresses of
    // growth relax instead of pushing the walls out.
    let hold = |w: &crate::solver::engine::World| {
        let (_, _, sa, sr) = pr::wall_stresses(w);
        sa.max(sr) > 0.5 * cap
    };
    let growth_held = pr::grow(e.as_mut(), full, t.growth_steps, &mut control, hold, |e, k| {
        if k % 500 == 0 || k == growth_steps {
            progress.update("prepare", k as f64 / growth_steps as f64, "radius expansion");
        }
        if k % every == 0 && row_error.is_none() {
            e.compute_forces();
            row_error = guarded_row(series, series_path, guards, Stage::Prepare, e, &reference, max_overlap).err();
            e.advance();
        }
    });
    if let Some(err) = row_error {
        return Err(err);
    }
    // Relax with the walls fixed (below the cap) until the unbalanced force ratio is
    // below the threshold, or the specimen is stress-free (both wall stresses under 1%
    // of sigma'o: grains not yet at rest but nothing left to relax; the consolidation
    // servo settles them), or the step limit.
    let relax_limit = e.world().step + max_steps / 10;
    for block in 0u64.. {
        e.compute_forces();
        let (_, _, sa, sr) = pr::wall_stresses(e.world());
        let stress_free = sa.max(sr) < 0.01 * t.confining;
        let done = e.unbalanced_force_ratio() < t.unbalanced || stress_free || e.world().step >= relax_limit;
        if done || block % 25 == 0 {
            guarded_row(
                series,
                series_path,
                guards,
                Stage::Prepare,
                e.as_ref(),
                &reference,
                max_overlap,
            )?;
        }
        e.advance();
        if done {
            break;
        }
        for _ in 0..199 {
            e.step_with(&mut control);
        }
    }
    Ok(growth_held)
}
