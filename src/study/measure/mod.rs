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
mod tests {
    use super::*;
    use crate::compile::build::build_engine;
    use crate::compile::scene::{validate, CylinderCfg, GenerateCfg, RegionCfg, SizeDistribution, WallCfg};
    use crate::harness::verify::{material, plane, scene};
    use crate::solver::world::Wall;
    use std::path::Path;

    fn particles(list: &[(V3, f64)]) -> Particles {
        let mut p = Particles::default();
        for &(x, r) in list {
            p.push(x, r, 2650.0, 0, V3::zeros(), V3::zeros(), false);
        }
        p
    }

    fn pp(a: u32, b: u32, point: V3, force: V3) -> ContactRecord {
        ContactRecord {
            a,
            b: Some(b),
            wall: None,
            point,
            normal: V3::zeros(),
            force,
            bond: false,
        }
    }

    fn pw(a: u32, wall: u16, point: V3, force: V3) -> ContactRecord {
        ContactRecord {
            a,
            b: None,
            wall: Some(wall),
            point,
            normal: V3::zeros(),
            force,
            bond: false,
        }
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * b.abs().max(1e-300)
    }

    #[test]
    fn love_weber_two_spheres_between_walls() {
        // A at -r, B at +r pressed together along x by F between walls at -2r and 2r:
        // statics gives sigma_xx = F / A over a box of length 4r, i.e. 4 r F / V.
        let (r, f, vol) = (1e-3, 3.0, 2e-8);
        let p = particles(&[(V3::new(-r, 0.0, 0.0), r), (V3::new(r, 0.0, 0.0), r)]);
        let c = vec![
            pp(0, 1, V3::zeros(), V3::new(-f, 0.0, 0.0)),
            pw(0, 0, V3::new(-2.0 * r, 0.0, 0.0), V3::new(f, 0.0, 0.0)),
            pw(1, 1, V3::new(2.0 * r, 0.0, 0.0), V3::new(-f, 0.0, 0.0)),
        ];
        let s = love_weber(&c, &p, vol);
        assert!(close(s[0][0], 4.0 * r * f / vol, 1e-14), "{s:?}");
        for (i, j) in [(0, 1), (0, 2), (1, 1), (1, 2), (2, 2), (1, 0), (2, 0), (2, 1)] {
            assert_eq!(s[i][j], 0.0);
        }
        // The same pair recorded the other way round (a = B, force on B) is the same.
        let mut c2 = c.clone();
        c2[0] = pp(1, 0, V3::zeros(), V3::new(f, 0.0, 0.0));
        assert_eq!(love_weber(&c2, &p, vol), s);
    }

    /// A 3x3x3 simple cubic lattice of spheres of radius r (spacing 2r) in a box of side
    /// 6r, compressed along x, y, z by forces `f[k]` per chain, rotated by `q`: every
    /// contact (internal and wall) carries the chain force along its axis.
    fn lattice(r: f64, f: [f64; 3], q: &Matrix3<f64>) -> (Particles, Vec<ContactRecord>) {
        let idx = |i: usize, j: usize, k: usize| (9 * i + 3 * j + k) as u32;
        let centre = |i: usize, j: usize, k: usize| V3::new(i as f64, j as f64, k as f64) * 2.0 * r;
        let mut list = Vec::new();
        for i in 0..3 {
            for j in 0..3 {
                for k in 0..3 {
                    list.push((q * centre(i, j, k), r));
                }
            }
        }
        let mut c = Vec::new();
        for i in 0..3 {
            for j in 0..3 {
                for k in 0..3 {
                    let ijk = [i, j, k];
                    let x = centre(i, j, k);
                    for (axis, &fa) in f.iter().enumerate() {
                        let e = V3::ith(axis, 1.0);
                        if ijk[axis] < 2 {
                            // Contact with the next sphere along the axis: force on A
                            // pushes A back.
                            let mut n = ijk;
                            n[axis] += 1;
                            let b = idx(n[0], n[1], n[2]);
                            c.push(pp(idx(i, j, k), b, q * (x + e * r), q * (-e * fa)));
                        } else {
                            c.push(pw(idx(i, j, k), 1, q * (x + e * r), q * (-e * fa)));
                        }
                        if ijk[axis] == 0 {
                            c.push(pw(idx(i, j, k), 0, q * (x - e * r), q * (e * fa)));
                        }
                    }
                }
            }
        }
        (particles(&list), c)
    }

