//! The study of Jung, Santamarina & Soga (2012) as one matrix of triaxial runs: the
//! matrix, its runner (parallel, finished runs skipped, long runs resumable), a Slurm
//! job array of the same runs, and the collection of finished runs into the report
//! ([`report`], [`figures`]).
//!
//! ```text
//!  matrix(scale) --> cases (id, group, sigma'o, Sh, clusters, seed, scene TOML)
//!     run:    DIR/manifest.json, DIR/scenes/<id>.toml, DIR/runs/<id>/ (hydem run)
//!     slurm:  the same manifest and scenes + DIR/paper.sbatch (one array task per case)
//!     collect DIR [--from SRC..]: finished runs (scene hash checked) --> report
//! ```
//!
//! A run directory counts as finished when its `summary.json` carries the scene hash of
//! its case; a run killed on the way resumes from its `checkpoint.bin` (written every
//! [`CHECKPOINT_EVERY`] steps) when that checkpoint is of the same scene.

pub mod calibrate;
pub mod estimate;
pub mod figures;
pub mod publish;
pub mod report;

use crate::compile::scene::{self, presets, Boundary, Habit, LoadedScene, Scene};
use crate::study::run::{RunError, RunOptions};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Steps between two checkpoints of a matrix run (a resumed run loses at most this).
pub const CHECKPOINT_EVERY: u64 = 200_000;

/// Series rows between two VTK snapshots of a Figure 9 run (every 0.8% of axial strain
/// with the presets' rows).
pub const CHAINS_VTK_EVERY: u64 = 2;

/// Format version of `manifest.json`.
pub const MANIFEST_VERSION: u32 = 1;

/// Errors of the paper matrix. Each renders as one line.
#[derive(Debug, thiserror::Error)]
pub enum PaperError {
    /// A file could not be read or written.
    #[error("{path}: {msg}")]
    Io {
        /// File or directory.
        path: String,
        /// What went wrong.
        msg: String,
    },
    /// A manifest or option is not acceptable.
    #[error("{0}")]
    Invalid(String),
    /// A case's scene could not be built.
    #[error("case {id}: {msg}")]
    Scene {
        /// Case id.
        id: String,
        /// Why.
        msg: String,
    },
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> PaperError + '_ {
    move |e| PaperError::Io {
        path: path.display().to_string(),
        msg: e.to_string(),
    }
}

/// Specimen sizes of the matrix.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scale {
    /// The `-small` presets: D 6 x H 12 mm (hydrate-free, patchy) and D 4 x H 8 mm
    /// (distributed, dissociation; hydrate mass x10), every shear at I = 2e-3, fewer
    /// distributed runs at 0.1 and 0.5 MPa ([`distributed_sh`]).
    Small,
    /// The paper's D 10 x H 20 mm specimens (the full-size presets).
    Full,
}

impl Scale {
    /// `small` or `full`.
    pub fn name(self) -> &'static str {
        match self {
            Scale::Small => "small",
            Scale::Full => "full",
        }
    }

    /// Parse `small` or `full`.
    pub fn parse(s: &str) -> Result<Scale, PaperError> {
        match s {
            "small" => Ok(Scale::Small),
            "full" => Ok(Scale::Full),
            _ => Err(PaperError::Invalid(format!("--scale is {s:?}: allowed small or full"))),
        }
    }

    fn suffix(self) -> &'static str {
        match self {
            Scale::Small => "-small",
            Scale::Full => "",
        }
    }
}

/// Which part of the study a case belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Group {
    /// Hydrate-free, dense and loose, three stresses (CSL, porosities, E50 at Sh = 0).
    Free,
    /// Distributed hydrate (Figures 3, 4, 8, 11); Sh = 0 is the same specimen without it.
    Distributed,
    /// Patchy hydrate (Figures 5-8); Sh = 0 is the hydrate-free loose run.
    Patchy,
    /// Dissociation under CS, ZS, K0 (Figure 12).
    Dissociation,
}

/// Initial density of a specimen.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Density {
    /// n = 0.402 before consolidation (paper: 0.361 after 1 MPa).
    Dense,
    /// n = 0.532 before consolidation (paper: 0.393 after 1 MPa).
    Loose,
}

impl Density {
    /// `dense` or `loose`.
    pub fn name(self) -> &'static str {
        match self {
            Density::Dense => "dense",
            Density::Loose => "loose",
        }
    }
}

