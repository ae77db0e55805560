//! `sink`: the outflow sink, the last `length` of the fracture (`x >= lx - length`):
//! mobile particles that reach it are removed and counted, invader and resident apart. The
//! walls continue through it, so the fluid leaves as it would into a longer fracture.

use super::{comm, read_state, Acted, Operator, Sees, Tally};
use crate::experiment::Site;
use crate::fracture::invasion::{FLUID, WALL};
use crate::run::engine::Engine;
use meniscus_core::storage::Buffers;
use meniscus_core::Simulation;

/// The outflow sink and its counts.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Sink {
    /// Where it starts along `x`.
    #[serde(skip)]
    pub from: f64,
    /// Cadence in steps.
    #[serde(skip)]
    pub every: u64,
    /// Invading fluid removed so far.
    pub outflow: u64,
    /// Resident fluid removed so far.
    pub outflow_resident: u64,
}

impl Operator for Sink {
    fn name(&self) -> &'static str {
        "sink"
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
        eng: &mut Engine<'_>,
        _site: &Site,
        tally: &mut Tally,
    ) -> Acted {
        let (from, step) = (self.from, sim.steps());
        let mut n = [0u64, 0u64];
        sim.retain(|_, p| {
            if p.kind == WALL || p.pos.x < from {
                return true;
            }
            n[usize::from(p.kind != FLUID)] += 1;
            false
        });
        eng.sum_u64(&mut n).map_err(comm(step))?;
        self.outflow += n[0];
        self.outflow_resident += n[1];
        tally.removed += n[0] + n[1];
        Ok(None)
    }

    fn count(&self, t: &mut Tally) {
        t.outflow += self.outflow;
        t.outflow_resident += self.outflow_resident;
    }

    fn save(&self) -> Option<(u32, serde_json::Value)> {
        serde_json::to_value(self).ok().map(|v| (1, v))
    }

    fn restore(&mut self, version: u32, v: &serde_json::Value) -> Result<(), String> {
        let s: Sink = read_state("sink", version, 1, v)?;
        (self.outflow, self.outflow_resident) = (s.outflow, s.outflow_resident);
        Ok(())
    }
}
