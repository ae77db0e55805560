//! The host's typed errors: one enum per concern, all of them naming what went wrong and where.

use std::path::PathBuf;

/// A scenario that cannot run: found before anything runs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// TOML syntax, an unknown key, a missing key or a wrong type (toml's message names the
    /// key and the line).
    #[error("{0}")]
    Parse(String),
    /// A value outside what is allowed.
    #[error("`{key}` = {value} is not allowed: {allowed}")]
    Invalid {
        /// The dotted key (`particles\[0\].spacing`).
        key: String,
        /// The value as written.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// A key that this combination of settings needs.
    #[error("`{key}` is missing: {needed}")]
    Missing {
        /// The dotted key.
        key: String,
        /// Why it is needed.
        needed: String,
    },
    /// Not a built-in scenario name nor a readable file.
    #[error("`{0}` is neither a scenario file nor a built-in scenario (see `meniscus scenarios`)")]
    Unknown(String),
    /// The file could not be read.
    #[error("cannot read {path}: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The reason.
        message: String,
    },
}

impl ScenarioError {
    /// Shorthand for [`ScenarioError::Invalid`].
    pub fn invalid(
        key: impl Into<String>,
        value: impl std::fmt::Display,
        allowed: impl Into<String>,
    ) -> Self {
        ScenarioError::Invalid {
            key: key.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }

    /// Shorthand for [`ScenarioError::Missing`].
    pub fn missing(key: impl Into<String>, needed: impl Into<String>) -> Self {
        ScenarioError::Missing {
            key: key.into(),
            needed: needed.into(),
        }
    }
}

/// A checkpoint that cannot be read or written. A failed read changes nothing.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CheckpointError {
    /// Reading or writing failed.
    #[error("checkpoint {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The reason.
        #[source]
        source: std::io::Error,
    },
    /// Not a meniscus checkpoint.
    #[error("checkpoint {path}: not a meniscus checkpoint (bad magic bytes)")]
    NotACheckpoint {
        /// The file.
        path: PathBuf,
    },
    /// Written by a different format version.
    #[error(
        "checkpoint {path}: format version {found}, this meniscus reads versions {oldest} to {supported}",
        oldest = crate::run::checkpoint::OLDEST_VERSION
    )]
    WrongVersion {
        /// The file.
        path: PathBuf,
        /// The version in the file.
        found: u32,
        /// The version this build reads.
        supported: u32,
    },
    /// Shorter than its header says.
    #[error("checkpoint {path}: truncated ({got} bytes, {expected} expected)")]
    Truncated {
        /// The file.
        path: PathBuf,
        /// Bytes the header announces.
        expected: u64,
        /// Bytes present.
        got: u64,
    },
    /// The checksum does not match: the file is corrupted.
    #[error("checkpoint {path}: checksum mismatch (stored {stored:08x}, computed {computed:08x}): the file is corrupted")]
    Corrupted {
        /// The file.
        path: PathBuf,
        /// Stored CRC-32.
        stored: u32,
        /// Computed CRC-32.
        computed: u32,
    },
    /// The checksum matches but the content is inconsistent.
    #[error("checkpoint {path}: malformed content: {what}")]
    Malformed {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        what: String,
    },
}

/// Why a run stopped early with a fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Fault {
    /// The core reported a failed step.
    #[error("step {step}: {message}")]
    Step {
        /// The step.
        step: u64,
        /// The core's message, with the likely cause.
        message: String,
    },
    /// A particle left a non-periodic axis of the domain far behind.
    #[error(
        "step {step}: particle {particle} ({kind}) is at {position} on {axis}, {distance:.3} beyond the domain [{lo}, {hi}): a wall is missing or leaks, or the time step is too large"
    )]
    LeftDomain {
        /// The step.
        step: u64,
        /// The particle index.
        particle: usize,
        /// Its kind's name.
        kind: String,
        /// The axis name.
        axis: &'static str,
        /// Its coordinate.
        position: f64,
        /// How far outside.
        distance: f64,
        /// The domain's lower bound on that axis.
        lo: f64,
        /// The upper bound.
        hi: f64,
    },
    /// An operator of the experiment failed or found the run inconsistent (a mass balance
    /// that does not close, more particles removed in a step than can move there).
    #[error("step {step}: {message}")]
    Operator {
        /// The step.
        step: u64,
        /// What went wrong and the likely cause.
        message: String,
    },
    /// Another rank of a decomposed run found a fault (its message, as that rank reported it).
    #[error("on rank {rank}: {message}")]
    OnRank {
        /// The rank that found it.
        rank: usize,
        /// Its fault.
        message: String,
    },
    /// A density past the equation of state's co-volume limit.
    #[error(
        "step {step}: particle {particle} ({kind}) at ({:.3}, {:.3}, {:.3}) has density {density:.4}, beyond {limit:.4}, 10% past the EOS's co-volume pole 1/covolume: the fluid is crushed, likely the time step is too large for the sound speed, or particles start too close", position.x, position.y, position.z
    )]
    Density {
        /// The step.
        step: u64,
        /// The particle index.
        particle: usize,
        /// Its kind's name.
        kind: String,
        /// Its position.
        position: meniscus_core::DVec3,
        /// Its density.
        density: f64,
        /// The EOS limit.
        limit: f64,
    },
}

/// Anything that ends a command with an error.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum HostError {
    /// See [`ScenarioError`].
    #[error("scenario: {0}")]
    Scenario(#[from] ScenarioError),
    /// See [`CheckpointError`].
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// The core rejected a setting.
    #[error("setting rejected by the solver: {0}")]
    Core(String),
    /// An output file could not be written.
    #[error("cannot write {path}: {source}")]
    Output {
        /// The file.
        path: PathBuf,
        /// The reason.
        #[source]
        source: std::io::Error,
    },
    /// A size read from input (an option, a file) that needs more memory than the machine
    /// has ([`crate::memory`]): the option or key, the estimate and the fix.
    #[error("not enough memory: {0}")]
    Memory(String),
    /// An output folder that this run may not write into.
    #[error("output folder {dir}: {message}")]
    Folder {
        /// The folder.
        dir: PathBuf,
        /// Why, and the fix.
        message: String,
    },
    /// The ranks of a decomposed run could not communicate, or one of them gave up.
    #[error("between the ranks of the run: {0}")]
    Comm(#[from] crate::comm::CommError),
    /// The thread pool could not start.
    #[error(transparent)]
    Pool(#[from] crate::exec::PoolError),
    /// A fracture invasion cannot be set up.
    #[error(transparent)]
    Invasion(#[from] crate::fracture::invasion::InvasionError),
    /// Writing an output failed during a run (a full disk); the last good checkpoint is
    /// kept.
    #[error("{error}{}", match checkpoint { Some(p) => format!("\nthe last good checkpoint is {}: resume with `{}`", p.display(), crate::run::manifest::resume_command(p)), None => String::from("\nno checkpoint was written yet") })]
    Interrupted {
        /// What failed.
        error: Box<HostError>,
        /// The last good checkpoint.
        checkpoint: Option<PathBuf>,
    },
    /// The run went unstable; the last good checkpoint is kept.
    #[error("the run stopped: {fault}{}", match checkpoint { Some(p) => format!("\nthe last good checkpoint is {}", p.display()), None => String::from("\nno checkpoint was written before the fault") })]
    Fault {
        /// What went wrong.
        fault: Fault,
        /// The last good checkpoint.
        checkpoint: Option<PathBuf>,
    },
}
