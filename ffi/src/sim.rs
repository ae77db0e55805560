//! The simulation handle and the functions that make, change, step, read and free it.
//!
//! # Ownership
//!
//! `meniscus_core::Simulation<'a>` borrows its buffers. A handle is one block of memory
//! (see [`crate::layout`]): the [`Handle`] at its start and the buffers after it, so the
//! simulation borrows from the block that holds it. The block never moves while the handle
//! lives (C only ever holds a pointer to it), which is what makes the `'static` lifetime
//! inside [`Handle`] sound: the buffers live exactly as long as the handle, and no reference
//! to them outlives a call. `meniscus_sim_free` drops the handle and, for heap handles,
//! returns the block.
//!
//! # Thread safety
//!
//! A handle is not synchronised. Calls on one handle must not overlap: use it from one thread
//! at a time (it may move between threads). This holds for the read functions too, because a
//! failure records its message in the handle. Different handles are independent and may be
//! used on different threads at once. Functions without a handle are safe from any thread.

use crate::layout::{Layout, MENISCUS_SIM_ALIGN};
use crate::message::{thread_last, Message};
use crate::status::fail;
use crate::status::*;
use crate::{boundary, MENISCUS_MAX_KINDS};
use core::cell::Cell;
use core::ffi::{c_char, c_void};
use core::ptr;
use core::slice;
use meniscus_core::domain::{Dim, Domain};
use meniscus_core::eos::VanDerWaals;
use meniscus_core::kinds::{Kind, KindId};
use meniscus_core::params;
use meniscus_core::storage::Buffers;
use meniscus_core::GridSpec;
use meniscus_core::{Config, DVec3, Particle, Simulation};
use std::alloc;

/// An opaque simulation. Made by `meniscus_sim_new` (heap) or `meniscus_sim_init_in` (caller
/// memory), released by `meniscus_sim_free`.
#[allow(non_camel_case_types)]
pub struct meniscus_sim {
    _private: [u8; 0],
}

/// The settings a simulation is made with. Fill it with
/// `meniscus_params_default(&p, sizeof p)`, then change what you need. Positions, box corners
/// and gravity always have three components; in 2D the `z` components are ignored (box) or
/// must be 0 (gravity).
///
/// ABI policy (0.x): the layout of this struct may change in any minor version. Its first
/// field, `size`, guards against a header that does not match the linked library: every
/// function that reads a `meniscus_params` first checks that `size` equals the library's
/// own `sizeof(meniscus_params)` and otherwise returns `MENISCUS_STATUS_INVALID_PARAMETER`
/// without reading further. From 1.0 on, fields will only be appended and smaller sizes of
/// older callers accepted.
#[allow(non_camel_case_types)]
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct meniscus_params {
    /// `sizeof(meniscus_params)` as the caller was compiled with: set by
    /// `meniscus_params_default`; do not change it.
    pub size: usize,
    /// Most particles the simulation can hold (fixed for its life; at most 2^32 - 1).
    pub particle_capacity: usize,
    /// Neighbour cells the buffers hold: 0 means exactly what the box needs (see
    /// `meniscus_cells_needed`); a smaller non-zero value is `MENISCUS_STATUS_CAPACITY_TOO_SMALL`.
    pub cell_capacity: usize,
    /// 2 or 3.
    pub dim: u32,
    /// Non-zero: the axis (x, y, z) is periodic. A periodic axis must be at least three
    /// kernel supports (9 h) long.
    pub periodic: [u32; 3],
    /// Lower corner of the box.
    pub box_lo: [f64; 3],
    /// Upper corner of the box.
    pub box_hi: [f64; 3],
    /// Smoothing length `h` (the kernel's support is `3h`; the paper's unit of length).
    pub h: f64,
    /// Van der Waals `kT` (k_B T / m) (MODEL.md eq. 10).
    pub eos_kt: f64,
    /// Van der Waals attraction `a`.
    pub eos_attraction: f64,
    /// Van der Waals co-volume `b`.
    pub eos_covolume: f64,
    /// Where the tangent continuation of the EOS starts, as a fraction of `1/b` (0 < f < 1).
    pub eos_limit_fraction: f64,
    /// Body force per unit mass.
    pub gravity: [f64; 3],
    /// Time step: finite, > 0 and at most `0.25 h / sqrt(eos_kt)`, Morris's sound-speed limit
    /// (MODEL.md eq. 14) at the ideal-gas sound speed `sqrt(kT)`, the largest step that limit
    /// allows at any density; a larger one is `MENISCUS_STATUS_INVALID_PARAMETER`. A stable
    /// run usually needs a smaller step (see `stable_dt` in `meniscus_sim_diagnostics`).
    pub dt: f64,
}

