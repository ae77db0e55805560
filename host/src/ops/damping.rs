//! `damping`: every velocity multiplied by a factor after every step, the relaxation of a
//! random fill towards rest (a numerical device, not physics of MODEL.md: it removes the
//! kinetic energy the forces \[8\], \[11\]-\[12\] release while the fill parts).

use super::{fault, Acted, Operator, Sees, Tally};
use crate::experiment::Site;
use crate::run::engine::Engine;
use meniscus_core::storage::Buffers;
use meniscus_core::Simulation;

/// Velocity damping.
#[derive(Clone, Debug, PartialEq)]
pub struct Damping {
    /// The factor (in `[0, 1]`).
    pub factor: f64,
    /// Cadence in steps.
    pub every: u64,
}

impl Operator for Damping {
    fn name(&self) -> &'static str {
        "damping"
    }

    fn sees(&self) -> Sees {
        Sees::Rank
    }

    fn every(&self) -> u64 {
        self.every
    }

    fn apply(
        &mut self,
        sim: &mut Simulation<Buffers<'_>>,
        _eng: &mut Engine<'_>,
        _site: &Site,
        _tally: &mut Tally,
    ) -> Acted {
        let step = sim.steps();
        sim.damp_velocities(self.factor)
            .map_err(|e| fault(step, e))?;
        Ok(None)
    }
}
