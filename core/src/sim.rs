//! [`Simulation`]: the state of one run in its [`Storage`] (owned or lent), and its step.
//!
//! A step ([`Simulation::step_with`]) is, in order (MODEL.md equation numbers):
//!
//! 1. drift \[14\]: `r += Δt v + ½Δt² a`, bounce-back at reflecting walls, periodic wrap,
//!    predicted `v* = v + Δt a`, first half kick `v += ½Δt a`;
//! 2. neighbour grid: each particle's cell, a stable counting sort, and the particles moved
//!    into cell order (every per-particle array; [`Simulation::ids`] follow them);
//! 3. density \[9\] and pressure \[10\];
//! 4. (Morris walls only) each particle's distance to its nearest no-slip wall \[13\];
//! 5. forces \[8\], \[11\]-\[12\] with `v*` in the viscous term;
//! 6. second half kick \[15\]: `v += ½Δt a(t+Δt)`;
//! 7. a scan for non-finite values.
//!
//! Passes 1, 2 (cells), 3, 4, 5 and 6 run through an [`Executor`](crate::exec::Executor): per-particle passes in
//! chunks, the pair sums of 3 and 5 (each pair visited once and added to both) block by block,
//! one color of blocks at a time (blocks of one color write to disjoint particles). The first
//! step, and the first after a change that `a(t)` depends on (a viscous fluid's velocities,
//! gravity, kinds, walls), computes `a(t)` first: a simulation changed between steps steps
//! exactly like one built in the changed state.
//!
//! **Particle order.** Sorting by cell keeps a particle's partners close in memory and lets the
//! pair passes read them as contiguous runs. So indices change at every grid rebuild; a
//! particle's id ([`Simulation::ids`]) does not.
//!
//! Particles are added and removed between steps. Removal is stable (the rest keep their
//! order until the next grid rebuild). A newly added particle's `a(t)` is taken as gravity
//! (mobile) or zero, and a removed one's contribution stays in its neighbours' `a(t)`, until
//! the next force evaluation, so sources and sinks cost no extra one; call
//! [`Simulation::evaluate`] to recompute every `a(t)` exactly.

use crate::diagnostics;
use crate::domain::{Dim, Domain};
use crate::eos::VanDerWaals;
use crate::error::WallError;
use crate::error::{check, AddError, AddErrorKind, ConfigError, KindError};
use crate::grid::{GridSpec, GridView};
use crate::halo::Moved;
use crate::kernel::Kernel;
use crate::kinds::{Kind, KindId, KindTable};
use crate::pairlist::{self, ListState, PairLists};
use crate::pairwise::PairForce;
use crate::params;
use crate::passes::Physics;
use crate::simd::Lanes;
use crate::storage::Storage;
use crate::surfaces::{self, SurfaceGrid, Surfaces};
use crate::walls::Walls;
use glam::DVec3;

mod decomposed;
mod restore;
mod step;
pub use restore::{Restore, SavedPairList};

/// What a simulation is made with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    /// 2D or 3D.
    pub dim: Dim,
    /// The box and its periodic axes.
    pub domain: Domain,
    /// Smoothing length `h` (the kernel's support is `3h`; the paper's unit of length is `3h`).
    pub h: f64,
    /// Equation of state.
    pub eos: VanDerWaals,
    /// Body force per unit mass (zero `z` in 2D).
    pub gravity: DVec3,
    /// Time step.
    pub dt: f64,
}

impl Config {
    /// A fully periodic box with `h = 1/3`, the fracture set's EOS, no gravity, `Δt = 0.01`.
    pub fn periodic_box(dim: Dim, lo: DVec3, hi: DVec3) -> Self {
        Config {
            dim,
            domain: Domain {
                lo,
                hi,
                periodic: [true, true, dim == Dim::Three],
            },
            h: 1.0 / 3.0,
            eos: params::FRACTURE.eos(Default::default()),
            gravity: DVec3::ZERO,
            dt: 0.01,
        }
    }

    /// Checks every field; the error names the field. Returns the preferred neighbour grid
    /// (cells of side `>= 1.5h`): size cell buffers with its [`GridSpec::cells`].
    /// [`Simulation::new`] falls back to cells of side `>= 3h` (eight times fewer in 3D)
    /// when the lent cell buffer is too small for it.
    pub fn validate(&self) -> Result<GridSpec, ConfigError> {
        check("h", self.h, self.h > 0.0, "h must be > 0")?;
        self.eos.validate()?;
        self.check_dt(self.dt)?;
        check("gravity.x", self.gravity.x, true, "")?;
        check("gravity.y", self.gravity.y, true, "")?;
        check(
            "gravity.z",
            self.gravity.z,
            self.dim == Dim::Three || self.gravity.z == 0.0,
            "gravity.z must be 0 in 2D",
        )?;
        self.domain.validate(self.dim)?;
        GridSpec::with_reach(&self.domain, self.dim, 3.0 * self.h, 2)
    }
}

impl Config {
    /// The largest time step a simulation accepts: `0.25 h / sqrt(k̄T)`, Morris's sound-speed
    /// limit \[14\] at the ideal-gas sound speed `sqrt(k̄T)`. That speed is the floor of the
    /// one [`Simulation::stable_dt`] takes (MODEL.md \[10\]: inside the spinodal `dP/dρ` is
    /// below it), so no state of this fluid allows a larger step; a stable run usually needs
    /// a smaller one.
    pub fn max_dt(&self) -> f64 {
        0.25 * self.h / libm::sqrt(self.eos.kt)
    }

    /// `dt` finite, `> 0` and at most [`Config::max_dt`] (`h` and the EOS already checked).
    fn check_dt(&self, dt: f64) -> Result<(), ConfigError> {
        check("dt", dt, dt > 0.0, "dt must be > 0")?;
        let limit = self.max_dt();
        if dt > limit {
            return Err(ConfigError::TimeStepTooLarge { dt, limit });
        }
        Ok(())
    }
}

/// One particle as added or handed back.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Particle {
    /// Position.
    pub pos: DVec3,
    /// Velocity.
    pub vel: DVec3,
    /// Kind.
    pub kind: KindId,
}

impl Particle {
    /// A particle at rest.
    pub fn at_rest(pos: DVec3, kind: KindId) -> Self {
        Particle {
            pos,
            vel: DVec3::ZERO,
            kind,
        }
    }
}

