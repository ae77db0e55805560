//! The simulation handle: the functions that make and free it, and its last error.
//!
//! # Ownership
//!
//! A handle is one block of memory (see [`crate::layout`]): the [`Handle`] at its start and
//! the core's buffers after it. The handle's `meniscus_core::Simulation<BlockStorage>` owns
//! a [`BlockStorage`]: a pointer to that region and its size, from which the core lays out
//! its arrays (`Buffers::in_memory`) for as long as each call borrows the simulation. So no
//! lifetime is made up: the block never moves while the handle lives (C only ever holds a
//! pointer to it) and is released only after the handle is dropped. `meniscus_sim_free`
//! drops the handle and, for heap handles, returns the block.
//!
//! # Thread safety
//!
//! A handle is not synchronised. Calls on one handle must not overlap: use it from one thread
//! at a time (it may move between threads). This holds for the read functions too, because a
//! failure records its message in the handle. Different handles are independent and may be
//! used on different threads at once. Functions without a handle are safe from any thread.

use crate::boundary;
use crate::layout::{Layout, MENISCUS_SIM_ALIGN};
use crate::message::{thread_last, Message};
use crate::params::*;
use crate::status::fail;
use crate::status::*;
use core::cell::Cell;
use core::ffi::{c_char, c_void};
use core::ptr;
use core::slice;
use meniscus_core::storage::{Buffers, BuffersRef, Storage};
use meniscus_core::{Config, DVec3, Simulation};
use std::alloc;

/// An opaque simulation. Made by `meniscus_sim_new` (heap) or `meniscus_sim_init_in` (caller
/// memory), released by `meniscus_sim_free`.
#[allow(non_camel_case_types)]
pub struct meniscus_sim {
    _private: [u8; 0],
}

const MAGIC: u64 = 0x6d65_6e69_7363_7573; // "meniscus"

/// Who owns a handle's block.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Owner {
    /// `meniscus_sim_new`: a heap block of this size, aligned to `MENISCUS_SIM_ALIGN`.
    Heap { size: usize },
    /// `meniscus_sim_init_in`: caller memory, not ours to release.
    Caller,
}

/// The core's buffers in the handle's own block, after the handle: a pointer and a size,
/// not a borrow, so the simulation and its memory live in one block without a made-up
/// lifetime. The core lays the arrays out (`Buffers::in_memory`) each time it asks.
#[derive(Debug)]
pub(crate) struct BlockStorage {
    ptr: ptr::NonNull<u8>,
    bytes: usize,
    particles: usize,
    cells: usize,
    /// The reflecting surfaces' heights (`meniscus_sim_set_surfaces`), on the heap: empty
    /// until set.
    surfaces: Vec<f64>,
    /// Pair-list storage (`Buffers::with_pair_list`), on the heap: empty unless the handle
    /// was made from a scenario or checkpoint with a skin.
    list_origin: Vec<DVec3>,
    list_fixed: Vec<f64>,
    pair_list: Vec<u32>,
}

impl BlockStorage {
    /// Whether the core accepts the region (aligned, long enough).
    fn check(&self) -> Result<(), Failure> {
        // SAFETY: as in `Storage::view` below.
        let mem = unsafe { slice::from_raw_parts(self.ptr.as_ptr(), self.bytes) };
        BuffersRef::in_memory(mem, self.particles, self.cells)?;
        Ok(())
    }
}

