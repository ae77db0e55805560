//! Getters for what a simulation was made with: the time step, `h`, the box, gravity and the
//! kinds. A simulation made from scenario text or a checkpoint is known only through these.

use crate::boundary;
use crate::change::meniscus_kind;
use crate::sim::{meniscus_sim, need};
use crate::status::{fail, meniscus_status};
use core::slice;
use meniscus_core::domain::Dim;
use meniscus_core::kinds::KindId;

/// Writes the time step of the next `meniscus_sim_step` to `*out_dt`: the `dt` of the
/// params, of the scenario's `[time] dt`, of the checkpoint, or of the last
/// `meniscus_sim_set_dt`. A scenario with `[time] auto_dt` starts at the provisional
/// `0.001` that `meniscus run` also starts from; the C API never changes the step by itself
/// (the automatic step is not applied: read `stable_dt` from `meniscus_sim_diagnostics`
/// after `meniscus_sim_refresh` and set a fraction of it with `meniscus_sim_set_dt`).
///
/// Returns `MENISCUS_STATUS_NULL_PARAMETER`.
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// `out_dt` is NULL or writable; `sim` is NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_dt(
    sim: *const meniscus_sim,
    out_dt: *mut f64,
) -> meniscus_status {
    boundary::with_sim(sim, |h| {
        need(out_dt, "out_dt")?;
        // SAFETY: non-null and writable by contract.
        unsafe { out_dt.write(h.sim.config().dt) };
        Ok(())
    })
}

/// Writes the smoothing length `h` to `*out_h` (the kernel's support is `3h`; a scenario's
/// `[kernel] range` is `3h`).
///
/// Returns `MENISCUS_STATUS_NULL_PARAMETER`.
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// `out_h` is NULL or writable; `sim` is NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_h(
    sim: *const meniscus_sim,
    out_h: *mut f64,
) -> meniscus_status {
    boundary::with_sim(sim, |h| {
        need(out_h, "out_h")?;
        // SAFETY: non-null and writable by contract.
        unsafe { out_h.write(h.sim.config().h) };
        Ok(())
    })
}

/// Writes the box: its dimension (2 or 3) to `*out_dim`, the lower and upper corners to
/// `out_lo` and `out_hi` (3 doubles each; in 2D the z components are those given, and
/// ignored) and one flag per axis to `out_periodic` (3 values, 1 for a periodic axis).
///
/// Returns `MENISCUS_STATUS_NULL_PARAMETER` (any pointer NULL; nothing is written).
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// `out_dim` is NULL or writable, `out_lo`, `out_hi` and `out_periodic` are NULL or writable
/// for 3 values each; `sim` is NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_box(
    sim: *const meniscus_sim,
    out_dim: *mut u32,
    out_lo: *mut f64,
    out_hi: *mut f64,
    out_periodic: *mut u32,
) -> meniscus_status {
    boundary::with_sim(sim, |h| {
        need(out_dim, "out_dim")?;
        need(out_lo, "out_lo")?;
        need(out_hi, "out_hi")?;
        need(out_periodic, "out_periodic")?;
        let c = h.sim.config();
        let dim = match c.dim {
            Dim::Two => 2,
            Dim::Three => 3,
        };
        // SAFETY: non-null and writable for 1, 3, 3 and 3 values by contract.
        unsafe {
            out_dim.write(dim);
            slice::from_raw_parts_mut(out_lo, 3).copy_from_slice(&c.domain.lo.to_array());
            slice::from_raw_parts_mut(out_hi, 3).copy_from_slice(&c.domain.hi.to_array());
            slice::from_raw_parts_mut(out_periodic, 3)
                .copy_from_slice(&c.domain.periodic.map(u32::from));
        }
        Ok(())
    })
}

/// Writes gravity, the body force per unit mass, to `out` (3 doubles; z is 0 in 2D).
///
/// Returns `MENISCUS_STATUS_NULL_PARAMETER`.
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// `out` is NULL or writable for 3 doubles; `sim` is NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_gravity(
    sim: *const meniscus_sim,
    out: *mut f64,
) -> meniscus_status {
    boundary::with_sim(sim, |h| {
        need(out, "out")?;
        let g = h.sim.config().gravity.to_array();
        // SAFETY: non-null and writable for 3 doubles by contract.
        unsafe { slice::from_raw_parts_mut(out, 3).copy_from_slice(&g) };
        Ok(())
    })
}

/// Writes kind `kind` (an index below the `kinds` count of `meniscus_sim_diagnostics`) to
/// `*out`.
///
/// Returns `MENISCUS_STATUS_NULL_PARAMETER` or `MENISCUS_STATUS_UNKNOWN_KIND` (nothing is
/// written).
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// `out` is NULL or writable; `sim` is NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_kind(
    sim: *const meniscus_sim,
    kind: u8,
    out: *mut meniscus_kind,
) -> meniscus_status {
    boundary::with_sim(sim, |h| {
        need(out, "out")?;
        let kinds = h.sim.kinds();
        let Some(k) = kinds.get(KindId(kind)) else {
            return fail!(
                UnknownKind,
                "kind {kind}: the simulation has {} kinds",
                kinds.len()
            );
        };
        let k = meniscus_kind {
            mass: k.mass,
            viscosity: k.viscosity,
            mobile: u32::from(k.mobile),
        };
        // SAFETY: non-null and writable by contract.
        unsafe { out.write(k) };
        Ok(())
    })
}

/// Writes the pairwise-force strength `s_ab` between kinds `a` and `b` (MODEL.md eq. 11) to
/// `*out`.
///
/// Returns `MENISCUS_STATUS_NULL_PARAMETER` or `MENISCUS_STATUS_UNKNOWN_KIND`.
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// `out` is NULL or writable; `sim` is NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_interaction(
    sim: *const meniscus_sim,
    a: u8,
    b: u8,
    out: *mut f64,
) -> meniscus_status {
    boundary::with_sim(sim, |h| {
        need(out, "out")?;
        let kinds = h.sim.kinds();
        for k in [a, b] {
            if !kinds.contains(KindId(k)) {
                return fail!(
                    UnknownKind,
                    "kind {k}: the simulation has {} kinds",
                    kinds.len()
                );
            }
        }
        // SAFETY: non-null and writable by contract.
        unsafe { out.write(kinds.interaction(a, b)) };
        Ok(())
    })
}
