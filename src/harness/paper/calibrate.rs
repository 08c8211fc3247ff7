//! `hydem calibrate`: the fidelity study (issue 18). Named *readings* of the paper's
//! text are run over its hydrate-free matrix (dense and loose at sigma'o = 0.1, 0.5,
//! 1 MPa) with several seeds, and every published hydrate-free number is tabulated for
//! every reading: the mean and spread over the seeds, the flag against the paper
//! report's own tolerance, the count within tolerance and the rms of the errors in
//! tolerances, and the cost of the runs.
//!
//! A reading is a `+`-joined list of atoms applied to the paper's hydrate-free scenes
//! (`literal` is none):
//!
//! | atom | meaning |
//! |---|---|
//! | `kn-X` | kn = ks = X N/m for every material (grains, platens, membrane), the scene's stiffness rule |
//! | `kappa-X` | the contact stiffness kn = ks = X sigma'o d_mean at each stress (ball values twice that with the ball rule) |
//! | `contact-rule` | `stiffness_rule = "contact"`: the values are contact stiffnesses |
//! | `fixed-rate` | one axial strain rate for every sigma'o: the scene's inertial number at 1 MPa |
//! | `viscous-B` | viscous damping ratio B (normal and shear) instead of local damping |
//! | `loose-cfX` | consolidation friction X for the loose specimens |
//! | `loose-gfX` | growth friction X for the loose specimens |
//! | `dense-cfX` | consolidation friction X for the dense specimens (the presets: 0) |
//! | `rolling-X` | rolling resistance mu_r = X (`linear_rolling`, or `hertz_rolling` with `hertz-E`) |
//! | `hertz-E` | the Hertz-Mindlin law (`hertz_mindlin`) with Young's modulus E (Pa) for every material but the hydrate |
//! | `nu-X` | Poisson's ratio X with `hertz-E` (default [`HERTZ_POISSON`]) |
//! | `no-load`, `slow-push` | distributed hydrate formed without loading the skeleton, or by the slow growth (`hydrate.formation`; the literal one is `push`) |
//! | `sh-initial` | distributed Sh counted against the pore volume before consolidation (`hydrate.pore_volume = "initial"`) |
//! | `bond-radius-X` | hydrate bond radius multiplier X |
//!
//! Each reading's runs are read in *variants* of the measurement, without new runs
//! ([`VARIANTS`]): the region of e (whole specimen, as the paper report stands, or the
//! interior region, for e_cs and so lambda and Gamma), the slope M of the CSL (through
//! the origin, or the slope of the Coulomb line with its intercept, for M and phi_cs),
//! and the E50 reading (raw curve from the origin, as the report stands; the secant
//! from the first row of the shear; the smoothed curve).
//!
//! Runs go to `OUT/runs/<reading>--<case>-s<seed>` and are skipped when finished (the
//! scene hash of their summary), resumed when killed with a checkpoint, as in
//! `hydem paper`.

use super::report::{self, Flag, NumberRow, RunData};
use super::{Case, Density, Group, PaperError, Scale};
use crate::compile::scene::{Habit, Scene, StiffnessRule};
use crate::record::analysis;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Version of `calibrate.json`.
pub const CALIBRATION_VERSION: u32 = 1;

