//! `meniscus_params`: the settings a simulation is made with, their check (with the size
//! field of the 0.x ABI policy), and the functions that need only them (defaults, the cells
//! and bytes a simulation needs).

use crate::boundary;
use crate::layout::Layout;
use crate::sim::*;
use crate::status::fail;
use crate::status::*;
use core::ptr;
use meniscus_core::domain::{Dim, Domain};
use meniscus_core::eos::VanDerWaals;
use meniscus_core::params;
use meniscus_core::GridSpec;
use meniscus_core::{Config, DVec3};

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
pub(crate) unsafe fn read_params(p: *const meniscus_params) -> Result<meniscus_params, Failure> {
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

/// Validated settings: the core config and the cell capacity to lay out.
pub(crate) struct Checked {
    pub(crate) config: Config,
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

pub(crate) fn check_params(p: &meniscus_params) -> Result<Checked, Failure> {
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

pub(crate) fn layout_of(c: &Checked) -> Result<Layout, Failure> {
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
