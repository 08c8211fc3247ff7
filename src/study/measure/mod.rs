//! Measurements of a cylindrical triaxial specimen and contact-based cross-checks.
//!
//! The specimen: particles between a rigid frictionless bottom platen (a plane wall
//! with normal `+z`), a top platen (a plane wall with normal `-z`) and inside a
//! cylindrical wall about the z axis.
//!
//! Conventions (soil mechanics): stresses and strains are **compression positive**;
//! SI units throughout (m, N, Pa; strains and ratios dimensionless).
//!
//! - [`love_weber`]: the average stress tensor from the contact forces;
//! - [`triaxial_state`]: boundary stresses (from the wall forces), strains, porosity,
//!   void ratio and coordination numbers;
//! - [`coordination`]: the coordination numbers alone, from a contact list;
//! - [`interior_porosity`]: porosity inside a measurement cylinder away from the walls
//!   (PFC's "measurement sphere" practice, with a cylinder).

use crate::solver::engine::{ContactRecord, World};
use crate::solver::world::{Particles, WallShape};
use crate::V3;
use nalgebra::Matrix3;
use std::f64::consts::PI;

/// Errors from reading the specimen's walls.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeasureError {
    /// A wall index is out of range.
    #[error("walls[{index}] (the {role}) does not exist: the world has {count} walls")]
    MissingWall {
        /// The index asked for.
        index: usize,
        /// `top platen`, `bottom platen` or `cylinder`.
        role: &'static str,
        /// Number of walls in the world.
        count: usize,
    },
    /// A wall has the wrong shape (a platen must be a plane, the lateral wall a cylinder).
    #[error("walls[{index}] (the {role}) is a {found}, expected a {expected}")]
    WrongShape {
        /// The wall's index.
        index: usize,
        /// `top platen`, `bottom platen` or `cylinder`.
        role: &'static str,
        /// `plane` or `cylinder`.
        expected: &'static str,
        /// `plane` or `cylinder`.
        found: &'static str,
    },
    /// A wall is not oriented as the specimen requires (bottom normal `+z`, top normal
    /// `-z`, cylinder axis along z), within 1e-6 in the unit vector.
    #[error("walls[{index}] (the {role}) has {what} {found:?}, expected {expected}")]
    Orientation {
        /// The wall's index.
        index: usize,
        /// `top platen`, `bottom platen` or `cylinder`.
        role: &'static str,
        /// `normal` or `axis`.
        what: &'static str,
        /// The vector found.
        found: [f64; 3],
        /// The vector expected, in words.
        expected: &'static str,
    },
    /// Height or radius not positive (top platen below the bottom one, or a collapsed
    /// cylinder).
    #[error("degenerate specimen: height {height} m, radius {radius} m (both must be positive)")]
    Degenerate {
        /// `z_top - z_bottom`, m.
        height: f64,
        /// Cylinder radius, m.
        radius: f64,
    },
}

// ---------------------------------------------------------------- Love-Weber

