//! The output folder of a run:
//!
//! ```text
//! OUT/NAME.pvd               ParaView collection of every snapshot, with times
//! OUT/snapshots/NAME_STEP.vtu
//!     (decomposed: NAME_STEP_rK.vtu, one piece per rank K, and NAME_STEP.pvtu that joins them)
//! OUT/pictures/NAME_STEP.png
//! OUT/pictures/NAME_STEP_VIEW.png   an observer's own views (an invasion's `xz`, `xy`, `views`)
//! OUT/diagnostics.csv
//! OUT/TABLE.csv              an observer's table (an invasion's `invasion.csv`), first column the step
//! OUT/FIGURE.png             an observer's figure (`aperture.png`, `figure.png`)
//! OUT/checkpoint.bin         the latest checkpoint (written atomically)
//! OUT/fault.vtu              the state at a fault, for inspection (only after a fault)
//! OUT/manifest.toml          which run the folder holds ([`crate::run::manifest`])
//! ```
//!
//! Every whole file is written atomically ([`crate::output::atomic`]); `diagnostics.csv` and
//! the tables are appended and, on a resume, cut back to the checkpoint's step: one snapshot
//! pipeline, one naming scheme and one resume logic for every run.

pub mod atomic;
pub mod diagnostics;
pub mod font;
pub mod picture;
pub mod plot;
pub mod pvd;
pub mod vtu;

use crate::error::HostError;
use crate::output::diagnostics::DiagnosticsCsv;
use crate::run::checkpoint::{self, Checkpoint};
use crate::run::engine::Engine;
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
    /// Whether the checkpoint is in a phase whose diagnostics rows and snapshots count
    /// ([`crate::run::Protocol::keeps_rows`]); if not, every row and snapshot in the folder
    /// came after it.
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
    /// The diagnostics file (rank 0 only).
    csv: Option<DiagnosticsCsv>,
    /// This rank and the number of ranks (0 and 1 for a single process).
    rank: usize,
    ranks: usize,
    last_snapshot: Option<u64>,
    last_row: Option<u64>,
    last_checkpoint: Option<PathBuf>,
    /// The observers' tables (rank 0 only): file name and writer.
    tables: Vec<(String, std::io::BufWriter<std::fs::File>)>,
}

/// The file stem of snapshot `step`: `NAME_STEP` with eight digits.
pub fn stem(name: &str, step: u64) -> String {
    format!("{name}_{step:08}")
}

/// The file of snapshot `step` in `dir`, relative to it: one process's `.vtu` or a
/// decomposed run's `.pvtu` (whichever is there; a resumed run may have changed its rank
/// count).
fn snapshot_file(dir: &Path, name: &str, step: u64) -> Option<String> {
    ["pvtu", "vtu"]
        .iter()
        .map(|ext| format!("snapshots/{}.{ext}", stem(name, step)))
        .find(|rel| dir.join(rel).is_file())
}

/// A piece's manifest entry as one rank sends it to rank 0.
fn encode_entry(p: &checkpoint::Piece) -> Vec<u8> {
    let mut b = Vec::with_capacity(p.file.len() + 32);
    b.extend_from_slice(&p.particles.to_le_bytes());
    b.extend_from_slice(&p.bytes.to_le_bytes());
    b.extend_from_slice(&p.crc.to_le_bytes());
    b.push(p.primed as u8);
    b.extend_from_slice(p.file.as_bytes());
    b
}

