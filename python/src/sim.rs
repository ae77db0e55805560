//! `meniscus.Simulation`: a particle simulation driven step by step from Python.
//!
//! It holds the run's whole state in host memory (the host's [`State`], what a checkpoint
//! holds) and, for each `step(n)`, lends it to the core for `n` steps through the host's own
//! [`State::instantiate`] and [`State::capture`], the pair a checkpoint resume goes through:
//! `step(2); step(3)` is bitwise `step(5)`. Each step is the run driver's step unit
//! ([`faults::advance_with`]: the core's velocity Verlet \[14\]-\[15\], then the fault checks)
//! followed by the particle protocol's operators of the run phase (the automatic time step,
//! walls removed at their `until`), so a simulation made from a scenario without `[relax]`
//! follows `meniscus run` step for step.
//!
//! A failed `step(n)` (a fault) leaves the simulation as it was before the call. Invalid
//! input (arrays of a wrong shape or dtype, NaN, an unknown kind) is refused before
//! anything changes.

use meniscus::error::HostError;
use meniscus::exec::AnyExecutor;
use meniscus::run::checkpoint::Checkpoint;
use meniscus::run::engine::Engine;
use meniscus::run::faults;
use meniscus::run::particles::{protocol_state, Particles, RUN_PHASE};
use meniscus::run::state::{wall_mask, State};
use meniscus::run::Protocol;
use meniscus::scenario::check::{DtRule, Experiment};
use meniscus::scenario::{Scenario, ScenarioFile};
use meniscus_core::diagnostics::Summary;
use meniscus_core::domain::Dim;
use meniscus_core::surfaces::SurfaceGrid;
use meniscus_core::DVec3;
use std::path::Path;

/// What a step of the Python simulation can fail with.
#[derive(Debug)]
pub enum StepFail {
    /// A fault of the run (the simulation is unchanged).
    Fault(meniscus::Fault),
    /// The host refused (storage, a setting).
    Host(HostError),
}

impl From<HostError> for StepFail {
    fn from(e: HostError) -> Self {
        StepFail::Host(e)
    }
}

/// The simulation's state and what steps it.
#[derive(Debug)]
pub struct Stepper {
    /// The state between steps.
    pub state: State,
    /// Kind names in kind-index order.
    pub names: Vec<String>,
    /// The checked scenario, whose run-phase operators follow each step (none for a
    /// checkpoint of a fracture invasion).
    pub exp: Option<Experiment>,
    /// The scenario as TOML (what a checkpoint holds).
    pub scenario: String,
    /// Snapshots listed by the checkpoint it came from (kept for `meniscus run --resume`).
    pub snapshots: Vec<(f64, u64)>,
    /// Densities at the current positions.
    pub rho: Vec<f64>,
    /// Pressures at the current positions.
    pub pres: Vec<f64>,
    /// Diagnostics at the current state.
    pub summary: Summary,
    /// The thread pool.
    pub ex: AnyExecutor,
    /// Reflecting surfaces set by the caller: the grid and the lower and upper heights.
    pub surfaces: Option<(SurfaceGrid, Vec<f64>, Vec<f64>)>,
    /// The least pressure of boundary particles, if set.
    pub floor: Option<f64>,
    /// Bounces at the surfaces in the last step.
    pub bounces: u64,
}

impl Stepper {
    /// A simulation over `state`, settled: grid, densities and pressures computed (as the run
    /// driver does when it enters the run phase, so the next step is the same as there).
    pub fn new(
        state: State,
        names: Vec<String>,
        exp: Option<Experiment>,
        scenario: String,
        threads: usize,
        auto_dt: bool,
    ) -> Result<Self, HostError> {
        let ex = AnyExecutor::with_threads(threads)?;
        let mut s = Stepper {
            summary: Summary {
                kinetic_energy: 0.0,
                momentum: DVec3::ZERO,
                count_per_kind: [0; meniscus_core::kinds::MAX_KINDS],
                max_speed: 0.0,
                max_density: 0.0,
            },
            state,
            names,
            exp,
            scenario,
            snapshots: Vec::new(),
            rho: Vec::new(),
            pres: Vec::new(),
            ex,
            surfaces: None,
            floor: None,
            bounces: 0,
        };
        s.settle(auto_dt)?;
        Ok(s)
    }

    /// Lends the state to the core, then (with `auto_dt` and an automatic time-step rule)
    /// sets `Δt` as the particle protocol's start does, computes the densities, and takes
    /// the state back.
    fn settle(&mut self, auto_dt: bool) -> Result<(), HostError> {
        let mut store = self.state.storage(0)?;
        let mut sim = self.instantiate(&mut store)?;
        if let (true, Some(DtRule::Auto { safety, .. })) =
            (auto_dt, self.exp.as_ref().map(|e| e.dt))
        {
            sim.evaluate(&self.ex);
            let dt = safety * sim.stable_dt().dt();
            sim.set_dt(dt)
                .map_err(|e| HostError::Core(format!("automatic time step {dt}: {e}")))?;
        }
        sim.evaluate(&self.ex);
        self.take_back(&sim);
        Ok(())
    }

