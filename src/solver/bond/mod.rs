//! Bonds between particles (SI units): the parallel bond of Potyondy & Cundall (2004)
//! as PFC3D uses it, and a force-only cohesive bond matching YADE's CohFrictMat.
//!
//! A bond joins particles A and B (slots in the particle arrays). Its radius is
//! `R = lambda min(rA, rB)`, recomputed from the current radii at every step (so a
//! shrinking hydrate particle weakens and softens its bonds), with
//! `A = pi R^2`, `I = pi R^4 / 4`, `J = pi R^4 / 2`. The bond point lies on the line of
//! centres, midway through the gap or overlap; `n` points from A to B.
//!
//! **Parallel** (acts in parallel with the contact law of the pair), every step with the
//! relative velocity `v` of A's material point at the bond with respect to B's, and the
//! relative spin `w = omegaA - omegaB`:
//! - `Fn += kn A (v . n) dt` (normal force, compression positive; the force on A is
//!   `-Fn n`);
//! - `Fs = rot(Fs) - ks A v_t dt` (shear force on A, `v_t` the in-plane part of `v`);
//! - `Mt -= ks J (w . n) dt` (twisting moment on A about `n`);
//! - `Ms = rot(Ms) - kn I w_t dt` (bending moment on A);
//! - `rot` turns the stored vectors with the contact plane (PFC's rotation, as the
//!   linear contact's shear spring: [`crate::solver::contact::rotate_tangential`]);
//! - peak stresses on the periphery `sigma = -Fn / A + |Ms| R / I` (tension positive) and
//!   `tau = |Fs| / A + |Mt| R / J`; the bond breaks when `sigma >= sigma_c` (tension)
//!   or else `tau >= tau_c` (shear); its force and moment then vanish.
//!
//! **Cohesive** (force only, YADE's `CohFrictMat` with
//! `Law2_ScGeom6D_CohFrictPhys_CohesionMoment` and its moment springs off): while intact
//! the bond *is* the pair's interaction (the contact law of the pair is suspended), one
//! normal spring in tension and compression and one shear spring,
//! the same increments as above without moments; it breaks when the tension
//! `-Fn >= sigma_c A` or `|Fs| >= tau_c A` (YADE's normalAdhesion and shearAdhesion; the
//! decks write these forces per interaction). After the break the pair is an ordinary
//! contact.
//!
//! Bond stiffnesses `kn`, `ks` are per unit area (Pa/m). Breaks are logged with step,
//! time, position, the two particles' ids and the mode.

use crate::solver::contact::{rotate_tangential, ContactGeom, ShearRotation};
use crate::V3;
use std::f64::consts::PI;

/// Bond law.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum BondLaw {
    /// Potyondy & Cundall's parallel bond (PFC3D): force and moment, in parallel with the
    /// contact; breaks on the peak stress of the bond periphery (see `bond`).
    #[default]
    Parallel,
    /// A force-only cohesive bond that carries the pair's whole interaction while intact,
    /// like YADE's CohFrictMat (see `bond`).
    Cohesive,
}

/// Parameters of one bond, fixed at its creation.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BondSpec {
    /// Parallel or cohesive.
    pub law: BondLaw,
    /// Normal stiffness per unit area, Pa/m.
    pub kn: f64,
    /// Shear stiffness per unit area, Pa/m.
    pub ks: f64,
    /// Bond radius over the smaller particle radius.
    pub lambda: f64,
    /// Tensile strength, Pa.
    pub sigma_c: f64,
    /// Shear strength, Pa.
    pub tau_c: f64,
}

/// What a bond carries (on particle A), updated incrementally.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BondState {
    /// Normal force, N, compression positive (force on A is `-fn n`).
    pub fn_: f64,
    /// Shear force on A, N (in the bond plane).
    pub fs: V3,
    /// Twisting moment on A about the normal, N m.
    pub mt: f64,
    /// Bending moment on A, N m (in the bond plane).
    pub ms: V3,
}

/// How a bond broke.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BreakMode {
    /// Peak tensile stress reached the normal strength.
    Tension,
    /// Peak shear stress reached the shear strength.
    Shear,
}

/// One break, for the log.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BreakEvent {
    /// Step of the break.
    pub step: u64,
    /// Simulated time, s.
    pub time: f64,
    /// Bond point, m.
    pub position: [f64; 3],
    /// Stable ids of the two particles.
    pub ids: [u32; 2],
    /// Mode.
    pub mode: BreakMode,
    /// Peak tensile and shear stress at the break, Pa.
    pub stresses: [f64; 2],
}

