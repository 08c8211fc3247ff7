//! Input decks for the reference codes, YADE and LIGGGHTS, generated from the same
//! scene structs the Rust solver runs.
//!
//! A deck is a template of `reference-scripts/` (embedded at build time) rendered with
//! MiniJinja from a context built here; the fields of each context are documented in
//! `reference-scripts/CONTEXT.md`. What a code cannot express is refused with
//! [`DeckError::Unsupported`] naming the feature, never approximated silently. The
//! capability matrix is in the README.

pub mod convert;
mod elementary;
pub mod reference;
pub mod runner;
pub mod static_packing;
mod terms;

use crate::compile::packing::PackingRow;
use crate::compile::scene::{MaterialCfg, Scene, StiffnessRule, TriaxialCfg, WallCfg};
use crate::solver::contact::linear::combine;
use crate::solver::registry::LawName;
use crate::study::run::Prepared;
use serde::Serialize;
use std::path::Path;

pub use crate::record::code::Code;
pub use elementary::{elementary, elementary_bonded};
pub use terms::in_terms_of;

/// The deck's main file name of a reference code (empty for the native solver, which
/// runs no deck).
pub fn deck_file(code: Code) -> &'static str {
    match code {
        Code::Rust => "",
        Code::Yade => "deck.py",
        Code::Liggghts => "in.deck",
    }
}

/// A deck asked of the native solver, which runs its scenes itself.
fn no_deck() -> DeckError {
    unsupported(Code::Rust, "a deck (hydem runs its scenes itself)")
}

/// Why a deck could not be written.
#[derive(Debug, thiserror::Error)]
pub enum DeckError {
    /// The scene uses something the code cannot express.
    #[error("{code} cannot express {feature}")]
    Unsupported {
        /// The code.
        code: Code,
        /// What the scene uses, with the field that asks for it.
        feature: String,
    },
    /// The template failed to render (a bug in a template).
    #[error("{code} template {template}: {msg}")]
    Template {
        /// The code.
        code: Code,
        /// Template file.
        template: &'static str,
        /// MiniJinja's message.
        msg: String,
    },
    /// Writing the deck failed.
    #[error("cannot write {path}: {msg}")]
    Io {
        /// File.
        path: String,
        /// Cause.
        msg: String,
    },
}

/// A rendered deck: file names (relative to the deck's folder) and contents.
#[derive(Clone, Debug)]
pub struct Deck {
    /// The code.
    pub code: Code,
    /// Files, the main deck first.
    pub files: Vec<(String, String)>,
}

impl Deck {
    /// Write every file into `dir` (created).
    pub fn write(&self, dir: &Path) -> Result<(), DeckError> {
        let io = |p: &Path, e: std::io::Error| DeckError::Io {
            path: p.display().to_string(),
            msg: e.to_string(),
        };
        std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
        for (name, text) in &self.files {
            let p = dir.join(name);
            crate::atomic::write(&p, text).map_err(|e| io(&p, e))?;
        }
        Ok(())
    }
}

const YADE_ELEMENTARY: &str = include_str!("../../../reference-scripts/yade/elementary.py.j2");
const YADE_TRIAXIAL: &str = include_str!("../../../reference-scripts/yade/triaxial.py.j2");
const LIGGGHTS_ELEMENTARY: &str = include_str!("../../../reference-scripts/liggghts/in.elementary.j2");
const LIGGGHTS_TRIAXIAL: &str = include_str!("../../../reference-scripts/liggghts/in.triaxial.j2");

fn render(code: Code, template: &'static str, source: &str, ctx: &impl Serialize) -> Result<String, DeckError> {
    let err = |e: minijinja::Error| DeckError::Template {
        code,
        template,
        msg: format!("{e:#}"),
    };
    let mut env = minijinja::Environment::new();
    env.set_keep_trailing_newline(true);
    env.add_template(template, source).map_err(err)?;
    let t = env.get_template(template).map_err(err)?;
    t.render(minijinja::Value::from_serialize(ctx)).map_err(err)
}

fn unsupported(code: Code, feature: impl Into<String>) -> DeckError {
    DeckError::Unsupported {
        code,
        feature: feature.into(),
    }
}

