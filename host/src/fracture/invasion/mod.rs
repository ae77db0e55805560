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
mod saved;
mod setup;

pub use config::{
    BounceRule, InvasionConfig, InvasionError, Resident, WallPressure, Wettability, H,
};
pub use fronts::{Fronts, Record, FLUID, RESIDENT, WALL};

use crate::error::{CheckpointError, Fault, HostError};
use crate::experiment::state;
use crate::experiment::{self, Leave, ObserverSpec, PhaseSpec, Setup, Site};
use crate::observe::{Observer, Seen};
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

/// The version of the protocol's own named state (`setup`, `clock`).
const STATE_VERSION: u32 = 1;

/// The fracture invasion experiment as a driver protocol: the set-up (fill, relax, impose
/// the fracture) and the phases' operators and observers.
#[derive(Debug)]
pub struct Invasion {
    s: InvasionScenario,
    site: Site,
    /// The reflecting surfaces' heights, lower and upper: the fracture's surfaces moved
    /// `bounce_depth` into the solid along their normals.
    reflect: (Vec<f64>, Vec<f64>),
    walls: Vec<WallDef>,
    phases: Vec<PhaseSpec>,
    /// The phase that imposes the fracture on leaving it.
    imposes: usize,
    ops: Vec<Vec<Box<dyn Operator>>>,
    obs: Vec<Vec<Box<dyn Observer>>>,
    /// The fill's random generator.
    rng: SplitMix64,
    setup: Setup,
    /// The step the current phase started at (a phase that continues the previous one's
    /// particles starts at its step count).
    start: u64,
    /// The phase whose observers have their files open in this invocation.
    opened: Option<usize>,
    /// A resumed run's checkpoint: its phase and step (the tables are cut back to it).
    cut: Option<(usize, u64)>,
    records: Vec<Record>,
    started: Instant,
    relax_seconds: f64,
    fill_spread: f64,
    invade_started: Option<Instant>,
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

impl Invasion {
    /// The protocol of a checked invasion scenario (the fracture is built here).
    pub fn new(s: InvasionScenario) -> Result<Self, HostError> {
        let f = s.validate()?;
        let c = s.invasion.clone();
        let sink = c.fracture.lx - c.outflow_length;
        let fronts = Fronts::new(&f, c.pool_length, sink, c.bin);
        let open_volume = f.volume_between(c.pool_length, sink);
        let reflect = (
            f.lower.moved_along_normal(-c.bounce_depth),
            f.upper.moved_along_normal(c.bounce_depth),
        );
        let phases = s.phases();
        let imposes = phases
            .iter()
            .position(|p| p.leave == Leave::ImposeFracture)
            .unwrap_or(0);
        let site = Site {
            c,
            f,
            fronts,
            open_volume,
            sink,
        };
        let title = format!(
            "{}: s_ff = {}, s_fb = {}, g = {}",
            s.name, site.c.fluid.fluid, site.c.fluid.boundary, site.c.g
        );
        let pictured = phases.iter().any(|p| {
            p.observers.iter().any(|o| match o {
                ObserverSpec::Pictures { steps } => steps.iter().any(|&k| k <= p.steps),
                _ => false,
            })
        });
        let ops = phases
            .iter()
            .map(|p| experiment::operators(p, &site))
            .collect();
        let obs = phases
            .iter()
            .map(|p| experiment::observers(p, &title, pictured))
            .collect();
        Ok(Invasion {
            reflect,
            rng: SplitMix64::new(site.c.seed),
            walls: if site.c.periodic_x {
                Vec::new()
            } else {
                vec![WallDef::Plane {
                    plane: Plane::new(DVec3::ZERO, DVec3::X),
                    until: None,
                }]
            },
            site,
            phases,
            imposes,
            ops,
            obs,
            s,
            setup: Setup::default(),
            start: 0,
            opened: None,
            cut: None,
            records: Vec::new(),
            started: Instant::now(),
            relax_seconds: 0.0,
            fill_spread: 0.0,
            invade_started: None,
        })
    }

    fn c(&self) -> &InvasionConfig {
        &self.site.c
    }

    /// Whether the fracture is imposed in `phase` (a phase after the one that imposes it).
    fn imposed(&self, phase: usize) -> bool {
        phase > self.imposes
    }