    #[test]
    fn love_weber_cubic_lattice_matches_statics() {
        // Box side L = 6r; nine chains per direction, each carrying f[k]:
        // sigma_kk = 9 f[k] / L^2, no shear.
        let r = 0.5e-3;
        let f = [1.0, 2.5, 4.0];
        let l = 6.0 * r;
        let (p, c) = lattice(r, f, &Matrix3::identity());
        assert_eq!(c.len(), 3 * (18 + 18));
        let s = love_weber(&c, &p, l * l * l);
        for k in 0..3 {
            assert!(close(s[k][k], 9.0 * f[k] / (l * l), 1e-12), "{k}: {s:?}");
        }
        assert!(s[0][1].abs() + s[0][2].abs() + s[1][2].abs() < 1e-9 * s[2][2]);

        // Rotated configuration: sigma' = Q sigma Q^T (off-diagonal terms appear).
        let q = nalgebra::Rotation3::from_euler_angles(0.3, -0.7, 1.1).into_inner();
        let (p, c) = lattice(r, f, &q);
        let s = love_weber(&c, &p, l * l * l);
        let expect = q * Matrix3::from_diagonal(&V3::from(f.map(|fk| 9.0 * fk / (l * l)))) * q.transpose();
        for i in 0..3 {
            for j in 0..3 {
                assert!((s[i][j] - expect[(i, j)]).abs() < 1e-10 * expect.norm(), "{i}{j}");
            }
        }
        // The rotation does mix the axes.
        assert!(expect[(1, 2)].abs() > 0.2 * expect[(1, 1)]);
    }

    #[test]
    fn coordination_of_a_tiny_contact_list() {
        // 6 particles; contacts 0-1, 0-2, 1-2, 2-3; particle 4 touches only a wall,
        // particle 5 nothing. Counts: 2, 2, 3, 1, 0, 0.
        let c = vec![
            pp(0, 1, V3::zeros(), V3::zeros()),
            pp(0, 2, V3::zeros(), V3::zeros()),
            pp(2, 1, V3::zeros(), V3::zeros()),
            pp(3, 2, V3::zeros(), V3::zeros()),
            pw(4, 0, V3::zeros(), V3::zeros()),
        ];
        let k = coordination(&c, 6);
        assert_eq!((k.contacts, k.n0, k.n1, k.rattlers), (4, 2, 1, 3));
        assert_eq!(k.coordination, 8.0 / 6.0);
        assert_eq!(k.mechanical, 7.0 / 3.0);
        // Degenerate: no particles, or only rattlers.
        assert_eq!(coordination(&[], 0).coordination, 0.0);
        let k = coordination(&c[3..4], 6);
        assert_eq!((k.mechanical, k.rattlers), (0.0, 6));
    }

    fn world_with(walls: Vec<Wall>, p: Particles) -> World {
        World {
            particles: p,
            walls,
            materials: vec![],
            dt: 1e-7,
            time: 0.0,
            step: 0,
            gravity: V3::zeros(),
            local_damping: 0.0,
            skin: 0.0,
            bonds: Default::default(),
            hydrate_material: None,
        }
    }

    fn wall(name: &str, shape: WallShape, force: V3, radial_force: f64) -> Wall {
        Wall {
            name: name.into(),
            shape,
            velocity: V3::zeros(),
            radial_velocity: 0.0,
            material: 0,
            force,
            radial_force,
            contacts: 0,
        }
    }

    fn specimen(z_bottom: f64, z_top: f64, radius: f64, f_bottom: f64, f_top: f64, f_radial: f64) -> Vec<Wall> {
        vec![
            wall(
                "cyl",
                WallShape::Cylinder {
                    center: V3::new(0.0, 0.0, 0.3),
                    axis: -V3::z(),
                    radius,
                },
                V3::new(1e-3, 0.0, 0.0),
                f_radial,
            ),
            wall(
                "bottom",
                WallShape::Plane {
                    point: V3::new(0.1, 0.2, z_bottom),
                    normal: V3::z(),
                },
                V3::new(0.0, 0.0, -f_bottom),
                0.0,
            ),
            wall(
                "top",
                WallShape::Plane {
                    point: V3::new(-0.4, 0.0, z_top),
                    normal: -V3::z(),
                },
                V3::new(0.0, 0.0, f_top),
                0.0,
            ),
        ]
    }

