//! The law-independent [`Engine`] interface of a [`Simulation`].

use super::*;

impl<L: ContactLaw> Engine for Simulation<L> {
    fn world(&self) -> &World {
        &self.world
    }
    fn world_mut(&mut self) -> &mut World {
        &mut self.world
    }
    fn invalidate_neighbours(&mut self) {
        self.needs_rebuild = true;
    }

    fn compute_forces(&mut self) {
        self.rebuild_if_needed();
        self.contact_forces(true);
        self.gather();
        self.forces_gathered = true;
    }

    fn advance(&mut self) {
        let gather = !self.forces_gathered;
        self.integrate(gather);
        self.forces_gathered = false;
    }

    fn step_with(&mut self, control: &mut dyn FnMut(&mut World)) {
        self.rebuild_if_needed();
        self.contact_forces(false);
        control(&mut self.world);
        // Gathering and integrating in one parallel pass saves a synchronisation.
        self.integrate(true);
        self.forces_gathered = false;
    }

    fn energies(&self) -> Energies {
        let w = &self.world;
        let p = &w.particles;
        let h = 0.5 * w.dt;
        let mut kinetic = 0.0;
        let mut potential = 0.0;
        for i in 0..p.len() {
            let v = p.vel[i] + p.force[i] * (p.inv_mass[i] * h);
            let om = p.omega[i] + p.torque[i] * (p.inv_inertia[i] * h);
            kinetic += 0.5 * p.mass[i] * v.norm_squared() + 0.5 * p.inertia[i] * om.norm_squared();
            potential -= p.mass[i] * w.gravity.dot(&p.pos[i]);
        }
        let mut elastic = 0.0;
        for (k, &[i, j]) in self.pairs.iter().enumerate() {
            let (i, j) = (i as usize, j as usize);
            if w.clumps.same(i, j) {
                continue;
            }
            if let Some(t) = geom::sphere_sphere(&p.pos[i], p.radius[i], &p.pos[j], p.radius[j]) {
                elastic += self
                    .law
                    .elastic_energy(self.pair_params.get(k), t.overlap, &self.pair_hist[k]);
            }
        }
        for k in self.wall_slots_by_wall() {
            let (wi, i) = self.wall_pairs[k];
            let i = i as usize;
            let gap = w.walls[wi as usize].gap(&p.pos[i], p.radius[i]);
            if gap < 0.0 {
                elastic += self
                    .law
                    .elastic_energy(self.wall_params.get(k), -gap, &self.wall_hist[k]);
            }
        }
        let b = &w.bonds;
        for k in 0..b.len() {
            if b.intact[k] {
                let (i, j) = (b.a[k] as usize, b.b[k] as usize);
                elastic += crate::solver::bond::elastic_energy(&b.spec[k], &b.state[k], p.radius[i], p.radius[j]);
            }
        }
        Energies {
            kinetic,
            elastic,
            potential,
            dissipated: self.dissipated,
            external_work: self.external_work,
        }
    }

    fn contact_count(&self) -> (usize, usize) {
        let p = &self.world.particles;
        let pp = self
            .pairs
            .iter()
            .filter(|&&[i, j]| {
                let (i, j) = (i as usize, j as usize);
                if self.world.clumps.same(i, j) {
                    return false;
                }
                let r = p.radius[i] + p.radius[j];
                (p.pos[i] - p.pos[j]).norm_squared() < r * r
            })
            .count();
        let pw = self.wall_out.iter().filter(|s| s.touching).count();
        (pp, pw)
    }

    fn unbalanced_force_ratio(&self) -> f64 {
        self.assert_slots_complete("unbalanced_force_ratio");
        let p = &self.world.particles;
        let (mut net, mut nfree) = (0.0, 0usize);
        for i in 0..p.len() {
            if !p.is_fixed(i) {
                net += p.force[i].norm();
                nfree += 1;
            }
        }
        let (mut cf, mut nc) = (0.0, 0usize);
        for s in &self.pair_out {
            let m = s.f.norm();
            if m > 0.0 {
                cf += m;
                nc += 1;
            }
        }
        for s in self
            .wall_slots_by_wall()
            .map(|k| &self.wall_out[k])
            .filter(|s| s.touching)
        {
            cf += s.f.norm();
            nc += 1;
        }
        if nc == 0 || cf == 0.0 || nfree == 0 {
            return 0.0;
        }
        (net / nfree as f64) / (cf / nc as f64)
    }

