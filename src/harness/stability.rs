//! `hydem stability`: the largest stable time step on stiff and extreme cases.
//!
//! Each case is a small cubic box of grains (six rigid walls) grown by radius
//! expansion (masses of the generated size, as in the triaxial preparation) until the
//! mean wall stress reaches the case's confinement, then relaxed. From that one state,
//! trials over [`TRIAL_TIME`] critical steps of simulated time run at `dt = f dt_crit`, where `dt_crit` is the
//! engine's analytical estimate (the smallest `sqrt(m / k)` and `sqrt(I / (ks r^2))` over
//! particles for the stiffest single contact; [`crate::solver::engine::Engine::critical_dt`]).
//! A trial is **stable** when, checked every [`CHECK_EVERY`] steps,
//! - no run guard fires ([`crate::solver::guard`]: nothing non-finite, no particle moving more
//!   than 0.1 r in a step, no overlap beyond 0.25 of the smaller radius, nobody
//!   outside the walls), and
//! - the energy balance `kinetic + elastic + dissipated - external work` stays within
//!   [`ENERGY_BOUND`] of the mechanical energy scale `kinetic0 + elastic0 + |external
//!   work|` (an unstable integration creates energy; a stable one only moves it
//!   between the terms).
//!
//! The largest stable factor `f*` is found by bisection in [`F_LO`, `F_HI`] (seven
//! halvings: resolution 0.02), and the trials at `0.5 f*` and `0.9 f*` are reported.
//! The leapfrog's own bound for one spring is `f = 2`; more contacts per particle
//! lower it, which is why the scenes use `dt_factor` 0.3 to 0.5.
//!
//! Each row also gives the measured critical step of the prepared state
//! ([`crate::solver::engine::Engine::measured_critical_dt`]: `1 / omega_max` of its
//! contacts and bonds) and `f*` in units of it. For the linearised, undamped system
//! the leapfrog's bound in those units is exactly 2, whatever the network; how close
//! each case comes to it says how well the measured step predicts stability, and how
//! far the analytical estimate's `f*` strays says how much it misjudges.

use crate::solver::engine::Engine;
use serde::Serialize;

/// Simulated time of a trial, in critical steps: 3000 steps at the presets' factor
/// 0.3 (every trial of a case covers the same time, so a shear the same strain).
pub const TRIAL_TIME: f64 = 900.0;
/// Steps between two checks within a trial.
pub const CHECK_EVERY: u64 = 50;
/// Largest energy-balance error over the energy scale for a stable trial.
pub const ENERGY_BOUND: f64 = 0.05;
/// Bisection interval of the time-step factor.
pub const F_LO: f64 = 0.05;
/// Upper end: above the leapfrog bound of one spring (2).
pub const F_HI: f64 = 3.0;
/// Bisection halvings.
pub const HALVINGS: usize = 7;
/// The default `dt_factor` of the triaxial presets, for the margin column.
pub const PRESET_FACTOR: f64 = 0.3;

/// One case of the suite.
#[derive(Clone, Debug, Serialize)]
pub struct Case {
    /// Short name.
    pub name: &'static str,
    /// What it stresses.
    pub what: &'static str,
    /// Confinement, Pa.
    pub stress: f64,
    /// Grain normal and shear stiffness, N/m (ball values, series rule).
    pub kn: f64,
    /// Shear stiffness, N/m.
    pub ks: f64,
    /// Friction coefficient.
    pub friction: f64,
    /// Local damping coefficient.
    pub local_damping: f64,
    /// Wall stiffness (kn = ks), N/m.
    pub wall_k: f64,
    /// Grain diameters, m (uniform in [min, max]).
    pub diameters: [f64; 2],
    /// Grains.
    pub grains: usize,
    /// Hydrate-size particles (diameter 0.22 mm, kn = ks = 1.54e8 N/m, 920 kg/m^3).
    pub hydrate: usize,
    /// Inertial number of a shear by the top wall during the trials (0: none).
    pub shear_inertial_number: f64,
    /// Bond every near pair with a hydrate particle in it once prepared (PFC
    /// parallel bonds, `kn A = ks A = 1.54e8 N/m`, `lambda = 1`, as the paper presets;
    /// strengths out of reach: the trials judge the integration, not breakage).
    pub bonded: bool,
}

