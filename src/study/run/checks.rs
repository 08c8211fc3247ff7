//! What a run would be refused for, found before it starts (`hydem check`), and the
//! scene hash.

use super::*;

/// What `hydem check` finds: the compiled scene's figures, the estimate, and what a
/// run would say about it.
#[derive(Debug)]
pub struct Checked {
    /// Particles and walls of the compiled scene.
    pub particles: usize,
    /// Walls.
    pub walls: usize,
    /// Contact law.
    pub law: &'static str,
    /// Time step and critical step, s.
    pub dt: [f64; 2],
    /// The estimate (with the rate measured here, on `threads` threads).
    pub estimate: estimate::Estimate,
    /// Why a run would be refused without --force, if so.
    pub refusal: Option<String>,
    /// The scene's warnings.
    pub warnings: Vec<String>,
}

/// Everything a run checks before it starts, without running: the scene compiled,
/// the estimate (its rate measured on `threads` threads), the checks that need the
/// particle count and the engine, the warnings.
pub fn check(loaded: &LoadedScene, threads: usize) -> Result<Checked, RunError> {
    let mut est = estimate::particles(loaded);
    count_checks(&loaded.scene, &est)?;
    if let Some(why) = est.refusal() {
        return Ok(Checked {
            particles: est.particles,
            walls: 0,
            law: "",
            dt: [f64::NAN; 2],
            refusal: Some(why),
            estimate: est,
            warnings: crate::compile::scene::lint(&loaded.scene),
        });
    }
    let e = match &loaded.scene.triaxial {
        Some(t) => crate::study::protocol::build(&loaded.scene, t)?.0,
        None => build_engine(&loaded.scene, &loaded.base_dir)?,
    };
    estimate::steps(&mut est, &loaded.scene, e.as_ref());
    estimate::output(&mut est, &loaded.scene, None);
    engine_checks(&loaded.scene, &est)?;
    est.particle_steps_per_s = with_threads(threads, estimate::measure_rate)?;
    Ok(Checked {
        particles: e.world().particles.len(),
        walls: e.world().walls.len(),
        law: e.law_name(),
        dt: [e.world().dt, e.critical_dt()],
        refusal: est.refusal(),
        estimate: est,
        warnings: crate::compile::scene::lint(&loaded.scene),
    })
}

/// Print a warning on stderr and keep it for `summary.json`.
pub(crate) fn warn(list: &mut Vec<String>, msg: String) {
    crate::note!("hydem: warning: {msg}");
    list.push(msg);
}

/// The checks of a scene that need its particle count (phase 1 of the estimate).
pub fn count_checks(scene: &crate::compile::scene::Scene, est: &estimate::Estimate) -> Result<(), EngineError> {
    if let (Some(h), Some(_)) = (&scene.hydrate, &scene.triaxial) {
        if h.habit == crate::compile::scene::Habit::Patchy && h.saturation > 0.0 {
            let n = est.particles;
            let clusters = h.clusters.unwrap_or(1);
            // Clusters of at least two grains (one grain has no bond).
            let most = ((h.saturation * n as f64) / 2.0).floor() as usize;
            if clusters > most {
                return Err(crate::compile::scene::invalid(
                    "hydrate.clusters",
                    clusters,
                    format!(
                        "at most {most} for {n} grains at saturation {}: a cluster holds Sh N / clusters grains, and \
                         needs at least 2 for a bond",
                        h.saturation
                    ),
                )
                .into());
            }
        }
    }
    Ok(())
}

