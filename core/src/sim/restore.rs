//! [`Simulation::restore`]: a saved run's state beyond its particles, put back in one call.
//!
//! Velocity Verlet \[14\]-\[15\] continues bit for bit from positions, velocities and `a(t)`
//! (`v*` and the densities \[9\] are recomputed inside the next step). What else decides the
//! next steps' bits is the particles' ids (they order the cell sort), the clock, and, with pair
//! lists, the positions of the last list build (the list the next step reads). [`Restore`]
//! holds all of it; [`Simulation::restore`] checks every part before it changes anything, then
//! applies them in the one order that leaves the simulation as the saved one was.

use super::Simulation;
use crate::error::{check, ConfigError};
use crate::pairlist::ListState;
use crate::storage::Storage;
use glam::DVec3;

/// The pair lists of a saved run ([`Simulation::pair_list_skin`],
/// [`Simulation::pair_list_origin`], [`Simulation::pair_list_overflowed`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SavedPairList<'a> {
    /// No lists: the cells are searched at every step.
    Off,
    /// Lists of skin `skin` (a length, > 0). With `origin`, the positions of the last build in
    /// the particles' order ([`Simulation::pair_list_origin`]): the next step builds the same
    /// list from them. Without, the next step builds a list from the current positions (a
    /// fresh run, or one saved while its list was out of date).
    Skin {
        /// The skin, a length.
        skin: f64,
        /// The positions at the last build, one per particle.
        origin: Option<&'a [DVec3]>,
    },
    /// The lists had outgrown their storage and were off ([`Simulation::pair_list_overflowed`]):
    /// they stay off, as in the saved run.
    Overflowed,
}

/// A saved run's state beyond its particles, for [`Simulation::restore`]. Every slice holds
/// one value per particle, in the order the particles were added back.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Restore<'a> {
    /// Each particle's id ([`Simulation::ids`]; adding numbers them 0, 1, 2, ...).
    pub ids: &'a [u32],
    /// The id the next added particle gets ([`Simulation::next_id`]).
    pub next_id: u32,
    /// Simulated time.
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
    /// `a(t)` of every particle ([`Simulation::accelerations_for_next_step`]); `None`: the
    /// next step computes it.
    pub accelerations: Option<&'a [DVec3]>,
    /// The pair lists.
    pub pair_list: SavedPairList<'a>,
}

impl<S: Storage> Simulation<S> {
    /// Puts back a saved run's ids, clock, accelerations and pair lists: the next step is the
    /// one the saved run would have taken, to the bit. Call it once the kinds, walls, the
    /// boundary pressure floor and the particles are in place (in the saved order), as the
    /// accelerations are taken as computed with them. This is the way to restore a run;
    /// [`Self::set_clock`] and [`Self::set_pair_list_skin`] are two of its parts, kept for
    /// their own uses.
    ///
    /// Everything is checked before anything changes, so on an error the simulation is as it
    /// was. Errors: a slice without one value per particle (`ids`, `accelerations`,
    /// `pair list origin`: [`ConfigError::LengthMismatch`]); a non-finite time, acceleration
    /// or build position (`time`, `accelerations`, `pair list origin`); a skin not above 0
    /// (`skin`), or one that [`Self::set_pair_list_skin`] refuses (storage not lent, a
    /// periodic axis too short).
    pub fn restore(&mut self, saved: &Restore<'_>) -> Result<(), ConfigError> {
        let n = self.len;
        let same_length = |what: &'static str, got: usize| {
            if got == n {
                Ok(())
            } else {
                Err(ConfigError::LengthMismatch {
                    what,
                    expected: n,
                    got,
                })
            }
        };
        same_length("ids", saved.ids.len())?;
        check("time", saved.time, true, "")?;
        if let Some(acc) = saved.accelerations {
            same_length("accelerations", acc.len())?;
            if acc.iter().any(|a| !a.is_finite()) {
                return Err(ConfigError::NonFinite {
                    field: "accelerations",
                });
            }
        }
        let (skin, spec, origin) = match saved.pair_list {
            SavedPairList::Off | SavedPairList::Overflowed => (0.0, None, None),
            SavedPairList::Skin { skin, origin } => {
                check(
                    "skin",
                    skin,
                    skin > 0.0,
                    "a saved run's lists have a skin > 0 (SavedPairList::Off for none)",
                )?;
                if let Some(o) = origin {
                    same_length("pair list origin", o.len())?;
                    if o.iter().any(|p| !p.is_finite()) {
                        return Err(ConfigError::NonFinite {
                            field: "pair list origin",
                        });
                    }
                }
                (skin, self.pair_list_spec(skin)?, origin)
            }
        };

        // Checked: from here nothing fails. Ids first (they order the sort, which the fixed
        // densities and the list follow), then the clock, then `a(t)` (taken as computed
        // with the kinds and walls now set), then the lists over those particles.
        self.store.buffers().id[..n].copy_from_slice(saved.ids);
        self.next_id = saved.next_id;
        self.time = saved.time;
        self.steps = saved.steps;
        if let Some(acc) = saved.accelerations {
            self.store.buffers().acc[..n].copy_from_slice(acc);
            self.accelerations_computed();
        }
        self.use_pair_list_spec(skin, spec);
        if let Some(origin) = origin {
            self.store.buffers().list_origin[..n].copy_from_slice(origin);
            self.lists.state = ListState::Restored;
            // The list is rebuilt with the kinds restored before it.
            self.lists.kinds = self.physics.kinds;
        }
        self.lists.overflowed = saved.pair_list == SavedPairList::Overflowed;
        Ok(())
    }
}
