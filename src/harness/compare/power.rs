//! The decision rule of a cross-code check, with its power stated.
//!
//! A check compares one metric between two codes over their replicas. Its estimate is the
//! difference of the means, `d = mean_b - mean_a`, with standard error `SE`:
//!
//! - *paired* when the replicas are independent specimens that both codes ran (replica k
//!   of each code is the same specimen): `d_k = b_k - a_k` over the replica indices both
//!   have, `SE = sd(d_k) / sqrt(n)`, `n - 1` degrees of freedom. The specimen's own
//!   variability, shared by the pair, drops out;
//! - *unpaired* otherwise (Welch): `SE^2 = sd_a^2 / n_a + sd_b^2 / n_b`, degrees of freedom
//!   by Welch-Satterthwaite.
//!
//! With the tolerance `tol` (the difference between two codes that must be found), the
//! negligible fraction `f0` (a difference of `f0 tol` or less must not be flagged more
//! often than the false-alarm rate `alpha`) and the power `1 - beta`, Student quantiles
//! `t_a = t(1 - alpha, dof)` and `t_b = t(1 - beta, dof)`:
//!
//! - the check *fails* when `|d| > threshold`, `threshold = max(c tol, f0 tol + t_a SE)`
//!   with `c = (1 + f0) / 2`, the midpoint between a negligible difference and the
//!   tolerance: a difference of `f0 tol` crosses it with probability at most `alpha`
//!   whatever the replicas, and with many replicas the rule becomes "the difference is
//!   nearer the tolerance than the negligible";
//! - its *minimum detectable difference* is `MDD = threshold + t_b SE`: a true difference
//!   of that size fails with probability `1 - beta`, a larger one more often;
//! - it is *underpowered* when `MDD > tol`: its replicas could not reliably detect a
//!   difference equal to its tolerance (more replicas, a larger specimen or a better
//!   estimator are needed). A difference the replicas do resolve still fails.
//!
//! With fewer than two values (pairs) on a side there is no standard error: the check is
//! underpowered and fails when `|d| > tol`.

use serde::{Deserialize, Serialize};

/// How the standard error of a difference was estimated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Design {
    /// Replica k of both codes is the same specimen: differences per pair.
    Paired,
    /// Independent samples (Welch).
    Unpaired,
}

/// The settings of the rule (from the tolerance file).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Rule {
    /// False-alarm rate alpha at a difference of `negligible * tol` (one-sided), in (0, 0.5).
    pub false_alarm: f64,
    /// Probability of flagging a difference of `tol`, in (0.5, 1).
    pub power: f64,
    /// Fraction of the tolerance that counts as no difference, in [0, 0.5].
    pub negligible: f64,
}

impl Default for Rule {
    /// alpha 0.05, power 0.9, negligible 0.1.
    fn default() -> Self {
        Rule {
            false_alarm: 0.05,
            power: 0.9,
            negligible: 0.1,
        }
    }
}

/// The verdict of one check and the numbers behind it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Verdict {
    /// Paired or unpaired.
    pub design: Design,
    /// mean_b - mean_a (paired: the mean of the differences).
    pub difference: f64,
    /// Standard error of `difference`; NaN without two values on each side.
    pub se: f64,
    /// Degrees of freedom of `se` (NaN without it).
    pub dof: f64,
    /// |difference| above this fails (in the metric's unit).
    pub threshold: f64,
    /// Minimum detectable difference (in the metric's unit); infinite without `se`.
    pub mdd: f64,
    /// Whether the check holds.
    pub pass: bool,
    /// Whether MDD exceeds the tolerance.
    pub underpowered: bool,
}

