//! The paper's parameter sets (MODEL.md, "The paper's parameter sets"), dimensionless.

use crate::eos::{Reading, VanDerWaals};

/// One of the paper's sets: `k̄T`, ᾱ1, ᾱ2, viscosity `η` and the fluid-fluid strength `s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParameterSet {
    /// `k̄T`.
    pub kt: f64,
    /// ᾱ1 (the co-volume under the default reading).
    pub alpha1: f64,
    /// ᾱ2 (the attraction under the default reading).
    pub alpha2: f64,
    /// Dynamic viscosity `η`.
    pub viscosity: f64,
    /// Fluid-fluid interaction strength `s`.
    pub strength: f64,
}

impl ParameterSet {
    /// The equation of state under `reading`.
    pub fn eos(&self, reading: Reading) -> VanDerWaals {
        // The constants below are valid, so this cannot fail.
        match VanDerWaals::from_paper(self.kt, self.alpha1, self.alpha2, reading) {
            Ok(e) => e,
            Err(_) => VanDerWaals {
                kt: self.kt,
                attraction: self.alpha2,
                covolume: self.alpha1,
                limit_fraction: VanDerWaals::DEFAULT_LIMIT_FRACTION,
            },
        }
    }
}

/// Drop oscillations (3D).
pub const DROP: ParameterSet = ParameterSet {
    kt: 0.067,
    alpha1: 0.014,
    alpha2: 0.0052,
    viscosity: 0.0,
    strength: 0.01,
};

/// Transient plane Poiseuille flow (2D); `s` is for the bounce-back runs.
pub const POISEUILLE: ParameterSet = ParameterSet {
    kt: 0.08,
    alpha1: 0.017,
    alpha2: 0.0075,
    viscosity: 8.0,
    strength: 0.001,
};

/// Fracture flow (3D); `s` is the non-wetting `s_nn` (= the wetting `s_ww`).
pub const FRACTURE: ParameterSet = ParameterSet {
    kt: 0.1,
    alpha1: 0.022,
    alpha2: 0.013,
    viscosity: 1.0,
    strength: 0.01,
};
