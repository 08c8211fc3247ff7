use super::*;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Even grid of `n` samples on [0, end].
fn grid(n: usize, end: f64) -> Vec<f64> {
    (0..n).map(|i| end * i as f64 / (n - 1) as f64).collect()
}

/// A curve with the given q(eps_a) and eps_v(eps_a); p from q at constant s3 = 1 MPa,
/// e steady.
fn curve(x: Vec<f64>, q: impl Fn(f64) -> f64, ev: impl Fn(f64) -> f64) -> Curve {
    let s3 = 1.0e6;
    Curve {
        eps_v: x.iter().map(|&v| ev(v)).collect(),
        q: x.iter().map(|&v| q(v)).collect(),
        p: x.iter().map(|&v| s3 + q(v) / 3.0).collect(),
        e: x.iter().map(|_| 0.6).collect(),
        bonds: Vec::new(),
        eps_a: x,
    }
}

#[test]
fn bond_metrics_count_breaks_and_read_the_fractions_at_5_and_20_percent() {
    let x: Vec<f64> = (0..=50).map(|i| i as f64 * 0.004).collect();
    let mut c = curve(x.clone(), |e| 1e6 * (1.0 - (-e / 0.01).exp()), |_| 0.0);
    // 100 bonds at the start, losing 4 per 1% of strain: 80 at 5%, 20 at 20%.
    c.bonds = x.iter().map(|&e| 100.0 - 400.0 * e).collect();
    let m = metrics(&c, &Options::default()).unwrap();
    assert!((m.bond_breaks - 80.0).abs() < 1e-9, "{}", m.bond_breaks);
    assert!((m.bonds_intact_5 - 0.8).abs() < 1e-9, "{}", m.bonds_intact_5);
    assert!((m.bonds_intact_20 - 0.2).abs() < 1e-9, "{}", m.bonds_intact_20);
    // Without bonds: NaN, not zero.
    c.bonds = vec![0.0; x.len()];
    let m = metrics(&c, &Options::default()).unwrap();
    assert!(m.bond_breaks.is_nan() && m.bonds_intact_5.is_nan() && m.bonds_intact_20.is_nan());
    // A curve that ends at 10%: no value at 20%.
    let short: Vec<f64> = x.iter().copied().filter(|&e| e <= 0.1 + 1e-12).collect();
    let mut c = curve(short.clone(), |e| 1e6 * (1.0 - (-e / 0.01).exp()), |_| 0.0);
    c.bonds = short.iter().map(|&e| 100.0 - 400.0 * e).collect();
    let [_, at5, at20] = super::bond_metrics(&c);
    assert!((at5 - 0.8).abs() < 1e-9 && at20.is_nan());
    // A bonds column of another length is refused.
    c.bonds.pop();
    assert!(metrics(&c, &Options::default()).is_err());
}

fn no_smoothing() -> Options {
    Options {
        smooth_window: 0.0,
        ..Options::default()
    }
}

/// Deterministic uniform numbers in [0, 1) (splitmix64).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Standard normal (Box-Muller).
    fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.next();
        let u2 = self.next();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

#[test]
fn hyperbolic_curve_peak_and_e50() {
    // q = a eps / (b + eps), increasing: peak at the last sample,
    // q_max = a E / (b + E); q = q_max/2 at eps50 = b qh / (a - qh), so E50 = (a - qh) / b.
    let (a, b, end) = (4.0e6, 0.01, 0.2);
    let q_max = a * end / (b + end);
    let qh = 0.5 * q_max;
    let eps50 = b * qh / (a - qh);
    let e50 = (a - qh) / b;
    // Sample eps50 exactly, so linear interpolation makes no error.
    let mut x = grid(2001, end);
    x.push(eps50);
    x.sort_by(f64::total_cmp);
    let c = curve(x, |v| a * v / (b + v), |v| 0.1 * v);
    let m = metrics(&c, &no_smoothing()).unwrap();
    assert!(rel(m.peak_q, q_max) < 1e-13, "{} {}", m.peak_q, q_max);
    assert_eq!(m.eps_a_at_peak, end);
    assert!(rel(m.eps_a_50, eps50) < 1e-12, "{} {}", m.eps_a_50, eps50);
    assert!(rel(m.e50, e50) < 1e-12, "{} {}", m.e50, e50);
}

