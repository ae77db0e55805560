//! The cell lattice of a domain ([`GridSpec`]): cells per axis, the cell of a position and
//! the runs of cells within reach along one axis, with their periodic image shifts.

use crate::domain::{Dim, Domain};
use crate::error::ConfigError;
use glam::DVec3;

/// The cell lattice of a domain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridSpec {
    /// Cells per axis.
    pub n: [usize; 3],
    /// Cells per kernel support along each axis: 1 (cells of side `>= 3h`) or 2 (`>= 1.5h`).
    pub reach: usize,
    pub(super) lo: DVec3,
    pub(super) length: DVec3,
    pub(super) inv_cell: DVec3,
    pub(super) periodic: [bool; 3],
    pub(super) support2: f64,
}

impl GridSpec {
    /// The cell lattice for `domain` with cells of side at least `support` (reach 1).
    pub fn new(domain: &Domain, dim: Dim, support: f64) -> Result<Self, ConfigError> {
        Self::with_reach(domain, dim, support, 1)
    }

    /// The lattice with cells of side at least `support / reach` (`reach` 1 or 2). Smaller
    /// cells visit fewer candidates: 5³ cells of `(1.5h)³` hold 4.6 supports³ against 27
    /// of `(3h)³`, at eight times the cells. Periodic axes need at least three supports
    /// either way.
    pub fn with_reach(
        domain: &Domain,
        dim: Dim,
        support: f64,
        reach: usize,
    ) -> Result<Self, ConfigError> {
        Self::lattice(domain, dim, support, reach, 3.0)
    }

    /// The lattice of a pair list's build ([`crate::pairlist`]): cells of side at least
    /// `cutoff / reach` (the support plus the skin), on periodic axes only as many as the
    /// stencil needs to visit distinct cells (`2 reach + 1`, so at least `2.5` cutoffs at
    /// reach 2), which also keeps every pair within the cutoff a single image.
    pub(crate) fn for_lists(
        domain: &Domain,
        dim: Dim,
        cutoff: f64,
        reach: usize,
    ) -> Result<Self, ConfigError> {
        let reach = reach.clamp(1, 2);
        Self::lattice(
            domain,
            dim,
            cutoff,
            reach,
            (2 * reach + 1) as f64 / reach as f64,
        )
    }

    fn lattice(
        domain: &Domain,
        dim: Dim,
        support: f64,
        reach: usize,
        periodic_minimum: f64,
    ) -> Result<Self, ConfigError> {
        let reach = reach.clamp(1, 2);
        let len = domain.size();
        let mut cells = [1.0f64; 3];
        for a in 0..dim.count() {
            if domain.periodic[a] && len[a] < periodic_minimum * support {
                return Err(ConfigError::PeriodicAxisTooShort {
                    axis: a,
                    length: len[a],
                    minimum: periodic_minimum * support,
                });
            }
            let c = libm::floor(len[a] * reach as f64 / support);
            cells[a] = if c >= 1.0 { c } else { 1.0 };
        }
        // Counted in floating point: the product of three large axes overflows `usize`
        // (`as` then saturates to `usize::MAX`, which the error reports as uncountable).
        let total = cells[0] * cells[1] * cells[2];
        if total >= u32::MAX as f64 {
            return Err(ConfigError::TooManyCells {
                needed: total as usize,
                capacity: u32::MAX as usize - 1,
            });
        }
        let mut n = [1usize; 3];
        let mut inv_cell = DVec3::ZERO;
        for a in 0..dim.count() {
            n[a] = cells[a] as usize;
            inv_cell[a] = cells[a] / len[a];
        }
        let mut periodic = domain.periodic;
        if dim == Dim::Two {
            periodic[2] = false;
        }
        Ok(GridSpec {
            n,
            reach,
            lo: domain.lo,
            length: len,
            inv_cell,
            periodic,
            support2: support * support,
        })
    }

    /// This lattice with `other`'s support as the cutoff of its searches (a lattice of wider
    /// cells, for pair lists, that still finds partners closer than the support).
    pub(crate) fn with_cutoff_of(self, other: &GridSpec) -> Self {
        GridSpec {
            support2: other.support2,
            ..self
        }
    }

