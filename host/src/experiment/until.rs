//! A phase's end condition at run time ([`super::Until`]): the saturation at each check,
//! the step the phase settled at, and that state in the checkpoint by name
//! (`PHASE/until`), so a run resumed between two checks compares with the same saturation.

use super::{Site, Until};
use crate::error::Fault;
use crate::fracture::invasion::FLUID;
use crate::run::engine::Engine;
use meniscus_core::storage::Buffers;
use meniscus_core::Simulation;
use serde::{Deserialize, Serialize};

/// The version of its checkpoint state.
pub const STATE_VERSION: u32 = 1;

/// A phase's settling so far.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Settling {
    /// The saturation at the last check, as its bit pattern.
    last: Option<u64>,
    /// The phase step it settled at.
    pub settled: Option<u64>,
    /// The change of saturation between the last two checks, as its bit pattern.
    change: Option<u64>,
}

impl Settling {
    /// The change between the last two checks.
    pub fn change(&self) -> Option<f64> {
        self.change.map(f64::from_bits)
    }

    /// Checks at phase step `step` (a collective call on a decomposed run): whether the
    /// phase settled here.
    pub fn check(
        &mut self,
        until: &Until,
        step: u64,
        sim: &Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        site: &Site,
    ) -> Result<bool, Fault> {
        if self.settled.is_some() || step == 0 || !step.is_multiple_of(until.every) {
            return Ok(false);
        }
        let s = saturation(sim, eng, site).map_err(crate::ops::comm(sim.steps()))?;
        if let Some(last) = self.last.map(f64::from_bits) {
            let change = (s - last).abs();
            self.change = Some(change.to_bits());
            if change < until.saturation_change {
                self.settled = Some(step);
            }
        }
        self.last = Some(s.to_bits());
        Ok(self.settled.is_some())
    }

    /// Its state for the checkpoint.
    pub fn save(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or_default()
    }

    /// Restores [`Self::save`]'s state of `version`.
    pub fn restore(version: u32, v: &serde_json::Value) -> Result<Self, String> {
        crate::ops::read_state("until", version, STATE_VERSION, v)
    }
}

/// The invading fluid's saturation of the fracture: its particles between the reservoir
/// and the sink over the liquid density times the open volume there (as `invasion.csv`).
pub fn saturation(
    sim: &Simulation<Buffers<'_>>,
    eng: &mut Engine<'_>,
    site: &Site,
) -> Result<f64, crate::error::HostError> {
    let (pos, kind) = (sim.positions(), sim.kind_indices());
    let (x0, x1) = (site.c.pool_length, site.sink);
    let mut n = [pos
        .iter()
        .zip(kind)
        .filter(|(p, &k)| k == FLUID.0 && p.x >= x0 && p.x < x1)
        .count() as u64];
    eng.sum_u64(&mut n)?;
    Ok(n[0] as f64 / (site.c.density * site.open_volume))
}