/// The readings run when none are named: the study of docs/fidelity.md (the stiffness
/// sweep, the rule, loading, damping, the loose preparation and the combinations the
/// first sweep called for).
pub const DEFAULT_READINGS: &[&str] = &[
    "literal",
    "kn-3e6",
    "kn-1e6",
    "kn-3e5",
    "kn-2e5",
    "kn-1e5",
    "contact-rule",
    "fixed-rate",
    "viscous-0.1",
    "loose-cf0.2",
    "kn-1e5+fixed-rate",
    "kn-3e6+loose-cf0.2",
    "kn-2e5+dense-cf0.1+loose-cf0.3",
    "kn-1.5e5+dense-cf0.3+loose-cf0.3",
    "kn-1e5+dense-cf0.2+loose-cf0.3",
    "kappa-300",
    "kn-1.5e5+dense-cf0.3+loose-cf0.3+rolling-0.1",
    "kn-1.5e5+dense-cf0.3+loose-cf0.3+rolling-0.25",
    "kn-2e5+rolling-0.1",
    // Fidelity II (issue 37; docs/fidelity.md, written before the runs).
    "kn-1.4e5+dense-cf0.3+loose-cf0.3",
    "kn-1.4e5+rolling-0.1+dense-cf0.3+loose-cf0.2",
    "kn-1.2e5+rolling-0.1+dense-cf0.5+loose-cf0.15",
    "kn-1.4e5+rolling-0.05+dense-cf0.3+loose-cf0.2",
    "kn-1.2e5+rolling-0.08+dense-cf0.3+loose-cf0.2",
    "kn-1.6e5+rolling-0.08+dense-cf0.3+loose-cf0.15",
    "hertz-1e9+dense-cf0.3+loose-cf0.2",
    "hertz-1.4e9+dense-cf0.3+loose-cf0.2",
    "hertz-1.2e9+rolling-0.05+dense-cf0.3+loose-cf0.2",
    "hertz-1.2e9+rolling-0.1+dense-cf0.3+loose-cf0.2",
];

/// The measurement variants every reading is read in: the region of e (`whole`,
/// `interior`), the slope M of the CSL in p'-q (`origin`: q = M p; `coulomb`: the
/// slope of q = M p + q0) and the E50 reading (`raw`: the raw curve from the origin;
/// `first-row`: the secant from the first row of the shear; `smoothed`: the smoothed
/// curve from the origin), as `region/slope/e50`. Each axis changes different numbers
/// (e: lambda, Gamma; the slope: phi_cs, M; E50: the three E50s).
pub const VARIANTS: &[&str] = &[
    "whole/origin/raw",
    "interior/origin/raw",
    "whole/coulomb/raw",
    "interior/coulomb/raw",
    "whole/origin/first-row",
    "interior/origin/first-row",
    "whole/coulomb/first-row",
    "interior/coulomb/first-row",
    "whole/origin/smoothed",
    "interior/origin/smoothed",
    "whole/coulomb/smoothed",
    "interior/coulomb/smoothed",
];

/// One ingredient of a reading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Atom {
    /// kn = ks = the value, N/m, for every material.
    Stiffness(f64),
    /// Contact kn = ks = kappa sigma'o d_mean.
    Kappa(f64),
    /// The stiffness values are contact values.
    ContactRule,
    /// One strain rate for every stress.
    FixedRate,
    /// Viscous damping ratio instead of local damping.
    Viscous(f64),
    /// Consolidation friction of the loose specimens.
    LooseConsolidationFriction(f64),
    /// Growth friction of the loose specimens.
    LooseGrowthFriction(f64),
    /// Consolidation friction of the dense specimens.
    DenseConsolidationFriction(f64),
    /// Rolling resistance mu_r (the `linear_rolling` law, `hertz_rolling` with Hertz).
    Rolling(f64),
    /// The Hertz-Mindlin law with this Young's modulus, Pa.
    Hertz(f64),
    /// Poisson's ratio of the Hertz-Mindlin law.
    Poisson(f64),
    /// How distributed hydrate forms.
    Formation(crate::compile::scene::Formation),
    /// Distributed Sh against the pore volume before consolidation.
    ShInitial,
    /// Hydrate bond radius multiplier.
    BondRadius(f64),
}

/// A named reading: its atoms, in the order written.
#[derive(Clone, Debug, PartialEq)]
pub struct Reading {
    /// As written (`kn-1e5+fixed-rate`).
    pub id: String,
    /// Its atoms.
    pub atoms: Vec<Atom>,
}

fn number(text: &str, id: &str, lo: f64, hi: f64) -> Result<f64, PaperError> {
    let v: f64 = text
        .parse()
        .map_err(|_| PaperError::Invalid(format!("reading `{id}`: `{text}` is not a number")))?;
    if !(v.is_finite() && v >= lo && v <= hi) {
        return Err(PaperError::Invalid(format!(
            "reading `{id}`: {v} must be in [{lo:e}, {hi:e}]"
        )));
    }
    Ok(v)
}

