//! Tolerances of the cross-code comparison: a TOML file, each metric with its tolerance
//! and the reason for it. The defaults ship in `default-tolerances.toml`.

use crate::record::metric::Metric;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The shipped defaults (the text of `src/harness/compare/default-tolerances.toml`).
pub const DEFAULT_TEXT: &str = include_str!("default-tolerances.toml");

/// Relative or absolute tolerance of one metric.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// Fraction of the magnitude of the first code's mean.
    Rel,
    /// In the metric's unit.
    Abs,
}

/// The tolerance of one metric.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tolerance {
    /// Relative or absolute.
    pub kind: Kind,
    /// Its value (>= 0).
    pub value: f64,
    /// With both `rel` and `abs` given: the absolute part (in the metric's unit) added to
    /// the relative one (a count near zero, where a fraction of it allows nothing); 0
    /// otherwise.
    #[serde(default)]
    pub floor: f64,
    /// Why it is this size.
    pub reason: String,
}

impl Tolerance {
    /// The tolerance in the metric's unit, for a first-code mean `reference`.
    pub fn absolute(&self, reference: f64) -> f64 {
        match self.kind {
            Kind::Rel => self.value * reference.abs() + self.floor,
            Kind::Abs => self.value,
        }
    }
}

/// All tolerances and the comparison's settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tolerances {
    /// Full width (axial strain) of the moving average of q and eps_v before the
    /// peak, E50 and dilatancy are read.
    pub smooth_window: f64,
    /// The decision rule: false-alarm rate, power and the negligible fraction of a
    /// tolerance ([`super::power`]).
    pub rule: super::power::Rule,
    /// Least ratio of the largest to the smallest critical-state p' for lambda and Gamma.
    pub csl_min_p_ratio: f64,
    /// Per metric (keys: [`Metric::name`]).
    pub metrics: BTreeMap<String, Tolerance>,
}

/// A tolerance file that cannot be used. Each renders as one line naming the field.
#[derive(Debug, thiserror::Error)]
pub enum ToleranceError {
    /// Unreadable file.
    #[error("cannot read tolerances {path}: {msg}")]
    Read {
        /// File.
        path: String,
        /// Why.
        msg: String,
    },
    /// Not TOML, or a field of the wrong type.
    #[error("tolerances {path}: {msg}")]
    Parse {
        /// File.
        path: String,
        /// Parser message.
        msg: String,
    },
    /// A field outside its range, unknown or missing.
    #[error("tolerances {path}: field `{field}` = {value}: {allowed}")]
    Invalid {
        /// File.
        path: String,
        /// Field.
        field: String,
        /// What was found.
        value: String,
        /// What is allowed.
        allowed: String,
    },
}

impl Default for Tolerances {
    fn default() -> Self {
        Tolerances::parse(DEFAULT_TEXT, "(default)").expect("the shipped tolerances are valid")
    }
}

impl Tolerances {
    /// Read a tolerance file.
    pub fn read(path: &std::path::Path) -> Result<Tolerances, ToleranceError> {
        let text = std::fs::read_to_string(path).map_err(|e| ToleranceError::Read {
            path: path.display().to_string(),
            msg: e.to_string(),
        })?;
        Tolerances::parse(&text, &path.display().to_string())
    }