impl Case {
    fn base(name: &'static str, what: &'static str) -> Case {
        Case {
            name,
            what,
            stress: 1e6,
            kn: 1e7,
            ks: 1e7,
            friction: 0.5,
            local_damping: 0.7,
            wall_k: 1e7,
            diameters: [0.62e-3, 0.82e-3],
            grains: 300,
            hydrate: 0,
            shear_inertial_number: 0.0,
            bonded: false,
        }
    }
}

/// The suite: a baseline (the triaxial presets' grains at 1 MPa) and one change each.
pub fn cases() -> Vec<Case> {
    let b = Case::base;
    vec![
        b("baseline", "presets' grains, 1 MPa, mu 0.5, local damping 0.7"),
        Case {
            grains: HYDRATE_CASE_GRAINS,
            hydrate: 600,
            diameters: [0.82e-3, 0.82e-3],
            ..b("hydrate", "kn 1.54e8 N/m, r 0.11 mm beside 0.41 mm grains")
        },
        bonded_hydrate("bonded Sh 5%", "parallel-bonded hydrate at Sh = 5%", 0.05),
        bonded_hydrate("bonded Sh 20%", "parallel-bonded hydrate at Sh = 20%", 0.20),
        bonded_hydrate("bonded Sh 50%", "parallel-bonded hydrate at Sh = 50%", 0.50),
        Case {
            stress: 1e7,
            ..b("10 MPa", "confinement 10 MPa")
        },
        Case {
            stress: 5e7,
            ..b("50 MPa", "confinement 50 MPa")
        },
        Case {
            stress: 1e3,
            ..b("1 kPa", "confinement 1 kPa")
        },
        Case {
            friction: 0.0,
            ..b("mu 0", "frictionless grains")
        },
        Case {
            friction: 1.0,
            ..b("mu 1", "friction 1")
        },
        Case {
            local_damping: 0.0,
            ..b("no damping", "no local, no viscous damping")
        },
        Case {
            ks: 1e8,
            ..b("kn/ks 0.1", "shear stiffness 10 kn")
        },
        Case {
            ks: 1e6,
            ..b("kn/ks 10", "shear stiffness kn / 10")
        },
        Case {
            wall_k: 1e8,
            ..b("stiff walls", "wall stiffness 10x the grains'")
        },
        Case {
            diameters: [0.3e-3, 1.2e-3],
            grains: 400,
            ..b("4:1 sizes", "diameters 0.3 to 1.2 mm")
        },
        Case {
            shear_inertial_number: 1e-5,
            ..b("slow shear", "top wall at inertial number 1e-5")
        },
        Case {
            shear_inertial_number: 0.02,
            ..b("fast shear", "top wall at inertial number 0.02")
        },
    ]
}

/// Grains of the hydrate cases (diameter 0.82 mm).
const HYDRATE_CASE_GRAINS: usize = 120;

/// A case of 120 grains and the hydrate-size particles of saturation `sh`, bonded.
/// `sh` is the hydrate volume over the pore volume of the grains at a porosity of 0.4
/// (the prepared packings' is close to it); the hydrate is grown with the grains, so
/// it sits in the pores and in the force chains, a denser bond network than the
/// paper's placement in a consolidated specimen (a harder case for the step).
fn bonded_hydrate(name: &'static str, what: &'static str, sh: f64) -> Case {
    let grain_d: f64 = 0.82e-3;
    let pores = HYDRATE_CASE_GRAINS as f64 * grain_d.powi(3) * 0.4 / 0.6;
    Case {
        grains: HYDRATE_CASE_GRAINS,
        hydrate: (sh * pores / 0.22e-3f64.powi(3)).round() as usize,
        diameters: [grain_d, grain_d],
        bonded: true,
        ..Case::base(name, what)
    }
}

/// Largest gap a bond of the hydrate cases spans, over the smaller radius: the
/// prepared packings stop short of their confinement with most hydrate loose in the
/// pores (a few bonds at zero gap), where the paper's placement moves a loose particle
/// onto its neighbour; bonding across small gaps gives a network of comparable density.
const BOND_GAP: f64 = 0.5;

