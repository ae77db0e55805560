//! `leaks`: a mobile particle beyond the back of the wall layer (by the normal distance the
//! layer is built with, [`crate::fracture::aperture::Fracture::solid_distance`]) is removed
//! and counted as leaked; with the reflecting surfaces none is.

use super::{comm, read_state, Acted, Operator, Sees, Tally};
use crate::experiment::Site;
use crate::fracture::invasion::WALL;
use crate::run::engine::Engine;
use meniscus_core::storage::Buffers;
use meniscus_core::Simulation;

/// Leak removal and its count.
#[derive(Clone, Debug, PartialEq)]
pub struct Leaks {
    /// Cadence in steps.
    pub every: u64,
    /// Removed so far.
    pub leaked: u64,
}

impl Operator for Leaks {
    fn name(&self) -> &'static str {
        "leaks"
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
        site: &Site,
        tally: &mut Tally,
    ) -> Acted {
        let (f, reach, step) = (&site.f, site.c.wall_layer, sim.steps());
        let sample = (0.5 * f.spacing().0).min(0.125);
        let mut n = [0u64];
        sim.retain(|_, p| {
            let out = p.kind != WALL
                && !f.is_open(p.pos.x, p.pos.y, p.pos.z)
                && f.solid_distance(p.pos.x, p.pos.y, p.pos.z, reach, sample) > reach;
            n[0] += u64::from(out);
            !out
        });
        eng.sum_u64(&mut n).map_err(comm(step))?;
        self.leaked += n[0];
        tally.removed += n[0];
        Ok(None)
    }

    fn count(&self, t: &mut Tally) {
        t.leaked += self.leaked;
    }

    fn save(&self) -> Option<(u32, serde_json::Value)> {
        Some((1, serde_json::json!(self.leaked)))
    }

    fn restore(&mut self, version: u32, v: &serde_json::Value) -> Result<(), String> {
        self.leaked = read_state("leaks", version, 1, v)?;
        Ok(())
    }
}