    #[test]
    fn triaxial_state_of_a_hand_built_world() {
        let (h, r) = (0.02, 0.005);
        let (fb, ft, fr) = (10.0, 12.0, 30.0);
        let rs = 1e-3;
        let p = particles(&[
            (V3::new(0.0, 0.0, 0.002), rs),
            (V3::new(0.0, 0.0, 0.004), rs),
            (V3::new(0.0, 0.0, 0.006), rs),
            (V3::new(0.003, 0.0, 0.004), rs),
        ]);
        let c = vec![
            pp(0, 1, V3::zeros(), V3::zeros()),
            pp(1, 2, V3::zeros(), V3::zeros()),
            pw(3, 0, V3::zeros(), V3::zeros()),
        ];
        let w = world_with(specimen(-0.001, h - 0.001, r, fb, ft, fr), p);
        let reference = Reference {
            height0: 0.025,
            radius0: 0.0051,
        };
        let s = triaxial_state(&w, &c, 2, 1, 0, &reference).unwrap();
        let area = PI * r * r;
        let vol = area * h;
        let vs = 4.0 * 4.0 / 3.0 * PI * rs.powi(3);
        let sa = (fb + ft) / 2.0 / area;
        let sr = fr / (2.0 * PI * r * h);
        let t = 1e-13;
        assert!(close(s.height, h, t) && close(s.radius, r, t) && close(s.volume, vol, t));
        assert!(close(s.sigma_a, sa, t) && close(s.sigma_r, sr, t), "{s:?}");
        assert!(close(s.p, (sa + 2.0 * sr) / 3.0, t) && close(s.q, sa - sr, t));
        assert!(close(s.eps_a, 1.0 - h / 0.025, t));
        assert!(close(s.eps_v, 1.0 - r * r * h / (0.0051f64.powi(2) * 0.025), t));
        assert!(close(s.porosity, 1.0 - vs / vol, t) && close(s.void_ratio, (vol - vs) / vs, t));
        // Counts 1, 2, 1, 0: Z = 4/4, N0 = 1, N1 = 2, Zm = (4 - 2) / 1.
        assert_eq!((s.coordination, s.mechanical_coordination, s.rattlers), (1.0, 2.0, 3));
        // Strains from the current state are zero.
        let now = Reference::of(&w, 2, 1, 0).unwrap();
        let s0 = triaxial_state(&w, &c, 2, 1, 0, &now).unwrap();
        assert!(s0.eps_a.abs() < 1e-15 && s0.eps_v.abs() < 1e-15);
    }

    #[test]
    fn triaxial_state_names_the_bad_wall() {
        let w = world_with(specimen(0.0, 0.01, 0.005, 1.0, 1.0, 1.0), Particles::default());
        let reference = Reference {
            height0: 0.01,
            radius0: 0.005,
        };
        let err = triaxial_state(&w, &[], 2, 1, 7, &reference).unwrap_err();
        assert_eq!(
            err,
            MeasureError::MissingWall {
                index: 7,
                role: CYLINDER,
                count: 3
            }
        );
        assert!(err.to_string().contains("walls[7]"), "{err}");
        let err = triaxial_state(&w, &[], 0, 1, 2, &reference).unwrap_err();
        assert!(
            matches!(
                err,
                MeasureError::WrongShape {
                    index: 0,
                    role: TOP,
                    ..
                }
            ),
            "{err}"
        );
        assert!(
            err.to_string().contains("walls[0] (the top platen) is a cylinder"),
            "{err}"
        );
        let err = triaxial_state(&w, &[], 2, 1, 1, &reference).unwrap_err();
        assert!(matches!(err, MeasureError::WrongShape { index: 1, .. }), "{err}");
        // Top and bottom swapped: the normals are wrong.
        let err = triaxial_state(&w, &[], 1, 2, 0, &reference).unwrap_err();
        assert!(matches!(err, MeasureError::Orientation { index: 1, .. }), "{err}");
        // Top platen below the bottom one.
        let w = world_with(specimen(0.01, 0.0, 0.005, 1.0, 1.0, 1.0), Particles::default());
        let err = triaxial_state(&w, &[], 2, 1, 0, &reference).unwrap_err();
        assert!(matches!(err, MeasureError::Degenerate { .. }), "{err}");
    }