/// Whether `code`'s deck writer can express a scene at all (the refusals of every
/// deck, before any run); the comparator skips what it cannot.
pub fn check_expressible(code: Code, scene: &Scene) -> Result<(), DeckError> {
    if code == Code::Rust {
        return Ok(());
    }
    check_common(code, scene)
}

/// What every deck refuses: the decks implement the linear law with constant
/// stiffness, viscous damping per unit effective mass, and (YADE only) Cundall local
/// damping.
fn check_common(code: Code, scene: &Scene) -> Result<(), DeckError> {
    // Hydrate first: what the scene is about, before the settings that go with it.
    if scene.dissociation.is_some() && code == Code::Liggghts {
        return Err(unsupported(
            code,
            "[dissociation]: LIGGGHTS has no breakable bond in its Debian build (dissociation shrinks bonded \
             distributed hydrate)",
        ));
    }
    if scene.hydrate.is_some() {
        check_hydrate(code, scene)?;
    }
    if scene.contact.law != LawName::Linear {
        return Err(unsupported(
            code,
            "contact.law other than \"linear\" (the decks implement the linear law)",
        ));
    }
    let d = &scene.damping;
    if d.normal_ratio.unwrap_or(0.0) > 0.0
        || d.restitution.is_some_and(|e| e < 1.0)
        || d.shear_ratio.unwrap_or(0.0) > 0.0
    {
        return Err(unsupported(
            code,
            "viscous damping given as a ratio (damping.normal_ratio, restitution, shear_ratio): a ratio of \
             critical damping per contact; give damping.normal_gamma / shear_gamma (per unit effective mass) instead",
        ));
    }
    if code == Code::Liggghts && d.local > 0.0 {
        return Err(unsupported(
            code,
            "Cundall local damping (damping.local): LIGGGHTS has only viscous damping",
        ));
    }
    if code == Code::Yade && scene.contact.stiffness_rule == StiffnessRule::Contact {
        return Err(unsupported(
            code,
            "contact.stiffness_rule = \"contact\": ViscElMat always applies the series (ball) rule",
        ));
    }
    if code == Code::Yade && !d.no_tension {
        return Err(unsupported(
            code,
            "damping.no_tension = false (tensile viscous normal forces): YADE's ViscElPhys law always clips the \
             normal force at zero",
        ));
    }
    if scene.simulation.gravity.iter().any(|g| *g != 0.0) {
        return Err(unsupported(code, "simulation.gravity (the decks have no gravity)"));
    }
    // Last: the one refusal the comparator answers with a Rust run in the code's terms.
    terms::check(code, scene)
}

/// What a hydrate deck needs: YADE, the force-only cohesive bond, Cundall damping (or
/// none), a fixed time step. The deck starts from a hydrated start point.
fn check_hydrate(code: Code, scene: &Scene) -> Result<(), DeckError> {
    use crate::compile::scene::{Habit, Patches};
    let Some(h) = scene.hydrate.as_ref() else { return Ok(()) };
    let rigid = h.habit == Habit::Patchy && h.patches == Patches::Rigid;
    if code == Code::Liggghts {
        if !rigid {
            return Err(unsupported(
                code,
                "[hydrate] with bonds: LIGGGHTS has no breakable bond in its Debian build; it expresses patchy hydrate \
                 as rigid clusters only (hydrate.patches = \"rigid\")",
            ));
        }
        return Ok(());
    }
    if rigid {
        return Err(unsupported(
            code,
            "hydrate.patches = \"rigid\": the YADE deck has no clumps (not written; LIGGGHTS's deck shears rigid \
             patches)",
        ));
    }
    if h.bond.law != crate::solver::bond::BondLaw::Cohesive {
        return Err(unsupported(
            code,
            "hydrate.bond.law = \"parallel\": YADE's CohFrictMat bond carries no PFC parallel-bond moments; take \
             law = \"cohesive\" (the force-only bond both codes have)",
        ));
    }
    let d = &scene.damping;
    if d.normal_gamma.unwrap_or(0.0) > 0.0 || d.shear_gamma.unwrap_or(0.0) > 0.0 {
        return Err(unsupported(
            code,
            "viscous contact damping (damping.normal_gamma, shear_gamma) with bonds: CohFrictMat has no dashpot; \
             take Cundall local damping (damping.local)",
        ));
    }
    if scene.simulation.dt.is_none() {
        return Err(unsupported(
            code,
            "simulation.dt_factor with bonds: hydem lengthens its step as bonds break and the deck cannot follow; \
             give a fixed simulation.dt",
        ));
    }
    Ok(())
}