#[test]
fn e50_is_not_biased_by_the_smoothing_window() {
    // The cross-code specimens' case: q_max / 2 reached at eps_a ~ 5e-4, a window of
    // 1%. The smoothed curve would put eps50 late (window [0, 2 eps50] over a concave
    // rise); E50 comes from the raw curve, so it is the exact one within the chord
    // error of the grid.
    let (a, b, end) = (4.0e6, 5e-4, 0.2);
    let q_max = a * end / (b + end);
    let qh = 0.5 * q_max;
    let eps50 = b * qh / (a - qh);
    let mut x: Vec<f64> = (1..=100).map(|i| i as f64 * 1e-4).collect();
    x.extend((1..=190).map(|i| 0.01 + i as f64 * 1e-3));
    x.insert(0, 0.0);
    let c = curve(x, |v| a * v / (b + v), |v| 0.1 * v);
    let smoothed = Options {
        smooth_window: 0.01,
        ..Options::default()
    };
    let m = metrics(&c, &smoothed).unwrap();
    let exact = qh / eps50;
    assert!(rel(m.e50, exact) < 0.05, "E50 {} against {exact}", m.e50);
}

#[test]
fn hyperbolic_e50_between_samples_within_interpolation_bound() {
    // Between samples, the chord of a concave q lies below q, so the interpolated
    // eps50 is late by at most h^2 max|q''| / (8 q'(eps50)) (chord error over q').
    let (a, b, end, n) = (4.0e6, 0.01, 0.2, 4001);
    let q_max = a * end / (b + end);
    let qh = 0.5 * q_max;
    let eps50 = b * qh / (a - qh);
    let h = end / (n - 1) as f64;
    let dq = a * b / (b + eps50 + h).powi(2); // smallest q' near the crossing
    let ddq_max = 2.0 * a * b / (b + eps50 - h).powi(3);
    let bound = h * h * ddq_max / (8.0 * dq);
    let c = curve(grid(n, end), |v| a * v / (b + v), |v| 0.1 * v);
    let m = metrics(&c, &no_smoothing()).unwrap();
    assert!(
        m.eps_a_50 >= eps50 - 1e-15 && m.eps_a_50 - eps50 <= bound,
        "{} {} {}",
        m.eps_a_50,
        eps50,
        bound
    );
}

#[test]
fn softening_curve_peak_at_known_strain() {
    // q = a eps exp(-eps/x0): peak a x0 / e at eps = x0 (a grid point).
    let (a, x0) = (1.0e8, 0.04);
    let x = grid(201, 0.2); // step 0.001, x0 = sample 40
    let c = curve(x, |v| a * v * (-v / x0).exp(), |v| 0.1 * v);
    let m = metrics(&c, &no_smoothing()).unwrap();
    assert!(rel(m.peak_q, a * x0 / std::f64::consts::E) < 1e-14);
    assert!((m.eps_a_at_peak - x0).abs() < 1e-15);
}

#[test]
fn dilating_cubic_curve_known_dilatancy() {
    // eps_v = A x - B x^2 + C x^3, d = -eps_v' = -A + 2B x - 3C x^2, maximum at
    // x* = B / (3C), d* = -A + B^2 / (3C). On an even grid of step h the central
    // difference of x^3 is 3x^2 + h^2, so the computed d is d_exact - C h^2.
    let (ca, cb, cc) = (0.5, 10.0, 50.0);
    let n = 301;
    let end = 0.3;
    let h = end / (n - 1) as f64;
    let x_star = cb / (3.0 * cc); // 0.0667: 66.67 steps, not a grid point
    let d = |x: f64| -ca + 2.0 * cb * x - 3.0 * cc * x * x;
    let c = curve(
        grid(n, end),
        |v| 1.0e6 * v / (0.01 + v),
        |v| ca * v - cb * v * v + cc * v * v * v,
    );
    let m = metrics(&c, &no_smoothing()).unwrap();
    // Nearest grid points to x*.
    let k = (x_star / h).floor();
    let best = [k * h, (k + 1.0) * h]
        .into_iter()
        .max_by(|u, v| d(*u).total_cmp(&d(*v)))
        .unwrap();
    assert!((m.eps_a_at_max_dilatancy - best).abs() < 1e-12);
    assert!(
        (m.max_dilatancy - (d(best) - cc * h * h)).abs() < 1e-9,
        "{}",
        m.max_dilatancy
    );
    // Close to the continuous maximum.
    assert!(m.max_dilatancy <= -ca + cb * cb / (3.0 * cc));
    let sin_psi = m.max_dilatancy / (2.0 + m.max_dilatancy);
    assert!((m.dilation_angle_deg - sin_psi.asin().to_degrees()).abs() < 1e-12);
    assert!(m.dilation_angle_deg > 0.0);
}

