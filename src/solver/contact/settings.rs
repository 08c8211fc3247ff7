//! Settings the contact laws read, as a scene writes them (`contact.stiffness_rule`,
//! `[damping]`); the scene schema re-exports them and validates their ranges.

use serde::{Deserialize, Serialize};

/// How contact stiffnesses are read.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum StiffnessRule {
    /// Body stiffnesses in series: `kA kB / (kA + kB)` (PFC3D, YADE ViscElMat).
    #[default]
    Ball,
    /// The value is the contact stiffness, used as given (LIGGGHTS hooke/stiffness).
    Contact,
}

/// `[damping]`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DampingCfg {
    /// Cundall local (non-viscous) damping coefficient, [0, 1).
    #[serde(default)]
    pub local: f64,
    /// Normal viscous damping ratio (fraction of critical), [0, 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal_ratio: Option<f64>,
    /// Shear viscous damping ratio, [0, 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shear_ratio: Option<f64>,
    /// Normal coefficient of restitution, (0, 1]; sets `normal_ratio`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub restitution: Option<f64>,
    /// Normal dashpot per unit effective mass, 1/s: `cn = gamma_n m*` (LIGGGHTS's
    /// `gamman`, YADE ViscElMat with `cn = gamma m` per sphere); [0, 1e9].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal_gamma: Option<f64>,
    /// Shear dashpot per unit effective mass, 1/s: `cs = gamma_s m*`; [0, 1e9].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shear_gamma: Option<f64>,
    /// Clip the normal force at zero (no tension from the dashpot).
    #[serde(default = "yes")]
    pub no_tension: bool,
}

fn yes() -> bool {
    true
}

impl Default for DampingCfg {
    fn default() -> Self {
        DampingCfg {
            local: 0.0,
            normal_ratio: None,
            shear_ratio: None,
            restitution: None,
            normal_gamma: None,
            shear_gamma: None,
            no_tension: true,
        }
    }
}

impl DampingCfg {
    /// The normal damping ratio, from `normal_ratio` or `restitution`.
    pub fn normal_ratio(&self) -> f64 {
        match (self.normal_ratio, self.restitution) {
            (Some(b), _) => b,
            (None, Some(e)) => super::damping_ratio_from_restitution(e),
            (None, None) => 0.0,
        }
    }
}
