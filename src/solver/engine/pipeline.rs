//! The stages of one step as methods of the engine: the critical time step, the
//! neighbour-list rebuild and its indexes, the pair and wall forces, the bond pass, the
//! gather per particle and the integration.

use super::kernels::*;
use super::*;

/// Force passes between two moves of the cuts between the runs of pair slots.
const REBALANCE_PASSES: u32 = 128;

/// The slots of engine `$s` as the gather reads them (a macro, not a method: the
/// borrows stay on the fields, so the particles can be borrowed mutably beside them).
macro_rules! slots {
    ($s:expr) => {
        Slots {
            gravity: $s.world.gravity,
            badj_start: &$s.badj_start,
            badj: &$s.badj,
            bond_out: &$s.bond_out,
            first_start: &$s.first_start,
            second_start: &$s.second_start,
            second: &$s.second,
            shared: &$s.shared,
            pair_out: &$s.pair_out,
            wall_start: &$s.wall_start,
            wall_out: &$s.wall_out,
        }
    };
}

impl<L: ContactLaw> Simulation<L> {
    /// Particle `i` as a contact partner. A clump member's contacts take the clump's
    /// mass (their dashpots damp the body).
    pub(super) fn body(&self, i: usize) -> Body<'_, L::Props> {
        let (w, p) = (&self.world, &self.world.particles);
        Body {
            material: &w.materials[p.material[i] as usize],
            props: &self.props[p.material[i] as usize],
            radius: p.radius[i],
            mass: w.clumps.of(i).map_or(p.mass[i], |c| w.clumps.mass[c]),
        }
    }

    /// The critical step of the scene's rule ([`CriticalStep`]), s.
    pub(super) fn critical_step(&self) -> f64 {
        let (beta, gamma) = (self.damping_beta, self.damping_gamma);
        match self.critical {
            CriticalStep::Estimate => self.estimate_critical_dt(beta, gamma, true),
            CriticalStep::Measured => {
                let cap = DENSE_CAP * self.estimate_critical_dt(beta, gamma, false);
                self.lanczos_critical_dt(beta, gamma).min(cap)
            }
        }
    }

    /// Critical time step, s: the smallest over particles of `sqrt(m / k)` for
    /// translation and `sqrt(I / (ks r^2))` for rotation, k the stiffest single contact
    /// the particle can make (with any material in the scene, walls included), times
    /// `sqrt(1 + beta^2) - beta` for a viscous damping ratio beta.
    pub(super) fn estimate_critical_dt(&self, beta: f64, gamma: f64, with_bonds: bool) -> f64 {
        let p = &self.world.particles;
        let mats = &self.world.materials;
        // Partner bodies: the smallest and the largest particle of each material (the
        // stiffness may grow with the partner's size, as in Hertz), and each wall.
        let mut partners: Vec<(u16, f64, f64)> = Vec::new();
        for k in 0..mats.len() as u16 {
            let of_k = || (0..p.len()).filter(|&i| p.material[i] == k);
            let smallest = of_k().min_by(|&a, &b| p.radius[a].total_cmp(&p.radius[b]));
            let largest = of_k().max_by(|&a, &b| p.radius[a].total_cmp(&p.radius[b]));
            for i in smallest.into_iter().chain(largest) {
                partners.push((k, p.radius[i], p.mass[i]));
            }
        }
        for w in &self.world.walls {
            partners.push((w.material, f64::INFINITY, f64::INFINITY));
        }
        let rmin = p.radius.iter().cloned().fold(f64::INFINITY, f64::min);
        // Intact bonds add their stiffness to both particles (summed: a grain may carry
        // many bonds, and they are stiffer than its contacts).
        let (mut bond_tran, mut bond_rot) = (vec![0.0; p.len()], vec![0.0; p.len()]);
        let bonds = &self.world.bonds;
        for k in 0..bonds.len() {
            if !(with_bonds && bonds.intact[k]) {
                continue;
            }
            let (a, b) = (bonds.a[k] as usize, bonds.b[k] as usize);
            let (ra, rb) = (p.radius[a], p.radius[b]);
            for (i, r) in [(a, ra), (b, rb)] {
                let (t, rot) = crate::solver::bond::stiffness(&bonds.spec[k], ra, rb, r);
                bond_tran[i] += t;
                bond_rot[i] += rot;
            }
        }
        let mut dt = f64::INFINITY;
        for i in 0..p.len() {
            // A clump member counts with its own mass and inertia (a bound below the
            // clump's).
            if p.is_fixed(i) && self.world.clumps.of(i).is_none() {
                continue;
            }
            let a = Body {
                material: &mats[p.material[i] as usize],
                props: &self.props[p.material[i] as usize],
                radius: p.radius[i],
                mass: p.mass[i],
            };
            let mut k = Stiffness::default();
            for &(m, r, mass) in &partners {
                let b = Body {
                    material: &mats[m as usize],
                    props: &self.props[m as usize],
                    radius: r,
                    mass,
                };
                let s = self.law.stiffness_bound(&self.law.params(&a, &b), 0.01 * rmin);
                k.normal = k.normal.max(s.normal);
                k.tangential = k.tangential.max(s.tangential);
            }
            let kt = k.normal.max(k.tangential) + bond_tran[i];
            // Damping ratio of this particle's stiffest contact: the scene's ratio plus
            // that of a mass-proportional dashpot gamma m (against a wall, m* = m).
            let b = if kt > 0.0 {
                beta + 0.5 * gamma * (p.mass[i] / kt).sqrt()
            } else {
                beta
            };
            let reduce = (1.0 + b * b).sqrt() - b;
            if kt > 0.0 {
                dt = dt.min((p.mass[i] / kt).sqrt() * reduce);
            }
            let k_rot = k.tangential * p.radius[i] * p.radius[i] + bond_rot[i];
            if k_rot > 0.0 {
                dt = dt.min((p.inertia[i] / k_rot).sqrt() * reduce);
            }
        }
        dt
    }

    pub(super) fn rebuild(&mut self) {
        let w = &self.world;
        let p = &w.particles;
        let mut pairs = std::mem::take(&mut self.pairs);
        let old_pairs = pairs.clone();
        detect::sphere_pairs(&mut self.grid, &p.pos, &p.radius, w.skin, &mut pairs);
        // Carry histories over by a merge of the two sorted lists.
        let mut hist = vec![L::History::default(); pairs.len()];
        let mut k = 0;
        for (slot, pr) in pairs.iter().enumerate() {
            while k < old_pairs.len() && old_pairs[k] < *pr {
                k += 1;
            }
            if k < old_pairs.len() && old_pairs[k] == *pr {
                hist[slot] = self.pair_hist[k];
            }
        }
        let mats = &w.materials;
        let props = &self.props;
        self.pair_params = ParamTable::build(pairs.len(), |k| {
            let [i, j] = pairs[k];
            self.law.params(&self.body(i as usize), &self.body(j as usize))
        });
        self.pair_hist = hist;
        self.pairs = pairs;
        let n = p.len();

        // Particle-wall candidates, in the order of `wall_key`.
        let mut wall_pairs = Vec::new();
        for i in 0..n {
            for (wi, wall) in w.walls.iter().enumerate() {
                if wall.gap(&p.pos[i], p.radius[i]) < w.skin {
                    wall_pairs.push((wi as u16, i as u32));
                }
            }
        }
        let mut whist = vec![L::History::default(); wall_pairs.len()];
        let mut k = 0;
        for (slot, pr) in wall_pairs.iter().enumerate() {
            while k < self.wall_pairs.len() && wall_key(&self.wall_pairs[k]) < wall_key(pr) {
                k += 1;
            }
            if k < self.wall_pairs.len() && self.wall_pairs[k] == *pr {
                whist[slot] = self.wall_hist[k];
            }
        }
        self.wall_params = ParamTable::build(wall_pairs.len(), |k| {
            let (wi, i) = wall_pairs[k];
            let wall_body = Body {
                material: &mats[w.walls[wi as usize].material as usize],
                props: &props[w.walls[wi as usize].material as usize],
                radius: f64::INFINITY,
                mass: f64::INFINITY,
            };
            self.law.params(&self.body(i as usize), &wall_body)
        });
        self.wall_hist = whist;
        self.wall_pairs = wall_pairs;

        self.ref_pos.clone_from(&p.pos);
        self.ref_radius.clone_from(&p.radius);
        self.wall_ref.clone_from(&w.walls);
        self.max_disp = 0.0;
        self.needs_rebuild = false;
        self.rebuilds += 1;
        self.index_lists();
    }

    /// Everything derived from the pair and wall lists: per-particle adjacency (CSR,
    /// slot order), output slots, per-chunk sums, the bond index.
    pub(super) fn index_lists(&mut self) {
        let n = self.world.particles.len();
        self.pair_out.clear();
        self.pair_out.resize(self.pairs.len(), PairSlot::default());
        self.wall_out.clear();
        self.wall_out.resize(self.wall_pairs.len(), WallSlot::default());
        // Per particle, in slot order: the slots where it is the second (an index) and
        // those where it is the first (a range: the pairs are sorted by the first).
        self.first_start.clear();
        self.first_start.resize(n + 1, 0);
        self.second_start.clear();
        self.second_start.resize(n + 1, 0);
        for &[i, j] in &self.pairs {
            self.first_start[i as usize + 1] += 1;
            self.second_start[j as usize + 1] += 1;
        }
        for i in 0..n {
            self.first_start[i + 1] += self.first_start[i];
            self.second_start[i + 1] += self.second_start[i];
        }
        self.second.clear();
        self.second.resize(self.pairs.len(), 0);
        let mut fill: Vec<u32> = self.second_start[..n].to_vec();
        for (slot, &[_, j]) in self.pairs.iter().enumerate() {
            self.second[fill[j as usize] as usize] = slot as u32;
            fill[j as usize] += 1;
        }
        self.wall_start.clear();
        self.wall_start.resize(n + 1, 0);
        for &(_, i) in &self.wall_pairs {
            self.wall_start[i as usize + 1] += 1;
        }
        for i in 0..n {
            self.wall_start[i + 1] += self.wall_start[i];
        }
        self.pair_sums.resize(self.pairs.len().div_ceil(CHUNK), 0.0);
        self.group_lo.clear();
        self.wall_sums.resize(self.wall_pairs.len().div_ceil(CHUNK), 0.0);
        self.particle_sums.resize(n.div_ceil(integrate::CHUNK), 0.0);
        if !self.world.bonds.is_empty() {
            self.index_bonds();
        } else {
            // Also when the last bonds went with removed particles: no stale marks.
            self.mark_suppressed();
        }
    }

    /// The wall slots by wall, then particle: the order of the measurements over wall
    /// contacts (the unbalanced force ratio, the energies, the contact records), so
    /// that their sums do not depend on how the slots are kept.
    pub(super) fn wall_slots_by_wall(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.world.walls.len())
            .flat_map(move |w| (0..self.wall_pairs.len()).filter(move |&k| self.wall_pairs[k].0 as usize == w))
    }

    /// Largest distance any wall moved since the last rebuild, m.
    pub(super) fn wall_drift(&self) -> f64 {
        let mut d: f64 = 0.0;
        for (w, r) in self.world.walls.iter().zip(&self.wall_ref) {
            d = d.max(match (&w.shape, &r.shape) {
                (WallShape::Plane { point, .. }, WallShape::Plane { point: p0, .. }) => (point - p0).norm(),
                (
                    WallShape::Cylinder { center, radius, .. },
                    WallShape::Cylinder {
                        center: c0, radius: r0, ..
                    },
                ) => (center - c0).norm() + (radius - r0).abs(),
                _ => f64::INFINITY,
            });
        }
        d
    }

    pub(super) fn rebuild_if_needed(&mut self) {
        let skin = self.world.skin;
        if self.needs_rebuild
            || self.ref_pos.len() != self.world.particles.len()
            || self.wall_ref.len() != self.world.walls.len()
            || 2.0 * self.max_disp >= skin
            || self.max_disp + self.wall_drift() >= skin
        {
            self.rebuild();
        }
    }

    /// Pair and wall contact forces (one parallel region), then the totals on each
    /// wall (sequential, in slot order). The pairs add their forces straight to the
    /// particles that only one group of slots touches ([`pair_group`]) and fill the
    /// slots the gather reads; `all` fills every pair slot (for measurements).
    pub(super) fn contact_forces(&mut self, all: bool) {
        let size = team_of(&mut self.team).size();
        self.group_passes += 1;
        if self.group_passes >= REBALANCE_PASSES {
            self.rebalance_groups();
        }
        if self.group_lo.len() != size + 1 || self.shared.len() != self.world.particles.len() {
            self.index_groups(size);
        }
        let w = &mut self.world;
        let (law, dt, walls, gravity) = (&self.law, w.dt, &w.walls, w.gravity);
        let Particles {
            pos,
            vel,
            omega,
            radius,
            force,
            torque,
            mass,
            ..
        } = &mut w.particles;
        let kin = Kin {
            pos,
            vel,
            omega,
            radius,
        };
        let pg = pair_groups::<L>(
            &self.group_chunks,
            &self.group_wchunks,
            &self.group_lo,
            PairLists {
                pairs: &self.pairs,
                params: self.pair_params.idx(),
                table: self.pair_params.table(),
                hist: &mut self.pair_hist,
                out: &mut self.pair_out,
                sums: &mut self.pair_sums,
            },
            WallLists {
                pairs: &self.wall_pairs,
                params: self.wall_params.idx(),
                table: self.wall_params.table(),
                hist: &mut self.wall_hist,
                out: &mut self.wall_out,
                sums: &mut self.wall_sums,
            },
            &mut self.group_ns,
            (force, torque, mass),
        );
        let (suppress, shared) = (&self.suppress, &self.shared);
        let pp = Parts::new(pg);
        // Member t: its share of the groups, each its pairs, then the wall candidates
        // of its particles (so that the gather finds their slots in its own cache).
        team_of(&mut self.team).run(&|t| {
            while let Some(mut g) = pp.claim(t) {
                let start = std::time::Instant::now();
                pair_group(law, dt, &kin, gravity, suppress, shared, all, &mut g);
                let w = &mut g.walls;
                for mut c in wall_chunks::<L>(w.pairs, w.params, w.table, w.hist, w.out, w.sums) {
                    wall_chunk(law, dt, &kin, walls, &mut c);
                }
                *g.ns += start.elapsed().as_nanos() as u64;
            }
        });
        drop(pp);
        self.slots_complete = all;
        self.dissipated += self.pair_sums.iter().sum::<f64>() + self.wall_sums.iter().sum::<f64>();
        self.external_work += wall_totals(&mut w.walls, &self.wall_pairs, &self.wall_out, dt);
        if !self.world.bonds.is_empty() {
            self.bond_pass();
        }
    }

    /// Move the cuts between the runs of pair slots half way towards where each run
    /// would take the same time, by the times the runs took since the last move (the
    /// cost per slot taken as even within each run; half way, so that one slow pass of
    /// a thread that lost its core moves them little); left alone when the runs took
    /// the same time within 2%.
    fn rebalance_groups(&mut self) {
        let total: u64 = self.group_ns.iter().sum();
        let (slowest, fastest) = (
            self.group_ns.iter().copied().max().unwrap_or(0),
            self.group_ns.iter().copied().min().unwrap_or(0),
        );
        if total > 0 && slowest as f64 > 1.02 * fastest as f64 && self.group_frac.len() > 2 {
            let groups = self.group_ns.len();
            let old = self.group_frac.clone();
            // Cumulative time at the old cuts, then the fractions where it reaches k/groups.
            let mut cum = vec![0.0; groups + 1];
            for g in 0..groups {
                cum[g + 1] = cum[g] + self.group_ns[g] as f64 / total as f64;
            }
            for k in 1..groups {
                let want = k as f64 / groups as f64;
                let g = (0..groups).find(|&g| cum[g + 1] >= want).unwrap_or(groups - 1);
                let within = if cum[g + 1] > cum[g] {
                    (want - cum[g]) / (cum[g + 1] - cum[g])
                } else {
                    0.5
                };
                let even = old[g] + within * (old[g + 1] - old[g]);
                self.group_frac[k] = 0.5 * (old[k] + even);
            }
            self.group_lo.clear();
        }
        self.group_ns.iter_mut().for_each(|t| *t = 0);
        self.group_passes = 0;
    }

    /// The pair slots hold every pair's force only after [`Engine::compute_forces`]
    /// (a fused step fills those of shared particles alone): a caller that reads them
    /// at another time has a bug, which this names.
    pub(super) fn assert_slots_complete(&self, reader: &str) {
        assert!(
            self.slots_complete || self.pairs.is_empty(),
            "Engine::{reader} read the pair slots after a fused step: call compute_forces first"
        );
    }

    /// The pair slots cut into `groups` runs of whole chunks, one per team member
    /// (`group_chunks`, at the fractions `group_frac` of the slots), with the particle
    /// range each run adds forces to (`group_lo`: from the first particle of its first
    /// pair), and the particles that are `shared`: those with pairs in more than one
    /// run, or in a run whose range they are not in. Every other particle is private
    /// to one run, so the runs write disjoint ranges. Where the runs are cut changes no
    /// result, only the balance of the work.
    pub(super) fn index_groups(&mut self, groups: usize) {
        let (n, np) = (self.world.particles.len(), self.pairs.len());
        let chunks = np.div_ceil(CHUNK);
        if self.group_frac.len() != groups + 1 {
            self.group_frac = (0..=groups).map(|g| g as f64 / groups as f64).collect();
            self.group_ns = vec![0; groups];
            self.group_passes = 0;
        }
        self.group_chunks = self
            .group_frac
            .iter()
            .map(|f| ((f * chunks as f64).round() as usize).min(chunks))
            .collect();
        self.group_lo = (0..=groups)
            .map(|g| match g {
                0 => 0,
                g if g == groups || self.group_chunks[g] * CHUNK >= np => n,
                g => self.pairs[self.group_chunks[g] * CHUNK][0] as usize,
            })
            .collect();
        // Each run's wall chunks: those whose first candidate's particle is in its range.
        let wchunks = self.wall_pairs.len().div_ceil(CHUNK);
        self.group_wchunks = (0..=groups)
            .map(|g| match g {
                0 => 0,
                g if g == groups => wchunks,
                g => {
                    let lo = self.group_lo[g];
                    // The first chunk that starts at or after the range's first candidate.
                    let first = self.wall_pairs.partition_point(|&(_, i)| (i as usize) < lo);
                    first.div_ceil(CHUNK)
                }
            })
            .collect();
        const NONE: usize = usize::MAX;
        const MANY: usize = usize::MAX - 1;
        let mut run_of = vec![NONE; n];
        for g in 0..groups {
            let slots = (self.group_chunks[g] * CHUNK).min(np)..(self.group_chunks[g + 1] * CHUNK).min(np);
            for pair in &self.pairs[slots] {
                for &q in pair {
                    let r = &mut run_of[q as usize];
                    *r = if *r == NONE || *r == g { g } else { MANY };
                }
            }
        }
        self.shared.clear();
        self.shared.resize(n, false);
        for g in 0..groups {
            let range = self.group_lo[g]..self.group_lo[g + 1];
            for (s, &r) in self.shared[range.clone()].iter_mut().zip(&run_of[range]) {
                *s = r != NONE && r != g;
            }
        }
    }

    /// Per-particle bond lists (CSR, in bond order) and the pair slots whose contact
    /// law an intact cohesive bond suspends; run when bonds or particles changed.
    pub(super) fn index_bonds(&mut self) {
        let n = self.world.particles.len();
        let bonds = &self.world.bonds;
        self.badj_start.clear();
        self.badj.clear();
        self.bond_out.clear();
        self.bond_out
            .resize(bonds.len(), crate::solver::bond::BondOut::default());
        self.bond_sums.resize(bonds.len().div_ceil(CHUNK), 0.0);
        if !bonds.is_empty() {
            self.badj_start.resize(n + 1, 0);
            for k in 0..bonds.len() {
                self.badj_start[bonds.a[k] as usize + 1] += 1;
                self.badj_start[bonds.b[k] as usize + 1] += 1;
            }
            for i in 0..n {
                self.badj_start[i + 1] += self.badj_start[i];
            }
            self.badj.resize(2 * bonds.len(), 0);
            let mut fill: Vec<u32> = self.badj_start[..n].to_vec();
            for k in 0..bonds.len() {
                let (a, b) = (bonds.a[k] as usize, bonds.b[k] as usize);
                self.badj[fill[a] as usize] = k as u32;
                fill[a] += 1;
                self.badj[fill[b] as usize] = k as u32 | J_FLAG;
                fill[b] += 1;
            }
        }
        self.bonds_indexed = bonds.len();
        self.mark_suppressed();
    }

    /// Pair slots with an intact cohesive bond (a merge of two sorted lists), and pairs
    /// of two members of one clump.
    pub(super) fn mark_suppressed(&mut self) {
        let bonds = &self.world.bonds;
        let clumps = &self.world.clumps;
        let mut cohesive: Vec<[u32; 2]> = (0..bonds.len())
            .filter(|&k| bonds.intact[k] && bonds.spec[k].law == crate::solver::bond::BondLaw::Cohesive)
            .map(|k| [bonds.a[k], bonds.b[k]])
            .collect();
        self.suppress.clear();
        if cohesive.is_empty() && clumps.is_empty() {
            return;
        }
        cohesive.sort_unstable();
        self.suppress.resize(self.pairs.len(), false);
        let mut k = 0;
        for (slot, pr) in self.pairs.iter().enumerate() {
            while k < cohesive.len() && cohesive[k] < *pr {
                k += 1;
            }
            self.suppress[slot] =
                clumps.same(pr[0] as usize, pr[1] as usize) || (k < cohesive.len() && cohesive[k] == *pr);
        }
    }

    /// Bond forces into their slots (parallel, one slot per bond), then the breaks in
    /// bond order (sequential: the log and the energy ledger are deterministic).
    pub(super) fn bond_pass(&mut self) {
        if self.bonds_indexed != self.world.bonds.len() || self.badj_start.len() != self.world.particles.len() + 1 {
            self.index_bonds();
        }
        let w = &mut self.world;
        let (p, dt) = (&w.particles, w.dt);
        let bonds = &mut w.bonds;
        let (a, b, spec, intact) = (&bonds.a, &bonds.b, &bonds.spec, &bonds.intact);
        let mut chunks: Vec<_> = bonds
            .state
            .chunks_mut(CHUNK)
            .zip(self.bond_out.chunks_mut(CHUNK))
            .enumerate()
            .collect();
        let team = team_of(&mut self.team);
        let parts = Parts::new(chunks.iter_mut());
        team.run(&|t| {
            while let Some((c, (state, out))) = parts.claim(t) {
                for k in 0..state.len() {
                    let g = *c * CHUNK + k;
                    if !intact[g] {
                        out[k] = crate::solver::bond::BondOut::default();
                        continue;
                    }
                    let (i, j) = (a[g] as usize, b[g] as usize);
                    let pair = crate::solver::bond::Pair {
                        xa: p.pos[i],
                        xb: p.pos[j],
                        ra: p.radius[i],
                        rb: p.radius[j],
                        va: p.vel[i],
                        vb: p.vel[j],
                        wa: p.omega[i],
                        wb: p.omega[j],
                    };
                    let before = state[k];
                    out[k] = crate::solver::bond::advance(&spec[g], &mut state[k], &pair, dt);
                    if out[k].broke.is_some() {
                        // Keep what it held for the energy ledger (below).
                        state[k] = before;
                    }
                }
            }
        });
        drop(chunks);
        let mut any_cohesive_broke = false;
        for k in 0..bonds.len() {
            let Some(mode) = self.bond_out[k].broke else {
                continue;
            };
            let (i, j) = (bonds.a[k] as usize, bonds.b[k] as usize);
            // The energy the bond held is released (counted as dissipated).
            self.dissipated +=
                crate::solver::bond::elastic_energy(&bonds.spec[k], &bonds.state[k], p.radius[i], p.radius[j]);
            bonds.state[k] = crate::solver::bond::BondState::default();
            bonds.intact[k] = false;
            any_cohesive_broke |= bonds.spec[k].law == crate::solver::bond::BondLaw::Cohesive;
            let x = self.bond_out[k].point;
            bonds.breaks.push(crate::solver::bond::BreakEvent {
                step: w.step,
                time: w.time,
                position: [x.x, x.y, x.z],
                ids: [p.id[i], p.id[j]],
                mode,
                stresses: self.bond_out[k].stresses,
            });
        }
        if any_cohesive_broke {
            self.mark_suppressed();
        }
    }

    /// Net force and torque on every particle (parallel, fixed order).
    pub(super) fn gather(&mut self) {
        let slots = slots!(self);
        let p = &mut self.world.particles;
        let mut chunks: Vec<_> = p
            .force
            .chunks_mut(CHUNK)
            .zip(p.torque.chunks_mut(CHUNK))
            .zip(p.mass.chunks(CHUNK))
            .enumerate()
            .collect();
        let team = team_of(&mut self.team);
        let parts = Parts::new(chunks.iter_mut());
        team.run(&|t| {
            while let Some((c, ((force, torque), mass))) = parts.claim(t) {
                for k in 0..force.len() {
                    slots.net(*c * CHUNK + k, mass[k], &mut force[k], &mut torque[k]);
                }
            }
        });
    }

    /// Integrate (gathering the forces first when `gather`), move walls, advance time.
    pub(super) fn integrate(&mut self, gather: bool) {
        let slots = slots!(self);
        let w = &mut self.world;
        let (dt, alpha) = (w.dt, w.local_damping);
        let (disp, diss) = if gather {
            let net = |i: usize, m: f64, f: &mut V3, t: &mut V3| slots.net(i, m, f, t);
            integrate::leapfrog(
                team_of(&mut self.team),
                &mut w.particles,
                dt,
                alpha,
                &self.ref_pos,
                &self.ref_radius,
                &mut self.particle_sums,
                net,
            )
        } else {
            let keep = |_: usize, _: f64, _: &mut V3, _: &mut V3| {};
            integrate::leapfrog(
                team_of(&mut self.team),
                &mut w.particles,
                dt,
                alpha,
                &self.ref_pos,
                &self.ref_radius,
                &mut self.particle_sums,
                keep,
            )
        };
        self.max_disp = disp;
        self.dissipated += diss;
        if !w.clumps.is_empty() {
            let (disp, diss) = w
                .clumps
                .advance(&mut w.particles, dt, alpha, &self.ref_pos, &self.ref_radius);
            self.max_disp = self.max_disp.max(disp);
            self.dissipated += diss;
        }
        for wall in &mut w.walls {
            wall.advance(dt);
        }
        w.time += dt;
        w.step += 1;
    }
}
