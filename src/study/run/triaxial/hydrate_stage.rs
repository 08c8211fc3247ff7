//! Stage 2b: the hydrate grown in the consolidated specimen, and its warnings.

use super::*;

/// Stage 2b: the hydrate of `h` in the consolidated specimen.
pub(super) fn hydrate(
    ctx: &mut Ctx,
    scene: &crate::compile::scene::Scene,
    t: &crate::compile::scene::TriaxialCfg,
    h: &crate::compile::scene::HydrateCfg,
) -> Result<(), RunError> {
    use crate::compile::scene::Habit;
    ctx.progress.update("hydrate", 0.0, "placing");
    let [prepared_height, prepared_radius] = ctx.prog.prepared_walls;
    let initial_pore =
        ctx.prog.porosity_prepared * std::f64::consts::PI * prepared_radius * prepared_radius * prepared_height;
    let target = t.confining;
    let mut clusters = Vec::new();
    // The consolidated specimen, from the forces its last step computed.
    let grains = ctx.e.world().particles.len();
    let before = pr::formation::snapshot(ctx.e.world(), &ctx.e.contacts(), grains);
    let mut summary = match h.habit {
        Habit::Distributed => {
            let Ctx {
                e,
                series,
                series_path,
                guards,
                prog,
                progress,
                ..
            } = &mut *ctx;
            let mut row_error = None;
            let reference = prog.reference;
            let max_overlap = &mut prog.max_overlap;
            let s = pr::hydrate::place_distributed(
                e.as_mut(),
                scene,
                t,
                h,
                &prog.servo,
                target,
                initial_pore,
                |e| {
                    e.compute_forces();
                    if row_error.is_none() {
                        row_error =
                            guarded_row(series, series_path, guards, Stage::Hydrate, e, &reference, max_overlap).err();
                    }
                    e.advance();
                },
                &mut |f, detail| progress.update("hydrate", f, detail),
            )?;
            if let Some(err) = row_error {
                return Err(err);
            }
            s
        }
        Habit::Patchy => {
            let (s, members) = pr::hydrate::place_patchy(ctx.e.as_mut(), h)?;
            clusters = members;
            let path = ctx.saver.dir.join("clusters.csv");
            let mut text = String::from("cluster,id\n");
            for (c, ids) in clusters.iter().enumerate() {
                for id in ids {
                    text += &format!("{c},{id}\n");
                }
            }
            crate::atomic::write(&path, text).map_err(io_err(&path))?;
            s
        }
    };
    // The specimen the shear starts from (forces of the stage's last step).
    let after = pr::formation::snapshot(ctx.e.world(), &ctx.e.contacts(), grains);
    let mut record = summary
        .formation
        .take()
        .unwrap_or_else(|| crate::record::summary::FormationRecord {
            formation: "in_place".into(),
            saturation_asked: h.saturation,
            saturation_placement: summary.cluster_fraction,
            saturation_initial: summary.cluster_fraction,
            fits: true,
            settled: true,
            ..Default::default()
        });
    record.axial_strain = 1.0 - after.height / before.height;
    record.volumetric_strain =
        1.0 - after.height * after.radius * after.radius / (before.height * before.radius * before.radius);
    record.q0_over_confining = (after.sigma_a - after.sigma_r) / target;
    record.before = before;
    record.after = after;
    summary.formation = Some(record);
    if ctx.stop_after_hydrate {
        // The start point: bonds just made (unloaded), before any step with them.
        let w = ctx.e.world();
        let (height, radius, _, _) = pr::wall_stresses(w);
        let bottom = match &w.walls[pr::BOTTOM].shape {
            crate::solver::world::WallShape::Plane { point, .. } => point.z,
            crate::solver::world::WallShape::Cylinder { .. } => 0.0,
        };
        let start = crate::record::hydrated::HydratedStart::capture(
            w,
            &scene.name.clone().unwrap_or_default(),
            &ctx.saver.scene_hash,
            crate::record::hydrated::StartWalls {
                bottom,
                top: bottom + height,
                radius,
            },
            ctx.prog.servo.sums,
            &clusters,
            summary.clone(),
        );
        start.write(&ctx.saver.dir).map_err(io_err(&ctx.saver.dir))?;
    }
    ctx.e.compute_forces();
    ctx.row(Stage::Hydrate)?;
    // The shear's strains count from the specimen with its hydrate.
    if let Ok(s) = pr::state(ctx.e.as_ref(), &ctx.prog.reference) {
        ctx.prog.reference = Reference::at(&s);
    }
    ctx.e.advance();
    ctx.progress.update("hydrate", 1.0, "done");
    ctx.progress.stage_done();
    hydrate_warnings(&mut ctx.prog.warnings, h, &summary, target);
    ctx.prog.hydrate = Some(summary);
    Ok(())
}