fn material<'a>(scene: &'a Scene, name: &str) -> &'a MaterialCfg {
    scene.material(name).expect("validated scene: materials exist")
}

fn kn(m: &MaterialCfg) -> f64 {
    m.kn.unwrap_or(f64::NAN)
}

fn ks(m: &MaterialCfg) -> f64 {
    m.ks.or(m.kn).unwrap_or(f64::NAN)
}

// ------------------------------------------------------------------ triaxial

#[derive(Serialize)]
struct WallCtx {
    kn: f64,
    ks: f64,
    kn_contact: f64,
    ks_contact: f64,
    friction: f64,
}

#[derive(Serialize)]
struct DampingCtx {
    local: Option<f64>,
    gamma_n: Option<f64>,
    gamma_t: Option<f64>,
    no_tension: bool,
}

#[derive(Serialize)]
struct ServoCtx {
    alpha: f64,
    /// The constant gain G, m/s/Pa (`triaxial.servo_velocity_gain`), if given.
    #[serde(skip_serializing_if = "Option::is_none")]
    gain: Option<f64>,
    max_velocity: f64,
    k_contact: f64,
    integral: f64,
    interval: u64,
}

#[derive(Serialize)]
struct BoxCtx {
    xlo: f64,
    xhi: f64,
    ylo: f64,
    yhi: f64,
    zlo: f64,
    zhi: f64,
}

/// The context of the triaxial decks (`reference-scripts/CONTEXT.md`).
#[derive(Serialize)]
pub struct TriaxialCtx {
    kind: &'static str,
    scene: String,
    count: usize,
    packing_text: &'static str,
    packing_data: &'static str,
    density: f64,
    kn: f64,
    ks: f64,
    kn_contact: f64,
    ks_contact: f64,
    friction: f64,
    consolidation_friction: f64,
    wall: WallCtx,
    damping: DampingCtx,
    dt: f64,
    height: f64,
    radius: f64,
    #[serde(rename = "box")]
    bounds: BoxCtx,
    confining: f64,
    servo: ServoCtx,
    tolerance: f64,
    unbalanced: f64,
    check_every: u64,
    max_consolidation_steps: u64,
    /// Axial strain rate of the shear, 1/s.
    pub strain_rate: f64,
    axial_strain: f64,
    output_every: u64,
    output_every_early: u64,
    cylinder_segments: u32,
    skin: f64,
    /// A deck from a hydrated start point (YADE): it shears at once.
    #[serde(skip_serializing_if = "Option::is_none")]
    hydrated: Option<HydratedCtx>,
    /// The dissociation after the shear (YADE, from a hydrated start point).
    #[serde(skip_serializing_if = "Option::is_none")]
    dissociation: Option<DissociationCtx>,
}

/// The dissociation stage of a YADE deck: shear to `deviatoric`, then shrink the
/// hydrate particles (listed in `hydrate_file`) as hydem does.
#[derive(Serialize)]
struct DissociationCtx {
    /// `cs`, `zs` or `k0`.
    boundary: &'static str,
    /// q at which the shear stops, Pa.
    deviatoric: f64,
    /// Time over which the radii shrink to zero, s.
    duration: f64,
    /// Time watched after that, s.
    settle: f64,
    /// Deviatoric strain of a runaway (failure).
    failure_strain: f64,
    /// Steps per block: radii set at its start, a row at its end (1/200 of the stage).
    block: u64,
    /// 0-based indices of the hydrate particles in the particles file, one per line.
    hydrate_file: &'static str,
}

