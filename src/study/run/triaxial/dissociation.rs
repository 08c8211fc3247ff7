//! Bond breaks logged as they come, and the dissociation stage.

use super::*;

/// `breaks.csv`: one row per bond break, appended as the run goes.
pub(super) struct BreakLog {
    pub(super) path: PathBuf,
    pub(super) file: Option<std::io::BufWriter<std::fs::File>>,
    pub(super) written: usize,
    pub(super) bytes: u64,
}

impl BreakLog {
    pub(super) fn create(dir: &Path) -> BreakLog {
        BreakLog {
            path: dir.join("breaks.csv"),
            file: None,
            written: 0,
            bytes: 0,
        }
    }

    /// The log of a resumed run: `written` breaks in `bytes` bytes at the checkpoint.
    pub(super) fn resume(dir: &Path, written: usize, bytes: u64) -> Result<BreakLog, RunError> {
        let mut log = BreakLog::create(dir);
        if bytes > 0 {
            let f = crate::record::series::truncate_to(&log.path, bytes).map_err(io_err(&log.path))?;
            log.file = Some(std::io::BufWriter::new(f));
        }
        log.written = written;
        log.bytes = bytes;
        Ok(log)
    }

    /// Append the breaks not yet written (the file appears with the first break).
    pub(super) fn flush(&mut self, bonds: &crate::solver::bond::Bonds) -> Result<(), RunError> {
        use std::io::Write;
        if bonds.breaks.len() == self.written {
            return Ok(());
        }
        let path = self.path.clone();
        let mut text = String::new();
        if self.file.is_none() {
            let f = std::fs::File::create(&path).map_err(io_err(&path))?;
            self.file = Some(std::io::BufWriter::new(f));
            text += "step,time,x,y,z,id_a,id_b,mode,sigma,tau\n";
        }
        for b in &bonds.breaks[self.written..] {
            text += &format!(
                "{},{:e},{:e},{:e},{:e},{},{},{},{:e},{:e}\n",
                b.step,
                b.time,
                b.position[0],
                b.position[1],
                b.position[2],
                b.ids[0],
                b.ids[1],
                match b.mode {
                    crate::solver::bond::BreakMode::Tension => "tension",
                    crate::solver::bond::BreakMode::Shear => "shear",
                },
                b.stresses[0],
                b.stresses[1]
            );
        }
        let Some(w) = self.file.as_mut() else {
            return Ok(());
        };
        w.write_all(text.as_bytes()).map_err(io_err(&path))?;
        w.flush().map_err(io_err(&path))?;
        self.bytes += text.len() as u64;
        self.written = bonds.breaks.len();
        Ok(())
    }
}

/// The start of stage 4: the stresses the walls then hold, the hydrate's full radii.
pub(super) fn start_dissociation(ctx: &mut Ctx) -> Result<(), RunError> {
    let e = ctx.e.as_mut();
    e.compute_forces();
    let start = pr::state(e, &ctx.prog.reference).map_err(|err| RunError::Prepared {
        dir: ctx.saver.dir.display().to_string(),
        msg: format!("dissociation: {err}"),
    })?;
    // The walls stop: from here the boundary's control moves them (the decks do the same).
    e.world_mut().walls[pr::TOP].velocity = V3::zeros();
    e.world_mut().walls[pr::CYLINDER].radial_velocity = 0.0;
    e.advance();
    ctx.prog.servo.sums[0] = 0.0;
    let hm = e.world().hydrate_material;
    let full: Vec<(usize, f64)> = {
        let p = &e.world().particles;
        (0..p.len())
            .filter(|&i| hm.is_some() && Some(p.material[i]) == hm)
            .map(|i| (i, p.radius[i]))
            .collect()
    };
    e.retime()?;
    ctx.prog.dissociation = Some(DissociationLoop {
        start,
        targets: [start.sigma_a, start.sigma_r],
        removed: full.is_empty(),
        full,
        t0: e.world().time,
        step0: e.world().step,
        last: start,
        broken_seen: e.world().bonds.breaks.len(),
    });
    Ok(())
}

