//! Small typed errors, one enum per operation. None of them allocates; a rejected particle,
//! kind or wall is handed back to the caller.

use crate::kinds::Kind;
use crate::sim::Particle;
use crate::walls::Wall;
use core::fmt;

/// An invalid simulation setting or buffer, found before anything runs.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum ConfigError {
    /// `field` is NaN or infinite.
    NonFinite {
        /// The setting, as a dotted path (`eos.kt`).
        field: &'static str,
    },
    /// `field` is outside what is allowed.
    OutOfRange {
        /// The setting.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What is allowed.
        allowed: &'static str,
    },
    /// A periodic axis is shorter than three kernel supports (three cells are needed).
    PeriodicAxisTooShort {
        /// 0, 1 or 2 for x, y, z.
        axis: usize,
        /// The axis length.
        length: f64,
        /// The smallest allowed length.
        minimum: f64,
    },
    /// A lent buffer is too short for the requested capacity.
    BufferTooSmall {
        /// Which buffer.
        buffer: &'static str,
        /// Its needed length.
        needed: usize,
        /// Its length.
        got: usize,
    },
    /// Caller memory for [`crate::storage::Buffers::in_memory`] that is not aligned enough.
    Misaligned {
        /// Its address.
        address: usize,
        /// The alignment needed ([`crate::storage::Buffers::ALIGN`]).
        align: usize,
    },
    /// A particle index at or past the number of particles.
    NoSuchParticle {
        /// The index.
        index: usize,
        /// The number of particles.
        len: usize,
    },
    /// A 2D simulation got a non-zero `z` component in `field`.
    OutOfPlane {
        /// The setting or argument.
        field: &'static str,
    },
    /// A slice that must hold exactly one value per particle has another length (longer or
    /// shorter).
    LengthMismatch {
        /// Which slice.
        what: &'static str,
        /// Its needed length (the number of particles).
        expected: usize,
        /// Its length.
        got: usize,
    },
    /// The time step is above [`crate::Config::max_dt`], Morris's sound-speed limit at the
    /// smallest sound speed of the fluid: no state can be stepped stably with it.
    TimeStepTooLarge {
        /// The step asked for.
        dt: f64,
        /// The largest accepted step.
        limit: f64,
    },
    /// The domain needs more neighbour cells than the cell buffers hold.
    TooManyCells {
        /// Cells the domain needs (`usize::MAX`: more than can be counted).
        needed: usize,
        /// Cells the buffers hold.
        capacity: usize,
    },
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ConfigError::NonFinite { field } => write!(f, "{field} must be a finite number"),
            ConfigError::OutOfRange { field, value, allowed } => {
                write!(f, "{field} = {value} is out of range: {allowed}")
            }
            ConfigError::PeriodicAxisTooShort { axis, length, minimum } => write!(
                f,
                "periodic axis {} has length {length}; it must be at least {minimum} (three kernel supports)",
                ["x", "y", "z"][*axis]
            ),
            ConfigError::BufferTooSmall { buffer, needed, got } => {
                write!(f, "buffer `{buffer}` holds {got} items; {needed} are needed")
            }
            ConfigError::Misaligned { address, align } => write!(
                f,
                "memory at {address:#x} is not aligned to {align} bytes"
            ),
            ConfigError::NoSuchParticle { index, len } => write!(
                f,
                "particle index {index} is out of range: there are {len} particles"
            ),
            ConfigError::OutOfPlane { field } => {
                write!(f, "{field} must have z = 0 in a 2D simulation")
            }
            ConfigError::LengthMismatch { what, expected, got } => write!(
                f,
                "`{what}` holds {got} values; exactly {expected} (one per particle) are needed"
            ),
            ConfigError::TimeStepTooLarge { dt, limit } => write!(
                f,
                "dt = {} is above {}, Morris's sound-speed limit 0.25 h / sqrt(kT) at the smallest sound speed of this fluid: use a smaller dt",
                Short(*dt),
                Short(*limit)
            ),
            ConfigError::TooManyCells { needed: usize::MAX, capacity } => write!(
                f,
                "the domain needs more neighbour cells than can be counted; the cell capacity is {capacity}: use a larger h or shrink the domain"
            ),
            ConfigError::TooManyCells { needed, capacity } => write!(
                f,
                "the domain needs {needed} neighbour cells but the cell capacity is {capacity}: raise the cell capacity, use a larger h or shrink the domain"
            ),
        }
    }
}

