//! The metrics the comparator judges, with their unit and label: one enum instead of
//! key strings. Their names (serde, tolerance files, reports) are the snake-case
//! variant names: `peak_q`, ..., `gamma`.

use crate::record::analysis::{CslSlopes, TestMetrics};
use serde::{Deserialize, Serialize};

/// A metric of one triaxial test, or of the critical-state line over several.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Metric {
    /// Peak deviatoric stress, Pa.
    PeakQ,
    /// Axial strain at the peak.
    EpsAAtPeak,
    /// Critical-state deviatoric stress, Pa.
    QCs,
    /// Critical-state mean effective stress, Pa.
    PCs,
    /// Critical-state void ratio.
    ECs,
    /// Secant modulus at half the peak, Pa.
    E50,
    /// Largest dilatancy -d eps_v / d eps_a.
    MaxDilatancy,
    /// Peak dilation angle, degrees.
    DilationAngleDeg,
    /// Bonds broken during the shear.
    BondBreaks,
    /// Fraction of the bonds intact at 5% axial strain.
    #[serde(rename = "bonds_intact_5")]
    BondsIntact5,
    /// Fraction of the bonds intact at 20% axial strain.
    #[serde(rename = "bonds_intact_20")]
    BondsIntact20,
    /// Axial strain gained during dissociation.
    DissEpsA,
    /// Volumetric strain gained during dissociation.
    DissEpsV,
    /// Deviatoric stress at the end of dissociation, Pa.
    DissQ,
    /// Fraction of the bonds intact halfway through the shrinking.
    DissBondsHalf,
    /// CSL slope M = q / p.
    CslM,
    /// Critical-state friction angle, degrees.
    PhiCsDeg,
    /// Slope lambda of the CSL in e - ln p.
    Lambda,
    /// Intercept Gamma of the CSL at the reference pressure.
    Gamma,
}

impl Metric {
    /// Every metric, in report order: per run, then over the CSL.
    pub const ALL: [Metric; 19] = [
        Metric::PeakQ,
        Metric::EpsAAtPeak,
        Metric::QCs,
        Metric::PCs,
        Metric::ECs,
        Metric::E50,
        Metric::MaxDilatancy,
        Metric::DilationAngleDeg,
        Metric::BondBreaks,
        Metric::BondsIntact5,
        Metric::BondsIntact20,
        Metric::DissEpsA,
        Metric::DissEpsV,
        Metric::DissQ,
        Metric::DissBondsHalf,
        Metric::CslM,
        Metric::PhiCsDeg,
        Metric::Lambda,
        Metric::Gamma,
    ];

    /// The name in files and reports.
    pub fn name(self) -> &'static str {
        match self {
            Metric::PeakQ => "peak_q",
            Metric::EpsAAtPeak => "eps_a_at_peak",
            Metric::QCs => "q_cs",
            Metric::PCs => "p_cs",
            Metric::ECs => "e_cs",
            Metric::E50 => "e50",
            Metric::MaxDilatancy => "max_dilatancy",
            Metric::DilationAngleDeg => "dilation_angle_deg",
            Metric::BondBreaks => "bond_breaks",
            Metric::BondsIntact5 => "bonds_intact_5",
            Metric::BondsIntact20 => "bonds_intact_20",
            Metric::DissEpsA => "diss_eps_a",
            Metric::DissEpsV => "diss_eps_v",
            Metric::DissQ => "diss_q",
            Metric::DissBondsHalf => "diss_bonds_half",
            Metric::CslM => "csl_m",
            Metric::PhiCsDeg => "phi_cs_deg",
            Metric::Lambda => "lambda",
            Metric::Gamma => "gamma",
        }
    }

    /// The metric of a name.
    pub fn parse(name: &str) -> Option<Metric> {
        Metric::ALL.into_iter().find(|m| m.name() == name)
    }

    /// Whether it is a metric of the CSL (over scenes), not of one run.
    pub fn of_csl(self) -> bool {
        matches!(self, Metric::CslM | Metric::PhiCsDeg | Metric::Lambda | Metric::Gamma)
    }

    /// How it is shown: the factor from SI, the unit shown, the decimals.
    pub fn display(self) -> (f64, &'static str, usize) {
        match self {
            Metric::PeakQ | Metric::QCs | Metric::PCs | Metric::DissQ => (1e-6, "MPa", 4),
            Metric::E50 => (1e-6, "MPa", 1),
            Metric::EpsAAtPeak => (100.0, "%", 2),
            Metric::DissEpsA | Metric::DissEpsV => (100.0, "%", 3),
            Metric::ECs | Metric::MaxDilatancy | Metric::CslM | Metric::Lambda | Metric::Gamma => (1.0, "", 4),
            Metric::DilationAngleDeg | Metric::PhiCsDeg => (1.0, "deg", 2),
            Metric::BondBreaks => (1.0, "", 1),
            Metric::BondsIntact5 | Metric::BondsIntact20 | Metric::DissBondsHalf => (1.0, "", 3),
        }
    }

    /// The name with its unit, for tables: `peak_q (MPa)`.
    pub fn label(self) -> String {
        match self.display().1 {
            "" => self.name().to_string(),
            u => format!("{} ({u})", self.name()),
        }
    }

    /// A value in the unit shown, with its decimals.
    pub fn show(self, v: f64) -> String {
        let (scale, _, d) = self.display();
        format!("{:.*}", d, v * scale)
    }

    /// Its value in one test's metrics (`None` for a CSL metric).
    pub fn of_test(self, m: &TestMetrics) -> Option<f64> {
        Some(match self {
            Metric::PeakQ => m.peak_q,
            Metric::EpsAAtPeak => m.eps_a_at_peak,
            Metric::QCs => m.q_cs,
            Metric::PCs => m.p_cs,
            Metric::ECs => m.e_cs,
            Metric::E50 => m.e50,
            Metric::MaxDilatancy => m.max_dilatancy,
            Metric::DilationAngleDeg => m.dilation_angle_deg,
            Metric::BondBreaks => m.bond_breaks,
            Metric::BondsIntact5 => m.bonds_intact_5,
            Metric::BondsIntact20 => m.bonds_intact_20,
            Metric::DissEpsA => m.diss_eps_a,
            Metric::DissEpsV => m.diss_eps_v,
            Metric::DissQ => m.diss_q,
            Metric::DissBondsHalf => m.diss_bonds_half,
            _ => return None,
        })
    }

    /// Its value in a CSL fit (`None` for a metric of one run).
    pub fn of_slopes(self, f: &CslSlopes) -> Option<f64> {
        Some(match self {
            Metric::CslM => f.m,
            Metric::PhiCsDeg => f.phi_cs_deg,
            Metric::Lambda => f.lambda,
            Metric::Gamma => f.gamma,
            _ => return None,
        })
    }
}

impl std::fmt::Display for Metric {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_the_serde_names_and_parse_back() {
        for m in Metric::ALL {
            assert_eq!(serde_json::to_string(&m).unwrap(), format!("\"{}\"", m.name()));
            assert_eq!(Metric::parse(m.name()), Some(m));
        }
        assert_eq!(Metric::ALL.iter().filter(|m| m.of_csl()).count(), 4);
        assert_eq!(Metric::E50.label(), "e50 (MPa)");
        assert_eq!(Metric::PeakQ.show(1.23456e6), "1.2346");
    }
}