impl Reading {
    /// Parse a reading id (atoms joined by `+`; `literal` for none).
    pub fn parse(id: &str) -> Result<Reading, PaperError> {
        let id = id.trim();
        if id.is_empty() {
            return Err(PaperError::Invalid("an empty reading".into()));
        }
        let mut atoms = Vec::new();
        if id != "literal" {
            for a in id.split('+') {
                let atom = if let Some(v) = a.strip_prefix("kn-") {
                    Atom::Stiffness(number(v, id, 1e2, 1e12)?)
                } else if let Some(v) = a.strip_prefix("kappa-") {
                    Atom::Kappa(number(v, id, 1.0, 1e9)?)
                } else if a == "contact-rule" {
                    Atom::ContactRule
                } else if a == "fixed-rate" {
                    Atom::FixedRate
                } else if let Some(v) = a.strip_prefix("viscous-") {
                    Atom::Viscous(number(v, id, 1e-3, 0.99)?)
                } else if let Some(v) = a.strip_prefix("loose-cf") {
                    Atom::LooseConsolidationFriction(number(v, id, 0.0, 10.0)?)
                } else if let Some(v) = a.strip_prefix("loose-gf") {
                    Atom::LooseGrowthFriction(number(v, id, 0.0, 10.0)?)
                } else if let Some(v) = a.strip_prefix("dense-cf") {
                    Atom::DenseConsolidationFriction(number(v, id, 0.0, 10.0)?)
                } else if let Some(v) = a.strip_prefix("rolling-") {
                    Atom::Rolling(number(v, id, 0.0, 1.0)?)
                } else if let Some(v) = a.strip_prefix("hertz-") {
                    Atom::Hertz(number(v, id, 1e5, 1e12)?)
                } else if let Some(v) = a.strip_prefix("nu-") {
                    Atom::Poisson(number(v, id, 0.0, 0.49)?)
                } else if a == "no-load" {
                    Atom::Formation(crate::compile::scene::Formation::NoLoad)
                } else if a == "slow-push" {
                    Atom::Formation(crate::compile::scene::Formation::SlowPush)
                } else if a == "sh-initial" {
                    Atom::ShInitial
                } else if let Some(v) = a.strip_prefix("bond-radius-") {
                    Atom::BondRadius(number(v, id, 0.01, 10.0)?)
                } else {
                    return Err(PaperError::Invalid(format!(
                        "reading `{id}`: unknown atom `{a}` (allowed: literal, kn-X, kappa-X, contact-rule, fixed-rate, \
                         viscous-B, loose-cfX, loose-gfX, dense-cfX, rolling-X, hertz-E, nu-X, no-load, slow-push, sh-initial, bond-radius-X, \
                         joined by +)"
                    )));
                };
                atoms.push(atom);
            }
        }
        let has = |f: fn(&Atom) -> bool| atoms.iter().any(f);
        if has(|a| matches!(a, Atom::Poisson(_))) && !has(|a| matches!(a, Atom::Hertz(_))) {
            return Err(PaperError::Invalid(format!("reading `{id}`: nu-X needs hertz-E")));
        }
        if has(|a| matches!(a, Atom::Hertz(_)))
            && has(|a| matches!(a, Atom::Stiffness(_) | Atom::Kappa(_) | Atom::ContactRule))
        {
            return Err(PaperError::Invalid(format!(
                "reading `{id}`: hertz-E sets the stiffness from E and nu; kn-X, kappa-X and contact-rule are \
                 for the linear law"
            )));
        }
        Ok(Reading { id: id.into(), atoms })
    }

