//! The paper's fracture invasion experiment (MODEL.md, experiment 3; Tartakovsky & Meakin
//! 2005, "Flow in Fracture Apertures" and Figs. 8-11), as a [`Protocol`] of the one run
//! driver ([`crate::run::drive`]). The set-up is [`InvasionConfig`] (`[invasion]` of a
//! scenario file: the fill, the fracture, the fluids, the pool and sink regions); the
//! experiment is a list of phases ([`crate::experiment::PhaseSpec`], `[[phases]]` of the
//! file, or [`crate::experiment::expand`] of the `[invasion]` keys: *relax* and *invade*),
//! each with its operators ([`crate::ops`]: damping, the surfaces' bounces, the outflow sink,
//! leak removal, the constant-head pool, the books) and observers ([`crate::observe`]:
//! `invasion.csv`, `diagnostics.csv`, the pictures, the VTU snapshots, the figures), which
//! this protocol walks. Checkpoints hold the phase, the particles and every piece's named
//! state, so a run stopped at any step and resumed ends bitwise equal to one never stopped.
//!
//! **Procedure** (the paper's, in order):
//!
//! 1. *Fill and relax.* A periodic box is filled with particles at uniformly random, seeded
//!    positions at the liquid number density (38 per unit volume for the fracture set,
//!    MODEL.md "The paper's parameter sets") and relaxed without gravity: velocity Verlet
//!    \[14\]-\[15\] with the forces \[8\], \[11\]-\[12\], and after every step all velocities are
//!    multiplied by a damping factor, until the liquid is uniform. With `relax_block` (the
//!    built-ins: 4) the periodic box is a block of about that edge (`fill_block`: each side of
//!    the fracture's box cut into equal parts) relaxed for `relax_steps` (the built-ins: 1000
//!    at damping 0.98) and then copied over the box `[0, lx) x [0, ly) x [0, thickness)`;
//!    without it the whole box is filled and relaxed. The block costs a few thousand particles
//!    per step, so it can be relaxed to a liquid: the SPH density's spread (rms over mean,
//!    `InvasionReport::fill_spread`) is 0.2% after 1000 steps of the block, against 4.2% for
//!    the whole box filled at random and relaxed 60 steps (the small scale's old setting;
//!    200 steps at the paper's scale moved the particles little more, the damping of 0.9 per
//!    step stopping them within a few steps). The walls are then frozen from a relaxed liquid
//!    at its density, as the paper's procedure says, not from a barely moved random packing.
//! 2. *Impose the fracture.* Particles on the solid side within `wall_layer` (one kernel range
//!    `3h = 1`) of a wall are frozen as boundary particles (immobile, in the density sum \[9\]
//!    and in \[8\] and \[12\]). The distance is the true distance to the wall surface, sampled
//!    laterally ([`crate::fracture::aperture::Fracture::solid_distance`]), not the vertical
//!    one, so steep walls keep a full layer. All other particles are removed except those in the open aperture with
//!    `x < pool_length`: the fluid pool at the inlet. (The paper keeps "particles with x
//!    coordinate less than unity"; particles deep inside the solid at `x < 1` would have
//!    nothing to hold them, so only the pool inside the aperture is kept.)
//! 3. *Invade.* Gravity `g` along `+x` drives the flow; the `x` axis is not periodic, `y` is.
//!    A bounce-back plane at `x = 0` keeps particles from leaving against the flow.
//!    **Walls that hold** (`docs/MODEL.md`, "Bounce-back at the fracture surfaces"): the
//!    fracture's two surfaces are the core's reflecting height fields
//!    ([`Simulation::set_surfaces`]; `bounce`, `bounce_depth`), applied inside every step to
//!    every fluid particle that gets through the boundary particles, and the boundary
//!    particles' pressures are floored at 0 (`wall_pressure`), so a wall of half a support
//!    never pulls fluid in. Without them (`bounce = "none"`, `wall_pressure = "summation"`)
//!    the wetting fluid, drawn in by `s_wb = 2 s_ww`, seeps into the random layer and through
//!    it; `docs/PAPER.md` measures both.
//!    **Constant head:** after every `operate_every` steps the number of fluid particles in
//!    the pool (`x < pool_length`, open aperture) is restored to its initial value: missing
//!    particles are added at seeded random positions in the pool's open space (the best of a
//!    few random candidates, the one farthest from its nearest fluid neighbour, so no two
//!    particles land on top of each other), moving with the pool's mean velocity; surplus
//!    particles, chosen at random, are removed. **Outflow:** the last `outflow_length` of the
//!    fracture (`x >= lx - outflow_length`) is a sink: fluid particles that reach it are
//!    removed and counted. The walls continue through the sink, so the fluid leaves as it
//!    would into a longer fracture, with no wall or plate at the outlet. **Leaks:** a fluid
//!    particle beyond the back of the wall layer (by the same normal distance the layer is
//!    built with) is removed and counted as leaked; with the reflecting surfaces none is.
//!
//! **Measures** (written to `invasion.csv`, one row every `record_every` steps):
//!
//! * *saturation*: fluid particles in the fracture between the pool and the sink divided by
//!   the liquid density times the open volume there (`n / (ρ₀ V)`);
//! * *front*: the fracture is cut into bins of `bin` along `x` and, across `y`, into columns
//!   of width 1 (or one column if narrower). A bin's fill is its particle count over the
//!   count of a full bin (the pool's measured density times the bin's open volume). A
//!   column's front is `pool_length + Σ min(fill, 1) · bin` over the bins from the inlet up to
//!   the first nearly empty one (fill < 0.1): a filled length that ignores stray vapour
//!   particles ahead. *Leading* is the largest column front, *mean* their mean;
//! * *front curvature* across the aperture: the same filled length computed separately for
//!   particles at mid-aperture (`0.3 < ζ < 0.7`, `ζ = (z - lower)/(upper - lower)`) and next
//!   to the walls (`ζ < 0.2` or `ζ > 0.8`), each normalised by its own density in the pool
//!   (non-wetting fluid is depleted next to the walls, wetting fluid enriched). `curvature =
//!   front_mid - front_wall`: positive for a front convex in the flow direction (middle
//!   ahead, non-wetting), negative for a concave one (fluid creeping ahead along the walls,
//!   wetting); *curvature_sections* is the same difference taken in each column across `y`
//!   (its own mid-aperture and near-wall filled lengths against its open volume) and averaged
//!   over the columns whose front is more than a bin past the pool: a front that is concave
//!   in every X-Z section but lies at different depths in different columns reads the same
//!   sign either way, except where a band's fill is capped or breaks off;
//! * *in_walls*, *leaked*, *bounced*, *in_layer*: invading fluid particles inside the solid
//!   now (beyond the reflecting surfaces, or the fracture's without them), removed beyond a
//!   wall layer so far, bounces at the reflecting surfaces so far, and fluid among the
//!   boundary particles now (beyond the fracture surfaces; 0 with `bounce_depth = 0`).
//!
//! **Two fluids.** With a [`Resident`] fluid, the open aperture beyond the pool starts full of
//! a second fluid kind (with its own strengths and `s` against the invader) and the
//! invader displaces it; saturation and fronts refer to the invader.
//!
//! **Faults.** Besides the driver's checks after every step (non-finite values, a particle
//! escaped from the box, a density past the EOS limit), the `balance` operator
//! ([`crate::ops::balance`]) checks the books after the others: the mobile particles must
//! equal those at the start of the invasion plus the inflow, minus the outflow and the leaks
//! (a mass balance that no correct step can break), and no step may remove more particles
//! than a slab one kernel range thick across the whole box holds (by Morris's limits no
//! particle moves that far in a stable step). A time step beyond Morris's limits at the fill
//! density is refused before anything runs ([`InvasionConfig::stable_dt`]; each phase's
//! `dt` of a `[[phases]]` list too).
//!
//! **On ranks** (a decomposed run: [`crate::run::run_on`], `meniscus run` under `mpirun`;
//! [`crate::decomp`]). Both phases are cut into bricks in the `x`-`y` plane, and the run
//! ends in the same bits for every rank count (1, 2 and 4 tested, and resumed across rank
//! counts): every rank holds the same random generator and books, so `save()` is the same
//! on all, and every decision that spans particles is the whole set's, taken through the
//! [`Engine`]:
//!
//! * *leaving the relaxation*: the relaxed fill is gathered in id order on every rank
//!   ([`Engine::gather_particles`]); its density statistics and the copies over the box are
//!   taken from that list, and every rank builds the same invasion state, which the driver
//!   splits among the bricks;
//! * *sink, leaks*: each particle's own decision, taken by the rank that owns it; the counts
//!   are summed. The reflecting surfaces act inside each rank's step, particle by particle,
//!   and their bounces are summed after every step;
//! * *constant head*: the pool's count is summed; when it is off its target the pool is
//!   gathered from every rank in id order, and the surplus to remove or the new positions
//!   are drawn from the protocol's generator identically on every rank. Each rank removes
//!   the chosen ids it holds; new particles get global ids from the whole set's next id
//!   (the largest `next_id` over the ranks, [`Engine::max_u64`]), and only the rank whose
//!   brick holds a new particle adds it ([`Engine::owns`]);
//! * *books and records*: the mass balance, the removal bound and every column of
//!   `invasion.csv` come from counts summed over the ranks (the fronts from
//!   [`Fronts::counts`], integers, so the sums are exact and the file is byte for byte that
//!   of one process);
//! * *files*: `aperture.png`, `invasion.csv`, the pictures (drawn from the whole set in id
//!   order), `NAME.pvd` and `figure.png` are written by rank 0; a snapshot is one
//!   `snapshots/NAME_STEP_rK.vtu` piece per rank and rank 0's `snapshots/NAME_STEP.pvtu`,
//!   which the `.pvd` lists (a one-process run writes `snapshots/NAME_STEP.vtu`), as for
//!   every run ([`crate::output`]).
//!
//! The operators take the same path in one process (the pool in id order, the draws from
//! it), so one process and any rank count agree; only
//! `diagnostics.csv`'s energies and momenta, summed in rank order, may differ in the last
//! bits.