/// Average stress tensor of the particles from their contact forces (Love-Weber), Pa,
/// **compression positive**:
///
/// ```text
/// sigma_ij = -(1/V) sum_p sum_{c in p} (x_c - x_p)_i f_j(c on p),   then symmetrised
///            (sigma + sigma^T) / 2
/// ```
///
/// with `V = volume` (m^3; for a triaxial specimen `pi R^2 H`), `x_p` the particle's
/// centre, `x_c = record.point` the contact point and `f(c on p)` the contact force
/// on `p` (N).
///
/// Each record enters as follows:
/// - particle-particle (`b = Some(B)`): `record.force` acts on A and `-record.force` on
///   B, so the record adds `(x_c - x_A) f + (x_c - x_B) (-f) = (x_B - x_A) f` (the
///   branch vector times the force on A; computed in this form, without cancellation);
/// - particle-wall (`b = None`): counted once, for the particle: `(x_c - x_A) f`.
///
/// Indices `a` and `b` refer to the arrays of `particles`. Fixed particles count like
/// any other; one that carries a net force acts as part of the boundary, and the
/// equilibrium argument below does not cover it.
///
/// **Why this is the boundary stress at equilibrium.** The mean Cauchy stress over a
/// volume without body forces is the boundary average `(1/V) ∮ x (outer) t dS` (divergence
/// theorem with `div sigma = 0`). For the particles: write `sum_p sum_c (x_c - x_p) f =
/// sum_p sum_c x_c f - sum_p x_p (sum_c f)`. At static equilibrium without gravity,
/// `sum_c f = 0` for each particle, so the second term vanishes; in the first, the two
/// ends of an internal contact have the same point `x_c` and opposite forces and cancel,
/// leaving only the wall contacts: `sigma = -(1/V) sum_walls x_c f(on p) = (1/V)
/// sum_walls x_c f(on wall)`, the boundary average with the sign flipped for compression
/// positive. Moment equilibrium of each particle makes the unsymmetrised sum symmetric,
/// so symmetrising removes only dynamic noise. For the triaxial specimen this gives
/// `sigma_zz = F_platen H_c / (pi R^2 H)` and `(sigma_xx + sigma_yy)/2 = F_radial R_c /
/// (2 pi R^2 H)`, i.e. the platen and cylinder stresses of [`triaxial_state`], up to
/// `H_c / H` and `R_c / R` where `H_c`, `R_c` are the distances between the wall
/// contact points: the engine records a wall contact at the sphere surface `x_p + r n`,
/// which lies inside the wall by the overlap, a relative difference of order
/// overlap / H. Away from equilibrium (inertia) or with gravity, the two differ by the
/// particles' `sum m (a - g) x`.
pub fn love_weber(contacts: &[ContactRecord], particles: &Particles, volume: f64) -> [[f64; 3]; 3] {
    let mut s = Matrix3::<f64>::zeros();
    for c in contacts {
        let xa = particles.pos[c.a as usize];
        let branch = match c.b {
            Some(b) => particles.pos[b as usize] - xa,
            None => c.point - xa,
        };
        s += branch * c.force.transpose();
    }
    let s = (s + s.transpose()) * (-0.5 / volume);
    let mut out = [[0.0; 3]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = s[(i, j)];
        }
    }
    out
}

// ---------------------------------------------------------------- coordination

/// Coordination numbers from a contact list (dimensionless counts).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Coordination {
    /// Number of particles `N`.
    pub particles: usize,
    /// Particle-particle contacts `Cpp` (records with `b = Some`).
    pub contacts: usize,
    /// `Z = 2 Cpp / N` (0 when N = 0).
    pub coordination: f64,
    /// Thornton's mechanical coordination number `Zm = (2 Cpp - N1) / (N - N0 - N1)`
    /// (0 when every particle has at most one contact).
    pub mechanical: f64,
    /// `N0`: particles with no particle-particle contact.
    pub n0: usize,
    /// `N1`: particles with exactly one particle-particle contact.
    pub n1: usize,
    /// Rattlers `N0 + N1`.
    pub rattlers: usize,
}

/// Coordination numbers of `n` particles from their contact records.
///
/// Only particle-particle records count, both in `Cpp` and in each particle's number
/// of contacts; wall contacts are ignored (so a particle with one particle contact and
/// held against a wall is counted in `N1`). This keeps `Zm` consistent: removing the
/// `N1` particles removes exactly `N1` contact ends from `2 Cpp`. Thornton's
/// definition is applied once, not iterated (a particle left with one contact after
/// its neighbours are removed is not removed in turn).
///
/// Record indices must be below `n`.
pub fn coordination(contacts: &[ContactRecord], n: usize) -> Coordination {
    let mut count = vec![0u32; n];
    let mut cpp = 0usize;
    for c in contacts {
        if c.bond {
            continue;
        }
        if let Some(b) = c.b {
            cpp += 1;
            count[c.a as usize] += 1;
            count[b as usize] += 1;
        }
    }
    let n0 = count.iter().filter(|&&k| k == 0).count();
    let n1 = count.iter().filter(|&&k| k == 1).count();
    let coordination = if n > 0 { 2.0 * cpp as f64 / n as f64 } else { 0.0 };
    let rest = n - n0 - n1;
    let mechanical = if rest > 0 {
        (2 * cpp - n1) as f64 / rest as f64
    } else {
        0.0
    };
    Coordination {
        particles: n,
        contacts: cpp,
        coordination,
        mechanical,
        n0,
        n1,
        rattlers: n0 + n1,
    }
}

// ---------------------------------------------------------------- triaxial state

/// Dimensions of the specimen at the start of the stage from which strains are
/// measured.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Reference {
    /// Height `H0 = z_top - z_bottom`, m.
    pub height0: f64,
    /// Radius `R0` of the cylindrical wall, m.
    pub radius0: f64,
}