    /// What the reading changes, in words.
    pub fn about(&self) -> String {
        if self.atoms.is_empty() {
            return "the paper's Table 1 as written: ball kn = ks = 1e7 N/m (series rule), local damping 0.7, one \
                    inertial number"
                .into();
        }
        self.atoms
            .iter()
            .map(|a| match a {
                Atom::Stiffness(k) => format!("kn = ks = {k:e} N/m for every body"),
                Atom::Kappa(k) => format!("contact kn = ks = {k} sigma'o d_mean at each stress"),
                Atom::ContactRule => "the stiffnesses are contact values (no series rule)".into(),
                Atom::FixedRate => "one strain rate for every stress (the inertial number's at 1 MPa)".into(),
                Atom::Viscous(b) => format!("viscous damping ratio {b} (normal and shear), no local damping"),
                Atom::LooseConsolidationFriction(m) => format!("loose specimens consolidated with friction {m}"),
                Atom::LooseGrowthFriction(m) => format!("loose specimens grown with friction {m}"),
                Atom::DenseConsolidationFriction(m) => format!("dense specimens consolidated with friction {m}"),
                Atom::Rolling(m) => format!("rolling resistance mu_r = {m}"),
                Atom::Hertz(e) => format!("Hertz-Mindlin contacts, E = {e:e} Pa"),
                Atom::Poisson(nu) => format!("Poisson's ratio {nu}"),
                Atom::Formation(f) => format!(
                    "distributed hydrate formed by `{}`",
                    crate::study::protocol::hydrate::formation_name(*f)
                ),
                Atom::ShInitial => "distributed Sh against the pore volume before consolidation".into(),
                Atom::BondRadius(m) => format!("hydrate bond radius multiplier {m}"),
            })
            .collect::<Vec<_>>()
            .join("; ")
    }

    /// The contact stiffness of the reading, N/m, when it sets one value for every
    /// stress (for the plots against stiffness): `kn-X` (or the literal 1e7), read as a
    /// ball value with the series rule.
    pub fn stiffness(&self) -> Option<f64> {
        match self.atoms.as_slice() {
            [] => Some(1e7),
            [Atom::Stiffness(k)] => Some(*k),
            _ => None,
        }
    }