fn decode_entry(b: &[u8], path: &Path) -> Result<checkpoint::Piece, HostError> {
    let bad = || {
        HostError::Checkpoint(crate::error::CheckpointError::Malformed {
            path: path.to_path_buf(),
            what: format!("a rank sent a piece entry of {} bytes", b.len()),
        })
    };
    if b.len() < 21 {
        return Err(bad());
    }
    let u64_at = |k: usize| u64::from_le_bytes(b[k..k + 8].try_into().unwrap_or_default());
    Ok(checkpoint::Piece {
        particles: u64_at(0),
        bytes: u64_at(8),
        crc: u32::from_le_bytes(b[16..20].try_into().unwrap_or_default()),
        primed: b[20] == 1,
        file: String::from_utf8(b[21..].to_vec()).map_err(|_| bad())?,
    })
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
    /// is written). One process is rank 0 of 1; in a decomposed run only rank 0 writes the
    /// shared files, every rank its piece of each snapshot.
    #[allow(clippy::too_many_arguments)]
    pub fn open(
        dir: &Path,
        (rank, ranks): (usize, usize),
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
        let root = rank == 0;
        let (csv, snapshots, last, ck) = match resumed {
            Some(r) => {
                // Rows of a later phase than the checkpoint's all came after it.
                let keep = if r.last_phase { Some(r.step) } else { None };
                let csv = if root {
                    Some(
                        DiagnosticsCsv::resume(&csv_path, &kind_names, keep)
                            .map_err(out_err(&csv_path))?,
                    )
                } else {
                    None
                };
                (
                    csv,
                    // A run resumed into another folder lists only the snapshots present there.
                    r.snapshots
                        .iter()
                        .copied()
                        .filter(|&(_, step)| !plan.vtu || snapshot_file(dir, name, step).is_some())
                        .collect(),
                    keep,
                    Some(r.checkpoint.to_path_buf()),
                )
            }
            None => (
                if root {
                    Some(
                        DiagnosticsCsv::create(&csv_path, &kind_names)
                            .map_err(out_err(&csv_path))?,
                    )
                } else {
                    None
                },
                Vec::new(),
                None,
                None,
            ),
        };
        let pvd_path = dir.join(format!("{name}.pvd"));
        let listed = resumed.is_some_and(|r| !r.snapshots.is_empty()) || pvd_path.is_file();
        if root && resumed.is_some() && plan.vtu && listed {
            // Resumed into another folder, the collection lists only the snapshots there
            // (a run that never wrote one has none).
            let entries: Vec<(f64, String)> = snapshots
                .iter()
                .filter_map(|&(t, s)| snapshot_file(dir, name, s).map(|f| (t, f)))
                .collect();
            pvd::write_file(&pvd_path, &entries).map_err(out_err(&pvd_path))?;
        }
        Ok(Outputs {
            dir: dir.to_path_buf(),
            name: name.to_string(),
            plan,
            names: kind_names,
            scenario,
            run_id,
            snapshots,
            csv,
            rank,
            ranks: ranks.max(1),
            last_snapshot: last,
            last_row: last,
            last_checkpoint: ck,
            tables: Vec::new(),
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

    /// Writes a snapshot (VTU, PNG, the collection) unless this step has one. Decomposed,
    /// every rank writes its piece and rank 0 the `.pvtu`, the picture and the collection
    /// (a collective call).
    pub fn snapshot(
        &mut self,
        sim: &Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
    ) -> Result<(), HostError> {
        let step = sim.steps();
        if self.last_snapshot == Some(step) && !self.snapshots.is_empty() {
            return Ok(());
        }
        let stem = self.stem(step);
        let root = self.rank == 0;
        if self.plan.vtu {
            if self.ranks == 1 {
                let path = self.dir.join(format!("snapshots/{stem}.vtu"));
                self.write_vtu(&path, sim)?;
            } else {
                let piece = |r: usize| format!("{stem}_r{r}.vtu");
                let path = self.dir.join("snapshots").join(piece(self.rank));
                self.write_vtu(&path, sim)?;
                // Every piece is on disk before the file that names them.
                eng.barrier()?;
                if root {
                    let pieces: Vec<String> = (0..self.ranks).map(piece).collect();
                    let path = self.dir.join(format!("snapshots/{stem}.pvtu"));
                    vtu::write_parallel_file(&path, &pieces).map_err(out_err(&path))?;
                }
            }
        }
        if self.plan.png {
            let (pos, kind) = eng.positions_and_kinds(sim)?;
            if root {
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
                let canvas = picture::render(&view, &pos, &kind, sim.time(), step);
                let path = self.dir.join(format!("pictures/{stem}.png"));
                canvas.write_png(&path).map_err(out_err(&path))?;
            }
        }
        self.snapshots.retain(|&(_, s)| s < step);
        self.snapshots.push((sim.time(), step));
        self.last_snapshot = Some(step);
        if self.plan.vtu && root {
            let entries: Vec<(f64, String)> = self
                .snapshots
                .iter()
                .filter_map(|&(t, s)| snapshot_file(&self.dir, &self.name, s).map(|f| (t, f)))
                .collect();
            let path = self.dir.join(format!("{}.pvd", self.name));
            pvd::write_file(&path, &entries).map_err(out_err(&path))?;
        }
        Ok(())
    }

    /// Opens table `file` (a CSV whose first column is the step) with `header`, on rank 0:
    /// anew, or for a run resumed at step `cut` in the table's phase, cut back to the rows up
    /// to it (a killed run's later rows dropped; rows of an older build, with fewer columns,
    /// padded with empty ones; a missing file started anew). A table already open in this
    /// run (an earlier phase's) goes on as it is.
    pub fn open_table(
        &mut self,
        file: &str,
        header: &str,
        cut: Option<u64>,
    ) -> Result<(), HostError> {
        if self.rank != 0 || self.tables.iter().any(|(n, _)| n == file) {
            return Ok(());
        }
        use std::io::Write as _;
        let path = self.dir.join(file);
        let mut keep = format!("{header}\n");
        if let Some(step) = cut {
            let text = std::fs::read_to_string(&path).unwrap_or_default();
            let columns = header.split(',').count();
            for line in text.lines().skip(1) {
                let s: Option<u64> = line.split(',').next().and_then(|s| s.parse().ok());
                if s.is_some_and(|s| s <= step) {
                    keep.push_str(line);
                    for _ in line.split(',').count()..columns {
                        keep.push(',');
                    }
                    keep.push('\n');
                }
            }
        }
        atomic::write(&path, |w| w.write_all(keep.as_bytes())).map_err(out_err(&path))?;
        let f = std::fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .map_err(out_err(&path))?;
        self.tables
            .push((file.to_string(), std::io::BufWriter::new(f)));
        Ok(())
    }

    /// Appends `row` to table `file` (opened by [`Outputs::open_table`]) and flushes it; a
    /// no-op on ranks other than 0.
    pub fn table_row(&mut self, file: &str, row: &str) -> Result<(), HostError> {
        use std::io::Write as _;
        let path = self.dir.join(file);
        if let Some((_, w)) = self.tables.iter_mut().find(|(n, _)| n == file) {
            writeln!(w, "{row}")
                .and_then(|_| w.flush())
                .map_err(out_err(&path))?;
        }
        Ok(())
    }

    /// The file of an observer's view `view` of step `step`, relative to the folder:
    /// `pictures/NAME_STEP_VIEW.png`.
    pub fn picture_file(&self, step: u64, view: &str) -> String {
        format!("pictures/{}_{view}.png", self.stem(step))
    }

    /// Writes an observer's view `view` of step `step` ([`Outputs::picture_file`]; the
    /// caller draws it on rank 0).
    pub fn picture(
        &self,
        step: u64,
        view: &str,
        canvas: &picture::Canvas,
    ) -> Result<(), HostError> {
        let dir = self.dir.join("pictures");
        std::fs::create_dir_all(&dir).map_err(out_err(&dir))?;
        let path = self.dir.join(self.picture_file(step, view));
        canvas.write_png(&path).map_err(out_err(&path))
    }

    /// Writes an observer's figure `file` (`aperture.png`, `figure.png`) in the folder.
    pub fn figure(&self, file: &str, canvas: &picture::Canvas) -> Result<(), HostError> {
        let path = self.dir.join(file);
        canvas.write_png(&path).map_err(out_err(&path))
    }

    /// Appends a diagnostics row unless this step has one (the whole set's sums: a
    /// collective call when decomposed).
    pub fn diagnostics(
        &mut self,
        sim: &Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
    ) -> Result<(), HostError> {
        if self.last_row == Some(sim.steps()) {
            return Ok(());
        }
        let summary = eng.summary(sim)?;
        let path = self.dir.join("diagnostics.csv");
        if let Some(csv) = &mut self.csv {
            csv.row_of(sim, &summary).map_err(out_err(&path))?;
        }
        self.last_row = Some(sim.steps());
        Ok(())
    }

    /// Writes the checkpoint for `sim` atomically: the state (with the experiment's
    /// `walls` and Morris's cap), its `phase` and the protocol's own state. One process writes
    /// one file. Decomposed, every rank writes its own particles as a piece into
    /// `checkpoint-pieces/`, and rank 0 then writes `checkpoint.bin` as their manifest and
    /// removes the pieces no manifest names any more ([`crate::run::checkpoint`]): no rank
    /// holds more than its own particles, and a checkpoint of any rank count resumes on any
    /// other, or in one process.
    pub fn checkpoint(
        &mut self,
        sim: &Simulation<Buffers<'_>>,
        walls: &[WallDef],
        beta_max: f64,
        phase: u32,
        protocol: Vec<u8>,
        eng: &mut Engine<'_>,
    ) -> Result<PathBuf, HostError> {
        self.flush()?;
        let path = self.checkpoint_path();
        let mut ck = Checkpoint {
            scenario: self.scenario.clone(),
            run_id: self.run_id.clone(),
            phase,
            protocol,
            snapshots: self.snapshots.clone(),
            state: eng.capture_own(sim, walls, beta_max),
            version: crate::run::checkpoint::FORMAT_VERSION,
        };
        if eng.ranks() == 1 {
            ck.write(&path)?;
            // Pieces of an earlier decomposed checkpoint in this folder are stale now.
            self.remove_pieces(&[]);
        } else {
            ck.state.next_id = eng.max_u64(u64::from(ck.state.next_id))? as u32;
            let piece = checkpoint::write_piece(&self.dir, &ck, (self.rank, self.ranks))?;
            let entries = eng.gather_bytes(&encode_entry(&piece))?;
            if self.rank == 0 {
                let pieces = entries
                    .iter()
                    .map(|b| decode_entry(b, &path))
                    .collect::<Result<Vec<_>, _>>()?;
                let st = &mut ck.state;
                (st.pos, st.vel, st.kind, st.id) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
                st.acc = pieces.iter().all(|p| p.primed).then(Vec::new);
                ck.write_manifest(&path, &pieces)?;
                self.remove_pieces(&pieces);
            }
        }
        // No rank goes on believing in a checkpoint another failed to write: that rank's
        // error ends the job (`run::drive_on`), so the others' barrier fails instead of passing.
        eng.barrier()?;
        self.last_checkpoint = Some(path.clone());
        Ok(path)
    }

    /// Removes the files in `checkpoint-pieces/` that are not among `keep` (the pieces of
    /// the manifest just written), and the folder if nothing is left. Best effort: the new
    /// checkpoint has landed, so a file that cannot be removed is only noted.
    fn remove_pieces(&self, keep: &[checkpoint::Piece]) {
        let dir = self.dir.join(checkpoint::PIECES_DIR);
        let Ok(entries) = std::fs::read_dir(&dir) else {
            return;
        };
        let mut left = 0;
        for entry in entries.flatten() {
            let name = format!(
                "{}/{}",
                checkpoint::PIECES_DIR,
                entry.file_name().to_string_lossy()
            );
            if keep.iter().any(|p| p.file == name) {
                left += 1;
            } else if let Err(e) = std::fs::remove_file(entry.path()) {
                left += 1;
                crate::note!(
                    "could not remove the stale checkpoint piece {}: {e}",
                    entry.path().display()
                );
            }
        }
        if left == 0 {
            let _ = std::fs::remove_dir(&dir);
        }
    }

    /// Writes the state at a fault to `fault.vtu` (best effort) and returns its path.
    pub fn fault_snapshot(&mut self, sim: &Simulation<Buffers<'_>>) -> Option<PathBuf> {
        let _ = self.flush();
        let path = if self.ranks == 1 {
            self.dir.join("fault.vtu")
        } else {
            self.dir.join(format!("fault_r{}.vtu", self.rank))
        };
        self.write_vtu(&path, sim).ok().map(|_| path)
    }

    /// Appends a row to `balance.csv` (rank 0 of a decomposed run): the step, the imbalance
    /// of the bricks' work (busiest over mean) before and after a move of the cuts (empty
    /// when they stayed), and the cuts along `x` and `y`.
    pub fn balance_row(
        &mut self,
        step: u64,
        before: f64,
        after: Option<f64>,
        bricks: Option<&crate::decomp::Bricks>,
    ) -> Result<(), HostError> {
        if self.rank != 0 {
            return Ok(());
        }
        use std::io::Write as _;
        let path = self.dir.join("balance.csv");
        let fresh = !path.is_file();
        let mut f = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .map_err(out_err(&path))?;
        let cuts = |a: usize| {
            bricks.map_or(String::new(), |b| {
                b.cuts(a)
                    .iter()
                    .map(|c| format!("{c:.4}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            })
        };
        let mut text = String::new();
        if fresh {
            text.push_str("step,imbalance,imbalance_after,cuts_x,cuts_y\n");
        }
        text.push_str(&format!(
            "{step},{before:.4},{},{},{}\n",
            after.map_or(String::new(), |a| format!("{a:.4}")),
            cuts(0),
            cuts(1)
        ));
        f.write_all(text.as_bytes()).map_err(out_err(&path))
    }

    /// Flushes the diagnostics and the tables.
    pub fn flush(&mut self) -> Result<(), HostError> {
        use std::io::Write as _;
        for (n, w) in &mut self.tables {
            let path = self.dir.join(n.as_str());
            w.flush().map_err(out_err(&path))?;
        }
        let path = self.dir.join("diagnostics.csv");
        match &mut self.csv {
            Some(csv) => csv.flush().map_err(out_err(&path)),
            None => Ok(()),
        }
    }
}
