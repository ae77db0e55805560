//! The particle scenario (`[domain]`, `[[kinds]]`, `[[fills]]`, ...) as a [`Protocol`] of
//! the driver. Two phases:
//!
//! 1. *relax* (only with `[relax]`): steps with every velocity zeroed every `damp_every`
//!    steps; at its end the fluid is put at rest and the clock back to zero.
//! 2. *run*: to `end_time` or `steps`. Operators after each step: an automatic time step
//!    (`safety ×` Morris's limits \[14\]-\[15\], every `every` steps) and the walls that appear or
//!    vanish with time. Observers: `diagnostics.csv` and snapshots (VTU, PNG, the `.pvd`) on
//!    their cadence.
//!
//! The protocol's checkpointed state is the activity of each wall (the mask the next step's
//! wall changes are detected against), by name (`walls`, [`crate::experiment::state`]).

use super::{Next, Protocol};
use crate::error::{CheckpointError, Fault, HostError};
use crate::experiment::state::{self, Entry};
use crate::observe;
use crate::output::Outputs;
use crate::run::checkpoint::In;
use crate::run::engine::Engine;
use crate::run::state::{apply_walls, wall_mask, State};
use crate::scenario::check::{DtRule, End, Experiment, OutputPlan, WallDef};
use meniscus_core::storage::Buffers;
use meniscus_core::{DVec3, Simulation};
use std::path::Path;

const RELAX: usize = 0;
/// The index of the run phase (what a checkpoint made outside the driver, through the C
/// API, names).
pub const RUN_PHASE: u32 = 1;
const PHASES: &[&str] = &["relax", "run"];

/// The version of the particle run's `walls` state.
const WALLS_VERSION: u32 = 1;

/// The protocol state of a particle run whose walls have activity `mask` (what
/// [`Protocol::save`] writes): the named state ([`crate::experiment::state`]) of one piece,
/// `walls`.
pub fn protocol_state(mask: &[bool]) -> Vec<u8> {
    state::write(&[Entry {
        name: "walls".into(),
        version: WALLS_VERSION,
        state: serde_json::json!(mask),
    }])
}

/// The wall mask of an older build's state by position: a count, then a byte per wall.
fn legacy_mask(bytes: &[u8], path: &Path) -> Result<Vec<bool>, CheckpointError> {
    let mut r = In::new(bytes, path);
    let n = r.u32("wall mask")? as usize;
    let mask = (0..n)
        .map(|_| r.bool("wall mask"))
        .collect::<Result<_, _>>()?;
    r.finish("particle protocol state")?;
    Ok(mask)
}

/// A checked particle scenario, run by the driver.
#[derive(Debug)]
pub struct Particles {
    exp: Experiment,
    mask: Vec<bool>,
    /// Whether `shape.csv` is open in this invocation.
    shape_open: bool,
    /// A resumed run's step (`shape.csv` is cut back to it).
    cut: Option<u64>,
    /// The step of the last `shape.csv` row.
    shape_last: Option<u64>,
}

impl Particles {
    /// The protocol of `exp`.
    pub fn new(exp: Experiment) -> Self {
        Particles {
            mask: wall_mask(&exp.walls, 0.0),
            exp,
            shape_open: false,
            cut: None,
            shape_last: None,
        }
    }

    /// A row of `shape.csv` unless this step has one or none is asked for (a collective
    /// call).
    fn shape(
        &mut self,
        sim: &Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        out: &mut Outputs,
    ) -> Result<(), HostError> {
        let plan = self.exp.output;
        if plan.shape_every == 0 || self.shape_last == Some(sim.steps()) {
            return Ok(());
        }
        if !self.shape_open {
            out.open_table(observe::shape::CSV, observe::shape::HEADER, self.cut)?;
            self.shape_open = true;
        }
        observe::shape::row(sim, eng, out, plan.shape_density)?;
        self.shape_last = Some(sim.steps());
        Ok(())
    }

    /// The experiment.
    pub fn experiment(&self) -> &Experiment {
        &self.exp
    }
}

fn auto_dt(
    sim: &mut Simulation<Buffers<'_>>,
    eng: &mut Engine<'_>,
    safety: f64,
    refresh: bool,
) -> Result<(), HostError> {
    if refresh {
        eng.evaluate(sim)?;
    }
    let dt = safety * eng.stable_dt(sim)?;
    sim.set_dt(dt)
        .map_err(|e| HostError::Core(format!("automatic time step {dt}: {e}")))
}

