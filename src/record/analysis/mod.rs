//! Analysis of drained triaxial compression tests, as in Jung, Santamarina & Soga (2012)
//! (definitions in `PARAMETERS.md`, section "Definitions"): peak strength, secant
//! stiffness E50, critical state, dilatancy and dilation angle of one test, and the
//! critical state line (CSL) through the critical states of several tests.
//!
//! Pure functions over curves: no I/O, no panics, no silent NaN. Every failure is an
//! [`AnalysisError`] that names the problem; standard errors that need more points than
//! were given are `None`.
//!
//! Units: SI inside (Pa for stresses, fractions for strains); the only conversion is
//! `p / 1 kPa` inside the logarithm of the CSL in the e-log p' plane, as the paper
//! writes it. Sign convention: compression positive for stresses and strains, so a
//! dilating specimen has a decreasing volumetric strain.
//!
//! ```text
//!  Curve --validate--> smooth q, eps_v (centred moving average in eps_a)
//!          |-> peak q, E50 (secant from the origin at q_max / 2)
//!          |-> critical state: window means and a least-squares steadiness test
//!          |-> dilatancy d = -d eps_v / d eps_a, sin(psi) = d / (2 + d)
//!  [CsPoint] --> CslFit: q = M p (through the origin), q = M' p + q0 (Coulomb),
//!                e = Gamma - lambda log10(p / 1 kPa)
//! ```

use serde::{Deserialize, Serialize};

/// The reference pressure of the e-log p' line, Pa (1 kPa).
pub const P_REF: f64 = 1.0e3;

/// Smallest number of samples in a [`Curve`] (central differences need three).
pub const MIN_SAMPLES: usize = 3;

/// Errors of the analysis. Each renders as one line naming the quantity and the value.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    /// The curve has no samples.
    #[error("curve is empty: no samples to analyse")]
    EmptyCurve,
    /// The curve has fewer samples than the analysis needs.
    #[error("curve has {len} samples, needs at least {min}")]
    TooShort {
        /// Number of samples.
        len: usize,
        /// Minimum number of samples.
        min: usize,
    },
    /// One column of the curve has a different length from `eps_a`.
    #[error("curve column `{field}` has {len} samples, eps_a has {expected}")]
    LengthMismatch {
        /// Column name.
        field: &'static str,
        /// Its length.
        len: usize,
        /// Length of `eps_a`.
        expected: usize,
    },
    /// A sample is NaN or infinite.
    #[error("curve column `{field}`[{index}] = {value}: must be finite")]
    NonFinite {
        /// Column name.
        field: &'static str,
        /// Sample index.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// The axial strain does not increase strictly from sample to sample.
    #[error("eps_a[{index}] = {value} is not above eps_a[{}] = {prev}: axial strain must increase strictly", .index - 1)]
    NotIncreasing {
        /// Index of the sample that does not increase.
        index: usize,
        /// The previous value.
        prev: f64,
        /// The offending value.
        value: f64,
    },
    /// An option is outside its allowed range.
    #[error("option `{field}` = {value}: must be {allowed}")]
    InvalidOption {
        /// Option name.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// The allowed range.
        allowed: &'static str,
    },
    /// The (smoothed) deviatoric stress never becomes positive.
    #[error("peak q = {peak_q} Pa is not positive: the curve never loads in compression")]
    NonPositivePeak {
        /// Maximum of the smoothed q, Pa.
        peak_q: f64,
    },
    /// The curve does not rise to q_max / 2 from below, so E50 is undefined.
    #[error(
        "q never rises to q_max/2 = {q_half} Pa from below: it starts at {q_start} Pa \
         (is q measured from the start of shear?); E50 undefined"
    )]
    NoHalfPeakCrossing {
        /// Half the peak deviatoric stress, Pa.
        q_half: f64,
        /// The first (smoothed) q, Pa.
        q_start: f64,
    },
    /// q reaches q_max / 2 at a non-positive axial strain, so the secant from the origin
    /// is undefined.
    #[error("q reaches q_max/2 at eps_a = {eps_a}, not positive: the secant modulus from the origin is undefined")]
    NonPositiveStrainAtHalfPeak {
        /// Axial strain at q_max / 2.
        eps_a: f64,
    },
    /// Fewer than two samples lie in the critical-state window.
    #[error(
        "{samples} sample(s) at eps_a >= cs_from = {cs_from} (curve ends at eps_a = {eps_a_end}): \
         the critical-state window needs at least 2"
    )]
    ShortCsWindow {
        /// Start of the window.
        cs_from: f64,
        /// Last axial strain of the curve.
        eps_a_end: f64,
        /// Samples in the window.
        samples: usize,
    },
    /// The mean q over the critical-state window is not positive.
    #[error("mean q over the critical-state window = {q_cs} Pa is not positive: no critical state in compression")]
    NonPositiveCsQ {
        /// Mean q over the window, Pa.
        q_cs: f64,
    },
    /// The largest dilatancy is at or below -1: sin(psi) = d / (2 + d) is undefined.
    #[error(
        "max dilatancy -d eps_v/d eps_a = {max_dilatancy} <= -1 (at eps_a = {eps_a}): the radial strain never \
         extends, not a triaxial compression curve; dilation angle undefined"
    )]
    DilatancyOutOfRange {
        /// Largest dilatancy.
        max_dilatancy: f64,
        /// Where it is reached.
        eps_a: f64,
    },
    /// Too few critical-state points for a line.
    #[error("{n} critical-state point(s): the CSL fit needs at least {min}")]
    TooFewCsPoints {
        /// Points given.
        n: usize,
        /// Points needed.
        min: usize,
    },
    /// A critical-state point is not finite, or its p is not positive.
    #[error("critical-state point [{index}].{field} = {value}: must be {allowed}")]
    InvalidCsPoint {
        /// Point index.
        index: usize,
        /// Field name.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// The allowed range.
        allowed: &'static str,
    },
    /// All critical-state points have the same p: a line with an intercept is undefined.
    #[error("all {n} critical-state points have p = {p} Pa: a line with an intercept needs distinct p")]
    DegenerateCsPoints {
        /// Points given.
        n: usize,
        /// Their common p, Pa.
        p: f64,
    },
    /// A fitted stress ratio has no friction angle in triaxial compression.
    #[error("{what} = {value}: sin(phi) = 3M/(6+M) needs 0 <= M < 3 for a friction angle in [0, 90) deg")]
    StressRatioOutOfRange {
        /// Which slope (`M` or `Coulomb M'`).
        what: &'static str,
        /// Its value.
        value: f64,
    },
}

