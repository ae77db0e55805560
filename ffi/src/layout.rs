//! Where a simulation's parts lie in one block of memory.
//!
//! A simulation is one block: the handle at offset 0, then every particle and cell buffer of
//! `meniscus_core::storage::Buffers`, each aligned for its type. `meniscus_sim_new` takes the
//! block from the heap; `meniscus_sim_init_in` carves it out of caller memory. The layout is
//! the same either way, so `meniscus_sim_size` tells both how many bytes are needed.

use crate::sim::Handle;
use core::mem::{align_of, size_of};
use meniscus_core::DVec3;

/// The alignment of the memory given to `meniscus_sim_init_in`, in bytes (that of `double`,
/// so a static `double` or `uint64_t` array qualifies).
pub const MENISCUS_SIM_ALIGN: usize = 8;

const _: () = {
    assert!(align_of::<Handle>() <= MENISCUS_SIM_ALIGN);
    assert!(align_of::<DVec3>() <= MENISCUS_SIM_ALIGN);
    assert!(align_of::<f64>() <= MENISCUS_SIM_ALIGN);
};

/// Byte offsets of every buffer and the total size.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Layout {
    pub particles: usize,
    pub cells: usize,
    pub pos: usize,
    pub vel: usize,
    pub vel_pred: usize,
    pub acc: usize,
    pub rho: usize,
    pub inv_rho: usize,
    pub pres: usize,
    pub wall_d: usize,
    pub id: usize,
    pub cell_of: usize,
    pub order: usize,
    pub cell_start: usize,
    pub kind: usize,
    pub total: usize,
}

struct Cursor(usize);

impl Cursor {
    fn take<T>(&mut self, count: usize) -> Option<usize> {
        let start = self.0.checked_next_multiple_of(align_of::<T>())?;
        self.0 = start.checked_add(count.checked_mul(size_of::<T>())?)?;
        Some(start)
    }
}

impl Layout {
    /// The layout for `particles` particles and `cells` cells; `None` on overflow.
    pub fn new(particles: usize, cells: usize) -> Option<Layout> {
        let mut c = Cursor(size_of::<Handle>());
        let l = Layout {
            particles,
            cells,
            pos: c.take::<DVec3>(particles)?,
            vel: c.take::<DVec3>(particles)?,
            vel_pred: c.take::<DVec3>(particles)?,
            acc: c.take::<DVec3>(particles)?,
            rho: c.take::<f64>(particles)?,
            inv_rho: c.take::<f64>(particles)?,
            pres: c.take::<f64>(particles)?,
            wall_d: c.take::<f64>(particles)?,
            id: c.take::<u32>(particles)?,
            cell_of: c.take::<u32>(particles)?,
            order: c.take::<u32>(particles)?,
            cell_start: c.take::<u32>(cells.checked_add(1)?)?,
            kind: c.take::<u8>(particles)?,
            total: 0,
        };
        // Round up so that blocks can be laid end to end, and keep below isize::MAX.
        let total = c.0.checked_next_multiple_of(MENISCUS_SIM_ALIGN)?;
        (total <= isize::MAX as usize).then_some(Layout { total, ..l })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buffers_do_not_overlap_and_are_aligned() {
        let l = Layout::new(10, 7).unwrap();
        let regions = [
            (l.pos, 24 * 10, 8),
            (l.vel, 240, 8),
            (l.vel_pred, 240, 8),
            (l.acc, 240, 8),
            (l.rho, 80, 8),
            (l.inv_rho, 80, 8),
            (l.pres, 80, 8),
            (l.wall_d, 80, 8),
            (l.id, 40, 4),
            (l.cell_of, 40, 4),
            (l.order, 40, 4),
            (l.cell_start, 32, 4),
            (l.kind, 10, 1),
        ];
        let mut end = size_of::<Handle>();
        for (start, len, align) in regions {
            assert!(start >= end && start % align == 0);
            end = start + len;
        }
        assert!(l.total >= end && l.total.is_multiple_of(MENISCUS_SIM_ALIGN));
        assert!(Layout::new(usize::MAX / 8, 1).is_none());
        assert!(Layout::new(1, usize::MAX).is_none());
    }
}
