//! # meniscus
//!
//! The host side of the meniscus workspace: it turns the allocation-free `meniscus-core` step
//! (MODEL.md's pairwise-force SPH, equations [1]-[15]) into a tool that runs described
//! experiments on all cores and leaves results ParaView and a person can read.
//!
//! * [`exec`]: a rayon executor for core's passes, bitwise equal to the serial step.
//! * [`scenario`], [`validate`], [`builtin`]: TOML scenario files, their checks, the built-ins.
//! * [`setup`], [`state`], [`storage`], [`rng`]: from a scenario to a live simulation.
//! * [`run`]: the one run driver (phases, operators, observers, checkpoints, faults,
//!   interruption) that every simulation goes through; [`health`], [`progress`],
//!   [`interrupt`]: its fault detection, progress display and Ctrl-C/SIGTERM.
//! * [`output`], [`vtu`], [`pvd`], [`diagnostics`], [`picture`], [`font`]: what a run leaves.
//! * [`atomic`]: whole files written to a temporary name and renamed.
//! * [`checkpoint`]: binary, versioned, checksummed, atomically written checkpoints.
//! * [`error`]: the typed errors.
#![deny(missing_docs)]
#![forbid(unsafe_code)]
#![allow(clippy::std_instead_of_core, clippy::alloc_instead_of_core)]

/// A line on standard error, prefixed `[meniscus]`. Unlike `eprintln!` it never panics: a
/// closed or full standard error (`meniscus run 2>&1 | head -1`) loses the line, not the run.
#[macro_export]
macro_rules! note {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), "[meniscus] {}", format_args!($($t)*));
    }};
}

pub mod atomic;
pub mod bench;
pub mod builtin;
pub mod checkpoint;
pub mod diagnostics;
pub mod error;
pub mod exec;
pub mod font;
pub mod fracture;
pub mod health;
pub mod interrupt;
pub mod output;
pub mod picture;
pub mod plot;
pub mod progress;
pub mod pvd;
pub mod rng;
pub mod run;
pub mod scenario;
pub mod setup;
pub mod state;
pub mod storage;
pub mod studies;
pub mod validate;
pub mod vtu;

pub use error::{CheckpointError, Fault, HostError, ScenarioError};
pub use exec::Rayon;
pub use scenario::Scenario;
pub use validate::Experiment;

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
    load(arg, |text| {
        scenario::ScenarioFile::from_toml(&scenario::with_overrides(text, sets)?)
    })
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
    match builtin::text(arg) {
        Some(text) => read(text),
        None => Err(ScenarioError::Unknown(arg.to_string())),
    }
}