/// All bonds of a world, one array per quantity.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Bonds {
    /// Particle A (slot), the smaller slot of the two.
    pub a: Vec<u32>,
    /// Particle B (slot).
    pub b: Vec<u32>,
    /// Parameters.
    pub spec: Vec<BondSpec>,
    /// Carried force and moment.
    pub state: Vec<BondState>,
    /// False once broken (broken bonds stay in the arrays and carry nothing).
    pub intact: Vec<bool>,
    /// Every break so far, in the order they happened (bond index order within a step).
    pub breaks: Vec<BreakEvent>,
    /// Bonds removed with a particle (dissociation), not broken.
    pub removed: usize,
}

impl Bonds {
    /// Number of bonds ever made (intact or broken).
    pub fn len(&self) -> usize {
        self.a.len()
    }
    /// True when no bond was ever made.
    pub fn is_empty(&self) -> bool {
        self.a.is_empty()
    }
    /// Intact bonds.
    pub fn intact_count(&self) -> usize {
        self.intact.iter().filter(|&&x| x).count()
    }
    /// Add an unloaded bond between slots `i` and `j` (any order).
    pub fn push(&mut self, i: u32, j: u32, spec: BondSpec) {
        let (a, b) = if i < j { (i, j) } else { (j, i) };
        self.a.push(a);
        self.b.push(b);
        self.spec.push(spec);
        self.state.push(BondState::default());
        self.intact.push(true);
    }
    /// Keep the bonds whose particles both survive a compaction of the particle arrays
    /// (`map[old] = Some(new)`), renumbered; the others count as removed.
    pub fn remap(&mut self, map: &[Option<u32>]) {
        let old = std::mem::take(self);
        let mut removed = old.removed;
        for k in 0..old.len() {
            match (map[old.a[k] as usize], map[old.b[k] as usize]) {
                (Some(a), Some(b)) => {
                    self.a.push(a.min(b));
                    self.b.push(a.max(b));
                    self.spec.push(old.spec[k]);
                    self.state.push(old.state[k]);
                    self.intact.push(old.intact[k]);
                }
                _ => removed += old.intact[k] as usize,
            }
        }
        self.breaks = old.breaks;
        self.removed = removed;
    }
    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.a.capacity() * 8
            + self.spec.capacity() * std::mem::size_of::<BondSpec>()
            + self.state.capacity() * std::mem::size_of::<BondState>()
            + self.intact.capacity()
            + self.breaks.capacity() * std::mem::size_of::<BreakEvent>()
    }
}

/// Bond radius, area, moment of inertia and polar moment for particle radii `ra`, `rb`.
#[inline(always)]
pub fn section(spec: &BondSpec, ra: f64, rb: f64) -> (f64, f64, f64, f64) {
    let r = spec.lambda * ra.min(rb);
    let r2 = r * r;
    (r, PI * r2, 0.25 * PI * r2 * r2, 0.5 * PI * r2 * r2)
}

/// Per-area stiffness (Pa/m) giving a bond of total stiffness `k_total` (N/m) at radii
/// `ra`, `rb`.
pub fn per_area(k_total: f64, lambda: f64, ra: f64, rb: f64) -> f64 {
    let r = lambda * ra.min(rb);
    k_total / (PI * r * r)
}

/// Kinematics of the two particles of a bond.
#[derive(Clone, Copy, Debug)]
pub struct Pair {
    /// Centres, m.
    pub xa: V3,
    /// Centre of B, m.
    pub xb: V3,
    /// Radii, m.
    pub ra: f64,
    /// Radius of B, m.
    pub rb: f64,
    /// Velocities, m/s.
    pub va: V3,
    /// Velocity of B, m/s.
    pub vb: V3,
    /// Angular velocities, rad/s.
    pub wa: V3,
    /// Angular velocity of B, rad/s.
    pub wb: V3,
}

/// What one bond exerts this step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BondOut {
    /// Force on A, N (B gets the opposite).
    pub f: V3,
    /// Torque on A, N m.
    pub ta: V3,
    /// Torque on B, N m.
    pub tb: V3,
    /// Set when the bond broke this step.
    pub broke: Option<BreakMode>,
    /// Peak tensile and shear stress, Pa.
    pub stresses: [f64; 2],
    /// Bond point, m.
    pub point: V3,
    /// Unit normal from A to B.
    pub normal: V3,
}

