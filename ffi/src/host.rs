//! With the `host` feature: scenario files, checkpoints and threads through the host crate
//! (`meniscus`). A simulation made from a scenario or a checkpoint keeps the scenario's wall
//! schedule (walls removed at their `until` time, as in `meniscus run`) and the scenario text,
//! so that a checkpoint written from C can be resumed by `meniscus run --resume` and read back
//! here bit for bit.
//!
//! What a scenario describes beyond the initial state is not applied here: the relaxation
//! phase, the automatic time step, outputs and the end time belong to the host's run loop;
//! the C caller steps the simulation itself.

use crate::params::checked_config;
use crate::sim::{meniscus_sim_free, new_heap, Handle};
use crate::status::{fail, Failure, Status};
use meniscus::error::{CheckpointError, HostError, ScenarioError};
use meniscus::exec::AnyExecutor;
use meniscus::run::checkpoint::Checkpoint;
use meniscus::run::state::{apply_walls, wall_mask, State};
use meniscus::scenario::check::WallDef;
use meniscus::scenario::ScenarioFile;
use meniscus::Scenario;
use meniscus_core::storage::Storage;
use meniscus_core::Simulation;
use std::path::Path;

/// What a handle holds for the host. Empty (and allocation-free) for simulations made from
/// parameters until threads are asked for.
#[derive(Debug, Default)]
pub(crate) struct HostParts {
    /// The scenario's TOML (empty for simulations made from parameters).
    scenario: String,
    /// The snapshots list carried by checkpoints.
    snapshots: Vec<(f64, u64)>,
    /// The scenario's wall schedule, while the walls follow it.
    walls: Option<Vec<WallDef>>,
    /// Which scheduled walls are active.
    mask: Vec<bool>,
    /// Morris's cap of the schedule.
    beta_max: f64,
    /// A thread pool (None: serial).
    exec: Option<AnyExecutor>,
}

fn scenario_failure(e: ScenarioError) -> Failure {
    Failure::new(Status::InvalidScenario, format_args!("{e}"))
}

fn host_failure(status: Status, e: HostError) -> Failure {
    Failure::new(status, format_args!("{e}"))
}

fn checkpoint_failure(e: CheckpointError) -> Failure {
    let status = match e {
        CheckpointError::Io { .. } => Status::IoError,
        _ => Status::InvalidCheckpoint,
    };
    Failure::new(status, format_args!("{e}"))
}

/// A heap simulation holding `state`, with pair-list storage for its skin; `status` for a
/// state the core refuses.
fn make(
    state: State,
    scenario: String,
    snapshots: Vec<(f64, u64)>,
    status: Status,
) -> Result<*mut Handle, Failure> {
    let c = checked_config(state.config, state.len())?;
    let h = new_heap(&c, state.pair_list_entries())?;
    // SAFETY: a fresh live handle that nothing else refers to.
    match fill(unsafe { &mut *h }, state, scenario, snapshots, status) {
        Ok(()) => Ok(h),
        Err(e) => {
            // SAFETY: as above; freed once.
            unsafe { meniscus_sim_free(h.cast()) };
            Err(e)
        }
    }
}

/// `meniscus::run::state::State::instantiate`, over the handle's own buffers: the same
/// [`State::fill`] (kinds, walls, particles, and `Simulation::restore` with the pair lists).
fn fill(
    h: &mut Handle,
    state: State,
    scenario: String,
    snapshots: Vec<(f64, u64)>,
    status: Status,
) -> Result<(), Failure> {
    state
        .fill(&mut h.sim)
        .map_err(|e| host_failure(status, e))?;
    h.host = HostParts {
        scenario,
        snapshots,
        mask: wall_mask(&state.walls, state.time),
        walls: Some(state.walls),
        beta_max: state.beta_max,
        exec: None,
    };
    Ok(())
}

/// The skin of the pair lists a scenario's run keeps, a length: `kernel.skin` of a particle
/// scenario (what `meniscus run` steps a C checkpoint with), `invasion.skin` of an invasion's
/// checkpoint.
fn scenario_skin(scenario: &ScenarioFile) -> f64 {
    match scenario {
        ScenarioFile::Particles(s) => s.kernel.skin,
        ScenarioFile::Invasion(s) => s.invasion.skin,
    }
}