#[test]
fn quadratic_dilatancy_exact_on_uneven_spacing() {
    // eps_v = A x - B x^2 on a stretched grid: the three-point formula is exact,
    // so d = -A + 2B x at every interior sample; its maximum is at the last interior one.
    let (ca, cb) = (0.3, 2.0);
    let x: Vec<f64> = (0..200).map(|i| 0.25 * (i as f64 / 199.0).powf(1.7)).collect();
    let x_last_interior = x[198];
    let c = curve(x, |v| 1.0e6 * v / (0.01 + v), |v| ca * v - cb * v * v);
    let m = metrics(&c, &no_smoothing()).unwrap();
    assert_eq!(m.eps_a_at_max_dilatancy, x_last_interior);
    assert!((m.max_dilatancy - (-ca + 2.0 * cb * x_last_interior)).abs() < 1e-10);
}

#[test]
fn contracting_curve_negative_angle_and_linear_smoothing_invariance() {
    // eps_v = k eps_a: d = -k everywhere, also after smoothing (a straight line is
    // unchanged by the centred average); sin(psi) = -k / (2 - k) < 0.
    let k = 0.4;
    let c = curve(grid(401, 0.2), |v| 1.0e6 * v / (0.01 + v), |v| k * v);
    let m = metrics(&c, &Options::default()).unwrap();
    assert!((m.max_dilatancy + k).abs() < 1e-9, "{}", m.max_dilatancy);
    let psi = (-k / (2.0 - k)).asin().to_degrees();
    assert!((m.dilation_angle_deg - psi).abs() < 1e-7);
    assert!(m.dilation_angle_deg < 0.0);
    assert_eq!(dilation_angle_deg(0.0), 0.0);
}

#[test]
fn smoothing_keeps_lines_and_reduces_noise() {
    let x: Vec<f64> = (0..500).map(|i| 0.2 * (i as f64 / 499.0).powi(2)).collect();
    let y: Vec<f64> = x.iter().map(|v| 3.0 - 7.0 * v).collect();
    let s = smooth(&x, &y, 0.01);
    for (a, b) in s.iter().zip(&y) {
        assert!((a - b).abs() < 1e-12);
    }
    let mut rng = Rng(7);
    let x = grid(2001, 0.2);
    let noise: Vec<f64> = x.iter().map(|_| rng.normal()).collect();
    let s = smooth(&x, &noise, 0.01);
    let var = |v: &[f64]| v.iter().map(|a| a * a).sum::<f64>() / v.len() as f64;
    // A window of 0.01 spans 100 samples: the variance falls by far more than 10x.
    assert!(var(&s[100..1900]) < 0.1 * var(&noise[100..1900]));
}

#[test]
fn smoothing_removes_noise_from_the_peak() {
    let (a, b) = (4.0e6, 0.01);
    let mut rng = Rng(11);
    let mut c = curve(grid(2001, 0.2), |v| a * v / (b + v), |v| 0.1 * v);
    for v in c.q.iter_mut().skip(1) {
        *v += 2.0e4 * rng.normal();
    }
    let q_max = a * 0.2 / (b + 0.2);
    let raw = metrics(&c, &no_smoothing()).unwrap();
    let smoothed = metrics(&c, &Options::default()).unwrap();
    // The raw maximum picks the largest noise; the average does not.
    assert!((smoothed.peak_q - q_max).abs() < (raw.peak_q - q_max).abs());
}

