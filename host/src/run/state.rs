//! [`State`]: everything needed to make a [`Simulation`] that continues bit for bit, in host
//! memory. Both a fresh setup ([`crate::scenario::setup`]) and a checkpoint ([`crate::run::checkpoint`])
//! produce one; [`State::instantiate`] lends storage to the core and rebuilds the run.
//!
//! Restoring follows the core's contract for velocity Verlet \[14\]-\[15\]: positions, velocities
//! and `a(t)` are the whole dynamic state (`v*` and the densities \[9\] are recomputed inside
//! the next step); [`Simulation::restore`] puts back the ids, the clock, `a(t)` (current,
//! without a force evaluation) and the pair lists in one call, so the next step is the same as
//! in the uninterrupted run.

use crate::error::HostError;
use crate::run::storage::HostStorage;
use crate::scenario::check::WallDef;
use meniscus_core::kinds::{KindId, KindTable};
use meniscus_core::storage::{Buffers, Storage};
use meniscus_core::{Config, DVec3, Particle, Restore, SavedPairList, Simulation};

/// A run's full state.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// The core settings (the current time step included).
    pub config: Config,
    /// Kinds and interaction matrix.
    pub kinds: KindTable,
    /// Every wall of the experiment (active or not: activity follows from the time).
    pub walls: Vec<WallDef>,
    /// Morris's cap.
    pub beta_max: f64,
    /// Positions.
    pub pos: Vec<DVec3>,
    /// Velocities.
    pub vel: Vec<DVec3>,
    /// Accelerations `a(t)`, if current.
    pub acc: Option<Vec<DVec3>>,
    /// Kind index per particle.
    pub kind: Vec<u8>,
    /// Persistent id per particle ([`Simulation::ids`]).
    pub id: Vec<u32>,
    /// The id the next added particle gets.
    pub next_id: u32,
    /// Simulated time.
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
    /// The pair lists' skin (a length; 0: none, the cells are searched at every step). Set
    /// by the run from its scenario ([`crate::run::Protocol::skin`]), not stored.
    pub skin: f64,
    /// The positions at the last pair-list build, in the particles' order, when the list
    /// was in use ([`Simulation::pair_list_origin`]): a resumed run rebuilds the same list.
    pub list_origin: Option<Vec<DVec3>>,
    /// Whether the pair lists had outgrown their storage and were off
    /// ([`Simulation::pair_list_overflowed`]): a resumed run keeps them off, as the
    /// interrupted one did.
    pub lists_overflowed: bool,
}

/// The neighbours per particle the pair-list storage is lent for: well above the fracture
/// set's liquid (about 160 within the support) and the benchmark's densest box (250).
pub const LIST_NEIGHBOURS: f64 = 400.0;

/// The skin a run's lists get: `skin`, or less where a periodic axis is too short for it
/// ([`Simulation::pair_list_skin_limit`]: 99% of the limit, none below a thousandth of the
/// kernel range), with the note that says so (`None` when `skin` fits, or is 0). The same for
/// the same box, so a resumed run gets it too.
pub fn fit_skin<S: Storage>(skin: f64, sim: &Simulation<S>) -> (f64, Option<String>) {
    let limit = sim.pair_list_skin_limit();
    if skin <= 0.0 || skin < limit {
        return (skin, None);
    }
    let fitted = if limit > 3e-3 * sim.config().h {
        0.99 * limit
    } else {
        0.0
    };
    let note = format!(
        "pair lists: a skin of {skin} does not fit the shortest periodic axis (at least 2.5 \
         times the kernel range plus the skin); {}",
        if fitted > 0.0 {
            format!("{fitted:.3} is used")
        } else {
            "the cells are searched at every step".to_string()
        }
    );
    (fitted, Some(note))
}

/// [`fit_skin`], its note printed.
fn fitted_skin<S: Storage>(skin: f64, sim: &Simulation<S>) -> f64 {
    let (fitted, note) = fit_skin(skin, sim);
    if let Some(note) = note {
        crate::note!("{note}");
    }
    fitted
}

fn core_err(what: &str, e: impl std::fmt::Display) -> HostError {
    HostError::Core(format!("{what}: {e}"))
}

/// Puts the walls of `defs` that are active at time `t` into `sim` (replacing all).
pub fn apply_walls<S: Storage>(
    sim: &mut Simulation<S>,
    defs: &[WallDef],
    beta_max: f64,
    t: f64,
) -> Result<(), HostError> {
    let w = sim.walls_mut();
    w.clear_planes();
    w.clear_cylinders();
    w.clear_no_slip();
    w.set_beta_max(beta_max).map_err(|e| core_err("walls", e))?;
    for d in defs.iter().filter(|d| d.active(t)) {
        match *d {
            WallDef::Plane { plane, .. } => w.add_plane(plane).map(drop),
            WallDef::Cylinder { cylinder, .. } => w.add_cylinder(cylinder).map(drop),
            WallDef::NoSlip(n) => w.add_no_slip(n).map(drop),
        }
        .map_err(|e| core_err("walls", e))?;
    }
    Ok(())
}

