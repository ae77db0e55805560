//! Storage in two layers (STYLE.md practice 3).
//!
//! [`Buffers`] is a set of slices lent by the caller: a C code or firmware owns the memory and
//! the simulation borrows it. [`FixedStorage`] is the convenience layer on top: const-generic
//! arrays for `N` particles and `C` cells that lend themselves as [`Buffers`]. Capacity is
//! fixed when a simulation is made and nothing grows during a step.

use glam::DVec3;

/// Caller-lent per-particle and per-cell buffers. Particle arrays need the same length (the
/// capacity; the shortest wins); `cell_start` needs one more entry than the cell capacity.
#[derive(Debug)]
pub struct Buffers<'a> {
    /// Positions.
    pub pos: &'a mut [DVec3],
    /// Velocities.
    pub vel: &'a mut [DVec3],
    /// Predicted velocities `v* = v + Δt a` (the viscous term of `a(t+Δt)`).
    pub vel_pred: &'a mut [DVec3],
    /// Accelerations.
    pub acc: &'a mut [DVec3],
    /// Densities.
    pub rho: &'a mut [f64],
    /// `1/ρ`, kept with the densities for the force pass.
    pub inv_rho: &'a mut [f64],
    /// Pressures.
    pub pres: &'a mut [f64],
    /// Signed distance to the nearest no-slip wall (Morris walls only).
    pub wall_d: &'a mut [f64],
    /// Kind indices.
    pub kind: &'a mut [u8],
    /// Persistent particle ids (particles move in the arrays as they are sorted by cell).
    pub id: &'a mut [u32],
    /// Each particle's cell.
    pub cell_of: &'a mut [u32],
    /// The cell sort's permutation (scratch of each grid rebuild).
    pub order: &'a mut [u32],
    /// Start of each cell's run of particles (cells + 1 entries).
    pub cell_start: &'a mut [u32],
    /// Optional scratch (any length, may be empty): the density pass's hit masks, which the
    /// force pass of the same step reads instead of testing the candidates again (AVX2 lanes;
    /// `passes::MarksOut`). A particle needs half a byte per group of four candidates: about
    /// 35 bytes at 155 neighbours, 56 at 250; those that do not fit in their run of cells'
    /// share (`len / particles` bytes each) are searched twice. The results are the same bits
    /// with or without it.
    pub pair_marks: &'a mut [u8],
}

impl Buffers<'_> {
    /// Particle capacity: the shortest particle array.
    pub fn particle_capacity(&self) -> usize {
        [
            self.pos.len(),
            self.vel.len(),
            self.vel_pred.len(),
            self.acc.len(),
            self.rho.len(),
            self.inv_rho.len(),
            self.pres.len(),
            self.wall_d.len(),
            self.kind.len(),
            self.id.len(),
            self.cell_of.len(),
            self.order.len(),
        ]
        .into_iter()
        .min()
        .unwrap_or(0)
    }

    /// Cell capacity.
    pub fn cell_capacity(&self) -> usize {
        self.cell_start.len().saturating_sub(1)
    }

    /// Bytes of buffer per particle and per cell for a given layout (for sizing).
    pub const BYTES_PER_PARTICLE: usize = 4 * core::mem::size_of::<DVec3>() + 4 * 8 + 1 + 3 * 4;
    /// Bytes per cell.
    pub const BYTES_PER_CELL: usize = 4;
    /// The bytes of [`Self::pair_marks`] per particle the host lends (not counted in
    /// [`Self::BYTES_PER_PARTICLE`]: the scratch is optional).
    pub const PAIR_MARKS_PER_PARTICLE: usize = 40;
}

/// Owned fixed-capacity storage for `N` particles and `C - 1` cells (`C` cell-start entries:
/// one more than the cells closes the last cell).
#[derive(Debug)]
pub struct FixedStorage<const N: usize, const C: usize> {
    pos: [DVec3; N],
    vel: [DVec3; N],
    vel_pred: [DVec3; N],
    acc: [DVec3; N],
    rho: [f64; N],
    inv_rho: [f64; N],
    pres: [f64; N],
    wall_d: [f64; N],
    kind: [u8; N],
    id: [u32; N],
    cell_of: [u32; N],
    order: [u32; N],
    cell_start: [u32; C],
}

impl<const N: usize, const C: usize> Default for FixedStorage<N, C> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize, const C: usize> FixedStorage<N, C> {
    /// Zeroed storage.
    pub const fn new() -> Self {
        FixedStorage {
            pos: [DVec3::ZERO; N],
            vel: [DVec3::ZERO; N],
            vel_pred: [DVec3::ZERO; N],
            acc: [DVec3::ZERO; N],
            rho: [0.0; N],
            inv_rho: [0.0; N],
            pres: [0.0; N],
            wall_d: [0.0; N],
            kind: [0; N],
            id: [0; N],
            cell_of: [0; N],
            order: [0; N],
            cell_start: [0; C],
        }
    }

    /// Lends the arrays. The cell capacity is `C - 1` (one entry closes the last cell).
    pub fn buffers(&mut self) -> Buffers<'_> {
        Buffers {
            pos: &mut self.pos,
            vel: &mut self.vel,
            vel_pred: &mut self.vel_pred,
            acc: &mut self.acc,
            rho: &mut self.rho,
            inv_rho: &mut self.inv_rho,
            pres: &mut self.pres,
            wall_d: &mut self.wall_d,
            kind: &mut self.kind,
            id: &mut self.id,
            cell_of: &mut self.cell_of,
            order: &mut self.order,
            cell_start: &mut self.cell_start,
            pair_marks: &mut [],
        }
    }
}
