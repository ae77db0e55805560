//! The run loop: set up or resume, relax, step with faults checked after every step
//! ([`crate::health::advance`]), write diagnostics, snapshots and checkpoints on their
//! cadence, and stop at the end, on a request (Ctrl-C) or on a fault.
//!
//! Ordering that keeps `--resume` bitwise identical: after each step the loop first updates
//! an automatic time step (Morris's limits [14]-[15]), then the walls that appear or vanish
//! with time, and only then writes; so a checkpoint holds exactly the state the next step
//! starts from (with `a(t)` marked stale when a wall changed, as in the live run).

use crate::checkpoint::Checkpoint;
use crate::error::{Fault, HostError};
use crate::exec::AnyExecutor;
use crate::health;
use crate::output::{Outputs, ResumePoint};
use crate::progress::{Progress, ProgressMode};
use crate::scenario::Scenario;
use crate::state::{apply_walls, wall_mask};
use crate::validate::{DtRule, End, Experiment};
use meniscus_core::exec::Executor;
use meniscus_core::{DVec3, Simulation};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Where a run starts.
#[derive(Clone, Debug)]
pub enum Start {
    /// A fresh run of an experiment.
    Fresh(Box<Experiment>),
    /// From a checkpoint file.
    Resume(PathBuf),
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
    /// Stop as if asked once this many steps are done (tests, staged runs).
    pub stop_at_step: Option<u64>,
}

/// What a run did.
#[derive(Clone, Debug, PartialEq)]
pub struct RunReport {
    /// Scenario name.
    pub name: String,
    /// Output folder.
    pub out_dir: PathBuf,
    /// Steps at the end.
    pub steps: u64,
    /// Simulated time at the end.
    pub time: f64,
    /// Particles.
    pub particles: usize,
    /// Threads used.
    pub threads: usize,
    /// Wall-clock seconds.
    pub seconds: f64,
    /// Steps taken by this invocation.
    pub steps_run: u64,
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
}

impl RunReport {
    /// One line of what happened.
    pub fn summary_line(&self) -> String {
        format!(
            "{}: {} {} particles to t = {:.4} ({} steps, {} this run) in {:.1} s on {} thread{} ({:.0} steps/s); kinetic energy {:.4e}, max speed {:.4e}{}",
            self.name,
            if self.interrupted { "stopped early with" } else { "ran" },
            self.particles,
            self.time,
            self.steps,
            self.steps_run,
            self.seconds,
            self.threads,
            if self.threads == 1 { "" } else { "s" },
            self.steps_run as f64 / self.seconds.max(1e-9),
            self.kinetic_energy,
            self.max_speed,
            if self.interrupted {
                format!("; resume with `meniscus run --resume {}`", self.checkpoint.display())
            } else {
                String::new()
            },
        )
    }
}

/// Loads and checks a checkpoint and the scenario inside it.
pub fn load_checkpoint(path: &Path) -> Result<(Checkpoint, Experiment), HostError> {
    let ck = Checkpoint::read(path)?;
    let exp = Scenario::from_toml(&ck.scenario)?.validate()?;
    let malformed = |what: String| {
        HostError::Checkpoint(crate::error::CheckpointError::Malformed {
            path: path.to_path_buf(),
            what,
        })
    };
    if ck.state.kinds.len() != exp.kinds.len() || ck.state.config.dim != exp.config.dim {
        return Err(malformed("the state does not match its scenario".into()));
    }
    Ok((ck, exp))
}

fn auto_dt<E: Executor>(
    sim: &mut Simulation<'_>,
    ex: &E,
    safety: f64,
    refresh: bool,
) -> Result<(), HostError> {
    if refresh {
        sim.refresh(ex);
    }
    let dt = safety * sim.stable_dt().dt();
    sim.set_dt(dt)
        .map_err(|e| HostError::Core(format!("automatic time step {dt}: {e}")))
}

fn fraction(end: End, sim: &Simulation<'_>) -> f64 {
    match end {
        End::Time(t) => sim.time() / t,
        End::Steps(s) => sim.steps() as f64 / s as f64,
    }
}

fn done(end: End, sim: &Simulation<'_>) -> bool {
    match end {
        End::Time(t) => sim.time() + 0.5 * sim.config().dt >= t,
        End::Steps(s) => sim.steps() >= s,
    }
}

/// The relaxation phase: steps with every velocity zeroed every `damp_every` steps, then the
/// clock back to zero and the fluid at rest.
fn relax<E: Executor>(
    sim: &mut Simulation<'_>,
    ex: &E,
    exp: &Experiment,
    stop: &AtomicBool,
    progress: &mut Progress,
) -> Result<(), Fault> {
    let Some(r) = &exp.relax else { return Ok(()) };
    let zero = |sim: &mut Simulation<'_>| {
        for i in 0..sim.len() {
            // In range and finite: cannot fail.
            let _ = sim.set_velocity(i, DVec3::ZERO);
        }
    };
    for k in 1..=r.steps {
        if stop.load(Ordering::Relaxed) {
            break;
        }
        health::advance(sim, ex, &exp.kind_names)?;
        if k % r.damp_every == 0 {
            zero(sim);
        }
        progress.update(k as f64 / r.steps as f64, sim.time(), k);
    }
    zero(sim);
    // The clock is finite: cannot fail.
    let _ = sim.set_clock(0.0, 0);
    Ok(())
}