mod config;
mod fronts;
mod protocol;
mod saved;
mod setup;

pub use config::{
    spread_pictures, BounceRule, InvasionConfig, InvasionError, Resident, WallPressure,
    Wettability, H,
};
pub use fronts::{Fronts, Record, FLUID, RESIDENT, WALL};
pub use protocol::Invasion;

use crate::error::{CheckpointError, Fault, HostError};
use crate::experiment::state;
use crate::experiment::until::Settling;
use crate::experiment::{self, Leave, ObserverSpec, PhaseSpec, Setup, Site};
use crate::observe::{Observer, Seen, When};
use crate::ops::{Operator, Tally};
use crate::output::Outputs;
use crate::rng::SplitMix64;
use crate::run::engine::Engine;
use crate::run::state::State;
use crate::run::{Next, Protocol, RunOptions, RunReport};
use crate::scenario::check::{OutputPlan, WallDef};
use crate::scenario::InvasionScenario;
use meniscus_core::domain::{Dim, Domain};
use meniscus_core::kinds::{Kind, KindTable};
use meniscus_core::params;
use meniscus_core::placement::uniform;
use meniscus_core::storage::Buffers;
use meniscus_core::walls::Plane;
use meniscus_core::{Config, DVec3, Simulation};
use std::path::Path;
use std::time::Instant;