    /// The core's simulation over `store`, with the caller's surfaces and pressure floor.
    fn instantiate<'a>(
        &self,
        store: &'a mut meniscus::run::storage::HostStorage,
    ) -> Result<meniscus_core::Simulation<meniscus_core::storage::Buffers<'a>>, HostError> {
        if let Some((grid, _, _)) = &self.surfaces {
            *store = std::mem::take(store).with_surfaces(grid.points());
        }
        let mut sim = self.state.instantiate_with(store, self.floor)?;
        if let Some((grid, lower, upper)) = &self.surfaces {
            sim.set_surfaces(*grid, lower, upper)
                .map_err(|e| HostError::Core(format!("surfaces: {e}")))?;
        }
        Ok(sim)
    }

    /// Sets (or with `None` removes) the reflecting surfaces, checked by the core first.
    pub fn set_surfaces(
        &mut self,
        surfaces: Option<(SurfaceGrid, Vec<f64>, Vec<f64>)>,
    ) -> Result<(), String> {
        let old = std::mem::replace(&mut self.surfaces, surfaces);
        let mut store = self.state.storage(0).map_err(|e| e.to_string())?;
        if let Err(e) = self.instantiate(&mut store) {
            self.surfaces = old;
            return Err(e.to_string());
        }
        Ok(())
    }

    /// Sets the boundary pressure floor (`None`: the plain summation), then settles.
    pub fn set_floor(&mut self, floor: Option<f64>) -> Result<(), String> {
        if floor.is_some_and(|f| !f.is_finite()) {
            return Err("boundary_pressure_floor must be finite or None".into());
        }
        self.floor = floor;
        self.settle(false).map_err(|e| e.to_string())
    }

    fn take_back(&mut self, sim: &meniscus_core::Simulation<meniscus_core::storage::Buffers<'_>>) {
        let (walls, beta) = (self.state.walls.clone(), self.state.beta_max);
        self.state = State::capture(sim, &walls, beta);
        self.rho = sim.densities().to_vec();
        self.pres = sim.pressures().to_vec();
        self.summary = sim.summary();
    }

    /// `n` steps. On a fault nothing changes and the fault is returned with the number of
    /// steps that had succeeded before it.
    pub fn step(&mut self, n: u64) -> Result<(), (u64, StepFail)> {
        let mut store = self.state.storage(0).map_err(|e| (0, e.into()))?;
        let mut sim = self.instantiate(&mut store).map_err(|e| (0, e.into()))?;
        // The particle protocol's operators, with its wall mask as of now.
        let mut protocol = match &self.exp {
            Some(exp) => {
                let mut p = Particles::new(exp.clone());
                p.restore(
                    &protocol_state(&wall_mask(&exp.walls, self.state.time)),
                    Path::new("<simulation>"),
                )
                .map_err(|e| (0, StepFail::Host(e.into())))?;
                Some(p)
            }
            None => None,
        };
        for k in 0..n {
            faults::advance_with(&mut sim, &self.ex, &self.names, &|_| true)
                .map_err(|f| (k, StepFail::Fault(f)))?;
            self.bounces = sim.surface_bounces();
            if let Some(p) = protocol.as_mut() {
                p.after_step(
                    RUN_PHASE as usize,
                    &mut sim,
                    &mut Engine::borrowing(&self.ex),
                )
                .map_err(|f| (k, StepFail::Fault(f)))?;
            }
        }
        self.take_back(&sim);
        Ok(())
    }

    /// A candidate state with `pos`, `vel`, `kind` appended (new ids), checked by the core
    /// (every particle added to a trial simulation), then settled. `self` is unchanged on
    /// error.
    pub fn add(&mut self, pos: &[DVec3], vel: &[DVec3], kind: &[u8]) -> Result<(), String> {
        let mut st = self.state.clone();
        st.pos.extend_from_slice(pos);
        st.vel.extend_from_slice(vel);
        st.kind.extend_from_slice(kind);
        let first = st.next_id;
        let n = u32::try_from(pos.len()).map_err(|_| "too many particles".to_string())?;
        let last = first
            .checked_add(n)
            .ok_or_else(|| "particle ids are exhausted (2^32)".to_string())?;
        st.id.extend(first..last);
        st.next_id = last;
        // The new particles have no `a(t)`: the next step evaluates it for all.
        st.acc = None;
        self.replace(st)
    }

    /// Replaces every velocity (checked by the core), `a(t)` recomputed at the next step
    /// (its viscous part depends on the velocities).
    pub fn set_velocities(&mut self, vel: &[DVec3]) -> Result<(), String> {
        let mut st = self.state.clone();
        st.vel = vel.to_vec();
        st.acc = None;
        self.replace(st)
    }

    fn replace(&mut self, st: State) -> Result<(), String> {
        let offset = self.state.len();
        {
            let mut store = st.storage(0).map_err(|e| e.to_string())?;
            st.instantiate(&mut store).map_err(|e| match e {
                HostError::Core(m) => renumber(&m, offset),
                other => other.to_string(),
            })?;
        }
        let old = std::mem::replace(&mut self.state, st);
        if let Err(e) = self.settle(false) {
            self.state = old;
            return Err(e.to_string());
        }
        Ok(())
    }

    /// A checkpoint of the current state, in the particle protocol's run phase, so that
    /// `meniscus run --resume` continues it (as the C API's checkpoints).
    pub fn checkpoint(&self) -> Checkpoint {
        Checkpoint {
            scenario: self.scenario.clone(),
            run_id: String::from("python"),
            phase: RUN_PHASE,
            protocol: protocol_state(&wall_mask(&self.state.walls, self.state.time)),
            snapshots: self.snapshots.clone(),
            state: self.state.clone(),
            version: meniscus::run::checkpoint::FORMAT_VERSION,
        }
    }

    /// Whether the simulation is 2D.
    pub fn is_2d(&self) -> bool {
        self.state.config.dim == Dim::Two
    }
}

