//! `diagnostics`: a row of `diagnostics.csv` (time, step, kinetic energy, momentum, counts
//! per kind, largest speed: [`crate::output::diagnostics`]), the whole set's sums.

use super::{Observer, Seen, When};
use crate::error::HostError;
use crate::ops::Sees;
use crate::output::Outputs;
use crate::run::engine::Engine;
use meniscus_core::storage::Buffers;
use meniscus_core::Simulation;

/// Diagnostics rows.
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostics {
    /// Its schedule.
    pub when: When,
}

impl Observer for Diagnostics {
    fn name(&self) -> &'static str {
        "diagnostics"
    }

    fn sees(&self) -> Sees {
        Sees::Whole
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
        out.diagnostics(sim, eng)
    }
}
