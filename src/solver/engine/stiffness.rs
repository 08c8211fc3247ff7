//! The measured critical time step: the highest natural frequency of the linearised
//! system as it stands, found by Lanczos iteration.
//!
//! The system: every free particle with three translations and three rotations (mass
//! `m`, inertia `I`; a clump member with its own, a bound below the clump's); every
//! touching particle pair and particle-wall contact with the law's stiffness at its
//! current overlap ([`ContactLaw::stiffness_bound`]); every intact bond with its
//! normal and shear springs at the bond point (and, for the parallel bond, its bending
//! and twisting springs). A spring joins the material points of A and B at the contact
//! point: with `d` their relative displacement it exerts `kn (d . n) n + ks (d - (d . n) n)`,
//! and a sphere's rotation moves that point by `theta x (arm n)` (so translation and
//! rotation couple, which a per-particle estimate leaves out). Walls do not move.
//!
//! Lanczos on `M^-1/2 K M^-1/2` (symmetric, positive semi-definite) from a fixed
//! pseudo-random start gives its largest eigenvalue `omega_max^2`; the step is
//! `1 / omega_max`, the same convention as the per-particle estimate's `sqrt(m / k)`
//! (the leapfrog's bound for an undamped linear system is then exactly `2`). Everything
//! runs in a fixed order on one thread, so the result does not depend on the thread
//! count.

use super::*;

/// Lanczos iterations: the largest eigenvalue converges first. The tests check the
/// result against a dense solve (72 degrees of freedom) and against 400 steps on a
/// settled, partly bonded box of 400 grains (2,400 degrees of freedom).
const LANCZOS_STEPS: usize = 80;

/// One linear spring of the system (B `None`: a wall).
struct Spring {
    a: usize,
    b: Option<usize>,
    n: V3,
    arm_a: f64,
    arm_b: f64,
    kn: f64,
    ks: f64,
    /// Bending and twisting stiffness of a parallel bond, N m/rad.
    kb: f64,
    kt: f64,
}

impl<L: ContactLaw> Simulation<L> {
    /// The measured critical step, s (`1 / omega_max`, see the module), times
    /// `sqrt(1 + b^2) - b` for the damping ratio `b` of the highest mode (the scene's
    /// ratio plus that of the mass-proportional dashpot). Infinite when nothing is
    /// connected.
    pub(super) fn lanczos_critical_dt(&self, beta: f64, gamma: f64) -> f64 {
        let lambda = self.largest_frequency_squared(LANCZOS_STEPS);
        if lambda.is_nan() || lambda <= 0.0 {
            return f64::INFINITY;
        }
        let omega = lambda.sqrt();
        let b = beta + 0.5 * gamma / omega;
        ((1.0 + b * b).sqrt() - b) / omega
    }

    /// `omega_max^2` of the state by `steps` Lanczos steps, 1/s^2.
    pub(super) fn largest_frequency_squared(&self, steps: usize) -> f64 {
        let springs = self.springs();
        let p = &self.world.particles;
        let n = p.len();
        // Scale of each degree of freedom: 1 / sqrt(mass) or 1 / sqrt(inertia); 0 for
        // a fixed particle.
        let mut scale = vec![0.0; 6 * n];
        for i in 0..n {
            if p.is_fixed(i) && self.world.clumps.of(i).is_none() {
                continue;
            }
            for d in 0..3 {
                scale[6 * i + d] = 1.0 / p.mass[i].sqrt();
                scale[6 * i + 3 + d] = 1.0 / p.inertia[i].sqrt();
            }
        }
        largest_eigenvalue(&springs, &scale, steps)
    }