    /// Apply the reading to a scene of `density` at `sigma`. The stiffness atoms set
    /// the sand, platens and membrane; a hydrate material and its bonds keep Table 1's
    /// values (the paper gives them apart from the sand's).
    pub fn apply(&self, s: &mut Scene, density: Density, sigma: f64) -> Result<(), PaperError> {
        let bad = || PaperError::Invalid(format!("reading `{}`: a scene without [triaxial]", self.id));
        if s.guards.overlap == crate::solver::guard::GuardCfg::default().overlap {
            s.guards.overlap = READING_OVERLAP_GUARD;
        }
        if self.atoms.contains(&Atom::ContactRule) {
            s.contact.stiffness_rule = StiffnessRule::Contact;
        }
        let hydrate = s.hydrate.as_ref().and_then(|h| h.material.clone());
        let set_stiffness = |s: &mut Scene, k: f64| {
            for m in s.materials.iter_mut().filter(|m| Some(&m.name) != hydrate.as_ref()) {
                m.kn = Some(k);
                m.ks = Some(k);
            }
        };
        for a in &self.atoms {
            match *a {
                Atom::Stiffness(k) => set_stiffness(s, k),
                Atom::Kappa(kappa) => {
                    let t = s.triaxial.as_ref().ok_or_else(bad)?;
                    let d = 0.5 * (t.diameter_min + t.diameter_max);
                    let contact = kappa * sigma * d;
                    let k = match s.contact.stiffness_rule {
                        StiffnessRule::Ball => 2.0 * contact,
                        StiffnessRule::Contact => contact,
                    };
                    set_stiffness(s, k);
                }
                Atom::ContactRule => {}
                Atom::FixedRate => {
                    let density_kg = {
                        let t = s.triaxial.as_ref().ok_or_else(bad)?;
                        s.material(&t.material).map_or(2650.0, |m| m.density)
                    };
                    let t = s.triaxial.as_mut().ok_or_else(bad)?;
                    let i = t.inertial_number.ok_or_else(|| {
                        PaperError::Invalid(format!(
                            "reading `{}`: fixed-rate needs a scene sheared at an inertial number",
                            self.id
                        ))
                    })?;
                    let d = 0.5 * (t.diameter_min + t.diameter_max);
                    t.strain_rate = Some(crate::study::protocol::strain_rate_for_inertial_number(
                        i, d, density_kg, 1e6,
                    ));
                    t.inertial_number = None;
                }
                Atom::Viscous(b) => {
                    s.damping.local = 0.0;
                    s.damping.normal_ratio = Some(b);
                    s.damping.shear_ratio = Some(b);
                    s.damping.restitution = None;
                    s.damping.normal_gamma = None;
                    s.damping.shear_gamma = None;
                }
                Atom::LooseConsolidationFriction(m) if density == Density::Loose => {
                    s.triaxial.as_mut().ok_or_else(bad)?.consolidation_friction = Some(m);
                }
                Atom::LooseGrowthFriction(m) if density == Density::Loose => {
                    s.triaxial.as_mut().ok_or_else(bad)?.growth_friction = m;
                }
                Atom::DenseConsolidationFriction(m) if density == Density::Dense => {
                    s.triaxial.as_mut().ok_or_else(bad)?.consolidation_friction = Some(m);
                }
                Atom::Rolling(m) => {
                    s.contact.law = crate::solver::registry::LawName::LinearRolling;
                    s.contact.rolling_friction = Some(m);
                }
                Atom::Hertz(_) | Atom::Poisson(_) => {}
                Atom::Formation(f) => {
                    if let Some(h) = s.hydrate.as_mut().filter(|h| h.habit == Habit::Distributed) {
                        h.formation = f;
                    }
                }
                Atom::ShInitial => {
                    if let Some(h) = s.hydrate.as_mut().filter(|h| h.habit == Habit::Distributed) {
                        h.pore_volume = crate::compile::scene::PoreVolume::Initial;
                    }
                }
                Atom::BondRadius(m) => {
                    if let Some(h) = s.hydrate.as_mut() {
                        h.bond.radius_multiplier = m;
                    }
                }
                Atom::LooseConsolidationFriction(_)
                | Atom::LooseGrowthFriction(_)
                | Atom::DenseConsolidationFriction(_) => {}
            }
        }
        if let Some(young) = self.atoms.iter().find_map(|a| match a {
            Atom::Hertz(e) => Some(*e),
            _ => None,
        }) {
            use crate::solver::registry::LawName;
            let poisson = self
                .atoms
                .iter()
                .find_map(|a| match a {
                    Atom::Poisson(nu) => Some(*nu),
                    _ => None,
                })
                .unwrap_or(HERTZ_POISSON);
            for m in s.materials.iter_mut().filter(|m| Some(&m.name) != hydrate.as_ref()) {
                m.young = Some(young);
                m.poisson = Some(poisson);
            }
            s.contact.law = match s.contact.law {
                LawName::LinearRolling => LawName::HertzRolling,
                _ => LawName::HertzMindlin,
            };
        }
        Ok(())
    }
}

impl Reading {
    /// The case `c` of the paper's matrix (any group) under this reading as case `id`
    /// (the scene's name too), with the specimen seed set to `seed` if given.
    pub fn applied(&self, c: &Case, id: String, seed: Option<u64>) -> Result<Case, PaperError> {
        let mut s = crate::compile::scene::parse(&c.scene, &c.id).map_err(|e| PaperError::Scene {
            id: c.id.clone(),
            msg: e.to_string(),
        })?;
        self.apply(&mut s, c.density, c.confining)?;
        if let (Some(seed), Some(t)) = (seed, s.triaxial.as_mut()) {
            t.seed = seed;
        }
        let (id, scene) = super::finish(id, s)?;
        Ok(Case { id, scene, ..c.clone() })
    }
}

/// The overlap guard (`guards.overlap`) of every reading, where the scene keeps the
/// default: docs/fidelity.md, "the overlap guard of the study" (issue 37), argued there
/// before the runs it judges.
pub const READING_OVERLAP_GUARD: f64 = 0.5;

/// Poisson's ratio of `hertz-E` without `nu-X`: a common DEM value for quartz sand
/// (the paper's linear model has none).
pub const HERTZ_POISSON: f64 = 0.25;

