//! The critical state line through several tests' critical states: friction angle
//! of M, the fit through the origin and the e - ln p line, with standard errors.

use super::*;

/// Friction angle, degrees, of a stress ratio M = q / p in triaxial compression:
/// sin(phi) = 3M / (6 + M). Errors unless 0 <= M < 3.
pub fn friction_angle_deg(m: f64, what: &'static str) -> Result<f64, AnalysisError> {
    if !(m.is_finite() && (0.0..3.0).contains(&m)) {
        return Err(AnalysisError::StressRatioOutOfRange { what, value: m });
    }
    Ok((3.0 * m / (6.0 + m)).asin().to_degrees())
}

/// d phi / d M, radians, of sin(phi) = 3M / (6 + M): 18 / ((6 + M)^2 cos(phi)),
/// with cos(phi) = sqrt((6 - 2M)(6 + 4M)) / (6 + M). Finite for 0 <= M < 3.
fn dphi_dm(m: f64) -> f64 {
    18.0 / ((6.0 + m) * ((6.0 - 2.0 * m) * (6.0 + 4.0 * m)).sqrt())
}

/// Fit the critical state line through the critical states of several tests.
///
/// - q = M p through the origin (least squares), sin(phi_cs) = 3M / (6 + M);
/// - Coulomb line q = M' p + q0 (ordinary least squares), read for triaxial compression as
///   M' = 6 sin(phi) / (3 - sin(phi)) and q0 = 6 c cos(phi) / (3 - sin(phi));
/// - e = Gamma - lambda log10(p / 1 kPa) (least squares; p in Pa in the input).
///
/// Standard errors from the residuals (n - 1 degrees of freedom through the origin,
/// n - 2 with an intercept, so those are `None` for n = 2), propagated to the angles and
/// to c at first order.
///
/// Errors: fewer than 2 points; a non-finite field or p <= 0; all points at the same p;
/// a fitted M or M' outside [0, 3) (no friction angle).
pub fn fit_csl(points: &[CsPoint]) -> Result<CslFit, AnalysisError> {
    let s = fit_csl_slopes(points)?;
    let n = points.len();
    let p: Vec<f64> = points.iter().map(|pt| pt.p).collect();
    let q: Vec<f64> = points.iter().map(|pt| pt.q).collect();
    let degenerate = AnalysisError::DegenerateCsPoints { n, p: p[0] };
    // Coulomb line.
    let cl = Ols::fit(&p, &q).ok_or(degenerate.clone())?;
    let mc = cl.slope;
    let q0 = cl.intercept;
    let coulomb_phi_deg = friction_angle_deg(mc, "Coulomb M'")?;
    let dmc = (6.0 - 2.0 * mc) * (6.0 + 4.0 * mc); // > 0 for 0 <= M' < 3
    let g = 3.0 / dmc.sqrt(); // c = g(M') q0
    let dg = (24.0 * mc - 18.0) / dmc.powf(1.5);
    let coulomb_c = g * q0;
    let cov = cl.covariance();
    let coulomb_phi_err_deg = cov.map(|v| (dphi_dm(mc) * v.slope.sqrt()).to_degrees());
    let coulomb_c_err = cov.map(|v| {
        // c = g(M') q0: gradient (q0 g', g).
        let (a, b) = (q0 * dg, g);
        (a * a * v.slope + b * b * v.intercept + 2.0 * a * b * v.cross)
            .max(0.0)
            .sqrt()
    });

    Ok(CslFit {
        m: s.m,
        m_err: s.m_err,
        phi_cs_deg: s.phi_cs_deg,
        phi_cs_err_deg: s.phi_cs_err_deg,
        coulomb_c,
        coulomb_c_err,
        coulomb_phi_deg,
        coulomb_phi_err_deg,
        lambda: s.lambda,
        lambda_err: s.lambda_err,
        gamma: s.gamma,
        gamma_err: s.gamma_err,
        n,
    })
}

/// The critical-state line without the Coulomb line ([`fit_csl`]'s M, phi_cs, lambda,
/// Gamma and their errors, by the same formulas): what a comparison of codes needs,
/// defined also where two points put the Coulomb line's slope outside [0, 3).
///
/// Errors: fewer than 2 points; a non-finite field or p <= 0; all points at the same p;
/// a fitted M outside [0, 3).
pub fn fit_csl_slopes(points: &[CsPoint]) -> Result<CslSlopes, AnalysisError> {
    let n = points.len();
    if n < 2 {
        return Err(AnalysisError::TooFewCsPoints { n, min: 2 });
    }
    for (index, pt) in points.iter().enumerate() {
        for (field, value) in [("p", pt.p), ("q", pt.q), ("e", pt.e)] {
            if !value.is_finite() {
                return Err(AnalysisError::InvalidCsPoint {
                    index,
                    field,
                    value,
                    allowed: "finite",
                });
            }
        }
        if pt.p <= 0.0 {
            return Err(AnalysisError::InvalidCsPoint {
                index,
                field: "p",
                value: pt.p,
                allowed: "> 0 Pa",
            });
        }
    }
    let p: Vec<f64> = points.iter().map(|pt| pt.p).collect();
    let q: Vec<f64> = points.iter().map(|pt| pt.q).collect();
    let e: Vec<f64> = points.iter().map(|pt| pt.e).collect();
    let degenerate = AnalysisError::DegenerateCsPoints { n, p: p[0] };

    // Through the origin.
    let spp: f64 = p.iter().map(|v| v * v).sum();
    let spq: f64 = p.iter().zip(&q).map(|(a, b)| a * b).sum();
    let m = spq / spp;
    let rss0: f64 = p.iter().zip(&q).map(|(a, b)| (b - m * a).powi(2)).sum();
    let m_err = (rss0 / (n - 1) as f64 / spp).sqrt();
    let phi_cs_deg = friction_angle_deg(m, "M")?;
    let phi_cs_err_deg = (dphi_dm(m) * m_err).to_degrees();

    // e-log p'.
    let x: Vec<f64> = p.iter().map(|v| (v / P_REF).log10()).collect();
    let el = Ols::fit(&x, &e).ok_or(degenerate)?;
    let ecov = el.covariance();

    Ok(CslSlopes {
        m,
        m_err,
        phi_cs_deg,
        phi_cs_err_deg,
        lambda: -el.slope,
        lambda_err: ecov.map(|v| v.slope.sqrt()),
        gamma: el.intercept,
        gamma_err: ecov.map(|v| v.intercept.sqrt()),
        n,
    })
}
