//! The one run driver. Every simulation the host runs goes through [`drive`]: particle
//! scenarios ([`particles::Particles`]), the fracture invasion
//! ([`crate::fracture::invasion::Invasion`]) and, through its step unit
//! ([`faults::advance_with`]: `crate::studies::step`), the validation studies.
//! The driver owns what every run needs:
//!
//! * stepping: velocity Verlet \[14\]-\[15\] by the core, then the fault checks of
//!   [`crate::run::faults`] after every step (non-finite values, escaped particles, density past
//!   the EOS limit \[10\]) and the protocol's own checks (an open system's mass balance);
//! * the phases of the experiment, in order, each to its end;
//! * checkpoints on the protocol's cadence, holding the whole experiment (phase, the
//!   protocol's operator state, the particles), and a bitwise resume from any of them;
//! * interruption: a stop request (Ctrl-C, SIGTERM) ends the current step, writes a
//!   checkpoint and returns [`RunReport::interrupted`];
//! * progress, the output folder's manifest ([`manifest`]), `diagnostics.csv` and the state
//!   at a fault (`fault.vtu`).
//!
//! What makes an experiment different is a [`Protocol`]: its phases (fill and relax, freeze
//! the walls, invade; relax, run), the operators it applies after each step (a constant-head
//! pool, an outflow sink, walls that vanish with time, an automatic time step) and the
//! observers that write its records, pictures and snapshots.
//!
//! Ordering that keeps a resume bitwise identical: after each step the operators run first,
//! then the observers, then the checkpoint; so a checkpoint holds exactly the state the next
//! step starts from, and the files written up to it. A resumed run truncates the records
//! written after its checkpoint (by a run that was killed) and rewrites them as they come.

pub mod checkpoint;
pub mod engine;
pub mod faults;
pub mod interrupt;
pub mod manifest;
pub mod particles;
pub mod progress;
pub mod state;
pub mod storage;

use crate::comm::{Comm, Single};
use crate::error::{CheckpointError, Fault, HostError};
use crate::exec::AnyExecutor;
use crate::output::{Outputs, ResumePoint};
use crate::run::checkpoint::Checkpoint;
use crate::run::engine::{Engine, StepFailure};
use crate::run::progress::{Progress, ProgressMode};
use crate::run::state::State;
use crate::scenario::check::{Experiment, OutputPlan, WallDef};
use crate::scenario::{InvasionScenario, ScenarioFile};
use meniscus_core::storage::Buffers;
use meniscus_core::surfaces::SurfaceGrid;
use meniscus_core::{DVec3, Simulation};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Where a run starts.
#[derive(Clone, Debug)]
pub enum Start {
    /// A fresh run of a particle scenario.
    Fresh(Box<Experiment>),
    /// A fresh run of a fracture invasion.
    Invasion(Box<InvasionScenario>),
    /// From a checkpoint file (either form; the scenario inside it is used).
    Resume(PathBuf),
}

impl Start {
    /// A fresh run of either form of scenario, checked.
    pub fn fresh(s: ScenarioFile) -> Result<Self, HostError> {
        Ok(match s {
            ScenarioFile::Particles(s) => Start::Fresh(Box::new(s.validate()?)),
            ScenarioFile::Invasion(s) => {
                s.validate()?;
                Start::Invasion(Box::new(s))
            }
        })
    }
}

/// How to run.
#[derive(Debug)]
pub struct RunOptions<'a> {
    /// Output folder.
    pub out_dir: PathBuf,
    /// Threads (0: all cores).
    pub threads: usize,
    /// Progress display.
    pub progress: ProgressMode,
    /// Set to stop after the current step (with a checkpoint).
    pub stop: &'a AtomicBool,
    /// Stop as if asked once phase `.0` (an index into [`Protocol::phases`]) has taken
    /// `.1` steps (tests, staged runs).
    pub stop_at: Option<(usize, u64)>,
    /// A fresh run may clear a folder that holds another run's files.
    pub force: bool,
}

