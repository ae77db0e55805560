//! `profile`: the velocity profile across the aperture and its parabola, for the
//! permeability experiments (`host/src/observe/flux.rs` gives the flux they integrate to).
//!
//! At each of its steps it writes the fluid's (every mobile particle's, both fluids of a
//! stratified run) mean `v_x` and summation density \[9\] in slabs
//! `bin` thick across `z` (rows of `profile.csv`), and a least-squares fit of every fluid
//! particle's `v_x` to a parabola `u(z) = u_c - c (z - z_0)²` about the fluid's mean height
//! `z_0` (a row of `profile_fit.csv`). Plane Poiseuille flow under a body force `g` per unit
//! mass has `c = ρ g / (2 η)`, so `viscosity_ratio = ρ g / (2 η c)` is the fluid's effective
//! viscosity over the one it was given; `half_width = √(u_c / c)` places the no-slip planes
//! (half the plates' gap for a no-slip wall), and `u(z_0 ± a/2)` at the walls' surfaces is
//! the slip (for plates: the aperture range's middle is their gap). Sums over this rank's fluid and then over the ranks.

use super::{Observer, Seen, When};
use crate::error::HostError;
use crate::ops::Sees;
use crate::output::Outputs;
use crate::run::engine::Engine;
use meniscus_core::storage::Buffers;
use meniscus_core::Simulation;

/// The slab table.
pub const CSV: &str = "profile.csv";
/// Its header.
pub const HEADER: &str = "step,z,count,mean_vx,mean_density";
/// The fit table.
pub const FIT_CSV: &str = "profile_fit.csv";
/// Its header.
pub const FIT_HEADER: &str =
    "step,z0,center_velocity,curvature,viscosity_ratio,half_width,wall_velocity";

/// Velocity profiles.
#[derive(Clone, Debug, PartialEq)]
pub struct Profile {
    /// Its schedule.
    pub when: When,
    /// Slab thickness.
    pub bin: f64,
}

/// The parabola `u_c - c (z - z_0)²` fitted to the fluid's `v_x`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Parabola {
    /// The fluid's mean height.
    pub z0: f64,
    /// `u_c`.
    pub center: f64,
    /// `c`.
    pub curvature: f64,
}

impl Parabola {
    /// The least-squares parabola through `(z, u)` samples given as their sums
    /// `[n, Σζ², Σζ⁴, Σu, Σuζ²]` about `z0` (`ζ = z - z0`); `None` if they do not fix one.
    pub fn from_sums(z0: f64, s: [f64; 5]) -> Option<Parabola> {
        let [n, s2, s4, su, suz] = s;
        let det = n * s4 - s2 * s2;
        if n < 3.0 || det.abs() <= 1e-12 * (n * s4).abs() {
            return None;
        }
        let center = (su * s4 - s2 * suz) / det;
        let b = (n * suz - s2 * su) / det;
        Some(Parabola {
            z0,
            center,
            curvature: -b,
        })
    }

    /// Where it crosses zero from `z0` (NaN if it does not).
    pub fn half_width(&self) -> f64 {
        (self.center / self.curvature).sqrt()
    }
}

impl Observer for Profile {
    fn name(&self) -> &'static str {
        "profile"
    }

    fn sees(&self) -> Sees {
        Sees::Rank
    }

    fn when(&self) -> &When {
        &self.when
    }

    fn open(&mut self, out: &mut Outputs, cut: Option<u64>) -> Result<(), HostError> {
        out.open_table(CSV, HEADER, cut)?;
        out.open_table(FIT_CSV, FIT_HEADER, cut)
    }

    fn observe(
        &mut self,
        sim: &Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        out: &mut Outputs,
        seen: &mut Seen<'_>,
    ) -> Result<(), HostError> {
        let domain = sim.config().domain;
        let (lo, hi) = (domain.lo.z, domain.hi.z);
        let bins = (((hi - lo) / self.bin).ceil() as usize).max(1);
        let kinds = sim.kinds();
        let fluid: Vec<usize> = (0..sim.len())
            .filter(|&i| kinds.mobile(sim.kind_indices()[i]))
            .collect();
        let (pos, vel, rho) = (sim.positions(), sim.velocities(), sim.densities());
        // Slabs: (count, Σ v_x, Σ ρ) each; then the mean height.
        let mut slabs = vec![0.0; 3 * bins + 2];
        for &i in &fluid {
            let b = (((pos[i].z - lo) / self.bin) as usize).min(bins - 1);
            slabs[3 * b] += 1.0;
            slabs[3 * b + 1] += vel[i].x;
            slabs[3 * b + 2] += rho[i];
            slabs[3 * bins] += 1.0;
            slabs[3 * bins + 1] += pos[i].z;
        }
        eng.sum_f64(&mut slabs)?;
        let z0 = slabs[3 * bins + 1] / slabs[3 * bins].max(1.0);
        let mut s = [0.0; 5];
        for &i in &fluid {
            let z2 = (pos[i].z - z0).powi(2);
            s[0] += 1.0;
            s[1] += z2;
            s[2] += z2 * z2;
            s[3] += vel[i].x;
            s[4] += vel[i].x * z2;
        }
        eng.sum_f64(&mut s)?;
        let step = sim.steps();
        for b in 0..bins {
            let n = slabs[3 * b];
            if n > 0.0 {
                out.table_row(
                    CSV,
                    &format!(
                        "{step},{:.4},{},{:.8e},{:.4}",
                        lo + (b as f64 + 0.5) * self.bin,
                        n as u64,
                        slabs[3 * b + 1] / n,
                        slabs[3 * b + 2] / n
                    ),
                )?;
            }
        }
        let c = &seen.site.c;
        let row = match Parabola::from_sums(z0, s) {
            Some(p) => {
                let poiseuille = c.density * c.g / (2.0 * c.viscosity);
                let a = 0.5 * (c.fracture.aperture.0 + c.fracture.aperture.1);
                format!(
                    "{step},{z0:.6},{:.8e},{:.8e},{:.6},{:.6},{:.8e}",
                    p.center,
                    p.curvature,
                    poiseuille / p.curvature,
                    p.half_width(),
                    p.center - p.curvature * 0.25 * a * a
                )
            }
            None => format!("{step},{z0:.6},NaN,NaN,NaN,NaN,NaN"),
        };
        out.table_row(FIT_CSV, &row)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_parabola_is_recovered_from_its_samples() {
        let (uc, c, z0) = (0.04, 0.019, 3.0);
        let mut s = [0.0; 5];
        for k in 0..41 {
            let z = 1.5 + 3.0 * k as f64 / 40.0;
            let u = uc - c * (z - z0) * (z - z0);
            let z2 = (z - z0) * (z - z0);
            s = [
                s[0] + 1.0,
                s[1] + z2,
                s[2] + z2 * z2,
                s[3] + u,
                s[4] + u * z2,
            ];
        }
        let p = Parabola::from_sums(z0, s).unwrap();
        assert!((p.center - uc).abs() < 1e-12 && (p.curvature - c).abs() < 1e-12);
        assert!((p.half_width() - (uc / c).sqrt()).abs() < 1e-9);
        assert!(Parabola::from_sums(z0, [2.0, 1.0, 1.0, 0.0, 0.0]).is_none());
    }
}