/// Bond every pair within [`BOND_GAP`] with a hydrate particle (material 1) in it (see
/// [`Case::bonded`]); returns the bonds made.
fn bond_hydrate(e: &mut dyn Engine) -> Result<usize, String> {
    let w = e.world_mut();
    let p = &w.particles;
    let mut made = Vec::new();
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            let gap = (p.pos[j] - p.pos[i]).norm() - p.radius[i] - p.radius[j];
            if gap < BOND_GAP * p.radius[i].min(p.radius[j]) && (p.material[i] == 1 || p.material[j] == 1) {
                made.push((i, j));
            }
        }
    }
    for &(i, j) in &made {
        let (ra, rb) = (w.particles.radius[i], w.particles.radius[j]);
        let k = crate::solver::bond::per_area(1.54e8, 1.0, ra, rb);
        let spec = crate::solver::bond::BondSpec {
            law: crate::solver::bond::BondLaw::Parallel,
            kn: k,
            ks: k,
            lambda: 1.0,
            sigma_c: 1e30,
            tau_c: 1e30,
        };
        w.bonds.push(i as u32, j as u32, spec);
    }
    e.invalidate_neighbours();
    e.retime().map_err(|e| e.to_string())?;
    Ok(made.len())
}

/// What one trial did.
#[derive(Clone, Debug, Serialize)]
pub struct Trial {
    /// dt / dt_crit.
    pub factor: f64,
    /// Stable by the criteria of the module.
    pub stable: bool,
    /// Why not, if not.
    pub reason: Option<String>,
    /// Largest |energy-balance error| over the energy scale.
    pub energy_error: f64,
    /// Largest overlap over the smaller radius.
    pub max_overlap: f64,
    /// Steps run (fewer than the trial's when it failed).
    pub steps: u64,
}

/// One row of the table.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    /// The case.
    pub case: Case,
    /// Particles.
    pub particles: usize,
    /// Mean wall stress reached by the preparation, Pa.
    pub stress_reached: f64,
    /// Analytical critical time step, s.
    pub dt_crit: f64,
    /// Measured critical step of the prepared state, s
    /// ([`crate::solver::engine::Engine::measured_critical_dt`]).
    pub dt_measured: f64,
    /// Bonds of the prepared state.
    pub bonds: usize,
    /// Largest stable factor found (`None`: unstable even at `F_LO`).
    pub f_star: Option<f64>,
    /// Whether `F_HI` itself was stable (then `f_star` is a lower bound).
    pub stable_at_hi: bool,
    /// What failed at the smallest unstable factor found.
    pub limit: Option<String>,
    /// Axial strain of the shear over a trial.
    pub trial_strain: f64,
    /// Trials at 0.5 f* and 0.9 f*.
    pub at_half: Option<Trial>,
    /// Trial at 0.9 f*.
    pub at_nine_tenths: Option<Trial>,
    /// Wall time of the case, s.
    pub wall_s: f64,
}

/// The scene of a case (walls of a cube of side `side`, m), with `particles` given as
/// (centre, radius) at full size.
fn scene_text(c: &Case, side: f64, particles: &[(crate::V3, f64, bool)]) -> String {
    let mut s = format!(
        "name = \"stability-{}\"\n[simulation]\nduration = 1.0\ndt_factor = 0.3\noutput_interval = 1000\n\
         [contact]\nlaw = \"linear\"\nstiffness_rule = \"ball\"\n[damping]\nlocal = {}\n\
         [[materials]]\nname = \"sand\"\ndensity = 2650.0\nkn = {:e}\nks = {:e}\nfriction = {}\n\
         [[materials]]\nname = \"hydrate\"\ndensity = 920.0\nkn = 1.54e8\nks = 1.54e8\nfriction = {}\n\
         [[materials]]\nname = \"wall\"\nkn = {:e}\nks = {:e}\nfriction = 0.0\n",
        c.name.replace(' ', "-"),
        c.local_damping,
        c.kn,
        c.ks,
        c.friction,
        c.friction,
        c.wall_k,
        c.wall_k
    );
    let h = 0.5 * side;
    s += &crate::compile::scene::box_walls_toml(-h, h, "wall");
    for (x, r, hydrate) in particles {
        s += &format!(
            "[[particles]]\nposition = [{:e}, {:e}, {:e}]\nradius = {:e}\nmaterial = \"{}\"\n",
            x.x,
            x.y,
            x.z,
            r,
            if *hydrate { "hydrate" } else { "sand" }
        );
    }
    s
}

