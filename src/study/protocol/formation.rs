//! How distributed hydrate forms in a consolidated skeleton, and what a formation did
//! to the specimen (`hydrate.formation`, issue 36).
//!
//! `no_load` places the hydrate without touching the skeleton: grains and walls stay
//! where consolidation left them while only the hydrate is placed and moved.
//! 1. Random sequential placement at full size where a particle fits (clear of the
//!    grains, the walls and the hydrate placed so far), until [`FIT_TRIES`] misses in a
//!    row.
//! 2. The rest start small where they fit and grow by hard-sphere moves: in each sweep
//!    every hydrate particle tries a random move (accepted when it overlaps nothing at
//!    its radius), then a growing one takes half of its remaining clearance, or its full
//!    size when the clearance allows it. The sweeps end when all are full size, after
//!    [`SWEEPS`], or when no radius grew for [`STALL`] sweeps.
//! 3. Those that did not reach full size are dropped: every hydrate particle has the
//!    scene's diameter, and the saturation reached is reported against the one asked.
//!
//! No placed particle overlaps anything, so the skeleton's contact forces are those of
//! the consolidated specimen when the hydrate is bonded.

use super::hydrate::Grid;
use crate::record::summary::FormationState;
use crate::solver::engine::ContactRecord;
use crate::solver::engine::World;
use crate::solver::rng::Rng;
use crate::V3;

/// Misses in a row after which random placement at full size gives way to growth.
pub const FIT_TRIES: u32 = 1000;
/// Most hard-sphere sweeps of the no-load placement.
pub const SWEEPS: u32 = 2000;
/// Sweeps without any radius growing after which the no-load placement stops.
pub const STALL: u32 = 40;

/// The specimen's walls: bottom `z0`, `height` and cylinder `radius` about the z axis, m.
#[derive(Clone, Copy, Debug)]
pub struct Walls {
    pub z0: f64,
    pub height: f64,
    pub radius: f64,
}

impl Walls {
    /// Distance from `x` to the nearest wall, m (negative outside).
    fn clearance(&self, x: &V3) -> f64 {
        let rr = (x.x * x.x + x.y * x.y).sqrt();
        (self.radius - rr).min(x.z - self.z0).min(self.z0 + self.height - x.z)
    }
    /// A uniform random point at least `r` inside the walls.
    fn sample(&self, r: f64, rng: &mut Rng) -> V3 {
        let rr = (self.radius - r) * rng.uniform().sqrt();
        let th = 2.0 * std::f64::consts::PI * rng.uniform();
        V3::new(rr * th.cos(), rr * th.sin(), self.z0 + rng.range(r, self.height - r))
    }
}

/// The fixed skeleton: grain positions and radii (m) in a grid.
pub struct Skeleton<'a> {
    pub pos: &'a [V3],
    pub radius: &'a [f64],
    pub grid: &'a Grid,
    /// Largest grain radius, m.
    pub rmax: f64,
    pub walls: Walls,
}

/// Hydrate particles being placed: positions, radii (m), and their grid.
struct Hydrate {
    pos: Vec<V3>,
    radius: Vec<f64>,
    grid: Grid,
    full: f64,
}

impl Skeleton<'_> {
    /// Distance from `x` to the nearest surface of grains, walls and hydrate (other than
    /// `skip`), m; at most `cap` (the search reaches that far only).
    fn clearance(&self, x: &V3, h: &Hydrate, skip: usize, cap: f64, near: &mut Vec<u32>) -> f64 {
        let mut c = self.walls.clearance(x).min(cap);
        self.grid.near(x, cap + self.rmax, near);
        for &j in near.iter() {
            let j = j as usize;
            c = c.min((self.pos[j] - x).norm() - self.radius[j]);
        }
        h.grid.near(x, cap + h.full, near);
        for &j in near.iter() {
            let j = j as usize;
            if j != skip {
                c = c.min((h.pos[j] - x).norm() - h.radius[j]);
            }
        }
        c
    }
}

/// What the no-load placement did.
pub struct Placement {
    /// Centres of the hydrate particles, all of the full radius, m.
    pub pos: Vec<V3>,
    /// Hard-sphere sweeps run.
    pub sweeps: u32,
}