/// `meniscus_sim_from_scenario`.
pub(crate) fn from_scenario(text: &str) -> Result<*mut Handle, Failure> {
    let scenario = Scenario::from_toml(text).map_err(scenario_failure)?;
    let experiment = scenario.validate().map_err(scenario_failure)?;
    let mut state = experiment
        .initial_state()
        .map_err(|e| host_failure(Status::InvalidScenario, e))?;
    state.skin = scenario.kernel.skin;
    make(state, text.to_string(), Vec::new(), Status::InvalidScenario)
}

/// The walls of a simulation whose walls were set through the C API.
fn current_walls<S: Storage>(sim: &Simulation<S>) -> Vec<WallDef> {
    let w = sim.walls();
    let planes = w
        .planes()
        .iter()
        .map(|&plane| WallDef::Plane { plane, until: None });
    let cylinders = w.cylinders().iter().map(|&cylinder| WallDef::Cylinder {
        cylinder,
        until: None,
    });
    let no_slip = w.no_slip().iter().map(|&n| WallDef::NoSlip(n));
    planes.chain(cylinders).chain(no_slip).collect()
}

/// `meniscus_sim_save_checkpoint`.
pub(crate) fn save(h: &Handle, path: &Path) -> Result<(), Failure> {
    let (walls, beta_max) = match &h.host.walls {
        Some(w) => (w.clone(), h.host.beta_max),
        None => (current_walls(&h.sim), h.sim.walls().beta_max()),
    };
    let checkpoint = Checkpoint {
        scenario: h.host.scenario.clone(),
        // Made through C, not by a `meniscus run`: no output folder's run; in the particle
        // protocol's run phase with the walls active now, so `meniscus run --resume` takes it.
        run_id: String::from("c-api"),
        phase: meniscus::run::particles::RUN_PHASE,
        protocol: meniscus::run::particles::protocol_state(&wall_mask(&walls, h.sim.time())),
        snapshots: h.host.snapshots.clone(),
        state: State::capture(&h.sim, &walls, beta_max),
        version: meniscus::run::checkpoint::FORMAT_VERSION,
    };
    checkpoint.write(path).map_err(checkpoint_failure)
}

/// `meniscus_sim_load_checkpoint`.
pub(crate) fn load(path: &Path) -> Result<*mut Handle, Failure> {
    let mut c = Checkpoint::read(path).map_err(checkpoint_failure)?;
    // The skin is the scenario's, not stored (as `meniscus run --resume` takes it); the
    // build positions and an overflow are in the checkpoint.
    if !c.scenario.is_empty() {
        let scenario = ScenarioFile::from_toml(&c.scenario).map_err(|e| {
            Failure::new(
                Status::InvalidCheckpoint,
                format_args!("the checkpoint's scenario: {e}"),
            )
        })?;
        c.state.skin = scenario_skin(&scenario);
    }
    make(c.state, c.scenario, c.snapshots, Status::InvalidCheckpoint)
}

/// The C wall functions take over from a scenario's wall schedule.
pub(crate) fn walls_changed(h: &mut Handle) {
    h.host.walls = None;
    h.host.mask.clear();
}

/// `meniscus_sim_set_threads`.
pub(crate) fn set_threads(h: &mut Handle, threads: usize) -> Result<(), Failure> {
    h.host.exec = if threads == 1 {
        None
    } else {
        match AnyExecutor::with_threads(threads) {
            Ok(e) => Some(e),
            Err(e) => return fail!(InvalidParameter, "{e}"),
        }
    };
    Ok(())
}

/// `meniscus_sim_step`: on the handle's pool if it has one, following the wall schedule.
pub(crate) fn step(h: &mut Handle, steps: u64) -> Result<(), Failure> {
    for _ in 0..steps {
        match &h.host.exec {
            Some(ex) => h.sim.step_with(ex)?,
            None => h.sim.step()?,
        }
        if let Some(walls) = &h.host.walls {
            let t = h.sim.time();
            let now = wall_mask(walls, t);
            if now != h.host.mask {
                apply_walls(&mut h.sim, walls, h.host.beta_max, t)
                    .map_err(|e| host_failure(Status::InvalidParameter, e))?;
                h.host.mask = now;
            }
        }
    }
    Ok(())
}
