//! `figure`: at the end of a run that was not interrupted, the composed figure of an
//! invasion (three stages of the pictures over the saturation and curvature curves,
//! [`crate::fracture::paper::figure`]) as `figure.png`, by rank 0. It needs the pictures:
//! `title` names the run.

use super::{Observer, Seen, When};
use crate::error::HostError;
use crate::ops::Sees;
use crate::output::Outputs;
use crate::run::engine::Engine;
use meniscus_core::storage::Buffers;
use meniscus_core::Simulation;

/// The run's figure.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// Its title.
    pub title: String,
    /// Whether the run draws a picture before its end (a run without has no stage to show).
    pub pictured: bool,
    /// Never fires during the run.
    pub when: When,
}

impl Observer for Figure {
    fn name(&self) -> &'static str {
        "figure"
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
        _eng: &mut Engine<'_>,
        _out: &mut Outputs,
        _seen: &mut Seen<'_>,
    ) -> Result<(), HostError> {
        Ok(())
    }

    fn finish(
        &mut self,
        eng: &mut Engine<'_>,
        out: &mut Outputs,
        interrupted: bool,
    ) -> Result<(), HostError> {
        if !eng.is_root() || interrupted || !self.pictured {
            return Ok(());
        }
        let path = out.dir().join("figure.png");
        let canvas = crate::fracture::paper::figure(out.dir(), &self.title)
            .map_err(|source| HostError::Output { path, source })?;
        out.figure("figure.png", &canvas)
    }
}