/// One run of the study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CalCase {
    /// Reading id.
    pub reading: String,
    /// Specimen seed.
    pub seed: u64,
    /// The run (id `<reading>--<base case>-s<seed>`).
    pub case: Case,
}

/// `calibrate.json`: what the study runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CalManifest {
    /// [`CALIBRATION_VERSION`].
    pub version: u32,
    /// Specimen scale.
    pub scale: Scale,
    /// Reading ids, in order.
    pub readings: Vec<String>,
    /// Seeds.
    pub seeds: Vec<u64>,
    /// The runs.
    pub cases: Vec<CalCase>,
}

impl CalManifest {
    /// Read `dir/calibrate.json`.
    pub fn read(dir: &Path) -> Result<CalManifest, PaperError> {
        let path = dir.join("calibrate.json");
        let text = std::fs::read_to_string(&path).map_err(super::io_err(&path))?;
        let m: CalManifest = serde_json::from_str(&text).map_err(|e| PaperError::Io {
            path: path.display().to_string(),
            msg: format!("not a calibration manifest: {e}"),
        })?;
        if m.version != CALIBRATION_VERSION {
            return Err(PaperError::Invalid(format!(
                "{}: version {} (this hydem reads {CALIBRATION_VERSION})",
                path.display(),
                m.version
            )));
        }
        Ok(m)
    }

    /// This manifest with the readings, seeds and runs of `dir`'s earlier one kept
    /// first (a later invocation adds readings to the same study); a manifest of
    /// another scale is refused.
    pub fn merged_with(self, dir: &Path) -> Result<CalManifest, PaperError> {
        if !dir.join("calibrate.json").exists() {
            return Ok(self);
        }
        let mut old = CalManifest::read(dir)?;
        if old.scale != self.scale {
            return Err(PaperError::Invalid(format!(
                "{} holds a --scale {} study: use another directory for --scale {}",
                dir.display(),
                old.scale.name(),
                self.scale.name()
            )));
        }
        for r in self.readings {
            if !old.readings.contains(&r) {
                old.readings.push(r);
            }
        }
        for s in self.seeds {
            if !old.seeds.contains(&s) {
                old.seeds.push(s);
            }
        }
        for c in self.cases {
            match old.cases.iter_mut().find(|x| x.case.id == c.case.id) {
                Some(x) => *x = c,
                None => old.cases.push(c),
            }
        }
        Ok(old)
    }
}

/// The runs of `readings` with `seeds` at `scale`: every hydrate-free case of the paper
/// matrix whose id contains one of the comma-separated `only` patterns (all when
/// empty), with the reading applied and the specimen seed set.
pub fn matrix(scale: Scale, readings: &[Reading], seeds: &[u64], only: &str) -> Result<Vec<CalCase>, PaperError> {
    let free: Vec<Case> = super::matrix(scale)?
        .into_iter()
        .filter(|c| c.group == Group::Free)
        .collect();
    let free = super::select(free, only)?;
    let mut out = Vec::new();
    for r in readings {
        for &seed in seeds {
            for c in &free {
                let mut case = r.applied(c, format!("{}--{}-s{seed}", r.id, c.id), Some(seed))?;
                case.seed = seed;
                case.chains = false;
                out.push(CalCase {
                    reading: r.id.clone(),
                    seed,
                    case,
                });
            }
        }
    }
    Ok(out)
}