/// Runs to the end (or a stop request) and reports.
pub fn run(start: Start, opts: &RunOptions<'_>) -> Result<RunReport, HostError> {
    let (exp, state, resumed) = match start {
        Start::Fresh(exp) => {
            let st = exp.initial_state()?;
            (*exp, st, None)
        }
        Start::Resume(path) => {
            let (ck, exp) = load_checkpoint(&path)?;
            (exp, ck.state, Some((ck.snapshots, path)))
        }
    };
    let ex = AnyExecutor::with_threads(opts.threads)?;
    let mut store = state.storage(0)?;
    let mut sim = state.instantiate(&mut store)?;
    let mut out = Outputs::open(
        &opts.out_dir,
        &exp,
        resumed.as_ref().map(|(s, p)| ResumePoint {
            snapshots: s,
            step: sim.steps(),
            checkpoint: p,
        }),
    )?;
    let started = Instant::now();
    let first_step = sim.steps();
    let mut progress = Progress::new(opts.progress, first_step);
    let fault = |out: &mut Outputs, sim: &Simulation<'_>, f: Fault| {
        let dump = out.fault_snapshot(sim);
        if let Some(d) = dump {
            eprintln!("the state at the fault is in {}", d.display());
        }
        HostError::Fault {
            fault: f,
            checkpoint: out.last_checkpoint().map(Path::to_path_buf),
        }
    };

    if resumed.is_none() {
        if let DtRule::Auto { safety, .. } = exp.dt {
            auto_dt(&mut sim, &ex, safety, true)?;
        }
        if exp.relax.is_some() {
            progress.note(
                "relaxing the initial particles (the bar shows the relaxation, then the run)",
            );
            if let Err(f) = relax(&mut sim, &ex, &exp, opts.stop, &mut progress) {
                progress.finish();
                return Err(fault(&mut out, &sim, f));
            }
            if let DtRule::Auto { safety, .. } = exp.dt {
                auto_dt(&mut sim, &ex, safety, true)?;
            }
            progress.finish();
            progress = Progress::new(opts.progress, 0);
            if opts.stop.load(Ordering::Relaxed) {
                progress.note("stopped while relaxing: the checkpoint holds the partly relaxed state at t = 0");
            } else {
                progress.note("relaxed; the run starts");
            }
        }
        sim.ensure_fresh(&ex);
        out.diagnostics(&sim)?;
        out.snapshot(&sim)?;
    }

    let plan = exp.output;
    let mut mask = wall_mask(&exp.walls, sim.time());
    let mut interrupted = false;
    while !done(exp.end, &sim) {
        if opts.stop.load(Ordering::Relaxed) || opts.stop_at_step.is_some_and(|s| sim.steps() >= s)
        {
            interrupted = true;
            break;
        }
        if let Err(f) = health::advance(&mut sim, &ex, &exp.kind_names) {
            progress.finish();
            return Err(fault(&mut out, &sim, f));
        }
        let steps = sim.steps();
        if let DtRule::Auto { safety, every } = exp.dt {
            if every > 0 && steps % every == 0 {
                auto_dt(&mut sim, &ex, safety, false)?;
            }
        }
        let now = wall_mask(&exp.walls, sim.time());
        if now != mask {
            let t = sim.time();
            apply_walls(&mut sim, &exp.walls, exp.beta_max, t)?;
            progress.note(&format!("walls changed at t = {:.4}", sim.time()));
            mask = now;
        }
        if steps % plan.diagnostics_every == 0 {
            out.diagnostics(&sim)?;
        }
        if steps % plan.snapshot_every == 0 {
            out.snapshot(&sim)?;
        }
        if plan.checkpoint_every > 0 && steps % plan.checkpoint_every == 0 {
            out.checkpoint(&sim, &exp)?;
        }
        progress.update(fraction(exp.end, &sim), sim.time(), steps);
    }
    if !interrupted {
        // An interrupted run writes only its checkpoint, so that a resumed run leaves the
        // same files as one that was never stopped.
        out.diagnostics(&sim)?;
        out.snapshot(&sim)?;
    }
    let checkpoint = out.checkpoint(&sim, &exp)?;
    progress.finish();
    let s = sim.summary();
    Ok(RunReport {
        name: exp.scenario.name.clone(),
        out_dir: out.dir().to_path_buf(),
        steps: sim.steps(),
        time: sim.time(),
        particles: sim.len(),
        threads: ex.threads(),
        seconds: started.elapsed().as_secs_f64(),
        steps_run: sim.steps() - first_step,
        snapshots: out.snapshots().len(),
        checkpoint,
        interrupted,
        kinetic_energy: s.kinetic_energy,
        max_speed: s.max_speed,
    })
}