/// One run of the matrix.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Case {
    /// Unique name; the run directory is `runs/<id>`.
    pub id: String,
    /// Part of the study.
    pub group: Group,
    /// Initial density.
    pub density: Density,
    /// Effective confining stress sigma'o, Pa.
    pub confining: f64,
    /// Hydrate saturation asked for (fraction; 0 without hydrate).
    pub saturation: f64,
    /// Patchy clusters.
    pub clusters: Option<usize>,
    /// Seed of the specimen and of the hydrate placement.
    pub seed: u64,
    /// Dissociation boundary.
    pub boundary: Option<Boundary>,
    /// Deviatoric stress at which dissociation starts, Pa.
    pub deviatoric: Option<f64>,
    /// Whether the run writes VTK snapshots every [`CHAINS_VTK_EVERY`] series rows
    /// (Figure 9's force chains).
    pub chains: bool,
    /// The scene, canonical TOML.
    pub scene: String,
}

impl Case {
    /// The scene, parsed and validated.
    pub fn loaded(&self) -> Result<LoadedScene, PaperError> {
        let scene = scene::parse(&self.scene, &self.id).map_err(|e| PaperError::Scene {
            id: self.id.clone(),
            msg: e.to_string(),
        })?;
        Ok(LoadedScene {
            scene,
            base_dir: PathBuf::from("."),
            text: self.scene.clone(),
            source: None,
        })
    }

    /// SHA-256 of the scene (as `summary.json` records it).
    pub fn hash(&self) -> Result<String, PaperError> {
        Ok(crate::study::run::scene_hash(&self.loaded()?))
    }
}

/// The list of runs with the scale they were made for (`manifest.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// [`MANIFEST_VERSION`].
    pub version: u32,
    /// hydem version that wrote it.
    pub hydem: String,
    /// Specimen scale.
    pub scale: Scale,
    /// The reading of the paper the cases are run under (`hydem paper --reading`,
    /// docs/fidelity.md); none: the literal one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reading: Option<String>,
    /// The runs.
    pub cases: Vec<Case>,
}

impl Manifest {
    /// The manifest of `cases` at `scale` under `reading` (none: the literal one).
    pub fn new(scale: Scale, reading: Option<&str>, cases: Vec<Case>) -> Manifest {
        Manifest {
            version: MANIFEST_VERSION,
            hydem: env!("CARGO_PKG_VERSION").into(),
            scale,
            reading: reading.map(str::to_string),
            cases,
        }
    }

    /// Read `dir/manifest.json`.
    pub fn read(dir: &Path) -> Result<Manifest, PaperError> {
        let path = dir.join("manifest.json");
        let text = std::fs::read_to_string(&path).map_err(io_err(&path))?;
        let m: Manifest = serde_json::from_str(&text).map_err(|e| PaperError::Io {
            path: path.display().to_string(),
            msg: format!("not a hydem paper manifest: {e}"),
        })?;
        if m.version != MANIFEST_VERSION {
            return Err(PaperError::Invalid(format!(
                "{}: manifest version {} (this hydem reads {MANIFEST_VERSION})",
                path.display(),
                m.version
            )));
        }
        Ok(m)
    }

    /// Write `dir/manifest.json` and every case's scene as `dir/scenes/<id>.toml`.
    pub fn write(&self, dir: &Path) -> Result<(), PaperError> {
        let scenes = dir.join("scenes");
        std::fs::create_dir_all(&scenes).map_err(io_err(&scenes))?;
        for c in &self.cases {
            let p = scenes.join(format!("{}.toml", c.id));
            crate::atomic::write(&p, &c.scene).map_err(io_err(&p))?;
        }
        let path = dir.join("manifest.json");
        let text = serde_json::to_string_pretty(self).unwrap_or_default() + "\n";
        crate::atomic::write(&path, text).map_err(io_err(&path))
    }
}

fn preset_scene(name: &str) -> Result<Scene, PaperError> {
    let p = presets::find(name).ok_or_else(|| PaperError::Invalid(format!("no preset {name}")))?;
    scene::parse(p.toml, p.name).map_err(|e| PaperError::Invalid(e.to_string()))
}

fn stress_name(sigma: f64) -> &'static str {
    if sigma < 2e5 {
        "100kpa"
    } else if sigma < 7e5 {
        "500kpa"
    } else {
        "1mpa"
    }
}