/// The triaxial deck of `code` for a scene with a `[triaxial]` section, starting from
/// the prepared specimen `rows` with its walls `prepared` (a Rust preparation): the
/// deck itself consolidates and shears. Writes the deck, `packing.txt` (YADE) or
/// `packing.data` (LIGGGHTS), and `context.json` (the rendering context).
pub fn triaxial(code: Code, scene: &Scene, prepared: &Prepared, rows: &[PackingRow]) -> Result<Deck, DeckError> {
    check_common(code, scene)?;
    let t = scene
        .triaxial
        .as_ref()
        .ok_or_else(|| unsupported(code, "a scene without [triaxial] in a triaxial deck"))?;
    let ctx = triaxial_context(code, scene, t, prepared, rows)?;
    let context_json = serde_json::to_string_pretty(&ctx).expect("plain data serialises") + "\n";
    let mut files = Vec::new();
    match code {
        Code::Rust => return Err(no_deck()),
        Code::Yade => {
            files.push((
                crate::harness::deck::deck_file(code).into(),
                render(code, "yade/triaxial.py.j2", YADE_TRIAXIAL, &ctx)?,
            ));
            files.push((ctx.packing_text.into(), packing_text(rows)));
        }
        Code::Liggghts => {
            files.push((
                crate::harness::deck::deck_file(code).into(),
                render(code, "liggghts/in.triaxial.j2", LIGGGHTS_TRIAXIAL, &ctx)?,
            ));
            files.push((
                ctx.packing_data.into(),
                packing_data(
                    &format!("the prepared specimen of {}", ctx.scene),
                    &ctx.bounds,
                    material(scene, &t.material).density,
                    rows,
                ),
            ));
        }
    }
    files.push(("context.json".into(), context_json));
    Ok(Deck { code, files })
}

fn triaxial_context(
    code: Code,
    scene: &Scene,
    t: &TriaxialCfg,
    prepared: &Prepared,
    rows: &[PackingRow],
) -> Result<TriaxialCtx, DeckError> {
    let grain = material(scene, &t.material);
    let platen = material(scene, &t.platen_material);
    let wall = material(scene, &t.wall_material);
    if (kn(platen), ks(platen), platen.friction) != (kn(wall), ks(wall), wall.friction) {
        return Err(unsupported(
            code,
            "triaxial.platen_material and wall_material with different kn, ks or friction (the decks take one wall \
             material)",
        ));
    }
    if wall.friction != 0.0 {
        return Err(unsupported(
            code,
            "a cylinder with friction (triaxial.wall_material.friction > 0): the LIGGGHTS cylinder is re-created at \
             each servo update and would lose its contact history; the decks take frictionless walls",
        ));
    }
    let rule = scene.contact.stiffness_rule;
    let d = &scene.damping;
    let radii: Vec<f64> = rows.iter().map(|r| r.r).collect();
    let (rate, _) = crate::study::protocol::shear_rate(scene, t, &radii);
    let dt = prepared.dt;
    let r_mean = radii.iter().sum::<f64>() / radii.len().max(1) as f64;
    let k_contact =
        crate::study::protocol::wall_contact_stiffness(scene, t).map_err(|e| unsupported(code, e.to_string()))?;
    let (h, r) = (prepared.height, prepared.radius);
    Ok(TriaxialCtx {
        kind: "triaxial",
        scene: prepared.scene.clone(),
        count: rows.len(),
        packing_text: "packing.txt",
        packing_data: "packing.data",
        density: grain.density,
        kn: kn(grain),
        ks: ks(grain),
        kn_contact: combine(rule, kn(grain), kn(grain), false, false),
        ks_contact: combine(rule, ks(grain), ks(grain), false, false),
        friction: grain.friction,
        consolidation_friction: t.consolidation_friction.unwrap_or(grain.friction),
        wall: WallCtx {
            kn: kn(wall),
            ks: ks(wall),
            kn_contact: combine(rule, kn(grain), kn(wall), false, true),
            ks_contact: combine(rule, ks(grain), ks(wall), false, true),
            friction: wall.friction,
        },
        damping: DampingCtx {
            local: (d.local > 0.0).then_some(d.local),
            gamma_n: d.normal_gamma.filter(|g| *g > 0.0),
            gamma_t: d.shear_gamma.filter(|g| *g > 0.0),
            no_tension: d.no_tension,
        },
        dt,
        height: h,
        radius: r,
        bounds: BoxCtx {
            xlo: -1.5 * r,
            xhi: 1.5 * r,
            ylo: -1.5 * r,
            yhi: 1.5 * r,
            zlo: -0.1 * h,
            zhi: 1.3 * h,
        },
        confining: t.confining,
        servo: ServoCtx {
            alpha: t.servo_gain,
            gain: t.servo_velocity_gain,
            max_velocity: t.servo_max_velocity,
            k_contact,
            integral: t.servo_integral,
            interval: t.servo_interval,
        },
        tolerance: t.tolerance,
        unbalanced: t.unbalanced,
        check_every: crate::study::protocol::CHECK_EVERY,
        max_consolidation_steps: (scene.simulation.duration / dt).ceil() as u64,
        strain_rate: rate,
        axial_strain: t.axial_strain,
        output_every: ((t.output_strain / rate) / dt).round().max(1.0) as u64,
        // As the Rust run: rows ten times finer while eps_a < 1%, where E50 is read.
        output_every_early: (((t.output_strain / rate) / dt).round().max(1.0) as u64 / 10).max(1),
        cylinder_segments: 360,
        skin: scene
            .simulation
            .skin
            .unwrap_or(crate::solver::engine::DEFAULT_SKIN * r_mean),
        hydrated: None,
        dissociation: None,
    })
}