/// Judge the difference of `b` against `a` with tolerance `tol` (>= 0, the metric's
/// unit). `pairs`: the paired values `(a_k, b_k)` when the design is paired (at least
/// two pairs, else the unpaired rule is used on `a` and `b`).
pub fn judge(a: &[f64], b: &[f64], pairs: Option<&[(f64, f64)]>, tol: f64, rule: &Rule) -> Option<Verdict> {
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let var = |v: &[f64]| {
        let m = mean(v);
        v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() as f64 - 1.0)
    };
    if a.is_empty() || b.is_empty() {
        return None;
    }
    let (design, difference, se, dof) = match pairs.filter(|p| p.len() >= 2) {
        Some(p) => {
            let d: Vec<f64> = p.iter().map(|(x, y)| y - x).collect();
            let n = d.len() as f64;
            (Design::Paired, mean(&d), (var(&d) / n).sqrt(), n - 1.0)
        }
        None => {
            let diff = mean(b) - mean(a);
            if a.len() < 2 || b.len() < 2 {
                (Design::Unpaired, diff, f64::NAN, f64::NAN)
            } else {
                let (va, vb) = (var(a) / a.len() as f64, var(b) / b.len() as f64);
                let se2 = va + vb;
                let dof = if se2 > 0.0 {
                    se2 * se2 / (va * va / (a.len() as f64 - 1.0) + vb * vb / (b.len() as f64 - 1.0))
                } else {
                    (a.len() + b.len() - 2) as f64
                };
                (Design::Unpaired, diff, se2.sqrt(), dof)
            }
        }
    };
    let f0 = rule.negligible * tol;
    if !se.is_finite() {
        return Some(Verdict {
            design,
            difference,
            se,
            dof,
            threshold: tol,
            mdd: f64::INFINITY,
            pass: difference.abs() <= tol,
            underpowered: true,
        });
    }
    let ta = t_quantile(1.0 - rule.false_alarm, dof);
    let tb = t_quantile(rule.power, dof);
    let threshold = (0.5 * (1.0 + rule.negligible) * tol).max(f0 + ta * se);
    let mdd = threshold + tb * se;
    Some(Verdict {
        design,
        difference,
        se,
        dof,
        threshold,
        mdd,
        pass: difference.abs() <= threshold,
        underpowered: mdd > tol,
    })
}

