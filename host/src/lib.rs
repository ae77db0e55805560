//! # meniscus
//!
//! The host side of the meniscus workspace: it turns the allocation-free `meniscus-core` step
//! (MODEL.md's pairwise-force SPH, equations \[1\]-\[15\]) into a tool that runs described
//! experiments on all cores and leaves results ParaView and a person can read.
//!
//! * [`run`]: the one run driver that every simulation goes through (phases, operators,
//!   observers, checkpoints, fault detection, interruption), with the particle scenario's
//!   protocol; the invasion's is in [`fracture::invasion`].
//! * [`scenario`]: TOML scenario files (the schema), their checks, the built-ins, and the
//!   initial state of a particle scenario.
//! * [`output`]: what a run leaves: VTU, PVD, CSV, PNG pictures and plots, written
//!   atomically.
//! * [`fracture`]: self-affine surfaces, apertures, the invasion experiment.
//! * [`studies`]: the validation studies against theory.
//! * [`comm`]: the ranks' transport of a decomposed run (the [`comm::Comm`] trait; one rank,
//!   threads of this process, or MPI with the `mpi` feature).
//! * [`exec`]: a rayon executor for core's passes, bitwise equal to the serial step;
//!   [`mod@bench`]: `meniscus bench`; [`rng`]: seeded SplitMix64; [`memory`]: what the
//!   machine can give, checked before a size read from input is allocated.
//! * [`error`]: the typed errors.
#![deny(missing_docs)]
// `deny`, not `forbid`: the executors' `unsafe impl Executor` (the core's contract for the
// pair passes) are allowed one by one, each with its `SAFETY:` argument; nothing else is.
#![deny(unsafe_code)]
#![allow(clippy::std_instead_of_core, clippy::alloc_instead_of_core)]

/// A line on standard error, prefixed `[meniscus]`. Unlike `eprintln!` it never panics: a
/// closed or full standard error (`meniscus run 2>&1 | head -1`) loses the line, not the run.
#[macro_export]
macro_rules! note {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        if !$crate::notes_silenced() {
            let _ = writeln!(std::io::stderr(), "[meniscus] {}", format_args!($($t)*));
        }
    }};
}

static SILENT: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Silences [`note!`] in this process (the ranks other than 0 of an MPI run, so that a
/// message is printed once).
pub fn silence_notes() {
    SILENT.store(true, std::sync::atomic::Ordering::Relaxed);
}

/// Whether [`silence_notes`] was called.
#[doc(hidden)]
pub fn notes_silenced() -> bool {
    SILENT.load(std::sync::atomic::Ordering::Relaxed)
}

pub mod bench;
pub mod comm;
pub mod decomp;
pub mod error;
pub mod exec;
pub mod experiment;
pub mod fracture;
pub mod memory;
pub mod observe;
pub mod ops;
pub mod output;
pub mod relperm;
pub mod retention;
pub mod rng;
pub mod run;
pub mod scenario;
pub mod studies;

pub use error::{CheckpointError, Fault, HostError, ScenarioError};
pub use exec::Rayon;
pub use scenario::check::Experiment;
pub use scenario::Scenario;

/// Reads a particle scenario from a file path, or a built-in by name (an invasion is refused
/// with a pointer to [`load_scenario_file`]).
pub fn load_scenario(arg: &str) -> Result<Scenario, ScenarioError> {
    load(arg, Scenario::from_toml)
}

/// Reads a scenario of either form ([`scenario::ScenarioFile`]: particles, or a fracture
/// invasion with an `[invasion]` table) from a file path, or a built-in by name.
pub fn load_scenario_file(arg: &str) -> Result<scenario::ScenarioFile, ScenarioError> {
    load(arg, scenario::ScenarioFile::from_toml)
}

/// Reads a scenario of either form from a file path or a built-in name, with `--set`
/// overrides applied ([`scenario::with_overrides`]) before it is read and checked.
pub fn load_scenario_with(
    arg: &str,
    sets: &[String],
) -> Result<scenario::ScenarioFile, ScenarioError> {
    let mut s = load(arg, |text| {
        scenario::ScenarioFile::from_toml(&scenario::with_overrides(text, sets)?)
    })?;
    // The files a scenario file names are relative to it.
    let base = std::path::Path::new(arg)
        .parent()
        .filter(|_| std::path::Path::new(arg).is_file());
    if let (Some(base), scenario::ScenarioFile::Invasion(inv)) = (base, &mut s) {
        if let Some(m) = inv.invasion.fracture.measured.as_mut() {
            for p in [&mut m.aperture, &mut m.lower, &mut m.upper]
                .into_iter()
                .flatten()
            {
                if p.is_relative() {
                    *p = base.join(&*p);
                }
            }
        }
    }
    Ok(s)
}

fn load<T>(arg: &str, read: impl Fn(&str) -> Result<T, ScenarioError>) -> Result<T, ScenarioError> {
    let path = std::path::Path::new(arg);
    if path.is_file() {
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Io {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        return read(&text).map_err(|e| match e {
            ScenarioError::Parse(m) => ScenarioError::Parse(format!("{}: {m}", path.display())),
            other => other,
        });
    }
    match scenario::builtin::text(arg) {
        Some(text) => read(text),
        None => Err(ScenarioError::Unknown(arg.to_string())),
    }
}
