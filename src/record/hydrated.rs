//! The hydrated start point (`hydrated.json`): a consolidated specimen with its
//! hydrate placed and bonded, at rest, as `hydem run --stop-after hydrate` leaves it.
//! Every code starts its shear from it (`hydem run --prepared DIR`, the YADE deck):
//! the same particles, materials and masses, the same bonded pairs, the same walls.
//!
//! The bonds are written as they were made (unloaded, with their parameters and the
//! distance between the centres at creation). A run from the file makes its bonds on
//! the same pairs with the parameters of its own scene's `[hydrate.bond]` (the same
//! rule that made them), so a variant scene (another strength) starts from the same
//! specimen; the file's parameters are the record of the specimen as made.

use crate::solver::bond::{section, BondLaw, BondSpec};
use crate::solver::engine::World;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// File name of the hydrated start point in a run directory.
pub const FILE: &str = "hydrated.json";
/// Format tag (`format` key).
pub const FORMAT: &str = "hydem-hydrated-1";

/// One particle of the start point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StartParticle {
    /// Stable id in the run that made the file.
    pub id: u32,
    /// Centre, m.
    pub pos: [f64; 3],
    /// Radius, m.
    pub radius: f64,
    /// Mass, kg (hydrate: with its `density_scale`).
    pub mass: f64,
    /// Material name (of the scene's `[[materials]]`).
    pub material: String,
}

/// One bond of the start point, between two particles of the file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StartBond {
    /// Index of particle A in `particles`.
    pub a: usize,
    /// Index of particle B in `particles`.
    pub b: usize,
    /// Its law and parameters as made (per-area stiffnesses Pa/m, strengths Pa).
    pub spec: BondSpec,
    /// Bond area `pi (lambda min(rA, rB))^2`, m^2.
    pub area: f64,
    /// Whole-bond stiffnesses `kn A`, `ks A`, N/m.
    pub stiffness: [f64; 2],
    /// Strengths as forces `sigma_c A`, `tau_c A`, N (YADE's normalAdhesion,
    /// shearAdhesion).
    pub strength: [f64; 2],
    /// Distance between the centres at creation, m (unloaded there).
    pub distance: f64,
}

/// The walls of the start point (the protocol's: platens at `bottom` and `top`, a
/// cylinder of `radius` about the z axis).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StartWalls {
    /// Bottom platen, m.
    pub bottom: f64,
    /// Top platen, m.
    pub top: f64,
    /// Cylinder radius, m.
    pub radius: f64,
}

/// `hydrated.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct HydratedStart {
    /// [`FORMAT`].
    pub format: String,
    /// Scene name and hash of the run that made it.
    pub scene: String,
    /// SHA-256 of that scene.
    pub scene_hash: String,
    /// Time step of that run once the hydrate was bonded, s.
    pub dt: f64,
    /// Walls.
    pub walls: StartWalls,
    /// The servo's error sums (top platen, cylinder), Pa, as the hydrate stage left them.
    pub servo_sums: [f64; 2],
    /// Material of the hydrate particles (distributed), if any.
    pub hydrate_material: Option<String>,
    /// Particles, in id order.
    pub particles: Vec<StartParticle>,
    /// Bonds.
    pub bonds: Vec<StartBond>,
    /// Patchy hydrate: the clusters, as indices into `particles`.
    pub clusters: Vec<Vec<usize>>,
    /// What the placement did (as in `summary.json`).
    pub hydrate: crate::record::summary::HydrateSummary,
}

impl HydratedStart {
    /// The start point of `w` (bonds just made, so unloaded; velocities are not
    /// recorded: the specimen starts at rest). `clusters` are stable ids.
    #[allow(clippy::too_many_arguments)]
    pub fn capture(
        w: &World,
        scene: &str,
        scene_hash: &str,
        walls: StartWalls,
        servo_sums: [f64; 2],
        clusters: &[Vec<u32>],
        hydrate: crate::record::summary::HydrateSummary,
    ) -> HydratedStart {
        let p = &w.particles;
        let mut order: Vec<usize> = (0..p.len()).collect();
        order.sort_by_key(|&s| p.id[s]);
        let mut index_of_slot = vec![0usize; p.len()];
        let mut index_of_id = std::collections::HashMap::new();
        for (k, &s) in order.iter().enumerate() {
            index_of_slot[s] = k;
            index_of_id.insert(p.id[s], k);
        }
        let particles = order
            .iter()
            .map(|&s| StartParticle {
                id: p.id[s],
                pos: [p.pos[s].x, p.pos[s].y, p.pos[s].z],
                radius: p.radius[s],
                mass: p.mass[s],
                material: w.materials[p.material[s] as usize].name.clone(),
            })
            .collect();
        let b = &w.bonds;
        let bonds = (0..b.len())
            .filter(|&k| b.intact[k])
            .map(|k| {
                let (sa, sb) = (b.a[k] as usize, b.b[k] as usize);
                let (ia, ib) = (index_of_slot[sa], index_of_slot[sb]);
                let (a, b_, sa, sb) = if ia < ib { (ia, ib, sa, sb) } else { (ib, ia, sb, sa) };
                StartBond::of(
                    b.spec[k],
                    a,
                    b_,
                    p.radius[sa],
                    p.radius[sb],
                    (p.pos[sb] - p.pos[sa]).norm(),
                )
            })
            .collect();
        let clusters = clusters
            .iter()
            .map(|c| c.iter().filter_map(|id| index_of_id.get(id).copied()).collect())
            .collect();
        HydratedStart {
            format: FORMAT.into(),
            scene: scene.into(),
            scene_hash: scene_hash.into(),
            dt: w.dt,
            walls,
            servo_sums,
            hydrate_material: w.hydrate_material.map(|m| w.materials[m as usize].name.clone()),
            particles,
            bonds,
            clusters,
            hydrate,
        }
    }