/// A simulation in its storage `S`: owned ([`FixedStorage`](crate::storage::FixedStorage)
/// inline, a host's heap block) or lent ([`Buffers`](crate::storage::Buffers) over caller
/// memory, as `Simulation<Buffers<'a>>`). Nothing is allocated.
#[derive(Debug)]
pub struct Simulation<S: Storage> {
    config: Config,
    spec: GridSpec,
    physics: Physics,
    walls: Walls,
    /// The grid of the reflecting surfaces whose heights the storage holds, if set.
    surfaces: Option<SurfaceGrid>,
    /// Mobile particles put back by the surfaces in the last step.
    surface_bounces: u64,
    store: S,
    capacity: usize,
    len: usize,
    time: f64,
    steps: u64,
    /// The id the next added particle gets.
    next_id: u32,
    /// What `acc` holds for the particles, velocities and gravity of the current state.
    acc_state: AccState,
    /// The kinds and walls `acc` was computed with: a change of either makes it stale
    /// (compared, so borrowing them mutably without changing them costs nothing).
    acc_kinds: KindTable,
    acc_walls: Walls,
    /// Grid, density and pressure match the current positions.
    fresh: bool,
    /// Pair lists kept over steps ([`PairLists`]).
    lists: PairLists,
    /// The lattice the grid was last built on (`spec`, or `lists.spec` with lists).
    built: GridSpec,
}

/// How the stored accelerations relate to the current state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum AccState {
    /// Not `a(t)` of this state (velocities of a viscous fluid, gravity, kinds or walls
    /// changed): the next step computes it first.
    Stale,
    /// `a(t)`, except that particles added since take gravity (zero if immobile) and removed
    /// ones still count for their neighbours. The next step uses it as it is (sources and
    /// sinks between steps cost no extra force evaluation); [`Simulation::evaluate`]
    /// recomputes it.
    Approximate,
    /// `a(t)` of the current state.
    Current,
}

impl<S: Storage> Simulation<S> {
    /// Makes an empty simulation in `storage`. Fails on an invalid setting or too-small
    /// storage.
    pub fn new(mut config: Config, mut storage: S) -> Result<Self, ConfigError> {
        let mut spec = config.validate()?;
        // In 2D the z axis is degenerate: never wrap along it.
        if config.dim == Dim::Two {
            config.domain.periodic[2] = false;
        }
        let (capacity, cell_capacity) = {
            let b = storage.buffers();
            (b.particle_capacity(), b.cell_capacity())
        };
        if cell_capacity < spec.cells() {
            spec = GridSpec::new(&config.domain, config.dim, 3.0 * config.h)?;
        }
        if cell_capacity < spec.cells() {
            return Err(ConfigError::TooManyCells {
                needed: spec.cells(),
                capacity: cell_capacity,
            });
        }
        if capacity >= 1 << 31 {
            return Err(ConfigError::OutOfRange {
                field: "capacity",
                value: capacity as f64,
                allowed: "below 2^31 particles",
            });
        }
        let kernel = Kernel::new(config.dim, config.h);
        Ok(Simulation {
            physics: Physics {
                kernel,
                pair: PairForce::new(kernel.support()),
                eos: config.eos,
                kinds: KindTable::new(),
                gravity: config.gravity,
                beta_max: 1.5,
                lanes: Lanes::detect(),
                boundary_floor: f64::NEG_INFINITY,
            },
            config,
            spec,
            walls: Walls::new(),
            surfaces: None,
            surface_bounces: 0,
            store: storage,
            capacity,
            len: 0,
            time: 0.0,
            steps: 0,
            next_id: 0,
            acc_state: AccState::Stale,
            acc_kinds: KindTable::new(),
            acc_walls: Walls::new(),
            fresh: false,
            lists: PairLists::off(spec, config.domain.size()),
            built: spec,
        })
    }

    /// The settings.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// The kernel.
    pub fn kernel(&self) -> &Kernel {
        &self.physics.kernel
    }

    /// Runs the pair arithmetic on `lanes`: [`Lanes::detect`] (the default)
    /// or [`Lanes::scalar`]. The results are bitwise the same; only the speed differs.
    pub fn set_lanes(&mut self, lanes: Lanes) {
        self.physics.lanes = lanes;
    }

    /// The constants the passes use.
    pub(crate) fn physics(&self) -> &Physics {
        &self.physics
    }

    /// The grid lattice (of the per-step search; with pair lists the grid is built on
    /// cells wider by the skin).
    pub fn grid_spec(&self) -> &GridSpec {
        &self.spec
    }

    /// Keeps pair lists over several steps with a skin of `skin` (a length; `0` searches
    /// the cells at every step, the default): see `pairlist` in ARCHITECTURE.md and MODEL.md,
    /// "Neighbour search". Faster where particles move little per step, at the memory of the
    /// list ([`crate::storage::Buffers::with_pair_list`], which must be lent first). Results stay
    /// bitwise the same across executors and lanes; they differ in the last bits from those
    /// of another skin. Only single-process steps keep lists
    /// ([`Halo::KEEPS_PAIR_LISTS`](crate::halo::Halo::KEEPS_PAIR_LISTS)).
    ///
    /// Errors: a negative or non-finite skin (`skin`); storage not lent or too short for the
    /// capacity (`pair list origin`, `pair list densities`, `pair list words`); a capacity above
    /// [`crate::MAX_LISTED_PARTICLES`]; a periodic axis shorter than `2.5 (3h + skin)` (`3`
    /// with cells of side `3h`).
    pub fn set_pair_list_skin(&mut self, skin: f64) -> Result<(), ConfigError> {
        let spec = self.pair_list_spec(skin)?;
        self.use_pair_list_spec(skin, spec);
        Ok(())
    }

