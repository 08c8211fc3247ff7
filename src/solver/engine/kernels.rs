//! The per-pair kernels (particle pairs and particle-wall candidates) and the
//! read-only view of the contact slots that the gather uses.

use super::*;

/// Read-only view of the contact slots for gathering per particle.
pub(super) struct Slots<'a> {
    pub(super) gravity: V3,
    pub(super) badj_start: &'a [u32],
    pub(super) badj: &'a [u32],
    pub(super) bond_out: &'a [crate::solver::bond::BondOut],
    pub(super) first_start: &'a [u32],
    pub(super) second_start: &'a [u32],
    pub(super) second: &'a [u32],
    pub(super) shared: &'a [bool],
    pub(super) pair_out: &'a [PairSlot],
    pub(super) wall_start: &'a [u32],
    pub(super) wall_out: &'a [WallSlot],
}

impl Slots<'_> {
    /// Net force and torque on particle `i` of mass `mass` into `f` and `t`: gravity,
    /// its pair slots in slot order (for a shared particle; the others come with
    /// gravity and their pairs already summed by [`pair_group`]), then its wall slots
    /// in slot order, then its bonds.
    #[inline(always)]
    pub(super) fn net(&self, i: usize, mass: f64, f: &mut V3, t: &mut V3) {
        if self.shared[i] {
            *f = self.gravity * mass;
            *t = V3::zeros();
            // In slot order a particle is the second of its pairs before it is the first
            // of any, (k, i) < (i, j) for k < i: so this is slot order, without a branch.
            for &e in &self.second[self.second_start[i] as usize..self.second_start[i + 1] as usize] {
                let s = &self.pair_out[e as usize];
                *f -= s.f;
                *t += s.tj;
            }
            for s in &self.pair_out[self.first_start[i] as usize..self.first_start[i + 1] as usize] {
                *f += s.f;
                *t += s.ti;
            }
        }
        for s in &self.wall_out[self.wall_start[i] as usize..self.wall_start[i + 1] as usize] {
            *f += s.f;
            *t += s.t;
        }
        if !self.badj_start.is_empty() {
            for &e in &self.badj[self.badj_start[i] as usize..self.badj_start[i + 1] as usize] {
                let s = &self.bond_out[(e & !J_FLAG) as usize];
                if e & J_FLAG == 0 {
                    *f += s.f;
                    *t += s.ta;
                } else {
                    *f -= s.f;
                    *t += s.tb;
                }
            }
        }
    }
}

/// What the contact kernels read of the particles.
pub(super) struct Kin<'a> {
    pub(super) pos: &'a [V3],
    pub(super) vel: &'a [V3],
    pub(super) omega: &'a [V3],
    pub(super) radius: &'a [f64],
}

/// The pair lists: candidates, parameters, histories, output slots, and one sum per
/// chunk of `CHUNK`.
pub(super) struct PairLists<'a, L: ContactLaw> {
    pub(super) pairs: &'a [[u32; 2]],
    /// Each slot's entry in `table` ([`super::params::ParamTable`]).
    pub(super) params: &'a [u32],
    pub(super) table: &'a [L::Params],
    pub(super) hist: &'a mut [L::History],
    pub(super) out: &'a mut [PairSlot],
    pub(super) sums: &'a mut [f64],
}

/// The particle-wall lists, likewise.
pub(super) struct WallLists<'a, L: ContactLaw> {
    pub(super) pairs: &'a [(u16, u32)],
    pub(super) params: &'a [u32],
    pub(super) table: &'a [L::Params],
    pub(super) hist: &'a mut [L::History],
    pub(super) out: &'a mut [WallSlot],
    pub(super) sums: &'a mut [f64],
}

/// The first `slots` entries of `l` (and the sums of their `chunks` chunks), leaving
/// the rest in `l`.
macro_rules! take_front {
    ($l:expr, $ty:ident, $slots:expr, $chunks:expr) => {{
        let (a, pairs) = $l.pairs.split_at($slots);
        let (b, params) = $l.params.split_at($slots);
        let (h, hist) = std::mem::take(&mut $l.hist).split_at_mut($slots);
        let (o, out) = std::mem::take(&mut $l.out).split_at_mut($slots);
        let (s, sums) = std::mem::take(&mut $l.sums).split_at_mut($chunks);
        ($l.pairs, $l.params, $l.hist, $l.out, $l.sums) = (pairs, params, hist, out, sums);
        $ty {
            pairs: a,
            params: b,
            table: $l.table,
            hist: h,
            out: o,
            sums: s,
        }
    }};
}