/// Place up to `count` hydrate particles of radius `full` (m) into the fixed skeleton
/// `s`, the growing ones starting at `small` (m); see the module doc. `report` hears,
/// after each phase and each sweep, the share of `count` at full size and a detail.
pub fn into_fixed_skeleton(
    s: &Skeleton,
    count: usize,
    full: f64,
    small: f64,
    rng: &mut Rng,
    report: &mut dyn FnMut(f64, &str),
) -> Placement {
    let mut h = Hydrate {
        pos: Vec::with_capacity(count),
        radius: Vec::with_capacity(count),
        grid: Grid::new(2.0 * full),
        full,
    };
    let mut near = Vec::new();
    let add = |h: &mut Hydrate, x: V3, r: f64| {
        h.grid.insert(&x, h.pos.len() as u32);
        h.pos.push(x);
        h.radius.push(r);
    };
    // 1. Random sequential placement at full size.
    let mut misses = 0;
    while h.pos.len() < count && misses < FIT_TRIES {
        let x = s.walls.sample(full, rng);
        if s.clearance(&x, &h, usize::MAX, full, &mut near) >= full {
            add(&mut h, x, full);
            misses = 0;
        } else {
            misses += 1;
        }
    }
    let at_full = h.pos.len();
    report(
        at_full as f64 / count.max(1) as f64,
        &format!("{at_full} of {count} placed at full size"),
    );
    // 2. The rest start small and grow by hard-sphere moves.
    misses = 0;
    while h.pos.len() < count && misses < FIT_TRIES {
        let x = s.walls.sample(small, rng);
        if s.clearance(&x, &h, usize::MAX, small, &mut near) >= small {
            add(&mut h, x, small);
            misses = 0;
        } else {
            misses += 1;
        }
    }
    let step = 0.25 * full;
    let (mut sweeps, mut idle) = (0, 0);
    while sweeps < SWEEPS && idle < STALL && h.radius.iter().any(|&r| r < full) {
        sweeps += 1;
        let mut grew = false;
        for k in 0..h.pos.len() {
            let x = h.pos[k];
            let trial = x + rng.unit_vector() * (step * rng.uniform().cbrt());
            if s.clearance(&trial, &h, k, h.radius[k], &mut near) >= h.radius[k] {
                h.grid.remove(&x, k as u32);
                h.grid.insert(&trial, k as u32);
                h.pos[k] = trial;
            }
            let r = h.radius[k];
            if r < full {
                let c = s.clearance(&h.pos[k], &h, k, full, &mut near);
                let next = if c >= full { full } else { r + 0.5 * (c - r) };
                if next > r * (1.0 + 1e-6) {
                    grew = true;
                }
                h.radius[k] = next.max(r);
            }
        }
        idle = if grew { 0 } else { idle + 1 };
        let at_full = h.radius.iter().filter(|&&r| r >= full).count();
        report(
            at_full as f64 / count.max(1) as f64,
            &format!("sweep {sweeps}: {at_full} of {count} at full size"),
        );
    }
    // 3. Only full-size particles stay.
    let pos = h
        .pos
        .iter()
        .zip(&h.radius)
        .filter(|(_, &r)| r >= full)
        .map(|(x, _)| *x)
        .collect();
    Placement { pos, sweeps }
}

/// The specimen between its walls (wall forces and contact forces as last computed):
/// grains are the particles below `grains`; the hydrate is every bond and every contact
/// with a particle at or above it.
pub fn snapshot(w: &World, contacts: &[ContactRecord], grains: usize) -> FormationState {
    let (height, radius, sigma_a, sigma_r) = super::wall_stresses(w);
    let volume = std::f64::consts::PI * radius * radius * height;
    let hydrate = |c: &ContactRecord| c.bond || c.a as usize >= grains || c.b.is_some_and(|b| b as usize >= grains);
    let grain_pair = |c: &ContactRecord| !hydrate(c) && c.b.is_some();
    let (mut pairs, mut force) = (0usize, 0.0);
    for c in contacts.iter().filter(|c| grain_pair(c)) {
        pairs += 1;
        force += c.force.norm();
    }
    let all = crate::study::measure::love_weber(contacts, &w.particles, volume);
    let held: Vec<ContactRecord> = contacts.iter().filter(|c| hydrate(c)).cloned().collect();
    let part = crate::study::measure::love_weber(&held, &w.particles, volume);
    let mean = |s: [[f64; 3]; 3]| (s[0][0] + s[1][1] + s[2][2]) / 3.0;
    FormationState {
        height,
        radius,
        sigma_a,
        sigma_r,
        grain_coordination: 2.0 * pairs as f64 / grains.max(1) as f64,
        grain_contact_force: if pairs > 0 { force / pairs as f64 } else { 0.0 },
        hydrate_share: if held.is_empty() { 0.0 } else { mean(part) / mean(all) },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Grains touching on a simple cubic lattice, and far more hydrate asked for than
    /// the pores hold (87% of them): the no-load placement keeps only full-size
    /// particles, none overlapping a grain, a wall or another, and fewer than asked.
    #[test]
    fn the_no_load_placement_overlaps_nothing_and_keeps_only_full_size_particles() {
        let (a, rg) = (1.0e-3, 0.5e-3);
        let mut pos = Vec::new();
        for i in -3..=3 {
            for j in -3..=3 {
                for k in 0..=6 {
                    pos.push(V3::new(i as f64 * a, j as f64 * a, k as f64 * a));
                }
            }
        }
        let radius = vec![rg; pos.len()];
        let mut grid = Grid::new(2.0 * rg);
        for (i, x) in pos.iter().enumerate() {
            grid.insert(x, i as u32);
        }
        let walls = Walls {
            z0: 0.0,
            height: 6.0 * a,
            radius: 3.0 * a,
        };
        let s = Skeleton {
            pos: &pos,
            radius: &radius,
            grid: &grid,
            rmax: rg,
            walls,
        };
        let full = 0.15e-3;
        let p = into_fixed_skeleton(&s, 5000, full, 0.1 * full, &mut Rng::new(7), &mut |_, _| {});
        assert!(!p.pos.is_empty() && p.pos.len() < 5000, "{}", p.pos.len());
        for (k, x) in p.pos.iter().enumerate() {
            assert!(
                walls.clearance(x) >= full * (1.0 - 1e-12),
                "particle {k} crosses a wall"
            );
            for (y, r) in pos.iter().zip(&radius) {
                assert!((x - y).norm() >= r + full - 1e-15, "particle {k} overlaps a grain");
            }
            for y in &p.pos[..k] {
                assert!((x - y).norm() >= 2.0 * full - 1e-15, "particle {k} overlaps another");
            }
        }
    }
}