/// The `p` quantile of Student's t distribution with `nu` > 0 degrees of freedom
/// (p in (0, 1)), by bisection on the distribution function to 1e-12.
pub fn t_quantile(p: f64, nu: f64) -> f64 {
    if p == 0.5 {
        return 0.0;
    }
    if p < 0.5 {
        return -t_quantile(1.0 - p, nu);
    }
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    while t_cdf(hi, nu) < p {
        hi *= 2.0;
        if hi > 1e12 {
            return f64::INFINITY;
        }
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if t_cdf(mid, nu) < p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-12 * hi.max(1.0) {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// Distribution function of Student's t with `nu` degrees of freedom:
/// `1 - I_x(nu/2, 1/2) / 2` for t >= 0, x = nu / (nu + t^2).
pub fn t_cdf(t: f64, nu: f64) -> f64 {
    let x = nu / (nu + t * t);
    let tail = 0.5 * incomplete_beta(x, 0.5 * nu, 0.5);
    if t >= 0.0 {
        1.0 - tail
    } else {
        tail
    }
}

/// The regularised incomplete beta function I_x(a, b), by its continued fraction
/// (modified Lentz), using the symmetry I_x(a, b) = 1 - I_{1-x}(b, a) where it converges
/// faster.
fn incomplete_beta(x: f64, a: f64, b: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let ln_front = ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln();
    if x < (a + 1.0) / (a + b + 2.0) {
        ln_front.exp() * beta_fraction(x, a, b) / a
    } else {
        1.0 - ln_front.exp() * beta_fraction(1.0 - x, b, a) / b
    }
}

/// The continued fraction of the incomplete beta function.
fn beta_fraction(x: f64, a: f64, b: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let mut c = 1.0;
    let mut d = 1.0 - (a + b) * x / (a + 1.0);
    if d.abs() < TINY {
        d = TINY;
    }
    d = 1.0 / d;
    let mut h = d;
    for m in 1..500 {
        let m = m as f64;
        let m2 = 2.0 * m;
        for num in [
            m * (b - m) * x / ((a + m2 - 1.0) * (a + m2)),
            -(a + m) * (a + b + m) * x / ((a + m2) * (a + m2 + 1.0)),
        ] {
            d = 1.0 + num * d;
            if d.abs() < TINY {
                d = TINY;
            }
            c = 1.0 + num / c;
            if c.abs() < TINY {
                c = TINY;
            }
            d = 1.0 / d;
            h *= d * c;
        }
        if (d * c - 1.0).abs() < 1e-15 {
            break;
        }
    }
    h
}

/// ln Gamma(x) for x > 0 (Lanczos, g = 7, nine coefficients; relative error below 1e-14).
pub fn ln_gamma(x: f64) -> f64 {
    const G: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Gamma(x) Gamma(1 - x) = pi / sin(pi x).
        return (std::f64::consts::PI / (std::f64::consts::PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut s = G[0];
    for (i, g) in G.iter().enumerate().skip(1) {
        s += g / (x + i as f64);
    }
    let t = x + 7.5;
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + s.ln()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t_quantiles_match_the_tables() {
        // Student's t table (two-sided 10% / 20% columns give the 0.95 / 0.90 quantiles).
        for (p, nu, t) in [
            (0.95, 1.0, 6.3138),
            (0.95, 2.0, 2.9200),
            (0.95, 4.0, 2.1318),
            (0.95, 5.0, 2.0150),
            (0.95, 10.0, 1.8125),
            (0.90, 2.0, 1.8856),
            (0.90, 4.0, 1.5332),
            (0.90, 10.0, 1.3722),
            (0.975, 30.0, 2.0423),
            (0.95, 1e6, 1.6449),
        ] {
            let q = t_quantile(p, nu);
            assert!((q - t).abs() < 5e-4, "t({p}, {nu}) = {q}, table {t}");
            assert!((t_quantile(1.0 - p, nu) + q).abs() < 1e-9);
        }
        assert!((t_cdf(0.0, 3.0) - 0.5).abs() < 1e-15);
    }

    #[test]
    fn a_powered_check_fails_a_tolerance_and_passes_a_tenth_of_it() {
        let rule = Rule::default();
        // Ten pairs with a spread of differences of 0.01: SE 0.0032, powered for tol 0.05.
        let pairs: Vec<(f64, f64)> = (0..10).map(|k| (1.0, 1.0 + 0.01 * (k as f64 - 4.5) / 3.03)).collect();
        let shifted = |s: f64| -> Vec<(f64, f64)> { pairs.iter().map(|(a, b)| (*a, b + s)).collect() };
        let a: Vec<f64> = pairs.iter().map(|p| p.0).collect();
        let v = |s: f64| {
            let p = shifted(s);
            let b: Vec<f64> = p.iter().map(|q| q.1).collect();
            judge(&a, &b, Some(&p), 0.05, &rule).unwrap()
        };
        let ok = v(0.005);
        assert!(ok.pass && !ok.underpowered && ok.design == Design::Paired, "{ok:?}");
        assert!(ok.mdd < 0.05 && (ok.threshold - 0.0275).abs() < 1e-12, "{ok:?}");
        assert!(!v(0.05).pass, "{:?}", v(0.05));
        assert!(!v(-0.06).pass);
    }

    #[test]
    fn a_wide_spread_is_underpowered_but_still_catches_what_it_resolves() {
        let rule = Rule::default();
        let a = [0.9, 1.0, 1.1];
        let b = [1.0, 1.1, 1.2];
        let v = judge(&a, &b, None, 0.05, &rule).unwrap();
        assert!(v.underpowered && v.pass && v.design == Design::Unpaired, "{v:?}");
        // SE = sqrt(2 0.01 / 3) = 0.0816, dof 4.
        assert!((v.se - (0.02f64 / 3.0).sqrt()).abs() < 1e-12 && (v.dof - 4.0).abs() < 1e-9);
        assert!((v.threshold - (0.005 + t_quantile(0.95, 4.0) * v.se)).abs() < 1e-12);
        let far = [1.5, 1.6, 1.7];
        assert!(!judge(&a, &far, None, 0.05, &rule).unwrap().pass);
    }

    #[test]
    fn one_value_per_side_has_no_power_and_is_judged_on_the_tolerance() {
        let rule = Rule::default();
        let v = judge(&[1.0], &[1.04], None, 0.05, &rule).unwrap();
        assert!(v.pass && v.underpowered && v.mdd.is_infinite());
        assert!(!judge(&[1.0], &[1.06], None, 0.05, &rule).unwrap().pass);
        assert!(judge(&[], &[1.0], None, 0.05, &rule).is_none());
    }
}