/// The library's own `sizeof(meniscus_params)`.
const PARAMS_SIZE: usize = core::mem::size_of::<meniscus_params>();

/// Reads a caller's `meniscus_params` after checking its `size` field (the 0.x ABI policy).
///
/// # Safety
/// `p` is non-null and readable for its first `usize`, and for a whole `meniscus_params`
/// when that `usize` equals `PARAMS_SIZE`.
unsafe fn read_params(p: *const meniscus_params) -> Result<meniscus_params, Failure> {
    // SAFETY: the first field is present in every version of the struct (caller contract).
    let size = unsafe { ptr::addr_of!((*p).size).read_unaligned() };
    if size != PARAMS_SIZE {
        return fail!(
            InvalidParameter,
            "params.size = {size}, but this library's meniscus_params has {PARAMS_SIZE} bytes: \
             fill it with meniscus_params_default(&p, sizeof p) and compile against the header \
             of the linked library ({})",
            env!("CARGO_PKG_VERSION")
        );
    }
    // SAFETY: the sizes agree, so the caller's struct is a whole meniscus_params; every bit
    // pattern is a valid one.
    Ok(unsafe { p.read_unaligned() })
}

/// A particle kind.
#[allow(non_camel_case_types)]
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct meniscus_kind {
    /// Particle mass (> 0; 1 in the paper's units).
    pub mass: f64,
    /// Dynamic viscosity `eta` (>= 0).
    pub viscosity: f64,
    /// Non-zero: fluid (moves); zero: boundary particle (immobile).
    pub mobile: u32,
}