/// Mean of `y` over the samples with `x >= from` (NaN when none, or any is NaN).
pub(super) fn mean_from(x: &[f64], y: &[f64], from: f64) -> f64 {
    let v: Vec<f64> = x.iter().zip(y).filter(|(a, _)| **a >= from).map(|(_, b)| *b).collect();
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// Loud warnings when the hydrate placed is far from the hydrate asked for.
pub(super) fn hydrate_warnings(
    list: &mut Vec<String>,
    h: &crate::compile::scene::HydrateCfg,
    s: &crate::study::protocol::hydrate::HydrateSummary,
    target: f64,
) {
    use crate::compile::scene::Habit;
    let asked = h.saturation;
    match h.habit {
        Habit::Patchy => {
            let got = s.cluster_fraction;
            if (got - asked).abs() > 0.1 * asked + 0.02 {
                super::super::warn(
                    list,
                    format!(
                        "patchy hydrate: {:.3} of the grains are in clusters, hydrate.saturation = {asked} was asked \
                         ({} clusters of sizes {:?}): the clusters could not grow to their size",
                        got,
                        s.cluster_sizes.len(),
                        s.cluster_sizes
                    ),
                );
            }
        }
        Habit::Distributed => {
            if let Some(f) = s.formation.as_ref() {
                if !f.fits {
                    super::super::warn(
                        list,
                        format!(
                            "distributed hydrate: Sh = {asked} ({}) did not fit: {} hydrate particles of d = {} m \
                             found room in the skeleton left as it was, Sh reached {:.3} of the pore volume at \
                             placement and {:.3} of the initial one",
                            s.pore_volume_reading,
                            s.particles,
                            h.diameter,
                            f.saturation_placement,
                            f.saturation_initial
                        ),
                    );
                }
                if !f.settled {
                    super::super::warn(
                        list,
                        format!(
                            "distributed hydrate ({}): the wall stresses were not within {}% of sigma'o with the \
                             specimen at rest after hydrate.relax_steps = {}; a larger hydrate.relax_steps settles \
                             it longer",
                            f.formation,
                            100.0 * pr::hydrate::WALLS_WITHIN,
                            h.relax_steps
                        ),
                    );
                }
            }
            let limit = if s.growth_steps > 0 {
                s.growth_steps
            } else {
                h.growth_steps
            };
            if s.particles > 0 && s.growth_held >= limit {
                super::super::warn(
                    list,
                    format!(
                        "distributed hydrate: the growth held for {} steps (its limit, hydrate.growth_steps) while the \
                         walls made room at sigma'o, then went on regardless, and a wall stress reached {:.3} MPa \
                         (sigma'o {:.3} MPa): the specimen was grown jammed; a larger hydrate.growth_steps grows the \
                         hydrate more slowly",
                        s.growth_held,
                        s.growth_peak_stress / 1e6,
                        target / 1e6
                    ),
                );
            }
            if s.particles > 0 && s.free as f64 > 0.05 * s.particles as f64 {
                super::super::warn(
                    list,
                    format!(
                        "distributed hydrate: {} of the {} hydrate particles touch nothing after the growth and the \
                         move to contact, so they carry no bond (saturation {:.3} of the pore volume at placement)",
                        s.free, s.particles, s.saturation_reached
                    ),
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A growth that used up its holding is reported with the wall stress it reached;
    /// one that held less is not.
    #[test]
    fn a_growth_that_ran_out_of_holding_is_a_warning_with_its_peak_stress() {
        let p = crate::compile::scene::presets::find("hydrate-dist-sh50-small").expect("preset");
        let scene = crate::compile::scene::parse(p.toml, p.name).expect("parses");
        let h = scene.hydrate.clone().expect("a hydrate scene");
        let mut s = crate::study::protocol::hydrate::HydrateSummary {
            habit: "distributed".into(),
            particles: 4000,
            growth_held: h.growth_steps - 1,
            growth_peak_stress: 1.1e6,
            ..Default::default()
        };
        let mut list = Vec::new();
        hydrate_warnings(&mut list, &h, &s, 1e6);
        assert!(list.is_empty(), "{list:?}");
        s.growth_held = h.growth_steps;
        s.growth_peak_stress = 38.4e6;
        hydrate_warnings(&mut list, &h, &s, 1e6);
        assert_eq!(list.len(), 1, "{list:?}");
        assert!(
            list[0].contains("hydrate.growth_steps") && list[0].contains("38.400 MPa"),
            "{}",
            list[0]
        );
    }
}
