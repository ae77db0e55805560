//! The panic boundary and the checks every call on a handle makes.
//!
//! Each export runs its body through [`call`], [`with_sim`] or [`with_sim_mut`]:
//! `catch_unwind` turns a panic into `MENISCUS_STATUS_PANIC` (and poisons the handle), and a
//! failure's message is recorded on the handle and on the calling thread; a success on a
//! handle clears the handle's message.

use crate::message::{set_thread_last, Message};
use crate::sim::{meniscus_sim, Handle};
use crate::status::{meniscus_status, Failure, MENISCUS_STATUS_OK, MENISCUS_STATUS_PANIC};
use core::any::Any;
use core::panic::AssertUnwindSafe;
use std::panic::catch_unwind;

fn panic_message(payload: &(dyn Any + Send)) -> Message {
    let text = payload
        .downcast_ref::<&str>()
        .copied()
        .or_else(|| payload.downcast_ref::<String>().map(String::as_str))
        .unwrap_or("(no message)");
    Message::format(format_args!("panic in meniscus: {text}"))
}

fn finish(r: Result<(), Failure>) -> meniscus_status {
    match r {
        Ok(()) => MENISCUS_STATUS_OK,
        Err(f) => {
            set_thread_last(f.message);
            f.status.code()
        }
    }
}

/// Runs a call that has no handle.
pub(crate) fn call<F: FnOnce() -> Result<(), Failure>>(f: F) -> meniscus_status {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => finish(r),
        Err(payload) => {
            set_thread_last(panic_message(&*payload));
            MENISCUS_STATUS_PANIC
        }
    }
}

/// Checks that `sim` is a live, unpoisoned handle.
///
/// # Safety
/// `sim` is NULL or points to memory at least as large as a [`Handle`] that the caller may
/// read (a live handle, or one freed in caller memory).
unsafe fn check(sim: *const meniscus_sim) -> Result<*mut Handle, Failure> {
    if sim.is_null() {
        return crate::status::fail!(NullParameter, "the simulation handle is NULL");
    }
    let h = sim.cast::<Handle>().cast_mut();
    if !h.is_aligned() {
        return crate::status::fail!(InvalidHandle, "the simulation handle is misaligned");
    }
    // SAFETY: the caller promises `h` is readable; `is_live` reads only the plain magic word.
    if !unsafe { Handle::is_live(h) } {
        return crate::status::fail!(
            InvalidHandle,
            "not a live simulation (freed, or not made by meniscus_sim_new / meniscus_sim_init_in)"
        );
    }
    // SAFETY: the magic word says `h` is a live handle.
    if unsafe { (*h).poisoned } {
        return crate::status::fail!(
            Panic,
            "an earlier call on this simulation panicked; free it"
        );
    }
    Ok(h)
}

fn run_on<F: FnOnce(*mut Handle) -> Result<(), Failure>>(
    sim: *const meniscus_sim,
    f: F,
) -> meniscus_status {
    // SAFETY: the documented precondition of every export taking a handle.
    let h = match catch_unwind(|| unsafe { check(sim) }) {
        Ok(Ok(h)) => h,
        Ok(Err(fail)) => return finish(Err(fail)),
        Err(payload) => {
            set_thread_last(panic_message(&*payload));
            return MENISCUS_STATUS_PANIC;
        }
    };
    match catch_unwind(AssertUnwindSafe(|| f(h))) {
        Ok(Ok(())) => {
            // SAFETY: `h` is live and the borrow inside `f` has ended. A success clears the
            // handle's last error (the thread's keeps its last failure).
            unsafe { (*h).record(Message::EMPTY) };
            MENISCUS_STATUS_OK
        }
        Ok(Err(fail)) => {
            // SAFETY: `h` is live and the borrow inside `f` has ended.
            unsafe { (*h).record(fail.message) };
            finish(Err(fail))
        }
        Err(payload) => {
            let m = panic_message(&*payload);
            // SAFETY: as above; the state may be inconsistent, so the handle is poisoned.
            unsafe {
                (*h).poisoned = true;
                (*h).record(m);
            }
            set_thread_last(m);
            MENISCUS_STATUS_PANIC
        }
    }
}

/// Runs a call that reads a handle.
pub(crate) fn with_sim<F: FnOnce(&Handle) -> Result<(), Failure>>(
    sim: *const meniscus_sim,
    f: F,
) -> meniscus_status {
    // SAFETY: `run_on` passes a checked live handle; callers do not overlap calls on one
    // handle (documented per function), so no `&mut` to it exists meanwhile.
    run_on(sim, |h| f(unsafe { &*h }))
}

/// Runs a call that changes a handle.
pub(crate) fn with_sim_mut<F: FnOnce(&mut Handle) -> Result<(), Failure>>(
    sim: *mut meniscus_sim,
    f: F,
) -> meniscus_status {
    // SAFETY: as in `with_sim`; the caller has exclusive use of the handle during the call.
    run_on(sim, |h| f(unsafe { &mut *h }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::message::thread_last;

    #[test]
    fn a_panic_becomes_a_status_with_its_message() {
        let prev = std::panic::take_hook();
        std::panic::set_hook(Box::new(|_| {}));
        let s = call(|| panic!("boom {}", 7));
        std::panic::set_hook(prev);
        assert_eq!(s, MENISCUS_STATUS_PANIC);
        assert_eq!(thread_last().as_str(), "panic in meniscus: boom 7");
        assert_eq!(call(|| Ok(())), MENISCUS_STATUS_OK);
    }
}