#[test]
fn critical_state_means_and_steadiness() {
    // After eps_a = 0.15: q = Q + s (eps - 0.15), e = E + t (eps - 0.15), p = P const.
    // On an even grid the window means are the values at the window midpoint, and
    // the least-squares slopes are s and t exactly.
    let (qc, s, ec, t, pc) = (2.0e6, 1.0e6, 0.65, -0.02, 1.6e6);
    let x = grid(201, 0.2); // window 0.15..0.2: 51 samples, length 0.05
    let len = 0.05;
    let mut c = curve(x.clone(), |v| 1.0e6 * v / (0.01 + v), |v| 0.1 * v);
    for (i, &v) in x.iter().enumerate() {
        if v >= 0.15 - 1e-12 {
            c.q[i] = qc + s * (v - 0.15);
            c.e[i] = ec + t * (v - 0.15);
            c.p[i] = pc;
        }
    }
    let o = Options {
        smooth_window: 0.0,
        cs_from: 0.15 - 1e-9,
        ..Options::default()
    };
    let m = metrics(&c, &o).unwrap();
    let q_mean = qc + s * len / 2.0;
    assert_eq!(m.cs_samples, 51);
    assert!(rel(m.q_cs, q_mean) < 1e-13);
    assert!(rel(m.p_cs, pc) < 1e-13);
    assert!((m.e_cs - (ec + t * len / 2.0)).abs() < 1e-13);
    let q_change = s * len / q_mean;
    assert!(rel(m.cs_q_change, q_change) < 1e-9);
    assert!(rel(m.cs_e_change, t.abs() * len) < 1e-9);
    // q_change = 0.0247 < 0.05 and e change 0.001 < 0.01.
    assert!(m.cs_steady);
    let strict = Options {
        cs_max_q_change: 0.5 * q_change,
        ..o.clone()
    };
    assert!(!metrics(&c, &strict).unwrap().cs_steady);
    let strict_e = Options {
        cs_max_e_change: 0.5 * t.abs() * len,
        ..o
    };
    assert!(!metrics(&c, &strict_e).unwrap().cs_steady);
    let p: CsPoint = (&m).into();
    assert_eq!((p.p, p.q, p.e), (m.p_cs, m.q_cs, m.e_cs));
}

#[test]
fn curve_errors() {
    let o = Options::default();
    assert_eq!(metrics(&Curve::default(), &o), Err(AnalysisError::EmptyCurve));
    let good = curve(grid(401, 0.2), |v| 1.0e6 * v / (0.01 + v), |v| 0.1 * v);

    let mut c = good.clone();
    for col in [&mut c.eps_a, &mut c.eps_v, &mut c.q, &mut c.p, &mut c.e] {
        col.truncate(2);
    }
    assert_eq!(metrics(&c, &o), Err(AnalysisError::TooShort { len: 2, min: 3 }));

    let mut c = good.clone();
    c.p.pop();
    assert!(matches!(
        metrics(&c, &o),
        Err(AnalysisError::LengthMismatch { field: "p", .. })
    ));

    let mut c = good.clone();
    c.q[5] = f64::NAN;
    assert!(matches!(
        metrics(&c, &o),
        Err(AnalysisError::NonFinite {
            field: "q",
            index: 5,
            ..
        })
    ));

    let mut c = good.clone();
    c.eps_a[10] = c.eps_a[9];
    assert!(matches!(
        metrics(&c, &o),
        Err(AnalysisError::NotIncreasing { index: 10, .. })
    ));

    // Never loads.
    let mut c = good.clone();
    c.q.iter_mut().for_each(|v| *v = -1.0);
    assert!(matches!(metrics(&c, &o), Err(AnalysisError::NonPositivePeak { .. })));

    // Starts at its peak: never rises to q_max/2 from below.
    let mut c = good.clone();
    c.q.iter_mut().for_each(|v| *v = 1.0e6);
    assert!(matches!(metrics(&c, &o), Err(AnalysisError::NoHalfPeakCrossing { .. })));

    // Stops before the critical-state window.
    let c = curve(grid(101, 0.1), |v| 1.0e6 * v / (0.01 + v), |v| 0.1 * v);
    assert!(matches!(
        metrics(&c, &o),
        Err(AnalysisError::ShortCsWindow { samples: 0, .. })
    ));

    // Contracts faster than it shortens.
    let c = curve(grid(401, 0.2), |v| 1.0e6 * v / (0.01 + v), |v| 1.5 * v);
    assert!(matches!(
        metrics(&c, &o),
        Err(AnalysisError::DilatancyOutOfRange { .. })
    ));

    let bad = Options {
        smooth_window: -1.0,
        ..o.clone()
    };
    assert!(matches!(
        metrics(&good, &bad),
        Err(AnalysisError::InvalidOption {
            field: "smooth_window",
            ..
        })
    ));
    let bad = Options {
        cs_from: f64::NAN,
        ..o.clone()
    };
    assert!(matches!(
        metrics(&good, &bad),
        Err(AnalysisError::InvalidOption { field: "cs_from", .. })
    ));
    assert!(metrics(&good, &o).is_ok());
    // Messages name the problem.
    let msg = AnalysisError::NoHalfPeakCrossing {
        q_half: 5e5,
        q_start: 1e6,
    }
    .to_string();
    assert!(msg.contains("q_max/2"), "{msg}");
}