/// Mean normal stress on the six walls of a cube of side `side`, Pa.
fn wall_stress(e: &dyn Engine, side: f64) -> f64 {
    let w = e.world();
    let mut sum = 0.0;
    for wall in &w.walls {
        if let crate::solver::world::WallShape::Plane { normal, .. } = &wall.shape {
            sum += wall.force.dot(normal).abs();
        }
    }
    sum / (w.walls.len().max(1) as f64 * side * side)
}

/// The packed, relaxed state of a case: (engine, side, stress reached).
fn prepare(c: &Case) -> Result<(Box<dyn Engine>, f64, f64), String> {
    let scale = 0.55;
    let grain_v: f64 = c.grains as f64 * std::f64::consts::PI / 6.0 * {
        let [a, b] = c.diameters;
        (a * a * a + b * b * b) / 2.0
    };
    let hydrate_v = c.hydrate as f64 * std::f64::consts::PI / 6.0 * 0.22e-3f64.powi(3);
    // A box that holds the grains at a solid fraction of about 0.5 at full size.
    let side = ((grain_v + hydrate_v) / 0.5).cbrt();
    let h = 0.5 * side;
    let mut placed: Vec<(crate::V3, f64, bool)> = Vec::new();
    let groups = [
        (c.grains, c.diameters, false, 11u64),
        (c.hydrate, [0.22e-3, 0.22e-3], true, 12),
    ];
    for (count, [dmin, dmax], hydrate, seed) in groups {
        if count == 0 {
            continue;
        }
        let g = crate::compile::scene::GenerateCfg {
            count,
            material: "sand".into(),
            seed,
            diameter_min: dmin * scale,
            diameter_max: dmax * scale,
            distribution: crate::compile::scene::SizeDistribution::Uniform,
            diameter_std: None,
            speed: 0.0,
            max_attempts: 1_000_000,
            region: crate::compile::scene::RegionCfg::Box {
                lo: [-h; 3],
                hi: [h; 3],
            },
        };
        let existing: Vec<(crate::V3, f64)> = placed.iter().map(|p| (p.0, p.1 * scale)).collect();
        let new = crate::compile::generate::place(&g, "stability", &existing).map_err(|e| e.to_string())?;
        placed.extend(new.into_iter().map(|(x, r, _)| (x, r / scale, hydrate)));
    }
    let scene = crate::compile::scene::parse(&scene_text(c, side, &placed), "stability").map_err(|e| e.to_string())?;
    let mut e = crate::compile::build::build_engine(&scene, std::path::Path::new(".")).map_err(|e| e.to_string())?;
    for r in e.world_mut().particles.radius.iter_mut() {
        *r *= scale;
    }
    e.invalidate_neighbours();
    // Prepared with local damping 0.7 whatever the case's (a packing without damping
    // never comes to rest); the trials use the case's.
    e.world_mut().local_damping = 0.7;
    let measure = |e: &mut dyn Engine| {
        e.compute_forces();
        let s = wall_stress(e, side);
        e.advance();
        s
    };
    // Radius control on the stress after each block: fast growth while the grains carry
    // almost nothing (no force network yet), then proportional (a radial strain d
    // changes the stress by about (kn / 2) / d_mean * d), until three blocks in a row
    // are within 3% of the confinement.
    let d_mean = 0.5 * (c.diameters[0] + c.diameters[1]);
    let modulus = 0.5 * c.kn / d_mean;
    let mut s = 0.0;
    let mut settled = 0;
    for _ in 0..3000 {
        for _ in 0..99 {
            e.step();
        }
        s = measure(e.as_mut());
        if (s / c.stress - 1.0).abs() < 0.03 {
            settled += 1;
            if settled == 3 {
                break;
            }
            continue;
        }
        settled = 0;
        let d = if s < 0.02 * c.stress {
            1e-3
        } else {
            (0.3 * (c.stress - s) / modulus).clamp(-2e-4, 2e-4)
        };
        for r in e.world_mut().particles.radius.iter_mut() {
            *r *= 1.0 + d;
        }
    }
    e.world_mut().local_damping = c.local_damping;
    Ok((e, side, s))
}