impl Reference {
    /// The dimensions of a measured state, to measure later strains from.
    pub fn at(s: &TriaxialState) -> Reference {
        Reference {
            height0: s.height,
            radius0: s.radius,
        }
    }

    /// The current dimensions of the specimen in `world` (same wall indices and checks
    /// as [`triaxial_state`]), to measure later strains from.
    pub fn of(world: &World, top: usize, bottom: usize, cylinder: usize) -> Result<Reference, MeasureError> {
        let g = Geometry::read(world, top, bottom, cylinder)?;
        Ok(Reference {
            height0: g.height,
            radius0: g.radius,
        })
    }
}

/// State of a triaxial specimen. Stresses in Pa, lengths in m, volume in m^3, strains
/// and ratios dimensionless; compression positive.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TriaxialState {
    /// Axial stress `(|F_top . z| + |F_bottom . z|) / 2 / (pi R^2)`, Pa: the mean of the
    /// two platen forces over the cross-section.
    pub sigma_a: f64,
    /// Radial stress `F_radial / (2 pi R H)`, Pa, with `F_radial` the cylinder's
    /// [`crate::solver::world::Wall::radial_force`] (sum of the outward radial components).
    pub sigma_r: f64,
    /// Mean stress `(sigma_a + 2 sigma_r) / 3`, Pa.
    pub p: f64,
    /// Deviator stress `sigma_a - sigma_r`, Pa.
    pub q: f64,
    /// Height `H = z_top - z_bottom` from the platens' plane points, m.
    pub height: f64,
    /// Radius `R` of the cylindrical wall, m.
    pub radius: f64,
    /// Volume `V = pi R^2 H`, m^3.
    pub volume: f64,
    /// Axial strain `1 - H / H0`.
    pub eps_a: f64,
    /// Volumetric strain `1 - R^2 H / (R0^2 H0)`.
    pub eps_v: f64,
    /// Porosity `n = 1 - Vs / V`, `Vs` the sum of the sphere volumes.
    pub porosity: f64,
    /// Void ratio `e = (V - Vs) / Vs`.
    pub void_ratio: f64,
    /// Coordination number `Z = 2 Cpp / N` (particle-particle contacts only).
    pub coordination: f64,
    /// Mechanical coordination number `Zm = (2 Cpp - N1) / (N - N0 - N1)` (Thornton).
    pub mechanical_coordination: f64,
    /// Rattlers `N0 + N1`: particles with fewer than two particle-particle contacts.
    pub rattlers: usize,
}

/// Platen and cylinder geometry after the checks.
struct Geometry {
    z_top: f64,
    z_bottom: f64,
    height: f64,
    radius: f64,
}

const TOP: &str = "top platen";
const BOTTOM: &str = "bottom platen";
const CYLINDER: &str = "cylinder";
/// Tolerance on the unit normals and axis.
const ORIENTATION_TOL: f64 = 1e-6;

fn shape_name(s: &WallShape) -> &'static str {
    match s {
        WallShape::Plane { .. } => "plane",
        WallShape::Cylinder { .. } => "cylinder",
    }
}

impl Geometry {
    fn read(world: &World, top: usize, bottom: usize, cylinder: usize) -> Result<Geometry, MeasureError> {
        let count = world.walls.len();
        let wall = |index: usize, role: &'static str| {
            world
                .walls
                .get(index)
                .ok_or(MeasureError::MissingWall { index, role, count })
        };
        let plane = |index: usize, role: &'static str, expected_n: V3, expected: &'static str| {
            let w = wall(index, role)?;
            match &w.shape {
                WallShape::Plane { point, normal } => {
                    if (normal - expected_n).norm() > ORIENTATION_TOL {
                        return Err(MeasureError::Orientation {
                            index,
                            role,
                            what: "normal",
                            found: [normal.x, normal.y, normal.z],
                            expected,
                        });
                    }
                    Ok(point.z)
                }
                other => Err(MeasureError::WrongShape {
                    index,
                    role,
                    expected: "plane",
                    found: shape_name(other),
                }),
            }
        };
        let z_top = plane(top, TOP, -V3::z(), "(0, 0, -1)")?;
        let z_bottom = plane(bottom, BOTTOM, V3::z(), "(0, 0, 1)")?;
        let w = wall(cylinder, CYLINDER)?;
        let radius = match &w.shape {
            WallShape::Cylinder { axis, radius, .. } => {
                if axis.cross(&V3::z()).norm() > ORIENTATION_TOL {
                    return Err(MeasureError::Orientation {
                        index: cylinder,
                        role: CYLINDER,
                        what: "axis",
                        found: [axis.x, axis.y, axis.z],
                        expected: "along z",
                    });
                }
                *radius
            }
            other => {
                return Err(MeasureError::WrongShape {
                    index: cylinder,
                    role: CYLINDER,
                    expected: "cylinder",
                    found: shape_name(other),
                })
            }
        };
        let height = z_top - z_bottom;
        if !(height > 0.0 && radius > 0.0) {
            return Err(MeasureError::Degenerate { height, radius });
        }
        Ok(Geometry {
            z_top,
            z_bottom,
            height,
            radius,
        })
    }
}