/// Whole-system figures (`meniscus_sim_diagnostics`).
#[allow(non_camel_case_types)]
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct meniscus_diagnostics {
    /// Particles now.
    pub particles: usize,
    /// Particle capacity.
    pub capacity: usize,
    /// Kinds added.
    pub kinds: usize,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time.
    pub time: f64,
    /// `sum of m v^2 / 2` over mobile particles.
    pub kinetic_energy: f64,
    /// `sum of m v` over mobile particles.
    pub momentum: [f64; 3],
    /// Largest speed of a mobile particle.
    pub max_speed: f64,
    /// Largest density at the last evaluation.
    pub max_density: f64,
    /// The stable time step of Morris et al. (1997) for the last evaluated state.
    pub stable_dt: f64,
    /// Particles of each kind.
    pub count_per_kind: [usize; MENISCUS_MAX_KINDS],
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

/// What a `meniscus_sim *` points to.
pub(crate) struct Handle {
    magic: u64,
    owner: Owner,
    pub(crate) poisoned: bool,
    error: Cell<Message>,
    /// Borrows the buffers that follow the handle in its block (see the module docs).
    pub(crate) sim: Simulation<'static>,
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

/// Validated settings: the core config and the cell capacity to lay out.
pub(crate) struct Checked {
    config: Config,
    particles: usize,
    cells: usize,
}

fn vec3(a: [f64; 3]) -> DVec3 {
    DVec3::from_array(a)
}

fn cells_of(spec: &GridSpec) -> Result<usize, Failure> {
    spec.n
        .iter()
        .try_fold(1usize, |acc, &n| acc.checked_mul(n))
        .map_or_else(
            || {
                fail!(
                    InvalidParameter,
                    "the box needs more neighbour cells than can be counted"
                )
            },
            Ok,
        )
}

fn check_params(p: &meniscus_params) -> Result<Checked, Failure> {
    let dim = match p.dim {
        2 => Dim::Two,
        3 => Dim::Three,
        d => return fail!(InvalidParameter, "dim = {d}: must be 2 or 3"),
    };
    let eos = VanDerWaals {
        kt: p.eos_kt,
        attraction: p.eos_attraction,
        covolume: p.eos_covolume,
        limit_fraction: p.eos_limit_fraction,
    };
    let config = Config {
        dim,
        domain: Domain {
            lo: vec3(p.box_lo),
            hi: vec3(p.box_hi),
            periodic: p.periodic.map(|x| x != 0),
        },
        h: p.h,
        eos,
        gravity: vec3(p.gravity),
        dt: p.dt,
    };
    if p.particle_capacity > u32::MAX as usize {
        return fail!(
            InvalidParameter,
            "particle_capacity = {}: at most 2^32 - 1",
            p.particle_capacity
        );
    }
    let spec = config.validate()?;
    let needed = cells_of(&spec)?;
    let cells = match p.cell_capacity {
        0 => needed,
        c if c < needed => {
            return fail!(
                CapacityTooSmall,
                "cell_capacity = {c}, but the box needs {needed} neighbour cells (0 picks it)"
            )
        }
        c => c,
    };
    Ok(Checked {
        config,
        particles: p.particle_capacity,
        cells,
    })
}

fn layout_of(c: &Checked) -> Result<Layout, Failure> {
    Layout::new(c.particles, c.cells).map_or_else(
        || {
            fail!(
                InvalidParameter,
                "{} particles and {} cells need more memory than can be addressed",
                c.particles,
                c.cells
            )
        },
        Ok,
    )
}

/// Makes a handle in a fresh heap block.
pub(crate) fn new_heap(c: &Checked) -> Result<*mut Handle, Failure> {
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
    unsafe { place(block, &l, c.config, owner) }.inspect_err(|_| {
        // SAFETY: allocated just above with `mem`; nothing refers to it.
        unsafe { alloc::dealloc(block, mem) };
    })
}

/// Checks a core config and lays out `particles` particles and the cells its box needs.
#[cfg_attr(not(feature = "host"), allow(dead_code))]
pub(crate) fn checked_config(config: Config, particles: usize) -> Result<Checked, Failure> {
    if particles >= 1 << 31 {
        return fail!(InvalidParameter, "{particles} particles: at most 2^31 - 1");
    }
    let cells = cells_of(&config.validate()?)?;
    Ok(Checked {
        config,
        particles,
        cells,
    })
}

/// Makes a handle in `block`.
///
/// # Safety
/// `block` is aligned to `MENISCUS_SIM_ALIGN`, valid for writes of `layout.total` bytes, not
/// used by anyone else until the handle is freed, and does not move.
unsafe fn place(
    block: *mut u8,
    layout: &Layout,
    config: Config,
    owner: Owner,
) -> Result<*mut Handle, Failure> {
    // SAFETY: the buffer region lies inside the block (Layout::new), after the handle and
    // disjoint from it; it is zeroed before the byte slice is made, so the slice is
    // initialised. It is given the 'static lifetime because it lives as long as the handle
    // (module docs): nothing else uses the block until `meniscus_sim_free`.
    let memory: &'static mut [u8] = unsafe {
        let region = block.add(layout.buffers);
        region.write_bytes(0, layout.buffer_bytes);
        slice::from_raw_parts_mut(region, layout.buffer_bytes)
    };
    let buffers = Buffers::in_memory(memory, layout.particles, layout.cells)?;
    let sim = Simulation::new(config, buffers)?;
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

/// Fills `out` with defaults: 3D, periodic on every axis, the box [0, 10)^3, `h = 1/3`, the
/// paper's drop-oscillation equation of state (kT = 0.067, co-volume 0.014, attraction
/// 0.0052, limit fraction 0.95), no gravity, `dt = 0.005`, capacities 0 (set
/// `particle_capacity`; a cell capacity of 0 means "what the box needs"), and `size`.
/// Pass `size = sizeof *out`: a size other than the library's own `sizeof(meniscus_params)`
/// (a header of another version) is refused and `*out` is left untouched.
///
/// Returns `MENISCUS_STATUS_NULL_PARAMETER` if `out` is NULL, then
/// `MENISCUS_STATUS_INVALID_PARAMETER` for a wrong `size`.
///
/// Thread safety: safe from any thread.
///
/// # Safety
///
/// `out` is NULL or valid for writes of `size` bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_params_default(
    out: *mut meniscus_params,
    size: usize,
) -> meniscus_status {
    boundary::call(|| {
        need(out, "out")?;
        if size != PARAMS_SIZE {
            return fail!(
                InvalidParameter,
                "size = {size}, but this library's meniscus_params has {PARAMS_SIZE} bytes: \
                 pass sizeof(meniscus_params) and compile against the header of the linked \
                 library ({})",
                env!("CARGO_PKG_VERSION")
            );
        }
        let eos = params::DROP.eos(Default::default());
        let p = meniscus_params {
            size: PARAMS_SIZE,
            particle_capacity: 0,
            cell_capacity: 0,
            dim: 3,
            periodic: [1, 1, 1],
            box_lo: [0.0; 3],
            box_hi: [10.0; 3],
            h: 1.0 / 3.0,
            eos_kt: eos.kt,
            eos_attraction: eos.attraction,
            eos_covolume: eos.covolume,
            eos_limit_fraction: eos.limit_fraction,
            gravity: [0.0; 3],
            dt: 0.005,
        };
        // SAFETY: `out` is non-null and, by contract, points to a writable meniscus_params.
        unsafe { out.write(p) };
        Ok(())
    })
}

/// Writes to `*out_cells` the number of neighbour cells the box of `params` needs (the
/// smallest valid `cell_capacity`). Checks every setting first.
///
/// Returns `MENISCUS_STATUS_NULL_PARAMETER` for a NULL pointer and
/// `MENISCUS_STATUS_INVALID_PARAMETER` for an invalid setting.
///
/// Thread safety: safe from any thread.
///
/// # Safety
///
/// Every pointer argument is NULL or valid for the reads and writes described above, and a
/// `sim` argument is NULL or a handle from `meniscus_sim_new` / `meniscus_sim_init_in` that
/// has not been freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_cells_needed(
    params: *const meniscus_params,
    out_cells: *mut usize,
) -> meniscus_status {
    boundary::call(|| {
        need(params, "params")?;
        need(out_cells, "out_cells")?;
        // SAFETY: non-null and valid by contract.
        let mut p = unsafe { read_params(params)? };
        p.cell_capacity = 0;
        let c = check_params(&p)?;
        // SAFETY: non-null and writable by contract.
        unsafe { out_cells.write(c.cells) };
        Ok(())
    })
}