/// The checks of a scene that need its engine: a triaxial shear that its stage time
/// limit (`simulation.duration`) would cut short, and a stage shorter than one step.
pub fn engine_checks(scene: &crate::compile::scene::Scene, est: &estimate::Estimate) -> Result<(), EngineError> {
    let Some(t) = &scene.triaxial else { return Ok(()) };
    let d_mean = 0.5 * (t.diameter_min + t.diameter_max);
    let (rate, _) = crate::study::protocol::shear_rate(scene, t, &[0.5 * d_mean]);
    let needed = t.axial_strain / rate;
    if scene.dissociation.is_none() && needed > scene.simulation.duration {
        return Err(crate::compile::scene::invalid(
            "simulation.duration",
            format!("{} s", scene.simulation.duration),
            format!(
                "at least {needed:.3e} s: the shear to axial_strain {} at {rate:.3e} 1/s takes that long, and each \
                 stage stops at this time limit",
                t.axial_strain
            ),
        )
        .into());
    }
    // A step no longer than the stage it is in: the shear, and the dissociation.
    if let Some(dt) = est.dt_hydrate.or(est.dt) {
        let cause = crate::compile::build::step_cause(scene);
        if dt > needed {
            return Err(crate::compile::scene::invalid(
                "triaxial.axial_strain",
                t.axial_strain,
                format!(
                    "a shear of at least one time step: at {rate:.3e} 1/s it lasts {needed:.3e} s, shorter than the \
                     step {dt:.3e} s (set by {cause}); raise the strain or lower the strain rate"
                ),
            )
            .into());
        }
        if let Some(d) = scene.dissociation.as_ref().filter(|d| d.duration + d.settle < dt) {
            return Err(crate::compile::scene::invalid(
                "dissociation.duration",
                d.duration,
                format!(
                    "with dissociation.settle ({} s), at least one time step: {dt:.3e} s here, set by {cause}",
                    d.settle
                ),
            )
            .into());
        }
    }
    Ok(())
}

/// Hash of a scene: canonical TOML plus the packing file's bytes.
pub fn scene_hash(loaded: &LoadedScene) -> String {
    let mut h = Sha256::new();
    h.update(loaded.scene.to_toml().as_bytes());
    if let Some(p) = &loaded.scene.packing {
        if let Ok(bytes) = std::fs::read(loaded.base_dir.join(&p.file)) {
            h.update(&bytes);
        }
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// The setting of `scene` that likely caused a guard's `trip`, where one stands out:
/// a gravity far beyond the Earth's, a hydrate grown in no step, a target porosity
/// below the densest random packing, a time step beyond the stable range, guards set
/// tighter than their defaults. `None` when nothing stands out (the trip names the
/// particle or wall, and that is all there is to say).
pub fn likely_cause(scene: &crate::compile::scene::Scene, trip: &crate::solver::guard::Trip) -> Option<String> {
    let q = trip.quantity.as_str();
    let motion = q.contains("runaway") || q.contains("outside wall") || q.contains("non-finite");
    let g = crate::V3::from(scene.simulation.gravity).norm();
    if g > 100.0 && motion {
        return Some(format!(
            "simulation.gravity = {:?} ({:.0} times the Earth's, 9.81 m/s^2)",
            scene.simulation.gravity,
            g / 9.81
        ));
    }
    if let Some(h) = &scene.hydrate {
        if h.habit == crate::compile::scene::Habit::Distributed
            && h.formation == crate::compile::scene::Formation::Push
            && h.growth_steps == 0
        {
            return Some(
                "hydrate.growth_steps = 0: the hydrate appears at full size in one step, overlapping the grains".into(),
            );
        }
    }
    if let Some(n) = scene.triaxial.as_ref().and_then(|t| t.porosity) {
        if n < DENSEST_RANDOM_POROSITY && (q.contains("overlap") || motion) {
            return Some(format!(
                "triaxial.porosity = {n} is below the densest random packing of spheres (about \
                 {DENSEST_RANDOM_POROSITY}): the radius expansion presses the grains into each other"
            ));
        }
    }
    if let Some(dt) = scene.simulation.dt {
        if motion || q.contains("overlap") {
            return Some(format!(
                "simulation.dt = {dt:e} s, given instead of the critical-step rule (dt_factor): check it against the \
                 critical step that `hydem check` prints"
            ));
        }
    }
    let estimated = scene.simulation.critical_step == crate::solver::engine::CriticalStep::Estimate;
    if estimated && scene.simulation.dt_factor > 0.5 && (motion || q.contains("overlap")) {
        return Some(format!(
            "simulation.dt_factor = {}: dense packings are stable to about 0.6 of the single-contact step (README, \
             stability suite); the presets take 0.3",
            scene.simulation.dt_factor
        ));
    }
    let d = crate::solver::guard::GuardCfg::default();
    if q.contains("overlap") && scene.guards.overlap < d.overlap {
        return Some(format!(
            "guards.overlap = {} (default {})",
            scene.guards.overlap, d.overlap
        ));
    }
    if q.contains("runaway") && scene.guards.motion < d.motion {
        return Some(format!(
            "guards.motion = {} (default {})",
            scene.guards.motion, d.motion
        ));
    }
    None
}

/// The porosity of the densest random packing of equal spheres (about 0.36).
pub const DENSEST_RANDOM_POROSITY: f64 = 0.36;
