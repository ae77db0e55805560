//! `diagnostics.csv`: one row per diagnostics interval with the time, step, Δt, kinetic energy
//! `Σ ½ m v²`, the momentum `Σ m v` (conserved to round-off without walls and gravity, MODEL.md
//! "Validation targets"), the count of each kind (mass conservation) and the largest speed,
//! from the core's [`meniscus_core::diagnostics::Summary`].

use meniscus_core::diagnostics::Summary;
use meniscus_core::storage::Buffers;
use meniscus_core::Simulation;
use std::fs::{File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::Path;

/// An open diagnostics file.
#[derive(Debug)]
pub struct DiagnosticsCsv {
    out: BufWriter<File>,
}

/// The header row for these kind names.
pub fn header(kind_names: &[String]) -> String {
    let mut h = String::from("time,step,dt,kinetic_energy,momentum_x,momentum_y,momentum_z");
    for n in kind_names {
        h.push_str(",count_");
        h.push_str(n);
    }
    h.push_str(",max_speed");
    h
}

impl DiagnosticsCsv {
    /// Starts a new file with its header.
    pub fn create(path: &Path, kind_names: &[String]) -> io::Result<Self> {
        let mut out = BufWriter::new(File::create(path)?);
        writeln!(out, "{}", header(kind_names))?;
        Ok(DiagnosticsCsv { out })
    }

    /// Continues an existing file after `step`: rows of later steps (written after the
    /// checkpoint by a run that then stopped) are dropped; `None` drops every row. A
    /// missing file is started anew.
    pub fn resume(path: &Path, kind_names: &[String], step: Option<u64>) -> io::Result<Self> {
        let Ok(text) = std::fs::read_to_string(path) else {
            return Self::create(path, kind_names);
        };
        let mut keep = String::new();
        let mut lines = text.lines();
        match lines.next() {
            Some(h) if h == header(kind_names) => {
                keep.push_str(h);
                keep.push('\n');
            }
            _ => return Self::create(path, kind_names),
        }
        for line in lines {
            let s: Option<u64> = line.split(',').nth(1).and_then(|s| s.parse().ok());
            if s.is_some_and(|s| step.is_some_and(|step| s <= step)) {
                keep.push_str(line);
                keep.push('\n');
            }
        }
        std::fs::write(path, keep)?;
        let out = BufWriter::new(OpenOptions::new().append(true).open(path)?);
        Ok(DiagnosticsCsv { out })
    }

    /// Appends the row for `sim`'s current state.
    pub fn row(&mut self, sim: &Simulation<Buffers<'_>>) -> io::Result<()> {
        self.row_of(sim, &sim.summary())
    }

    /// Appends the row for `sim`'s time, step and `dt` with the diagnostics `s` (the whole
    /// set's, reduced over the ranks of a decomposed run).
    pub fn row_of(&mut self, sim: &Simulation<Buffers<'_>>, s: &Summary) -> io::Result<()> {
        write!(
            self.out,
            "{},{},{},{},{},{},{}",
            sim.time(),
            sim.steps(),
            sim.config().dt,
            s.kinetic_energy,
            s.momentum.x,
            s.momentum.y,
            s.momentum.z
        )?;
        for c in &s.count_per_kind[..sim.kinds().len()] {
            write!(self.out, ",{c}")?;
        }
        writeln!(self.out, ",{}", s.max_speed)
    }

    /// Flushes to disk.
    pub fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }
}