impl Storage for BlockStorage {
    fn buffers(&mut self) -> Buffers<'_> {
        // SAFETY: `ptr` is valid for reads and writes of `bytes` initialised bytes (zeroed by
        // `place`) for as long as the handle holding this storage lives: the block does not
        // move and is not released before the handle is dropped (`meniscus_sim_free`), and
        // C may not touch it meanwhile (the `meniscus_sim_init_in` contract). Only this
        // storage refers to the region, and `&mut self` makes this borrow exclusive.
        let mem = unsafe { slice::from_raw_parts_mut(self.ptr.as_ptr(), self.bytes) };
        Buffers::in_memory(mem, self.particles, self.cells)
            .expect("checked in `place`")
            .with_pair_list(
                &mut self.list_origin,
                &mut self.list_fixed,
                &mut self.pair_list,
            )
            .with_surfaces(&mut self.surfaces)
    }

    fn make_room_for_surfaces(&mut self, heights: usize) {
        if self.surfaces.len() < heights {
            self.surfaces.resize(heights, 0.0);
        }
    }

    fn view(&self) -> BuffersRef<'_> {
        // SAFETY: as in `buffers`; `&self` makes this borrow shared, and no `&mut` one exists
        // while it lives (both borrow `self`).
        let mem = unsafe { slice::from_raw_parts(self.ptr.as_ptr(), self.bytes) };
        BuffersRef::in_memory(mem, self.particles, self.cells)
            .expect("checked in `place`")
            .with_list_origin(&self.list_origin)
            .with_surfaces(&self.surfaces)
    }
}

/// What a `meniscus_sim *` points to.
pub(crate) struct Handle {
    magic: u64,
    owner: Owner,
    pub(crate) poisoned: bool,
    error: Cell<Message>,
    /// Borrows the buffers that follow the handle in its block (see the module docs).
    pub(crate) sim: Simulation<BlockStorage>,
    /// Scenario, checkpoint and thread state (empty unless used).
    #[cfg(feature = "host")]
    pub(crate) host: crate::host::HostParts,
}

impl Handle {
    /// Whether `h` carries the live magic word.
    ///
    /// # Safety
    /// `h` is aligned and readable for `size_of::<Handle>()` bytes.
    pub(crate) unsafe fn is_live(h: *const Handle) -> bool {
        // SAFETY: as the caller promises; a u64 has no invalid bit patterns.
        unsafe { ptr::addr_of!((*h).magic).read() == MAGIC }
    }

    /// Records the message of a failed call.
    pub(crate) fn record(&self, m: Message) {
        self.error.set(m);
    }
}

/// Checks a pointer argument.
pub(crate) fn need<T>(p: *const T, name: &str) -> Result<(), Failure> {
    if p.is_null() {
        fail!(NullParameter, "`{name}` is NULL")
    } else {
        Ok(())
    }
}

/// Makes a handle in a fresh heap block, with `list_entries` pair-list entries per particle
/// lent on the heap (0: none).
pub(crate) fn new_heap(c: &Checked, list_entries: usize) -> Result<*mut Handle, Failure> {
    let l = layout_of(c)?;
    let Ok(mem) = alloc::Layout::from_size_align(l.total, MENISCUS_SIM_ALIGN) else {
        return fail!(
            InvalidParameter,
            "a block of {} bytes is too large",
            l.total
        );
    };
    // SAFETY: the layout's size is non-zero (it holds at least the handle).
    let block = unsafe { alloc::alloc(mem) };
    if block.is_null() {
        return fail!(AllocationFailed, "could not allocate {} bytes", l.total);
    }
    let owner = Owner::Heap { size: l.total };
    // SAFETY: a fresh, aligned block of `l.total` bytes owned by the new handle.
    unsafe { place(block, &l, c.config, owner, list_entries) }.inspect_err(|_| {
        // SAFETY: allocated just above with `mem`; nothing refers to it.
        unsafe { alloc::dealloc(block, mem) };
    })
}