    /// Every spring of the current state (see the module).
    fn springs(&self) -> Vec<Spring> {
        let w = &self.world;
        let p = &w.particles;
        let mats = &w.materials;
        let props = &self.props;
        let mut out = Vec::new();
        // Intact bonds; a cohesive bond replaces its pair's contact.
        let mut replaced: Vec<[u32; 2]> = Vec::new();
        let bonds = &w.bonds;
        for k in 0..bonds.len() {
            if !bonds.intact[k] {
                continue;
            }
            let (a, b) = (bonds.a[k] as usize, bonds.b[k] as usize);
            let spec = &bonds.spec[k];
            let (ra, rb) = (p.radius[a], p.radius[b]);
            let d = p.pos[b] - p.pos[a];
            let dist = d.norm();
            if dist == 0.0 {
                continue;
            }
            let (_, area, inertia, polar) = crate::solver::bond::section(spec, ra, rb);
            let parallel = spec.law == crate::solver::bond::BondLaw::Parallel;
            // The bond point: midway through the gap or overlap.
            let arm_a = 0.5 * (dist + ra - rb);
            out.push(Spring {
                a,
                b: Some(b),
                n: d / dist,
                arm_a,
                arm_b: dist - arm_a,
                kn: spec.kn * area,
                ks: spec.ks * area,
                kb: if parallel { spec.kn * inertia } else { 0.0 },
                kt: if parallel { spec.ks * polar } else { 0.0 },
            });
            if !parallel {
                replaced.push([a.min(b) as u32, a.max(b) as u32]);
            }
        }
        replaced.sort_unstable();
        // Touching pairs, from a search of their own (the engine's lists may be stale).
        let mut grid = CellGrid::default();
        let mut pairs = Vec::new();
        detect::sphere_pairs(&mut grid, &p.pos, &p.radius, 0.0, &mut pairs);
        for [i, j] in pairs {
            if replaced.binary_search(&[i, j]).is_ok() {
                continue;
            }
            let (i, j) = (i as usize, j as usize);
            let Some(t) = geom::sphere_sphere(&p.pos[i], p.radius[i], &p.pos[j], p.radius[j]) else {
                continue;
            };
            let s = self
                .law
                .stiffness_bound(&self.law.params(&self.body(i), &self.body(j)), t.overlap);
            out.push(Spring {
                a: i,
                b: Some(j),
                n: t.normal,
                arm_a: t.arm_a,
                arm_b: t.arm_b,
                kn: s.normal,
                ks: s.tangential,
                kb: 0.0,
                kt: 0.0,
            });
        }
        for wall in &w.walls {
            let wall_body = Body {
                material: &mats[wall.material as usize],
                props: &props[wall.material as usize],
                radius: f64::INFINITY,
                mass: f64::INFINITY,
            };
            for i in 0..p.len() {
                let touch = match &wall.shape {
                    WallShape::Plane { point, normal } => geom::sphere_plane(&p.pos[i], p.radius[i], point, normal),
                    WallShape::Cylinder { center, axis, radius } => {
                        geom::sphere_in_cylinder(&p.pos[i], p.radius[i], center, axis, *radius)
                    }
                };
                let Some(t) = touch else { continue };
                let s = self
                    .law
                    .stiffness_bound(&self.law.params(&self.body(i), &wall_body), t.overlap);
                out.push(Spring {
                    a: i,
                    b: None,
                    n: t.normal,
                    arm_a: t.arm_a,
                    arm_b: 0.0,
                    kn: s.normal,
                    ks: s.tangential,
                    kb: 0.0,
                    kt: 0.0,
                });
            }
        }
        out
    }
}

fn v3(x: &[f64], k: usize) -> V3 {
    V3::new(x[k], x[k + 1], x[k + 2])
}

fn add(y: &mut [f64], k: usize, v: V3) {
    y[k] += v.x;
    y[k + 1] += v.y;
    y[k + 2] += v.z;
}

/// `y = S K S x`, `S = diag(scale)`.
fn apply(springs: &[Spring], scale: &[f64], x: &[f64], z: &mut [f64], y: &mut [f64]) {
    for (zk, (xk, sk)) in z.iter_mut().zip(x.iter().zip(scale)) {
        *zk = xk * sk;
    }
    y.iter_mut().for_each(|v| *v = 0.0);
    for s in springs {
        let (ua, ta) = (v3(z, 6 * s.a), v3(z, 6 * s.a + 3));
        let (ub, tb) = match s.b {
            Some(b) => (v3(z, 6 * b), v3(z, 6 * b + 3)),
            None => (V3::zeros(), V3::zeros()),
        };
        // Relative displacement of A's material point at the contact against B's.
        let d = ua - ub + ta.cross(&s.n) * s.arm_a + tb.cross(&s.n) * s.arm_b;
        let dn = d.dot(&s.n);
        let f = s.n * (s.kn * dn) + (d - s.n * dn) * s.ks;
        let mut moment = s.n.cross(&f);
        let wr = ta - tb;
        let wn = wr.dot(&s.n);
        let m = s.n * (s.kt * wn) + (wr - s.n * wn) * s.kb;
        add(y, 6 * s.a, f);
        add(y, 6 * s.a + 3, moment * s.arm_a + m);
        if let Some(b) = s.b {
            moment *= s.arm_b;
            add(y, 6 * b, -f);
            add(y, 6 * b + 3, moment - m);
        }
    }
    for (yk, sk) in y.iter_mut().zip(scale) {
        *yk *= sk;
    }
}

