//! Neighbour search: a cell-linked list in cell-sorted order, in caller-lent buffers
//! (MODEL.md, "Neighbour search").
//!
//! The box is cut into `n_x × n_y × n_z` cells of side at least the kernel support `3h`
//! (`n_z = 1` in 2D), so every partner of a particle lies in its own or an adjacent cell.
//! [`Grid::build`] is a stable counting sort: `order` lists particle indices cell by cell,
//! ascending within a cell, so neighbour sums always run in the same order (determinism).
//! Periodic axes need at least three cells (the 27 visited cells are then distinct) and each
//! visited cell carries the image shift of its wrap, so no per-pair minimum-image test is
//! needed. On non-periodic axes a particle outside the box is counted in the edge cell, which
//! keeps the search exact.

use crate::domain::{Dim, Domain};
use crate::error::ConfigError;
use glam::DVec3;

/// Candidates tested per batch in [`GridView::for_each_neighbor`].
const BATCH: usize = 32;

/// The cell lattice of a domain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridSpec {
    /// Cells per axis.
    pub n: [usize; 3],
    /// Cells per kernel support along each axis: 1 (cells of side `>= 3h`) or 2 (`>= 1.5h`).
    pub reach: usize,
    lo: DVec3,
    length: DVec3,
    inv_cell: DVec3,
    periodic: [bool; 3],
    support2: f64,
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
        let reach = reach.clamp(1, 2);
        let len = domain.size();
        let mut n = [1usize; 3];
        let mut inv_cell = DVec3::ZERO;
        for a in 0..dim.count() {
            if domain.periodic[a] && len[a] < 3.0 * support {
                return Err(ConfigError::PeriodicAxisTooShort {
                    axis: a,
                    length: len[a],
                    minimum: 3.0 * support,
                });
            }
            let cells = libm::floor(len[a] * reach as f64 / support);
            let cells = if cells >= 1.0 { cells } else { 1.0 };
            if cells > 1.0e7 {
                return Err(ConfigError::TooManyCells {
                    needed: usize::MAX,
                    capacity: 0,
                });
            }
            n[a] = cells as usize;
            inv_cell[a] = cells / len[a];
        }
        let total = n[0].saturating_mul(n[1]).saturating_mul(n[2]);
        if total >= u32::MAX as usize {
            return Err(ConfigError::TooManyCells {
                needed: total,
                capacity: u32::MAX as usize - 1,
            });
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
    fn axis_runs(&self, a: usize, c: usize) -> ([(usize, usize, f64); 3], usize) {
        let n = self.n[a] as i64;
        let k = self.reach as i64;
        let c = c as i64;
        let mut out = [(0usize, 0usize, 0.0f64); 3];
        let mut m = 0;
        let (lo, hi) = (c - k, c + k);
        if self.periodic[a] && n > 2 * k {
            if lo < 0 {
                out[m] = ((lo + n) as usize, (n - 1) as usize, -self.length[a]);
                m += 1;
            }
            out[m] = (lo.max(0) as usize, hi.min(n - 1) as usize, 0.0);
            m += 1;
            if hi > n - 1 {
                out[m] = (0, (hi - n) as usize, self.length[a]);
                m += 1;
            }
        } else {
            out[m] = (lo.max(0) as usize, hi.min(n - 1) as usize, 0.0);
            m += 1;
        }
        (out, m)
    }
}

/// A read-only view of a built grid, shared by the passes of a step.
#[derive(Clone, Copy, Debug)]
pub struct GridView<'a> {
    /// The lattice.
    pub spec: GridSpec,
    /// `cell_start[c]..cell_start[c + 1]` indexes `order` for cell `c`.
    pub cell_start: &'a [u32],
    /// Particle indices sorted by cell.
    pub order: &'a [u32],
    /// Each particle's cell.
    pub cell_of: &'a [u32],
}

impl GridView<'_> {
    /// Calls `f(j, r_ij, r²)` for every particle `j` with `|r_ij| < 3h`, `i` itself included,
    /// where `r_ij = x_i - x_j` is the minimum-image separation. Order is deterministic:
    /// rows of cells by `z`, then `y`, each row's cells in ascending `x` offset.
    #[inline(always)]
    pub fn for_each_neighbor<F: FnMut(usize, DVec3, f64)>(
        &self,
        i: usize,
        pos: &[DVec3],
        mut f: F,
    ) {
        let s = &self.spec;
        let xi = pos[i];
        let c = self.cell_of[i] as usize;
        let cx = c % s.n[0];
        let cy = (c / s.n[0]) % s.n[1];
        let cz = c / (s.n[0] * s.n[1]);
        let (xs, nx) = s.axis_runs(0, cx);
        let (ys, ny) = s.axis_runs(1, cy);
        let (zs, nz) = s.axis_runs(2, cz);
        let support2 = s.support2;
        let mut hit_j = [0u32; BATCH];
        let mut hit_d = [DVec3::ZERO; BATCH];
        let mut hit_r2 = [0.0f64; BATCH];
        for &(z0, z1, zsh) in &zs[..nz] {
            for zc in z0..=z1 {
                for &(y0, y1, ysh) in &ys[..ny] {
                    for yc in y0..=y1 {
                        let row = (zc * s.n[1] + yc) * s.n[0];
                        for &(x0, x1, xsh) in &xs[..nx] {
                            let xi_shifted = xi - DVec3::new(xsh, ysh, zsh);
                            let a = self.cell_start[row + x0] as usize;
                            let b = self.cell_start[row + x1 + 1] as usize;
                            // Candidates in batches: distances without a branch, the hits
                            // compacted, then `f` on the hits. The hit test is close to a
                            // coin toss, so a branch on it would be mispredicted often.
                            for batch in self.order[a..b].chunks(BATCH) {
                                let mut m = 0;
                                for &j in batch {
                                    let d = xi_shifted - pos[j as usize];
                                    let r2 = d.dot(d);
                                    hit_j[m] = j;
                                    hit_d[m] = d;
                                    hit_r2[m] = r2;
                                    m += (r2 < support2) as usize;
                                }
                                for k in 0..m {
                                    f(hit_j[k] as usize, hit_d[k], hit_r2[k]);
                                }
                            }
                        }
                    }
                }
            }
        }
    }
}

