//! Scenario files, checkpoints and threads: the host crate's parts. With the `host` feature
//! they go through it ([`crate::host`]); without, these functions check their arguments and
//! then return `MENISCUS_STATUS_UNSUPPORTED`. The signatures are the same in both builds.

use crate::boundary;
use crate::sim::meniscus_sim;
use crate::status::Failure;
use crate::status::{fail, meniscus_status};
use core::ffi::{c_char, CStr};
use core::ptr;
use std::path::Path;

/// Makes a simulation from scenario text (TOML, `len` bytes, need not be NUL-terminated) and
/// writes its handle to `*out` (NULL on failure).
///
/// The simulation holds exactly the scenario's particles (its particle capacity) and its
/// initial state at t = 0; the scenario's relaxation phase, automatic time step, outputs and
/// end are not applied (the caller steps). Walls follow the scenario's schedule.
///
/// Returns `MENISCUS_STATUS_NULL_PARAMETER`, `MENISCUS_STATUS_INVALID_SCENARIO` (text that is
/// not UTF-8, has a NUL byte, is not TOML, or is not a valid scenario: the message says
/// why), and in builds without the host crate `MENISCUS_STATUS_UNSUPPORTED` for any text
/// that passes the first two checks.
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
        #[cfg(feature = "host")]
        {
            let h = crate::host::from_scenario(text)?;
            // SAFETY: non-null and writable by contract.
            unsafe { out.write(h.cast()) };
            Ok(())
        }
        #[cfg(not(feature = "host"))]
        fail!(
            Unsupported,
            "scenario files need the host crate: build meniscus-ffi with `--features host`"
        )
    })
}

/// A NUL-terminated path.
///
/// # Safety
/// `path` is NULL or a NUL-terminated string.
unsafe fn path_of<'a>(path: *const c_char) -> Result<&'a Path, Failure> {
    if path.is_null() {
        return fail!(NullParameter, "`path` is NULL");
    }
    // SAFETY: as the caller promises.
    let bytes = unsafe { CStr::from_ptr(path) }.to_bytes();
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        Ok(Path::new(std::ffi::OsStr::from_bytes(bytes)))
    }
    #[cfg(not(unix))]
    match core::str::from_utf8(bytes) {
        Ok(s) => Ok(Path::new(s)),
        Err(_) => fail!(InvalidParameter, "the path is not UTF-8"),
    }
}

/// Uses `threads` threads for the steps of `sim` (0: one per core; 1: serial on the calling
/// thread, the default; at most `MENISCUS_MAX_THREADS`). Results are bitwise the same for
/// every count. A thread pool allocates, so keep the default for allocation-free use of
/// `meniscus_sim_init_in`.
///
/// Returns `MENISCUS_STATUS_INVALID_PARAMETER` (more than `MENISCUS_MAX_THREADS`, in every
/// build, or the pool could not be made; the handle keeps its threads) and, in builds
/// without the host crate, `MENISCUS_STATUS_UNSUPPORTED` for any other count but 1.
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// `sim` is NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_set_threads(
    sim: *mut meniscus_sim,
    threads: usize,
) -> meniscus_status {
    boundary::with_sim_mut(sim, |_h| {
        if threads > crate::MENISCUS_MAX_THREADS {
            return fail!(
                InvalidParameter,
                "threads = {threads}: at most MENISCUS_MAX_THREADS = {}",
                crate::MENISCUS_MAX_THREADS
            );
        }
        #[cfg(feature = "host")]
        return crate::host::set_threads(_h, threads);
        #[cfg(not(feature = "host"))]
        if threads == 1 {
            Ok(())
        } else {
            fail!(
                Unsupported,
                "threads need the host crate: build meniscus-ffi with `--features host`"
            )
        }
    })
}

/// Writes a checkpoint of `sim` to the file at `path` (NUL-terminated).
///
/// The file is the host's checkpoint format (`meniscus run --resume` reads it); it holds the
/// whole state, so a loaded simulation continues bit for bit. Written atomically (a
/// temporary file, then a rename).
///
/// Returns `MENISCUS_STATUS_NULL_PARAMETER`, `MENISCUS_STATUS_INVALID_HANDLE`,
/// `MENISCUS_STATUS_IO_ERROR`, and in builds without the host crate
/// `MENISCUS_STATUS_UNSUPPORTED`.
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
    boundary::with_sim(sim, |_h| {
        // SAFETY: NULL or NUL-terminated by contract.
        let _path = unsafe { path_of(path)? };
        #[cfg(feature = "host")]
        return crate::host::save(_h, _path);
        #[cfg(not(feature = "host"))]
        fail!(
            Unsupported,
            "checkpoints need the host crate: build meniscus-ffi with `--features host`"
        )
    })
}

/// Makes a simulation from the checkpoint file at `path` (NUL-terminated) and writes its
/// handle to `*out` (NULL on failure).
///
/// The simulation's particle capacity is the checkpoint's particle count.
///
/// Returns `MENISCUS_STATUS_NULL_PARAMETER`, `MENISCUS_STATUS_IO_ERROR` (cannot read),
/// `MENISCUS_STATUS_INVALID_CHECKPOINT` (not a checkpoint, wrong version, truncated or
/// corrupted), and in builds without the host crate `MENISCUS_STATUS_UNSUPPORTED`.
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
        // SAFETY: NULL or NUL-terminated by contract.
        let _path = unsafe { path_of(path)? };
        #[cfg(feature = "host")]
        {
            let h = crate::host::load(_path)?;
            // SAFETY: non-null and writable by contract.
            unsafe { out.write(h.cast()) };
            Ok(())
        }
        #[cfg(not(feature = "host"))]
        fail!(
            Unsupported,
            "checkpoints need the host crate: build meniscus-ffi with `--features host`"
        )
    })
}