/// Writes to `*out_bytes` how many bytes `meniscus_sim_init_in` needs for a simulation made
/// with `params` (the same block `meniscus_sim_new` takes from the heap). Checks every setting
/// first, so a size is only reported for settings that `meniscus_sim_init_in` accepts.
///
/// Returns `MENISCUS_STATUS_NULL_PARAMETER`, `MENISCUS_STATUS_INVALID_PARAMETER` or
/// `MENISCUS_STATUS_CAPACITY_TOO_SMALL` (cell capacity below what the box needs).
///
/// Thread safety: safe from any thread.
///
/// # Safety
///
/// Every pointer argument is NULL or valid for the reads and writes described above, and a
/// `sim` argument is NULL or a handle from `meniscus_sim_new` / `meniscus_sim_init_in` that
/// has not been freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_size(
    params: *const meniscus_params,
    out_bytes: *mut usize,
) -> meniscus_status {
    boundary::call(|| {
        need(params, "params")?;
        need(out_bytes, "out_bytes")?;
        // SAFETY: as in meniscus_cells_needed.
        let c = check_params(&unsafe { read_params(params)? })?;
        let l = layout_of(&c)?;
        // SAFETY: non-null and writable by contract.
        unsafe { out_bytes.write(l.total) };
        Ok(())
    })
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
        let h = new_heap(&c)?;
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
        let h = unsafe { place(memory.cast(), &l, c.config, Owner::Caller)? };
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

/// Adds a particle kind and writes its index (0, 1, ...) to `*out_kind` (if not NULL). At
/// most `MENISCUS_MAX_KINDS` kinds.
///
/// Returns `MENISCUS_STATUS_NULL_PARAMETER`, `MENISCUS_STATUS_INVALID_PARAMETER` (mass not
/// finite and > 0, viscosity not finite and >= 0) or `MENISCUS_STATUS_FULL`.
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// Every pointer argument is NULL or valid for the reads and writes described above, and a
/// `sim` argument is NULL or a handle from `meniscus_sim_new` / `meniscus_sim_init_in` that
/// has not been freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_add_kind(
    sim: *mut meniscus_sim,
    kind: *const meniscus_kind,
    out_kind: *mut u8,
) -> meniscus_status {
    boundary::with_sim_mut(sim, |h| {
        need(kind, "kind")?;
        // SAFETY: non-null and valid by contract; every bit pattern is a valid meniscus_kind.
        let k = unsafe { kind.read() };
        let id = h.sim.add_kind(Kind {
            mass: k.mass,
            viscosity: k.viscosity,
            mobile: k.mobile != 0,
        })?;
        if !out_kind.is_null() {
            // SAFETY: non-null and writable by contract.
            unsafe { out_kind.write(id.0) };
        }
        Ok(())
    })
}