    fn critical_dt(&self) -> f64 {
        self.dt_crit
    }
    fn measured_critical_dt(&self) -> f64 {
        self.lanczos_critical_dt(self.damping_beta, self.damping_gamma)
    }
    fn law_name(&self) -> &'static str {
        L::NAME
    }
    fn rebuilds(&self) -> u64 {
        self.rebuilds
    }

    fn memory_bytes(&self) -> usize {
        use std::mem::size_of;
        self.world.particles.bytes()
            + self.world.clumps.bytes()
            + self.pairs.capacity() * size_of::<[u32; 2]>()
            + self.pair_params.bytes()
            + self.pair_hist.capacity() * size_of::<L::History>()
            + self.pair_out.capacity() * size_of::<PairSlot>()
            + (self.first_start.capacity() + self.second_start.capacity() + self.second.capacity()) * 4
            + self.wall_pairs.capacity() * size_of::<(u16, u32)>()
            + self.wall_params.bytes()
            + self.wall_hist.capacity() * size_of::<L::History>()
            + self.wall_out.capacity() * size_of::<WallSlot>()
            + self.ref_pos.capacity() * size_of::<V3>()
            + self.ref_radius.capacity() * 8
            + self.grid.bytes()
            + self.world.bonds.bytes()
            + self.bond_out.capacity() * size_of::<crate::solver::bond::BondOut>()
            + (self.badj.capacity() + self.badj_start.capacity()) * 4
            + self.suppress.capacity()
    }

    fn contacts(&self) -> Vec<ContactRecord> {
        self.assert_slots_complete("contacts");
        let p = &self.world.particles;
        let mut out = Vec::new();
        for (k, &[i, j]) in self.pairs.iter().enumerate() {
            let (iu, ju) = (i as usize, j as usize);
            if self.world.clumps.same(iu, ju) {
                continue;
            }
            if let Some(t) = geom::sphere_sphere(&p.pos[iu], p.radius[iu], &p.pos[ju], p.radius[ju]) {
                out.push(ContactRecord {
                    a: i,
                    b: Some(j),
                    wall: None,
                    point: p.pos[iu] + t.normal * t.arm_a,
                    normal: t.normal,
                    force: self.pair_out[k].f,
                    bond: false,
                });
            }
        }
        for k in self.wall_slots_by_wall() {
            let ((wi, i), s) = (self.wall_pairs[k], &self.wall_out[k]);
            if s.touching {
                let iu = i as usize;
                out.push(ContactRecord {
                    a: i,
                    b: None,
                    wall: Some(wi),
                    point: p.pos[iu] + s.n * p.radius[iu],
                    normal: s.n,
                    force: s.f,
                    bond: false,
                });
            }
        }
        let b = &self.world.bonds;
        if self.bond_out.len() == b.len() {
            for k in 0..b.len() {
                if b.intact[k] {
                    let o = &self.bond_out[k];
                    out.push(ContactRecord {
                        a: b.a[k],
                        b: Some(b.b[k]),
                        wall: None,
                        point: o.point,
                        normal: o.normal,
                        force: o.f,
                        bond: true,
                    });
                }
            }
        }
        out
    }

    fn retime(&mut self) -> Result<f64, Invalid> {
        // Particles of a material not used so far (hydrate) may have come.
        self.resolve_props()?;
        self.dt_crit = self.critical_step();
        let dt = match (self.dt_factor, self.dt_fixed) {
            (Some(f), _) => f * self.dt_crit,
            (None, Some(dt)) if dt <= self.dt_crit => dt,
            (None, dt) => {
                return Err(invalid(
                    "simulation.dt",
                    format!("{:e} s", dt.unwrap_or(f64::NAN)),
                    format!(
                        "at most the critical time step {:e} s with the particles and bonds added (or leave dt out and \
                         set dt_factor)",
                        self.dt_crit
                    ),
                ))
            }
        };
        if !(dt.is_finite() && dt > 0.0) {
            return Err(invalid("simulation.dt", dt, "a positive critical time step"));
        }
        self.world.dt = dt;
        Ok(dt)
    }

    fn add_particles(&mut self, new: &[NewParticle]) {
        let p = &mut self.world.particles;
        for q in new {
            let before = p.len();
            p.push(
                q.pos,
                q.mass_radius,
                q.density,
                q.material,
                V3::zeros(),
                V3::zeros(),
                false,
            );
            p.radius[before] = q.radius;
            if !self.world.clumps.is_empty() {
                self.world.clumps.body_of.push(crate::solver::rigid::NONE);
            }
        }
        self.needs_rebuild = true;
    }

    fn save_state(&self) -> Vec<u8> {
        let s = SavedState {
            law: L::NAME.to_string(),
            world: self.world.clone(),
            dt_crit: self.dt_crit,
            pairs: self.pairs.clone(),
            pair_params: self.pair_params.to_slots(),
            pair_hist: self.pair_hist.clone(),
            wall_pairs: self.wall_pairs.clone(),
            wall_params: self.wall_params.to_slots(),
            wall_hist: self.wall_hist.clone(),
            ref_pos: self.ref_pos.clone(),
            ref_radius: self.ref_radius.clone(),
            wall_ref: self.wall_ref.clone(),
            max_disp: self.max_disp,
            needs_rebuild: self.needs_rebuild,
            rebuilds: self.rebuilds,
            dissipated: self.dissipated,
            external_work: self.external_work,
        };
        bincode::serialize(&s).unwrap_or_default()
    }

    fn worst_overlap(&self) -> Option<Overlap> {
        let p = &self.world.particles;
        let mut worst: Option<Overlap> = None;
        let mut keep = |o: Overlap| {
            if o.fraction > 0.0 && !worst.is_some_and(|w| o.fraction <= w.fraction) {
                worst = Some(o);
            }
        };
        for &[i, j] in &self.pairs {
            let (a, b) = (i as usize, j as usize);
            let d = (p.pos[b] - p.pos[a]).norm();
            let rmin = p.radius[a].min(p.radius[b]);
            if rmin > 0.0 {
                keep(Overlap {
                    fraction: (p.radius[a] + p.radius[b] - d) / rmin,
                    a: i,
                    b: Some(j),
                    wall: None,
                });
            }
        }
        for (k, i) in self.wall_slots_by_wall().map(|k| self.wall_pairs[k]) {
            let r = p.radius[i as usize];
            if let (Some(w), true) = (self.world.walls.get(k as usize), r > 0.0) {
                keep(Overlap {
                    fraction: -w.gap(&p.pos[i as usize], r) / r,
                    a: i,
                    b: None,
                    wall: Some(k),
                });
            }
        }
        worst
    }

    fn load_state(&mut self, bytes: &[u8]) -> Result<(), String> {
        let s: SavedState<L::Params, L::History> =
            bincode::deserialize(bytes).map_err(|e| format!("engine state unreadable: {e}"))?;
        if s.law != L::NAME {
            return Err(format!("the state is of law `{}`, the scene's is `{}`", s.law, L::NAME));
        }
        let n = s.world.particles.len();
        let lists_fit = s.pair_params.len() == s.pairs.len()
            && s.pair_hist.len() == s.pairs.len()
            && s.wall_params.len() == s.wall_pairs.len()
            && s.wall_hist.len() == s.wall_pairs.len()
            && s.pairs.iter().all(|&[i, j]| i < j && (j as usize) < n)
            && s.wall_pairs
                .iter()
                .all(|&(w, i)| (w as usize) < s.world.walls.len() && (i as usize) < n)
            && s.world
                .bonds
                .a
                .iter()
                .chain(&s.world.bonds.b)
                .all(|&i| (i as usize) < n)
            && [
                s.world.bonds.b.len(),
                s.world.bonds.spec.len(),
                s.world.bonds.state.len(),
                s.world.bonds.intact.len(),
            ]
            .iter()
            .all(|&k| k == s.world.bonds.a.len())
            && {
                let p = &s.world.particles;
                [
                    p.vel.len(),
                    p.omega.len(),
                    p.force.len(),
                    p.torque.len(),
                    p.radius.len(),
                    p.mass.len(),
                ]
                .iter()
                .chain(&[
                    p.inv_mass.len(),
                    p.inertia.len(),
                    p.inv_inertia.len(),
                    p.material.len(),
                    p.id.len(),
                ])
                .all(|&k| k == n)
                    && p.material.iter().all(|&m| (m as usize) < s.world.materials.len())
            }
            && s.world
                .walls
                .iter()
                .all(|w| (w.material as usize) < s.world.materials.len())
            && {
                let c = &s.world.clumps;
                c.is_empty()
                    || (c.body_of.len() == n
                        && c.start.len() == c.len() + 1
                        && c.start.last().is_some_and(|&e| e as usize == c.members.len())
                        && c.offset.len() == c.members.len()
                        && c.members.iter().all(|&i| (i as usize) < n)
                        && [
                            c.inertia.len(),
                            c.pos.len(),
                            c.vel.len(),
                            c.angmom.len(),
                            c.orient.len(),
                        ]
                        .iter()
                        .all(|&k| k == c.len()))
            };
        if !lists_fit {
            return Err("engine state inconsistent (list lengths or indices)".into());
        }
        self.world = s.world;
        self.resolve_props().map_err(|e| e.to_string())?;
        self.dt_crit = s.dt_crit;
        self.pairs = s.pairs;
        self.pair_params = ParamTable::from_slots(s.pair_params);
        self.pair_hist = s.pair_hist;
        self.wall_pairs = s.wall_pairs;
        let mut wall_params = s.wall_params;
        self.wall_hist = s.wall_hist;
        if !self.wall_pairs.is_sorted_by_key(wall_key) {
            // A state of a version that kept the candidates by wall: the same slots in
            // this version's order (stable: a wall's particles keep their order).
            let mut order: Vec<usize> = (0..self.wall_pairs.len()).collect();
            order.sort_by_key(|&k| wall_key(&self.wall_pairs[k]));
            self.wall_pairs = order.iter().map(|&k| self.wall_pairs[k]).collect();
            wall_params = order.iter().map(|&k| wall_params[k]).collect();
            self.wall_hist = order.iter().map(|&k| self.wall_hist[k]).collect();
        }
        self.wall_params = ParamTable::from_slots(wall_params);
        self.ref_pos = s.ref_pos;
        self.ref_radius = s.ref_radius;
        self.wall_ref = s.wall_ref;
        self.max_disp = s.max_disp;
        self.needs_rebuild = s.needs_rebuild;
        self.rebuilds = s.rebuilds;
        self.dissipated = s.dissipated;
        self.external_work = s.external_work;
        self.forces_gathered = false;
        self.bonds_indexed = usize::MAX;
        self.index_lists();
        Ok(())
    }

    fn remove_particles(&mut self, keep: &[bool]) {
        let n = self.world.particles.len();
        let mut map = vec![None; n];
        let mut next = 0u32;
        for (i, m) in map.iter_mut().enumerate() {
            if keep.get(i).copied().unwrap_or(true) {
                *m = Some(next);
                next += 1;
            }
        }
        if next as usize == n {
            return;
        }
        self.world.particles.retain(keep);
        self.world.bonds.remap(&map);
        if !self.world.clumps.is_empty() {
            let w = &mut self.world;
            // Only the remap's own slots are used: it cannot fail.
            // The map is injective onto the survivors, whose inverse masses the remap
            // restores before rebuilding: no error is possible.
            w.clumps
                .remap(&mut w.particles, &map)
                .expect("a removal's map renumbers clump members validly");
        }
        // Contact lists renumbered (the map is monotone: the lists stay sorted), so the
        // rebuild carries the survivors' histories over.
        let (mut pairs, mut params, mut hist) = (Vec::new(), Vec::new(), Vec::new());
        for (k, &[i, j]) in self.pairs.iter().enumerate() {
            if let (Some(a), Some(b)) = (map[i as usize], map[j as usize]) {
                pairs.push([a, b]);
                params.push(*self.pair_params.get(k));
                hist.push(self.pair_hist[k]);
            }
        }
        (self.pairs, self.pair_params, self.pair_hist) = (pairs, ParamTable::from_slots(params), hist);
        let (mut wp, mut wpar, mut wh) = (Vec::new(), Vec::new(), Vec::new());
        for (k, &(w, i)) in self.wall_pairs.iter().enumerate() {
            if let Some(a) = map[i as usize] {
                wp.push((w, a));
                wpar.push(*self.wall_params.get(k));
                wh.push(self.wall_hist[k]);
            }
        }
        (self.wall_pairs, self.wall_params, self.wall_hist) = (wp, ParamTable::from_slots(wpar), wh);
        self.bonds_indexed = usize::MAX;
        self.needs_rebuild = true;
    }
}
