//! Walls other than boundary particles (MODEL.md, "Boundaries"): reflecting planes and
//! cylinders (bounce-back, optionally moving), and Morris no-slip walls (MODEL.md eq. 13).
//!
//! On a simulation made from a scenario or checkpoint, the first call of a wall function here
//! ends the scenario's wall schedule: from then on the walls are those set through this API.

use crate::boundary;
use crate::sim::{meniscus_sim, Handle};
use crate::status::{fail, meniscus_status, Failure, Status};
use core::slice;
use meniscus_core::error::WallError;
use meniscus_core::exec::Serial;
use meniscus_core::placement::Shape;
use meniscus_core::walls::{Cylinder, NoSlipWall, Plane, WallMotion};
use meniscus_core::DVec3;

/// Uniform motion of a wall: it moves at `speed` from time `start` to `stop` and rests before
/// and after. A plane moves along its normal; a cylinder's radius grows (negative speed:
/// shrinks). All zero: at rest.
#[allow(non_camel_case_types)]
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct meniscus_wall_motion {
    /// Speed (length per unit time).
    pub speed: f64,
    /// When the motion starts.
    pub start: f64,
    /// When it stops (not before `start`).
    pub stop: f64,
}

impl From<WallError> for Failure {
    fn from(e: WallError) -> Self {
        let status = match e {
            WallError::Full(_) => Status::Full,
            _ => Status::InvalidParameter,
        };
        Failure::new(status, format_args!("{e}"))
    }
}

/// Ends a scenario's wall schedule (host builds).
fn walls_changed(_h: &mut Handle) {
    #[cfg(feature = "host")]
    crate::host::walls_changed(_h);
}

/// Reads three doubles.
///
/// # Safety
/// `p` is NULL or readable for three doubles.
unsafe fn vec3(p: *const f64, name: &str) -> Result<DVec3, Failure> {
    if p.is_null() {
        return fail!(NullParameter, "`{name}` is NULL");
    }
    // SAFETY: as the caller promises.
    let v = unsafe { slice::from_raw_parts(p, 3) };
    Ok(DVec3::new(v[0], v[1], v[2]))
}

/// Reads an optional motion.
///
/// # Safety
/// `m` is NULL or points to a meniscus_wall_motion.
unsafe fn motion(m: *const meniscus_wall_motion) -> WallMotion {
    if m.is_null() {
        return WallMotion::REST;
    }
    // SAFETY: as the caller promises; every bit pattern is valid.
    let m = unsafe { m.read() };
    WallMotion {
        speed: m.speed,
        start: m.start,
        stop: m.stop,
    }
}

/// Adds a reflecting plane through `point` (3 doubles) with `normal` (3 doubles, towards the
/// fluid; normalised here). `motion` may be NULL (at rest). At most 8 planes.
///
/// Returns `MENISCUS_STATUS_NULL_PARAMETER`, `MENISCUS_STATUS_INVALID_PARAMETER` (non-finite,
/// zero normal, stop before start) or `MENISCUS_STATUS_FULL`.
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// Every pointer argument is NULL or valid for the reads described above, and `sim` is NULL
/// or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_add_plane(
    sim: *mut meniscus_sim,
    point: *const f64,
    normal: *const f64,
    motion_or_null: *const meniscus_wall_motion,
) -> meniscus_status {
    boundary::with_sim_mut(sim, |h| {
        walls_changed(h);
        // SAFETY: as the function's contract.
        let (point, normal, motion) = unsafe {
            (
                vec3(point, "point")?,
                vec3(normal, "normal")?,
                motion(motion_or_null),
            )
        };
        h.sim.walls_mut().add_plane(Plane {
            point,
            normal,
            motion,
        })?;
        Ok(())
    })
}