/// Points on e = Gamma - lambda log10(p / 1 kPa), q = M p + q0.
fn csl_points(ps: &[f64], m: f64, q0: f64, gamma: f64, lambda: f64) -> Vec<CsPoint> {
    ps.iter()
        .map(|&p| CsPoint {
            p,
            q: m * p + q0,
            e: gamma - lambda * (p / 1.0e3).log10(),
        })
        .collect()
}

#[test]
fn exact_csl_recovered() {
    // Published hydrate-free values: M = 0.984, Gamma = 0.959, lambda = 0.103.
    let (m, gamma, lambda) = (0.984, 0.959, 0.103);
    let ps = [1.0e5, 2.0e5, 5.0e5, 1.0e6, 2.0e6];
    let f = fit_csl(&csl_points(&ps, m, 0.0, gamma, lambda)).unwrap();
    assert_eq!(f.n, 5);
    assert!(rel(f.m, m) < 1e-10);
    assert!(f.m_err < 1e-10 * m);
    let phi = (3.0 * m / (6.0 + m)).asin().to_degrees();
    assert!((f.phi_cs_deg - phi).abs() < 1e-10);
    assert!((f.coulomb_phi_deg - phi).abs() < 1e-10);
    assert!(f.coulomb_c.abs() < 1e-10 * m * ps[4]);
    assert!((f.lambda - lambda).abs() < 1e-10);
    assert!((f.gamma - gamma).abs() < 1e-10);
    assert!(f.lambda_err.unwrap() < 1e-10 && f.gamma_err.unwrap() < 1e-10);
    assert!(f.coulomb_c_err.unwrap() < 1e-10 * m * ps[4]);
}

#[test]
fn exact_coulomb_line_recovered() {
    // q = M' p + q0 with M' = 6 sin(phi) / (3 - sin(phi)), q0 = 6 c cos(phi) / (3 - sin(phi)).
    let (phi, c) = (30f64.to_radians(), 2.0e5);
    let mc = 6.0 * phi.sin() / (3.0 - phi.sin());
    let q0 = 6.0 * c * phi.cos() / (3.0 - phi.sin());
    let f = fit_csl(&csl_points(&[3.0e5, 1.0e6, 4.0e6], mc, q0, 0.9, 0.1)).unwrap();
    assert!((f.coulomb_phi_deg - 30.0).abs() < 1e-10);
    assert!(rel(f.coulomb_c, c) < 1e-10);
    // Through the origin, M is pulled above M' by the intercept.
    assert!(f.m > mc);
}