/// One group of pair slots (whole chunks of `CHUNK`, from chunk `chunk0`) with the
/// particle range `base..base + force.len()` whose forces only this group adds to, and
/// the wall candidates (whole chunks) whose first particle is in that range.
pub(super) struct PairGroup<'a, L: ContactLaw> {
    pub(super) chunk0: usize,
    pub(super) pairs: PairLists<'a, L>,
    pub(super) walls: WallLists<'a, L>,
    /// Time spent on the group, ns (for the balance of the runs, not the results).
    pub(super) ns: &'a mut u64,
    pub(super) base: usize,
    pub(super) force: &'a mut [V3],
    pub(super) torque: &'a mut [V3],
    pub(super) mass: &'a [f64],
}

/// The pair and wall lists and the particles cut into the groups of `chunks` and
/// `wchunks` (pair and wall chunk bounds, one more than the groups) and `lo` (the
/// first particle of each group's range, and the particle count).
pub(super) fn pair_groups<'a, L: ContactLaw>(
    chunks: &[usize],
    wchunks: &[usize],
    lo: &[usize],
    mut pl: PairLists<'a, L>,
    mut wl: WallLists<'a, L>,
    ns: &'a mut [u64],
    (mut force, mut torque, mut mass): (&'a mut [V3], &'a mut [V3], &'a [f64]),
) -> Vec<PairGroup<'a, L>> {
    let mut groups = Vec::with_capacity(lo.len() - 1);
    for (g, ns) in ns.iter_mut().enumerate().take(lo.len() - 1) {
        let slots = (chunks[g + 1] * CHUNK).min(pl.pairs.len() + chunks[g] * CHUNK) - chunks[g] * CHUNK;
        let wslots = (wchunks[g + 1] * CHUNK).min(wl.pairs.len() + wchunks[g] * CHUNK) - wchunks[g] * CHUNK;
        let parts = lo[g + 1] - lo[g];
        let pairs = take_front!(pl, PairLists, slots, chunks[g + 1] - chunks[g]);
        let walls = take_front!(wl, WallLists, wslots, wchunks[g + 1] - wchunks[g]);
        let (f, rest) = std::mem::take(&mut force).split_at_mut(parts);
        force = rest;
        let (t, rest) = std::mem::take(&mut torque).split_at_mut(parts);
        torque = rest;
        let (m, rest) = mass.split_at(parts);
        mass = rest;
        groups.push(PairGroup {
            chunk0: chunks[g],
            pairs,
            walls,
            ns,
            base: lo[g],
            force: f,
            torque: t,
            mass: m,
        });
    }
    groups
}

/// The forces of one group of particle pairs, and the energy each chunk dissipated
/// into its sum. The group's particles start from gravity; a pair adds its force and
/// torques straight to each of its particles that is not `shared` (in slot order, the
/// order of the gather: the sums are the same), and writes its slot when one of them
/// is, or when `all` (the slots of every pair, for measurements).
#[inline]
#[allow(clippy::too_many_arguments)]
pub(super) fn pair_group<L: ContactLaw>(
    law: &L,
    dt: f64,
    p: &Kin,
    gravity: V3,
    suppress: &[bool],
    shared: &[bool],
    all: bool,
    g: &mut PairGroup<'_, L>,
) {
    let (pos, vel, omega, radius) = (p.pos, p.vel, p.omega, p.radius);
    for k in 0..g.force.len() {
        g.force[k] = gravity * g.mass[k];
        g.torque[k] = V3::zeros();
    }
    let base = g.base;
    let l = &mut g.pairs;
    let table = l.table;
    let chunks = l
        .pairs
        .chunks(CHUNK)
        .zip(l.params.chunks(CHUNK))
        .zip(l.hist.chunks_mut(CHUNK))
        .zip(l.out.chunks_mut(CHUNK));
    for (c, (((pairs, params), hist), out)) in chunks.enumerate() {
        let first = (g.chunk0 + c) * CHUNK;
        let mut d = 0.0;
        for k in 0..pairs.len() {
            let [i, j] = pairs[k];
            let (i, j) = (i as usize, j as usize);
            let (si, sj) = (shared[i], shared[j]);
            let write = all || si || sj;
            let touch = if !suppress.is_empty() && suppress[first + k] {
                // An intact cohesive bond is this pair's interaction.
                None
            } else {
                geom::sphere_sphere(&pos[i], radius[i], &pos[j], radius[j])
            };
            let Some(t) = touch else {
                hist[k] = L::History::default();
                if write {
                    out[k] = PairSlot::default();
                }
                continue;
            };
            let ca = t.normal * t.arm_a;
            let cb = -t.normal * t.arm_b;
            let geo = ContactGeom {
                normal: t.normal,
                overlap: t.overlap,
                vrel: (vel[i] + omega[i].cross(&ca)) - (vel[j] + omega[j].cross(&cb)),
                omega_a: omega[i],
                omega_b: omega[j],
            };
            let c = law.force(&table[params[k] as usize], &geo, &mut hist[k], dt);
            d += c.dissipated;
            let (mut ti, mut tj) = (ca.cross(&c.force), cb.cross(&(-c.force)));
            if L::MOMENTS {
                ti += c.moment;
                tj -= c.moment;
            }
            if write {
                out[k] = PairSlot { f: c.force, ti, tj };
            }
            if !si {
                g.force[i - base] += c.force;
                g.torque[i - base] += ti;
            }
            if !sj {
                g.force[j - base] -= c.force;
                g.torque[j - base] += tj;
            }
        }
        l.sums[c] = d;
    }
}

