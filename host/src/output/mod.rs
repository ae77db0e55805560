//! The output folder of a run:
//!
//! ```text
//! OUT/NAME.pvd               ParaView collection of every snapshot, with times
//! OUT/snapshots/NAME_STEP.vtu
//! OUT/pictures/NAME_STEP.png
//! OUT/diagnostics.csv
//! OUT/checkpoint.bin         the latest checkpoint (written atomically)
//! OUT/fault.vtu              the state at a fault, for inspection (only after a fault)
//! OUT/manifest.toml          which run the folder holds ([`crate::run::manifest`])
//! ```
//!
//! Every whole file is written atomically ([`crate::output::atomic`]); `diagnostics.csv` is appended
//! and, on a resume, cut back to the checkpoint's step.

pub mod atomic;
pub mod diagnostics;
pub mod font;
pub mod picture;
pub mod plot;
pub mod pvd;
pub mod vtu;

use crate::error::HostError;
use crate::output::diagnostics::DiagnosticsCsv;
use crate::run::checkpoint::Checkpoint;
use crate::run::state::State;
use crate::scenario::check::{OutputPlan, WallDef};
use meniscus_core::storage::Buffers;
use meniscus_core::Simulation;
use picture::View;
use std::path::{Path, PathBuf};

/// Where a resumed run picks up: its checkpoint's snapshot list, its step, and the file.
#[derive(Clone, Copy, Debug)]
pub struct ResumePoint<'a> {
    /// Snapshots written before the checkpoint.
    pub snapshots: &'a [(f64, u64)],
    /// The checkpoint's step.
    pub step: u64,
    /// The checkpoint file (the last good one until a new one is written).
    pub checkpoint: &'a Path,
    /// Whether the checkpoint is in the last phase (the one that writes diagnostics and
    /// snapshots); if not, every row and snapshot in the folder came after it.
    pub last_phase: bool,
}

/// Writes a run's files.
#[derive(Debug)]
pub struct Outputs {
    dir: PathBuf,
    name: String,
    plan: OutputPlan,
    names: Vec<String>,
    scenario: String,
    run_id: String,
    snapshots: Vec<(f64, u64)>,
    csv: DiagnosticsCsv,
    last_snapshot: Option<u64>,
    last_row: Option<u64>,
    last_checkpoint: Option<PathBuf>,
}

/// The file stem of snapshot `step`: `NAME_STEP` with eight digits.
pub fn stem(name: &str, step: u64) -> String {
    format!("{name}_{step:08}")
}

fn out_err(path: &Path) -> impl FnOnce(std::io::Error) -> HostError + '_ {
    move |source| HostError::Output {
        path: path.to_path_buf(),
        source,
    }
}