/// Stresses, strains, porosity and coordination of a triaxial specimen.
///
/// `top`, `bottom` and `cylinder` index `world.walls`: the top platen (plane, normal
/// `-z`), the bottom platen (plane, normal `+z`) and the lateral wall (cylinder, axis
/// along z). An index out of range, a wall of the wrong shape or orientation, or a
/// non-positive height or radius is an error naming the wall. The wall forces are those
/// of the last step ([`crate::solver::world::Wall::force`], `radial_force`), so call this after
/// the forces were computed; `contacts` (e.g. [`crate::solver::engine::Engine::contacts`]) only
/// feed the coordination numbers. Strains are measured from `reference`.
///
/// Definitions (see the fields of [`TriaxialState`]):
/// - `H = z_top - z_bottom` (the platens' plane points), `R` the cylinder radius,
///   `V = pi R^2 H`;
/// - `sigma_a = (|F_top . z| + |F_bottom . z|) / 2 / (pi R^2)`,
///   `sigma_r = F_radial / (2 pi R H)`, `p = (sigma_a + 2 sigma_r) / 3`,
///   `q = sigma_a - sigma_r`;
/// - `eps_a = 1 - H / H0`, `eps_v = 1 - R^2 H / (R0^2 H0)` (compression positive,
///   finite: the relative change of length and volume);
/// - porosity `n = 1 - Vs / V` and void ratio `e = (V - Vs) / Vs` with `Vs` the sum of the
///   full sphere volumes: the parts of spheres overlapping the walls (and each other)
///   are not subtracted, a relative error in `Vs` of order overlap / radius times the
///   fraction of particles touching, negligible for stiff contacts. For this
///   hydrate-free sand `e` is the "mineral void ratio"; once hydrate is modelled, the
///   hydrate volume `Vh` will count as void: `e = (Vv + Vh) / Vm` with `Vm` the mineral
///   volume;
/// - `coordination`, `mechanical_coordination`, `rattlers`: see [`coordination`] (all
///   particles of the world count in `N`).
pub fn triaxial_state(
    world: &World,
    contacts: &[ContactRecord],
    top: usize,
    bottom: usize,
    cylinder: usize,
    reference: &Reference,
) -> Result<TriaxialState, MeasureError> {
    let g = Geometry::read(world, top, bottom, cylinder)?;
    debug_assert!(g.z_top > g.z_bottom);
    let (h, r) = (g.height, g.radius);
    let area = PI * r * r;
    let f_top = world.walls[top].force.z.abs();
    let f_bottom = world.walls[bottom].force.z.abs();
    let sigma_a = 0.5 * (f_top + f_bottom) / area;
    let sigma_r = world.walls[cylinder].radial_force / (2.0 * PI * r * h);
    let volume = area * h;
    // Mineral solids only: hydrate counts as void, e = (Vv + Vh) / Vm.
    let vs = world.particles.volume_where(|m| Some(m) != world.hydrate_material);
    let c = coordination(contacts, world.particles.len());
    Ok(TriaxialState {
        sigma_a,
        sigma_r,
        p: (sigma_a + 2.0 * sigma_r) / 3.0,
        q: sigma_a - sigma_r,
        height: h,
        radius: r,
        volume,
        eps_a: 1.0 - h / reference.height0,
        eps_v: 1.0 - (r * r * h) / (reference.radius0 * reference.radius0 * reference.height0),
        porosity: 1.0 - vs / volume,
        void_ratio: (volume - vs) / vs,
        coordination: c.coordination,
        mechanical_coordination: c.mechanical,
        rattlers: c.rattlers,
    })
}