/// One chunk of wall slots.
pub(super) type WallChunk<'a, L> = (
    &'a [(u16, u32)],
    &'a [u32],
    &'a [<L as ContactLaw>::Params],
    &'a mut [<L as ContactLaw>::History],
    &'a mut [WallSlot],
    &'a mut f64,
);

/// The wall slots cut into chunks of `CHUNK` (fixed: the per-chunk sums, and so the
/// results, do not depend on the thread count).
pub(super) fn wall_chunks<'a, L: ContactLaw>(
    wall_pairs: &'a [(u16, u32)],
    params: &'a [u32],
    table: &'a [L::Params],
    hist: &'a mut [L::History],
    out: &'a mut [WallSlot],
    sums: &'a mut [f64],
) -> impl Iterator<Item = WallChunk<'a, L>> {
    wall_pairs
        .chunks(CHUNK)
        .zip(params.chunks(CHUNK))
        .zip(hist.chunks_mut(CHUNK))
        .zip(out.chunks_mut(CHUNK))
        .zip(sums.iter_mut())
        .map(move |((((a, b), h), o), d)| (a, b, table, h, o, d))
}

/// Forces of one chunk of particle-wall candidates into their slots.
#[inline]
pub(super) fn wall_chunk<L: ContactLaw>(law: &L, dt: f64, p: &Kin, walls: &[Wall], chunk: &mut WallChunk<'_, L>) {
    let (pairs, params, table, hist, out, diss) = chunk;
    let mut d = 0.0;
    for k in 0..pairs.len() {
        let (wi, i) = (pairs[k].0 as usize, pairs[k].1 as usize);
        let wall = &walls[wi];
        let touch = match &wall.shape {
            WallShape::Plane { point, normal } => geom::sphere_plane(&p.pos[i], p.radius[i], point, normal),
            WallShape::Cylinder { center, axis, radius } => {
                geom::sphere_in_cylinder(&p.pos[i], p.radius[i], center, axis, *radius)
            }
        };
        let Some(t) = touch else {
            hist[k] = L::History::default();
            out[k] = WallSlot::default();
            continue;
        };
        let ca = t.normal * t.arm_a;
        let vw = wall.surface_velocity(&t.normal);
        let g = ContactGeom {
            normal: t.normal,
            overlap: t.overlap,
            vrel: p.vel[i] + p.omega[i].cross(&ca) - vw,
            omega_a: p.omega[i],
            omega_b: V3::zeros(),
        };
        let c = law.force(&table[params[k] as usize], &g, &mut hist[k], dt);
        d += c.dissipated;
        let mut torque = ca.cross(&c.force);
        if L::MOMENTS {
            torque += c.moment;
        }
        out[k] = WallSlot {
            f: c.force,
            t: torque,
            vw,
            n: t.normal,
            touching: true,
        };
    }
    **diss = d;
}

/// Force, radial force and contact count of each wall from the slots, in slot order;
/// returns the work the walls did on the particles during the step (J).
pub(super) fn wall_totals(walls: &mut [Wall], wall_pairs: &[(u16, u32)], out: &[WallSlot], dt: f64) -> f64 {
    for wall in walls.iter_mut() {
        wall.force = V3::zeros();
        wall.radial_force = 0.0;
        wall.contacts = 0;
    }
    let mut work = 0.0;
    for (s, &(wi, _)) in out.iter().zip(wall_pairs) {
        if !s.touching {
            continue;
        }
        let wall = &mut walls[wi as usize];
        wall.force -= s.f;
        wall.radial_force -= s.f.dot(&s.n);
        wall.contacts += 1;
        work += s.f.dot(&s.vw) * dt;
    }
    work
}