impl Outputs {
    /// Opens `dir` for a run of scenario `name` (TOML `scenario`, run `run_id`) with kinds
    /// `kind_names` (the header of `diagnostics.csv`). A resumed run passes its checkpoint's
    /// snapshots and step and the checkpoint it came from (the last good one until a new one
    /// is written).
    pub fn open(
        dir: &Path,
        name: &str,
        kind_names: Vec<String>,
        plan: OutputPlan,
        scenario: String,
        run_id: String,
        resumed: Option<ResumePoint<'_>>,
    ) -> Result<Self, HostError> {
        for (sub, on) in [("snapshots", plan.vtu), ("pictures", plan.png), ("", true)] {
            if on {
                let p = dir.join(sub);
                std::fs::create_dir_all(&p).map_err(out_err(&p))?;
            }
        }
        let csv_path = dir.join("diagnostics.csv");
        let (csv, snapshots, last, ck) = match resumed {
            Some(r) => {
                // Rows of a later phase than the checkpoint's all came after it.
                let keep = if r.last_phase { Some(r.step) } else { None };
                (
                    DiagnosticsCsv::resume(&csv_path, &kind_names, keep)
                        .map_err(out_err(&csv_path))?,
                    // A run resumed into another folder lists only the snapshots present there.
                    r.snapshots
                        .iter()
                        .copied()
                        .filter(|&(_, step)| {
                            !plan.vtu
                                || dir
                                    .join(format!("snapshots/{}.vtu", stem(name, step)))
                                    .is_file()
                        })
                        .collect(),
                    keep,
                    Some(r.checkpoint.to_path_buf()),
                )
            }
            None => (
                DiagnosticsCsv::create(&csv_path, &kind_names).map_err(out_err(&csv_path))?,
                Vec::new(),
                None,
                None,
            ),
        };
        Ok(Outputs {
            dir: dir.to_path_buf(),
            name: name.to_string(),
            plan,
            names: kind_names,
            scenario,
            run_id,
            snapshots,
            csv,
            last_snapshot: last,
            last_row: last,
            last_checkpoint: ck,
        })
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Snapshots written (this run and before a resume).
    pub fn snapshots(&self) -> &[(f64, u64)] {
        &self.snapshots
    }

    /// The latest good checkpoint.
    pub fn last_checkpoint(&self) -> Option<&Path> {
        self.last_checkpoint.as_deref()
    }

    /// The checkpoint file.
    pub fn checkpoint_path(&self) -> PathBuf {
        self.dir.join("checkpoint.bin")
    }

    fn stem(&self, step: u64) -> String {
        stem(&self.name, step)
    }

    fn write_vtu(&self, path: &Path, sim: &Simulation<Buffers<'_>>) -> Result<(), HostError> {
        let snap = vtu::Snapshot {
            time: sim.time(),
            pos: sim.positions(),
            vel: sim.velocities(),
            rho: sim.densities(),
            pres: sim.pressures(),
            kind: sim.kind_indices(),
            id: sim.ids(),
        };
        vtu::write_file(path, &snap).map_err(out_err(path))
    }

    /// Writes a snapshot (VTU, PNG, the collection) unless this step has one.
    pub fn snapshot(&mut self, sim: &Simulation<Buffers<'_>>) -> Result<(), HostError> {
        let step = sim.steps();
        if self.last_snapshot == Some(step) && !self.snapshots.is_empty() {
            return Ok(());
        }
        let stem = self.stem(step);
        if self.plan.vtu {
            let rel = format!("snapshots/{stem}.vtu");
            let path = self.dir.join(&rel);
            self.write_vtu(&path, sim)?;
        }
        if self.plan.png {
            let c = sim.config();
            let view = View {
                dim: c.dim,
                domain: &c.domain,
                along: self.plan.view,
                width: self.plan.png_width as usize,
                h: c.h,
                kinds: sim.kinds(),
                names: &self.names,
                walls: Some(sim.walls()),
            };
            let canvas =
                picture::render(&view, sim.positions(), sim.kind_indices(), sim.time(), step);
            let path = self.dir.join(format!("pictures/{stem}.png"));
            canvas.write_png(&path).map_err(out_err(&path))?;
        }
        self.snapshots.retain(|&(_, s)| s < step);
        self.snapshots.push((sim.time(), step));
        self.last_snapshot = Some(step);
        if self.plan.vtu {
            let entries: Vec<(f64, String)> = self
                .snapshots
                .iter()
                .map(|&(t, s)| (t, format!("snapshots/{}.vtu", self.stem(s))))
                .collect();
            let path = self.dir.join(format!("{}.pvd", self.name));
            pvd::write_file(&path, &entries).map_err(out_err(&path))?;
        }
        Ok(())
    }

    /// Appends a diagnostics row unless this step has one.
    pub fn diagnostics(&mut self, sim: &Simulation<Buffers<'_>>) -> Result<(), HostError> {
        if self.last_row == Some(sim.steps()) {
            return Ok(());
        }
        let path = self.dir.join("diagnostics.csv");
        self.csv.row(sim).map_err(out_err(&path))?;
        self.last_row = Some(sim.steps());
        Ok(())
    }

    /// Writes the checkpoint for `sim` atomically: the state (with the experiment's
    /// `walls` and Morris's cap), its `phase` and the protocol's own state.
    pub fn checkpoint(
        &mut self,
        sim: &Simulation<Buffers<'_>>,
        walls: &[WallDef],
        beta_max: f64,
        phase: u32,
        protocol: Vec<u8>,
    ) -> Result<PathBuf, HostError> {
        self.flush()?;
        let ck = Checkpoint {
            scenario: self.scenario.clone(),
            run_id: self.run_id.clone(),
            phase,
            protocol,
            snapshots: self.snapshots.clone(),
            state: State::capture(sim, walls, beta_max),
        };
        let path = self.checkpoint_path();
        ck.write(&path)?;
        self.last_checkpoint = Some(path.clone());
        Ok(path)
    }

    /// Writes the state at a fault to `fault.vtu` (best effort) and returns its path.
    pub fn fault_snapshot(&mut self, sim: &Simulation<Buffers<'_>>) -> Option<PathBuf> {
        let _ = self.flush();
        let path = self.dir.join("fault.vtu");
        self.write_vtu(&path, sim).ok().map(|_| path)
    }

    /// Flushes the diagnostics.
    pub fn flush(&mut self) -> Result<(), HostError> {
        let path = self.dir.join("diagnostics.csv");
        self.csv.flush().map_err(out_err(&path))
    }
}
