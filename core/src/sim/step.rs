//! The step and the force evaluation of a [`Simulation`] (the order of the step's passes is
//! in the parent module's docs): drift \[14\], the grid and the pair lists, densities \[9\]
//! and pressures \[10\], forces \[8\], \[11\]-\[13\], the kick \[15\], and the halo's hooks
//! between them for one rank of a decomposed run ([`crate::halo`]).

use crate::error::StepError;
use crate::exec::{Executor, Serial};
use crate::grid::{self, Blocks, GridSpec, GridView};
use crate::halo::{Halo, HaloStepError, NoHalo};
use crate::pairlist::{self, ListState, PairList};
use crate::passes::{self, Drift, ForceInputs};
use crate::scatter::Shared;
use crate::storage::Storage;
use crate::surfaces::Surfaces;
use core::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use glam::DVec3;

use super::{AccState, Simulation};

impl<S: Storage> Simulation<S> {
    /// One serial step.
    pub fn step(&mut self) -> Result<(), StepError> {
        self.step_with(&Serial)
    }

    /// `n` serial steps.
    pub fn run(&mut self, n: u64) -> Result<(), StepError> {
        for _ in 0..n {
            self.step()?;
        }
        Ok(())
    }

    /// Brings the neighbour grid, densities, pressures and accelerations `a(t)` up to date
    /// with the current state, doing only what a change since the last evaluation calls for
    /// (nothing after a step). Read [`Self::densities`], [`Self::pressures`] and
    /// [`Self::accelerations`] after it. Optional before a step, which evaluates what it
    /// needs, except that the step keeps the approximate `a(t)` of particles added or
    /// removed since the last step (see [`Self::add_particle`]); this recomputes it exactly.
    /// A grid rebuild sorts the particles (indices change: see [`Self::ids`]).
    pub fn evaluate<E: Executor>(&mut self, ex: &E) {
        if self.acc_state() != AccState::Current {
            self.refresh(ex);
        } else {
            self.ensure_fresh(ex);
        }
    }

    /// Recomputes grid, densities, pressures and `a(t)` for the current state.
    pub(crate) fn refresh<E: Executor>(&mut self, ex: &E) {
        never(self.refresh_with(ex, &mut NoHalo));
    }

    /// [`Self::refresh`] with a halo's hooks.
    pub(super) fn refresh_with<E: Executor, H: Halo>(
        &mut self,
        ex: &E,
        halo: &mut H,
    ) -> Result<(), H::Error> {
        let n = self.len;
        let b = &mut self.store.buffers();
        b.vel_pred[..n].copy_from_slice(&b.vel[..n]);
        self.update_forces(ex, halo)
    }

    /// `acc` now holds `a(t)` of the current state, kinds and walls.
    pub(super) fn accelerations_computed(&mut self) {
        self.acc_state = AccState::Current;
        self.acc_kinds = self.physics.kinds;
        self.acc_walls.clone_from(&self.walls);
    }

    /// Recomputes grid, densities and pressures (not forces) if stale.
    /// Whether grid and densities hold for the current positions.
    pub(crate) fn is_fresh(&self) -> bool {
        self.fresh
    }

    pub(crate) fn ensure_fresh<E: Executor>(&mut self, ex: &E) {
        if !self.fresh {
            never(self.update_grid_and_density(ex, false, &mut NoHalo));
        }
    }

    /// One step with the passes run by `ex`. Bitwise the same for every executor.
    pub fn step_with<E: Executor>(&mut self, ex: &E) -> Result<(), StepError> {
        match self.step_with_halo(ex, &mut NoHalo) {
            Ok(()) => Ok(()),
            Err(HaloStepError::Step(e)) => Err(e),
            Err(HaloStepError::Halo(e)) => match e {},
        }
    }

