//! Stage 3: the strain-controlled shear with the cylinder held at the confining stress.

use super::*;

/// The shear's rate and counters, from the specimen as consolidated (and hydrated).
pub(super) fn start_shear(ctx: &mut Ctx, scene: &crate::compile::scene::Scene, t: &crate::compile::scene::TriaxialCfg) {
    let e = ctx.e.as_ref();
    let grain_radii: Vec<f64> = {
        let p = &e.world().particles;
        let hm = e.world().hydrate_material;
        (0..p.len())
            .filter(|&i| Some(p.material[i]) != hm)
            .map(|i| p.radius[i])
            .collect()
    };
    let (rate, inertial_number) = pr::shear_rate(scene, t, &grain_radii);
    let dt = e.world().dt;
    let wall_start = ctx.wall_now();
    ctx.prog.shear = Some(ShearLoop {
        rate,
        inertial_number,
        v_platen: rate * ctx.prog.reference.height0,
        steps_per_output: ((t.output_strain / rate) / dt).round().max(1.0) as u64,
        broken_seen: e.world().bonds.breaks.len(),
        shear_start: e.world().step,
        wall_start,
        curve: Default::default(),
        e_interior: Vec::new(),
    });
}

/// The step limit of the shear from the time step as it starts (or resumes).
pub(super) fn shear_step_limit(ctx: &Ctx, scene: &crate::compile::scene::Scene) -> u64 {
    (scene.simulation.duration / ctx.e.world().dt).ceil() as u64
}

/// One cycle of stage 3 (a row and the steps to the next): shear at constant axial
/// strain rate to `axial_strain` (or to the dissociation's deviatoric stress), the
/// cylinder held at `target`; done at the end strain, the step limit `max_steps` or
/// the dissociation's q.
pub(super) fn shear_cycle(
    ctx: &mut Ctx,
    scene: &crate::compile::scene::Scene,
    t: &crate::compile::scene::TriaxialCfg,
    target: f64,
    max_steps: u64,
) -> Result<Flow, RunError> {
    let stop_at_q = scene.dissociation.as_ref().map(|d| d.deviatoric);
    {
        let mut sh = ctx.prog.shear.take().expect("shear started");
        ctx.e.compute_forces();
        ctx.e.world_mut().walls[pr::TOP].velocity = V3::new(0.0, 0.0, -sh.v_platen);
        let row = match ctx.row(Stage::Shear) {
            Ok(row) => row,
            Err(err) => {
                ctx.prog.shear = Some(sh);
                return Err(err);
            }
        };
        if let Some(w) = ctx.vtk.as_mut() {
            // Snapshots at series rows (after the guards): every `vtk_every` shear rows,
            // counted (the steps between rows change when broken bonds lengthen the step).
            if (sh.curve.eps_a.len() as u64).is_multiple_of(ctx.vtk_every) {
                w.snapshot(ctx.e.as_ref()).map_err(io_err(&ctx.saver.dir))?;
            }
        }
        ctx.breaks.flush(&ctx.e.world().bonds)?;
        if ctx.e.world().bonds.breaks.len() != sh.broken_seen {
            // Broken bonds no longer stiffen their particles: a longer step may do.
            sh.broken_seen = ctx.e.world().bonds.breaks.len();
            let dt = ctx.e.retime()?;
            sh.steps_per_output = ((t.output_strain / sh.rate) / dt).round().max(1.0) as u64;
        }
        sh.curve.eps_a.push(row[3]);
        sh.curve.eps_v.push(row[4]);
        sh.curve.p.push(row[7]);
        sh.curve.q.push(row[8]);
        sh.curve.e.push(row[10]);
        sh.curve.bonds.push(row[20]);
        sh.e_interior.push(row[TRIAXIAL_COLUMNS.len() - 1]);
        let servo = &mut ctx.prog.servo;
        let e = ctx.e.as_mut();
        pr::shear_control(e.world_mut(), servo, target, sh.v_platen);
        e.advance();
        ctx.progress.update(
            "shear",
            row[3] / t.axial_strain,
            &format!(
                "eps_a {:.1}%, q {:.3} MPa, I {:.1e}",
                100.0 * row[3],
                row[8] / 1e6,
                sh.inertial_number
            ),
        );
        let done = row[3] >= t.axial_strain
            || e.world().step - sh.shear_start >= max_steps
            || stop_at_q.is_some_and(|q| row[8] >= q);
        if done {
            ctx.prog.stage_steps[2] = e.world().step - sh.shear_start;
            ctx.prog.stage_wall_s[2] = ctx.wall_now() - sh.wall_start;
            if stop_at_q.is_none() && row[3] < t.axial_strain {
                super::super::warn(
                    &mut ctx.prog.warnings,
                    format!(
                        "the shear stopped at its step limit (simulation.duration) at eps_a {:.4}, short of \
                         triaxial.axial_strain = {}",
                        row[3], t.axial_strain
                    ),
                );
            } else if stop_at_q.is_some_and(|q| row[8] < q) {
                super::super::warn(
                    &mut ctx.prog.warnings,
                    format!(
                        "the shear reached eps_a {:.4} at q = {:.4} MPa, below dissociation.deviatoric = {:.4} MPa: \
                         the dissociation starts from there",
                        row[3],
                        row[8] / 1e6,
                        stop_at_q.unwrap_or(0.0) / 1e6
                    ),
                );
            }
            ctx.prog.shear = Some(sh);
            return Ok(Flow::Done);
        }
        // Ten times finer rows over the first 1% of strain, where E50 is read: the
        // secant at q_max/2 would otherwise be set by the spacing of the rows.
        let steps = if row[3] < 0.01 {
            (sh.steps_per_output / 10).max(1)
        } else {
            sh.steps_per_output
        };
        for _ in 1..steps {
            e.step_with(&mut |w| pr::shear_control(w, servo, target, sh.v_platen));
        }
        ctx.prog.shear = Some(sh);
    }
    Ok(Flow::Continue)
}