#[test]
fn two_points_give_values_and_no_intercept_errors() {
    let f = fit_csl(&csl_points(&[2.0e5, 1.0e6], 1.2, 0.0, 0.9, 0.1)).unwrap();
    assert!(rel(f.m, 1.2) < 1e-12);
    assert!(f.m_err.is_finite());
    assert_eq!(
        (f.coulomb_c_err, f.coulomb_phi_err_deg, f.lambda_err, f.gamma_err),
        (None, None, None, None)
    );
    assert!((f.lambda - 0.1).abs() < 1e-12 && (f.gamma - 0.9).abs() < 1e-12);
}

#[test]
fn standard_errors_match_textbook_formulas() {
    // Three points with residuals delta (1, -2, 1): orthogonal to 1 and to x for
    // symmetric x, so the fitted line is the true one, rss = 6 delta^2, s^2 = 6 delta^2,
    // var(slope) = s^2 / Sxx, var(intercept) = s^2 (1/n + xbar^2 / Sxx).
    let (lambda, gamma, de) = (0.1, 0.95, 1.0e-3);
    let (mc, q0, dq) = (1.0, 5.0e4, 1.0e4);
    let r = [1.0, -2.0, 1.0];
    // Two fits: p log-symmetric (x = log10(p / 1 kPa) = 2, 3, 4) for e, then p
    // symmetric for q.
    let ps_log = [1.0e5, 1.0e6, 1.0e7];
    let pts: Vec<CsPoint> = ps_log
        .iter()
        .zip(r)
        .map(|(&p, ri)| CsPoint {
            p,
            q: 1.0 * p,
            e: gamma - lambda * (p / 1.0e3).log10() + de * ri,
        })
        .collect();
    let f = fit_csl(&pts).unwrap();
    let (s2, sxx, xbar) = (6.0 * de * de, 2.0, 3.0);
    assert!((f.lambda - lambda).abs() < 1e-12);
    assert!((f.gamma - gamma).abs() < 1e-12);
    assert!(rel(f.lambda_err.unwrap(), (s2 / sxx).sqrt()) < 1e-9);
    assert!(rel(f.gamma_err.unwrap(), (s2 * (1.0 / 3.0 + xbar * xbar / sxx)).sqrt()) < 1e-9);

    let ps = [1.0e5, 2.0e5, 3.0e5];
    let pts: Vec<CsPoint> = ps
        .iter()
        .zip(r)
        .map(|(&p, ri)| CsPoint {
            p,
            q: mc * p + q0 + dq * ri,
            e: 0.8,
        })
        .collect();
    let f = fit_csl(&pts).unwrap();
    let (s2, sxx, xbar) = (6.0 * dq * dq, 2.0e10, 2.0e5);
    let var_m = s2 / sxx;
    let var_q0 = s2 * (1.0 / 3.0 + xbar * xbar / sxx);
    let cov = -s2 * xbar / sxx;
    // phi(M') and c(M', q0) from the definitions; derivatives by central differences.
    let phi = |m: f64| (3.0 * m / (6.0 + m)).asin();
    let c_of = |m: f64, q0: f64| q0 * (3.0 - phi(m).sin()) / (6.0 * phi(m).cos());
    let hm = 1e-6;
    let dphi = (phi(mc + hm) - phi(mc - hm)) / (2.0 * hm);
    let dc_dm = (c_of(mc + hm, q0) - c_of(mc - hm, q0)) / (2.0 * hm);
    let dc_dq0 = c_of(mc, 1.0);
    let var_c = dc_dm * dc_dm * var_m + dc_dq0 * dc_dq0 * var_q0 + 2.0 * dc_dm * dc_dq0 * cov;
    assert!(rel(f.coulomb_phi_deg, phi(mc).to_degrees()) < 1e-9);
    assert!(rel(f.coulomb_c, c_of(mc, q0)) < 1e-9);
    assert!(rel(f.coulomb_phi_err_deg.unwrap(), (dphi * var_m.sqrt()).to_degrees()) < 1e-6);
    assert!(rel(f.coulomb_c_err.unwrap(), var_c.sqrt()) < 1e-6);
    // Through the origin: M = sum(pq)/sum(p^2), s^2 = rss / (n - 1).
    let spp: f64 = ps.iter().map(|p| p * p).sum();
    let m0: f64 = pts.iter().map(|t| t.p * t.q).sum::<f64>() / spp;
    let rss0: f64 = pts.iter().map(|t| (t.q - m0 * t.p).powi(2)).sum();
    assert!(rel(f.m, m0) < 1e-12);
    assert!(rel(f.m_err, (rss0 / 2.0 / spp).sqrt()) < 1e-9);
    let dphi0 = (phi(m0 + hm) - phi(m0 - hm)) / (2.0 * hm);
    assert!(rel(f.phi_cs_err_deg, (dphi0 * f.m_err).to_degrees()) < 1e-6);
}

