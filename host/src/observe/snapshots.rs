//! `snapshots`: a VTU snapshot of the particles (positions, velocities, densities,
//! pressures, kinds, ids) through [`Outputs::snapshot`]: `snapshots/NAME_STEP.vtu`, listed
//! with its time in `NAME.pvd` (decomposed: a piece per rank and a `.pvtu`).

use super::{Observer, Seen, When};
use crate::error::HostError;
use crate::ops::Sees;
use crate::output::Outputs;
use crate::run::engine::Engine;
use meniscus_core::storage::Buffers;
use meniscus_core::Simulation;

/// VTU snapshots.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshots {
    /// Its schedule.
    pub when: When,
}

impl Observer for Snapshots {
    fn name(&self) -> &'static str {
        "snapshots"
    }

    fn sees(&self) -> Sees {
        Sees::Rank
    }

    fn when(&self) -> &When {
        &self.when
    }

    fn observe(
        &mut self,
        sim: &Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        out: &mut Outputs,
        _seen: &mut Seen<'_>,
    ) -> Result<(), HostError> {
        out.snapshot(sim, eng)
    }
}
