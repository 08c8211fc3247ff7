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
    /// Intact bonds at each sample; empty when the run has no bonds (hydrate-free).
    #[serde(default)]
    pub bonds: Vec<f64>,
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
#[serde(default)]
pub struct TestMetrics {
    /// Peak deviatoric stress: the maximum of the smoothed q, Pa.
    #[serde(deserialize_with = "crate::record::json::num")]
    pub peak_q: f64,
    /// Axial strain at the (first) peak of the smoothed q (fraction).
    #[serde(deserialize_with = "crate::record::json::num")]
    pub eps_a_at_peak: f64,
    /// Critical-state deviatoric stress: mean of q over eps_a >= cs_from, Pa.
    #[serde(deserialize_with = "crate::record::json::num")]
    pub q_cs: f64,
    /// Critical-state mean effective stress: mean of p over eps_a >= cs_from, Pa.
    #[serde(deserialize_with = "crate::record::json::num")]
    pub p_cs: f64,
    /// Critical-state void ratio: mean of e over eps_a >= cs_from.
    #[serde(deserialize_with = "crate::record::json::num")]
    pub e_cs: f64,
    /// Whether `cs_q_change <= cs_max_q_change` and `cs_e_change <= cs_max_e_change`.
    pub cs_steady: bool,
    /// |slope * window length| / q_cs of the least-squares line of q against eps_a over
    /// the critical-state window (fraction).
    #[serde(deserialize_with = "crate::record::json::num")]
    pub cs_q_change: f64,
    /// |slope * window length| of the least-squares line of e against eps_a over the
    /// critical-state window (void ratio).
    #[serde(deserialize_with = "crate::record::json::num")]
    pub cs_e_change: f64,
    /// Number of samples in the critical-state window.
    pub cs_samples: usize,
    /// Secant modulus from the origin at half the peak: E50 = (q_max / 2) / eps_a_50, Pa.
    #[serde(deserialize_with = "crate::record::json::num")]
    pub e50: f64,
    /// Axial strain where the smoothed q first reaches q_max / 2, by linear
    /// interpolation between samples (fraction).
    #[serde(deserialize_with = "crate::record::json::num")]
    pub eps_a_50: f64,
    /// Secant modulus from the origin at eps_a = 0.1%: q(0.001) / 0.001, with q
    /// interpolated linearly between the raw samples (NaN when the curve stops short of
    /// it), Pa. With rows 0.4% apart (the small presets) it is the first row's secant.
    #[serde(deserialize_with = "crate::record::json::num")]
    pub secant_01: f64,
    /// The same at eps_a = 0.5%, Pa.
    #[serde(deserialize_with = "crate::record::json::num")]
    pub secant_05: f64,
    /// Dilatancy over the critical-state window: minus the least-squares slope of
    /// eps_v against eps_a there (positive while still dilating).
    #[serde(deserialize_with = "crate::record::json::num")]
    pub cs_dilatancy: f64,
    /// Largest dilatancy d = -d eps_v / d eps_a (positive when dilating), by central
    /// differences of the smoothed eps_v at the interior samples.
    #[serde(deserialize_with = "crate::record::json::num")]
    pub max_dilatancy: f64,
    /// Axial strain at the largest dilatancy (fraction).
    #[serde(deserialize_with = "crate::record::json::num")]
    pub eps_a_at_max_dilatancy: f64,
    /// Peak dilation angle psi, degrees, from sin(psi) = d / (2 + d) with d the largest
    /// dilatancy (Vermeer & de Borst 1984, triaxial compression, compression-positive
    /// strains: sin(psi) = -deps_v / (2 deps_a - deps_v)). Negative when the specimen
    /// only contracts (max_dilatancy < 0), zero when max_dilatancy = 0.
    #[serde(deserialize_with = "crate::record::json::num")]
    pub dilation_angle_deg: f64,
    /// Bonds broken during the shear: intact bonds at its first sample less those at
    /// its last (NaN without bonds).
    #[serde(deserialize_with = "crate::record::json::num")]
    pub bond_breaks: f64,
    /// Fraction of the bonds intact at the start of the shear still intact at
    /// eps_a = 5% (linear interpolation between samples; NaN without bonds or short
    /// of 5%).
    #[serde(deserialize_with = "crate::record::json::num")]
    pub bonds_intact_5: f64,
    /// The same at eps_a = 20% (the last sample when the shear ends within 0.5% short of
    /// it, as a run to 20% does).
    #[serde(deserialize_with = "crate::record::json::num")]
    pub bonds_intact_20: f64,
    /// Axial strain gained during dissociation: its last row less its first (fraction;
    /// NaN without a dissociation stage).
    #[serde(deserialize_with = "crate::record::json::num")]
    pub diss_eps_a: f64,
    /// Volumetric strain gained during dissociation (fraction, compression positive).
    #[serde(deserialize_with = "crate::record::json::num")]
    pub diss_eps_v: f64,
    /// Deviatoric stress q at the end of the dissociation stage, Pa.
    #[serde(deserialize_with = "crate::record::json::num")]
    pub diss_q: f64,
    /// Fraction of the bonds intact at the start of dissociation still intact halfway
    /// through the shrinking (linear interpolation in time; NaN without bonds).
    #[serde(deserialize_with = "crate::record::json::num")]
    pub diss_bonds_half: f64,
}