/// Largest eigenvalue of `S K S` by Lanczos (no reorthogonalisation: the extreme
/// Ritz value converges all the same), from a fixed start vector.
fn largest_eigenvalue(springs: &[Spring], scale: &[f64], steps: usize) -> f64 {
    let dim = scale.len();
    if springs.is_empty() || dim == 0 {
        return 0.0;
    }
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let mut rng = crate::solver::rng::Rng::new(0x5eed_cafe);
    let mut q: Vec<f64> = scale
        .iter()
        .map(|&s| if s > 0.0 { rng.range(-1.0, 1.0) } else { 0.0 })
        .collect();
    let norm = dot(&q, &q).sqrt();
    if norm == 0.0 {
        return 0.0;
    }
    q.iter_mut().for_each(|v| *v /= norm);
    let mut q_prev = vec![0.0; dim];
    let (mut z, mut w) = (vec![0.0; dim], vec![0.0; dim]);
    let (mut alpha, mut beta) = (Vec::new(), Vec::new());
    let mut b_prev = 0.0;
    for _ in 0..steps.min(dim) {
        apply(springs, scale, &q, &mut z, &mut w);
        let a = dot(&w, &q);
        for k in 0..dim {
            w[k] -= a * q[k] + b_prev * q_prev[k];
        }
        alpha.push(a);
        let b = dot(&w, &w).sqrt();
        if b <= 1e-12 * a.abs().max(f64::MIN_POSITIVE) {
            break;
        }
        beta.push(b);
        std::mem::swap(&mut q_prev, &mut q);
        for k in 0..dim {
            q[k] = w[k] / b;
        }
        b_prev = b;
    }
    tridiagonal_max(&alpha, &beta[..alpha.len() - 1])
}

