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
    pub(super) pair_out: &'a [PairSlot],
    pub(super) wadj_start: &'a [u32],
    pub(super) wadj: &'a [u32],
    pub(super) wall_out: &'a [WallSlot],
}

impl Slots<'_> {
    /// Net force and torque on particle `i` of mass `mass`: gravity, its pair slots
    /// in slot order, then its wall slots in slot order.
    #[inline(always)]
    pub(super) fn net(&self, i: usize, mass: f64) -> (V3, V3) {
        let mut f = self.gravity * mass;
        let mut t = V3::zeros();
        // In slot order a particle is the second of its pairs before it is the first of
        // any, (k, i) < (i, j) for k < i: so this is slot order, without a branch.
        for &e in &self.second[self.second_start[i] as usize..self.second_start[i + 1] as usize] {
            let s = &self.pair_out[e as usize];
            f -= s.f;
            t += s.tj;
        }
        for s in &self.pair_out[self.first_start[i] as usize..self.first_start[i + 1] as usize] {
            f += s.f;
            t += s.ti;
        }
        for &e in &self.wadj[self.wadj_start[i] as usize..self.wadj_start[i + 1] as usize] {
            let s = &self.wall_out[e as usize];
            f += s.f;
            t += s.t;
        }
        if !self.badj_start.is_empty() {
            for &e in &self.badj[self.badj_start[i] as usize..self.badj_start[i + 1] as usize] {
                let s = &self.bond_out[(e & !J_FLAG) as usize];
                if e & J_FLAG == 0 {
                    f += s.f;
                    t += s.ta;
                } else {
                    f -= s.f;
                    t += s.tb;
                }
            }
        }
        (f, t)
    }
}

/// One chunk of pair slots (`CHUNK` of them, chunk `c`): the chunk's items, in slot
/// order.
pub(super) type PairChunk<'a, L> = (
    usize,
    &'a [[u32; 2]],
    &'a [<L as ContactLaw>::Params],
    &'a mut [<L as ContactLaw>::History],
    &'a mut [PairSlot],
    &'a mut f64,
);

/// One chunk of wall slots.
pub(super) type WallChunk<'a, L> = (
    &'a [(u16, u32)],
    &'a [<L as ContactLaw>::Params],
    &'a mut [<L as ContactLaw>::History],
    &'a mut [WallSlot],
    &'a mut f64,
);

/// The pair slots cut into chunks of `CHUNK` (fixed: the per-chunk sums, and so the
/// results, do not depend on the thread count).
pub(super) fn pair_chunks<'a, L: ContactLaw>(
    pairs: &'a [[u32; 2]],
    params: &'a [L::Params],
    hist: &'a mut [L::History],
    out: &'a mut [PairSlot],
    sums: &'a mut [f64],
) -> Vec<PairChunk<'a, L>> {
    pairs
        .chunks(CHUNK)
        .zip(params.chunks(CHUNK))
        .zip(hist.chunks_mut(CHUNK))
        .zip(out.chunks_mut(CHUNK))
        .zip(sums.iter_mut())
        .enumerate()
        .map(|(c, ((((a, b), h), o), d))| (c, a, b, h, o, d))
        .collect()
}

/// The wall slots cut into chunks of `CHUNK`.
pub(super) fn wall_chunks<'a, L: ContactLaw>(
    wall_pairs: &'a [(u16, u32)],
    params: &'a [L::Params],
    hist: &'a mut [L::History],
    out: &'a mut [WallSlot],
    sums: &'a mut [f64],
) -> Vec<WallChunk<'a, L>> {
    wall_pairs
        .chunks(CHUNK)
        .zip(params.chunks(CHUNK))
        .zip(hist.chunks_mut(CHUNK))
        .zip(out.chunks_mut(CHUNK))
        .zip(sums.iter_mut())
        .map(|((((a, b), h), o), d)| (a, b, h, o, d))
        .collect()
}

/// Forces of one chunk of particle pairs into its slots, and the energy the chunk
/// dissipated into its sum.
#[inline]
pub(super) fn pair_chunk<L: ContactLaw>(
    law: &L,
    dt: f64,
    p: &Particles,
    suppress: &[bool],
    chunk: &mut PairChunk<'_, L>,
) {
    let (pos, vel, omega, radius) = (&p.pos, &p.vel, &p.omega, &p.radius);
    let (c, pairs, params, hist, out, diss) = chunk;
    let mut d = 0.0;
    for k in 0..pairs.len() {
        if !suppress.is_empty() && suppress[*c * CHUNK + k] {
            // An intact cohesive bond is this pair's interaction.
            hist[k] = L::History::default();
            out[k] = PairSlot::default();
            continue;
        }
        let [i, j] = pairs[k];
        let (i, j) = (i as usize, j as usize);
        let Some(t) = geom::sphere_sphere(&pos[i], radius[i], &pos[j], radius[j]) else {
            hist[k] = L::History::default();
            out[k] = PairSlot::default();
            continue;
        };
        let ca = t.normal * t.arm_a;
        let cb = -t.normal * t.arm_b;
        let g = ContactGeom {
            normal: t.normal,
            overlap: t.overlap,
            vrel: (vel[i] + omega[i].cross(&ca)) - (vel[j] + omega[j].cross(&cb)),
            omega_a: omega[i],
            omega_b: omega[j],
        };
        let c = law.force(&params[k], &g, &mut hist[k], dt);
        d += c.dissipated;
        let (mut ti, mut tj) = (ca.cross(&c.force), cb.cross(&(-c.force)));
        if L::MOMENTS {
            ti += c.moment;
            tj -= c.moment;
        }
        out[k] = PairSlot { f: c.force, ti, tj };
    }
    **diss = d;
}

/// Forces of one chunk of particle-wall candidates into their slots.
#[inline]
pub(super) fn wall_chunk<L: ContactLaw>(law: &L, dt: f64, p: &Particles, walls: &[Wall], chunk: &mut WallChunk<'_, L>) {
    let (pairs, params, hist, out, diss) = chunk;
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
        let c = law.force(&params[k], &g, &mut hist[k], dt);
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