/// The hydrated specimen of a YADE deck: its particle and bond files.
#[derive(Serialize)]
struct HydratedCtx {
    /// `x y z r mass kn ks friction kn_wall ks_wall` per particle (the material's own
    /// kn, ks: YADE applies the series rule; the wall contact's values after the rule).
    particles_file: &'static str,
    /// `a b kn ks normal_adhesion shear_adhesion` per bond (0-based particle indices;
    /// whole-bond stiffnesses N/m and strengths N).
    bonds_file: &'static str,
    particles: usize,
    bonds: usize,
    /// Patches of the start point (LIGGGHTS: rigid clusters, one molecule ID each).
    clusters: usize,
    /// Error sums of the servo at the start point (top platen, cylinder), Pa.
    servo_sums: [f64; 2],
}

/// The triaxial deck of `code` from a hydrated start point (`hydrated.json` of
/// `hydem run --stop-after hydrate`): the deck shears the bonded specimen at once.
/// Writes the deck, `particles.txt`, `bonds.txt` and `context.json`.
pub fn triaxial_hydrated(
    code: Code,
    scene: &Scene,
    start: &crate::record::hydrated::HydratedStart,
) -> Result<Deck, DeckError> {
    check_common(code, scene)?;
    if scene.hydrate.is_none() && !start.bonds.is_empty() {
        return Err(unsupported(
            code,
            "a hydrated start point with bonds for a scene without [hydrate] (its [hydrate.bond] gives the bonds)",
        ));
    }
    let t = scene
        .triaxial
        .as_ref()
        .ok_or_else(|| unsupported(code, "a scene without [triaxial] in a triaxial deck"))?;
    if code == Code::Rust {
        return Err(no_deck());
    }
    if code == Code::Liggghts {
        return liggghts_hydrated(scene, t, start);
    }
    let rows = start_rows(start);
    let grains: Vec<PackingRow> = rows
        .iter()
        .filter(|r| r.material.as_deref() != start.hydrate_material.as_deref())
        .cloned()
        .collect();
    let prepared = hydrated_prepared(scene, start);
    let mut ctx = triaxial_context(code, scene, t, &prepared, &grains)?;
    ctx.count = rows.len();
    let rule = scene.contact.stiffness_rule;
    let wall = material(scene, &t.wall_material);
    let mut particles =
        String::from("# x y z r mass kn ks friction kn_wall ks_wall (SI): hydrated start point (hydem)\n");
    for (p, r) in start.particles.iter().zip(&rows) {
        let m = scene.material(&p.material).ok_or_else(|| {
            unsupported(
                code,
                format!(
                    "particle material `{}` absent from the scene's [[materials]]",
                    p.material
                ),
            )
        })?;
        particles += &format!(
            "{:.16e} {:.16e} {:.16e} {:.16e} {:.16e} {:.16e} {:.16e} {:.16e} {:.16e} {:.16e}\n",
            r.pos.x,
            r.pos.y,
            r.pos.z,
            r.r,
            p.mass,
            kn(m),
            ks(m),
            m.friction,
            combine(rule, kn(m), kn(wall), false, true),
            combine(rule, ks(m), ks(wall), false, true)
        );
    }
    let mut bonds = String::from("# a b kn ks normal_adhesion shear_adhesion (0-based; N/m, N): the bonds (hydem)\n");
    if let Some(h) = scene.hydrate.as_ref() {
        for b in &start.bonds {
            let (ra, rb) = (rows[b.a].r, rows[b.b].r);
            let spec = crate::study::protocol::hydrate::bond_spec(h, ra, rb);
            let sb = crate::record::hydrated::StartBond::of(spec, b.a, b.b, ra, rb, b.distance);
            bonds += &format!(
                "{} {} {:.16e} {:.16e} {:.16e} {:.16e}\n",
                sb.a, sb.b, sb.stiffness[0], sb.stiffness[1], sb.strength[0], sb.strength[1]
            );
        }
    }
    ctx.hydrated = Some(HydratedCtx {
        particles_file: "particles.txt",
        bonds_file: "bonds.txt",
        particles: rows.len(),
        bonds: start.bonds.len(),
        clusters: start.clusters.len(),
        servo_sums: start.servo_sums,
    });
    let mut files = Vec::new();
    if let Some(d) = scene.dissociation.as_ref() {
        use crate::compile::scene::Boundary;
        let hydrate = start.hydrate_material.as_deref();
        let mut list = String::from("# 0-based indices of the hydrate particles in particles.txt (hydem)\n");
        for (k, p) in start.particles.iter().enumerate() {
            if hydrate == Some(p.material.as_str()) {
                list += &format!("{k}\n");
            }
        }
        files.push(("hydrate.txt".to_string(), list));
        ctx.dissociation = Some(DissociationCtx {
            boundary: match d.boundary {
                Boundary::Cs => "cs",
                Boundary::Zs => "zs",
                Boundary::K0 => "k0",
            },
            deviatoric: d.deviatoric,
            duration: d.duration,
            settle: d.settle,
            failure_strain: d.failure_strain,
            block: crate::study::protocol::hydrate::dissociation_block(d, ctx.dt),
            hydrate_file: "hydrate.txt",
        });
    }
    let context_json = serde_json::to_string_pretty(&ctx).expect("plain data serialises") + "\n";
    let mut all = vec![
        (
            crate::harness::deck::deck_file(code).into(),
            render(code, "yade/triaxial.py.j2", YADE_TRIAXIAL, &ctx)?,
        ),
        ("particles.txt".into(), particles),
        ("bonds.txt".into(), bonds),
        ("context.json".into(), context_json),
    ];
    all.extend(files);
    Ok(Deck { code, files: all })
}

