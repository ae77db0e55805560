//! What a domain-decomposed run does inside a step: the [`Halo`] hooks.
//!
//! A decomposed run gives each process (a rank) the particles of its brick of the box, its
//! *owned* particles, and lends it copies of the particles of other bricks within one
//! support `3h` of its own, its *ghosts*. Every rank keeps the whole box and the whole cell
//! lattice ([`crate::GridSpec`] of the global domain), so a ghost sits at its true position
//! and periodic images need nothing special; ranks differ only in which particles they hold.
//! Because the cell sort orders each cell's particles by id (the grid's counting sort) and the pair
//! blocks depend on the lattice alone, a rank visits the pairs of its owned particles, and
//! adds their terms, in exactly the order the whole set would: every owned particle's
//! density \[9\] and acceleration \[8\] come out bitwise as in a single process, whatever the
//! cuts, once two things hold in the step:
//!
//! 1. the ghosts are present, at the positions the forces are computed at (after the drift
//!    \[14\]), with their predicted velocities `v*` (the viscous term reads them);
//! 2. their densities, which a rank cannot complete (their partners beyond the ghost layer
//!    are missing), are replaced by their owners' values before the pressures \[10\].
//!
//! [`crate::Simulation::step_with_halo`] calls [`Halo::before_grid`] for (1), where the
//! decomposition also hands particles that left the brick to their new owners and takes the
//! ones that arrived ([`crate::Simulation::add_moved`]), and [`Halo::after_density`] for (2).
//! Ghosts get accelerations too, computed from incomplete neighbourhoods: the caller removes
//! them after the step (and `before_grid` removes any it added before) and never reads them.
//! The communication itself belongs to the caller; the core knows nothing of it.

use crate::sim::Simulation;
use crate::storage::Storage;
use core::convert::Infallible;

/// The hooks a decomposed run gives a step ([`crate::Simulation::step_with_halo`]) or an
/// evaluation ([`crate::Simulation::evaluate_with_halo`]).
pub trait Halo {
    /// What a failed exchange reports (kept by the caller; the step stops with it).
    type Error;

    /// Whether steps with these hooks may keep pair lists over several steps
    /// (`crate::pairlist`). A decomposed run hands particles over and renews its ghosts at
    /// every step, so its grid is rebuilt and searched at every step (the default).
    const KEEPS_PAIR_LISTS: bool = false;

    /// Before the grid is built: the positions are those the forces are about to be
    /// computed at (after the drift, in a step). Remove the previous ghosts, hand out the
    /// particles that left this rank's brick and take in those that arrived
    /// ([`Simulation::add_moved`], [`Simulation::retain`]), then add the current ghosts with
    /// their predicted velocities.
    fn before_grid<S: Storage>(&mut self, sim: &mut Simulation<S>) -> Result<(), Self::Error>;

    /// After the density sum \[9\], before the pressures \[10\]: set every ghost's density to
    /// its owner's value. `ids[i]` is particle `i`'s id, in the order of the sorted grid.
    fn after_density(&mut self, ids: &[u32], rho: &mut [f64]) -> Result<(), Self::Error>;
}

/// No decomposition: the single-process step.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoHalo;

impl Halo for NoHalo {
    type Error = Infallible;
    const KEEPS_PAIR_LISTS: bool = true;

    #[inline(always)]
    fn before_grid<S: Storage>(&mut self, _: &mut Simulation<S>) -> Result<(), Infallible> {
        Ok(())
    }

    #[inline(always)]
    fn after_density(&mut self, _: &[u32], _: &mut [f64]) -> Result<(), Infallible> {
        Ok(())
    }
}

/// Why a step with a [`Halo`] stopped: the step itself, or the halo's exchange.
#[derive(Debug)]
pub enum HaloStepError<E> {
    /// The step failed ([`crate::error::StepError`]).
    Step(crate::error::StepError),
    /// The halo's exchange failed.
    Halo(E),
}

/// A particle handed from one rank to another with everything its next step needs: the
/// state after a drift (velocity `v(t) + ½Δt a(t)` and predicted velocity `v*`) or between
/// steps (`v* = v`), its acceleration `a(t)` and its id (ids are global in a decomposed run).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Moved {
    /// Position, velocity and kind.
    pub particle: crate::sim::Particle,
    /// Predicted velocity `v*` (the viscous term \[8\] reads it).
    pub vel_pred: glam::DVec3,
    /// Acceleration.
    pub acc: glam::DVec3,
    /// Global id.
    pub id: u32,
}
