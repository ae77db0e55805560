//! `balance`: the books of an open system, checked after the operators that change the
//! particle set (over the whole set: a collective call). The mobile particles must equal
//! those at the start of the phase plus the inflow, minus the outflow and the leaks (a mass
//! balance that no correct step can break), and no step may remove more particles than a
//! slab one kernel range thick across the whole box holds (by Morris's limits \[14\]-\[15\]
//! no particle moves that far in a stable step).

use super::{comm, fault, read_state, Acted, Operator, Sees, Tally};
use crate::experiment::{Setup, Site};
use crate::fracture::invasion::{H, WALL};
use crate::run::engine::Engine;
use meniscus_core::storage::Buffers;
use meniscus_core::Simulation;

/// The books.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Balance {
    /// Cadence in steps.
    #[serde(skip)]
    pub every: u64,
    /// Mobile particles at the start of the phase.
    pub mobile0: u64,
    /// Most particles at once.
    pub max_particles: u64,
}

impl Operator for Balance {
    fn name(&self) -> &'static str {
        "balance"
    }

    fn sees(&self) -> Sees {
        Sees::Whole
    }

    fn every(&self) -> u64 {
        self.every
    }

    fn begin(&mut self, setup: &Setup) {
        self.mobile0 = setup.mobile0;
        self.max_particles = setup.particles;
    }

    fn apply(
        &mut self,
        sim: &mut Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        site: &Site,
        t: &mut Tally,
    ) -> Acted {
        let step = sim.steps();
        let mobile = sim.kind_indices().iter().filter(|&&k| k != WALL.0).count() as u64;
        let mut n = [mobile, sim.len() as u64];
        eng.sum_u64(&mut n).map_err(comm(step))?;
        let [mobile, len] = n;
        self.max_particles = self.max_particles.max(len);
        let mobile = mobile as i64;
        let expected = self.mobile0 as i64 + t.inflow
            - t.outflow as i64
            - t.outflow_resident as i64
            - t.leaked as i64;
        if mobile != expected {
            return Err(fault(
                step,
                format!(
                    "the mass balance does not close: {mobile} fluid particles, but the start's \
                     {} + inflow {} - outflow {} - resident outflow {} - leaked {} = {expected}",
                    self.mobile0, t.inflow, t.outflow, t.outflow_resident, t.leaked
                ),
            ));
        }
        let c = &site.c;
        let bound = (c.density * c.fracture.ly * c.fracture.thickness * 3.0 * H).ceil() as u64;
        if t.removed > bound {
            return Err(fault(
                step,
                format!(
                    "{} particles were removed in one step (sink, leaks and pool), more than \
                     the {bound} of a slab one kernel range thick across the box: the flow is \
                     unstable; use a smaller dt or g",
                    t.removed
                ),
            ));
        }
        Ok(None)
    }

    fn count(&self, t: &mut Tally) {
        t.max_particles = t.max_particles.max(self.max_particles);
    }

    fn save(&self) -> Option<(u32, serde_json::Value)> {
        serde_json::to_value(self).ok().map(|v| (1, v))
    }

    fn restore(&mut self, version: u32, v: &serde_json::Value) -> Result<(), String> {
        let s: Balance = read_state("balance", version, 1, v)?;
        (self.mobile0, self.max_particles) = (s.mobile0, s.max_particles);
        Ok(())
    }
}