    /// One step of one rank of a decomposed run ([`crate::halo`]): [`Self::step_with`] with
    /// `halo`'s hooks before the grid (after the drift, and before a re-evaluation of a stale
    /// `a(t)`) and after the density sum. Owned particles come out bitwise as in the
    /// single-process step when the halo brings every ghost within `3h` of them. The ghosts
    /// the halo added are still there after it: remove them before reading the state.
    pub fn step_with_halo<E: Executor, H: Halo>(
        &mut self,
        ex: &E,
        halo: &mut H,
    ) -> Result<(), HaloStepError<H::Error>> {
        let dt = self.config.dt;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(HaloStepError::Step(StepError::BadTimeStep(dt)));
        }
        if self.acc_state() == AccState::Stale {
            self.refresh_with(ex, halo).map_err(HaloStepError::Halo)?;
        }
        let n = self.len;
        let t_new = self.time + dt;
        {
            let b = &mut self.store.buffers();
            let bounces = AtomicU32::new(0);
            let surfaces = match self.surfaces {
                Some(g) => Surfaces::new(g, &*b.surfaces).ok(),
                None => None,
            };
            let drift = Drift {
                dt,
                t_new,
                domain: &self.config.domain,
                walls: &self.walls,
                surfaces,
                bounces: &bounces,
                kinds: &self.physics.kinds,
                kind: &b.kind[..n],
            };
            ex.run(
                (
                    &mut b.pos[..n],
                    &mut b.vel[..n],
                    &mut b.vel_pred[..n],
                    &mut b.acc[..n],
                ),
                |s, (p, v, vp, a)| passes::drift(&drift, s, p, v, vp, a),
            );
            self.surface_bounces = u64::from(bounces.into_inner());
        }
        self.time = t_new;
        self.steps += 1;
        self.update_forces(ex, halo).map_err(HaloStepError::Halo)?;
        let n = self.len;
        // The kick, and whether any particle is no longer finite, in the same chunks: the
        // scan for the first one runs only then.
        let any_bad = AtomicBool::new(false);
        {
            let b = &mut self.store.buffers();
            let (kinds, kind, acc, pos) =
                (&self.physics.kinds, &b.kind[..n], &b.acc[..n], &b.pos[..n]);
            ex.run(&mut b.vel[..n], |s, v| {
                passes::kick(dt, kinds, kind, acc, s, v);
                let (p, a) = (&pos[s..s + v.len()], &acc[s..s + v.len()]);
                let finite = v
                    .iter()
                    .zip(p)
                    .zip(a)
                    .all(|((v, p), a)| v.is_finite() && p.is_finite() && a.is_finite());
                if !finite {
                    any_bad.store(true, Ordering::Relaxed);
                }
            });
        }
        if any_bad.into_inner() {
            self.check_finite().map_err(HaloStepError::Step)
        } else {
            Ok(())
        }
    }

    pub(super) fn check_finite(&self) -> Result<(), StepError> {
        let b = self.store.view();
        for i in 0..self.len {
            if !(b.pos[i].is_finite() && b.vel[i].is_finite() && b.acc[i].is_finite()) {
                return Err(StepError::NonFinite {
                    step: self.steps,
                    particle: i,
                });
            }
        }
        Ok(())
    }

    /// The halo's hand-over, then the grid and pair lists ([`Self::sort_and_list`]), then
    /// densities \[9\] and pressures \[10\] ([`Self::densities_and_pressures`]). With
    /// `forces_follow`, `a(t)` is about to be overwritten and is not moved.
    pub(super) fn update_grid_and_density<E: Executor, H: Halo>(
        &mut self,
        ex: &E,
        forces_follow: bool,
        halo: &mut H,
    ) -> Result<(), H::Error> {
        halo.before_grid(self)?;
        let listing = H::KEEPS_PAIR_LISTS && self.lists.state != ListState::Off;
        let spec = self.sort_and_list(ex, forces_follow, listing);
        self.densities_and_pressures(ex, spec, listing, halo)
    }

    /// Rebuilds the grid when it must and sorts the particles by cell (every per-particle
    /// array moves with them; [`Self::ids`] keeps track); with pair lists (`listing`), also
    /// rebuilds them when the list is out of date or some particle moved half the skin since
    /// its build (a wrap moves one by a box length), from restored build positions when a
    /// resumed run's first update needs no rebuild of its own. Returns the lattice the pair
    /// passes walk.
    pub(super) fn sort_and_list<E: Executor>(
        &mut self,
        ex: &E,
        forces_follow: bool,
        listing: bool,
    ) -> GridSpec {
        let n = self.len;
        if !listing {
            self.list_stale();
            // The sort below moves the particles without the fixed densities.
            self.lists.fixed_valid = false;
        }
        if self.physics.kinds != self.lists.kinds {
            self.lists.fixed_valid = false;
        }
        let b = &mut self.store.buffers();
        let cap = self.capacity;
        let domain = self.config.domain;
        // Taken out of this step's view of the buffers (the sort below borrows the rest).
        let both = core::mem::take(&mut b.list_origin);
        let (origin, at) = both.split_at_mut(cap.min(both.len()));
        let (no, na) = (n.min(origin.len()), n.min(at.len()));
        let (origin, at) = (&mut origin[..no], &mut at[..na]);
        let (rebuild, from_origin) = match self.lists.state {
            ListState::Valid | ListState::Restored
                if listing && self.physics.kinds == self.lists.kinds =>
            {
                let half = 0.5 * self.lists.skin * (1.0 - 1e-9);
                let moved =
                    pairlist::to_build_images(ex, &domain, &b.pos[..n], origin, at, half * half);
                (moved || self.lists.state == ListState::Restored, !moved)
            }
            _ => (true, false),
        };
        let spec = if listing { self.lists.spec } else { self.spec };
        if rebuild {
            sort_into_cells(
                ex,
                &spec,
                b,
                n,
                from_origin.then_some(&*origin),
                forces_follow,
            );
            if from_origin {
                grid::permute(&mut b.order[..n], origin);
            }
            if self.lists.fixed_valid && listing {
                grid::permute(&mut b.order[..n], &mut b.list_fixed[..n]);
            }
            self.built = spec;
            if listing {
                if from_origin {
                    pairlist::in_build_images(&domain, &b.pos[..n], origin, at);
                } else {
                    origin.copy_from_slice(&b.pos[..n]);
                    at.copy_from_slice(&b.pos[..n]);
                }
                let view = GridView {
                    spec,
                    cell_start: b.cell_start,
                    cell_of: &b.cell_of[..n],
                };
                let cut = libm::sqrt(spec.support2()) + self.lists.skin;
                let lanes = self.physics.lanes;
                let scratch = &mut b.order[..n];
                let kinds = (&b.kind[..n], &self.physics.kinds);
                let built = pairlist::build(
                    ex,
                    lanes,
                    &view,
                    origin,
                    kinds,
                    cut * cut,
                    b.pair_list,
                    scratch,
                );
                match built {
                    Some(_) => {
                        self.lists.state = ListState::Valid;
                        self.lists.builds += 1;
                        self.lists.kinds = self.physics.kinds;
                        if !self.lists.fixed_valid {
                            let fixed = &mut b.list_fixed[..n];
                            let kind = &b.kind[..n];
                            pairlist::fixed_densities(
                                ex,
                                &view,
                                origin,
                                kind,
                                &self.physics,
                                fixed,
                            );
                            self.lists.fixed_valid = true;
                        }
                    }
                    None => {
                        self.lists.state = ListState::Off;
                        self.lists.overflowed = true;
                        self.lists.fixed_valid = false;
                        if from_origin {
                            // The cells were sorted on the build positions: sort again on
                            // the positions, which the per-step search reads.
                            sort_into_cells(ex, &spec, b, n, None, forces_follow);
                        }
                    }
                }
            }
        }
        spec
    }

    /// Densities by summation \[9\] over the pairs (the pair list's, or the cells' of
    /// `spec`), the halo's ghost densities, then pressures \[10\] and `1/ρ`.
    #[allow(unsafe_code)] // `Shared::new`, with its contract argued at the call.
    pub(super) fn densities_and_pressures<E: Executor, H: Halo>(
        &mut self,
        ex: &E,
        spec: GridSpec,
        listing: bool,
        halo: &mut H,
    ) -> Result<(), H::Error> {
        let n = self.len;
        let b = &mut self.store.buffers();
        let cap = self.capacity;
        // The positions in the build's periodic images: the second half of `list_origin`.
        let both = core::mem::take(&mut b.list_origin);
        let at = both.split_at_mut(cap.min(both.len())).1;
        let at = &at[..n.min(at.len())];
        let list = (self.lists.state == ListState::Valid && listing)
            .then(|| PairList::over(b.pair_list, n, &self.lists.shifts));
        let view = GridView {
            spec,
            cell_start: b.cell_start,
            cell_of: &b.cell_of[..n],
        };
        // With a list, the pair passes read the positions in the build's periodic images.
        let pair_pos: &[DVec3] = if list.is_some() { at } else { &b.pos[..n] };
        let (pos, kind, phys) = (pair_pos, &b.kind[..n], &self.physics);
        if list.is_some() {
            let fixed = &b.list_fixed[..n];
            ex.run(&mut b.rho[..n], |s, r| {
                passes::density_init_listed(phys, kind, fixed, s, r)
            });
        } else {
            ex.run(&mut b.rho[..n], |s, r| {
                passes::density_init(phys, kind, s, r)
            });
        }
        {
            // SAFETY: the handle is used only by the tasks below, one color at a time; the
            // tasks of one color write to disjoint particles (`Blocks`), and `E: Executor`
            // promises that every task runs once and never concurrently with itself.
            let rho = unsafe { Shared::new(&mut b.rho[..n]) };
            // The hit masks for the force pass (`passes::MarksOut`).
            let per = b.pair_marks.len() / n.max(1);
            // SAFETY: as for `rho`: each block writes only the bytes of its own runs of cells.
            let bytes = unsafe { Shared::new(&mut b.pair_marks[..n * per]) };
            let marks = passes::MarksOut { bytes: &bytes, per };
            let blocks = spec.blocks();
            for color in 0..Blocks::COLORS {
                ex.run_tasks(blocks.in_color(color), |t| {
                    let block = blocks.block(color, t);
                    passes::density_block(
                        phys,
                        &view,
                        pos,
                        kind,
                        block,
                        &rho,
                        &marks,
                        list.as_ref(),
                    )
                });
            }
        }
        halo.after_density(&b.id[..n], &mut b.rho[..n])?;
        let (rho, kind, phys) = (&b.rho[..n], &b.kind[..n], &self.physics);
        ex.run((&mut b.pres[..n], &mut b.inv_rho[..n]), |s, (p, inv)| {
            passes::pressure(phys, rho, kind, s, p, inv)
        });
        self.fresh = true;
        Ok(())
    }

    #[allow(unsafe_code)] // `Shared::new`, with its contract argued at the call.
    pub(super) fn update_forces<E: Executor, H: Halo>(
        &mut self,
        ex: &E,
        halo: &mut H,
    ) -> Result<(), H::Error> {
        self.update_grid_and_density(ex, true, halo)?;
        let n = self.len;
        self.physics.beta_max = self.walls.beta_max();
        let b = &mut self.store.buffers();
        let no_slip = self.walls.has_no_slip();
        if no_slip {
            let (walls, pos) = (&self.walls, &b.pos[..n]);
            ex.run(&mut b.wall_d[..n], |s, out| {
                passes::wall_distance(walls, pos, s, out)
            });
        }
        let view = GridView {
            spec: self.built,
            cell_start: b.cell_start,
            cell_of: &b.cell_of[..n],
        };
        let list = (self.lists.state == ListState::Valid && H::KEEPS_PAIR_LISTS)
            .then(|| PairList::over(b.pair_list, n, &self.lists.shifts));
        // With a list, the positions in the build's periodic images (`update_grid_and_density`).
        let pair_pos = match list {
            Some(_) => &b.list_origin[self.capacity..self.capacity + n],
            None => &b.pos[..n],
        };
        let inp = ForceInputs {
            pos: pair_pos,
            vel: &b.vel_pred[..n],
            inv_rho: &b.inv_rho[..n],
            pres: &b.pres[..n],
            kind: &b.kind[..n],
            wall_d: &b.wall_d[..n],
            // Written by the density pass just above, over the same positions and grid.
            marks: b.pair_marks,
            marks_per: b.pair_marks.len() / n.max(1),
        };
        let phys = &self.physics;
        ex.run(&mut b.acc[..n], |_, a| a.fill(DVec3::ZERO));
        {
            // SAFETY: as for the density: one color at a time, each task once (`Executor`).
            let acc = unsafe { Shared::new(&mut b.acc[..n]) };
            let blocks = self.built.blocks();
            for color in 0..Blocks::COLORS {
                let tasks = blocks.in_color(color);
                if no_slip {
                    ex.run_tasks(tasks, |t| {
                        passes::forces_block::<true>(
                            phys,
                            &view,
                            &inp,
                            blocks.block(color, t),
                            &acc,
                            list.as_ref(),
                        )
                    });
                } else {
                    ex.run_tasks(tasks, |t| {
                        passes::forces_block::<false>(
                            phys,
                            &view,
                            &inp,
                            blocks.block(color, t),
                            &acc,
                            list.as_ref(),
                        )
                    });
                }
            }
        }
        let kind = &b.kind[..n];
        ex.run(&mut b.acc[..n], |s, a| {
            passes::forces_finish(phys, kind, s, a)
        });
        self.accelerations_computed();
        Ok(())
    }
}