    #[test]
    fn gauss_legendre_integrates_polynomials() {
        let rule = gauss_legendre(QUADRATURE_POINTS);
        assert!(close(rule.iter().map(|p| p.1).sum::<f64>(), 2.0, 1e-14));
        for deg in 0..2 * QUADRATURE_POINTS {
            let num: f64 = rule.iter().map(|&(x, w)| w * x.powi(deg as i32)).sum();
            let exact = if deg % 2 == 1 { 0.0 } else { 2.0 / (deg + 1) as f64 };
            assert!((num - exact).abs() < 1e-14, "degree {deg}");
        }
    }

    #[test]
    fn disc_overlap_matches_a_grid() {
        // Lens of two discs against a 2000 x 2000 midpoint grid over the small disc;
        // the containment and disjoint cases are exact.
        for &(a, big_r, d) in &[(1.0, 1.5, 1.2), (1.0, 0.6, 0.9), (0.7, 1.0, 1.6), (1.0, 1.0, 0.2)] {
            let n = 2000;
            let hgrid = 2.0 * a / n as f64;
            let mut count = 0usize;
            for i in 0..n {
                for j in 0..n {
                    let x = -a + (i as f64 + 0.5) * hgrid;
                    let y = -a + (j as f64 + 0.5) * hgrid;
                    if x * x + y * y <= a * a && (x + d).powi(2) + y * y <= big_r * big_r {
                        count += 1;
                    }
                }
            }
            let grid = count as f64 * hgrid * hgrid;
            // The grid's own error is a few 1e-5 of the disc area (cells cut by the
            // two circles).
            let lens = disc_overlap(a, big_r, d);
            assert!(
                (lens - grid).abs() < 5e-5 * PI * a * a,
                "{a} {big_r} {d}: {lens} {grid}"
            );
        }
        // Two unit circles at distance d: 2 acos(d/2) - (d/2) sqrt(4 - d^2).
        for d in [0.2, 1.0, 1.9] {
            let exact = 2.0 * (d / 2.0f64).acos() - d / 2.0 * (4.0 - d * d).sqrt();
            assert!(close(disc_overlap(1.0, 1.0, d), exact, 1e-13), "{d}");
        }
        assert_eq!(disc_overlap(0.5, 2.0, 1.5), PI * 0.25);
        assert_eq!(disc_overlap(3.0, 2.0, 0.5), PI * 4.0);
        assert_eq!(disc_overlap(1.0, 2.0, 3.0), 0.0);
        assert_eq!(disc_overlap(0.0, 2.0, 0.0), 0.0);
    }

    #[test]
    fn interior_porosity_of_a_sphere_inside() {
        let r = 1e-3;
        let p = particles(&[(V3::new(0.5e-3, -0.2e-3, 3e-3), r)]);
        let (big_r, z0, z1) = (2e-3, 1e-3, 6e-3);
        let n = interior_porosity(&p, V3::new(0.0, 0.0, 99.0), big_r, z0, z1);
        let exact = 1.0 - (4.0 / 3.0 * PI * r * r * r) / (PI * big_r * big_r * (z1 - z0));
        assert!(close(n, exact, 1e-14), "{n} {exact}");
        assert!(interior_porosity(&p, V3::zeros(), 0.0, z0, z1).is_nan());
        assert!(interior_porosity(&p, V3::zeros(), big_r, z1, z0).is_nan());
        // Far away: nothing inside.
        assert_eq!(interior_porosity(&p, V3::new(1.0, 0.0, 0.0), big_r, z0, z1), 1.0);
    }

