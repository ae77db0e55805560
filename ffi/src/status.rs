//! The status every exported function returns, and how core errors map
//! onto it. Values are stable: new statuses are only ever appended.

use crate::message::Message;
use core::ffi::c_char;
use core::fmt;
use meniscus_core::error::{AddError, AddErrorKind, ConfigError, KindError, StepError};

/// The result of every `meniscus_*` function that can fail: `MENISCUS_STATUS_OK` (0) is
/// success; any other value is a failure whose message `meniscus_last_error` copies out.
/// A plain `uint32_t` with one constant per status (not a C enum, so the header is the same
/// in C and C++); values are stable and new ones are only appended.
#[allow(non_camel_case_types)]
pub type meniscus_status = u32;

/// Success.
pub const MENISCUS_STATUS_OK: meniscus_status = 0;

/// A required pointer argument was NULL.
pub const MENISCUS_STATUS_NULL_PARAMETER: meniscus_status = 1;

/// A setting or argument is NaN, infinite or out of range (the message names it).
pub const MENISCUS_STATUS_INVALID_PARAMETER: meniscus_status = 2;

/// A caller buffer (an output array, or the memory for `meniscus_sim_init_in`) is too small.
pub const MENISCUS_STATUS_BUFFER_TOO_SMALL: meniscus_status = 3;

/// The memory given to `meniscus_sim_init_in` is not aligned to `MENISCUS_SIM_ALIGN`.
pub const MENISCUS_STATUS_MISALIGNED: meniscus_status = 4;

/// The cell capacity is below the number of neighbour cells the box needs.
pub const MENISCUS_STATUS_CAPACITY_TOO_SMALL: meniscus_status = 5;

/// The particle capacity or the kind table (`MENISCUS_MAX_KINDS`) is full.
pub const MENISCUS_STATUS_FULL: meniscus_status = 6;

/// A kind index that was not added.
pub const MENISCUS_STATUS_UNKNOWN_KIND: meniscus_status = 7;

/// A step produced a non-finite position, velocity or acceleration (the time step is
/// probably too large); the state is that after the failing step.
pub const MENISCUS_STATUS_STEP_FAILED: meniscus_status = 8;

/// The handle is not a live simulation: freed in caller memory (`meniscus_sim_init_in`),
/// or memory that never held one. A freed heap handle is not detected: using it is
/// undefined behaviour.
pub const MENISCUS_STATUS_INVALID_HANDLE: meniscus_status = 9;

/// The heap allocation for `meniscus_sim_new` failed.
pub const MENISCUS_STATUS_ALLOCATION_FAILED: meniscus_status = 10;

/// Scenario text that is not valid (not UTF-8, or rejected by the scenario parser).
pub const MENISCUS_STATUS_INVALID_SCENARIO: meniscus_status = 11;

/// The operation needs a part of meniscus this library was built without (scenario files
/// and checkpoints need the host crate).
pub const MENISCUS_STATUS_UNSUPPORTED: meniscus_status = 12;

/// A file could not be read or written.
pub const MENISCUS_STATUS_IO_ERROR: meniscus_status = 13;

/// A checkpoint that is not valid.
pub const MENISCUS_STATUS_INVALID_CHECKPOINT: meniscus_status = 14;

/// A Rust panic was caught at the boundary (a bug in meniscus: please report it). A handle
/// that panicked is poisoned: every later call on it returns this status; free it.
pub const MENISCUS_STATUS_PANIC: meniscus_status = 15;

/// The statuses inside the library (`Failure`), one per `MENISCUS_STATUS_*` constant.
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Status {
    /// `MENISCUS_STATUS_OK`.
    Ok = MENISCUS_STATUS_OK,
    /// `MENISCUS_STATUS_NULL_PARAMETER`.
    NullParameter = MENISCUS_STATUS_NULL_PARAMETER,
    /// `MENISCUS_STATUS_INVALID_PARAMETER`.
    InvalidParameter = MENISCUS_STATUS_INVALID_PARAMETER,
    /// `MENISCUS_STATUS_BUFFER_TOO_SMALL`.
    BufferTooSmall = MENISCUS_STATUS_BUFFER_TOO_SMALL,
    /// `MENISCUS_STATUS_MISALIGNED`.
    Misaligned = MENISCUS_STATUS_MISALIGNED,
    /// `MENISCUS_STATUS_CAPACITY_TOO_SMALL`.
    CapacityTooSmall = MENISCUS_STATUS_CAPACITY_TOO_SMALL,
    /// `MENISCUS_STATUS_FULL`.
    Full = MENISCUS_STATUS_FULL,
    /// `MENISCUS_STATUS_UNKNOWN_KIND`.
    UnknownKind = MENISCUS_STATUS_UNKNOWN_KIND,
    /// `MENISCUS_STATUS_STEP_FAILED`.
    StepFailed = MENISCUS_STATUS_STEP_FAILED,
    /// `MENISCUS_STATUS_INVALID_HANDLE`.
    InvalidHandle = MENISCUS_STATUS_INVALID_HANDLE,
    /// `MENISCUS_STATUS_ALLOCATION_FAILED`.
    AllocationFailed = MENISCUS_STATUS_ALLOCATION_FAILED,
    /// `MENISCUS_STATUS_INVALID_SCENARIO`.
    InvalidScenario = MENISCUS_STATUS_INVALID_SCENARIO,
    /// `MENISCUS_STATUS_UNSUPPORTED`.
    Unsupported = MENISCUS_STATUS_UNSUPPORTED,
    /// `MENISCUS_STATUS_IO_ERROR`.
    IoError = MENISCUS_STATUS_IO_ERROR,
    /// `MENISCUS_STATUS_INVALID_CHECKPOINT`.
    InvalidCheckpoint = MENISCUS_STATUS_INVALID_CHECKPOINT,
    /// `MENISCUS_STATUS_PANIC`.
    Panic = MENISCUS_STATUS_PANIC,
}

