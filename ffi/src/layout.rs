//! Where a simulation's parts lie in one block of memory.
//!
//! A simulation is one block: the handle at offset 0, then the core's buffers, laid out by
//! the core (`Buffers::bytes_for`, `Buffers::in_memory`: this crate keeps no list of them).
//! `meniscus_sim_new` takes the block from the heap; `meniscus_sim_init_in` carves it out of
//! caller memory. The layout is the same either way, so `meniscus_sim_size` tells both how
//! many bytes are needed.

use crate::sim::Handle;
use core::mem::{align_of, size_of};
use meniscus_core::storage::Buffers;

/// The alignment of the memory given to `meniscus_sim_init_in`, in bytes (that of `double`,
/// so a static `double` or `uint64_t` array qualifies).
pub const MENISCUS_SIM_ALIGN: usize = 8;

const _: () = {
    assert!(align_of::<Handle>() <= MENISCUS_SIM_ALIGN);
    assert!(Buffers::ALIGN <= MENISCUS_SIM_ALIGN);
};

/// Where the buffers start and the total size.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Layout {
    pub particles: usize,
    pub cells: usize,
    /// Offset of the core's buffers (after the handle, aligned to `Buffers::ALIGN`).
    pub buffers: usize,
    /// Their size in bytes (`Buffers::bytes_for`).
    pub buffer_bytes: usize,
    /// The whole block, a multiple of `MENISCUS_SIM_ALIGN`.
    pub total: usize,
}

impl Layout {
    /// The layout for `particles` particles and `cells` cells; `None` on overflow.
    pub fn new(particles: usize, cells: usize) -> Option<Layout> {
        let buffers = size_of::<Handle>().checked_next_multiple_of(Buffers::ALIGN)?;
        let buffer_bytes = Buffers::bytes_for(particles, cells)?;
        let total = buffers
            .checked_add(buffer_bytes)?
            .checked_next_multiple_of(MENISCUS_SIM_ALIGN)?;
        (total <= isize::MAX as usize).then_some(Layout {
            particles,
            cells,
            buffers,
            buffer_bytes,
            total,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buffers_follow_the_handle_aligned_and_inside_the_block() {
        let l = Layout::new(10, 7).unwrap();
        assert!(l.buffers >= size_of::<Handle>() && l.buffers.is_multiple_of(Buffers::ALIGN));
        assert_eq!(l.buffer_bytes, Buffers::bytes_for(10, 7).unwrap());
        assert!(l.buffers + l.buffer_bytes <= l.total);
        assert!(l.total.is_multiple_of(MENISCUS_SIM_ALIGN));
        assert!(Layout::new(usize::MAX / 8, 1).is_none());
        assert!(Layout::new(1, usize::MAX).is_none());
    }
}