/// Computes each particle's cell for `pos[start..start + out.len()]` (a parallel pass).
pub fn cell_pass(spec: &GridSpec, pos: &[DVec3], start: usize, out: &mut [u32]) {
    for (k, c) in out.iter_mut().enumerate() {
        *c = spec.cell_of(pos[start + k]) as u32;
    }
}

/// Counting sort of particles by the cells in `cell_of[..n]` into `order`, with
/// `cell_start` of length `cells + 1`. Stable: ascending index within each cell.
pub fn sort_pass(spec: &GridSpec, cell_of: &[u32], cell_start: &mut [u32], order: &mut [u32]) {
    let cells = spec.cells();
    let cell_start = &mut cell_start[..cells + 1];
    cell_start.fill(0);
    for &c in cell_of {
        cell_start[c as usize + 1] += 1;
    }
    for c in 0..cells {
        cell_start[c + 1] += cell_start[c];
    }
    // Fill using cell_start[c] as a cursor, then shift back.
    for (i, &c) in cell_of.iter().enumerate() {
        let slot = &mut cell_start[c as usize];
        order[*slot as usize] = i as u32;
        *slot += 1;
    }
    for c in (1..=cells).rev() {
        cell_start[c] = cell_start[c - 1];
    }
    cell_start[0] = 0;
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn brute(domain: &Domain, pos: &[DVec3], support: f64) -> std::vec::Vec<(usize, usize)> {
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

    proptest! {
        #[test]
        fn finds_exactly_the_brute_force_pairs(
            pts in proptest::collection::vec((0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0), 1..120),
            px in any::<bool>(), py in any::<bool>(), pz in any::<bool>(),
            three in any::<bool>(),
            lx in 0.5f64..5.5, ly in 0.5f64..4.5, lz in 0.5f64..4.0,
            outside in 0.0f64..0.5,
            reach in 1usize..=2,
        ) {
            let dim = if three { Dim::Three } else { Dim::Two };
            // Periodic axes need three supports; open ones may be shorter than one.
            let fit = |l: f64, p: bool| if p { 3.0 + 0.5 * l } else { l };
            let (lx, ly, lz) = (fit(lx, px), fit(ly, py), fit(lz, pz));
            let domain = Domain { lo: DVec3::new(-1.0, 0.5, 0.0), hi: DVec3::new(-1.0 + lx, 0.5 + ly, lz), periodic: [px, py, pz] };
            let support = 1.0;
            let spec = GridSpec::with_reach(&domain, dim, support, reach).unwrap();
            let size = domain.size();
            let pos: std::vec::Vec<DVec3> = pts.iter().map(|&(a, b, c)| {
                // Let some particles stray outside on non-periodic axes.
                let mut p = domain.lo + DVec3::new(a, b, c) * size * (1.0 + 2.0 * outside) - size * outside;
                if dim == Dim::Two { p.z = 0.0; }
                domain.wrap(p)
            }).collect();
            let mut cell_of = std::vec![0u32; pos.len()];
            cell_pass(&spec, &pos, 0, &mut cell_of);
            let mut cell_start = std::vec![0u32; spec.cells() + 1];
            let mut order = std::vec![0u32; pos.len()];
            sort_pass(&spec, &cell_of, &mut cell_start, &mut order);
            let view = GridView { spec, cell_start: &cell_start, order: &order, cell_of: &cell_of };
            let mut found = std::vec::Vec::new();
            for i in 0..pos.len() {
                view.for_each_neighbor(i, &pos, |j, d, r2| {
                    let md = domain.min_image(pos[i], pos[j]);
                    assert!((d - md).length() < 1e-9);
                    assert!((r2 - d.length_squared()).abs() < 1e-12);
                    found.push((i, j));
                });
            }
            found.sort_unstable();
            let expected = brute(&domain, &pos, support);
            prop_assert_eq!(found, expected);
        }
    }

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