/// Makes a handle in `block`, with `list_entries` pair-list entries per particle on the heap
/// (0: none, and no heap use).
///
/// # Safety
/// `block` is aligned to `MENISCUS_SIM_ALIGN`, valid for writes of `layout.total` bytes, not
/// used by anyone else until the handle is freed, and does not move.
unsafe fn place(
    block: *mut u8,
    layout: &Layout,
    config: Config,
    owner: Owner,
    list_entries: usize,
) -> Result<*mut Handle, Failure> {
    // SAFETY: the buffer region lies inside the block (Layout::new), after the handle and
    // disjoint from it; zeroing it makes its bytes initialised.
    let region = unsafe {
        let region = block.add(layout.buffers);
        region.write_bytes(0, layout.buffer_bytes);
        region
    };
    let mut storage = BlockStorage {
        ptr: ptr::NonNull::new(region).expect("inside a non-null block"),
        bytes: layout.buffer_bytes,
        particles: layout.particles,
        cells: layout.cells,
        surfaces: Vec::new(),
        list_origin: Vec::new(),
        list_fixed: Vec::new(),
        pair_list: Vec::new(),
    };
    if list_entries > 0 {
        let n = layout.particles;
        let Some(words) = n
            .checked_mul(list_entries)
            .and_then(|w| w.checked_add(n + 1))
        else {
            return fail!(
                InvalidParameter,
                "a pair list of {list_entries} entries for each of {n} particles is too large"
            );
        };
        storage.list_origin = vec![DVec3::ZERO; 2 * n];
        storage.list_fixed = vec![0.0; n];
        storage.pair_list = vec![0; words];
    }
    // The checks of the core's layout (alignment, length), once; later views repeat them.
    storage.check()?;
    let sim = Simulation::new(config, storage)?;
    let h = block.cast::<Handle>();
    // SAFETY: the block starts with room for an aligned Handle.
    unsafe {
        h.write(Handle {
            magic: MAGIC,
            owner,
            poisoned: false,
            error: Cell::new(Message::EMPTY),
            sim,
            #[cfg(feature = "host")]
            host: Default::default(),
        })
    };
    Ok(h)
}

/// Makes a simulation in heap memory and writes its handle to `*out` (NULL on failure).
/// Release it with `meniscus_sim_free`.
///
/// Returns `MENISCUS_STATUS_NULL_PARAMETER`, `MENISCUS_STATUS_INVALID_PARAMETER`,
/// `MENISCUS_STATUS_CAPACITY_TOO_SMALL` or `MENISCUS_STATUS_ALLOCATION_FAILED`.
///
/// Thread safety: safe from any thread.
///
/// # Safety
///
/// Every pointer argument is NULL or valid for the reads and writes described above, and a
/// `sim` argument is NULL or a handle from `meniscus_sim_new` / `meniscus_sim_init_in` that
/// has not been freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_new(
    params: *const meniscus_params,
    out: *mut *mut meniscus_sim,
) -> meniscus_status {
    boundary::call(|| {
        need(out, "out")?;
        // SAFETY: non-null and writable by contract.
        unsafe { out.write(ptr::null_mut()) };
        need(params, "params")?;
        // SAFETY: as in meniscus_cells_needed.
        let c = check_params(&unsafe { read_params(params)? })?;
        let h = new_heap(&c, 0)?;
        // SAFETY: non-null and writable by contract.
        unsafe { out.write(h.cast()) };
        Ok(())
    })
}

/// Makes a simulation in caller memory, without any heap use, and writes its handle to
/// `*out` (NULL on failure). `memory` must be aligned to `MENISCUS_SIM_ALIGN` and hold at
/// least the `meniscus_sim_size` bytes for `params`; the handle points into it. The memory
/// belongs to the simulation until `meniscus_sim_free`: do not read, write, move or release it
/// before. `meniscus_sim_free` releases nothing (the memory is yours) but must still be called
/// before the memory is reused.
///
/// Returns `MENISCUS_STATUS_NULL_PARAMETER`, `MENISCUS_STATUS_MISALIGNED`,
/// `MENISCUS_STATUS_BUFFER_TOO_SMALL` (the message says how many bytes are needed),
/// `MENISCUS_STATUS_INVALID_PARAMETER` or `MENISCUS_STATUS_CAPACITY_TOO_SMALL`.
///
/// Thread safety: safe from any thread; the memory must not be in use by another thread.
///
/// # Safety
///
/// Every pointer argument is NULL or valid for the reads and writes described above, and a
/// `sim` argument is NULL or a handle from `meniscus_sim_new` / `meniscus_sim_init_in` that
/// has not been freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_init_in(
    memory: *mut c_void,
    len: usize,
    params: *const meniscus_params,
    out: *mut *mut meniscus_sim,
) -> meniscus_status {
    boundary::call(|| {
        need(out, "out")?;
        // SAFETY: non-null and writable by contract.
        unsafe { out.write(ptr::null_mut()) };
        need(memory, "memory")?;
        need(params, "params")?;
        // SAFETY: as in meniscus_cells_needed.
        let c = check_params(&unsafe { read_params(params)? })?;
        let l = layout_of(&c)?;
        if !(memory as usize).is_multiple_of(MENISCUS_SIM_ALIGN) {
            return fail!(
                Misaligned,
                "memory at {memory:p} is not aligned to {MENISCUS_SIM_ALIGN} bytes"
            );
        }
        if len < l.total {
            return fail!(
                BufferTooSmall,
                "memory holds {len} bytes; these settings need {}",
                l.total
            );
        }
        // SAFETY: aligned and at least `l.total` bytes, lent to the handle by contract.
        let h = unsafe { place(memory.cast(), &l, c.config, Owner::Caller, 0)? };
        // SAFETY: non-null and writable by contract.
        unsafe { out.write(h.cast()) };
        Ok(())
    })
}

