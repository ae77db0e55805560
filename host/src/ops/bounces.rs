//! `bounces`: the book of the reflecting surfaces (MODEL.md, "Bounce-back at the fracture
//! surfaces"). The surfaces themselves act inside every step, particle by particle; this
//! operator sums the step's bounces over the ranks and keeps the total (`bounced` of
//! `invasion.csv`).

use super::{comm, read_state, Acted, Operator, Sees, Tally};
use crate::experiment::Site;
use crate::run::engine::Engine;
use meniscus_core::storage::Buffers;
use meniscus_core::Simulation;

/// The bounces so far.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Bounces {
    /// Bounces at the reflecting surfaces so far (all ranks).
    pub bounced: u64,
}

impl Operator for Bounces {
    fn name(&self) -> &'static str {
        "bounces"
    }

    fn sees(&self) -> Sees {
        Sees::Rank
    }

    fn every(&self) -> u64 {
        // The core counts the bounces of one step: they are read after each.
        1
    }

    fn apply(
        &mut self,
        sim: &mut Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        _site: &Site,
        _tally: &mut Tally,
    ) -> Acted {
        let mut n = [sim.surface_bounces()];
        eng.sum_u64(&mut n).map_err(comm(sim.steps()))?;
        self.bounced += n[0];
        Ok(None)
    }

    fn count(&self, t: &mut Tally) {
        t.bounced += self.bounced;
    }

    fn save(&self) -> Option<(u32, serde_json::Value)> {
        Some((1, serde_json::json!(self.bounced)))
    }

    fn restore(&mut self, version: u32, v: &serde_json::Value) -> Result<(), String> {
        self.bounced = read_state("bounces", version, 1, v)?;
        Ok(())
    }
}