/// The activity of each wall at time `t`.
pub fn wall_mask(defs: &[WallDef], t: f64) -> Vec<bool> {
    defs.iter().map(|d| d.active(t)).collect()
}

impl State {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// The pair-list entries per particle to lend for this state's skin (0 without lists):
    /// [`Buffers::pair_list_words_per_particle`] at [`LIST_NEIGHBOURS`].
    pub fn pair_list_entries(&self) -> usize {
        if self.skin > 0.0 {
            Buffers::pair_list_words_per_particle(
                self.config.dim,
                LIST_NEIGHBOURS,
                self.skin,
                3.0 * self.config.h,
            )
        } else {
            0
        }
    }

    /// Storage with room for these particles plus `spare`.
    pub fn storage(&self, spare: usize) -> Result<HostStorage, HostError> {
        let store = HostStorage::for_config(&self.config, self.len() + spare)
            .map_err(|e| core_err("config", e))?;
        if self.skin > 0.0 {
            // Lent generously: only the entries a list fills become resident.
            return Ok(store.with_pair_list(self.pair_list_entries()));
        }
        Ok(store)
    }

    /// Makes the simulation over `store`.
    pub fn instantiate<'a>(
        &self,
        store: &'a mut HostStorage,
    ) -> Result<Simulation<Buffers<'a>>, HostError> {
        self.instantiate_with(store, None)
    }

    /// Makes the simulation over `store` with boundary particles' pressures floored at
    /// `floor` (`Simulation::set_boundary_pressure_floor`; set before the accelerations are
    /// restored, so a resumed run continues bitwise).
    pub fn instantiate_with<'a>(
        &self,
        store: &'a mut HostStorage,
        floor: Option<f64>,
    ) -> Result<Simulation<Buffers<'a>>, HostError> {
        let mut sim =
            Simulation::new(self.config, store.buffers()).map_err(|e| core_err("config", e))?;
        sim.set_boundary_pressure_floor(floor)
            .map_err(|e| core_err("boundary pressure floor", e))?;
        self.fill(&mut sim)?;
        Ok(sim)
    }

    /// Puts this state into `sim`, a new simulation of its config with room for its
    /// particles (and, with a skin, [`Self::pair_list_entries`] of pair-list storage): the
    /// kinds, the walls active at its time, the particles, then [`Simulation::restore`] with
    /// the skin fitted to the box (a note if it had to be reduced). Any storage: the host's
    /// and the C interface's handles both come through here.
    pub fn fill<S: Storage>(&self, sim: &mut Simulation<S>) -> Result<(), HostError> {
        // The table is plain data: copying it keeps every mass, viscosity and `s_ij` bit.
        *sim.kinds_mut() = self.kinds;
        apply_walls(sim, &self.walls, self.beta_max, self.time)?;
        for i in 0..self.len() {
            sim.add_particle(Particle {
                pos: self.pos[i],
                vel: self.vel[i],
                kind: KindId(self.kind[i]),
            })
            .map_err(|e| core_err(&format!("particle {i}"), e))?;
        }
        let skin = fitted_skin(self.skin, sim);
        sim.restore(&self.saved(skin))
            .map_err(|e| core_err("restoring the saved state", e))
    }

    /// What [`Simulation::restore`] takes from this state, with lists of skin `skin` (0: none;
    /// the skin this state's run uses, fitted to the box).
    pub fn saved(&self, skin: f64) -> Restore<'_> {
        let pair_list = if skin <= 0.0 {
            SavedPairList::Off
        } else if self.lists_overflowed {
            SavedPairList::Overflowed
        } else {
            SavedPairList::Skin {
                skin,
                origin: self.list_origin.as_deref(),
            }
        };
        Restore {
            ids: &self.id,
            next_id: self.next_id,
            time: self.time,
            steps: self.steps,
            accelerations: self.acc.as_deref(),
            pair_list,
        }
    }

    /// Captures `sim` (with the experiment's walls, which are not readable back unnormalised).
    pub fn capture<S: Storage>(sim: &Simulation<S>, walls: &[WallDef], beta_max: f64) -> Self {
        State {
            config: *sim.config(),
            kinds: *sim.kinds(),
            walls: walls.to_vec(),
            beta_max,
            pos: sim.positions().to_vec(),
            vel: sim.velocities().to_vec(),
            acc: sim.accelerations_for_next_step().map(<[_]>::to_vec),
            kind: sim.kind_indices().to_vec(),
            id: sim.ids().to_vec(),
            next_id: sim.next_id(),
            time: sim.time(),
            steps: sim.steps(),
            skin: sim.pair_list_skin(),
            list_origin: sim.pair_list_origin().map(<[_]>::to_vec),
            lists_overflowed: sim.pair_list_overflowed(),
        }
    }
}