/// What a run reports.
#[derive(Clone, Debug, PartialEq)]
pub struct InvasionReport {
    /// The records of this invocation (a resumed run: those after its checkpoint).
    pub records: Vec<Record>,
    /// Particles of the random fill.
    pub filled: usize,
    /// Boundary particles.
    pub boundary: usize,
    /// Pool particles (the constant head).
    pub pool: usize,
    /// Most particles at once during the invasion.
    pub max_particles: usize,
    /// Wall time of the relaxation in this invocation, seconds.
    pub relax_seconds: f64,
    /// The relaxed fill's (or block's) density spread, rms over mean, when this invocation
    /// relaxed it (0 for a run resumed in the invasion): how uniform the liquid is that the
    /// walls are frozen from (a random fill relaxed a few steps: 3-4%).
    pub fill_spread: f64,
    /// Wall time of the invasion in this invocation, seconds.
    pub invade_seconds: f64,
}

impl InvasionReport {
    /// The last record.
    pub fn last(&self) -> Option<&Record> {
        self.records.last()
    }
}

/// The core settings of the fracture's phases: the slab `lx x ly x thickness`, periodic
/// along `y` (and along `x` with `periodic_x`), the fracture set's EOS, gravity `g` along `+x`.
fn run_config(c: &InvasionConfig) -> Config {
    Config {
        dim: Dim::Three,
        domain: Domain {
            lo: DVec3::ZERO,
            hi: DVec3::new(c.fracture.lx, c.fracture.ly, c.fracture.thickness),
            periodic: [c.periodic_x, true, false],
        },
        h: H,
        eos: params::FRACTURE.eos(Default::default()),
        gravity: DVec3::new(c.g, 0.0, 0.0),
        dt: c.dt,
    }
}

impl InvasionScenario {
    /// The scenario's phases: its `[[phases]]`, or those its `[invasion]` keys expand to
    /// ([`experiment::expand`]).
    pub fn phases(&self) -> Vec<PhaseSpec> {
        self.phases
            .clone()
            .unwrap_or_else(|| experiment::expand(&self.invasion))
    }

    /// The scenario with its phases written out (`meniscus scenario NAME --expanded`): the
    /// same experiment, bit for bit.
    pub fn expanded(&self) -> InvasionScenario {
        InvasionScenario {
            phases: Some(self.phases()),
            ..self.clone()
        }
    }
}

/// Runs the invasion of `s` through the driver and returns the driver's report and the
/// invasion's own.
pub fn run(
    s: InvasionScenario,
    opts: &RunOptions<'_>,
) -> Result<(RunReport, InvasionReport), HostError> {
    let mut p = Invasion::new(s)?;
    let r = crate::run::drive(&mut p, None, opts)?;
    Ok((r, p.report()))
}