    /// Parse and check tolerance TOML; `origin` names it in errors. Every metric of
    /// [`Metric`] must be present with `rel`, `abs` or both (`rel` of the first code's
    /// mean plus `abs`; finite, >= 0) and a non-empty `reason`.
    pub fn parse(text: &str, origin: &str) -> Result<Tolerances, ToleranceError> {
        let table: toml::Table = toml::from_str(text).map_err(|e| ToleranceError::Parse {
            path: origin.into(),
            msg: e.message().to_string(),
        })?;
        let invalid = |field: &str, value: &dyn std::fmt::Display, allowed: &str| ToleranceError::Invalid {
            path: origin.into(),
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        };
        let number = |key: &str, lo: f64, hi: f64, allowed: &str| -> Result<f64, ToleranceError> {
            let v = table.get(key).ok_or_else(|| invalid(key, &"absent", allowed))?;
            let x = v
                .as_float()
                .or_else(|| v.as_integer().map(|i| i as f64))
                .ok_or_else(|| invalid(key, v, allowed))?;
            if !(x.is_finite() && x >= lo && x <= hi) {
                return Err(invalid(key, &x, allowed));
            }
            Ok(x)
        };
        let smooth_window = number("smooth_window", 0.0, 0.1, "a number in [0, 0.1] (axial strain)")?;
        if table.contains_key("spread_factor") {
            return Err(invalid(
                "spread_factor",
                &table["spread_factor"],
                "no longer a setting: the rule is set by false_alarm, power and negligible (docs/compare.md); \
                 copy the shipped file (hydem compare --print-tolerances)",
            ));
        }
        let rule = super::power::Rule {
            false_alarm: number("false_alarm", 1e-4, 0.25, "a probability in [1e-4, 0.25]")?,
            power: number("power", 0.5, 0.9999, "a probability in [0.5, 0.9999]")?,
            negligible: number("negligible", 0.0, 0.5, "a fraction of the tolerance in [0, 0.5]")?,
        };
        let csl_min_p_ratio = number("csl_min_p_ratio", 1.0, 1e6, "a number in [1, 1e6]")?;
        let mut metrics = BTreeMap::new();
        for (key, value) in &table {
            if ["smooth_window", "false_alarm", "power", "negligible", "csl_min_p_ratio"].contains(&key.as_str()) {
                continue;
            }
            if Metric::parse(key).is_none() {
                let names: Vec<&str> = Metric::ALL.iter().map(|m| m.name()).collect();
                return Err(invalid(
                    key,
                    &"a table",
                    &format!("unknown; the metrics are {}", names.join(", ")),
                ));
            }
            let t = value
                .as_table()
                .ok_or_else(|| invalid(key, value, "a table with rel or abs, and reason"))?;
            for k in t.keys() {
                if !["rel", "abs", "reason"].contains(&k.as_str()) {
                    return Err(invalid(
                        &format!("{key}.{k}"),
                        &t[k],
                        "unknown; allowed: rel, abs, reason",
                    ));
                }
            }
            let (kind, v, floor) = match (t.get("rel"), t.get("abs")) {
                (Some(v), None) => (Kind::Rel, v, None),
                (None, Some(v)) => (Kind::Abs, v, None),
                (Some(v), Some(f)) => (Kind::Rel, v, Some(f)),
                (None, None) => {
                    return Err(invalid(key, &"neither rel nor abs", "rel, abs, or both (rel + abs)"));
                }
            };
            let floor = match floor {
                None => 0.0,
                Some(f) => {
                    let x = f
                        .as_float()
                        .or_else(|| f.as_integer().map(|i| i as f64))
                        .ok_or_else(|| invalid(&format!("{key}.abs"), f, "a number >= 0"))?;
                    if !(x.is_finite() && x >= 0.0) {
                        return Err(invalid(&format!("{key}.abs"), &x, "a finite number >= 0"));
                    }
                    x
                }
            };
            let field = format!("{key}.{}", if kind == Kind::Rel { "rel" } else { "abs" });
            let x = v
                .as_float()
                .or_else(|| v.as_integer().map(|i| i as f64))
                .ok_or_else(|| invalid(&field, v, "a number >= 0"))?;
            if !(x.is_finite() && x >= 0.0) {
                return Err(invalid(&field, &x, "a finite number >= 0"));
            }
            let reason = t
                .get("reason")
                .and_then(|r| r.as_str())
                .map(str::trim)
                .filter(|r| !r.is_empty())
                .ok_or_else(|| {
                    invalid(
                        &format!("{key}.reason"),
                        &"absent or empty",
                        "the reason for the tolerance, a non-empty string",
                    )
                })?;
            metrics.insert(
                key.clone(),
                Tolerance {
                    kind,
                    value: x,
                    floor,
                    reason: reason.to_string(),
                },
            );
        }
        for m in Metric::ALL.map(Metric::name) {
            if !metrics.contains_key(m) {
                return Err(invalid(m, &"absent", "a table with rel or abs, and reason"));
            }
        }
        Ok(Tolerances {
            smooth_window,
            rule,
            csl_min_p_ratio,
            metrics,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_parse_and_cover_every_metric() {
        let t = Tolerances::default();
        assert_eq!(t.metrics.len(), Metric::ALL.len());
        assert!(t.metrics.values().all(|m| !m.reason.is_empty()));
        assert_eq!(t.metrics["peak_q"].kind, Kind::Rel);
        assert!((t.metrics["peak_q"].absolute(-2.0) - 0.1).abs() < 1e-12);
        // rel and abs together: 10% of the mean plus the absolute part.
        let both = Tolerances::parse(&DEFAULT_TEXT.replacen("rel = 0.05", "rel = 0.05\nabs = 0.5", 1), "t").unwrap();
        assert!((both.metrics["peak_q"].absolute(-2.0) - 0.6).abs() < 1e-12);
    }

    #[test]
    fn bad_files_name_the_field() {
        let base = DEFAULT_TEXT;
        let cases = [
            (
                base.replace("smooth_window = 0.01", "smooth_window = -1"),
                "smooth_window",
            ),
            (base.replacen("rel = 0.05", "rel = 0.05\nabs = -1", 1), "peak_q.abs"),
            (base.replacen("rel = 0.05\n", "", 1), "peak_q"),
            (
                base.replacen("reason = \"same packing", "why = \"same packing", 1),
                "peak_q.why",
            ),
            (base.replace("[gamma]", "[gama]"), "gama"),
            (base.replace("abs = 0.02", "abs = \"x\""), "e_cs.abs"),
            (base.replace("power = 0.9\n", ""), "power"),
            (base.replace("false_alarm = 0.05", "false_alarm = 0.5"), "false_alarm"),
            (
                base.replace("negligible = 0.1", "negligible = 0.1\nspread_factor = 2.0"),
                "spread_factor",
            ),
        ];
        for (text, field) in cases {
            let err = Tolerances::parse(&text, "t.toml").unwrap_err().to_string();
            assert!(err.contains(&format!("`{field}`")), "{field}: {err}");
        }
        let missing = base.replace("[lambda]", "[lambda_x]");
        assert!(Tolerances::parse(&missing, "t.toml").is_err());
    }
}