/// One drained triaxial compression test, sampled at increasing axial strain.
///
/// All columns have the same length; sample `i` of each column belongs together.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Curve {
    /// Axial strain (fraction, compression positive), strictly increasing.
    pub eps_a: Vec<f64>,
    /// Volumetric strain (fraction, compression positive: dilation makes it decrease).
    pub eps_v: Vec<f64>,
    /// Deviatoric stress q = s1 - s3, Pa, measured from the start of shear.
    pub q: Vec<f64>,
    /// Mean effective stress p = (s1 + 2 s3) / 3, Pa.
    pub p: Vec<f64>,
    /// Void ratio (volume of voids / volume of solids; hydrate counts as void).
    pub e: Vec<f64>,
}

/// Options of [`metrics`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Options {
    /// Full width, in axial strain, of the centred moving average applied to q and eps_v
    /// before the peak, E50 and dilatancy (e.g. 0.005); 0 = no smoothing. Must be >= 0.
    ///
    /// The average at sample i is the mean of the piecewise-linear interpolant over
    /// [eps_a_i - h, eps_a_i + h], with h = min(width / 2, distance to either end of the
    /// curve): the window stays centred (so a straight line is unchanged, on any
    /// spacing) and the end samples are left as they are.
    pub smooth_window: f64,
    /// Start of the critical-state window, axial strain (fraction); the window runs to
    /// the end of the curve. Default 0.15.
    pub cs_from: f64,
    /// Steadiness of q: the largest allowed |slope * window length| / mean q of the
    /// least-squares line of q against eps_a over the window (fraction). Default 0.05.
    pub cs_max_q_change: f64,
    /// Steadiness of e: the largest allowed |slope * window length| of the least-squares
    /// line of e against eps_a over the window (void ratio). Default 0.01.
    pub cs_max_e_change: f64,
}

impl Default for Options {
    /// smooth_window 0.005, cs_from 0.15, cs_max_q_change 0.05, cs_max_e_change 0.01.
    fn default() -> Self {
        Options {
            smooth_window: 0.005,
            cs_from: 0.15,
            cs_max_q_change: 0.05,
            cs_max_e_change: 0.01,
        }
    }
}