    /// Write it into `dir` as [`FILE`].
    pub fn write(&self, dir: &Path) -> std::io::Result<()> {
        let text = serde_json::to_string(self).map_err(std::io::Error::other)?;
        crate::atomic::write(dir.join(FILE), text + "\n")
    }

    /// Whether `dir` holds a start point.
    pub fn present(dir: &Path) -> bool {
        dir.join(FILE).is_file()
    }

    /// Read and check [`FILE`] in `dir`: particles with finite centres and positive
    /// radii and masses, bonds between distinct particles of the file, walls that
    /// enclose a specimen.
    pub fn read(dir: &Path) -> Result<HydratedStart, String> {
        let path = dir.join(FILE);
        let text = std::fs::read_to_string(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let h: HydratedStart = serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        let at = |what: String| format!("{}: {what}", path.display());
        if h.format != FORMAT {
            return Err(at(format!("format {:?}, expected {FORMAT:?}", h.format)));
        }
        let w = h.walls;
        if !(w.top > w.bottom && w.radius > 0.0 && w.top.is_finite() && w.bottom.is_finite() && w.radius.is_finite()) {
            return Err(at(format!(
                "walls bottom {} m, top {} m, radius {} m: need top > bottom and a positive finite radius",
                w.bottom, w.top, w.radius
            )));
        }
        for (k, p) in h.particles.iter().enumerate() {
            if !(p.pos.iter().all(|x| x.is_finite()) && p.radius > 0.0 && p.radius.is_finite() && p.mass > 0.0) {
                return Err(at(format!(
                    "particles[{k}]: centre {:?} m, radius {} m, mass {} kg: need a finite centre and a positive \
                     radius and mass",
                    p.pos, p.radius, p.mass
                )));
            }
        }
        let n = h.particles.len();
        for (k, b) in h.bonds.iter().enumerate() {
            if b.a >= n || b.b >= n || b.a == b.b {
                return Err(at(format!(
                    "bonds[{k}]: particles {} and {}: need two distinct indices below {n}",
                    b.a, b.b
                )));
            }
        }
        for (c, members) in h.clusters.iter().enumerate() {
            if let Some(&bad) = members.iter().find(|&&i| i >= n) {
                return Err(at(format!("clusters[{c}]: particle {bad}: need an index below {n}")));
            }
        }
        Ok(h)
    }
}

impl StartBond {
    /// The bond `spec` between particles `a`, `b` of radii `ra`, `rb` at centre
    /// distance `distance`.
    pub fn of(spec: BondSpec, a: usize, b: usize, ra: f64, rb: f64, distance: f64) -> StartBond {
        let (_, area, _, _) = section(&spec, ra, rb);
        StartBond {
            a,
            b,
            spec,
            area,
            stiffness: [spec.kn * area, spec.ks * area],
            strength: [spec.sigma_c * area, spec.tau_c * area],
            distance,
        }
    }

    /// Whether the law is the force-only cohesive bond.
    pub fn cohesive(&self) -> bool {
        self.spec.law == BondLaw::Cohesive
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn start() -> HydratedStart {
        let p = |id: u32, x: f64| StartParticle {
            id,
            pos: [x, 0.0, 1e-3],
            radius: 1e-4,
            mass: 1e-8,
            material: "sand".into(),
        };
        let spec = BondSpec {
            law: BondLaw::Cohesive,
            kn: 1e12,
            ks: 1e12,
            lambda: 1.0,
            sigma_c: 1e6,
            tau_c: 1e6,
        };
        HydratedStart {
            format: FORMAT.into(),
            scene: "s".into(),
            scene_hash: "h".into(),
            dt: 1e-8,
            walls: StartWalls {
                bottom: 0.0,
                top: 2e-3,
                radius: 1e-3,
            },
            servo_sums: [0.0; 2],
            hydrate_material: None,
            particles: vec![p(0, 0.0), p(1, 2e-4)],
            bonds: vec![StartBond::of(spec, 0, 1, 1e-4, 1e-4, 2e-4)],
            clusters: vec![vec![0, 1]],
            hydrate: Default::default(),
        }
    }

    #[test]
    fn a_start_point_reads_back_and_its_bond_forces_are_its_strengths_times_the_area() {
        let dir = crate::testdir::tempdir().unwrap();
        let s = start();
        let b = &s.bonds[0];
        let area = std::f64::consts::PI * 1e-8;
        assert!((b.area / area - 1.0).abs() < 1e-12);
        assert!(
            (b.strength[0] / (1e6 * area) - 1.0).abs() < 1e-12 && (b.stiffness[1] / (1e12 * area) - 1.0).abs() < 1e-12
        );
        s.write(dir.path()).unwrap();
        let back = HydratedStart::read(dir.path()).unwrap();
        assert_eq!(back.particles, s.particles);
        assert_eq!(back.bonds, s.bonds);
    }

    #[test]
    fn a_damaged_start_point_is_refused_naming_the_entry() {
        let dir = crate::testdir::tempdir().unwrap();
        type Damage = fn(&mut HydratedStart);
        let cases: [(Damage, &str); 4] = [
            (|s| s.bonds[0].b = 7, "bonds[0]"),
            (|s| s.particles[1].radius = -1.0, "particles[1]"),
            (|s| s.walls.top = -1.0, "walls"),
            (|s| s.format = "other".into(), "format"),
        ];
        for (damage, what) in cases {
            let mut s = start();
            damage(&mut s);
            s.write(dir.path()).unwrap();
            let err = HydratedStart::read(dir.path()).unwrap_err();
            assert!(err.contains(what), "{what}: {err}");
        }
    }
}