    #[test]
    fn solid_volume_of_cut_spheres_matches_analytical_answers() {
        let r = 1e-3;
        let vs = 4.0 / 3.0 * PI * r * r * r;
        // Cut by the plane z0 = h0 (centre at z = 0, wholly inside laterally): the part
        // above is a cap of height h = r - h0, volume pi h^2 (3r - h) / 3.
        let p = particles(&[(V3::new(0.2e-3, 0.1e-3, 0.0), r)]);
        for h0 in [-0.6e-3, 0.0, 0.3e-3] {
            let h = r - h0;
            let cap = PI * h * h * (3.0 * r - h) / 3.0;
            let v = solid_volume_in_cylinder(&p, V3::zeros(), 5e-3, h0, 1.0);
            assert!(close(v, cap, 1e-12), "{h0}: {v} {cap}");
        }
        // Coaxial sphere wider than the cylinder (R < r): 4/3 pi (r^3 - (r^2 - R^2)^1.5).
        let p = particles(&[(V3::new(0.0, 0.0, 0.0), r)]);
        for big_r in [0.3e-3, 0.8e-3] {
            let exact = 4.0 / 3.0 * PI * (r.powi(3) - (r * r - big_r * big_r).powf(1.5));
            let v = solid_volume_in_cylinder(&p, V3::zeros(), big_r, -1.0, 1.0);
            assert!(close(v, exact, 1e-12), "{big_r}: {v} {exact}");
        }
        // Sphere cut by the lateral surface (and a plane): against a 1e6-slice midpoint
        // sum of the exact lens areas, and against an independent 3D grid.
        let cases = [
            (1.5e-3, 2e-3, -5.0, 5.0),
            (0.6e-3, 1.0e-3, -0.4e-3, 5.0),
            (2.2e-3, 1.5e-3, -5.0, 5.0),
        ];
        for &(d, big_r, z0, z1) in &cases {
            let p = particles(&[(V3::new(d, 0.0, 0.0), r)]);
            let v = solid_volume_in_cylinder(&p, V3::zeros(), big_r, z0, z1);
            let (lo, hi) = (z0.max(-r), z1.min(r));
            let m = 1_000_000;
            let dz = (hi - lo) / m as f64;
            let slices: f64 = (0..m)
                .map(|k| {
                    let z = lo + (k as f64 + 0.5) * dz;
                    disc_overlap((r * r - z * z).max(0.0).sqrt(), big_r, d) * dz
                })
                .sum();
            assert!((v - slices).abs() < 1e-9 * vs, "{d} {big_r}: {v} {slices}");
            let n = 300;
            let hg = 2.0 * r / n as f64;
            let mut count = 0usize;
            for i in 0..n {
                for j in 0..n {
                    for k in 0..n {
                        let q = V3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * hg - V3::repeat(r);
                        let (x, y, z) = (q.x + d, q.y, q.z);
                        if q.norm_squared() <= r * r && x * x + y * y <= big_r * big_r && z >= z0 && z <= z1 {
                            count += 1;
                        }
                    }
                }
            }
            let grid = count as f64 * hg.powi(3);
            assert!((v - grid).abs() < 1e-3 * vs, "{d} {big_r}: {v} {grid}");
        }
        // Additivity over z: two halves make the whole.
        let p = particles(&[
            (V3::new(1.5e-3, 0.0, 0.1e-3), r),
            (V3::new(-0.3e-3, 0.4e-3, -0.5e-3), r),
        ]);
        let whole = solid_volume_in_cylinder(&p, V3::zeros(), 2e-3, -0.8e-3, 5.0);
        let parts = solid_volume_in_cylinder(&p, V3::zeros(), 2e-3, -0.8e-3, 0.2e-3)
            + solid_volume_in_cylinder(&p, V3::zeros(), 2e-3, 0.2e-3, 5.0);
        assert!((whole - parts).abs() < 1e-10 * vs, "{whole} {parts}");
    }

