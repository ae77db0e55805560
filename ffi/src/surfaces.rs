//! A fracture's two reflecting surfaces as height fields (`docs/MODEL.md`, "Bounce-back at
//! the fracture surfaces"), and the floor on boundary particles' pressure.

use crate::boundary;
use crate::sim::meniscus_sim;
use crate::status::{fail, meniscus_status};
use core::slice;
use meniscus_core::surfaces::{Bounce, SurfaceGrid};

/// Most grid points per surface the C ABI takes (2^26: 512 MiB of heights per surface).
pub const MENISCUS_MAX_SURFACE_POINTS: usize = 1 << 26;

/// The grid of a pair of height fields: `nx` by `ny` points (at least 4 each), point
/// `(i, j)` at `(origin_x + i dx, origin_y + j dy)`, periodic with periods `nx dx` and
/// `ny dy`. `no_slip` non-zero reverses the whole velocity of a bouncing particle, zero
/// only its normal component (specular).
#[allow(non_camel_case_types)]
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct meniscus_surface_grid {
    /// Points along x.
    pub nx: usize,
    /// Points along y.
    pub ny: usize,
    /// x of point (0, 0).
    pub origin_x: f64,
    /// y of point (0, 0).
    pub origin_y: f64,
    /// Spacing along x.
    pub dx: f64,
    /// Spacing along y.
    pub dy: f64,
    /// Non-zero: no-slip bounce-back (the whole velocity reversed).
    pub no_slip: i32,
}

/// Sets the fracture's reflecting surfaces: `lower` and `upper` hold `nx * ny` heights each,
/// row-major in y (point `(i, j)` at `j * nx + i`), the lower never above the upper. From
/// the next step on every mobile particle below the lower or above the upper surface is put
/// back along the local normal inside the step. The heights are copied (into heap storage
/// the handle owns, also for a handle in caller memory).
///
/// Returns `MENISCUS_STATUS_NULL_PARAMETER` or `MENISCUS_STATUS_INVALID_PARAMETER` (a grid
/// under 4 points along an axis or over `MENISCUS_MAX_SURFACE_POINTS`, a spacing not finite
/// and > 0, heights not finite or crossing).
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// `grid` is NULL or points to a `meniscus_surface_grid`; `lower` and `upper` are NULL or
/// readable for `grid->nx * grid->ny` doubles each; `sim` is NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_set_surfaces(
    sim: *mut meniscus_sim,
    grid: *const meniscus_surface_grid,
    lower: *const f64,
    upper: *const f64,
) -> meniscus_status {
    boundary::with_sim_mut(sim, |h| {
        for (p, name) in [
            (grid.cast::<f64>(), "grid"),
            (lower, "lower"),
            (upper, "upper"),
        ] {
            if p.is_null() {
                return fail!(NullParameter, "`{name}` is NULL");
            }
        }
        // SAFETY: as the function's contract; every bit pattern of the struct is valid.
        let g = unsafe { grid.read() };
        let points =
            g.nx.checked_mul(g.ny)
                .filter(|&n| n <= MENISCUS_MAX_SURFACE_POINTS);
        let Some(points) = points else {
            return fail!(
                InvalidParameter,
                "`grid`: nx * ny = {} x {} is over MENISCUS_MAX_SURFACE_POINTS ({})",
                g.nx,
                g.ny,
                MENISCUS_MAX_SURFACE_POINTS
            );
        };
        let core = SurfaceGrid {
            nx: g.nx,
            ny: g.ny,
            origin: [g.origin_x, g.origin_y],
            spacing: [g.dx, g.dy],
            bounce: if g.no_slip != 0 {
                Bounce::NoSlip
            } else {
                Bounce::Specular
            },
        };
        core.validate()?;
        // SAFETY: as the function's contract: `points` doubles each.
        let (lo, hi) = unsafe {
            (
                slice::from_raw_parts(lower, points),
                slice::from_raw_parts(upper, points),
            )
        };
        h.sim.set_surfaces(core, lo, hi)?;
        Ok(())
    })
}

/// Removes the reflecting surfaces.
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// `sim` is NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_clear_surfaces(sim: *mut meniscus_sim) -> meniscus_status {
    boundary::with_sim_mut(sim, |h| {
        h.sim.clear_surfaces();
        Ok(())
    })
}

/// Writes to `out` how many mobile particles the surfaces put back in the last step.
///
/// Returns `MENISCUS_STATUS_NULL_PARAMETER`.
///
/// # Safety
///
/// `out` is NULL or writable for one `uint64_t`; `sim` is NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_surface_bounces(
    sim: *const meniscus_sim,
    out: *mut u64,
) -> meniscus_status {
    boundary::with_sim(sim, |h| {
        if out.is_null() {
            return fail!(NullParameter, "`out` is NULL");
        }
        // SAFETY: as the function's contract.
        unsafe { out.write(h.sim.surface_bounces()) };
        Ok(())
    })
}

/// Floors the pressure of boundary (immobile) particles at `floor` when `enabled` is
/// non-zero (0 keeps a wall from pulling fluid in through the pressure term); `enabled` zero
/// restores the plain summation. The next step recomputes the accelerations first.
///
/// Returns `MENISCUS_STATUS_INVALID_PARAMETER` (an enabled floor that is not finite).
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// `sim` is NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_set_boundary_pressure_floor(
    sim: *mut meniscus_sim,
    floor: f64,
    enabled: i32,
) -> meniscus_status {
    boundary::with_sim_mut(sim, |h| {
        h.sim
            .set_boundary_pressure_floor((enabled != 0).then_some(floor))?;
        Ok(())
    })
}
