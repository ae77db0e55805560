//! Observers: small named pieces that measure the particles and write what they measure,
//! after a step's operators ([`crate::ops`]) and before its checkpoint. A phase of an
//! experiment lists its observers ([`crate::experiment::PhaseSpec::observers`]); each
//! fires on its own schedule ([`When`]), in the listed order:
//!
//! * [`fronts::Fronts`]: saturation, fronts and front curvature, a row of `invasion.csv`;
//! * [`diagnostics::Diagnostics`]: a row of `diagnostics.csv`;
//! * [`pictures::Pictures`]: the X-Z section and X-Y top view of the fracture;
//! * [`snapshots::Snapshots`]: a VTU snapshot, listed in `NAME.pvd`;
//! * [`aperture::Aperture`]: the fracture's aperture map, `aperture.png`;
//! * [`figure::Figure`]: at the end, the run's figure, `figure.png`;
//! * [`flux::Flux`]: the single-phase flux and hydraulic aperture, a row of `flux.csv`;
//! * [`profile::Profile`]: the velocity profile across the aperture and its parabola,
//!   `profile.csv` and `profile_fit.csv`;
//! * [`capillary::Capillary`]: the liquid's pressure along the fracture and the capillary
//!   pressure at its meniscus, `capillary.csv` and `capillary_profile.csv`;
//! * [`shape`]: a particle run's condensed fluid, centre and gyration tensor, a row of
//!   `shape.csv` (`[output] shape_every`).
//!
//! Observers write only through [`Outputs`]: one snapshot pipeline, one naming scheme
//! (`snapshots/NAME_STEP.vtu`, `pictures/NAME_STEP_VIEW.png`) and one resume logic (tables
//! cut back to the checkpoint's step) for every run. Each says whether it sees this rank's
//! particles or the whole set ([`Sees`]); either way it is called on every rank, so its
//! collective calls stay collective, and rank 0 writes the shared files.

pub mod aperture;
pub mod capillary;
pub mod diagnostics;
pub mod figure;
pub mod flux;
pub mod fronts;
pub mod pictures;
pub mod profile;
pub mod shape;
pub mod snapshots;

use crate::error::HostError;
use crate::experiment::Site;
use crate::fracture::invasion::Record;
use crate::ops::{Sees, Tally};
use crate::output::Outputs;
use crate::run::engine::Engine;
use meniscus_core::storage::Buffers;
use meniscus_core::Simulation;

/// When an observer fires.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum When {
    /// At every multiple of this many steps of its phase (0 included) and at its last step.
    Every(u64),
    /// At these steps of its phase.
    Steps(Vec<u64>),
}

impl When {
    /// Whether it fires at `step` of a phase that ends at `last`.
    pub fn fires(&self, step: u64, last: u64) -> bool {
        match self {
            When::Every(n) => step.is_multiple_of(*n) || step == last,
            When::Steps(s) => s.contains(&step),
        }
    }
}

/// What an observer is given besides the particles.
#[derive(Debug)]
pub struct Seen<'a> {
    /// The experiment's geometry.
    pub site: &'a Site,
    /// The operators' counters now.
    pub tally: Tally,
    /// The records of this invocation (the fronts observer appends).
    pub records: &'a mut Vec<Record>,
    /// The step of the phase.
    pub step: u64,
    /// The phase's last step.
    pub last: u64,
}

/// An observer: measures the particles and writes through [`Outputs`].
pub trait Observer: std::fmt::Debug {
    /// Its name (`type` in the scenario file).
    fn name(&self) -> &'static str;
    /// Whether it sees this rank's particles or the whole set.
    fn sees(&self) -> Sees;
    /// Its schedule.
    fn when(&self) -> &When;
    /// Whether it reads densities or pressures (its phase's first state is then evaluated
    /// before it fires there).
    fn needs_densities(&self) -> bool {
        true
    }
    /// Whether it walks the neighbour grid (the virial): the grid and densities are then
    /// evaluated for the current particles before it fires, also after operators changed
    /// them.
    fn needs_fresh_pairs(&self) -> bool {
        false
    }
    /// Opens its files: anew, or (`cut`) for a run resumed at that step of its phase.
    fn open(&mut self, _out: &mut Outputs, _cut: Option<u64>) -> Result<(), HostError> {
        Ok(())
    }
    /// Measures and writes (a collective call).
    fn observe(
        &mut self,
        sim: &Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        out: &mut Outputs,
        seen: &mut Seen<'_>,
    ) -> Result<(), HostError>;
    /// Its state for a checkpoint (version, JSON), for an observer that carries one from
    /// firing to firing (a running mean); none by default.
    fn save(&self) -> Option<(u32, serde_json::Value)> {
        None
    }
    /// Restores [`Observer::save`]'s state of `version`: what is wrong, if anything.
    fn restore(&mut self, _version: u32, _state: &serde_json::Value) -> Result<(), String> {
        Ok(())
    }
    /// The end of the run (the last phase done, or `interrupted`).
    fn finish(
        &mut self,
        _eng: &mut Engine<'_>,
        _out: &mut Outputs,
        _interrupted: bool,
    ) -> Result<(), HostError> {
        Ok(())
    }
}