/// Run one trial at `factor` from `state`.
fn trial(e: &mut dyn Engine, state: &[u8], factor: f64, shear_velocity: f64) -> Result<Trial, String> {
    e.load_state(state)?;
    let dt = factor * e.critical_dt();
    e.world_mut().dt = dt;
    if shear_velocity > 0.0 {
        if let Some(top) = e.world_mut().walls.iter_mut().find(|w| w.name == "zmax") {
            top.velocity = crate::V3::new(0.0, 0.0, -shear_velocity);
        }
    }
    let guards = crate::solver::guard::GuardCfg::default();
    e.compute_forces();
    let en0 = e.energies();
    let b0 = en0.balance();
    e.advance();
    let mut out = Trial {
        factor,
        stable: true,
        reason: None,
        energy_error: 0.0,
        max_overlap: 0.0,
        steps: 0,
    };
    let start = e.world().step;
    let steps = (TRIAL_TIME / factor).ceil() as u64;
    while e.world().step - start < steps {
        for _ in 0..CHECK_EVERY - 1 {
            e.step();
        }
        e.compute_forces();
        out.steps = e.world().step - start;
        let en = e.energies();
        let scale = en0.kinetic + en0.elastic + en.external_work.abs();
        let err = (en.balance() - b0).abs() / scale.max(f64::MIN_POSITIVE);
        out.energy_error = out.energy_error.max(if err.is_finite() { err } else { f64::INFINITY });
        out.max_overlap = out.max_overlap.max(e.worst_overlap().map_or(0.0, |o| o.fraction));
        if let Err(trip) = crate::solver::guard::check(e, &guards) {
            out.stable = false;
            out.reason = Some(trip.quantity);
            break;
        }
        if out.energy_error > ENERGY_BOUND {
            out.stable = false;
            out.reason = Some(format!("energy error {:.2e} > {ENERGY_BOUND}", out.energy_error));
            break;
        }
        e.advance();
    }
    Ok(out)
}