    /// The checks of [`Self::set_pair_list_skin`], changing nothing: the lists' grid for
    /// `skin` (`None` for 0, no lists).
    pub(crate) fn pair_list_spec(&mut self, skin: f64) -> Result<Option<GridSpec>, ConfigError> {
        check(
            "skin",
            skin,
            skin >= 0.0,
            "skin must be >= 0 (0 searches at every step)",
        )?;
        if skin == 0.0 {
            return Ok(None);
        }
        if self.capacity > pairlist::MAX_LISTED_PARTICLES {
            return Err(ConfigError::OutOfRange {
                field: "capacity",
                value: self.capacity as f64,
                allowed: "at most 2^27 particles with pair lists",
            });
        }
        let (origin, fixed, words) = {
            let b = self.store.buffers();
            (b.list_origin.len(), b.list_fixed.len(), b.pair_list.len())
        };
        if origin < 2 * self.capacity {
            return Err(ConfigError::BufferTooSmall {
                buffer: "pair list origin",
                needed: 2 * self.capacity,
                got: origin,
            });
        }
        if fixed < self.capacity {
            return Err(ConfigError::BufferTooSmall {
                buffer: "pair list densities",
                needed: self.capacity,
                got: fixed,
            });
        }
        if words < self.capacity + 1 {
            return Err(ConfigError::BufferTooSmall {
                buffer: "pair list words",
                needed: self.capacity + 1,
                got: words,
            });
        }
        let support = 3.0 * self.config.h;
        let spec = GridSpec::for_lists(
            &self.config.domain,
            self.config.dim,
            support + skin,
            self.spec.reach,
        )?
        .with_cutoff_of(&self.spec);
        Ok(Some(spec))
    }

    /// Turns the lists on over `spec` (checked by [`Self::pair_list_spec`] for `skin`), or
    /// off for `None`.
    pub(crate) fn use_pair_list_spec(&mut self, skin: f64, spec: Option<GridSpec>) {
        let Some(spec) = spec else {
            self.lists.skin = 0.0;
            self.lists.state = ListState::Off;
            // The next update sorts on the search's own cells, without fixed densities.
            self.lists.fixed_valid = false;
            self.fresh = false;
            return;
        };
        self.lists.skin = skin;
        self.lists.spec = spec;
        self.lists.state = ListState::Stale;
        self.lists.fixed_valid = false;
        self.lists.overflowed = false;
        self.fresh = false;
    }

    /// The largest skin the periodic axes allow ([`Self::set_pair_list_skin`] refuses one as
    /// long or longer): each periodic axis must be at least `(2 reach + 1) / reach` (2.5 at
    /// reach 2) times `3h + skin`. Infinite without periodic axes; 0 or less when even the
    /// search alone leaves no room.
    pub fn pair_list_skin_limit(&self) -> f64 {
        let reach = self.spec.reach.clamp(1, 2) as f64;
        let len = self.config.domain.size();
        let support = 3.0 * self.config.h;
        (0..self.config.dim.count())
            .filter(|&a| self.config.domain.periodic[a])
            .map(|a| len[a] * reach / (2.0 * reach + 1.0) - support)
            .fold(f64::INFINITY, f64::min)
    }

    /// The skin of the pair lists (0: none kept).
    pub fn pair_list_skin(&self) -> f64 {
        if self.lists.state == ListState::Off {
            0.0
        } else {
            self.lists.skin
        }
    }

    /// Pair lists built so far.
    pub fn pair_list_builds(&self) -> u64 {
        self.lists.builds
    }

    /// Whether a pair list outgrew its storage, which turned the lists off: the steps since
    /// search the cells at every step (lend more words, or a smaller skin).
    pub fn pair_list_overflowed(&self) -> bool {
        self.lists.overflowed
    }

    /// The positions at the last pair-list build, in the particles' order, while that list
    /// is the one the next step uses (`None` otherwise): what a checkpoint saves so that a
    /// resumed run rebuilds the same list ([`Self::restore`]) and continues
    /// bitwise.
    pub fn pair_list_origin(&self) -> Option<&[DVec3]> {
        let o = self.store.view().list_origin;
        (matches!(self.lists.state, ListState::Valid | ListState::Restored) && o.len() >= self.len)
            .then(|| &o[..self.len])
    }

    /// The pair list no longer matches the particles: rebuild it at the next grid update.
    fn list_stale(&mut self) {
        if self.lists.state != ListState::Off {
            self.lists.state = ListState::Stale;
        }
    }

    /// Adds a kind.
    pub fn add_kind(&mut self, kind: Kind) -> Result<KindId, KindError> {
        self.physics.kinds.add(kind)
    }

    /// The kinds and interaction matrix.
    pub fn kinds(&self) -> &KindTable {
        &self.physics.kinds
    }

    /// Changes kinds or interaction strengths. A change makes the next step (or
    /// [`Self::evaluate`]) recompute `a(t)` first; borrowing without changing anything does not.
    pub fn kinds_mut(&mut self) -> &mut KindTable {
        &mut self.physics.kinds
    }

    /// Sets `s_ab = s_ba` (as [`Self::kinds_mut`]).
    pub fn set_interaction(&mut self, a: KindId, b: KindId, s: f64) -> Result<(), KindError> {
        self.physics.kinds.set_interaction(a, b, s)
    }

    /// The walls.
    pub fn walls(&self) -> &Walls {
        &self.walls
    }

    /// Adds, moves or removes walls. A change makes the next step (or [`Self::evaluate`])
    /// recompute `a(t)` first; borrowing without changing anything does not.
    pub fn walls_mut(&mut self) -> &mut Walls {
        &mut self.walls
    }

    /// Sets a fracture's two reflecting surfaces (`crate::surfaces`): `lower` and `upper`
    /// hold `grid.nx * grid.ny` heights each (row-major in `y`), copied into the storage
    /// lent by [`crate::storage::Buffers::with_surfaces`]. From the next step on, every
    /// mobile particle that crosses one is put back inside the drift. Refused (and nothing
    /// changed) for a bad grid, heights that are not finite or cross, or too little storage.
    /// The surfaces do not enter `a(t)`, so the cached accelerations stay current.
    pub fn set_surfaces(
        &mut self,
        grid: SurfaceGrid,
        lower: &[f64],
        upper: &[f64],
    ) -> Result<(), WallError> {
        grid.validate()?;
        let n = grid.points();
        if lower.len() != n || upper.len() != n {
            return Err(WallError::Invalid {
                field: "surfaces.heights",
                allowed: "nx * ny heights for each surface",
            });
        }
        surfaces::check_heights(lower, upper)?;
        self.store.make_room_for_surfaces(2 * n);
        let b = self.store.buffers();
        if b.surfaces.len() < 2 * n {
            return Err(WallError::Invalid {
                field: "surfaces",
                allowed: "storage for two heights per grid point (Buffers::with_surfaces)",
            });
        }
        b.surfaces[..n].copy_from_slice(lower);
        b.surfaces[n..2 * n].copy_from_slice(upper);
        self.surfaces = Some(grid);
        Ok(())
    }