/// What [`metrics`] measures on one test.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TestMetrics {
    /// Peak deviatoric stress: the maximum of the smoothed q, Pa.
    pub peak_q: f64,
    /// Axial strain at the (first) peak of the smoothed q (fraction).
    pub eps_a_at_peak: f64,
    /// Critical-state deviatoric stress: mean of q over eps_a >= cs_from, Pa.
    pub q_cs: f64,
    /// Critical-state mean effective stress: mean of p over eps_a >= cs_from, Pa.
    pub p_cs: f64,
    /// Critical-state void ratio: mean of e over eps_a >= cs_from.
    pub e_cs: f64,
    /// Whether `cs_q_change <= cs_max_q_change` and `cs_e_change <= cs_max_e_change`.
    pub cs_steady: bool,
    /// |slope * window length| / q_cs of the least-squares line of q against eps_a over
    /// the critical-state window (fraction).
    pub cs_q_change: f64,
    /// |slope * window length| of the least-squares line of e against eps_a over the
    /// critical-state window (void ratio).
    pub cs_e_change: f64,
    /// Number of samples in the critical-state window.
    pub cs_samples: usize,
    /// Secant modulus from the origin at half the peak: E50 = (q_max / 2) / eps_a_50, Pa.
    pub e50: f64,
    /// Axial strain where the smoothed q first reaches q_max / 2, by linear
    /// interpolation between samples (fraction).
    pub eps_a_50: f64,
    /// Largest dilatancy d = -d eps_v / d eps_a (positive when dilating), by central
    /// differences of the smoothed eps_v at the interior samples.
    pub max_dilatancy: f64,
    /// Axial strain at the largest dilatancy (fraction).
    pub eps_a_at_max_dilatancy: f64,
    /// Peak dilation angle psi, degrees, from sin(psi) = d / (2 + d) with d the largest
    /// dilatancy (Vermeer & de Borst 1984, triaxial compression, compression-positive
    /// strains: sin(psi) = -deps_v / (2 deps_a - deps_v)). Negative when the specimen
    /// only contracts (max_dilatancy < 0), zero when max_dilatancy = 0.
    pub dilation_angle_deg: f64,
}

/// The critical state of one test (inputs of [`fit_csl`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CsPoint {
    /// Mean effective stress, Pa (positive).
    pub p: f64,
    /// Deviatoric stress, Pa.
    pub q: f64,
    /// Void ratio.
    pub e: f64,
}

impl From<&TestMetrics> for CsPoint {
    /// The critical state (p_cs, q_cs, e_cs) of a test.
    fn from(m: &TestMetrics) -> Self {
        CsPoint {
            p: m.p_cs,
            q: m.q_cs,
            e: m.e_cs,
        }
    }
}

/// The critical state line fitted by [`fit_csl`]. Standard errors are one sigma, from
/// the residuals of the least-squares fits; errors of derived quantities are
/// propagated to first order (derivatives of the conversion formulas).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CslFit {
    /// Critical stress ratio M of the line q = M p through the origin, least squares:
    /// M = sum(p q) / sum(p^2).
    pub m: f64,
    /// Standard error of M: sqrt(s^2 / sum(p^2)), s^2 = sum((q - M p)^2) / (n - 1).
    pub m_err: f64,
    /// Critical-state friction angle, degrees: sin(phi_cs) = 3M / (6 + M).
    pub phi_cs_deg: f64,
    /// Standard error of phi_cs, degrees: dphi/dM = 18 / ((6 + M)^2 cos(phi_cs)).
    pub phi_cs_err_deg: f64,
    /// Apparent cohesion c, Pa, of the Coulomb line q = M' p + q0 (ordinary least squares
    /// with an intercept) read for triaxial compression: M' = 6 sin(phi) / (3 - sin(phi)),
    /// q0 = 6 c cos(phi) / (3 - sin(phi)), so c = q0 (3 - sin(phi)) / (6 cos(phi)) =
    /// 3 q0 / sqrt((6 - 2M')(6 + 4M')).
    pub coulomb_c: f64,
    /// Standard error of c, Pa (first order in M' and q0 with their covariance); `None`
    /// with fewer than 3 points (no degree of freedom left).
    pub coulomb_c_err: Option<f64>,
    /// Friction angle of the Coulomb line, degrees: sin(phi) = 3M' / (6 + M').
    pub coulomb_phi_deg: f64,
    /// Standard error of the Coulomb friction angle, degrees; `None` with fewer than 3 points.
    pub coulomb_phi_err_deg: Option<f64>,
    /// Slope lambda of e = Gamma - lambda log10(p / 1 kPa), least squares.
    pub lambda: f64,
    /// Standard error of lambda; `None` with fewer than 3 points.
    pub lambda_err: Option<f64>,
    /// Void ratio Gamma of the CSL at p = 1 kPa.
    pub gamma: f64,
    /// Standard error of Gamma; `None` with fewer than 3 points.
    pub gamma_err: Option<f64>,
    /// Number of critical-state points.
    pub n: usize,
}

