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
//! ([`crate::fracture::reynolds`]) predicts from the aperture field alone.

use super::{Observer, Seen, When};
use crate::error::HostError;
use crate::fracture::invasion::FLUID;
use crate::ops::Sees;
use crate::output::Outputs;
use crate::run::engine::Engine;
use meniscus_core::storage::Buffers;
use meniscus_core::Simulation;

/// The table's file.
pub const CSV: &str = "flux.csv";
/// Its header.
pub const HEADER: &str = "step,time,fluid,mean_vx,flux_per_width,hydraulic_aperture";

/// Flux rows.
#[derive(Clone, Debug, PartialEq)]
pub struct Flux {
    /// Its schedule.
    pub when: When,
}

/// `(fluid count, Σ v_x)` of the whole set (summed over the ranks).
pub fn momentum(
    sim: &Simulation<Buffers<'_>>,
    eng: &mut Engine<'_>,
) -> Result<(f64, f64), HostError> {
    let mut s = [0.0, 0.0];
    for (v, &k) in sim.velocities().iter().zip(sim.kind_indices()) {
        if k == FLUID.0 {
            s[0] += 1.0;
            s[1] += v.x;
        }
    }
    eng.sum_f64(&mut s)?;
    Ok((s[0], s[1]))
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
        let (n, px) = momentum(sim, eng)?;
        let (l, w) = (c.fracture.lx, c.fracture.ly);
        let q = px / (c.density * l * w);
        let mean = if n > 0.0 { px / n } else { 0.0 };
        let a_h = hydraulic_aperture(q, c.g, c.density, c.viscosity);
        out.table_row(
            CSV,
            &format!(
                "{},{:.6},{},{:.8e},{:.8e},{:.6}",
                sim.steps(),
                sim.time(),
                n as u64,
                mean,
                q,
                a_h
            ),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cubic_law_inverts() {
        let (rho, eta, g, a) = (38.0, 1.0, 0.001, 3.0);
        let q = rho * g * a * a * a / (12.0 * eta);
        assert!((hydraulic_aperture(q, g, rho, eta) - a).abs() < 1e-12);
        assert_eq!(hydraulic_aperture(q, 0.0, rho, eta), 0.0);
        assert_eq!(hydraulic_aperture(-q, g, rho, eta), 0.0);
    }
}