/// One cycle of stage 4 (a block of steps and a row): shrink the hydrate particles to
/// nothing under the boundary of `d`, from the stresses reached by the shear; done
/// after the stage's duration and settling, failed when the deviatoric strain runs
/// away.
pub(super) fn dissociate_cycle(ctx: &mut Ctx, d: &crate::compile::scene::DissociationCfg) -> Result<Flow, RunError> {
    let total = d.duration + d.settle;
    {
        let mut s = ctx.prog.dissociation.take().expect("dissociation started");
        let e = ctx.e.as_mut();
        let elapsed = e.world().time - s.t0;
        if elapsed >= total {
            ctx.prog.dissociation = Some(s);
            return Ok(Flow::Done);
        }
        if !s.removed {
            if elapsed >= d.duration {
                let hm = e.world().hydrate_material;
                let keep: Vec<bool> = e.world().particles.material.iter().map(|&m| Some(m) != hm).collect();
                e.remove_particles(&keep);
                s.removed = true;
                e.retime()?;
            } else {
                let p = &mut e.world_mut().particles;
                for &(i, r) in &s.full {
                    p.radius[i] = pr::hydrate::shrunk_radius(r, elapsed, d);
                }
            }
        }
        // A row every 1/200 of the stage (and the radii updated as often).
        let block = pr::hydrate::dissociation_block(d, e.world().dt);
        let servo = &mut ctx.prog.servo;
        for _ in 0..block {
            e.step_with(&mut |w| pr::hydrate::dissociation_control(w, servo, d.boundary, s.targets));
        }
        e.compute_forces();
        let row = ctx.row(Stage::Dissociate);
        let e = ctx.e.as_mut();
        if let Err(err) = row {
            ctx.prog.dissociation = Some(s);
            return Err(err);
        }
        ctx.breaks.flush(&e.world().bonds)?;
        if let Ok(st) = pr::state(e, &ctx.prog.reference) {
            s.last = st;
        }
        e.advance();
        if e.world().bonds.breaks.len() != s.broken_seen {
            s.broken_seen = e.world().bonds.breaks.len();
            e.retime()?;
        }
        ctx.progress.update(
            "dissociate",
            (e.world().time - s.t0) / total,
            &format!(
                "sigma_a {:.3} MPa, sigma_r {:.3} MPa, eps_a {:.2}%",
                s.last.sigma_a / 1e6,
                s.last.sigma_r / 1e6,
                100.0 * s.last.eps_a
            ),
        );
        // Deviatoric strain since the start: a runaway is failure.
        let runaway = (s.last.eps_a - s.last.eps_v / 3.0) - (s.start.eps_a - s.start.eps_v / 3.0) > d.failure_strain;
        ctx.prog.dissociation = Some(s);
        if runaway {
            return Ok(Flow::Failed);
        }
    }
    Ok(Flow::Continue)
}

/// The figures of the dissociation stage at its end.
pub(super) fn dissociation_summary(
    ctx: &mut Ctx,
    d: &crate::compile::scene::DissociationCfg,
    failed: bool,
) -> DissociationSummary {
    ctx.progress.stage_done();
    let s = ctx.prog.dissociation.as_ref().expect("dissociation started");
    DissociationSummary {
        boundary: d.boundary,
        deviatoric: [d.deviatoric, s.start.q],
        duration: d.duration,
        stresses: [[s.start.sigma_a, s.start.sigma_r], [s.last.sigma_a, s.last.sigma_r]],
        strains: [[s.start.eps_a, s.start.eps_v], [s.last.eps_a, s.last.eps_v]],
        void_ratio: [s.start.void_ratio, s.last.void_ratio],
        failed,
        steps: ctx.e.world().step - s.step0,
    }
}
