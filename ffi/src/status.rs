//! The status every exported function returns (STYLE.md practice 8), and how core errors map
//! onto it. Values are stable: new statuses are only ever appended.

use crate::message::Message;
use core::ffi::c_char;
use core::fmt;
use meniscus_core::error::{AddError, AddErrorKind, ConfigError, KindError, StepError};

/// The result of every `meniscus_*` function. `MENISCUS_STATUS_OK` (0) is success; any other
/// value is a failure whose message `meniscus_last_error` copies out.
#[allow(non_camel_case_types)]
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum meniscus_status {
    /// Success.
    Ok = 0,
    /// A required pointer argument was NULL.
    NullParameter = 1,
    /// A setting or argument is NaN, infinite or out of range (the message names it).
    InvalidParameter = 2,
    /// A caller buffer (an output array, or the memory for `meniscus_sim_init_in`) is too small.
    BufferTooSmall = 3,
    /// The memory given to `meniscus_sim_init_in` is not aligned to `MENISCUS_SIM_ALIGN`.
    Misaligned = 4,
    /// The cell capacity is below the number of neighbour cells the box needs.
    CapacityTooSmall = 5,
    /// The particle capacity or the kind table (`MENISCUS_MAX_KINDS`) is full.
    Full = 6,
    /// A kind index that was not added.
    UnknownKind = 7,
    /// A step produced a non-finite position, velocity or acceleration (the time step is
    /// probably too large); the state is that after the failing step.
    StepFailed = 8,
    /// The handle is not a live simulation (already freed, or never made).
    InvalidHandle = 9,
    /// The heap allocation for `meniscus_sim_new` failed.
    AllocationFailed = 10,
    /// Scenario text that is not valid (not UTF-8, or rejected by the scenario parser).
    InvalidScenario = 11,
    /// The operation needs a part of meniscus this library was built without (scenario files
    /// and checkpoints need the host crate).
    Unsupported = 12,
    /// A file could not be read or written.
    IoError = 13,
    /// A checkpoint that is not valid.
    InvalidCheckpoint = 14,
    /// A Rust panic was caught at the boundary (a bug in meniscus: please report it). A handle
    /// that panicked is poisoned: every later call on it returns this status; free it.
    Panic = 15,
}

impl meniscus_status {
    /// A NUL-terminated, static description.
    pub(crate) const fn describe(self) -> &'static str {
        match self {
            meniscus_status::Ok => "ok\0",
            meniscus_status::NullParameter => "a required pointer argument was NULL\0",
            meniscus_status::InvalidParameter => "invalid parameter\0",
            meniscus_status::BufferTooSmall => "buffer too small\0",
            meniscus_status::Misaligned => "memory not aligned to MENISCUS_SIM_ALIGN\0",
            meniscus_status::CapacityTooSmall => "cell capacity too small for the box\0",
            meniscus_status::Full => "capacity reached\0",
            meniscus_status::UnknownKind => "unknown particle kind\0",
            meniscus_status::StepFailed => "step produced non-finite values\0",
            meniscus_status::InvalidHandle => "not a live simulation handle\0",
            meniscus_status::AllocationFailed => "allocation failed\0",
            meniscus_status::InvalidScenario => "invalid scenario\0",
            meniscus_status::Unsupported => "not supported by this build\0",
            meniscus_status::IoError => "input/output error\0",
            meniscus_status::InvalidCheckpoint => "invalid checkpoint\0",
            meniscus_status::Panic => "internal panic\0",
        }
    }
}

/// A static, NUL-terminated description of `status` (never NULL; unknown values give
/// "unknown status"). The pointer stays valid for the life of the program.
///
/// Thread safety: safe to call from any thread at any time.
#[unsafe(no_mangle)]
pub extern "C" fn meniscus_status_str(status: u32) -> *const c_char {
    let s = ALL
        .iter()
        .find(|s| **s as u32 == status)
        .map_or("unknown status\0", |s| s.describe());
    s.as_ptr().cast()
}

const ALL: [meniscus_status; 16] = [
    meniscus_status::Ok,
    meniscus_status::NullParameter,
    meniscus_status::InvalidParameter,
    meniscus_status::BufferTooSmall,
    meniscus_status::Misaligned,
    meniscus_status::CapacityTooSmall,
    meniscus_status::Full,
    meniscus_status::UnknownKind,
    meniscus_status::StepFailed,
    meniscus_status::InvalidHandle,
    meniscus_status::AllocationFailed,
    meniscus_status::InvalidScenario,
    meniscus_status::Unsupported,
    meniscus_status::IoError,
    meniscus_status::InvalidCheckpoint,
    meniscus_status::Panic,
];

/// A failed call: its status and message.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Failure {
    pub status: meniscus_status,
    pub message: Message,
}

impl Failure {
    /// A failure with a formatted message.
    pub fn new(status: meniscus_status, args: fmt::Arguments<'_>) -> Self {
        Failure {
            status,
            message: Message::format(args),
        }
    }
}

/// `Err(Failure::new(status, format_args!(..)))`.
macro_rules! fail {
    (@$status:expr, $($arg:tt)*) => {
        Err($crate::status::Failure::new($status, format_args!($($arg)*)))
    };
    ($status:ident, $($arg:tt)*) => {
        Err($crate::status::Failure::new(
            $crate::status::meniscus_status::$status,
            format_args!($($arg)*),
        ))
    };
}
pub(crate) use fail;

impl From<ConfigError> for Failure {
    fn from(e: ConfigError) -> Self {
        let status = match e {
            ConfigError::BufferTooSmall { .. } => meniscus_status::BufferTooSmall,
            ConfigError::TooManyCells { .. } => meniscus_status::CapacityTooSmall,
            _ => meniscus_status::InvalidParameter,
        };
        Failure::new(status, format_args!("{e}"))
    }
}

impl From<KindError> for Failure {
    fn from(e: KindError) -> Self {
        let status = match e {
            KindError::Full(_) => meniscus_status::Full,
            KindError::Unknown(_) => meniscus_status::UnknownKind,
            _ => meniscus_status::InvalidParameter,
        };
        Failure::new(status, format_args!("{e}"))
    }
}

impl From<AddError> for Failure {
    fn from(e: AddError) -> Self {
        let status = match e.kind {
            AddErrorKind::Full => meniscus_status::Full,
            AddErrorKind::UnknownKind => meniscus_status::UnknownKind,
            _ => meniscus_status::InvalidParameter,
        };
        Failure::new(status, format_args!("{e}"))
    }
}

impl From<StepError> for Failure {
    fn from(e: StepError) -> Self {
        let status = match e {
            StepError::NonFinite { .. } => meniscus_status::StepFailed,
            _ => meniscus_status::InvalidParameter,
        };
        Failure::new(status, format_args!("{e}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statuses_are_distinct_and_described() {
        for (i, s) in ALL.iter().enumerate() {
            assert_eq!(*s as u32, i as u32);
            assert!(s.describe().ends_with('\0'));
            assert_eq!(meniscus_status_str(*s as u32), s.describe().as_ptr().cast());
        }
        // SAFETY: `meniscus_status_str` returns a static NUL-terminated string for any code.
        let unknown = unsafe { core::ffi::CStr::from_ptr(meniscus_status_str(9999)) };
        assert_eq!(unknown.to_str().unwrap(), "unknown status");
    }
}