/// Sets the pairwise-force strength `s_ab = s_ba` between kinds `a` and `b` (MODEL.md
/// eq. 11; 0 until set).
///
/// Returns `MENISCUS_STATUS_UNKNOWN_KIND` or `MENISCUS_STATUS_INVALID_PARAMETER` (not finite).
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// Every pointer argument is NULL or valid for the reads and writes described above, and a
/// `sim` argument is NULL or a handle from `meniscus_sim_new` / `meniscus_sim_init_in` that
/// has not been freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_set_interaction(
    sim: *mut meniscus_sim,
    a: u8,
    b: u8,
    s: f64,
) -> meniscus_status {
    boundary::with_sim_mut(sim, |h| {
        h.sim.set_interaction(KindId(a), KindId(b), s)?;
        Ok(())
    })
}

/// Sets the whole interaction matrix: `matrix` holds `kinds * kinds` strengths, row-major,
/// and `kinds` must equal the number of kinds added. The matrix must be symmetric. Nothing
/// changes on failure.
///
/// Returns `MENISCUS_STATUS_NULL_PARAMETER`, `MENISCUS_STATUS_INVALID_PARAMETER` (wrong
/// `kinds`, not symmetric, not finite).
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// Every pointer argument is NULL or valid for the reads and writes described above, and a
/// `sim` argument is NULL or a handle from `meniscus_sim_new` / `meniscus_sim_init_in` that
/// has not been freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_set_interactions(
    sim: *mut meniscus_sim,
    matrix: *const f64,
    kinds: usize,
) -> meniscus_status {
    boundary::with_sim_mut(sim, |h| {
        let have = h.sim.kinds().len();
        if kinds != have {
            return fail!(
                InvalidParameter,
                "kinds = {kinds}, but the simulation has {have} kinds"
            );
        }
        if kinds == 0 {
            return Ok(());
        }
        need(matrix, "matrix")?;
        // SAFETY: non-null and readable for kinds^2 (at most 64) values by contract.
        let m = unsafe { slice::from_raw_parts(matrix, kinds * kinds) };
        for a in 0..kinds {
            for b in 0..kinds {
                let (x, y) = (m[a * kinds + b], m[b * kinds + a]);
                if !x.is_finite() {
                    return fail!(InvalidParameter, "matrix[{a}][{b}] = {x} is not finite");
                }
                if x != y {
                    return fail!(
                        InvalidParameter,
                        "the matrix is not symmetric: [{a}][{b}] = {x}, [{b}][{a}] = {y}"
                    );
                }
            }
        }
        for a in 0..kinds {
            for b in a..kinds {
                h.sim
                    .set_interaction(KindId(a as u8), KindId(b as u8), m[a * kinds + b])?;
            }
        }
        Ok(())
    })
}

/// Adds `count` particles: `positions` and `velocities` hold `3 * count` doubles (x, y, z per
/// particle; `velocities` may be NULL for particles at rest), `kinds` holds `count` kind
/// indices. All or nothing: on failure no particle is added. Positions along periodic axes
/// are wrapped into the box; in 2D every z must be 0.
///
/// Returns `MENISCUS_STATUS_FULL` (beyond the particle capacity),
/// `MENISCUS_STATUS_NULL_PARAMETER` (`positions` or `kinds` NULL with `count > 0`),
/// `MENISCUS_STATUS_UNKNOWN_KIND` or
/// `MENISCUS_STATUS_INVALID_PARAMETER` (non-finite value, non-zero z in 2D, or a finite
/// coordinate on a periodic axis too far outside the box to be wrapped into it, such as
/// `-DBL_MAX`).
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// Every pointer argument is NULL or valid for the reads and writes described above, and a
/// `sim` argument is NULL or a handle from `meniscus_sim_new` / `meniscus_sim_init_in` that
/// has not been freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_add_particles(
    sim: *mut meniscus_sim,
    count: usize,
    positions: *const f64,
    velocities: *const f64,
    kinds: *const u8,
) -> meniscus_status {
    boundary::with_sim_mut(sim, |h| {
        if count == 0 {
            return Ok(());
        }
        let sim = &mut h.sim;
        let room = sim.capacity() - sim.len();
        if count > room {
            return fail!(
                Full,
                "adding {count} particles to {} exceeds the particle capacity {}",
                sim.len(),
                sim.capacity()
            );
        }
        need(positions, "positions")?;
        need(kinds, "kinds")?;
        // SAFETY: non-null and readable for 3 * count doubles / count kinds by contract;
        // count <= capacity <= 2^32, so the lengths do not overflow.
        let (pos, kind) = unsafe {
            (
                slice::from_raw_parts(positions, 3 * count),
                slice::from_raw_parts(kinds, count),
            )
        };
        let vel = if velocities.is_null() {
            None
        } else {
            // SAFETY: as for positions.
            Some(unsafe { slice::from_raw_parts(velocities, 3 * count) })
        };
        let first = sim.len();
        for i in 0..count {
            let at = |s: &[f64]| DVec3::new(s[3 * i], s[3 * i + 1], s[3 * i + 2]);
            let p = Particle {
                pos: at(pos),
                vel: vel.map_or(DVec3::ZERO, at),
                kind: KindId(kind[i]),
            };
            if let Err(e) = sim.add_particle(p) {
                sim.retain(|j, _| j < first);
                let f = Failure::from(e);
                return fail!(@f.status, "particle {i}: {}", f.message.as_str());
            }
        }
        Ok(())
    })
}