/// What a run did.
#[derive(Clone, Debug, PartialEq)]
pub struct RunReport {
    /// Scenario name.
    pub name: String,
    /// Output folder.
    pub out_dir: PathBuf,
    /// The phase the run ended in.
    pub phase: String,
    /// Steps at the end (of the phase it ended in).
    pub steps: u64,
    /// Simulated time at the end.
    pub time: f64,
    /// Particles.
    pub particles: usize,
    /// Threads used (per rank).
    pub threads: usize,
    /// Ranks of a decomposed run (1 for one process).
    pub ranks: usize,
    /// Wall-clock seconds.
    pub seconds: f64,
    /// Steps taken by this invocation, over all phases.
    pub steps_run: u64,
    /// Particle-steps taken by this invocation (particles in each step, summed).
    pub particle_steps: u64,
    /// Snapshots in the collection.
    pub snapshots: usize,
    /// The final checkpoint.
    pub checkpoint: PathBuf,
    /// Stopped on request before the end.
    pub interrupted: bool,
    /// Kinetic energy at the end.
    pub kinetic_energy: f64,
    /// Largest speed at the end.
    pub max_speed: f64,
    /// The protocol's own summary ([`Protocol::summary`]).
    pub detail: String,
    /// The pair lists of the last phase: their skin (0: none kept), the lists built by this
    /// invocation in that phase, and whether one outgrew its storage (lists then turned off).
    pub pair_lists: (f64, u64, bool),
}

impl RunReport {
    /// The command that continues an interrupted run.
    pub fn resume_command(&self) -> String {
        manifest::resume_command(&self.checkpoint)
    }

    /// One line of what happened.
    pub fn summary_line(&self) -> String {
        format!(
            "{}: {} {} particles to t = {:.4} ({} steps of {}; {} this run) in {:.1} s on {}{} thread{} ({:.0} steps/s, {:.3e} particle-steps/s{}); kinetic energy {:.4e}, max speed {:.4e}{}",
            self.name,
            if self.interrupted { "stopped early with" } else { "ran" },
            self.particles,
            self.time,
            self.steps,
            self.phase,
            self.steps_run,
            self.seconds,
            if self.ranks > 1 { format!("{} ranks x ", self.ranks) } else { String::new() },
            self.threads,
            if self.threads == 1 { "" } else { "s" },
            self.steps_run as f64 / self.seconds.max(1e-9),
            self.particle_steps as f64 / self.seconds.max(1e-9),
            match self.pair_lists {
                (_, _, true) => "; a pair list outgrew its storage: searched every step since".to_string(),
                (skin, builds, _) if skin > 0.0 => format!("; pair lists of skin {}: {builds} built", (skin * 1e6).round() / 1e6),
                _ => String::new(),
            },
            self.kinetic_energy,
            self.max_speed,
            if self.interrupted {
                format!("; resume with `{}`", self.resume_command())
            } else {
                String::new()
            },
        )
    }
}

/// After a phase: how the next one starts.
#[derive(Debug)]
pub enum Next {
    /// With the same simulation.
    Same,
    /// From a new state (a new box, new kinds: the invasion's fracture imposed on the
    /// relaxed fill).
    Rebuild(Box<State>),
}