/// The part of [`CslFit`] that [`fit_csl_slopes`] returns (fields as there).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CslSlopes {
    /// M of q = M p through the origin.
    pub m: f64,
    /// Standard error of M.
    pub m_err: f64,
    /// phi_cs, degrees.
    pub phi_cs_deg: f64,
    /// Standard error of phi_cs, degrees.
    pub phi_cs_err_deg: f64,
    /// lambda of e = Gamma - lambda log10(p / 1 kPa).
    pub lambda: f64,
    /// Standard error of lambda; `None` with fewer than 3 points.
    pub lambda_err: Option<f64>,
    /// Gamma, e of the CSL at 1 kPa.
    pub gamma: f64,
    /// Standard error of Gamma; `None` with fewer than 3 points.
    pub gamma_err: Option<f64>,
    /// Number of points.
    pub n: usize,
}

/// Peak, stiffness, critical state and dilatancy of one drained triaxial compression test.
///
/// - peak q: the maximum of the smoothed q, and the axial strain there;
/// - E50 = (q_max / 2) / eps_a_50, the secant modulus from the origin to the first point
///   where the raw q reaches q_max / 2 (linear interpolation between samples; q_max is
///   the smoothed peak). Not the smoothed q: q_max / 2 is reached within the first
///   tenths of a percent of strain, where the centred window shrinks to [0, 2 eps_a] and
///   averages the concave rise with the origin, which lowered E50 by a quarter on the
///   cross-code specimens;
/// - critical state: means of the raw q, p, e over eps_a >= `cs_from`; steadiness from
///   least-squares lines of q and e against eps_a over that window
///   (`cs_q_change = |slope L| / q_cs`, `cs_e_change = |slope L|`, L the window length);
/// - dilatancy d = -d eps_v / d eps_a by the three-point central difference of the
///   smoothed eps_v (exact for quadratics on any spacing) at the interior samples; its
///   maximum gives the dilation angle, sin(psi) = d / (2 + d).
///
/// Errors: a curve that is empty, shorter than [`MIN_SAMPLES`], ragged, not finite, or
/// not strictly increasing in eps_a; invalid options; q that never becomes positive or
/// does not rise to q_max / 2 from below; fewer than 2 samples in the critical-state
/// window or a non-positive mean q there; a largest dilatancy at or below -1.
pub fn metrics(c: &Curve, o: &Options) -> Result<TestMetrics, AnalysisError> {
    validate_curve(c)?;
    validate_options(o)?;
    let x = &c.eps_a;
    let n = x.len();

    let q_s = smooth(x, &c.q, o.smooth_window);
    let ev_s = smooth(x, &c.eps_v, o.smooth_window);

    // Peak (first maximum).
    let mut i_peak = 0;
    for (i, &qi) in q_s.iter().enumerate() {
        if qi > q_s[i_peak] {
            i_peak = i;
        }
    }
    let peak_q = q_s[i_peak];
    if peak_q <= 0.0 {
        return Err(AnalysisError::NonPositivePeak { peak_q });
    }

    // E50, on the raw curve.
    let q_half = 0.5 * peak_q;
    let q = &c.q;
    if q[0] >= q_half {
        return Err(AnalysisError::NoHalfPeakCrossing { q_half, q_start: q[0] });
    }
    // Exists when the raw q reaches q_half somewhere (it does where the smoothed one,
    // a mean of the raw one, does); i50 >= 1.
    let i50 = q
        .iter()
        .position(|&v| v >= q_half)
        .ok_or(AnalysisError::NoHalfPeakCrossing { q_half, q_start: q[0] })?;
    let (q0, q1) = (q[i50 - 1], q[i50]);
    let eps_a_50 = x[i50 - 1] + (q_half - q0) / (q1 - q0) * (x[i50] - x[i50 - 1]);
    if eps_a_50 <= 0.0 {
        return Err(AnalysisError::NonPositiveStrainAtHalfPeak { eps_a: eps_a_50 });
    }
    let e50 = q_half / eps_a_50;

    // Critical state.
    let i_cs = x.partition_point(|&v| v < o.cs_from);
    let samples = n - i_cs;
    if samples < 2 {
        return Err(AnalysisError::ShortCsWindow {
            cs_from: o.cs_from,
            eps_a_end: x[n - 1],
            samples,
        });
    }
    let xw = &x[i_cs..];
    let q_cs = mean(&c.q[i_cs..]);
    let p_cs = mean(&c.p[i_cs..]);
    let e_cs = mean(&c.e[i_cs..]);
    if q_cs <= 0.0 {
        return Err(AnalysisError::NonPositiveCsQ { q_cs });
    }
    let length = xw[samples - 1] - xw[0];
    // Distinct abscissae (strictly increasing, >= 2 samples): the fits exist.
    let q_line = Ols::fit(xw, &c.q[i_cs..]).ok_or(AnalysisError::ShortCsWindow {
        cs_from: o.cs_from,
        eps_a_end: x[n - 1],
        samples,
    })?;
    let e_line = Ols::fit(xw, &c.e[i_cs..]).ok_or(AnalysisError::ShortCsWindow {
        cs_from: o.cs_from,
        eps_a_end: x[n - 1],
        samples,
    })?;
    let cs_q_change = (q_line.slope * length).abs() / q_cs;
    let cs_e_change = (e_line.slope * length).abs();
    let cs_steady = cs_q_change <= o.cs_max_q_change && cs_e_change <= o.cs_max_e_change;

    // Dilatancy at the interior samples.
    let mut max_dilatancy = f64::NEG_INFINITY;
    let mut eps_a_at_max_dilatancy = x[1];
    for i in 1..n - 1 {
        let d = -derivative3(x[i - 1], x[i], x[i + 1], ev_s[i - 1], ev_s[i], ev_s[i + 1]);
        if d > max_dilatancy {
            max_dilatancy = d;
            eps_a_at_max_dilatancy = x[i];
        }
    }
    if max_dilatancy <= -1.0 {
        return Err(AnalysisError::DilatancyOutOfRange {
            max_dilatancy,
            eps_a: eps_a_at_max_dilatancy,
        });
    }
    let dilation_angle_deg = dilation_angle_deg(max_dilatancy);

    Ok(TestMetrics {
        peak_q,
        eps_a_at_peak: x[i_peak],
        q_cs,
        p_cs,
        e_cs,
        cs_steady,
        cs_q_change,
        cs_e_change,
        cs_samples: samples,
        e50,
        eps_a_50,
        max_dilatancy,
        eps_a_at_max_dilatancy,
        dilation_angle_deg,
    })
}