    /// Removes the reflecting surfaces.
    pub fn clear_surfaces(&mut self) {
        self.surfaces = None;
    }

    /// The reflecting surfaces, if set: their heights, normals and distances, as the step
    /// reflects with them.
    pub fn surfaces(&self) -> Option<Surfaces<'_>> {
        let grid = self.surfaces?;
        Surfaces::new(grid, self.store.view().surfaces).ok()
    }

    /// Sets the least pressure of immobile (boundary) particles: `Some(p)` raises every
    /// boundary particle's pressure \[10\] below `p` to `p` (with `p = 0`, a wall whose
    /// summed density \[9\] is low, at a dry wall or near the back of a thin layer, pushes
    /// but never pulls fluid in through the symmetric pressure term of \[8\]); `None` is
    /// the plain summation. A change makes the next step recompute `a(t)` first.
    pub fn set_boundary_pressure_floor(&mut self, floor: Option<f64>) -> Result<(), ConfigError> {
        let f = match floor {
            None => f64::NEG_INFINITY,
            Some(p) if p.is_finite() => p,
            Some(p) => {
                return Err(ConfigError::OutOfRange {
                    field: "boundary_pressure_floor",
                    value: p,
                    allowed: "a finite pressure",
                })
            }
        };
        if f.to_bits() != self.physics.boundary_floor.to_bits() {
            self.acc_state = AccState::Stale;
            self.fresh = false;
        }
        self.physics.boundary_floor = f;
        Ok(())
    }

    /// The least pressure of boundary particles, if set.
    pub fn boundary_pressure_floor(&self) -> Option<f64> {
        let f = self.physics.boundary_floor;
        (f > f64::NEG_INFINITY).then_some(f)
    }

    /// Mobile particles the reflecting surfaces put back in the last step.
    pub fn surface_bounces(&self) -> u64 {
        self.surface_bounces
    }

    /// Sets gravity (per unit mass).
    pub fn set_gravity(&mut self, g: DVec3) -> Result<(), ConfigError> {
        let mut c = self.config;
        c.gravity = g;
        c.validate()?;
        if g != self.config.gravity {
            self.acc_state = AccState::Stale;
        }
        self.config.gravity = g;
        self.physics.gravity = g;
        Ok(())
    }

    /// Sets the time step (finite, `> 0`, at most [`Config::max_dt`]).
    pub fn set_dt(&mut self, dt: f64) -> Result<(), ConfigError> {
        self.config.check_dt(dt)?;
        self.config.dt = dt;
        Ok(())
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Particle capacity.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Simulated time.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Sets the clock (a checkpoint's is restored with the rest by [`Self::restore`]).
    pub fn set_clock(&mut self, time: f64, steps: u64) -> Result<(), ConfigError> {
        check("time", time, true, "")?;
        self.time = time;
        self.steps = steps;
        Ok(())
    }

    /// Positions.
    pub fn positions(&self) -> &[DVec3] {
        &self.store.view().pos[..self.len]
    }

    /// Velocities.
    pub fn velocities(&self) -> &[DVec3] {
        &self.store.view().vel[..self.len]
    }

    /// The predicted velocities `v* = v(t) + Δt a(t)` of the last drift \[14\] (what the
    /// viscous term of the force evaluation reads; equal to the velocities after a
    /// re-evaluation). A decomposed run sends them with its ghosts ([`crate::halo`]).
    pub fn predicted_velocities(&self) -> &[DVec3] {
        &self.store.view().vel_pred[..self.len]
    }

    /// Accelerations `a(t)` at the last force evaluation (current after a step or
    /// [`Self::evaluate`]).
    pub fn accelerations(&self) -> &[DVec3] {
        &self.store.view().acc[..self.len]
    }

    /// Densities at the last force evaluation.
    pub fn densities(&self) -> &[f64] {
        &self.store.view().rho[..self.len]
    }

    /// Pressures at the last force evaluation.
    pub fn pressures(&self) -> &[f64] {
        &self.store.view().pres[..self.len]
    }

    /// Kind index of every particle.
    pub fn kind_indices(&self) -> &[u8] {
        &self.store.view().kind[..self.len]
    }

    /// Every particle's id: given in the order of adding (0, 1, 2, ...; wrapping after
    /// 2³² - 1) and kept while the particle moves in the arrays. Every grid rebuild (each
    /// step, and [`Self::evaluate`] after a change) sorts the particles
    /// by cell, so an index is good only until then; an id is good for the particle's life.
    pub fn ids(&self) -> &[u32] {
        &self.store.view().id[..self.len]
    }

    /// The index of the particle with id `id`, or `None` if no particle has it (the first
    /// such index if restored ids repeat). A linear scan over [`Self::ids`]: O(n) reads of
    /// a `u32`, no allocation. Like every index, it is good until the next grid rebuild
    /// (the next step): look it up again after stepping.
    pub fn index_of(&self, id: u32) -> Option<usize> {
        self.ids().iter().position(|&x| x == id)
    }

    /// The id the next added particle gets (restoring a checkpoint sets it back).
    pub fn next_id(&self) -> u32 {
        self.next_id
    }

    /// The accelerations the next step starts from, or `None` when it will compute them
    /// afresh (after a change of a viscous fluid's velocities, of gravity, kinds or walls).
    /// What a checkpoint saves so that a resumed run continues bitwise
    /// ([`Self::restore`]).
    pub fn accelerations_for_next_step(&self) -> Option<&[DVec3]> {
        (self.acc_state() != AccState::Stale).then(|| self.accelerations())
    }

    /// [`AccState`], with changed kinds or walls counted.
    fn acc_state(&self) -> AccState {
        if self.physics.kinds != self.acc_kinds || self.walls != self.acc_walls {
            AccState::Stale
        } else {
            self.acc_state
        }
    }

    /// Marks `a(t)` approximate after particles were added or removed.
    fn particles_changed(&mut self) {
        self.fresh = false;
        self.list_stale();
        if self.acc_state == AccState::Current {
            self.acc_state = AccState::Approximate;
        }
    }

    /// Marks `a(t)` stale after velocities changed, if it depends on them: only the viscous
    /// term \[8\] does, so inviscid kinds keep it.
    fn velocities_changed(&mut self) {
        let k = &self.physics.kinds;
        if (0..k.len()).any(|i| k.viscosity(i as u8) != 0.0) {
            self.acc_state = AccState::Stale;
        }
    }

    /// Adds a particle; a full buffer, a non-finite value, an unknown kind, a non-zero `z`
    /// in 2D or a position that cannot be wrapped into the box along a periodic axis
    /// ([`AddErrorKind::CannotWrap`]: checked after wrapping) hands it back. Returns its
    /// index.
    pub fn add_particle(&mut self, p: Particle) -> Result<usize, AddError> {
        let id = self.next_id;
        let mobile = self.physics.kinds.contains(p.kind) && self.physics.kinds.mobile(p.kind.0);
        let acc = if mobile {
            self.physics.gravity
        } else {
            DVec3::ZERO
        };
        let i = self.push(Moved {
            particle: p,
            vel_pred: p.vel,
            acc,
            id,
        })?;
        self.next_id = self.next_id.wrapping_add(1);
        Ok(i)
    }

    /// The checks and the write of [`Self::add_particle`] and [`Self::add_moved`].
    fn push(&mut self, m: Moved) -> Result<usize, AddError> {
        let p = m.particle;
        let reject = |kind| Err(AddError { kind, particle: p });
        if !self.physics.kinds.contains(p.kind) {
            return reject(AddErrorKind::UnknownKind);
        }
        if !(p.pos.is_finite() && p.vel.is_finite()) {
            return reject(AddErrorKind::NonFinite);
        }
        if self.config.dim == Dim::Two && (p.pos.z != 0.0 || p.vel.z != 0.0) {
            return reject(AddErrorKind::OutOfPlane);
        }
        let domain = &self.config.domain;
        let pos = domain.wrap(p.pos);
        // A huge finite coordinate overflows in the wrap (`l * floor((x - lo) / l)`) or
        // lands far from the box: what the wrap gives must lie in the box on periodic axes.
        let wrapped =
            (0..3).all(|a| !domain.periodic[a] || (domain.lo[a]..domain.hi[a]).contains(&pos[a]));
        if !wrapped {
            return reject(AddErrorKind::CannotWrap);
        }
        if self.len == self.capacity {
            return reject(AddErrorKind::Full);
        }
        let i = self.len;
        let b = &mut self.store.buffers();
        b.pos[i] = pos;
        b.vel[i] = p.vel;
        b.vel_pred[i] = m.vel_pred;
        b.acc[i] = m.acc;
        b.rho[i] = 0.0;
        b.pres[i] = 0.0;
        b.wall_d[i] = f64::INFINITY;
        b.kind[i] = p.kind.0;
        b.id[i] = m.id;
        // The fixed boundary densities stay good for a mobile newcomer (its share is 0).
        let mobile = self.physics.kinds.mobile(p.kind.0);
        match b.list_fixed.get_mut(i) {
            Some(f) if mobile => *f = 0.0,
            _ => self.lists.fixed_valid = false,
        }
        self.len += 1;
        self.particles_changed();
        Ok(i)
    }

    /// Sets one particle's velocity. Fails with [`ConfigError::NoSuchParticle`] for an index
    /// at or past [`Self::len`], [`ConfigError::NonFinite`] for a NaN or infinite component
    /// and [`ConfigError::OutOfPlane`] for a non-zero `z` in 2D.
    pub fn set_velocity(&mut self, i: usize, v: DVec3) -> Result<(), ConfigError> {
        if i >= self.len {
            return Err(ConfigError::NoSuchParticle {
                index: i,
                len: self.len,
            });
        }
        if !v.is_finite() {
            return Err(ConfigError::NonFinite { field: "velocity" });
        }
        if self.config.dim == Dim::Two && v.z != 0.0 {
            return Err(ConfigError::OutOfPlane { field: "velocity" });
        }
        self.store.buffers().vel[i] = v;
        self.velocities_changed();
        Ok(())
    }

    /// The velocities, writable between steps (thermostats, relaxation); read them with
    /// [`Self::velocities`]. With a viscous kind, borrowing them makes the next step recompute
    /// `a(t)` first (its viscous term depends on them). A non-finite value written here fails
    /// the next step.
    pub fn velocities_mut(&mut self) -> &mut [DVec3] {
        self.velocities_changed();
        let vel = self.store.buffers().vel;
        &mut vel[..self.len]
    }

    /// Multiplies every velocity by `factor` in `[0, 1]`: a dissipative relaxation step
    /// (between steps, for preparing equilibrium states). With a viscous kind (and a factor
    /// other than 1) the next step recomputes `a(t)` first, as after every change of
    /// velocities.
    pub fn damp_velocities(&mut self, factor: f64) -> Result<(), ConfigError> {
        check(
            "damping factor",
            factor,
            (0.0..=1.0).contains(&factor),
            "must be in [0, 1]",
        )?;
        if factor != 1.0 {
            for v in &mut self.store.buffers().vel[..self.len] {
                *v *= factor;
            }
            self.velocities_changed();
        }
        Ok(())
    }

    /// Keeps the particles for which `keep(index, particle)` is true, in their order; returns
    /// how many were removed.
    pub fn retain<F: FnMut(usize, &Particle) -> bool>(&mut self, mut keep: F) -> usize {
        let removed = self.compact(|i, p, _| keep(i, p));
        if removed > 0 {
            self.particles_changed();
        }
        removed
    }

    /// Keeps the particles for which `keep(index, particle, id)` is true, in their order.
    fn compact<F: FnMut(usize, &Particle, u32) -> bool>(&mut self, mut keep: F) -> usize {
        let b = &mut self.store.buffers();
        let kinds = &self.physics.kinds;
        let fixed = b.list_fixed.len() >= self.len;
        let mut w = 0;
        for r in 0..self.len {
            let p = Particle {
                pos: b.pos[r],
                vel: b.vel[r],
                kind: KindId(b.kind[r]),
            };
            if keep(r, &p, b.id[r]) {
                if w != r {
                    b.move_particle(r, w);
                    if fixed {
                        b.list_fixed[w] = b.list_fixed[r];
                    }
                }
                w += 1;
            } else if !kinds.mobile(p.kind.0) {
                // An immobile particle gone: its partners' fixed densities change.
                self.lists.fixed_valid = false;
            }
        }
        let removed = self.len - w;
        if removed > 0 {
            self.len = w;
            self.fresh = false;
            self.list_stale();
        }
        removed
    }

    /// Removes every particle.
    pub fn clear(&mut self) {
        self.len = 0;
        self.lists.fixed_valid = false;
        self.particles_changed();
    }

    /// A read-only grid view (valid after `ensure_fresh` or a step).
    pub(crate) fn grid_view(&self) -> GridView<'_> {
        let view = self.store.view();
        GridView {
            spec: self.built,
            cell_start: view.cell_start,
            cell_of: &view.cell_of[..self.len],
        }
    }

    /// The positions the grid's neighbour queries take ([`Self::grid_view`]): with a pair list
    /// in use, in its build's periodic images (`pairlist::in_build_images`), else
    /// [`Self::positions`].
    pub(crate) fn pair_positions(&self) -> &[DVec3] {
        let view = self.store.view();
        if self.lists.state == ListState::Valid
            && view.list_origin.len() >= self.capacity + self.len
        {
            &view.list_origin[self.capacity..self.capacity + self.len]
        } else {
            &view.pos[..self.len]
        }
    }

    /// Diagnostics that need no neighbour search: see [`diagnostics::Summary`].
    pub fn summary(&self) -> diagnostics::Summary {
        diagnostics::summary(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::AddErrorKind;
    use crate::exec::Serial;
    use crate::storage::{Buffers, FixedStorage};
    use crate::walls::NoSlipWall;

    fn box2() -> Config {
        Config::periodic_box(Dim::Two, DVec3::ZERO, DVec3::new(3.0, 3.0, 0.0))
    }

    #[test]
    fn index_of_finds_a_particle_by_id_after_the_cell_sort() {
        let mut store = FixedStorage::<64, 64>::new();
        let mut sim = Simulation::new(box2(), store.buffers()).unwrap();
        let k = sim.add_kind(Kind::fluid(1.0, 1.0)).unwrap();
        // Added from the last cell to the first, so the cell sort reverses them.
        let at = |id: u32| DVec3::new(2.9 - 0.3 * id as f64, 2.9 - 0.3 * id as f64, 0.0);
        for id in 0..8 {
            sim.add_particle(Particle::at_rest(at(id), k)).unwrap();
        }
        sim.set_dt(1e-6).unwrap();
        sim.step().unwrap();
        assert_ne!(
            sim.ids(),
            &[0, 1, 2, 3, 4, 5, 6, 7][..],
            "the sort moved them"
        );
        for id in 0..8 {
            let i = sim.index_of(id).expect("present");
            assert_eq!(sim.ids()[i], id);
            assert!((sim.positions()[i] - at(id)).length() < 1e-6);
        }
        assert_eq!(sim.index_of(8), None);
        sim.retain(|_, p| p.pos.x > 1.5);
        assert_eq!(sim.index_of(7), None);
        assert!(sim.index_of(0).is_some());
    }

    /// A 10 x 10 patch of liquid in `box2`, moving, stepped a few times: the state every
    /// mutation below starts from.
    fn moving_patch(store: &mut FixedStorage<128, 64>, viscosity: f64) -> Simulation<Buffers<'_>> {
        let mut sim = Simulation::new(box2(), store.buffers()).unwrap();
        let k = sim.add_kind(Kind::fluid(1.0, viscosity)).unwrap();
        sim.set_interaction(k, k, 0.01).unwrap();
        for i in 0..100 {
            let (a, b) = ((i % 10) as f64, (i / 10) as f64);
            let pos = DVec3::new(0.8 + 0.14 * a, 0.8 + 0.14 * b, 0.0);
            let vel = DVec3::new(0.01 * (b - 4.5), -0.01 * (a - 4.5), 0.0);
            sim.add_particle(Particle { pos, vel, kind: k }).unwrap();
        }
        sim.run(3).unwrap();
        sim
    }

    /// A simulation built from scratch in `from`'s state: its settings, kinds, walls and
    /// particles in its order, with their ids and its clock.
    fn rebuilt<'a>(
        from: &Simulation<Buffers<'_>>,
        store: &'a mut FixedStorage<128, 64>,
    ) -> Simulation<Buffers<'a>> {
        rebuilt_in(from, store.buffers())
    }

    /// As [`rebuilt`], in any storage.
    fn rebuilt_in<S: Storage, T: Storage>(from: &Simulation<S>, store: T) -> Simulation<T> {
        let mut sim = Simulation::new(*from.config(), store).unwrap();
        *sim.kinds_mut() = *from.kinds();
        *sim.walls_mut() = from.walls().clone();
        for i in 0..from.len() {
            sim.add_particle(Particle {
                pos: from.positions()[i],
                vel: from.velocities()[i],
                kind: KindId(from.kind_indices()[i]),
            })
            .unwrap();
        }
        sim.restore(&Restore {
            ids: from.ids(),
            next_id: from.next_id(),
            time: from.time(),
            steps: from.steps(),
            accelerations: None,
            pair_list: SavedPairList::Off,
        })
        .unwrap();
        sim
    }

    fn bits<S: Storage>(sim: &Simulation<S>) -> Vec<u64> {
        let v = sim
            .positions()
            .iter()
            .chain(sim.velocities())
            .chain(sim.accelerations());
        v.flat_map(|p| p.to_array()).map(f64::to_bits).collect()
    }

    type Mutation = fn(&mut Simulation<Buffers<'_>>);

    /// Every mutator of velocities, gravity, kinds and walls, each changing something.
    const MUTATIONS: [(&str, Mutation); 8] = [
        ("set_velocity", |s| {
            s.set_velocity(7, DVec3::new(0.05, 0.02, 0.0)).unwrap()
        }),
        ("velocities_mut", |s| s.velocities_mut()[3].x += 0.03),
        ("damp_velocities", |s| s.damp_velocities(0.5).unwrap()),
        ("set_gravity", |s| {
            s.set_gravity(DVec3::new(0.0, -0.002, 0.0)).unwrap()
        }),
        ("set_interaction", |s| {
            s.set_interaction(KindId(0), KindId(0), 0.012).unwrap()
        }),
        ("kinds_mut", |s| {
            s.kinds_mut().set(KindId(0), Kind::fluid(1.0, 0.3)).unwrap();
        }),
        ("walls_mut: a no-slip wall", |s| {
            let w = NoSlipWall {
                point: DVec3::new(0.0, 0.7, 0.0),
                normal: DVec3::Y,
            };
            s.walls_mut().add_no_slip(w).unwrap();
        }),
        ("walls_mut: beta_max", |s| {
            s.walls_mut().set_beta_max(2.0).unwrap()
        }),
    ];

    #[test]
    fn owned_lent_and_borrowed_storage_step_alike() {
        // Owned inline (moved into the simulation, and the simulation moved after), lent
        // buffers over a FixedStorage, and a &mut to owned storage: the same bits.
        let mut lent_store = FixedStorage::<128, 64>::new();
        let lent = moving_patch(&mut lent_store, 0.2);
        let mut owned = rebuilt_in(&lent, FixedStorage::<128, 64>::new());
        let mut outer = FixedStorage::<128, 64>::new();
        let mut by_ref = rebuilt_in(&lent, &mut outer);
        let mut words = vec![0u64; Buffers::words_for(128, 63).unwrap()];
        let mut in_words = rebuilt_in(&lent, Buffers::in_words(&mut words, 128, 63).unwrap());
        let mut store2 = FixedStorage::<128, 64>::new();
        let mut lent = rebuilt(&lent, &mut store2);
        let moved = {
            owned.run(2).unwrap();
            owned
        };
        let mut owned = moved;
        for sim in [
            &mut lent as &mut dyn Stepper,
            &mut owned,
            &mut by_ref,
            &mut in_words,
        ] {
            sim.go();
        }
        let b = bits(&lent);
        assert!(bits(&owned) == b && bits(&by_ref) == b && bits(&in_words) == b);
    }

    /// Steps a simulation of any storage (a test helper over the generic type).
    trait Stepper {
        fn go(&mut self);
    }

    impl<S: Storage> Stepper for Simulation<S> {
        fn go(&mut self) {
            // The owned one already took 2 of these 5 steps.
            while self.steps() < 8 {
                self.step().unwrap();
            }
        }
    }

    #[test]
    fn a_changed_simulation_steps_bitwise_like_one_built_in_the_changed_state() {
        for viscosity in [0.2, 0.0] {
            for (name, mutate) in MUTATIONS {
                let mut store = FixedStorage::<128, 64>::new();
                let mut changed = moving_patch(&mut store, viscosity);
                mutate(&mut changed);
                let mut store2 = FixedStorage::<128, 64>::new();
                let mut built = rebuilt(&changed, &mut store2);
                changed.run(4).unwrap();
                built.run(4).unwrap();
                assert!(
                    bits(&changed) == bits(&built),
                    "{name} (viscosity {viscosity}): the changed simulation stepped differently"
                );
            }
        }
    }

    #[test]
    fn reading_or_borrowing_without_a_change_keeps_the_accelerations() {
        let mut s1 = FixedStorage::<128, 64>::new();
        let mut s2 = FixedStorage::<128, 64>::new();
        let mut untouched = moving_patch(&mut s1, 0.2);
        let mut looked_at = moving_patch(&mut s2, 0.2);
        assert!(looked_at.accelerations_for_next_step().is_some());
        // Reads, and mutable borrows that change nothing.
        let _ = (
            looked_at.velocities()[0],
            looked_at.kinds().len(),
            looked_at.walls(),
        );
        let _ = looked_at.kinds_mut().len();
        let _ = looked_at.walls_mut().planes().len();
        looked_at.damp_velocities(1.0).unwrap();
        looked_at.set_gravity(DVec3::ZERO).unwrap();
        let _ = looked_at.summary();
        assert!(looked_at.accelerations_for_next_step().is_some());
        // The step's a(t+dt) used the predicted velocities: a recomputation now would differ.
        untouched.run(3).unwrap();
        looked_at.run(3).unwrap();
        assert!(bits(&untouched) == bits(&looked_at));
        // A change of a viscous fluid's velocities makes the next step recompute a(t).
        looked_at.velocities_mut()[0].x += 0.01;
        assert!(looked_at.accelerations_for_next_step().is_none());
        // Inviscid, a(t) does not depend on velocities and is kept.
        let mut s3 = FixedStorage::<128, 64>::new();
        let mut inviscid = moving_patch(&mut s3, 0.0);
        inviscid.velocities_mut()[0].x += 0.01;
        assert!(inviscid.accelerations_for_next_step().is_some());
    }

    #[test]
    fn evaluate_makes_the_accelerations_of_added_particles_exact() {
        let mut s1 = FixedStorage::<128, 64>::new();
        let mut s2 = FixedStorage::<128, 64>::new();
        let mut sim = moving_patch(&mut s1, 0.2);
        let k = KindId(0);
        sim.add_particle(Particle::at_rest(DVec3::new(2.3, 2.3, 0.0), k))
            .unwrap();
        // Kept (the new particle with gravity, here zero) for the next step ...
        assert_eq!(sim.accelerations_for_next_step().unwrap()[100], DVec3::ZERO);
        // ... and exact after evaluate, as in a simulation built in this state.
        sim.evaluate(&Serial);
        let mut built = rebuilt(&sim, &mut s2);
        built.evaluate(&Serial);
        assert!(bits(&sim) == bits(&built));
        let i = sim.index_of(100).unwrap();
        assert_ne!(sim.accelerations()[i], DVec3::ZERO);
        sim.run(2).unwrap();
        built.run(2).unwrap();
        assert!(bits(&sim) == bits(&built));
    }

    #[test]
    fn a_time_step_beyond_the_sound_limit_at_the_ideal_gas_speed_is_refused() {
        let mut c = box2();
        let limit = c.max_dt();
        assert_eq!(limit, 0.25 * c.h / libm::sqrt(c.eos.kt));
        // Nothing slower than sqrt(kT): the limit of any state is at most this one.
        for dt in [1e300, limit * (1.0 + 1e-12), 2.0 * limit] {
            c.dt = dt;
            assert_eq!(
                c.validate(),
                Err(ConfigError::TimeStepTooLarge { dt, limit })
            );
        }
        let msg = format!("{}", ConfigError::TimeStepTooLarge { dt: 1e300, limit });
        assert!(
            msg.starts_with(&format!("dt = 1e300 is above {limit},")),
            "{msg}"
        );
        c.dt = limit;
        let mut store = FixedStorage::<64, 64>::new();
        let mut sim = Simulation::new(c, store.buffers()).unwrap();
        assert_eq!(
            sim.set_dt(1e300),
            Err(ConfigError::TimeStepTooLarge { dt: 1e300, limit })
        );
        assert_eq!(sim.config().dt, limit);
        assert!(sim.set_dt(0.0).is_err() && sim.set_dt(f64::NAN).is_err());
        sim.set_dt(0.5 * limit).unwrap();
        assert_eq!(sim.config().dt, 0.5 * limit);
        // The state's own sound limit (Morris) is never looser than the bound.
        let k = sim.add_kind(Kind::fluid(1.0, 1.0)).unwrap();
        for i in 0..20 {
            let x = 0.5 + 0.1 * i as f64;
            sim.add_particle(Particle::at_rest(DVec3::new(x, 1.5, 0.0), k))
                .unwrap();
        }
        sim.step().unwrap();
        assert!(sim.stable_dt().sound <= limit);
    }

    #[test]
    fn precise_errors() {
        let mut store = FixedStorage::<64, 64>::new();
        let mut sim = Simulation::new(box2(), store.buffers()).unwrap();
        let k = sim.add_kind(Kind::fluid(1.0, 1.0)).unwrap();
        sim.add_particle(Particle::at_rest(DVec3::new(1.0, 1.0, 0.0), k))
            .unwrap();
        assert_eq!(
            sim.set_velocity(1, DVec3::ZERO),
            Err(ConfigError::NoSuchParticle { index: 1, len: 1 })
        );
        assert_eq!(
            sim.set_velocity(0, DVec3::Z),
            Err(ConfigError::OutOfPlane { field: "velocity" })
        );
        assert_eq!(
            sim.set_velocity(0, DVec3::new(f64::NAN, 0.0, 0.0)),
            Err(ConfigError::NonFinite { field: "velocity" })
        );
        let saved = Restore {
            ids: &[7],
            next_id: 8,
            time: 1.5,
            steps: 3,
            accelerations: Some(&[DVec3::X]),
            pair_list: SavedPairList::Off,
        };
        for got in [0, 2] {
            let acc = vec![DVec3::ZERO; got];
            let ids = vec![0; got];
            let origin = vec![DVec3::ONE; got];
            for (what, bad) in [
                (
                    "accelerations",
                    Restore {
                        accelerations: Some(&acc),
                        ..saved
                    },
                ),
                ("ids", Restore { ids: &ids, ..saved }),
                (
                    "pair list origin",
                    Restore {
                        pair_list: SavedPairList::Skin {
                            skin: 0.1,
                            origin: Some(&origin),
                        },
                        ..saved
                    },
                ),
            ] {
                let e = sim.restore(&bad).unwrap_err();
                assert_eq!(
                    e,
                    ConfigError::LengthMismatch {
                        what,
                        expected: 1,
                        got
                    }
                );
                assert!(e.to_string().contains(what), "{e}");
            }
        }
        let nan = [DVec3::new(f64::NAN, 0.0, 0.0)];
        for (field, bad) in [
            (
                "time",
                Restore {
                    time: f64::INFINITY,
                    ..saved
                },
            ),
            (
                "accelerations",
                Restore {
                    accelerations: Some(&nan),
                    ..saved
                },
            ),
            (
                "pair list origin",
                Restore {
                    pair_list: SavedPairList::Skin {
                        skin: 0.1,
                        origin: Some(&nan),
                    },
                    ..saved
                },
            ),
        ] {
            assert_eq!(sim.restore(&bad), Err(ConfigError::NonFinite { field }));
        }
        for skin in [0.0, -1.0, f64::NAN] {
            let bad = Restore {
                pair_list: SavedPairList::Skin { skin, origin: None },
                ..saved
            };
            let e = sim.restore(&bad).unwrap_err();
            assert!(e.to_string().contains("skin"), "{e}");
        }
        // No pair-list storage lent: refused by name, before anything changed.
        let bad = Restore {
            pair_list: SavedPairList::Skin {
                skin: 0.1,
                origin: None,
            },
            ..saved
        };
        assert!(matches!(
            sim.restore(&bad),
            Err(ConfigError::BufferTooSmall {
                buffer: "pair list origin",
                ..
            })
        ));
        assert_eq!(
            (sim.ids(), sim.next_id(), sim.time(), sim.steps()),
            (&[0][..], 1, 0.0, 0)
        );
        sim.restore(&saved).unwrap();
        assert_eq!(
            (sim.ids(), sim.next_id(), sim.time(), sim.steps()),
            (&[7][..], 8, 1.5, 3)
        );
        assert_eq!(sim.accelerations_for_next_step(), Some(&[DVec3::X][..]));
    }

    #[test]
    fn a_coordinate_that_cannot_be_wrapped_is_rejected() {
        let mut store = FixedStorage::<64, 64>::new();
        let mut sim = Simulation::new(box2(), store.buffers()).unwrap();
        let k = sim.add_kind(Kind::fluid(1.0, 1.0)).unwrap();
        // The case: -f64::MAX on a periodic axis overflowed to +inf in the wrap.
        for pos in [
            DVec3::new(-f64::MAX, 1.0, 0.0),
            DVec3::new(1.0, -f64::MAX, 0.0),
        ] {
            let e = sim.add_particle(Particle::at_rest(pos, k)).unwrap_err();
            assert_eq!(e.kind, AddErrorKind::CannotWrap, "{pos}");
            assert_eq!(e.particle.pos, pos);
        }
        assert!(sim.is_empty());
        // Other huge values either fail the same way or land in the box (never outside,
        // never infinite).
        for x in [f64::MAX, 1e300, -1e300, 1e200, -7e250, f64::MAX / 3.0] {
            for pos in [DVec3::new(x, 1.0, 0.0), DVec3::new(1.0, x, 0.0)] {
                match sim.add_particle(Particle::at_rest(pos, k)) {
                    Ok(i) => {
                        let p = sim.positions()[i];
                        assert!((0.0..3.0).contains(&p.x) && (0.0..3.0).contains(&p.y));
                    }
                    Err(e) => assert_eq!(e.kind, AddErrorKind::CannotWrap, "{pos}"),
                }
            }
        }
        sim.clear();
        assert!(sim.is_empty());
        // A far but wrappable coordinate is wrapped into the box.
        let i = sim
            .add_particle(Particle::at_rest(DVec3::new(-299.5, 1.0, 0.0), k))
            .unwrap();
        assert!((sim.positions()[i].x - 0.5).abs() < 1e-9);
        sim.step().unwrap();
        assert!(sim.positions()[0].is_finite());
    }
}