/// Adds a reflecting cylinder (a circle in 2D: take the axis along z) through `center` (3
/// doubles) along `axis` (3 doubles), of `radius`, with the fluid inside (`inside` non-zero)
/// or outside. `motion` (NULL: at rest) changes the radius. At most 4 cylinders.
///
/// Returns `MENISCUS_STATUS_NULL_PARAMETER`, `MENISCUS_STATUS_INVALID_PARAMETER` or
/// `MENISCUS_STATUS_FULL`.
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// As `meniscus_sim_add_plane`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_add_cylinder(
    sim: *mut meniscus_sim,
    center: *const f64,
    axis: *const f64,
    radius: f64,
    inside: u32,
    motion_or_null: *const meniscus_wall_motion,
) -> meniscus_status {
    boundary::with_sim_mut(sim, |h| {
        walls_changed(h);
        // SAFETY: as the function's contract.
        let (center, axis, motion) = unsafe {
            (
                vec3(center, "center")?,
                vec3(axis, "axis")?,
                motion(motion_or_null),
            )
        };
        h.sim.walls_mut().add_cylinder(Cylinder {
            center,
            axis,
            radius,
            inside: inside != 0,
            motion,
        })?;
        Ok(())
    })
}

/// Adds a planar no-slip wall for Morris's artificial boundary velocity (MODEL.md eq. 13): through `point`
/// with `normal` towards the fluid (3 doubles each; the solid, and its boundary particles,
/// lie on the other side). At most 8.
///
/// Returns `MENISCUS_STATUS_NULL_PARAMETER`, `MENISCUS_STATUS_INVALID_PARAMETER` or
/// `MENISCUS_STATUS_FULL`.
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// As `meniscus_sim_add_plane`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_add_no_slip_wall(
    sim: *mut meniscus_sim,
    point: *const f64,
    normal: *const f64,
) -> meniscus_status {
    boundary::with_sim_mut(sim, |h| {
        walls_changed(h);
        // SAFETY: as the function's contract.
        let (point, normal) = unsafe { (vec3(point, "point")?, vec3(normal, "normal")?) };
        h.sim
            .walls_mut()
            .add_no_slip(NoSlipWall { point, normal })?;
        Ok(())
    })
}

/// Removes every wall (planes, cylinders, no-slip walls): releases a squeezed drop.
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// `sim` is NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_clear_walls(sim: *mut meniscus_sim) -> meniscus_status {
    boundary::with_sim_mut(sim, |h| {
        walls_changed(h);
        let w = h.sim.walls_mut();
        w.clear_planes();
        w.clear_cylinders();
        w.clear_no_slip();
        Ok(())
    })
}

/// The mechanical pressure averaged over the disc (2D) or sphere (3D) of `radius` about
/// `center` (3 doubles): the EOS part `(1/V) sum of (m/rho) P` and the pairwise-force virial part,
/// whose sum is the pressure of the Laplace law (MODEL.md, "Validation targets"). Rebuilds
/// the neighbour grid and densities first if particles changed since the last step.
/// `out_eos`, `out_virial` and `out_count` (particles in the region) may each be NULL.
///
/// Returns `MENISCUS_STATUS_NULL_PARAMETER` or `MENISCUS_STATUS_INVALID_PARAMETER` (radius
/// not finite and > 0).
///
/// Thread safety: no other call on `sim` may overlap.
///
/// # Safety
///
/// Every pointer argument is NULL or valid for the reads and writes described above, and
/// `sim` is NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn meniscus_sim_mechanical_pressure(
    sim: *mut meniscus_sim,
    center: *const f64,
    radius: f64,
    out_eos: *mut f64,
    out_virial: *mut f64,
    out_count: *mut usize,
) -> meniscus_status {
    boundary::with_sim_mut(sim, |h| {
        // SAFETY: as the function's contract.
        let center = unsafe { vec3(center, "center")? };
        if !(radius.is_finite() && radius > 0.0 && center.is_finite()) {
            return fail!(
                InvalidParameter,
                "the region needs a finite centre and a finite radius > 0 (radius = {radius})"
            );
        }
        let p = h
            .sim
            .mechanical_pressure(&Serial, Shape::Ball { center, radius });
        // SAFETY: each is NULL or writable by contract.
        unsafe {
            if !out_eos.is_null() {
                out_eos.write(p.eos);
            }
            if !out_virial.is_null() {
                out_virial.write(p.virial);
            }
            if !out_count.is_null() {
                out_count.write(p.count);
            }
        }
        Ok(())
    })
}
