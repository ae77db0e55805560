//! `aperture`: the fracture's aperture map (`aperture.png`, rank 0), drawn from the geometry
//! alone.

use super::{Observer, Seen, When};
use crate::error::HostError;
use crate::fracture::figures;
use crate::ops::Sees;
use crate::output::Outputs;
use crate::run::engine::Engine;
use meniscus_core::storage::Buffers;
use meniscus_core::Simulation;

/// The aperture map.
#[derive(Clone, Debug, PartialEq)]
pub struct Aperture {
    /// Its schedule.
    pub when: When,
}

impl Observer for Aperture {
    fn name(&self) -> &'static str {
        "aperture"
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

    fn observe(
        &mut self,
        _sim: &Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        out: &mut Outputs,
        seen: &mut Seen<'_>,
    ) -> Result<(), HostError> {
        if !eng.is_root() {
            return Ok(());
        }
        out.figure("aperture.png", &figures::aperture_map(&seen.site.f))
    }
}