/// Releases a simulation made by `meniscus_sim_new` (its heap block) or
/// `meniscus_sim_init_in` (nothing: the memory is the caller's again). `sim` is invalid
/// afterwards. `meniscus_sim_free(NULL)` does nothing and returns `MENISCUS_STATUS_OK`; a
/// pointer that is not a live handle returns `MENISCUS_STATUS_INVALID_HANDLE` (freeing a
/// heap handle twice is still undefined behaviour: the check is a courtesy).
///
/// Thread safety: no other call on `sim` may overlap or follow.
///
/// # Safety
///
/// Every pointer argument is NULL or valid for the reads and writes described above, and a
/// `sim` argument is NULL or a handle from `meniscus_sim_new` / `meniscus_sim_init_in` that
/// has not been freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_free(sim: *mut meniscus_sim) -> meniscus_status {
    if sim.is_null() {
        return MENISCUS_STATUS_OK;
    }
    boundary::call(|| {
        let h = sim.cast::<Handle>();
        // SAFETY: by contract `sim` came from meniscus_sim_new or meniscus_sim_init_in.
        if !h.is_aligned() || !unsafe { Handle::is_live(h) } {
            return fail!(InvalidHandle, "meniscus_sim_free: not a live simulation");
        }
        // SAFETY: a live handle; after this nothing refers to it or its buffers.
        unsafe {
            let owner = (*h).owner;
            (*h).magic = 0;
            ptr::drop_in_place(h);
            if let Owner::Heap { size } = owner {
                let mem = alloc::Layout::from_size_align_unchecked(size, MENISCUS_SIM_ALIGN);
                alloc::dealloc(h.cast(), mem);
            }
        }
        Ok(())
    })
}