/// The core's message `particle I: ...` about the trial state, with `I` as the index among
/// the new particles when it is one of them.
fn renumber(m: &str, offset: usize) -> String {
    if let Some(rest) = m.strip_prefix("particle ") {
        if let Some((i, tail)) = rest.split_once(':') {
            if let Ok(i) = i.parse::<usize>() {
                if i >= offset {
                    return format!("particle {} of those given:{tail}", i - offset);
                }
            }
        }
    }
    m.to_string()
}

/// The simulation of a particle scenario at the start of its run phase: with `relax` (and
/// a `[relax]` section) after the relaxation, as the run driver gets there (the protocol's
/// relaxation steps, its `leave`, the automatic time step again), else the initial fill.
/// A fault of the relaxation is returned as such.
pub fn from_scenario(s: &Scenario, threads: usize, relax: bool) -> Result<Stepper, StepFail> {
    let exp = s.validate().map_err(HostError::from)?;
    let mut state = exp.initial_state()?;
    let names = exp.kind_names.clone();
    if relax && exp.relax.is_some() {
        let ex = AnyExecutor::with_threads(threads).map_err(HostError::from)?;
        let mut store = state.storage(0)?;
        let mut sim = state.instantiate(&mut store)?;
        let auto = |sim: &mut meniscus_core::Simulation<meniscus_core::storage::Buffers<'_>>| -> Result<(), HostError> {
            if let DtRule::Auto { safety, .. } = exp.dt {
                sim.evaluate(&ex);
                let dt = safety * sim.stable_dt().dt();
                sim.set_dt(dt)
                    .map_err(|e| HostError::Core(format!("automatic time step {dt}: {e}")))?;
            }
            Ok(())
        };
        auto(&mut sim)?;
        let mut p = Particles::new(exp.clone());
        const RELAX: usize = 0;
        while !p.done(RELAX, &sim) {
            let checked = |pos| p.density_checked(RELAX, pos);
            faults::advance_with(&mut sim, &ex, &names, &checked).map_err(StepFail::Fault)?;
            p.after_step(RELAX, &mut sim, &mut Engine::borrowing(&ex))
                .map_err(StepFail::Fault)?;
        }
        p.leave(RELAX, &mut sim, &mut Engine::borrowing(&ex))?;
        auto(&mut sim)?;
        state = State::capture(&sim, &exp.walls, exp.beta_max);
    }
    let toml = s.to_toml();
    // The automatic time step of the start was set above when relaxed.
    let again = !(relax && exp.relax.is_some());
    Ok(Stepper::new(state, names, Some(exp), toml, threads, again)?)
}

/// The simulation of a checkpoint (either form of scenario; a fracture invasion's is
/// stepped without its operators).
pub fn from_checkpoint(path: &Path, threads: usize) -> Result<Stepper, HostError> {
    let ck = Checkpoint::read(path)?;
    let exp = match ScenarioFile::from_toml(&ck.scenario) {
        Ok(ScenarioFile::Particles(s)) => Some(s.validate_setup()?),
        _ => None,
    };
    let names = match &exp {
        Some(e) if e.kind_names.len() == ck.state.kinds.len() => e.kind_names.clone(),
        _ => (0..ck.state.kinds.len())
            .map(|k| format!("kind{k}"))
            .collect(),
    };
    let exp = exp.filter(|e| e.kind_names.len() == ck.state.kinds.len());
    let mut s = Stepper::new(ck.state, names, exp, ck.scenario, threads, false)?;
    s.snapshots = ck.snapshots;
    Ok(s)
}
