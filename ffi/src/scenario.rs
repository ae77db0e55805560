//! Scenario files and checkpoints. Both are the host crate's formats; this build of the C
//! library does not link the host, so these functions check their arguments and then return
//! `MENISCUS_STATUS_UNSUPPORTED`. Their signatures are fixed so that C code written against
//! them keeps working when a build with the host implements them.

use crate::boundary;
use crate::sim::meniscus_sim;
use crate::status::{fail, meniscus_status};
use core::ffi::c_char;
use core::ptr;

/// Makes a simulation from scenario text (TOML, `len` bytes, need not be NUL-terminated) and
/// writes its handle to `*out` (NULL on failure).
///
/// Returns `MENISCUS_STATUS_NULL_PARAMETER`, `MENISCUS_STATUS_INVALID_SCENARIO` (text that is
/// not UTF-8, or contains a NUL byte), and in this build otherwise
/// `MENISCUS_STATUS_UNSUPPORTED` (scenario parsing needs the host crate).
///
/// Thread safety: safe from any thread.
///
/// # Safety
///
/// Every pointer argument is NULL or valid for the reads and writes described above, and a
/// `sim` argument is NULL or a handle from `meniscus_sim_new` / `meniscus_sim_init_in` that
/// has not been freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_from_scenario(
    text: *const c_char,
    len: usize,
    out: *mut *mut meniscus_sim,
) -> meniscus_status {
    boundary::call(|| {
        if out.is_null() {
            return fail!(NullParameter, "`out` is NULL");
        }
        // SAFETY: non-null and writable by contract.
        unsafe { out.write(ptr::null_mut()) };
        if text.is_null() {
            return fail!(NullParameter, "`text` is NULL");
        }
        // SAFETY: non-null and readable for `len` bytes by contract.
        let bytes = unsafe { core::slice::from_raw_parts(text.cast::<u8>(), len) };
        let text = match core::str::from_utf8(bytes) {
            Ok(t) => t,
            Err(e) => {
                return fail!(
                    InvalidScenario,
                    "scenario text is not UTF-8 (byte {})",
                    e.valid_up_to()
                )
            }
        };
        if let Some(at) = text.find('\0') {
            return fail!(InvalidScenario, "scenario text has a NUL byte at {at}");
        }
        fail!(
            Unsupported,
            "scenario files need the host crate, which this build of meniscus-ffi does not link"
        )
    })
}

/// Writes a checkpoint of `sim` to the file at `path` (NUL-terminated).
///
/// Returns `MENISCUS_STATUS_NULL_PARAMETER`, `MENISCUS_STATUS_INVALID_HANDLE`, and in this
/// build otherwise `MENISCUS_STATUS_UNSUPPORTED` (checkpoints need the host crate).
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// Every pointer argument is NULL or valid for the reads and writes described above, and a
/// `sim` argument is NULL or a handle from `meniscus_sim_new` / `meniscus_sim_init_in` that
/// has not been freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_save_checkpoint(
    sim: *const meniscus_sim,
    path: *const c_char,
) -> meniscus_status {
    boundary::with_sim(sim, |_| {
        if path.is_null() {
            return fail!(NullParameter, "`path` is NULL");
        }
        fail!(
            Unsupported,
            "checkpoints need the host crate, which this build of meniscus-ffi does not link"
        )
    })
}

/// Makes a simulation from the checkpoint file at `path` (NUL-terminated) and writes its
/// handle to `*out` (NULL on failure).
///
/// Returns `MENISCUS_STATUS_NULL_PARAMETER`, and in this build otherwise
/// `MENISCUS_STATUS_UNSUPPORTED` (checkpoints need the host crate).
///
/// Thread safety: safe from any thread.
///
/// # Safety
///
/// Every pointer argument is NULL or valid for the reads and writes described above, and a
/// `sim` argument is NULL or a handle from `meniscus_sim_new` / `meniscus_sim_init_in` that
/// has not been freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_load_checkpoint(
    path: *const c_char,
    out: *mut *mut meniscus_sim,
) -> meniscus_status {
    boundary::call(|| {
        if out.is_null() {
            return fail!(NullParameter, "`out` is NULL");
        }
        // SAFETY: non-null and writable by contract.
        unsafe { out.write(ptr::null_mut()) };
        if path.is_null() {
            return fail!(NullParameter, "`path` is NULL");
        }
        fail!(
            Unsupported,
            "checkpoints need the host crate, which this build of meniscus-ffi does not link"
        )
    })
}