/// Removes particles: `keep` holds `len` flags, one per particle (`len` must equal the
/// particle count); particles whose flag is 0 are removed, the others keep their order (until
/// the next step sorts them by cell: see `meniscus_sim_ids`).
/// Writes the number removed to `*out_removed` (if not NULL).
///
/// Returns `MENISCUS_STATUS_NULL_PARAMETER` (`keep` NULL with particles present) or
/// `MENISCUS_STATUS_INVALID_PARAMETER` (`len` is not the particle count; nothing is removed).
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// Every pointer argument is NULL or valid for the reads and writes described above, and a
/// `sim` argument is NULL or a handle from `meniscus_sim_new` / `meniscus_sim_init_in` that
/// has not been freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_remove_particles(
    sim: *mut meniscus_sim,
    keep: *const u8,
    len: usize,
    out_removed: *mut usize,
) -> meniscus_status {
    boundary::with_sim_mut(sim, |h| {
        let n = h.sim.len();
        if len != n {
            return fail!(
                InvalidParameter,
                "keep has {len} flags; the simulation has {n} particles"
            );
        }
        let removed = if n == 0 {
            0
        } else {
            need(keep, "keep")?;
            // SAFETY: non-null and readable for `len` bytes by contract.
            let keep = unsafe { slice::from_raw_parts(keep, len) };
            h.sim.retain(|i, _| keep[i] != 0)
        };
        if !out_removed.is_null() {
            // SAFETY: non-null and writable by contract.
            unsafe { out_removed.write(removed) };
        }
        Ok(())
    })
}

/// Brings the neighbour grid, densities, pressures and accelerations `a(t)` up to date with
/// the current state, doing only what changed since the last evaluation calls for (nothing
/// right after a step). Optional: a step evaluates what it needs by itself, except that
/// particles added or removed since the last step leave an approximate `a(t)` (added ones
/// start with gravity) that the step uses as it is; call this for an exact `a(t)` (and
/// current densities and pressures to read) before stepping. Sorts the particles by cell
/// when the grid is rebuilt (see `meniscus_sim_ids`).
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// `sim` is NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_refresh(sim: *mut meniscus_sim) -> meniscus_status {
    boundary::with_sim_mut(sim, |h| {
        h.sim.evaluate(&meniscus_core::exec::Serial);
        Ok(())
    })
}

/// Takes `steps` time steps, on the calling thread or, after `meniscus_sim_set_threads`, on
/// the simulation's thread pool (bitwise the same result). A simulation made from a scenario
/// or checkpoint follows the scenario's wall schedule. Stops at the first failing step.
///
/// Returns `MENISCUS_STATUS_STEP_FAILED` (non-finite values: the state is that after the
/// failing step, and the steps before it stay taken).
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// Every pointer argument is NULL or valid for the reads and writes described above, and a
/// `sim` argument is NULL or a handle from `meniscus_sim_new` / `meniscus_sim_init_in` that
/// has not been freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_step(sim: *mut meniscus_sim, steps: u64) -> meniscus_status {
    boundary::with_sim_mut(sim, |h| {
        #[cfg(feature = "host")]
        return crate::host::step(h, steps);
        #[cfg(not(feature = "host"))]
        {
            h.sim.run(steps)?;
            Ok(())
        }
    })
}