/// The LIGGGHTS deck of a hydrated start point with rigid patches: `hydrated.data`
/// (`atom_style hybrid granular molecular`, one molecule ID per patch), the deck and
/// `context.json`.
fn liggghts_hydrated(
    scene: &Scene,
    t: &TriaxialCfg,
    start: &crate::record::hydrated::HydratedStart,
) -> Result<Deck, DeckError> {
    let code = Code::Liggghts;
    if !start.bonds.is_empty() || start.hydrate_material.is_some() {
        return Err(unsupported(
            code,
            "a hydrated start point with bonds or hydrate particles (the LIGGGHTS deck shears rigid patches of grains \
             only)",
        ));
    }
    let rows = start_rows(start);
    if let Some(p) = start.particles.iter().find(|p| p.material != t.material) {
        return Err(unsupported(
            code,
            format!(
                "a start point particle of material `{}` (the deck's grains are all `{}`)",
                p.material, t.material
            ),
        ));
    }
    let prepared = hydrated_prepared(scene, start);
    let mut ctx = triaxial_context(code, scene, t, &prepared, &rows)?;
    // Sheared at once: the shear's friction from the first step.
    ctx.consolidation_friction = ctx.friction;
    ctx.packing_data = "hydrated.data";
    let mut molecule = vec![0usize; rows.len()];
    for (c, members) in start.clusters.iter().enumerate() {
        for &k in members {
            if let Some(m) = molecule.get_mut(k) {
                *m = c + 1;
            }
        }
    }
    let b = &ctx.bounds;
    let mut data = format!(
        "LIGGGHTS data file: the hydrated start point of {} with {} rigid patches (hydem, 17 significant \
         digits)\n\n{} atoms\n1 atom types\n\n{:.16e} {:.16e} xlo xhi\n{:.16e} {:.16e} ylo yhi\n{:.16e} {:.16e} zlo \
         zhi\n\nAtoms\n\n",
        ctx.scene,
        start.clusters.len(),
        rows.len(),
        b.xlo,
        b.xhi,
        b.ylo,
        b.yhi,
        b.zlo,
        b.zhi
    );
    for (i, (r, p)) in rows.iter().zip(&start.particles).enumerate() {
        // The start point's mass as a density (exact for the grains of one material).
        let rho = p.mass / (4.0 / 3.0 * std::f64::consts::PI * r.r.powi(3));
        data += &format!(
            "{} 1 {:.16e} {:.16e} {:.16e} {:.16e} {:.16e} {}\n",
            i + 1,
            r.pos.x,
            r.pos.y,
            r.pos.z,
            2.0 * r.r,
            rho,
            molecule[i]
        );
    }
    ctx.hydrated = Some(HydratedCtx {
        particles_file: "hydrated.data",
        bonds_file: "",
        particles: rows.len(),
        bonds: 0,
        clusters: start.clusters.len(),
        servo_sums: start.servo_sums,
    });
    let context_json = serde_json::to_string_pretty(&ctx).expect("plain data serialises") + "\n";
    Ok(Deck {
        code,
        files: vec![
            (
                deck_file(code).into(),
                render(code, "liggghts/in.triaxial.j2", LIGGGHTS_TRIAXIAL, &ctx)?,
            ),
            ("hydrated.data".into(), data),
            ("context.json".into(), context_json),
        ],
    })
}