    #[test]
    fn love_weber_equals_wall_stresses_at_equilibrium() {
        // A loose cloud of grains compressed inside a cylinder by both platens and the
        // lateral wall, servo-controlled to an isotropic 20 kPa, then held still and
        // damped to equilibrium. Without gravity, Love-Weber over V = pi R^2 H must equal
        // the boundary stresses; what remains: wall contact points lie on the sphere
        // surfaces, inside the wall by the overlap (order overlap / H and overlap / R,
        // about 1e-4 here), and the residual unbalanced force.
        let (radius, height) = (2.5e-3, 12e-3);
        let grain = "grain";
        let w = "wall";
        let kn = 1e5;
        let mut s = scene(
            vec![material(grain, kn, kn, 0.3), material(w, kn, kn, 0.0)],
            vec![],
            vec![
                plane([0.0; 3], [0.0, 0.0, 1.0], [0.0; 3], w),
                plane([0.0, 0.0, height], [0.0, 0.0, -1.0], [0.0; 3], w),
                WallCfg::Cylinder(CylinderCfg {
                    name: None,
                    center: [0.0; 3],
                    axis: [0.0, 0.0, 1.0],
                    radius,
                    radial_velocity: 0.0,
                    material: w.into(),
                }),
            ],
            1.0,
            1.0,
        );
        s.simulation.dt = None;
        s.damping.local = 0.7;
        s.generate = Some(GenerateCfg {
            count: 300,
            material: grain.into(),
            seed: 11,
            diameter_min: 0.6e-3,
            diameter_max: 0.8e-3,
            distribution: SizeDistribution::Uniform,
            diameter_std: None,
            speed: 0.0,
            max_attempts: 100_000,
            region: RegionCfg::Cylinder {
                center: [0.0; 3],
                radius,
                z_min: 0.0,
                z_max: height,
            },
        });
        validate(&s).unwrap();
        let mut e = build_engine(&s, Path::new(".")).unwrap();
        let (top, bottom, cyl) = (1, 0, 2);
        let reference = Reference::of(e.world(), top, bottom, cyl).unwrap();
        // Servo: wall speed proportional to the stress error, capped at v_max.
        let (target, v_max) = (20e3, 0.05);
        let mut servo = |w: &mut World| {
            let st = triaxial_state(w, &[], top, bottom, cyl, &reference).unwrap();
            let va = v_max * (2.0 * (target - st.sigma_a) / target).clamp(-1.0, 1.0);
            let vr = v_max * (2.0 * (target - st.sigma_r) / target).clamp(-1.0, 1.0);
            w.walls[top].velocity = V3::new(0.0, 0.0, -0.5 * va);
            w.walls[bottom].velocity = V3::new(0.0, 0.0, 0.5 * va);
            w.walls[cyl].radial_velocity = -vr * radius / height;
        };
        let mut steps = 0u64;
        loop {
            for _ in 0..1000 {
                e.step_with(&mut servo);
            }
            steps += 1000;
            e.compute_forces();
            let st = triaxial_state(e.world(), &[], top, bottom, cyl, &reference).unwrap();
            let ratio = e.unbalanced_force_ratio();
            e.advance();
            let err = ((st.sigma_a - target).abs()).max((st.sigma_r - target).abs()) / target;
            if err < 0.01 && ratio < 1e-3 {
                break;
            }
            assert!(steps < 1_000_000, "servo did not converge: {st:?}, unbalanced {ratio}");
        }
        for wall in &mut e.world_mut().walls {
            wall.velocity = V3::zeros();
            wall.radial_velocity = 0.0;
        }
        let mut ratio = 1.0;
        for _ in 0..100 {
            for _ in 0..500 {
                e.step();
            }
            steps += 500;
            e.compute_forces();
            ratio = e.unbalanced_force_ratio();
            e.advance();
            if ratio < 1e-4 {
                break;
            }
        }
        e.compute_forces();
        let contacts = e.contacts();
        let st = triaxial_state(e.world(), &contacts, top, bottom, cyl, &reference).unwrap();
        let lw = love_weber(&contacts, &e.world().particles, st.volume);
        let lateral = 0.5 * (lw[0][0] + lw[1][1]);
        eprintln!(
            "steps {steps}, unbalanced {ratio:.1e}: sigma_a {:.1} Pa vs LW {:.1}; sigma_r {:.1} vs LW {:.1}; \
             n {:.3}, Z {:.2}, Zm {:.2}, rattlers {}",
            st.sigma_a,
            lw[2][2],
            st.sigma_r,
            lateral,
            st.porosity,
            st.coordination,
            st.mechanical_coordination,
            st.rattlers
        );
        assert!(ratio < 1e-3, "not at equilibrium: {ratio}");
        assert!(st.p > 0.3 * target, "the packing lost its stress: {st:?}");
        // Observed agreement about 1e-4; 1% leaves room for other seeds and laws.
        assert!(close(lw[2][2], st.sigma_a, 0.01), "{} {}", lw[2][2], st.sigma_a);
        assert!(close(lateral, st.sigma_r, 0.01), "{lateral} {}", st.sigma_r);
        // Shear stresses small next to the mean stress.
        for (i, j) in [(0, 1), (0, 2), (1, 2)] {
            assert!(lw[i][j].abs() < 0.05 * st.p, "{i}{j}: {}", lw[i][j]);
        }
        assert!(st.eps_a > 0.0 && st.eps_v > 0.0 && st.porosity < 0.6 && st.mechanical_coordination > 3.0);
        // Interior porosity, one mean diameter from the walls, is near the global one.
        let z_bottom = match e.world().walls[bottom].shape {
            WallShape::Plane { point, .. } => point.z,
            _ => unreachable!(),
        };
        let n_in = interior_porosity(
            &e.world().particles,
            V3::zeros(),
            st.radius - 0.7e-3,
            z_bottom + 0.7e-3,
            z_bottom + st.height - 0.7e-3,
        );
        assert!((n_in - st.porosity).abs() < 0.1, "{n_in} {}", st.porosity);
    }
}