/// Sets gravity (3 doubles; z must be 0 in 2D).
///
/// Returns `MENISCUS_STATUS_NULL_PARAMETER` or `MENISCUS_STATUS_INVALID_PARAMETER`.
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// Every pointer argument is NULL or valid for the reads and writes described above, and a
/// `sim` argument is NULL or a handle from `meniscus_sim_new` / `meniscus_sim_init_in` that
/// has not been freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_set_gravity(
    sim: *mut meniscus_sim,
    gravity: *const f64,
) -> meniscus_status {
    boundary::with_sim_mut(sim, |h| {
        need(gravity, "gravity")?;
        // SAFETY: non-null and readable for 3 doubles by contract.
        let g = unsafe { slice::from_raw_parts(gravity, 3) };
        h.sim.set_gravity(DVec3::new(g[0], g[1], g[2]))?;
        Ok(())
    })
}

/// Sets the time step.
///
/// Returns `MENISCUS_STATUS_INVALID_PARAMETER` unless `dt` is finite, > 0 and at most
/// `0.25 h / sqrt(kT)` (see `meniscus_params.dt`).
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// Every pointer argument is NULL or valid for the reads and writes described above, and a
/// `sim` argument is NULL or a handle from `meniscus_sim_new` / `meniscus_sim_init_in` that
/// has not been freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_set_dt(sim: *mut meniscus_sim, dt: f64) -> meniscus_status {
    boundary::with_sim_mut(sim, |h| {
        h.sim.set_dt(dt)?;
        Ok(())
    })
}

/// Writes the number of particles to `*out_count`.
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// Every pointer argument is NULL or valid for the reads and writes described above, and a
/// `sim` argument is NULL or a handle from `meniscus_sim_new` / `meniscus_sim_init_in` that
/// has not been freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_len(
    sim: *const meniscus_sim,
    out_count: *mut usize,
) -> meniscus_status {
    boundary::with_sim(sim, |h| {
        need(out_count, "out_count")?;
        // SAFETY: non-null and writable by contract.
        unsafe { out_count.write(h.sim.len()) };
        Ok(())
    })
}

/// Copies `values` into `out` (`len` elements of room).
fn copy_out<T: Copy>(out: *mut T, len: usize, values: &[T], what: &str) -> Result<(), Failure> {
    if len < values.len() {
        return fail!(
            BufferTooSmall,
            "{what}: the buffer holds {len} values; {} are needed",
            values.len()
        );
    }
    if values.is_empty() {
        return Ok(());
    }
    need(out, "out")?;
    // SAFETY: non-null and writable for `len >= values.len()` elements by contract; the
    // caller's buffer cannot overlap the handle's (which the caller must not touch).
    unsafe { ptr::copy_nonoverlapping(values.as_ptr(), out, values.len()) };
    Ok(())
}

fn flat(v: &[DVec3]) -> &[f64] {
    const _: () = assert!(core::mem::size_of::<DVec3>() == 24);
    // SAFETY: DVec3 is `#[repr(C)]` with three f64 fields and no padding (size 24, align 8,
    // checked above), so `v` is `3 * v.len()` initialised f64s, borrowed for as long as `v`.
    unsafe { slice::from_raw_parts(v.as_ptr().cast::<f64>(), 3 * v.len()) }
}

/// Copies the positions (x, y, z per particle, `3 * count` doubles) into `out`, which holds
/// `len` doubles.
///
/// Returns `MENISCUS_STATUS_BUFFER_TOO_SMALL` if `len < 3 * count` (nothing is written) or
/// `MENISCUS_STATUS_NULL_PARAMETER`. With no particles `out` may be NULL.
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// Every pointer argument is NULL or valid for the reads and writes described above, and a
/// `sim` argument is NULL or a handle from `meniscus_sim_new` / `meniscus_sim_init_in` that
/// has not been freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_positions(
    sim: *const meniscus_sim,
    out: *mut f64,
    len: usize,
) -> meniscus_status {
    boundary::with_sim(sim, |h| {
        copy_out(out, len, flat(h.sim.positions()), "positions")
    })
}

/// Copies the velocities (`3 * count` doubles) into `out`, like `meniscus_sim_positions`.
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// Every pointer argument is NULL or valid for the reads and writes described above, and a
/// `sim` argument is NULL or a handle from `meniscus_sim_new` / `meniscus_sim_init_in` that
/// has not been freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_velocities(
    sim: *const meniscus_sim,
    out: *mut f64,
    len: usize,
) -> meniscus_status {
    boundary::with_sim(sim, |h| {
        copy_out(out, len, flat(h.sim.velocities()), "velocities")
    })
}