/// What an experiment plugs into [`drive`]. Every method gets the index of the current phase
/// (into [`Protocol::phases`]).
pub trait Protocol {
    /// The scenario's name.
    fn name(&self) -> &str;
    /// The scenario as TOML (what a checkpoint holds and a resume reads back).
    fn scenario_toml(&self) -> String;
    /// The phase names, in order.
    fn phases(&self) -> Vec<String>;
    /// Kind names in kind-index order of phase `phase`, for messages and `diagnostics.csv`.
    fn kind_names(&self, phase: usize) -> Vec<String>;
    /// Output cadence (`diagnostics.csv`, particle snapshots, checkpoints).
    fn output_plan(&self) -> OutputPlan;
    /// The state the first phase starts from.
    fn initial(&mut self) -> Result<State, HostError>;
    /// Room to leave beyond a state's particles in `phase` (particles it may add).
    fn spare(&self, phase: usize, state: &State) -> usize;
    /// The walls of `phase` and Morris's cap (what a checkpoint stores).
    fn walls(&self, phase: usize) -> (&[WallDef], f64);
    /// The start of `phase` (not called when a run resumes inside it): time step, first
    /// records and snapshots.
    fn enter(
        &mut self,
        phase: usize,
        sim: &mut Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        out: &mut Outputs,
    ) -> Result<(), HostError>;
    /// Whether `phase` has run to its end.
    fn done(&self, phase: usize, sim: &Simulation<Buffers<'_>>) -> bool;
    /// The fraction of `phase` done, for the progress display.
    fn fraction(&self, phase: usize, sim: &Simulation<Buffers<'_>>) -> f64;
    /// The operators after each step; an error is a fault of the run.
    fn after_step(
        &mut self,
        phase: usize,
        sim: &mut Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
    ) -> Result<(), Fault>;
    /// The observers after the operators (records, pictures, snapshots on their cadence).
    /// Mutable for an observer that needs the grid and densities of the operators' changes
    /// (it evaluates them first).
    fn observe(
        &mut self,
        phase: usize,
        sim: &mut Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        out: &mut Outputs,
    ) -> Result<(), HostError>;
    /// The end of `phase` (not the last): how the next phase starts (a [`Next::Rebuild`]
    /// state is the whole set's, on every rank).
    fn leave(
        &mut self,
        phase: usize,
        sim: &mut Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
    ) -> Result<Next, HostError>;
    /// The end of the run in `phase` (the last phase done, or interrupted): final records.
    fn finish(
        &mut self,
        phase: usize,
        sim: &Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        out: &mut Outputs,
        interrupted: bool,
    ) -> Result<(), HostError>;
    /// The protocol's own state for a checkpoint (counters, random generators, its own
    /// snapshot list).
    fn save(&self) -> Vec<u8>;
    /// Restores [`Protocol::save`]'s bytes; `path` names the checkpoint in errors.
    fn restore(&mut self, bytes: &[u8], path: &Path) -> Result<(), CheckpointError>;
    /// The pair lists' skin in `phase` (a length; 0, the default: the cells are searched at
    /// every step). A decomposed run keeps no lists whatever this says.
    fn skin(&self, _phase: usize) -> f64 {
        0.0
    }
    /// The reflecting surfaces of `phase` (`meniscus_core::surfaces`): the grid and the
    /// lower and upper heights (none, the default).
    fn surfaces(&self, _phase: usize) -> Option<(SurfaceGrid, &[f64], &[f64])> {
        None
    }
    /// The least pressure of boundary particles in `phase`
    /// (`Simulation::set_boundary_pressure_floor`; none, the default: the plain summation).
    fn boundary_pressure_floor(&self, _phase: usize) -> Option<f64> {
        None
    }
    /// Whether a particle at `pos` in `phase` is checked against the EOS density limit
    /// after each step (everywhere but where the experiment itself overlaps particles: a
    /// random fill being relaxed, an inlet pool it tops up).
    fn density_checked(&self, _phase: usize, _pos: DVec3) -> bool {
        true
    }
    /// Whether `diagnostics.csv`'s rows and the snapshots written before a checkpoint in
    /// `phase` are the run's (default: in the last phase, the one that writes them); if not,
    /// a resume from it drops them all.
    fn keeps_rows(&self, phase: usize) -> bool {
        phase + 1 == self.phases().len()
    }
    /// A line of what the experiment measured at the end (printed after the run).
    fn summary(&self) -> String {
        String::new()
    }
    /// Checks the counts [`Protocol::restore`] read from a checkpoint against the state
    /// it holds and the scenario (`phase` and `state` are the checkpoint's), before anything
    /// is allocated or stepped from them: what is wrong, if anything.
    fn check_restored(&self, _phase: usize, _state: &State) -> Result<(), String> {
        Ok(())
    }
    /// A resumed run's own files in `dir`: drop what was written after the checkpoint's
    /// `phase` and `step` (a killed run's later rows), keep the rest.
    fn resume_files(&mut self, dir: &Path, phase: usize, step: u64) -> Result<(), HostError>;
}

/// Loads a checkpoint and the scenario inside it.
pub fn load_checkpoint(path: &Path) -> Result<(Checkpoint, ScenarioFile), HostError> {
    let ck = Checkpoint::read(path)?;
    let s = ScenarioFile::from_toml(&ck.scenario)?;
    Ok((ck, s))
}

/// Runs to the end (or a stop request) and reports: the entry of `meniscus run`.
pub fn run(start: Start, opts: &RunOptions<'_>) -> Result<RunReport, HostError> {
    run_on(start, opts, &mut Single::new())
}

/// [`run`] as one rank of a decomposed run over `comm` (every rank calls it with the same
/// start and options; rank 0 writes the shared files). With one rank it is [`run`].
pub fn run_on(
    start: Start,
    opts: &RunOptions<'_>,
    comm: &mut dyn Comm,
) -> Result<RunReport, HostError> {
    match start {
        Start::Fresh(exp) => drive_on(&mut particles::Particles::new(*exp), None, opts, comm),
        Start::Invasion(s) => drive_on(
            &mut crate::fracture::invasion::Invasion::new(*s)?,
            None,
            opts,
            comm,
        ),
        Start::Resume(path) => {
            let (ck, s) = load_checkpoint(&path)?;
            match s {
                ScenarioFile::Particles(s) => {
                    let mut p = particles::Particles::new(s.validate()?);
                    p.restore(&ck.protocol, &path)?;
                    drive_on(&mut p, Some((ck, &path)), opts, comm)
                }
                ScenarioFile::Invasion(mut s) => {
                    if ck.version < 5 {
                        // Written before pair lists: keep the cadence that run had.
                        let kept = s.invasion.keep_pre_list_defaults(&ck.scenario);
                        if kept {
                            crate::note!(
                                "checkpoint format {}: resumed as it ran, without pair lists \
                                 and with the operators at every step (invasion.skin = 0, \
                                 invasion.operate_every = 1)",
                                ck.version
                            );
                        }
                    }
                    let mut p = crate::fracture::invasion::Invasion::new(s)?;
                    p.restore(&ck.protocol, &path)?;
                    drive_on(&mut p, Some((ck, &path)), opts, comm)
                }
            }
        }
    }
}

fn malformed(path: &Path, what: impl Into<String>) -> HostError {
    HostError::Checkpoint(CheckpointError::Malformed {
        path: path.to_path_buf(),
        what: what.into(),
    })
}

/// Runs protocol `p` from its start or from a checkpoint (already restored into `p`) into
/// `opts.out_dir`, in one process.
pub fn drive<P: Protocol>(
    p: &mut P,
    resume: Option<(Checkpoint, &Path)>,
    opts: &RunOptions<'_>,
) -> Result<RunReport, HostError> {
    drive_on(p, resume, opts, &mut Single::new())
}

/// [`drive`] as one rank of a decomposed run over `comm`. An error that only this rank
/// meets ends every rank ([`Comm::abort`]); a fault is agreed by all ranks and returned by
/// each.
pub fn drive_on<P: Protocol>(
    p: &mut P,
    resume: Option<(Checkpoint, &Path)>,
    opts: &RunOptions<'_>,
    comm: &mut dyn Comm,
) -> Result<RunReport, HostError> {
    let ex = AnyExecutor::with_threads(opts.threads)?;
    let mut eng = Engine::ranked(ex, comm);
    let r = drive_engine(p, resume, opts, &mut eng);
    if let Err(e) = &r {
        let agreed = matches!(e, HostError::Fault { .. } | HostError::Comm(_));
        if eng.ranks() > 1 && !agreed {
            eng.abort(&e.to_string());
        }
    }
    r
}

fn drive_engine<P: Protocol>(
    p: &mut P,
    resume: Option<(Checkpoint, &Path)>,
    opts: &RunOptions<'_>,
    eng: &mut Engine<'_>,
) -> Result<RunReport, HostError> {
    let phases = p.phases();
    let scenario = p.scenario_toml();
    let root = eng.is_root();
    // Held to the end of the run: no second run (`--force` included) touches the folder.
    let lock = if root {
        Some(manifest::lock(&opts.out_dir)?)
    } else {
        None
    };
    let opened = open_folder(p, resume, opts, eng, &scenario);
    let (run_id, mut phase, mut state, resumed) = match opened {
        Ok(o) => o,
        Err(e) => {
            if let Some(l) = lock {
                l.discard();
            }
            return Err(e);
        }
    };
    let _lock = lock;
    if resumed.is_some() && root {
        p.resume_files(&opts.out_dir, phase, state.steps)?;
    }
    // Rank 0 has set the folder up before any rank writes into it.
    eng.barrier()?;
    let mut out = Outputs::open(
        &opts.out_dir,
        (eng.rank(), eng.ranks()),
        p.name(),
        p.kind_names(phases.len() - 1),
        p.output_plan(),
        scenario,
        run_id,
        resumed.as_ref().map(|(s, path)| ResumePoint {
            snapshots: s,
            step: state.steps,
            checkpoint: path,
            last_phase: p.keeps_rows(phase),
        }),
    )?;
    let was_resumed = resumed.is_some();
    let started = Instant::now();
    let (mut steps_run, mut particle_steps) = (0u64, 0u64);
    let mut enter = resumed.is_none();
    let plan = p.output_plan();
    let progress_mode = if root {
        opts.progress
    } else {
        ProgressMode::Quiet
    };
    loop {
        eng.begin_phase(&state.config)?;
        let spare = p.spare(phase, &state).saturating_add(eng.room(state.len()));
        check_room(state.len(), spare, &phases[phase])?;
        let mut local = eng.split(state);
        local.skin = if eng.ranks() > 1 { 0.0 } else { p.skin(phase) };
        if local.skin == 0.0 {
            local.list_origin = None;
        }
        let surfaces = p.surfaces(phase);
        let mut store = local.storage(spare)?;
        if let Some((grid, _, _)) = surfaces {
            store = store.with_surfaces(grid.points());
        }
        let mut sim = local.instantiate_with(&mut store, p.boundary_pressure_floor(phase))?;
        drop(local);
        if let Some((grid, lower, upper)) = surfaces {
            sim.set_surfaces(grid, lower, upper)
                .map_err(|e| HostError::Core(format!("the reflecting surfaces: {e}")))?;
        }
        loop {
            let names = p.kind_names(phase);
            let last = phase + 1 == phases.len();
            let mut progress = Progress::new(progress_mode, sim.steps());
            if phases.len() > 1 && !p.done(phase, &sim) {
                progress.note(&format!(
                    "phase {} of {}: {}",
                    phase + 1,
                    phases.len(),
                    phases[phase]
                ));
            }
            let fault = |out: &mut Outputs, sim: &Simulation<Buffers<'_>>, f: Fault| {
                if let Some(d) = out.fault_snapshot(sim) {
                    if root {
                        crate::note!("the state at the fault is in {}", d.display());
                    }
                }
                HostError::Fault {
                    fault: f,
                    checkpoint: out.last_checkpoint().map(Path::to_path_buf),
                }
            };
            let during = |out: &Outputs, e: HostError| HostError::Interrupted {
                error: Box::new(e),
                checkpoint: out.last_checkpoint().map(Path::to_path_buf),
            };
            if enter {
                p.enter(phase, &mut sim, eng, &mut out)
                    .map_err(|e| during(&out, e))?;
                // Every phase starts with a good checkpoint to fall back on.
                let (walls, beta) = p.walls(phase);
                out.checkpoint(&sim, walls, beta, phase as u32, p.save(), eng)
                    .map_err(|e| during(&out, e))?;
            }
            enter = true;
            let mut interrupted = false;
            while !p.done(phase, &sim) {
                let stop = opts.stop.load(Ordering::Relaxed)
                    || opts
                        .stop_at
                        .is_some_and(|(k, s)| k == phase && sim.steps() >= s);
                // A stop request on any rank stops every rank at the same step.
                if eng.any(stop).map_err(|e| during(&out, e))? {
                    interrupted = true;
                    break;
                }
                particle_steps += sim.len() as u64;
                let checked = |pos| p.density_checked(phase, pos);
                let found = match eng.step(&mut sim) {
                    Ok(()) => faults::check_with(&sim, &names, &checked).err(),
                    Err(StepFailure::Step(e)) => Some(faults::step_fault(&sim, e, &names)),
                    Err(StepFailure::Decomp(e)) => {
                        progress.finish();
                        return Err(during(&out, HostError::Core(e.to_string())));
                    }
                };
                if let Some(f) = agreed_fault(eng, found).map_err(|e| during(&out, e))? {
                    progress.finish();
                    return Err(fault(&mut out, &sim, f));
                }
                steps_run += 1;
                let operated = p.after_step(phase, &mut sim, eng).err();
                if let Some(f) = agreed_fault(eng, operated).map_err(|e| during(&out, e))? {
                    progress.finish();
                    return Err(fault(&mut out, &sim, f));
                }
                if let Some((before, after)) = eng.balance(&sim).map_err(|e| during(&out, e))? {
                    let cuts = eng.decomposition().map(|r| r.bricks().clone());
                    out.balance_row(sim.steps(), before, after, cuts.as_ref())
                        .map_err(|e| during(&out, e))?;
                }
                p.observe(phase, &mut sim, eng, &mut out)
                    .map_err(|e| during(&out, e))?;
                if plan.checkpoint_every > 0 && sim.steps() % plan.checkpoint_every == 0 {
                    let (walls, beta) = p.walls(phase);
                    out.checkpoint(&sim, walls, beta, phase as u32, p.save(), eng)
                        .map_err(|e| during(&out, e))?;
                }
                progress.update(p.fraction(phase, &sim), sim.time(), sim.steps());
            }
            progress.finish();
            if interrupted || last {
                p.finish(phase, &sim, eng, &mut out, interrupted)
                    .map_err(|e| during(&out, e))?;
                let (walls, beta) = p.walls(phase);
                let checkpoint = out
                    .checkpoint(&sim, walls, beta, phase as u32, p.save(), eng)
                    .map_err(|e| during(&out, e))?;
                let s = eng.summary(&sim).map_err(|e| during(&out, e))?;
                let mut totals = [sim.len() as u64, particle_steps];
                eng.sum_u64(&mut totals).map_err(|e| during(&out, e))?;
                return Ok(RunReport {
                    name: p.name().to_string(),
                    out_dir: out.dir().to_path_buf(),
                    phase: phases[phase].to_string(),
                    steps: sim.steps(),
                    time: sim.time(),
                    particles: totals[0] as usize,
                    threads: eng.ex().threads(),
                    ranks: eng.ranks(),
                    seconds: started.elapsed().as_secs_f64(),
                    steps_run,
                    particle_steps: totals[1],
                    snapshots: out.snapshots().len(),
                    checkpoint,
                    interrupted,
                    kinetic_energy: s.kinetic_energy,
                    max_speed: s.max_speed,
                    detail: if was_resumed && steps_run == 0 && !interrupted {
                        format!(
                            "the checkpoint's run had already ended (phase `{}`, step {}): \
                             nothing was left to run",
                            phases[phase],
                            sim.steps()
                        )
                    } else {
                        p.summary()
                    },
                    pair_lists: (
                        sim.pair_list_skin(),
                        sim.pair_list_builds(),
                        sim.pair_list_overflowed(),
                    ),
                });
            }
            let next = p.leave(phase, &mut sim, eng).map_err(|e| during(&out, e))?;
            phase += 1;
            match next {
                Next::Same => continue,
                Next::Rebuild(st) => {
                    state = *st;
                    break;
                }
            }
        }
    }
}

/// What a run starts from once its folder is opened: its id, phase, state and, resumed,
/// the checkpoint's snapshots and file.
type Opened = (String, usize, State, Option<(Vec<(f64, u64)>, PathBuf)>);

/// Opens the output folder (rank 0, holding its lock) for a fresh run or a resume, and
/// returns where the run starts.
fn open_folder<P: Protocol>(
    p: &mut P,
    resume: Option<(Checkpoint, &Path)>,
    opts: &RunOptions<'_>,
    eng: &mut Engine<'_>,
    scenario: &str,
) -> Result<Opened, HostError> {
    let phases = p.phases();
    let root = eng.is_root();
    Ok(match resume {
        Some((ck, path)) => {
            if ck.phase as usize >= phases.len() {
                return Err(malformed(
                    path,
                    format!("phase {} of an experiment with {}", ck.phase, phases.len()),
                ));
            }
            let names = p.kind_names(ck.phase as usize);
            if ck.state.kinds.len() != names.len() {
                return Err(malformed(path, "the state does not match its scenario"));
            }
            p.check_restored(ck.phase as usize, &ck.state)
                .map_err(|what| malformed(path, what))?;
            if root {
                let new_folder = manifest::open_for_resume(&opts.out_dir, &ck.run_id, scenario)?;
                let own = path
                    .parent()
                    .filter(|d| !d.as_os_str().is_empty())
                    .unwrap_or(Path::new("."));
                let same = |a: &Path, b: &Path| match (a.canonicalize(), b.canonicalize()) {
                    (Ok(a), Ok(b)) => a == b,
                    _ => a == b,
                };
                if new_folder && !same(own, &opts.out_dir) {
                    crate::note!(
                        "warning: resuming into {}, not the checkpoint's own folder {}: the \
                         history there is partial (its records start at step {} of phase `{}`, \
                         the snapshots and pictures before it stay in {}, and figures drawn \
                         from this folder cover only the rest)",
                        opts.out_dir.display(),
                        own.display(),
                        ck.state.steps,
                        phases[ck.phase as usize],
                        own.display()
                    );
                }
            }
            (
                ck.run_id,
                ck.phase as usize,
                ck.state,
                Some((ck.snapshots, path.to_path_buf())),
            )
        }
        None => {
            let mut id = Vec::new();
            if root {
                id = manifest::open_fresh(&opts.out_dir, p.name(), scenario, opts.force)?
                    .into_bytes();
            }
            eng.broadcast(&mut id)?;
            let id = String::from_utf8_lossy(&id).into_owned();
            (id, 0, p.initial()?, None)
        }
    })
}

/// Refuses storage for `len` particles and `spare` more past what the machine has
/// ([`crate::memory`]), before it is allocated.
fn check_room(len: usize, spare: usize, phase: &str) -> Result<(), HostError> {
    use meniscus_core::storage::Buffers;
    let per = (Buffers::BYTES_PER_PARTICLE
        + Buffers::PAIR_MARKS_PER_PARTICLE
        + crate::scenario::check::STATE_BYTES_PER_PARTICLE) as f64;
    let n = len as f64 + spare as f64;
    match crate::memory::shortfall(n * per, 0.0) {
        None => Ok(()),
        Some(what) => Err(HostError::Memory(format!(
            "phase `{phase}` needs room for {len} particles and {spare} more, {what}: a \
             smaller scenario (or, resumed, a checkpoint whose counts were not edited)"
        ))),
    }
}

/// The first fault among the ranks (this rank's `mine` or another's), the same on every
/// rank.
fn agreed_fault(eng: &mut Engine<'_>, mine: Option<Fault>) -> Result<Option<Fault>, HostError> {
    let me = eng.rank();
    let text = mine.as_ref().map(ToString::to_string);
    Ok(match eng.agree(text)? {
        None => None,
        Some((r, _)) if r == me => mine,
        Some((rank, message)) => Some(Fault::OnRank { rank, message }),
    })
}