/// Write the manifest and scenes into `out` and run the cases `todo` (ids) of it not
/// finished, `jobs` at a time (one thread each); `log` gets a line per case.
pub fn run(
    m: &CalManifest,
    todo: &[String],
    out: &Path,
    jobs: usize,
    log: &(dyn Fn(&str) + Sync),
) -> Result<Vec<super::Outcome>, PaperError> {
    let scenes = out.join("scenes");
    std::fs::create_dir_all(&scenes).map_err(super::io_err(&scenes))?;
    for c in &m.cases {
        let p = scenes.join(format!("{}.toml", c.case.id));
        crate::atomic::write(&p, &c.case.scene).map_err(super::io_err(&p))?;
    }
    let path = out.join("calibrate.json");
    let text = serde_json::to_string_pretty(m).unwrap_or_default() + "\n";
    crate::atomic::write(&path, text).map_err(super::io_err(&path))?;
    let runs = out.join("runs");
    std::fs::create_dir_all(&runs).map_err(super::io_err(&runs))?;
    let cases: Vec<&CalCase> = m.cases.iter().filter(|c| todo.contains(&c.case.id)).collect();
    let total = cases.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    Ok(crate::harness::compare::parallel(cases, jobs, |c| {
        let o = super::run_case(&c.case, &runs);
        let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        let what = match &o {
            super::Outcome::Skipped => "finished before, skipped".to_string(),
            super::Outcome::Ran(s) => format!("done in {s:.0} s"),
            super::Outcome::Failed(why) => format!("FAILED: {why}"),
        };
        log(&format!("[{k}/{total}] {}: {what}", c.case.id));
        o
    }))
}

/// One published number of one reading and variant, over the seeds.
#[derive(Clone, Debug, Serialize)]
pub struct Cell {
    /// Mean over the seeds that gave a value.
    pub mean: Option<f64>,
    /// Standard deviation over those seeds (n - 1); `None` with fewer than two.
    pub sd: Option<f64>,
    /// Seeds that gave a value.
    pub n: usize,
    /// The mean against the paper report's tolerance.
    pub flag: Flag,
    /// (mean - paper) / absolute tolerance.
    pub error_in_tolerances: Option<f64>,
}

/// One reading read in one variant.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    /// Reading id.
    pub reading: String,
    /// Measurement variant.
    pub variant: String,
    /// What the reading changes.
    pub about: String,
    /// Contact stiffness when the reading is a stiffness alone (plots).
    pub stiffness: Option<f64>,
    /// One cell per published number (the order of [`Calibration::numbers`]).
    pub cells: Vec<Cell>,
    /// Numbers within tolerance.
    pub within: usize,
    /// rms of the errors in tolerances over the numbers with a value.
    pub rms: Option<f64>,
    /// Runs of the reading, and of those finished.
    pub runs: [usize; 2],
    /// Wall time of its runs, s, and steps.
    pub cost: [f64; 2],
    /// Largest overlap over the smaller radius in any finished run of the reading
    /// (`max_overlap` of their summaries; the overlap guard's quantity).
    pub max_overlap: Option<f64>,
}

/// A published number as the paper report judges it.
#[derive(Clone, Debug, Serialize)]
pub struct Published {
    /// As the paper report names it.
    pub what: String,
    /// The paper's value.
    pub value: f64,
    /// Unit.
    pub unit: String,
    /// Absolute tolerance.
    pub tolerance: f64,
    /// The report's reason for it.
    pub note: String,
}

/// The study's table.
#[derive(Clone, Debug, Serialize)]
pub struct Calibration {
    /// Specimen scale.
    pub scale: Scale,
    /// Seeds.
    pub seeds: Vec<u64>,
    /// The published numbers judged.
    pub numbers: Vec<Published>,
    /// Every reading in every variant, in the manifest's order.
    pub rows: Vec<Row>,
}

/// Whether a number row of the paper report is one of the hydrate-free published
/// numbers it judges.
fn is_free_number(r: &NumberRow) -> bool {
    r.tolerance.is_some()
        && ((r.what.starts_with("porosity after 1 MPa") && r.what.contains("(interior)"))
            || r.what.starts_with("hydrate-free")
            || r.what.starts_with("patchy phi_cs, Sh = 0")
            || r.what.starts_with("E50 hydrate-free"))
}

/// The absolute tolerance of a number row.
fn abs_tolerance(r: &NumberRow) -> f64 {
    let t = r.tolerance.unwrap_or(f64::NAN);
    if r.relative {
        t * r.published.abs()
    } else {
        t
    }
}