/// Sorts the first `n` particles into the cells of `spec` by `from` (their positions, or a
/// pair list's build positions), in the deterministic (cell, id) order, and labels each slot
/// with its cell. With `forces_follow`, `a(t)` is not moved.
fn sort_into_cells<E: Executor>(
    ex: &E,
    spec: &GridSpec,
    b: &mut crate::storage::Buffers<'_>,
    n: usize,
    from: Option<&[DVec3]>,
    forces_follow: bool,
) {
    {
        let from = from.unwrap_or(&b.pos[..n]);
        ex.run(&mut b.cell_of[..n], |s, out| {
            grid::cell_pass(spec, from, s, out)
        });
    }
    grid::sort_pass(
        spec,
        &b.cell_of[..n],
        &b.id[..n],
        b.cell_start,
        &mut b.order[..n],
    );
    b.permute_into_cell_order(n, forces_follow);
    for c in 0..spec.cells() {
        let (c0, c1) = (b.cell_start[c] as usize, b.cell_start[c + 1] as usize);
        b.cell_of[c0..c1].fill(c as u32);
    }
}

/// The value of a result that cannot fail (a step or evaluation without a halo).
fn never(r: Result<(), core::convert::Infallible>) {
    match r {
        Ok(()) => {}
        Err(e) => match e {},
    }
}