/// Dilation angle, degrees, of a dilatancy d = -d eps_v / d eps_a in triaxial compression:
/// sin(psi) = d / (2 + d) (Vermeer & de Borst 1984 with compression-positive strains).
/// Negative for d < 0 (contraction); defined for d > -1 (at d <= -1 the argument leaves
/// [-1, 1] and the result is NaN: [`metrics`] refuses such curves before calling it).
pub fn dilation_angle_deg(d: f64) -> f64 {
    (d / (2.0 + d)).asin().to_degrees()
}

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

fn validate_curve(c: &Curve) -> Result<(), AnalysisError> {
    let n = c.eps_a.len();
    if n == 0 && [c.eps_v.len(), c.q.len(), c.p.len(), c.e.len()].iter().all(|&l| l == 0) {
        return Err(AnalysisError::EmptyCurve);
    }
    let cols: [(&'static str, &[f64]); 5] = [
        ("eps_a", &c.eps_a),
        ("eps_v", &c.eps_v),
        ("q", &c.q),
        ("p", &c.p),
        ("e", &c.e),
    ];
    for (field, col) in cols {
        if col.len() != n {
            return Err(AnalysisError::LengthMismatch {
                field,
                len: col.len(),
                expected: n,
            });
        }
    }
    if n < MIN_SAMPLES {
        return Err(AnalysisError::TooShort {
            len: n,
            min: MIN_SAMPLES,
        });
    }
    for (field, col) in cols {
        if let Some((index, &value)) = col.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(AnalysisError::NonFinite { field, index, value });
        }
    }
    for i in 1..n {
        if c.eps_a[i] <= c.eps_a[i - 1] {
            return Err(AnalysisError::NotIncreasing {
                index: i,
                prev: c.eps_a[i - 1],
                value: c.eps_a[i],
            });
        }
    }
    Ok(())
}