/// E50 from the first row of the shear (not the origin), on the raw curve.
fn e50_first_row(c: &analysis::Curve, peak_q: f64) -> Option<f64> {
    let half = 0.5 * peak_q;
    let i = c.q.iter().position(|&q| q >= half)?;
    if i == 0 {
        return None;
    }
    let (q0, q1) = (c.q[i - 1], c.q[i]);
    let x = c.eps_a[i - 1] + (half - q0) / (q1 - q0) * (c.eps_a[i] - c.eps_a[i - 1]);
    let dx = x - c.eps_a[0];
    (dx > 0.0).then(|| (half - c.q[0]) / dx)
}

/// E50 on the smoothed curve (the comparator's window), from the origin.
fn e50_smoothed(c: &analysis::Curve, peak_q: f64) -> Option<f64> {
    let w = crate::harness::compare::Tolerances::default().smooth_window;
    let qs = analysis::smooth(&c.eps_a, &c.q, w);
    let half = 0.5 * peak_q;
    let i = qs.iter().position(|&q| q >= half)?;
    if i == 0 {
        return None;
    }
    let x = c.eps_a[i - 1] + (half - qs[i - 1]) / (qs[i] - qs[i - 1]) * (c.eps_a[i] - c.eps_a[i - 1]);
    (x > 0.0).then(|| half / x)
}

/// The runs as `variant` reads them (its region and E50 axes; the slope axis is applied
/// to the numbers, [`coulomb_numbers`]).
fn variant_of(runs: &[RunData], variant: &str) -> Vec<RunData> {
    let mut axes = variant.split('/');
    let (region, _, e50) = (axes.next(), axes.next(), axes.next());
    runs.iter()
        .map(|r| {
            let mut r = r.clone();
            if let (Ok(m), Some(c)) = (r.metrics.as_mut(), r.curve.as_ref()) {
                let mut problem = None;
                if region == Some("interior") {
                    let e = r.summary.as_ref().and_then(|s| s.e_cs_interior);
                    match e {
                        Some(e) if e.is_finite() => m.e_cs = e,
                        _ => problem = Some("no interior void ratio"),
                    }
                }
                match e50 {
                    Some("first-row") => match e50_first_row(c, m.peak_q) {
                        Some(e) => m.e50 = e,
                        None => problem = Some("no E50 from the first row"),
                    },
                    Some("smoothed") => match e50_smoothed(c, m.peak_q) {
                        Some(e) => m.e50 = e,
                        None => problem = Some("no E50 on the smoothed curve"),
                    },
                    _ => {}
                }
                if let Some(p) = problem {
                    r.metrics = Err(p.into());
                }
            }
            r
        })
        .collect()
}

/// With the `coulomb` slope: phi_cs and M of the rows replaced by those of the Coulomb
/// line q = M' p + q0 through the same end states (all hydrate-free runs; the loose
/// ones for the patchy Sh = 0 row).
fn coulomb_numbers(rows: &mut [NumberRow], runs: &[RunData]) {
    let fit = |pick: &dyn Fn(&RunData) -> bool| {
        let rs: Vec<&RunData> = runs.iter().filter(|r| r.case.group == Group::Free && pick(r)).collect();
        report::csl_of(&rs)
    };
    let all = fit(&|_| true);
    let loose = fit(&|r| r.case.density == Density::Loose);
    let m_of = |phi_deg: f64| {
        let s = phi_deg.to_radians().sin();
        6.0 * s / (3.0 - s)
    };
    for r in rows.iter_mut() {
        let v = match r.what.as_str() {
            "hydrate-free phi_cs" => all.as_ref().map(|f| f.coulomb_phi_deg),
            "hydrate-free M" => all.as_ref().map(|f| m_of(f.coulomb_phi_deg)),
            "patchy phi_cs, Sh = 0" => loose.as_ref().map(|f| f.coulomb_phi_deg),
            _ => continue,
        };
        r.ours = v.filter(|x| x.is_finite());
    }
}

fn mean_sd(v: &[f64]) -> (Option<f64>, Option<f64>) {
    if v.is_empty() {
        return (None, None);
    }
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let sd = (v.len() > 1).then(|| (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt());
    (Some(m), sd)
}

#[cfg(test)]
mod tests;

mod tables;
pub use tables::*;