/// The three confining stresses of the paper, Pa.
pub const STRESSES: [f64; 3] = [1e5, 5e5, 1e6];
/// Distributed hydrate saturations (0: the same specimen without hydrate).
pub const DISTRIBUTED_SH: [f64; 4] = [0.0, 0.05, 0.2, 0.5];
/// Patchy saturations of the CSL (15 clusters).
pub const PATCHY_SH: [f64; 3] = [0.0, 0.2, 0.5];
/// Cluster counts of Figure 7 (Sh = 20%, 1 MPa).
pub const CLUSTERS: [usize; 5] = [5, 10, 15, 20, 25];
/// Seeds of the patchy base case (Sh = 20%, 15 clusters, 1 MPa): cluster positions
/// matter in small specimens (paper [20]).
pub const PATCHY_SEEDS: [u64; 3] = [1, 2, 3];

fn finish(id: String, mut s: Scene) -> Result<(String, String), PaperError> {
    s.name = Some(id.clone());
    let text = s.to_toml();
    scene::parse(&text, &id).map_err(|e| PaperError::Scene {
        id: id.clone(),
        msg: e.to_string(),
    })?;
    Ok((id, text))
}

/// The hydrate-free specimen of `density` at `sigma` with the triaxial settings of
/// `base` (geometry, rate, servo): the porosity and consolidation friction of the
/// hydrate-free preset of that density.
fn with_density(mut s: Scene, density: Density, scale: Scale, sigma: f64) -> Result<Scene, PaperError> {
    let free = preset_scene(&format!("{}-1mpa{}", density.name(), scale.suffix()))?;
    let (ft, t) = (free.triaxial.as_ref(), s.triaxial.as_mut());
    let (Some(ft), Some(t)) = (ft, t) else {
        return Err(PaperError::Invalid("a paper preset without [triaxial]".into()));
    };
    t.porosity = ft.porosity;
    t.count = ft.count;
    t.consolidation_friction = ft.consolidation_friction;
    t.confining = sigma;
    Ok(s)
}

/// Inertial number of every small-scale shear (the small distributed and dissociation
/// presets' value; twice the full-size one): the small matrix shears at one rate.
pub const SMALL_INERTIAL_NUMBER: f64 = 2e-3;

fn small_rate(s: &mut Scene, scale: Scale) {
    if let (Scale::Small, Some(t)) = (scale, s.triaxial.as_mut()) {
        t.inertial_number = Some(SMALL_INERTIAL_NUMBER);
        t.strain_rate = None;
    }
}

/// Distributed saturations run at `sigma`: all of [`DISTRIBUTED_SH`] at full scale; at
/// small scale all at 1 MPa and Sh = 0, 20% at 0.1 and 0.5 MPa (the shear rate at a
/// fixed inertial number falls as sqrt(sigma'o), and Sh = 50% costs ten minutes at
/// 1 MPa already: the CSL by Sh is then fitted for Sh = 0 and 20% only).
pub fn distributed_sh(scale: Scale, sigma: f64) -> Vec<f64> {
    match scale {
        Scale::Small if sigma < 1e6 => vec![0.0, 0.2],
        _ => DISTRIBUTED_SH.to_vec(),
    }
}