/// Copies a message into `buf` as a NUL-terminated string: with a `sim`, the message of the
/// last call on `sim` (empty when that call succeeded: every successful call on a handle
/// clears its message); with `sim` NULL, the last failure of any call on this thread, which
/// later successes do not clear (use this after a failed `meniscus_sim_new`, or a call that
/// failed because its `sim` was NULL or not live); an empty string means no failure yet. `*out_len` (if `out_len` is not NULL) gets the
/// message's full length in bytes, without the NUL. Messages are at most
/// `MENISCUS_MESSAGE_CAPACITY` bytes.
///
/// Returns `MENISCUS_STATUS_BUFFER_TOO_SMALL` if the message was cut to fit (it is still
/// NUL-terminated when `len > 0`), `MENISCUS_STATUS_NULL_PARAMETER` if `buf` is NULL with
/// `len > 0`, and `MENISCUS_STATUS_INVALID_HANDLE` for a handle freed in caller memory (see
/// `MENISCUS_STATUS_INVALID_HANDLE`). Does not itself change either message.
///
/// Thread safety: as every call on `sim`; with `sim` NULL, safe from any thread.
///
/// # Safety
///
/// Every pointer argument is NULL or valid for the reads and writes described above, and a
/// `sim` argument is NULL or a handle from `meniscus_sim_new` / `meniscus_sim_init_in` that
/// has not been freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_last_error(
    sim: *const meniscus_sim,
    buf: *mut c_char,
    len: usize,
    out_len: *mut usize,
) -> meniscus_status {
    let copy = |m: Message| -> meniscus_status {
        if !out_len.is_null() {
            // SAFETY: non-null and writable by contract.
            unsafe { out_len.write(m.len()) };
        }
        if len > 0 && buf.is_null() {
            return MENISCUS_STATUS_NULL_PARAMETER;
        }
        let out: &mut [u8] = if len == 0 {
            &mut []
        } else {
            // SAFETY: non-null and writable for `len` bytes by contract.
            unsafe { slice::from_raw_parts_mut(buf.cast::<u8>(), len) }
        };
        if m.copy_to(out) {
            MENISCUS_STATUS_OK
        } else {
            MENISCUS_STATUS_BUFFER_TOO_SMALL
        }
    };
    let r = std::panic::catch_unwind(core::panic::AssertUnwindSafe(|| {
        if sim.is_null() {
            return copy(thread_last());
        }
        let h = sim.cast::<Handle>();
        // SAFETY: by contract `sim` came from meniscus_sim_new or meniscus_sim_init_in. A
        // poisoned handle still gives its message.
        if !h.is_aligned() || !unsafe { Handle::is_live(h) } {
            return MENISCUS_STATUS_INVALID_HANDLE;
        }
        // SAFETY: live.
        copy(unsafe { (*h).error.get() })
    }));
    r.unwrap_or(MENISCUS_STATUS_PANIC)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::*;

    fn params_2d(capacity: usize) -> meniscus_params {
        let mut p = core::mem::MaybeUninit::<meniscus_params>::uninit();
        // SAFETY: a valid out pointer; the call fills it.
        let p = unsafe {
            assert_eq!(
                meniscus_params_default(p.as_mut_ptr(), core::mem::size_of::<meniscus_params>()),
                MENISCUS_STATUS_OK
            );
            p.assume_init()
        };
        meniscus_params {
            dim: 2,
            box_hi: [3.0, 3.0, 10.0],
            particle_capacity: capacity,
            ..p
        }
    }

    /// Adds two particles, steps, reads back: the common check of both paths.
    unsafe fn exercise(sim: *mut meniscus_sim) {
        let kind = meniscus_kind {
            mass: 1.0,
            viscosity: 0.0,
            mobile: 1,
        };
        let pos = [1.0, 1.0, 0.0, 1.3, 1.0, 0.0];
        let vel = [0.0, 0.1, 0.0, 0.0, -0.1, 0.0];
        // SAFETY: `sim` is live; every pointer is valid for its documented length.
        unsafe {
            let mut id = 9;
            assert_eq!(
                meniscus_sim_add_kind(sim, &kind, &mut id),
                MENISCUS_STATUS_OK
            );
            assert_eq!(id, 0);
            assert_eq!(
                meniscus_sim_set_interaction(sim, 0, 0, 0.01),
                MENISCUS_STATUS_OK
            );
            let s =
                meniscus_sim_add_particles(sim, 2, pos.as_ptr(), vel.as_ptr(), [0u8; 2].as_ptr());
            assert_eq!(s, MENISCUS_STATUS_OK);
            // Miri cannot run libm's inline assembly: it checks everything but the physics.
            let steps = if cfg!(miri) { 0 } else { 3 };
            assert_eq!(meniscus_sim_step(sim, steps), MENISCUS_STATUS_OK);
            let mut out = [0.0; 6];
            assert_eq!(
                meniscus_sim_positions(sim, out.as_mut_ptr(), 6),
                MENISCUS_STATUS_OK
            );
            assert!(out.iter().all(|x| x.is_finite()) && out[2] == 0.0);
            let mut rho = [0.0; 2];
            assert_eq!(
                meniscus_sim_densities(sim, rho.as_mut_ptr(), 2),
                MENISCUS_STATUS_OK
            );
            if cfg!(miri) {
                return;
            }
            assert!(rho[0] > 0.0);
            let mut d = core::mem::MaybeUninit::uninit();
            assert_eq!(
                meniscus_sim_diagnostics(sim, d.as_mut_ptr()),
                MENISCUS_STATUS_OK
            );
            let d = d.assume_init();
            assert_eq!((d.particles, d.steps, d.count_per_kind[0]), (2, 3, 2));
            // Momentum is conserved to round-off (no walls, no gravity).
            assert!(d.momentum.iter().all(|m| m.abs() < 1e-12));
        }
    }

    #[test]
    fn heap_handle_lifecycle() {
        let p = params_2d(4);
        let mut sim = ptr::null_mut();
        // SAFETY: valid pointers; the handle is freed once.
        unsafe {
            assert_eq!(meniscus_sim_new(&p, &mut sim), MENISCUS_STATUS_OK);
            assert!(!sim.is_null());
            exercise(sim);
            assert_eq!(meniscus_sim_free(sim), MENISCUS_STATUS_OK);
            assert_eq!(meniscus_sim_free(ptr::null_mut()), MENISCUS_STATUS_OK);
        }
    }

    #[test]
    fn caller_memory_lifecycle_and_checks() {
        let p = params_2d(4);
        let mut bytes = 0;
        // SAFETY: valid pointers; `memory` outlives the handle, which is freed before reuse.
        unsafe {
            assert_eq!(meniscus_sim_size(&p, &mut bytes), MENISCUS_STATUS_OK);
            let mut memory = vec![0u64; bytes / 8 + 1];
            let base = memory.as_mut_ptr().cast::<c_void>();
            let mut sim = ptr::null_mut();
            let s = meniscus_sim_init_in(base, bytes - 1, &p, &mut sim);
            assert_eq!(s, MENISCUS_STATUS_BUFFER_TOO_SMALL);
            let s = meniscus_sim_init_in(base.cast::<u8>().add(1).cast(), bytes, &p, &mut sim);
            assert_eq!(s, MENISCUS_STATUS_MISALIGNED);
            assert!(sim.is_null());
            assert_eq!(
                meniscus_sim_init_in(base, bytes, &p, &mut sim),
                MENISCUS_STATUS_OK
            );
            assert_eq!(sim.cast::<c_void>(), base);
            exercise(sim);
            assert_eq!(meniscus_sim_free(sim), MENISCUS_STATUS_OK);
            // Freed in caller memory: recognisably dead, and the memory can be reused.
            assert_eq!(meniscus_sim_step(sim, 1), MENISCUS_STATUS_INVALID_HANDLE);
            assert_eq!(meniscus_sim_free(sim), MENISCUS_STATUS_INVALID_HANDLE);
            assert_eq!(
                meniscus_sim_init_in(base, bytes, &p, &mut sim),
                MENISCUS_STATUS_OK
            );
            exercise(sim);
            assert_eq!(meniscus_sim_free(sim), MENISCUS_STATUS_OK);
            drop(memory);
        }
    }

    #[test]
    fn a_panic_poisons_the_handle() {
        let p = params_2d(1);
        let mut sim = ptr::null_mut();
        let prev = std::panic::take_hook();
        std::panic::set_hook(Box::new(|_| {}));
        // SAFETY: valid pointers; the handle is freed once.
        unsafe {
            assert_eq!(meniscus_sim_new(&p, &mut sim), MENISCUS_STATUS_OK);
            let s = boundary::with_sim_mut(sim, |_| panic!("inside"));
            std::panic::set_hook(prev);
            assert_eq!(s, MENISCUS_STATUS_PANIC);
            let mut n = 0;
            assert_eq!(meniscus_sim_len(sim, &mut n), MENISCUS_STATUS_PANIC);
            let mut buf = [0u8; 64];
            let s = meniscus_last_error(sim, buf.as_mut_ptr().cast(), buf.len(), ptr::null_mut());
            assert_eq!(s, MENISCUS_STATUS_OK);
            let msg = core::ffi::CStr::from_bytes_until_nul(&buf).unwrap();
            assert!(
                msg.to_str().unwrap().contains("panic in meniscus: inside"),
                "{msg:?}"
            );
            assert_eq!(meniscus_sim_free(sim), MENISCUS_STATUS_OK);
        }
    }
}