    /// The title of the run's figure: name, fluid strengths and gravity.
    pub fn title(&self) -> String {
        let c = self.c();
        format!(
            "{}: s_ff = {}, s_fb = {}, g = {}",
            self.s.name, c.fluid.fluid, c.fluid.boundary, c.g
        )
    }

    /// The operators' counters so far, over every phase (a phase's operators count from
    /// zero, so those of phases not yet run add nothing).
    fn tally(&self) -> Tally {
        let mut t = Tally::default();
        for o in self.ops.iter().flatten() {
            o.count(&mut t);
        }
        t
    }

    /// The most particles at once that the books saw.
    fn max_particles(&self) -> u64 {
        self.tally().max_particles.max(self.setup.particles)
    }

    /// What the run did, for this invocation.
    pub fn report(&self) -> InvasionReport {
        InvasionReport {
            records: self.records.clone(),
            filled: self.setup.filled as usize,
            boundary: self.setup.boundary as usize,
            pool: self.setup.pool as usize,
            max_particles: self.max_particles() as usize,
            relax_seconds: self.relax_seconds,
            fill_spread: self.fill_spread,
            invade_seconds: self
                .invade_started
                .map_or(0.0, |t| t.elapsed().as_secs_f64()),
        }
    }

    /// Opens the observers' files of `phase` once in this invocation (a resumed run's cut
    /// back to its checkpoint).
    fn open(&mut self, phase: usize, out: &mut Outputs) -> Result<(), HostError> {
        if self.opened == Some(phase) {
            return Ok(());
        }
        let cut = self.cut.filter(|&(p, _)| p == phase).map(|(_, s)| s);
        for o in &mut self.obs[phase] {
            o.open(out, cut)?;
        }
        self.opened = Some(phase);
        Ok(())
    }