impl core::error::Error for ConfigError {}

/// A number as a person writes it: plain between 1e-4 and 1e6, in exponent form otherwise
/// (Rust's `{}` writes `1e300` with 301 digits).
struct Short(f64);

impl fmt::Display for Short {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let a = self.0.abs();
        if a == 0.0 || (1e-4..1e6).contains(&a) || !a.is_finite() {
            write!(f, "{}", self.0)
        } else {
            write!(f, "{:e}", self.0)
        }
    }
}

/// Why a particle was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum AddErrorKind {
    /// The particle buffers are full.
    Full,
    /// A position or velocity component is NaN or infinite.
    NonFinite,
    /// The particle's kind is not in the kind table.
    UnknownKind,
    /// A 2D simulation got a non-zero `z` position or velocity.
    OutOfPlane,
    /// A coordinate on a periodic axis is finite but so far outside the box that wrapping it
    /// back into the box overflows or loses it (`x = -f64::MAX`).
    CannotWrap,
}

/// A rejected particle, handed back.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AddError {
    /// Why.
    pub kind: AddErrorKind,
    /// The particle that was not added.
    pub particle: Particle,
}

impl fmt::Display for AddError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.kind {
            AddErrorKind::Full => write!(
                f,
                "particle capacity reached: make the simulation with a larger capacity"
            ),
            AddErrorKind::NonFinite => write!(f, "particle position or velocity is not finite"),
            AddErrorKind::UnknownKind => {
                write!(f, "particle kind {} is not defined", self.particle.kind.0)
            }
            AddErrorKind::OutOfPlane => {
                write!(f, "a 2D simulation needs z = 0 for position and velocity")
            }
            AddErrorKind::CannotWrap => write!(
                f,
                "particle position is too far outside the box to be wrapped into it along a periodic axis"
            ),
        }
    }
}

impl core::error::Error for AddError {}

/// A rejected kind or interaction.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum KindError {
    /// All [`crate::kinds::MAX_KINDS`] kinds are taken; the kind is handed back.
    Full(Kind),
    /// A kind index that is not defined.
    Unknown(u8),
    /// A mass, viscosity or interaction strength that is invalid.
    Invalid {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What is allowed.
        allowed: &'static str,
    },
}

impl fmt::Display for KindError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            KindError::Full(_) => write!(f, "at most {} kinds", crate::kinds::MAX_KINDS),
            KindError::Unknown(k) => write!(f, "kind {k} is not defined"),
            KindError::Invalid {
                field,
                value,
                allowed,
            } => write!(f, "{field} = {value}: {allowed}"),
        }
    }
}

impl core::error::Error for KindError {}

/// A rejected wall.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum WallError {
    /// The wall list of this type is full; the wall is handed back (as it would have been
    /// stored: its normal or axis normalised).
    Full(Wall),
    /// A wall parameter is NaN, infinite or out of range.
    Invalid {
        /// The field.
        field: &'static str,
        /// What is allowed.
        allowed: &'static str,
    },
}

impl fmt::Display for WallError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            WallError::Full(w) => write!(f, "no room for another {} wall", w.type_name()),
            WallError::Invalid { field, allowed } => write!(f, "wall {field}: {allowed}"),
        }
    }
}

impl core::error::Error for WallError {}

/// A step that could not be completed; the state is that after the failing step.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum StepError {
    /// The time step is not positive and finite.
    BadTimeStep(f64),
    /// A position, velocity or acceleration became NaN or infinite.
    NonFinite {
        /// The step number at which it happened.
        step: u64,
        /// The particle index.
        particle: usize,
    },
}

impl fmt::Display for StepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StepError::BadTimeStep(dt) => write!(f, "time step {dt} must be positive and finite"),
            StepError::NonFinite { step, particle } => write!(
                f,
                "particle {particle} has a non-finite position, velocity or acceleration at step {step}: the time step is probably too large for the sound speed or the forces"
            ),
        }
    }
}

impl core::error::Error for StepError {}

/// Helper: a finite-and-in-range check producing [`ConfigError`].
pub(crate) fn check(
    field: &'static str,
    value: f64,
    ok: bool,
    allowed: &'static str,
) -> Result<(), ConfigError> {
    if !value.is_finite() {
        Err(ConfigError::NonFinite { field })
    } else if !ok {
        Err(ConfigError::OutOfRange {
            field,
            value,
            allowed,
        })
    } else {
        Ok(())
    }
}