/// The matrix of the study at `scale` (see the module documentation and docs/paper.md).
pub fn matrix(scale: Scale) -> Result<Vec<Case>, PaperError> {
    let sfx = scale.suffix();
    let mut cases = Vec::new();
    let mut push = |group,
                    density,
                    confining,
                    saturation,
                    clusters,
                    seed,
                    dis: Option<(Boundary, f64)>,
                    chains,
                    built: (String, String)| {
        cases.push(Case {
            id: built.0,
            group,
            density,
            confining,
            saturation,
            clusters,
            seed,
            boundary: dis.map(|d| d.0),
            deviatoric: dis.map(|d| d.1),
            chains,
            scene: built.1,
        });
    };
    // Hydrate-free: the presets themselves (their own names, so `hydem run PRESET`
    // gives the same run).
    for density in [Density::Dense, Density::Loose] {
        for sigma in STRESSES {
            let name = format!("{}-{}{sfx}", density.name(), stress_name(sigma));
            let mut s = preset_scene(&name)?;
            small_rate(&mut s, scale);
            let text = s.to_toml();
            let chains = density == Density::Loose && sigma == 1e6;
            push(
                Group::Free,
                density,
                sigma,
                0.0,
                None,
                1,
                None,
                chains,
                (format!("free-{name}"), text),
            );
        }
    }
    // Distributed: the distributed preset's specimen and settings at each density and
    // stress; Sh = 0 without the [hydrate] table.
    let dist = preset_scene(&format!("hydrate-dist-sh20{sfx}"))?;
    for density in [Density::Dense, Density::Loose] {
        for sigma in STRESSES {
            for sh in distributed_sh(scale, sigma) {
                let mut s = with_density(dist.clone(), density, scale, sigma)?;
                match (&mut s.hydrate, sh > 0.0) {
                    (Some(h), true) => h.saturation = sh,
                    _ => s.hydrate = None,
                }
                let id = format!(
                    "dist-{}-{}-sh{:02}{sfx}",
                    density.name(),
                    stress_name(sigma),
                    (sh * 100.0).round() as u32
                );
                let chains = density == Density::Loose && sigma == 1e6 && sh == 0.2;
                push(
                    Group::Distributed,
                    density,
                    sigma,
                    sh,
                    None,
                    1,
                    None,
                    chains,
                    finish(id, s)?,
                );
            }
        }
    }
    // Patchy: loose, 15 clusters at Sh = 20, 50% and three stresses (Sh = 0: the
    // hydrate-free loose runs); Sh = 20% at 1 MPa with 5..25 clusters; seeds of the
    // base case.
    let patchy = preset_scene(&format!("hydrate-patchy-sh20-c15{sfx}"))?;
    let patchy_case = |sigma: f64, sh: f64, clusters: usize, seed: u64| -> Result<(String, String), PaperError> {
        let mut s = with_density(patchy.clone(), Density::Loose, scale, sigma)?;
        small_rate(&mut s, scale);
        if let Some(h) = s.hydrate.as_mut() {
            h.saturation = sh;
            h.clusters = Some(clusters);
            h.seed = seed;
            h.habit = Habit::Patchy;
        }
        let mut id = format!(
            "patchy-{}-sh{:02}-c{clusters:02}",
            stress_name(sigma),
            (sh * 100.0).round() as u32
        );
        if seed != 1 {
            id.push_str(&format!("-seed{seed}"));
        }
        finish(id + sfx, s)
    };
    let mut patchy_list = Vec::new();
    for sigma in STRESSES {
        for sh in PATCHY_SH.into_iter().filter(|&sh| sh > 0.0) {
            patchy_list.push((sigma, sh, 15, 1));
        }
    }
    for c in CLUSTERS.into_iter().filter(|&c| c != 15) {
        patchy_list.push((1e6, 0.2, c, 1));
    }
    for seed in PATCHY_SEEDS.into_iter().filter(|&s| s != 1) {
        patchy_list.push((1e6, 0.2, 15, seed));
    }
    for (sigma, sh, c, seed) in patchy_list {
        let chains = sigma == 1e6 && sh == 0.2 && c == 15 && seed == 1;
        let built = patchy_case(sigma, sh, c, seed)?;
        push(
            Group::Patchy,
            Density::Loose,
            sigma,
            sh,
            Some(c),
            seed,
            None,
            chains,
            built,
        );
    }
    // Dissociation: the presets (distributed Sh = 20%, loose, 1 MPa).
    for b in ["cs", "zs", "k0"] {
        for level in ["low", "high"] {
            let name = format!("dissociation-{b}-{level}{sfx}");
            let s = preset_scene(&name)?;
            let d = s
                .dissociation
                .as_ref()
                .map(|d| (d.boundary, d.deviatoric))
                .ok_or_else(|| PaperError::Invalid(format!("preset {name} has no [dissociation]")))?;
            let sh = s.hydrate.as_ref().map_or(0.0, |h| h.saturation);
            let text = s.to_toml();
            push(
                Group::Dissociation,
                Density::Loose,
                1e6,
                sh,
                None,
                1,
                Some(d),
                false,
                (name, text),
            );
        }
    }
    Ok(cases)
}