impl Status {
    /// The value C sees.
    pub(crate) const fn code(self) -> meniscus_status {
        self as meniscus_status
    }

    /// A NUL-terminated, static description.
    pub(crate) const fn describe(self) -> &'static str {
        match self {
            Status::Ok => "ok\0",
            Status::NullParameter => "a required pointer argument was NULL\0",
            Status::InvalidParameter => "invalid parameter\0",
            Status::BufferTooSmall => "buffer too small\0",
            Status::Misaligned => "memory not aligned to MENISCUS_SIM_ALIGN\0",
            Status::CapacityTooSmall => "cell capacity too small for the box\0",
            Status::Full => "capacity reached\0",
            Status::UnknownKind => "unknown particle kind\0",
            Status::StepFailed => "step produced non-finite values\0",
            Status::InvalidHandle => "not a live simulation handle\0",
            Status::AllocationFailed => "allocation failed\0",
            Status::InvalidScenario => "invalid scenario\0",
            Status::Unsupported => "not supported by this build\0",
            Status::IoError => "input/output error\0",
            Status::InvalidCheckpoint => "invalid checkpoint\0",
            Status::Panic => "internal panic\0",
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
        .find(|s| s.code() == status)
        .map_or("unknown status\0", |s| s.describe());
    s.as_ptr().cast()
}

const ALL: [Status; 16] = [
    Status::Ok,
    Status::NullParameter,
    Status::InvalidParameter,
    Status::BufferTooSmall,
    Status::Misaligned,
    Status::CapacityTooSmall,
    Status::Full,
    Status::UnknownKind,
    Status::StepFailed,
    Status::InvalidHandle,
    Status::AllocationFailed,
    Status::InvalidScenario,
    Status::Unsupported,
    Status::IoError,
    Status::InvalidCheckpoint,
    Status::Panic,
];

/// A failed call: its status and message.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Failure {
    pub status: Status,
    pub message: Message,
}

impl Failure {
    /// A failure with a formatted message.
    pub fn new(status: Status, args: fmt::Arguments<'_>) -> Self {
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
            $crate::status::Status::$status,
            format_args!($($arg)*),
        ))
    };
}
pub(crate) use fail;

impl From<ConfigError> for Failure {
    fn from(e: ConfigError) -> Self {
        let status = match e {
            ConfigError::BufferTooSmall { .. } => Status::BufferTooSmall,
            ConfigError::Misaligned { .. } => Status::Misaligned,
            ConfigError::TooManyCells { .. } => Status::CapacityTooSmall,
            _ => Status::InvalidParameter,
        };
        Failure::new(status, format_args!("{e}"))
    }
}

impl From<KindError> for Failure {
    fn from(e: KindError) -> Self {
        let status = match e {
            KindError::Full(_) => Status::Full,
            KindError::Unknown(_) => Status::UnknownKind,
            _ => Status::InvalidParameter,
        };
        Failure::new(status, format_args!("{e}"))
    }
}

impl From<AddError> for Failure {
    fn from(e: AddError) -> Self {
        let status = match e.kind {
            AddErrorKind::Full => Status::Full,
            AddErrorKind::UnknownKind => Status::UnknownKind,
            _ => Status::InvalidParameter,
        };
        Failure::new(status, format_args!("{e}"))
    }
}

impl From<StepError> for Failure {
    fn from(e: StepError) -> Self {
        let status = match e {
            StepError::NonFinite { .. } => Status::StepFailed,
            _ => Status::InvalidParameter,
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