/// Run one case: prepare, bisect, and the trials at 0.5 and 0.9 of f*.
pub fn run_case(c: &Case) -> Result<Row, String> {
    let t0 = std::time::Instant::now();
    let (mut e, side, stress_reached) = prepare(c)?;
    let bonds = if c.bonded { bond_hydrate(e.as_mut())? } else { 0 };
    let dt_measured = e.measured_critical_dt();
    let state = e.save_state();
    let d_mean = 0.5 * (c.diameters[0] + c.diameters[1]);
    let v_shear = if c.shear_inertial_number > 0.0 {
        crate::study::protocol::strain_rate_for_inertial_number(c.shear_inertial_number, d_mean, 2650.0, c.stress)
            * side
    } else {
        0.0
    };
    let mut limit = None;
    let mut stable = |e: &mut dyn Engine, f: f64| {
        trial(e, &state, f, v_shear).map(|t| {
            if !t.stable {
                limit = t.reason;
            }
            t.stable
        })
    };
    let mut row = Row {
        case: c.clone(),
        particles: e.world().particles.len(),
        stress_reached,
        dt_crit: e.critical_dt(),
        dt_measured,
        bonds,
        f_star: None,
        stable_at_hi: false,
        limit: None,
        trial_strain: v_shear * TRIAL_TIME * e.critical_dt() / side,
        at_half: None,
        at_nine_tenths: None,
        wall_s: 0.0,
    };
    if stable(e.as_mut(), F_LO)? {
        let (mut lo, mut hi) = (F_LO, F_HI);
        if stable(e.as_mut(), F_HI)? {
            row.stable_at_hi = true;
            lo = F_HI;
        } else {
            for _ in 0..HALVINGS {
                let mid = 0.5 * (lo + hi);
                if stable(e.as_mut(), mid)? {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
        }
        row.f_star = Some(lo);
        row.limit = limit.take();
        row.at_half = Some(trial(e.as_mut(), &state, 0.5 * lo, v_shear)?);
        row.at_nine_tenths = Some(trial(e.as_mut(), &state, 0.9 * lo, v_shear)?);
    }
    row.wall_s = t0.elapsed().as_secs_f64();
    Ok(row)
}

/// The table, markdown.
pub fn table(rows: &[Row]) -> String {
    let mut s = String::from(
        "| case | what | particles | stress reached (Pa) | dt_crit (s) | f* | f* / 0.3 | dt measured (s) | f* in measured steps | limited by | at 0.5 f*: energy error, max overlap / r | at 0.9 f*: energy error, max overlap / r | wall (s) |\n\
         |---|---|---:|---:|---:|---:|---:|---:|---:|---|---|---|---:|\n",
    );
    let at = |t: &Option<Trial>| match t {
        Some(t) => format!(
            "{}{:.1e}, {:.2e}",
            if t.stable { "" } else { "UNSTABLE " },
            t.energy_error,
            t.max_overlap
        ),
        None => "-".into(),
    };
    for r in rows {
        let f = match (r.f_star, r.stable_at_hi) {
            (Some(f), false) => format!("{f:.2}"),
            (Some(f), true) => format!(">= {f:.2}"),
            (None, _) => format!("< {F_LO}"),
        };
        s += &format!(
            "| {} | {}{}{} | {} | {:.3e} | {:.3e} | {} | {} | {:.3e} | {} | {} | {} | {} | {:.1} |\n",
            r.case.name,
            r.case.what,
            if r.bonds > 0 {
                format!(" ({} bonds)", r.bonds)
            } else {
                String::new()
            },
            if r.trial_strain > 0.0 {
                format!(" ({:.1e} strain per trial)", r.trial_strain)
            } else {
                String::new()
            },
            r.particles,
            r.stress_reached,
            r.dt_crit,
            f,
            r.f_star.map_or("-".into(), |f| format!("{:.1}", f / PRESET_FACTOR)),
            r.dt_measured,
            r.f_star
                .map_or("-".into(), |f| format!("{:.2}", f * r.dt_crit / r.dt_measured)),
            r.limit.as_deref().unwrap_or("-"),
            at(&r.at_half),
            at(&r.at_nine_tenths),
            r.wall_s
        );
    }
    s
}
/// A finished run of the suite.
#[derive(Debug)]
pub struct Suite {
    /// One row per case.
    pub rows: Vec<Row>,
    /// The table of [`table`].
    pub table: String,
    /// Wall time, s.
    pub wall_s: f64,
}

/// Run the cases whose name contains `only` (all without it) on `threads` threads (0:
/// one per core) and write `stability.md` and `stability.json` into `out`.
pub fn run_suite(only: Option<&str>, threads: usize, out: &std::path::Path) -> Result<Suite, String> {
    use rayon::prelude::*;
    let cases: Vec<Case> = cases()
        .into_iter()
        .filter(|c| only.is_none_or(|o| c.name.contains(o)))
        .collect();
    if cases.is_empty() {
        return Err("--only: no case name contains the text given".into());
    }
    let t0 = std::time::Instant::now();
    let rows = crate::study::run::with_threads(threads, || {
        cases.par_iter().map(run_case).collect::<Result<Vec<_>, String>>()
    })
    .map_err(|e| e.to_string())?
    .map_err(|e| format!("stability: {e}"))?;
    let wall_s = t0.elapsed().as_secs_f64();
    let table = table(&rows);
    let io = |e: std::io::Error| format!("{}: {e}", out.display());
    std::fs::create_dir_all(out).map_err(io)?;
    let md = format!(
        "# Stability suite\n\n`hydem stability` (hydem {}), {} cases in {wall_s:.0} s wall.\n\n{table}",
        env!("CARGO_PKG_VERSION"),
        rows.len(),
    );
    crate::atomic::write(out.join("stability.md"), md).map_err(io)?;
    let json = serde_json::to_string_pretty(&rows).map_err(|e| e.to_string())? + "\n";
    crate::atomic::write(out.join("stability.json"), json).map_err(io)?;
    Ok(Suite { rows, table, wall_s })
}
