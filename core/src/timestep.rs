//! The stable time step of Morris, Fox & Zhu (1997) (MODEL.md \[14\]-\[15\]):
//!
//! `Δt <= 0.25 h / c`, `Δt <= 0.125 h² / ν`, `Δt <= 0.25 (h / |a|_max)^½`,
//! with `c² = dP/dρ` and `ν = η/ρ`.
//!
//! For the sound speed [`Simulation::stable_dt`] takes the largest of `dP/dρ` and `k̄T` over
//! the particles' densities (inside the spinodal `dP/dρ < 0`, so the isothermal ideal-gas
//! value `k̄T` is the floor), and for `ν` the largest viscosity over the smallest fluid density.

use crate::sim::Simulation;

/// The three limits and the step they allow.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeStepLimits {
    /// `0.25 h / c`.
    pub sound: f64,
    /// `0.125 h² / ν` (`+∞` without viscosity).
    pub viscous: f64,
    /// `0.25 (h / |a|)^½` (`+∞` at rest).
    pub force: f64,
}

impl TimeStepLimits {
    /// Morris's limits for smoothing length `h`, sound speed `c`, kinematic viscosity `nu`
    /// and largest acceleration `a_max`.
    pub fn morris(h: f64, c: f64, nu: f64, a_max: f64) -> Self {
        TimeStepLimits {
            sound: if c > 0.0 { 0.25 * h / c } else { f64::INFINITY },
            viscous: if nu > 0.0 {
                0.125 * h * h / nu
            } else {
                f64::INFINITY
            },
            force: if a_max > 0.0 {
                0.25 * libm::sqrt(h / a_max)
            } else {
                f64::INFINITY
            },
        }
    }

    /// The smallest limit.
    pub fn dt(&self) -> f64 {
        self.sound.min(self.viscous).min(self.force)
    }
}

impl<S: crate::storage::Storage> Simulation<S> {
    /// Morris's limits for the current state (densities and accelerations of the last
    /// evaluation; step or [`Simulation::evaluate`] first).
    pub fn stable_dt(&self) -> TimeStepLimits {
        let eos = &self.physics().eos;
        let kinds = self.kinds();
        let mut c2 = eos.kt;
        let mut eta_max: f64 = 0.0;
        let mut rho_min = f64::INFINITY;
        let mut a2: f64 = 0.0;
        for ((&k, &rho), a) in self
            .kind_indices()
            .iter()
            .zip(self.densities())
            .zip(self.accelerations())
        {
            if !kinds.mobile(k) {
                continue;
            }
            c2 = c2.max(eos.slope(rho));
            eta_max = eta_max.max(kinds.viscosity(k));
            if rho > 0.0 {
                rho_min = rho_min.min(rho);
            }
            a2 = a2.max(a.dot(*a));
        }
        let nu = if rho_min.is_finite() {
            eta_max / rho_min
        } else {
            0.0
        };
        TimeStepLimits::morris(self.kernel().h(), libm::sqrt(c2), nu, libm::sqrt(a2))
    }
}
