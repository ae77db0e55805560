//! Neighbour search: a cell-linked list over particles kept in cell order, in caller-lent
//! buffers (MODEL.md, "Neighbour search").
//!
//! The box is cut into `n_x × n_y × n_z` cells (`n_z = 1` in 2D) of side at least
//! `support / reach`, the kernel support being `3h`. The default is reach 2: cells of side at
//! least `1.5h` ([`crate::Config::validate`]); [`crate::Simulation::new`] falls back to
//! reach 1 (cells of side `>= 3h`, eight times fewer in 3D) when the lent cell buffer is too
//! small. Every partner of a particle lies within `reach` cells of its own along each axis:
//! a full query ([`GridView::for_each_neighbor`]) visits the `(2 reach + 1)^d` cells around
//! it (125 in 3D at reach 2, 27 at reach 1), and the pair passes visit each pair once through
//! the forward half of that stencil ([`GridView::forward_spans`]).
//! [`sort_pass`] is a counting sort by cell, then by id within a cell: `order` lists particle
//! indices cell by cell, and [`permute`] then moves every per-particle array into that order,
//! so a cell's particles are one contiguous run and neighbour sums always run in the same
//! order (determinism), whichever subset of the particles a process holds (a decomposed
//! run's rank with its ghosts sorts its particles as the whole set does).
//! Periodic axes need at least three supports (`3 reach` cells, so the visited cells are
//! distinct) and each visited cell carries the image shift of its wrap, so no per-pair minimum-image test is
//! needed. On non-periodic axes a particle outside the box is counted in the edge cell, which
//! keeps the search exact.
//!
//! One concept per file: [`spec`] the lattice ([`GridSpec`]), [`blocks`] the colored block
//! decomposition of the pair passes ([`Blocks`]), [`view`] the traversal of a built grid
//! ([`GridView`], [`Span`]), [`sort`] the counting sort into cell order. The hit buffer the
//! traversal fills ([`Hits`]) lives beside the vector code that reads it, in
//! [`crate::simd`].

mod blocks;
mod sort;
mod spec;
mod view;

pub use crate::simd::Hits;
pub(crate) use crate::simd::HIT_CAPACITY;
pub use blocks::Blocks;
pub use sort::{cell_pass, permute, sort_pass};
pub use spec::GridSpec;
pub use view::{GridView, Span, MAX_RANGES};

#[cfg(test)]
mod testing {
    use crate::domain::Domain;
    use glam::DVec3;

    pub(super) fn brute(
        domain: &Domain,
        pos: &[DVec3],
        support: f64,
    ) -> std::vec::Vec<(usize, usize)> {
        let mut v = std::vec::Vec::new();
        for i in 0..pos.len() {
            for j in 0..pos.len() {
                let d = domain.min_image(pos[i], pos[j]);
                if d.length_squared() < support * support {
                    v.push((i, j));
                }
            }
        }
        v
    }
}