fn zero_velocities(sim: &mut Simulation<Buffers<'_>>) {
    for i in 0..sim.len() {
        // In range and finite: cannot fail.
        let _ = sim.set_velocity(i, DVec3::ZERO);
    }
}

impl Protocol for Particles {
    fn name(&self) -> &str {
        &self.exp.scenario.name
    }

    fn scenario_toml(&self) -> String {
        self.exp.scenario.to_toml()
    }

    fn phases(&self) -> Vec<String> {
        PHASES.iter().map(|s| s.to_string()).collect()
    }

    fn kind_names(&self, _phase: usize) -> Vec<String> {
        self.exp.kind_names.clone()
    }

    fn output_plan(&self) -> OutputPlan {
        self.exp.output
    }

    fn initial(&mut self) -> Result<State, HostError> {
        self.exp.initial_state()
    }

    fn spare(&self, _phase: usize, _state: &State) -> usize {
        0
    }

    fn skin(&self, _phase: usize) -> f64 {
        self.exp.scenario.kernel.skin
    }

    fn walls(&self, _phase: usize) -> (&[WallDef], f64) {
        (&self.exp.walls, self.exp.beta_max)
    }

    fn enter(
        &mut self,
        phase: usize,
        sim: &mut Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        out: &mut Outputs,
    ) -> Result<(), HostError> {
        let relaxed = self.exp.relax.is_some();
        if phase == RELAX || relaxed {
            // Once at the start, and again after a relaxation (the fluid is at rest now).
            if let DtRule::Auto { safety, .. } = self.exp.dt {
                auto_dt(sim, eng, safety, true)?;
            }
        }
        if phase != RELAX {
            self.mask = wall_mask(&self.exp.walls, sim.time());
            eng.evaluate(sim)?;
            out.diagnostics(sim, eng)?;
            out.snapshot(sim, eng)?;
            self.shape(sim, eng, out)?;
        }
        Ok(())
    }

    fn done(&self, phase: usize, sim: &Simulation<Buffers<'_>>) -> bool {
        if phase == RELAX {
            return self
                .exp
                .relax
                .as_ref()
                .is_none_or(|r| sim.steps() >= r.steps);
        }
        match self.exp.end {
            End::Time(t) => sim.time() + 0.5 * sim.config().dt >= t,
            End::Steps(s) => sim.steps() >= s,
        }
    }

    fn fraction(&self, phase: usize, sim: &Simulation<Buffers<'_>>) -> f64 {
        if phase == RELAX {
            return match &self.exp.relax {
                Some(r) => sim.steps() as f64 / r.steps.max(1) as f64,
                None => 1.0,
            };
        }
        match self.exp.end {
            End::Time(t) => sim.time() / t,
            End::Steps(s) => sim.steps() as f64 / s as f64,
        }
    }

    fn after_step(
        &mut self,
        phase: usize,
        sim: &mut Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
    ) -> Result<(), Fault> {
        let steps = sim.steps();
        let operator = |e: HostError| Fault::Operator {
            step: steps,
            message: e.to_string(),
        };
        if phase == RELAX {
            if let Some(r) = &self.exp.relax {
                if steps.is_multiple_of(r.damp_every) {
                    zero_velocities(sim);
                }
            }
            return Ok(());
        }
        if let DtRule::Auto { safety, every } = self.exp.dt {
            if every > 0 && steps.is_multiple_of(every) {
                auto_dt(sim, eng, safety, false).map_err(operator)?;
            }
        }
        let now = wall_mask(&self.exp.walls, sim.time());
        if now != self.mask {
            let t = sim.time();
            apply_walls(sim, &self.exp.walls, self.exp.beta_max, t).map_err(operator)?;
            crate::note!("walls changed at t = {t:.4}");
            self.mask = now;
        }
        Ok(())
    }

    fn observe(
        &mut self,
        phase: usize,
        sim: &mut Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        out: &mut Outputs,
    ) -> Result<(), HostError> {
        if phase == RELAX {
            return Ok(());
        }
        let plan = self.exp.output;
        let steps = sim.steps();
        if steps.is_multiple_of(plan.diagnostics_every) {
            out.diagnostics(sim, eng)?;
        }
        if steps.is_multiple_of(plan.snapshot_every) {
            out.snapshot(sim, eng)?;
        }
        if plan.shape_every > 0 && steps.is_multiple_of(plan.shape_every) {
            self.shape(sim, eng, out)?;
        }
        Ok(())
    }

