//! Functions that change a simulation: kinds and interactions, particles, gravity, the time
//! step, and stepping.

use crate::boundary;
use crate::sim::*;
use crate::status::fail;
use crate::status::*;
use core::slice;
use meniscus_core::kinds::{Kind, KindId};
use meniscus_core::{DVec3, Particle};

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
