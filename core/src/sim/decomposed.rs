//! What one rank of a domain-decomposed run calls beside the step ([`crate::halo`] holds the
//! hooks of the step itself, [`Simulation::step_with_halo`]): particles handed over with their
//! whole state, the ghosts dropped after the evaluation they served, and a collective force
//! evaluation.

use super::{AccState, Simulation};
use crate::error::{AddError, AddErrorKind};
use crate::exec::Executor;
use crate::halo::{Halo, Moved};
use crate::storage::Storage;

impl<S: Storage> Simulation<S> {
    /// Adds a particle handed over by another rank of a decomposed run ([`crate::halo`]) with
    /// its whole state: predicted velocity, acceleration and global id (the id the next
    /// [`Self::add_particle`] gives becomes at least `id + 1`). Checked as
    /// [`Self::add_particle`] is; a non-finite predicted velocity or acceleration is
    /// [`AddErrorKind::NonFinite`] too. Like every addition it leaves `a(t)` approximate for
    /// the next step, which uses the given one.
    pub fn add_moved(&mut self, m: Moved) -> Result<usize, AddError> {
        if !(m.vel_pred.is_finite() && m.acc.is_finite()) {
            return Err(AddError {
                kind: AddErrorKind::NonFinite,
                particle: m.particle,
            });
        }
        let i = self.push(m)?;
        self.next_id = self.next_id.max(m.id.wrapping_add(1));
        Ok(i)
    }

    /// Removes the ghosts a [`Halo`] added for an evaluation (`is_ghost(index, id)`), after
    /// the step or evaluation they served ([`crate::halo`]). Unlike [`Self::retain`] it
    /// leaves `a(t)` as current as it was: a ghost's only part was in the others' sums,
    /// which are complete. The densities and pressures of the others stay those of the
    /// evaluation; the grid is rebuilt by the next step.
    pub fn drop_ghosts<F: FnMut(usize, u32) -> bool>(&mut self, mut is_ghost: F) -> usize {
        self.compact(|i, _, id| !is_ghost(i, id))
    }

    /// Whether [`Self::evaluate`] would recompute `a(t)`: it is stale (changed velocities of
    /// a viscous fluid, gravity, kinds or walls) or approximate (particles added or removed
    /// since the last evaluation).
    pub fn needs_evaluation(&self) -> bool {
        self.acc_state() != AccState::Current
    }

    /// A whole force evaluation (grid, densities, pressures, `a(t)` from the velocities) for
    /// one rank of a decomposed run ([`crate::halo`]), with `halo`'s hooks in it, whether or
    /// not this rank's own state needs it: the ranks decide together (when any rank
    /// [`Self::needs_evaluation`], the single-process run would evaluate the whole set). The
    /// ghosts the halo adds stay until the caller drops them ([`Self::drop_ghosts`]).
    pub fn evaluate_with_halo<E: Executor, H: Halo>(
        &mut self,
        ex: &E,
        halo: &mut H,
    ) -> Result<(), H::Error> {
        self.refresh_with(ex, halo)
    }
}