/// The cases whose id contains one of the comma-separated `only` patterns (all when
/// `only` is empty). An empty selection is an error naming the patterns.
pub fn select(cases: Vec<Case>, only: &str) -> Result<Vec<Case>, PaperError> {
    let pats: Vec<&str> = only.split(',').map(str::trim).filter(|p| !p.is_empty()).collect();
    if pats.is_empty() {
        return Ok(cases);
    }
    let n = cases.len();
    let kept: Vec<Case> = cases
        .into_iter()
        .filter(|c| pats.iter().any(|p| c.id.contains(p)))
        .collect();
    if kept.is_empty() {
        return Err(PaperError::Invalid(format!(
            "--only {only:?} matches none of the {n} cases (`hydem paper --list` names them)"
        )));
    }
    Ok(kept)
}

/// What became of one case.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Outcome {
    /// Finished before this call (same scene hash): not run again.
    Skipped,
    /// Run (or resumed) to the end now, in this many seconds.
    Ran(f64),
    /// Failed: why.
    Failed(String),
}

/// Whether `dir` holds a finished run of the scene with `hash`.
pub fn finished(dir: &Path, hash: &str) -> bool {
    crate::harness::compare::finished(dir, hash)
}

/// Run one case into `runs_dir/<id>` unless finished; resumes a checkpoint of the
/// same scene, else starts afresh (removing what an earlier, other scene left).
pub fn run_case(case: &Case, runs_dir: &Path) -> Outcome {
    let go = || -> Result<Outcome, String> {
        let loaded = case.loaded().map_err(|e| e.to_string())?;
        let hash = crate::study::run::scene_hash(&loaded);
        let dir = runs_dir.join(&case.id);
        if finished(&dir, &hash) {
            return Ok(Outcome::Skipped);
        }
        let t0 = std::time::Instant::now();
        let resumable = crate::study::run::checkpoint::read(&dir, crate::study::run::checkpoint::FILE)
            .is_ok_and(|c| c.scene_hash == hash);
        if resumable {
            crate::study::run::resume(&dir, 1, true).map_err(|e| e.to_string())?;
        } else {
            // Only what a run wrote goes; a file of the user's stays.
            crate::study::run::outdir::clear_outputs(&dir).map_err(|e| e.to_string())?;
            let opts = RunOptions {
                out_dir: dir.clone(),
                threads: 1,
                quiet: true,
                vtk_every: case.chains.then_some(CHAINS_VTK_EVERY),
                prepared: None,
                checkpoint_every: Some(CHECKPOINT_EVERY),
                replace: true,
                force: false,
                stop_after_hydrate: false,
            };
            crate::study::run::run_triaxial(&loaded, &opts).map_err(|e: RunError| e.to_string())?;
        }
        Ok(Outcome::Ran(t0.elapsed().as_secs_f64()))
    };
    go().unwrap_or_else(Outcome::Failed)
}

/// Write the manifest of `cases` into `out` (refusing a directory that holds another
/// scale's matrix) and run every case not finished, `jobs` at a time, one thread
/// each; `log` gets one line per case. Returns the outcomes in case order. `reading`
/// names the reading the cases were made under (a directory holds one reading's runs).
pub fn run(
    scale: Scale,
    reading: Option<&str>,
    cases: &[Case],
    out: &Path,
    jobs: usize,
    log: &(dyn Fn(&str) + Sync),
) -> Result<Vec<Outcome>, PaperError> {
    let merged = merge_manifest(scale, reading, cases, out)?;
    merged.write(out)?;
    let runs = out.join("runs");
    std::fs::create_dir_all(&runs).map_err(io_err(&runs))?;
    let total = cases.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    Ok(crate::harness::compare::parallel(cases.iter().collect(), jobs, |c| {
        let o = run_case(c, &runs);
        let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        let what = match &o {
            Outcome::Skipped => "finished before, skipped".to_string(),
            Outcome::Ran(s) => format!("done in {s:.0} s"),
            Outcome::Failed(why) => format!("FAILED: {why}"),
        };
        log(&format!("[{k}/{total}] {}: {what}", c.id));
        o
    }))
}

/// The manifest of `out` with `cases` added (same ids replaced), or a new one; a
/// directory of another scale or reading is refused.
fn merge_manifest(scale: Scale, reading: Option<&str>, cases: &[Case], out: &Path) -> Result<Manifest, PaperError> {
    let mut m = if out.join("manifest.json").exists() {
        let m = Manifest::read(out)?;
        if m.scale != scale {
            return Err(PaperError::Invalid(format!(
                "{} holds a --scale {} matrix: use another directory for --scale {}",
                out.display(),
                m.scale.name(),
                scale.name()
            )));
        }
        if m.reading.as_deref() != reading {
            let name = |r: Option<&str>| r.map_or("the literal reading".to_string(), |r| format!("--reading {r}"));
            return Err(PaperError::Invalid(format!(
                "{} holds runs of {}: use another directory for {}",
                out.display(),
                name(m.reading.as_deref()),
                name(reading)
            )));
        }
        m
    } else {
        Manifest::new(scale, reading, Vec::new())
    };
    for c in cases {
        match m.cases.iter_mut().find(|x| x.id == c.id) {
            Some(x) => *x = c.clone(),
            None => m.cases.push(c.clone()),
        }
    }
    Ok(m)
}