    fn leave(
        &mut self,
        _phase: usize,
        sim: &mut Simulation<Buffers<'_>>,
        _eng: &mut Engine<'_>,
    ) -> Result<Next, HostError> {
        if self.exp.relax.is_some() {
            zero_velocities(sim);
            // The clock is finite: cannot fail.
            let _ = sim.set_clock(0.0, 0);
            crate::note!("relaxed; the run starts");
        }
        Ok(Next::Same)
    }

    fn finish(
        &mut self,
        _phase: usize,
        sim: &Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        out: &mut Outputs,
        interrupted: bool,
    ) -> Result<(), HostError> {
        if !interrupted {
            // An interrupted run writes only its checkpoint, so that a resumed run leaves
            // the same files as one that was never stopped.
            out.diagnostics(sim, eng)?;
            out.snapshot(sim, eng)?;
            self.shape(sim, eng, out)?;
        }
        Ok(())
    }

    fn save(&self) -> Vec<u8> {
        protocol_state(&self.mask)
    }

    fn restore(&mut self, bytes: &[u8], path: &Path) -> Result<(), CheckpointError> {
        let bad = |what: String| CheckpointError::Malformed {
            path: path.to_path_buf(),
            what: format!("the particle run's state: {what}"),
        };
        let mask: Vec<bool> = match state::read(bytes) {
            None => legacy_mask(bytes, path)?,
            Some(entries) => {
                let entries = entries.map_err(bad)?;
                if let Some(e) = entries.iter().find(|e| e.name != "walls") {
                    return Err(bad(format!(
                        "it holds the state of `{}`, which a particle run does not have",
                        e.name
                    )));
                }
                let e = state::find(&entries, "walls")
                    .ok_or_else(|| bad("no state named `walls`".into()))?;
                crate::ops::read_state("walls", e.version, WALLS_VERSION, &e.state).map_err(bad)?
            }
        };
        if mask.len() != self.exp.walls.len() {
            return Err(bad(format!(
                "{} walls in the checkpoint, {} in its scenario",
                mask.len(),
                self.exp.walls.len()
            )));
        }
        self.mask = mask;
        Ok(())
    }

    fn resume_files(&mut self, _dir: &Path, phase: usize, step: u64) -> Result<(), HostError> {
        // diagnostics.csv and the snapshots are the driver's outputs; shape.csv is cut
        // back to the checkpoint's step when it opens (rows of the relaxation: none).
        if phase != RELAX {
            self.cut = Some(step);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::checkpoint::Out;
    use crate::scenario::{builtin, ScenarioFile};

    fn drop_prolate() -> Particles {
        let text = builtin::text("drop-prolate").unwrap();
        match ScenarioFile::from_toml(text).unwrap() {
            ScenarioFile::Particles(s) => Particles::new(s.validate().unwrap()),
            ScenarioFile::Invasion(_) => unreachable!("drop-prolate is a particle scenario"),
        }
    }

    /// The walls' activity survives a save and a restore by name; an older build's state by
    /// position is still read; a piece the particle run does not have, a missing one, one of
    /// another version or another count of walls is an error naming it.
    #[test]
    fn wall_state_round_trips_by_name() {
        let mut p = drop_prolate();
        let walls = p.exp.walls.len();
        assert!(walls >= 2, "drop-prolate has its walls");
        let mask: Vec<bool> = (0..walls).map(|k| k % 2 == 0).collect();
        let path = Path::new("x");
        p.restore(&protocol_state(&mask), path).unwrap();
        assert_eq!(p.mask, mask);
        assert_eq!(p.save(), protocol_state(&mask));

        let mut old = Out::default();
        old.u32(walls as u32);
        for &m in &mask {
            old.u8(u8::from(!m));
        }
        p.restore(&old.0, path).unwrap();
        assert!(p.mask.iter().zip(&mask).all(|(a, b)| a != b));

        let err = |entries: Vec<Entry>| {
            drop_prolate()
                .restore(&state::write(&entries), path)
                .unwrap_err()
                .to_string()
        };
        let walls_entry = |version: u32, n: usize| Entry {
            name: "walls".into(),
            version,
            state: serde_json::json!(vec![false; n]),
        };
        let e = err(vec![
            walls_entry(1, walls),
            Entry {
                name: "run/pool".into(),
                version: 1,
                state: serde_json::json!(0),
            },
        ]);
        assert!(e.contains("the state of `run/pool`"), "{e}");
        let e = err(vec![]);
        assert!(e.contains("no state named `walls`"), "{e}");
        let e = err(vec![walls_entry(2, walls)]);
        assert!(e.contains("`walls` state of version 2"), "{e}");
        let e = err(vec![walls_entry(1, walls + 1)]);
        assert!(e.contains("walls in the checkpoint"), "{e}");
    }
}
