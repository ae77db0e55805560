//! Functions that read a simulation: its particle arrays (through one copier, `copy_out`)
//! and its whole-system figures.

use crate::boundary;
use crate::sim::BlockStorage;
use crate::sim::*;
use crate::status::fail;
use crate::status::*;
use crate::MENISCUS_MAX_KINDS;
use core::ptr;
use core::slice;
use meniscus_core::{DVec3, Simulation};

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

/// The one copier of every array reader: checks `sim`, then copies the array `get` picks
/// (`what` names it in messages) into `out`, which holds `len` elements.
fn read_array<T: Copy>(
    sim: *const meniscus_sim,
    out: *mut T,
    len: usize,
    what: &str,
    get: impl for<'s> FnOnce(&'s Simulation<BlockStorage>) -> &'s [T],
) -> meniscus_status {
    boundary::with_sim(sim, |h| copy_out(out, len, get(&h.sim), what))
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
    read_array(sim, out, len, "positions", |s| flat(s.positions()))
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
    read_array(sim, out, len, "velocities", |s| flat(s.velocities()))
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
    read_array(sim, out, len, "densities", |s| s.densities())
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
    read_array(sim, out, len, "pressures", |s| s.pressures())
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
    read_array(sim, out, len, "kinds", |s| s.kind_indices())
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
    read_array(sim, out, len, "ids", |s| s.ids())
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