#[test]
fn noisy_csl_errors_shrink_with_n() {
    let (m, gamma, lambda) = (0.984, 0.959, 0.103);
    let mut rng = Rng(2012);
    let mut last: Option<CslFit> = None;
    for n in [10, 100, 1000, 10000] {
        let pts: Vec<CsPoint> = (0..n)
            .map(|_| {
                let p = 1.0e5 * 10f64.powf(rng.next()); // 0.1 to 1 MPa, log-uniform
                CsPoint {
                    p,
                    q: m * p + 2.0e4 * rng.normal(),
                    e: gamma - lambda * (p / 1.0e3).log10() + 0.005 * rng.normal(),
                }
            })
            .collect();
        let f = fit_csl(&pts).unwrap();
        // The true values lie within 4 standard errors.
        assert!((f.m - m).abs() < 4.0 * f.m_err, "n {n}: {} +- {}", f.m, f.m_err);
        assert!((f.lambda - lambda).abs() < 4.0 * f.lambda_err.unwrap());
        assert!((f.gamma - gamma).abs() < 4.0 * f.gamma_err.unwrap());
        assert!(f.coulomb_c.abs() < 4.0 * f.coulomb_c_err.unwrap());
        let phi = (3.0 * m / (6.0 + m)).asin().to_degrees();
        assert!((f.phi_cs_deg - phi).abs() < 4.0 * f.phi_cs_err_deg);
        assert!((f.coulomb_phi_deg - phi).abs() < 4.0 * f.coulomb_phi_err_deg.unwrap());
        if let Some(prev) = last {
            // 10x the points: errors fall by about sqrt(10) = 3.16.
            for (a, b) in [
                (prev.m_err, f.m_err),
                (prev.phi_cs_err_deg, f.phi_cs_err_deg),
                (prev.lambda_err.unwrap(), f.lambda_err.unwrap()),
                (prev.gamma_err.unwrap(), f.gamma_err.unwrap()),
                (prev.coulomb_c_err.unwrap(), f.coulomb_c_err.unwrap()),
                (prev.coulomb_phi_err_deg.unwrap(), f.coulomb_phi_err_deg.unwrap()),
            ] {
                let ratio = a / b;
                assert!(ratio > 2.0 && ratio < 5.0, "n {n}: ratio {ratio}");
            }
        }
        last = Some(f);
    }
}

#[test]
fn csl_errors() {
    let one = csl_points(&[1.0e6], 1.0, 0.0, 0.9, 0.1);
    assert_eq!(fit_csl(&one), Err(AnalysisError::TooFewCsPoints { n: 1, min: 2 }));
    assert_eq!(fit_csl(&[]), Err(AnalysisError::TooFewCsPoints { n: 0, min: 2 }));
    let same = csl_points(&[1.0e6, 1.0e6, 1.0e6], 1.0, 0.0, 0.9, 0.1);
    assert!(matches!(
        fit_csl(&same),
        Err(AnalysisError::DegenerateCsPoints { n: 3, .. })
    ));
    let mut bad = csl_points(&[1.0e5, 1.0e6], 1.0, 0.0, 0.9, 0.1);
    bad[1].p = 0.0;
    assert!(matches!(
        fit_csl(&bad),
        Err(AnalysisError::InvalidCsPoint {
            index: 1,
            field: "p",
            ..
        })
    ));
    bad[1].p = 1.0e6;
    bad[0].e = f64::INFINITY;
    assert!(matches!(
        fit_csl(&bad),
        Err(AnalysisError::InvalidCsPoint {
            index: 0,
            field: "e",
            ..
        })
    ));
    // q = 4 p: sin(phi) = 12/10 > 1.
    let steep = csl_points(&[1.0e5, 1.0e6], 4.0, 0.0, 0.9, 0.1);
    assert!(matches!(
        fit_csl(&steep),
        Err(AnalysisError::StressRatioOutOfRange { what: "M", .. })
    ));
}

