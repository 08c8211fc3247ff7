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

/// A world of `walls` and particles `p`, nothing else (also for the protocol's tests).
pub(crate) fn world_with(walls: Vec<Wall>, p: Particles) -> World {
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
        clumps: Default::default(),
    }
}

/// A wall at rest carrying `force` (and `radial_force`), no contacts.
pub(crate) fn wall(name: &str, shape: WallShape, force: V3, radial_force: f64) -> Wall {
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