/// Write a Slurm job array for `cases` into `dir`: the manifest, the scenes and
/// `paper.sbatch` (task k runs case k of `cases.txt` with `hydem run`, skipping a
/// finished one). `hydem` is the binary the tasks call (an absolute path or a name
/// on the nodes' PATH). Returns the files written.
pub fn emit_slurm(
    scale: Scale,
    reading: Option<&str>,
    cases: &[Case],
    dir: &Path,
    hydem: &str,
) -> Result<Vec<PathBuf>, PaperError> {
    let m = merge_manifest(scale, reading, cases, dir)?;
    m.write(dir)?;
    let list = dir.join("cases.txt");
    let mut text = String::new();
    for c in &m.cases {
        text.push_str(&format!("{} {}\n", c.id, if c.chains { "chains" } else { "-" }));
    }
    crate::atomic::write(&list, text).map_err(io_err(&list))?;
    let n = m.cases.len();
    let script = format!(
        "#!/bin/bash\n\
         # hydem paper --scale {scale}: {n} independent triaxial runs as one Slurm job array.\n\
         # Submit from this directory: sbatch paper.sbatch. Then gather: hydem paper collect DIR\n\
         # (DIR = this directory, or add --from with the run directories of other machines).\n\
         #SBATCH --job-name=hydem-paper\n\
         #SBATCH --array=0-{last}\n\
         #SBATCH --cpus-per-task=1\n\
         #SBATCH --mem=2G\n\
         #SBATCH --time={hours}:00:00\n\
         #SBATCH --output=logs/%x-%A_%a.out\n\
         set -euo pipefail\n\
         cd \"${{SLURM_SUBMIT_DIR:-$(dirname \"$0\")}}\"\n\
         mkdir -p logs runs\n\
         read -r id chains < <(sed -n \"$((SLURM_ARRAY_TASK_ID + 1))p\" cases.txt)\n\
         if [ -f \"runs/$id/summary.json\" ]; then echo \"$id: finished before\"; exit 0; fi\n\
         extra=()\n\
         [ \"$chains\" = chains ] && extra=(--vtk-every {vtk})\n\
         if [ -f \"runs/$id/{ck}\" ]; then\n  \
           exec \"{hydem}\" resume \"runs/$id\" -j 1 -q\n\
         fi\n\
         exec \"{hydem}\" run \"scenes/$id.toml\" -o \"runs/$id\" -j 1 -q --checkpoint-every {every} ${{extra[@]+\"${{extra[@]}}\"}}\n",
        scale = scale.name(),
        last = n.saturating_sub(1),
        hours = match scale {
            Scale::Small => 2,
            Scale::Full => 48,
        },
        ck = crate::study::run::checkpoint::FILE,
        every = CHECKPOINT_EVERY,
        vtk = CHAINS_VTK_EVERY,
    );
    let sb = dir.join("paper.sbatch");
    crate::atomic::write(&sb, script).map_err(io_err(&sb))?;
    Ok(vec![dir.join("manifest.json"), list, sb])
}

/// Copy into `dir/runs` the finished runs of `dir`'s manifest found in `from` (each a
/// directory holding `<id>/` run directories, or a `runs/` of them), when `dir` has no
/// finished run of that case yet; a run counts only with its case's scene hash.
/// Returns (case id, source) of each run copied.
pub fn gather(dir: &Path, from: &[PathBuf]) -> Result<Vec<(String, PathBuf)>, PaperError> {
    let m = Manifest::read(dir)?;
    let runs = dir.join("runs");
    std::fs::create_dir_all(&runs).map_err(io_err(&runs))?;
    let mut copied = Vec::new();
    for c in &m.cases {
        let hash = c.hash()?;
        if finished(&runs.join(&c.id), &hash) {
            continue;
        }
        let found = from
            .iter()
            .flat_map(|f| [f.join(&c.id), f.join("runs").join(&c.id)])
            .find(|d| finished(d, &hash));
        if let Some(src) = found {
            let dst = runs.join(&c.id);
            // An unfinished run: its outputs go, a user's file stays (never overwritten).
            crate::study::run::outdir::clear_outputs(&dst).map_err(|e| PaperError::Io {
                path: dst.display().to_string(),
                msg: e.to_string(),
            })?;
            copy_dir(&src, &dst)?;
            copied.push((c.id.clone(), src));
        }
    }
    Ok(copied)
}