/// Every particle of a hydrated start point as a packing row (centre, radius, material),
/// with the bottom platen moved to z = 0 as in every deck.
pub fn start_rows(start: &crate::record::hydrated::HydratedStart) -> Vec<PackingRow> {
    let z0 = start.walls.bottom;
    start
        .particles
        .iter()
        .map(|p| PackingRow {
            pos: crate::V3::new(p.pos[0], p.pos[1], p.pos[2] - z0),
            r: p.radius,
            material: Some(p.material.clone()),
            line: 0,
        })
        .collect()
}

/// The start point's walls and step as a [`Prepared`] (what the deck context and the
/// conversion read): every particle counted, the scene's fixed step.
pub fn hydrated_prepared(scene: &Scene, start: &crate::record::hydrated::HydratedStart) -> Prepared {
    Prepared {
        scene: start.scene.clone(),
        scene_hash: start.scene_hash.clone(),
        count: start.particles.len(),
        height: start.walls.top - start.walls.bottom,
        radius: start.walls.radius,
        dt: scene.simulation.dt.unwrap_or(start.dt),
        porosity: f64::NAN,
        growth_held_steps: 0,
    }
}

/// `x y z r` lines with 17 significant digits (YADE's `ymport.text`).
fn packing_text(rows: &[PackingRow]) -> String {
    let mut s = String::from("# x y z r (m): the prepared specimen, 17 significant digits (hydem)\n");
    for r in rows {
        s += &format!("{:.16e} {:.16e} {:.16e} {:.16e}\n", r.pos.x, r.pos.y, r.pos.z, r.r);
    }
    s
}

/// A LIGGGHTS `read_data` file (`atom_style granular`: id type diameter density x y z)
/// of grains of density `rho` (kg/m^3) in the simulation box `b`; `what` goes in its
/// title line.
fn packing_data(what: &str, b: &BoxCtx, rho: f64, rows: &[PackingRow]) -> String {
    let mut s = format!(
        "LIGGGHTS data file: {} (hydem, 17 significant digits)\n\n{} atoms\n1 atom \
         types\n\n{:.16e} {:.16e} xlo xhi\n{:.16e} {:.16e} ylo yhi\n{:.16e} {:.16e} zlo zhi\n\nAtoms\n\n",
        what,
        rows.len(),
        b.xlo,
        b.xhi,
        b.ylo,
        b.yhi,
        b.zlo,
        b.zhi
    );
    for (i, r) in rows.iter().enumerate() {
        s += &format!(
            "{} 1 {:.16e} {:.16e} {:.16e} {:.16e} {:.16e}\n",
            i + 1,
            2.0 * r.r,
            rho,
            r.pos.x,
            r.pos.y,
            r.pos.z
        );
    }
    s
}
