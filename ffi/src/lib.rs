//! # meniscus-ffi
//!
//! The C ABI of meniscus. The header `include/meniscus.h` is
//! generated from this crate by cbindgen (`ffi/cbindgen.toml`) and committed.
//!
//! * Opaque handles: `meniscus_sim` is made by `meniscus_sim_new` (heap) or
//!   `meniscus_sim_init_in` (caller memory, no heap use: size it with `meniscus_sim_size`)
//!   and released by `meniscus_sim_free`; `meniscus_sim_free(NULL)` does nothing.
//! * Every function that can fail returns a [`meniscus_status`]; the message of the last
//!   failure is copied into a caller buffer by `meniscus_last_error`. Only the version
//!   functions and `meniscus_status_str`, which cannot fail, return values directly.
//! * A panic never crosses the boundary: it becomes `MENISCUS_STATUS_PANIC`.
//! * Thread safety is documented per function: a handle may be used from one thread at a
//!   time; different handles are independent.
//!
//! Arrays of vectors are interleaved `x, y, z` doubles, also in 2D (where `z` is 0).
//! Physics and units are those of `MODEL.md` (the paper's unit of length is the kernel
//! support `3h`).

#![deny(missing_docs)]
#![deny(clippy::undocumented_unsafe_blocks)]
// Failures carry their message in a fixed buffer (no allocation), so their `Err` is large
// by design; it never travels further than the boundary.
#![allow(clippy::result_large_err)]

mod boundary;
mod change;
#[cfg(feature = "host")]
mod host;
mod inspect;
mod layout;
mod message;
mod params;
mod read;
mod scenario;
mod sim;
mod status;
mod surfaces;
mod walls;

pub use change::*;
pub use inspect::*;
pub use layout::MENISCUS_SIM_ALIGN;
pub use params::*;
pub use read::*;
pub use scenario::*;
pub use sim::*;
pub use status::*;
pub use surfaces::*;
pub use walls::*;

use core::ffi::c_char;

/// Most particle kinds a simulation holds.
pub const MENISCUS_MAX_KINDS: usize = 8;
const _: () = assert!(MENISCUS_MAX_KINDS == meniscus_core::kinds::MAX_KINDS);

/// Most threads `meniscus_sim_set_threads` accepts; a larger count is refused with
/// `MENISCUS_STATUS_INVALID_PARAMETER` (each thread is a real OS thread with its own stack).
pub const MENISCUS_MAX_THREADS: usize = 1024;

/// Longest message `meniscus_last_error` can return, in bytes without the NUL.
pub const MENISCUS_MESSAGE_CAPACITY: usize = 256;
const _: () = assert!(MENISCUS_MESSAGE_CAPACITY == message::MESSAGE_CAPACITY);

/// Major version of the library this header belongs to.
pub const MENISCUS_VERSION_MAJOR: u32 = 0;
/// Minor version.
pub const MENISCUS_VERSION_MINOR: u32 = 1;
/// Patch version.
pub const MENISCUS_VERSION_PATCH: u32 = 0;
/// The version as one number: `major * 1000000 + minor * 1000 + patch`.
pub const MENISCUS_VERSION_NUMBER: u32 =
    MENISCUS_VERSION_MAJOR * 1_000_000 + MENISCUS_VERSION_MINOR * 1000 + MENISCUS_VERSION_PATCH;

const fn parse(s: &str) -> u32 {
    let b = s.as_bytes();
    let mut i = 0;
    let mut n = 0;
    while i < b.len() {
        n = n * 10 + (b[i] - b'0') as u32;
        i += 1;
    }
    n
}

// The header's version macros are literals (cbindgen copies them; `MENISCUS_VERSION` is built
// from them in ffi/cbindgen.toml); this keeps them equal to Cargo.toml's version at compile time.
const _: () = {
    assert!(MENISCUS_VERSION_MAJOR == parse(env!("CARGO_PKG_VERSION_MAJOR")));
    assert!(MENISCUS_VERSION_MINOR == parse(env!("CARGO_PKG_VERSION_MINOR")));
    assert!(MENISCUS_VERSION_PATCH == parse(env!("CARGO_PKG_VERSION_PATCH")));
};

/// The library's version as a static NUL-terminated string (`MENISCUS_VERSION` of the
/// library actually linked; compare it with the header's macro to catch a mismatch).
///
/// Thread safety: safe from any thread.
#[unsafe(no_mangle)]
pub extern "C" fn meniscus_version() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr().cast()
}

/// The library's version as `major * 1000000 + minor * 1000 + patch` (compare with
/// `MENISCUS_VERSION_NUMBER`).
///
/// Thread safety: safe from any thread.
#[unsafe(no_mangle)]
pub extern "C" fn meniscus_version_number() -> u32 {
    MENISCUS_VERSION_NUMBER
}