fn copy_dir(src: &Path, dst: &Path) -> Result<(), PaperError> {
    std::fs::create_dir_all(dst).map_err(io_err(dst))?;
    for entry in std::fs::read_dir(src).map_err(io_err(src))? {
        let entry = entry.map_err(io_err(src))?;
        let to = dst.join(entry.file_name());
        if entry.file_type().map_err(io_err(src))?.is_dir() {
            copy_dir(&entry.path(), &to)?;
        } else if to.exists() {
            return Err(PaperError::Io {
                path: to.display().to_string(),
                msg: format!(
                    "exists and hydem did not write it; move it away to gather {}",
                    entry.path().display()
                ),
            });
        } else {
            std::fs::copy(entry.path(), &to).map_err(io_err(&to))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_small_matrix_has_every_part_of_the_study_and_unique_valid_scenes() {
        let cases = matrix(Scale::Small).unwrap();
        let count = |g: Group| cases.iter().filter(|c| c.group == g).count();
        assert_eq!(count(Group::Free), 6);
        assert_eq!(count(Group::Distributed), 2 * (4 + 2 + 2));
        assert_eq!(
            matrix(Scale::Full)
                .unwrap()
                .iter()
                .filter(|c| c.group == Group::Distributed)
                .count(),
            24
        );
        assert_eq!(count(Group::Patchy), 6 + 4 + 2);
        assert_eq!(count(Group::Dissociation), 6);
        let mut ids: Vec<&str> = cases.iter().map(|c| c.id.as_str()).collect();
        ids.sort();
        ids.dedup();
        assert_eq!(ids.len(), cases.len(), "ids are unique");
        for c in &cases {
            let l = c.loaded().unwrap();
            let t = l.scene.triaxial.as_ref().unwrap();
            assert_eq!(t.confining, c.confining, "{}", c.id);
            let sh = l.scene.hydrate.as_ref().map_or(0.0, |h| h.saturation);
            assert_eq!(sh, c.saturation, "{}", c.id);
            let expect_n = if c.density == Density::Dense { 0.402 } else { 0.532 };
            assert_eq!(t.porosity, Some(expect_n), "{}", c.id);
        }
        // At full scale the hydrate-free cases are the presets, so `hydem run PRESET` is
        // the same run (at small scale their shear rate is the small matrix's).
        let full = matrix(Scale::Full).unwrap();
        let free = full.iter().find(|c| c.id == "free-dense-1mpa").unwrap();
        let p = presets::find("dense-1mpa").unwrap();
        let preset = LoadedScene {
            scene: scene::parse(p.toml, p.name).unwrap(),
            base_dir: ".".into(),
            text: p.toml.into(),
            source: None,
        };
        assert_eq!(free.hash().unwrap(), crate::study::run::scene_hash(&preset));
        assert_eq!(cases.iter().filter(|c| c.chains).count(), 3, "Figure 9: three runs");
    }

    #[test]
    fn select_keeps_matching_ids_and_names_an_empty_selection() {
        let cases = matrix(Scale::Full).unwrap();
        let n = cases.len();
        assert_eq!(select(cases.clone(), "").unwrap().len(), n);
        let free = select(cases.clone(), "free-").unwrap();
        assert_eq!(free.len(), 6);
        assert!(free.iter().all(|c| c.group == Group::Free));
        let err = select(cases, "nothing-like-this").unwrap_err().to_string();
        assert!(err.contains("--only") && err.contains("nothing-like-this"), "{err}");
    }

    #[test]
    fn scale_parse_names_the_allowed_values() {
        assert_eq!(Scale::parse("full").unwrap(), Scale::Full);
        let e = Scale::parse("huge").unwrap_err().to_string();
        assert!(e.contains("--scale") && e.contains("small or full"), "{e}");
    }
}