    /// The observers of `phase` that fire at this step (a collective call).
    fn fire(
        &mut self,
        phase: usize,
        sim: &Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        out: &mut Outputs,
    ) -> Result<(), HostError> {
        self.open(phase, out)?;
        let (step, last) = (sim.steps() - self.start, self.phases[phase].steps);
        let mut seen = Seen {
            site: &self.site,
            tally: Tally::default(),
            records: &mut self.records,
        };
        for o in self.ops.iter().flatten() {
            o.count(&mut seen.tally);
        }
        for o in &mut self.obs[phase] {
            if o.when().fires(step, last) {
                o.observe(sim, eng, out, &mut seen)?;
            }
        }
        Ok(())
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

impl Protocol for Invasion {
    fn name(&self) -> &str {
        &self.s.name
    }

    fn scenario_toml(&self) -> String {
        self.s.to_toml()
    }

    fn phases(&self) -> Vec<String> {
        self.phases.iter().map(|p| p.name.clone()).collect()
    }

    fn kind_names(&self, phase: usize) -> Vec<String> {
        let mut names = vec!["fluid".to_string()];
        if self.imposed(phase) {
            names.push("wall".to_string());
            if self.c().resident.is_some() {
                names.push("resident".to_string());
            }
        }
        names
    }

    fn output_plan(&self) -> OutputPlan {
        OutputPlan {
            snapshot_every: u64::MAX,
            diagnostics_every: self.c().record_every,
            checkpoint_every: self.c().checkpoint_every,
            vtu: true,
            png: false,
            png_width: 0,
            view: 1,
            shape_every: 0,
            shape_density: None,
        }
    }

    fn initial(&mut self) -> Result<State, HostError> {
        let c = self.site.c.clone();
        // The whole box, or the block that will be copied over it.
        let (edges, _) = c.fill_block();
        let hi = DVec3::from_array(edges);
        let mut config = Config::periodic_box(Dim::Three, DVec3::ZERO, hi);
        config.domain.periodic = [true, true, true];
        config.dt = self.phases[0].dt;
        let spec = config
            .validate()
            .map_err(|e| HostError::Core(format!("the relaxation box: {e}")))?;
        let n = (c.density * edges[0] * edges[1] * edges[2]).round() as usize;
        let rng = &mut self.rng;
        let mut pos: Vec<DVec3> = (0..n)
            .map(|_| DVec3::new(uniform(rng), uniform(rng), uniform(rng)) * hi)
            .collect();
        // In the grid's cell order: neighbours then sit close in memory (a random order makes
        // large fills several times slower through cache misses). The fill stays uniform.
        pos.sort_by_key(|&p| spec.cell_of(p));
        let mut kinds = KindTable::new();
        let core = |e: &dyn std::fmt::Display| HostError::Core(format!("the fill's kind: {e}"));
        let fluid = kinds
            .add(Kind::fluid(1.0, c.viscosity))
            .map_err(|e| core(&e))?;
        kinds
            .set_interaction(fluid, fluid, c.fluid.fluid)
            .map_err(|e| core(&e))?;
        Ok(State {
            config,
            kinds,
            walls: Vec::new(),
            beta_max: 1.5,
            vel: vec![DVec3::ZERO; n],
            acc: None,
            kind: vec![fluid.0; n],
            id: (0..n as u32).collect(),
            next_id: n as u32,
            pos,
            time: 0.0,
            steps: 0,
            skin: 0.0,
            list_origin: None,
            lists_overflowed: false,
        })
    }

    fn spare(&self, phase: usize, state: &State) -> usize {
        if !self.imposed(phase) {
            return 0;
        }
        let (c, f, b) = (self.c(), &self.site.f, &self.setup);
        // Room for the pool's fluid filling the whole open fracture, with a margin.
        let capacity = b.boundary as usize
            + ((self.site.open_volume + f.volume_between(0.0, c.pool_length)) * c.density * 1.6)
                as usize
            + 1024
            + if c.resident.is_some() {
                (b.mobile0 - b.pool) as usize
            } else {
                0
            };
        capacity.saturating_sub(state.len())
    }

    fn walls(&self, phase: usize) -> (&[WallDef], f64) {
        if self.imposed(phase) {
            (&self.walls, 1.5)
        } else {
            (&[], 1.5)
        }
    }

    fn enter(
        &mut self,
        phase: usize,
        sim: &mut Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        out: &mut Outputs,
    ) -> Result<(), HostError> {
        self.start = sim.steps();
        let dt = self.phases[phase].dt;
        if sim.config().dt != dt {
            sim.set_dt(dt).map_err(|e| {
                HostError::Core(format!("phase `{}`: {e}", self.phases[phase].name))
            })?;
        }
        for o in &mut self.ops[phase] {
            o.begin(&self.setup);
        }
        // A phase that continues the previous one's particles starts from the state its last
        // step was observed in: its observers first fire after its first step.
        if phase > 0 && self.phases[phase - 1].leave == Leave::Continue {
            return self.open(phase, out);
        }
        let last = self.phases[phase].steps;
        let evaluate = self.obs[phase]
            .iter()
            .any(|o| o.when().fires(0, last) && o.needs_densities());
        if evaluate {
            eng.evaluate(sim)?;
        }
        self.fire(phase, sim, eng, out)
    }

    fn done(&self, phase: usize, sim: &Simulation<Buffers<'_>>) -> bool {
        sim.steps() - self.start >= self.phases[phase].steps
    }

    fn fraction(&self, phase: usize, sim: &Simulation<Buffers<'_>>) -> f64 {
        (sim.steps() - self.start) as f64 / self.phases[phase].steps.max(1) as f64
    }

    fn after_step(
        &mut self,
        phase: usize,
        sim: &mut Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
    ) -> Result<(), Fault> {
        if self.imposed(phase) && self.invade_started.is_none() {
            self.invade_started = Some(Instant::now());
        }
        let step = sim.steps() - self.start;
        let mut removed = 0;
        // A rank's own failure waits until every operator's collective calls are done.
        let mut mine: Option<Fault> = None;
        for k in 0..self.ops[phase].len() {
            if !step.is_multiple_of(self.ops[phase][k].every()) {
                continue;
            }
            let mut t = self.tally();
            t.removed = removed;
            let acted = self.ops[phase][k].apply(sim, eng, &self.site, &mut t);
            removed = t.removed;
            match acted {
                Ok(None) => {}
                Ok(Some(f)) => {
                    mine.get_or_insert(f);
                }
                Err(f) => return Err(mine.unwrap_or(f)),
            }
        }
        match mine {
            Some(f) => Err(f),
            None => Ok(()),
        }
    }

    fn observe(
        &mut self,
        phase: usize,
        sim: &Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        out: &mut Outputs,
    ) -> Result<(), HostError> {
        self.fire(phase, sim, eng, out)
    }

    fn leave(
        &mut self,
        phase: usize,
        sim: &mut Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
    ) -> Result<Next, HostError> {
        if self.phases[phase].leave == Leave::Continue {
            return Ok(Next::Same);
        }
        self.relax_seconds = self.started.elapsed().as_secs_f64();
        // The whole relaxed fill in id order, on every rank: its statistics and the copies
        // over the box are the same for every rank count.
        let all = eng.gather_particles(sim, |_| true)?;
        let rho = &all.rho;
        let mean = rho.iter().sum::<f64>() / rho.len().max(1) as f64;
        let spread =
            (rho.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / rho.len().max(1) as f64).sqrt();
        self.fill_spread = spread / mean;
        let root = eng.is_root();
        if root {
            crate::note!(
                "relaxed fill: density {mean:.2}, spread (rms) {spread:.2} ({:.1}%)",
                100.0 * self.fill_spread
            );
        }
        let filled = self.tiled(&all.pos)?;
        let dt = self.phases[phase + 1].dt;
        Ok(Next::Rebuild(Box::new(self.impose(&filled, root, dt)?)))
    }

    fn finish(
        &mut self,
        phase: usize,
        _sim: &Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        out: &mut Outputs,
        interrupted: bool,
    ) -> Result<(), HostError> {
        self.open(phase, out)?;
        out.flush()?;
        for o in &mut self.obs[phase] {
            o.finish(eng, out, interrupted)?;
        }
        Ok(())
    }

    fn save(&self) -> Vec<u8> {
        state::write(&self.entries())
    }

    fn restore(&mut self, bytes: &[u8], path: &Path) -> Result<(), CheckpointError> {
        let bad = |what: String| CheckpointError::Malformed {
            path: path.to_path_buf(),
            what,
        };
        match state::read(bytes) {
            Some(entries) => self.restore_entries(&entries.map_err(bad)?).map_err(bad),
            None => self.restore_legacy(bytes, path),
        }
    }

    fn surfaces(
        &self,
        phase: usize,
    ) -> Option<(meniscus_core::surfaces::SurfaceGrid, &[f64], &[f64])> {
        let bounce = self.c().bounce.core()?;
        self.imposed(phase).then(|| {
            (
                self.site.f.lower.grid(bounce),
                self.reflect.0.as_slice(),
                self.reflect.1.as_slice(),
            )
        })
    }

    fn boundary_pressure_floor(&self, phase: usize) -> Option<f64> {
        if self.imposed(phase) {
            self.c().wall_pressure.floor()
        } else {
            None
        }
    }

    fn check_restored(&self, phase: usize, state: &State) -> Result<(), String> {
        if !self.imposed(phase) {
            return Ok(());
        }
        let b = &self.setup;
        let c = self.c();
        let len = state.len() as u64;
        let walls = state.kind.iter().filter(|&&k| k == WALL.0).count() as u64;
        let max_particles = self.max_particles();
        // The most the pool can hold: its open volume at the fill density, with a margin.
        let pool_room =
            (self.site.f.volume_between(0.0, c.pool_length) * c.density * 1.6) as u64 + 1024;
        let bad = [
            (
                b.boundary != walls,
                format!("{} boundary particles, the state holds {walls}", b.boundary),
            ),
            (
                b.pool > pool_room,
                format!(
                    "a pool of {} particles, more than the {pool_room} its open volume holds",
                    b.pool
                ),
            ),
            (
                b.pool > b.mobile0,
                format!(
                    "a pool of {} particles of {} mobile ones",
                    b.pool, b.mobile0
                ),
            ),
            (
                max_particles < len,
                format!("at most {max_particles} particles at once, the state holds {len}"),
            ),
        ];
        match bad.into_iter().find(|(b, _)| *b) {
            Some((_, what)) => Err(format!("the invasion's counts: {what}")),
            None => Ok(()),
        }
    }

    fn keeps_rows(&self, phase: usize) -> bool {
        // Steps count on from the fracture's imposition: every phase after it writes rows.
        self.imposed(phase)
    }

    fn skin(&self, _phase: usize) -> f64 {
        // A length (the kernel range 3h is 1).
        self.c().skin
    }

    fn density_checked(&self, phase: usize, pos: DVec3) -> bool {
        // The random fill overlaps until the relaxation parts it, and the constant head puts
        // particles into the pool wherever it has most room, which may still overlap: the
        // EOS continues its tangent there, and the fluid parts within a few steps.
        // Periodic along the flow there is no pool: every particle is checked.
        let c = self.c();
        self.imposed(phase) && (c.periodic_x || pos.x >= c.pool_length + 3.0 * H)
    }

    fn summary(&self) -> String {
        let b = &self.setup;
        let Some(r) = self.records.last() else {
            if b.boundary > 0 {
                return format!(
                    "fracture imposed: {} boundary and {} fluid particles at its start; no \
                     fronts recorded (no `fronts` observer)",
                    b.boundary, b.mobile0
                );
            }
            return "still relaxing the fill: the invasion has not started".to_string();
        };
        format!(
            "invasion at step {} (t = {:.1}): saturation {:.3}, front leading {:.2} mean {:.2}, \
             mid {:.2} wall {:.2}, curvature {:+.3} (per section {:+.3}); inflow {}, outflow {}, \
             leaked {}; {} boundary particles, pool {}, at most {} particles; files: \
             invasion.csv, diagnostics.csv, {}.pvd, snapshots/*.vtu, pictures/*.png, \
             figure.png, aperture.png",
            r.step,
            r.time,
            r.saturation,
            r.front_leading,
            r.front_mean,
            r.front_mid,
            r.front_wall,
            r.curvature,
            r.curvature_sections,
            r.inflow,
            r.outflow,
            r.leaked,
            b.boundary,
            b.pool,
            self.max_particles(),
            self.s.name
        )
    }

    fn resume_files(&mut self, _dir: &Path, phase: usize, step: u64) -> Result<(), HostError> {
        // The tables are cut back when the phase's observers open them.
        self.cut = Some((phase, step));
        Ok(())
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::state::Entry;
    use crate::scenario::ScenarioFile;

    fn quickstart() -> Invasion {
        let text = crate::scenario::builtin::text("quickstart").unwrap();
        match ScenarioFile::from_toml(text).unwrap() {
            ScenarioFile::Invasion(s) => Invasion::new(s).unwrap(),
            ScenarioFile::Particles(_) => unreachable!("the quickstart is an invasion"),
        }
    }

    /// The skin note the run would print for `p`'s skin in the phase of `config` (`None`:
    /// the skin fits).
    fn skin_note(p: &Invasion, phase: usize, config: Config) -> Option<String> {
        let mut store = crate::run::storage::HostStorage::for_config(&config, 0).unwrap();
        let sim = Simulation::new(config, store.buffers()).unwrap();
        crate::run::state::fit_skin(p.skin(phase), &sim).1
    }

    /// Every built-in invasion (the default `meniscus run` among them) sets a skin its
    /// periodic axes take, in the relaxation's block and in the slab: it prints no note about
    /// its own configuration. A skin set too large for the box still gets the note.
    #[test]
    fn the_built_in_invasions_fit_their_skins_without_a_note() {
        let mut seen = 0;
        for (name, _, text) in crate::scenario::builtin::BUILTINS {
            let ScenarioFile::Invasion(s) = ScenarioFile::from_toml(text).unwrap() else {
                continue;
            };
            let mut p = Invasion::new(s).unwrap();
            assert!(p.skin(1) > 0.0, "{name} keeps pair lists");
            let relax = p.initial().unwrap().config;
            assert_eq!(skin_note(&p, 0, relax), None, "{name}, relaxation");
            let slab = run_config(&p.s.invasion);
            assert_eq!(skin_note(&p, 1, slab), None, "{name}, invasion");
            seen += 1;
        }
        assert!(seen >= 4, "{seen} built-in invasions");
        let mut p = quickstart();
        assert_eq!(p.site.c.skin, 0.19);
        p.site.c.skin = 0.3;
        let note = skin_note(&p, 1, run_config(&p.site.c)).expect("0.3 does not fit y = 3");
        assert!(
            note.contains("skin of 0.3") && note.contains("0.198 is used"),
            "{note}"
        );
    }

    /// The books' checks on a state of the fill: a balance that closes passes; one particle
    /// unaccounted for, or more removals in a step than a kernel-range slab holds, is a fault.
    #[test]
    fn books_that_do_not_balance_are_a_fault() {
        use crate::ops::balance::Balance;
        let mut p = quickstart();
        let st = p.initial().unwrap();
        let mut store = st.storage(0).unwrap();
        let mut sim = st.instantiate(&mut store).unwrap();
        let mut eng = Engine::single(crate::exec::AnyExecutor::with_threads(1).unwrap());
        let mut b = Balance {
            every: 1,
            mobile0: sim.len() as u64,
            max_particles: 0,
        };
        let mut t = Tally::default();
        assert!(b
            .apply(&mut sim, &mut eng, &p.site, &mut t)
            .unwrap()
            .is_none());
        assert_eq!(b.max_particles, sim.len() as u64);
        t.inflow = 1;
        let e = b.apply(&mut sim, &mut eng, &p.site, &mut t).unwrap_err();
        assert!(e.to_string().contains("mass balance"), "{e}");
        t.inflow = 0;
        t.removed = 1_000_000;
        let e = b.apply(&mut sim, &mut eng, &p.site, &mut t).unwrap_err();
        assert!(e.to_string().contains("removed in one step"), "{e}");
    }

    /// A resumed run cuts `invasion.csv` back to its step (through [`Outputs::open_table`],
    /// the one resume logic of every table); rows of an older build, without the later
    /// columns, get them empty, so every row has the header's columns.
    #[test]
    fn a_resume_cuts_the_records_back_and_pads_older_rows() {
        let dir = std::env::temp_dir().join(format!("meniscus-resume-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let csv = crate::observe::fronts::CSV;
        let old_header = Record::HEADER.rsplit_once(',').unwrap().0;
        let old_row = |step: u64| format!("{step},0.5,0.1,1,1,1,1,0,10,0,0,0,0,0,0");
        std::fs::write(
            dir.join(csv),
            format!(
                "{old_header}\n{}\n{}\n{}\n",
                old_row(20),
                old_row(40),
                old_row(60)
            ),
        )
        .unwrap();
        let p = quickstart();
        let mut out = Outputs::open(
            &dir,
            (0, 1),
            "quickstart",
            p.kind_names(1),
            p.output_plan(),
            String::new(),
            "id".into(),
            None,
        )
        .unwrap();
        out.open_table(csv, Record::HEADER, Some(40)).unwrap();
        drop(out);
        let text = std::fs::read_to_string(dir.join(csv)).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3, "{text}");
        assert_eq!(lines[0], Record::HEADER);
        let columns = Record::HEADER.split(',').count();
        for l in &lines[1..] {
            assert_eq!(l.split(',').count(), columns, "{l}");
            assert!(l.ends_with(','), "{l}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// The protocol's state survives a save and a restore by name; a truncated one, a
    /// missing piece or a piece of a version this build does not read is an error naming
    /// it, not a panic; an older build's state by position is still read.
    #[test]
    fn protocol_state_round_trips() {
        use rand_core::RngCore;
        let mut p = quickstart();
        let mut e = p.entries();
        for x in &mut e {
            match x.name.as_str() {
                "invade/pool" => {
                    x.state = serde_json::json!({ "target": 9, "inflow": -3, "rng": 5 })
                }
                "invade/leaks" => x.state = serde_json::json!(7),
                _ => {}
            }
        }
        p.restore_entries(&e).unwrap();
        let _ = p.rng.next_u64();
        let bytes = p.save();
        let mut q = quickstart();
        q.restore(&bytes, Path::new("x")).unwrap();
        assert_eq!(q.entries(), p.entries());
        assert_eq!(q.tally().inflow, -3);
        assert_eq!(q.tally().leaked, 7);
        assert_eq!(q.rng, p.rng);
        assert!(q
            .restore(&bytes[..bytes.len() - 1], Path::new("x"))
            .is_err());
        let mut newer = p.entries();
        newer
            .iter_mut()
            .find(|x| x.name == "invade/sink")
            .unwrap()
            .version = 2;
        let err = q
            .restore(&state::write(&newer), Path::new("x"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("`sink` state of version 2"), "{err}");
        let fewer: Vec<Entry> = p
            .entries()
            .into_iter()
            .filter(|x| x.name != "setup")
            .collect();
        let err = q
            .restore(&state::write(&fewer), Path::new("x"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("no state named `setup`"), "{err}");
        // Format 5: the generator, ten counters, an empty snapshot list.
        let mut old = crate::run::checkpoint::Out::default();
        for v in [11u64, 335, 335, 2724, 4000, 4, 1, 0, 2, 3, 3100, 0] {
            old.u64(v);
        }
        let mut r = quickstart();
        r.restore(&old.0, Path::new("x")).unwrap();
        assert_eq!((r.setup.pool, r.setup.boundary), (335, 2724));
        let t = r.tally();
        assert_eq!(
            (t.inflow, t.outflow, t.bounced, t.max_particles),
            (4, 1, 3, 3100)
        );
        assert_eq!(r.rng, SplitMix64::new(11));
    }
}