/// Every number NaN (not measured): what a reader gets for absent keys.
impl Default for TestMetrics {
    fn default() -> Self {
        TestMetrics {
            peak_q: f64::NAN,
            eps_a_at_peak: f64::NAN,
            q_cs: f64::NAN,
            p_cs: f64::NAN,
            e_cs: f64::NAN,
            cs_steady: false,
            cs_q_change: f64::NAN,
            cs_e_change: f64::NAN,
            cs_samples: 0,
            e50: f64::NAN,
            eps_a_50: f64::NAN,
            secant_01: f64::NAN,
            secant_05: f64::NAN,
            cs_dilatancy: f64::NAN,
            max_dilatancy: f64::NAN,
            eps_a_at_max_dilatancy: f64::NAN,
            dilation_angle_deg: f64::NAN,
            bond_breaks: f64::NAN,
            bonds_intact_5: f64::NAN,
            bonds_intact_20: f64::NAN,
            diss_eps_a: f64::NAN,
            diss_eps_v: f64::NAN,
            diss_q: f64::NAN,
            diss_bonds_half: f64::NAN,
        }
    }
}

/// Bond breaks over the curve and the fractions intact at 5% and 20% axial strain.
fn bond_metrics(c: &Curve) -> [f64; 3] {
    let b = &c.bonds;
    let x = &c.eps_a;
    if b.len() != x.len() || b.is_empty() || b[0].is_nan() || b[0] <= 0.0 {
        return [f64::NAN; 3];
    }
    let at = |target: f64| {
        let last = x[x.len() - 1];
        // A shear to 20% ends at the first row at or past it, or a rounding short.
        let target = if target > last && target - last <= 0.005 {
            last
        } else {
            target
        };
        match x.iter().position(|&v| v >= target) {
            None => f64::NAN,
            Some(0) => 1.0,
            Some(k) => {
                let f = (target - x[k - 1]) / (x[k] - x[k - 1]);
                (b[k - 1] + f * (b[k] - b[k - 1])) / b[0]
            }
        }
    };
    [b[0] - b[b.len() - 1], at(0.05), at(0.20)]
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
    let cs_dilatancy = Ols::fit(xw, &c.eps_v[i_cs..]).map_or(f64::NAN, |l| -l.slope);
    let secant = |at: f64| {
        let k = x.partition_point(|&v| v < at);
        if k == 0 || k >= n {
            return f64::NAN;
        }
        let qa = q[k - 1] + (at - x[k - 1]) / (x[k] - x[k - 1]) * (q[k] - q[k - 1]);
        qa / at
    };
    let (secant_01, secant_05) = (secant(0.001), secant(0.005));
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

    let [bond_breaks, bonds_intact_5, bonds_intact_20] = bond_metrics(c);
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
        secant_01,
        secant_05,
        cs_dilatancy,
        max_dilatancy,
        eps_a_at_max_dilatancy,
        dilation_angle_deg,
        bond_breaks,
        bonds_intact_5,
        bonds_intact_20,
        ..TestMetrics::default()
    })
}

/// Dilation angle, degrees, of a dilatancy d = -d eps_v / d eps_a in triaxial compression:
/// sin(psi) = d / (2 + d) (Vermeer & de Borst 1984 with compression-positive strains).
/// Negative for d < 0 (contraction); defined for d > -1 (at d <= -1 the argument leaves
/// [-1, 1] and the result is NaN: [`metrics`] refuses such curves before calling it).
pub fn dilation_angle_deg(d: f64) -> f64 {
    (d / (2.0 + d)).asin().to_degrees()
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
    if !c.bonds.is_empty() && c.bonds.len() != n {
        return Err(AnalysisError::LengthMismatch {
            field: "bonds",
            len: c.bonds.len(),
            expected: n,
        });
    }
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
mod tests;

mod csl_fit;
pub use csl_fit::*;
mod dissociation;
pub use dissociation::*;
