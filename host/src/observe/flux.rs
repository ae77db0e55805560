//! `flux`: the single-phase flux along the fracture, a row of `flux.csv`, for the
//! permeability experiments (a fracture filled with one fluid, periodic along the flow,
//! driven by the body force `g` along `+x`).
//!
//! The volumetric flux per unit width is the fluid's momentum along `x` over the box:
//! `q = Σ v_x / (n₀ L W)`, `n₀` the liquid's number density (each particle stands for a
//! volume `1/n₀`), `L` and `W` the box's length and width. Under a body force `g` per unit
//! mass (mass density `ρ = n₀ m`, `m = 1`), plane Poiseuille flow between plates a gap `a`
//! apart carries `q = ρ g a³ / (12 η)` (the cubic law), so the run's **hydraulic aperture**
//! is `a_h = (12 η q / (ρ g))^(1/3)`, the quantity the local cubic law
//! ([`crate::fracture::reynolds`]) predicts from the aperture field alone. A resident fluid
//! (`[invasion.resident]`, a stratified start with `below`) has its own count, mean `v_x` and
//! flux per width in the last three columns (zero without one): the two phases' fluxes of
//! the relative permeabilities.

use super::{Observer, Seen, When};
use crate::error::HostError;
use crate::fracture::invasion::{FLUID, RESIDENT};
use crate::ops::Sees;
use crate::output::Outputs;
use crate::run::engine::Engine;
use meniscus_core::storage::Buffers;
use meniscus_core::Simulation;

/// The table's file.
pub const CSV: &str = "flux.csv";
/// Its header.
pub const HEADER: &str = "step,time,fluid,mean_vx,flux_per_width,hydraulic_aperture,\
                          resident,resident_mean_vx,resident_flux_per_width";

/// Flux rows.
#[derive(Clone, Debug, PartialEq)]
pub struct Flux {
    /// Its schedule.
    pub when: When,
}

/// `[fluid count, its Σ v_x, resident count, its Σ v_x]` of the whole set (summed over the
/// ranks).
pub fn momentum(
    sim: &Simulation<Buffers<'_>>,
    eng: &mut Engine<'_>,
) -> Result<[f64; 4], HostError> {
    let mut s = [0.0; 4];
    for (v, &k) in sim.velocities().iter().zip(sim.kind_indices()) {
        let at = match k {
            k if k == FLUID.0 => 0,
            k if k == RESIDENT.0 => 2,
            _ => continue,
        };
        s[at] += 1.0;
        s[at + 1] += v.x;
    }
    eng.sum_f64(&mut s)?;
    Ok(s)
}

/// The hydraulic aperture of the flux per width `q` under `g` (see the module docs); 0 for
/// no flow or no force.
pub fn hydraulic_aperture(q: f64, g: f64, density: f64, viscosity: f64) -> f64 {
    if g == 0.0 || q * g <= 0.0 {
        0.0
    } else {
        (12.0 * viscosity * q / (density * g)).cbrt()
    }
}

/// Plane Poiseuille flow of two layers between no-slip plates a gap `a` apart, under the same
/// body force per unit volume `rho_g`: the lower fluid (viscosity `eta_low`) fills `0 < z < d`,
/// the upper (`eta_high`) `d < z < a`, velocity and shear stress continuous at `z = d`.
/// Returns the two fluxes per unit width. With `τ = η du/dz = C - ρ g z`,
/// `C = ρ g (d²/η₁ - (d² - a²)/η₂) / (2 (d/η₁ - (d - a)/η₂))`, and the fluxes integrate
/// `u₁ = (C z - ρ g z²/2)/η₁`, `u₂ = (C (z - a) - ρ g (z² - a²)/2)/η₂`. Each over its
/// single-phase flux `ρ g a³ / (12 η)` is that fluid's relative permeability at saturation
/// `d / a` (for equal viscosities `3 S² - 2 S³` for the lower one).
pub fn two_layer_fluxes(a: f64, d: f64, eta_low: f64, eta_high: f64, rho_g: f64) -> (f64, f64) {
    let (e1, e2) = (eta_low, eta_high);
    let c = rho_g * (d * d / e1 - (d * d - a * a) / e2) / (2.0 * (d / e1 - (d - a) / e2));
    let q1 = (c * d * d / 2.0 - rho_g * d * d * d / 6.0) / e1;
    let q2 = (-c * (a - d) * (a - d) / 2.0
        - 0.5 * rho_g * (-2.0 * a * a * a / 3.0 - d * d * d / 3.0 + a * a * d))
        / e2;
    (q1, q2)
}

impl Observer for Flux {
    fn name(&self) -> &'static str {
        "flux"
    }

    fn sees(&self) -> Sees {
        Sees::Rank
    }

    fn when(&self) -> &When {
        &self.when
    }

    fn needs_densities(&self) -> bool {
        false
    }

    fn open(&mut self, out: &mut Outputs, cut: Option<u64>) -> Result<(), HostError> {
        out.open_table(CSV, HEADER, cut)
    }

    fn observe(
        &mut self,
        sim: &Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        out: &mut Outputs,
        seen: &mut Seen<'_>,
    ) -> Result<(), HostError> {
        let c = &seen.site.c;
        let [n, px, nr, pr] = momentum(sim, eng)?;
        let (l, w) = (c.fracture.lx, c.fracture.ly);
        let (q, qr) = (px / (c.density * l * w), pr / (c.density * l * w));
        let mean = |p: f64, n: f64| if n > 0.0 { p / n } else { 0.0 };
        let a_h = hydraulic_aperture(q, c.g, c.density, c.viscosity);
        out.table_row(
            CSV,
            &format!(
                "{},{:.6},{},{:.8e},{:.8e},{:.6},{},{:.8e},{:.8e}",
                sim.steps(),
                sim.time(),
                n as u64,
                mean(px, n),
                q,
                a_h,
                nr as u64,
                mean(pr, nr),
                qr
            ),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_layers_make_the_cubic_law_and_the_x_curves_of_equal_viscosities() {
        let (a, rg) = (3.0, 0.038);
        let single = |eta: f64| rg * a * a * a / (12.0 * eta);
        for s in [0.1, 0.25, 0.5, 0.8] {
            let (q1, q2) = two_layer_fluxes(a, s * a, 1.0, 1.0, rg);
            let kr = 3.0 * s * s - 2.0 * s * s * s;
            assert!((q1 / single(1.0) - kr).abs() < 1e-12, "{s}");
            assert!((q2 / single(1.0) - (1.0 - kr)).abs() < 1e-12, "{s}");
        }
        // A viscous lower layer (4 against 1): the upper one lubricates it.
        let (q1, q2) = two_layer_fluxes(a, 1.5, 4.0, 1.0, rg);
        assert!((q1 / single(4.0) - 0.725).abs() < 1e-9 && (q2 / single(1.0) - 0.275).abs() < 1e-9);
        // The whole gap of either fluid is the cubic law.
        let (q1, _) = two_layer_fluxes(a, a, 2.0, 1.0, rg);
        assert!((q1 - single(2.0)).abs() < 1e-12);
    }

    #[test]
    fn the_cubic_law_inverts() {
        let (rho, eta, g, a) = (38.0, 1.0, 0.001, 3.0);
        let q = rho * g * a * a * a / (12.0 * eta);
        assert!((hydraulic_aperture(q, g, rho, eta) - a).abs() < 1e-12);
        assert_eq!(hydraulic_aperture(q, 0.0, rho, eta), 0.0);
        assert_eq!(hydraulic_aperture(-q, g, rho, eta), 0.0);
    }
}