    /// This lattice with `cut2` as the squared cutoff of its searches (at most the square of
    /// the side times the reach, so that the stencil still holds every partner).
    pub(crate) fn with_cutoff2(self, cut2: f64) -> Self {
        GridSpec {
            support2: cut2,
            ..self
        }
    }

    /// The box's side by axis.
    pub(crate) fn length(&self) -> DVec3 {
        self.length
    }

    /// Which axes wrap.
    pub(crate) fn periodic(&self) -> [bool; 3] {
        self.periodic
    }

    /// The squared support `(3h)²`: partners are closer.
    #[inline(always)]
    pub(crate) fn support2(&self) -> f64 {
        self.support2
    }

    /// Total number of cells.
    pub fn cells(&self) -> usize {
        self.n[0] * self.n[1] * self.n[2]
    }

    #[inline(always)]
    fn axis_cell(&self, a: usize, x: f64) -> usize {
        let f = libm::floor((x - self.lo[a]) * self.inv_cell[a]);
        // `as` saturates (NaN becomes 0), then clamp into the lattice.
        let c = f as i64;
        c.clamp(0, self.n[a] as i64 - 1) as usize
    }

    /// The cell holding `p` (edge cells on non-periodic axes take what lies outside).
    #[inline(always)]
    pub fn cell_of(&self, p: DVec3) -> usize {
        let cx = self.axis_cell(0, p.x);
        let cy = self.axis_cell(1, p.y);
        let cz = self.axis_cell(2, p.z);
        (cz * self.n[1] + cy) * self.n[0] + cx
    }

    /// Cells within `reach` of coordinate `c` along axis `a`, in ascending offset: up to
    /// five (cell, image shift), as runs of consecutive cells sharing a shift. Returns the runs
    /// `(first cell, last cell, shift)` and their count (at most 2: periodic axes have at
    /// least `2 reach + 1` cells, so at most one side wraps).
    #[inline(always)]
    pub(super) fn axis_runs(&self, a: usize, c: usize) -> ([(usize, usize, f64); 3], usize) {
        let k = self.reach as i64;
        self.axis_span(a, c, -k, k)
    }

    /// Cells at offsets `lo..=hi` from coordinate `c` along axis `a` (`-reach <= lo`,
    /// `hi <= reach`), as runs like [`Self::axis_runs`]; none when `lo > hi` or all are off
    /// a non-periodic edge.
    #[inline(always)]
    pub(super) fn axis_span(
        &self,
        a: usize,
        c: usize,
        lo: i64,
        hi: i64,
    ) -> ([(usize, usize, f64); 3], usize) {
        let n = self.n[a] as i64;
        let k = self.reach as i64;
        let c = c as i64;
        let mut out = [(0usize, 0usize, 0.0f64); 3];
        let mut m = 0;
        let (lo, hi) = (c + lo, c + hi);
        if self.periodic[a] && n > 2 * k {
            if lo < 0 {
                out[m] = (
                    (lo + n) as usize,
                    (hi.min(-1) + n) as usize,
                    -self.length[a],
                );
                m += 1;
            }
            let (a0, a1) = (lo.max(0), hi.min(n - 1));
            if a0 <= a1 {
                out[m] = (a0 as usize, a1 as usize, 0.0);
                m += 1;
            }
            if hi > n - 1 {
                out[m] = ((lo - n).max(0) as usize, (hi - n) as usize, self.length[a]);
                m += 1;
            }
        } else {
            let (a0, a1) = (lo.max(0), hi.min(n - 1));
            if a0 <= a1 {
                out[m] = (a0 as usize, a1 as usize, 0.0);
                m += 1;
            }
        }
        (out, m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_periodic_axis_is_rejected() {
        let domain = Domain {
            lo: DVec3::ZERO,
            hi: DVec3::new(2.5, 5.0, 5.0),
            periodic: [true, false, false],
        };
        assert!(matches!(
            GridSpec::new(&domain, Dim::Three, 1.0),
            Err(ConfigError::PeriodicAxisTooShort { axis: 0, .. })
        ));
    }
}