// ---------------------------------------------------------------- interior porosity

/// Gauss-Legendre points per piece of the slice integral in [`solid_volume_in_cylinder`].
pub const QUADRATURE_POINTS: usize = 16;

/// Nodes and weights of the n-point Gauss-Legendre rule on [-1, 1] (Newton on P_n), n >= 1.
fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            // P_n(x) and P_n'(x) by the three-term recurrence.
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        out.push((x, 2.0 / ((1.0 - x * x) * dp * dp)));
    }
    out
}

/// Area (m^2) common to a disc of radius `a` whose centre is at distance `d` from the
/// centre of a disc of radius `big_r` (the circle-circle lens, exact).
fn disc_overlap(a: f64, big_r: f64, d: f64) -> f64 {
    if a <= 0.0 || d >= a + big_r {
        0.0
    } else if d <= (big_r - a).abs() {
        PI * a.min(big_r).powi(2)
    } else {
        let c1 = ((d * d + a * a - big_r * big_r) / (2.0 * d * a)).clamp(-1.0, 1.0);
        let c2 = ((d * d + big_r * big_r - a * a) / (2.0 * d * big_r)).clamp(-1.0, 1.0);
        let k = (-d + a + big_r) * (d + a - big_r) * (d - a + big_r) * (d + a + big_r);
        a * a * c1.acos() + big_r * big_r * c2.acos() - 0.5 * k.max(0.0).sqrt()
    }
}

/// Volume (m^3) of the spheres inside the cylinder of radius `radius` about the vertical
/// line through `(center.x, center.y)` (`center.z` is not used), between `z0` and `z1`.
///
/// Method (deterministic, no sampling): a sphere wholly inside counts its full volume;
/// a sphere cut by the region is integrated in slices, `V = ∫ A(z) dz`, where `A(z)` is
/// the exact area common to the sphere's slice (a disc of radius `sqrt(r^2 - (z -
/// z_c)^2)` at distance `d` from the axis) and the cylinder's cross-section (the
/// circle-circle lens). The z range is split where the slice disc becomes tangent to
/// the circle (`a = |R - d|` and `a = R + d`) and at the planes `z0`, `z1`; on each
/// piece `A` is analytic except for `(z - z*)^(3/2)` and `sqrt` behaviour at the ends,
/// which the substitution `z = (z_lo + z_hi)/2 - (z_hi - z_lo)/2 cos(theta)` turns into
/// an analytic integrand, integrated by [`QUADRATURE_POINTS`]-point Gauss-Legendre in
/// theta. Measured error (tests): exact (rounding) where `A` is polynomial (spheres cut
/// only by the planes, coaxial spheres), relative error below 1e-9 of the sphere
/// volume for spheres cut by the lateral surface, against a 1e6-slice reference.
/// Cost: 16 evaluations of `A` per piece, at most 5 pieces per cut sphere, none for
/// the others; spheres are not looked up through a grid (one pass over all particles).
pub fn solid_volume_in_cylinder(particles: &Particles, center: V3, radius: f64, z0: f64, z1: f64) -> f64 {
    solid_volume_in_cylinder_of(particles, |_| true, center, radius, z0, z1)
}

/// [`solid_volume_in_cylinder`] of the particles `i` for which `keep(i)` holds.
pub fn solid_volume_in_cylinder_of(
    particles: &Particles,
    keep: impl Fn(usize) -> bool,
    center: V3,
    radius: f64,
    z0: f64,
    z1: f64,
) -> f64 {
    if !(radius > 0.0 && z1 > z0) {
        return 0.0;
    }
    let rule = gauss_legendre(QUADRATURE_POINTS);
    let mut total = 0.0;
    for (i, (x, &r)) in particles.pos.iter().zip(&particles.radius).enumerate() {
        if !keep(i) {
            continue;
        }
        let d = ((x.x - center.x).powi(2) + (x.y - center.y).powi(2)).sqrt();
        let (lo, hi) = ((x.z - r).max(z0), (x.z + r).min(z1));
        if hi <= lo || d >= radius + r {
            continue;
        }
        if d + r <= radius && x.z - r >= z0 && x.z + r <= z1 {
            total += 4.0 / 3.0 * PI * r * r * r;
            continue;
        }
        let mut cuts = vec![lo, hi];
        for s in [(radius - d).abs(), radius + d] {
            if s > 0.0 && s < r {
                let h = (r * r - s * s).sqrt();
                for z in [x.z - h, x.z + h] {
                    if z > lo && z < hi {
                        cuts.push(z);
                    }
                }
            }
        }
        cuts.sort_by(f64::total_cmp);
        for w in cuts.windows(2) {
            let (za, zb) = (w[0], w[1]);
            if zb <= za {
                continue;
            }
            let (mid, half) = (0.5 * (za + zb), 0.5 * (zb - za));
            let mut piece = 0.0;
            for &(t, wt) in &rule {
                let theta = 0.5 * PI * (1.0 + t);
                let z = mid - half * theta.cos();
                let a2 = r * r - (z - x.z).powi(2);
                let a = a2.max(0.0).sqrt();
                piece += wt * disc_overlap(a, radius, d) * half * theta.sin();
            }
            total += 0.5 * PI * piece;
        }
    }
    total
}