/// Copies the densities (`count` doubles, as of the last force evaluation: 0 for particles
/// added since) into `out`, which holds `len` doubles.
///
/// Returns `MENISCUS_STATUS_BUFFER_TOO_SMALL` or `MENISCUS_STATUS_NULL_PARAMETER`.
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// Every pointer argument is NULL or valid for the reads and writes described above, and a
/// `sim` argument is NULL or a handle from `meniscus_sim_new` / `meniscus_sim_init_in` that
/// has not been freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_densities(
    sim: *const meniscus_sim,
    out: *mut f64,
    len: usize,
) -> meniscus_status {
    boundary::with_sim(sim, |h| copy_out(out, len, h.sim.densities(), "densities"))
}

/// Copies the EOS pressures (`count` doubles, as of the last force evaluation) into `out`.
///
/// Returns `MENISCUS_STATUS_BUFFER_TOO_SMALL` or `MENISCUS_STATUS_NULL_PARAMETER`.
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// Every pointer argument is NULL or valid for the reads and writes described above, and a
/// `sim` argument is NULL or a handle from `meniscus_sim_new` / `meniscus_sim_init_in` that
/// has not been freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_pressures(
    sim: *const meniscus_sim,
    out: *mut f64,
    len: usize,
) -> meniscus_status {
    boundary::with_sim(sim, |h| copy_out(out, len, h.sim.pressures(), "pressures"))
}

/// Copies the kind index of every particle (`count` bytes) into `out`, which holds `len`.
///
/// Returns `MENISCUS_STATUS_BUFFER_TOO_SMALL` or `MENISCUS_STATUS_NULL_PARAMETER`.
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// Every pointer argument is NULL or valid for the reads and writes described above, and a
/// `sim` argument is NULL or a handle from `meniscus_sim_new` / `meniscus_sim_init_in` that
/// has not been freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_kinds(
    sim: *const meniscus_sim,
    out: *mut u8,
    len: usize,
) -> meniscus_status {
    boundary::with_sim(sim, |h| copy_out(out, len, h.sim.kind_indices(), "kinds"))
}

/// Copies every particle's id (`count` values) into `out`, which holds `len`.
///
/// Ids are given in the order particles are added (0, 1, 2, ...) and follow a particle for its
/// life. Indices do not: every step sorts the particles by neighbour cell, so the particle at
/// index `i` of `meniscus_sim_positions` may be another one after `meniscus_sim_step`. Match
/// particles across steps by id.
///
/// Returns `MENISCUS_STATUS_BUFFER_TOO_SMALL` or `MENISCUS_STATUS_NULL_PARAMETER`.
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// Every pointer argument is NULL or valid for the reads and writes described above, and a
/// `sim` argument is NULL or a handle from `meniscus_sim_new` / `meniscus_sim_init_in` that
/// has not been freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_ids(
    sim: *const meniscus_sim,
    out: *mut u32,
    len: usize,
) -> meniscus_status {
    boundary::with_sim(sim, |h| copy_out(out, len, h.sim.ids(), "ids"))
}

/// Fills `*out` with whole-system figures (no neighbour search; densities and the stable
/// time step refer to the last force evaluation).
///
/// Returns `MENISCUS_STATUS_NULL_PARAMETER`.
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// Every pointer argument is NULL or valid for the reads and writes described above, and a
/// `sim` argument is NULL or a handle from `meniscus_sim_new` / `meniscus_sim_init_in` that
/// has not been freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_diagnostics(
    sim: *const meniscus_sim,
    out: *mut meniscus_diagnostics,
) -> meniscus_status {
    boundary::with_sim(sim, |h| {
        need(out, "out")?;
        let s = &h.sim;
        let sum = s.summary();
        let d = meniscus_diagnostics {
            particles: s.len(),
            capacity: s.capacity(),
            kinds: s.kinds().len(),
            steps: s.steps(),
            time: s.time(),
            kinetic_energy: sum.kinetic_energy,
            momentum: sum.momentum.to_array(),
            max_speed: sum.max_speed,
            max_density: sum.max_density,
            stable_dt: s.stable_dt().dt(),
            count_per_kind: sum.count_per_kind,
        };
        // SAFETY: non-null and writable by contract.
        unsafe { out.write(d) };
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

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