fn validate_options(o: &Options) -> Result<(), AnalysisError> {
    let checks: [(&'static str, f64, &'static str); 4] = [
        ("smooth_window", o.smooth_window, "finite and >= 0 (axial strain)"),
        ("cs_from", o.cs_from, "finite (axial strain)"),
        (
            "cs_max_q_change",
            o.cs_max_q_change,
            "finite and >= 0 (fraction of q_cs)",
        ),
        ("cs_max_e_change", o.cs_max_e_change, "finite and >= 0 (void ratio)"),
    ];
    for (field, value, allowed) in checks {
        if !value.is_finite() || (field != "cs_from" && value < 0.0) {
            return Err(AnalysisError::InvalidOption { field, value, allowed });
        }
    }
    Ok(())
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// Centred moving average of y(x) over a window of full width `width` in x: at each
/// sample, the mean of the piecewise-linear interpolant over [x_i - h, x_i + h] with
/// h = min(width / 2, x_i - x_0, x_last - x_i). `x` strictly increasing, len >= 2.
pub fn smooth(x: &[f64], y: &[f64], width: f64) -> Vec<f64> {
    let n = x.len();
    if width <= 0.0 || n < 2 {
        return y.to_vec();
    }
    // Cumulative integral of the interpolant at the samples (trapezoids).
    let mut cum = vec![0.0; n];
    for k in 1..n {
        cum[k] = cum[k - 1] + 0.5 * (y[k] + y[k - 1]) * (x[k] - x[k - 1]);
    }
    // Integral from x_0 to t, x_0 <= t <= x_last.
    let integral = |t: f64| -> f64 {
        let k = x.partition_point(|&v| v <= t).saturating_sub(1).min(n - 2);
        let yt = y[k] + (t - x[k]) * (y[k + 1] - y[k]) / (x[k + 1] - x[k]);
        cum[k] + 0.5 * (t - x[k]) * (y[k] + yt)
    };
    (0..n)
        .map(|i| {
            let h = (0.5 * width).min(x[i] - x[0]).min(x[n - 1] - x[i]);
            if h > 0.0 {
                (integral(x[i] + h) - integral(x[i] - h)) / (2.0 * h)
            } else {
                y[i]
            }
        })
        .collect()
}

/// dy/dx at x1 from three samples (x0 < x1 < x2): the derivative of the interpolating
/// parabola, exact for quadratics; on even spacing, the central difference.
fn derivative3(x0: f64, x1: f64, x2: f64, y0: f64, y1: f64, y2: f64) -> f64 {
    let (hm, hp) = (x1 - x0, x2 - x1);
    (hm * hm * (y2 - y1) + hp * hp * (y1 - y0)) / (hm * hp * (hm + hp))
}

/// Ordinary least-squares line y = slope x + intercept (centred sums).
#[derive(Clone, Copy, Debug)]
struct Ols {
    slope: f64,
    intercept: f64,
    n: usize,
    x_mean: f64,
    sxx: f64,
    rss: f64,
}

/// Variances of the slope and the intercept, and their covariance.
#[derive(Clone, Copy, Debug)]
struct Covariance {
    slope: f64,
    intercept: f64,
    cross: f64,
}

impl Ols {
    /// `None` with fewer than 2 points or all x equal.
    fn fit(x: &[f64], y: &[f64]) -> Option<Ols> {
        let n = x.len();
        if n < 2 || y.len() != n {
            return None;
        }
        let (xm, ym) = (mean(x), mean(y));
        let sxx: f64 = x.iter().map(|v| (v - xm).powi(2)).sum();
        if sxx <= 0.0 {
            return None;
        }
        let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - xm) * (b - ym)).sum();
        let slope = sxy / sxx;
        let intercept = ym - slope * xm;
        let rss = x.iter().zip(y).map(|(a, b)| (b - intercept - slope * a).powi(2)).sum();
        Some(Ols {
            slope,
            intercept,
            n,
            x_mean: xm,
            sxx,
            rss,
        })
    }

    /// From s^2 = rss / (n - 2); `None` with fewer than 3 points.
    fn covariance(&self) -> Option<Covariance> {
        if self.n < 3 {
            return None;
        }
        let s2 = self.rss / (self.n - 2) as f64;
        Some(Covariance {
            slope: s2 / self.sxx,
            intercept: s2 * (1.0 / self.n as f64 + self.x_mean * self.x_mean / self.sxx),
            cross: -s2 * self.x_mean / self.sxx,
        })
    }
}

#[cfg(test)]
mod tests {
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
            eps_a: x,
        }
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
}