/// The interior region of a triaxial specimen: the cylinder `MARGIN_DIAMETERS` mean
/// mineral diameters clear of the cylindrical wall and of each platen (PFC's
/// measurement region away from the wall layers), as (axis point, radius, z0, z1), for
/// the walls of indices `bottom`, `top` (planes) and `cylinder`; `None` when the
/// specimen cannot hold one (a radius or height left below one mean diameter).
pub fn interior_region(w: &World, bottom: usize, top: usize, cylinder: usize) -> Option<(V3, f64, f64, f64)> {
    let p = &w.particles;
    let hm = w.hydrate_material;
    let (mut sum, mut n) = (0.0, 0usize);
    for i in 0..p.len() {
        if Some(p.material[i]) != hm {
            sum += 2.0 * p.radius[i];
            n += 1;
        }
    }
    let d = sum / n.max(1) as f64;
    let z = |k: usize| match &w.walls.get(k)?.shape {
        WallShape::Plane { point, .. } => Some(point.z),
        WallShape::Cylinder { .. } => None,
    };
    let (bottom, top) = (z(bottom)?, z(top)?);
    let WallShape::Cylinder { center, radius, .. } = &w.walls.get(cylinder)?.shape else {
        return None;
    };
    let m = MARGIN_DIAMETERS * d;
    let (r, z0, z1) = (radius - m, bottom + m, top - m);
    (n > 0 && r >= d && z1 - z0 >= d).then_some((*center, r, z0, z1))
}

/// Clearance of [`interior_region`] from the walls, in mean mineral diameters.
pub const MARGIN_DIAMETERS: f64 = 2.0;

/// The mineral void ratio `e = (Vv + Vh) / Vm` inside [`interior_region`] (hydrate
/// counts as void, as in the whole-specimen `void_ratio`); NaN without such a region.
pub fn interior_void_ratio(w: &World, bottom: usize, top: usize, cylinder: usize) -> f64 {
    let Some((c, r, z0, z1)) = interior_region(w, bottom, top, cylinder) else {
        return f64::NAN;
    };
    let p = &w.particles;
    let hm = w.hydrate_material;
    let vm = solid_volume_in_cylinder_of(p, |i| Some(p.material[i]) != hm, c, r, z0, z1);
    let v = PI * r * r * (z1 - z0);
    if vm > 0.0 {
        (v - vm) / vm
    } else {
        f64::NAN
    }
}

/// Porosity inside a measurement cylinder: `1 - Vs_in / (pi R^2 (z1 - z0))`, where
/// `Vs_in` is the volume of the spheres inside the cylinder of radius `radius` (m) about
/// the vertical line through `(center.x, center.y)` between `z0` and `z1` (m), computed
/// by [`solid_volume_in_cylinder`] (deterministic slice integration; relative error of
/// `Vs_in` below 1e-9, see there). NaN when `radius <= 0` or `z1 <= z0`.
///
/// As in PFC practice, choose the region a few particle diameters away from the walls
/// to avoid their layering (the porosity is higher next to a flat wall).
pub fn interior_porosity(particles: &Particles, center: V3, radius: f64, z0: f64, z1: f64) -> f64 {
    if !(radius > 0.0 && z1 > z0) {
        return f64::NAN;
    }
    let v = PI * radius * radius * (z1 - z0);
    1.0 - solid_volume_in_cylinder(particles, center, radius, z0, z1) / v
}

#[cfg(test)]
pub(crate) mod tests;