/// Largest eigenvalue of the symmetric tridiagonal matrix with diagonal `a` and
/// off-diagonal `b`, by bisection on the Sturm count.
fn tridiagonal_max(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len();
    // Gershgorin interval.
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 0..n {
        let r = if i > 0 { b[i - 1].abs() } else { 0.0 } + if i < n - 1 { b[i].abs() } else { 0.0 };
        lo = lo.min(a[i] - r);
        hi = hi.max(a[i] + r);
    }
    // Eigenvalues below x.
    let below = |x: f64| {
        let (mut count, mut d) = (0, 1.0);
        for i in 0..n {
            let off = if i > 0 { b[i - 1] * b[i - 1] } else { 0.0 };
            d = a[i] - x - if i > 0 { off / d } else { 0.0 };
            if d == 0.0 {
                d = -f64::EPSILON * (x.abs() + 1.0);
            }
            if d < 0.0 {
                count += 1;
            }
        }
        count
    };
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if below(mid) == n {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tridiagonal_max_matches_a_known_spectrum() {
        // The path graph's Laplacian-like matrix 2 on the diagonal, -1 beside it:
        // eigenvalues 2 - 2 cos(k pi / (n + 1)).
        let n = 12;
        let a = vec![2.0; n];
        let b = vec![-1.0; n - 1];
        let want = 2.0 - 2.0 * (n as f64 * std::f64::consts::PI / (n as f64 + 1.0)).cos();
        assert!((tridiagonal_max(&a, &b) - want).abs() < 1e-9 * want);
    }

    #[test]
    fn one_sphere_on_a_wall_spring_has_the_coupled_frequency() {
        // A sphere (mass m, inertia 0.4 m r^2) on one wall spring kn along z and ks
        // across: the normal mode omega^2 = kn / m, the rolling-sliding mode
        // ks (1 / m + r^2 / I) = 3.5 ks / m.
        let (m, r, kn, ks): (f64, f64, f64, f64) = (2.0, 0.5, 100.0, 80.0);
        let springs = [Spring {
            a: 0,
            b: None,
            n: V3::new(0.0, 0.0, 1.0),
            arm_a: r,
            arm_b: 0.0,
            kn,
            ks,
            kb: 0.0,
            kt: 0.0,
        }];
        let mut scale = vec![1.0 / m.sqrt(); 3];
        scale.extend([1.0 / (0.4 * m * r * r).sqrt(); 3]);
        let got = largest_eigenvalue(&springs, &scale, LANCZOS_STEPS);
        let want = (kn / m).max(3.5 * ks / m);
        assert!((got / want - 1.0).abs() < 1e-9, "{got} against {want}");
    }

    #[test]
    fn two_free_spheres_on_one_bond_have_the_reduced_mass_frequency() {
        // Equal spheres joined by a normal spring only: omega^2 = 2 k / m.
        let (m, k): (f64, f64) = (3.0, 50.0);
        let springs = [Spring {
            a: 0,
            b: Some(1),
            n: V3::new(1.0, 0.0, 0.0),
            arm_a: 1.0,
            arm_b: 1.0,
            kn: k,
            ks: 0.0,
            kb: 0.0,
            kt: 0.0,
        }];
        let mut scale = Vec::new();
        for _ in 0..2 {
            scale.extend([1.0 / m.sqrt(); 3]);
            scale.extend([1.0; 3]);
        }
        let got = largest_eigenvalue(&springs, &scale, LANCZOS_STEPS);
        assert!((got / (2.0 * k / m) - 1.0).abs() < 1e-9, "{got}");
    }

    /// Largest eigenvalue of a dense symmetric matrix by cyclic Jacobi rotations.
    fn jacobi_max(mut a: Vec<Vec<f64>>) -> f64 {
        let n = a.len();
        for _ in 0..100 {
            for p in 0..n {
                for q in p + 1..n {
                    if a[p][q].abs() < 1e-300 {
                        continue;
                    }
                    let theta = 0.5 * (a[q][q] - a[p][p]) / a[p][q];
                    let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                    let t = if theta == 0.0 { 1.0 } else { t };
                    let (c, s) = (1.0 / (t * t + 1.0).sqrt(), t / (t * t + 1.0).sqrt());
                    for row in a.iter_mut() {
                        let (akp, akq) = (row[p], row[q]);
                        row[p] = c * akp - s * akq;
                        row[q] = s * akp + c * akq;
                    }
                    let (rp, rq) = (a[p].clone(), a[q].clone());
                    for k in 0..n {
                        a[p][k] = c * rp[k] - s * rq[k];
                        a[q][k] = s * rp[k] + c * rq[k];
                    }
                }
            }
        }
        (0..n).map(|i| a[i][i]).fold(f64::NEG_INFINITY, f64::max)
    }

    #[test]
    fn lanczos_matches_a_dense_solve_on_a_random_network() {
        // Twelve spheres of random masses, 30 random springs (bonds with bending and
        // twisting among them) and 4 wall springs.
        let mut rng = crate::solver::rng::Rng::new(7);
        let n = 12;
        let mut springs = Vec::new();
        for k in 0..34 {
            let a = (rng.next_u64() % n as u64) as usize;
            let mut b = (rng.next_u64() % n as u64) as usize;
            if b == a {
                b = (a + 1) % n;
            }
            let bond = k % 3 == 0;
            springs.push(Spring {
                a,
                b: (k < 30).then_some(b),
                n: rng.unit_vector(),
                arm_a: rng.range(0.5, 1.0),
                arm_b: rng.range(0.5, 1.0),
                kn: rng.range(10.0, 100.0),
                ks: rng.range(5.0, 100.0),
                kb: if bond { rng.range(1.0, 10.0) } else { 0.0 },
                kt: if bond { rng.range(1.0, 10.0) } else { 0.0 },
            });
        }
        let mut scale = Vec::new();
        for _ in 0..n {
            let m = rng.range(0.5, 5.0);
            scale.extend([1.0 / m.sqrt(); 3]);
            scale.extend([1.0 / (0.4 * m).sqrt(); 3]);
        }
        let dim = 6 * n;
        let mut dense = vec![vec![0.0; dim]; dim];
        let (mut x, mut z, mut y) = (vec![0.0; dim], vec![0.0; dim], vec![0.0; dim]);
        for c in 0..dim {
            x.iter_mut().for_each(|v| *v = 0.0);
            x[c] = 1.0;
            apply(&springs, &scale, &x, &mut z, &mut y);
            for (row, v) in dense.iter_mut().zip(&y) {
                row[c] = *v;
            }
        }
        let asymmetric = (0..dim)
            .flat_map(|r| (0..r).map(move |c| (r, c)))
            .any(|(r, c)| (dense[r][c] - dense[c][r]).abs() > 1e-9 * (1.0 + dense[r][c].abs()));
        assert!(!asymmetric, "not symmetric");
        let want = jacobi_max(dense);
        let got = largest_eigenvalue(&springs, &scale, LANCZOS_STEPS);
        assert!((got / want - 1.0).abs() < 1e-6, "{got} against {want}");
    }
}