/// Advance one intact bond by `dt`: update `state` from the relative motion, check the
/// strength, return the force and torques (zero if it broke; `state` is then zeroed).
#[inline]
pub fn advance(spec: &BondSpec, state: &mut BondState, p: &Pair, dt: f64) -> BondOut {
    let d = p.xb - p.xa;
    let dist = d.norm();
    if dist.is_nan() || dist <= 0.0 {
        return BondOut::default();
    }
    let n = d / dist;
    // Bond point midway through the gap (or overlap).
    let arm_a = p.ra + 0.5 * (dist - p.ra - p.rb);
    let ca = n * arm_a;
    let cb = ca - d;
    let v = (p.va + p.wa.cross(&ca)) - (p.vb + p.wb.cross(&cb));
    let (r, area, inertia, polar) = section(spec, p.ra, p.rb);
    let vn = v.dot(&n);
    let vt = v - n * vn;
    let g = ContactGeom {
        normal: n,
        overlap: 0.0,
        vrel: v,
        omega_a: p.wa,
        omega_b: p.wb,
    };
    state.fn_ += spec.kn * area * vn * dt;
    state.fs = rotate_tangential(state.fs, &g, ShearRotation::Rotate, dt) - vt * (spec.ks * area * dt);
    let parallel = spec.law == BondLaw::Parallel;
    if parallel {
        let w = p.wa - p.wb;
        let wn = w.dot(&n);
        state.mt -= spec.ks * polar * wn * dt;
        state.ms = rotate_tangential(state.ms, &g, ShearRotation::Rotate, dt) - (w - n * wn) * (spec.kn * inertia * dt);
    }
    let stresses = peak_stresses(spec, state, r, area, inertia, polar);
    let broke = if stresses[0] >= spec.sigma_c {
        Some(BreakMode::Tension)
    } else if stresses[1] >= spec.tau_c {
        Some(BreakMode::Shear)
    } else {
        None
    };
    let point = p.xa + ca;
    if broke.is_some() || area.is_nan() || area <= 0.0 {
        *state = BondState::default();
        return BondOut {
            broke: broke.or(Some(BreakMode::Tension)),
            stresses,
            point,
            normal: n,
            ..BondOut::default()
        };
    }
    let f = -n * state.fn_ + state.fs;
    let m = n * state.mt + state.ms;
    BondOut {
        f,
        ta: ca.cross(&f) + m,
        tb: cb.cross(&(-f)) - m,
        broke: None,
        stresses,
        point,
        normal: n,
    }
}

/// Peak tensile and shear stresses on the bond periphery, Pa (cohesive: force only, so
/// the mean stresses `-Fn / A` and `|Fs| / A`).
#[inline(always)]
pub fn peak_stresses(spec: &BondSpec, s: &BondState, r: f64, area: f64, inertia: f64, polar: f64) -> [f64; 2] {
    if area.is_nan() || area <= 0.0 {
        return [f64::INFINITY, f64::INFINITY];
    }
    let mut sigma = -s.fn_ / area;
    let mut tau = s.fs.norm() / area;
    if spec.law == BondLaw::Parallel {
        sigma += s.ms.norm() * r / inertia;
        tau += s.mt.abs() * r / polar;
    }
    [sigma, tau]
}

/// Elastic energy stored in a bond, J.
pub fn elastic_energy(spec: &BondSpec, s: &BondState, ra: f64, rb: f64) -> f64 {
    let (_, area, inertia, polar) = section(spec, ra, rb);
    let q = |x2: f64, k: f64| if k > 0.0 { 0.5 * x2 / k } else { 0.0 };
    q(s.fn_ * s.fn_, spec.kn * area)
        + q(s.fs.norm_squared(), spec.ks * area)
        + q(s.mt * s.mt, spec.ks * polar)
        + q(s.ms.norm_squared(), spec.kn * inertia)
}

/// Stiffness a bond adds to each of its particles for the critical time step:
/// translational (N/m) and rotational (N m / rad, about the particle of radius `r_own`).
pub fn stiffness(spec: &BondSpec, ra: f64, rb: f64, r_own: f64) -> (f64, f64) {
    let (_, area, inertia, polar) = section(spec, ra, rb);
    let tran = spec.kn.max(spec.ks) * area;
    let mut rot = spec.ks * area * r_own * r_own;
    if spec.law == BondLaw::Parallel {
        rot += (spec.kn * inertia).max(spec.ks * polar);
    }
    (tran, rot)
}

#[cfg(test)]
mod tests;
