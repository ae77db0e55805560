//! Operators: small named pieces that act on the particles between two steps, after the
//! core's velocity Verlet step \[14\]-\[15\] and before the observers (the order that keeps a
//! resume bitwise, [`crate::run`]). A phase of an experiment lists its operators
//! ([`crate::experiment::PhaseSpec::operators`]); each runs on its own cadence, in the
//! listed order:
//!
//! * [`damping::Damping`]: velocities damped (the relaxation of a random fill);
//! * [`bounces::Bounces`]: the reflecting surfaces' bounces of the step, counted;
//! * [`sink::Sink`]: the outflow sink at the outlet end;
//! * [`leaks::Leaks`]: fluid beyond the back of the wall layer removed;
//! * [`pool::Pool`]: the constant-head pool at the inlet;
//! * [`balance::Balance`]: the books: the mass balance and the removal bound.
//!
//! Each keeps its own counters and says whether it acts on this rank's particles alone or
//! needs the whole set ([`Sees`]); either way it is called on every rank (its counts are
//! summed over the ranks, so collective calls stay collective). Its state goes into the
//! checkpoint under its own name and version ([`crate::experiment::state`]).

pub mod balance;
pub mod bounces;
pub mod damping;
pub mod leaks;
pub mod pool;
pub mod sink;

use crate::error::{Fault, HostError};
use crate::experiment::Site;
use crate::run::engine::Engine;
use meniscus_core::storage::Buffers;
use meniscus_core::Simulation;

/// What an operator or observer looks at.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sees {
    /// This rank's own particles, each decision a particle's alone (counts summed).
    Rank,
    /// The whole set (gathered from every rank in id order: the same on every rank).
    Whole,
}

/// The counters of the operators that change the particle set, summed over a phase's
/// operators: what the books and `invasion.csv` read.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Tally {
    /// Particles added to the pool, net of removals.
    pub inflow: i64,
    /// Invading fluid removed in the sink.
    pub outflow: u64,
    /// Resident fluid removed in the sink.
    pub outflow_resident: u64,
    /// Removed beyond a wall layer.
    pub leaked: u64,
    /// Bounces at the reflecting surfaces.
    pub bounced: u64,
    /// Particles removed by the operators in this step (all ranks).
    pub removed: u64,
    /// Most particles at once (the books').
    pub max_particles: u64,
}

/// An operator's failure: `Err` ends the step on every rank at once (a failed exchange, a
/// book that does not balance); `Ok(Some(fault))` is this rank's alone, reported after the
/// other operators' collective calls so that no rank waits for another.
pub type Acted = Result<Option<Fault>, Fault>;

/// An operator: acts on the particles after a step.
pub trait Operator: std::fmt::Debug {
    /// Its name (`type` in the scenario file, its state's name in the checkpoint).
    fn name(&self) -> &'static str;
    /// Whether it sees this rank's particles or the whole set.
    fn sees(&self) -> Sees;
    /// Acts after every this many steps of its phase.
    fn every(&self) -> u64;
    /// The start of its phase in a fresh run: takes what the set-up made (the pool's count,
    /// the fill's random generator).
    fn begin(&mut self, _setup: &crate::experiment::Setup) {}
    /// Acts on the particles (a collective call).
    fn apply(
        &mut self,
        sim: &mut Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        site: &Site,
        tally: &mut Tally,
    ) -> Acted;
    /// Adds its counters to `tally`.
    fn count(&self, _tally: &mut Tally) {}
    /// Its state for a checkpoint (version, JSON); none for an operator without state.
    fn save(&self) -> Option<(u32, serde_json::Value)> {
        None
    }
    /// Restores [`Operator::save`]'s state of `version`: what is wrong, if anything.
    fn restore(&mut self, _version: u32, _state: &serde_json::Value) -> Result<(), String> {
        Ok(())
    }
}

/// A fault of an operator at `step`.
pub fn fault(step: u64, what: impl std::fmt::Display) -> Fault {
    Fault::Operator {
        step,
        message: what.to_string(),
    }
}

/// The fault of a failed exchange between the ranks.
pub fn comm(step: u64) -> impl Fn(HostError) -> Fault {
    move |e| fault(step, format!("the ranks' exchange failed: {e}"))
}

/// Reads a versioned JSON state written by `save` (version `want`): the value or what is
/// wrong, naming the version.
pub fn read_state<T: serde::de::DeserializeOwned>(
    name: &str,
    version: u32,
    want: u32,
    v: &serde_json::Value,
) -> Result<T, String> {
    if version != want {
        return Err(format!(
            "`{name}` state of version {version}; this build reads version {want}"
        ));
    }
    serde_json::from_value(v.clone()).map_err(|e| format!("`{name}` state: {e}"))
}