#[test]
fn dissociation_metrics_read_the_gains_the_end_and_the_bonds_halfway() {
    // 11 samples over 1 ms; the hydrate shrinks over 0.6 ms, so halfway is t = 0.3 ms,
    // between the samples at 0.2 and 0.4 ms (bonds 80 and 60 of 100: 70 there).
    let time: Vec<f64> = (0..=10).map(|i| i as f64 * 1e-4).collect();
    let d = DissociationCurve {
        eps_a: time.iter().map(|t| 0.01 + 20.0 * t).collect(),
        eps_v: time.iter().map(|t| 0.002 + 5.0 * t).collect(),
        q: time.iter().map(|t| 1e6 - 1e8 * t).collect(),
        bonds: time.iter().map(|t| (100.0 - 1e5 * t).max(0.0)).collect(),
        time,
    };
    let mut m = TestMetrics::default();
    dissociation_metrics(&d, 6e-4, &mut m);
    assert!(rel(m.diss_eps_a, 0.02) < 1e-12, "{}", m.diss_eps_a);
    assert!(rel(m.diss_eps_v, 0.005) < 1e-12, "{}", m.diss_eps_v);
    assert!(rel(m.diss_q, 0.9e6) < 1e-12, "{}", m.diss_q);
    assert!(rel(m.diss_bonds_half, 0.7) < 1e-12, "{}", m.diss_bonds_half);
    // The shear's metrics are not touched.
    assert!(m.peak_q.is_nan());
    // Without bonds: no fraction; too short or ragged: nothing.
    let mut free = d.clone();
    free.bonds.iter_mut().for_each(|b| *b = 0.0);
    let mut m = TestMetrics::default();
    dissociation_metrics(&free, 6e-4, &mut m);
    assert!(m.diss_eps_a.is_finite() && m.diss_bonds_half.is_nan());
    let mut short = d.clone();
    for c in [
        &mut short.time,
        &mut short.eps_a,
        &mut short.eps_v,
        &mut short.q,
        &mut short.bonds,
    ] {
        c.truncate(1);
    }
    let mut ragged = d.clone();
    ragged.q.pop();
    for bad in [short, ragged] {
        let mut m = TestMetrics::default();
        dissociation_metrics(&bad, 6e-4, &mut m);
        assert!(m.diss_eps_a.is_nan() && m.diss_bonds_half.is_nan());
    }
}

/// The secant moduli at 0.1% and 0.5% of a hyperbolic curve sampled at both strains,
/// and the dilatancy over the critical-state window of a specimen still dilating at a
/// steady rate there.
#[test]
fn secant_moduli_and_the_critical_state_dilatancy() {
    let (a, b) = (4.0e6, 0.01);
    let mut x = grid(401, 0.2);
    x.extend([0.001, 0.005]);
    x.sort_by(f64::total_cmp);
    x.dedup();
    // eps_v = 0.01 eps - 0.3 (eps - 0.1)^+ : dilatancy 0.29 past 10%.
    let c = curve(x, |v| a * v / (b + v), |v| 0.01 * v - 0.3 * (v - 0.1).max(0.0));
    let m = metrics(&c, &no_smoothing()).unwrap();
    assert!(rel(m.secant_01, a / (b + 0.001)) < 1e-12, "{}", m.secant_01);
    assert!(rel(m.secant_05, a / (b + 0.005)) < 1e-12, "{}", m.secant_05);
    assert!(rel(m.cs_dilatancy, 0.29) < 1e-9, "{}", m.cs_dilatancy);
    // A curve that stops short of 0.5% has no secant there.
    let c = curve(grid(3, 0.004), |v| a * v / (b + v), |_| 0.0);
    let short = Options {
        cs_from: 0.002,
        ..no_smoothing()
    };
    let m = metrics(&c, &short).unwrap();
    assert!(m.secant_05.is_nan() && m.secant_01.is_finite());
}
